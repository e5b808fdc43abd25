//! Worst cases: a certified bracket of the smallest value an invariant's atoms
//! take over every run of the set (the smallest gap any attack can force, by
//! default), by branch and bound over the parameter box.
//!
//! The lower end is the smallest lower bound of the atoms over the leaves'
//! enclosures (each self-checked by simulation, as verify's proved boxes are),
//! so every run of the set stays at or above it. The upper end is the value
//! of a replayed run, the witness: the vertex of the critical atom's affine
//! form that lowers it most, or the box's centre. For a question about
//! stealthy runs, a witness must keep every detector silent to the horizon;
//! a candidate that raises an alarm is pulled towards no attack (every
//! attack value scaled towards its value nearest 0) by bisection until it is
//! silent, which is how an attacker rides a detector's band. The search
//! splits the leaf with the lowest bound until the bracket is within `eps`.

mod methods;
mod witness;

use methods::{finer, finished, joined};
pub use witness::ridden;
use witness::{candidates, raises_alarm, towards_no_attack};

use crate::affine::Affine;
use crate::engine::{shape_table, Capture, RunOptions};
use crate::error::ReachError;
use crate::method::{AffineReach, Algorithm, Method, Problem};
use crate::spec::Tube;
use crate::verify::{
    atom_trace, choose_split, described_run, reported_params, root_boxes, Counterexample, Coverage,
    StopReason, SubBox,
};
use platoon_model::property::{Invariant, Property};
use platoon_model::{AttackValue, Model, ParamId};
use serde::Serialize;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How hard to try.
#[derive(Clone, Debug)]
#[must_use]
pub struct WorstOptions {
    pub method: Method,
    /// The bracket's width to reach (in the atoms' units: metres for gaps).
    pub eps: f64,
    /// Bisections of the parameter box allowed.
    pub max_splits: usize,
    pub timeout: Option<Duration>,
}

impl Default for WorstOptions {
    fn default() -> Self {
        WorstOptions {
            method: Method::default(),
            eps: 1e-3,
            max_splits: 64,
            timeout: None,
        }
    }
}

impl WorstOptions {
    pub fn method(mut self, m: Method) -> Self {
        self.method = m;
        self
    }
    pub fn eps(mut self, eps: f64) -> Self {
        self.eps = eps;
        self
    }
    pub fn max_splits(mut self, n: usize) -> Self {
        self.max_splits = n;
        self
    }
    pub fn timeout(mut self, t: Option<Duration>) -> Self {
        self.timeout = t;
        self
    }
}

/// The certified bracket of an invariant's worst value, and what it covers.
#[derive(Clone, Debug, Serialize)]
pub struct WorstReport {
    #[serde(flatten)]
    pub covers: Coverage,
    /// Only runs with every detector silent count (the model assumes stealth).
    pub stealthy: bool,
    /// Every run of the set keeps every atom of the invariant at or above this.
    pub lower: f64,
    /// Where the lower bound is attained: (atom, time).
    pub lower_at: Option<(usize, f64)>,
    /// The witness's value: a replayed run of the set reaches it.
    pub upper: Option<f64>,
    /// The replayed run that reaches `upper` (atom, step and value where it does).
    pub witness: Option<Counterexample>,
    /// Whether `upper - lower <= eps`.
    pub certified: bool,
    pub eps: f64,
    pub stop: StopReason,
    /// Why the bracket is wider than `eps`, in words.
    pub reason: Option<String>,
    pub boxes: usize,
    pub splits: usize,
    pub elapsed_ms: f64,
}

/// A leaf of the search: a sub-box and its certified lower bound.
struct Leaf {
    b: SubBox,
    lower: f64,
    /// (atom, step) of the lower bound.
    at: Option<(usize, usize)>,
    form: Option<Affine>,
}

/// The search's state: the problem, the leaves and the best witness.
struct Search<'a> {
    model: &'a Model,
    property: &'a Property,
    /// What the enclosures are computed for: the property, and under stealth
    /// `always (alarm.d < 0.5 and ...)` beside it, whose atoms follow.
    spec: Property,
    /// The atoms of `spec` that are alarms.
    alarm_atoms: std::ops::Range<usize>,
    invariant: Invariant,
    shapes: Arc<Vec<inari::Interval>>,
    opts: &'a WorstOptions,
    reported: Vec<ParamId>,
    leaves: Vec<Leaf>,
    best: Option<Counterexample>,
    /// The loud candidate whose pulled witness went lowest, and its box:
    /// the one ridden along the bands when the bracket stays open.
    loud: Option<(f64, Model, Model)>,
    boxes: usize,
}

