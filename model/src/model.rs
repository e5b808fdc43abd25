//! The compiled, validated model: units, their parameters and the wiring of ports.

use crate::attack::{Schedule, Timing};
pub use crate::detector::{Check, Detector, Response, DETECTOR_MEMORY};
pub use crate::radar::{Channel, RadarNoise};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How units exchange values within a step (model.md, "Master algorithms").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Master {
    /// INTO-CPS Maestro: every connection delays by one step.
    Jacobi,
    /// Ideal discrete time: algebraic units evaluated in dependency order within the step.
    Synchronous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Forward Euler: x' = x + h v, v' = v + h u.
    Euler,
    /// Exact zero-order hold: x' = x + h v + h^2/2 u, v' = v + h u.
    Zoh,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    F64,
    /// The authors' C controller: inputs, parameters and output in float32, arithmetic in double.
    #[serde(rename = "f32-cacc")]
    F32Cacc,
}

impl Master {
    pub const ALL: [Master; 2] = [Master::Jacobi, Master::Synchronous];
    pub fn name(self) -> &'static str {
        match self {
            Master::Jacobi => "jacobi",
            Master::Synchronous => "synchronous",
        }
    }
}

impl Integrator {
    pub const ALL: [Integrator; 2] = [Integrator::Euler, Integrator::Zoh];
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Zoh => "zoh",
        }
    }
}

impl Precision {
    pub const ALL: [Precision; 2] = [Precision::F64, Precision::F32Cacc];
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32Cacc => "f32-cacc",
        }
    }
}

crate::attack::named_enum!(Master);
crate::attack::named_enum!(Integrator);
crate::attack::named_enum!(Precision);

/// `t` rounded to 1e-9 s when `h` >= 1e-6 s (the grid of any such h is far
/// coarser), `-0` as `0`; finer grids and huge times are returned as they are.
pub fn round_time(t: f64, h: f64) -> f64 {
    let r = (t * 1e9).round() / 1e9;
    if h >= 1e-6 && r.is_finite() {
        r + 0.0
    } else {
        t
    }
}

/// A model parameter: known, or only known to lie in `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Param {
    Point(f64),
    Range(f64, f64),
}

impl Param {
    pub fn lo(self) -> f64 {
        match self {
            Param::Point(x) => x,
            Param::Range(lo, _) => lo,
        }
    }
    pub fn hi(self) -> f64 {
        match self {
            Param::Point(x) => x,
            Param::Range(_, hi) => hi,
        }
    }
    pub fn point(self) -> Option<f64> {
        match self {
            Param::Point(x) => Some(x),
            Param::Range(lo, hi) if lo == hi => Some(lo),
            Param::Range(..) => None,
        }
    }
    pub fn mid(self) -> f64 {
        match self {
            Param::Point(x) => x,
            Param::Range(lo, hi) => {
                let m = lo + (hi - lo) / 2.0;
                // hi - lo overflows for ranges wider than f64::MAX.
                if m.is_finite() {
                    m
                } else {
                    lo / 2.0 + hi / 2.0
                }
            }
        }
    }
}

/// What an attack adds to its input while active.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum AttackValue {
    /// One value for the whole run (possibly unknown within a range).
    Const(Param),
    /// A value chosen afresh at every active step within `[lo, hi]`: the strongest bounded attacker.
    EachStep(f64, f64),
    /// A concrete value per step (index = step), e.g. an each-step counterexample being replayed.
    Sequence(Arc<Vec<f64>>),
}

/// The leader's acceleration: a(t_k) = offset + amplitude * shape_k.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// sin(2 pi f t + phase)
    Sine { frequency: f64, phase: f64 },
    /// 0 (the acceleration is the offset)
    Zero,
    /// The value of the segment that holds t: `accel[i]` on `[times[i], times[i+1])`.
    Piecewise { times: Vec<f64>, accel: Vec<f64> },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    pub shape: Shape,
    pub amplitude: Param,
    pub offset: Param,
}

impl Profile {
    /// The shape at step `k` exactly as the simulator computes it.
    #[inline]
    pub fn shape_sim(&self, k: usize, h: f64) -> f64 {
        let t = k as f64 * h;
        match &self.shape {
            Shape::Sine { frequency, phase } => {
                (2.0 * core::f64::consts::PI * frequency * t + phase).sin()
            }
            Shape::Zero => 0.0,
            Shape::Piecewise { times, accel } => {
                let i = times.partition_point(|&s| s <= t + 1e-9 * h);
                if i == 0 {
                    0.0
                } else {
                    accel[i - 1]
                }
            }
        }
    }

