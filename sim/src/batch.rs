//! Batched simulation: [`LANES`] runs of one model at once, each value of the
//! model a [`Lanes`] of f64 (structure of arrays), through the ONE step
//! function of `model/src/step.rs`.
//!
//! Every operation of [`Lanes`] is the f64 operation of `Domain for f64`
//! applied to each lane, so each lane is bit for bit the scalar run of its
//! model (`lanes_are_the_scalar_runs` checks it); they go four to an AVX
//! register ([`F4`]). Runs share one step function call only when
//! their models differ in nothing but what a run's [`Instance`] and constant
//! attack values carry (initial states, the leader's amplitude and offset,
//! attack values): the same schedules, gains, wiring and horizon. Otherwise
//! [`summarize_lanes`] runs them one by one, with the same answers.
//!
//! [`LaneRuns`] prepares what the batches of such runs share once (the
//! instance, the checks of the drive, the leader's shape at every step), so a
//! sweep of attack values builds no model per point.

// Lane loops index several arrays by the same lane: `for l in 0..N` says so.
#![allow(clippy::needless_range_loop)]

use crate::metrics::{LaneMetrics, LaneValues, Summary};
use crate::run::{point_instance, SimDrive, SimError};
use crate::simd::F4;
use inari::Interval;
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Domain, Model, Param, ParamId};
use tape::Tape;

mod tape;

/// Runs per batch: the step function's bookkeeping (which law, which input,
/// which attack), or a compiled step's dispatch of each instruction, is paid
/// once per batch, the arithmetic is sixteen AVX registers per value
/// (measured on the step function: 8 lanes cost about 1.3 times as much per
/// run as 16, 32 and 64 the same; compiled, 64 cost less than 16 and as much
/// as 32 or 128; a sweep's last batch repeats a run in the lanes left over).
pub const LANES: usize = 64;

/// One model value in each of `N` runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize = LANES>(pub [f64; N]);

impl<const N: usize> Lanes<N> {
    /// Lanes go four to an AVX register.
    const FOURS: () = assert!(N % 4 == 0, "lanes come in fours");

    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Lanes([x; N])
    }
    /// Every lane becomes `x`.
    #[inline(always)]
    pub(crate) fn fill(&mut self, x: f64) {
        let x = F4::splat(x);
        for c in 0..N / 4 {
            self.set_reg(c, x);
        }
    }
    /// Lanes `4 c..4 c + 4` become `r`'s.
    #[inline(always)]
    pub(crate) fn set_reg(&mut self, c: usize, r: F4) {
        r.store(
            (&mut self.0[4 * c..4 * c + 4])
                .try_into()
                .expect("four lanes"),
        );
    }
    /// Lanes `4 c..4 c + 4` in one register.
    #[inline(always)]
    pub(crate) fn reg(&self, c: usize) -> F4 {
        F4::load(self.0[4 * c..4 * c + 4].try_into().expect("four lanes"))
    }
    #[inline(always)]
    fn from_fours(f: impl Fn(usize) -> F4) -> Self {
        let () = Self::FOURS;
        let mut o = [0.0; N];
        for c in 0..N / 4 {
            f(c).store((&mut o[4 * c..4 * c + 4]).try_into().expect("four lanes"));
        }
        Lanes(o)
    }
    #[inline(always)]
    fn map(&self, f: impl Fn(F4) -> F4) -> Self {
        Self::from_fours(|c| f(self.reg(c)))
    }
    #[inline(always)]
    fn zip(&self, y: &Self, f: impl Fn(F4, F4) -> F4) -> Self {
        Self::from_fours(|c| f(self.reg(c), y.reg(c)))
    }
    #[inline(always)]
    fn zip3(&self, y: &Self, z: &Self, f: impl Fn(F4, F4, F4) -> F4) -> Self {
        Self::from_fours(|c| f(self.reg(c), y.reg(c), z.reg(c)))
    }
}

impl<const N: usize> LaneValues<N> for Lanes<N> {
    #[inline(always)]
    fn lanes(&self) -> &[f64; N] {
        &self.0
    }
}

