//! Three-valued semantics on hand-made tubes: Kleene verdicts, falsification
//! targets, certified margins, missing steps; and soundness on random tubes.

use inari::Interval;
use platoon_model::property::*;
use platoon_model::{Domain, Model};
use proptest::prelude::*;

mod support;
use support::short;

/// A property resolved on the 11-step model `short`.
fn prop(s: &str) -> (Model, Property) {
    let m = short();
    let p = resolve(s, &m).unwrap_or_else(|e| panic!("{e}"));
    (m, p)
}

/// A tube for a one-atom property: `[lo, hi]` per step.
fn tube1(b: &[(f64, f64)]) -> AtomTube {
    let mut t = AtomTube::with_atoms(1);
    for &x in b {
        t.push_bounds(&[x]);
    }
    t
}

fn steady(n: usize, x: (f64, f64)) -> Vec<(f64, f64)> {
    vec![x; n]
}

fn target(atom: usize, step: usize, direction: Direction) -> Option<Target> {
    Some(Target {
        atom,
        step,
        direction,
    })
}

#[test]
fn always_true_unknown_false_with_targets_and_margin() {
    let (_, p) = prop("always car1.v > 0");
    let mut b = steady(11, (1.0, 2.0));
    b[4] = (0.5, 3.0);
    let v = p.three_valued(&tube1(&b));
    assert_eq!(
        v,
        TubeVerdict {
            truth: Truth::True,
            target: None,
            margin: Some(0.5)
        }
    );
    b[6] = (-1.0, 1.0);
    b[8] = (-2.0, 0.5);
    let v = p.three_valued(&tube1(&b));
    assert_eq!(v.truth, Truth::Unknown);
    assert_eq!(v.target, target(0, 8, Direction::Minimize));
    assert_eq!(v.margin, None);
    // A certainly false step makes it FALSE; the target is still the smallest lower bound.
    b[2] = (-1.5, -0.5);
    let v = p.three_valued(&tube1(&b));
    assert_eq!(v.truth, Truth::False);
    assert_eq!(v.target, target(0, 8, Direction::Minimize));
    b[8] = (-1.0, 0.5);
    assert_eq!(
        p.three_valued(&tube1(&b)).target,
        target(0, 2, Direction::Minimize)
    );
}

#[test]
fn strictness_at_zero_bounds() {
    let (_, gt) = prop("always car1.v > 0");
    let (_, ge) = prop("always car1.v >= 0");
    let at = |p: &Property, x: (f64, f64)| p.three_valued(&tube1(&steady(11, x))).truth;
    assert_eq!(at(&gt, (0.0, 1.0)), Truth::Unknown);
    assert_eq!(at(&ge, (0.0, 1.0)), Truth::True);
    assert_eq!(at(&gt, (-1.0, 0.0)), Truth::False);
    assert_eq!(at(&ge, (-1.0, 0.0)), Truth::Unknown);
    assert_eq!(at(&ge, (f64::NAN, 1.0)), Truth::Unknown);
    assert_eq!(at(&ge, (1.0, f64::NAN)), Truth::True);
    assert_eq!(
        ge.three_valued(&tube1(&steady(11, (0.0, 1.0)))).margin,
        Some(0.0)
    );
}

#[test]
fn missing_steps_are_unknown() {
    let (_, p) = prop("always car1.v > 0");
    let v = p.three_valued(&tube1(&steady(5, (1.0, 2.0))));
    assert_eq!((v.truth, v.target, v.margin), (Truth::Unknown, None, None));
    // A falsified available step still decides.
    let mut b = steady(5, (1.0, 2.0));
    b[3] = (-2.0, -1.0);
    let v = p.three_valued(&tube1(&b));
    assert_eq!(
        (v.truth, v.target),
        (Truth::False, target(0, 3, Direction::Minimize))
    );
    // A window inside the prefix is decided.
    let (_, w) = prop("always[0, 0.4] car1.v > 0");
    let v = w.three_valued(&tube1(&steady(5, (1.0, 2.0))));
    assert_eq!((v.truth, v.margin), (Truth::True, Some(1.0)));
    let v = w.three_valued(&tube1(&steady(4, (1.0, 2.0))));
    assert_eq!(v.truth, Truth::Unknown);
    let v = w.three_valued(&AtomTube::new(&w));
    assert_eq!((v.truth, v.target), (Truth::Unknown, None));
    // Windows are cut at the horizon, not at the tube: [0.5, 5] needs steps 5..=10.
    let (_, late) = prop("always[0.5, 5] car1.v > 0");
    assert_eq!(
        late.three_valued(&tube1(&steady(11, (1.0, 2.0)))).truth,
        Truth::True
    );
    assert_eq!(
        late.three_valued(&tube1(&steady(10, (1.0, 2.0)))).truth,
        Truth::Unknown
    );
}

