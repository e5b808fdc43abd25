//! Boolean and robustness semantics on traces: hand-made traces, exact time
//! windows with h = 0.1, and a naive reference implementation compared on
//! random formulas and traces (robustness sign agrees with the verdict).

use platoon_model::property::*;
use platoon_model::Model;
use proptest::prelude::*;

mod support;
use support::{nominal, short};

/// Outputs where car i's speed is `v[i]` and everything else 0.
fn outputs(m: &Model, v: &[f64]) -> Vec<f64> {
    let mut o = vec![0.0; m.layout.len()];
    for (i, &x) in v.iter().enumerate() {
        o[m.layout.car_v(i)] = x;
    }
    o
}

/// Evaluates `f` on a trace of car1 speeds.
fn eval1(f: &str, m: &Model, v1: &[f64]) -> Evaluation {
    let p = resolve(f, m).unwrap();
    let rows: Vec<Vec<f64>> = v1.iter().map(|&x| outputs(m, &[x])).collect();
    let t = AtomTrace::from_outputs(&p, m, rows.iter().map(Vec::as_slice));
    p.evaluate(&t)
}

#[test]
fn always_and_eventually_on_a_hand_made_trace() {
    let m = nominal();
    let v = [5.0, 4.0, 2.0, 6.0, 1.0];
    let e = eval1("always car1.v > 3", &m, &v);
    assert_eq!(
        e,
        Evaluation {
            satisfied: false,
            robustness: -2.0,
            decided_at: 2,
            atom: Some(0),
            complete: false
        }
    );
    let e = eval1("eventually car1.v > 5", &m, &v);
    assert!(e.satisfied);
    assert_eq!((e.robustness, e.decided_at), (1.0, 3));
    let e = eval1("eventually car1.v > 7", &m, &v);
    assert!(!e.satisfied);
    assert_eq!((e.robustness, e.decided_at), (-1.0, 4));
    let e = eval1("always car1.v > 0", &m, &v);
    assert!(e.satisfied);
    assert_eq!((e.robustness, e.decided_at), (1.0, 4));
    // A bare atom speaks of step 0 only.
    let e = eval1("car1.v < 4.5", &m, &v);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (false, -0.5, 0));
    // [0.1, 0.2] is steps 1..=2.
    let e = eval1("always[0.1, 0.2] car1.v >= 4", &m, &v);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (false, -2.0, 2));
    let e = eval1("eventually[0.1, 0.2] car1.v >= 4", &m, &v);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (true, 0.0, 1));
    // Nested: at every step, within 0.1 s the speed is above 3.
    let e = eval1("always eventually[0, 0.1] car1.v > 3", &m, &v);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (false, -2.0, 4));
    // implies = or(not a, b); negation flips robustness.
    let e = eval1("car1.v > 4 implies always[0.1, 0.3] car1.v > 3", &m, &v);
    assert_eq!((e.satisfied, e.robustness), (false, -1.0));
    let e = eval1("not always car1.v > 3", &m, &v);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (true, 2.0, 2));
    // abs: min of both halves; the violating half is named.
    let p = resolve("always abs(car1.v - 3) <= 2.5", &m).unwrap();
    let rows: Vec<Vec<f64>> = v.iter().map(|&x| outputs(&m, &[x])).collect();
    let t = AtomTrace::from_outputs(&p, &m, rows.iter().map(Vec::as_slice));
    let e = p.evaluate(&t);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (false, -0.5, 3));
    assert_eq!(p.atoms()[e.atom.unwrap()].text(), "car1.v - 3 <= 2.5");
}

