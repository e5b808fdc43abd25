//! Sound reachability of linear hybrid systems (`kind = "linear"`): a
//! zonotope per step (one fresh generator per input and step, sound order
//! reduction), the exact mode sequence under fixed switching, a convex
//! relaxation of the modes under any-time switching; verdicts with the
//! property language's three-valued semantics; counterexamples and worst runs
//! from bang-bang inputs replayed by `sim::linear`.
//!
//! Semantics: sampled time (step h), the input held over each step (exact
//! zero-order hold, Φ and Γ enclosed rigorously), modes switched at step
//! boundaries. The enclosure contains every exact run and every run of the f64
//! simulator (see `zonotope.rs`). Dense time (`time = "dense"`,
//! invariants): `dense.rs`, and `dense_any.rs` for any-time switching.

pub mod costate;
pub mod dense;
pub mod dense_any;
mod exact;
pub mod step;
pub mod witness;
pub mod zonotope;

use costate::{Costates, Enclosures};
use platoon_model::linear::{LinearSystem, Switching, TimeSemantics};
use platoon_model::property::{AtomBounds, AtomTube, Direction, Property, Truth};
use platoon_sim::linear::{simulate, LinearSimError, LinearTrace};
use step::Steps;
use witness::{search, Goal, Plan};
pub use zonotope::Zonotope;

use crate::verify::Outcome;

/// How hard to work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearOptions {
    /// Generators kept per zonotope (Girard reduction beyond).
    pub max_generators: usize,
    /// Goals (atom, step) tried for counterexamples and worst runs, per atom.
    pub goals_per_atom: usize,
    /// Seconds between moves of the error box into generators.
    pub error_flush: f64,
    /// Any-time switching: products of the step's mode symbol with earlier
    /// symbols kept as generators per step (the largest), the rest boxed.
    pub bilinear_kept: usize,
    /// The exact worst search (`costate.rs`): steps whose bound cannot go
    /// below the best replayed value less this are not searched further.
    pub exact_tolerance: f64,
    /// Costate pairs made at most per atom (0: no exact search). The search
    /// doubles its pairs per step back unless they merge or are cut, so
    /// this decides which horizons it closes (see README, ARCH section).
    pub exact_budget: usize,
    /// Generators kept per step's zonotope for the exact search's bounds
    /// (`costate.rs`; 0: the steps' boxes only; any-time switching only). On
    /// PLAA01 at 5 s, 1000 closes e1 and e2 where 144 does not (the README's
    /// ARCH section); most pairs' bounds stop after a few blocks of 32.
    pub exact_generators: usize,
    /// Whether the exact search runs when the enclosure alone proves the
    /// property (it then tightens the margin and the worst values only):
    /// `platoon worst` wants it, a verdict does not.
    pub exact_when_proved: bool,
}

impl Default for LinearOptions {
    fn default() -> Self {
        LinearOptions {
            max_generators: 10000,
            goals_per_atom: 3,
            error_flush: 1.0,
            bilinear_kept: 64,
            exact_tolerance: 2.5e-4,
            exact_budget: 4_096,
            exact_generators: 1000,
            exact_when_proved: true,
        }
    }
}

impl LinearOptions {
    /// What a verdict needs (`platoon verify`): the exact search only where
    /// the enclosure leaves the property open.
    pub fn verdict() -> Self {
        LinearOptions {
            exact_when_proved: false,
            ..LinearOptions::default()
        }
    }
}

/// What went wrong (never a verdict).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearReachError {
    #[error("the property has {atoms} atoms over {outputs} signals, the system {states} states")]
    Shape {
        atoms: usize,
        outputs: usize,
        states: usize,
    },
    #[error("{0}")]
    Dense(#[from] dense::DenseError),
    #[error("replaying a counterexample failed: {0}")]
    Replay(#[from] LinearSimError),
    #[error("the enclosure is not finite at step {step}: the system diverges")]
    Diverged { step: usize },
    /// A simulated run left the enclosure: a soundness bug, never a verdict.
    #[error("soundness self-check failed: atom {atom} of a replayed run is {value} at step {step}, outside the enclosure [{lo}, {hi}]")]
    Escape {
        atom: usize,
        step: usize,
        value: f64,
        lo: f64,
        hi: f64,
    },
}

/// A run of the simulator that violates the property (or is the worst found).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearRun {
    pub trace: LinearTrace,
    /// The property's robustness on the run (negative: violated).
    pub robustness: f64,
    /// The simulator's Boolean verdict: the run violates the property.
    pub violated: bool,
    /// Atom and step the run was pushed at.
    pub atom: usize,
    pub step: usize,
}

