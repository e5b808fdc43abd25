//! A batch's step compiled from a trace of the one step function: what is
//! the same in every lane computed once, as a scalar, and the rest lane by
//! lane, without the step function's bookkeeping.
//!
//! [`Traced`] is a domain whose values are nodes of a graph: running
//! `step::step` on it records the operations one step makes (the model's
//! structure at that step, its schedules and fallbacks, is decided while it
//! runs, as in every domain). The recorder folds constants (with the f64
//! operations themselves) and shares equal operations on equal operands (the
//! roundings of a message several controllers read). A node is *uniform*
//! when it depends on nothing a lane varies: no varied parameter, no varied
//! attack value, no state that is not uniform at every step. Uniform nodes
//! run as f64, the others as [`Lanes`], a uniform operand splatted.
//!
//! Bit for bit: every node is the same IEEE operation on the same operands
//! as in the lane run of `step::step`, so every lane is its scalar run
//! (`tests/batch.rs` compares every lane against it with the tape and
//! without). What cannot be traced falls back to the step function on
//! [`Lanes`] ([`Tape::compile`] returns none): a branch on a value's bounds
//! (Plexe's engines, detectors: [`Domain::inf`]), a state a step leaves
//! unwritten in some steps only, or more distinct steps than
//! [`MAX_PROGRAMS`] (a ramp's offset differs at every step).
//!
//! A program's lane instructions run as native code where `jit.rs` can
//! compile them (the same bits); [`Tape::step`] interprets them otherwise.

use super::{LaneDrive, Lanes, LANES};
use crate::run::SimDrive;
use crate::simd::F4;
use foldhash::{HashMap, HashMapExt};
use inari::Interval;
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{Channel, Domain, Model, ParamId};
use std::cell::RefCell;
use std::collections::hash_map::Entry;

#[path = "jit.rs"]
mod jit;

/// Distinct steps compiled at most (else the lane step function runs).
pub const MAX_PROGRAMS: usize = 64;

/// Steps traced at a time: their traces are held until told apart.
const TRACED_AT_ONCE: usize = 512;

/// An f64 by its bits (hashable, and -0 is not 0).
type Bits = u64;

/// A value the drive supplies: attack `j`'s value, the leader's shape, a
/// radar's noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Read {
    Attack(u32),
    Shape,
    Noise(u32, Channel),
}

/// An operation of [`Domain`], on operands `I`, constants by their bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Arith<I> {
    Add(I, I),
    Sub(I, I),
    AddConst(I, Bits),
    Scale(I, Bits),
    Axpy(I, Bits, I),
    Lin2(Bits, I, Bits, I),
    Mul(I, I),
    RoundF32(I),
    Clamp(I, Bits, Bits),
    DivConst(I, Bits),
    RecoveredRate(I, I, Bits),
    Min(I, I),
    SelectGt(I, Bits, I, I),
}

impl<I: Copy> Arith<I> {
    /// The operands, in order.
    fn operands(&self) -> ([I; 3], usize) {
        use Arith::*;
        match *self {
            Add(a, b) | Sub(a, b) | Mul(a, b) | Min(a, b) | RecoveredRate(a, b, _) => {
                ([a, b, b], 2)
            }
            Axpy(a, _, b) | Lin2(_, a, _, b) => ([a, b, b], 2),
            AddConst(a, _) | Scale(a, _) | RoundF32(a) | Clamp(a, ..) | DivConst(a, _) => {
                ([a, a, a], 1)
            }
            SelectGt(a, _, b, c) => ([a, b, c], 3),
        }
    }

    /// The same operation on operands `f(i)`.
    fn map<J>(&self, f: impl Fn(I) -> J) -> Arith<J> {
        use Arith::*;
        match *self {
            Add(a, b) => Add(f(a), f(b)),
            Sub(a, b) => Sub(f(a), f(b)),
            AddConst(a, c) => AddConst(f(a), c),
            Scale(a, c) => Scale(f(a), c),
            Axpy(s, a, x) => Axpy(f(s), a, f(x)),
            Lin2(a, x, b, y) => Lin2(a, f(x), b, f(y)),
            Mul(a, b) => Mul(f(a), f(b)),
            RoundF32(a) => RoundF32(f(a)),
            Clamp(a, lo, hi) => Clamp(f(a), lo, hi),
            DivConst(a, c) => DivConst(f(a), c),
            RecoveredRate(n, o, h) => RecoveredRate(f(n), f(o), h),
            Min(a, b) => Min(f(a), f(b)),
            SelectGt(x, t, a, b) => SelectGt(f(x), t, f(a), f(b)),
        }
    }
}

