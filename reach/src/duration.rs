//! Certified thresholds counted in steps: the longest jam, from the
//! attack's start, the longest delay, replay lag or link latency, and the
//! longest burst of a link's loss that keep the property, with every shorter one PROVED and the next one REFUTED by a
//! replayed counterexample.
//!
//! A jam of d steps is a window attack active for d steps; a delay, a
//! replay or a latency of d steps is the unit with that lag (the step function is
//! deterministic given the schedule, so each is an ordinary verification).
//! Counts are finite and few (at most the horizon's steps), so each is
//! verified in turn over the whole box (every other uncertain parameter,
//! every start of a start interval): longer is not always worse, so nothing
//! is skipped.

use crate::error::ReachError;
use crate::spec::Spec;
use crate::threshold::{
    connection_name, SearchMethod, Searched, ThresholdOptions, ThresholdOutcome, ThresholdReport,
};
use crate::verify::{verify, Outcome, VerifyOptions};
use platoon_model::attack::{AttackKind, Schedule};
use platoon_model::{AttackShape, Lag, Model, Param, ParamId};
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

/// The model with attack `j` a delay, a replay or a link's latency (as it
/// is) of `d` steps.
pub fn lag_of(model: &Model, j: usize, d: usize) -> Option<Model> {
    let lag = Lag::fixed(d);
    let shape = match model.attacks.get(j)?.shape {
        AttackShape::Delay(_) => AttackShape::Delay(lag),
        AttackShape::Replay(_) => AttackShape::Replay(lag),
        AttackShape::Latency(_) => AttackShape::Latency(lag),
        _ => return None,
    };
    let mut m = model.clone();
    // A range of lags had the lag as its value: one lag has none.
    m.attacks[j].value = platoon_model::AttackValue::Const(Param::Point(0.0));
    m.set_shape(j, shape);
    Some(m)
}

/// The model with link `j`'s loss bursts of at most `d` steps (its other
/// bounds kept), or None for a unit without a loss.
pub fn loss_burst_of(model: &Model, j: usize, d: usize) -> Option<Model> {
    let a = model.attacks.get(j)?;
    if a.beacon.is_none() || !platoon_model::choice::is_choice(a) {
        return None;
    }
    let mut m = model.clone();
    m.attacks[j].bounds.max_burst = Some(d);
    // The window of held values follows the bound: its history slots too.
    m.set_shape(j, m.attacks[j].shape);
    Some(m)
}

/// What a threshold counted in steps varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Counted {
    /// A jam's duration (a window from the attack's start).
    JamDuration,
    /// A delay's, a replay's or a link's latency lag.
    Lag,
    /// A link's longest burst of loss (`loss.max_burst`).
    LossBurst,
}

impl Counted {
    fn model(self, model: &Model, j: usize, d: usize) -> Option<Model> {
        match self {
            Counted::JamDuration => jam_of(model, j, d),
            Counted::Lag => lag_of(model, j, d),
            Counted::LossBurst => loss_burst_of(model, j, d),
        }
    }

    /// What is searched: a jam's duration, a delay's, a replay's or a
    /// latency's lag, a loss's longest burst.
    fn searched(self, model: &Model, j: usize) -> Searched {
        if self == Counted::LossBurst {
            return Searched::LossBurst;
        }
        match model.attacks[j].shape {
            AttackShape::Replay(_) => Searched::ReplayLag,
            AttackShape::Latency(_) => Searched::Latency,
            AttackShape::Delay(_) => Searched::Delay,
            _ => Searched::JamDuration,
        }
    }

    /// The largest count worth verifying (s): to the horizon from the
    /// earliest start (a longer jam or delay delivers nothing new within
    /// it); for a replay or a latency the horizon (a longer one delivers the
    /// first value throughout).
    fn default_max(self, model: &Model, j: usize) -> f64 {
        let a = &model.attacks[j];
        if self == Counted::LossBurst {
            return model.horizon();
        }
        match a.shape {
            AttackShape::Replay(_) | AttackShape::Latency(_) => model.horizon(),
            _ => model.round_time(model.horizon() - a.attack_time.lo()),
        }
    }
}

/// The certified threshold counted in steps of attack unit `j`: a jam's
/// duration, a delay's, a replay's or a link's lag (seconds), up to
/// `opts.max` seconds.
pub fn counted_threshold<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let a = model.attacks.get(j).ok_or(ReachError::NoSuchAttack(j))?;
    if a.beacon.is_some() {
        return loss_burst(model, spec, j, opts);
    }
    match a.shape {
        AttackShape::Jam => jam_duration(model, spec, j, opts),
        AttackShape::Delay(_) | AttackShape::Replay(_) | AttackShape::Latency(_) => {
            enumerate(model, spec, j, opts, Counted::Lag)
        }
        _ => Err(ReachError::Internal(
            "a threshold in steps is a jam's, a delay's, a replay's or a latency's",
        )),
    }
}

/// The certified longest harmless jam of attack `j` (seconds), up to `opts.max` seconds.
pub fn jam_duration<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let a = model.attacks.get(j).ok_or(ReachError::NoSuchAttack(j))?;
    if a.shape != AttackShape::Jam {
        return Err(ReachError::Internal("a duration threshold is a jam's"));
    }
    // A window's end is a time: with a range of starts, later starts would
    // be verified with shorter jams than the duration claimed.
    if a.attack_time.point().is_none() {
        return Err(ReachError::JamDurationNeedsStart(a.name.clone()));
    }
    if !matches!(a.value, platoon_model::AttackValue::Const(_)) {
        return Err(ReachError::ChosenJamHasNoDuration(a.name.clone()));
    }
    enumerate(model, spec, j, opts, Counted::JamDuration)
}

