//! A compiled step's lane instructions as native AVX code. Why: the
//! interpreter ([`Tape::step`](super::Tape::step)) runs one instruction at a
//! time over the sixteen registers of a slot, loading its operands from
//! memory and storing its result for each (about 44 % of a sweep's time);
//! the code here runs, register by register, the whole program with its
//! values in ymm registers, and stores only the state the step leaves (and
//! a value spilled while it is still to be read).
//!
//! The invariant: every lane is the interpreter's, bit for bit. Each
//! [`Arith`] is the IEEE operation `Domain for F4` does (`simd.rs`), on its
//! operands in its order, with no contraction (no FMA); the `out` copies run
//! after the instructions, in order, as in the interpreter. NaN payloads
//! aside: x86 returns the first operand's NaN, and LLVM may commute the
//! interpreter's additions and products, so of two NaN operands the result
//! may carry the other's payload (nothing reads a payload: comparisons, min
//! and the CSV see a NaN). The tests below compare the two on every
//! operation; `tests/batch.rs` compares compiled batches with scalar runs.
//!
//! Compiled only on x86-64 where the CPU has AVX2; elsewhere, or when the
//! assembler fails, the interpreter runs.

#[cfg(target_arch = "x86_64")]
pub(super) use x64::Code;

/// Nothing is compiled on this target: the interpreter runs.
#[cfg(not(target_arch = "x86_64"))]
pub(super) enum Code {}

#[cfg(not(target_arch = "x86_64"))]
impl Code {
    pub(super) fn compile(_: &[(u32, super::Lane)], _: &[super::Out]) -> Option<Code> {
        None
    }
    pub(super) fn drives(&self) -> &[(super::Read, i32)] {
        match *self {}
    }
    pub(super) fn run(
        &self,
        _: &mut [super::Lanes],
        _: &[f64],
        _: &[super::Lanes],
        _: &[super::Lanes],
    ) {
        match *self {}
    }
}

#[cfg(target_arch = "x86_64")]
// dynasm's expansion converts each register number with `.into()`.
#[allow(clippy::useless_conversion)]
mod x64 {
    use super::super::{reads, Arith, Lane, Lanes, Out, Read};
    use dynasmrt::{dynasm, AssemblyOffset, DynasmApi, DynasmLabelApi, ExecutableBuffer};

    /// Bytes of one slot (a [`Lanes`]) and of one AVX register of it.
    const SLOT: i32 = size_of::<Lanes>() as i32;
    const REG: i32 = 32;
    const REGS_PER_SLOT: i32 = SLOT / REG;
    /// ymm0..ymm13 hold values; ymm14 and ymm15 are scratch (constants,
    /// masks, a partial result).
    const CACHED: usize = 14;
    const S1: u8 = 15;
    const S2: u8 = 14;
    /// The arguments (System V): lanes, row, params, drives, constants.
    const LANES: u8 = 7;
    const ROW: u8 = 6;
    const PARAMS: u8 = 2;
    const DRIVES: u8 = 1;
    const CONSTS: u8 = 8;
    /// The next read of a value that no one reads again.
    const DEAD: usize = usize::MAX;

    type Entry = unsafe extern "sysv64" fn(
        *mut Lanes,
        *const f64,
        *const Lanes,
        *const Lanes,
        *const [f64; 4],
    );

    /// One program, compiled: `run` is its instructions and outputs.
    pub(in super::super) struct Code {
        /// Keeps `entry` mapped.
        _buf: ExecutableBuffer,
        entry: Entry,
        /// Each constant in four lanes (read as a 256-bit operand).
        consts: Vec<[f64; 4]>,
        /// The drive values the code reads, in the order it numbers them.
        drives: Vec<(Read, i32)>,
        /// What it indexes at most: slots, row values, params.
        bounds: Bounds,
    }

    #[derive(Default, Clone, Copy)]
    struct Bounds {
        slots: usize,
        row: usize,
        params: usize,
    }