impl Arith<u32> {
    /// The operation as `ap` runs it: the [`Domain`] method the step
    /// function called, on the values of its operands.
    #[inline(always)]
    fn eval<A: Apply>(&self, ap: &mut A) {
        use Arith::*;
        let f = f64::from_bits;
        match *self {
            Add(a, b) => ap.apply([a, b, b], |[x, y, _]| x.add(&y)),
            Sub(a, b) => ap.apply([a, b, b], |[x, y, _]| x.sub(&y)),
            AddConst(a, c) => ap.apply([a; 3], |[x, ..]| x.add_const(f(c))),
            Scale(a, c) => ap.apply([a; 3], |[x, ..]| x.scale(f(c))),
            Axpy(s, a, x) => ap.apply([s, x, x], |[s, x, _]| s.axpy(f(a), &x)),
            Lin2(a, x, b, y) => ap.apply([x, y, y], |[x, y, _]| A::D::lin2(f(a), &x, f(b), &y)),
            Mul(a, b) => ap.apply([a, b, b], |[x, y, _]| x.mul(&y)),
            RoundF32(a) => ap.apply([a; 3], |[x, ..]| x.round_f32()),
            Clamp(a, lo, hi) => ap.apply([a; 3], |[x, ..]| x.clamp(f(lo), f(hi))),
            DivConst(a, c) => ap.apply([a; 3], |[x, ..]| x.div_const(f(c))),
            // The rate operand is for sound domains; f64 and lanes divide.
            RecoveredRate(n, o, h) => ap.apply([n, o, o], |[n, o, _]| {
                A::D::recovered_rate(&n, &o, f(h), &n)
            }),
            Min(a, b) => ap.apply([a, b, b], |[x, y, _]| x.min(&y)),
            SelectGt(x, t, a, b) => ap.apply([x, a, b], |[x, a, b]| x.select_gt(f(t), a, b)),
        }
    }
}

/// Where an operation's operands are read and its result written.
trait Apply {
    type D: Domain;
    fn apply(&mut self, operands: [u32; 3], op: impl Fn([Self::D; 3]) -> Self::D);
}

/// Scalar operands at their indices; the result kept.
struct OnScalars<'a> {
    v: &'a [f64],
    out: f64,
}

impl Apply for OnScalars<'_> {
    type D = f64;
    #[inline(always)]
    fn apply(&mut self, operands: [u32; 3], op: impl Fn([f64; 3]) -> f64) {
        let at = |k: usize| self.v[operands[k] as usize];
        // Written out, not `array::map` (not always inlined).
        self.out = op([at(0), at(1), at(2)]);
    }
}

/// Lane operands at their slots, four lanes at a time; the result stored
/// in slot `d` (after its operands are read: it may be one of them).
struct OnLanes<'a> {
    v: &'a mut [Lanes],
    d: usize,
}

impl Apply for OnLanes<'_> {
    type D = F4;
    #[inline(always)]
    fn apply(&mut self, operands: [u32; 3], op: impl Fn([F4; 3]) -> F4) {
        // Checked once, so that the loop's indexing needs no checks.
        let n = self.v.len();
        assert!(self.d < n && operands.iter().all(|&i| (i as usize) < n));
        for c in 0..LANES / 4 {
            let at = |k: usize| self.v[operands[k] as usize].reg(c);
            let r = op([at(0), at(1), at(2)]);
            self.v[self.d].set_reg(c, r);
        }
    }
}

/// Where a traced value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Node {
    Const(Bits),
    /// The state's slot at the step's start.
    State(u32),
    /// The next state's slot before the step writes it (what the lane run's
    /// other buffer holds): never to be read.
    Stale(u32),
    /// The instance's value number `p` ([`instance_values`]).
    Param(u32),
    /// A drive's value at the traced step plus an offset.
    Drive(Read, i32),
    Op(Arith<u32>),
}

/// The graph of one traced step, in the order the operations ran.
#[derive(Default)]
struct Recorder {
    /// A trace is being recorded.
    on: bool,
    nodes: Vec<Node>,
    /// Something asked for a value's bounds: a branch the trace cannot record.
    opaque: bool,
}

thread_local! {
    /// One per thread, its capacity kept from trace to trace.
    static RECORDER: RefCell<Recorder> = RefCell::new(Recorder::default());
}

impl Recorder {
    /// `n`, folded when its operands are constants (equal operations are
    /// shared later, in the distinct steps only: [`Trace::shared`]).
    fn push(&mut self, n: Node) -> Traced {
        match self.fold(n) {
            Ok(n) => {
                self.nodes.push(n);
                Traced(self.nodes.len() as u32 - 1)
            }
            Err(same) => same,
        }
    }

