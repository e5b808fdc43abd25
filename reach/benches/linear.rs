//! The ARCH-COMP platoon (linear hybrid, sampled and dense time): one `verify_linear`
//! per instance and step, the whole verdict (rigorous discretisation, the
//! zonotope flowpipe, the worst runs replayed by the simulator), as the CLI
//! runs it. Hylaa 2.0.2 takes 0.56 to 0.86 s per PLAD01 specification at step
//! 0.1 and 16 to 19 s at 0.02 on this machine (tools/hylaa/platoon_arch.py);
//! the target is 100 times faster.
//!
//! `cargo bench -p platoon-reach --bench linear`

use divan::black_box;
use platoon_model::linear::{load_linear, LinearSystem};
use platoon_model::property::{resolve_states, Property, StateScope};
use platoon_reach::linear::{verify_linear, LinearOptions};

fn main() {
    divan::main();
}

const SPECS: [(&str, &str); 4] = [
    (
        "plad01-bnd42",
        include_str!("../../specs/arch/plad01-bnd42.toml"),
    ),
    (
        "plad01-bnd30",
        include_str!("../../specs/arch/plad01-bnd30.toml"),
    ),
    (
        "plaa01-bnd42",
        include_str!("../../specs/arch/plaa01-bnd42.toml"),
    ),
    (
        "plaa01-bnd50",
        include_str!("../../specs/arch/plaa01-bnd50.toml"),
    ),
];

fn instance(name: &str, h: &str) -> (LinearSystem, Property) {
    instance_with(name, &[("h".into(), h.into())])
}

fn instance_with(name: &str, sets: &[(String, String)]) -> (LinearSystem, Property) {
    let text = SPECS.iter().find(|s| s.0 == name).unwrap().1;
    let sys = load_linear(name, text, sets).unwrap();
    let scope = StateScope {
        names: &sys.states,
        h: sys.h,
        steps: sys.steps,
    };
    let p = resolve_states(&sys.properties[0].name, &scope, &sys.properties).unwrap();
    (sys, p)
}

#[divan::bench(args = ["plad01-bnd42", "plad01-bnd30"], sample_count = 20)]
fn plad01_h_0_1(b: divan::Bencher, name: &str) {
    let (sys, p) = instance(name, "0.1");
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

#[divan::bench(args = ["plad01-bnd42", "plad01-bnd30"], sample_count = 5)]
fn plad01_h_0_02(b: divan::Bencher, name: &str) {
    let (sys, p) = instance(name, "0.02");
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

/// PLAD01 in dense time (`time = "dense"`: every instant, inputs varying within a step).
#[divan::bench(args = ["0.1", "0.02"], sample_count = 5)]
fn plad01_dense(b: divan::Bencher, h: &str) {
    let (sys, p) = instance_with(
        "plad01-bnd42",
        &[("h".into(), h.into()), ("time".into(), "dense".into())],
    );
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

#[divan::bench(args = ["plaa01-bnd42", "plaa01-bnd50"], sample_count = 3)]
fn plaa01_h_0_1(b: divan::Bencher, name: &str) {
    let (sys, p) = instance(name, "0.1");
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

#[divan::bench(args = ["plaa01-bnd42", "plaa01-bnd50"], sample_count = 1)]
fn plaa01_h_0_02(b: divan::Bencher, name: &str) {
    let (sys, p) = instance(name, "0.02");
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

/// PLAA01-BND42 in dense time under any-time switching (`dense_any.rs`:
/// every switching signal, the mode changing at any instant).
#[divan::bench(args = ["0.05", "0.02"], sample_count = 1)]
fn plaa01_dense(b: divan::Bencher, h: &str) {
    let (sys, p) = instance_with(
        "plaa01-bnd42",
        &[("h".into(), h.into()), ("time".into(), "dense".into())],
    );
    b.bench(|| verify_linear(black_box(&sys), &p, &LinearOptions::verdict()).unwrap());
}

/// `platoon worst arch/plaa01-bnd42` (its budget of pairs per atom) on the
/// horizons the exact search closes (every bracket within 1e-3) and on the
/// full 20 s, where it runs out of pairs and the zonotope's bounds stay.
#[divan::bench(args = ["1", "1.5", "20"], sample_count = 1)]
fn plaa01_worst(b: divan::Bencher, horizon: &str) {
    let (sys, p) = instance_with("plaa01-bnd42", &[("T".into(), horizon.into())]);
    let opts = LinearOptions {
        exact_budget: 150_000,
        ..LinearOptions::default()
    };
    b.bench(|| verify_linear(black_box(&sys), &p, &opts).unwrap());
}
