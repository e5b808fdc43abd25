//! The attack schedules against a test-only implementation of model.md's
//! activation formulas ("Attack automata"), written from that text and not from
//! `model::attack`: the simulator and the reach engine share one `Schedule`, so
//! only an independent oracle can see a schedule bug.
//!
//! Grid: step sizes 0.5, 0.25, 0.1, 0.05; attack times 0, on the grid, off the
//! grid and typed decimals (18.9, 10.05); periods that do and do not divide.

use platoon_model::attack::{AttackKind, AttackSemantics, Schedule, Timing};
use platoon_testkit::exact::{q, Q};

const HS: [f64; 4] = [0.5, 0.25, 0.1, 0.05];
const TIMES: [f64; 8] = [0.0, 10.0, 18.9, 10.05, 0.3, 3.7, 13.3, 12.0];
/// Periods (all exact in float32: model.md's FMU counter is a float32, and the
/// text leaves the period's own type open, so only these are unambiguous).
const PERIODS: [f64; 5] = [1.5, 0.75, 2.0, 1.25, 3.375];
const STEPS: usize = 600;

/// The step nearest to time `t`, from the exact values of `t` and `h` (model.md's
/// `round(t/h)`), or None within 1e-9 of a tie: model.md says `round`, the listing
/// is Python (ties to even) and our `grid` rounds ties away, so ties are not tested.
fn nearest_step(t: f64, h: f64) -> Option<u64> {
    let x = q(t) / q(h);
    let n = (x.clone() + Q::new(1.into(), 2.into())).floor();
    let frac = x.clone() - x.floor();
    let half = Q::new(1.into(), 2.into());
    let dist = if frac > half {
        frac - half
    } else {
        half - frac
    };
    if dist < q(1e-9) {
        return None;
    }
    Some(n.to_integer().try_into().expect("small step number"))
}

/// Paper listing, permanent: active for k >= s.
fn listing_permanent(s: u64, k: u64) -> bool {
    k >= s
}

/// Paper listing, periodic, in closed form: the even counter c makes the "on"
/// phases [s + cP, s + (c+1)P] for c = 0, 2, 4, ...: P + 1 steps on, P - 1 off.
fn listing_periodic(s: u64, p: u64, k: u64) -> bool {
    if k < s {
        return false;
    }
    if p <= 1 {
        return true;
    }
    (k - s) % (2 * p) <= p
}

/// The FMU's internal time before each step: 0.0, then repeated additions of h.
fn taus(h: f64, n: usize) -> Vec<f64> {
    let mut t = Vec::with_capacity(n);
    let mut tau = 0.0f64;
    for _ in 0..n {
        t.push(tau);
        tau += h;
    }
    t
}

/// Authors' FMU, periodic: inactive iff tau < attack_time + i*period; when
/// active, after tau += h, i += 2 if tau >= attack_time + (i+1)*period.
fn fmu_periodic(at: f64, period: f64, h: f64, n: usize) -> Vec<bool> {
    let mut i = 0.0f32;
    let mut out = Vec::with_capacity(n);
    for tau in taus(h, n) {
        // model.md: "inactive iff tau < attack_time + i*period".
        let inactive = tau < at + f64::from(i) * period;
        let on = !inactive;
        if on && tau + h >= at + f64::from(i + 1.0) * period {
            i += 2.0;
        }
        out.push(on);
    }
    out
}

/// model.md's activation of every step 0..=STEPS, or None where a tie makes it ambiguous.
fn oracle(t: &Timing) -> Option<Vec<bool>> {
    let n = STEPS + 1;
    let ks = 0..n as u64;
    Some(match (t.kind, t.semantics) {
        (AttackKind::None, _) => vec![false; n],
        (AttackKind::Window, _) => {
            let (s, e) = (nearest_step(t.attack_time, t.h)?, nearest_step(t.end, t.h)?);
            ks.map(|k| s <= k && k <= e).collect()
        }
        (AttackKind::Permanent, AttackSemantics::PaperListing) => {
            let s = nearest_step(t.attack_time, t.h)?;
            ks.map(|k| listing_permanent(s, k)).collect()
        }
        (AttackKind::Periodic, AttackSemantics::PaperListing) => {
            let s = nearest_step(t.attack_time, t.h)?;
            let p = nearest_step(t.period, t.h)?;
            ks.map(|k| listing_periodic(s, p, k)).collect()
        }
        (AttackKind::Permanent, AttackSemantics::AuthorsFmu) => taus(t.h, n)
            .into_iter()
            .map(|tau| tau >= t.attack_time)
            .collect(),
        (AttackKind::Periodic, AttackSemantics::AuthorsFmu) => {
            assert_eq!(f64::from(t.period as f32), t.period, "period exact in f32");
            fmu_periodic(t.attack_time, t.period, t.h, n)
        }
    })
}

fn timing(kind: AttackKind, semantics: AttackSemantics, h: f64, at: f64, period: f64) -> Timing {
    Timing {
        kind,
        semantics,
        attack_time: at,
        period,
        end: at + 2.0 * period,
        h,
    }
}

