//! Detector tuning: the certified largest tolerance of a detector for which a
//! property still holds (issue 12, question 4).
//!
//! A tolerance is a parameter like any other, so each step of the search is
//! an ordinary verification: the property PROVED for every tolerance in
//! [0, t] (with every other uncertain parameter), or REFUTED with a replayed
//! counterexample at one tolerance. Bisection on t keeps a proved interval
//! [0, safe] and a refuted point `unsafe`; a looser detector is not always
//! worse (a fallback's false alarms change the platoon too), so nothing above
//! `unsafe` is claimed.
//!
//! One case is monotone, and then a point suffices: a question about stealthy
//! runs only ([`Model::assume_stealthy`]) with every detector a monitor. A
//! monitor's alarm does not change the run, and every tolerance check fires
//! when a residual leaves [-t, t]; so a run silent under t is silent under
//! every t' > t, the stealthy runs only grow with t, and the property PROVED
//! at the point t holds at every tolerance below it.

use crate::error::ReachError;
use crate::spec::Spec;
use crate::threshold::{SearchMethod, ThresholdOptions, ThresholdOutcome, ThresholdReport};
use crate::verify::{verify, Counterexample, Outcome, VerifyOptions};
use platoon_model::{Model, Param, ParamId};
use std::time::Instant;

/// What one verification of tolerances [0, t] found.
enum Probe {
    Proved,
    /// At this tolerance (the counterexample's).
    Refuted(f64),
    Unknown(String),
}

/// The certified largest tolerance of detector `d` in [0, `opts.max`]
/// (default: ten times the scenario's tolerance, at least 1).
pub fn tolerance_threshold<S: Spec>(
    model: &Model,
    spec: &S,
    d: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let t0 = Instant::now();
    let det = model
        .detectors
        .get(d)
        .ok_or(ReachError::NoSuchDetector(d))?;
    let scenario = det
        .check
        .tolerance()
        .ok_or_else(|| ReachError::NoTolerance(det.name.clone()))?;
    if !(opts.eps > 0.0 && opts.eps.is_finite()) {
        return Err(ReachError::BadEps(opts.eps));
    }
    let max = opts.max.unwrap_or((10.0 * scenario.hi()).max(1.0));
    if !(max > 0.0 && max.is_finite()) {
        return Err(ReachError::BadMax(max));
    }
    let mut r = report(model, spec, d, max, opts.eps);
    let mut search = Bisection {
        model,
        spec,
        d,
        r: &mut r,
        deadline: opts.timeout.map(|t| t0 + t),
    };
    search.run(max, opts, t0)?;
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(r)
}

struct Bisection<'a, S> {
    model: &'a Model,
    spec: &'a S,
    d: usize,
    r: &'a mut ThresholdReport,
    /// When the search must end (`opts.timeout`); each verification gets what is left.
    deadline: Option<Instant>,
}

impl<S: Spec> Bisection<'_, S> {
    fn run(&mut self, max: f64, opts: &ThresholdOptions, t0: Instant) -> Result<(), ReachError> {
        if matches!(self.probe(max)?, Probe::Proved) {
            self.r.outcome = ThresholdOutcome::NoViolation;
            return Ok(());
        }
        match self.probe(0.0)? {
            Probe::Proved => {}
            Probe::Refuted(_) => {
                self.r.outcome = ThresholdOutcome::ViolatedWithoutAttack;
                return Ok(());
            }
            Probe::Unknown(why) => {
                self.r.reason = Some(why);
                return Ok(());
            }
        }
        let (mut lo, mut hi) = (0.0, self.r.unsafe_.unwrap_or(max));
        let mut undecided = None;
        while hi - lo > opts.eps {
            if opts.timeout.is_some_and(|t| t0.elapsed() > t) {
                self.r.reason = Some(format!("the timeout stopped the search at [{lo}, {hi}]"));
                break;
            }
            let mid = lo + (hi - lo) / 2.0;
            // An undecided tolerance is not proved: look below it for the
            // proved side (the bracket then stays open above).
            match self.probe(mid)? {
                Probe::Proved => lo = mid,
                Probe::Refuted(at) => hi = at,
                Probe::Unknown(why) => {
                    undecided = Some(why);
                    hi = mid;
                }
            }
        }
        if self.r.unsafe_.is_some_and(|u| u - lo > opts.eps) && self.r.reason.is_none() {
            self.r.reason = undecided;
        }
        self.r.outcome = match (self.r.unsafe_, &self.r.reason) {
            (Some(u), None) if u - lo <= opts.eps => ThresholdOutcome::Certified,
            (None, None) => {
                self.r.reason = Some(format!(
                    "no tolerance up to {max} was refuted, and [0, {max}] is not proved"
                ));
                ThresholdOutcome::Unknown
            }
            _ => ThresholdOutcome::Unknown,
        };
        Ok(())
    }

    /// Verifies every tolerance in [0, t]; records what it proves or refutes.
    fn probe(&mut self, t: f64) -> Result<Probe, ReachError> {
        let mut m = self.model.clone();
        let p = if t == 0.0 || monotone(self.model) {
            Param::Point(t)
        } else {
            Param::Range(0.0, t)
        };
        m.set_param(ParamId::Tolerance(self.d), p);
        let left = self
            .deadline
            .map(|d| d.saturating_duration_since(Instant::now()));
        let v = verify(&m, self.spec, &VerifyOptions::default().timeout(left))?;
        self.r.reach_passes += 1;
        Ok(match v.outcome {
            Outcome::Proved => {
                self.r.safe = Some(self.r.safe.map_or(t, |s| s.max(t)));
                Probe::Proved
            }
            Outcome::Refuted => {
                let c = v
                    .counterexample
                    .expect("a refutation carries its counterexample");
                let at = tolerance_of(&c, &self.model.param_name(ParamId::Tolerance(self.d)))
                    .unwrap_or(t);
                self.r.simulations += 1;
                if self.r.unsafe_.is_none_or(|u| at <= u) {
                    self.r.unsafe_ = Some(at);
                    self.r.counterexample = Some(c);
                }
                Probe::Refuted(at)
            }
            Outcome::Unknown => Probe::Unknown(format!(
                "tolerances in [0, {t}] are neither proved nor refuted: {}",
                v.reason.unwrap_or_default()
            )),
        })
    }
}

/// Whether proving one tolerance proves every smaller one (see the module's doc).
pub fn monotone(m: &Model) -> bool {
    m.assume_stealthy
        && m.detectors
            .iter()
            .all(|d| d.response == platoon_model::Response::Monitor)
}

/// The tolerance a counterexample ran with (its point names it when it was uncertain).
fn tolerance_of(c: &Counterexample, name: &str) -> Option<f64> {
    c.point.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
}

fn report<S: Spec>(model: &Model, spec: &S, d: usize, max: f64, eps: f64) -> ThresholdReport {
    let det = &model.detectors[d];
    ThresholdReport {
        attack: format!("{}'s tolerance", det.name),
        connection: format!("{} check on car{}", det.check.kind_name(), det.car + 1),
        eps,
        max,
        method: SearchMethod::Bisection,
        ..ThresholdReport::unstarted(model, spec, ParamId::Tolerance(d))
    }
}
