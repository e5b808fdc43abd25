//! Four f64 lanes in one AVX register ([`F4`]), each operation the f64
//! operation of `Domain for f64` in every lane (the same IEEE operation, so
//! the same bits). Written with the AVX intrinsics because the compiler,
//! given plain arrays, regroups the lanes of different values into vectors
//! (shuffles and stalled loads between every two operations of the step
//! function); without AVX in the build, [`Plain`] arrays, lane by lane.

use core::ops::{Add, Div, Mul, Sub};

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
pub use avx::{Mask4, F4};
/// Four f64 lanes (AVX is not in this build: plain arrays).
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
pub type F4 = Plain;
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
pub type Mask4 = PlainMask;

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod avx {
    use core::arch::x86_64::*;
    use core::ops::{Add, Div, Mul, Sub};

    /// Four f64 in one AVX register.
    #[derive(Clone, Copy, Debug)]
    pub struct F4(__m256d);

    // SAFETY (every `unsafe` below): the build enables AVX (the cfg of this
    // module), so every CPU this binary runs on has it; a load or a store
    // reads or writes exactly the four f64 of the array it is given.
    impl F4 {
        #[inline(always)]
        pub fn load(a: &[f64; 4]) -> Self {
            F4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        pub fn store(self, a: &mut [f64; 4]) {
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            F4(unsafe { _mm256_set1_pd(x) })
        }
        /// `x as f32 as f64` (VCVTPD2PS rounds to nearest even, as `as` does).
        #[inline(always)]
        pub fn round_f32(self) -> Self {
            F4(unsafe { _mm256_cvtps_pd(_mm256_cvtpd_ps(self.0)) })
        }
        /// `if x < y { x } else { y }`: VMINPD's rule exactly (the second
        /// operand on ties, on zeros of either sign and on NaNs).
        #[inline(always)]
        pub fn min(self, y: Self) -> Self {
            F4(unsafe { _mm256_min_pd(self.0, y.0) })
        }
        /// `then` where `self > y`, else `otherwise` (false on NaN, as `>`).
        #[inline(always)]
        pub fn select_gt(self, y: Self, then: Self, otherwise: Self) -> Self {
            let gt = unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, y.0) };
            F4(unsafe { _mm256_blendv_pd(otherwise.0, then.0, gt) })
        }
        /// `then` where `self < y`, else `otherwise` (false on NaN, as `<`).
        #[inline(always)]
        pub fn select_lt(self, y: Self, then: Self, otherwise: Self) -> Self {
            let lt = unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, y.0) };
            F4(unsafe { _mm256_blendv_pd(otherwise.0, then.0, lt) })
        }
        /// The lanes where `lo < x < hi` does not hold (NaN among them).
        #[inline(always)]
        pub fn outside(self, lo: Self, hi: Self) -> Mask4 {
            let low = unsafe { _mm256_cmp_pd::<_CMP_NGT_UQ>(self.0, lo.0) };
            let high = unsafe { _mm256_cmp_pd::<_CMP_NLT_UQ>(self.0, hi.0) };
            Mask4(unsafe { _mm256_or_pd(low, high) })
        }
    }

    /// A condition's truth in four lanes (all ones where true).
    #[derive(Clone, Copy, Debug)]
    pub struct Mask4(__m256d);

    impl Mask4 {
        pub const NONE: Mask4 =
            Mask4(unsafe { std::mem::transmute::<[f64; 4], __m256d>([0.0; 4]) });
        /// Whether it holds in some lane.
        #[inline(always)]
        pub fn any(self) -> bool {
            unsafe { _mm256_movemask_pd(self.0) != 0 }
        }
    }

    impl std::ops::BitOr for Mask4 {
        type Output = Mask4;
        #[inline(always)]
        fn bitor(self, y: Mask4) -> Mask4 {
            Mask4(unsafe { _mm256_or_pd(self.0, y.0) })
        }
    }

    impl Add for F4 {
        type Output = F4;
        #[inline(always)]
        fn add(self, y: F4) -> F4 {
            F4(unsafe { _mm256_add_pd(self.0, y.0) })
        }
    }
    impl Sub for F4 {
        type Output = F4;
        #[inline(always)]
        fn sub(self, y: F4) -> F4 {
            F4(unsafe { _mm256_sub_pd(self.0, y.0) })
        }
    }
    impl Mul for F4 {
        type Output = F4;
        #[inline(always)]
        fn mul(self, y: F4) -> F4 {
            F4(unsafe { _mm256_mul_pd(self.0, y.0) })
        }
    }
    impl Div for F4 {
        type Output = F4;
        #[inline(always)]
        fn div(self, y: F4) -> F4 {
            F4(unsafe { _mm256_div_pd(self.0, y.0) })
        }
    }
}