/// Each operation is [`F4`]'s ([`Domain`] on four lanes: `Domain for
/// f64`'s in every lane) register by register.
impl<const N: usize> Domain for Lanes<N> {
    #[inline(always)]
    fn on_stealthy_run(msg: &Self, _residual: &Self, _kept: &Self) -> Self {
        *msg
    }
    #[inline(always)]
    fn constant(c: f64) -> Self {
        Self::from_fours(|_| F4::constant(c))
    }
    #[inline(always)]
    fn enclosing(sim: f64, exact: Interval) -> Self {
        Self::from_fours(|_| F4::enclosing(sim, exact))
    }
    #[inline(always)]
    fn add(&self, rhs: &Self) -> Self {
        self.zip(rhs, |a, b| Domain::add(&a, &b))
    }
    #[inline(always)]
    fn sub(&self, rhs: &Self) -> Self {
        self.zip(rhs, |a, b| Domain::sub(&a, &b))
    }
    #[inline(always)]
    fn add_const(self, c: f64) -> Self {
        self.map(|a| a.add_const(c))
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        self.map(|a| a.scale(c))
    }
    #[inline(always)]
    fn axpy(self, a: f64, x: &Self) -> Self {
        self.zip(x, |s, x| s.axpy(a, &x))
    }
    #[inline(always)]
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        x.zip(y, |x, y| F4::lin2(a, &x, b, &y))
    }
    #[inline(always)]
    fn mul(&self, rhs: &Self) -> Self {
        self.zip(rhs, |a, b| Domain::mul(&a, &b))
    }
    #[inline(always)]
    fn round_f32(self) -> Self {
        self.map(Domain::round_f32)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        self.map(|a| Domain::clamp(a, lo, hi))
    }
    #[inline(always)]
    fn div_const(self, c: f64) -> Self {
        self.map(|a| a.div_const(c))
    }
    #[inline(always)]
    fn recovered_rate(new: &Self, old: &Self, h: f64, _rate: &Self) -> Self {
        new.zip(old, |n, o| F4::recovered_rate(&n, &o, h, &n))
    }
    #[inline(always)]
    fn min(&self, rhs: &Self) -> Self {
        self.zip(rhs, |a, b| Domain::min(&a, &b))
    }
    #[inline(always)]
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        self.zip3(&then, &otherwise, |x, t, o| {
            Domain::select_gt(&x, threshold, t, o)
        })
    }
    fn inf(&self) -> f64 {
        crate::simd::least(&self.0)
    }
    fn sup(&self) -> f64 {
        crate::simd::greatest(&self.0)
    }
}

/// The drive of each lane's scalar run: schedules, sequences and the
/// leader's shape are the shared model's (the same in every lane: only lane
/// parameters differ), constant attack values the lane's own.
struct LaneDrive<'a, const N: usize> {
    sim: &'a SimDrive<'a>,
    /// Each attack's constant value in each lane (none: not a constant).
    values: Vec<Option<Lanes<N>>>,
    shapes: &'a [f64],
}

/// What the drive reads, without `&mut`: the `Drive` impl below and a
/// compiled step's reads (`batch/tape.rs`) both go through these.
impl<const N: usize> LaneDrive<'_, N> {
    /// Attack `j`'s value at step `k`: the lane's own constant, or the model's.
    #[inline(always)]
    fn value(&self, j: usize, k: usize) -> Lanes<N> {
        match self.values[j] {
            Some(v) => v,
            None => Lanes::splat(self.sim.value(j, k)),
        }
    }
    #[inline(always)]
    fn shape_at(&self, k: usize) -> Lanes<N> {
        Lanes::splat(self.shapes[k])
    }
    /// The shared model's noise: lanes differ in no noise setting.
    #[inline(always)]
    fn noise(&self, car: usize, c: platoon_model::Channel, k: usize) -> Lanes<N> {
        Lanes::splat(self.sim.noise(car, c, k))
    }
}

