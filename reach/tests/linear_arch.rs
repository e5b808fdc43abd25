//! The ARCH-COMP platoon instances and random linear hybrid systems: the
//! verdicts, the certified worst spacing errors, replayed counterexamples, and
//! the containment of every sampled simulator run in the enclosure.

use platoon_model::linear::{discretise, load_linear, LinearSystem, Switching};
use platoon_model::property::{resolve_states, Direction, Property, StateScope};
use platoon_reach::linear::dense::{self, Functional, Within};
use platoon_reach::linear::dense_any;
use platoon_reach::linear::step::Steps;
use platoon_reach::linear::witness::{bang_bang, Goal};
use platoon_reach::linear::{
    flowpipe, verify_linear, LinearOptions, LinearReachError, LinearReport,
};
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

/// The worst run's switching is a local optimum: no single step's mode flip
/// (with its own bang-bang inputs) pushes the run's atom lower at its step.
#[test]
fn plaa01_worst_switching_survives_every_single_flip() {
    let sys = spec("plaa01-bnd42", &[]);
    let p = property(&sys, "bnd42");
    let r = verify_linear(&sys, &p, &LinearOptions::verdict()).unwrap();
    let run = r.worst_run.expect("a worst run");
    let goal = Goal {
        terms: p.atoms()[run.atom].terms().to_vec(),
        step: run.step,
        direction: Direction::Minimize,
    };
    let sim = LinearSim::new(&sys);
    let value = |modes: &[usize]| bang_bang(&sys, &sim, modes, &goal).value;
    let best = value(&run.trace.modes);
    // e1 at 20 s: -27.326489 (an independent local search over flips agrees).
    assert!((best - -27.326489).abs() < 1e-5, "{best}");
    for j in 0..run.step {
        let mut modes = run.trace.modes.clone();
        modes[j] = 1 - modes[j];
        let v = value(&modes);
        assert!(v >= best - 1e-9, "flipping step {j} gives {v} below {best}");
    }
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

/// Per step and state, the dense-time tube's `[lo, hi]` over the instants of
/// [kh, (k+1) h] (the last step: at T).
fn dense_state_tube(sys: &LinearSystem) -> Vec<Vec<(f64, f64)>> {
    let steps = Steps::new(sys);
    let fs: Vec<Functional> = (0..sys.n())
        .map(|i| Functional {
            terms: vec![(1.0, i)],
            constant: 0.0,
        })
        .collect();
    dense::ranges(sys, &steps, &LinearOptions::default(), &fs)
        .unwrap()
        .0
}

/// Per step and state, `[lo, hi]` of the dense flowpipe's X_k (every
/// dense-time state at the sample time k h, no instants between).
fn dense_sample_tube(sys: &LinearSystem, within: Within) -> Vec<Vec<(f64, f64)>> {
    let steps = Steps::new(sys);
    let mut out = Vec::new();
    if matches!(sys.switching, Switching::Any { .. }) {
        let any = dense_any::AnyTime::new(sys).unwrap();
        let opts = LinearOptions::default();
        dense_any::flowpipe(sys, &steps, &opts, &any, |_, z, _| {
            out.push((0..sys.n()).map(|i| z.range(&[(1.0, i)], 0.0)).collect());
            Ok(())
        })
        .unwrap();
        return out;
    }
    let modes = dense::mode_bounds(sys, &steps, within).unwrap();
    dense::flowpipe(sys, &steps, &LinearOptions::default(), &modes, |_, z, _| {
        out.push((0..sys.n()).map(|i| z.range(&[(1.0, i)], 0.0)).collect());
        Ok(())
    })
    .unwrap();
    out
}

/// A dense-time run by sub-stepping: each step of h split into `m` sub-steps
/// of h/m, each with its own input (bang-bang or random in the box) and,
/// under any-time switching, its own mode, stepped
/// by the midpoints of the rigorous discretisation for h/m. Returns, per step
/// k, the states at kh + j h/m for j = 0..=m (the sub-step states of step k,
/// both ends included).
fn substepped(sys: &LinearSystem, seed: &[u8], bang: bool, m: usize) -> Vec<Vec<Vec<f64>>> {
    let (n, p) = (sys.n(), sys.p());
    // The simulator's step, on the matrices of h/m.
    let d: Vec<_> = sys
        .modes
        .iter()
        .map(|md| discretise(&md.a, &md.b, n, p, sys.h / m as f64))
        .collect();
    let sub = platoon_sim::linear::LinearSim::from_discretised(sys, &d);
    let pick = |k: usize, lo: f64, hi: f64| {
        let b = seed[(k * 7 + 3) % seed.len()];
        let b2 = seed[(k * 13 + 5) % seed.len()];
        if bang {
            if (b ^ b2) % 2 == 0 {
                lo
            } else {
                hi
            }
        } else {
            lo + (hi - lo) * f64::from(b ^ b2) / 255.0
        }
    };
    let mut x: Vec<f64> = sys
        .initial
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi))| pick(i, lo, hi))
        .collect();
    let mut out = Vec::new();
    // Any-time switching: a mode per sub-step, kept for 1.5 steps on average
    // (a run that averages the modes stays near the mean mode's), switched
    // within the steps too; `seed[0]` odd chatters every sub-step instead.
    let mut mode = 0;
    let chatter = seed[0] % 2 == 1;
    for k in 0..sys.steps {
        let mut within = vec![x.clone()];
        for j in 0..m {
            let b = seed[((k * m + j) * 11 + 1) % seed.len()];
            if chatter || b % 15 == 0 {
                mode = (mode + 1 + usize::from(b) % 2) % sys.modes.len();
            }
            let mode = sys.fixed_mode(k).unwrap_or(mode);
            let u: Vec<f64> = sys
                .inputs
                .iter()
                .enumerate()
                .map(|(q, r)| pick((k * m + j) * 3 + q + 11, r.lo, r.hi))
                .collect();
            x = sub.step(&x, mode, &u);
            within.push(x.clone());
        }
        out.push(within);
    }
    out.push(vec![x]);
    out
}

