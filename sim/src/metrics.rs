//! What users read off a run: collisions, minimum gaps, spacing errors, broken platoons.

// Lane loops index several arrays by the same lane: `for l in 0..N` says so.
#![allow(clippy::needless_range_loop)]

use crate::run::{Observer, SimError};
use crate::simd::{Mask4, F4};
use platoon_model::step::{self, GapTerms};
use platoon_model::{Domain, Model};
use serde::Serialize;
use std::ops::ControlFlow;

/// The first step at which a gap closed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Collision {
    pub step: usize,
    pub time: f64,
    /// Vehicle indices: 0 = leader, i = car i.
    pub front: usize,
    pub rear: usize,
    pub gap: f64,
    /// Time of the colliding step minus the (earliest) attack's `attack_time`,
    /// rounded as [`Model::time`] rounds (8.4, not 8.399999999999999).
    pub after_attack: Option<f64>,
}

/// Where a run that collided then left the range of f64 (a gap of -inf is a
/// collision; the run ends there).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    pub time: f64,
    pub signal: String,
    pub value: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MinGap {
    pub front: usize,
    pub rear: usize,
    pub gap: f64,
    pub time: f64,
}

/// When a detector first raised its alarm (none: it stayed silent over the
/// steps run).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstAlarm {
    pub detector: String,
    pub step: Option<usize>,
    pub time: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub collision: Option<Collision>,
    /// First step where x_prec - x <= 0 (the authors' Accident.py metric, lengths ignored).
    pub authors_accident: Option<Collision>,
    pub min_gaps: Vec<MinGap>,
    /// x_prec - x - (len + d) of every car at the last step run.
    pub final_spacing: Vec<f64>,
    /// Cars whose spacing error stayed outside the tolerance at every step of the
    /// final window (the steps of `platoon-intact`'s window: see `BrokenSpec`).
    pub broken_cars: Vec<usize>,
    /// None when the run stopped before the final window.
    pub broken: Option<bool>,
    pub last_step: usize,
    pub stopped_at_collision: bool,
    /// The run collided and then diverged there: it ends at that step.
    pub diverged: Option<Divergence>,
    /// Every detector's first alarm, in the scenario's order.
    pub alarms: Vec<FirstAlarm>,
}

/// Computes a [`Summary`] while a run goes: [`Metrics`] for one run, or
/// `LaneMetrics<N>` for the `N` lanes of a batch ([`crate::batch`]), each
/// lane exactly what [`Metrics`] computes of its run. The per-step work is
/// done on all lanes at once (gaps through the model's own `step::gap`, on
/// the batch's domain); what happens once per run (a collision, a
/// divergence) is handled lane by lane.
#[derive(Clone)]
pub struct LaneMetrics<const N: usize> {
    stop_at_collision: bool,
    window_start: usize,
    tolerance: f64,
    attack_time: Option<f64>,
    /// The lanes still observed: a lane stops at its divergence, or at its
    /// collision with `stop_at_collision`, as its scalar run would.
    live: [bool; N],
    /// Every lane is live: the hot loop needs no mask (the usual case).
    all_live: bool,
    collision: [Option<Collision>; N],
    authors: [Option<Collision>; N],
    /// Live lanes without a collision (or without the authors' accident)
    /// yet: what the hot loop checks, kept beside the options (reading an
    /// option per lane and step costs more than the gaps).
    collision_open: [bool; N],
    authors_open: [bool; N],
    /// How many of each are true (the hot loop skips what none is open for).
    collisions_open: usize,
    accidents_open: usize,
    /// Per car, each lane's smallest gap and its step (the time is computed
    /// once, at the end: not in the hot loop).
    min_gap: Vec<[f64; N]>,
    /// (A step index held as an f64, exact, so that it blends with the gaps.)
    min_step: Vec<[f64; N]>,
    outside: Vec<[bool; N]>,
    last_spacing: Vec<[f64; N]>,
    /// The step each stopped lane was last observed at.
    last_step: [usize; N],
    /// The step last observed (the live lanes' last).
    observed: usize,
    diverged: [Option<SimError>; N],
    /// Per detector, each lane's first alarm.
    first_alarms: Vec<[Option<usize>; N]>,
    /// Per car, whether its gap, spacing and headway are the same in every
    /// lane ([`LaneMetrics::uniform_cars`]): lane 0 alone is then observed,
    /// and its values are spread to every lane before a lane differs
    /// ([`LaneMetrics::spread`]). Only while every lane is live.
    uniform: Vec<bool>,
    /// Lane 0 of every slot of the observed state (scratch, for the
    /// uniform cars).
    lane0: Vec<f64>,
}