/// Per atom: its certified minimum-over-steps lower bound and a replayed run's value.
#[derive(Clone, Debug, PartialEq)]
pub struct AtomWorst {
    pub atom: usize,
    /// Lower bound of the atom's expression over every run and step.
    pub lower: f64,
    /// Step where that bound is attained.
    pub step: usize,
    /// The smallest value of the expression on the worst replayed run (over its steps).
    pub achieved: f64,
    /// How the exact search ended for this atom.
    pub search: ExactSearch,
}

/// How an atom's exact worst search (`costate.rs`) ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExactSearch {
    /// Not run (no budget), or not needed (the zonotope's bracket was within the tolerance).
    Off,
    /// Every step searched to the end or cut at the replayed value.
    Closed { pairs: usize },
    /// The budget of pairs ran out: the remaining steps keep the zonotope's bound.
    BudgetSpent { pairs: usize },
}

/// The verdict on one property.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearReport {
    pub outcome: Outcome,
    /// PROVED: a lower bound of the robustness of every run.
    pub margin: Option<f64>,
    pub counterexample: Option<LinearRun>,
    /// UNKNOWN: why, with its numbers.
    pub reason: Option<String>,
    pub worst: Vec<AtomWorst>,
    /// Worst run found (the counterexample when REFUTED).
    pub worst_run: Option<LinearRun>,
    pub generators: usize,
}

/// The per-step enclosures of every atom of `p`, the largest generator
/// count, and the per-step boxes the exact worst search bounds with.
pub fn tube(
    sys: &LinearSystem,
    steps: &Steps,
    p: &Property,
    opts: &LinearOptions,
) -> Result<(AtomTube, usize, Enclosures), LinearReachError> {
    let mut t = AtomTube::new(p);
    let mut most = 0;
    // Under fixed switching the search follows one sequence (one pair per
    // step, nothing to cut): the boxes suffice.
    let gens = match sys.switching {
        Switching::Any { .. } if sys.modes.len() > 1 => opts.exact_generators,
        _ => 0,
    };
    let mut enc = Enclosures::new(gens);
    let (abs_phi, abs_gamma) = steps.abs_max();
    flowpipe(sys, steps, opts, |k, z| {
        most = most.max(z.count());
        enc.record(z, &abs_phi, &abs_gamma, &steps.u_abs);
        let hull = z.hull_abs();
        let b: Vec<(f64, f64)> = p
            .atoms()
            .iter()
            .map(|a| z.range_with(a.terms(), a.constant(), &hull))
            .collect();
        if b.iter().any(|r| !r.0.is_finite() || !r.1.is_finite()) {
            return Err(LinearReachError::Diverged { step: k });
        }
        t.push_bounds(&b);
        Ok(())
    })?;
    Ok((t, most, enc))
}

/// Calls `f` with the enclosure of every step 0..=steps. Under any-time
/// switching the relaxation covers every mode sequence: the initial mode and
/// the minimum dwells are not used (sound, maybe loose); only the worst-run
/// search keeps to them.
pub fn flowpipe(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    mut f: impl FnMut(usize, &Zonotope) -> Result<(), LinearReachError>,
) -> Result<(), LinearReachError> {
    let mut z = Zonotope::from_box(&sys.initial);
    f(0, &z)?;
    let flush = ((opts.error_flush / sys.h).round() as usize).max(1);
    for k in 0..sys.steps {
        if k % flush == 0 {
            z.flush_err();
        }
        z = match sys.fixed_mode(k) {
            Some(m) => steps.fixed(&z, m),
            None => match sys.switching {
                Switching::Any { .. } => steps.any(&z, opts.bilinear_kept),
                Switching::Fixed(_) => steps.fixed(&z, 0),
            },
        };
        z.reduce(opts.max_generators.max(2 * sys.n()));
        f(k + 1, &z)?;
    }
    Ok(())
}

