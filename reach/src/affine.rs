//! Affine forms (zonotopes): `c + Σ g_j ε_j ± e`, with one noise symbol ε_j ∈ [-1, 1]
//! per uncertain quantity, shared by every value of a run, and an independent
//! error radius `e` that rigorously bounds every rounding.
//!
//! Each operation's `e` covers (1) the f64 rounding of the computed centre and
//! coefficients against exact arithmetic, and (2) the rounding the f64
//! simulator makes when it performs the same operation on point values inside
//! the operands. So both the exact-arithmetic trajectory and the simulated one
//! of every parameter point lie in the form. On this model, affine in its state
//! and attack values, the forms are exact up to that rounding: no wrapping.
//!
//! Error bounds (u = 2^-53, round to nearest): one operation `a x + b y` with
//! at most two roundings per coefficient errs by at most (2u + u²)(|a x_j| + |b y_j|)
//! per coefficient and the same for the centre, plus underflow; the simulator's
//! own `fl(fl(a x) + fl(b y))` errs by (2u + u²)(|a x| + |b y|). Both together
//! are at most (4u + 2u²) T with T = |a| mag x + |b| mag y (mag = |c| + Σ|g| + e).
//! An operand whose factor is ±1 is not rounded by a product, so its part of T
//! costs only 2u (e.g. `x + h v` charges 2u mag x + 4u h mag v); a single scaling
//! or constant addition also costs 2u T. Every bound is computed in f64 from sums
//! within relative 2^-30 of the exact ones, hence the factor (1 + 2^-28) on the
//! charges and the upward rounding of every new radius.

use inari::Interval;
use platoon_model::Domain;
use std::mem::MaybeUninit;
use std::sync::Arc;

/// 4u (1 + 2^-28) = 2^-51 (1 + 2^-28): the charge per general operation (module docs).
const REL: f64 = (1.0 + 1.0 / (1u64 << 28) as f64) / (1u64 << 51) as f64;
/// 2u (1 + 2^-28): the charge when no product rounds (a, b = ±1), or for one scaling.
const REL_EXACT_PRODUCTS: f64 = REL / 2.0;
/// Absolute charge per coefficient for underflow (the true bound is 2^-1075; a normal
/// number keeps the arithmetic off the CPU's slow subnormal path).
const ETA: f64 = 9.332636185032189e-302; // 2^-1000
/// float32 unit roundoff 2^-24, and the float32 subnormal spacing / 2 (2^-150), doubled for slack.
const REL32: f64 = 1.0 / (1u64 << 24) as f64;
const ETA32: f64 = 1.401298464324817e-45; // 2^-149, a normal f64

/// The charge for an operand scaled by a factor of magnitude `f` (exact when f = 1).
#[inline(always)]
fn rel_of(f: f64) -> f64 {
    if f == 1.0 {
        REL_EXACT_PRODUCTS
    } else {
        REL
    }
}

/// A fresh coefficient buffer of length `n` whose every element `fill` writes, with the
/// sum of their magnitudes (one pass: the loops vectorise, nothing is zeroed first).
#[inline]
fn coefs_written(n: usize, fill: impl FnOnce(&mut [MaybeUninit<f64>]) -> f64) -> (Arc<[f64]>, f64) {
    let mut a = Arc::<[f64]>::new_uninit_slice(n);
    let s = match Arc::get_mut(&mut a) {
        Some(g) => fill(g),
        None => unreachable!("a fresh Arc is unique"),
    };
    // SAFETY: `fill` writes every element (each caller's loops cover 0..n exactly).
    (unsafe { a.assume_init() }, s)
}

/// Rounds a non-negative bound upward with margin for the f64 operations that computed it.
#[inline(always)]
fn up(x: f64) -> f64 {
    if x.is_nan() {
        return f64::INFINITY;
    }
    x + x * REL + ETA
}

#[derive(Clone, Debug, PartialEq)]
pub struct Affine {
    pub c: f64,
    /// Coefficient of noise symbol j (symbols past the end are 0). Shared copy-on-write:
    /// passing a value through (an attack at rest, a rounding) copies no coefficients.
    pub g: Arc<[f64]>,
    /// Σ |g_j| as computed in f64 (within relative 2^-30 of the exact sum).
    pub s: f64,
    /// Independent error radius; +inf once a value may have left the range of f64.
    pub e: f64,
}

