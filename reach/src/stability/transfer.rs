//! From a vehicle's state-space model and a law's Jacobian to the transfer
//! Gamma between consecutive cars, and its squared magnitude on the unit
//! circle (as a polynomial in x = cos(w h)) or the imaginary axis (in w²),
//! all in exact rationals.
//!
//! A car's law commands `U_i = K_own . y_i + K_prec . y_{i-1} (+ K_leader . y_0)`,
//! where `y = (x, v, a, u)` and each car's vehicle gives `y = G U` with
//! `G = n / d`. Hence `U_i / U_{i-1} = K_prec G / (1 - K_own G)`:
//! `Gamma = (K_prec . n) / (d - K_own . n)`. The leader's terms, common to
//! consecutive followers, cancel in the difference `U_i - U_{i-1}`, so the
//! same Gamma is the transfer of spacing errors for laws that read the leader.

use super::int::{self, IPoly};
use super::poly::{chebyshev, ratio, Poly, Q};
use num_bigint::BigInt;
use num_traits::{One, Zero};

/// A linear vehicle: `w' = A w + b U` (next state, or derivative), and the
/// four quantities `y_q = c_q . w + d_q U` the laws read.
#[derive(Clone, Debug)]
pub struct Vehicle {
    pub a: Vec<Vec<Q>>,
    pub b: Vec<Q>,
    pub c: [Vec<Q>; 4],
    pub d: [Q; 4],
}

type Mat = Vec<Vec<Q>>;

fn mat_mul(a: &Mat, b: &Mat) -> Mat {
    let n = a.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).fold(Q::zero(), |s, k| s + &a[i][k] * &b[k][j]))
                .collect()
        })
        .collect()
}

fn dot(a: &[Q], b: &[Q]) -> Q {
    a.iter().zip(b).fold(Q::zero(), |s, (x, y)| s + x * y)
}

/// The characteristic polynomial det(zI - A) and the matrices M_k with
/// adj(zI - A) = sum_k M_k z^(n-k) (Faddeev-LeVerrier, exact).
pub fn faddeev(a: &Mat) -> (Poly, Vec<Mat>) {
    let n = a.len();
    let mut c = vec![Q::zero(); n + 1];
    c[n] = Q::one();
    let mut ms = Vec::with_capacity(n);
    let mut m = vec![vec![Q::zero(); n]; n];
    for k in 1..=n {
        let am = mat_mul(a, &m);
        m = am;
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += &c[n - k + 1];
        }
        let am = mat_mul(a, &m);
        let tr = (0..n).fold(Q::zero(), |s, i| s + &am[i][i]);
        c[n - k] = -tr / ratio(k as i64, 1);
        ms.push(m.clone());
    }
    (Poly::new(c), ms)
}

impl Vehicle {
    /// `d` and the numerators `n_q` of `y_q = (n_q / d) U`.
    pub fn transfer(&self) -> (Poly, [Poly; 4]) {
        let (d, ms) = faddeev(&self.a);
        let n = self.a.len();
        let num = |q: usize| {
            let coeffs: Vec<Q> = (0..=n)
                .map(|p| {
                    // z^p comes from M_k with n - k = p.
                    if p == n {
                        Q::zero()
                    } else {
                        let mk = &ms[n - p - 1];
                        let mb: Vec<Q> = mk.iter().map(|row| dot(row, &self.b)).collect();
                        dot(&self.c[q], &mb)
                    }
                })
                .collect();
            Poly::new(coeffs).add(&d.scale(&self.d[q]))
        };
        (d.clone(), [num(0), num(1), num(2), num(3)])
    }
}

type IMat = Vec<Vec<BigInt>>;

/// [`faddeev`] of an integer matrix: the characteristic polynomial's
/// coefficients are integers and each division by k is exact.
fn faddeev_int(a: &IMat) -> (IPoly, Vec<IMat>) {
    let n = a.len();
    let mul = |x: &IMat, y: &IMat| -> IMat {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).fold(BigInt::zero(), |s, k| s + &x[i][k] * &y[k][j]))
                    .collect()
            })
            .collect()
    };
    let mut c = vec![BigInt::zero(); n + 1];
    c[n] = BigInt::from(1);
    let mut ms: Vec<IMat> = Vec::with_capacity(n);
    let mut m: IMat = vec![vec![BigInt::zero(); n]; n];
    for k in 1..=n {
        m = mul(a, &m);
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += &c[n - k + 1];
        }
        let am = mul(a, &m);
        let tr = (0..n).fold(BigInt::zero(), |s, i| s + &am[i][i]);
        c[n - k] = -tr / BigInt::from(k);
        ms.push(m.clone());
    }
    (c, ms)
}