/// The metrics of one run.
pub type Metrics = LaneMetrics<1>;

/// A value of the run's domain read lane by lane: an f64 is one lane, a
/// [`crate::batch::Lanes`] is `N`.
pub trait LaneValues<const N: usize>: Domain {
    fn lanes(&self) -> &[f64; N];
}

impl LaneValues<1> for f64 {
    #[inline(always)]
    fn lanes(&self) -> &[f64; 1] {
        core::array::from_ref(self)
    }
}

/// Whether some lane has `want` and the condition.
#[inline(always)]
fn any_lane<const N: usize>(want: &[bool; N], cond: impl Fn(usize) -> bool) -> bool {
    (0..N).fold(false, |any, l| any | (want[l] & cond(l)))
}

/// Whether `lo < x < hi` in every lane (false on NaN), four lanes at a
/// time (the compiler left the lane loop scalar).
#[inline(always)]
fn between<const N: usize>(x: &[f64; N], lo: f64, hi: f64) -> bool {
    if N % 4 != 0 {
        return x.iter().all(|&x| lo < x && x < hi);
    }
    let (lo, hi) = (F4::splat(lo), F4::splat(hi));
    let four = |c: usize| F4::load(x[c..c + 4].try_into().expect("four lanes"));
    let outside = (0..N / 4).fold(Mask4::NONE, |m, r| m | four(4 * r).outside(lo, hi));
    !outside.any()
}

impl<const N: usize> LaneMetrics<N> {
    pub fn new(m: &Model, stop_at_collision: bool) -> Self {
        let n = m.cars.len();
        LaneMetrics {
            stop_at_collision,
            // The same first step as `platoon-intact`'s always[T - window, T].
            window_start: m.broken_window_start(),
            tolerance: m.broken.tolerance,
            attack_time: m.first_attack_time(),
            live: [true; N],
            all_live: true,
            collision: core::array::from_fn(|_| None),
            authors: core::array::from_fn(|_| None),
            collision_open: [true; N],
            authors_open: [true; N],
            collisions_open: N,
            accidents_open: N,
            min_gap: vec![[f64::INFINITY; N]; n],
            min_step: vec![[0.0; N]; n],
            outside: vec![[true; N]; n],
            last_spacing: vec![[0.0; N]; n],
            last_step: [0; N],
            observed: 0,
            diverged: core::array::from_fn(|_| None),
            first_alarms: vec![[None; N]; m.detectors.len()],
            uniform: vec![false; n],
            lane0: Vec::new(),
        }
    }

    /// From the next step on, car `i`'s gap, spacing and headway are the
    /// same in every lane where `cars[i]` (what [`crate::batch`]'s compiled
    /// steps prove of the state slots they read): they are computed once,
    /// on lane 0. Every lane must have been the same run until now (a
    /// batch's shared prefix), or the car's values must be spread already.
    pub fn uniform_cars(&mut self, cars: &[bool]) {
        if self.all_live {
            for (u, &c) in self.uniform.iter_mut().zip(cars) {
                *u |= c;
            }
        }
    }