    /// A rigorous enclosure of the exact-arithmetic shape at step `k` (t = k h in real arithmetic).
    pub fn shape_exact(&self, k: usize, h: f64) -> inari::Interval {
        use crate::rigorous::{point, sin};
        match &self.shape {
            Shape::Sine { frequency, phase } => {
                let t = point(k as f64) * point(h);
                sin(inari::Interval::TAU * point(*frequency) * t + point(*phase))
            }
            _ => point(self.shape_sim(k, h)),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leader {
    pub x0: Param,
    pub v0: Param,
    pub length: f64,
    pub profile: Profile,
    /// Plexe's vehicle: the profile is the commanded acceleration, behind an engine lag.
    pub engine: Option<Engine>,
    /// Initial actual and commanded acceleration (with an engine).
    pub a0: f64,
    pub u0: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Car {
    pub x0: Param,
    pub v0: Param,
    pub length: f64,
    /// Plexe's vehicle (an engine lag, SUMO's update) or, without, a point mass.
    pub engine: Option<Engine>,
    /// Initial actual and commanded acceleration (with an engine).
    pub a0: f64,
    pub u0: f64,
}

pub use crate::control::{slot, ControllerKind, GainName, Gains, Law, CACC_INPUTS};
pub use crate::vehicle::Engine;

/// A controller unit (`caccN`, whatever its law).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cacc {
    /// The law with its gains; a gain given as a range has its midpoint
    /// here, and the range in `ranges`.
    pub law: Law,
    /// The law's gains given as ranges, for analysis (a simulation refuses them).
    #[serde(default)]
    pub ranges: Vec<(GainName, Param)>,
    /// Switch to ACC from a step on (the degraded platoon).
    pub fallback: Option<crate::control::Fallback>,
    /// Output index feeding each input of [`CACC_INPUTS`].
    pub inputs: [u32; 8],
}

/// An input port of some unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum InPort {
    CarAccel(usize),
    Cacc(usize, usize),
    Attack(usize),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttackUnit {
    pub name: String,
    /// The connection it sits on, as written: `from -> to`.
    pub from: u32,
    pub to: InPort,
    /// Output index feeding the attack's input.
    pub input: u32,
    pub timing: Timing,
    /// `attack_time` may be uncertain: every grid time in the range is a possible start.
    pub attack_time: Param,
    /// For a point `attack_time`.
    pub schedule: Option<Arc<Schedule>>,
    pub value: AttackValue,
    /// What the attack does to the link while active.
    pub shape: AttackShape,
    /// Bounds on a chosen jam's choices (none elsewhere).
    #[serde(default)]
    pub bounds: crate::choice::JamBounds,
    /// Its history slots in the output vector (empty unless its shape has a
    /// [`Lag`] or it is a chosen jam with a bounded burst): the link's input
    /// at the previous steps, newest first. Placed by [`place_history`],
    /// never by hand.
    pub history: std::ops::Range<usize>,
    /// A link's beacon (`[[link]]` with `beacon` or `loss`): the unit is a
    /// jam of the network, not an attack (see [`Beacon`]). None elsewhere.
    #[serde(default)]
    pub beacon: Option<Beacon>,
    /// Made by the loader from `[network]` (one of its generated links,
    /// `net.caccI.<input>`), not written as a `[[link]]`.
    #[serde(default)]
    pub network: bool,
}

/// A link's beacon period: the sender's message reaches the link only at
/// the steps k with k mod `period` == `phase` (phase < period); between
/// them the receiver holds the last value it got, a jam's `held(k)`. A
/// `[[link]]` with a beacon or a loss is one attack unit of shape
/// [`AttackShape::Jam`] active at every step, so the jam's one
/// implementation (`step::jammed`), its bounds ([`crate::choice`]), its
/// history window and its reach symbols serve it unchanged: the beacon
/// only forces the jam at the steps without a message. With a `loss`, the
/// unit's value is the chosen jam's each-step choice: the network is down
/// at the steps it chooses (within the bounds, counted in steps like any
/// chosen jam's), and a message sent while it is down is lost. One unit,
/// not a beacon unit and a loss unit in series: in series the receiver
/// would get a lost message later (or a message between beacons).
/// The phase given as a range is the unit's `attack_time` (each phase on
/// the grid is a start choice, [`AttackUnit::phase_choices`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Beacon {
    /// m >= 1 steps between messages.
    pub period: usize,
    /// The first message's step, in 0..period.
    pub phase: usize,
}

impl Beacon {
    /// Whether a message is sent at step `k`.
    #[inline(always)]
    pub fn sends(self, k: usize) -> bool {
        k % self.period == self.phase
    }
}

impl AttackUnit {
    /// How many history slots the attack needs over `0..=steps`: its lag's,
    /// or, for a chosen jam whose runs of jammed steps last at most L steps
    /// ([`crate::choice::JamBounds::window`]), L (the link's last L inputs
    /// are all a jammed receiver can hold).
    pub fn history_slots(&self, steps: usize) -> usize {
        match (self.shape.lag(), self.shape) {
            (Some(l), _) => l.slots(steps),
            (None, AttackShape::Jam) if crate::choice::is_choice(self) => {
                self.held_window().map_or(0, |w| Lag::fixed(w).slots(steps))
            }
            _ => 0,
        }
    }

    /// Whether the unit is part of the network (a link's latency, beacon
    /// or loss), not an attack.
    pub fn is_link(&self) -> bool {
        self.shape.is_link() || self.beacon.is_some()
    }

    /// The most steps a chosen jam's receiver goes without a delivery
    /// (the age of the value it holds), when its bounds limit it: from
    /// step W on the held value is one of the link's last W inputs. Without
    /// a beacon (or a beacon of one step) it is min(L, K)
    /// ([`crate::choice::JamBounds::window`]). With a beacon of m > 1 steps
    /// a message waits up to m - 1 steps, and K steps down in all lose at
    /// most K messages: (K + 1) m - 1. Outages of at most L steps lose at
    /// most what one outage covers only when the network stays up at least
    /// m steps between them (min_dwell D >= m: such a run holds a message):
    /// then a gap is at most L + 2m - 2 steps. Otherwise one-step outages
    /// at every message lose them all: no bound.
    pub fn held_window(&self) -> Option<usize> {
        let b = self.bounds;
        let m = match self.beacon {
            Some(beacon) if beacon.period > 1 => beacon.period,
            _ => return b.window(),
        };
        if b.window() == Some(0) {
            return Some(m - 1);
        }
        let by_total = b
            .max_jammed
            .map(|k| k.saturating_add(1).saturating_mul(m) - 1);
        let by_burst = b
            .max_burst
            .filter(|_| b.min_dwell.is_some_and(|d| d >= m))
            .map(|l| l.saturating_add(2 * m - 2));
        match (by_total, by_burst) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        }
    }

    /// A link's beacon phases (s) in its phase range, one per step on the
    /// grid, ascending: each is a distinct schedule of messages that
    /// verification covers (like an uncertain attack start). None for a
    /// unit without a beacon.
    pub fn phase_choices(&self, h: f64) -> Option<Vec<f64>> {
        self.beacon?;
        let (lo, hi) = (self.attack_time.lo(), self.attack_time.hi());
        let (first, last) = ((lo / h).round() as usize, (hi / h).round() as usize);
        Some(
            (first..=last)
                .map(|k| round_time(k as f64 * h, h))
                .collect(),
        )
    }

    /// Whether the link delivers nothing new at step `k` whatever the
    /// network's choice: its beacon sends no message then.
    #[inline(always)]
    pub fn silent(&self, k: usize) -> bool {
        self.beacon.is_some_and(|b| !b.sends(k))
    }
}

/// What an attack does to its link while active.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum AttackShape {
    /// Adds its value (the paper's attacks).
    Offset,
    /// Adds a drift: the value is a rate (see [`Ramp`]).
    Ramp(Ramp),
    /// Jams the link (denial of service): nothing is delivered, the receiver
    /// holds the last value it got; the value is unused.
    Jam,
    /// Delays the link: the messages sent while active arrive `lag` steps
    /// late; until the first of them arrives the receiver holds the last value
    /// it got. The value is unused.
    Delay(Lag),
    /// Replays the link: while active the receiver gets what the link carried
    /// `lag` steps earlier (its first value before that). The value is unused.
    Replay(Lag),
    /// Not an attack: the link's own latency (a `[[link]]` table), active
    /// from step 0 for good. Every message arrives `lag` steps late; before
    /// the first one does, the receiver has the link's first value (what a
    /// replay of `lag` steps delivers, and data as old as a delay's).
    Latency(Lag),
}

