//! Certified attack thresholds: the smallest |value| of one attack, in one
//! direction, at which a property can fail within the horizon, bracketed by a
//! proof below and a replayed counterexample above.
//!
//! The model is affine in a constant attack value, so one affine pass over
//! `[0, max]` gives every atom at every step as `c + g ε ± rest` in the value's
//! symbol ε. Restricting ε to the sub-range of `[0, t]` gives a sound tube for
//! that sub-box, for every t at once: the largest t whose tube the property's
//! three-valued semantics calls TRUE is proved safe, with no further reach run.
//! The unsafe side is the first simulated violation above it. Where the model
//! is not affine enough for that (float32 rounding, limits), the bracket is
//! narrowed by bisection with full verifications.

use crate::engine::{shape_table, Capture, LinearEnclosure, RunOptions, Symbols};
use crate::error::ReachError;
use crate::method::{AffineReach, Algorithm, Problem};
use crate::spec::{Spec, Truth, Tube};
use crate::verify::{replay, verify, Counterexample, Outcome, StopReason, VerifyOptions};
use platoon_model::{
    AttackKind, AttackShape, AttackValue, InPort, Model, Param, ParamId, CACC_INPUTS,
};
use serde::Serialize;
use std::time::Instant;

/// Which way the attack value grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SearchDirection {
    Up,
    Down,
}

impl SearchDirection {
    pub fn name(self) -> &'static str {
        match self {
            SearchDirection::Up => "up",
            SearchDirection::Down => "down",
        }
    }
    fn sign(self) -> f64 {
        match self {
            SearchDirection::Up => 1.0,
            SearchDirection::Down => -1.0,
        }
    }
}

#[derive(Clone, Debug)]
#[must_use]
pub struct ThresholdOptions {
    /// None: the sign of the scenario's value (up when it is 0).
    pub direction: Option<SearchDirection>,
    /// Largest bracket width `unsafe - safe`.
    pub eps: f64,
    /// Largest |value| searched (None: by the attacked signal, see [`default_max`]).
    pub max: Option<f64>,
    /// How the fallback verifications run.
    pub verify: VerifyOptions,
    /// Bisection steps of the fallback.
    pub max_bisections: usize,
    /// Wall-clock budget of the whole search (None: unlimited); past it the
    /// report is UNKNOWN with what was established so far.
    pub timeout: Option<std::time::Duration>,
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        ThresholdOptions {
            direction: None,
            eps: 1e-3,
            max: None,
            verify: VerifyOptions::default().max_splits(0),
            max_bisections: 40,
            timeout: None,
        }
    }
}

impl ThresholdOptions {
    pub fn direction(mut self, d: Option<SearchDirection>) -> Self {
        self.direction = d;
        self
    }
    pub fn eps(mut self, e: f64) -> Self {
        self.eps = e;
        self
    }
    pub fn max(mut self, m: Option<f64>) -> Self {
        self.max = m;
        self
    }
    pub fn timeout(mut self, t: Option<std::time::Duration>) -> Self {
        self.timeout = t;
        self
    }
}

/// What the search established.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThresholdOutcome {
    /// `[0, safe]` PROVED, `unsafe` REFUTED by a replayed counterexample, `unsafe - safe <= eps`.
    Certified,
    /// The whole range `[0, max]` is PROVED.
    NoViolation,
    /// The property already fails without the attack (value 0).
    ViolatedWithoutAttack,
    /// Neither a proof nor a counterexample closes the bracket to `eps`.
    Unknown,
}

impl ThresholdOutcome {
    pub fn name(self) -> &'static str {
        match self {
            ThresholdOutcome::Certified => "CERTIFIED",
            ThresholdOutcome::NoViolation => "PROVED",
            ThresholdOutcome::ViolatedWithoutAttack => "REFUTED",
            ThresholdOutcome::Unknown => "UNKNOWN",
        }
    }
}