/// Every sub-step state of a dense-time run lies in its step's dense tube.
/// The tolerance 1e-9 (1 + |v|) is for the sub-stepping's own error only: its
/// matrices are the midpoints of enclosures for h/m (not the exact e^{A h/m},
/// off by up to their radii, ~1e-16 relative) and m times as many f64 steps
/// round, unlike the simulator whose rounding the tube encloses; over a few
/// thousand stable sub-steps that is far below 1e-9 relative, and far below
/// what the dense tube adds to the sampled one (1e-3 and more).
/// The states at the sample times lie in the dense flowpipe's X_k itself
/// (which needs the input-variation box: `samples`, from [`dense_sample_tube`]).
fn check_dense_inside(
    sys: &LinearSystem,
    tube: &[Vec<(f64, f64)>],
    samples: &[Vec<(f64, f64)>],
    seed: &[u8],
    bang: bool,
) -> Result<(), TestCaseError> {
    let run = substepped(sys, seed, bang, 10);
    let inside = |v: f64, (lo, hi): (f64, f64)| {
        let tol = 1e-9 * (1.0 + v.abs());
        lo - tol <= v && v <= hi + tol
    };
    for (k, within) in run.iter().enumerate() {
        for (j, x) in within.iter().enumerate() {
            for (i, &v) in x.iter().enumerate() {
                prop_assert!(
                    inside(v, tube[k][i]),
                    "step {k} sub-step {j} state {i}: {v} outside {:?}",
                    tube[k][i]
                );
            }
        }
        for (i, &v) in within[0].iter().enumerate() {
            prop_assert!(
                inside(v, samples[k][i]),
                "t = {k} h, state {i}: {v} outside the dense X_k {:?}",
                samples[k][i]
            );
        }
    }
    Ok(())
}