impl AttackShape {
    pub fn name(self) -> &'static str {
        match self {
            AttackShape::Offset => "offset",
            AttackShape::Ramp(_) => "ramp",
            AttackShape::Jam => "jam",
            AttackShape::Delay(_) => "delay",
            AttackShape::Replay(_) => "replay",
            AttackShape::Latency(_) => "latency",
        }
    }

    /// Whether the unit is a link's latency, part of the network, not an attack.
    pub fn is_link(self) -> bool {
        matches!(self, AttackShape::Latency(_))
    }

    /// The lag of a delay or a replay.
    pub fn lag(self) -> Option<Lag> {
        match self {
            AttackShape::Delay(l) | AttackShape::Replay(l) | AttackShape::Latency(l) => Some(l),
            _ => None,
        }
    }

    /// Whether the attack delivers no value of its own (it only withholds or
    /// reorders what the link carries), so it has no `value`.
    pub fn valueless(self) -> bool {
        matches!(
            self,
            AttackShape::Jam
                | AttackShape::Delay(_)
                | AttackShape::Replay(_)
                | AttackShape::Latency(_)
        )
    }
}

/// How far back a delay or a replay reaches, in steps (at least 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Lag {
    /// The lag, or for a lag that varies the longest (what the history
    /// must reach back).
    pub steps: usize,
    /// A delay's lag that varies in `shortest..=steps` (`lag = [lo, hi]`):
    /// the attack's value is then the lag in seconds, chosen at every
    /// active step (each-step) or fixed but unknown (a constant range,
    /// enumerated by verification). None: the lag is `steps`.
    #[serde(default)]
    pub shortest: Option<usize>,
}

impl Lag {
    /// A lag of `steps` steps.
    pub fn fixed(steps: usize) -> Lag {
        Lag {
            steps,
            shortest: None,
        }
    }

    /// Whether the lag varies (a range: chosen per step, or unknown).
    pub fn varies(self) -> bool {
        self.shortest.is_some()
    }

    /// History slots the lag needs over `0..=steps`: one per step it reaches
    /// back, but no more than the run has steps (a longer lag reaches before
    /// the run's first step on every step, where the first value is kept).
    pub fn slots(self, steps: usize) -> usize {
        self.steps.min(steps.saturating_add(1))
    }
}

/// Gives every attack with a lag its history slots, after the ports' outputs
/// and in attack order, and the layout their total: the one place that
/// places them (the loader and [`Model::set_shape`] call it).
pub fn place_history(attacks: &mut [AttackUnit], layout: &mut Layout, steps: usize) {
    let mut next = layout.outputs();
    for a in attacks.iter_mut() {
        let n = a.history_slots(steps);
        a.history = next..next + n;
        next += n;
    }
    layout.history = next - layout.outputs();
}

/// A slow drift (an attack meant to slip past detectors): at active step k
/// the offset is clamp(value (k - k0) h, -cap, cap), k0 the first active step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ramp {
    /// Largest |offset| (infinite: no cap).
    pub cap: f64,
}

impl Ramp {
    /// The offset at step `k` of a rate `rate`, `first` the first active step.
    #[inline(always)]
    pub fn offset<D: crate::Domain>(&self, rate: D, k: usize, first: usize, h: f64) -> D {
        let elapsed = k.saturating_sub(first) as f64 * h;
        rate.scale(elapsed).clamp(-self.cap, self.cap)
    }
}

/// When a platoon counts as broken (model.md), and what `platoon-intact` checks.
///
/// Both look at the same steps, the final window: every grid step whose time
/// lies in [T - `window`, T], T - `window` rounded up to the grid with the
/// property language's tolerance of [`crate::property::STEP_TOLERANCE`] steps
/// ([`Model::broken_window_start`]; with h = 0.1, T = 100 and window = 10.05
/// that is steps 900..=1000). Over that window they ask different questions:
/// - the simulator's `broken` (sim metrics): some car's spacing error stays
///   outside ±`tolerance` at *every* step of the window (it never settled);
/// - `platoon-intact`: *every* car's spacing error is within ±`tolerance` at
///   every step of the window.
///
/// So `broken` is not the negation of `platoon-intact`: a spacing error that
/// crosses the band without staying in it makes the platoon neither broken nor
/// intact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrokenSpec {
    pub window: f64,
    pub tolerance: f64,
}

/// A named property as written in the scenario; parsed by [`crate::property`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PropertySource {
    pub name: String,
    pub formula: String,
}

/// Where each output port lives in the output vector: the leader's x, v, a;
/// every car's x, v; with engines, the leader's u then every car's a, u; the
/// controllers' outputs; the attacks' outputs; every detector's latched alarm
/// and its memory of the previous message ([`crate::detector`]). Then, as
/// state but no port, the delays' and replays' histories
/// ([`AttackUnit::history`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    pub followers: usize,
    pub attacks: usize,
    /// Every vehicle is Plexe's (an engine lag): the accelerations are states.
    pub engine: bool,
    #[serde(default)]
    pub detectors: usize,
    /// History slots after the ports' outputs (exact copies of earlier
    /// inputs: no rounding of their own, no trace column).
    pub history: usize,
}