/// How the proved side of a bracket was established.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SearchMethod {
    /// One affine pass per start choice decides every sub-range `[0, t]`.
    Affine,
    /// The passes fell short: bisection with full verifications closed it.
    Bisection,
    /// Every candidate verified in turn (a jam's durations: finitely many).
    Enumeration,
}

impl SearchMethod {
    pub fn name(self) -> &'static str {
        match self {
            SearchMethod::Affine => "affine",
            SearchMethod::Bisection => "bisection",
            SearchMethod::Enumeration => "enumeration",
        }
    }
}

impl std::fmt::Display for SearchMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a threshold searches, as its report words it: an offset's value,
/// a ramp's drift rate, a jam's duration, a lag, a loss's longest burst, a
/// detector's tolerance or a gain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Searched {
    Value,
    DriftRate,
    JamDuration,
    Delay,
    ReplayLag,
    Latency,
    LossBurst,
    Tolerance,
    Gain,
}

impl Searched {
    /// What the value of attack `a` is: a ramp's drift rate, or a value.
    pub fn value_of(a: &platoon_model::AttackUnit) -> Searched {
        match a.shape {
            AttackShape::Ramp(_) => Searched::DriftRate,
            _ => Searched::Value,
        }
    }

    /// The quantity in words ("every drift rate in [0, 0.07]").
    pub fn noun(self) -> &'static str {
        match self {
            Searched::Value | Searched::Gain => "value",
            Searched::DriftRate => "drift rate",
            Searched::JamDuration => "jam duration (s)",
            Searched::Delay => "delay (s)",
            Searched::ReplayLag => "replay lag (s)",
            Searched::Latency => "latency (s)",
            Searched::LossBurst => "longest burst of loss (s)",
            Searched::Tolerance => "tolerance",
        }
    }

    /// What the report names as searched on unit `name`: "attack1" for a
    /// value (and a gain, whose name is `name`), else "attack1's drift
    /// rate", "attack1's jam duration (s)", "det1's tolerance".
    pub fn label(self, name: &str) -> String {
        match self {
            Searched::Value | Searched::Gain => name.to_string(),
            _ => format!("{name}'s {}", self.noun()),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ThresholdReport {
    pub scenario: String,
    pub source: String,
    pub semantics: String,
    pub horizon: f64,
    /// What is searched, named ([`Searched::label`]).
    pub attack: String,
    /// What is searched.
    pub searched: Searched,
    pub connection: String,
    /// The attacker chooses a value afresh at every active step (the bracket bounds those values).
    pub each_step: bool,
    /// The other uncertain parameters: the bracket holds for every value of them.
    pub over: Vec<(String, f64, f64)>,
    pub property: String,
    pub formula: String,
    pub direction: SearchDirection,
    /// Where the search starts when it is not 0: a gain's scenario value
    /// (the proved range is then between it and `safe`, which are values of
    /// the gain, as `unsafe` is).
    pub from: Option<f64>,
    pub eps: f64,
    pub max: f64,
    pub outcome: ThresholdOutcome,
    /// Largest magnitude t with `[0, t]` proved (in the direction).
    pub safe: Option<f64>,
    /// Smallest magnitude found whose simulation violates the property.
    #[serde(rename = "unsafe")]
    pub unsafe_: Option<f64>,
    /// The violation at `unsafe`.
    pub counterexample: Option<Counterexample>,
    /// How the proved side was established.
    pub method: SearchMethod,
    pub reach_passes: usize,
    pub simulations: usize,
    pub reason: Option<String>,
    pub elapsed_ms: f64,
}

impl ThresholdReport {
    /// A search over `searched` not yet begun (UNKNOWN, nothing established):
    /// what it covers (the scenario, its semantics, the property, every other
    /// uncertain parameter in `over`); the caller names what is searched.
    pub fn unstarted<S: Spec>(model: &Model, spec: &S, searched: ParamId) -> Self {
        ThresholdReport {
            scenario: model.name.clone(),
            source: model.source.clone(),
            semantics: model.semantics_line(),
            horizon: model.horizon(),
            attack: String::new(),
            searched: Searched::Value,
            connection: String::new(),
            each_step: false,
            over: model
                .uncertain()
                .into_iter()
                .filter(|&id| id != searched)
                .map(|id| {
                    let p = model.param(id);
                    (model.param_name(id), p.lo(), p.hi())
                })
                .collect(),
            property: spec.name(),
            formula: spec.formula(),
            direction: SearchDirection::Up,
            from: None,
            eps: 0.0,
            max: 0.0,
            outcome: ThresholdOutcome::Unknown,
            safe: None,
            unsafe_: None,
            counterexample: None,
            method: SearchMethod::Affine,
            reach_passes: 0,
            simulations: 0,
            reason: None,
            elapsed_ms: 0.0,
        }
    }
}

/// Default search range for an attack on `port`: speed 50 m/s, acceleration 10 m/s^2, position 100 m.
pub fn default_max(m: &Model, attack: usize) -> f64 {
    let a = &m.attacks[attack];
    let port = match a.to {
        InPort::CarAccel(_) => "accel",
        InPort::Cacc(_, s) => CACC_INPUTS[s],
        InPort::Attack(_) => "",
    };
    if port.starts_with('v') {
        50.0
    } else if port.starts_with("acc") {
        10.0
    } else {
        100.0
    }
}

/// The connection an attack sits on, as written.
pub fn connection_name(m: &Model, attack: usize) -> String {
    let a = &m.attacks[attack];
    format!(
        "{} -> {}",
        m.output_name(a.input as usize),
        m.input_name(a.to)
    )
}

/// The model with attack `j`'s value set to `v` (a point or a range).
fn with_value(m: &Model, j: usize, v: Param) -> Model {
    let mut c = m.clone();
    c.set_param(ParamId::AttackValue(j), v);
    c
}

/// Magnitude range `[0, t]` in direction `d` as a value range.
fn range(d: SearchDirection, t: f64) -> Param {
    match d {
        SearchDirection::Up => Param::Range(0.0, t),
        SearchDirection::Down => Param::Range(-t, 0.0),
    }
}

/// Certified threshold of attack `attack` for `spec`.
pub fn threshold<S: Spec>(
    model: &Model,
    spec: &S,
    attack: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let t0 = Instant::now();
    let search = Search::new(model, spec, attack, opts, t0)?;
    let mut report = search.empty_report();
    search.run(&mut report)?;
    report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(report)
}

/// One threshold search: the question and its budget.
struct Search<'a, S> {
    model: &'a Model,
    spec: &'a S,
    attack: usize,
    opts: &'a ThresholdOptions,
    each_step: bool,
    direction: SearchDirection,
    max: f64,
    deadline: Option<Instant>,
    /// The parameters a counterexample reports.
    reported: Vec<ParamId>,
}

/// The affine passes over `[0, max]`, one per attack-start choice.
struct Passes {
    /// (the box's model, its per-step per-atom forms in the value's symbols)
    tubes: Vec<(Model, Vec<LinearEnclosure>)>,
    /// The value range of the passes.
    slo: f64,
    shi: f64,
}

/// Why a search phase stopped early.
enum Halt {
    Timeout,
    Failed(ReachError),
}

impl From<ReachError> for Halt {
    fn from(e: ReachError) -> Self {
        Halt::Failed(e)
    }
}

impl<'a, S: Spec> Search<'a, S> {
    fn new(
        model: &'a Model,
        spec: &'a S,
        attack: usize,
        opts: &'a ThresholdOptions,
        t0: Instant,
    ) -> Result<Self, ReachError> {
        let a = model
            .attacks
            .get(attack)
            .ok_or(ReachError::NoSuchAttack(attack))?;
        if a.timing.kind == AttackKind::None {
            return Err(ReachError::NeverActive(a.name.clone()));
        }
        if a.shape == platoon_model::AttackShape::Jam {
            return Err(ReachError::JamHasNoValue(a.name.clone()));
        }
        if a.shape.lag().is_some() {
            return Err(ReachError::LagHasNoValue(a.name.clone(), a.shape.name()));
        }
        // A constant value, or an each-step attacker: the bound of what it may choose at every step.
        let (lo, hi, each_step) = match &a.value {
            AttackValue::Const(p) => (p.lo(), p.hi(), false),
            AttackValue::EachStep(lo, hi) => (*lo, *hi, true),
            AttackValue::Sequence(_) => return Err(ReachError::SequenceValue(a.name.clone())),
        };
        if !(opts.eps > 0.0 && opts.eps.is_finite()) {
            return Err(ReachError::BadEps(opts.eps));
        }
        let direction = opts.direction.unwrap_or(if lo < 0.0 || hi < 0.0 {
            SearchDirection::Down
        } else {
            SearchDirection::Up
        });
        let max = opts.max.unwrap_or_else(|| default_max(model, attack));
        if !(max > 0.0 && max.is_finite()) {
            return Err(ReachError::BadMax(max));
        }
        let mut reported = crate::verify::reported_params(model);
        reported.retain(|&id| id != ParamId::AttackValue(attack));
        reported.insert(0, ParamId::AttackValue(attack));
        Ok(Search {
            model,
            spec,
            attack,
            opts,
            each_step,
            direction,
            max,
            deadline: opts.timeout.map(|d| t0 + d),
            reported,
        })
    }

    fn empty_report(&self) -> ThresholdReport {
        let (model, attack) = (self.model, self.attack);
        let searched = Searched::value_of(&model.attacks[attack]);
        ThresholdReport {
            attack: searched.label(&model.attacks[attack].name),
            searched,
            connection: connection_name(model, attack),
            each_step: self.each_step,
            direction: self.direction,
            eps: self.opts.eps,
            max: self.max,
            method: SearchMethod::Affine,
            ..ThresholdReport::unstarted(model, self.spec, ParamId::AttackValue(attack))
        }
    }

    /// The phases: without the attack, the affine passes, the proved side, the
    /// simulated side, the bisection fallback. A timeout ends any phase with UNKNOWN.
    fn run(&self, report: &mut ThresholdReport) -> Result<(), ReachError> {
        match self.phases(report) {
            Ok(()) => Ok(()),
            Err(Halt::Failed(e)) => Err(e),
            Err(Halt::Timeout) => {
                report.outcome = ThresholdOutcome::Unknown;
                report.reason = Some(format!(
                    "the timeout ({} s) expired before the bracket was closed to eps = {}",
                    self.opts.timeout.map_or(0.0, |d| d.as_secs_f64()),
                    self.opts.eps
                ));
                Ok(())
            }
        }
    }

    fn phases(&self, report: &mut ThresholdReport) -> Result<(), Halt> {
        if let Some(c) = self.sim_at(0.0, report)? {
            report.outcome = ThresholdOutcome::ViolatedWithoutAttack;
            report.unsafe_ = Some(0.0);
            report.counterexample = Some(c);
            report.reason = Some("the property fails with the attack value 0".into());
            return Ok(());
        }
        let passes = self.affine_passes(report)?;
        let safe = self.largest_proved(&passes);
        if let Some(s) = safe {
            self.self_check(&passes, s)?;
        }
        if safe == Some(self.max) {
            report.outcome = ThresholdOutcome::NoViolation;
            report.safe = safe;
            return Ok(());
        }
        report.safe = safe;
        let Some((below, u, cex)) = self.first_violation(safe.unwrap_or(0.0), report)? else {
            report.reason = Some(format!(
                "no simulated violation up to {}, but the enclosure does not prove [0, {}] either",
                self.max, self.max
            ));
            return Ok(());
        };
        let (u, cex) = self.narrow_violation(below, u, cex, report)?;
        report.unsafe_ = Some(u);
        report.counterexample = Some(cex);
        self.close_proof(report)?;
        self.conclude(report);
        Ok(())
    }

    fn check_time(&self) -> Result<(), Halt> {
        match self.deadline {
            Some(d) if Instant::now() > d => Err(Halt::Timeout),
            _ => Ok(()),
        }
    }

    /// The verify options of a fallback run, within what is left of the timeout.
    fn verify_opts(&self, base: &VerifyOptions) -> VerifyOptions {
        let left = self
            .deadline
            .map(|d| d.saturating_duration_since(Instant::now()));
        base.clone().timeout(match (base.timeout, left) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        })
    }

    /// The attack's value at magnitude t: a point, or the range [0, t] of an each-step attacker.
    fn value_at(&self, t: f64) -> Param {
        if self.each_step && t > 0.0 {
            range(self.direction, t)
        } else {
            Param::Point(self.direction.sign() * t)
        }
    }

    /// A violation at magnitude `t`: one replayed run, or a verification of
    /// whatever else is still uncertain (each-step values, starts, states).
    fn sim_at(&self, t: f64, report: &mut ThresholdReport) -> Result<Option<Counterexample>, Halt> {
        self.check_time()?;
        report.simulations += 1;
        let mut m = with_value(self.model, self.attack, self.value_at(t));
        if self.each_step && t == 0.0 {
            m.attacks[self.attack].value = AttackValue::Const(Param::Point(0.0));
        }
        if m.uncertain().is_empty() && m.noisy_channels().is_empty() {
            return Ok(replay(&m, self.spec, &self.reported));
        }
        let refute = self.verify_opts(&VerifyOptions::default().max_splits(0));
        let r = verify(&m, self.spec, &refute)?;
        if r.counterexample.is_none() && matches!(r.stop, StopReason::Timeout { .. }) {
            self.check_time()?;
        }
        Ok(r.counterexample.map(|mut c| {
            // The value is a point here, so verify did not name it: the point is all of it.
            if !self.each_step {
                let name = self.model.param_name(ParamId::AttackValue(self.attack));
                c.point.insert(0, (name, self.direction.sign() * t));
            }
            c
        }))
    }

    /// One affine pass over `[0, max]` per attack-start choice: every sub-range
    /// `[0, t]` is decided from them.
    fn affine_passes(&self, report: &mut ThresholdReport) -> Result<Passes, Halt> {
        let boxed = with_value(self.model, self.attack, range(self.direction, self.max));
        let (slo, shi) = match range(self.direction, self.max) {
            Param::Range(lo, hi) => (lo, hi),
            Param::Point(x) => (x, x),
        };
        let mut tubes = Vec::new();
        for b in crate::verify::root_boxes(&boxed)? {
            self.check_time()?;
            let mb = b.apply(&boxed);
            let linear = self.affine_pass(&mb)?;
            report.reach_passes += 1;
            tubes.push((mb, linear));
        }
        Ok(Passes { tubes, slo, shi })
    }

    fn affine_pass(&self, mb: &Model) -> Result<Vec<LinearEnclosure>, ReachError> {
        let rounding = self
            .opts
            .verify
            .method
            .affine()
            .and_then(|a| a.rounding)
            .unwrap_or_else(|| AffineReach::rounding_for(mb));
        let (first, end) = self.value_symbols(&Symbols::new(mb, rounding))?;
        let shapes = shape_table(mb);
        let fp = AffineReach::default().with_rounding(rounding).flowpipe(
            &Problem::new(mb, self.spec, &shapes),
            RunOptions {
                record_outputs: false,
                capture: Capture::Linear { first, end },
            },
        );
        Ok(fp.linear)
    }

    /// The symbols of the attack's value: one, or one per active step (contiguous ids).
    fn value_symbols(&self, symbols: &Symbols) -> Result<(usize, usize), ReachError> {
        if !self.each_step {
            let id = symbols
                .param_symbol(ParamId::AttackValue(self.attack))
                .ok_or(ReachError::Internal("the attack value has no symbol"))?;
            return Ok((id, id + 1));
        }
        let ids: Vec<usize> = symbols
            .each_step
            .iter()
            .filter(|((j, _), _)| *j == self.attack)
            .map(|(_, &id)| id)
            .collect();
        match (ids.iter().min(), ids.iter().max()) {
            (Some(&a), Some(&b)) if b + 1 - a == ids.len() => Ok((a, b + 1)),
            (None, _) => Ok((0, 0)),
            _ => Err(ReachError::Internal("each-step symbols are not contiguous")),
        }
    }

    /// The tube of every pass restricted to magnitudes `[0, t]`.
    fn sub_tubes<'p>(
        &self,
        passes: &'p Passes,
        t: f64,
    ) -> impl Iterator<Item = (&'p Model, Tube)> + 'p {
        let (atoms, v_end, d) = (self.spec.atoms(), self.direction.sign() * t, self.direction);
        passes
            .tubes
            .iter()
            .map(move |(m, linear)| (m, sub_tube(linear, atoms, v_end, passes.slo, passes.shi, d)))
    }

    fn proves(&self, passes: &Passes, t: f64) -> bool {
        self.sub_tubes(passes, t)
            .all(|(_, tube)| self.spec.check(&tube).truth == Truth::True)
    }

    /// The largest t (to within eps / 16) whose `[0, t]` the passes prove;
    /// none when even 0 is not proved (the enclosure is too loose there).
    fn largest_proved(&self, passes: &Passes) -> Option<f64> {
        if self.proves(passes, self.max) {
            return Some(self.max);
        }
        if !self.proves(passes, 0.0) {
            return None;
        }
        let (mut lo, mut hi) = (0.0, self.max);
        while hi - lo > self.opts.eps / 16.0 {
            let mid = lo + (hi - lo) / 2.0;
            if self.proves(passes, mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }

    /// Sampled runs of the proved range `[0, safe]` lie inside its tubes.
    fn self_check(&self, passes: &Passes, safe: f64) -> Result<(), ReachError> {
        for (i, (mb, tube)) in self.sub_tubes(passes, safe).enumerate() {
            let proved = with_value(mb, self.attack, self.value_at(safe));
            crate::selfcheck::check_box(&proved, self.spec, &tube, i as u64)
                .map_err(ReachError::Escape)?;
        }
        Ok(())
    }

    /// The first simulated violation above `base`, searched outward in
    /// doubling steps: (the last magnitude that held, the violating one, its run).
    fn first_violation(
        &self,
        base: f64,
        report: &mut ThresholdReport,
    ) -> Result<Option<(f64, f64, Counterexample)>, Halt> {
        let (max, mut step, mut below) = (self.max, self.opts.eps / 2.0, base);
        while base + step <= max * (1.0 + 1e-12) {
            let t = (base + step).min(max);
            if let Some(c) = self.sim_at(t, report)? {
                return Ok(Some((below, t, c)));
            }
            below = t;
            step *= 2.0;
        }
        Ok(self.sim_at(max, report)?.map(|c| (below, max, c)))
    }

    /// Bisection of the simulated side to eps / 4 between `below` (holds) and `u` (fails).
    fn narrow_violation(
        &self,
        mut below: f64,
        mut u: f64,
        mut cex: Counterexample,
        report: &mut ThresholdReport,
    ) -> Result<(f64, Counterexample), Halt> {
        while u - below > self.opts.eps / 4.0 {
            let mid = below + (u - below) / 2.0;
            match self.sim_at(mid, report)? {
                Some(c) => {
                    u = mid;
                    cex = c;
                }
                None => below = mid,
            }
        }
        Ok((u, cex))
    }

    /// Closes the proof side if the affine passes left it short of `unsafe - eps`:
    /// bisection with full verifications.
    fn close_proof(&self, report: &mut ThresholdReport) -> Result<(), Halt> {
        let eps = self.opts.eps;
        let mut u = report.unsafe_.unwrap_or(self.max);
        let mut s = report.safe.unwrap_or(f64::NEG_INFINITY);
        if u - s <= eps {
            return Ok(());
        }
        report.method = SearchMethod::Bisection;
        let mut lo_t = s.max(0.0);
        let mut target = u - eps / 2.0;
        for _ in 0..self.opts.max_bisections {
            if target <= lo_t || u - s <= eps {
                break;
            }
            self.check_time()?;
            let m = with_value(self.model, self.attack, range(self.direction, target));
            report.reach_passes += 1;
            let r = verify(&m, self.spec, &self.verify_opts(&self.opts.verify))?;
            match r.outcome {
                Outcome::Proved => {
                    s = target;
                    report.safe = Some(s);
                    lo_t = target;
                    target = u - eps / 2.0;
                }
                Outcome::Refuted => {
                    if let Some(c) = r.counterexample {
                        let v = self.violating_magnitude(&c, target);
                        if v < u {
                            u = v;
                            report.unsafe_ = Some(u);
                            report.counterexample = Some(c);
                        }
                    }
                    target = lo_t + (target - lo_t) / 2.0;
                }
                Outcome::Unknown => target = lo_t + (target - lo_t) / 2.0,
            }
        }
        Ok(())
    }

    /// The magnitude of a counterexample of a verification over `[0, target]`.
    fn violating_magnitude(&self, c: &Counterexample, target: f64) -> f64 {
        if self.each_step {
            return target;
        }
        let name = self.model.param_name(ParamId::AttackValue(self.attack));
        c.point
            .iter()
            .find(|p| p.0 == name)
            .map_or(target, |p| p.1.abs())
    }

    fn conclude(&self, report: &mut ThresholdReport) {
        let eps = self.opts.eps;
        let u = report.unsafe_.unwrap_or(self.max);
        if report.safe.is_some_and(|s| u - s <= eps * (1.0 + 1e-9)) {
            report.outcome = ThresholdOutcome::Certified;
            return;
        }
        report.reason = Some(match report.safe {
            Some(s) => format!(
                "the bracket [{s}, {u}] is wider than eps = {eps}: the enclosure of this model is not tight enough near the threshold"
            ),
            None => "no range [0, t] could be proved (the property may fail, or the enclosure is too loose, near value 0)".into(),
        });
    }
}

/// The tube of the sub-box "value magnitude in [0, t]" from one pass over the whole range.
fn sub_tube(
    linear: &[LinearEnclosure],
    atoms: usize,
    v_end: f64,
    slo: f64,
    shi: f64,
    d: SearchDirection,
) -> Tube {
    // The symbol maps ε ∈ [-1, 1] onto [slo, shi] through c + r ε (centre and radius as the engine made them).
    let (c, r) = crate::affine::centre_radius(slo, shi);
    let to_eps = |v: f64| if r > 0.0 { (v - c) / r } else { 0.0 };
    let (v0, v1) = match d {
        SearchDirection::Up => (0.0, v_end),
        SearchDirection::Down => (v_end, 0.0),
    };
    // Outward: a little wider than the exact ε range (the division rounds).
    let e0 = (to_eps(v0) - 4.0 * f64::EPSILON).max(-1.0);
    let e1 = (to_eps(v1) + 4.0 * f64::EPSILON).min(1.0);
    let mut t = Tube::with_atoms(atoms);
    for row in linear.chunks(atoms) {
        t.push_step(row.iter().map(|l| l.bounds(e0, e1)));
    }
    t
}