/// Decides `p` on `sys`: PROVED from the enclosure, REFUTED with a replayed
/// run, else UNKNOWN with the enclosure's bound and the worst run's robustness.
pub fn verify_linear(
    sys: &LinearSystem,
    p: &Property,
    opts: &LinearOptions,
) -> Result<LinearReport, LinearReachError> {
    if p.atoms()
        .iter()
        .any(|a| a.terms().iter().any(|t| t.1 >= sys.n()))
        || p.steps() != sys.steps
    {
        return Err(LinearReachError::Shape {
            atoms: p.atoms().len(),
            outputs: p
                .atoms()
                .iter()
                .flat_map(|a| a.terms())
                .map(|t| t.1 + 1)
                .max()
                .unwrap_or(0),
            states: sys.n(),
        });
    }
    let steps = Steps::new(sys);
    let dense = sys.time == TimeSemantics::Dense;
    let (tube, generators, enc) = if dense {
        dense::tube(sys, &steps, p, opts)?
    } else {
        tube(sys, &steps, p, opts)?
    };
    let mut verdict = p.three_valued(&tube);
    // The exact search decides what the enclosure leaves open; on a proved
    // property it only tightens the margin and the worst values (on the
    // ARCH instances' verdicts it did not move the margin) at up to a
    // second's cost, which `exact_when_proved` decides. It is sampled-time:
    // in dense time the bracket is the dense tube's bound and a replayed run.
    let searched = LinearOptions {
        exact_budget: if dense || (verdict.truth == Truth::True && !opts.exact_when_proved) {
            0
        } else {
            opts.exact_budget
        },
        ..*opts
    };
    let worst = worst_runs(sys, &steps, p, &tube, &enc, &searched)?;
    exact::tighten_margin(p, &worst.0, &mut verdict);
    let worst_run = worst.1;
    let mut report = LinearReport {
        outcome: Outcome::Unknown,
        margin: None,
        counterexample: None,
        reason: None,
        worst: worst.0,
        worst_run: worst_run.clone(),
        generators,
    };
    if verdict.truth == Truth::True {
        report.outcome = Outcome::Proved;
        report.margin = verdict.margin;
        return Ok(report);
    }
    match worst_run {
        Some(r) if r.violated => {
            report.outcome = Outcome::Refuted;
            report.counterexample = Some(r);
        }
        r => {
            let at = verdict.target.map_or(String::new(), |t| {
                format!(
                    " (`{}` at t = {} s)",
                    p.atoms()[t.atom].text(),
                    sys.time(t.step)
                )
            });
            let relaxed = match sys.switching {
                Switching::Any { .. } => " (the modes relaxed to their convex combination)",
                Switching::Fixed(_) => "",
            };
            report.reason = Some(format!(
                "the enclosure{relaxed} reaches below the bound: its lower bound is {:.6}{at}, and the worst run found keeps the property with robustness {}",
                tube_lower(&tube),
                r.map_or("(none)".into(), |r| format!("{:.6}", r.robustness))
            ));
        }
    }
    Ok(report)
}

/// The smallest lower bound over every atom and step.
fn tube_lower(t: &AtomTube) -> f64 {
    let mut lo = f64::INFINITY;
    for k in 0..t.len() {
        for a in 0..t.atoms() {
            lo = lo.min(t.bounds(a, k).0);
        }
    }
    lo
}

