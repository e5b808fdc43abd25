//! The methods a worst case tries, and how their brackets combine: each
//! lower end is sound and each witness replayed, so the bracket keeps the
//! best of both ends; and what an open bracket says.

use super::WorstReport;
use crate::engine::Rounding;
use crate::method::{AffineReach, Method};
use crate::verify::StopReason;
use platoon_model::{AttackValue, Model};
use std::time::Instant;

/// The affine method refined: first enough generations of rounding symbols
/// to cover the whole horizon (none recycled, so no correlation is boxed
/// away), then a window 4 times shorter, down to every step.
pub(super) fn finer(m: Method, model: &Model) -> Option<Method> {
    let a = m.affine()?;
    let r = a
        .rounding
        .unwrap_or_else(|| AffineReach::rounding_for(model));
    let covering = |window: usize| (model.steps + 1).div_ceil(window);
    let next = if r.window * r.generations < model.steps + 1 {
        Rounding {
            window: r.window,
            generations: covering(r.window),
        }
    } else if r.window > 1 {
        let window = (r.window / 4).max(1);
        Rounding {
            window,
            generations: covering(window).max(r.generations * (r.window / window)),
        }
    } else {
        return None;
    };
    (model.cars.len() <= 16).then(|| Method::Affine(a.with_rounding(next)))
}

/// The better ends of two brackets of the same question (both sound).
pub(super) fn joined(a: WorstReport, b: WorstReport) -> WorstReport {
    let mut r = if b.lower >= a.lower {
        b.clone()
    } else {
        a.clone()
    };
    let (wa, wb) = (a.upper, b.upper);
    let witness_of_b = match (wa, wb) {
        (Some(x), Some(y)) => y <= x,
        (None, Some(_)) => true,
        _ => false,
    };
    let w = if witness_of_b { b.clone() } else { a.clone() };
    r.upper = w.upper;
    r.witness = w.witness;
    r.boxes = a.boxes + b.boxes;
    r.splits = a.splits + b.splits;
    r.certified = r.upper.is_some_and(|u| u - r.lower <= r.eps);
    r
}

/// The bracket's verdict and reason once the search is over.
pub(super) fn finished(mut r: WorstReport, model: &Model, t0: Instant) -> WorstReport {
    r.certified = r.upper.is_some_and(|u| u - r.lower <= r.eps);
    if r.certified {
        r.stop = StopReason::Decided;
    }
    r.reason = (!r.certified).then(|| why_open(&r, model));
    r.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    r
}

/// Why the bracket is wider than eps, in words.
pub(super) fn why_open(r: &WorstReport, model: &Model) -> String {
    let degenerate = r.covers.parameters.is_empty()
        && r.covers.each_step.is_empty()
        && r.covers.attack_times.is_empty();
    let (lower, eps, stop) = (r.lower, r.eps, r.stop);
    let mut s = match r.upper {
        None if r.stealthy && r.lower == f64::INFINITY => {
            "every run of the set raises an alarm (the enclosures show it): there is no stealthy run".to_string()
        }
        None if r.stealthy && degenerate => {
            "the one run of the set raises an alarm: there is no stealthy run".to_string()
        }
        None if r.stealthy => {
            "no replayed run kept every detector silent, so there is no witness".to_string()
        }
        None => "no candidate run could be simulated, so there is no witness".to_string(),
        Some(u) if stop == StopReason::NothingToSplit => format!(
            "the bracket [{lower}, {u}] is wider than {eps}, and no constant parameter is left to bisect"
        ),
        Some(u) => format!("the bracket [{lower}, {u}] is wider than {eps}: {stop}"),
    };
    let each_step = model
        .attacks
        .iter()
        .any(|a| matches!(a.value, AttackValue::EachStep(..)));
    if r.upper.is_some() && stop == StopReason::NothingToSplit && each_step {
        s += "; an each-step attacker's witnesses are vertices of the critical atom's affine form (pulled back below the detectors), and the enclosure of a nonlinear model (clamps, detectors' bands, float32 rounding) can stay away from them";
    }
    s
}