impl Layout {
    pub const LEADER_X: usize = 0;
    pub const LEADER_V: usize = 1;
    pub const LEADER_A: usize = 2;
    #[inline(always)]
    pub fn car_x(self, i: usize) -> usize {
        3 + 2 * i
    }
    #[inline(always)]
    pub fn car_v(self, i: usize) -> usize {
        4 + 2 * i
    }
    /// Outputs of the engines' accelerations (0 without engines).
    #[inline(always)]
    fn engine_outputs(self) -> usize {
        if self.engine {
            1 + 2 * self.followers
        } else {
            0
        }
    }
    /// The leader's commanded acceleration (with engines).
    #[inline(always)]
    pub fn leader_u(self) -> usize {
        3 + 2 * self.followers
    }
    /// Car `i`'s actual acceleration (with engines).
    #[inline(always)]
    pub fn car_a(self, i: usize) -> usize {
        4 + 2 * self.followers + 2 * i
    }
    /// Car `i`'s commanded acceleration (with engines).
    #[inline(always)]
    pub fn car_u(self, i: usize) -> usize {
        5 + 2 * self.followers + 2 * i
    }
    #[inline(always)]
    pub fn accdes(self, i: usize) -> usize {
        3 + 2 * self.followers + self.engine_outputs() + i
    }
    #[inline(always)]
    pub fn attack(self, j: usize) -> usize {
        3 + 3 * self.followers + self.engine_outputs() + j
    }
    /// Detector `d`'s alarm: 0 until it fires, 1 from then on.
    #[inline(always)]
    pub fn alarm(self, d: usize) -> usize {
        self.attack(0) + self.attacks + Self::DETECTOR_SLOTS * d
    }
    /// Detector `d`'s memory of the previous message (`n` < 2): what a rate or
    /// kinematic check compares the next one with.
    #[inline(always)]
    pub fn detector_memory(self, d: usize, n: usize) -> usize {
        self.alarm(d) + 1 + n
    }
    /// Outputs per detector: its alarm and two memories.
    pub const DETECTOR_SLOTS: usize = 3;
    /// The ports' outputs: what traces, tubes and properties see (the
    /// detectors' alarms and memories included).
    pub fn outputs(self) -> usize {
        self.alarm(self.detectors)
    }
    /// The whole state a run carries from step to step: the outputs, then
    /// the history slots.
    pub fn len(self) -> usize {
        self.outputs() + self.history
    }
    /// The outputs whose rounding the affine domain re-expresses as shared
    /// symbols, contiguous: the followers' positions and speeds (the states
    /// that carry values from step to step). With engines, every output: the
    /// vehicles' accelerations are states too, and the controllers' outputs
    /// (stiff gains, such as flatbed's kp = 12) would otherwise carry their
    /// independent rounding into the next move, where the engine's recovery
    /// of accelerations amplifies it faster than re-expression catches up.
    /// History slots are never among them: they are copies of values
    /// already re-expressed where they were computed.
    pub fn car_states(self) -> std::ops::Range<usize> {
        if self.engine {
            0..self.alarm(0)
        } else {
            self.car_x(0)..self.accdes(0)
        }
    }
    pub fn is_empty(self) -> bool {
        false
    }
    /// What output `o` is: the inverse of the index functions above.
    pub fn port(self, o: usize) -> Option<OutPort> {
        Some(match o {
            Self::LEADER_X => OutPort::LeaderX,
            Self::LEADER_V => OutPort::LeaderV,
            Self::LEADER_A => OutPort::LeaderA,
            o if o < self.car_x(self.followers) && (o - 3) % 2 == 0 => OutPort::CarX((o - 3) / 2),
            o if o < self.car_x(self.followers) => OutPort::CarV((o - 3) / 2),
            o if o == self.leader_u() && self.engine => OutPort::LeaderU,
            o if o < self.accdes(0) && (o - self.leader_u()) % 2 == 1 => {
                OutPort::CarA((o - self.car_a(0)) / 2)
            }
            o if o < self.accdes(0) => OutPort::CarU((o - self.car_u(0)) / 2),
            o if o < self.attack(0) => OutPort::Accdes(o - self.accdes(0)),
            o if o < self.alarm(0) => OutPort::Attack(o - self.attack(0)),
            o if o < self.outputs() => {
                let (d, n) = ((o - self.alarm(0)) / 3, (o - self.alarm(0)) % 3);
                match n {
                    0 => OutPort::Alarm(d),
                    n => OutPort::DetectorMemory(d, n - 1),
                }
            }
            _ => return None,
        })
    }
    /// Position output of vehicle `v` (0 = leader, i = car i).
    #[inline(always)]
    pub fn vehicle_x(self, v: usize) -> usize {
        if v == 0 {
            Self::LEADER_X
        } else {
            self.car_x(v - 1)
        }
    }
    #[inline(always)]
    pub fn vehicle_v(self, v: usize) -> usize {
        if v == 0 {
            Self::LEADER_V
        } else {
            self.car_v(v - 1)
        }
    }
}

/// An output of the layout, by unit and port (0-based unit indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutPort {
    LeaderX,
    LeaderV,
    LeaderA,
    LeaderU,
    CarX(usize),
    CarV(usize),
    CarA(usize),
    CarU(usize),
    Accdes(usize),
    Attack(usize),
    /// A detector's latched alarm.
    Alarm(usize),
    /// A detector's memory of the previous message.
    DetectorMemory(usize, usize),
}

impl InPort {
    /// `car1.accel`, `cacc2.x_prec`, or `NAME.input` with `attack` naming attack units.
    pub fn name(self, attack: impl Fn(usize) -> String) -> String {
        match self {
            InPort::CarAccel(i) => format!("car{}.accel", i + 1),
            InPort::Cacc(i, s) => format!("cacc{}.{}", i + 1, CACC_INPUTS[s]),
            InPort::Attack(j) => format!("{}.input", attack(j)),
        }
    }
}

impl OutPort {
    /// `leader.x`, `car2.v`, `cacc1.accdes`, or `NAME.output` with `attack` naming attack units.
    pub fn name(self, attack: impl Fn(usize) -> String) -> String {
        match self {
            OutPort::LeaderX => "leader.x".into(),
            OutPort::LeaderV => "leader.v".into(),
            OutPort::LeaderA => "leader.a".into(),
            OutPort::LeaderU => "leader.u".into(),
            OutPort::CarX(i) => format!("car{}.x", i + 1),
            OutPort::CarV(i) => format!("car{}.v", i + 1),
            OutPort::CarA(i) => format!("car{}.a", i + 1),
            OutPort::CarU(i) => format!("car{}.u", i + 1),
            OutPort::Accdes(i) => format!("cacc{}.accdes", i + 1),
            OutPort::Attack(j) => format!("{}.output", attack(j)),
            OutPort::Alarm(d) => format!("alarm.detector{}", d + 1),
            OutPort::DetectorMemory(d, n) => format!("detector{}.memory{}", d + 1, n + 1),
        }
    }
}

/// An algebraic unit, evaluated in dependency order by the synchronous master.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Algebraic {
    Cacc(usize),
    Attack(usize),
}

/// A model parameter that may be uncertain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ParamId {
    LeaderX0,
    LeaderV0,
    Amplitude,
    Offset,
    CarX0(usize),
    CarV0(usize),
    AttackValue(usize),
    AttackTime(usize),
    /// A detector's tolerance.
    Tolerance(usize),
    /// A gain of car `i`'s law.
    Gain(usize, GainName),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub name: String,
    pub description: String,
    /// The file (or bundled spec) it was read from.
    pub source: String,
    pub h: f64,
    pub steps: usize,
    pub master: Master,
    pub integrator: Integrator,
    pub precision: Precision,
    pub leader: Leader,
    pub cars: Vec<Car>,
    pub caccs: Vec<Cacc>,
    /// Output index feeding each car's `accel`.
    pub car_accel: Vec<u32>,
    pub attacks: Vec<AttackUnit>,
    /// Detectors on the cars' incoming streams, in file order.
    pub detectors: Vec<Detector>,
    /// Actuator limits on every car's applied acceleration.
    pub limits: Option<(f64, f64)>,
    /// Evaluation order of algebraic units for the synchronous master.
    pub order: Vec<Algebraic>,
    /// Desired x_prec - x of each car: preceding length + target gap.
    pub target_spacing: Vec<f64>,
    /// Time gap of each car's law (s): its desired spacing grows by this
    /// times its own speed (0 for constant-spacing laws).
    pub time_gap: Vec<f64>,
    pub broken: BrokenSpec,
    pub properties: Vec<PropertySource>,
    pub layout: Layout,
    /// The analysis asks about stealthy runs only (`--stealthy`): sound
    /// domains may then keep every detected message within its detector's
    /// tolerance ([`crate::Domain::on_stealthy_run`]). The f64 run is the
    /// real model either way.
    #[serde(default)]
    pub assume_stealthy: bool,
    /// The radar's noise bounds (`[radar]`; 0: the exact radar) and what a
    /// simulation plays ([`crate::radar`]).
    #[serde(default)]
    pub radar: RadarNoise,
}