    impl Code {
        /// The program `lanes` then `out` (as [`super::super::Tape::step`]
        /// runs them), or none without AVX2 or if the assembler fails.
        pub(in super::super) fn compile(lanes: &[(u32, Lane)], out: &[Out]) -> Option<Code> {
            if !is_x86_feature_detected!("avx2") {
                return None;
            }
            let ins = linear(lanes, out);
            if !addressable(&ins) {
                return None;
            }
            let live = Liveness::of(&ins, out.len());
            let mut g = Gen::new()?;
            g.prologue();
            for (i, &(d, l)) in ins.iter().enumerate() {
                g.instruction(d, l, &live, i);
            }
            g.epilogue();
            g.finish()
        }

        /// The drive values to give [`Code::run`], in order.
        pub(in super::super) fn drives(&self) -> &[(Read, i32)] {
            &self.drives
        }

        /// Runs the program on `lanes`, `row` its uniform values, `drives`
        /// the values of [`Code::drives`].
        pub(in super::super) fn run(
            &self,
            lanes: &mut [Lanes],
            row: &[f64],
            params: &[Lanes],
            drives: &[Lanes],
        ) {
            let b = self.bounds;
            assert!(lanes.len() >= b.slots && row.len() >= b.row && params.len() >= b.params);
            assert!(drives.len() >= self.drives.len());
            // SAFETY: the code was assembled for this CPU (AVX2 detected),
            // follows the System V convention it is called with, and reads
            // or writes only slots, row values, params and drives below the
            // bounds just checked, and the constants it was built with.
            unsafe {
                (self.entry)(
                    lanes.as_mut_ptr(),
                    row.as_ptr(),
                    params.as_ptr(),
                    drives.as_ptr(),
                    self.consts.as_ptr(),
                )
            }
        }
    }

    /// The instructions, then the outputs as instructions: a copy of slot
    /// `s` into slot `i`, or row value `s` in every lane of it.
    fn linear(lanes: &[(u32, Lane)], out: &[Out]) -> Vec<(u32, Lane)> {
        let outs = out.iter().enumerate().filter_map(|(i, o)| match *o {
            Out::Keep => None,
            Out::Lane(s) => Some((i as u32, Lane::Copy(s))),
            Out::Scalar(s) => Some((i as u32, Lane::Splat(s))),
        });
        lanes.iter().copied().chain(outs).collect()
    }

    /// Whether every slot, row value, param and drive value the
    /// instructions name is at an offset an instruction can hold.
    fn addressable(ins: &[(u32, Lane)]) -> bool {
        let most = (i32::MAX / SLOT) as u32;
        ins.len() < most as usize
            && ins.iter().all(|(d, l)| {
                let (r, count) = reads(l);
                let named = match *l {
                    Lane::Splat(s) | Lane::Param(s) => s,
                    _ => 0,
                };
                let fits = r[..count].iter().chain([d, &named]).all(|&s| s < most);
                fits
            })
    }

    /// When each value is read next: after its instruction writes it, and
    /// after each instruction reads it ([`DEAD`]: never; the state's slots
    /// `0..len` are read after the program, at `ins.len()`).
    struct Liveness {
        def: Vec<usize>,
        operand: Vec<[usize; 3]>,
    }

    impl Liveness {
        fn of(ins: &[(u32, Lane)], len: usize) -> Liveness {
            let end = ins.len();
            let slots = ins.iter().flat_map(|(d, l)| {
                let (r, count) = reads(l);
                r.into_iter().take(count).chain([*d])
            });
            let mut next = vec![DEAD; slots.map(|s| s as usize + 1).max().unwrap_or(0).max(len)];
            next[..len].fill(end);
            let mut def = vec![DEAD; end];
            let mut operand = vec![[DEAD; 3]; end];
            for (i, (d, l)) in ins.iter().enumerate().rev() {
                def[i] = next[*d as usize];
                next[*d as usize] = DEAD;
                let (r, count) = reads(l);
                for k in 0..count {
                    operand[i][k] = next[r[k] as usize];
                }
                for &s in &r[..count] {
                    next[s as usize] = i;
                }
            }
            Liveness { def, operand }
        }
    }

