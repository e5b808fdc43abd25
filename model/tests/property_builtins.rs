//! Built-in properties on real models simulated with the model's own step
//! function: values agree with step::gap & co, violations are located.

use platoon_model::property::*;
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Model, ParamId};

mod support;
use support::{attacked, nominal};

fn load(path: &str, text: &str) -> Model {
    platoon_model::load(path, text, &[]).unwrap()
}

/// Point attacks and the leader's sine, as the simulator supplies them.
struct TestDrive<'m>(&'m Model);

impl Drive<f64> for TestDrive<'_> {
    fn active(&self, j: usize, k: usize) -> bool {
        self.0.attacks[j]
            .schedule
            .as_ref()
            .is_some_and(|s| s.active(k))
    }
    fn attack_value(&mut self, j: usize, _k: usize) -> f64 {
        match &self.0.attacks[j].value {
            AttackValue::Const(p) => p.lo(),
            _ => unreachable!("point scenarios only"),
        }
    }
    fn shape(&mut self, k: usize) -> f64 {
        self.0.leader.profile.shape_sim(k, self.0.h)
    }
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> f64 {
        self.0.radar.value(car, c, k)
    }
}

/// Outputs of every step 0..=steps.
fn simulate(m: &Model) -> Vec<Vec<f64>> {
    let p = |id| m.param(id).lo();
    let n = m.cars.len();
    let inst = Instance {
        leader_x0: p(ParamId::LeaderX0),
        leader_v0: p(ParamId::LeaderV0),
        amplitude: p(ParamId::Amplitude),
        offset: p(ParamId::Offset),
        car_x0: (0..n).map(|i| p(ParamId::CarX0(i))).collect(),
        car_v0: (0..n).map(|i| p(ParamId::CarV0(i))).collect(),
        tolerance: vec![],
        tuned: vec![],
    };
    let mut d = TestDrive(m);
    let mut rows = vec![step::initial(m, &inst, &mut d)];
    for k in 0..m.steps {
        let mut next = rows[k].clone();
        step::step(m, k, &rows[k], &mut next, &inst, &mut d);
        rows.push(next);
    }
    rows
}

fn trace(p: &Property, m: &Model, rows: &[Vec<f64>]) -> AtomTrace {
    AtomTrace::from_outputs(p, m, rows.iter().map(Vec::as_slice))
}

