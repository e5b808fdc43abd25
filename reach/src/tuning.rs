//! Detector tuning and gain margins: the certified largest tolerance of a
//! detector for which a property still holds (issue 12, question 4), and how
//! far a controller's gain may be from its design value (issue 10).
//!
//! A tolerance or a gain is a parameter like any other, so each step of the
//! search is an ordinary verification: the property PROVED for every value
//! between the base (tolerance 0, the gain's scenario value) and t (with
//! every other uncertain parameter), or REFUTED with a replayed
//! counterexample at one value. The search runs on the distance from the
//! base, so a gain searched downwards is the same bisection. Bisection on t keeps a proved interval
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
use crate::threshold::{
    SearchDirection, SearchMethod, Searched, ThresholdOptions, ThresholdOutcome, ThresholdReport,
};
use crate::verify::{verify, Counterexample, Outcome, VerifyOptions};
use platoon_model::{GainName, Model, Param, ParamId};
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
        id: ParamId::Tolerance(d),
        base: 0.0,
        end: max,
        sign: 1.0,
        monotone: monotone(model),
        r: &mut r,
        deadline: opts.timeout.map(|t| t0 + t),
    };
    search.run(max, opts, t0)?;
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(r)
}

/// The certified farthest value `t` from gain `g`'s scenario value `k` of
/// car `i`'s law towards `to` such that the property holds for every gain
/// between `k` and `t` (and a gain beyond it REFUTED and replayed).
pub fn gain_threshold<S: Spec>(
    model: &Model,
    spec: &S,
    (i, g): (usize, GainName),
    to: f64,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let t0 = Instant::now();
    let id = ParamId::Gain(i, g);
    let name = model.param_name(id);
    let base = match (
        model.caccs.get(i).and_then(|c| c.law.gain(g)),
        model.param(id),
    ) {
        (Some(_), Param::Point(k)) => k,
        (Some(_), Param::Range(..)) => return Err(ReachError::GainIsRange(name)),
        (None, _) => return Err(ReachError::NoSuchGain(name)),
    };
    if !(opts.eps > 0.0 && opts.eps.is_finite()) {
        return Err(ReachError::BadEps(opts.eps));
    }
    let distance = (to - base).abs();
    if !(distance > 0.0 && distance.is_finite()) {
        return Err(ReachError::BadGainEnd { base, to });
    }
    let mut r = ThresholdReport {
        attack: Searched::Gain.label(&name),
        searched: Searched::Gain,
        connection: format!("{} on car{}", model.caccs[i].law.kind(), i + 1),
        from: Some(base),
        direction: match to < base {
            true => SearchDirection::Down,
            false => SearchDirection::Up,
        },
        eps: opts.eps,
        max: to,
        method: SearchMethod::Bisection,
        ..ThresholdReport::unstarted(model, spec, id)
    };
    let mut search = Bisection {
        model,
        spec,
        id,
        base,
        end: to,
        sign: (to - base).signum(),
        monotone: false,
        r: &mut r,
        deadline: opts.timeout.map(|t| t0 + t),
    };
    search.run(distance, opts, t0)?;
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(r)
}

struct Bisection<'a, S> {
    model: &'a Model,
    spec: &'a S,
    /// The parameter searched: base + sign s for distances s >= 0.
    id: ParamId,
    base: f64,
    /// The value at the search's largest distance (exactly, not base + sign s).
    end: f64,
    sign: f64,
    /// Whether proving the point at s proves every distance below it.
    monotone: bool,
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
        let (mut lo, mut hi) = (0.0, self.r.unsafe_.map_or(max, |u| self.distance(u)));
        let mut undecided = None;
        while hi - lo > opts.eps {
            if opts.timeout.is_some_and(|t| t0.elapsed() > t) {
                let (a, b) = (self.value(lo), self.value(hi));
                self.r.reason = Some(format!("the timeout stopped the search at [{a}, {b}]"));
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
        let (safe_end, eps) = (self.value(lo), opts.eps);
        let open = move |u: f64| (u - safe_end).abs() > eps;
        if self.r.unsafe_.is_some_and(open) && self.r.reason.is_none() {
            self.r.reason = undecided;
        }
        self.r.outcome = match (self.r.unsafe_, &self.r.reason) {
            (Some(u), None) if !open(u) => ThresholdOutcome::Certified,
            (None, None) => {
                let (b, e) = (self.value(0.0), self.value(max));
                self.r.reason = Some(format!(
                    "no value up to {e} was refuted, and every value from {b} to {e} is not proved"
                ));
                ThresholdOutcome::Unknown
            }
            _ => ThresholdOutcome::Unknown,
        };
        Ok(())
    }

    /// The parameter's value at distance `s` from the base.
    fn value(&self, s: f64) -> f64 {
        if s == self.distance(self.end) {
            return self.end;
        }
        self.base + self.sign * s
    }

    fn distance(&self, value: f64) -> f64 {
        (value - self.base).abs()
    }

    /// Verifies every value from the base to distance `s`; records what it
    /// proves (`safe`) or refutes (`unsafe`), as values of the parameter.
    fn probe(&mut self, s: f64) -> Result<Probe, ReachError> {
        let mut m = self.model.clone();
        let t = self.value(s);
        let p = if s == 0.0 || self.monotone {
            Param::Point(t)
        } else {
            Param::Range(self.base.min(t), self.base.max(t))
        };
        m.set_param(self.id, p);
        let left = self
            .deadline
            .map(|d| d.saturating_duration_since(Instant::now()));
        let v = verify(&m, self.spec, &VerifyOptions::default().timeout(left))?;
        self.r.reach_passes += 1;
        Ok(match v.outcome {
            Outcome::Proved => {
                let farther = self.r.safe.is_none_or(|v| self.distance(v) < s);
                if farther {
                    self.r.safe = Some(t);
                }
                Probe::Proved
            }
            Outcome::Refuted => {
                let c = v
                    .counterexample
                    .expect("a refutation carries its counterexample");
                let at = value_of(&c, &self.model.param_name(self.id)).unwrap_or(t);
                self.r.simulations += 1;
                if self
                    .r
                    .unsafe_
                    .is_none_or(|u| self.distance(at) <= self.distance(u))
                {
                    self.r.unsafe_ = Some(at);
                    self.r.counterexample = Some(c);
                }
                Probe::Refuted(self.distance(at))
            }
            Outcome::Unknown => Probe::Unknown(format!(
                "the values from {} to {t} are neither proved nor refuted: {}",
                self.base,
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

/// The value a counterexample ran with (its point names it when it was uncertain).
fn value_of(c: &Counterexample, name: &str) -> Option<f64> {
    c.point.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
}

fn report<S: Spec>(model: &Model, spec: &S, d: usize, max: f64, eps: f64) -> ThresholdReport {
    let det = &model.detectors[d];
    ThresholdReport {
        attack: Searched::Tolerance.label(&det.name),
        searched: Searched::Tolerance,
        connection: format!("{} check on car{}", det.check.kind_name(), det.car + 1),
        eps,
        max,
        method: SearchMethod::Bisection,
        ..ThresholdReport::unstarted(model, spec, ParamId::Tolerance(d))
    }
}
