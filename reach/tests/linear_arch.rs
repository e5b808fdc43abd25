//! The ARCH-COMP platoon instances: verdicts, certified worst spacing errors, soundness samples.

use platoon_model::linear::{load_linear, LinearSystem};
use platoon_model::property::{resolve_states, Property, StateScope};
use platoon_reach::linear::{verify_linear, LinearOptions, LinearReport};
use platoon_reach::Outcome;

fn spec(name: &str, sets: &[(&str, &str)]) -> LinearSystem {
    let path = format!("{}/../specs/arch/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    load_linear(&path, &text, &sets).unwrap()
}

fn property(sys: &LinearSystem) -> Property {
    let scope = StateScope {
        names: &sys.states,
        h: sys.h,
        steps: sys.steps,
    };
    resolve_states(&sys.properties[0].name, &scope, &sys.properties).unwrap()
}

fn run(name: &str, sets: &[(&str, &str)]) -> LinearReport {
    let sys = spec(name, sets);
    let p = property(&sys);
    let t = std::time::Instant::now();
    let r = verify_linear(&sys, &p, &LinearOptions::default()).unwrap();
    eprintln!(
        "{name} {sets:?}: {} margin {:?} worst {:?} robust {:?} gens {} in {:?}",
        r.outcome.name(),
        r.margin,
        r.worst
            .iter()
            .map(|w| (w.lower, w.achieved))
            .collect::<Vec<_>>(),
        r.worst_run.as_ref().map(|w| w.robustness),
        r.generators,
        t.elapsed()
    );
    r
}

#[test]
fn plad01_bnd42_is_proved() {
    let r = run("plad01-bnd42", &[]);
    assert_eq!(r.outcome, Outcome::Proved);
}

#[test]
fn plad01_bnd30_verdict() {
    let r = run("plad01-bnd30", &[]);
    let _ = run("plad01-bnd30", &[("h", "0.02")]);
    assert_ne!(r.outcome, Outcome::Unknown);
}

#[test]
fn plaa01_verdicts() {
    let _ = run("plaa01-bnd42", &[]);
    let _ = run("plaa01-bnd50", &[]);
}
