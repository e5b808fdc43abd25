//! Soundness, by property-based testing: random scenarios and boxes, random
//! points inside them. The simulated trajectory lies inside the enclosure at
//! every step, for both domains; no point inside a PROVED box collides; every
//! REFUTED counterexample collides when replayed.
//!
//! `PLATOON_SOUNDNESS_CASES` raises the number of cases (the nightly-style
//! ignored test runs 20 000).

use platoon_model::{AttackValue, Model, Param, ParamId};
use platoon_reach::engine::shape_table;
use platoon_reach::verify::{verify, DomainKind, Outcome, VerifyOptions};
use platoon_reach::{AffineReach, Algorithm, IntervalReach, RunOptions};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::sync::Arc;

/// Connections an attack may sit on, by follower count (always exist in the authors' wiring).
fn connections(n: usize) -> Vec<(String, f64)> {
    let mut v = vec![
        ("leader.v -> cacc1.v_leader".to_string(), 10.0),
        ("leader.x -> cacc1.x_prec".to_string(), 30.0),
        ("leader.a -> cacc1.acc_leader".to_string(), 3.0),
        ("cacc1.accdes -> car1.accel".to_string(), 3.0),
    ];
    if n >= 2 {
        v.push(("cacc1.accdes -> cacc2.acc_prec".to_string(), 5.0));
        v.push(("car1.x -> cacc2.x_prec".to_string(), 30.0));
        v.push(("car1.v -> cacc2.v_prec".to_string(), 10.0));
    }
    v
}

#[derive(Debug, Clone)]
struct Case {
    text: String,
    /// Uniform numbers in [0, 1] to pick sample points.
    picks: Vec<f64>,
}

fn scenario() -> impl Strategy<Value = Case> {
    scenario_of(1..=4)
}

