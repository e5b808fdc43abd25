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

use crate::engine::{shape_table, AffineReach, Algorithm, Capture, Linear, RunOptions, Symbols};
use crate::spec::{Spec, Truth, Tube};
use crate::verify::{replay, verify, Counterexample, Outcome, VerifyOptions};
use platoon_model::{AttackKind, AttackValue, InPort, Model, Param, ParamId, CACC_INPUTS};
use serde::Serialize;
use std::time::Instant;

/// Which way the attack value grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
    fn sign(self) -> f64 {
        match self {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        }
    }
}

#[derive(Clone, Debug)]
#[must_use]
pub struct ThresholdOptions {
    /// None: the sign of the scenario's value (up when it is 0).
    pub direction: Option<Direction>,
    /// Largest bracket width `unsafe - safe`.
    pub eps: f64,
    /// Largest |value| searched (None: by the attacked signal, see [`default_max`]).
    pub max: Option<f64>,
    /// How the fallback verifications run.
    pub verify: VerifyOptions,
    /// Bisection steps of the fallback.
    pub max_bisections: usize,
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        ThresholdOptions {
            direction: None,
            eps: 1e-3,
            max: None,
            verify: VerifyOptions::default().max_splits(0),
            max_bisections: 40,
        }
    }
}

impl ThresholdOptions {
    pub fn direction(mut self, d: Option<Direction>) -> Self {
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

#[derive(Clone, Debug, Serialize)]
pub struct ThresholdReport {
    pub scenario: String,
    pub source: String,
    pub semantics: String,
    pub horizon: f64,
    pub attack: String,
    pub connection: String,
    /// The attacker chooses a value afresh at every active step (the bracket bounds those values).
    pub each_step: bool,
    /// The other uncertain parameters: the bracket holds for every value of them.
    pub over: Vec<(String, f64, f64)>,
    pub property: String,
    pub formula: String,
    pub direction: Direction,
    pub eps: f64,
    pub max: f64,
    pub outcome: ThresholdOutcome,
    /// Largest magnitude t with `[0, t]` proved (in the direction).
    pub safe: Option<f64>,
    /// Smallest magnitude found whose simulation violates the property.
    pub unsafe_: Option<f64>,
    /// The violation at `unsafe`.
    pub counterexample: Option<Counterexample>,
    /// "affine" (one enclosure pass) or "bisection" (fallback), as used.
    pub method: &'static str,
    pub reach_passes: usize,
    pub simulations: usize,
    pub reason: Option<String>,
    pub elapsed_ms: f64,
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
fn range(d: Direction, t: f64) -> Param {
    match d {
        Direction::Up => Param::Range(0.0, t),
        Direction::Down => Param::Range(-t, 0.0),
    }
}

/// Certified threshold of attack `attack` for `spec`.
pub fn threshold<S: Spec>(
    model: &Model,
    spec: &S,
    attack: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, String> {
    let t0 = Instant::now();
    let a = model.attacks.get(attack).ok_or("no such attack")?;
    if a.timing.kind == AttackKind::None {
        return Err(format!(
            "{} is of kind \"none\": it never alters its input",
            a.name
        ));
    }
    // A constant value, or an each-step attacker: the bound of what it may choose at every step.
    let (lo, hi, each_step) = match &a.value {
        AttackValue::Const(p) => (p.lo(), p.hi(), false),
        AttackValue::EachStep(lo, hi) => (*lo, *hi, true),
        AttackValue::Sequence(_) => {
            return Err(format!(
                "{}: a replayed sequence of values has no threshold; give `value` as a number or {{ each_step = [lo, hi] }}",
                a.name
            ))
        }
    };
    if !(opts.eps > 0.0 && opts.eps.is_finite()) {
        return Err(format!("eps must be a positive number, found {}", opts.eps));
    }
    let direction = opts.direction.unwrap_or(if lo < 0.0 || hi < 0.0 {
        Direction::Down
    } else {
        Direction::Up
    });
    let max = opts.max.unwrap_or_else(|| default_max(model, attack));
    if !(max > 0.0 && max.is_finite()) {
        return Err(format!(
            "the search maximum must be a positive number, found {max}"
        ));
    }
    let mut report = ThresholdReport {
        scenario: model.name.clone(),
        source: model.source.clone(),
        semantics: model.semantics_line(),
        horizon: model.horizon(),
        attack: a.name.clone(),
        connection: connection_name(model, attack),
        each_step,
        over: model
            .uncertain()
            .into_iter()
            .filter(|&id| id != ParamId::AttackValue(attack))
            .map(|id| {
                let p = model.param(id);
                (model.param_name(id), p.lo(), p.hi())
            })
            .collect(),
        property: spec.name(),
        formula: spec.formula(),
        direction,
        eps: opts.eps,
        max,
        outcome: ThresholdOutcome::Unknown,
        safe: None,
        unsafe_: None,
        counterexample: None,
        method: "affine",
        reach_passes: 0,
        simulations: 0,
        reason: None,
        elapsed_ms: 0.0,
    };
    let sign = direction.sign();
    let uncertain: Vec<ParamId> = vec![ParamId::AttackValue(attack)];
    // The attack's value at magnitude t: a point, or the range [0, t] of an each-step attacker.
    let value_at = |t: f64| -> Param {
        if each_step && t > 0.0 {
            range(direction, t)
        } else {
            Param::Point(sign * t)
        }
    };
    let refute_opts = VerifyOptions::default().max_splits(0);
    let value_name = model.param_name(ParamId::AttackValue(attack));
    let sim_at = |t: f64, report: &mut ThresholdReport| -> Option<Counterexample> {
        report.simulations += 1;
        let mut m = with_value(model, attack, value_at(t));
        if each_step && t == 0.0 {
            m.attacks[attack].value = AttackValue::Const(Param::Point(0.0));
        }
        // Anything still uncertain (an each-step attacker, initial states, attack
        // starts, ...) makes the violation at t a question for `verify`, not one run.
        if m.uncertain().is_empty() {
            return replay(&m, spec, &uncertain);
        }
        verify(&m, spec, &refute_opts)
            .ok()
            .and_then(|r| r.counterexample)
    };

    // Without the attack.
    if let Some(c) = sim_at(0.0, &mut report) {
        report.outcome = ThresholdOutcome::ViolatedWithoutAttack;
        report.safe = None;
        report.unsafe_ = Some(0.0);
        report.counterexample = Some(c);
        report.reason = Some("the property fails with the attack value 0".into());
        report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        return Ok(report);
    }

    // One affine pass over [0, max] per attack-start choice: every sub-range [0, t]
    // is decided from them.
    let boxed = with_value(model, attack, range(direction, max));
    let (slo, shi) = match range(direction, max) {
        Param::Range(lo, hi) => (lo, hi),
        Param::Point(x) => (x, x),
    };
    let mut tubes: Vec<Vec<Linear>> = Vec::new();
    for b in crate::verify::root_boxes(&boxed)? {
        let mb = b.apply(&boxed);
        let rounding = opts
            .verify
            .affine
            .rounding
            .unwrap_or_else(|| AffineReach::rounding_for(&mb));
        let symbols = Symbols::new(&mb, rounding);
        // The symbols of the attack's value: one, or one per active step (contiguous ids).
        let (first, end) = if each_step {
            let ids: Vec<usize> = symbols
                .each_step
                .iter()
                .filter(|((j, _), _)| *j == attack)
                .map(|(_, &id)| id)
                .collect();
            match (ids.iter().min(), ids.iter().max()) {
                (Some(&a), Some(&b)) if b + 1 - a == ids.len() => (a, b + 1),
                (None, _) => (0, 0),
                _ => return Err("internal: each-step symbols are not contiguous".into()),
            }
        } else {
            let id = symbols
                .param_symbol(ParamId::AttackValue(attack))
                .ok_or("internal: the attack value has no symbol")?;
            (id, id + 1)
        };
        let fp = AffineReach::default().with_rounding(rounding).flowpipe(
            &mb,
            spec,
            &shape_table(&mb),
            RunOptions {
                record_outputs: false,
                capture: Capture::Linear { first, end },
            },
        );
        report.reach_passes += 1;
        tubes.push(fp.linear);
    }
    let proves = |t: f64| -> bool {
        tubes.iter().all(|linear| {
            spec.check(&sub_tube(
                linear,
                spec.atoms(),
                sign * t,
                slo,
                shi,
                direction,
            ))
            .truth
                == Truth::True
        })
    };

    if proves(max) {
        report.outcome = ThresholdOutcome::NoViolation;
        report.safe = Some(max);
        report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        return Ok(report);
    }
    // Largest proved t (to within eps / 16): proved(0) may fail if the enclosure is too loose.
    let mut safe = if proves(0.0) { Some(0.0) } else { None };
    if let Some(mut lo_t) = safe {
        let mut hi_t = max;
        while hi_t - lo_t > opts.eps / 16.0 {
            let mid = lo_t + (hi_t - lo_t) / 2.0;
            if proves(mid) {
                lo_t = mid;
            } else {
                hi_t = mid;
            }
        }
        safe = Some(lo_t);
    }

    // The unsafe side: the first simulated violation above `safe`, searched outward.
    let base = safe.unwrap_or(0.0);
    let mut step = opts.eps / 2.0;
    let mut below = base;
    let mut found: Option<(f64, Counterexample)> = None;
    while base + step <= max * (1.0 + 1e-12) {
        let t = (base + step).min(max);
        if let Some(c) = sim_at(t, &mut report) {
            found = Some((t, c));
            break;
        }
        below = t;
        step *= 2.0;
    }
    if found.is_none() {
        if let Some(c) = sim_at(max, &mut report) {
            found = Some((max, c));
        }
    }
    let Some((mut u, mut cex)) = found else {
        report.safe = safe;
        report.reason = Some(format!(
            "no simulated violation up to {max}, but the enclosure does not prove [0, {max}] either"
        ));
        report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        return Ok(report);
    };
    // Narrow the simulated side to eps / 4 by bisection between `below` (holds) and `u` (fails).
    while u - below > opts.eps / 4.0 {
        let mid = below + (u - below) / 2.0;
        match sim_at(mid, &mut report) {
            Some(c) => {
                u = mid;
                cex = c;
            }
            None => below = mid,
        }
    }
    report.unsafe_ = Some(u);
    report.counterexample = Some(cex);

    // Close the proof side if the affine pass left it short: bisection with full verifications.
    let mut s = safe.unwrap_or(f64::NEG_INFINITY);
    if u - s > opts.eps {
        report.method = "bisection";
        let mut lo_t = s.max(0.0);
        let mut target = u - opts.eps / 2.0;
        for _ in 0..opts.max_bisections {
            if target <= lo_t || u - s <= opts.eps {
                break;
            }
            let m = with_value(model, attack, range(direction, target));
            report.reach_passes += 1;
            let r = verify(&m, spec, &opts.verify)?;
            match r.outcome {
                Outcome::Proved => {
                    s = target;
                    lo_t = target;
                    target = u - opts.eps / 2.0;
                }
                Outcome::Refuted => {
                    // A violation below u: it becomes the unsafe side.
                    if let Some(c) = r.counterexample {
                        let v = if each_step {
                            target
                        } else {
                            c.point
                                .iter()
                                .find(|p| p.0 == value_name)
                                .map_or(target, |p| p.1.abs())
                        };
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
    }
    if s.is_finite() && s >= 0.0 {
        report.safe = Some(s);
    }
    if report
        .safe
        .is_some_and(|s| u - s <= opts.eps * (1.0 + 1e-9))
    {
        report.outcome = ThresholdOutcome::Certified;
    } else {
        report.reason = Some(match report.safe {
            Some(s) => format!(
                "the bracket [{s}, {u}] is wider than eps = {}: the enclosure of this model is not tight enough near the threshold",
                opts.eps
            ),
            None => "no range [0, t] could be proved (the property may fail, or the enclosure is too loose, near value 0)".into(),
        });
    }
    report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(report)
}

/// The tube of the sub-box "value magnitude in [0, t]" from one pass over the whole range.
fn sub_tube(linear: &[Linear], atoms: usize, v_end: f64, slo: f64, shi: f64, d: Direction) -> Tube {
    // The symbol maps ε ∈ [-1, 1] onto [slo, shi] through c + r ε (centre and radius as the engine made them).
    let (c, r) = crate::affine::centre_radius(slo, shi);
    let to_eps = |v: f64| if r > 0.0 { (v - c) / r } else { 0.0 };
    let (v0, v1) = match d {
        Direction::Up => (0.0, v_end),
        Direction::Down => (v_end, 0.0),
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
