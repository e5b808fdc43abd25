//! The certified threshold of a jam's duration: the longest jam, from the
//! attack's start, that keeps the property, with every shorter one PROVED
//! and the next one REFUTED by a replayed counterexample.
//!
//! A jam of d steps is a window attack active for d steps; durations are
//! finite and few (at most the horizon's steps), so each is verified in turn
//! over the whole box (every other uncertain parameter, every start of a
//! start interval): longer is not always worse, so nothing is skipped.

use crate::error::ReachError;
use crate::spec::Spec;
use crate::threshold::{
    connection_name, SearchDirection, SearchMethod, ThresholdOptions, ThresholdOutcome,
    ThresholdReport,
};
use crate::verify::{verify, Outcome, VerifyOptions};
use platoon_model::attack::{AttackKind, Schedule};
use platoon_model::{AttackShape, Model, ParamId};
use std::sync::Arc;
use std::time::Instant;

/// The model with attack `j` (whose start is a point) a jam of `d` active
/// steps from its start, or None when no window from that start lasts `d`
/// steps within the horizon.
pub fn jam_of(model: &Model, j: usize, d: usize) -> Option<Model> {
    let mut m = model.clone();
    let start = m.attacks[j].attack_time.lo();
    // The window's end is its last active time: `d` steps after the first.
    let end = m.round_time(start + (d.checked_sub(1)? as f64) * m.h);
    let a = &mut m.attacks[j];
    a.timing.kind = AttackKind::Window;
    a.timing.end = end;
    a.attack_time.point()?;
    let schedule = Schedule::build(a.timing, model.steps);
    if schedule.active_steps() < d {
        return None;
    }
    a.schedule = Some(Arc::new(schedule));
    Some(m)
}

/// The certified longest harmless jam of attack `j` (seconds), up to `opts.max` seconds.
pub fn jam_duration<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let t0 = Instant::now();
    let a = model.attacks.get(j).ok_or(ReachError::NoSuchAttack(j))?;
    if a.shape != AttackShape::Jam {
        return Err(ReachError::Internal("a duration threshold is a jam's"));
    }
    // A window's end is a time: with a range of starts, later starts would
    // be verified with shorter jams than the duration claimed.
    if a.attack_time.point().is_none() {
        return Err(ReachError::JamDurationNeedsStart(a.name.clone()));
    }
    let h = model.h;
    let max = opts
        .max
        .unwrap_or_else(|| model.horizon() - a.attack_time.lo());
    let mut r = report(model, spec, j, max, h);
    let vopts = VerifyOptions::default();
    let mut d = 1;
    while (d as f64) * h <= max + 1e-9 * h {
        if opts.timeout.is_some_and(|t| t0.elapsed() > t) {
            r.reason = Some(format!(
                "the timeout stopped the search at {} s",
                model.round_time(d as f64 * h)
            ));
            break;
        }
        let Some(m) = jam_of(model, j, d) else { break };
        let v = verify(&m, spec, &vopts)?;
        r.reach_passes += 1;
        match v.outcome {
            Outcome::Proved => r.safe = Some(model.round_time(d as f64 * h)),
            Outcome::Refuted => {
                r.unsafe_ = Some(model.round_time(d as f64 * h));
                r.counterexample = v.counterexample;
                r.simulations += 1;
                break;
            }
            Outcome::Unknown => {
                r.reason = Some(format!(
                    "a jam of {} s is neither proved nor refuted: {}",
                    model.round_time(d as f64 * h),
                    v.reason.unwrap_or_default()
                ));
                break;
            }
        }
        d += 1;
    }
    r.outcome = match (r.safe, r.unsafe_, &r.reason) {
        (_, Some(_), _) if d == 1 => ThresholdOutcome::ViolatedWithoutAttack,
        (_, Some(_), _) => ThresholdOutcome::Certified,
        (_, None, None) => ThresholdOutcome::NoViolation,
        _ => ThresholdOutcome::Unknown,
    };
    if r.outcome == ThresholdOutcome::NoViolation {
        r.safe = Some(max);
    }
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(r)
}

fn report<S: Spec>(model: &Model, spec: &S, j: usize, max: f64, h: f64) -> ThresholdReport {
    ThresholdReport {
        scenario: model.name.clone(),
        source: model.source.clone(),
        semantics: model.semantics_line(),
        horizon: model.horizon(),
        attack: format!("{}'s jam duration (s)", model.attacks[j].name),
        connection: connection_name(model, j),
        each_step: false,
        over: model
            .uncertain()
            .into_iter()
            .filter(|&id| id != ParamId::AttackValue(j))
            .map(|id| {
                let p = model.param(id);
                (model.param_name(id), p.lo(), p.hi())
            })
            .collect(),
        property: spec.name(),
        formula: spec.formula(),
        direction: SearchDirection::Up,
        eps: h,
        max,
        outcome: ThresholdOutcome::Unknown,
        safe: None,
        unsafe_: None,
        counterexample: None,
        method: SearchMethod::Enumeration,
        reach_passes: 0,
        simulations: 0,
        reason: None,
        elapsed_ms: 0.0,
    }
}