    fn constant(&self, i: u32) -> Option<f64> {
        match self.nodes[i as usize] {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// An operation on constants is the constant f64 computes; a selection
    /// on a constant is the operand it selects (`Err`: that value).
    fn fold(&self, n: Node) -> Result<Node, Traced> {
        let Node::Op(op) = n else { return Ok(n) };
        if let Arith::SelectGt(x, t, a, b) = op {
            if let Some(x) = self.constant(x) {
                return Err(Traced(if x > f64::from_bits(t) { a } else { b }));
            }
        }
        let (ops, count) = op.operands();
        let mut v = [0.0; 3];
        for k in 0..count {
            match self.constant(ops[k]) {
                Some(c) => v[k] = c,
                None => return Ok(n),
            }
        }
        // The operands renumbered as their places in `v`.
        let at = |i: u32| ops[..count].iter().position(|&o| o == i).unwrap_or(0) as u32;
        let mut ap = OnScalars { v: &v, out: 0.0 };
        op.map(at).eval(&mut ap);
        Ok(Node::Const(ap.out.to_bits()))
    }
}

/// A value of the traced step: the node that computes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Traced(u32);

fn record(n: Node) -> Traced {
    RECORDER.with(|r| {
        let mut r = r.borrow_mut();
        assert!(r.on, "a traced value outside a trace");
        r.push(n)
    })
}

fn op(a: Arith<Traced>) -> Traced {
    record(Node::Op(a.map(|t| t.0)))
}

/// Each method records the operation `Domain for Lanes` would run (which is
/// `Domain for f64`'s in every lane).
impl Domain for Traced {
    fn constant(c: f64) -> Self {
        record(Node::Const(c.to_bits()))
    }
    fn enclosing(sim: f64, _exact: Interval) -> Self {
        Self::constant(sim)
    }
    fn add(&self, rhs: &Self) -> Self {
        op(Arith::Add(*self, *rhs))
    }
    fn sub(&self, rhs: &Self) -> Self {
        op(Arith::Sub(*self, *rhs))
    }
    fn add_const(self, c: f64) -> Self {
        op(Arith::AddConst(self, c.to_bits()))
    }
    fn scale(self, c: f64) -> Self {
        op(Arith::Scale(self, c.to_bits()))
    }
    fn axpy(self, a: f64, x: &Self) -> Self {
        op(Arith::Axpy(self, a.to_bits(), *x))
    }
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        op(Arith::Lin2(a.to_bits(), *x, b.to_bits(), *y))
    }
    fn mul(&self, rhs: &Self) -> Self {
        op(Arith::Mul(*self, *rhs))
    }
    fn round_f32(self) -> Self {
        op(Arith::RoundF32(self))
    }
    fn clamp(self, lo: f64, hi: f64) -> Self {
        op(Arith::Clamp(self, lo.to_bits(), hi.to_bits()))
    }
    fn div_const(self, c: f64) -> Self {
        op(Arith::DivConst(self, c.to_bits()))
    }
    fn recovered_rate(new: &Self, old: &Self, h: f64, _rate: &Self) -> Self {
        op(Arith::RecoveredRate(*new, *old, h.to_bits()))
    }
    fn min(&self, rhs: &Self) -> Self {
        op(Arith::Min(*self, *rhs))
    }
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        op(Arith::SelectGt(*self, threshold.to_bits(), then, otherwise))
    }
    fn on_stealthy_run(msg: &Self, _residual: &Self, _kept: &Self) -> Self {
        *msg
    }
    fn inf(&self) -> f64 {
        self.opaque()
    }
    fn sup(&self) -> f64 {
        self.opaque()
    }
}

impl Traced {
    /// A value's bounds are not known while tracing: the trace is void.
    fn opaque(&self) -> f64 {
        RECORDER.with(|r| r.borrow_mut().opaque = true);
        f64::NAN
    }
}

/// The drive of a traced step: schedules as the model's, values as nodes.
struct TraceDrive<'a> {
    sim: &'a SimDrive<'a>,
    /// The step traced: drive values are read relative to it.
    k: usize,
}

impl TraceDrive<'_> {
    fn read(&self, r: Read, k: usize) -> Traced {
        record(Node::Drive(r, k as i32 - self.k as i32))
    }
}

impl Drive<Traced> for TraceDrive<'_> {
    fn active(&self, j: usize, k: usize) -> bool {
        Drive::<f64>::active(self.sim, j, k)
    }
    fn attack_value(&mut self, j: usize, k: usize) -> Traced {
        self.read(Read::Attack(j as u32), k)
    }
    fn shape(&mut self, k: usize) -> Traced {
        self.read(Read::Shape, k)
    }
    fn radar_noise(&mut self, car: usize, c: Channel, k: usize) -> Traced {
        self.read(Read::Noise(car as u32, c), k)
    }
}

/// The instance's values, numbered as [`Node::Param`] numbers them.
pub(super) fn instance_values<D>(i: &Instance<D>) -> Vec<&D> {
    let mut v = vec![&i.leader_x0, &i.leader_v0, &i.amplitude, &i.offset];
    v.extend(&i.car_x0);
    v.extend(&i.car_v0);
    v.extend(&i.tolerance);
    v
}

/// The number [`instance_values`] gives parameter `id`, if an instance holds it.
fn param_number(m: &Model, id: ParamId) -> Option<usize> {
    let n = m.cars.len();
    match id {
        ParamId::LeaderX0 => Some(0),
        ParamId::LeaderV0 => Some(1),
        ParamId::Amplitude => Some(2),
        ParamId::Offset => Some(3),
        ParamId::CarX0(c) => Some(4 + c),
        ParamId::CarV0(c) => Some(4 + n + c),
        _ => None,
    }
}

/// The instance with each value a [`Node::Param`], numbered as
/// [`instance_values`] lists them.
fn traced_instance(i: &Instance<f64>) -> Instance<Traced> {
    let p = |n: usize| record(Node::Param(n as u32));
    let (n, d) = (i.car_x0.len(), i.tolerance.len());
    Instance {
        leader_x0: p(0),
        leader_v0: p(1),
        amplitude: p(2),
        offset: p(3),
        car_x0: (0..n).map(|c| p(4 + c)).collect(),
        car_v0: (0..n).map(|c| p(4 + n + c)).collect(),
        tolerance: (0..d).map(|t| p(4 + 2 * n + t)).collect(),
        tuned: Vec::new(),
    }
}

/// One traced step (or the initial outputs): its graph and the node of each
/// slot of the state it leaves.
#[derive(PartialEq, Eq, Hash)]
struct Trace {
    nodes: Vec<Node>,
    out: Vec<u32>,
}

