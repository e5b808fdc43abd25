//! The reach engine: the model's own step function interpreted over a
//! symbolic domain ([`run`]), with the symbols of a run ([`Symbols`]), the
//! re-expression of rounding ([`RoundingPlan`], [`rebox`]) and the solution
//! type ([`Flowpipe`]). The problem and the methods are in [`crate::method`].

use crate::affine::Affine;
use crate::interval::Iv;
pub use crate::method::{AffineReach, Algorithm, DomainKind, IntervalReach, Method, Problem};
use crate::spec::{Spec, Tube};
use inari::Interval;
use nalgebra::DMatrix;
use platoon_model::attack::Schedule;
use platoon_model::control::{Coef, Law};
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Channel, Domain, Model, Param, ParamId};
use std::collections::HashMap;
use std::sync::Arc;

/// A domain that can introduce noise symbols.
pub trait SymDomain: Domain {
    /// A value anywhere in `[lo, hi]`, named by symbol `id` (shared by every use).
    fn symbol(id: usize, lo: f64, hi: f64) -> Self;
    /// Called after each step: a chance to re-express accumulated rounding.
    fn after_step(_k: usize, _state: &mut [Self], _plan: &RoundingPlan) {}
    /// The value as an affine form, where the domain has them.
    fn into_affine(self) -> Option<Affine> {
        None
    }
}

impl SymDomain for Iv {
    fn symbol(_id: usize, lo: f64, hi: f64) -> Self {
        Iv::new(lo, hi)
    }
}

impl SymDomain for Affine {
    fn symbol(id: usize, lo: f64, hi: f64) -> Self {
        Affine::symbol(id, lo, hi)
    }

    fn into_affine(self) -> Option<Affine> {
        Some(self)
    }

    /// Every `window` steps, the rounding accumulated in the independent radius
    /// of each follower's position and speed (the states that carry it from step
    /// to step) becomes shared symbols. Radii propagate like intervals (|A| per
    /// step, which grows on this model: its wrapping effect); symbols propagate
    /// exactly (A per step). The rounding symbols form `generations` slots of one
    /// symbol per state, reused round-robin: a slot is re-expressed once every
    /// `window * generations` steps, together with the new radii, in the
    /// principal axes of its generators (Lohner's idea: an axis-aligned box would
    /// turn the platoon's common-mode rounding, which cancels in every gap, into
    /// gap error). See [`rebox`].
    fn after_step(k: usize, state: &mut [Self], plan: &RoundingPlan) {
        if let Some(slot) = plan.slot_due(k) {
            rebox(
                state,
                plan.states.start,
                plan.states.len(),
                plan.slot_base(slot),
            );
        }
    }
}

