//! The attacker's per-step choices on a link: which steps a chosen jam jams
//! (and the bounds on them), and the lag a delay of chosen lag uses at each
//! step. Sound domains cover every admissible choice at once; the simulator
//! replays one sequence of them, which must be admissible: this module says
//! what admissible means ([`check`]) and brings a wanted sequence to the
//! nearest admissible one ([`admissible`]), for the witnesses a search tries.
//!
//! A choice sequence is indexed by step (0..=N) and read at the attack's
//! active steps only. For a jam, a value above 0.5 jams (1) and one below
//! delivers (0). For a delay of chosen lag, it is the lag in seconds, a whole
//! number of steps within the lag's range.

use crate::attack::Schedule;
use crate::model::{AttackShape, AttackUnit, AttackValue};
use serde::{Deserialize, Serialize};

/// What an each-step attacker chooses afresh at every active step: the value
/// it adds, a delay's lag (in seconds), whether to jam, or (the network on a
/// lossy link) whether a message is lost. A verdict's box
/// names it, so that a chosen jam's choice in [0, 1] never reads as a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Chooses {
    Value,
    Lag,
    Jam,
    /// A link's losses: the network down or up at every step as it chooses.
    Loss,
}

impl Chooses {
    /// What attack `a` chooses, when its value is chosen at every step.
    pub fn of(a: &AttackUnit) -> Option<Chooses> {
        if !matches!(a.value, AttackValue::EachStep(..)) {
            return None;
        }
        Some(match a.shape {
            AttackShape::Jam => Chooses::jam_of(a),
            AttackShape::Delay(_) => Chooses::Lag,
            _ => Chooses::Value,
        })
    }

    /// Whose jam jam unit `a` is, however its choices are given: a link's
    /// loss (the jam of a beacon) or an attacker's jam.
    pub fn jam_of(a: &AttackUnit) -> Chooses {
        match a.beacon {
            Some(_) => Chooses::Loss,
            None => Chooses::Jam,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Chooses::Value => "value",
            Chooses::Lag => "lag",
            Chooses::Jam => "jam",
            Chooses::Loss => "loss",
        }
    }
}

/// Bounds on the steps a chosen jam jams (`chosen = true`), in steps; none
/// means unbounded. The choice c_k is 1 at an active step the attacker jams
/// and 0 elsewhere (an inactive step delivers):
/// - `max_burst` L: no run of more than L consecutive 1s;
/// - `max_jammed` K: at most K 1s in all;
/// - `min_dwell` D: the attacker keeps a choice at least D steps once it
///   switched: every run of 1s lasts at least D steps unless the attack's
///   activity ends it (an inactive step or the horizon follows it), and
///   every run of 0s between two runs of 1s lasts at least D steps (inactive
///   steps count as delivered ones).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct JamBounds {
    pub max_burst: Option<usize>,
    pub max_jammed: Option<usize>,
    pub min_dwell: Option<usize>,
}

impl JamBounds {
    pub fn any(self) -> bool {
        self.max_burst.is_some() || self.max_jammed.is_some() || self.min_dwell.is_some()
    }

    /// The most steps a run of jammed steps can last: min(L, K). Under it
    /// the value a jam delivers is always one of the link's last
    /// `window + 1` inputs, which sound domains use.
    pub fn window(self) -> Option<usize> {
        match (self.max_burst, self.max_jammed) {
            (Some(l), Some(k)) => Some(l.min(k)),
            (l, k) => l.or(k),
        }
    }
}