/// Runs `f` on a fresh recorder: the trace, or none when it is void.
fn trace(f: impl FnOnce() -> Vec<Traced>) -> Option<Trace> {
    RECORDER.with(|r| {
        let mut r = r.borrow_mut();
        assert!(!r.on, "a trace within a trace");
        r.nodes.clear();
        r.opaque = false;
        r.on = true;
    });
    let out = f();
    RECORDER.with(|r| {
        let mut r = r.borrow_mut();
        r.on = false;
        (!r.opaque).then(|| Trace {
            nodes: r.nodes.clone(),
            out: out.iter().map(|t| t.0).collect(),
        })
    })
}

fn trace_step(m: &Model, k: usize, inst: &Instance<f64>, sim: &SimDrive) -> Option<Trace> {
    trace(|| {
        let inst = traced_instance(inst);
        let len = m.layout.len() as u32;
        let cur: Vec<Traced> = (0..len).map(|i| record(Node::State(i))).collect();
        let mut next: Vec<Traced> = (0..len).map(|i| record(Node::Stale(i))).collect();
        step::step(m, k, &cur, &mut next, &inst, &mut TraceDrive { sim, k });
        next
    })
}

fn trace_initial(m: &Model, inst: &Instance<f64>, sim: &SimDrive) -> Option<Trace> {
    trace(|| step::initial(m, &traced_instance(inst), &mut TraceDrive { sim, k: 0 }))
}

/// What lanes vary in: instance values and attack values.
struct Varied {
    params: Vec<bool>,
    attacks: Vec<bool>,
}

impl Trace {
    /// Which nodes are the same in every lane, given the state slots that are.
    fn uniform(&self, varied: &Varied, state: &[bool]) -> Vec<bool> {
        let mut u = Vec::with_capacity(self.nodes.len());
        for n in &self.nodes {
            let same = match *n {
                Node::Const(_) => true,
                Node::State(i) | Node::Stale(i) => state[i as usize],
                Node::Param(p) => !varied.params[p as usize],
                Node::Drive(Read::Attack(j), _) => !varied.attacks[j as usize],
                Node::Drive(..) => true,
                Node::Op(a) => {
                    let (ops, count) = a.operands();
                    ops[..count].iter().all(|&i| u[i as usize])
                }
            };
            u.push(same);
        }
        u
    }

    /// The same graph with equal operations on equal operands one node
    /// (the roundings of a message several controllers read).
    fn shared(&self) -> Trace {
        let mut index: HashMap<Node, u32> = HashMap::with_capacity(self.nodes.len());
        let mut nodes = Vec::with_capacity(self.nodes.len());
        let mut to = Vec::with_capacity(self.nodes.len());
        for n in &self.nodes {
            let n = match *n {
                Node::Op(a) => Node::Op(a.map(|o| to[o as usize])),
                other => other,
            };
            let id = *index.entry(n).or_insert_with(|| {
                nodes.push(n);
                nodes.len() as u32 - 1
            });
            to.push(id);
        }
        Trace {
            nodes,
            out: self.out.iter().map(|&o| to[o as usize]).collect(),
        }
    }

    /// Whether slot `i` keeps its value through the step (not written, or
    /// written with itself).
    fn keeps(&self, i: usize) -> bool {
        matches!(self.nodes[self.out[i] as usize], Node::State(s) | Node::Stale(s) if s as usize == i)
    }

    /// Whether the step leaves slot `i` unwritten.
    fn leaves(&self, i: usize) -> bool {
        matches!(self.nodes[self.out[i] as usize], Node::Stale(s) if s as usize == i)
    }
}

/// An instruction on f64: it writes the node's own slot.
#[derive(Clone, Copy, Debug)]
enum Scalar {
    Const(f64),
    State(u32),
    Param(u32),
    Drive(Read, i32),
    Op(Arith<u32>),
}

/// An instruction on lanes, into slot `.0` (the state's slots first, then
/// temporaries).
#[derive(Clone, Copy, Debug)]
enum Lane {
    Splat(u32),
    Param(u32),
    Drive(Read, i32),
    Copy(u32),
    Op(Arith<u32>),
}

/// A slot of the next state.
#[derive(Clone, Copy, Debug)]
enum Out {
    Keep,
    Lane(u32),
    Scalar(u32),
}

/// One distinct step, compiled.
struct Program {
    scalar: Vec<(u32, Scalar)>,
    /// The uniform values the lanes read ([`Lane::Splat`], [`Out::Scalar`]
    /// number them in this list).
    needs: Vec<u32>,
    lanes: Vec<(u32, Lane)>,
    out: Vec<Out>,
    /// `lanes` and `out` as native code, where it can be compiled.
    jit: Option<jit::Code>,
}

/// The compiled steps of a batch from step `from` on.
pub(super) struct Tape {
    from: usize,
    programs: Vec<Program>,
    /// The program of each step from `from`.
    at: Vec<u16>,
    /// Per step from `from`, the uniform values its program's lanes read
    /// ([`Program::needs`]): the same in every batch, computed once.
    rows: Vec<Box<[f64]>>,
    slots: usize,
    /// Per car, whether what the metrics observe of it is the same in every
    /// lane at every compiled step ([`observed_uniform`]).
    uniform_cars: Vec<bool>,
    /// The drive values a compiled program reads at most, kept after the
    /// slots ([`jit::Code::drives`]).
    drives: usize,
}