/// Brackets the smallest value of `property`'s atoms (an invariant: `always`
/// of atoms and conjunctions) over every run of `model`'s set: certified to
/// `opts.eps` when the search gets there, else the bracket it has and why.
///
/// When bisecting the box cannot close the bracket (no constant parameter
/// left, or the budget spent), the affine method is refined: its rounding
/// terms are re-expressed as symbols four times as often (down to every
/// step), which keeps the correlations a coarse window loses. Every method's
/// lower bound is sound and every witness is replayed, so the bracket is the
/// best lower and upper ends of all the methods tried.
pub fn worst(
    model: &Model,
    property: &Property,
    opts: &WorstOptions,
) -> Result<WorstReport, ReachError> {
    let t0 = Instant::now();
    if !(opts.eps > 0.0 && opts.eps.is_finite()) {
        return Err(ReachError::BadEps(opts.eps));
    }
    let invariant = property
        .invariant()
        .ok_or_else(|| ReachError::NotAnInvariant(property.describe()))?;
    let mut method = opts.method;
    let mut best: Option<WorstReport> = None;
    loop {
        // One split budget for every method.
        let used = best.as_ref().map_or(0, |b| b.splits);
        let o = opts
            .clone()
            .method(method)
            .max_splits(opts.max_splits.saturating_sub(used));
        // Riding the bands costs a run per trial value: once, with the first
        // method (a finer one sees the same critical vertex).
        let r = bracket(model, property, invariant.clone(), &o, t0, best.is_none())?;
        let r = match best {
            Some(b) => joined(b, r),
            None => r,
        };
        // Refine the method where bisection cannot help, or could but
        // budget is left for the finer method's own bisections.
        let stuck = match r.stop {
            StopReason::NothingToSplit => true,
            StopReason::SplitBudget { .. } => r.splits < opts.max_splits,
            _ => false,
        };
        match finer(method, model).filter(|_| stuck && !r.certified) {
            Some(m) => {
                method = m;
                best = Some(r);
            }
            None => return Ok(finished(r, model, t0)),
        }
    }
}

/// The property, and under stealth `always (alarm.d < 0.5 and ...)` beside
/// it (its atoms after the property's, checked to be so), with the range of
/// the alarm atoms.
fn watched_spec(model: &Model, property: &Property) -> (Property, std::ops::Range<usize>) {
    let n = property.atoms().len();
    let plain = (property.clone(), n..n);
    if !model.assume_stealthy || model.detectors.is_empty() {
        return plain;
    }
    let silent: Vec<String> = model
        .detectors
        .iter()
        .map(|d| format!("alarm.{} < 0.5", d.name))
        .collect();
    let text = format!(
        "({}) and always ({})",
        property.text(),
        silent.join(" and ")
    );
    match platoon_model::property::resolve(&text, model) {
        Ok(spec)
            if spec.atoms().len() == n + silent.len()
                && (0..n).all(|i| spec.atoms()[i] == property.atoms()[i]) =>
        {
            (spec, n..n + silent.len())
        }
        _ => plain,
    }
}

/// One branch-and-bound search with one method.
fn bracket(
    model: &Model,
    property: &Property,
    invariant: Invariant,
    opts: &WorstOptions,
    t0: Instant,
    ride: bool,
) -> Result<WorstReport, ReachError> {
    let roots = root_boxes(model)?;
    let covers = Coverage::new(model, property, opts.method, &roots);
    let (spec, alarm_atoms) = watched_spec(model, property);
    let mut s = Search {
        model,
        property,
        spec,
        alarm_atoms,
        invariant,
        shapes: shape_table(model),
        opts,
        reported: reported_params(model),
        leaves: Vec::new(),
        best: None,
        loud: None,
        boxes: 0,
    };
    for b in roots {
        s.evaluate(b)?;
    }
    let (stop, splits) = s.refine(t0)?;
    if ride {
        s.ride();
    }
    Ok(s.report(covers, stop, splits, t0))
}

