//! The operations of `Domain`, in f64 (the simulator), in exact rationals (the
//! model's exact semantics) and over any sound domain, with adversarial operands:
//! shared by the affine and interval oracles.
#![allow(dead_code)]

use platoon_model::Domain;
use platoon_testkit::dyadic::{rn32, Dy};

/// One `Domain` operation with its constant operands.
#[derive(Clone, Copy, Debug)]
pub enum Op {
    Add,
    Sub,
    AddConst(f64),
    Scale(f64),
    Axpy(f64),
    Lin2(f64, f64),
    Mul,
    RoundF32,
    Clamp(f64, f64),
}

/// The operation over a domain (f64: exactly what the simulator computes).
pub fn apply<D: Domain>(op: Op, x: &D, y: &D) -> D {
    match op {
        Op::Add => x.add(y),
        Op::Sub => x.sub(y),
        Op::AddConst(k) => x.clone().add_const(k),
        Op::Scale(k) => x.clone().scale(k),
        Op::Axpy(a) => x.clone().axpy(a, y),
        Op::Lin2(a, b) => D::lin2(a, x, b, y),
        Op::Mul => x.mul(y),
        Op::RoundF32 => x.clone().round_f32(),
        Op::Clamp(lo, hi) => x.clone().clamp(lo, hi),
    }
}

/// The operation in exact arithmetic on exact operand values.
pub fn exact(op: Op, x: &Dy, y: &Dy) -> Dy {
    let k = Dy::of;
    match op {
        Op::Add => x + y,
        Op::Sub => x - y,
        Op::AddConst(c) => x + &k(c),
        Op::Scale(c) => &k(c) * x,
        Op::Axpy(a) => x + &(&k(a) * y),
        Op::Lin2(a, b) => &(&k(a) * x) + &(&k(b) * y),
        Op::Mul => x * y,
        Op::RoundF32 => k(rn32(x)),
        Op::Clamp(lo, hi) => {
            if lo.is_finite() && *x < k(lo) {
                k(lo)
            } else if hi.is_finite() && *x > k(hi) {
                k(hi)
            } else {
                x.clone()
            }
        }
    }
}

/// A small deterministic generator (xorshift64*): the cases are the same on every run.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len() as u64) as usize]
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A mantissa in [1, 2) that stresses rounding: at either end of the binade, a
/// float32 tie, or random.
pub fn mantissa(r: &mut Rng) -> f64 {
    let k = r.below(8) as f64 * f64::EPSILON;
    match r.below(5) {
        0 => 1.0 + k,
        1 => 2.0 - f64::EPSILON - k,
        // Just around a float32 midpoint (1 + j 2^-23 + 2^-24).
        2 => {
            1.0 + (r.below(1 << 10) as f64 * 2.0 + 1.0) * 2f64.powi(-24)
                + (r.below(5) as f64 - 2.0) * f64::EPSILON
        }
        _ => 1.0 + r.unit(),
    }
}

/// A value of magnitude class `scale` (a binary exponent), any sign.
pub fn value(r: &mut Rng, scale: i32) -> f64 {
    let sign = if r.below(2) == 0 { 1.0 } else { -1.0 };
    sign * mantissa(r) * 2f64.powi(scale + r.below(5) as i32 - 2)
}

/// Binary exponents of the magnitudes tried: ordinary, huge, tiny and subnormal.
pub const SCALES: [i32; 8] = [0, 0, 3, -20, 40, 1000, -1000, -1060];

/// Constant factors and offsets: exact (±1), inexact decimals, binade edges, tiny.
pub fn factor(r: &mut Rng) -> f64 {
    r.pick(&[
        1.0,
        -1.0,
        0.1,
        1.0 / 3.0,
        -0.7,
        3.0,
        1.0 + f64::EPSILON,
        2.0 - f64::EPSILON,
        -0.3,
        1e-5,
        2f64.powi(-1060),
        0.0,
    ])
}

/// Symbol assignments tried: every corner of [-1, 1]^n (8 random ones past 3
/// symbols), the centre, and two random dyadic points (so that every ε is exact).
pub fn assignments(r: &mut Rng, n: usize) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; n]];
    let corner = |bits: u64| -> Vec<f64> {
        (0..n)
            .map(|j| if bits >> j & 1 == 1 { 1.0 } else { -1.0 })
            .collect()
    };
    if n <= 3 {
        out.extend((0..1u64 << n).map(corner));
    } else {
        out.extend((0..8).map(|_| corner(r.next())));
    }
    for _ in 0..2 {
        out.push((0..n).map(|_| r.below(129) as f64 / 64.0 - 1.0).collect());
    }
    out
}