impl Model {
    /// Time of step `k` for reports: k h, without the representation noise of k h in binary.
    pub fn time(&self, k: usize) -> f64 {
        self.round_time(k as f64 * self.h)
    }

    /// A time (or a difference of times) for reports, rounded as [`Model::time`]
    /// rounds: to 1e-9 s when h >= 1e-6 s, so 18.2 - 9.8 shows as 8.4.
    pub fn round_time(&self, t: f64) -> f64 {
        round_time(t, self.h)
    }

    /// First step of the final `broken.window` ([`BrokenSpec`]): the same step
    /// the `platoon-intact` built-in's `always[T - window, T]` starts at.
    pub fn broken_window_start(&self) -> usize {
        let from = (self.time(self.steps) - self.broken.window).max(0.0);
        let a = (from / self.h - crate::property::STEP_TOLERANCE)
            .ceil()
            .max(0.0);
        // `as` saturates; a NaN (never from a loaded model) gives 0.
        (a as usize).min(self.steps)
    }

    /// The last step's time, rounded for reports like [`Model::time`] (27.4, not 27.400000000000002).
    pub fn horizon(&self) -> f64 {
        self.time(self.steps)
    }

    pub fn followers(&self) -> usize {
        self.cars.len()
    }

    /// Units as the paper counts them: leader, cars, controllers, attacks.
    pub fn units(&self) -> usize {
        1 + 2 * self.cars.len() + self.attacks.len()
    }

    /// Length of vehicle `v` (0 = leader).
    pub fn vehicle_length(&self, v: usize) -> f64 {
        if v == 0 {
            self.leader.length
        } else {
            self.cars[v - 1].length
        }
    }

    /// The attack units that are attacks, not links' latencies: what a
    /// command picks from when no attack is named.
    pub fn attacks_proper(&self) -> Vec<usize> {
        (0..self.attacks.len())
            .filter(|&j| !self.attacks[j].is_link())
            .collect()
    }

    pub fn attack_index(&self, name: &str) -> Option<usize> {
        self.attacks.iter().position(|a| a.name == name)
    }

    /// Whether car `i` reads channel `c` of its radar: its law does, its
    /// fallback's ACC, a fallback detector's ACC or a radar check of that
    /// channel on the car does.
    #[inline]
    pub fn reads_radar(&self, i: usize, c: Channel) -> bool {
        let cacc = &self.caccs[i];
        cacc.law.reads_radar(c)
            || cacc.fallback.is_some()
            || self.detectors.iter().filter(|d| d.car == i).any(|d| {
                matches!(d.response, Response::Fallback(_))
                    || matches!(
                        (d.check, c),
                        (Check::RadarGap { .. }, Channel::Gap)
                            | (Check::RadarSpeed { .. }, Channel::Speed)
                    )
            })
    }

    /// Whether anything reads car `i`'s radar, on either channel. Written
    /// out, not `Channel::ALL.iter().any`: that one was a call per
    /// controller and step in the lane runs.
    #[inline(always)]
    pub fn reads_any_radar(&self, i: usize) -> bool {
        self.reads_radar(i, Channel::Gap) || self.reads_radar(i, Channel::Speed)
    }

    /// Whether car `i`'s radar reading on channel `c` carries noise: the
    /// channel has a bound and the car reads it. The step function asks the
    /// drive for that noise at every evaluation of the car's controller.
    pub fn noisy(&self, i: usize, c: Channel) -> bool {
        self.radar.bound(c) > 0.0 && self.reads_radar(i, c)
    }

    /// Every (car, channel) with noise ([`Model::noisy`]), cars in order.
    pub fn noisy_channels(&self) -> Vec<(usize, Channel)> {
        (0..self.caccs.len())
            .flat_map(|i| Channel::ALL.map(|c| (i, c)))
            .filter(|&(i, c)| self.noisy(i, c))
            .collect()
    }

    /// The name of car `i`'s noise on channel `c` in reports: `radar.car2.gap`.
    pub fn noise_name(&self, i: usize, c: Channel) -> String {
        format!("radar.car{}.{}", i + 1, c.name())
    }

    pub fn detector_index(&self, name: &str) -> Option<usize> {
        self.detectors.iter().position(|d| d.name == name)
    }

    /// Name of output port `o`.
    pub fn output_name(&self, o: usize) -> String {
        match self.layout.port(o) {
            Some(OutPort::Alarm(d)) => format!("alarm.{}", self.detectors[d].name),
            Some(OutPort::DetectorMemory(d, n)) => {
                format!("{}.{}", self.detectors[d].name, DETECTOR_MEMORY[n])
            }
            Some(p) => p.name(|j| self.attacks[j].name.clone()),
            None => format!("output{o}"),
        }
    }

    pub fn input_name(&self, p: InPort) -> String {
        p.name(|j| self.attacks[j].name.clone())
    }

    pub fn param(&self, id: ParamId) -> Param {
        match id {
            ParamId::LeaderX0 => self.leader.x0,
            ParamId::LeaderV0 => self.leader.v0,
            ParamId::Amplitude => self.leader.profile.amplitude,
            ParamId::Offset => self.leader.profile.offset,
            ParamId::CarX0(i) => self.cars[i].x0,
            ParamId::CarV0(i) => self.cars[i].v0,
            ParamId::AttackValue(j) => match &self.attacks[j].value {
                AttackValue::Const(p) => *p,
                AttackValue::EachStep(lo, hi) => Param::Range(*lo, *hi),
                AttackValue::Sequence(_) => Param::Point(f64::NAN),
            },
            ParamId::AttackTime(j) => self.attacks[j].attack_time,
            ParamId::Tolerance(d) => self.detectors[d]
                .check
                .tolerance()
                .unwrap_or(Param::Point(0.0)),
            ParamId::Gain(i, g) => {
                let c = &self.caccs[i];
                match c.ranges.iter().find(|r| r.0 == g) {
                    Some(&(_, p)) => p,
                    None => Param::Point(c.law.gain(g).unwrap_or(f64::NAN)),
                }
            }
        }
    }

