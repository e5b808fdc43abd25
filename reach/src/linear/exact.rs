//! The worst value of an atom over the run, certified by the costate search
//! (`costate.rs`) on the steps the zonotope cannot already place above the
//! best replayed value, each search's optimal mode sequence replayed as a
//! bang-bang witness. The bound of a step is the larger of the zonotope's
//! and the search's (both sound); the atom's is their minimum over steps.

use super::costate::{Costates, Enclosures, SearchLimits};
use super::step::Steps;
use super::witness::{bang_bang, Goal};
use super::zonotope::{gamma, up};
use super::{
    replay, self_check, AtomWorst, ExactSearch, LinearOptions, LinearReachError, LinearRun,
};
use inari::Interval;
use platoon_model::linear::LinearSystem;
use platoon_model::property::{AtomBounds, AtomTube, Direction, Property, Truth, TubeVerdict};

/// What one atom's refinement shares with the others.
pub(super) struct Ctx<'a> {
    pub sys: &'a LinearSystem,
    pub steps: &'a Steps,
    pub p: &'a Property,
    pub tube: &'a AtomTube,
    pub enc: &'a Enclosures,
    pub costates: &'a Costates,
    pub opts: &'a LinearOptions,
}

/// The bracket of atom `a` reached so far, improved in place: `w.lower` the
/// certified minimum over steps, `w.achieved` the best replayed value; the
/// best run (by the property's robustness) is kept in `best`.
pub(super) fn refine(
    cx: &Ctx,
    a: usize,
    w: &mut AtomWorst,
    best: &mut Option<LinearRun>,
) -> Result<(), LinearReachError> {
    let atom = &cx.p.atoms()[a];
    let tol = cx.opts.exact_tolerance;
    let mut ks: Vec<usize> = (0..cx.tube.len()).collect();
    ks.sort_by(|&i, &j| cx.tube.bounds(a, i).0.total_cmp(&cx.tube.bounds(a, j).0));
    let mut lower = f64::INFINITY;
    let mut at = w.step;
    let mut budget = cx.opts.exact_budget;
    let (mut pairs, mut spent) = (0, false);
    for &k in &ks {
        let zono = cx.tube.bounds(a, k).0;
        spent |= budget == 0 && zono < w.achieved - tol;
        if zono >= w.achieved - tol || budget == 0 {
            // Sorted: every later step's bound is at least this one's (and
            // with the budget spent, the zonotope's bounds are the answer).
            if zono < lower {
                (lower, at) = (zono, k);
            }
            break;
        }
        let cutoff = w.achieved - atom.constant() - tol;
        let lim = SearchLimits {
            cutoff,
            merge_loss: tol,
            budget,
        };
        let r = cx.costates.worst_at(atom.terms(), k, cx.enc, lim);
        budget = budget.saturating_sub(r.expanded);
        pairs += r.expanded;
        spent |= r.budget_hit;
        let bound = with_constant(r.lower, atom.constant(), eval_slack(cx, a, k)).max(zono);
        if bound < lower {
            (lower, at) = (bound, k);
        }
        if let Some(modes) = r.modes {
            witness(cx, a, k, modes, w, best)?;
        }
    }
    w.lower = lower;
    w.step = at;
    w.search = match (pairs, spent) {
        (0, _) => ExactSearch::Off,
        (_, true) => ExactSearch::BudgetSpent { pairs },
        (_, false) => ExactSearch::Closed { pairs },
    };
    Ok(())
}

/// `e + c0` rounded down, less the rounding of the atom's f64 evaluation.
fn with_constant(e: f64, c0: f64, slack: f64) -> f64 {
    let iv = |x: f64| Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE);
    (iv(e) + iv(c0) - iv(slack)).inf()
}

/// A bound of how far the f64 evaluation of atom `a` at step k (a sum of
/// its terms and constant) can be from its exact value.
fn eval_slack(cx: &Ctx, a: usize, k: usize) -> f64 {
    let atom = &cx.p.atoms()[a];
    let b = &cx.enc.steps[k].states;
    let mut mag = atom.constant().abs();
    for &(c, i) in atom.terms() {
        mag += c.abs() * b[i].mag();
    }
    let t = atom.terms().len();
    up(2.0 * gamma(2 * t + 2) * up(mag, t + 1), 2)
}

/// Replays the search's optimal sequence (padded to the horizon with the
/// last mode) with bang-bang inputs for the goal at step k.
fn witness(
    cx: &Ctx,
    a: usize,
    k: usize,
    mut modes: Vec<usize>,
    w: &mut AtomWorst,
    best: &mut Option<LinearRun>,
) -> Result<(), LinearReachError> {
    let fill = modes.last().copied().unwrap_or(0);
    modes.resize(cx.sys.steps, fill);
    if cx.sys.admissible(&modes).is_err() {
        // Dwells are relaxed in the search: its sequence may break them.
        return Ok(());
    }
    let goal = Goal {
        terms: cx.p.atoms()[a].terms().to_vec(),
        step: k,
        direction: Direction::Minimize,
    };
    let plan = bang_bang(cx.sys, &cx.steps.sim, &modes, &goal);
    let run = replay(cx.sys, cx.steps, cx.p, plan, a, k)?;
    let values = run.trace.atom_trace(cx.p);
    self_check(cx.tube, &values)?;
    let min_a = (0..values.len())
        .map(|s| values.value(a, s))
        .fold(f64::INFINITY, f64::min);
    if min_a < w.achieved {
        w.achieved = min_a;
    }
    if best.as_ref().is_none_or(|b| run.robustness < b.robustness) {
        *best = Some(run);
    }
    Ok(())
}

/// An invariant over the whole run: its margin is at least the smallest
/// certified atom minimum, which may prove what the zonotope alone did not.
pub(super) fn tighten_margin(p: &Property, worst: &[AtomWorst], v: &mut TubeVerdict) {
    let Some(inv) = p.invariant() else { return };
    if inv.first != 0 || inv.last != p.steps() {
        return;
    }
    let lows: Option<Vec<(f64, bool)>> = inv
        .atoms
        .iter()
        .map(|&a| {
            worst
                .iter()
                .find(|w| w.atom == a)
                .map(|w| (w.lower, p.atoms()[a].strict()))
        })
        .collect();
    let Some(lows) = lows else { return };
    let m = lows.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
    let holds = lows
        .iter()
        .all(|&(l, strict)| l > 0.0 || (!strict && l >= 0.0));
    if !holds {
        return;
    }
    if v.truth != Truth::True {
        v.truth = Truth::True;
        v.target = None;
    }
    v.margin = Some(v.margin.map_or(m, |old| old.max(m)));
}
