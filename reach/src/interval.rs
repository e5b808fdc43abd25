//! The interval domain: one inari interval per value, outward rounded.
//!
//! Outward rounding encloses the exact result, and, because round-to-nearest
//! is monotone, also the f64 result the simulator computes from any operands
//! inside the intervals. The simple baseline: on this model it suffers the
//! wrapping effect (its width grows like |A|^k, A the one-step matrix).

use inari::Interval;
use platoon_model::rigorous::point;
use platoon_model::Domain;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv(pub Interval);

impl Iv {
    pub fn new(lo: f64, hi: f64) -> Iv {
        Iv(Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE))
    }
}

impl Domain for Iv {
    fn constant(c: f64) -> Self {
        Iv(point(c))
    }
    fn enclosing(sim: f64, exact: Interval) -> Self {
        Iv(exact.convex_hull(point(sim)))
    }
    fn add(&self, rhs: &Self) -> Self {
        Iv(self.0 + rhs.0)
    }
    fn sub(&self, rhs: &Self) -> Self {
        Iv(self.0 - rhs.0)
    }
    fn add_const(self, c: f64) -> Self {
        Iv(self.0 + point(c))
    }
    fn scale(self, c: f64) -> Self {
        Iv(point(c) * self.0)
    }
    fn axpy(self, a: f64, x: &Self) -> Self {
        Iv(self.0 + point(a) * x.0)
    }
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        Iv(point(a) * x.0 + point(b) * y.0)
    }
    fn mul(&self, rhs: &Self) -> Self {
        Iv(self.0 * rhs.0)
    }
    fn round_f32(self) -> Self {
        // Round-to-nearest is monotone: every rounded value lies between the rounded bounds.
        if self.0.is_empty() {
            return self;
        }
        let (lo, hi) = platoon_model::rigorous::f32_hull(self.0.inf(), self.0.sup());
        Iv::new(lo, hi)
    }
    fn clamp(self, lo: f64, hi: f64) -> Self {
        if self.0.is_empty() {
            return self;
        }
        Iv::new(self.0.inf().clamp(lo, hi), self.0.sup().clamp(lo, hi))
    }
    fn div_const(self, c: f64) -> Self {
        Iv(self.0 / point(c))
    }
    /// `rate` widened by the rounding of its recovery (see the affine domain's).
    fn recovered_rate(new: &Self, _old: &Self, h: f64, rate: &Self) -> Self {
        let mag = |x: &Iv| x.0.mag();
        let rel = point(4.0 * f64::EPSILON / 2.0 * (1.0 + 1.0 / (1u64 << 28) as f64));
        let ha = point(h.abs());
        let eta = point(9.332636185032189e-302);
        let b = (rel * (point(mag(rate)) + point(mag(new)) / ha)
            + eta * (point(1.0) + point(1.0) / ha))
            .sup();
        Iv(rate.0 + Iv::new(-b, b).0)
    }
    fn min(&self, rhs: &Self) -> Self {
        Iv(self.0.min(rhs.0))
    }
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        if self.0.inf() > threshold {
            then
        } else if self.0.sup() <= threshold {
            otherwise
        } else {
            Iv(then.0.convex_hull(otherwise.0))
        }
    }
    fn inf(&self) -> f64 {
        self.0.inf()
    }
    fn sup(&self) -> f64 {
        self.0.sup()
    }
}
