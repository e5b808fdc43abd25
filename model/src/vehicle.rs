//! Plexe's vehicle (SUMO's `CC` car-following model): a first-order engine
//! lag between the commanded and the actual acceleration, and SUMO's update
//! of one step (`MSCFModel_CC::finalizeSpeed`, `FirstOrderLagModel`,
//! `MSVehicle::executeMove`). Written once over [`Domain`], so the simulator
//! reproduces SUMO's traces and the reach engine encloses the same clamps.

use crate::domain::Domain;
use serde::{Deserialize, Serialize};

/// One vehicle's engine and limits, as SUMO's vType and Plexe's `CC_VehicleVariables` hold them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Engine {
    /// The lag's time constant (s): `tau` of `FirstOrderLagModel`.
    pub tau: f64,
    /// Largest actual acceleration (m/s²): the vType's `accel`, also `maxNextSpeed`'s.
    pub accel: f64,
    /// Largest actual deceleration (m/s², positive): the vType's `decel`.
    pub decel: f64,
    /// Bounds of the commanded acceleration (Plexe's `uMin`, `uMax`).
    pub u_min: f64,
    pub u_max: f64,
}

impl Engine {
    /// Plexe's defaults: tau 0.5 s, u within ±1e6; accel and decel are the vType's.
    pub const PLEXE_TAU: f64 = 0.5;
    pub const PLEXE_U_BOUND: f64 = 1e6;

    /// alpha = dt / (tau + dt) and 1 - alpha, as `FirstOrderLagModel::computeParameters`.
    pub fn lag(&self, h: f64) -> (f64, f64) {
        let alpha = h / (self.tau + h);
        (alpha, 1.0 - alpha)
    }
}

/// A vehicle's state after one step: position, speed, actual and commanded acceleration.
#[derive(Clone, Debug)]
pub struct Moved<D> {
    pub x: D,
    pub v: D,
    pub a: D,
    pub u: D,
}

/// SUMO's `NUMERICAL_EPS` (StdDefs.h): the free speed a car with no
/// predecessor keeps at least (a stopped leader creeps at 1 mm/s).
pub const NUMERICAL_EPS: f64 = 0.001;

/// One SUMO step of a `CC` vehicle at speed `v` and stored acceleration `a`
/// whose controller asks for `u_ctrl` (docs/sumo-cc.md, sections 4 and 5):
/// - plan: the controller's speed max(0, v + u_ctrl TS) (`_v`), capped by
///   `maxNextSpeed` v + accel TS; with no vehicle ahead (`free`) the free
///   speed is at least [`NUMERICAL_EPS`];
/// - move: the commanded acceleration recovered from the planned speed,
///   (v_safe - v) / TS, clamped to [u_min, u_max]; the lag
///   clamp(alpha u + (1 - alpha) a, -decel, accel); the speed max(0, v + e TS),
///   zero below `NUMERICAL_EPS_SPEED` = 1e-4 TS; the stored acceleration
///   (v' - v) / TS; the position moved with the new speed, x + v' TS.
#[inline(always)]
pub fn plexe_move<D: Domain>(
    e: &Engine,
    h: f64,
    free: bool,
    x: &D,
    v: &D,
    a: &D,
    u_ctrl: &D,
) -> Moved<D> {
    let wanted = v.clone().axpy(h, u_ctrl);
    let max_next = v.clone().add_const(e.accel * h);
    let floor = if free { NUMERICAL_EPS } else { 0.0 };
    // Where max(floor, .) cannot bind, the planned speed is min(max_next,
    // wanted) and u = fl(fl(min(max_next, wanted) - v) / h) is the min of the
    // two rates recovered from them (fl is monotone, so the min commutes with
    // the subtraction and the division): the controller's u and the engine's
    // cap, each recovered (see `recovered_rate`), which keeps their
    // correlations with the speed. Where the cap cannot bind on any run
    // (wanted - max_next <= 0), u is the controller's alone.
    let u = if wanted.inf() >= floor {
        let rate = D::recovered_rate(&wanted, v, h, u_ctrl);
        if wanted.sub(&max_next).sup() <= 0.0 {
            rate
        } else {
            D::recovered_rate(&max_next, v, h, &D::constant(e.accel)).min(&rate)
        }
    } else {
        let planned = wanted.clamp(0.0, f64::INFINITY).clamp(floor, f64::INFINITY);
        max_next.min(&planned).sub(v).div_const(h)
    };
    let u = u.clamp(e.u_min, e.u_max);
    let (alpha, one_minus_alpha) = e.lag(h);
    let actual = D::lin2(alpha, &u, one_minus_alpha, a).clamp(-e.decel, e.accel);
    let moved = v.clone().axpy(h, &actual);
    // `|vN| < NUMERICAL_EPS_SPEED` gives 0 (vN >= 0 here, and for doubles
    // vN >= eps is vN > the double below eps).
    let eps_speed = (0.1 * NUMERICAL_EPS * h).next_down();
    let (v1, a1) = if moved.inf() > eps_speed {
        let a1 = D::recovered_rate(&moved, v, h, &actual);
        (moved, a1)
    } else {
        let kept = moved.clamp(0.0, f64::INFINITY);
        let v1 = kept.select_gt(eps_speed, kept.clone(), D::constant(0.0));
        let a1 = v1.sub(v).div_const(h);
        (v1, a1)
    };
    let x1 = x.clone().axpy(h, &v1);
    Moved {
        x: x1,
        v: v1,
        a: a1,
        u,
    }
}
