//! Self-checks: a few simulated runs of every box the engine is about to call
//! proved ([`crate::samples`]) must lie inside that box's own enclosure. Cheap (a run costs
//! microseconds, an enclosure milliseconds), and it turns a soundness bug into
//! an error instead of a PROVED that the simulator contradicts.

use crate::error::Escape;
use crate::samples::samples;
use crate::spec::{Spec, Tube};
use crate::verify::atom_trace;
use platoon_model::property::AtomBounds;
use platoon_model::Model;

/// How many points of a proved box are simulated: its centre and corners
/// (all of them for up to two parameters, else the two extreme corners and
/// random others; each-step attackers play bang-bang sequences).
pub const SAMPLES: usize = 5;

/// Simulates every sample of the box `m` and checks each atom at each step
/// against `atoms`, the enclosure computed for that box.
pub fn check_box<S: Spec>(m: &Model, spec: &S, atoms: &Tube, seed: u64) -> Result<(), Box<Escape>> {
    for s in samples(m, SAMPLES, seed) {
        check_sample(&s.label, &s.model, m, spec, atoms)?;
    }
    Ok(())
}

fn check_sample<S: Spec>(
    label: &str,
    sample: &Model,
    boxed: &Model,
    spec: &S,
    atoms: &Tube,
) -> Result<(), Box<Escape>> {
    let escape = |atom: usize, k: usize, value: f64, (lo, hi): (f64, f64)| {
        Box::new(Escape {
            sample: label.to_string(),
            formula: spec.formula(),
            atom,
            time: sample.time(k),
            value,
            lo,
            hi,
            point: describe(sample, boxed),
        })
    };
    let trace = match platoon_sim::record(sample, false) {
        Ok((trace, _)) => trace,
        // A run that cannot complete (it diverged) cannot lie inside a finite enclosure.
        Err(_) => return Err(escape(0, 0, f64::NAN, atoms.get(0, 0))),
    };
    let run = atom_trace(sample, spec, &trace);
    for k in 0..atoms.steps().min(run.steps()) {
        for a in 0..atoms.atoms() {
            let v = run.get(k, a).0;
            let (lo, hi) = atoms.get(k, a);
            if !(lo <= v && v <= hi) {
                return Err(escape(a, k, v, (lo, hi)));
            }
        }
    }
    Ok(())
}

/// `name = value` of every parameter that is a range in the box.
fn describe(sample: &Model, boxed: &Model) -> String {
    let parts: Vec<String> = boxed
        .uncertain()
        .into_iter()
        .map(|id| match sample.param(id).point() {
            Some(v) => format!("{} = {v}", boxed.param_name(id)),
            None => format!("{} = a sequence", boxed.param_name(id)),
        })
        .collect();
    if parts.is_empty() {
        "the box is a point".into()
    } else {
        parts.join(", ")
    }
}