    /// A value in a ymm register: its slot, its next read, whether memory
    /// holds it too.
    #[derive(Clone, Copy)]
    struct Held {
        slot: u32,
        next: usize,
        dirty: bool,
    }

    /// The code of an instruction, into the register it is given.
    type Emit = Box<dyn FnOnce(&mut Gen, u8)>;

    /// An operand: a ymm register, or memory at a base register plus an
    /// offset.
    #[derive(Clone, Copy)]
    enum Src {
        Reg(u8),
        Mem(u8, i32),
    }

    /// Emits one instruction `$ins` with destination and first operand
    /// registers, its last operand a [`Src`].
    macro_rules! vex3 {
        ($ops:expr, $ins:ident, $d:expr, $a:expr, $b:expr) => {
            match $b {
                Src::Reg(b) => dynasm!($ops ; .arch x64 ; $ins Ry($d), Ry($a), Ry(b)),
                Src::Mem(base, at) => dynasm!($ops ; .arch x64 ; $ins Ry($d), Ry($a), [Rq(base) + at]),
            }
        };
    }

    /// The code being assembled, and where each value is.
    struct Gen {
        ops: dynasmrt::x64::Assembler,
        entry: AssemblyOffset,
        regs: [Option<Held>; CACHED],
        consts: Vec<[f64; 4]>,
        drives: Vec<(Read, i32)>,
        bounds: Bounds,
    }

    impl Gen {
        fn new() -> Option<Gen> {
            let ops = dynasmrt::x64::Assembler::new().ok()?;
            Some(Gen {
                entry: ops.offset(),
                ops,
                regs: [None; CACHED],
                consts: Vec::new(),
                drives: Vec::new(),
                bounds: Bounds::default(),
            })
        }

        /// The loop over a slot's registers: `r9` counts them down.
        fn prologue(&mut self) {
            dynasm!(self.ops ; .arch x64 ; mov r9d, REGS_PER_SLOT ; top:);
        }

        /// The values the program leaves stored, the pointers moved to the
        /// next register, and back to the top while registers are left.
        fn epilogue(&mut self) {
            for r in 0..CACHED {
                if let Some(h) = self.regs[r].take() {
                    self.spill(r as u8, h);
                }
            }
            dynasm!(self.ops
                ; .arch x64
                ; add rdi, REG
                ; add rdx, REG
                ; add rcx, REG
                ; dec r9d
                ; jnz <top
                ; vzeroupper
                ; ret
            );
        }

        fn finish(self) -> Option<Code> {
            let buf = self.ops.finalize().ok()?;
            // SAFETY: `entry` is the start of the function just assembled
            // (the signature `Entry` describes: five pointer arguments, no
            // result), and `buf` is kept alive beside the pointer.
            let entry: Entry = unsafe { std::mem::transmute(buf.ptr(self.entry)) };
            Some(Code {
                _buf: buf,
                entry,
                consts: self.consts,
                drives: self.drives,
                bounds: self.bounds,
            })
        }

        /// Where slot `s` is (noted in the bounds [`Code::run`] checks).
        fn slot(&mut self, s: u32) -> Src {
            self.bounds.slots = self.bounds.slots.max(s as usize + 1);
            Src::Mem(LANES, s as i32 * SLOT)
        }

        /// Constant `c` (by its bits) in the pool.
        fn constant(&mut self, c: u64) -> Src {
            let at = self.consts.iter().position(|k| k[0].to_bits() == c);
            let at = at.unwrap_or_else(|| {
                self.consts.push([f64::from_bits(c); 4]);
                self.consts.len() - 1
            });
            Src::Mem(CONSTS, at as i32 * REG)
        }

        fn cached(&self, s: u32) -> Option<u8> {
            (0..CACHED)
                .find(|&r| self.regs[r].is_some_and(|h| h.slot == s))
                .map(|r| r as u8)
        }