/// Every (h, attack_time, period) of the grid for one kind and semantics, compared
/// step by step; returns how many cases were compared (ties skipped).
fn compare_all(kind: AttackKind, semantics: AttackSemantics) -> usize {
    let mut compared = 0;
    for h in HS {
        for at in TIMES {
            for period in PERIODS {
                let t = timing(kind, semantics, h, at, period);
                let Some(want) = oracle(&t) else { continue };
                let got = Schedule::build(t, STEPS);
                for (k, &w) in want.iter().enumerate() {
                    assert_eq!(got.active(k), w, "{t:?}: step {k}");
                }
                compared += 1;
            }
        }
    }
    compared
}

#[test]
fn listing_permanent_matches_model_md() {
    let n = compare_all(AttackKind::Permanent, AttackSemantics::PaperListing);
    assert!(n >= 150, "{n} cases");
}

#[test]
fn listing_periodic_matches_model_md() {
    let n = compare_all(AttackKind::Periodic, AttackSemantics::PaperListing);
    assert!(n >= 100, "{n} cases");
}

#[test]
fn fmu_permanent_matches_model_md() {
    let n = compare_all(AttackKind::Permanent, AttackSemantics::AuthorsFmu);
    assert_eq!(n, HS.len() * TIMES.len() * PERIODS.len());
}

#[test]
fn fmu_periodic_matches_model_md() {
    let n = compare_all(AttackKind::Periodic, AttackSemantics::AuthorsFmu);
    assert_eq!(n, HS.len() * TIMES.len() * PERIODS.len());
}

#[test]
fn windows_match_model_md() {
    for semantics in [AttackSemantics::PaperListing, AttackSemantics::AuthorsFmu] {
        let n = compare_all(AttackKind::Window, semantics);
        assert!(n >= 100, "{n} cases");
        assert_eq!(compare_all(AttackKind::None, semantics), 160);
    }
}

/// The cases the named mutations change, pinned to model.md's numbers.
#[test]
fn edges_of_the_formulas() {
    let fmu = AttackSemantics::AuthorsFmu;
    // tau == attack_time exactly (h = 0.5: 20 exact additions reach 10.0): `>=` is on at step 20.
    let s = Schedule::build(timing(AttackKind::Permanent, fmu, 0.5, 10.0, 1.5), 100);
    assert_eq!(s.first_active(), Some(20));
    // attack_time 0: active from step 0 (tau = 0.0 >= 0).
    let s = Schedule::build(timing(AttackKind::Permanent, fmu, 0.1, 0.0, 1.5), 100);
    assert_eq!(s.first_active(), Some(0));
    // model.md: h = 0.1, attack_time = 10 is first active at step 101.
    let s = Schedule::build(timing(AttackKind::Permanent, fmu, 0.1, 10.0, 1.5), 200);
    assert_eq!(s.first_active(), Some(101));
    // Periodic off-switch: with h = 0.5, tau reaches 11.5 = 10 + 1.5 exactly after
    // step 22, so steps 20..=22 are on and 23 is off (`>` would keep 23 on).
    let s = Schedule::build(timing(AttackKind::Periodic, fmu, 0.5, 10.0, 1.5), 40);
    let on: Vec<usize> = (0..=40).filter(|&k| s.active(k)).collect();
    assert_eq!(on, [20, 21, 22, 26, 27, 28, 32, 33, 34, 38, 39, 40]);
    // Listing: 18.9 s at h = 0.25 is step 75.6, i.e. 76 (not 75: rounding, not floor).
    let lst = AttackSemantics::PaperListing;
    let s = Schedule::build(timing(AttackKind::Permanent, lst, 0.25, 18.9, 1.5), 100);
    assert_eq!(s.first_active(), Some(76));
    // 10.05 / 0.05 and 18.9 / 0.05 are 201 and 377.99999999999994 in f64: steps 201, 378.
    let s = Schedule::build(timing(AttackKind::Permanent, lst, 0.05, 10.05, 1.5), 400);
    assert_eq!(s.first_active(), Some(201));
    let s = Schedule::build(timing(AttackKind::Permanent, lst, 0.05, 18.9, 1.5), 400);
    assert_eq!(s.first_active(), Some(378));
}

#[test]
fn the_oracle_itself() {
    // 18.9 / 0.1 is 188.99999999999997 in f64; the exact quotient of the two f64s is near 189.
    assert_eq!(nearest_step(18.9, 0.1), Some(189));
    assert_eq!(nearest_step(18.9, 0.25), Some(76));
    assert_eq!(nearest_step(0.75, 0.5), None);
    assert_eq!(nearest_step(10.05, 0.1), None);
    // P = 3: on for steps s..=s+3, off for s+4, s+5, on again at s+6.
    let on: Vec<u64> = (0..14).filter(|&k| listing_periodic(2, 3, k)).collect();
    assert_eq!(on, [2, 3, 4, 5, 8, 9, 10, 11]);
    assert_eq!(taus(0.1, 101)[100], 9.99999999999998);
}
