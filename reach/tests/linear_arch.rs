//! The ARCH-COMP platoon instances and random linear hybrid systems: the
//! verdicts, the certified worst spacing errors, replayed counterexamples, and
//! the containment of every sampled simulator run in the enclosure.

use platoon_model::linear::{load_linear, LinearSystem, Switching};
use platoon_model::property::{resolve_states, Property, StateScope};
use platoon_reach::linear::step::Steps;
use platoon_reach::linear::{flowpipe, verify_linear, LinearOptions, LinearReport};
use platoon_reach::Outcome;
use platoon_sim::linear::{simulate, LinearSim};
use proptest::prelude::*;

fn spec_text(name: &str) -> String {
    let path = format!("{}/../specs/arch/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

fn spec(name: &str, sets: &[(&str, &str)]) -> LinearSystem {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    load_linear(name, &spec_text(name), &sets).unwrap()
}

fn property(sys: &LinearSystem, formula: &str) -> Property {
    let scope = StateScope {
        names: &sys.states,
        h: sys.h,
        steps: sys.steps,
    };
    resolve_states(formula, &scope, &sys.properties).unwrap()
}

fn verify(sys: &LinearSystem, formula: &str) -> LinearReport {
    verify_linear(sys, &property(sys, formula), &LinearOptions::default()).unwrap()
}

/// Worst e1, e2, e3 as (lower, achieved) for the `bnd*` property.
fn worst(sys: &LinearSystem, r: &LinearReport, d: f64) -> Vec<(f64, f64)> {
    let _ = sys;
    r.worst
        .iter()
        .map(|w| (w.lower - d, w.achieved - d))
        .collect()
}

#[test]
fn plad01_is_proved_at_both_bounds_with_the_certified_worst() {
    for (name, d) in [("plad01-bnd42", 42.0), ("plad01-bnd30", 30.0)] {
        let sys = spec(name, &[]);
        let r = verify(&sys, &sys.properties[0].name);
        assert_eq!(r.outcome, Outcome::Proved, "{name}");
        let w = worst(&sys, &r, d);
        // Sampled time h = 0.1: e1 reaches -26.846215 at t = 13.8 s, e2 -24.225182, e3 -9.406481.
        for ((lo, hi), want) in w.iter().zip([-26.846215, -24.225182, -9.406481]) {
            assert!(hi - lo <= 1e-3 && *lo <= *hi, "{name}: [{lo}, {hi}]");
            assert!((lo - want).abs() < 1e-5, "{name}: {lo} vs {want}");
        }
        assert!((r.margin.unwrap() - (d - 26.846215)).abs() < 1e-5);
    }
}

#[test]
fn plad01_at_h_0_02_is_proved_and_certified() {
    let sys = spec("plad01-bnd30", &[("h", "0.02")]);
    let r = verify(&sys, "bnd30");
    assert_eq!(r.outcome, Outcome::Proved);
    let w = worst(&sys, &r, 30.0);
    assert!(w.iter().all(|(lo, hi)| hi - lo <= 1e-3), "{w:?}");
    assert!((w[0].0 - -26.8466).abs() < 1e-3, "{w:?}");
}

#[test]
fn a_tighter_bound_is_refuted_with_a_replayed_run() {
    let sys = spec("plad01-bnd30", &[]);
    let r = verify(&sys, "always (e1 >= -26.8 and e2 >= -26.8 and e3 >= -26.8)");
    assert_eq!(r.outcome, Outcome::Refuted);
    let c = r.counterexample.unwrap();
    // Replay from the recorded plan: the same run, violating at the same step.
    let sim = LinearSim::new(&sys);
    let again = simulate(
        &sys,
        &sim,
        &c.trace.states[0],
        &c.trace.inputs,
        &c.trace.modes,
    )
    .unwrap();
    assert_eq!(again, c.trace);
    let e1 = again
        .states
        .iter()
        .map(|x| x[0])
        .fold(f64::INFINITY, f64::min);
    assert!(e1 < -26.8 && (e1 - -26.846215).abs() < 1e-5, "{e1}");
    // Bang-bang: every input is an end of [-9, 1].
    assert!(c.trace.inputs.iter().all(|u| u[0] == -9.0 || u[0] == 1.0));
}

#[test]
fn plaa01_is_proved_at_both_bounds() {
    let sys = spec("plaa01-bnd50", &[]);
    let r = verify(&sys, "bnd50");
    assert_eq!(r.outcome, Outcome::Proved);
    let sys = spec("plaa01-bnd42", &[]);
    let r = verify(&sys, "bnd42");
    // The relaxed modes keep e2 >= -40.477 (the worst run found reaches -25.354).
    assert_eq!(r.outcome, Outcome::Proved);
    assert!((r.margin.unwrap() - 1.52289).abs() < 1e-4, "{:?}", r.margin);
    let w = worst(&sys, &r, 42.0);
    assert!(w.iter().all(|(lo, hi)| lo <= hi), "{w:?}");
    assert!((w[1].0 - -40.47711).abs() < 1e-4, "{w:?}");
    // The worst switching found is worse than PLAD01's fixed one.
    assert!(w[0].1 < -27.3, "{w:?}");
}

#[test]
fn plaa01_with_fewer_kept_products_is_unknown_with_its_reason() {
    let sys = spec("plaa01-bnd42", &[]);
    let opts = LinearOptions {
        bilinear_kept: 0,
        ..LinearOptions::default()
    };
    let r = verify_linear(&sys, &property(&sys, "bnd42"), &opts).unwrap();
    assert_eq!(r.outcome, Outcome::Unknown);
    let reason = r.reason.as_deref().unwrap();
    assert!(
        reason.contains("robustness 14.67") && reason.contains("`e2 >= -42` at t = 20 s"),
        "{reason}"
    );
}

#[test]
fn any_time_switching_is_refuted_with_its_mode_sequence() {
    let sys = spec("plaa01-bnd42", &[]);
    let r = verify(&sys, "always (e1 >= -27.3)");
    assert_eq!(r.outcome, Outcome::Refuted);
    let c = r.counterexample.unwrap();
    assert!(sys.admissible(&c.trace.modes).is_ok());
    let changes = c.trace.modes.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(changes >= 1, "a switching pattern, not a constant mode");
    let e1 = c
        .trace
        .states
        .iter()
        .map(|x| x[0])
        .fold(f64::INFINITY, f64::min);
    assert!(e1 < -27.3);
}

/// Per step and state, the enclosure's `[lo, hi]`.
fn state_tube(sys: &LinearSystem) -> Vec<Vec<(f64, f64)>> {
    let steps = Steps::new(sys);
    let mut out = Vec::new();
    flowpipe(sys, &steps, &LinearOptions::default(), |_, z| {
        out.push((0..sys.n()).map(|i| z.range(&[(1.0, i)], 0.0)).collect());
        Ok(())
    })
    .unwrap();
    out
}

/// A random admissible mode sequence.
fn modes(sys: &LinearSystem, seed: &[u8]) -> Vec<usize> {
    match sys.switching {
        Switching::Fixed(_) => (0..sys.steps).map(|k| sys.fixed_mode(k).unwrap()).collect(),
        Switching::Any { .. } => {
            let mut m = 0;
            (0..sys.steps)
                .map(|k| {
                    if seed[k % seed.len()] % 7 == 0 {
                        m = (m + 1) % sys.modes.len();
                    }
                    m
                })
                .collect()
        }
    }
}

fn check_inside(
    sys: &LinearSystem,
    tube: &[Vec<(f64, f64)>],
    seed: &[u8],
    bang: bool,
) -> Result<(), TestCaseError> {
    let sim = LinearSim::new(sys);
    let pick = |k: usize, lo: f64, hi: f64| {
        let b = seed[(k * 7 + 3) % seed.len()];
        if bang {
            if b % 2 == 0 {
                lo
            } else {
                hi
            }
        } else {
            lo + (hi - lo) * f64::from(b) / 255.0
        }
    };
    let x0: Vec<f64> = sys
        .initial
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi))| pick(i, lo, hi))
        .collect();
    let inputs: Vec<Vec<f64>> = (0..sys.steps)
        .map(|k| {
            sys.inputs
                .iter()
                .enumerate()
                .map(|(j, r)| pick(k * 3 + j + 11, r.lo, r.hi))
                .collect()
        })
        .collect();
    let t = simulate(sys, &sim, &x0, &inputs, &modes(sys, seed)).unwrap();
    for (k, x) in t.states.iter().enumerate() {
        for (i, v) in x.iter().enumerate() {
            let (lo, hi) = tube[k][i];
            prop_assert!(
                lo <= *v && *v <= hi,
                "step {k} state {i}: {v} outside [{lo}, {hi}]"
            );
        }
    }
    Ok(())
}