impl Affine {
    /// The value `lo + (hi - lo)/2 + rad ε_id`, covering `[lo, hi]`.
    pub fn symbol(id: usize, lo: f64, hi: f64) -> Affine {
        let (c, r) = centre_radius(lo, hi);
        let (g, _) = coefs_written(id + 1, |g| {
            for x in g.iter_mut() {
                x.write(0.0);
            }
            g[id].write(r);
            r
        });
        Affine { c, g, s: r, e: 0.0 }
    }

    /// |value| at most, up to the rounding of the f64 sum `s` (n u relative):
    /// only for rounding charges, whose constants carry that margin; rigorous
    /// bounds use [`Affine::radius`].
    #[inline(always)]
    pub fn mag(&self) -> f64 {
        self.c.abs() + self.s + self.e
    }

    /// Radius of the form: Σ |g_j| + e, rounded up (a sum of n terms errs by at most n u).
    #[inline]
    pub fn radius(&self) -> f64 {
        let slack = (self.g.len() as f64 + 2.0) * f64::EPSILON;
        up(self.s + self.s * slack + self.e)
    }

    /// Σ |g_j| recomputed from the coefficients (any summation order: the bound
    /// that uses it carries slack; independent accumulators let it vectorise).
    #[inline]
    pub fn sum_abs(g: &[f64]) -> f64 {
        let mut a = [0.0f64; 4];
        let mut b = [0.0f64; 4];
        let chunks = g.chunks_exact(8);
        let rest = chunks.remainder();
        for c in chunks {
            a[0] += c[0].abs();
            a[1] += c[1].abs();
            a[2] += c[2].abs();
            a[3] += c[3].abs();
            b[0] += c[4].abs();
            b[1] += c[5].abs();
            b[2] += c[6].abs();
            b[3] += c[7].abs();
        }
        let mut s = (a[0] + b[0]) + (a[1] + b[1]) + ((a[2] + b[2]) + (a[3] + b[3]));
        for x in rest {
            s += x.abs();
        }
        s
    }

    pub fn coefficient(&self, j: usize) -> f64 {
        self.g.get(j).copied().unwrap_or(0.0)
    }

    /// Rigorous bounds of the set of values.
    pub fn bounds(&self) -> (f64, f64) {
        let r = self.radius();
        let lo = (self.c - r).next_down();
        let hi = (self.c + r).next_up();
        if lo.is_nan() || hi.is_nan() {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (lo, hi)
        }
    }

    /// `a x + b y`.
    #[inline]
    fn comb(a: f64, x: &Affine, b: f64, y: &Affine) -> Affine {
        let (xg, yg) = (&x.g[..], &y.g[..]);
        let n = xg.len().max(yg.len());
        let m = xg.len().min(yg.len());
        let (g, s) = coefs_written(n, |g| {
            let (head, tail) = g.split_at_mut(m);
            let (xh, yh) = (&xg[..m], &yg[..m]);
            let mut acc = [0.0f64; 4];
            let full = m / 4 * 4;
            for j in (0..full).step_by(4) {
                for l in 0..4 {
                    // One rounding less than a x + b y, inside the same error bound.
                    let v = a.mul_add(xh[j + l], b * yh[j + l]);
                    head[j + l].write(v);
                    acc[l] += v.abs();
                }
            }
            for j in full..m {
                let v = a.mul_add(xh[j], b * yh[j]);
                head[j].write(v);
                acc[0] += v.abs();
            }
            let (k, rest) = if xg.len() > m {
                (a, &xg[m..])
            } else {
                (b, &yg[m..])
            };
            assert_eq!(tail.len(), rest.len());
            for (o, &r) in tail.iter_mut().zip(rest) {
                let v = k * r;
                o.write(v);
                acc[1] += v.abs();
            }
            (acc[0] + acc[1]) + (acc[2] + acc[3])
        });
        let (aa, ba) = (a.abs(), b.abs());
        let charge = rel_of(aa) * aa * x.mag() + rel_of(ba) * ba * y.mag() + (n as f64 + 2.0) * ETA;
        Affine {
            c: a * x.c + b * y.c,
            g,
            s,
            e: up(aa * x.e + ba * y.e + charge),
        }
    }

