//! Batched simulation: [`LANES`] runs of one model at once, each value of the
//! model a [`Lanes`] of f64 (structure of arrays), through the ONE step
//! function of `model/src/step.rs`.
//!
//! Every operation of [`Lanes`] is the f64 operation of `Domain for f64`
//! applied to each lane, so each lane is bit for bit the scalar run of its
//! model (`lanes_are_the_scalar_runs` checks it), and the compiler may pack
//! the four lanes into one AVX2 register. Runs share one step function call
//! only when their models differ in nothing but what a run's [`Instance`] and
//! constant attack values carry (initial states, the leader's amplitude and
//! offset, attack values): the same schedules, gains, wiring and horizon.
//! Otherwise [`summarize_lanes`] runs them one by one, with the same answers.

use crate::metrics::{Metrics, Summary};
use crate::run::{point_instance, Observer, SimDrive, SimError};
use inari::Interval;
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Domain, Model, Param, ParamId};

/// Runs per batch: four f64 fill one AVX2 register.
pub const LANES: usize = 4;

/// One model value in each of [`LANES`] runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes(pub [f64; LANES]);

impl Lanes {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Lanes([x; LANES])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        // Written out, not `array::map`: that one is not always inlined, and
        // the four lanes must stay in registers for the compiler to pack them.
        let [a, b, c, d] = self.0;
        Lanes([f(a), f(b), f(c), f(d)])
    }
    #[inline(always)]
    fn zip(&self, y: &Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let ([a, b, c, d], [e, g, h, i]) = (self.0, y.0);
        Lanes([f(a, e), f(b, g), f(c, h), f(d, i)])
    }
}

/// Each operation is `Domain for f64`'s, lane by lane (so its evaluation order is too).
impl Domain for Lanes {
    #[inline(always)]
    fn on_stealthy_run(msg: &Self, _residual: &Self, _kept: &Self) -> Self {
        *msg
    }
    #[inline(always)]
    fn constant(c: f64) -> Self {
        Lanes::splat(<f64 as Domain>::constant(c))
    }
    #[inline(always)]
    fn enclosing(sim: f64, exact: Interval) -> Self {
        Lanes::splat(<f64 as Domain>::enclosing(sim, exact))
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
        self.map(|a| Domain::add_const(a, c))
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        self.map(|a| Domain::scale(a, c))
    }
    #[inline(always)]
    fn axpy(self, a: f64, x: &Self) -> Self {
        self.zip(x, |s, x| Domain::axpy(s, a, &x))
    }
    #[inline(always)]
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        x.zip(y, |x, y| <f64 as Domain>::lin2(a, &x, b, &y))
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
        self.map(|a| Domain::div_const(a, c))
    }
    #[inline(always)]
    fn recovered_rate(new: &Self, old: &Self, h: f64, rate: &Self) -> Self {
        let ([a, b, c, d], [e, f, g, i], [j, k, l, m]) = (new.0, old.0, rate.0);
        Lanes([
            <f64 as Domain>::recovered_rate(&a, &e, h, &j),
            <f64 as Domain>::recovered_rate(&b, &f, h, &k),
            <f64 as Domain>::recovered_rate(&c, &g, h, &l),
            <f64 as Domain>::recovered_rate(&d, &i, h, &m),
        ])
    }
    #[inline(always)]
    fn min(&self, rhs: &Self) -> Self {
        self.zip(rhs, |a, b| Domain::min(&a, &b))
    }
    #[inline(always)]
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        let ([a, b, c, d], [e, f, g, i], [j, k, l, m]) = (self.0, then.0, otherwise.0);
        Lanes([
            a.select_gt(threshold, e, j),
            b.select_gt(threshold, f, k),
            c.select_gt(threshold, g, l),
            d.select_gt(threshold, i, m),
        ])
    }
    /// The smallest lane (NaN if any lane is NaN: nothing is known then).
    fn inf(&self) -> f64 {
        self.0.iter().fold(
            f64::INFINITY,
            |m, &x| {
                if x < m || x.is_nan() {
                    x
                } else {
                    m
                }
            },
        )
    }
    /// The largest lane (NaN if any lane is NaN).
    fn sup(&self) -> f64 {
        self.0.iter().fold(
            f64::NEG_INFINITY,
            |m, &x| {
                if x > m || x.is_nan() {
                    x
                } else {
                    m
                }
            },
        )
    }
}