impl Vehicle {
    /// [`Vehicle::transfer`] scaled by one positive factor to integer
    /// coefficients, computed on integers: with A = Â / L, b = b̂ / L_b and
    /// c, d = ĉ, d̂ / L_c, D(z) = L_b L_c p̂(L z) and
    /// N_q(z) = L sum_k (ĉ_q M̂_k b̂) (L z)^(n-k) + L_b d̂_q p̂(L z).
    pub fn transfer_int(&self) -> (Poly, [Poly; 4]) {
        let scale_of = |xs: &mut dyn Iterator<Item = &Q>| int::common_scale(xs).to_integer();
        let l = scale_of(&mut self.a.iter().flatten());
        let lb = scale_of(&mut self.b.iter());
        let lc = scale_of(&mut self.c.iter().flatten().chain(self.d.iter()));
        let ints = |v: &[Q], k: &BigInt| -> Vec<BigInt> {
            v.iter()
                .map(|x| (x * Q::from_integer(k.clone())).to_integer())
                .collect()
        };
        let a: IMat = self.a.iter().map(|r| ints(r, &l)).collect();
        let b = ints(&self.b, &lb);
        let (p, ms) = faddeev_int(&a);
        let n = a.len();
        let powers: Vec<BigInt> = (0..=n)
            .scan(BigInt::from(1), |acc, _| {
                let v = acc.clone();
                *acc *= &l;
                Some(v)
            })
            .collect();
        let p_at_lz: IPoly = p.iter().zip(&powers).map(|(c, w)| c * w).collect();
        let den = int::scale(&p_at_lz, &(&lb * &lc));
        let num = |q: usize| -> IPoly {
            let cq = ints(&self.c[q], &lc);
            let dq = (&self.d[q] * Q::from_integer(lc.clone())).to_integer();
            let mut coeffs = vec![BigInt::zero(); n + 1];
            for (k, mk) in ms.iter().enumerate() {
                // M̂_{k+1} multiplies (L z)^(n-k-1).
                let mb: Vec<BigInt> = mk
                    .iter()
                    .map(|row| {
                        row.iter()
                            .zip(&b)
                            .fold(BigInt::zero(), |s, (x, y)| s + x * y)
                    })
                    .collect();
                let v = cq
                    .iter()
                    .zip(&mb)
                    .fold(BigInt::zero(), |s, (x, y)| s + x * y);
                coeffs[n - k - 1] = &l * v * &powers[n - k - 1];
            }
            int::add(&coeffs, &int::scale(&p_at_lz, &(&lb * dq)))
        };
        (
            int::to_poly(&den),
            std::array::from_fn(|q| int::to_poly(&num(q))),
        )
    }
}

/// Gamma = N / D for a vehicle and a law's own and predecessor gains, with D
/// the car's closed-loop characteristic polynomial (before any cancellation:
/// its roots decide the car's internal stability).
pub fn gamma(v: &Vehicle, own: &[Q; 4], prec: &[Q; 4]) -> (Poly, Poly) {
    gamma_from(&v.transfer(), own, prec)
}

/// [`gamma`] from the vehicle's transfer `(d, n_q)`.
pub fn gamma_from((d, n): &(Poly, [Poly; 4]), own: &[Q; 4], prec: &[Q; 4]) -> (Poly, Poly) {
    let weigh = |k: &[Q; 4]| {
        n.iter()
            .zip(k)
            .fold(Poly::zero(), |s, (p, c)| s.add(&p.scale(c)))
    };
    (weigh(prec), d.sub(&weigh(own)))
}

/// N / D with their common factor removed, D monic.
pub fn reduced(num: &Poly, den: &Poly) -> (Poly, Poly) {
    let g = num.gcd(den);
    let (n, d) = if g.is_zero() || g.degree() == 0 {
        (num.clone(), den.clone())
    } else {
        (num.exact_div(&g), den.exact_div(&g))
    };
    let l = d.lead().recip();
    (n.scale(&l), d.scale(&l))
}

/// |p(e^{jw})|² as a polynomial in x = cos w: c_0 + 2 sum c_m T_m(x), with
/// c_m = sum_k p_k p_{k+m}.
pub fn magnitude_on_circle(p: &Poly) -> Poly {
    let c = p.coeffs();
    let t = chebyshev(c.len());
    (0..c.len()).fold(Poly::zero(), |s, m| {
        let cm = (0..c.len() - m).fold(Q::zero(), |s, k| s + &c[k] * &c[k + m]);
        let w = if m == 0 { cm } else { cm * ratio(2, 1) };
        s.add(&t[m].scale(&w))
    })
}

/// |p(jw)|² as a polynomial in y = w²: Re² + y Im², with
/// Re = sum_{k even} p_k (-y)^{k/2} and Im = sum_{k odd} p_k (-y)^{(k-1)/2}.
pub fn magnitude_on_axis(p: &Poly) -> Poly {
    let c = p.coeffs();
    let part = |odd: usize| {
        let coeffs: Vec<Q> = c
            .iter()
            .enumerate()
            .filter(|(k, _)| k % 2 == odd)
            .map(|(k, x)| {
                if (k / 2) % 2 == 0 {
                    x.clone()
                } else {
                    -x.clone()
                }
            })
            .collect();
        Poly::new(coeffs)
    };
    let (re, im) = (part(0), part(1));
    re.mul(&re).add(&im.mul(&im).shift(1))
}