/// Where batches start: the state at the first compiled step and the
/// instance and drive of the model's own values (where they are uniform,
/// every batch has those).
pub(super) struct Start<'a> {
    pub state: &'a [Lanes],
    pub params: &'a [Lanes],
    pub drive: &'a LaneDrive<'a, LANES>,
}

impl Tape {
    /// The steps `from..m.steps` of runs of `m` that vary in `ids`, or none
    /// when they cannot be traced.
    pub(super) fn compile(
        m: &Model,
        ids: &[ParamId],
        inst: &Instance<f64>,
        from: usize,
        start: Start,
    ) -> Option<Tape> {
        let sim = start.drive.sim;
        use rayon::prelude::*;
        let mut distinct: HashMap<Trace, u16> = HashMap::new();
        let mut at = Vec::with_capacity(m.steps.saturating_sub(from));
        // The steps traced in parallel (each thread its recorder), a chunk
        // at a time (the distinct ones kept), then told apart in order.
        for chunk in (from..m.steps).step_by(TRACED_AT_ONCE) {
            let ks = chunk..(chunk + TRACED_AT_ONCE).min(m.steps);
            let steps: Vec<Trace> = ks
                .into_par_iter()
                .map(|k| trace_step(m, k, inst, sim))
                .collect::<Option<_>>()?;
            for t in steps {
                let n = distinct.len() as u16;
                match distinct.entry(t) {
                    Entry::Occupied(e) => at.push(*e.get()),
                    Entry::Vacant(_) if n as usize == MAX_PROGRAMS => return None,
                    Entry::Vacant(e) => at.push(*e.insert(n)),
                }
            }
        }
        // In the order their numbers say.
        let mut numbered: Vec<(u16, Trace)> = distinct.into_iter().map(|(t, p)| (p, t)).collect();
        numbered.sort_unstable_by_key(|(p, _)| *p);
        let traces: Vec<Trace> = numbered.iter().map(|(_, t)| t.shared()).collect();
        let varied = varied(m, ids);
        let state = uniform_states(&traces, &trace_initial(m, inst, sim)?, &varied)?;
        let uniform_cars = observed_uniform(m, &varied, &state)?;
        let len = m.layout.len();
        let programs = traces
            .iter()
            .map(|t| compile(t, &t.uniform(&varied, &state), len))
            .collect::<Option<Vec<_>>>()?;
        let rows = uniform_rows(&programs, &at, from, &start);
        let slots = programs
            .iter()
            .flat_map(|p| p.lanes.iter().map(|l| l.0 as usize + 1))
            .max()
            .unwrap_or(0)
            .max(len);
        let drives = programs
            .iter()
            .flat_map(|p| p.jit.as_ref().map(|j| j.drives().len()));
        Some(Tape {
            from,
            drives: drives.max().unwrap_or(0),
            programs,
            at,
            rows,
            slots,
            uniform_cars,
        })
    }

    /// Per car, whether its gap, spacing and headway are the same in every
    /// lane of every batch at every compiled step.
    pub(super) fn uniform_cars(&self) -> &[bool] {
        &self.uniform_cars
    }

    /// How many distinct steps it compiled.
    pub(super) fn programs(&self) -> usize {
        self.programs.len()
    }

    /// The buffer of a batch: `state` first, then temporaries, then the
    /// drive values compiled code reads.
    pub(super) fn buffer(&self, state: Vec<Lanes>) -> Vec<Lanes> {
        let mut lanes = state;
        lanes.resize(self.slots + self.drives, Lanes::splat(0.0));
        lanes
    }

    /// Step `k` (at least `from`): the state in `lanes[..len]` becomes the next.
    #[inline(never)]
    pub(super) fn step(
        &self,
        k: usize,
        lanes: &mut [Lanes],
        params: &[Lanes],
        drive: &LaneDrive<LANES>,
    ) {
        let p = &self.programs[self.at[k - self.from] as usize];
        let row = &self.rows[k - self.from];
        if let Some(code) = &p.jit {
            let (lanes, drives) = lanes.split_at_mut(self.slots);
            for (v, &(r, o)) in drives.iter_mut().zip(code.drives()) {
                *v = drive.read(r, offset(k, o));
            }
            return code.run(lanes, row, params, drives);
        }
        for &(d, ins) in &p.lanes {
            let d = d as usize;
            lanes[d] = match ins {
                Lane::Splat(s) => {
                    lanes[d].fill(row[s as usize]);
                    continue;
                }
                Lane::Param(i) => params[i as usize],
                Lane::Drive(r, o) => drive.read(r, offset(k, o)),
                Lane::Copy(s) => lanes[s as usize],
                Lane::Op(a) => {
                    a.eval(&mut OnLanes { v: lanes, d });
                    continue;
                }
            };
        }
        for (i, o) in p.out.iter().enumerate() {
            match *o {
                Out::Keep => {}
                Out::Lane(s) => lanes[i] = lanes[s as usize],
                Out::Scalar(s) => lanes[i].fill(row[s as usize]),
            }
        }
    }
}

/// Step `k` moved by `o`.
fn offset(k: usize, o: i32) -> usize {
    (k as i64 + o as i64) as usize
}

