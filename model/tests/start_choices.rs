//! An uncertain attack start means every real start in its range: the
//! representatives of `Timing::start_representatives` must meet the schedule
//! of every start `t` in `[lo, hi]`, typed decimals and the doubles next to
//! grid points included, for every automaton.

use platoon_model::{AttackKind, AttackSemantics, Schedule, Timing};
use proptest::prelude::*;
use std::collections::HashSet;

fn timing(kind: AttackKind, semantics: AttackSemantics, h: f64, period: f64) -> Timing {
    Timing {
        kind,
        semantics,
        attack_time: 0.0,
        period,
        end: 1e9,
        h,
    }
}

fn schedule(t: Timing, start: f64, steps: usize) -> Schedule {
    Schedule::build(
        Timing {
            attack_time: start,
            ..t
        },
        steps,
    )
}

/// The schedules of the representatives, checked to be distinct and inside the range.
fn represented(t: Timing, lo: f64, hi: f64, steps: usize) -> HashSet<Schedule> {
    let reps = t
        .start_representatives(lo, hi, steps, 1_000_000)
        .expect("few enough");
    let set: HashSet<Schedule> = reps.iter().map(|&s| schedule(t, s, steps)).collect();
    assert_eq!(
        set.len(),
        reps.len(),
        "representatives with equal schedules"
    );
    for &s in &reps {
        assert!(
            lo <= s && s <= hi,
            "representative {s} outside [{lo}, {hi}]"
        );
    }
    set
}

/// Starts worth trying in `[lo, hi]`: the ends, grid points and their neighbouring doubles.
fn probes(lo: f64, hi: f64, h: f64) -> Vec<f64> {
    let mut v = vec![lo, hi, lo.next_up(), hi.next_down()];
    let (a, b) = ((lo / h).floor() as i64, (hi / h).ceil() as i64);
    for k in a..=b {
        let g = k as f64 * h;
        let mut x = g;
        let mut y = g;
        for _ in 0..4 {
            v.extend([x, y]);
            x = x.next_up();
            y = y.next_down();
        }
        // The decimal a user types for that grid point, and the FMU clock's value there.
        v.push(format!("{:.6}", g).parse().unwrap());
        v.push((0..k.max(0)).fold(0.0, |tau, _| tau + h));
    }
    v.retain(|&t| lo <= t && t <= hi);
    v
}

const KINDS: [(AttackKind, AttackSemantics); 6] = [
    (AttackKind::Permanent, AttackSemantics::AuthorsFmu),
    (AttackKind::Periodic, AttackSemantics::AuthorsFmu),
    (AttackKind::Permanent, AttackSemantics::PaperListing),
    (AttackKind::Periodic, AttackSemantics::PaperListing),
    (AttackKind::Window, AttackSemantics::AuthorsFmu),
    (AttackKind::None, AttackSemantics::AuthorsFmu),
];

#[test]
fn the_issue_start_18_9_is_its_own_schedule() {
    // The authors' clock reaches 18.9 at step 189; the grid value 189 * 0.1 is
    // 18.900000000000002 and first active one step later. An enumeration of
    // grid values k h (the old one) misses the typed start's schedule.
    let t = timing(AttackKind::Permanent, AttackSemantics::AuthorsFmu, 0.1, 1.5);
    assert_eq!(schedule(t, 18.9, 274).first_active(), Some(189));
    assert_eq!(schedule(t, 189.0 * 0.1, 274).first_active(), Some(190));
    let set = represented(t, 18.9, 19.0, 274);
    assert!(set.contains(&schedule(t, 18.9, 274)));
    assert!(set.contains(&schedule(t, 19.0, 274)));
}

#[test]
fn typed_decimal_starts_are_all_met() {
    for (kind, sem) in KINDS {
        for h in [0.5, 0.25, 0.1, 0.05] {
            for period in [1.5, 3.0 * h, 0.7] {
                let t = timing(kind, sem, h, period.max(h));
                let steps = (40.0 / h) as usize;
                for (lo, hi) in [
                    (0.0, 0.0),
                    (0.0, 2.0),
                    (18.9, 19.5),
                    (10.0, 10.0),
                    (3.3, 7.7),
                ] {
                    let set = represented(t, lo, hi, steps);
                    for s in probes(lo, hi, h) {
                        assert!(
                            set.contains(&schedule(t, s, steps)),
                            "{kind:?} {sem:?} h = {h} period = {period}: start {s:e} in [{lo}, {hi}] not met"
                        );
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn every_start_in_the_range_is_met(
        which in 0usize..6,
        h in prop_oneof![Just(0.5), Just(0.25), Just(0.1), Just(0.05), Just(0.2)],
        period_steps in 1usize..20,
        period_jitter in prop_oneof![Just(0.0), Just(0.37)],
        lo in 0.0f64..20.0,
        width in prop_oneof![Just(0.0), 0.0f64..0.5, 0.0f64..6.0],
        us in proptest::collection::vec(0.0f64..1.0, 24),
    ) {
        let (kind, sem) = KINDS[which];
        let period = (period_steps as f64 + period_jitter) * h;
        let t = timing(kind, sem, h, period);
        let hi = lo + width;
        let steps = ((hi + 15.0) / h) as usize;
        let set = represented(t, lo, hi, steps);
        let mut starts: Vec<f64> = us.iter().map(|u| lo + u * width).collect();
        starts.extend(probes(lo, hi, h));
        for s in starts.into_iter().filter(|s| (lo..=hi).contains(s)) {
            prop_assert!(
                set.contains(&schedule(t, s, steps)),
                "{:?} {:?} h = {} period = {}: start {:e} in [{}, {}] not met", kind, sem, h, period, s, lo, hi
            );
        }
    }
}