    /// Car `i`'s values observed on lane 0, copied to every lane: from here
    /// on it is observed lane by lane.
    fn spread(&mut self, i: usize) {
        if !std::mem::take(&mut self.uniform[i]) {
            return;
        }
        self.min_gap[i] = [self.min_gap[i][0]; N];
        self.min_step[i] = [self.min_step[i][0]; N];
        self.outside[i] = [self.outside[i][0]; N];
        self.last_spacing[i] = [self.last_spacing[i][0]; N];
    }

    fn spread_all(&mut self) {
        for i in 0..self.uniform.len() {
            self.spread(i);
        }
    }

    /// Each lane's summary (or why its run has none).
    pub fn finish_lanes(mut self, m: &Model) -> [Result<Summary, SimError>; N] {
        self.spread_all();
        core::array::from_fn(|l| self.finish_lane(m, l))
    }

    fn finish_lane(&mut self, m: &Model, l: usize) -> Result<Summary, SimError> {
        let collision = self.collision[l].take();
        let diverged = match self.diverged[l].take() {
            // Without a collision before it, a diverged run has no answer.
            Some(e) if collision.is_none() => return Err(e),
            Some(SimError::Diverged {
                time,
                signal,
                value,
            }) => Some(Divergence {
                time,
                signal,
                value,
            }),
            _ => None,
        };
        let last_step = match self.live[l] {
            true => self.observed,
            false => self.last_step[l],
        };
        let reached_window = last_step >= m.steps;
        let cars = self.min_gap.len();
        let broken_cars: Vec<usize> = if reached_window {
            (0..cars)
                .filter(|&i| self.outside[i][l])
                .map(|i| i + 1)
                .collect()
        } else {
            Vec::new()
        };
        Ok(Summary {
            stopped_at_collision: self.stop_at_collision
                && collision.is_some()
                && last_step < m.steps,
            collision,
            authors_accident: self.authors[l].take(),
            min_gaps: (0..cars)
                .map(|i| MinGap {
                    front: i,
                    rear: i + 1,
                    gap: self.min_gap[i][l],
                    time: m.time(self.min_step[i][l] as usize),
                })
                .collect(),
            final_spacing: self.last_spacing.iter().map(|s| s[l]).collect(),
            broken: reached_window.then_some(!broken_cars.is_empty()),
            broken_cars,
            last_step,
            diverged,
            alarms: m
                .detectors
                .iter()
                .zip(&self.first_alarms)
                .map(|(d, first)| FirstAlarm {
                    detector: d.name.clone(),
                    step: first[l],
                    time: first[l].map(|k| m.time(k)),
                })
                .collect(),
        })
    }

    fn contact(&self, m: &Model, k: usize, i: usize, gap: f64) -> Collision {
        let time = m.time(k);
        Collision {
            step: k,
            time,
            front: i,
            rear: i + 1,
            gap,
            after_attack: self.attack_time.map(|t| m.round_time(time - t)),
        }
    }

    /// Observes step `k` of every live lane; breaks when no lane is left.
    #[inline]
    pub fn observe_lanes<V: LaneValues<N>>(
        &mut self,
        m: &Model,
        k: usize,
        o: &[V],
    ) -> ControlFlow<()> {
        self.observed = k;
        self.alarms(m, k, o);
        let in_window = k >= self.window_start;
        let last = k == m.steps;
        if self.uniform.contains(&true) {
            self.lane0.clear();
            self.lane0.extend(o.iter().map(|v| v.lanes()[0]));
        }
        for i in 0..m.cars.len() {
            if self.uniform[i] && self.observe_uniform(m, k, i, in_window || last) {
                continue;
            }
            if self.all_live && N % 4 == 0 {
                self.observe_fused(m, k, i, o);
            } else {
                self.observe_gap(m, k, i, o);
            }
            if in_window || last {
                self.spacing(i, in_window, step::spacing(m, o, i).lanes());
            }
        }
        if self.stop_at_collision {
            self.stop_collided(m, o);
        }
        if self.live.contains(&true) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }

    /// Car `i`'s gap at step `k` in every lane: a divergence, its minimum,
    /// a collision.
    #[inline(always)]
    fn observe_gap<V: LaneValues<N>>(&mut self, m: &Model, k: usize, i: usize, o: &[V]) {
        let gap = step::gap(m, o, i);
        let g = gap.lanes();
        // A gap in (0, inf) is neither a collision nor a divergence.
        if !between(g, 0.0, f64::INFINITY) || m.vehicle_length(i) < 0.0 {
            if g.iter().fold(false, |any, g| any | !g.is_finite()) {
                self.diverge(m, k, i, g);
            }
            self.lower_min_gap(i, k, g);
            self.contacts(m, k, i, g, o);
        } else {
            self.lower_min_gap(i, k, g);
        }
    }

    /// [`Self::observe_gap`] with every lane live, in one pass of four lanes
    /// at a time: the gap (the model's [`GapTerms`] on [`F4`]), its minimum
    /// lowered, and whether any lane needs more: a gap not in (0, inf)
    /// while some lane's collision or accident is still to come, or a gap
    /// not finite (then the gaps are computed again, lane by lane). A gap
    /// of -inf lowers no minimum: its lane stops here, at its divergence, as
    /// the lane loop's stopped lanes lower none.
    #[inline(always)]
    fn observe_fused<V: LaneValues<N>>(&mut self, m: &Model, k: usize, i: usize, o: &[V]) {
        let t = GapTerms::of(m, i);
        let (front, rear) = (o[t.front].lanes(), o[t.rear].lanes());
        let (min, at) = (&mut self.min_gap[i], &mut self.min_step[i]);
        let (zero, inf, ninf) = (
            F4::splat(0.0),
            F4::splat(f64::INFINITY),
            F4::splat(f64::NEG_INFINITY),
        );
        let k4 = F4::splat(k as f64);
        let (mut outside, mut infinite) = (Mask4::NONE, Mask4::NONE);
        for c in (0..N / 4).map(|r| 4 * r) {
            let four = |a: &[f64; N]| F4::load(a[c..c + 4].try_into().expect("four lanes"));
            let g4 = t.apply(&four(front), &four(rear));
            outside = outside | g4.outside(zero, inf);
            infinite = infinite | g4.outside(ninf, inf);
            let (min4, at4) = (four(min), four(at));
            let low = g4.select_gt(ninf, g4, inf);
            // `if g < min { g } else { min }`, as `lower_min_gap`.
            low.min(min4)
                .store((&mut min[c..c + 4]).try_into().expect("four lanes"));
            let when = low.select_lt(min4, k4, at4);
            when.store((&mut at[c..c + 4]).try_into().expect("four lanes"));
        }
        if !outside.any() && t.plus <= 0.0 {
            return;
        }
        // Every lane has had its collision and accident: only a divergence
        // is left to see (most lanes of a sweep, once they collided).
        if !infinite.any() && self.collisions_open == 0 && self.accidents_open == 0 {
            return;
        }
        let gap = t.gap(o);
        let g = gap.lanes();
        if g.iter().fold(false, |any, g| any | !g.is_finite()) {
            self.diverge(m, k, i, g);
        }
        self.contacts(m, k, i, g, o);
    }

    /// Car `i` at step `k` on lane 0, the same in every lane; false (and the
    /// car spread) when its gap is not in (0, inf) or its length is
    /// negative: every lane then goes through the general case.
    #[inline]
    fn observe_uniform(&mut self, m: &Model, k: usize, i: usize, spacing: bool) -> bool {
        let g = step::gap(m, &self.lane0, i);
        if !(g > 0.0 && g < f64::INFINITY) || m.vehicle_length(i) < 0.0 {
            self.spread(i);
            return false;
        }
        if g < self.min_gap[i][0] {
            self.min_gap[i][0] = g;
            self.min_step[i][0] = k as f64;
        }
        if spacing {
            let e = step::spacing(m, &self.lane0, i);
            if k >= self.window_start {
                self.outside[i][0] &= e.abs() > self.tolerance;
            }
            self.last_spacing[i][0] = e;
        }
        true
    }