    pub fn param_name(&self, id: ParamId) -> String {
        match id {
            ParamId::LeaderX0 => "leader.x0".into(),
            ParamId::LeaderV0 => "leader.v0".into(),
            ParamId::Amplitude => "leader.profile.amplitude".into(),
            ParamId::Offset => "leader.profile.offset".into(),
            ParamId::CarX0(i) => format!("car{}.x0", i + 1),
            ParamId::CarV0(i) => format!("car{}.v0", i + 1),
            ParamId::AttackValue(j) => match self.attacks[j].shape {
                // A varying lag's value is the lag (s).
                AttackShape::Delay(l) if l.varies() => format!("{}.lag", self.attacks[j].name),
                // A link's each-step value is the network's choice of losses.
                _ if self.attacks[j].beacon.is_some() => format!("{}.loss", self.attacks[j].name),
                _ => format!("{}.value", self.attacks[j].name),
            },
            // A link's start choices are its beacon's phases.
            ParamId::AttackTime(j) if self.attacks[j].beacon.is_some() => {
                format!("{}.phase", self.attacks[j].name)
            }
            ParamId::AttackTime(j) => format!("{}.attack_time", self.attacks[j].name),
            ParamId::Tolerance(d) => format!("{}.tolerance", self.detectors[d].name),
            ParamId::Gain(i, g) => match self.caccs[i].law {
                Law::Rajamani(_) => format!("car{}.gains.{}", i + 1, g.name()),
                _ => format!("car{}.controller.{}", i + 1, g.name()),
            },
        }
    }

    /// Every parameter given as a range (each-step attack values included).
    pub fn uncertain(&self) -> Vec<ParamId> {
        let mut ids = vec![
            ParamId::LeaderX0,
            ParamId::LeaderV0,
            ParamId::Amplitude,
            ParamId::Offset,
        ];
        for i in 0..self.cars.len() {
            ids.push(ParamId::CarX0(i));
            ids.push(ParamId::CarV0(i));
        }
        for j in 0..self.attacks.len() {
            ids.push(ParamId::AttackValue(j));
            ids.push(ParamId::AttackTime(j));
        }
        ids.extend((0..self.detectors.len()).map(ParamId::Tolerance));
        for (i, c) in self.caccs.iter().enumerate() {
            ids.extend(c.ranges.iter().map(|&(g, _)| ParamId::Gain(i, g)));
        }
        ids.retain(|&id| match id {
            ParamId::AttackValue(j) => !matches!(
                self.attacks[j].value,
                AttackValue::Const(Param::Point(_)) | AttackValue::Sequence(_)
            ),
            id => self.param(id).point().is_none(),
        });
        ids
    }

    /// Replaces attack `j`'s shape, re-placing the history slots (a new lag
    /// changes how many there are).
    pub fn set_shape(&mut self, j: usize, shape: AttackShape) {
        self.attacks[j].shape = shape;
        place_history(&mut self.attacks, &mut self.layout, self.steps);
    }

    /// Replaces a parameter (a range or a point), keeping schedules consistent.
    pub fn set_param(&mut self, id: ParamId, p: Param) {
        match id {
            ParamId::LeaderX0 => self.leader.x0 = p,
            ParamId::LeaderV0 => self.leader.v0 = p,
            ParamId::Amplitude => self.leader.profile.amplitude = p,
            ParamId::Offset => self.leader.profile.offset = p,
            ParamId::CarX0(i) => self.cars[i].x0 = p,
            ParamId::CarV0(i) => self.cars[i].v0 = p,
            ParamId::AttackValue(j) => {
                let a = &mut self.attacks[j];
                a.value = match (&a.value, p) {
                    (AttackValue::EachStep(..), Param::Range(lo, hi)) => {
                        AttackValue::EachStep(lo, hi)
                    }
                    _ => AttackValue::Const(p),
                };
            }
            ParamId::AttackTime(j) if self.attacks[j].beacon.is_some() => self.set_phase(j, p),
            ParamId::AttackTime(j) => {
                let steps = self.steps;
                let a = &mut self.attacks[j];
                a.attack_time = p;
                a.schedule = p.point().map(|t| {
                    let mut timing = a.timing;
                    timing.attack_time = t;
                    Arc::new(Schedule::build(timing, steps))
                });
                if let Some(t) = p.point() {
                    a.timing.attack_time = t;
                }
            }
            ParamId::Tolerance(d) => self.detectors[d].check.set_tolerance(p),
            ParamId::Gain(i, g) => self.set_gain(i, g, p),
        }
    }

    /// Sets link `j`'s beacon phase (s) to a point, or a range of phases
    /// (then it has no schedule, like an attack of uncertain start, until
    /// verification picks each phase in turn). The link is active
    /// from step 0 whatever its phase: only the beacon moves.
    fn set_phase(&mut self, j: usize, p: Param) {
        let (h, steps) = (self.h, self.steps);
        let a = &mut self.attacks[j];
        a.attack_time = p;
        let Some(t) = p.point() else {
            a.schedule = None;
            return;
        };
        if let Some(b) = a.beacon.as_mut() {
            b.phase = (t / h).round().max(0.0) as usize % b.period;
        }
        a.schedule = Some(Arc::new(Schedule::build(a.timing, steps)));
    }

    /// Sets gain `g` of car `i`'s law to a number or a range (its midpoint in
    /// the law), with the spacing the law keeps. A law without that gain is
    /// left as it is.
    fn set_gain(&mut self, i: usize, g: GainName, p: Param) {
        let c = &mut self.caccs[i];
        if !c.law.set_gain(g, p.mid()) {
            return;
        }
        c.ranges.retain(|r| r.0 != g);
        if p.point().is_none() {
            c.ranges.push((g, p));
        }
        self.time_gap[i] = c.law.time_gap();
        // Rajamani's spacing is the predecessor's length plus its gains' d.
        let standstill = match c.law {
            Law::Rajamani(g) => Some(g.d),
            law => law.standstill(),
        };
        if let Some(s) = standstill {
            self.target_spacing[i] = self.vehicle_length(i) + s;
        }
    }

    /// The start step of attack `j`'s first activity, for reporting "time after the attack".
    pub fn attack_start_time(&self, j: usize) -> f64 {
        self.attacks[j].attack_time.lo()
    }

    /// The earliest `attack_time` over all attacks that can ever be active.
    pub fn first_attack_time(&self) -> Option<f64> {
        self.attacks
            .iter()
            .filter(|a| a.timing.kind != crate::attack::AttackKind::None && !a.is_link())
            .map(|a| a.attack_time.lo())
            .reduce(f64::min)
    }