impl<const N: usize> Drive<Lanes<N>> for LaneDrive<'_, N> {
    #[inline(always)]
    fn active(&self, j: usize, k: usize) -> bool {
        self.sim.active(j, k)
    }
    #[inline(always)]
    fn attack_value(&mut self, j: usize, k: usize) -> Lanes<N> {
        self.value(j, k)
    }
    #[inline(always)]
    fn shape(&mut self, k: usize) -> Lanes<N> {
        self.shape_at(k)
    }
    #[inline(always)]
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> Lanes<N> {
        self.noise(car, c, k)
    }
}

/// The parameters a run's [`Instance`] and its constant attack values carry:
/// what lanes of one batch may differ in.
pub fn lane_params(m: &Model) -> Vec<ParamId> {
    let mut ids = vec![
        ParamId::LeaderX0,
        ParamId::LeaderV0,
        ParamId::Amplitude,
        ParamId::Offset,
    ];
    for i in 0..m.cars.len() {
        ids.push(ParamId::CarX0(i));
        ids.push(ParamId::CarV0(i));
    }
    for (j, a) in m.attacks.iter().enumerate() {
        if matches!(a.value, AttackValue::Const(Param::Point(_))) {
            ids.push(ParamId::AttackValue(j));
        }
    }
    ids
}

/// Whether `b` is `a` but for the lane parameters (so one step function call
/// computes both: same schedules, gains, wiring, horizon, profile shape).
pub fn batchable(a: &Model, b: &Model) -> bool {
    if a.cars.len() != b.cars.len() || a.attacks.len() != b.attacks.len() {
        return false;
    }
    let ids = lane_params(a);
    if ids != lane_params(b) {
        return false;
    }
    let mut b = b.clone();
    for id in ids {
        b.set_param(id, a.param(id));
    }
    b == *a
}

/// Runs of one model that differ only in some lane parameters ([`lane_params`]),
/// [`LANES`] at a time. What every batch shares is prepared once: the
/// model's instance, its drive (checked: a model that cannot run fails here,
/// as its scalar run does) and the leader's shape at every step (one sine
/// per step for all the runs, not per batch).
pub struct LaneRuns<'m> {
    model: &'m Model,
    ids: Vec<ParamId>,
    instance: Instance<f64>,
    drive: SimDrive<'m>,
    shapes: Vec<f64>,
    stop_at_collision: bool,
    /// The steps every batch has in common, run once.
    shared: Option<Shared>,
    /// The steps after them, compiled ([`Tape`]); none where they cannot
    /// be traced (the lanes then run the step function).
    tape: Option<Tape>,
}

/// The first steps of every batch, when they are the same in every lane:
/// runs that differ only in attack values are the same run until one of
/// those attacks is first active. [`LaneRuns::new`] runs those steps once
/// and every batch goes on from where they end: the same operations on the
/// same values, so the same bits as running them in each batch.
#[derive(Clone)]
struct Shared {
    /// The first step each batch runs itself.
    from: usize,
    cur: Vec<Lanes>,
    metrics: LaneMetrics<LANES>,
    /// No lane is left to run (every one stopped at a collision in them).
    ended: bool,
}

/// A batch's drive that notes whether a varied attack's value was read: a
/// [`Shared`] prefix is only kept when none was (else its lanes would not
/// all be the same run; a guard, since the prefix is chosen to end first).
struct Watched<'a, 'd> {
    inner: &'a mut LaneDrive<'d, LANES>,
    varied: &'a [bool],
    read: bool,
}

impl Drive<Lanes> for Watched<'_, '_> {
    #[inline(always)]
    fn active(&self, j: usize, k: usize) -> bool {
        self.inner.active(j, k)
    }
    fn attack_value(&mut self, j: usize, k: usize) -> Lanes {
        self.read |= self.varied[j];
        self.inner.attack_value(j, k)
    }
    fn shape(&mut self, k: usize) -> Lanes {
        self.inner.shape(k)
    }
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> Lanes {
        self.inner.radar_noise(car, c, k)
    }
}