        /// A register for a new value: a free one, else the one read
        /// latest (stored if memory lacks it), none of `pinned`.
        fn take(&mut self, pinned: &[u8]) -> u8 {
            if let Some(r) = (0..CACHED).find(|&r| self.regs[r].is_none()) {
                return r as u8;
            }
            let victim = (0..CACHED as u8)
                .filter(|r| !pinned.contains(r))
                .max_by_key(|&r| {
                    let h = self.regs[r as usize].expect("all taken");
                    (h.next, !h.dirty)
                })
                .expect("a register not pinned");
            let h = self.regs[victim as usize].take().expect("taken");
            self.spill(victim, h);
            victim
        }

        /// Stores `h` from register `r` if it is still read and memory lacks it.
        fn spill(&mut self, r: u8, h: Held) {
            if h.dirty && h.next != DEAD {
                self.store(h.slot, r);
            }
        }

        fn store(&mut self, s: u32, r: u8) {
            let Src::Mem(base, at) = self.slot(s) else {
                unreachable!()
            };
            dynasm!(self.ops ; .arch x64 ; vmovupd [Rq(base) + at], Ry(r));
        }

        /// Loads `src` into register `d`.
        fn load(&mut self, d: u8, src: Src) {
            match src {
                Src::Reg(r) => dynasm!(self.ops ; .arch x64 ; vmovapd Ry(d), Ry(r)),
                Src::Mem(base, at) => {
                    dynasm!(self.ops ; .arch x64 ; vmovupd Ry(d), [Rq(base) + at])
                }
            }
        }

        /// Slot `s` in a register (loaded if it is not), its next read
        /// `next`, pinned for the instruction.
        fn reg(&mut self, s: u32, next: usize, pinned: &mut Vec<u8>) -> u8 {
            let r = match self.cached(s) {
                Some(r) => r,
                None => {
                    let r = self.take(pinned);
                    let m = self.slot(s);
                    self.load(r, m);
                    self.regs[r as usize] = Some(Held {
                        slot: s,
                        next,
                        dirty: false,
                    });
                    r
                }
            };
            if let Some(h) = &mut self.regs[r as usize] {
                h.next = next;
            }
            pinned.push(r);
            r
        }

        /// Slot `s` as an operand that may be memory: its register if it is
        /// in one or is read again, else memory.
        fn src(&mut self, s: u32, next: usize, pinned: &mut Vec<u8>) -> Src {
            if self.cached(s).is_none() && next == DEAD {
                return self.slot(s);
            }
            Src::Reg(self.reg(s, next, pinned))
        }

        /// Instruction `i`, `l` into slot `d`.
        fn instruction(&mut self, d: u32, l: Lane, live: &Liveness, i: usize) {
            let next = live.operand[i];
            let mut pinned = Vec::with_capacity(3);
            let emit: Emit = match l {
                Lane::Splat(s) => {
                    self.bounds.row = self.bounds.row.max(s as usize + 1);
                    let at = s as i32 * 8;
                    Box::new(
                        move |g, r| dynasm!(g.ops ; .arch x64 ; vbroadcastsd Ry(r), QWORD [Rq(ROW) + at]),
                    )
                }
                Lane::Param(p) => {
                    self.bounds.params = self.bounds.params.max(p as usize + 1);
                    Box::new(move |g, r| g.load(r, Src::Mem(PARAMS, p as i32 * SLOT)))
                }
                Lane::Drive(read, o) => {
                    self.drives.push((read, o));
                    let at = (self.drives.len() as i32 - 1) * SLOT;
                    Box::new(move |g, r| g.load(r, Src::Mem(DRIVES, at)))
                }
                Lane::Copy(s) => {
                    if self.rename(s, d, next[0], live.def[i]) {
                        return;
                    }
                    let src = self.src(s, next[0], &mut pinned);
                    Box::new(move |g, r| g.load(r, src))
                }
                Lane::Op(a) => self.arith(a, next, &mut pinned),
            };
            self.release(d, next, &reads(&l), &pinned);
            let r = self.take(&pinned);
            emit(self, r);
            let next = live.def[i];
            self.slot(d);
            self.regs[r as usize] = (next != DEAD).then_some(Held {
                slot: d,
                next,
                dirty: true,
            });
        }