#[test]
fn strict_and_non_strict_at_zero_and_undefined_values() {
    let m = nominal();
    let e = eval1("always car1.v >= 0", &m, &[0.0, 1.0]);
    assert_eq!((e.satisfied, e.robustness), (true, 0.0));
    let e = eval1("always car1.v > 0", &m, &[1.0, 0.0]);
    assert_eq!((e.satisfied, e.robustness, e.decided_at), (false, 0.0, 1));
    let e = eval1("always car1.v > 0", &m, &[1.0, f64::NAN, 2.0]);
    assert!(!e.satisfied && e.robustness.is_nan());
    assert_eq!(e.decided_at, 1);
    let e = eval1("always car1.v > 0", &m, &[]);
    assert!(!e.satisfied && e.robustness.is_nan());
    let e = eval1("true", &m, &[1.0]);
    assert_eq!(
        (e.satisfied, e.robustness, e.atom),
        (true, f64::INFINITY, None)
    );
    // An empty window: always is true, eventually false.
    let e = eval1("always[0.5, 1] car1.v > 0", &m, &[1.0, 2.0]);
    assert_eq!(
        (e.satisfied, e.robustness, e.atom),
        (true, f64::INFINITY, None)
    );
    let e = eval1("eventually[0.5,] car1.v > 0", &m, &[1.0, 2.0]);
    assert_eq!((e.satisfied, e.robustness), (false, f64::NEG_INFINITY));
}

/// Whether `eventually[window] car1.v > 0` holds on a trace positive only at step `j`.
fn hits(window: &str, j: usize, len: usize) -> bool {
    let m = nominal();
    let mut v = vec![-1.0; len];
    v[j] = 1.0;
    eval1(&format!("eventually{window} car1.v > 0"), &m, &v).satisfied
}

#[test]
fn time_bounds_are_the_grid_times_inside_them_with_h_0_1() {
    let covered =
        |w: &str, len: usize| -> Vec<usize> { (0..len).filter(|&j| hits(w, j, len)).collect() };
    // a rounds up, b rounds down: [10.05, 10.15] holds t = 10.1 only.
    assert_eq!(covered("[10.05, 10.15]", 110), vec![101]);
    assert_eq!(covered("[10.05, 10.25]", 110), vec![101, 102]);
    // Bounds on the grid are included, despite 0.3 / 0.1 = 2.9999999999999996.
    assert_eq!(covered("[0.3, 0.3]", 10), vec![3]);
    assert_eq!(covered("[0.1, 0.7]", 10), vec![1, 2, 3, 4, 5, 6, 7]);
    let big: Vec<usize> = [99, 100, 150, 200, 201]
        .into_iter()
        .filter(|&j| hits("[10, 20]", j, 260))
        .collect();
    assert_eq!(big, vec![100, 150, 200]);
    let tail: Vec<usize> = [999, 1000]
        .into_iter()
        .filter(|&j| hits("[99.95,]", j, 1001))
        .collect();
    assert_eq!(tail, vec![1000]);
    assert!(hits("[99.95, 1e9]", 1000, 1001));
}

#[test]
fn incremental_trace_equals_batch_and_knows_completeness() {
    let m = short();
    let p = resolve("always (car1.v > 0 or car2.v < 1)", &m).unwrap();
    let rows: Vec<Vec<f64>> = (0..11)
        .map(|k| outputs(&m, &[k as f64 - 3.0, 0.5 * k as f64]))
        .collect();
    let batch = AtomTrace::from_outputs(&p, &m, rows.iter().map(Vec::as_slice));
    let mut inc = AtomTrace::new(&p);
    for r in &rows {
        inc.push(&p, &m, r);
    }
    assert_eq!(inc, batch);
    assert_eq!((inc.len(), inc.atoms()), (11, 2));
    assert_eq!(inc.step(2), &[-1.0, 0.0]);
    assert_eq!(inc.value(1, 3), -0.5);
    let e = p.evaluate(&inc);
    assert!(e.complete);
    // car1.v > 0 fails at steps 0..=3, car2.v < 1 from step 2: violated at step 2,
    // with robustness max(-1, 1 - 1) = 0 there.
    assert_eq!((e.satisfied, e.decided_at, e.robustness), (false, 2, 0.0));
    let mut manual = AtomTrace::with_atoms(2);
    manual.push_values(&[1.0, -1.0]);
    assert_eq!(
        (manual.len(), p.robustness(&manual), p.satisfied(&manual)),
        (1, 1.0, true)
    );
    assert!(!p.evaluate(&manual).complete);
}

// ---- reference semantics -------------------------------------------------

