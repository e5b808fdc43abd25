//! Detectors on a receiver's incoming V2V streams (beyond-the-paper.md,
//! section 4): what each checks, and its one evaluation over any [`Domain`].
//!
//! A detector watches what its car's controller reads, at the moment it
//! reads it: the same input values the law gets, and the radar's true gap
//! and relative speed from the same step's outputs. Its alarm latches: once a
//! check fires, the alarm stays 1 for the rest of the run. Its response is to
//! record the alarm (`Monitor`) or to switch the car to ACC from the alarm on,
//! the very evaluation that fires included (`Fallback`): the receiver checks
//! a message before it uses it.
//!
//! The alarm is a value of the run's domain. On f64 it is 0 or 1; a sound
//! domain that cannot decide a check returns an enclosure of both (through
//! [`Domain::select_gt`]), and the law that follows is the hull of both laws,
//! which is sound for every run whichever way the check went.

use crate::control::{radar_gap, slot, Acc};
use crate::domain::Domain;
use crate::model::{Master, Model, Param};
use serde::{Deserialize, Serialize};

/// The names of a detector's two memories in traces: `<name>.last`,
/// `<name>.last_v` (the previous message's value, and for a kinematic check
/// the previous speed).
pub const DETECTOR_MEMORY: [&str; 2] = ["last", "last_v"];

/// A detector on car `car`'s incoming streams.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detector {
    pub name: String,
    /// The car (0-based) whose controller's inputs it watches.
    pub car: usize,
    pub check: Check,
    pub response: Response,
}

/// What a detector checks; it fires when the check fails.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Check {
    /// The input in `slot` lies in `[lo, hi]`.
    Range { slot: usize, lo: f64, hi: f64 },
    /// |m_k - m_{k-1}| <= tolerance for the input in `slot` (from its second message).
    Rate { slot: usize, tolerance: Param },
    /// The predecessor's claims agree with each other:
    /// |x_k - x_{k-1} - h v_{k-1}| <= tolerance (from the second message).
    Kinematic { tolerance: Param },
    /// |claimed gap - radar gap| <= tolerance, the claimed gap from the
    /// received x_prec, the radar's from the true positions.
    RadarGap { tolerance: Param },
    /// |(v_prec - v) - radar relative speed| <= tolerance.
    RadarSpeed { tolerance: Param },
    /// The paper's sanity check: the claimed gap x_prec - x - len is > 0.
    Sanity,
}

/// What an alarm does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// Records the alarm (`alarm.<name>` in the trace).
    Monitor,
    /// The car runs this ACC on its radar from the alarm on.
    Fallback(Acc),
}

impl Check {
    pub fn kind_name(&self) -> &'static str {
        match self {
            Check::Range { .. } => "range",
            Check::Rate { .. } => "rate",
            Check::Kinematic { .. } => "kinematic",
            Check::RadarGap { .. } => "radar-gap",
            Check::RadarSpeed { .. } => "radar-speed",
            Check::Sanity => "sanity",
        }
    }

    /// The tolerance a user may set or leave uncertain.
    pub fn tolerance(&self) -> Option<Param> {
        match *self {
            Check::Rate { tolerance, .. }
            | Check::Kinematic { tolerance }
            | Check::RadarGap { tolerance }
            | Check::RadarSpeed { tolerance } => Some(tolerance),
            Check::Range { .. } | Check::Sanity => None,
        }
    }

    /// Replaces the tolerance (no effect on checks without one).
    pub fn set_tolerance(&mut self, p: Param) {
        match self {
            Check::Rate { tolerance, .. }
            | Check::Kinematic { tolerance }
            | Check::RadarGap { tolerance }
            | Check::RadarSpeed { tolerance } => *tolerance = p,
            Check::Range { .. } | Check::Sanity => {}
        }
    }

    /// Whether the check compares a message with the previous one.
    fn needs_memory(&self) -> bool {
        matches!(self, Check::Rate { .. } | Check::Kinematic { .. })
    }
}

/// What the detectors of one car see at one evaluation of its controller.
pub struct Seen<'a, D> {
    /// The controller's eight inputs as it reads them.
    pub inputs: [&'a D; 8],
    /// The outputs the controller reads from (the radar's true values).
    pub from: &'a [D],
    /// The outputs of the previous evaluation (latched alarms, memories), if
    /// there was one.
    pub before: Option<&'a [D]>,
}

/// The new state of a car's detectors after one evaluation, and the
/// alarm the car's fallback reads (none without a fallback detector).
pub struct Watched<D> {
    /// `(output index, value)` of every alarm and memory to store.
    pub store: Vec<(usize, D)>,
    pub fallback: Option<(D, Acc)>,
}