        /// A copy whose source is in a register and read no more: that
        /// register becomes the copy's slot's (no instruction).
        fn rename(&mut self, s: u32, d: u32, next: usize, def: usize) -> bool {
            let Some(r) = self.cached(s) else {
                return false;
            };
            if next != DEAD {
                return false;
            }
            if let Some(old) = self.cached(d).filter(|&o| o != r) {
                self.regs[old as usize] = None;
            }
            self.slot(d);
            self.regs[r as usize] = (def != DEAD).then_some(Held {
                slot: d,
                next: def,
                dirty: true,
            });
            true
        }

        /// Before the result is placed: the operands read no more free
        /// their registers, and so does slot `d`'s old value (overwritten).
        fn release(&mut self, d: u32, next: [usize; 3], reads: &([u32; 3], usize), pinned: &[u8]) {
            let (slots, count) = *reads;
            for k in 0..count {
                if next[k] == DEAD {
                    if let Some(r) = self.cached(slots[k]) {
                        self.regs[r as usize] = None;
                    }
                }
            }
            if let Some(r) = self.cached(d) {
                debug_assert!(!pinned.contains(&r) || slots[..count].contains(&d));
                self.regs[r as usize] = None;
            }
        }

        /// The operation's operands fetched, and its code into a register.
        fn arith(&mut self, a: Arith<u32>, n: [usize; 3], pinned: &mut Vec<u8>) -> Emit {
            use Arith::*;
            match a {
                Add(x, y) | Sub(x, y) | Mul(x, y) | Min(x, y) => {
                    let x = self.reg(x, n[0], pinned);
                    let y = self.src(y, n[1], pinned);
                    Box::new(move |g, r| match a {
                        Add(..) => vex3!(g.ops, vaddpd, r, x, y),
                        Sub(..) => vex3!(g.ops, vsubpd, r, x, y),
                        Mul(..) => vex3!(g.ops, vmulpd, r, x, y),
                        _ => vex3!(g.ops, vminpd, r, x, y),
                    })
                }
                AddConst(x, c) | DivConst(x, c) => {
                    let x = self.reg(x, n[0], pinned);
                    let c = self.constant(c);
                    Box::new(move |g, r| match a {
                        AddConst(..) => vex3!(g.ops, vaddpd, r, x, c),
                        _ => vex3!(g.ops, vdivpd, r, x, c),
                    })
                }
                Scale(x, c) => {
                    let x = self.src(x, n[0], pinned);
                    let c = self.constant(c);
                    Box::new(move |g, r| {
                        g.load(S1, c);
                        vex3!(g.ops, vmulpd, r, S1, x);
                    })
                }
                Axpy(s, a, x) => {
                    let s = self.reg(s, n[0], pinned);
                    let x = self.src(x, n[1], pinned);
                    let a = self.constant(a);
                    Box::new(move |g, r| {
                        g.load(S1, a);
                        vex3!(g.ops, vmulpd, S1, S1, x);
                        dynasm!(g.ops ; .arch x64 ; vaddpd Ry(r), Ry(s), Ry(S1));
                    })
                }
                Lin2(a, x, b, y) => {
                    let x = self.src(x, n[0], pinned);
                    let y = self.src(y, n[1], pinned);
                    let (a, b) = (self.constant(a), self.constant(b));
                    Box::new(move |g, r| {
                        g.load(S1, a);
                        vex3!(g.ops, vmulpd, S1, S1, x);
                        g.load(S2, b);
                        vex3!(g.ops, vmulpd, S2, S2, y);
                        dynasm!(g.ops ; .arch x64 ; vaddpd Ry(r), Ry(S1), Ry(S2));
                    })
                }
                RoundF32(x) => {
                    let x = self.reg(x, n[0], pinned);
                    Box::new(move |g, r| {
                        dynasm!(g.ops ; .arch x64 ; vcvtpd2ps Rx(S1), Ry(x) ; vcvtps2pd Ry(r), Rx(S1));
                    })
                }
                Clamp(x, lo, hi) => {
                    let x = self.reg(x, n[0], pinned);
                    let (lo, hi) = (self.constant(lo), self.constant(hi));
                    Box::new(move |g, r| {
                        // x.select_gt(hi, hi, x) in S1, then select_lt(lo, lo, S1).
                        // The predicates by name: dynasm 5.1 drops the memory
                        // operand of `vcmppd d, x, [m], imm`.
                        vex3!(g.ops, vcmpgt_oqpd, S1, x, hi);
                        g.blend(S1, x, hi, S1);
                        vex3!(g.ops, vcmplt_oqpd, S2, x, lo);
                        g.blend(r, S1, lo, S2);
                    })
                }
                RecoveredRate(new, old, h) => {
                    let new = self.reg(new, n[0], pinned);
                    let old = self.src(old, n[1], pinned);
                    let h = self.constant(h);
                    Box::new(move |g, r| {
                        vex3!(g.ops, vsubpd, S1, new, old);
                        vex3!(g.ops, vdivpd, r, S1, h);
                    })
                }
                SelectGt(x, t, then, otherwise) => {
                    let x = self.reg(x, n[0], pinned);
                    let then = self.src(then, n[1], pinned);
                    let otherwise = self.reg(otherwise, n[2], pinned);
                    let t = self.constant(t);
                    Box::new(move |g, r| {
                        vex3!(g.ops, vcmpgt_oqpd, S1, x, t);
                        g.blend(r, otherwise, then, S1);
                    })
                }
            }
        }