/// A rotation at 20 rad/s, driven in its second state by |u| <= 1, over 1 s
/// in steps of 0.1 s: e^{Aτ} B = (sin 20τ, cos 20τ) changes sign within a step
/// (at τ = π/40), so an input that changes sign there (which no zero-order
/// hold does) drives x2 beyond every sampled state at the very first sample.
fn rotation(time: &str) -> LinearSystem {
    let text = format!(
        "kind = \"linear\"\nh = 0.1\nT = 1\nstates = [\"x1\", \"x2\"]\ntime = \"{time}\"\n[[input]]\nname = \"u\"\nlo = -1\nhi = 1\n[[mode]]\nname = \"m\"\nA = [[0, 20], [-20, 0]]\nB = [[0], [1]]\n[switching]\nkind = \"fixed\"\nat = [0]\nmodes = [\"m\"]\n"
    );
    load_linear("rotation", &text, &[]).unwrap()
}

#[test]
fn a_dense_run_leaves_the_sampled_enclosure_and_stays_in_the_dense_one() {
    let sys = rotation("dense");
    let sampled = state_tube(&rotation("sampled"));
    let dense = dense_state_tube(&sys);
    let samples = dense_sample_tube(&sys, Within::Lens);
    let boxed = dense_sample_tube(&sys, Within::Box);
    // u = -1 on [0, 0.02) and +1 on [0.02, 0.1): x2(0.1) = ∫_0^0.08 cos 20τ dτ - ∫_0.08^0.1 cos 20τ dτ
    // = (2 sin 1.6 - sin 2) / 20 = 0.054491, beyond the sampled sup sin(2) / 20 = 0.045465.
    let mut seed = vec![0u8; 64];
    let run = {
        let d = discretise(&sys.modes[0].a, &sys.modes[0].b, 2, 1, 0.01);
        let (phi, gam) = (d.phi.mid(), d.gamma.mid());
        let mut x = vec![0.0, 0.0];
        for j in 0..10 {
            let u = if j < 2 { -1.0 } else { 1.0 };
            x = vec![
                phi[0] * x[0] + phi[1] * x[1] + gam[0] * u,
                phi[2] * x[0] + phi[3] * x[1] + gam[1] * u,
            ];
        }
        x
    };
    let want = (2.0 * 1.6f64.sin() - 2.0f64.sin()) / 20.0;
    assert!((run[1] - want).abs() < 1e-4, "{} vs {want}", run[1]);
    let (lo, hi) = sampled[1][1];
    assert!(
        run[1] > hi + 5e-3,
        "the sampled tube [{lo}, {hi}] holds {}",
        run[1]
    );
    let (lo, hi) = dense[1][1];
    assert!(
        lo <= run[1] && run[1] <= hi,
        "{} outside the dense [{lo}, {hi}]",
        run[1]
    );
    // At the sample time itself it is in the dense X_1 (the sampled step made dense), by
    // either enclosure of the inputs' variation.
    for (t, how) in [(&samples, "lens"), (&boxed, "box")] {
        let (lo, hi) = t[1][1];
        assert!(
            lo <= run[1] && run[1] <= hi,
            "{} outside the dense X_1 [{lo}, {hi}] ({how})",
            run[1]
        );
    }
    // (The dense tube is loose here, [-1.33, 1.33]: h ‖A‖ = 2, a rotation by 2 rad per
    // step, is far from what its first-order segment and series remainders are made for.)
    // The same kind of run from the sub-stepping generator stays inside the dense tube.
    seed[0] = 1;
    check_dense_inside(&sys, &dense, &samples, &seed, true).unwrap();
}

