//! Self-checks: a few simulated runs of every box the engine is about to call
//! proved ([`crate::samples`]) must lie inside that box's own enclosure. Cheap (a run costs
//! microseconds, an enclosure milliseconds), and it turns a soundness bug into
//! an error instead of a PROVED that the simulator contradicts.

use crate::error::Escape;
use crate::samples::samples;
use crate::spec::{Spec, Tube};
use platoon_model::property::AtomBounds;
use platoon_model::Model;
use platoon_sim::Observer;
use std::ops::ControlFlow;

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
    let mut inside = Inside {
        spec,
        atoms,
        escape: None,
    };
    // A run that cannot complete (it diverged) cannot lie inside a finite enclosure.
    let ran = platoon_sim::run(sample, &mut inside);
    let found = match (ran, inside.escape) {
        (Ok(_), None) => return Ok(()),
        (_, Some(e)) => e,
        (Err(_), None) => (0, 0, f64::NAN, (f64::NAN, f64::NAN)),
    };
    let (atom, k, value, (lo, hi)) = found;
    Err(Box::new(Escape {
        sample: label.to_string(),
        formula: spec.formula(),
        atom,
        time: sample.time(k),
        value,
        lo,
        hi,
        point: describe(sample, boxed),
    }))
}

/// Whether `outputs` show an alarm in an analysis of stealthy runs only: the
/// enclosure covers a run up to its first alarm (from there the analysis
/// keeps the detected message within tolerance, the real run does not).
pub fn alarmed_under_stealth(m: &Model, outputs: &[f64]) -> bool {
    m.assume_stealthy && (0..m.detectors.len()).any(|d| outputs[m.layout.alarm(d)] > 0.5)
}

/// Checks a run's atoms against the tube step by step as the run goes (no
/// trace is kept, so a check costs what a summary run costs).
struct Inside<'a, S> {
    spec: &'a S,
    atoms: &'a Tube,
    /// (atom, step, value, its enclosure) of the first value outside.
    escape: Option<(usize, usize, f64, (f64, f64))>,
}

impl<S: Spec> Observer for Inside<'_, S> {
    fn observe(&mut self, m: &Model, k: usize, outputs: &[f64]) -> ControlFlow<()> {
        if k >= self.atoms.steps() || alarmed_under_stealth(m, outputs) {
            return ControlFlow::Break(());
        }
        for a in 0..self.atoms.atoms() {
            let v: f64 = self.spec.atom_value(m, a, outputs);
            let (lo, hi) = self.atoms.get(k, a);
            if !(lo <= v && v <= hi) {
                self.escape = Some((a, k, v, (lo, hi)));
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

/// `name = value` of every parameter that is a range in the box.
fn describe(sample: &Model, boxed: &Model) -> String {
    let mut parts: Vec<String> = boxed
        .uncertain()
        .into_iter()
        .map(|id| match sample.param(id).point() {
            Some(v) => format!("{} = {v}", boxed.param_name(id)),
            None => format!("{} = a sequence", boxed.param_name(id)),
        })
        .collect();
    parts.extend(
        boxed
            .noisy_channels()
            .into_iter()
            .map(|(i, c)| format!("{} = a sequence", boxed.noise_name(i, c))),
    );
    if parts.is_empty() {
        "the box is a point".into()
    } else {
        parts.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{shape_table, Capture, RunOptions};
    use crate::method::{AffineReach, Algorithm, Problem};
    use crate::testing::speed_plus_permanent as model;
    use platoon_model::property::AtomBounds;

    #[test]
    fn a_box_inside_its_enclosure_passes_and_a_narrowed_one_escapes() {
        let m = model(&[("attack1.value", "[0, 2]"), ("T", "30")]);
        let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
        let shapes = shape_table(&m);
        let fp = AffineReach::default().flowpipe(
            &Problem::new(&m, &spec, &shapes),
            RunOptions {
                record_outputs: false,
                capture: Capture::None,
            },
        );
        assert_eq!(check_box(&m, &spec, &fp.atoms, 1), Ok(()));
        // The same tube with every upper bound lowered below its lower bound's
        // midpoint: the runs must leave it.
        let mut narrow = Tube::with_atoms(fp.atoms.atoms());
        for k in 0..fp.atoms.steps() {
            narrow.push_step((0..fp.atoms.atoms()).map(|a| {
                let (lo, hi) = fp.atoms.get(k, a);
                (lo, lo + (hi - lo) / 4.0)
            }));
        }
        let e = check_box(&m, &spec, &narrow, 1).expect_err("an escape");
        assert!(e.value > e.hi && e.lo <= e.hi, "{e}");
        assert!(e.to_string().contains("soundness bug"), "{e}");
    }
}
