//! Exact arithmetic on dyadic rationals m 2^e: every finite f64 is one, and sums
//! and products of them stay dyadic, so the oracles of the rounding bounds need
//! no division and no gcd (a general rational type is ~100 times slower here).

use num_bigint::BigInt;
use num_traits::{Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::ops::{Add, Mul, Neg, Sub};

/// The exact value `m 2^e`.
#[derive(Clone, Debug)]
pub struct Dy {
    m: BigInt,
    e: i64,
}

impl Dy {
    pub fn zero() -> Dy {
        Dy {
            m: BigInt::zero(),
            e: 0,
        }
    }

    /// The exact value of a finite f64 (panics otherwise: an oracle never needs NaN).
    pub fn of(x: f64) -> Dy {
        assert!(x.is_finite(), "Dy::of({x}): not a finite number");
        let bits = x.to_bits();
        let field = ((bits >> 52) & 0x7ff) as i64;
        let frac = (bits & ((1u64 << 52) - 1)) as i64;
        let (mant, e) = if field == 0 {
            (frac, -1074)
        } else {
            (frac | (1i64 << 52), field - 1075)
        };
        let m = BigInt::from(mant);
        Dy {
            m: if x < 0.0 { -m } else { m },
            e,
        }
    }

    /// Both mantissas at the smaller exponent.
    fn aligned(&self, o: &Dy) -> (BigInt, BigInt, i64) {
        let e = self.e.min(o.e);
        (
            &self.m << (self.e - e) as usize,
            &o.m << (o.e - e) as usize,
            e,
        )
    }

    pub fn abs(&self) -> Dy {
        Dy {
            m: self.m.abs(),
            e: self.e,
        }
    }

    pub fn is_negative(&self) -> bool {
        self.m.is_negative()
    }

    /// A nearby f64 (within a few ulps; exact comparisons settle the rest).
    pub fn approx(&self) -> f64 {
        let bits = self.m.bits() as i64;
        let drop = (bits - 62).max(0);
        let top = (&self.m >> drop as usize).to_f64().unwrap_or(0.0);
        let e = self.e + drop;
        // Scale in two halves so that neither factor over- or underflows on its own.
        let h = e / 2;
        top * 2f64.powi(h as i32) * 2f64.powi((e - h) as i32)
    }
}

impl Add for &Dy {
    type Output = Dy;
    fn add(self, o: &Dy) -> Dy {
        let (a, b, e) = self.aligned(o);
        Dy { m: a + b, e }
    }
}

impl Sub for &Dy {
    type Output = Dy;
    fn sub(self, o: &Dy) -> Dy {
        let (a, b, e) = self.aligned(o);
        Dy { m: a - b, e }
    }
}

impl Mul for &Dy {
    type Output = Dy;
    fn mul(self, o: &Dy) -> Dy {
        Dy {
            m: &self.m * &o.m,
            e: self.e + o.e,
        }
    }
}

impl Neg for &Dy {
    type Output = Dy;
    fn neg(self) -> Dy {
        Dy {
            m: -&self.m,
            e: self.e,
        }
    }
}

impl Ord for Dy {
    fn cmp(&self, o: &Dy) -> Ordering {
        let (a, b, _) = self.aligned(o);
        a.cmp(&b)
    }
}

impl PartialOrd for Dy {
    fn partial_cmp(&self, o: &Dy) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl PartialEq for Dy {
    fn eq(&self, o: &Dy) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Dy {}

/// The float32 nearest to the exact value `v`, ties to even (IEEE round to
/// nearest): what a float32 controller computes from it. `v` must be in range.
pub fn rn32(v: &Dy) -> f64 {
    let mut lo = v.approx() as f32;
    assert!(
        lo.is_finite(),
        "rn32: {} is outside the float32 range",
        v.approx()
    );
    while Dy::of(f64::from(lo)) > *v {
        lo = lo.next_down();
    }
    while Dy::of(f64::from(lo.next_up())) <= *v {
        lo = lo.next_up();
    }
    let hi = lo.next_up();
    let dl = v - &Dy::of(f64::from(lo));
    let dh = &Dy::of(f64::from(hi)) - v;
    let pick = match dl.cmp(&dh) {
        Ordering::Less => lo,
        Ordering::Greater => hi,
        Ordering::Equal if lo.to_bits() % 2 == 0 => lo,
        Ordering::Equal => hi,
    };
    f64::from(pick)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two(e: i32) -> f64 {
        2f64.powi(e)
    }

    #[test]
    fn exact_sums_and_products() {
        let (a, b) = (Dy::of(0.1), Dy::of(0.2));
        // 0.1 + 0.2 is not 0.3 in f64, but is exactly the sum of the two f64s.
        assert!(&a + &b != Dy::of(0.3));
        assert!(&a + &b > Dy::of(0.1 + 0.2).min(Dy::of(0.3)));
        assert_eq!(
            &(&Dy::of(1.0) + &Dy::of(f64::EPSILON / 2.0)) - &Dy::of(1.0),
            Dy::of(f64::EPSILON / 2.0)
        );
        assert_eq!(&Dy::of(3.0) * &Dy::of(-0.5), Dy::of(-1.5));
        assert_eq!(Dy::of(f64::from_bits(1)), Dy::of(two(-1074)));
        assert!(&Dy::of(1e300) * &Dy::of(1e-300) > Dy::of(0.5));
        assert!(Dy::of(-2.0).is_negative() && Dy::of(-2.0).abs() == Dy::of(2.0));
        assert_eq!(Dy::zero(), Dy::of(-0.0));
    }

    #[test]
    fn approximations_are_close() {
        for x in [1.0, -0.1, 1e300, 5e-324, 2.2e-308, 123.456] {
            assert_eq!(Dy::of(x).approx(), x);
        }
        let big = &Dy::of(1e300) * &Dy::of(1e300);
        assert_eq!(big.approx(), f64::INFINITY);
    }

    #[test]
    fn rn32_rounds_to_nearest_even() {
        let half = Dy::of(two(-24));
        assert_eq!(rn32(&(&Dy::of(1.0) + &half)), 1.0);
        let above = &(&Dy::of(1.0) + &half) + &Dy::of(two(-200));
        assert_eq!(rn32(&above), 1.0 + two(-23));
        // 1 + 3 ulp/2: between odd 1 + ulp and even 1 + 2 ulp.
        assert_eq!(rn32(&Dy::of(1.0 + 3.0 * two(-24))), 1.0 + two(-22));
        assert_eq!(rn32(&Dy::of(0.1)), 0.1f32 as f64);
        assert_eq!(rn32(&Dy::of(-0.1)), -0.1f32 as f64);
        assert_eq!(rn32(&Dy::of(two(-149))), two(-149));
        assert_eq!(rn32(&Dy::of(two(-151))), 0.0);
    }
}