/// [`magnitude_on_circle`] on integers (Chebyshev's T_m are integer).
pub fn magnitude_on_circle_int(c: &IPoly) -> IPoly {
    let t: Vec<IPoly> = chebyshev(c.len()).iter().map(int::to_int).collect();
    (0..c.len()).fold(Vec::new(), |s, m| {
        let cm = (0..c.len() - m).fold(BigInt::zero(), |s, k| s + &c[k] * &c[k + m]);
        let w = if m == 0 { cm } else { cm * 2 };
        int::add(&s, &int::scale(&t[m], &w))
    })
}

/// [`magnitude_on_axis`] on integers.
pub fn magnitude_on_axis_int(c: &IPoly) -> IPoly {
    let part = |odd: usize| -> IPoly {
        c.iter()
            .enumerate()
            .filter(|(k, _)| k % 2 == odd)
            .map(|(k, x)| {
                if (k / 2) % 2 == 0 {
                    x.clone()
                } else {
                    -x.clone()
                }
            })
            .collect()
    };
    let (re, im) = (part(0), part(1));
    let mut im2 = int::mul(&im, &im);
    if !im2.is_empty() {
        im2.insert(0, BigInt::zero());
    }
    int::add(&int::mul(&re, &re), &im2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::poly::q;

    fn identity(n: usize) -> Mat {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i == j { Q::one() } else { Q::zero() })
                    .collect()
            })
            .collect()
    }

    fn p(c: &[i64]) -> Poly {
        Poly::new(c.iter().map(|&x| ratio(x, 1)).collect())
    }

    #[test]
    fn faddeev_of_a_companion_matrix() {
        // [[0, 1], [-2, -3]]: det(zI - A) = z^2 + 3z + 2, adj = [[z+3, 1], [-2, z]].
        let a = vec![
            vec![ratio(0, 1), ratio(1, 1)],
            vec![ratio(-2, 1), ratio(-3, 1)],
        ];
        let (d, ms) = faddeev(&a);
        assert_eq!(d, p(&[2, 3, 1]));
        assert_eq!(ms[0], identity(2));
        assert_eq!(ms[1][0], vec![ratio(3, 1), ratio(1, 1)]);
    }

    #[test]
    fn integer_transfer_is_the_rational_one() {
        // A discrete-like vehicle with fractional entries, and a feedthrough.
        let r = |n: i64, d: i64| ratio(n, d);
        let z = || r(0, 1);
        let v = Vehicle {
            a: vec![
                vec![r(1, 1), r(1, 10), z()],
                vec![z(), r(1, 1), r(1, 7)],
                vec![z(), z(), r(5, 6)],
            ],
            b: vec![r(1, 600), r(1, 60), r(1, 6)],
            c: [
                vec![r(1, 1), z(), z()],
                vec![z(), r(1, 1), z()],
                vec![z(), z(), r(1, 1)],
                vec![z(), z(), z()],
            ],
            d: [z(), z(), z(), r(1, 3)],
        };
        let (d, n) = v.transfer();
        let (di, ni) = v.transfer_int();
        let k = di.lead() / d.lead();
        assert_eq!(di, d.scale(&k));
        for q in 0..4 {
            assert_eq!(ni[q], n[q].scale(&k), "{q}");
        }
    }

    #[test]
    fn magnitudes() {
        // |1 + z|² on the circle = 2 + 2 cos w.
        assert_eq!(magnitude_on_circle(&p(&[1, 1])), p(&[2, 2]));
        // |1 + 2s + s²|² on the axis = (1 - w²)² + 4 w².
        assert_eq!(magnitude_on_axis(&p(&[1, 2, 1])), p(&[1, 2, 1]));
        // |s² + s + 1|² = (1 - y)² + y.
        assert_eq!(magnitude_on_axis(&p(&[1, 1, 1])), p(&[1, -1, 1]));
        for c in [&[1i64, 1][..], &[3, -2, 5, 7], &[0, 0, 2]] {
            let x = p(c);
            let i = int::to_int(&x);
            assert_eq!(
                int::to_poly(&magnitude_on_circle_int(&i)),
                magnitude_on_circle(&x)
            );
            assert_eq!(
                int::to_poly(&magnitude_on_axis_int(&i)),
                magnitude_on_axis(&x)
            );
        }
        let _ = q(0.5);
    }

    #[test]
    fn reduction_cancels_common_factors() {
        // (s+1)/((s+1)(s+2)) -> 1/(s+2).
        let (n, d) = reduced(&p(&[1, 1]), &p(&[2, 3, 1]));
        assert_eq!(n, p(&[1]));
        assert_eq!(d, p(&[2, 1]));
    }
}
