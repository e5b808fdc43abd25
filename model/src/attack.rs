//! Attack automata. Their on/off schedule depends only on time, so each
//! automaton is run once into a [`Schedule`] that every interpretation of the
//! model (simulation, reachability, FMU export) reads.

use serde::{Deserialize, Serialize};

/// When an attack is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttackKind {
    /// From `attack_time` on.
    Permanent,
    /// On for a period, off for a period, from `attack_time` on.
    Periodic,
    /// On for the steps of `[attack_time, end]`.
    Window,
    /// Never (the attack unit only passes its input through).
    None,
}

/// Which published automaton gives the schedule its exact steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttackSemantics {
    /// The paper's Python listing, on integer steps.
    PaperListing,
    /// The authors' C Attack FMU: accumulated double time, float32 period counter.
    AuthorsFmu,
}

impl AttackKind {
    pub const ALL: [AttackKind; 4] = [
        AttackKind::Permanent,
        AttackKind::Periodic,
        AttackKind::Window,
        AttackKind::None,
    ];

    /// The name in scenarios, FMU parameters and reports (the serde name).
    pub fn name(self) -> &'static str {
        match self {
            AttackKind::Permanent => "permanent",
            AttackKind::Periodic => "periodic",
            AttackKind::Window => "window",
            AttackKind::None => "none",
        }
    }
}

impl AttackSemantics {
    pub const ALL: [AttackSemantics; 2] =
        [AttackSemantics::PaperListing, AttackSemantics::AuthorsFmu];

    /// The name in scenarios, FMU parameters and reports (the serde name).
    pub fn name(self) -> &'static str {
        match self {
            AttackSemantics::PaperListing => "paper-listing",
            AttackSemantics::AuthorsFmu => "authors-fmu",
        }
    }
}

/// A name that is none of an enum's names; says which ones there are.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{given}` is not one of {}", expected.join(", "))]
pub struct UnknownName {
    pub given: String,
    pub expected: Vec<&'static str>,
}

/// `Display` and `FromStr` of an enum with `ALL` and `name()`: the one
/// mapping between its values and their names (serde's names too, by test).
macro_rules! named_enum {
    ($t:ty) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $t {
            type Err = $crate::attack::UnknownName;
            fn from_str(s: &str) -> Result<Self, $crate::attack::UnknownName> {
                <$t>::ALL
                    .into_iter()
                    .find(|k| k.name() == s)
                    .ok_or_else(|| $crate::attack::UnknownName {
                        given: s.to_string(),
                        expected: <$t>::ALL.iter().map(|k| k.name()).collect(),
                    })
            }
        }
    };
}

pub(crate) use named_enum;

named_enum!(AttackKind);
named_enum!(AttackSemantics);

/// The time parameters of one attack automaton.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    pub kind: AttackKind,
    pub semantics: AttackSemantics,
    pub attack_time: f64,
    pub period: f64,
    /// Last active time of a window attack.
    pub end: f64,
    /// The step size the automaton counts in (the FMU's `step_size`).
    pub h: f64,
}

/// The automaton, advanced one step at a time (as an FMU runs it).
#[derive(Clone, Debug)]
pub struct Automaton {
    timing: Timing,
    k: u64,
    /// Authors' FMU: accumulated time, and the float32 period counter `i`.
    tau: f64,
    i: f32,
    /// Paper listing: the even period counter `c`.
    c: u64,
}

fn grid(t: f64, h: f64) -> u64 {
    (t / h).round().max(0.0) as u64
}

impl Automaton {
    pub fn new(timing: Timing) -> Self {
        Automaton {
            timing,
            k: 0,
            tau: 0.0,
            i: 0.0,
            c: 0,
        }
    }