fn scenario_of(followers: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Case> {
    (
        followers,
        prop_oneof![Just(0.1), Just(0.05), Just(0.2)],
        20usize..=160,
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        (0.0f64..2.0, -0.2f64..0.2, 5.0f64..20.0),
        (0.2f64..0.8, 1.0f64..1.6, 0.1f64..0.6, 5.0f64..20.0),
        proptest::option::of((-9.0f64..-2.0, 1.0f64..5.0)),
        proptest::collection::vec((8.0f64..25.0, 0.0f64..20.0), 20),
        (0usize..8, 0usize..4, any::<bool>(), 0.0f64..1.0, -1.0f64..1.0, 0.0f64..1.0, 0u8..7),
        proptest::collection::vec(0.0f64..1.0, 64),
    )
        .prop_map(|(n, h, steps, sync, zoh, f32, leader, gains, limits, cars, attack, picks)| {
            let mut t = format!(
                "h = {h}\nT = {}\nmaster = \"{}\"\nintegrator = \"{}\"\nprecision = \"{}\"\n",
                steps as f64 * h,
                if sync { "synchronous" } else { "jacobi" },
                if zoh { "zoh" } else { "euler" },
                if f32 { "f32-cacc" } else { "f64" }
            );
            let (amp, off, lv0) = leader;
            // Some uncertainty in the initial state and the profile, driven by the attack draw.
            let (choice, kind, each, start, sign, width, unc) = attack;
            let lv0s = if unc == 1 { format!("[{}, {}]", lv0, lv0 + 1.0) } else { format!("{lv0}") };
            let amps = if unc == 2 { format!("[{}, {}]", amp * 0.5, amp) } else { format!("{amp}") };
            let off = if unc == 4 { format!("[{}, {}]", off - 0.1, off) } else { format!("{off}") };
            t += &format!(
                "[leader]\nx0 = 60.0\nv0 = {lv0s}\nprofile = {{ kind = \"sine\", amplitude = {amps}, frequency = 0.05, offset = {off} }}\n"
            );
            let (c1, xi, wn, d) = gains;
            t += &format!("[gains]\nC1 = {c1}\nxi = {xi}\nwn = {wn}\nd = {d}\n");
            if let Some((lo, hi)) = limits {
                t += &format!("[limits]\naccel_min = {lo}\naccel_max = {hi}\n");
            }
            let mut x = 60.0;
            for (i, (gap, v0)) in cars.iter().take(n).enumerate() {
                x -= gap + 4.0;
                let xs = if unc == 3 && i == 0 { format!("[{}, {}]", x - 1.0, x) } else { format!("{x}") };
                let vs = if unc == 6 && i == n - 1 { format!("[{v0}, {}]", v0 + 0.5) } else { format!("{v0}") };
                t += &format!("[[car]]\nx0 = {xs}\nv0 = {vs}\n");
            }
            let conns = connections(n);
            if choice < conns.len() {
                let (on, scale) = &conns[choice];
                let kinds = ["permanent", "periodic", "window", "permanent"];
                let kind = kinds[kind];
                let start_step = ((start * steps as f64) as usize).min(steps);
                let start_t = start_step as f64 * h;
                // An uncertain start: every grid time in a 3-step range.
                let start_t = if unc == 5 && start_step + 2 <= steps {
                    format!("[{start_t}, {}]", (start_step + 2) as f64 * h)
                } else {
                    format!("{start_t}")
                };
                let lo = sign * scale;
                let hi = lo + width * scale;
                let value = if each {
                    format!("{{ each_step = [{lo}, {hi}] }}")
                } else {
                    format!("[{lo}, {hi}]")
                };
                t += &format!(
                    "[[attack]]\non = \"{on}\"\nkind = \"{kind}\"\nsemantics = \"{}\"\nattack_time = {start_t}\nvalue = {value}\n",
                    if sign > 0.0 { "paper-listing" } else { "authors-fmu" }
                );
                if kind == "periodic" {
                    t += &format!("period = {}\n", h * 3.0);
                }
                if kind == "window" {
                    t += &format!("end = {}\n", (start_step + steps / 4).min(steps) as f64 * h);
                }
            }
            Case { text: t, picks }
        })
}

/// A concrete model at uniform picks inside the box (each-step values drawn per step).
fn sample(m: &Model, picks: &mut impl Iterator<Item = f64>) -> Model {
    let mut c = m.clone();
    for id in m.uncertain() {
        let p = m.param(id);
        match id {
            ParamId::AttackValue(j) if matches!(m.attacks[j].value, AttackValue::EachStep(..)) => {
                let seq: Vec<f64> = (0..=m.steps)
                    .map(|_| p.lo() + picks.next().unwrap_or(0.5) * (p.hi() - p.lo()))
                    .collect();
                c.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
            }
            _ => {
                let u = picks.next().unwrap_or(0.5);
                let v = match u {
                    u if u < 0.15 => p.lo(),
                    u if u > 0.85 => p.hi(),
                    u => p.lo() + u * (p.hi() - p.lo()),
                };
                // Attack starts are grid times.
                let v = if matches!(id, ParamId::AttackTime(_)) {
                    (v / m.h).round() * m.h
                } else {
                    v
                };
                c.set_param(id, Param::Point(v));
            }
        }
    }
    c
}

fn check_containment(case: &Case) -> Result<(), TestCaseError> {
    let m = platoon_model::load("case.toml", &case.text, &[])
        .map_err(|e| TestCaseError::fail(format!("{e}\n{}", case.text)))?;
    // A flowpipe is for one attack start: take one of the enumerated choices.
    let boxes = platoon_reach::verify::root_boxes(&m).map_err(TestCaseError::fail)?;
    let pick = (case.picks[0] * boxes.len() as f64) as usize;
    let m = boxes[pick.min(boxes.len() - 1)].apply(&m);
    let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
    let shapes = shape_table(&m);
    let opts = RunOptions {
        record_outputs: true,
        capture: platoon_reach::Capture::None,
    };
    let tubes = [
        (
            "affine",
            AffineReach::default().flowpipe(&m, &spec, &shapes, opts),
        ),
        ("interval", IntervalReach.flowpipe(&m, &spec, &shapes, opts)),
    ];
    let mut picks = case.picks.iter().copied().cycle();
    for _ in 0..3 {
        let point = sample(&m, &mut picks);
        let (trace, _) =
            platoon_sim::record(&point, false).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let n_out = m.layout.len();
        for (name, fp) in &tubes {
            for k in 0..=m.steps {
                let row = trace.row(k);
                for o in 0..n_out {
                    let (lo, hi) = fp.output(k, o);
                    let v = row[1 + o];
                    prop_assert!(
                        lo <= v && v <= hi,
                        "{name}: {} = {v} outside [{lo}, {hi}] at step {k}\n{}",
                        m.output_name(o),
                        case.text
                    );
                }
                for a in 0..spec.atoms().len() {
                    let (lo, hi) = fp.atoms.get(k, a);
                    let v: f64 = spec.atom_value(a, &m, &row[1..1 + n_out]);
                    prop_assert!(
                        lo <= v && v <= hi,
                        "{name}: atom {a} = {v} outside [{lo}, {hi}] at step {k}\n{}",
                        case.text
                    );
                    prop_assert_eq!(
                        v,
                        row[1 + n_out + a],
                        "the atom is the trace's gap, bit for bit"
                    );
                }
            }
        }
    }
    Ok(())
}

fn check_verdicts(case: &Case) -> Result<(), TestCaseError> {
    let m = platoon_model::load("case.toml", &case.text, &[])
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
    for domain in [DomainKind::Affine, DomainKind::Interval] {
        let r = verify(
            &m,
            &spec,
            &VerifyOptions::default().domain(domain).max_splits(4),
        )
        .map_err(TestCaseError::fail)?;
        match r.outcome {
            Outcome::Proved => {
                let mut picks = case.picks.iter().copied().cycle();
                for _ in 0..3 {
                    let point = sample(&m, &mut picks);
                    let s = platoon_sim::summarize(&point, false)
                        .map_err(|e| TestCaseError::fail(e.to_string()))?;
                    prop_assert!(
                        s.collision.is_none(),
                        "{}: PROVED but {:?} collides\n{}",
                        domain.name(),
                        s.collision,
                        case.text
                    );
                }
            }
            Outcome::Refuted => {
                let cex = r
                    .counterexample
                    .as_ref()
                    .expect("a refutation carries its counterexample");
                let s = platoon_sim::summarize(&cex.model, false)
                    .map_err(|e| TestCaseError::fail(e.to_string()))?;
                let c = s.collision.as_ref();
                prop_assert!(
                    c.is_some(),
                    "{}: REFUTED but the replay does not collide\n{}",
                    domain.name(),
                    case.text
                );
                prop_assert_eq!(c.map(|c| c.step), Some(cex.step));
                for (name, v) in &cex.point {
                    let id = m
                        .uncertain()
                        .into_iter()
                        .find(|&id| &m.param_name(id) == name)
                        .expect("a box parameter");
                    let p = m.param(id);
                    prop_assert!(p.lo() <= *v && *v <= p.hi(), "{name} = {v} outside the box");
                }
            }
            Outcome::Unknown => prop_assert!(r.reason.is_some(), "UNKNOWN without a reason"),
        }
    }
    Ok(())
}

fn cases(default: u32) -> u32 {
    std::env::var("PLATOON_SOUNDNESS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

#[test]
fn simulations_lie_inside_the_enclosures() {
    let mut runner = TestRunner::new(Config {
        cases: cases(2000),
        ..Config::default()
    });
    runner.run(&scenario(), |c| check_containment(&c)).unwrap();
}

#[test]
fn verdicts_agree_with_simulation() {
    let mut runner = TestRunner::new(Config {
        cases: cases(2000),
        ..Config::default()
    });
    runner.run(&scenario(), |c| check_verdicts(&c)).unwrap();
}

/// Large platoons take another rounding scheme (fewer symbol generations).
#[test]
fn large_platoons_lie_inside_the_enclosures() {
    let mut runner = TestRunner::new(Config {
        cases: cases(2000) / 20,
        ..Config::default()
    });
    runner
        .run(&scenario_of(17..=20), |c| check_containment(&c))
        .unwrap();
}

#[test]
#[ignore = "nightly-style: 20 000 cases"]
fn soundness_nightly() {
    let mut runner = TestRunner::new(Config {
        cases: 20_000,
        ..Config::default()
    });
    runner
        .run(&scenario(), |c| {
            check_containment(&c).and_then(|_| check_verdicts(&c))
        })
        .unwrap();
}