/// The drive of each lane's scalar run, asked lane by lane. Schedules and the
/// leader's shape are lane 0's: [`batchable`] made them every lane's.
struct LaneDrive<'m> {
    lanes: Vec<SimDrive<'m>>,
}

impl Drive<Lanes> for LaneDrive<'_> {
    #[inline(always)]
    fn active(&self, j: usize, k: usize) -> bool {
        self.lanes[0].active(j, k)
    }
    #[inline(always)]
    fn attack_value(&mut self, j: usize, k: usize) -> Lanes {
        Lanes(core::array::from_fn(|l| self.lanes[l].attack_value(j, k)))
    }
    #[inline(always)]
    fn shape(&mut self, k: usize) -> Lanes {
        Lanes::splat(self.lanes[0].shape(k))
    }
    #[inline(always)]
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> Lanes {
        Lanes(core::array::from_fn(|l| {
            self.lanes[l].radar_noise(car, c, k)
        }))
    }
}

/// The parameters a run's [`Instance`] and its constant attack values carry:
/// what lanes of one batch may differ in.
fn lane_params(m: &Model) -> Vec<ParamId> {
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

/// The lanes' instances (exactly [`LANES`]), one [`Instance`] of [`Lanes`].
fn lane_instance(insts: &[Instance<f64>]) -> Instance<Lanes> {
    let each = |f: &dyn Fn(&Instance<f64>) -> f64| Lanes(core::array::from_fn(|l| f(&insts[l])));
    let cars = insts[0].car_x0.len();
    Instance {
        leader_x0: each(&|i| i.leader_x0),
        leader_v0: each(&|i| i.leader_v0),
        amplitude: each(&|i| i.amplitude),
        offset: each(&|i| i.offset),
        car_x0: (0..cars).map(|c| each(&|i| i.car_x0[c])).collect(),
        car_v0: (0..cars).map(|c| each(&|i| i.car_v0[c])).collect(),
        tolerance: (0..insts[0].tolerance.len())
            .map(|d| each(&|i| i.tolerance[d]))
            .collect(),
    }
}

/// Runs [`LANES`] batchable models together, each lane observed by its own
/// metrics until it stops (a lane stopped at its collision is no longer observed).
fn run_batch(
    models: &[&Model],
    insts: &[Instance<f64>],
    drives: Vec<SimDrive<'_>>,
    stop_at_collision: bool,
) -> Vec<Result<Summary, SimError>> {
    let m = models[0];
    let inst = lane_instance(insts);
    let mut drive = LaneDrive { lanes: drives };
    let mut metrics: Vec<Metrics> = models
        .iter()
        .map(|m| Metrics::new(m, stop_at_collision))
        .collect();
    let mut running = [true; LANES];
    let mut cur = step::initial(m, &inst, &mut drive);
    let mut next = cur.clone();
    let mut lane = vec![0.0; cur.len()];
    for k in 0..=m.steps {
        for l in 0..LANES {
            if !running[l] {
                continue;
            }
            for (o, v) in lane.iter_mut().zip(&cur) {
                *o = v.0[l];
            }
            running[l] = metrics[l].observe(models[l], k, &lane).is_continue();
        }
        if !running.contains(&true) {
            break;
        }
        if k < m.steps {
            step::step(m, k, &cur, &mut next, &inst, &mut drive);
            std::mem::swap(&mut cur, &mut next);
        }
    }
    metrics
        .into_iter()
        .zip(models)
        .map(|(x, m)| x.finish(m))
        .collect()
}

/// The summaries of runs: each exactly `summarize(models[l], stop_at_collision)`,
/// computed in one batch when there are [`LANES`] [`batchable`] models, else one by one.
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
    if models.len() != LANES || !models[1..].iter().all(|m| batchable(models[0], m)) {
        return scalar();
    }
    let insts: Result<Vec<_>, _> = models.iter().map(|m| point_instance(m)).collect();
    let drives: Result<Vec<_>, _> = models.iter().map(|m| SimDrive::new(m)).collect();
    match (insts, drives) {
        (Ok(insts), Ok(drives)) => run_batch(models, &insts, drives, stop_at_collision),
        // A lane that cannot run says why, as its scalar run does.
        _ => scalar(),
    }
}