/// Observes and steps a batch over steps `ks` (each observed, then stepped
/// unless it is the last); breaks when no lane is left live.
fn advance<R: Drive<Lanes>>(
    m: &Model,
    ks: std::ops::Range<usize>,
    cur: &mut Vec<Lanes>,
    metrics: &mut LaneMetrics<LANES>,
    inst: &Instance<Lanes>,
    drive: &mut R,
) -> std::ops::ControlFlow<()> {
    let mut next = cur.clone();
    for k in ks {
        metrics.observe_lanes(m, k, cur)?;
        if k < m.steps {
            step::step(m, k, cur, &mut next, inst, drive);
            std::mem::swap(cur, &mut next);
        }
    }
    std::ops::ControlFlow::Continue(())
}

/// [`advance`] with the steps of `tape`, from the state `cur`.
fn advance_taped(
    tape: &Tape,
    m: &Model,
    ks: std::ops::Range<usize>,
    cur: Vec<Lanes>,
    metrics: &mut LaneMetrics<LANES>,
    inst: &Instance<Lanes>,
    drive: &LaneDrive<LANES>,
) -> std::ops::ControlFlow<()> {
    let params: Vec<Lanes> = tape::instance_values(inst).into_iter().copied().collect();
    let len = cur.len();
    let mut lanes = tape.buffer(cur);
    metrics.uniform_cars(tape.uniform_cars());
    for k in ks {
        metrics.observe_lanes(m, k, &lanes[..len])?;
        if k < m.steps {
            tape.step(k, &mut lanes, &params, drive);
        }
    }
    std::ops::ControlFlow::Continue(())
}

/// The number of loop steps (observe, then step) before any attack of
/// `varied` is read: up to its first active step, one fewer on the
/// synchronous master (whose step k computes the attack outputs of k + 1).
fn unvaried_steps(m: &Model, varied: &[bool]) -> usize {
    let first = m
        .attacks
        .iter()
        .zip(varied)
        .filter(|(_, &v)| v)
        .map(|(a, _)| a.schedule.as_ref().and_then(|s| s.first_active()))
        .map(|k| k.unwrap_or(m.steps + 1))
        .min()
        .unwrap_or(0);
    let first = first.min(m.steps + 1);
    match m.master {
        platoon_model::Master::Jacobi => first,
        platoon_model::Master::Synchronous => first.saturating_sub(1),
    }
}

impl<'m> LaneRuns<'m> {
    /// The runs of `model` with other values at `ids`; `Ok(None)` when some
    /// id is not a lane parameter (those runs need a model each).
    pub fn new(
        model: &'m Model,
        ids: Vec<ParamId>,
        stop_at_collision: bool,
    ) -> Result<Option<Self>, SimError> {
        let instance = point_instance(model)?;
        let drive = SimDrive::new(model)?;
        let lane = lane_params(model);
        if !ids.iter().all(|id| lane.contains(id)) {
            return Ok(None);
        }
        let shapes = (0..=model.steps).map(|k| drive.shape_at(k)).collect();
        let mut runs = LaneRuns {
            model,
            ids,
            instance,
            drive,
            shapes,
            stop_at_collision,
            shared: None,
            tape: None,
        };
        runs.shared = runs.shared_prefix();
        Ok(Some(runs))
    }

    /// The steps before any varied value is read, run once ([`Shared`]),
    /// when only attack values vary (an initial state differs from step 0).
    fn shared_prefix(&self) -> Option<Shared> {
        let m = self.model;
        let mut varied = vec![false; m.attacks.len()];
        for id in &self.ids {
            match *id {
                ParamId::AttackValue(j) => varied[j] = true,
                _ => return None,
            }
        }
        let steps = unvaried_steps(m, &varied);
        if steps == 0 {
            return None;
        }
        let (inst, mut lane) = self.own_lanes();
        let mut drive = Watched {
            inner: &mut lane,
            varied: &varied,
            read: false,
        };
        let mut metrics = LaneMetrics::new(m, self.stop_at_collision);
        let mut cur = step::initial(m, &inst, &mut drive);
        let ended = advance(m, 0..steps, &mut cur, &mut metrics, &inst, &mut drive).is_break();
        (!drive.read).then_some(Shared {
            from: steps,
            cur,
            metrics,
            ended,
        })
    }