impl Search<'_> {
    /// Splits the lowest leaf until the bracket is within eps or a budget ends.
    fn refine(&mut self, t0: Instant) -> Result<(StopReason, usize), ReachError> {
        let mut splits = 0;
        loop {
            let Some(i) = self.lowest() else {
                return Ok((StopReason::Decided, splits));
            };
            if self.upper() - self.leaves[i].lower <= self.opts.eps {
                return Ok((StopReason::Decided, splits));
            }
            if let Some(t) = self.opts.timeout.filter(|&t| t0.elapsed() > t) {
                return Ok((
                    StopReason::Timeout {
                        seconds: t.as_secs_f64(),
                    },
                    splits,
                ));
            }
            let leaf = &self.leaves[i];
            let mb = leaf.b.apply(self.model);
            let Some(d) = choose_split(&leaf.b, leaf.form.as_ref(), &mb) else {
                return Ok((StopReason::NothingToSplit, splits));
            };
            if splits >= self.opts.max_splits {
                return Ok((StopReason::SplitBudget { splits }, splits));
            }
            splits += 1;
            let leaf = self.leaves.swap_remove(i);
            let (lo, hi) = leaf.b.split(d);
            self.evaluate(lo)?;
            self.evaluate(hi)?;
        }
    }

    /// The leaf with the smallest lower bound (a NaN bound counts as -inf).
    fn lowest(&self) -> Option<usize> {
        (0..self.leaves.len()).min_by(|&a, &b| {
            let key = |i: usize| {
                let l = self.leaves[i].lower;
                if l.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    l
                }
            };
            key(a).total_cmp(&key(b))
        })
    }

    fn upper(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |w| w.value)
    }

    /// Encloses box `b`, self-checks the enclosure, and tries its witnesses.
    fn evaluate(&mut self, b: SubBox) -> Result<(), ReachError> {
        self.boxes += 1;
        let mb = b.apply(self.model);
        let problem = Problem::new(&mb, &self.spec, &self.shapes);
        let fp = self.opts.method.flowpipe(
            &problem,
            RunOptions {
                record_outputs: false,
                capture: Capture::MinLower,
            },
        );
        crate::selfcheck::check_box(&mb, &self.spec, &fp.atoms, self.boxes as u64)
            .map_err(ReachError::Escape)?;
        if self.certainly_alarmed(&fp.atoms) {
            // No stealthy run in this box: it bounds nothing.
            self.leaves.push(Leaf {
                b,
                lower: f64::INFINITY,
                at: None,
                form: None,
            });
            return Ok(());
        }
        let (lower, at) = lowest_bound(&fp.atoms, &self.invariant);
        // Under stealth the form's dependence on the attack goes through the
        // detectors' clamps; the sensitivities that pick a witness's vertex
        // are those of the attack itself, on the model without the assumption.
        let form = at.and_then(|(a, k)| match fp.captured {
            Some((ca, ck, f)) if (ca, ck) == (a, k) && !mb.assume_stealthy => Some(f),
            _ => self.capture(&mb, a, k),
        });
        for candidate in candidates(&mb, form.as_ref()) {
            if let Some(w) = self.witness(&candidate, &mb) {
                if w.value < self.upper() {
                    self.best = Some(w);
                }
            }
        }
        self.leaves.push(Leaf { b, lower, at, form });
        Ok(())
    }

    /// Whether every run of the box raises an alarm: some alarm's enclosure
    /// is certainly raised at some step. (A run silent through that step
    /// would lie in the enclosure there, which covers each run up to its
    /// first alarm, and so could not be.)
    fn certainly_alarmed(&self, atoms: &Tube) -> bool {
        (0..atoms.steps()).any(|k| self.alarm_atoms.clone().any(|a| atoms.get(k, a).1 < 0.0))
    }

    /// The affine form of atom `a` at step `k` on box model `mb`, without
    /// the stealth assumption.
    fn capture(&self, mb: &Model, a: usize, k: usize) -> Option<Affine> {
        let mb = &Model {
            assume_stealthy: false,
            ..mb.clone()
        };
        let rounding = self
            .opts
            .method
            .affine()
            .and_then(|r| r.rounding)
            .unwrap_or_else(|| AffineReach::rounding_for(mb));
        let fp = AffineReach::default().with_rounding(rounding).flowpipe(
            &Problem::new(mb, &self.spec, &self.shapes),
            RunOptions {
                record_outputs: false,
                capture: Capture::At(a, k),
            },
        );
        fp.captured.map(|(_, _, f)| f)
    }

    /// The run of `candidate` as a witness: replayed, silent when the
    /// question is about stealthy runs (else pulled towards no attack until
    /// it is), with its smallest atom value over the invariant's window.
    fn witness(&mut self, candidate: &Model, boxed: &Model) -> Option<Counterexample> {
        if let Some(w) = self.described(candidate) {
            return Some(w);
        }
        if !self.model.assume_stealthy {
            return None;
        }
        let at = |c: f64| towards_no_attack(candidate, boxed, c);
        self.described(&at(0.0))?;
        let (mut silent, mut loud) = (0.0, 1.0);
        for _ in 0..SILENCE_BISECTIONS {
            let mid = silent + (loud - silent) / 2.0;
            match self.described(&at(mid)) {
                Some(_) => silent = mid,
                None => loud = mid,
            }
        }
        let w = self.described(&at(silent))?;
        if self.loud.as_ref().is_none_or(|l| w.value < l.0) {
            self.loud = Some((w.value, candidate.clone(), boxed.clone()));
        }
        Some(w)
    }

    /// When the bracket is still open: the best loud each-step candidate
    /// ridden along the detectors' bands, step by step, as a witness.
    fn ride(&mut self) {
        let open = self
            .lowest()
            .is_some_and(|i| self.upper() - self.leaves[i].lower > self.opts.eps);
        let each_step = self
            .model
            .attacks
            .iter()
            .any(|a| matches!(a.value, AttackValue::EachStep(..)));
        let Some((_, candidate, boxed)) = self.loud.take().filter(|_| open && each_step) else {
            return;
        };
        if let Some(w) = ridden(&candidate, &boxed).and_then(|r| self.described(&r)) {
            if w.value < self.upper() {
                self.best = Some(w);
            }
        }
    }

    /// A replayed run with its lowest (atom, step, value) in the window;
    /// `None` when it cannot be simulated or (stealthy) raises an alarm.
    fn described(&self, m: &Model) -> Option<Counterexample> {
        let (trace, _) = platoon_sim::record(m, false).ok()?;
        if m.assume_stealthy && raises_alarm(m, &trace) {
            return None;
        }
        let atoms = atom_trace(m, self.property, &trace);
        let last = self.invariant.last.min(atoms.steps().checked_sub(1)?);
        let at = (self.invariant.first..=last)
            .flat_map(|k| self.invariant.atoms.iter().map(move |&a| (a, k)))
            .map(|(a, k)| (a, k, atoms.get(k, a).0))
            .min_by(|x, y| x.2.total_cmp(&y.2))?;
        Some(described_run(m, self.property, &self.reported, trace, at))
    }

    fn report(self, covers: Coverage, stop: StopReason, splits: usize, t0: Instant) -> WorstReport {
        let lowest = self.lowest().map(|i| &self.leaves[i]);
        let lower = lowest.map_or(f64::NEG_INFINITY, |l| {
            if l.lower.is_nan() {
                f64::NEG_INFINITY
            } else {
                l.lower
            }
        });
        let lower_at = lowest
            .and_then(|l| l.at)
            .map(|(a, k)| (a, self.model.time(k)));
        let upper = self.best.as_ref().map(|w| w.value);
        let certified = upper.is_some_and(|u| u - lower <= self.opts.eps);
        WorstReport {
            covers,
            stealthy: self.model.assume_stealthy,
            lower,
            lower_at,
            upper,
            witness: self.best,
            certified,
            eps: self.opts.eps,
            stop,
            reason: None,
            boxes: self.boxes,
            splits,
            elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
        }
    }
}

/// Bisections of the scale that silences a loud witness (2^-40 of the attack range).
const SILENCE_BISECTIONS: usize = 40;

/// The smallest lower bound of the invariant's atoms over its window, and where.
fn lowest_bound(atoms: &Tube, inv: &Invariant) -> (f64, Option<(usize, usize)>) {
    let last = inv.last.min(atoms.steps().saturating_sub(1));
    let mut best = (f64::INFINITY, None);
    for k in inv.first..=last {
        for &a in &inv.atoms {
            let lo = atoms.get(k, a).0;
            let lo = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
            if lo < best.0 || best.1.is_none() {
                best = (lo, Some((a, k)));
            }
        }
    }
    best
}
