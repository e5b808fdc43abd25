//! Detectors on a receiver's incoming V2V streams (beyond-the-paper.md,
//! section 4): what each checks, and its one evaluation over any [`Domain`].
//!
//! A detector watches what its car's controller reads, at the moment it
//! reads it: the same input values the law gets, and the car's radar
//! reading ([`Radar`]: the true gap and relative speed of the same step's
//! outputs, plus that step's radar noise). Its alarm latches: once a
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
use crate::radar::Radar;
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
    /// received x_prec, the radar's its reading (true positions plus noise).
    RadarGap { tolerance: Param },
    /// |(v_prec - v) - radar relative speed| <= tolerance (the radar's
    /// reading: true speeds plus noise).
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
    /// The outputs the controller reads from (the car's own true values).
    pub from: &'a [D],
    /// The car's radar reading (given whenever a radar check watches the car).
    pub radar: Option<&'a Radar<D>>,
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

/// What a check compares: the input slot it judges, the residual, and
/// the band the residual must stay in.
struct Judged<D> {
    slot: usize,
    residual: D,
    band: Band<D>,
}

/// Where a residual must stay for the check to keep silent.
enum Band<D> {
    /// In [lo, hi] (a missing bound is infinite).
    Within(Option<D>, Option<D>),
    /// Above 0 (the sanity check: a claimed gap <= 0 fires).
    Positive,
}

impl<D: Domain> Band<D> {
    fn symmetric(tolerance: &D) -> Self {
        Band::Within(Some(tolerance.clone().scale(-1.0)), Some(tolerance.clone()))
    }

    /// 1 if `r` leaves the band, else 0: fl(r - hi) > 0 exactly when r > hi
    /// (and fl(lo - r) > 0 when r < lo), so the f64 interpretation compares
    /// the residual as computed with the bounds.
    fn outside(&self, r: &D) -> D {
        let one = || D::constant(1.0);
        let zero = || D::constant(0.0);
        match self {
            Band::Within(lo, hi) => {
                let low = lo
                    .as_ref()
                    .map_or_else(zero, |lo| lo.sub(r).select_gt(0.0, one(), zero()));
                match hi {
                    Some(hi) => r.sub(hi).select_gt(0.0, one(), low),
                    None => low,
                }
            }
            Band::Positive => r.select_gt(0.0, zero(), one()),
        }
    }

    /// Whether every value `r` may take lies in the band already: then the
    /// message needs no keeping (and keeping it would only add rounding).
    fn holds(&self, r: &D) -> bool {
        match self {
            Band::Within(lo, hi) => {
                lo.as_ref().is_none_or(|lo| r.inf() >= lo.sup())
                    && hi.as_ref().is_none_or(|hi| r.sup() <= hi.inf())
            }
            Band::Positive => r.inf() > 0.0,
        }
    }

    /// `r` brought into the band (its closure).
    fn keep(&self, r: &D) -> D {
        match self {
            Band::Within(lo, hi) => r.kept_in(lo.as_ref(), hi.as_ref()),
            Band::Positive => r.kept_in(Some(&D::constant(0.0)), None),
        }
    }
}

/// What `check` judges of car `i`'s inputs `inp` (`memory`: the previous
/// message's, none at the first judged step, where rate and kinematic checks
/// have nothing to compare with).
fn judged<D: Domain>(
    m: &Model,
    i: usize,
    check: &Check,
    tolerance: &D,
    inp: &[&D; 8],
    seen: &Seen<'_, D>,
    memory: Option<[&D; 2]>,
) -> Option<Judged<D>> {
    let len = m.vehicle_length(i);
    let l = m.layout;
    let own_v = &seen.from[l.car_v(i)];
    let radar = || {
        seen.radar
            .expect("a car with a radar check is given its radar reading")
    };
    let within = |slot, residual| {
        Some(Judged {
            slot,
            residual,
            band: Band::symmetric(tolerance),
        })
    };
    match *check {
        Check::Range { slot, lo, hi } => Some(Judged {
            slot,
            residual: inp[slot].clone(),
            band: Band::Within(
                lo.is_finite().then(|| D::constant(lo)),
                hi.is_finite().then(|| D::constant(hi)),
            ),
        }),
        Check::Rate { slot, .. } => {
            let [last, _] = memory?;
            within(slot, inp[slot].sub(last))
        }
        Check::Kinematic { .. } => {
            let [x, v] = memory?;
            within(slot::X_PREC, inp[slot::X_PREC].sub(x).axpy(-m.h, v))
        }
        Check::RadarGap { .. } => {
            let claimed = radar_gap(inp[slot::X_PREC], len, inp[slot::X]);
            within(slot::X_PREC, claimed.sub(&radar().gap))
        }
        Check::RadarSpeed { .. } => {
            let claimed = inp[slot::V_PREC].sub(inp[slot::V_ME]);
            within(slot::V_PREC, claimed.sub(&radar().relative_speed(own_v)))
        }
        Check::Sanity => Some(Judged {
            slot: slot::X_PREC,
            residual: radar_gap(inp[slot::X_PREC], len, inp[slot::X]),
            band: Band::Positive,
        }),
    }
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
    match judged(m, i, check, tolerance, &seen.inputs, seen, memory) {
        Some(j) => j.band.outside(&j.residual),
        None => D::constant(0.0),
    }
}

/// Car `i`'s inputs at evaluation `k` as an analysis of stealthy runs sees
/// them: each of its detectors in turn keeps what it judges within its band
/// ([`Domain::on_stealthy_run`]; the f64 run reads its messages unchanged).
pub fn stealthy_inputs<D: Domain>(
    m: &Model,
    i: usize,
    k: usize,
    seen: &Seen<'_, D>,
    tolerance: &[D],
) -> [D; 8] {
    let mut inp: [D; 8] = seen.inputs.map(|v| v.clone());
    let first = first_judged(m.master);
    if k < first {
        return inp;
    }
    let l = m.layout;
    let previous = seen.before.filter(|_| k > first);
    for (d, det) in m.detectors.iter().enumerate().filter(|(_, d)| d.car == i) {
        let memory = previous.map(|b| [&b[l.detector_memory(d, 0)], &b[l.detector_memory(d, 1)]]);
        let refs: [&D; 8] = core::array::from_fn(|s| &inp[s]);
        let Some(j) = judged(m, i, &det.check, &tolerance[d], &refs, seen, memory) else {
            continue;
        };
        if j.band.holds(&j.residual) {
            continue;
        }
        let kept = j.band.keep(&j.residual);
        inp[j.slot] = D::on_stealthy_run(&inp[j.slot], &j.residual, &kept);
    }
    inp
}

/// What a rate or kinematic check keeps of this message for the next one.
fn remember<D: Domain>(check: &Check, inp: &[&D; 8]) -> [D; 2] {
    match *check {
        Check::Rate { slot, .. } => [inp[slot].clone(), D::constant(0.0)],
        _ => [inp[slot::X_PREC].clone(), inp[slot::V_PREC].clone()],
    }
}
