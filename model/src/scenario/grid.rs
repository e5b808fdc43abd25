//! The time grid: the step h, the horizon T (a whole number of steps), and
//! how the units are run (master, integrator, precision).

use super::ctx::{grid_time, Ctx, Num, WHOLE};
use super::raw::RawScenario;
use super::MAX_STEPS;
use crate::error::{Origin, ScenarioError};
use crate::model::{Integrator, Master, Precision};
use std::ops::Range;

/// The step grid and how the units are run.
pub(super) struct Grid {
    pub(super) h: f64,
    pub(super) horizon: f64,
    pub(super) steps: usize,
    pub(super) master: Master,
    pub(super) integrator: Integrator,
    pub(super) precision: Precision,
}

impl Grid {
    /// The authors' float32 controllers (`precision = "f32-cacc"`).
    pub(super) fn f32(&self) -> bool {
        self.precision == Precision::F32Cacc
    }
}

/// `h`, `T` (blamed with care: see below), `master`, `integrator`, `precision`.
pub(super) fn compile_grid(c: &Ctx, raw: &RawScenario) -> Result<Grid, ScenarioError> {
    let map = c.map;
    let h = raw.h.as_ref().map_or(Ok(0.1), |v| c.positive(v, "h"))?;
    let horizon = raw
        .horizon
        .as_ref()
        .map_or(Ok(100.0), |v| c.positive(v, "T"))?;
    // The step count is T/h: blame T when given, unless only h came from --set
    // (the user just changed it); blame h when T is the default.
    let from_set = |span: Range<usize>| matches!(map.origin(Some(span)), Origin::Set { .. });
    let (hspan, hfield) = match (&raw.horizon, &raw.h) {
        (Some(t), Some(h)) if from_set(h.span()) && !from_set(t.span()) => (h.span(), "h"),
        (Some(t), _) => (t.span(), "T"),
        (None, Some(h)) => (h.span(), "h"),
        (None, None) => (WHOLE, "T"),
    };
    let n = horizon / h;
    if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "the horizon T = {} s is not a whole number of steps of h = {} s ({} steps)",
                Num(horizon),
                Num(h),
                Num(n)
            ),
            Some(if n.floor() >= 1.0 {
                format!(
                    "use T = {} or T = {}",
                    grid_time(n.floor(), h),
                    grid_time(n.ceil(), h)
                )
            } else {
                format!("use T = {}", grid_time(n.ceil(), h))
            }),
        ));
    }
    if n.round() < 1.0 {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "the horizon T = {} s is shorter than one step h = {} s",
                Num(horizon),
                Num(h)
            ),
            None,
        ));
    }
    if n.round() > MAX_STEPS as f64 {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "T / h = {} steps is more than this tool holds (at most {MAX_STEPS} steps)",
                Num(n.round())
            ),
            Some("increase h or shorten T".into()),
        ));
    }
    let steps = n.round() as usize;
    let master = c.choice(&raw.master, "master", Master::Jacobi)?;
    let integrator = c.choice(&raw.integrator, "integrator", Integrator::Euler)?;
    let precision = c.choice(&raw.precision, "precision", Precision::F64)?;
    Ok(Grid {
        h,
        horizon,
        steps,
        master,
        integrator,
        precision,
    })
}
