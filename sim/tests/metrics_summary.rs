//! `summarize`'s fields at their edges: stopping at a collision (early, or at the
//! last step), the broken verdict, ties of the minimum gap, a spacing error equal
//! to the tolerance. Each expected value follows from the scenario by hand.

use platoon_model::Model;
use platoon_sim::summarize;

fn load(text: &str) -> Model {
    platoon_model::load("t.toml", text, &[]).unwrap()
}

/// Leader and one follower both at 10 m/s, no leader acceleration, the follower
/// exactly at its target spacing: every x advances by exactly 1.0 per step, so the
/// gap is 15.0 and the spacing error 0.0 at every step (the CACC commands 0).
fn steady(t: f64) -> Model {
    load(&format!(
        "h = 0.1\nT = {t}\n[leader]\nx0 = 40.0\nv0 = 10.0\nlength = 4.0\n\
         profile = {{ kind = \"sine\", amplitude = 0.0, frequency = 0.05, phase = 0.0, offset = 0.0 }}\n\
         [gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n[[car]]\nx0 = 21.0\nv0 = 10.0\n"
    ))
}

/// The paper cell acceleration -9 m/s^2 permanent: first contact at step 187 (18.7 s).
fn colliding(t: f64) -> Model {
    let text = include_str!("../../specs/paper/acceleration-minus-permanent.toml");
    platoon_model::load("c.toml", text, &[("T".into(), format!("{t}"))]).unwrap()
}

#[test]
fn a_steady_platoon_is_exactly_steady() {
    let m = steady(10.0);
    let s = summarize(&m, true).unwrap();
    assert_eq!(s.min_gaps[0].gap, 15.0);
    // Every step ties: the minimum is the first one.
    assert_eq!(s.min_gaps[0].time, 0.0);
    assert_eq!(s.final_spacing, vec![0.0]);
    assert!(s.collision.is_none());
    // stop_at_collision without a collision runs to the end.
    assert_eq!(s.last_step, m.steps);
    assert!(!s.stopped_at_collision);
    assert_eq!((s.broken, s.broken_cars.len()), (Some(false), 0));
}

/// A spacing error equal to the tolerance is inside it (broken means strictly outside).
#[test]
fn an_error_at_the_tolerance_is_not_broken() {
    let mut m = steady(10.0);
    m.broken.tolerance = 0.0;
    let s = summarize(&m, false).unwrap();
    assert_eq!(s.broken, Some(false));
    assert!(s.broken_cars.is_empty());
}

#[test]
fn stopping_at_a_collision() {
    // Stopped early: the run ends at the contact, the final window is never reached.
    let s = summarize(&colliding(100.0), true).unwrap();
    assert_eq!(s.collision.as_ref().map(|c| c.step), Some(187));
    assert_eq!(s.last_step, 187);
    assert!(s.stopped_at_collision);
    assert_eq!(s.broken, None);
    // Not asked to stop: the run goes on to the horizon.
    let m = colliding(100.0);
    let s = summarize(&m, false).unwrap();
    assert_eq!(s.last_step, m.steps);
    assert!(!s.stopped_at_collision);
    assert!(s.broken.is_some());
    // The contact at the very last step: nothing was cut short.
    let m = colliding(18.7);
    assert_eq!(m.steps, 187);
    let s = summarize(&m, true).unwrap();
    assert_eq!(s.collision.map(|c| c.step), Some(187));
    assert!(!s.stopped_at_collision);
}

/// The broken verdict: the speed -8 m/s cell leaves car 1 off its spacing.
#[test]
fn broken_is_some_true_with_the_cars() {
    let text = include_str!("../../specs/paper/speed-minus-permanent.toml");
    let s = summarize(&load(text), false).unwrap();
    assert_eq!(s.broken, Some(true));
    assert_eq!(s.broken_cars, vec![1]);
}