#[test]
fn negation_maximises_and_or_targets_its_bottleneck() {
    // not eventually (v > 0) = always v <= 0: falsified by making v large.
    let (_, p) = prop("not eventually car1.v > 0");
    let mut b = steady(11, (-5.0, -1.0));
    b[7] = (-2.0, 1.0);
    b[9] = (-3.0, 0.5);
    let v = p.three_valued(&tube1(&b));
    assert_eq!(v.truth, Truth::Unknown);
    assert_eq!(v.target, target(0, 7, Direction::Maximize));
    b[7] = (-2.0, -0.5);
    b[9] = (-3.0, -0.1);
    let v = p.three_valued(&tube1(&b));
    // margin = -max hi: robustness -max(v) >= 0.1.
    assert_eq!((v.truth, v.margin), (Truth::True, Some(0.1)));

    // An `or` is falsified only if all operands are: target the one hardest to falsify.
    let (m, p) = prop("always (car1.v > 0 or car2.v > 0)");
    assert_eq!(p.atoms().len(), 2);
    let mut t = AtomTube::new(&p);
    for k in 0..=m.steps {
        if k == 2 {
            t.push_bounds(&[(-1.0, 1.0), (-3.0, 1.0)]);
        } else {
            t.push_bounds(&[(-1.0, 1.0), (0.5, 1.0)]);
        }
    }
    let v = p.three_valued(&t);
    assert_eq!(v.truth, Truth::Unknown);
    assert_eq!(v.target, target(0, 2, Direction::Minimize));
    // eventually: UNKNOWN steps compete by their largest lower bound.
    let (_, e) = prop("eventually car1.v > 0");
    let mut b = steady(11, (-3.0, -1.0));
    assert_eq!(e.three_valued(&tube1(&b)).truth, Truth::False);
    // All steps tie: the first.
    assert_eq!(
        e.three_valued(&tube1(&b)).target,
        target(0, 0, Direction::Minimize)
    );
    b[5] = (-2.0, 1.0);
    b[6] = (-2.5, 0.5);
    let v = e.three_valued(&tube1(&b));
    assert_eq!(
        (v.truth, v.target),
        (Truth::Unknown, target(0, 5, Direction::Minimize))
    );
    b[6] = (0.5, 1.0);
    let v = e.three_valued(&tube1(&b));
    assert_eq!(
        (v.truth, v.target, v.margin),
        (Truth::True, None, Some(0.5))
    );
}

#[test]
fn kleene_connectives_and_constants() {
    let m = short();
    let tv = |s: &str, b: &[(f64, f64)]| {
        let p = resolve(s, &m).unwrap();
        let mut t = AtomTube::new(&p);
        for _ in 0..=m.steps {
            t.push_bounds(b);
        }
        p.three_valued(&t)
    };
    let (t, u, f) = ((1.0, 2.0), (-1.0, 1.0), (-2.0, -1.0));
    assert_eq!(
        tv("car1.v > 0 and car2.v > 0", &[t, u]).truth,
        Truth::Unknown
    );
    assert_eq!(tv("car1.v > 0 and car2.v > 0", &[f, u]).truth, Truth::False);
    assert_eq!(tv("car1.v > 0 or car2.v > 0", &[t, u]).truth, Truth::True);
    assert_eq!(tv("car1.v > 0 or car2.v > 0", &[t, u]).target, None);
    assert_eq!(
        tv("car1.v > 0 or car2.v > 0", &[f, u]).truth,
        Truth::Unknown
    );
    assert_eq!(tv("car1.v > 0 or car2.v > 0", &[f, f]).truth, Truth::False);
    assert_eq!(
        tv("car1.v > 0 implies car2.v > 0", &[f, f]).truth,
        Truth::True
    );
    assert_eq!(
        tv("car1.v > 0 implies car2.v > 0", &[t, f]).truth,
        Truth::False
    );
    let v = tv("car1.v > 0 implies car2.v > 0", &[u, f]);
    assert_eq!(
        (v.truth, v.target),
        (Truth::Unknown, target(0, 0, Direction::Maximize))
    );
    assert_eq!(tv("not car1.v > 0", &[u]).truth, Truth::Unknown);
    assert_eq!(tv("not car1.v > 0", &[f]).truth, Truth::True);
    let v = tv("false or car1.v > 0", &[f]);
    assert_eq!(
        (v.truth, v.target),
        (Truth::False, target(0, 0, Direction::Minimize))
    );
    let v = tv("false", &[]);
    assert_eq!((v.truth, v.target, v.margin), (Truth::False, None, None));
    assert_eq!(tv("true", &[]).margin, Some(f64::INFINITY));
    // abs(v) < 1 is 1 - v > 0 and 1 + v > 0: one bound per atom.
    assert_eq!(
        tv("abs(car1.v) < 1", &[(0.5, 1.5), (0.5, 1.5)]).truth,
        Truth::True
    );
    assert_eq!(
        tv("abs(car1.v) < 1", &[(0.5, 1.5), (-0.5, 1.5)]).truth,
        Truth::Unknown
    );
    assert_eq!(
        [
            Truth::False.name(),
            Truth::Unknown.name(),
            Truth::True.name()
        ],
        ["false", "unknown", "true"]
    );
}