/// Re-expresses the symbols `base..base + n` and the radii of the states
/// `first..first + n` as `n` symbols along the principal axes of their generators.
///
/// With C = [G | diag(e)] the states' generators (G over the slot's symbols),
/// Q orthonormal (left singular vectors of C), M = Q^T C: C = Q M + R exactly
/// for the residual R = C - Q M. So C [ε; η] = Q diag(r) ζ + R [ε; η] with
/// r_k = Σ_j |M_kj| and ζ ∈ [-1, 1]^n; R is bounded in interval arithmetic and
/// goes into the radii, with the rounding of the new coefficients Q_ik r_k.
/// Every other value loses the slot's symbols into its radius, since they are
/// about to mean something new.
pub fn rebox(state: &mut [Affine], first: usize, n: usize, base: usize) {
    let end = base + n;
    let coef = |f: &Affine, j: usize| f.g.get(j).copied().unwrap_or(0.0);
    // Non-state values: the slot goes into the radius.
    for (o, f) in state.iter_mut().enumerate() {
        if (first..first + n).contains(&o) || f.g.len() <= base {
            continue;
        }
        let g = Arc::make_mut(&mut f.g);
        let stop = end.min(g.len());
        let mut b = f.e;
        for x in &mut g[base..stop] {
            b += x.abs();
            *x = 0.0;
        }
        f.e = b + b * (1.0 / (1u64 << 40) as f64);
        f.s = Affine::sum_abs(g);
    }
    let states = &mut state[first..first + n];
    let c = DMatrix::from_fn(n, 2 * n, |i, j| {
        if j < n {
            coef(&states[i], base + j)
        } else if j - n == i {
            states[i].e
        } else {
            0.0
        }
    });
    let finite = c.iter().all(|x| x.is_finite());
    let q = if finite && n <= REBOX_PRINCIPAL_MAX {
        c.clone()
            .svd(true, false)
            .u
            .filter(|u| u.iter().all(|x| x.is_finite()))
    } else {
        None
    };
    let slack = 1.0 + 1.0 / (1u64 << 40) as f64;
    let Some(q) = q else {
        // Axis-aligned: each state's slot coefficients and radius become its own symbol.
        for (i, f) in states.iter_mut().enumerate() {
            let b: f64 = c.row(i).iter().map(|x| x.abs()).sum::<f64>() * slack;
            let mut v = f.g.to_vec();
            v.resize(v.len().max(end), 0.0);
            v[base..end].iter_mut().for_each(|x| *x = 0.0);
            v[base + i] = b;
            f.e = if b.is_finite() { 0.0 } else { f64::INFINITY };
            f.s = Affine::sum_abs(&v);
            f.g = v.into();
        }
        return;
    };
    let m = q.transpose() * &c;
    let r: Vec<f64> = (0..n)
        .map(|k| m.row(k).iter().map(|x| x.abs()).sum::<f64>() * slack)
        .collect();
    // Residual R = C - Q M: computed in f64, plus the rounding bound of that
    // computation, γ_{n+2} (|C| + |Q||M|) with γ_k <= 2 k u; row sums of |Q||M| are |Q| r.
    let fr = &c - &q * &m;
    let gamma = 2.0 * (n as f64 + 2.0) * f64::EPSILON / 2.0;
    for (i, f) in states.iter_mut().enumerate() {
        let approx: f64 = fr.row(i).iter().map(|x| x.abs()).sum();
        let absc: f64 = c.row(i).iter().map(|x| x.abs()).sum();
        let qm: f64 = (0..n).map(|k| q[(i, k)].abs() * r[k]).sum();
        let res = (approx + gamma * (absc + qm)) * slack;
        let mut v = f.g.to_vec();
        v.resize(v.len().max(end), 0.0);
        let mut rounding = 0.0;
        for k in 0..n {
            let x = q[(i, k)] * r[k];
            rounding += x.abs();
            v[base + k] = x;
        }
        let e = (res + rounding * f64::EPSILON) * slack;
        f.e = if e.is_finite() { e } else { f64::INFINITY };
        f.s = Affine::sum_abs(&v);
        f.g = v.into();
    }
}

/// Rounding generations of large float32 platoons (their rounding is 2^29 times an f64's).
pub(crate) const GEN_BIG_F32: usize = 4;

/// Above this many states, re-boxing stays axis-aligned (the SVD costs n^3).
pub const REBOX_PRINCIPAL_MAX: usize = 64;

/// How the affine domain re-expresses rounding (see [`SymDomain::after_step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Rounding {
    pub window: usize,
    pub generations: usize,
}

/// Which states carry rounding symbols, and which symbol ids those are.
///
/// The one place that ties the rounding slots to the model's [`Layout`]
/// (platoon_model::Layout): [`Symbols`] reserves exactly [`Self::symbols`] ids
/// from 0, and re-boxing writes only ids below that, so rounding can never
/// overwrite the symbol of an uncertain parameter or an each-step value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RoundingPlan {
    pub rounding: Rounding,
    /// Outputs re-expressed: every follower's position and speed.
    pub states: std::ops::Range<usize>,
}

impl RoundingPlan {
    pub fn new(m: &Model, rounding: Rounding) -> RoundingPlan {
        RoundingPlan {
            rounding,
            states: m.layout.car_states(),
        }
    }

