//! Exact rational arithmetic on f64 values, for oracles of rounding bounds.
//!
//! Every finite f64 is a rational; `q` converts it exactly, so sums and products
//! of converted values are the results of exact arithmetic, and comparing them
//! with a computed enclosure tests the enclosure's claimed error bound itself.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Zero};

pub type Q = BigRational;

/// The exact value of a finite f64 (panics on NaN or infinity: an oracle never needs them).
pub fn q(x: f64) -> Q {
    assert!(x.is_finite(), "q({x}): not a finite number");
    Q::from_float(x).expect("finite floats are rationals")
}

/// 2^e exactly (e may be negative).
pub fn pow2(e: i32) -> Q {
    let p = Q::from_integer(BigInt::one() << e.unsigned_abs());
    if e >= 0 {
        p
    } else {
        p.recip()
    }
}

/// |x|.
pub fn abs(x: &Q) -> Q {
    if *x < Q::zero() {
        -x.clone()
    } else {
        x.clone()
    }
}

/// Whether the exact value `v` lies in the f64 interval `[lo, hi]` (infinite ends allowed).
pub fn inside(v: &Q, lo: f64, hi: f64) -> bool {
    let above = lo == f64::NEG_INFINITY || (lo.is_finite() && q(lo) <= *v);
    let below = hi == f64::INFINITY || (hi.is_finite() && *v <= q(hi));
    above && below
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_are_exact() {
        // 0.1 is not 1/10: its f64 is 3602879701896397 / 2^55.
        assert_eq!(
            q(0.1),
            Q::new(3602879701896397u64.into(), BigInt::one() << 55)
        );
        assert_ne!(q(0.1), Q::new(1.into(), 10.into()));
        assert_eq!(q(-0.5), -pow2(-1));
        assert_eq!(q(f64::from_bits(1)), pow2(-1074));
        assert_eq!(abs(&q(-3.0)), q(3.0));
    }

    #[test]
    fn inside_is_closed_and_exact() {
        let third = Q::new(1.into(), 3.into());
        assert!(inside(&third, 1.0 / 3.0 - 1e-17, 0.34));
        assert!(!inside(&third, 0.34, 1.0));
        assert!(inside(&q(1.0), 1.0, 1.0));
        assert!(inside(&q(1e300), f64::NEG_INFINITY, f64::INFINITY));
        assert!(!inside(&third, 1.0 / 3.0, 1.0 / 3.0));
    }
}