/// For each atom, the steps with the smallest lower bounds are pushed down by
/// bang-bang inputs (and a mode search); every plan is replayed by the simulator.
fn worst_runs(
    sys: &LinearSystem,
    steps: &Steps,
    p: &Property,
    tube: &AtomTube,
    enc: &Enclosures,
    opts: &LinearOptions,
) -> Result<(Vec<AtomWorst>, Option<LinearRun>), LinearReachError> {
    let mut worst = Vec::new();
    let mut best: Option<LinearRun> = None;
    let costates = (opts.exact_budget > 0).then(|| Costates::new(sys));
    for (a, atom) in p.atoms().iter().enumerate() {
        let mut ks: Vec<usize> = (0..tube.len()).collect();
        ks.sort_by(|&i, &j| tube.bounds(a, i).0.total_cmp(&tube.bounds(a, j).0));
        let mut achieved = f64::INFINITY;
        // Fixed switching: the bound is attained (no relaxation), one goal per atom suffices.
        let goals = match sys.switching {
            Switching::Fixed(_) => 1,
            Switching::Any { .. } => opts.goals_per_atom,
        };
        for &k in ks.iter().take(goals) {
            let goal = Goal {
                terms: atom.terms().to_vec(),
                step: k,
                direction: Direction::Minimize,
            };
            let Some(plan) = search(sys, &steps.sim, &goal) else {
                continue;
            };
            let run = replay(sys, steps, p, plan, a, k)?;
            let values = run.trace.atom_trace(p);
            self_check(tube, &values)?;
            let min_a = (0..values.len())
                .map(|s| values.value(a, s))
                .fold(f64::INFINITY, f64::min);
            achieved = achieved.min(min_a);
            if best.as_ref().is_none_or(|b| run.robustness < b.robustness) {
                best = Some(run);
            }
        }
        let mut w = AtomWorst {
            atom: a,
            lower: tube.bounds(a, ks[0]).0,
            step: ks[0],
            achieved,
            search: ExactSearch::Off,
        };
        if let Some(costates) = &costates {
            let cx = exact::Ctx {
                sys,
                steps,
                p,
                tube,
                enc,
                costates,
                opts,
            };
            exact::refine(&cx, a, &mut w, &mut best)?;
        }
        worst.push(w);
    }
    Ok((worst, best))
}

/// Every replayed run is checked against the enclosure it came from (the
/// project's invariant: a simulated run outside its enclosure is an error).
fn self_check(
    tube: &AtomTube,
    values: &platoon_model::property::AtomTrace,
) -> Result<(), LinearReachError> {
    for step in 0..values.len().min(tube.len()) {
        for atom in 0..tube.atoms() {
            let (lo, hi) = tube.bounds(atom, step);
            let value = values.value(atom, step);
            if !(lo <= value && value <= hi) {
                return Err(LinearReachError::Escape {
                    atom,
                    step,
                    value,
                    lo,
                    hi,
                });
            }
        }
    }
    Ok(())
}

fn replay(
    sys: &LinearSystem,
    steps: &Steps,
    p: &Property,
    plan: Plan,
    atom: usize,
    step: usize,
) -> Result<LinearRun, LinearReachError> {
    let trace = simulate(sys, &steps.sim, &plan.x0, &plan.inputs, &plan.modes)?;
    let e = trace.evaluate(p);
    Ok(LinearRun {
        trace,
        robustness: e.robustness,
        violated: !e.satisfied,
        atom,
        step,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::property::AtomTrace;

    #[test]
    fn a_run_outside_a_narrowed_enclosure_is_an_error() {
        let mut tube = AtomTube::with_atoms(1);
        tube.push_bounds(&[(0.0, 1.0)]);
        tube.push_bounds(&[(0.0, 1.0)]);
        let mut run = AtomTrace::with_atoms(1);
        run.push_values(&[0.5]);
        run.push_values(&[1.0]);
        assert_eq!(self_check(&tube, &run), Ok(()));
        run.push_values(&[2.0]);
        tube.push_bounds(&[(0.0, 1.5)]);
        assert_eq!(
            self_check(&tube, &run),
            Err(LinearReachError::Escape {
                atom: 0,
                step: 2,
                value: 2.0,
                lo: 0.0,
                hi: 1.5
            })
        );
    }
}