/// The uniform values each step's lanes read ([`Tape::rows`]): the
/// programs' scalar instructions run once, in f64, from `start` (lane 0:
/// the same in every lane where uniform).
fn uniform_rows(programs: &[Program], at: &[u16], from: usize, start: &Start) -> Vec<Box<[f64]>> {
    let mut state: Vec<f64> = start.state.iter().map(|l| l.0[0]).collect();
    let most = programs
        .iter()
        .flat_map(|p| p.scalar.iter().map(|s| s.0 as usize + 1));
    let mut v = vec![0.0; most.max().unwrap_or(0)];
    let mut rows = Vec::with_capacity(at.len());
    for (j, &p) in at.iter().enumerate() {
        let (p, k) = (&programs[p as usize], from + j);
        for &(d, ins) in &p.scalar {
            v[d as usize] = match ins {
                Scalar::Const(c) => c,
                Scalar::State(i) => state[i as usize],
                Scalar::Param(i) => start.params[i as usize].0[0],
                Scalar::Drive(r, o) => start.drive.read(r, offset(k, o)).0[0],
                Scalar::Op(a) => {
                    let mut ap = OnScalars { v: &v, out: 0.0 };
                    a.eval(&mut ap);
                    ap.out
                }
            };
        }
        let row: Box<[f64]> = p.needs.iter().map(|&n| v[n as usize]).collect();
        for (i, o) in p.out.iter().enumerate() {
            if let Out::Scalar(s) = o {
                state[i] = row[*s as usize];
            }
        }
        rows.push(row);
    }
    rows
}

impl LaneDrive<'_, LANES> {
    /// The drive's value `r` at step `k`, as the lane run reads it.
    #[inline(always)]
    fn read(&self, r: Read, k: usize) -> Lanes {
        match r {
            Read::Attack(j) => self.value(j as usize, k),
            Read::Shape => self.shape_at(k),
            Read::Noise(car, c) => self.noise(car as usize, c, k),
        }
    }
}

fn varied(m: &Model, ids: &[ParamId]) -> Varied {
    let mut v = Varied {
        params: vec![false; 4 + 2 * m.cars.len() + m.detectors.len()],
        attacks: vec![false; m.attacks.len()],
    };
    for &id in ids {
        match id {
            ParamId::AttackValue(j) => v.attacks[j] = true,
            id => {
                if let Some(p) = param_number(m, id) {
                    v.params[p] = true;
                }
            }
        }
    }
    v
}

/// The state slots the same in every lane at every step: those the initial
/// outputs make so, less those some step makes vary (to a fixed point).
/// None when a step reads a slot it has not written (the lane run's other
/// buffer), or leaves a slot unwritten that another step writes.
fn uniform_states(traces: &[Trace], initial: &Trace, varied: &Varied) -> Option<Vec<bool>> {
    let len = initial.out.len();
    for i in 0..len {
        let kept = traces.iter().filter(|t| t.leaves(i)).count();
        if kept != 0 && kept != traces.len() {
            return None;
        }
    }
    let u0 = initial.uniform(varied, &vec![false; len]);
    let mut state: Vec<bool> = initial.out.iter().map(|&n| u0[n as usize]).collect();
    loop {
        let mut changed = false;
        for t in traces {
            let u = t.uniform(varied, &state);
            for i in 0..len {
                if state[i] && !u[t.out[i] as usize] {
                    state[i] = false;
                    changed = true;
                }
            }
        }
        if !changed {
            return Some(state);
        }
    }
}

/// Per car, whether the metrics' observations of it (`step::gap`,
/// `step::spacing`, `step::headway`, traced on the state) read only the
/// state slots `state` says are uniform.
fn observed_uniform(m: &Model, varied: &Varied, state: &[bool]) -> Option<Vec<bool>> {
    let cars = m.cars.len();
    let t = trace(|| {
        let len = m.layout.len() as u32;
        let o: Vec<Traced> = (0..len).map(|i| record(Node::State(i))).collect();
        (0..cars)
            .flat_map(|i| {
                [
                    step::gap(m, &o, i),
                    step::spacing(m, &o, i),
                    step::headway(m, &o, i),
                ]
            })
            .collect()
    })?;
    let u = t.uniform(varied, state);
    let same = |i: usize| t.out[3 * i..3 * i + 3].iter().all(|&n| u[n as usize]);
    Some((0..cars).map(same).collect())
}