/// The double integrator x1' = x2, x2' = u, |u| <= 1, h = 0.1: e^{Aτ} B = (τ, 1)
/// has no second derivative, so the lens (dense.rs, `Within::Lens`) is all
/// that encloses the inputs' variation. Along d = (1, -h/4), d^T e^{Aτ} B =
/// τ - h/4 changes sign at τ = h/4: its sup over dense inputs at t = h is
/// ∫|τ - h/4| dτ = 10 h²/32 = 0.003125, over held inputs h²/4 = 0.0025; the
/// lens's support there is (1/4 + 1/16) h² = 0.003125, exactly, and without
/// its third generator 0.0025.
#[test]
fn the_lens_holds_the_extreme_dense_run_of_the_double_integrator() {
    let text = |time: &str| {
        format!(
        "kind = \"linear\"\nh = 0.1\nT = 0.5\nstates = [\"x1\", \"x2\"]\ntime = \"{time}\"\n[[input]]\nname = \"u\"\nlo = -1\nhi = 1\n[[mode]]\nname = \"m\"\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\n[switching]\nkind = \"fixed\"\nat = [0]\nmodes = [\"m\"]\n"
    )
    };
    let sys = load_linear("double", &text("dense"), &[]).unwrap();
    let d = [(1.0, 0), (-0.025, 1)];
    // u = +1 on [0, 0.07), -1 on [0.07, 0.1) (τ = 0.1 - s below 0.03: -1):
    // d^T x(h) = ∫_0.03^0.1 (τ - 0.025) dτ - ∫_0^0.03 (τ - 0.025) dτ = 0.0031.
    let dd = discretise(&sys.modes[0].a, &sys.modes[0].b, 2, 1, 0.01);
    let (phi, gam) = (dd.phi.mid(), dd.gamma.mid());
    let mut x = [0.0f64, 0.0];
    for j in 0..10 {
        let u = if j < 7 { 1.0 } else { -1.0 };
        x = [
            phi[0] * x[0] + phi[1] * x[1] + gam[0] * u,
            phi[2] * x[0] + phi[3] * x[1] + gam[1] * u,
        ];
    }
    let v = x[0] - 0.025 * x[1];
    assert!((v - 0.0031).abs() < 1e-12, "{v}");
    let at_h = |sys: &LinearSystem, within: Option<Within>| {
        let steps = Steps::new(sys);
        let mut r = (0.0, 0.0);
        let mut keep = |k: usize, z: &platoon_reach::linear::Zonotope| {
            if k == 1 {
                r = z.range(&d, 0.0);
            }
        };
        match within {
            Some(w) => {
                let modes = dense::mode_bounds(sys, &steps, w).unwrap();
                dense::flowpipe(sys, &steps, &LinearOptions::default(), &modes, |k, z, _| {
                    keep(k, z);
                    Ok(())
                })
                .unwrap();
            }
            None => flowpipe(sys, &steps, &LinearOptions::default(), |k, z| {
                keep(k, z);
                Ok(())
            })
            .unwrap(),
        }
        r
    };
    let sampled = at_h(&load_linear("double", &text("sampled"), &[]).unwrap(), None);
    assert!(
        sampled.1 < 0.0025 + 1e-9 && v > sampled.1 + 5e-4,
        "{sampled:?}"
    );
    for w in [Within::Lens, Within::Box] {
        let (lo, hi) = at_h(&sys, Some(w));
        assert!(lo <= v && v <= hi, "{w:?}: {v} outside [{lo}, {hi}]");
    }
    // The lens is tight here: its bound is the dense sup 0.003125 (up to rounding).
    let (_, hi) = at_h(&sys, Some(Within::Lens));
    assert!(hi < 0.003125 + 1e-9, "{hi}");
}