#[derive(Clone, Debug)]
enum F {
    T,
    Fa,
    /// car `i`'s speed `op` c, optionally under abs.
    Atom {
        i: usize,
        op: CmpOp,
        c: f64,
        abs: bool,
    },
    Not(Box<F>),
    And(Vec<F>),
    Or(Vec<F>),
    Implies(Box<F>, Box<F>),
    Always(Option<(usize, Option<usize>)>, Box<F>),
    Eventually(Option<(usize, Option<usize>)>, Box<F>),
}

fn secs(s: usize) -> String {
    fmt_num(s as f64 * 0.1)
}

fn text(f: &F) -> String {
    let w = |w: &Option<(usize, Option<usize>)>| match w {
        None => String::new(),
        Some((a, Some(b))) => format!("[{}, {}]", secs(*a), secs(*b)),
        Some((a, None)) => format!("[{},]", secs(*a)),
    };
    match f {
        F::T => "true".into(),
        F::Fa => "false".into(),
        F::Atom { i, op, c, abs } => {
            let s = format!("car{}.v", i + 1);
            let s = if *abs { format!("abs({s})") } else { s };
            format!("({s} {} {})", op.symbol(), fmt_num(*c))
        }
        F::Not(b) => format!("not ({})", text(b)),
        F::And(cs) => cs
            .iter()
            .map(|c| format!("({})", text(c)))
            .collect::<Vec<_>>()
            .join(" and "),
        F::Or(cs) => cs
            .iter()
            .map(|c| format!("({})", text(c)))
            .collect::<Vec<_>>()
            .join(" or "),
        F::Implies(a, b) => format!("({}) implies ({})", text(a), text(b)),
        F::Always(win, b) => format!("always{} ({})", w(win), text(b)),
        F::Eventually(win, b) => format!("eventually{} ({})", w(win), text(b)),
    }
}

/// (robustness, satisfied, deciding step) at step k of trace `v[k][car]`.
fn reference(f: &F, v: &[Vec<f64>], k: usize) -> (f64, bool, usize) {
    let end = v.len() - 1;
    let combine = |rs: Vec<(f64, bool, usize)>, and: bool| {
        let rob = rs.iter().map(|r| r.0).fold(
            if and {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, b| if and { a.min(b) } else { a.max(b) },
        );
        let sat = if and {
            rs.iter().all(|r| r.1)
        } else {
            rs.iter().any(|r| r.1)
        };
        let dec = if sat == and {
            rs.iter().map(|r| r.2).max().unwrap()
        } else {
            rs.iter().filter(|r| r.1 == sat).map(|r| r.2).min().unwrap()
        };
        (rob, sat, dec)
    };
    match f {
        F::T => (f64::INFINITY, true, k),
        F::Fa => (f64::NEG_INFINITY, false, k),
        &F::Atom { i, op, c, abs } => {
            let x = v[k][i];
            let half = |x: f64| match op {
                CmpOp::Gt => (x - c, x - c > 0.0, k),
                CmpOp::Ge => (x - c, x - c >= 0.0, k),
                CmpOp::Lt => (c - x, c - x > 0.0, k),
                CmpOp::Le => (c - x, c - x >= 0.0, k),
            };
            if abs {
                combine(vec![half(x), half(-x)], matches!(op, CmpOp::Lt | CmpOp::Le))
            } else {
                half(x)
            }
        }
        F::Not(b) => {
            let (r, s, d) = reference(b, v, k);
            (-r, !s, d)
        }
        F::And(cs) => combine(cs.iter().map(|c| reference(c, v, k)).collect(), true),
        F::Or(cs) => combine(cs.iter().map(|c| reference(c, v, k)).collect(), false),
        F::Implies(a, b) => {
            let (r, s, d) = reference(a, v, k);
            combine(vec![(-r, !s, d), reference(b, v, k)], false)
        }
        F::Always(w, b) | F::Eventually(w, b) => {
            let always = matches!(f, F::Always(..));
            let (a, bb) = w.unwrap_or((0, None));
            let lo = k + a;
            if lo > end {
                return (
                    if always {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    },
                    always,
                    k,
                );
            }
            let hi = bb.map_or(end, |b| (k + b).min(end));
            combine((lo..=hi).map(|j| reference(b, v, j)).collect(), always)
        }
    }
}

fn formula() -> impl Strategy<Value = F> {
    let window = prop::option::of(
        (0usize..4, prop::option::of(0usize..5)).prop_map(|(a, d)| (a, d.map(|d| a + d))),
    );
    let leaf = prop_oneof![
        1 => Just(F::T),
        1 => Just(F::Fa),
        6 => (0usize..3, prop::sample::select(vec![CmpOp::Gt, CmpOp::Ge, CmpOp::Lt, CmpOp::Le]),
              prop::sample::select(vec![-1.0, 0.0, 0.5, 1.0]), prop::bool::weighted(0.2))
            .prop_map(|(i, op, c, abs)| F::Atom { i, op, c, abs }),
    ];
    leaf.prop_recursive(4, 24, 3, move |inner| {
        prop_oneof![
            inner.clone().prop_map(|f| F::Not(Box::new(f))),
            prop::collection::vec(inner.clone(), 2..4).prop_map(F::And),
            prop::collection::vec(inner.clone(), 2..4).prop_map(F::Or),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| F::Implies(Box::new(a), Box::new(b))),
            (window.clone(), inner.clone()).prop_map(|(w, f)| F::Always(w, Box::new(f))),
            (window.clone(), inner).prop_map(|(w, f)| F::Eventually(w, Box::new(f))),
        ]
    })
}