/// The certified longest burst of loss (seconds) link `j` tolerates, its
/// other loss bounds kept, up to `opts.max` seconds; a link without a loss
/// (a beacon alone) has none to search.
pub fn loss_burst<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    opts: &ThresholdOptions,
) -> Result<ThresholdReport, ReachError> {
    let a = model.attacks.get(j).ok_or(ReachError::NoSuchAttack(j))?;
    if !platoon_model::choice::is_choice(a) {
        return Err(ReachError::NoLossToSearch(a.name.clone()));
    }
    enumerate(model, spec, j, opts, Counted::LossBurst)
}

/// Verifies every count d = 1, 2, ... steps in turn up to the maximum; the
/// first refuted one ends the search with its replayed counterexample.
fn enumerate<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    opts: &ThresholdOptions,
    what: Counted,
) -> Result<ThresholdReport, ReachError> {
    let t0 = Instant::now();
    let h = model.h;
    let max = opts.max.unwrap_or_else(|| what.default_max(model, j));
    let mut r = report(model, spec, j, max, what);
    let vopts = VerifyOptions::default();
    let secs = |d: usize| model.round_time(d as f64 * h);
    let mut d = 1;
    while (d as f64) * h <= max + 1e-9 * h {
        if opts.timeout.is_some_and(|t| t0.elapsed() > t) {
            r.reason = Some(format!("the timeout stopped the search at {} s", secs(d)));
            break;
        }
        let Some(m) = what.model(model, j, d) else {
            break;
        };
        // Each verification gets what is left of the timeout.
        let left = opts.timeout.map(|t| t.saturating_sub(t0.elapsed()));
        let v = verify(&m, spec, &vopts.clone().timeout(left))?;
        r.reach_passes += 1;
        match v.outcome {
            Outcome::Proved => r.safe = Some(secs(d)),
            Outcome::Refuted => {
                r.unsafe_ = Some(secs(d));
                r.counterexample = v.counterexample;
                r.simulations += 1;
                break;
            }
            Outcome::Unknown => {
                let what = match what {
                    Counted::LossBurst => "burst of loss",
                    _ => model.attacks[j].shape.name(),
                };
                r.reason = Some(format!(
                    "a {what} of {} s is neither proved nor refuted: {}",
                    secs(d),
                    v.reason.unwrap_or_default()
                ));
                break;
            }
        }
        d += 1;
    }
    if r.unsafe_.is_some() && d == 1 {
        without_attack(model, spec, j, &mut r)?;
    }
    r.outcome = match (r.safe, r.unsafe_, &r.reason) {
        (None, Some(_), None) => ThresholdOutcome::ViolatedWithoutAttack,
        (_, Some(_), None) => ThresholdOutcome::Certified,
        (_, None, None) => ThresholdOutcome::NoViolation,
        _ => ThresholdOutcome::Unknown,
    };
    if r.outcome == ThresholdOutcome::NoViolation {
        r.safe = Some(max);
    }
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(r)
}

/// When the shortest count (one step) is refuted: whether the property
/// holds without the attack (then 0 s is the proved side of the bracket) or
/// fails without it too (its counterexample replaces the attack's).
fn without_attack<S: Spec>(
    model: &Model,
    spec: &S,
    j: usize,
    r: &mut ThresholdReport,
) -> Result<(), ReachError> {
    // A link's loss is the network's: without it, no message is lost (its
    // beacon still sends when it sends).
    if let Some(m) = loss_burst_of(model, j, 0) {
        return settle_without_attack(&m, spec, r);
    }
    let mut m = model.clone();
    m.set_param(
        ParamId::AttackTime(j),
        Param::Point(m.attacks[j].attack_time.lo()),
    );
    let a = &mut m.attacks[j];
    a.timing.kind = AttackKind::None;
    a.schedule = Some(Arc::new(Schedule::build(a.timing, model.steps)));
    settle_without_attack(&m, spec, r)
}

/// [`without_attack`]'s verdict on the attack-free model `m`, into `r`.
fn settle_without_attack<S: Spec>(
    m: &Model,
    spec: &S,
    r: &mut ThresholdReport,
) -> Result<(), ReachError> {
    let v = verify(m, spec, &VerifyOptions::default())?;
    r.reach_passes += 1;
    match v.outcome {
        Outcome::Proved => r.safe = Some(0.0),
        Outcome::Refuted => {
            r.counterexample = v.counterexample;
            r.simulations += 1;
        }
        Outcome::Unknown => {
            r.reason = Some(format!(
                "without the attack the property is neither proved nor refuted: {}",
                v.reason.unwrap_or_default()
            ))
        }
    }
    Ok(())
}

fn report<S: Spec>(model: &Model, spec: &S, j: usize, max: f64, what: Counted) -> ThresholdReport {
    ThresholdReport {
        attack: what.searched(model, j).label(&model.attacks[j].name),
        searched: what.searched(model, j),
        connection: connection_name(model, j),
        eps: model.h,
        max,
        method: SearchMethod::Enumeration,
        ..ThresholdReport::unstarted(model, spec, ParamId::AttackValue(j))
    }
}