    /// The instance and drive of a batch whose every lane has the model's
    /// own values at the ids.
    fn own_lanes(&self) -> (Instance<Lanes>, LaneDrive<'_, LANES>) {
        let own = self.ids_values();
        let (inst, values) = self.lane_instance(&[&own[..]; LANES]);
        let drive = LaneDrive {
            sim: &self.drive,
            values,
            shapes: &self.shapes,
        };
        (inst, drive)
    }

    /// The model's own values at the ids (any would do where they are not read).
    fn ids_values(&self) -> Vec<f64> {
        self.ids
            .iter()
            .map(|&id| self.model.param(id).lo())
            .collect()
    }

    /// How many steps every batch shares (run once, in [`LaneRuns::new`]).
    pub fn shared_steps(&self) -> usize {
        self.shared.as_ref().map_or(0, |s| s.from)
    }

    /// The summary of each run, `points[r]` giving its values at the ids:
    /// each exactly [`crate::summarize`] of the model with those values.
    pub fn summarize(&self, points: &[&[f64]]) -> Vec<Result<Summary, SimError>> {
        let mut out = Vec::with_capacity(points.len());
        for batch in points.chunks(LANES) {
            // A short batch repeats its last run in the lanes left over.
            let lanes: [&[f64]; LANES] = core::array::from_fn(|l| batch[l.min(batch.len() - 1)]);
            let summaries = self.run(&lanes);
            out.extend(summaries.into_iter().take(batch.len()));
        }
        out
    }

    /// One batch: lane `l` runs with `points[l]` at the ids, from the
    /// steps every batch shares when there are some.
    fn run(&self, points: &[&[f64]; LANES]) -> [Result<Summary, SimError>; LANES] {
        let m = self.model;
        let (inst, values) = self.lane_instance(points);
        let mut drive = LaneDrive {
            sim: &self.drive,
            values,
            shapes: &self.shapes,
        };
        let (from, mut cur, mut metrics) = match self.shared.clone() {
            Some(s) if s.ended => return s.metrics.finish_lanes(m),
            Some(s) => (s.from, s.cur, s.metrics),
            None => (
                0,
                step::initial(m, &inst, &mut drive),
                LaneMetrics::new(m, self.stop_at_collision),
            ),
        };
        let ks = from..m.steps + 1;
        let _ = match &self.tape {
            Some(tape) => advance_taped(tape, m, ks, cur, &mut metrics, &inst, &drive),
            None => advance(m, ks, &mut cur, &mut metrics, &inst, &mut drive),
        };
        metrics.finish_lanes(m)
    }

    /// These runs with their steps compiled ([`Tape`]), when they can be
    /// traced: worth it for several batches (tracing costs about as much as
    /// a few batches of the paper's cell), the same answers either way.
    #[must_use]
    pub fn compiled(mut self) -> Self {
        let m = self.model;
        let (inst, mut drive) = self.own_lanes();
        let state = match &self.shared {
            Some(s) if s.ended => return self,
            Some(s) => s.cur.clone(),
            None => step::initial(m, &inst, &mut drive),
        };
        let params: Vec<Lanes> = tape::instance_values(&inst).into_iter().copied().collect();
        let start = tape::Start {
            state: &state,
            params: &params,
            drive: &drive,
        };
        let from = self.shared_steps();
        let tape = Tape::compile(m, &self.ids, &self.instance, from, start);
        self.tape = tape;
        self
    }

    /// How many distinct steps the batches run compiled ([`Tape`]): none
    /// when they run the step function.
    pub fn compiled_steps(&self) -> Option<usize> {
        self.tape.as_ref().map(Tape::programs)
    }

