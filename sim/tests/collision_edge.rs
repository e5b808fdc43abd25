//! A collision is gap <= 0 (model.md, "Collisions"): bumper contact, a gap of
//! exactly 0, is a collision, and so is a headway of exactly 0 for the authors'
//! metric. These scenarios start with the gap (or headway) exactly 0.0, after
//! which the leader, faster, opens it: only `<=` reports them.

use platoon_model::Model;
use platoon_sim::summarize;

/// The leader at 40 m (length 4) doing 10 m/s, one follower at `x0` doing 5 m/s.
fn touching(x0: f64) -> Model {
    let text = format!(
        "h = 0.1\nT = 20\n[leader]\nx0 = 40.0\nv0 = 10.0\nlength = 4.0\n\
         [gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n[[car]]\nx0 = {x0:?}\nv0 = 5.0\n"
    );
    platoon_model::load("touching.toml", &text, &[]).unwrap()
}

#[test]
fn a_gap_of_exactly_zero_is_a_collision() {
    let m = touching(36.0);
    let s = summarize(&m, false).unwrap();
    let c = s.collision.expect("gap 0.0 at step 0 is bumper contact");
    assert_eq!((c.step, c.front, c.rear), (0, 0, 1));
    assert_eq!(c.gap, 0.0);
    assert_eq!(s.min_gaps[0].gap, 0.0);
    // The gap opens at once: it is never negative, so `< 0` would find nothing.
    assert!(s.authors_accident.is_none());
}

#[test]
fn a_headway_of_exactly_zero_is_an_authors_accident() {
    let s = summarize(&touching(40.0), false).unwrap();
    let a = s.authors_accident.expect("x_prec - x = 0.0 at step 0");
    assert_eq!((a.step, a.gap), (0, 0.0));
    assert_eq!(s.collision.map(|c| c.step), Some(0));
}

#[test]
fn a_gap_just_above_zero_is_not() {
    let s = summarize(&touching(36.0f64.next_down()), false).unwrap();
    assert!(s.collision.is_none(), "{:?}", s.collision);
    assert!(s.min_gaps[0].gap > 0.0);
}