    /// Whether the attack alters its input at the current step; then advances one step.
    pub fn tick(&mut self) -> bool {
        let t = self.timing;
        let k = self.k;
        self.k += 1;
        match (t.kind, t.semantics) {
            (AttackKind::None, _) => false,
            (AttackKind::Window, _) => {
                let (s, e) = (grid(t.attack_time, t.h), grid(t.end, t.h));
                s <= k && k <= e
            }
            (AttackKind::Permanent, AttackSemantics::PaperListing) => k >= grid(t.attack_time, t.h),
            (AttackKind::Periodic, AttackSemantics::PaperListing) => {
                let s = grid(t.attack_time, t.h);
                let p = grid(t.period, t.h).max(1);
                if k < s {
                    return false;
                }
                // Saturating: a period longer than the run never ends its first "on" phase.
                if k >= s.saturating_add(self.c.saturating_mul(p)) {
                    if k >= s.saturating_add((self.c + 1).saturating_mul(p)) {
                        self.c += 2;
                    }
                    true
                } else {
                    false
                }
            }
            (AttackKind::Permanent, AttackSemantics::AuthorsFmu) => {
                let active = self.tau >= t.attack_time;
                self.tau += t.h;
                active
            }
            (AttackKind::Periodic, AttackSemantics::AuthorsFmu) => {
                // `st->time < st->attack_time + i*period` with float `i` and `period`.
                let period = t.period as f32;
                if self.tau < t.attack_time + f64::from(self.i * period) {
                    self.tau += t.h;
                    false
                } else {
                    self.tau += t.h;
                    if self.tau >= t.attack_time + f64::from((self.i + 1.0) * period) {
                        self.i += 2.0;
                    }
                    true
                }
            }
        }
    }
}

impl Timing {
    /// One start time for every distinct schedule that a start `t` in
    /// `[lo, hi]` (both ends included, every real, i.e. every f64, in between)
    /// produces over `0..=steps`, ascending; each is a start in `[lo, hi]`.
    ///
    /// Every automaton tests the start only through predicates of the form
    /// `fl(t + c) > tau` that are monotone in `t`: the listing and windows
    /// through `grid(t) >= s`, the authors' FMU through its accumulated time
    /// `tau_k` against `t` (permanent, c = 0) and `t + i*period` (periodic,
    /// c the float32 products). The schedule is therefore constant between
    /// consecutive flip points of those predicates, and `lo` plus every flip
    /// point in `(lo, hi]` meets each schedule at least once. Starts are
    /// never rounded to the grid: 18.9 is first active at step 189 under the
    /// authors' FMU, whose clock reaches 18.9 there, not at 189 h's step.
    ///
    /// `None` when more than `limit` flip points would have to be tried.
    pub fn start_representatives(
        self,
        lo: f64,
        hi: f64,
        steps: usize,
        limit: usize,
    ) -> Option<Vec<f64>> {
        // +0.0 (never -0.0): the bisection orders non-negative bit patterns.
        let lo = if lo > 0.0 { lo } else { 0.0 };
        let hi = hi.max(lo);
        let mut starts = vec![lo];
        starts.extend(self.start_flips(lo, hi, steps));
        if starts.len() > limit {
            return None;
        }
        starts.sort_by(f64::total_cmp);
        starts.dedup();
        let mut seen = std::collections::HashSet::new();
        starts.retain(|&t| {
            seen.insert(Schedule::build(
                Timing {
                    attack_time: t,
                    ..self
                },
                steps,
            ))
        });
        Some(starts)
    }

    /// The starts in `(lo, hi]` where one of the automaton's start predicates flips.
    fn start_flips(self, lo: f64, hi: f64, steps: usize) -> Vec<f64> {
        match (self.kind, self.semantics) {
            (AttackKind::None, _) => Vec::new(),
            (AttackKind::Window, _) | (_, AttackSemantics::PaperListing) => {
                let (a, b) = (grid(lo, self.h), grid(hi, self.h));
                (a + 1..=b)
                    .filter_map(|s| first_start(lo, hi, |t| grid(t, self.h) >= s))
                    .collect()
            }
            (_, AttackSemantics::AuthorsFmu) => {
                let taus = fmu_clock(self.h, steps + 2);
                let offsets = match self.kind {
                    AttackKind::Periodic => fmu_period_offsets(self.period, taus[taus.len() - 1]),
                    _ => vec![0.0],
                };
                let mut flips = Vec::new();
                for c in offsets {
                    // The taus a start in [lo, hi] can cross: fl(lo + c) <= tau < fl(hi + c).
                    let from = taus.partition_point(|&tau| tau < lo + c);
                    let to = taus.partition_point(|&tau| tau < hi + c);
                    flips.extend(
                        taus[from..to]
                            .iter()
                            .filter_map(|&tau| first_start(lo, hi, |t| t + c > tau)),
                    );
                }
                flips
            }
        }
    }
}