    /// Symbol ids reserved for rounding: one slot of one symbol per state, per generation.
    pub fn symbols(&self) -> usize {
        if self.rounding.window == 0 {
            0
        } else {
            self.states.len() * self.rounding.generations.max(1)
        }
    }

    /// The slot re-expressed after step `k`, if any.
    fn slot_due(&self, k: usize) -> Option<usize> {
        let r = self.rounding;
        if r.window == 0 || (k + 1) % r.window != 0 || self.states.is_empty() {
            return None;
        }
        Some(((k + 1) / r.window) % r.generations.max(1))
    }

    fn slot_base(&self, slot: usize) -> usize {
        let base = slot * self.states.len();
        assert!(
            base + self.states.len() <= self.symbols(),
            "rounding slot {slot} outside the reserved symbols"
        );
        base
    }
}

/// Symbol ids of a run: 0..[`RoundingPlan::symbols`] for rounding, then the
/// uncertain parameters, then one per active step of each each-step attack,
/// then one per step, car and channel of the radar's noise (step by step,
/// for every noisy channel a car reads: [`Model::noisy_channels`]).
#[derive(Clone, Debug)]
pub struct Symbols {
    pub plan: RoundingPlan,
    pub rounding: usize,
    pub params: Vec<(ParamId, usize, f64, f64)>,
    /// A gain given as a range -> the id of its reciprocal (what a law
    /// dividing by it multiplies by: one more unknown of the run).
    pub recips: Vec<(ParamId, usize)>,
    /// (attack, step) -> id
    pub each_step: HashMap<(usize, usize), usize>,
    /// (car, channel, evaluation step) -> id of the radar's noise there.
    pub noise: HashMap<(usize, Channel, usize), usize>,
    pub total: usize,
}

impl Symbols {
    pub fn new(m: &Model, rounding: Rounding) -> Symbols {
        let plan = RoundingPlan::new(m, rounding);
        let rounding = plan.symbols();
        let mut id = rounding;
        let mut params = Vec::new();
        for pid in m.uncertain() {
            if matches!(pid, ParamId::AttackTime(_)) {
                continue; // enumerated, never a symbol
            }
            if let ParamId::AttackValue(j) = pid {
                if matches!(m.attacks[j].value, AttackValue::EachStep(..)) {
                    continue;
                }
            }
            let p = m.param(pid);
            params.push((pid, id, p.lo(), p.hi()));
            id += 1;
        }
        let mut recips = Vec::new();
        for &(pid, ..) in &params {
            if matches!(pid, ParamId::Gain(..)) {
                recips.push((pid, id));
                id += 1;
            }
        }
        let mut each_step = HashMap::new();
        for (j, a) in m.attacks.iter().enumerate() {
            if let (AttackValue::EachStep(..), Some(s)) = (&a.value, &a.schedule) {
                for k in 0..=m.steps {
                    if s.active(k) {
                        each_step.insert((j, k), id);
                        id += 1;
                    }
                }
            }
        }
        let mut noise = HashMap::new();
        let channels = m.noisy_channels();
        for k in 0..=m.steps {
            for &(i, c) in &channels {
                noise.insert((i, c, k), id);
                id += 1;
            }
        }
        Symbols {
            plan,
            rounding,
            params,
            recips,
            each_step,
            noise,
            total: id,
        }
    }

    pub fn recip_symbol(&self, pid: ParamId) -> Option<usize> {
        self.recips.iter().find(|p| p.0 == pid).map(|p| p.1)
    }

    pub fn param_symbol(&self, pid: ParamId) -> Option<usize> {
        self.params.iter().find(|p| p.0 == pid).map(|p| p.1)
    }
}

/// A value anywhere in `[lo, hi]`, correlated with nothing (sound, if imprecise).
fn anywhere<D: SymDomain>(lo: f64, hi: f64) -> D {
    let mid = lo + (hi - lo) / 2.0;
    D::enclosing(
        mid,
        Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE),
    )
}

