//! The exact worst search of switched linear systems (`linear/costate.rs`):
//! brackets that contain the brute-force optimum over every mode sequence
//! (bang-bang inputs are optimal for a fixed sequence), are tight where the
//! search closes, and lie below every sampled simulator run.

use platoon_model::linear::{load_linear, LinearSystem};
use platoon_model::property::{resolve_states, Direction, Property, StateScope};
use platoon_reach::linear::step::Steps;
use platoon_reach::linear::witness::{bang_bang, Goal};
use platoon_reach::linear::{verify_linear, ExactSearch, LinearOptions, LinearReport};
use platoon_sim::linear::simulate;
use proptest::prelude::*;

fn arch(name: &str, sets: &[(&str, &str)]) -> LinearSystem {
    let path = format!("{}/../specs/arch/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    load(name, &text, sets)
}

fn load(name: &str, text: &str, sets: &[(&str, &str)]) -> LinearSystem {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    load_linear(name, text, &sets).unwrap()
}

fn property(sys: &LinearSystem) -> Property {
    let scope = StateScope {
        names: &sys.states,
        h: sys.h,
        steps: sys.steps,
    };
    resolve_states(&sys.properties[0].name, &scope, &sys.properties).unwrap()
}

fn verify(sys: &LinearSystem, opts: &LinearOptions) -> (Property, LinearReport) {
    let p = property(sys);
    let r = verify_linear(sys, &p, opts).unwrap();
    (p, r)
}

/// The smallest value of atom `a`'s expression over every step and every
/// mode sequence (2^steps of them), each with its optimal bang-bang inputs.
fn brute_force(sys: &LinearSystem, p: &Property, a: usize) -> f64 {
    let steps = Steps::new(sys);
    let m = sys.modes.len();
    let mut best = f64::INFINITY;
    let total = m.pow(sys.steps as u32);
    for code in 0..total {
        let mut c = code;
        let modes: Vec<usize> = (0..sys.steps)
            .map(|_| {
                let x = c % m;
                c /= m;
                x
            })
            .collect();
        for k in 1..=sys.steps {
            let goal = Goal {
                terms: p.atoms()[a].terms().to_vec(),
                step: k,
                direction: Direction::Minimize,
            };
            best = best.min(bang_bang(sys, &steps.sim, &modes, &goal).value);
        }
    }
    best
}

const TWO_MODES: &str = r#"
kind = "linear"
name = "two-modes"
states = ["x", "v"]
h = 0.1
T = 1.2

[[input]]
name = "u"
lo = -1
hi = 0.5

[initial]
x = 0

[[mode]]
name = "soft"
A = [[0, 1], [-2, -0.5]]
B = [[0], [1]]

[[mode]]
name = "stiff"
A = [[0, 1], [-6, -3]]
B = [[0], [2]]

[switching]
kind = "any"

[[property]]
name = "floor"
formula = "always (x >= -1)"
"#;

#[test]
fn a_small_switched_system_matches_the_brute_force_over_every_mode_sequence() {
    let sys = load("two-modes", TWO_MODES, &[]);
    let opts = LinearOptions {
        exact_budget: 1 << 20,
        ..LinearOptions::default()
    };
    let (p, r) = verify(&sys, &opts);
    let want = brute_force(&sys, &p, 0);
    let w = &r.worst[0];
    let (lo, hi) = (
        w.lower - p.atoms()[0].constant(),
        w.achieved - p.atoms()[0].constant(),
    );
    assert!(
        lo <= want + 1e-12 && want <= hi + 1e-12,
        "[{lo}, {hi}] vs {want}"
    );
    assert!(hi - lo <= 1e-3, "[{lo}, {hi}]");
    // Without the search the zonotope's bracket is looser: the search did the work.
    let (_, z) = verify(
        &sys,
        &LinearOptions {
            exact_budget: 0,
            ..opts
        },
    );
    assert!(z.worst[0].lower < w.lower, "{:?} vs {:?}", z.worst[0], w);
}

#[test]
fn plaa01_on_one_second_is_certified_to_1e3_and_contains_the_brute_force() {
    let sys = arch("plaa01-bnd42", &[("T", "1")]);
    let opts = LinearOptions {
        exact_budget: 1 << 16,
        ..LinearOptions::default()
    };
    let (p, r) = verify(&sys, &opts);
    for w in &r.worst {
        let c = p.atoms()[w.atom].constant();
        let want = brute_force(&sys, &p, w.atom);
        let (lo, hi) = (w.lower - c, w.achieved - c);
        assert!(
            lo <= want + 1e-12 && want <= hi + 1e-12,
            "atom {}: [{lo}, {hi}] vs {want}",
            w.atom
        );
        assert!(hi - lo <= 1e-3, "atom {}: [{lo}, {hi}]", w.atom);
    }
    // Over the steps' boxes alone the search also closes, with more pairs: the
    // zonotopes cut what the boxes cannot (on e1, 2046 pairs against a handful).
    let (_, b) = verify(
        &sys,
        &LinearOptions {
            exact_generators: 0,
            ..opts
        },
    );
    let pairs = |r: &LinearReport, a: usize| match r.worst[a].search {
        ExactSearch::Closed { pairs } => pairs,
        s => panic!("atom {a}: {s:?}"),
    };
    for a in 0..r.worst.len() {
        let c = p.atoms()[a].constant();
        let want = brute_force(&sys, &p, a);
        assert!(b.worst[a].lower - c <= want + 1e-12, "atom {a}");
        assert!(
            pairs(&r, a) <= pairs(&b, a),
            "atom {a}: {} vs {}",
            pairs(&r, a),
            pairs(&b, a)
        );
    }
    assert!(
        pairs(&r, 0) * 10 < pairs(&b, 0),
        "{} vs {}",
        pairs(&r, 0),
        pairs(&b, 0)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Every simulated run (random modes, inputs anywhere in their range)
    /// keeps every atom at or above its certified worst.
    #[test]
    fn no_sampled_run_goes_below_the_certified_worst(
        modes in proptest::collection::vec(0usize..2, 12),
        inputs in proptest::collection::vec(0.0f64..=1.0, 12),
        plaa in proptest::bool::ANY,
    ) {
        let sys = if plaa { arch("plaa01-bnd42", &[("T", "1.2")]) } else { load("two-modes", TWO_MODES, &[]) };
        let opts = LinearOptions { exact_budget: 1 << 14, ..LinearOptions::default() };
        let (p, r) = verify(&sys, &opts);
        let steps = Steps::new(&sys);
        let (lo, hi) = (sys.inputs[0].lo, sys.inputs[0].hi);
        let u: Vec<Vec<f64>> = inputs.iter().map(|&t| vec![(lo + t * (hi - lo)).clamp(lo, hi)]).collect();
        let run = simulate(&sys, &steps.sim, &vec![0.0; sys.n()], &u, &modes).unwrap();
        let values = run.atom_trace(&p);
        for w in &r.worst {
            for s in 0..values.len() {
                prop_assert!(values.value(w.atom, s) >= w.lower, "atom {} step {s}: {} < {}", w.atom, values.value(w.atom, s), w.lower);
            }
        }
    }
}