    /// Every live lane's first alarm of each detector.
    #[inline]
    fn alarms<V: LaneValues<N>>(&mut self, m: &Model, k: usize, o: &[V]) {
        for (d, first) in self.first_alarms.iter_mut().enumerate() {
            let a = o[m.layout.alarm(d)].lanes();
            for l in 0..N {
                if self.live[l] && first[l].is_none() && a[l] > 0.5 {
                    first[l] = Some(k);
                }
            }
        }
    }

    /// Lanes whose gap in front of car `i` left the range of f64 end here
    /// (a gap of -inf is still a collision: cars ran into each other).
    #[cold]
    fn diverge(&mut self, m: &Model, k: usize, i: usize, g: &[f64; N]) {
        for l in 0..N {
            if !self.live[l] || g[l].is_finite() {
                continue;
            }
            if g[l] < 0.0 && self.collision[l].is_none() {
                self.collision[l] = Some(self.contact(m, k, i, g[l]));
            }
            self.diverged[l] = Some(SimError::Diverged {
                time: m.time(k),
                signal: format!("gap.car{}", i + 1),
                value: g[l],
            });
            self.stop(l);
        }
    }

    /// Lane `l` is no longer observed.
    fn stop(&mut self, l: usize) {
        self.spread_all();
        self.last_step[l] = self.observed;
        self.live[l] = false;
        self.all_live = false;
        self.collisions_open -= std::mem::take(&mut self.collision_open[l]) as usize;
        self.accidents_open -= std::mem::take(&mut self.authors_open[l]) as usize;
    }

    #[inline(always)]
    fn lower_min_gap(&mut self, i: usize, k: usize, g: &[f64; N]) {
        // (Every lane live in fours goes through `observe_fused` instead.)
        let (gap, at) = (&mut self.min_gap[i], &mut self.min_step[i]);
        for l in 0..N {
            let lower = (self.all_live || self.live[l]) & (g[l] < gap[l]);
            gap[l] = if lower { g[l] } else { gap[l] };
            at[l] = if lower { k as f64 } else { at[l] };
        }
    }

    /// Car `i`'s spacing error `e` at a step of the final window (`in_window`)
    /// or at the last step.
    #[inline(always)]
    fn spacing(&mut self, i: usize, in_window: bool, e: &[f64; N]) {
        let (outside, last) = (&mut self.outside[i], &mut self.last_spacing[i]);
        if self.all_live {
            if in_window {
                for l in 0..N {
                    outside[l] &= e[l].abs() > self.tolerance;
                }
            }
            *last = *e;
            return;
        }
        for l in (0..N).filter(|&l| self.live[l]) {
            if in_window {
                outside[l] &= e[l].abs() > self.tolerance;
            }
            last[l] = e[l];
        }
    }

    /// The first collision (gap <= 0) and the authors' first accident
    /// (headway <= 0) of each live lane, at car `i`.
    #[inline(always)]
    fn contacts<V: LaneValues<N>>(&mut self, m: &Model, k: usize, i: usize, g: &[f64; N], o: &[V]) {
        let closed = |open: &[bool; N]| any_lane(open, |l| g[l] <= 0.0);
        if self.collisions_open > 0 && closed(&self.collision_open) {
            self.collide(m, k, i, g);
        }
        // A headway <= 0 gives a gap fl(headway - length) <= 0 (rounding is
        // monotone): with lengths >= 0, only a lane whose gap closed can have
        // an accident of the authors' metric (after its collision, the
        // headway is computed only while one of those is still to come).
        let accidents = self.accidents_open > 0;
        if accidents && (m.vehicle_length(i) < 0.0 || closed(&self.authors_open)) {
            let hw = step::headway(m, o, i);
            let hw = hw.lanes();
            if any_lane(&self.authors_open, |l| hw[l] <= 0.0) {
                self.authors_accident(m, k, i, hw);
            }
        }
    }