/// The program of trace `t` whose nodes `uniform` are the same in every lane.
fn compile(t: &Trace, uniform: &[bool], len: usize) -> Option<Program> {
    let live = live(t);
    let nodes = t.nodes.len() as u32;
    let mut scalar = Vec::new();
    // Lane instructions on virtual registers: a node's id; `nodes + n` for
    // the splat of uniform node n; `2 nodes + i` for a copy of a state
    // slot that output slot i takes.
    let mut virt: Vec<(u32, Lane)> = Vec::new();
    let mut splatted = vec![false; t.nodes.len()];
    for (n, node) in t.nodes.iter().enumerate() {
        if !live[n] {
            continue;
        }
        if uniform[n] {
            scalar.push((n as u32, scalar_of(*node)?));
            continue;
        }
        let ins = match *node {
            Node::State(_) => continue,
            Node::Stale(_) | Node::Const(_) => return None,
            Node::Param(p) => Lane::Param(p),
            Node::Drive(r, o) => Lane::Drive(r, o),
            Node::Op(a) => {
                let (ops, count) = a.operands();
                for &o in &ops[..count] {
                    if uniform[o as usize] && !splatted[o as usize] {
                        splatted[o as usize] = true;
                        virt.push((nodes + o, Lane::Splat(o)));
                    }
                }
                Lane::Op(a.map(|o| if uniform[o as usize] { nodes + o } else { o }))
            }
        };
        virt.push((n as u32, ins));
    }
    let mut out = Vec::with_capacity(len);
    for i in 0..len {
        let n = t.out[i];
        out.push(match t.nodes[n as usize] {
            _ if t.keeps(i) => Out::Keep,
            Node::Stale(_) => return None,
            _ if uniform[n as usize] => Out::Scalar(n),
            Node::State(_) => {
                // Read before the outputs overwrite it.
                let v = 2 * nodes + i as u32;
                virt.push((v, Lane::Copy(n)));
                Out::Lane(v)
            }
            _ => Out::Lane(n),
        });
    }
    let state = |v: u32| match t.nodes.get(v as usize) {
        Some(Node::State(s)) => Some(*s),
        _ => None,
    };
    let virt = outputs_last(virt, &out);
    let (mut lanes, mut out) = allocate(virt, out, len, state);
    let mut needs = Vec::new();
    let mut need = |n: &mut u32| {
        let i = needs.iter().position(|x| x == n).unwrap_or_else(|| {
            needs.push(*n);
            needs.len() - 1
        });
        *n = i as u32;
    };
    for (_, ins) in &mut lanes {
        if let Lane::Splat(n) = ins {
            need(n);
        }
    }
    for o in &mut out {
        if let Out::Scalar(n) = o {
            need(n);
        }
    }
    Some(Program {
        scalar,
        needs,
        jit: jit::Code::compile(&lanes, &out),
        lanes,
        out,
    })
}

/// `virt` with the instructions that compute the next state moved after
/// the others, as far as their readers allow: the old state is then read
/// before they run, and they can write their slot in place ([`in_place`]).
fn outputs_last(virt: Vec<(u32, Lane)>, out: &[Out]) -> Vec<(u32, Lane)> {
    let outputs: Vec<u32> = out
        .iter()
        .filter_map(|o| match o {
            Out::Lane(v) => Some(*v),
            _ => None,
        })
        .collect();
    let mut order = Vec::with_capacity(virt.len());
    let mut deferred: HashMap<u32, (u32, Lane)> = HashMap::new();
    // Emits `v` if deferred, after the deferred values it reads.
    fn flush(v: u32, deferred: &mut HashMap<u32, (u32, Lane)>, order: &mut Vec<(u32, Lane)>) {
        if let Some(ins) = deferred.remove(&v) {
            let (r, count) = reads(&ins.1);
            for &x in &r[..count] {
                flush(x, deferred, order);
            }
            order.push(ins);
        }
    }
    let mut later = Vec::new();
    for (v, ins) in virt {
        let (r, count) = reads(&ins);
        for &x in &r[..count] {
            flush(x, &mut deferred, &mut order);
        }
        if outputs.contains(&v) {
            deferred.insert(v, (v, ins));
            later.push(v);
        } else {
            order.push((v, ins));
        }
    }
    for v in later {
        flush(v, &mut deferred, &mut order);
    }
    order
}

fn scalar_of(n: Node) -> Option<Scalar> {
    Some(match n {
        Node::Const(b) => Scalar::Const(f64::from_bits(b)),
        Node::State(i) => Scalar::State(i),
        Node::Param(p) => Scalar::Param(p),
        Node::Drive(r, o) => Scalar::Drive(r, o),
        Node::Op(a) => Scalar::Op(a),
        Node::Stale(_) => return None,
    })
}

/// The nodes the next state depends on.
fn live(t: &Trace) -> Vec<bool> {
    let mut live = vec![false; t.nodes.len()];
    for &n in &t.out {
        live[n as usize] = true;
    }
    for n in (0..t.nodes.len()).rev() {
        if let (true, Node::Op(a)) = (live[n], t.nodes[n]) {
            let (ops, count) = a.operands();
            for &o in &ops[..count] {
                live[o as usize] = true;
            }
        }
    }
    live
}

/// The registers lane instruction `ins` reads.
fn reads(ins: &Lane) -> ([u32; 3], usize) {
    match ins {
        Lane::Op(a) => a.operands(),
        Lane::Copy(s) => ([*s; 3], 1),
        _ => ([0; 3], 0),
    }
}