        /// `then` where `mask`, else `otherwise` (VBLENDVPD), into `d`.
        fn blend(&mut self, d: u8, otherwise: u8, then: Src, mask: u8) {
            match then {
                Src::Reg(t) => {
                    dynasm!(self.ops ; .arch x64 ; vblendvpd Ry(d), Ry(otherwise), Ry(t), Ry(mask))
                }
                Src::Mem(base, at) => dynasm!(self.ops
                    ; .arch x64
                    ; vblendvpd Ry(d), Ry(otherwise), [Rq(base) + at], Ry(mask)
                ),
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::super::{Arith, Lane, Out, Program, Read, Tape};
    use crate::batch::{LaneDrive, Lanes, LANES};
    use crate::run::SimDrive;

    /// Values at the edges: zeros, infinities, NaNs of several payloads
    /// and signs, the thresholds the programs below compare with.
    const ODD: [f64; 16] = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        0.1,
        1e-310,
        3.4028235677973366e38,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff0_0000_0000_0bad),
        f64::from_bits(0xfff8_0000_0000_1234),
        0.5,
        -0.5,
    ];

    /// The lanes of slot `s`: every value of [`ODD`], differently mixed.
    fn lanes(s: usize) -> Lanes {
        Lanes(core::array::from_fn(|l| {
            ODD[(l * (2 * s + 1) + s / 2) % ODD.len()]
        }))
    }

    /// A model with one attack, for its drive.
    fn model() -> platoon_model::Model {
        let text = "h = 0.1\nT = 10\n[followers]\ncount = 2\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 1\nvalue = 3\n";
        platoon_model::load("t.toml", text, &[]).unwrap()
    }