    /// The cars that fall back to ACC, and when: " (car2 falling back to acc
    /// while V2V data is older than 0.5 s; ...)", or nothing.
    fn fallbacks_text(&self) -> String {
        let each: Vec<String> = self
            .caccs
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.fallback.map(|f| (i, f.trigger)))
            .map(|(i, t)| match t {
                crate::control::Trigger::From(k) => {
                    format!(
                        "car{} falling back to acc from t = {} s",
                        i + 1,
                        self.time(k)
                    )
                }
                crate::control::Trigger::Stale(n) => format!(
                    "car{} falling back to acc while V2V data is older than {} s",
                    i + 1,
                    self.time(n)
                ),
            })
            .collect();
        if each.is_empty() {
            String::new()
        } else {
            format!(" ({})", each.join("; "))
        }
    }

    /// The links: ", links: link1 leader.v -> cacc1.v_leader 0.2 s late
    /// (the first value until the first message arrives); link2 car1.x ->
    /// cacc2.x_prec a message every 0.5 s at phase 0.1 s (the last value
    /// held between them), lost where the network chooses (at most 0.3 s
    /// in a row)", or nothing.
    fn links_text(&self) -> String {
        // `[network]`'s links (`net.caccI.<input>`) are said once.
        let net = |a: &&AttackUnit| a.network;
        let mut each: Vec<String> = self.network_text().into_iter().collect();
        each.extend(self.attacks.iter().filter(|a| !net(a)).filter_map(|a| {
            let what = match (a.shape, a.beacon) {
                (AttackShape::Latency(l), _) => format!("{} s late", self.time(l.steps)),
                (_, Some(b)) => self.beacon_text(a, b),
                _ => return None,
            };
            Some(format!(
                "{} {} -> {} {what}",
                a.name,
                self.output_name(a.from as usize),
                self.input_name(a.to)
            ))
        }));
        let late = self.attacks.iter().any(|a| a.shape.is_link());
        match (each.is_empty(), late) {
            (true, _) => String::new(),
            (false, true) => format!(
                ", links: {} (the first value until the first message arrives)",
                each.join("; ")
            ),
            (false, false) => format!(", links: {}", each.join("; ")),
        }
    }

    /// `[network]`'s links in one phrase: "network: every V2V message
    /// link (6 of them; 3 have their own [[link]]) 0.5 s late", or none.
    fn network_text(&self) -> Option<String> {
        let net: Vec<&AttackUnit> = self.attacks.iter().filter(|a| a.network).collect();
        let first = net.first()?;
        // The first connection's units (a beacon, then `<name>.latency`):
        // every connection's are the same.
        let what: Vec<String> = net
            .iter()
            .filter(|a| a.name == first.name || a.name == format!("{}.latency", first.name))
            .map(|a| match (a.shape, a.beacon) {
                (AttackShape::Latency(l), _) => format!("{} s late", self.time(l.steps)),
                (_, Some(b)) => self.beacon_text(a, b),
                _ => String::new(),
            })
            .collect();
        let links = net.iter().filter(|a| !a.name.ends_with(".latency")).count();
        let own = (slot::MESSAGES.len() * self.cars.len()).saturating_sub(links);
        let own = match own {
            0 => String::new(),
            1 => "; 1 more has a [[link]] of its own".to_string(),
            n => format!("; {n} more have a [[link]] of their own"),
        };
        Some(format!(
            "network: every V2V message link ({links} of them, net.caccI.<input>{own}) {}",
            what.join(", then ")
        ))
    }

    /// What a link's beacon and loss do, for [`Model::links_text`].
    fn beacon_text(&self, a: &AttackUnit, b: Beacon) -> String {
        let phase = match a.attack_time {
            Param::Range(lo, hi) => format!(
                "every phase in [{}, {}] s",
                self.round_time(lo),
                self.round_time(hi)
            ),
            Param::Point(_) => format!("phase {} s", self.time(b.phase)),
        };
        let beacon = format!(
            "a message every {} s at {phase} (the last delivered value held between them, its age growing)",
            self.time(b.period)
        );
        match a.value {
            AttackValue::Const(_) => beacon,
            _ => format!(
                "{beacon}, lost while the network is down, at the steps it chooses{}",
                self.bounds_text(a.bounds)
            ),
        }
    }

    /// A chosen jam's bounds, as the semantics line says them: ", at most
    /// 2 s in a row, 5 s in all, switching after at least 0.3 s", or nothing.
    fn bounds_text(&self, b: crate::choice::JamBounds) -> String {
        let mut each = Vec::new();
        if let Some(l) = b.max_burst {
            each.push(format!("at most {} s in a row", self.time(l)));
        }
        if let Some(k) = b.max_jammed {
            each.push(format!("{} s in all", self.time(k)));
        }
        if let Some(d) = b.min_dwell {
            each.push(format!("switching after at least {} s", self.time(d)));
        }
        if each.is_empty() {
            String::new()
        } else {
            format!(" ({})", each.join(", "))
        }
    }

    /// The controllers' laws, each named once, in car order.
    pub fn controller_kinds(&self) -> Vec<&'static str> {
        let mut kinds: Vec<&'static str> = Vec::new();
        for c in &self.caccs {
            let k = c.law.kind().name();
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        kinds
    }

    /// One line that says exactly which model and semantics a result is about.
    pub fn semantics_line(&self) -> String {
        let attacks: Vec<String> = self
            .attacks
            .iter()
            .filter(|a| !a.is_link())
            .map(|a| {
                let shape = match a.shape {
                    AttackShape::Ramp(r) if r.cap.is_finite() => {
                        format!(" ramp (value = rate, cap {})", r.cap)
                    }
                    AttackShape::Ramp(_) => " ramp (value = rate)".to_string(),
                    AttackShape::Jam if matches!(a.value, AttackValue::EachStep(..)) => {
                        format!(" jam (holds the last delivered value) at the active steps the attacker chooses{}", self.bounds_text(a.bounds))
                    }
                    AttackShape::Jam => " jam (holds the last delivered value)".to_string(),
                    AttackShape::Delay(Lag { steps, shortest: Some(lo) }) => format!(
                        " delay (a lag in [{}, {}] s, {}; a message sent before the burst is not delivered late, the last delivered value is held instead)",
                        self.time(lo),
                        self.time(steps),
                        match a.value {
                            AttackValue::Const(p) if p.point().is_some() => format!("this box's {} s", self.round_time(p.lo())),
                            AttackValue::Const(_) => "fixed but unknown, every lag verified".to_string(),
                            _ => "chosen at every active step".to_string(),
                        }
                    ),
                    AttackShape::Delay(l) => format!(
                        " delay ({} s late, the last delivered value held until the first late one arrives)",
                        self.time(l.steps)
                    ),
                    AttackShape::Replay(l) => format!(
                        " replay (what the link carried {} s earlier, its first value before that)",
                        self.time(l.steps)
                    ),
                    AttackShape::Offset | AttackShape::Latency(_) => String::new(),
                };
                format!(
                    "{} {} {}{shape}",
                    a.name,
                    a.timing.kind.name(),
                    a.timing.semantics.name()
                )
            })
            .collect();
        let vehicles = if self.layout.engine {
            "Plexe vehicles (engine lag, SUMO's update)"
        } else {
            "point-mass cars"
        };
        format!(
            "master {}, integrator {}, precision {}, h = {} s, horizon {} s ({} steps), {} followers, {vehicles}, controllers {}{}",
            self.master.name(),
            self.integrator.name(),
            self.precision.name(),
            self.h,
            self.horizon(),
            self.steps,
            self.cars.len(),
            self.controller_kinds().join(", ") + &self.fallbacks_text(),
            if attacks.is_empty() {
                String::new()
            } else {
                format!(", attacks: {}", attacks.join("; "))
            } + &self.links_text()
        ) + &self.detectors_text()
            + &self.radar_text()
    }

    /// ", radar noise: |gap| <= 0.2 m, |speed| <= 0 m/s at every step (read
    /// by car2, car3)", or nothing for the exact radar.
    fn radar_text(&self) -> String {
        if !self.radar.any() {
            return String::new();
        }
        let mut readers: Vec<String> = self
            .noisy_channels()
            .iter()
            .map(|&(i, _)| format!("car{}", i + 1))
            .collect();
        readers.dedup();
        let read = if readers.is_empty() {
            " (read by no car)".to_string()
        } else {
            format!(" (read by {})", readers.join(", "))
        };
        format!(
            ", radar noise: |gap| <= {} m, |speed| <= {} m/s, fresh at every step{read}",
            self.radar.gap, self.radar.speed
        )
    }

    /// ", detectors: sanity (sanity on car2, monitor); ..." or nothing.
    fn detectors_text(&self) -> String {
        if self.detectors.is_empty() {
            return String::new();
        }
        let each: Vec<String> = self
            .detectors
            .iter()
            .map(|d| {
                let tol = match d.check.tolerance() {
                    Some(Param::Point(t)) => format!(" tolerance {t}"),
                    Some(Param::Range(lo, hi)) => format!(" tolerance [{lo}, {hi}]"),
                    None => match d.check {
                        Check::Range { lo, hi, .. } => format!(" [{lo}, {hi}]"),
                        _ => String::new(),
                    },
                };
                let response = match d.response {
                    Response::Monitor => "monitor".to_string(),
                    Response::Fallback(acc) => {
                        format!("fallback to acc (headway {} s)", acc.headway)
                    }
                };
                format!(
                    "{} ({} on car{}{tol}, {response}, judged from step {})",
                    d.name,
                    d.check.kind_name(),
                    d.car + 1,
                    crate::detector::first_judged(self.master)
                )
            })
            .collect();
        format!(", detectors: {}", each.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_times_are_rounded_to_the_nanosecond() {
        assert_ne!(18.4 - 10.0, 8.4);
        assert_eq!(round_time(18.4 - 10.0, 0.1), 8.4);
        assert_eq!(round_time(184.0 * 0.1, 0.1), 18.4);
        // -0 is shown as 0; grids finer than 1e-6 s and huge times are left alone.
        assert_eq!(round_time(-1e-12, 0.1).to_bits(), 0.0f64.to_bits());
        assert_eq!(round_time(1.0000000001e-7, 1e-7), 1.0000000001e-7);
        assert_eq!(round_time(1e300, 0.1), 1e300);
    }

    #[test]
    fn midpoints_of_ranges_wider_than_f64_max() {
        assert_eq!(Param::Range(-1e308, 1e308).mid(), 0.0);
        assert_eq!(Param::Range(f64::MAX, f64::MAX).mid(), f64::MAX);
        assert_eq!(Param::Range(1.0, 2.0).mid(), 1.5);
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;

    #[test]
    fn port_inverts_the_index_functions() {
        let l = Layout {
            followers: 3,
            attacks: 2,
            engine: false,
            detectors: 2,
            history: 0,
        };
        let mut seen = vec![];
        for i in 0..3 {
            assert_eq!(l.port(l.car_x(i)), Some(OutPort::CarX(i)));
            assert_eq!(l.port(l.car_v(i)), Some(OutPort::CarV(i)));
            assert_eq!(l.port(l.accdes(i)), Some(OutPort::Accdes(i)));
            seen.extend([l.car_x(i), l.car_v(i), l.accdes(i)]);
        }
        for j in 0..2 {
            assert_eq!(l.port(l.attack(j)), Some(OutPort::Attack(j)));
            seen.push(l.attack(j));
        }
        for d in 0..2 {
            assert_eq!(l.port(l.alarm(d)), Some(OutPort::Alarm(d)));
            assert_eq!(
                l.port(l.detector_memory(d, 0)),
                Some(OutPort::DetectorMemory(d, 0))
            );
            assert_eq!(
                l.port(l.detector_memory(d, 1)),
                Some(OutPort::DetectorMemory(d, 1))
            );
            seen.extend([l.alarm(d), l.detector_memory(d, 0), l.detector_memory(d, 1)]);
        }
        assert_eq!(l.port(Layout::LEADER_A), Some(OutPort::LeaderA));
        seen.extend([0, 1, 2]);
        seen.sort();
        assert_eq!(seen, (0..l.len()).collect::<Vec<_>>(), "every index once");
        assert_eq!(l.port(l.len()), None);
        assert_eq!(l.car_states(), 3..9);
    }

    #[test]
    fn port_inverts_the_index_functions_with_engines() {
        let l = Layout {
            followers: 3,
            attacks: 2,
            engine: true,
            detectors: 0,
            history: 0,
        };
        let mut seen = vec![0, 1, 2, l.leader_u()];
        assert_eq!(l.port(l.leader_u()), Some(OutPort::LeaderU));
        for i in 0..3 {
            assert_eq!(l.port(l.car_x(i)), Some(OutPort::CarX(i)));
            assert_eq!(l.port(l.car_v(i)), Some(OutPort::CarV(i)));
            assert_eq!(l.port(l.car_a(i)), Some(OutPort::CarA(i)));
            assert_eq!(l.port(l.car_u(i)), Some(OutPort::CarU(i)));
            assert_eq!(l.port(l.accdes(i)), Some(OutPort::Accdes(i)));
            seen.extend([l.car_x(i), l.car_v(i), l.car_a(i), l.car_u(i), l.accdes(i)]);
        }
        for j in 0..2 {
            assert_eq!(l.port(l.attack(j)), Some(OutPort::Attack(j)));
            seen.push(l.attack(j));
        }
        seen.sort();
        assert_eq!(seen, (0..l.len()).collect::<Vec<_>>(), "every index once");
        // With engines every output is re-expressed (see `car_states`).
        assert_eq!(l.car_states(), 0..l.len());
    }
}