    /// `self + a x`, in place when self's coefficients are not shared.
    #[inline]
    fn axpy_in_place(mut self, a: f64, x: &Affine) -> Affine {
        let aa = a.abs();
        let charge = REL_EXACT_PRODUCTS * self.mag()
            + rel_of(aa) * aa * x.mag()
            + (self.g.len().max(x.g.len()) as f64 + 2.0) * ETA;
        let Some(g) = Arc::get_mut(&mut self.g).filter(|g| g.len() >= x.g.len()) else {
            return Affine::comb(1.0, &self, a, x);
        };
        let n = x.g.len();
        let (gh, xh) = (&mut g[..n], &x.g[..]);
        let mut acc = [0.0f64; 4];
        let full = n / 4 * 4;
        for j in (0..full).step_by(4) {
            for l in 0..4 {
                let v = a.mul_add(xh[j + l], gh[j + l]);
                gh[j + l] = v;
                acc[l] += v.abs();
            }
        }
        for j in full..n {
            let v = a.mul_add(xh[j], gh[j]);
            gh[j] = v;
            acc[0] += v.abs();
        }
        self.s = (acc[0] + acc[1]) + (acc[2] + acc[3]) + Affine::sum_abs(&g[n..]);
        self.e = up(self.e + aa * x.e + charge);
        self.c += a * x.c;
        self
    }

    /// min(self, hi) for a form whose range straddles `hi`, as a chord plus an error radius.
    fn min_const(self, hi: f64) -> Affine {
        let (zl, zh) = self.bounds();
        if zh <= hi {
            return self;
        }
        if zl >= hi {
            return Affine::constant(hi);
        }
        if !zl.is_finite() || !zh.is_finite() {
            return Affine::unbounded(hi);
        }
        // f(z) = min(z, hi) is concave; g(z) = f(z) - λ z rises to z = hi, then falls.
        let lambda = ((hi - zl) / (zh - zl)).clamp(0.0, 1.0);
        let l = Interval::try_from((lambda, lambda)).unwrap_or(Interval::ENTIRE);
        let pt = |x: f64| Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE);
        let g_lo = (pt(zl) - l * pt(zl)).inf().min((pt(hi) - l * pt(zh)).inf());
        let g_hi = (pt(hi) - l * pt(hi)).sup();
        self.chord(lambda, g_lo, g_hi)
    }

    /// max(self, lo) for a form whose range straddles `lo`.
    fn max_const(self, lo: f64) -> Affine {
        let (zl, zh) = self.bounds();
        if zl >= lo {
            return self;
        }
        if zh <= lo {
            return Affine::constant(lo);
        }
        if !zl.is_finite() || !zh.is_finite() {
            return Affine::unbounded(lo);
        }
        // f(z) = max(z, lo) is convex; g(z) = f(z) - λ z falls to z = lo, then rises.
        let lambda = ((zh - lo) / (zh - zl)).clamp(0.0, 1.0);
        let l = Interval::try_from((lambda, lambda)).unwrap_or(Interval::ENTIRE);
        let pt = |x: f64| Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE);
        let g_lo = (pt(lo) - l * pt(lo)).inf();
        let g_hi = (pt(lo) - l * pt(zl)).sup().max((pt(zh) - l * pt(zh)).sup());
        self.chord(lambda, g_lo, g_hi)
    }

    /// λ self + [g_lo, g_hi]: the enclosure f(z) ∈ λ z + [g_lo, g_hi] for every z in the form.
    fn chord(self, lambda: f64, g_lo: f64, g_hi: f64) -> Affine {
        let (c, r) = centre_radius(g_lo, g_hi);
        let mut z = self.scale(lambda).add_const(c);
        z.e = up(z.e + r);
        z
    }

    fn unbounded(c: f64) -> Affine {
        Affine {
            c,
            g: Arc::default(),
            s: 0.0,
            e: f64::INFINITY,
        }
    }
}

/// A centre and a radius, rounded up, with `[lo, hi] ⊆ [c - r, c + r]`.
pub fn centre_radius(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, f64::INFINITY);
    }
    let c = lo + (hi - lo) / 2.0;
    let r = (hi - c).next_up().max((c - lo).next_up()).max(0.0);
    (c, if lo == hi { 0.0 } else { r })
}