/// Exact-arithmetic enclosures of the leader's profile shape, step by step.
pub fn shape_table(m: &Model) -> Arc<Vec<Interval>> {
    Arc::new(
        (0..=m.steps)
            .map(|k| m.leader.profile.shape_exact(k, m.h))
            .collect(),
    )
}

struct ReachDrive<'a, D> {
    model: &'a Model,
    schedules: Vec<Arc<Schedule>>,
    values: Vec<Option<D>>,
    symbols: &'a Symbols,
    shapes: &'a [Interval],
}

impl<D: SymDomain> Drive<D> for ReachDrive<'_, D> {
    fn active(&self, j: usize, k: usize) -> bool {
        self.schedules[j].active(k)
    }
    fn attack_value(&mut self, j: usize, k: usize) -> D {
        match (&self.values[j], &self.model.attacks[j].value) {
            (Some(v), _) => v.clone(),
            (None, AttackValue::EachStep(lo, hi)) => match self.symbols.each_step.get(&(j, k)) {
                Some(&id) => D::symbol(id, *lo, *hi),
                // No symbol for this step (never, with a consistent schedule): an independent range.
                None => anywhere(*lo, *hi),
            },
            (None, AttackValue::Sequence(v)) => D::constant(v[k]),
            (None, AttackValue::Const(p)) => D::constant(p.lo()),
        }
    }
    fn shape(&mut self, k: usize) -> D {
        D::enclosing(
            self.model.leader.profile.shape_sim(k, self.model.h),
            self.shapes[k],
        )
    }
    /// A fresh symbol in [-bound, bound] per car, channel and step.
    fn radar_noise(&mut self, car: usize, c: Channel, k: usize) -> D {
        let b = self.model.radar.bound(c);
        match self.symbols.noise.get(&(car, c, k)) {
            Some(&id) => D::symbol(id, -b, b),
            None => anywhere(-b, b),
        }
    }
}

/// The per-step solution of a reach problem.
#[derive(Clone, Debug)]
pub struct Flowpipe {
    /// The method that computed it.
    pub method: Method,
    /// Atom enclosures per step.
    pub atoms: Tube,
    /// Output enclosures per step (row-major, `outputs_per_step` wide), when recorded.
    pub outputs: Vec<(f64, f64)>,
    pub outputs_per_step: usize,
    /// The affine form asked for with [`RunOptions::capture`], and its (atom, step).
    pub captured: Option<(usize, usize, Affine)>,
    /// With [`Capture::Linear`]: per step, per atom (row-major like `atoms`).
    pub linear: Vec<LinearEnclosure>,
}

impl Flowpipe {
    pub fn output(&self, k: usize, o: usize) -> (f64, f64) {
        self.outputs[k * self.outputs_per_step + o]
    }
}

/// Which atom's affine form a run keeps (for counterexample search and splitting).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Capture {
    #[default]
    None,
    /// This (atom, step).
    At(usize, usize),
    /// The (atom, step) with the smallest lower bound.
    MinLower,
    /// For every (atom, step): its dependence on the symbols `first..end` taken
    /// together, and a rigorous bound of everything else (see [`LinearEnclosure`]).
    Linear { first: usize, end: usize },
}

/// An atom's affine form seen as a function of a set of symbols that all range
/// over one interval (one attack value, or the values of an each-step attacker):
/// `value ∈ c + Σ g_j ε_j ± rest` for every value of the other symbols, kept as
/// the sums of the positive and of the negative coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearEnclosure {
    pub c: f64,
    /// Σ max(g_j, 0), Σ min(g_j, 0) over the set.
    pub gpos: f64,
    pub gneg: f64,
    /// Everything else, including the rounding of the two sums.
    pub rest: f64,
}