/// Slots for the virtual registers: a state node is its slot (`state`);
/// every other value a temporary after the state's, reused once its last
/// reader ran (an instruction may write a slot it reads: it reads first).
fn allocate(
    virt: Vec<(u32, Lane)>,
    out: Vec<Out>,
    len: usize,
    state: impl Fn(u32) -> Option<u32>,
) -> (Vec<(u32, Lane)>, Vec<Out>) {
    let mut last: HashMap<u32, usize> = HashMap::new();
    for (i, (_, ins)) in virt.iter().enumerate() {
        let (r, count) = reads(ins);
        for &v in &r[..count] {
            last.insert(v, i);
        }
    }
    for o in &out {
        if let Out::Lane(v) = o {
            last.insert(*v, usize::MAX);
        }
    }
    let placed = in_place(&virt, &out, &last, &state);
    let mut slot: HashMap<u32, u32> = HashMap::new();
    let mut free: Vec<u32> = Vec::new();
    let mut fresh = len as u32;
    let mut lanes = Vec::with_capacity(virt.len());
    for (i, (v, ins)) in virt.into_iter().enumerate() {
        let phys = |x: u32| state(x).unwrap_or_else(|| slot[&x]);
        let mapped = match ins {
            Lane::Op(a) => Lane::Op(a.map(phys)),
            Lane::Copy(s) => Lane::Copy(phys(s)),
            other => other,
        };
        // Operands read for the last time free their slots (not the state's).
        let (r, count) = reads(&ins);
        for &x in &r[..count] {
            if state(x).is_none() && last.get(&x) == Some(&i) {
                free.extend(slot.remove(&x));
            }
        }
        let d = match placed.get(&v) {
            Some(&s) => s,
            None => free.pop().unwrap_or_else(|| {
                fresh += 1;
                fresh - 1
            }),
        };
        slot.insert(v, d);
        lanes.push((d, mapped));
    }
    let out = out
        .into_iter()
        .enumerate()
        .map(|(i, o)| match o {
            Out::Lane(v) if placed.get(&v) == Some(&(i as u32)) => Out::Keep,
            Out::Lane(v) => Out::Lane(state(v).unwrap_or_else(|| slot[&v])),
            o => o,
        })
        .collect();
    (lanes, out)
}

/// The outputs computed straight into their state slot: where nothing
/// reads the slot's old value after the instruction that computes them
/// (each value into one slot at most).
fn in_place(
    virt: &[(u32, Lane)],
    out: &[Out],
    last: &HashMap<u32, usize>,
    state: &impl Fn(u32) -> Option<u32>,
) -> HashMap<u32, u32> {
    let def: HashMap<u32, usize> = virt.iter().enumerate().map(|(i, (v, _))| (*v, i)).collect();
    // The state node of each slot (read by lane instructions by that id).
    let node_of =
        |slot: u32| -> Option<u32> { last.keys().copied().find(|&v| state(v) == Some(slot)) };
    let mut placed = HashMap::new();
    for (i, o) in out.iter().enumerate() {
        let Out::Lane(v) = *o else { continue };
        let (Some(&at), None) = (def.get(&v), placed.get(&v)) else {
            continue;
        };
        let old_read_last = node_of(i as u32).and_then(|n| last.get(&n)).copied();
        if old_read_last.is_none_or(|r| r <= at) {
            placed.insert(v, i as u32);
        }
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records `f` on a fresh recorder: its nodes and whether it is void.
    fn recorded(f: impl FnOnce() -> Vec<Traced>) -> Option<Trace> {
        trace(f)
    }

    fn c(x: f64) -> Traced {
        Traced::constant(x)
    }

    #[test]
    fn constants_fold_with_the_f64_operations() {
        let t = recorded(|| {
            let s = c(0.1).add(&c(0.2));
            let r = c(1e300).axpy(10.0, &c(1e300)).round_f32();
            vec![s, r]
        })
        .unwrap();
        assert_eq!(
            t.nodes[t.out[0] as usize],
            Node::Const((0.1f64 + 0.2).to_bits())
        );
        assert_eq!(
            t.nodes[t.out[1] as usize],
            Node::Const(f64::INFINITY.to_bits())
        );
        assert!(t.nodes.iter().all(|n| matches!(n, Node::Const(_))));
    }

    /// A selection on a constant is the operand f64's `>` picks: at the
    /// threshold, the other one.
    #[test]
    fn a_selection_on_a_constant_picks_as_f64_does() {
        let t = recorded(|| {
            let (a, b) = (record(Node::State(0)), record(Node::State(1)));
            vec![
                c(0.5).select_gt(0.5, a, b),
                c(0.6).select_gt(0.5, a, b),
                c(f64::NAN).select_gt(0.5, a, b),
            ]
        })
        .unwrap();
        let at = |i: usize| t.nodes[t.out[i] as usize];
        assert_eq!(
            (at(0), at(1), at(2)),
            (Node::State(1), Node::State(0), Node::State(1))
        );
    }

    /// An operation recorded twice on the same operands is one node; with
    /// another constant (-0 is not 0) it is another.
    #[test]
    fn equal_operations_are_one_node() {
        let t = recorded(|| {
            let x = record(Node::State(0));
            vec![
                x.round_f32(),
                x.round_f32(),
                x.add_const(0.0),
                x.add_const(-0.0),
            ]
        })
        .unwrap()
        .shared();
        assert_eq!(t.out[0], t.out[1]);
        assert_ne!(t.out[2], t.out[3]);
        assert_eq!(t.nodes.len(), 4);
    }

    /// Asking for a value's bounds (a branch on it) voids the trace.
    #[test]
    fn a_branch_on_bounds_voids_the_trace() {
        assert!(recorded(|| {
            let x = record(Node::State(0));
            let _ = x.inf();
            vec![x]
        })
        .is_none());
        assert!(recorded(|| vec![record(Node::State(0))]).is_some());
    }
}