impl Domain for Affine {
    fn constant(c: f64) -> Self {
        Affine {
            c,
            g: Arc::default(),
            s: 0.0,
            e: 0.0,
        }
    }

    fn enclosing(sim: f64, exact: Interval) -> Self {
        let lo = exact.inf().min(sim);
        let hi = exact.sup().max(sim);
        let (c, r) = centre_radius(lo, hi);
        Affine {
            c,
            g: Arc::default(),
            s: 0.0,
            e: r,
        }
    }

    fn add(&self, rhs: &Self) -> Self {
        Affine::comb(1.0, self, 1.0, rhs)
    }

    fn sub(&self, rhs: &Self) -> Self {
        Affine::comb(1.0, self, -1.0, rhs)
    }

    fn add_const(mut self, k: f64) -> Self {
        let charge = REL_EXACT_PRODUCTS * (self.mag() + k.abs()) + ETA;
        self.c += k;
        self.e = up(self.e + charge);
        self
    }

    fn scale(mut self, k: f64) -> Self {
        let ka = k.abs();
        let charge = REL_EXACT_PRODUCTS * ka * self.mag() + (self.g.len() as f64 + 2.0) * ETA;
        if k != 1.0 {
            match Arc::get_mut(&mut self.g) {
                Some(g) => g.iter_mut().for_each(|g| *g *= k),
                None => {
                    let old = self.g.clone();
                    self.g = coefs_written(old.len(), |g| {
                        for (o, &x) in g.iter_mut().zip(old.iter()) {
                            o.write(x * k);
                        }
                        0.0
                    })
                    .0;
                }
            }
        }
        self.c *= k;
        self.s *= ka;
        self.e = up(ka * self.e + charge);
        self
    }