/// Why a replayed choice sequence is not one the attacker may make. A
/// jam's errors say whose jam it is (`of`: an attacker's [`Chooses::Jam`]
/// or a link's [`Chooses::Loss`]) and are worded in the keys written for
/// it: `max_jammed` for a jam, `max_lost` for a loss; a bound is given in
/// seconds as written, then in steps.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChoiceError {
    #[error("the choice at step {step} (t = {time} s) is {value}, not a number in [0, 1] ({})", words(*of).choice)]
    NotAChoice {
        of: Chooses,
        step: usize,
        time: f64,
        value: f64,
    },
    #[error("the lag at step {step} (t = {time} s) is {value} s, not a whole number of steps of h = {h} s")]
    LagOffGrid {
        step: usize,
        time: f64,
        value: f64,
        h: f64,
    },
    #[error("the lag at step {step} (t = {time} s) is {value} s, outside the lag's range [{lo}, {hi}] s")]
    LagOutOfRange {
        step: usize,
        time: f64,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("the {} at steps {first}..={last} (t = {from} to {to} s) lasts {}, more than max_burst = {bound}", words(*of).run, steps(*len))]
    Burst {
        of: Chooses,
        first: usize,
        last: usize,
        from: f64,
        to: f64,
        len: usize,
        bound: Bound,
    },
    #[error("{} {} (the {} at step {step}, t = {time} s), more than {} = {bound}", words(*of).count, steps(*count), ordinal(bound.steps + 1), words(*of).key)]
    Jammed {
        of: Chooses,
        count: usize,
        step: usize,
        time: f64,
        bound: Bound,
    },
    #[error("{} at step {step} (t = {time} s) after {} {}, fewer than min_dwell = {bound}", dwell_switch(*of, *jammed), steps(*len), dwell_run(*of, *jammed))]
    Dwell {
        of: Chooses,
        step: usize,
        time: f64,
        len: usize,
        /// Whether the run that ended too soon was jammed (the network down).
        jammed: bool,
        bound: Bound,
    },
}

/// A bound on a jam's steps, in steps and in the seconds it was written in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    pub steps: usize,
    pub seconds: f64,
}

impl std::fmt::Display for Bound {
    /// As written, then in steps: `0.3 s (3 steps)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} s ({})", self.seconds, steps(self.steps))
    }
}

/// `n` steps in words: 1 step, 3 steps.
fn steps(n: usize) -> String {
    match n {
        1 => "1 step".to_string(),
        _ => format!("{n} steps"),
    }
}

/// `n` as an English ordinal: 1st, 2nd, 3rd, 4th, 11th, 21st.
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The words of a jam's errors: a link's loss is worded as a loss, an
/// attacker's jam as a jam (one place for the choice between them).
struct Words {
    /// What a choice's values mean.
    choice: &'static str,
    /// A run of chosen steps.
    run: &'static str,
    /// The chosen steps counted.
    count: &'static str,
    /// The key that bounds their count.
    key: &'static str,
}

fn words(of: Chooses) -> Words {
    match of {
        Chooses::Loss => Words {
            choice: "1 loses, 0 delivers",
            run: "outage",
            count: "the network is down",
            key: "max_lost",
        },
        _ => Words {
            choice: "1 jams, 0 delivers",
            run: "jam",
            count: "the sequence jams",
            key: "max_jammed",
        },
    }
}

/// How a jam's choice switched too soon (the run before was `jammed`).
fn dwell_switch(of: Chooses, jammed: bool) -> &'static str {
    match (of, jammed) {
        (Chooses::Loss, true) => "the network comes back up",
        (Chooses::Loss, false) => "the network goes down again",
        (_, true) => "the jam ends",
        (_, false) => "the jam starts again",
    }
}

/// The run that was too short, in words.
fn dwell_run(of: Chooses, jammed: bool) -> &'static str {
    match (of, jammed) {
        (Chooses::Loss, true) => "down",
        (Chooses::Loss, false) => "up",
        (_, true) => "jammed",
        (_, false) => "delivered",
    }
}

impl ChoiceError {
    /// The first step whose choice breaks the rule (of a burst too long,
    /// the step after its last allowed one).
    pub fn step(&self) -> usize {
        match *self {
            ChoiceError::NotAChoice { step, .. }
            | ChoiceError::LagOffGrid { step, .. }
            | ChoiceError::LagOutOfRange { step, .. }
            | ChoiceError::Jammed { step, .. }
            | ChoiceError::Dwell { step, .. } => step,
            ChoiceError::Burst { first, bound, .. } => first + bound.steps,
        }
    }
}

/// Whether attack `a`'s value is a per-step choice the attacker makes
/// (a chosen jam, a delay of chosen lag), as opposed to a value it adds.
pub fn is_choice(a: &AttackUnit) -> bool {
    match a.shape {
        AttackShape::Jam => !matches!(a.value, AttackValue::Const(_)),
        AttackShape::Delay(l) => l.shortest.is_some(),
        _ => false,
    }
}

