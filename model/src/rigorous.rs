//! Rigorous enclosures of the few transcendental values the model needs.
//!
//! inari is built without its `gmp` feature (no system libraries), which also
//! removes its elementary functions; the leader's sine profile is enclosed
//! here with a Taylor series in outward-rounded interval arithmetic.

use inari::{const_interval, Interval};

/// `[x, x]`.
pub fn point(x: f64) -> Interval {
    Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE)
}

/// An interval containing `sin(x)` for every real `x` in `x`.
pub fn sin(x: Interval) -> Interval {
    const UNIT: Interval = const_interval!(-1.0, 1.0);
    if x.is_empty() || !x.inf().is_finite() || !x.sup().is_finite() || x.wid() > 1.0 {
        return UNIT;
    }
    // Reduce by a multiple of 2*pi; n is an exact integer, so the enclosure stays rigorous.
    let n = (x.mid() / core::f64::consts::TAU).round();
    if n.abs() > 2f64.powi(52) {
        return UNIT;
    }
    let y = x - point(n) * Interval::TAU;
    if y.mag() > 4.0 {
        return UNIT;
    }
    // Mean-value form: sin(y) in sin(m) + [-r, r] for y in m +- r (|cos| <= 1), with sin(m)
    // by its Taylor series, sum_{j<K} (-1)^j m^(2j+1)/(2j+1)! + R, |R| <= |m|^(2K+1)/(2K+1)!.
    const K: u32 = 15;
    let m = point(y.mid());
    let r = y.rad();
    let m2 = m * m;
    let mut term = m;
    let mut sum = point(0.0);
    for j in 0..K {
        if j % 2 == 0 {
            sum += term;
        } else {
            sum -= term;
        }
        let d = f64::from((2 * j + 2) * (2 * j + 3));
        term = term * m2 / point(d);
    }
    let rem = term.mag() + r;
    let rem = Interval::try_from((-rem, rem)).unwrap_or(UNIT);
    (sum + rem).intersection(UNIT)
}

/// Round-to-nearest float32 of every value in `[lo, hi]` lies in the returned pair (monotonicity).
pub fn f32_hull(lo: f64, hi: f64) -> (f64, f64) {
    (lo as f32 as f64, hi as f32 as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_enclosures_contain_libm_and_are_tight() {
        for k in 0..2000 {
            let t = k as f64 * 0.1;
            let x = 2.0 * core::f64::consts::PI * 0.05 * t;
            let s = sin(point(x));
            assert!(s.wid() < 1e-13, "k={k} width {}", s.wid());
            // libm is faithful to within an ulp; the exact sine is within the enclosure.
            let l = x.sin();
            assert!(
                s.inf() - 2e-16 <= l && l <= s.sup() + 2e-16,
                "k={k}: {l} not in {s:?}"
            );
        }
        let wide = sin(Interval::try_from((0.0, 10.0)).unwrap());
        assert_eq!((wide.inf(), wide.sup()), (-1.0, 1.0));
        let s = sin(point(core::f64::consts::FRAC_PI_2));
        assert!(s.contains(1.0) || s.sup() >= 1.0 - 1e-16);
    }
}
