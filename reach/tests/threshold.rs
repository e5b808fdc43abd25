//! Both sides of every certified threshold of the paper's 12 cells, checked by
//! simulation: the run at `unsafe` violates the property (negative robustness),
//! runs on a grid below `safe` do not (positive robustness).

use platoon_model::property::{resolve, AtomTrace};
use platoon_model::{Model, Param, ParamId};
use platoon_reach::threshold::{threshold, ThresholdOptions, ThresholdOutcome};
use std::path::PathBuf;

fn robustness(m: &Model, v: f64) -> f64 {
    let mut c = m.clone();
    c.set_param(ParamId::AttackValue(0), Param::Point(v));
    let (trace, _) = platoon_sim::record(&c, false).unwrap();
    let p = resolve("no-collision", &c).unwrap();
    let n = c.layout.outputs();
    let rows: Vec<&[f64]> = (0..trace.rows()).map(|r| &trace.row(r)[1..1 + n]).collect();
    let t = AtomTrace::from_outputs(&p, &c, rows.iter().copied());
    let e = p.evaluate(&t);
    assert_eq!(
        e.satisfied,
        e.robustness > 0.0,
        "robustness sign agrees with the verdict at {v}"
    );
    e.robustness
}

#[test]
fn paper_thresholds_hold_on_both_sides() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/paper");
    let mut certified = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if name == "nominal" {
            continue;
        }
        let m = platoon_model::load(&name, &std::fs::read_to_string(&path).unwrap(), &[]).unwrap();
        let p = resolve("no-collision", &m).unwrap();
        let r = threshold(&m, &p, 0, &ThresholdOptions::default()).unwrap();
        let sign = if name.contains("minus") { -1.0 } else { 1.0 };
        match r.outcome {
            ThresholdOutcome::Certified => {
                certified += 1;
                let (safe, unsafe_) = (r.safe.unwrap(), r.unsafe_.unwrap());
                assert!(
                    unsafe_ - safe <= 1e-3 * (1.0 + 1e-9) && unsafe_ > safe,
                    "{name}: [{safe}, {unsafe_}]"
                );
                assert!(
                    robustness(&m, sign * unsafe_) < 0.0,
                    "{name}: no violation at unsafe = {unsafe_}"
                );
                for i in 0..=40 {
                    let v = safe * i as f64 / 40.0;
                    assert!(
                        robustness(&m, sign * v) > 0.0,
                        "{name}: violation at {v} below safe = {safe}"
                    );
                }
                let c = r.counterexample.as_ref().unwrap();
                assert!(
                    c.after_attack.unwrap() > 0.0 && c.vehicles.is_some(),
                    "{name}"
                );
            }
            ThresholdOutcome::NoViolation => {
                for i in 0..=40 {
                    let v = r.max * i as f64 / 40.0;
                    assert!(
                        robustness(&m, sign * v) > 0.0,
                        "{name}: violation at {v}, proved safe up to {}",
                        r.max
                    );
                }
            }
            o => panic!("{name}: {o:?} {:?}", r.reason),
        }
    }
    assert_eq!(
        certified, 8,
        "8 of the 12 cells collide within the default maxima"
    );
}

#[test]
fn a_nominal_collision_is_reported_as_such() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/paper");
    let text = std::fs::read_to_string(dir.join("speed-plus-permanent.toml")).unwrap();
    // Cars start 2 m apart, closing at 5 m/s: they touch before any attack.
    let m = platoon_model::load(
        "x",
        &text,
        &[
            ("car1.x0".into(), "34".into()),
            ("car1.v0".into(), "15".into()),
        ],
    )
    .unwrap();
    let p = resolve("no-collision", &m).unwrap();
    let r = threshold(&m, &p, 0, &ThresholdOptions::default()).unwrap();
    assert_eq!(r.outcome, ThresholdOutcome::ViolatedWithoutAttack);
    assert_eq!(r.unsafe_, Some(0.0));
}