    /// The lanes whose first collision is at car `i`, step `k` (once per lane).
    #[cold]
    fn collide(&mut self, m: &Model, k: usize, i: usize, g: &[f64; N]) {
        for l in 0..N {
            if self.collision_open[l] && g[l] <= 0.0 {
                self.collision[l] = Some(self.contact(m, k, i, g[l]));
                self.collision_open[l] = false;
                self.collisions_open -= 1;
            }
        }
    }

    /// The lanes whose first accident by the authors' metric is at car `i`, step `k`.
    #[cold]
    fn authors_accident(&mut self, m: &Model, k: usize, i: usize, hw: &[f64; N]) {
        for l in 0..N {
            if self.authors_open[l] && hw[l] <= 0.0 {
                self.authors[l] = Some(self.contact(m, k, i, hw[l]));
                self.authors_open[l] = false;
                self.accidents_open -= 1;
            }
        }
    }

    /// With `stop_at_collision`, the live lanes that collided at this step
    /// end here, with the spacing of every car at it.
    #[inline]
    fn stop_collided<V: LaneValues<N>>(&mut self, m: &Model, o: &[V]) {
        let hit: [bool; N] = core::array::from_fn(|l| self.live[l] & self.collision[l].is_some());
        if !hit.contains(&true) {
            return;
        }
        self.spread_all();
        for i in 0..m.cars.len() {
            let e = step::spacing(m, o, i);
            let e = e.lanes();
            for l in (0..N).filter(|&l| hit[l]) {
                self.last_spacing[i][l] = e[l];
            }
        }
        for l in (0..N).filter(|&l| hit[l]) {
            self.stop(l);
        }
    }
}

impl Metrics {
    /// The run's summary (or why it has none).
    pub fn finish(self, m: &Model) -> Result<Summary, SimError> {
        let [s] = self.finish_lanes(m);
        s
    }
}

impl Observer for Metrics {
    #[inline]
    fn observe(&mut self, m: &Model, k: usize, o: &[f64]) -> ControlFlow<()> {
        self.observe_lanes(m, k, o)
    }
}