    /// The next state's slots `0..len` after one step of the program, by
    /// the interpreter (`jit` false) or the compiled code, by their bits.
    fn step(lanes_: &[(u32, Lane)], out: &[Out], len: usize, jit: bool) -> Vec<Vec<u64>> {
        let m = model();
        let sim = SimDrive::new(&m).unwrap();
        let shapes = vec![0.0; m.steps + 1];
        let drive = LaneDrive::<LANES> {
            sim: &sim,
            values: vec![Some(lanes(7))],
            shapes: &shapes,
        };
        let code = jit.then(|| super::Code::compile(lanes_, out).expect("compiled"));
        let drives = code.as_ref().map_or(0, |c| c.drives().len());
        let slots = lanes_
            .iter()
            .map(|l| l.0 as usize + 1)
            .max()
            .unwrap_or(0)
            .max(len);
        let p = Program {
            scalar: Vec::new(),
            needs: Vec::new(),
            lanes: lanes_.to_vec(),
            out: out.to_vec(),
            jit: code,
        };
        let tape = Tape {
            from: 0,
            programs: vec![p],
            at: vec![0],
            rows: vec![ODD.into()],
            slots,
            drives,
            uniform_cars: Vec::new(),
        };
        let params: Vec<Lanes> = (0..3).map(|i| lanes(i + 11)).collect();
        let mut buf = tape.buffer((0..len).map(lanes).collect());
        tape.step(0, &mut buf, &params, &drive);
        buf[..len]
            .iter()
            .map(|l| l.0.iter().map(|x| x.to_bits()).collect())
            .collect()
    }

    /// The same bits, NaN payloads aside: LLVM may commute the operands
    /// of the interpreter's additions and products, and x86 returns the
    /// first operand's NaN (observed: `s + a * x` with both NaN gives `a *
    /// x`'s in the interpreter).
    fn same_bits(a: u64, b: u64) -> bool {
        let nan = |x: u64| f64::from_bits(x).is_nan();
        a == b || (nan(a) && nan(b))
    }

    fn same(lanes: &[(u32, Lane)], out: &[Out], len: usize) {
        let (a, b) = (step(lanes, out, len, false), step(lanes, out, len, true));
        for (s, (a, b)) in a.iter().zip(&b).enumerate() {
            if let Some(l) = (0..LANES).find(|&l| !same_bits(a[l], b[l])) {
                panic!(
                    "slot {s} lane {l}: {:x} (interpreted), {:x} (compiled), of {lanes:?} {out:?}",
                    a[l], b[l]
                );
            }
        }
    }

    /// Every operation, on every [`ODD`] value against every other, with
    /// constants at and around the values (NaN ones too).
    #[test]
    fn every_operation_is_the_interpreters_bit_for_bit() {
        use Arith::*;
        let b = |x: f64| x.to_bits();
        for (c, d) in [
            (0.5, -0.5),
            (0.0, 1.0),
            (-0.0, 0.1),
            (f64::NAN, 2.0),
            (f64::INFINITY, -1e300),
        ] {
            let ops = [
                Add(0, 1),
                Sub(1, 0),
                AddConst(2, b(c)),
                Scale(3, b(c)),
                Axpy(0, b(c), 4),
                Lin2(b(c), 1, b(d), 5),
                Mul(2, 3),
                RoundF32(4),
                Clamp(5, b(c.min(d)), b(c.max(d))),
                Clamp(0, b(-0.0), b(0.0)),
                DivConst(0, b(d)),
                RecoveredRate(1, 2, b(d)),
                Min(3, 4),
                SelectGt(5, b(c), 0, 1),
                SelectGt(0, b(0.0), 2, 2),
                Add(3, 3),
                Sub(4, 4),
            ];
            // Into temporaries, then copied out; into state slots in place.
            let len = 6;
            let mut ins: Vec<(u32, Lane)> = ops
                .iter()
                .enumerate()
                .map(|(i, &a)| ((len + i) as u32, Lane::Op(a)))
                .collect();
            ins.push((40, Lane::Splat(3)));
            ins.push((41, Lane::Param(2)));
            ins.push((42, Lane::Drive(Read::Attack(0), 0)));
            ins.push((43, Lane::Copy(2)));
            ins.push((0, Lane::Op(Add(0, 5))));
            ins.push((5, Lane::Op(Mul(5, 5))));
            let mut out: Vec<Out> = (0..len).map(|_| Out::Keep).collect();
            let mut all_len = len + ops.len() + 4;
            out.extend((0..ops.len()).map(|i| Out::Lane((len + i) as u32)));
            out.extend([40, 41, 42, 43].map(Out::Lane));
            same(&ins, &out, all_len);
            // Outputs in order: a swap reads the slot already overwritten.
            out[1] = Out::Lane(2);
            out[2] = Out::Lane(1);
            out[3] = Out::Scalar(5);
            out.push(Out::Lane(0));
            all_len += 1;
            same(&ins, &out, all_len);
        }
    }