#[test]
fn plad01_in_dense_time_is_proved_below_the_sampled_margin() {
    for (name, d) in [("plad01-bnd42", 42.0), ("plad01-bnd30", 30.0)] {
        let sys = spec(name, &[("time", "dense")]);
        let r = verify(&sys, &sys.properties[0].name);
        assert_eq!(r.outcome, Outcome::Proved, "{name}");
        let m = r.margin.unwrap();
        let sampled = d - 26.846215;
        assert!(
            m > 0.0 && m < sampled - 1e-3,
            "{name}: {m} vs sampled {sampled}"
        );
        // Every worst bracket holds the sampled worst run's value: [dense bound, replayed].
        for w in &r.worst {
            assert!(w.lower <= w.achieved, "{w:?}");
        }
        assert!(
            (r.worst[0].achieved - (-26.846215 + d)).abs() < 1e-5,
            "{:?}",
            r.worst[0]
        );
    }
    // The lens (the default) is tighter than the design note's box on PLAD01: the
    // lowest e1 over the dense tube.
    let sys = spec("plad01-bnd42", &[("time", "dense")]);
    let e1 = [Functional {
        terms: vec![(1.0, 0)],
        constant: 0.0,
    }];
    let low = |w: Within| {
        let (t, _) =
            dense::ranges_with(&sys, &Steps::new(&sys), &LinearOptions::default(), &e1, w).unwrap();
        t.iter().map(|r| r[0].0).fold(f64::INFINITY, f64::min)
    };
    let (lens, boxed) = (low(Within::Lens), low(Within::Box));
    assert!(
        lens > boxed + 0.5 && lens < -26.846215,
        "lens {lens}, box {boxed}"
    );
    // What dense time does not cover is refused with its reason.
    let sys = spec("plad01-bnd42", &[("time", "dense")]);
    let p = property(&sys, "eventually (e1 <= -1)");
    let e = verify_linear(&sys, &p, &LinearOptions::default()).unwrap_err();
    assert!(e.to_string().contains("covers invariants only"), "{e}");
}

/// Two rotations at ±5 rad/s switched at any instant, from x = (1, 0): every
/// state at k h is a rotation by some angle in [-5 k h, 5 k h] (the modes
/// commute), and every such state is reached (a mode per stretch). The
/// relaxation's first-order lens alone gives a segment `x_k ± h Δ x_k`; the
/// arc's `1 - cos θ` is what the box of the state's motion within a step
/// (second order) must hold: with h = 0.1 it is 0.12 at the first step.
#[test]
fn dense_any_time_rotations_keep_the_whole_arc() {
    let text = "kind = \"linear\"\nh = 0.1\nT = 0.6\nstates = [\"x1\", \"x2\"]\ntime = \"dense\"\n[[input]]\nname = \"u\"\nlo = 0\nhi = 0\n[initial]\nx1 = 1\n[[mode]]\nname = \"ccw\"\nA = [[0, 5], [-5, 0]]\nB = [[0], [0]]\n[[mode]]\nname = \"cw\"\nA = [[0, -5], [5, 0]]\nB = [[0], [0]]\n[switching]\nkind = \"any\"\n";
    let sys = load_linear("rotations", text, &[]).unwrap();
    let samples = dense_sample_tube(&sys, Within::Lens);
    for (k, row) in samples.iter().enumerate() {
        let reach = 5.0 * 0.1 * k as f64;
        for j in 0..=40 {
            let theta = reach * (f64::from(j) / 20.0 - 1.0);
            let x = [theta.cos(), -theta.sin()];
            for (i, v) in x.iter().enumerate() {
                let (lo, hi) = row[i];
                assert!(
                    lo <= *v && *v <= hi,
                    "step {k}, angle {theta}: x{i} = {v} outside [{lo}, {hi}]"
                );
            }
        }
    }
    // Not wildly loose at the first step: x1 in [cos 0.5, 1] widened by second-order terms.
    let (lo, _) = samples[1][0];
    assert!(lo > 0.7, "{lo}");
}