/// Four f64, lane by lane: [`F4`] without AVX, and its reference in tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plain(pub [f64; 4]);

impl Plain {
    #[inline(always)]
    fn zip(self, y: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let ([a, b, c, d], [e, g, h, i]) = (self.0, y.0);
        Plain([f(a, e), f(b, g), f(c, h), f(d, i)])
    }
    #[inline(always)]
    pub fn load(a: &[f64; 4]) -> Self {
        Plain(*a)
    }
    #[inline(always)]
    pub fn store(self, a: &mut [f64; 4]) {
        *a = self.0
    }
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Plain([x; 4])
    }
    #[inline(always)]
    pub fn round_f32(self) -> Self {
        let [a, b, c, d] = self.0;
        Plain([
            a as f32 as f64,
            b as f32 as f64,
            c as f32 as f64,
            d as f32 as f64,
        ])
    }
    #[inline(always)]
    pub fn min(self, y: Self) -> Self {
        self.zip(y, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    pub fn select_gt(self, y: Self, then: Self, otherwise: Self) -> Self {
        let pick = |l: usize| {
            if self.0[l] > y.0[l] {
                then.0[l]
            } else {
                otherwise.0[l]
            }
        };
        Plain([pick(0), pick(1), pick(2), pick(3)])
    }
    #[inline(always)]
    pub fn select_lt(self, y: Self, then: Self, otherwise: Self) -> Self {
        let pick = |l: usize| {
            if self.0[l] < y.0[l] {
                then.0[l]
            } else {
                otherwise.0[l]
            }
        };
        Plain([pick(0), pick(1), pick(2), pick(3)])
    }
    #[inline(always)]
    pub fn outside(self, lo: Self, hi: Self) -> PlainMask {
        PlainMask(core::array::from_fn(|l| {
            !(lo.0[l] < self.0[l] && self.0[l] < hi.0[l])
        }))
    }
}

/// A condition's truth in four lanes.
#[derive(Clone, Copy, Debug)]
pub struct PlainMask([bool; 4]);

impl PlainMask {
    pub const NONE: PlainMask = PlainMask([false; 4]);
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.contains(&true)
    }
}

impl std::ops::BitOr for PlainMask {
    type Output = PlainMask;
    #[inline(always)]
    fn bitor(self, y: PlainMask) -> PlainMask {
        PlainMask(core::array::from_fn(|l| self.0[l] | y.0[l]))
    }
}

impl Add for Plain {
    type Output = Plain;
    #[inline(always)]
    fn add(self, y: Plain) -> Plain {
        self.zip(y, |a, b| a + b)
    }
}
impl Sub for Plain {
    type Output = Plain;
    #[inline(always)]
    fn sub(self, y: Plain) -> Plain {
        self.zip(y, |a, b| a - b)
    }
}
impl Mul for Plain {
    type Output = Plain;
    #[inline(always)]
    fn mul(self, y: Plain) -> Plain {
        self.zip(y, |a, b| a * b)
    }
}
impl Div for Plain {
    type Output = Plain;
    #[inline(always)]
    fn div(self, y: Plain) -> Plain {
        self.zip(y, |a, b| a / b)
    }
}

/// The smallest lane (NaN if any lane is NaN: nothing is known then): a
/// batch's [`platoon_model::Domain::inf`].
pub(crate) fn least(lanes: &[f64]) -> f64 {
    let pick = |m: f64, &x: &f64| if x < m || x.is_nan() { x } else { m };
    lanes.iter().fold(f64::INFINITY, pick)
}

/// The largest lane (NaN if any lane is NaN): a batch's
/// [`platoon_model::Domain::sup`].
pub(crate) fn greatest(lanes: &[f64]) -> f64 {
    let pick = |m: f64, &x: &f64| if x > m || x.is_nan() { x } else { m };
    lanes.iter().fold(f64::NEG_INFINITY, pick)
}