/// Runs `m` and summarises it.
pub fn summarize(m: &Model, stop_at_collision: bool) -> Result<Summary, SimError> {
    let mut metrics = Metrics::new(m, stop_at_collision);
    crate::run::run(m, &mut metrics)?;
    metrics.finish(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::property::{resolve, AtomTrace};

    fn model(text: &str) -> Model {
        platoon_model::load("t.toml", text, &[]).unwrap()
    }

    #[test]
    fn after_attack_is_rounded_like_time() {
        let m = model(
            "h = 0.1\nT = 100\n[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10\nvalue = -14\n",
        );
        let metrics = Metrics::new(&m, false);
        // 18.4 - 10 is 8.399999999999999 in binary.
        assert_ne!(m.time(184) - 10.0, 8.4);
        let c = metrics.contact(&m, 184, 1, -0.1);
        assert_eq!(c.time, 18.4);
        assert_eq!(c.after_attack, Some(8.4));
        assert_eq!(
            serde_json::to_value(&c).unwrap()["after_attack"].to_string(),
            "8.4"
        );
        // A collision simulated from a paper cell.
        let m = model(include_str!(
            "../../specs/paper/acceleration-minus-permanent.toml"
        ));
        let s = summarize(&m, false).unwrap();
        let c = s.collision.unwrap();
        assert_eq!((c.step, c.time, c.after_attack), (187, 18.7, Some(8.7)));
    }

    /// The first step of `platoon-intact`'s window: the deciding step of an
    /// `always` violated at every step is the first step of its window.
    fn intact_window_start(m: &Model) -> usize {
        let p = resolve("platoon-intact", m).unwrap();
        let mut trace = AtomTrace::new(&p);
        for _ in 0..=m.steps {
            trace.push_values(&vec![-1.0; p.atoms().len()]);
        }
        let e = p.evaluate(&trace);
        assert!(!e.satisfied);
        e.decided_at
    }

    #[test]
    fn broken_window_is_platoon_intacts_window() {
        // (h, T, window, first step of the window)
        for (h, t, window, start) in [
            (0.1, 100.0, 10.0, 900),
            (0.1, 100.0, 9.7, 903),
            // Off the grid: T - window = 89.95 rounds up to 90 s.
            (0.1, 100.0, 10.05, 900),
            // round(window / h) would give 101 steps, i.e. start at 899 (89.9 s < T - window).
            (0.1, 100.0, 10.06, 900),
            (0.05, 20.0, 5.01, 300),
            (0.3, 30.0, 3.3, 89),
            (0.1, 100.0, 100.0, 0),
            (0.1, 1.0, 0.01, 10),
        ] {
            let m = model(&format!(
                "h = {h}\nT = {t}\n[followers]\ncount = 2\n[broken]\nwindow = {window}\n"
            ));
            let metrics = Metrics::new(&m, false);
            assert_eq!(metrics.window_start, start, "h {h} T {t} window {window}");
            assert_eq!(m.broken_window_start(), start);
            assert_eq!(
                intact_window_start(&m),
                start,
                "h {h} T {t} window {window}"
            );
        }
    }

    struct Outputs(Vec<Vec<f64>>);

    impl Observer for Outputs {
        fn observe(&mut self, _: &Model, _: usize, o: &[f64]) -> ControlFlow<()> {
            self.0.push(o.to_vec());
            ControlFlow::Continue(())
        }
    }

    /// (broken cars, platoon-intact) of `m`, and both recomputed from their definitions.
    fn verdicts(m: &Model) -> ((Vec<usize>, bool), (Vec<usize>, bool)) {
        let s = summarize(m, false).unwrap();
        let mut out = Outputs(Vec::new());
        crate::run::run(m, &mut out).unwrap();
        let p = resolve("platoon-intact", m).unwrap();
        let at = AtomTrace::from_outputs(&p, m, out.0.iter().map(Vec::as_slice));
        let window = m.broken_window_start()..=m.steps;
        let tol = m.broken.tolerance;
        let e = |k: usize, i: usize| step::spacing(m, &out.0[k], i).abs();
        let broken = (0..m.cars.len())
            .filter(|&i| window.clone().all(|k| e(k, i) > tol))
            .map(|i| i + 1)
            .collect();
        let intact = (0..m.cars.len()).all(|i| window.clone().all(|k| e(k, i) <= tol));
        ((s.broken_cars, p.satisfied(&at)), (broken, intact))
    }

    #[test]
    fn broken_and_intact_ask_different_questions() {
        // (spec, tolerance, broken cars, platoon-intact)
        for (spec, tol, broken, intact) in [
            (
                include_str!("../../specs/paper/nominal.toml"),
                1.0,
                vec![],
                true,
            ),
            // Neither: the errors are not all inside ±0.05, nor any outside at every step.
            (
                include_str!("../../specs/paper/nominal.toml"),
                0.05,
                vec![],
                false,
            ),
            (
                include_str!("../../specs/paper/position-minus-periodic.toml"),
                1.0,
                vec![2],
                false,
            ),
            (
                include_str!("../../specs/paper/speed-minus-permanent.toml"),
                1.0,
                vec![1],
                false,
            ),
        ] {
            let mut m = model(spec);
            m.broken.tolerance = tol;
            let (got, by_definition) = verdicts(&m);
            assert_eq!(got, (broken, intact), "{} ±{tol}", m.name);
            assert_eq!(got, by_definition, "{} ±{tol}", m.name);
        }
    }
}