#[test]
fn an_each_step_attacker_is_at_least_as_strong_as_a_constant_one() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/paper");
    let text = std::fs::read_to_string(dir.join("acceleration-minus-permanent.toml")).unwrap();
    let constant = platoon_model::load("c", &text, &[]).unwrap();
    let each = platoon_model::load(
        "e",
        &text,
        &[("attack1.value".into(), "{ each_step = [-1, 0] }".into())],
    )
    .unwrap();
    let p = resolve("no-collision", &constant).unwrap();
    let rc = threshold(&constant, &p, 0, &ThresholdOptions::default()).unwrap();
    let re = threshold(&each, &p, 0, &ThresholdOptions::default()).unwrap();
    assert_eq!(
        (rc.outcome, re.outcome),
        (ThresholdOutcome::Certified, ThresholdOutcome::Certified)
    );
    assert!(re.each_step && !rc.each_step);
    // Constant sequences are among the each-step attacker's choices.
    assert!(
        re.safe.unwrap() <= rc.unsafe_.unwrap(),
        "{:?} vs {:?}",
        re.safe,
        rc.unsafe_
    );
    // Here it is strictly stronger: varying the value crashes earlier (8.699 < 8.858 m/s^2).
    assert!(re.unsafe_.unwrap() < rc.safe.unwrap() - 0.1);
    // Its counterexample is a sequence within the unsafe bound that really collides.
    let c = re.counterexample.as_ref().unwrap();
    let (name, values) = &c.each_step[0];
    assert_eq!(name, "attack1");
    let u = re.unsafe_.unwrap();
    assert!(values.iter().all(|&(_, v)| (-u..=0.0).contains(&v)));
    let s = platoon_sim::summarize(&c.model, false).unwrap();
    assert!(s.collision.is_some());
    // Below the safe bound, random sequences do not collide.
    let safe = re.safe.unwrap();
    let mut seed = 12345u64;
    for _ in 0..20 {
        let mut m = each.clone();
        let seq: Vec<f64> = (0..=m.steps)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                -safe * ((seed >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect();
        m.attacks[0].value = platoon_model::AttackValue::Sequence(std::sync::Arc::new(seq));
        assert!(platoon_sim::summarize(&m, false)
            .unwrap()
            .collision
            .is_none());
    }
}

#[test]
fn thresholds_hold_over_the_rest_of_the_box() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/paper");
    let text = std::fs::read_to_string(dir.join("acceleration-plus-permanent.toml")).unwrap();
    let sets = vec![
        ("car1.x0".to_string(), "[24, 26]".to_string()),
        ("attack1.attack_time".to_string(), "[10, 10.5]".to_string()),
    ];
    let m = platoon_model::load("box", &text, &sets).unwrap();
    let p = resolve("no-collision", &m).unwrap();
    let r = threshold(&m, &p, 0, &ThresholdOptions::default()).unwrap();
    assert_eq!(r.outcome, ThresholdOutcome::Certified, "{:?}", r.reason);
    assert_eq!(r.over.len(), 2);
    // One affine pass per attack start (6 grid times), each proving its whole sub-box.
    assert!(r.reach_passes >= 6);
    let c = r.counterexample.as_ref().unwrap();
    let x0 = c.point.iter().find(|p| p.0 == "car1.x0").unwrap().1;
    assert!((24.0..=26.0).contains(&x0));
    assert!(platoon_sim::summarize(&c.model, false)
        .unwrap()
        .collision
        .is_some());
    // Points of the box below `safe` do not collide.
    let safe = r.safe.unwrap();
    for (x0, start, v) in [
        (24.0, 10.0, safe),
        (26.0, 10.5, safe),
        (25.0, 10.2, safe / 2.0),
    ] {
        let pm = platoon_model::load(
            "pt",
            &text,
            &[
                ("car1.x0".into(), format!("{x0}")),
                ("attack1.attack_time".into(), format!("{start}")),
                ("attack1.value".into(), format!("{v}")),
            ],
        )
        .unwrap();
        assert!(platoon_sim::summarize(&pm, false)
            .unwrap()
            .collision
            .is_none());
    }
}

/// A lag refuted at one step: the attack-free platoon decides whether that
/// is "REFUTED without attack" (here car3 starts inside car2) or a bracket
/// from 0.
#[test]
fn a_lag_refuted_at_one_step_checks_the_attack_free_platoon() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../specs/attacks/delay-position.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let m = platoon_model::load("lag", &text, &[("car3.x0".into(), "12".into())]).unwrap();
    let p = resolve("no-collision", &m).unwrap();
    let opts = ThresholdOptions::default().max(Some(1.0));
    let r = platoon_reach::duration::counted_threshold(&m, &p, 0, &opts).unwrap();
    assert_eq!(r.outcome, ThresholdOutcome::ViolatedWithoutAttack);
    assert_eq!((r.safe, r.unsafe_), (None, Some(0.1)));
    assert_eq!(r.reach_passes, 2, "one step, then without the attack");
    let c = r.counterexample.expect("the attack-free counterexample");
    assert_eq!(
        c.model.attacks[0].timing.kind,
        platoon_model::AttackKind::None
    );
    assert!(r.attack.starts_with("attack1's delay (s)"), "{}", r.attack);
}