/// PLAA01 in dense time (switching at any instant, inputs varying within the
/// steps): at h = 0.05 BND50 is PROVED and the bounds sit below the sampled
/// ones (the dense set is larger and its enclosure pays for the instants).
#[test]
fn plaa01_in_dense_time_is_proved_at_bnd50_below_the_sampled_bounds() {
    let sampled = spec("plaa01-bnd50", &[("h", "0.05")]);
    let dense = spec("plaa01-bnd50", &[("time", "dense"), ("h", "0.05")]);
    let rs = verify(&sampled, "bnd50");
    let rd = verify(&dense, "bnd50");
    assert_eq!(rd.outcome, Outcome::Proved, "{:?}", rd.reason);
    let (ms, md) = (rs.margin.unwrap(), rd.margin.unwrap());
    assert!(md > 4.0 && md < ms - 1.0, "dense {md}, sampled {ms}");
    // The worst runs replayed (held inputs, a mode per step) are dense runs too.
    for (s, d) in rs.worst.iter().zip(&rd.worst) {
        assert!(d.lower < s.lower && d.lower <= d.achieved, "{s:?} {d:?}");
    }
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

    /// Dense-time runs (sub-stepped, ten inputs per step, bang-bang or random,
    /// and under any-time switching a mode per sub-step) of PLAD01 (h = 0.1 and
    /// 0.05), PLAA01 (h = 0.1 on 6 s, 0.05 on 3 s), the fast rotation and
    /// random small systems with fixed or any-time switching lie in the dense
    /// tube at every sub-step, and in the dense flowpipe's X_k at the sample times.
    #[test]
    fn dense_runs_lie_in_the_dense_tube(
        seed in proptest::collection::vec(any::<u8>(), 64..256), which in 0usize..7, bang in any::<bool>(),
        n in 2usize..5, p in 1usize..3, m in 2usize..4,
        coefs in proptest::collection::vec(-30i32..30, 3 * 4 * 4 + 3 * 4 * 2), hk in 1u32..5)
    {
        let sys = match which {
            0 => spec("plad01-bnd42", &[("time", "dense")]),
            1 => spec("plad01-bnd30", &[("time", "dense"), ("h", "0.05")]),
            2 => rotation("dense"),
            3 => spec("plaa01-bnd42", &[("time", "dense"), ("T", "6")]),
            4 => spec("plaa01-bnd50", &[("time", "dense"), ("h", "0.05"), ("T", "3")]),
            _ => {
                let any_time = which == 6;
                let text = random_system(n, p, m, any_time, &coefs, f64::from(hk) * 0.05);
                let Ok(sys) = load_linear("random", &text, &[("time".into(), "dense".into())]) else {
                    return Err(TestCaseError::reject("h ‖A‖ too large for the dense bounds"));
                };
                sys
            }
        };
        let steps = Steps::new(&sys);
        let fs: Vec<Functional> = (0..sys.n()).map(|i| Functional { terms: vec![(1.0, i)], constant: 0.0 }).collect();
        let Ok((tube, _)) = dense::ranges(&sys, &steps, &LinearOptions::default(), &fs) else {
            return Err(TestCaseError::reject("the enclosure diverges or h ‖A‖ is too large"));
        };
        let samples = dense_sample_tube(&sys, Within::default());
        check_dense_inside(&sys, &tube, &samples, &seed, bang)?;
        // Any-time switching: the worst runs (bang-bang, a mode per step, pushed
        // by costates) are checked against the dense tube by `verify_linear`,
        // an escape being an error (a run of the relaxed means alone escapes).
        if matches!(sys.switching, Switching::Any { .. }) {
            let f = format!("always ({0} >= -1e9 and {0} <= 1e9 and {1} >= -1e9)", sys.states[0], sys.states[1]);
            let r = verify_linear(&sys, &property(&sys, &f), &LinearOptions::verdict());
            prop_assert!(!matches!(r, Err(LinearReachError::Escape { .. })), "{r:?}");
        }
        // The design note's input-variation box (item 1 of dense.rs) is sound too
        // (fixed switching: any-time switching always takes the lens).
        if matches!(sys.switching, Switching::Fixed(_)) {
            let boxed = dense_sample_tube(&sys, Within::Box);
            check_dense_inside(&sys, &tube, &boxed, &seed, bang)?;
        }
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