/// The first evaluation step whose inputs are all messages: 0 on the
/// synchronous master; 2 on the Jacobi one, where the controller's first
/// evaluation (step 1) reads the units' initial outputs, and an attack unit's
/// are placeholders (0) until it has run once. Detectors judge from here on.
pub fn first_judged(master: Master) -> usize {
    match master {
        Master::Synchronous => 0,
        Master::Jacobi => 2,
    }
}

/// Runs every detector of car `i` at evaluation step `k`; `tolerance[d]` is
/// detector d's tolerance in the run's domain.
pub fn watch<D: Domain>(
    m: &Model,
    i: usize,
    k: usize,
    seen: &Seen<'_, D>,
    tolerance: &[D],
) -> Watched<D> {
    let l = m.layout;
    let mut out = Watched {
        store: Vec::new(),
        fallback: None,
    };
    let first = first_judged(m.master);
    let previous = seen.before.filter(|_| k > first);
    for (d, det) in m.detectors.iter().enumerate().filter(|(_, d)| d.car == i) {
        let memory = previous.map(|b| [&b[l.detector_memory(d, 0)], &b[l.detector_memory(d, 1)]]);
        let fired = if k >= first {
            fires(m, i, &det.check, &tolerance[d], seen, memory)
        } else {
            D::constant(0.0)
        };
        let before = seen
            .before
            .map_or(D::constant(0.0), |b| b[l.alarm(d)].clone());
        let alarm = latch(&before, &fired);
        if let Response::Fallback(acc) = det.response {
            let any = match out.fallback.take() {
                Some((a, _)) => latch(&a, &alarm),
                None => alarm.clone(),
            };
            out.fallback = Some((any, acc));
        }
        out.store.push((l.alarm(d), alarm));
        if det.check.needs_memory() {
            let [m0, m1] = remember(&det.check, &seen.inputs);
            out.store.push((l.detector_memory(d, 0), m0));
            out.store.push((l.detector_memory(d, 1), m1));
        }
    }
    out
}

/// 1 from the first firing on: `fired` if it is 1, else what was latched.
#[inline(always)]
pub fn latch<D: Domain>(before: &D, fired: &D) -> D {
    fired.select_gt(0.5, D::constant(1.0), before.clone())
}

/// 1 if |r| > tolerance, else 0: fl(r - t) > 0 exactly when r > t, so the
/// f64 interpretation compares the residual as computed with the tolerance.
#[inline(always)]
fn outside<D: Domain>(r: &D, tolerance: &D) -> D {
    let below = r.clone().scale(-1.0).sub(tolerance);
    let low = below.select_gt(0.0, D::constant(1.0), D::constant(0.0));
    r.sub(tolerance).select_gt(0.0, D::constant(1.0), low)
}

/// Whether `check` fires (1) or not (0) on what car `i`'s controller reads.
fn fires<D: Domain>(
    m: &Model,
    i: usize,
    check: &Check,
    tolerance: &D,
    seen: &Seen<'_, D>,
    memory: Option<[&D; 2]>,
) -> D {
    let inp = &seen.inputs;
    let len = m.vehicle_length(i);
    let l = m.layout;
    let (pred_x, pred_v) = (&seen.from[l.vehicle_x(i)], &seen.from[l.vehicle_v(i)]);
    let (own_x, own_v) = (&seen.from[l.car_x(i)], &seen.from[l.car_v(i)]);
    let zero = || D::constant(0.0);
    match *check {
        Check::Range { slot, lo, hi } => {
            let m = inp[slot];
            let low = m
                .clone()
                .scale(-1.0)
                .select_gt(-lo, D::constant(1.0), zero());
            m.select_gt(hi, D::constant(1.0), low)
        }
        Check::Rate { slot, .. } => match memory {
            Some([last, _]) => outside(&inp[slot].sub(last), tolerance),
            None => zero(),
        },
        Check::Kinematic { .. } => match memory {
            Some([x, v]) => outside(&inp[slot::X_PREC].sub(x).axpy(-m.h, v), tolerance),
            None => zero(),
        },
        Check::RadarGap { .. } => {
            let claimed = radar_gap(inp[slot::X_PREC], len, inp[slot::X]);
            outside(&claimed.sub(&radar_gap(pred_x, len, own_x)), tolerance)
        }
        Check::RadarSpeed { .. } => {
            let claimed = inp[slot::V_PREC].sub(inp[slot::V_ME]);
            outside(&claimed.sub(&pred_v.sub(own_v)), tolerance)
        }
        Check::Sanity => {
            let gap = radar_gap(inp[slot::X_PREC], len, inp[slot::X]);
            gap.select_gt(0.0, zero(), D::constant(1.0))
        }
    }
}

/// What a rate or kinematic check keeps of this message for the next one.
fn remember<D: Domain>(check: &Check, inp: &[&D; 8]) -> [D; 2] {
    match *check {
        Check::Rate { slot, .. } => [inp[slot].clone(), D::constant(0.0)],
        _ => [inp[slot::X_PREC].clone(), inp[slot::V_PREC].clone()],
    }
}