impl LinearEnclosure {
    /// Rigorous bounds of the value when every symbol of the set lies in `[e0, e1]` ⊆ [-1, 1].
    ///
    /// Σ g_j ε_j is smallest with ε_j = e0 where g_j > 0, e1 where g_j < 0, and
    /// largest the other way. Each bound is four f64 operations, so it errs by at
    /// most γ_4 S ≤ 5u S with S the sum of the magnitudes involved; 8u S (plus the
    /// smallest normal, for underflow) is subtracted or added. This runs for every
    /// atom, step and candidate t of a threshold search: plain f64, not intervals.
    #[inline]
    pub fn bounds(&self, e0: f64, e1: f64) -> (f64, f64) {
        let (e0, e1) = (e0.max(-1.0), e1.min(1.0));
        let (c, p, n, r) = (self.c, self.gpos, self.gneg, self.rest);
        let lo = c + p * e0 + n * e1 - r;
        let hi = c + p * e1 + n * e0 + r;
        let size = c.abs() + (p - n) * e0.abs().max(e1.abs()) + r;
        let slack = 4.0 * f64::EPSILON * size + f64::MIN_POSITIVE;
        let (lo, hi) = (lo - slack, hi + slack);
        if lo.is_nan() || hi.is_nan() {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (lo, hi)
        }
    }
}

/// What a run records besides the atoms.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions {
    pub record_outputs: bool,
    pub capture: Capture,
}

fn param_value<D: SymDomain>(symbols: &Symbols, pid: ParamId, p: Param) -> D {
    match (p.point(), symbols.param_symbol(pid)) {
        (Some(x), _) => D::constant(x),
        (None, Some(id)) => D::symbol(id, p.lo(), p.hi()),
        (None, None) => anywhere(p.lo(), p.hi()),
    }
}

/// The instance (initial state, profile parameters) of a model whose ranges become symbols.
pub fn instance<D: SymDomain>(m: &Model, symbols: &Symbols) -> Instance<D> {
    let v = |pid: ParamId| param_value::<D>(symbols, pid, m.param(pid));
    Instance {
        leader_x0: v(ParamId::LeaderX0),
        leader_v0: v(ParamId::LeaderV0),
        amplitude: v(ParamId::Amplitude),
        offset: v(ParamId::Offset),
        car_x0: (0..m.cars.len()).map(|i| v(ParamId::CarX0(i))).collect(),
        car_v0: (0..m.cars.len()).map(|i| v(ParamId::CarV0(i))).collect(),
        tolerance: (0..m.detectors.len())
            .map(|d| v(ParamId::Tolerance(d)))
            .collect(),
        tuned: (0..m.caccs.len())
            .map(|i| tuned_law(m, symbols, i))
            .collect(),
    }
}

/// Car `i`'s law with its gains given as ranges as this run's values: each
/// gain its parameter's symbol, its reciprocal a symbol of its own over the
/// rigorous `1 / [lo, hi]` (which holds `fl(1 / k)` too: rounding is
/// monotone). None when the car's gains are all numbers.
fn tuned_law<D: SymDomain>(m: &Model, symbols: &Symbols, i: usize) -> Option<Law<Coef<D>>> {
    let c = &m.caccs[i];
    if c.ranges.is_empty() {
        return None;
    }
    Some(c.law.tuned(|g| {
        let pid = ParamId::Gain(i, g);
        let p = m.param(pid);
        if p.point().is_some() {
            return None;
        }
        Some(Coef::Range {
            k: param_value(symbols, pid, p),
            recip: reciprocal(symbols, pid, p),
        })
    }))
}

/// `1 / k` for every `k` of the range `p` (anywhere when the range holds 0).
fn reciprocal<D: SymDomain>(symbols: &Symbols, pid: ParamId, p: Param) -> D {
    let r = Interval::try_from((p.lo(), p.hi()))
        .map(|k| k.recip())
        .unwrap_or(Interval::ENTIRE);
    match (symbols.recip_symbol(pid), r.is_common_interval()) {
        (Some(id), true) => D::symbol(id, r.inf(), r.sup()),
        _ => D::enclosing(0.0, Interval::ENTIRE),
    }
}