    fn axpy(self, a: f64, x: &Self) -> Self {
        self.axpy_in_place(a, x)
    }

    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        Affine::comb(a, x, b, y)
    }

    fn mul(&self, rhs: &Self) -> Self {
        let (x, y) = (self, rhs);
        if x.g.is_empty() && x.e == 0.0 {
            return y.clone().scale(x.c);
        }
        if y.g.is_empty() && y.e == 0.0 {
            return x.clone().scale(y.c);
        }
        let n = x.g.len().max(y.g.len());
        let (g, _) = coefs_written(n, |g| {
            for (j, o) in g.iter_mut().enumerate() {
                o.write(x.c * y.coefficient(j) + y.c * x.coefficient(j));
            }
            0.0
        });
        let s = Affine::sum_abs(&g);
        // The nonlinear term needs rigorous radii: the f64 sum `s` can fall below
        // the exact sum of the magnitudes (by up to n u relative).
        let (rx, ry) = (x.radius(), y.radius());
        let (cx, cy) = (x.c.abs(), y.c.abs());
        let charge =
            REL * (cx * y.mag() + cy * x.mag() + x.mag() * y.mag()) + (n as f64 + 2.0) * ETA;
        Affine {
            c: x.c * y.c,
            g,
            s,
            e: up(cx * y.e + cy * x.e + up(rx * ry) + charge),
        }
    }

    fn round_f32(mut self) -> Self {
        let (lo, hi) = self.bounds();
        if !(lo.is_finite() && hi.is_finite() && lo.abs().max(hi.abs()) < f32::MAX as f64) {
            self.e = f64::INFINITY;
            return self;
        }
        // Monotone rounding: if both ends round to one float32, so does everything between.
        let (rl, rh) = platoon_model::rigorous::f32_hull(lo, hi);
        if rl == rh {
            return Affine::constant(rl);
        }
        // |rn32(v) - v| is at most half a float32 ulp of v's binade, and |v| <= m puts v's
        // binade at or below that of (m as f32), whose power of two is 2^E: so 2^(E-24)
        // bounds it (subnormals: 2^-150).
        let m = lo.abs().max(hi.abs());
        let binade = f32::from_bits((m as f32).to_bits() & 0x7f80_0000);
        let half_ulp = if binade == 0.0 {
            ETA32
        } else {
            f64::from(binade) * REL32
        };
        self.e = up(self.e + half_ulp + ETA32);
        self
    }

    fn clamp(self, lo: f64, hi: f64) -> Self {
        let z = if hi.is_finite() {
            self.min_const(hi)
        } else {
            self
        };
        if lo.is_finite() {
            z.max_const(lo)
        } else {
            z
        }
    }

    /// x / c as x (1/c) with the division's own error charged: |x/c - x fl(1/c)|
    /// <= u |x| / |c| for the exact quotient, and the simulator's fl(x / c) errs by
    /// u |x / c| more; `scale` has charged the rest.
    fn div_const(self, c: f64) -> Self {
        let inv = 1.0 / c;
        let extra = REL * self.mag() / c.abs();
        let mut z = self.scale(inv);
        z.e = up(z.e + extra);
        if !inv.is_finite() || !z.e.is_finite() {
            z.e = f64::INFINITY;
        }
        z
    }

    /// fl(fl(s - v) / h) with s = fl(v + fl(h r)) differs from r by at most
    /// 3.01 u |r| + 1.01 u |s| / h (one rounding in each of the four
    /// operations; module docs), plus underflow: `rate` widened by that, over
    /// every point of the forms.
    fn recovered_rate(new: &Self, _old: &Self, h: f64, rate: &Self) -> Self {
        let ha = h.abs();
        let bound = REL * (rate.mag() + new.mag() / ha) + ETA * (1.0 + 1.0 / ha);
        let mut z = rate.clone();
        z.e = up(z.e + bound);
        if !z.e.is_finite() {
            z.e = f64::INFINITY;
        }
        z
    }

    /// min(a, b) = b + min(a - b, 0): the concave chord of `min_const` on the
    /// difference keeps the correlation of both operands (exact in f64, so
    /// only the enclosure's own operations are charged).
    fn min(&self, rhs: &Self) -> Self {
        let (al, ah) = self.bounds();
        let (bl, bh) = rhs.bounds();
        if ah < bl {
            return self.clone();
        }
        if bh <= al {
            return rhs.clone();
        }
        rhs.add(&self.sub(rhs).min_const(0.0))
    }

    /// The narrower of the chords of `min` and the bounds alone: both
    /// enclose `max(min(self, hi), lo)`, whose bounds follow from the
    /// operands' bounds since it is nondecreasing in each (comparisons of
    /// floats, exact). Where the band cuts the residual's range the bounds
    /// are always narrower (a chord of `min(x, c)` over [l, u] is (2 - s)
    /// times as wide, s its slope); where it does not, the chords return the
    /// residual itself, which keeps its correlations.
    fn kept_in(&self, lo: Option<&Self>, hi: Option<&Self>) -> Self {
        let (rl, rh) = self.bounds();
        let (hl, hh) = hi.map_or((f64::INFINITY, f64::INFINITY), Affine::bounds);
        let (ll, lh) = lo.map_or((f64::NEG_INFINITY, f64::NEG_INFINITY), Affine::bounds);
        if lh <= rl && rh <= hl {
            return self.clone();
        }
        let chord = platoon_model::domain::kept_by_mins(self, lo, hi);
        let (fl, fh) = (rl.min(hl).max(ll), rh.min(hh).max(lh));
        let (cl, ch) = chord.bounds();
        let narrower = fh - fl < ch - cl;
        if !narrower {
            return chord;
        }
        let (c, r) = centre_radius(fl, fh);
        Affine {
            c,
            g: Arc::default(),
            s: 0.0,
            e: up(r),
        }
    }

    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        let (lo, hi) = self.bounds();
        if lo > threshold {
            return then;
        }
        if hi <= threshold {
            return otherwise;
        }
        let (tl, th) = then.bounds();
        let (ol, oh) = otherwise.bounds();
        let (c, r) = centre_radius(tl.min(ol), th.max(oh));
        Affine {
            c,
            g: Arc::default(),
            s: 0.0,
            e: up(r),
        }
    }

    fn inf(&self) -> f64 {
        self.bounds().0
    }

    fn sup(&self) -> f64 {
        self.bounds().1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(a: &Affine, eps: &[f64]) -> f64 {
        a.c + a.g.iter().zip(eps).map(|(g, e)| g * e).sum::<f64>()
    }

    #[test]
    fn linear_ops_are_exact_up_to_rounding() {
        let x = Affine::symbol(0, 1.0, 3.0); // 2 + ε0
        let y = Affine::symbol(1, -1.0, 1.0); // ε1
        let z = Affine::lin2(2.0, &x, -3.0, &y).axpy(0.5, &x).add_const(1.0);
        // z = 2x - 3y + 0.5x + 1 = 2.5 x - 3 y + 1
        assert_eq!(z.c, 6.0);
        assert!(
            (z.g[0] - 2.5).abs() < 1e-15 && (z.g[1] + 3.0).abs() < 1e-15,
            "{:?}",
            z.g
        );
        let (lo, hi) = z.bounds();
        assert!(lo <= 6.0 - 5.5 && lo > 0.5 - 1e-12, "{lo}");
        assert!((11.5..11.5 + 1e-12).contains(&hi), "{hi}");
        // x - x is exactly zero in an affine form (no wrapping), unlike intervals.
        let d = x.sub(&x);
        assert!(d.radius() < 1e-14);
    }

    #[test]
    fn f64_results_of_sampled_points_are_inside() {
        let x = Affine::symbol(0, 0.1, 0.7);
        let y = Affine::symbol(1, -3.3, 1e6);
        let z = Affine::lin2(0.1, &x, 1.0 / 3.0, &y)
            .axpy(-0.7, &x)
            .mul(&x)
            .round_f32()
            .clamp(-1e4, 3e4);
        for i in 0..=20 {
            for k in 0..=20 {
                let (e0, e1) = (-1.0 + i as f64 / 10.0, -1.0 + k as f64 / 10.0);
                let xv = x.c + x.g[0] * e0;
                let yv = y.c + y.g[1] * e1;
                let sim = ((((0.1 * xv + (1.0 / 3.0) * yv) + (-0.7) * xv) * xv) as f32 as f64)
                    .clamp(-1e4, 3e4);
                let (lo, hi) = z.bounds();
                assert!(lo <= sim && sim <= hi, "{sim} not in [{lo}, {hi}]");
                let _ = at(&z, &[e0, e1]);
            }
        }
    }

    #[test]
    fn clamp_chords_enclose() {
        let x = Affine::symbol(0, -5.0, 5.0);
        for (lo, hi) in [
            (-2.0, 3.0),
            (f64::NEG_INFINITY, 1.0),
            (-1.0, f64::INFINITY),
            (6.0, 7.0),
            (-9.0, -6.0),
        ] {
            let z = x.clone().clamp(lo, hi);
            let (zl, zh) = z.bounds();
            for i in 0..=100 {
                let e = -1.0 + i as f64 / 50.0;
                let v = (x.c + x.g[0] * e).clamp(lo, hi);
                let mine = z.c + z.coefficient(0) * e;
                assert!(
                    (v - mine).abs() <= z.e * 1.0000001 + 1e-12,
                    "clamp({lo},{hi}) at {e}: {v} vs {mine} ± {}",
                    z.e
                );
                assert!(zl <= v && v <= zh);
            }
        }
    }

    #[test]
    fn a_residual_kept_in_its_band_is_enclosed_by_its_bounds_when_the_band_cuts_it() {
        let r = Affine::symbol(0, -1.0, 39.0);
        let (lo, hi) = (Affine::constant(-3.0), Affine::constant(3.0));
        let k = r.kept_in(Some(&lo), Some(&hi));
        let (kl, kh) = k.bounds();
        for i in 0..=200 {
            let e = -1.0 + i as f64 / 100.0;
            let v = (r.c + r.g[0] * e).clamp(-3.0, 3.0);
            let mine = k.c + k.coefficient(0) * e;
            assert!(
                (v - mine).abs() <= k.e * 1.0000001 + 1e-12,
                "{e}: {v} vs {mine}"
            );
            assert!(kl <= v && v <= kh);
        }
        // [-1, 3], four metres wide, where the chords of `min` give about 7.6.
        assert!(
            kh - kl < 4.0 + 1e-9 && kl <= -1.0 && kh >= 3.0,
            "[{kl}, {kh}]"
        );
        let chord = platoon_model::domain::kept_by_mins(&r, Some(&lo), Some(&hi)).bounds();
        assert!(chord.1 - chord.0 > 7.0, "{chord:?}");
        // A residual within the band is kept as it is, correlations and all.
        let within = Affine::symbol(0, -2.5, 2.5);
        assert_eq!(within.kept_in(Some(&lo), Some(&hi)), within);
    }
}