fn trace(len: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec(
            prop::sample::select(vec![-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]),
            3,
        ),
        len,
    )
}

fn atom_trace(p: &Property, m: &Model, v: &[Vec<f64>]) -> AtomTrace {
    let rows: Vec<Vec<f64>> = v.iter().map(|r| outputs(m, r)).collect();
    AtomTrace::from_outputs(p, m, rows.iter().map(Vec::as_slice))
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(600)
    })]

    #[test]
    fn semantics_equal_the_reference_and_robustness_sign_agrees(f in formula(), v in trace(1..=14)) {
        let m = short();
        let src = text(&f);
        let p = resolve(&src, &m).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        let t = atom_trace(&p, &m, &v);
        let e = p.evaluate(&t);
        let (rob, sat, dec) = reference(&f, &v, 0);
        prop_assert_eq!(e.robustness, rob, "{}", src);
        prop_assert_eq!(e.satisfied, sat, "{}", src);
        prop_assert_eq!(e.decided_at, dec, "{}", src);
        if e.robustness > 0.0 { prop_assert!(e.satisfied, "{}", src); }
        if e.robustness < 0.0 { prop_assert!(!e.satisfied, "{}", src); }
        prop_assert_eq!(e.complete, v.len() >= 11);
        if let Some(a) = e.atom { prop_assert!(a < p.atoms().len()); }
    }

    /// A point trace is a degenerate tube: complete, it decides exactly the
    /// boolean verdict; a prefix decides nothing the full trace contradicts.
    #[test]
    fn three_valued_on_points_agrees_with_boolean(f in formula(), v in trace(11..=11), cut in 0usize..=11) {
        let m = short();
        let src = text(&f);
        let p = resolve(&src, &m).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        let full = atom_trace(&p, &m, &v);
        let e = p.evaluate(&full);
        let tv = p.three_valued(&full);
        prop_assert_eq!(tv.truth, if e.satisfied { Truth::True } else { Truth::False }, "{}", src);
        if tv.truth == Truth::True {
            prop_assert_eq!(tv.margin, Some(e.robustness), "{}", src);
        }
        let prefix = atom_trace(&p, &m, &v[..cut]);
        let pv = p.three_valued(&prefix);
        match pv.truth {
            Truth::True => {
                prop_assert!(e.satisfied, "{} decided true on {} steps", src, cut);
                prop_assert!(pv.margin.unwrap() <= e.robustness);
            }
            Truth::False => prop_assert!(!e.satisfied, "{} decided false on {} steps", src, cut),
            Truth::Unknown => prop_assert!(cut < 11),
        }
        if let Some(tg) = pv.target { prop_assert!(tg.step < cut.max(1) && tg.atom < p.atoms().len()); }
    }
}
