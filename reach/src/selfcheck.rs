//! Self-checks: a few simulated runs of every box the engine is about to call
//! proved must lie inside that box's own enclosure. Cheap (a run costs
//! microseconds, an enclosure milliseconds), and it turns a soundness bug into
//! an error instead of a PROVED that the simulator contradicts.

use crate::error::Escape;
use crate::spec::{Spec, Tube};
use crate::verify::atom_trace;
use platoon_model::property::AtomBounds;
use platoon_model::{AttackValue, Model, Param, ParamId};
use std::sync::Arc;

/// How many pseudo-random points a proved box is checked at, besides its
/// centre and its two extreme corners.
pub const RANDOM_SAMPLES: usize = 2;

/// Named sample points of a box: its centre, its lower and upper corners and
/// `random` pseudo-random points (endpoints drawn often). Each-step attackers
/// take their midpoint, their lower and their upper bound at every step, and
/// random bang-bang sequences at the random points.
pub fn samples(m: &Model, random: usize, seed: u64) -> Vec<(String, Model)> {
    let mut rng = SplitMix(seed);
    let mut out = vec![
        ("centre".to_string(), point(m, &mut |_| 0.5)),
        ("lower corner".to_string(), point(m, &mut |_| 0.0)),
        ("upper corner".to_string(), point(m, &mut |_| 1.0)),
    ];
    for i in 0..random {
        out.push((
            format!("random point {}", i + 1),
            point(m, &mut |bang| rng.pick(bang)),
        ));
    }
    out
}

/// The box's model with every range replaced by `lo + u (hi - lo)`, `u` from `pick`
/// (called with `true` for an each-step value, which favours the bounds).
fn point(m: &Model, pick: &mut dyn FnMut(bool) -> f64) -> Model {
    let mut c = m.clone();
    for id in m.uncertain() {
        let p = m.param(id);
        let at = |u: f64| (p.lo() + u * (p.hi() - p.lo())).clamp(p.lo(), p.hi());
        match id {
            ParamId::AttackValue(j) if matches!(m.attacks[j].value, AttackValue::EachStep(..)) => {
                let seq: Vec<f64> = (0..=m.steps).map(|_| at(pick(true))).collect();
                c.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
            }
            id => c.set_param(id, Param::Point(at(pick(false)))),
        }
    }
    c
}

/// Simulates every sample of the box `m` and checks each atom at each step
/// against `atoms`, the enclosure computed for that box.
pub fn check_box<S: Spec>(m: &Model, spec: &S, atoms: &Tube, seed: u64) -> Result<(), Box<Escape>> {
    for (label, sample) in samples(m, RANDOM_SAMPLES, seed) {
        check_sample(&label, &sample, m, spec, atoms)?;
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

/// A small deterministic generator (SplitMix64): self-checks are reproducible.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in [0, 1]: an endpoint with probability 0.3 (0.8 for `bang`).
    fn pick(&mut self, bang: bool) -> f64 {
        let u = (self.next() >> 11) as f64 / (1u64 << 53) as f64;
        let ends = if bang { 0.8 } else { 0.3 };
        if u < ends / 2.0 {
            0.0
        } else if u > 1.0 - ends / 2.0 {
            1.0
        } else {
            (u - ends / 2.0) / (1.0 - ends)
        }
    }
}