/// The authors' FMU clock: 0, h, h + h, ... by repeated addition, `n + 1` values.
fn fmu_clock(h: f64, n: usize) -> Vec<f64> {
    let mut tau = 0.0;
    (0..=n)
        .map(|_| {
            let t = tau;
            tau += h;
            t
        })
        .collect()
}

/// Every `f64(j * period)` (float32 product) the periodic FMU can add to its start, up to `limit`.
fn fmu_period_offsets(period: f64, limit: f64) -> Vec<f64> {
    let p = period as f32;
    if p.is_nan() || p <= 0.0 {
        return vec![0.0];
    }
    let mut out = Vec::new();
    let mut j: u32 = 0;
    loop {
        let c = f64::from(j as f32 * p);
        out.push(c);
        // Past the clock's end every comparison with a larger offset is alike.
        if c.is_nan() || c > limit || j >= 1 << 24 {
            return out;
        }
        j += 1;
    }
}

/// The smallest `t` in `(lo, hi]` with `pred(t)`, for `pred` monotone in `t`
/// (false at `lo`, true at `hi`): a bisection over the ordered bit patterns
/// of non-negative doubles, so every double in between is considered.
fn first_start(lo: f64, hi: f64, pred: impl Fn(f64) -> bool) -> Option<f64> {
    if pred(lo) || !pred(hi) {
        return None;
    }
    let (mut a, mut b) = (lo.to_bits(), hi.to_bits());
    while b - a > 1 {
        let m = a + (b - a) / 2;
        if pred(f64::from_bits(m)) {
            b = m;
        } else {
            a = m;
        }
    }
    Some(f64::from_bits(b))
}

/// Whether an attack is active at each step `0..=steps`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Schedule {
    bits: Vec<u64>,
    len: usize,
}

impl Schedule {
    pub fn build(timing: Timing, steps: usize) -> Schedule {
        let len = steps + 1;
        let mut bits = vec![0u64; len.div_ceil(64)];
        let mut a = Automaton::new(timing);
        for k in 0..len {
            if a.tick() {
                bits[k / 64] |= 1 << (k % 64);
            }
        }
        Schedule { bits, len }
    }