/// Each operation is `Domain for f64`'s in every lane, in its evaluation
/// order (the same IEEE operations): the one definition of a model value on
/// four lanes, which [`crate::batch::Lanes`] applies register by register.
macro_rules! domain_on_four_lanes {
    ($t:ty) => {
        impl platoon_model::Domain for $t {
            #[inline(always)]
            fn on_stealthy_run(msg: &Self, _residual: &Self, _kept: &Self) -> Self {
                *msg
            }
            #[inline(always)]
            fn constant(c: f64) -> Self {
                <$t>::splat(c)
            }
            #[inline(always)]
            fn enclosing(sim: f64, _exact: inari::Interval) -> Self {
                <$t>::splat(sim)
            }
            #[inline(always)]
            fn add(&self, rhs: &Self) -> Self {
                *self + *rhs
            }
            #[inline(always)]
            fn sub(&self, rhs: &Self) -> Self {
                *self - *rhs
            }
            #[inline(always)]
            fn add_const(self, c: f64) -> Self {
                self + <$t>::splat(c)
            }
            #[inline(always)]
            fn scale(self, c: f64) -> Self {
                <$t>::splat(c) * self
            }
            #[inline(always)]
            fn axpy(self, a: f64, x: &Self) -> Self {
                self + <$t>::splat(a) * *x
            }
            #[inline(always)]
            fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
                <$t>::splat(a) * *x + <$t>::splat(b) * *y
            }
            #[inline(always)]
            fn mul(&self, rhs: &Self) -> Self {
                *self * *rhs
            }
            #[inline(always)]
            fn round_f32(self) -> Self {
                <$t>::round_f32(self)
            }
            /// `lo` below `lo`, else `hi` above `hi`, else the value (a NaN stays).
            #[inline(always)]
            fn clamp(self, lo: f64, hi: f64) -> Self {
                let (lo, hi) = (<$t>::splat(lo), <$t>::splat(hi));
                self.select_lt(lo, lo, self.select_gt(hi, hi, self))
            }
            #[inline(always)]
            fn div_const(self, c: f64) -> Self {
                self / <$t>::splat(c)
            }
            #[inline(always)]
            fn recovered_rate(new: &Self, old: &Self, h: f64, _rate: &Self) -> Self {
                (*new - *old) / <$t>::splat(h)
            }
            #[inline(always)]
            fn min(&self, rhs: &Self) -> Self {
                <$t>::min(*self, *rhs)
            }
            #[inline(always)]
            fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
                <$t>::select_gt(*self, <$t>::splat(threshold), then, otherwise)
            }
            fn inf(&self) -> f64 {
                let mut a = [0.0; 4];
                self.store(&mut a);
                least(&a)
            }
            fn sup(&self) -> f64 {
                let mut a = [0.0; 4];
                self.store(&mut a);
                greatest(&a)
            }
        }
    };
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
domain_on_four_lanes!(F4);
domain_on_four_lanes!(Plain);

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(x: F4) -> [u64; 4] {
        let mut a = [0.0; 4];
        x.store(&mut a);
        a.map(f64::to_bits)
    }

    /// Every operation of `F4` gives the bits of `Plain`'s, which are f64's.
    #[test]
    fn f4_is_f64_lane_by_lane() {
        let odd = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1e-310,
            -1e-40,
            3.4028235677973366e38,
            3.4028235e38 * 1.5,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1.0 + f64::EPSILON,
            0.30000001192092896,
            -7.0e-46,
        ];
        let fours: Vec<[f64; 4]> = odd
            .iter()
            .flat_map(|&a| odd.iter().map(move |&b| [a, b, -a, b * 0.5]))
            .collect();
        for x in &fours {
            for y in fours.iter().step_by(7) {
                let (f, g, p, q) = (F4::load(x), F4::load(y), Plain::load(x), Plain::load(y));
                let same = |a: F4, b: Plain| {
                    let b = b.0.map(f64::to_bits);
                    // NaN payloads aside (`as` and the vector unit may differ there).
                    bits(a).iter().zip(&b).all(|(a, b)| {
                        a == b || (f64::from_bits(*a).is_nan() && f64::from_bits(*b).is_nan())
                    })
                };
                assert!(same(f + g, p + q), "{x:?} + {y:?}");
                assert!(same(f - g, p - q), "{x:?} - {y:?}");
                assert!(same(f * g, p * q), "{x:?} * {y:?}");
                assert!(same(f / g, p / q), "{x:?} / {y:?}");
                assert!(same(f.min(g), p.min(q)), "min {x:?} {y:?}");
                assert!(same(f.round_f32(), p.round_f32()), "round {x:?}");
                let (t, o) = (F4::splat(1.0), F4::splat(2.0));
                let (pt, po) = (Plain::splat(1.0), Plain::splat(2.0));
                assert!(same(f.select_gt(g, t, o), p.select_gt(q, pt, po)));
                assert!(same(f.select_lt(g, t, o), p.select_lt(q, pt, po)));
            }
        }
        assert_eq!(
            Plain::load(&[0.1, 1e300, -0.0, 2.0]).round_f32().0[0],
            0.1f32 as f64
        );
    }
}