/// A minimal interval domain (outward rounding via inari) for enclosure tests.
#[derive(Clone, Debug)]
struct Iv(Interval);

fn pt(x: f64) -> Interval {
    Interval::try_from((x, x)).unwrap()
}

impl Domain for Iv {
    fn constant(c: f64) -> Self {
        Iv(pt(c))
    }
    fn enclosing(sim: f64, exact: Interval) -> Self {
        Iv(exact.convex_hull(pt(sim)))
    }
    fn add(&self, rhs: &Self) -> Self {
        Iv(self.0 + rhs.0)
    }
    fn sub(&self, rhs: &Self) -> Self {
        Iv(self.0 - rhs.0)
    }
    fn add_const(self, c: f64) -> Self {
        Iv(self.0 + pt(c))
    }
    fn scale(self, c: f64) -> Self {
        Iv(pt(c) * self.0)
    }
    fn axpy(self, a: f64, x: &Self) -> Self {
        Iv(self.0 + pt(a) * x.0)
    }
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        Iv(pt(a) * x.0 + pt(b) * y.0)
    }
    fn mul(&self, rhs: &Self) -> Self {
        Iv(self.0 * rhs.0)
    }
    fn round_f32(self) -> Self {
        self
    }
    fn clamp(self, _lo: f64, _hi: f64) -> Self {
        self
    }
    fn div_const(self, c: f64) -> Self {
        Iv(self.0 / pt(c))
    }
    fn recovered_rate(new: &Self, old: &Self, h: f64, _rate: &Self) -> Self {
        Iv((new.0 - old.0) / pt(h))
    }
    fn min(&self, rhs: &Self) -> Self {
        Iv(self.0.min(rhs.0))
    }
    fn select_gt(&self, _threshold: f64, then: Self, otherwise: Self) -> Self {
        Iv(then.0.convex_hull(otherwise.0))
    }
    fn inf(&self) -> f64 {
        self.0.inf()
    }
    fn sup(&self) -> f64 {
        self.0.sup()
    }
}

#[test]
fn tubes_from_interval_outputs() {
    let m = short();
    let l = m.layout;
    let p = resolve("always (gap.car2 > 0 and 2*car1.v - 0.5*leader.v < 3)", &m).unwrap();
    let mut t = AtomTube::new(&p);
    for k in 0..=m.steps {
        let mut o: Vec<Iv> = vec![Iv::constant(0.0); l.len()];
        let w = 0.1 * k as f64;
        o[l.car_x(0)] = Iv(Interval::try_from((30.0 - w, 30.0 + w)).unwrap());
        o[l.car_x(1)] = Iv(Interval::try_from((20.0, 21.0)).unwrap());
        o[l.car_v(0)] = Iv(Interval::try_from((1.0, 1.2)).unwrap());
        o[1] = Iv(Interval::try_from((0.0, 2.0)).unwrap());
        t.push(&p, &m, &o);
    }
    assert_eq!(AtomBounds::len(&t), 11);
    assert_eq!(AtomBounds::atoms(&t), 2);
    // gap.car2 = x1 - x2 - 4 in [5 - w, 6 + w]; 3 - (2 v1 - 0.5 vL) in [0.6, 2].
    assert_eq!(t.bounds(0, 0), (5.0, 6.0));
    let (lo, hi) = t.bounds(1, 3);
    assert!(
        (lo - 0.6).abs() < 1e-12 && (hi - 2.0).abs() < 1e-12,
        "{lo} {hi}"
    );
    let v = p.three_valued(&t);
    assert_eq!(v.truth, Truth::True);
    assert!((v.margin.unwrap() - 0.6).abs() < 1e-12);
    // f64 points inside the boxes evaluate inside the enclosures.
    let mut o = vec![0.0; l.len()];
    o[l.car_x(0)] = 30.05;
    o[l.car_x(1)] = 20.7;
    o[l.car_v(0)] = 1.1;
    o[1] = 1.3;
    for a in 0..2 {
        let x = p.atom_value(a, &m, &o);
        let (lo, hi) = t.bounds(a, 1);
        assert!(lo <= x && x <= hi, "atom {a}: {x} not in [{lo}, {hi}]");
    }
}