    /// More values live at once than registers: spilled, and read back.
    #[test]
    fn many_live_values_are_spilled_and_read_back() {
        let len = 4;
        let n = 40u32;
        let b = |x: f64| x.to_bits();
        let mut ins: Vec<(u32, Lane)> = (0..n)
            .map(|i| {
                (
                    len + i,
                    Lane::Op(Arith::AddConst(i % len, b(i as f64 * 0.25))),
                )
            })
            .collect();
        // Read in the reverse order: the first ones are kept longest.
        let mut acc = len + n - 1;
        for i in (0..n - 1).rev() {
            ins.push((len + n + i, Lane::Op(Arith::Sub(acc, len + i))));
            acc = len + n + i;
        }
        ins.push((0, Lane::Op(Arith::Mul(acc, len))));
        ins.push((1, Lane::Op(Arith::Add(len + 1, 1))));
        let out = vec![Out::Keep, Out::Keep, Out::Lane(len + 2), Out::Lane(len + 3)];
        same(&ins, &out, len as usize);
    }

    /// Programs of random operations on random slots.
    #[test]
    fn random_programs_are_the_interpreters() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rand = |n: u32| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n as u64) as u32
        };
        for _ in 0..300 {
            let len = 1 + rand(6);
            let mut defined: Vec<u32> = (0..len).collect();
            let mut ins = Vec::new();
            for _ in 0..1 + rand(60) {
                let mut o = || defined[rand(defined.len() as u32) as usize];
                let (x, y, z) = (o(), o(), o());
                let c = ODD[rand(16) as usize].to_bits();
                let e = ODD[rand(16) as usize].to_bits();
                let l = match rand(17) {
                    0 => Lane::Op(Arith::Add(x, y)),
                    1 => Lane::Op(Arith::Sub(x, y)),
                    2 => Lane::Op(Arith::AddConst(x, c)),
                    3 => Lane::Op(Arith::Scale(x, c)),
                    4 => Lane::Op(Arith::Axpy(x, c, y)),
                    5 => Lane::Op(Arith::Lin2(c, x, e, y)),
                    6 => Lane::Op(Arith::Mul(x, y)),
                    7 => Lane::Op(Arith::RoundF32(x)),
                    8 => Lane::Op(Arith::Clamp(x, c, e)),
                    9 => Lane::Op(Arith::DivConst(x, c)),
                    10 => Lane::Op(Arith::RecoveredRate(x, y, c)),
                    11 => Lane::Op(Arith::Min(x, y)),
                    12 => Lane::Op(Arith::SelectGt(x, c, y, z)),
                    13 => Lane::Splat(rand(16)),
                    14 => Lane::Param(rand(3)),
                    15 => Lane::Drive(Read::Attack(0), 0),
                    _ => Lane::Copy(x),
                };
                let d = rand(len + 24);
                if !defined.contains(&d) {
                    defined.push(d);
                }
                ins.push((d, l));
            }
            let out: Vec<Out> = (0..len)
                .map(|_| match rand(3) {
                    0 => Out::Keep,
                    1 => Out::Scalar(rand(16)),
                    _ => Out::Lane(defined[rand(defined.len() as u32) as usize]),
                })
                .collect();
            same(&ins, &out, len as usize);
        }
    }
}