fn cases() -> u32 {
    std::env::var("PLATOON_SOUNDNESS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(48)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    /// Random inputs in the bounds and random admissible switching on the ARCH
    /// instances: every run lies inside the enclosure, and no run of a PROVED
    /// instance violates its property.
    #[test]
    fn arch_runs_lie_in_the_enclosure(seed in proptest::collection::vec(any::<u8>(), 64..256), which in 0usize..3, bang in any::<bool>()) {
        let name = ["plad01-bnd30", "plaa01-bnd50", "plad01-bnd42"][which];
        let sys = spec(name, &[]);
        let tube = state_tube(&sys);
        check_inside(&sys, &tube, &seed, bang)?;
        let p = property(&sys, &sys.properties[0].name);
        let sim = LinearSim::new(&sys);
        let inputs: Vec<Vec<f64>> = (0..sys.steps).map(|k| vec![if seed[k % seed.len()] % 2 == 0 { -9.0 } else { 1.0 }]).collect();
        let t = simulate(&sys, &sim, &[0.0; 9], &inputs, &modes(&sys, &seed)).unwrap();
        prop_assert!(t.evaluate(&p).satisfied, "a run of a PROVED instance violates it");
    }

    /// Random small systems (2-4 states, 1-2 inputs, 1-3 modes, any switching,
    /// an initial box, steps of 0.05 to 0.5): every run lies inside the enclosure.
    #[test]
    fn random_systems_lie_in_the_enclosure(
        n in 2usize..5, p in 1usize..3, m in 1usize..4, any_time in any::<bool>(),
        coefs in proptest::collection::vec(-30i32..30, 3 * 4 * 4 + 3 * 4 * 2),
        hk in 1u32..11, seed in proptest::collection::vec(any::<u8>(), 64..128), bang in any::<bool>())
    {
        let text = random_system(n, p, m, any_time, &coefs, f64::from(hk) * 0.05);
        let sys = load_linear("random", &text, &[]).unwrap();
        let tube = state_tube(&sys);
        check_inside(&sys, &tube, &seed, bang)?;
    }

    /// The same random systems on 10 steps (24 under fixed switching): the exact costate search's
    /// certified worst of x0 and -x1 (`linear/costate.rs`), over the steps' boxes or their
    /// zonotopes reduced to 1 to 1000 generators, is at or below their values on every sampled run.
    #[test]
    fn random_systems_stay_above_the_certified_worst(
        n in 2usize..5, p in 1usize..3, m in 1usize..4, any_time in any::<bool>(),
        coefs in proptest::collection::vec(-30i32..30, 3 * 4 * 4 + 3 * 4 * 2),
        hk in 1u32..11, seed in proptest::collection::vec(any::<u8>(), 64..128), bang in any::<bool>(),
        gens in proptest::sample::select(vec![0usize, 1, 3, 9, 1000]))
    {
        let h = f64::from(hk) * 0.05;
        let text = random_system(n, p, m, any_time, &coefs, h);
        // Fixed switching changes mode every 10 steps: keep its switches.
        let steps = if any_time || m == 1 { 10.0 } else { 24.0 };
        let horizon = format!("{}", platoon_model::model::round_time(steps * h, h));
        let sys = load_linear("random", &text, &[("T".into(), horizon)]).unwrap();
        let prop = property(&sys, "always (x0 >= -1000 and x1 <= 1000)");
        // The search bounds over the boxes (0) or over zonotopes of a few to every generator.
        let opts = LinearOptions { exact_budget: 1 << 12, exact_generators: gens, ..LinearOptions::default() };
        let Ok(r) = verify_linear(&sys, &prop, &opts) else {
            return Err(TestCaseError::reject("the enclosure diverges"));
        };
        let sim = LinearSim::new(&sys);
        let pick = |k: usize, lo: f64, hi: f64| {
            let b = seed[(k * 5 + 1) % seed.len()];
            if bang { if b % 2 == 0 { lo } else { hi } } else { lo + (hi - lo) * f64::from(b) / 255.0 }
        };
        let x0: Vec<f64> = sys.initial.iter().enumerate().map(|(i, &(lo, hi))| pick(i, lo, hi)).collect();
        let inputs: Vec<Vec<f64>> = (0..sys.steps)
            .map(|k| sys.inputs.iter().enumerate().map(|(j, u)| pick(k * 3 + j + 7, u.lo, u.hi)).collect())
            .collect();
        let t = simulate(&sys, &sim, &x0, &inputs, &modes(&sys, &seed)).unwrap();
        let values = t.atom_trace(&prop);
        for w in &r.worst {
            prop_assert!(w.lower <= w.achieved, "{w:?}");
            for k in 0..values.len() {
                let v = values.value(w.atom, k);
                prop_assert!(v >= w.lower, "atom {} step {k}: {v} below the certified {}", w.atom, w.lower);
            }
        }
    }
}

fn random_system(n: usize, p: usize, m: usize, any_time: bool, c: &[i32], h: f64) -> String {
    let states: Vec<String> = (0..n).map(|i| format!("\"x{i}\"")).collect();
    let mut s = format!(
        "kind = \"linear\"\nh = {h}\nT = {}\nstates = [{}]\n",
        40.0 * h,
        states.join(", ")
    );
    for j in 0..p {
        s += &format!(
            "[[input]]\nname = \"u{j}\"\nlo = -{}\nhi = {}\n",
            1 + j,
            2 * j + 1
        );
    }
    s += "[initial]\nx0 = [-0.5, 1.25]\n";
    let mut k = 0;
    let mut next = || {
        k += 1;
        f64::from(c[k % c.len()]) / 10.0
    };
    for mode in 0..m {
        let a: Vec<String> = (0..n)
            .map(|i| {
                let row: Vec<String> = (0..n)
                    .map(|j| format!("{}", next() - if i == j { 1.5 } else { 0.0 }))
                    .collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        let b: Vec<String> = (0..n)
            .map(|_| {
                format!(
                    "[{}]",
                    (0..p)
                        .map(|_| format!("{}", next()))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        s += &format!(
            "[[mode]]\nname = \"m{mode}\"\nA = [{}]\nB = [{}]\n",
            a.join(", "),
            b.join(", ")
        );
    }
    if any_time || m == 1 {
        s += "[switching]\nkind = \"any\"\n";
    } else {
        let at: Vec<String> = (0..m).map(|i| format!("{}", (i * 10) as f64 * h)).collect();
        let names: Vec<String> = (0..m).map(|i| format!("\"m{i}\"")).collect();
        s += &format!(
            "[switching]\nkind = \"fixed\"\nat = [{}]\nmodes = [{}]\n",
            at.join(", "),
            names.join(", ")
        );
    }
    s
}