    /// The batch's instance and constant attack values: the model's in
    /// every lane, but for each lane's values at the ids.
    #[allow(clippy::type_complexity)]
    fn lane_instance<const N: usize>(
        &self,
        points: &[&[f64]; N],
    ) -> (Instance<Lanes<N>>, Vec<Option<Lanes<N>>>) {
        let i = &self.instance;
        let all = |v: &[f64]| v.iter().map(|&x| Lanes::splat(x)).collect();
        let mut inst = Instance {
            leader_x0: Lanes::splat(i.leader_x0),
            leader_v0: Lanes::splat(i.leader_v0),
            amplitude: Lanes::splat(i.amplitude),
            offset: Lanes::splat(i.offset),
            car_x0: all(&i.car_x0),
            car_v0: all(&i.car_v0),
            tolerance: all(&i.tolerance),
            tuned: Vec::new(),
        };
        let mut values: Vec<Option<Lanes<N>>> = self
            .model
            .attacks
            .iter()
            .map(|a| match a.value {
                AttackValue::Const(Param::Point(v)) => Some(Lanes::splat(v)),
                _ => None,
            })
            .collect();
        for (d, &id) in self.ids.iter().enumerate() {
            let slot = match id {
                ParamId::LeaderX0 => Some(&mut inst.leader_x0),
                ParamId::LeaderV0 => Some(&mut inst.leader_v0),
                ParamId::Amplitude => Some(&mut inst.amplitude),
                ParamId::Offset => Some(&mut inst.offset),
                ParamId::CarX0(c) => Some(&mut inst.car_x0[c]),
                ParamId::CarV0(c) => Some(&mut inst.car_v0[c]),
                ParamId::AttackValue(j) => values[j].as_mut(),
                // `new` admits lane parameters only.
                ParamId::AttackTime(_) | ParamId::Tolerance(_) | ParamId::Gain(..) => None,
            };
            if let Some(slot) = slot {
                for (x, p) in slot.0.iter_mut().zip(points) {
                    *x = p[d];
                }
            }
        }
        (inst, values)
    }
}

/// The summaries of runs: each exactly `summarize(models[l], stop_at_collision)`,
/// computed in batches of [`LANES`] when the models are [`batchable`] with the
/// first (a short batch repeats a run in the lanes left over), else one by one.
pub fn summarize_lanes(
    models: &[&Model],
    stop_at_collision: bool,
) -> Vec<Result<Summary, SimError>> {
    let scalar = || {
        models
            .iter()
            .map(|m| crate::summarize(m, stop_at_collision))
            .collect()
    };
    if models.len() < 2 || !models[1..].iter().all(|m| batchable(models[0], m)) {
        return scalar();
    }
    // A lane that cannot run says why, as its scalar run does.
    let runnable = models
        .iter()
        .all(|m| point_instance(m).is_ok() && SimDrive::new(m).is_ok());
    let ids = lane_params(models[0]);
    let runs = match LaneRuns::new(models[0], ids.clone(), stop_at_collision) {
        Ok(Some(runs)) if runnable => runs,
        _ => return scalar(),
    };
    let points: Vec<Vec<f64>> = models
        .iter()
        .map(|m| ids.iter().map(|&id| m.param(id).lo()).collect())
        .collect();
    let points: Vec<&[f64]> = points.iter().map(Vec::as_slice).collect();
    runs.summarize(&points)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The guard of [`Shared`]: a read of a varied attack's value is noted,
    /// of another's is not.
    #[test]
    fn the_watched_drive_notes_reads_of_varied_values() {
        let text = "h = 0.1\nT = 10\n[followers]\ncount = 2\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 1\nvalue = 3\n[[attack]]\non = \"car1.v -> cacc2.v_prec\"\nattack_time = 1\nvalue = -2\n";
        let m = platoon_model::load("t.toml", text, &[]).unwrap();
        let sim = SimDrive::new(&m).unwrap();
        let shapes = vec![0.0; m.steps + 1];
        let mut lane = LaneDrive::<LANES> {
            sim: &sim,
            values: vec![Some(Lanes::splat(3.0)), Some(Lanes::splat(-2.0))],
            shapes: &shapes,
        };
        let varied = [false, true];
        let mut w = Watched {
            inner: &mut lane,
            varied: &varied,
            read: false,
        };
        assert_eq!(w.attack_value(0, 20).0[0], 3.0);
        assert!(!w.read);
        assert_eq!(w.attack_value(1, 20).0[0], -2.0);
        assert!(w.read);
    }
}