fn random_tube() -> impl Strategy<Value = (Vec<f64>, Vec<(f64, f64)>)> {
    prop::collection::vec(
        (
            prop::sample::select(vec![-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0]),
            prop::sample::select(vec![0.0, 0.0, 0.25, 1.0, 3.0]),
            prop::sample::select(vec![0.0, 0.0, 0.25, 1.0, 3.0]),
        ),
        33,
    )
    .prop_map(|xs| {
        let v: Vec<f64> = xs.iter().map(|x| x.0).collect();
        let b = xs.iter().map(|&(x, d, u)| (x - d, x + u)).collect();
        (v, b)
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(400)
    })]

    /// A verdict on a tube holds for every trace inside it, and the margin
    /// bounds the robustness of each.
    #[test]
    fn tube_verdicts_are_sound_for_traces_inside(
        f in prop::sample::select(vec![
            "always (car1.v > 0 or car2.v >= -0.5)",
            "always[0.2, 0.6] abs(car3.v) <= 1.5",
            "eventually (car1.v > 0.5 and not car2.v < 0)",
            "always (car1.v > 1 implies eventually[0, 0.3] car3.v >= 0)",
            "not always[0, 0.4] eventually[0.1, 0.2] car2.v > 0",
            "car1.v <= 2 and eventually[0.5,] abs(car2.v - car3.v) > 0.5",
        ]),
        (v, b) in random_tube(),
        cut in 0usize..=11,
    ) {
        let m = short();
        let p = resolve(f, &m).unwrap();
        let rows: Vec<Vec<f64>> = v.chunks(3).map(|c| {
            let mut o = vec![0.0; m.layout.len()];
            for i in 0..3 { o[m.layout.car_v(i)] = c[i]; }
            o
        }).collect();
        let mut t = AtomTube::new(&p);
        for k in 0..cut {
            let mut o: Vec<Iv> = vec![Iv::constant(0.0); m.layout.len()];
            for i in 0..3 {
                let (lo, hi) = b[3 * k + i];
                o[m.layout.car_v(i)] = Iv(Interval::try_from((lo, hi)).unwrap());
            }
            t.push(&p, &m, &o);
        }
        let trace = AtomTrace::from_outputs(&p, &m, rows.iter().map(Vec::as_slice));
        let e = p.evaluate(&trace);
        let tv = p.three_valued(&t);
        match tv.truth {
            Truth::True => {
                prop_assert!(e.satisfied, "{}", f);
                prop_assert!(tv.margin.unwrap() <= e.robustness, "{} {:?} {:?}", f, tv, e);
            }
            Truth::False => prop_assert!(!e.satisfied, "{}", f),
            Truth::Unknown => {}
        }
        if let Some(tg) = tv.target {
            prop_assert!(tg.step < cut && tg.atom < p.atoms().len());
            // The target is an atom bound that keeps the property from being TRUE.
            let (lo, hi) = t.bounds(tg.atom, tg.step);
            let strict = p.atoms()[tg.atom].strict();
            match tg.direction {
                Direction::Minimize => {
                    let keeps = if strict { lo <= 0.0 } else { lo < 0.0 };
                    prop_assert!(keeps, "{} {:?}", f, tg);
                }
                Direction::Maximize => {
                    let keeps = if strict { hi > 0.0 } else { hi >= 0.0 };
                    prop_assert!(keeps, "{} {:?}", f, tg);
                }
            }
        }
    }
}