fn min_over(rows: &[Vec<f64>], n: usize, f: impl Fn(&[f64], usize) -> f64) -> f64 {
    rows.iter()
        .flat_map(|o| (0..n).map(|i| f(o, i)).collect::<Vec<_>>())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn nominal_run_satisfies_the_collision_built_ins_with_exact_robustness() {
    let m = nominal();
    let rows = simulate(&m);
    assert_eq!(rows.len(), 1001);
    let n = m.cars.len();

    let p = resolve("no-collision", &m).unwrap();
    let t = trace(&p, &m, &rows);
    for (k, o) in rows.iter().enumerate() {
        for i in 0..n {
            assert_eq!(t.value(i, k).to_bits(), step::gap(&m, o, i).to_bits());
        }
    }
    let e = p.evaluate(&t);
    let min_gap = min_over(&rows, n, |o, i| step::gap(&m, o, i));
    assert!(min_gap > 5.0, "{min_gap}");
    assert_eq!(
        (e.satisfied, e.robustness, e.decided_at, e.complete),
        (true, min_gap, 1000, true)
    );

    let e = resolve("authors-accident", &m)
        .map(|p| p.evaluate(&trace(&p, &m, &rows)))
        .unwrap();
    let min_headway = min_over(&rows, n, |o, i| step::headway(&m, o, i));
    assert_eq!((e.satisfied, e.robustness), (true, min_headway));
    assert_eq!(min_headway, min_gap + 4.0);

    let e = resolve("safe-distance", &m)
        .map(|p| p.evaluate(&trace(&p, &m, &rows)))
        .unwrap();
    let l = m.layout;
    let min_safe = min_over(&rows, n, |o, i| step::gap(&m, o, i) + -0.5 * o[l.car_v(i)]);
    assert_eq!((e.satisfied, e.robustness), (min_safe >= 0.0, min_safe));
    assert!(min_safe > 0.0);
}

#[test]
fn platoon_intact_looks_at_the_final_window_only() {
    let m = nominal();
    let rows = simulate(&m);
    let p = resolve("platoon-intact", &m).unwrap();
    let e = p.evaluate(&trace(&p, &m, &rows));
    let tol = m.broken.tolerance;
    let worst = |from: usize| {
        rows[from..]
            .iter()
            .flat_map(|o| {
                (0..3)
                    .map(|i| tol - step::spacing(&m, o, i).abs())
                    .collect::<Vec<_>>()
            })
            .fold(f64::INFINITY, f64::min)
    };
    // broken.window = 10 s: steps 900..=1000.
    assert!(
        (e.robustness - worst(900)).abs() < 1e-12,
        "{} {}",
        e.robustness,
        worst(900)
    );
    assert_eq!(e.satisfied, worst(900) >= 0.0);
    assert!(e.satisfied, "the nominal platoon settles: {}", e.robustness);
    // The transient is outside the window: from step 0 the spacing errors are large.
    assert!(worst(0) < -3.0);
    let early = resolve("always abs(spacing.car1) <= 1", &m).unwrap();
    assert!(!early.evaluate(&trace(&early, &m, &rows)).satisfied);
}

#[test]
fn position_attack_collision_is_found_at_the_first_contact() {
    let m = attacked();
    let rows = simulate(&m);
    let n = m.cars.len();
    let contact = rows
        .iter()
        .enumerate()
        .find_map(|(k, o)| (0..n).find(|&i| step::gap(&m, o, i) <= 0.0).map(|i| (k, i)))
        .expect("the +40 m position attack makes cars collide");
    let p = resolve("no-collision", &m).unwrap();
    let t = trace(&p, &m, &rows);
    let e = p.evaluate(&t);
    assert!(!e.satisfied);
    assert_eq!(e.decided_at, contact.0);
    let atom = e.atom.unwrap();
    assert_eq!(
        p.atoms()[atom].text(),
        format!("gap.car{} > 0", contact.1 + 1)
    );
    assert!(
        m.time(e.decided_at) > 10.0,
        "after the attack starts at 10 s"
    );
    let min_gap = min_over(&rows, n, |o, i| step::gap(&m, o, i));
    assert_eq!(e.robustness, min_gap);
    assert!(min_gap < 0.0);

    // Fed step by step, a monitor knows the verdict exactly at the contact step.
    let mut inc = AtomTrace::new(&p);
    let mut decided = None;
    for (k, o) in rows.iter().enumerate() {
        inc.push(&p, &m, o);
        if p.three_valued(&inc).truth != Truth::Unknown {
            decided = Some(k);
            break;
        }
    }
    assert_eq!(decided, Some(contact.0));
    let v = p.three_valued(&inc);
    assert_eq!(v.truth, Truth::False);
    assert_eq!(v.target.map(|t| (t.atom, t.step)), Some((atom, contact.0)));
}

#[test]
fn scenario_properties_resolve_by_name() {
    let text = format!(
        "{}\n[[property]]\nname = \"close\"\nformula = \"always gap.car1 < 30 and no-collision\"\n",
        include_str!("../../specs/paper/nominal.toml")
    );
    let m = load("with-props.toml", &text);
    assert_eq!(m.properties.len(), 1);
    let p = resolve("close", &m).unwrap();
    assert_eq!(p.name(), Some("close"));
    let rows = simulate(&m);
    let e = p.evaluate(&trace(&p, &m, &rows));
    let max_gap1 = rows
        .iter()
        .map(|o| step::gap(&m, o, 0))
        .fold(f64::NEG_INFINITY, f64::max);
    // `always` binds tighter than `and`: the gap bound holds at every step, no-collision too.
    assert_eq!(e.satisfied, max_gap1 < 30.0);
    let not_close = resolve("not close", &m).unwrap();
    let e2 = not_close.evaluate(&trace(&not_close, &m, &rows));
    assert_eq!(e2.satisfied, !e.satisfied);
    assert_eq!(e2.robustness, -e.robustness);
}