/// Checks a choice sequence of attack `a` (schedule `s`, step `h`) against
/// what the attacker may choose; values at inactive steps are ignored.
pub fn check(a: &AttackUnit, seq: &[f64], s: &Schedule, h: f64) -> Result<(), ChoiceError> {
    let time = |k: usize| crate::model::round_time(k as f64 * h, h);
    let active = |k: usize| s.active(k);
    match a.shape {
        AttackShape::Jam => {
            for (k, &v) in seq.iter().enumerate().filter(|(k, _)| active(*k)) {
                if !(0.0..=1.0).contains(&v) {
                    return Err(ChoiceError::NotAChoice {
                        of: Chooses::jam_of(a),
                        step: k,
                        time: time(k),
                        value: v,
                    });
                }
            }
            let c: Vec<bool> = (0..seq.len()).map(|k| active(k) && seq[k] > 0.5).collect();
            check_bounds(Chooses::jam_of(a), a.bounds, &c, s, &time)
        }
        AttackShape::Delay(l) => {
            let Some(lo) = l.shortest else { return Ok(()) };
            for (k, &v) in seq.iter().enumerate().filter(|(k, _)| active(*k)) {
                let n = v / h;
                if !v.is_finite() || (n - n.round()).abs() > 1e-9 * n.abs().max(1.0) {
                    return Err(ChoiceError::LagOffGrid {
                        step: k,
                        time: time(k),
                        value: v,
                        h,
                    });
                }
                let d = n.round();
                if d < lo as f64 || d > l.steps as f64 {
                    return Err(ChoiceError::LagOutOfRange {
                        step: k,
                        time: time(k),
                        value: v,
                        lo: time(lo),
                        hi: time(l.steps),
                    });
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The bounds on a jam's choices `c` (true: jammed at that step), the jam
/// `of` an attacker or a link's loss.
fn check_bounds(
    of: Chooses,
    b: JamBounds,
    c: &[bool],
    s: &Schedule,
    time: &dyn Fn(usize) -> f64,
) -> Result<(), ChoiceError> {
    let bound = |steps: usize| Bound {
        steps,
        seconds: time(steps),
    };
    let mut count = 0;
    // Runs of equal choices: (value, first step, length).
    let mut runs: Vec<(bool, usize, usize)> = Vec::new();
    for (k, &j) in c.iter().enumerate() {
        if j {
            count += 1;
            if let Some(n) = b.max_jammed.filter(|&n| count > n) {
                return Err(ChoiceError::Jammed {
                    of,
                    count: c.iter().filter(|&&x| x).count(),
                    step: k,
                    time: time(k),
                    bound: bound(n),
                });
            }
        }
        match runs.last_mut() {
            Some(r) if r.0 == j => r.2 += 1,
            _ => runs.push((j, k, 1)),
        }
    }
    for (i, &(j, first, len)) in runs.iter().enumerate() {
        let last = first + len - 1;
        if let Some(n) = b.max_burst.filter(|&n| j && len > n) {
            return Err(ChoiceError::Burst {
                of,
                first,
                last,
                from: time(first),
                to: time(last),
                len,
                bound: bound(n),
            });
        }
        let Some(d) = b.min_dwell.filter(|&d| len < d) else {
            continue;
        };
        // A run of 1s the attacker ended itself (an active step follows);
        // a run of 0s between two runs of 1s.
        let ended_by_attacker = j && s.active(last + 1) && last + 1 < c.len();
        let between = !j && i > 0 && i + 1 < runs.len();
        if ended_by_attacker || between {
            return Err(ChoiceError::Dwell {
                of,
                step: last + 1,
                time: time(last + 1),
                len,
                jammed: j,
                bound: bound(d),
            });
        }
    }
    Ok(())
}

/// The admissible sequence nearest `wanted` for attack `a`: a lag rounded to
/// the grid and brought into its range; a jam's choices made 0 or 1 (and 0
/// at inactive steps), then, step by step, jammed where wanted and the
/// bounds allow (a jam is only started when it can last its dwell, and is
/// then kept for it). Greedy, so a prefix of the result depends only on the
/// same prefix of `wanted`.
pub fn admissible(a: &AttackUnit, wanted: &[f64], s: &Schedule, h: f64) -> Vec<f64> {
    match a.shape {
        AttackShape::Delay(l) => {
            if !l.varies() {
                return wanted.to_vec();
            }
            wanted.iter().map(|&v| snap_lag(l, v, h)).collect()
        }
        AttackShape::Jam => {
            let b = a.bounds;
            let n = wanted.len();
            let mut out = vec![0.0; n];
            let (mut total, mut run, mut jamming) = (0usize, 0usize, false);
            // Steps delivered since the last jam (None before any).
            let mut since: Option<usize> = None;
            for k in 0..n {
                let active = s.active(k);
                let want = active && wanted[k] > 0.5;
                let jam = if !active {
                    false
                } else if jamming {
                    let forced = b.min_dwell.is_some_and(|d| run < d);
                    let room = b.max_burst.is_none_or(|l| run < l)
                        && b.max_jammed.is_none_or(|m| total < m);
                    forced || (want && room)
                } else if want {
                    // The jam would last at least its dwell (or to the end of this burst).
                    let rest = (k..n).take_while(|&i| s.active(i)).count();
                    let need = b.min_dwell.unwrap_or(1).clamp(1, rest.max(1));
                    let dwelt = since.is_none_or(|g| b.min_dwell.is_none_or(|d| g >= d));
                    dwelt
                        && b.max_burst.is_none_or(|l| need <= l)
                        && b.max_jammed.is_none_or(|m| total + need <= m)
                } else {
                    false
                };
                if jam {
                    run = if jamming { run + 1 } else { 1 };
                    total += 1;
                    since = Some(0);
                } else {
                    run = 0;
                    since = since.map(|g| if jamming { 1 } else { g + 1 });
                }
                jamming = jam;
                out[k] = if jam { 1.0 } else { 0.0 };
            }
            out
        }
        _ => wanted.to_vec(),
    }
}

/// The lag (s) of a varying lag `l` nearest `v`: a whole number of steps
/// within its range (its shortest for a value that is no number).
pub fn snap_lag(l: crate::model::Lag, v: f64, h: f64) -> f64 {
    let lo = l.shortest.unwrap_or(l.steps) as f64;
    let d = if v.is_finite() { (v / h).round() } else { lo };
    lag_seconds(d.clamp(lo, l.steps as f64) as usize, h)
}

/// A lag of `d` steps in seconds as reports and sequences write it: d h
/// rounded as times are ([`crate::model::round_time`]: 0.3, not
/// 0.30000000000000004), still d steps on the grid.
pub fn lag_seconds(d: usize, h: f64) -> f64 {
    crate::model::round_time(d as f64 * h, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attack::{AttackKind, AttackSemantics, Timing};
    use crate::model::{InPort, Lag, Param};

    fn jam(bounds: JamBounds) -> AttackUnit {
        AttackUnit {
            name: "attack1".into(),
            from: 0,
            to: InPort::CarAccel(0),
            input: 0,
            timing: timing(AttackKind::Permanent, 3.0),
            attack_time: Param::Point(3.0),
            schedule: None,
            value: AttackValue::EachStep(0.0, 1.0),
            shape: AttackShape::Jam,
            bounds,
            history: 0..0,
            beacon: None,
            network: false,
        }
    }

    fn timing(kind: AttackKind, at: f64) -> Timing {
        Timing {
            kind,
            semantics: AttackSemantics::PaperListing,
            attack_time: at,
            period: 4.0,
            end: 12.0,
            h: 1.0,
        }
    }

    fn bits(v: &[f64]) -> String {
        v.iter().map(|&x| if x > 0.5 { '1' } else { '0' }).collect()
    }

    fn seq(s: &str) -> Vec<f64> {
        s.chars()
            .map(|c| if c == '1' { 1.0 } else { 0.0 })
            .collect()
    }

    #[test]
    fn greedy_jams_respect_every_bound() {
        let s = Schedule::build(timing(AttackKind::Permanent, 3.0), 20);
        let all = vec![1.0; 21];
        let b = |l, k, d| JamBounds {
            max_burst: l,
            max_jammed: k,
            min_dwell: d,
        };
        let cases = [
            (b(None, None, None), "000111111111111111111"),
            (b(Some(4), None, None), "000111101111011110111"),
            (b(Some(4), Some(6), None), "000111101100000000000"),
            (b(Some(4), None, Some(3)), "000111100011110001111"),
            (b(Some(0), None, None), "000000000000000000000"),
            (b(Some(1), None, None), "000101010101010101010"),
            (b(None, Some(0), None), "000000000000000000000"),
            // A jam must last its dwell, longer than a burst may, except
            // where the horizon cuts it: only the last two steps.
            (b(Some(2), None, Some(3)), "000000000000000000011"),
        ];
        for (bounds, want) in cases {
            let a = jam(bounds);
            let got = admissible(&a, &all, &s, 1.0);
            assert_eq!(bits(&got), want, "{bounds:?}");
            check(&a, &got, &s, 1.0).unwrap();
        }
    }

    #[test]
    fn a_jam_cut_by_the_schedule_may_be_shorter_than_its_dwell() {
        // Window active on steps 3..=12: a jam started at 11 ends with it.
        let s = Schedule::build(timing(AttackKind::Window, 3.0), 20);
        let a = jam(JamBounds {
            max_burst: None,
            max_jammed: None,
            min_dwell: Some(4),
        });
        check(&a, &seq("000000000001100000000"), &s, 1.0).unwrap();
        // Ended by the attacker after 2 steps while still active: refused.
        let e = check(&a, &seq("000110000000000000000"), &s, 1.0).unwrap_err();
        assert_eq!(
            e,
            ChoiceError::Dwell {
                of: Chooses::Jam,
                step: 5,
                time: 5.0,
                len: 2,
                jammed: true,
                bound: Bound {
                    steps: 4,
                    seconds: 4.0
                }
            }
        );
        // Two jams 2 steps apart.
        let e = check(&a, &seq("000111100111100000000"), &s, 1.0).unwrap_err();
        assert!(
            matches!(
                e,
                ChoiceError::Dwell {
                    step: 9,
                    len: 2,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn bursts_and_totals_are_located() {
        let s = Schedule::build(timing(AttackKind::Permanent, 3.0), 20);
        let a = jam(JamBounds {
            max_burst: Some(3),
            max_jammed: Some(5),
            min_dwell: None,
        });
        let e = check(&a, &seq("000111100000000000000"), &s, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the jam at steps 3..=6 (t = 3 to 6 s) lasts 4 steps, more than max_burst = 3 s (3 steps)"
        );
        let e = check(&a, &seq("000111011100000000000"), &s, 1.0).unwrap_err();
        assert!(
            matches!(
                e,
                ChoiceError::Jammed {
                    step: 9,
                    count: 6,
                    ..
                }
            ),
            "{e}"
        );
        // Jamming before the attack starts is not jamming: ignored.
        check(&a, &seq("111111011000000000000"), &s, 1.0).unwrap();
        let e = check(&a, &[0.0, 0.0, 0.0, 0.7, -0.2], &s, 1.0).unwrap_err();
        assert!(matches!(e, ChoiceError::NotAChoice { step: 4, .. }), "{e}");
    }

    #[test]
    fn lags_are_whole_steps_within_their_range() {
        let s = Schedule::build(timing(AttackKind::Permanent, 3.0), 20);
        let mut a = jam(JamBounds::default());
        a.shape = AttackShape::Delay(Lag {
            steps: 5,
            shortest: Some(2),
        });
        a.value = AttackValue::EachStep(0.2, 0.5);
        let h = 0.1;
        let ok = [9.0, 9.0, 9.0, 0.2, 0.30000000000000004, 0.5, 0.4];
        check(&a, &ok, &s, h).unwrap();
        let e = check(&a, &[0.0, 0.0, 0.0, 0.25], &s, h).unwrap_err();
        assert!(matches!(e, ChoiceError::LagOffGrid { step: 3, .. }), "{e}");
        let e = check(&a, &[0.0, 0.0, 0.0, 0.2, 0.6], &s, h).unwrap_err();
        assert!(
            matches!(e, ChoiceError::LagOutOfRange { step: 4, .. }),
            "{e}"
        );
        let snapped = admissible(&a, &[0.0, 0.26, 0.34, 0.9, f64::NAN], &s, h);
        assert_eq!(snapped, vec![0.2, 0.3, 0.3, 0.5, 0.2]);
        check(&a, &snapped, &s, h).unwrap();
    }
}