    #[inline(always)]
    pub fn active(&self, k: usize) -> bool {
        k < self.len && (self.bits[k / 64] >> (k % 64)) & 1 == 1
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The first active step, a word of 64 steps at a time (a ramp asks at
    /// every active step).
    pub fn first_active(&self) -> Option<usize> {
        let (i, w) = self.bits.iter().enumerate().find(|(_, w)| **w != 0)?;
        let k = i * 64 + w.trailing_zeros() as usize;
        (k < self.len).then_some(k)
    }

    pub fn active_steps(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether every step of `from..=to` is active (true when `from > to`),
    /// a word of 64 steps at a time (a delay asks at every active step
    /// whether its whole lag was).
    pub fn active_throughout(&self, from: usize, to: usize) -> bool {
        if from > to {
            return true;
        }
        if to >= self.len {
            return false;
        }
        (from / 64..=to / 64).all(|i| {
            let lo = if i == from / 64 { from % 64 } else { 0 };
            let hi = if i == to / 64 { to % 64 } else { 63 };
            let mask = (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
            self.bits[i] & mask == mask
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn active_throughout_is_every_step_active() {
        let timing = Timing {
            kind: AttackKind::Periodic,
            semantics: AttackSemantics::PaperListing,
            attack_time: 3.0,
            period: 7.0,
            end: 0.0,
            h: 1.0,
        };
        let s = Schedule::build(timing, 200);
        for from in 0..=202 {
            for to in from..=202 {
                let naive = (from..=to).all(|k| s.active(k));
                assert_eq!(s.active_throughout(from, to), naive, "{from}..={to}");
            }
        }
        assert!(s.active_throughout(5, 4));
    }

    fn timing(kind: AttackKind, semantics: AttackSemantics) -> Timing {
        Timing {
            kind,
            semantics,
            attack_time: 10.0,
            period: 1.5,
            end: 12.0,
            h: 0.1,
        }
    }

    #[test]
    fn first_active_is_the_first_set_step() {
        for kind in [
            AttackKind::Permanent,
            AttackKind::Periodic,
            AttackKind::Window,
            AttackKind::None,
        ] {
            for start in [0.0, 6.3, 6.4, 10.0, 99.9, 100.0] {
                let mut t = timing(kind, AttackSemantics::AuthorsFmu);
                t.attack_time = start;
                t.end = start + 2.0;
                let s = Schedule::build(t, 1000);
                let naive = (0..s.len()).find(|&k| s.active(k));
                assert_eq!(s.first_active(), naive, "{kind:?} from {start}");
            }
        }
    }

    fn runs(s: &Schedule) -> Vec<(usize, usize)> {
        let mut out = vec![];
        let mut k = 0;
        while k < s.len() {
            if s.active(k) {
                let start = k;
                while k < s.len() && s.active(k) {
                    k += 1;
                }
                out.push((start, k - 1));
            } else {
                k += 1;
            }
        }
        out
    }

    #[test]
    fn authors_permanent_starts_one_step_late() {
        // 100 additions of 0.1 give 9.99999999999998 < 10: first active at step 101 (model.md).
        let s = Schedule::build(
            timing(AttackKind::Permanent, AttackSemantics::AuthorsFmu),
            1000,
        );
        assert_eq!(s.first_active(), Some(101));
        assert_eq!(s.active_steps(), 900);
    }

    #[test]
    fn listing_permanent_starts_on_the_grid() {
        let s = Schedule::build(
            timing(AttackKind::Permanent, AttackSemantics::PaperListing),
            1000,
        );
        assert_eq!(s.first_active(), Some(100));
        assert_eq!(s.active_steps(), 901);
    }

    #[test]
    fn listing_periodic_is_on_for_p_plus_one_steps() {
        let s = Schedule::build(
            timing(AttackKind::Periodic, AttackSemantics::PaperListing),
            200,
        );
        assert_eq!(runs(&s)[..3], [(100, 115), (130, 145), (160, 175)]);
    }

    #[test]
    fn authors_periodic_matches_the_fmu() {
        let s = Schedule::build(
            timing(AttackKind::Periodic, AttackSemantics::AuthorsFmu),
            1000,
        );
        let r = runs(&s);
        assert_eq!(r[0].0, 101);
        // 15 steps on, 15 off, with the accumulated-time jitter of the FMU.
        for w in r.windows(2) {
            let on = w[0].1 - w[0].0 + 1;
            let period = w[1].0 - w[0].0;
            assert!((14..=16).contains(&on), "{r:?}");
            assert!((29..=31).contains(&period), "{r:?}");
        }
    }

    #[test]
    fn a_period_longer_than_the_run_stays_on() {
        let mut t = timing(AttackKind::Periodic, AttackSemantics::PaperListing);
        t.period = 1e300;
        let s = Schedule::build(t, 1000);
        assert_eq!(s.first_active(), Some(100));
        assert_eq!(s.active_steps(), 901);
    }

    #[test]
    fn names_round_trip_through_display_fromstr_and_serde() {
        for k in AttackKind::ALL {
            assert_eq!(k.to_string().parse::<AttackKind>(), Ok(k));
            assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{k}\""));
        }
        for s in AttackSemantics::ALL {
            assert_eq!(s.to_string().parse::<AttackSemantics>(), Ok(s));
            assert_eq!(serde_json::to_string(&s).unwrap(), format!("\"{s}\""));
        }
        use crate::model::{Integrator, Master, Precision};
        for m in Master::ALL {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{m}\""));
            assert_eq!(m.to_string().parse::<Master>(), Ok(m));
        }
        for i in Integrator::ALL {
            assert_eq!(serde_json::to_string(&i).unwrap(), format!("\"{i}\""));
        }
        for p in Precision::ALL {
            assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{p}\""));
        }
        let e = "sometimes".parse::<AttackKind>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "`sometimes` is not one of permanent, periodic, window, none"
        );
    }

    #[test]
    fn window_and_none() {
        let s = Schedule::build(
            timing(AttackKind::Window, AttackSemantics::AuthorsFmu),
            1000,
        );
        assert_eq!(runs(&s), vec![(100, 120)]);
        let s = Schedule::build(timing(AttackKind::None, AttackSemantics::AuthorsFmu), 1000);
        assert_eq!(s.first_active(), None);
    }
}