/// Interprets the model over `D`. Every attack must have a point `attack_time` (enumerate first).
pub fn run<D: SymDomain, S: Spec>(
    problem: &Problem<'_, S>,
    opts: RunOptions,
    rounding: Rounding,
    method: Method,
) -> Flowpipe {
    let (m, spec, shapes) = (problem.model, problem.spec, problem.shapes);
    let symbols = Symbols::new(m, rounding);
    let inst = instance::<D>(m, &symbols);
    // Uncertain attack starts are enumerated by the caller (`verify::root_boxes`);
    // without a schedule nothing is known: an empty tube, which decides nothing.
    let Some(schedules) = m
        .attacks
        .iter()
        .map(|a| a.schedule.clone())
        .collect::<Option<Vec<_>>>()
    else {
        return Flowpipe {
            method,
            atoms: Tube::with_atoms(spec.atoms()),
            outputs: Vec::new(),
            outputs_per_step: 0,
            captured: None,
            linear: Vec::new(),
        };
    };
    let values = m
        .attacks
        .iter()
        .enumerate()
        .map(|(j, a)| match &a.value {
            AttackValue::Const(p) => Some(param_value::<D>(&symbols, ParamId::AttackValue(j), *p)),
            _ => None,
        })
        .collect();
    let mut drive = ReachDrive {
        model: m,
        schedules,
        values,
        symbols: &symbols,
        shapes,
    };
    let n_atoms = spec.atoms();
    let mut tube = Tube::with_atoms(n_atoms);
    // Recorded outputs are the ports' (history slots have no column).
    let n_out = m.layout.outputs();
    let mut outputs = Vec::new();
    if opts.record_outputs {
        outputs.reserve((m.steps + 1) * n_out);
    }
    let mut captured: Option<(usize, usize, Affine)> = None;
    let mut linear = Vec::new();
    let mut lowest = f64::INFINITY;
    let mut cur = step::initial(m, &inst, &mut drive);
    let mut next = cur.clone();
    for k in 0..=m.steps {
        let mut row = Vec::with_capacity(n_atoms);
        for a in 0..n_atoms {
            let v = spec.atom_value(m, a, &cur);
            let (lo, hi) = (v.inf(), v.sup());
            row.push((lo, hi));
            let keep = match opts.capture {
                Capture::None => false,
                Capture::At(ca, ck) => (ca, ck) == (a, k),
                Capture::MinLower => lo < lowest,
                Capture::Linear { first, end } => {
                    linear.push(match v.clone().into_affine() {
                        Some(f) => {
                            let set = &f.g[first.min(f.g.len())..end.min(f.g.len())];
                            let gpos: f64 = set.iter().filter(|g| **g > 0.0).sum();
                            let gneg: f64 = set.iter().filter(|g| **g < 0.0).sum();
                            let abs = gpos - gneg;
                            // The sums round: at most (n + 2) u relative each.
                            let slack = (set.len() as f64 + 2.0) * f64::EPSILON * abs;
                            let rest = ((f.radius() - abs).max(0.0) + 3.0 * slack).next_up();
                            LinearEnclosure {
                                c: f.c,
                                gpos,
                                gneg,
                                rest,
                            }
                        }
                        None => LinearEnclosure {
                            c: 0.0,
                            gpos: 0.0,
                            gneg: 0.0,
                            rest: f64::INFINITY,
                        },
                    });
                    false
                }
            };
            if keep {
                lowest = lo;
                captured = v.into_affine().map(|f| (a, k, f));
            }
        }
        tube.push_step(row);
        if opts.record_outputs {
            outputs.extend(cur[..n_out].iter().map(|v| (v.inf(), v.sup())));
        }
        if k < m.steps {
            step::step(m, k, &cur, &mut next, &inst, &mut drive);
            std::mem::swap(&mut cur, &mut next);
            D::after_step(k, &mut cur, &symbols.plan);
        }
    }
    Flowpipe {
        method,
        atoms: tube,
        outputs,
        outputs_per_step: if opts.record_outputs { n_out } else { 0 },
        captured,
        linear,
    }
}
