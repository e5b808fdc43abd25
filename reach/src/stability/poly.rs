//! Univariate polynomials with exact rational coefficients, and the exact
//! decisions the string-stability check rests on: Sturm root counts,
//! the odd-multiplicity part (Yun's square-free factorisation), the
//! Schur-Cohn and Routh tests, and "is P <= 0 everywhere on [a, b]".
//! Exact because a frequency grid (or floats) can miss a narrow peak of
//! |Gamma| and cannot decide the touching |Gamma(0)| = 1 of every platoon.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// An exact rational.
pub type Q = BigRational;

/// The rational equal to the double `x` (every finite double is one).
pub fn q(x: f64) -> Q {
    Q::from_float(x).expect("a finite double")
}

/// The rational `n / d`.
pub fn ratio(n: i64, d: i64) -> Q {
    Q::new(BigInt::from(n), BigInt::from(d))
}

/// The nearest double to `x` (for reports; decisions never use it).
pub fn f(x: &Q) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

/// A polynomial, coefficients from the constant term up; no trailing zeros.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Poly(Vec<Q>);

impl Poly {
    pub fn new(mut c: Vec<Q>) -> Self {
        while c.last().is_some_and(|x| x.is_zero()) {
            c.pop();
        }
        Poly(c)
    }
    pub fn zero() -> Self {
        Poly(Vec::new())
    }
    pub fn constant(c: Q) -> Self {
        Poly::new(vec![c])
    }
    /// `x - r`.
    pub fn linear_root(r: Q) -> Self {
        Poly::new(vec![-r, Q::one()])
    }
    pub fn from_f64(c: &[f64]) -> Self {
        Poly::new(c.iter().map(|&x| q(x)).collect())
    }
    pub fn coeffs(&self) -> &[Q] {
        &self.0
    }
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }
    /// Degree; 0 for the zero polynomial too.
    pub fn degree(&self) -> usize {
        self.0.len().saturating_sub(1)
    }
    pub fn lead(&self) -> Q {
        self.0.last().cloned().unwrap_or_else(Q::zero)
    }
    pub fn coeff(&self, k: usize) -> Q {
        self.0.get(k).cloned().unwrap_or_else(Q::zero)
    }
    /// Horner's value at `x`.
    pub fn eval(&self, x: &Q) -> Q {
        self.0.iter().rev().fold(Q::zero(), |acc, c| acc * x + c)
    }
    pub fn add(&self, o: &Poly) -> Poly {
        let n = self.0.len().max(o.0.len());
        Poly::new((0..n).map(|k| self.coeff(k) + o.coeff(k)).collect())
    }
    pub fn sub(&self, o: &Poly) -> Poly {
        self.add(&o.scale(&-Q::one()))
    }
    pub fn scale(&self, c: &Q) -> Poly {
        Poly::new(self.0.iter().map(|x| x * c).collect())
    }
    pub fn mul(&self, o: &Poly) -> Poly {
        if self.is_zero() || o.is_zero() {
            return Poly::zero();
        }
        let mut c = vec![Q::zero(); self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in o.0.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(c)
    }
    /// `self * x^k`.
    pub fn shift(&self, k: usize) -> Poly {
        let mut c = vec![Q::zero(); k];
        c.extend(self.0.iter().cloned());
        Poly::new(c)
    }
    pub fn derivative(&self) -> Poly {
        Poly::new(
            self.0
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, c)| c * Q::from_integer(BigInt::from(k)))
                .collect(),
        )
    }
    /// Quotient and remainder of the division by `d` (nonzero).
    pub fn div_rem(&self, d: &Poly) -> (Poly, Poly) {
        assert!(!d.is_zero(), "division by the zero polynomial");
        let mut r = self.0.clone();
        let dl = d.lead();
        let dn = d.degree();
        if r.len() < d.0.len() {
            return (Poly::zero(), self.clone());
        }
        let mut qc = vec![Q::zero(); r.len() - dn];
        for k in (0..qc.len()).rev() {
            let c = &r[k + dn] / &dl;
            if !c.is_zero() {
                for (j, dj) in d.0.iter().enumerate() {
                    r[k + j] -= &c * dj;
                }
            }
            qc[k] = c;
        }
        r.truncate(dn);
        (Poly::new(qc), Poly::new(r))
    }
    /// Divided by its leading coefficient's absolute value (a positive factor:
    /// signs, hence Sturm counts, are kept; coefficients stay small).
    pub fn normalized(&self) -> Poly {
        if self.is_zero() {
            return Poly::zero();
        }
        let l = self.lead().abs();
        self.scale(&l.recip())
    }
    /// The monic greatest common divisor.
    pub fn gcd(&self, o: &Poly) -> Poly {
        let (mut a, mut b) = (self.clone(), o.clone());
        while !b.is_zero() {
            let r = a.div_rem(&b).1.normalized();
            a = b;
            b = r;
        }
        if a.is_zero() {
            return a;
        }
        let l = a.lead();
        a.scale(&l.recip())
    }
    /// `self` over `d`, which must divide it exactly.
    pub fn exact_div(&self, d: &Poly) -> Poly {
        let (quot, rem) = self.div_rem(d);
        debug_assert!(rem.is_zero(), "inexact division");
        quot
    }
}

/// The product of the factors of odd multiplicity of `p` (Yun), with `p`'s
/// sign: `p = S * E` with `E >= 0` everywhere, so `p <= 0` exactly where
/// `S <= 0` (up to finitely many points), and `S` is square-free.
pub fn odd_part(p: &Poly) -> Poly {
    if p.degree() == 0 {
        return p.clone();
    }
    let lead = p.lead();
    let dp = p.derivative();
    let a0 = p.gcd(&dp);
    if a0.degree() == 0 {
        return p.clone();
    }
    let mut b = p.exact_div(&a0);
    let mut c = dp.exact_div(&a0);
    let mut d = c.sub(&b.derivative());
    let mut odd = Poly::constant(Q::one());
    let mut i = 1usize;
    while b.degree() > 0 {
        let a = b.gcd(&d);
        if i % 2 == 1 {
            odd = odd.mul(&a);
        }
        b = b.exact_div(&a);
        c = d.exact_div(&a);
        d = c.sub(&b.derivative());
        i += 1;
    }
    let l = odd.lead();
    odd.scale(&(lead.signum() / l.abs()))
}

/// A Sturm sequence of a square-free polynomial (each remainder normalised
/// by a positive factor).
pub fn sturm(p: &Poly) -> Vec<Poly> {
    let mut seq = vec![p.clone(), p.derivative()];
    while !seq[seq.len() - 1].is_zero() {
        let n = seq.len();
        let r = seq[n - 2].div_rem(&seq[n - 1]).1;
        seq.push(r.scale(&-Q::one()).normalized());
    }
    seq.pop();
    seq
}

fn variations(signs: impl Iterator<Item = i8>) -> usize {
    let mut last = 0i8;
    let mut n = 0;
    for s in signs.filter(|&s| s != 0) {
        if last != 0 && s != last {
            n += 1;
        }
        last = s;
    }
    n
}

fn sign(x: &Q) -> i8 {
    if x.is_positive() {
        1
    } else if x.is_negative() {
        -1
    } else {
        0
    }
}

/// Number of distinct roots of the square-free `p` in the open interval
/// `(a, b)`, where neither `a` nor `b` is a root (Sturm's theorem).
pub fn roots_between(seq: &[Poly], a: &Q, b: &Q) -> usize {
    let va = variations(seq.iter().map(|p| sign(&p.eval(a))));
    let vb = variations(seq.iter().map(|p| sign(&p.eval(b))));
    va.saturating_sub(vb)
}

/// `p` with its roots at `a` and `b` divided out (they are allowed: only
/// interior roots decide a sign change).
fn without_endpoint_roots(p: &Poly, a: &Q, b: &Q) -> Poly {
    let mut p = p.clone();
    for r in [a, b] {
        while !p.is_zero() && p.eval(r).is_zero() {
            p = p.exact_div(&Poly::linear_root(r.clone()));
        }
    }
    p
}

/// Whether `p <= 0` at every point of `[a, b]` (a < b), decided exactly.
/// `p <= 0` there iff its odd part `S` has no root inside and is negative
/// at the midpoint (a square-free `S` changes sign at each of its roots).
/// The common case (square-free but for roots at the ends) runs on integer
/// coefficients ([`crate::stability::int`]), far cheaper than rationals.
pub fn nonpositive_on(p: &Poly, a: &Q, b: &Q) -> bool {
    if p.is_zero() {
        return true;
    }
    if let Some(answer) = super::int::nonpositive_on(p, a, b) {
        return answer;
    }
    nonpositive_on_rational(p, a, b)
}

/// [`nonpositive_on`] through Yun's odd part, in rationals (any `p`).
pub fn nonpositive_on_rational(p: &Poly, a: &Q, b: &Q) -> bool {
    if p.is_zero() {
        return true;
    }
    let s = odd_part(p);
    let t = without_endpoint_roots(&s, a, b);
    if t.degree() > 0 && roots_between(&sturm(&t), a, b) > 0 {
        return false;
    }
    let mid = (a + b) / Q::from_integer(BigInt::from(2));
    s.eval(&mid).is_negative()
}

/// A rational point of `[a, b]` where `p > 0`, if there is one: bisection
/// pruned by Sturm counts of the odd part (a positive stretch of `p` lies
/// between two roots of `S`, or between an endpoint and one).
pub fn positive_point(p: &Poly, a: &Q, b: &Q) -> Option<Q> {
    if nonpositive_on(p, a, b) {
        return None;
    }
    let mut stack = vec![(a.clone(), b.clone())];
    let two = Q::from_integer(BigInt::from(2));
    while let Some((l, r)) = stack.pop() {
        for x in [&l, &r] {
            if p.eval(x).is_positive() {
                return Some(x.clone());
            }
        }
        if !nonpositive_on(p, &l, &r) {
            let m = (&l + &r) / &two;
            stack.push((m.clone(), r));
            stack.push((l, m));
        }
    }
    None
}

/// A bound `B > 0` with every real root of `p` in `(-B, B)` (Cauchy).
pub fn root_bound(p: &Poly) -> Q {
    let l = p.lead().abs();
    let m =
        p.0.iter()
            .map(|c| c.abs() / &l)
            .fold(Q::zero(), |a, c| a.max(c));
    m + Q::one()
}

/// Whether every root of `p` lies strictly inside the unit circle
/// (Schur-Cohn: |p(0)| < |lead|, then the reduced polynomial
/// (lead p - p(0) p*) / z of one degree less).
pub fn schur_stable(p: &Poly) -> bool {
    let mut p = p.clone();
    while p.degree() > 0 {
        let (a0, an) = (p.coeff(0), p.lead());
        if a0.abs() >= an.abs() {
            return false;
        }
        let rev = Poly::new(p.0.iter().rev().cloned().collect());
        let reduced = p.scale(&an).sub(&rev.scale(&a0));
        p = Poly::new(reduced.0[1..].to_vec()).normalized();
    }
    !p.is_zero()
}

/// Whether every root of `p` lies strictly in the left half-plane (Routh:
/// every entry of the first column nonzero and of one sign).
pub fn hurwitz_stable(p: &Poly) -> bool {
    if p.is_zero() {
        return false;
    }
    let c: Vec<Q> = p.0.iter().rev().cloned().collect();
    let row = |k: usize| -> Vec<Q> { c.iter().skip(k).step_by(2).cloned().collect() };
    let (mut prev, mut cur) = (row(0), row(1));
    let s = sign(&prev[0]);
    for _ in 0..p.degree() {
        if cur.is_empty() || sign(&cur[0]) != s {
            return false;
        }
        let next: Vec<Q> = (0..prev.len().saturating_sub(1))
            .map(|j| {
                let b = cur.get(j + 1).cloned().unwrap_or_else(Q::zero);
                (&cur[0] * &prev[j + 1] - &prev[0] * b) / &cur[0]
            })
            .collect();
        prev = std::mem::replace(&mut cur, next);
    }
    true
}

/// Chebyshev's T_0..T_n: cos(k w) = T_k(cos w).
pub fn chebyshev(n: usize) -> Vec<Poly> {
    let mut t = vec![
        Poly::constant(Q::one()),
        Poly::new(vec![Q::zero(), Q::one()]),
    ];
    while t.len() <= n {
        let k = t.len();
        let next = t[k - 1].shift(1).scale(&ratio(2, 1)).sub(&t[k - 2]);
        t.push(next);
    }
    t.truncate(n + 1);
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(c: &[i64]) -> Poly {
        Poly::new(c.iter().map(|&x| ratio(x, 1)).collect())
    }

    #[test]
    fn division_and_gcd() {
        // (x-1)(x-2)(x+3) and (x-1)(x+5): gcd x - 1.
        let a = p(&[6, -7, 0, 1]);
        let b = p(&[-5, 4, 1]);
        assert_eq!(a.gcd(&b), p(&[-1, 1]));
        let (q_, r) = a.div_rem(&p(&[-1, 1]));
        assert!(r.is_zero());
        assert_eq!(q_, p(&[-6, 1, 1]));
    }

    #[test]
    fn sturm_counts_roots() {
        // (x-1)(x-2)(x+3): one root in (0, 1.5), two in (0, 3), three in (-4, 4).
        let a = p(&[6, -7, 0, 1]);
        let s = sturm(&a);
        assert_eq!(roots_between(&s, &ratio(0, 1), &ratio(3, 2)), 1);
        assert_eq!(roots_between(&s, &ratio(0, 1), &ratio(3, 1)), 2);
        assert_eq!(roots_between(&s, &ratio(-4, 1), &ratio(4, 1)), 3);
        // x^2 + 1: none.
        assert_eq!(
            roots_between(&sturm(&p(&[1, 0, 1])), &ratio(-9, 1), &ratio(9, 1)),
            0
        );
    }

    #[test]
    fn odd_part_keeps_sign_changes() {
        // -(x-1)^2 (x+2)^3 x: odd part -(x+2) x.
        let a = p(&[-1, 1]).mul(&p(&[-1, 1])).scale(&ratio(-3, 1));
        let b = p(&[2, 1])
            .mul(&p(&[2, 1]))
            .mul(&p(&[2, 1]))
            .mul(&p(&[0, 1]));
        let s = odd_part(&a.mul(&b));
        assert_eq!(
            s.normalized(),
            p(&[0, 2, 1]).scale(&ratio(-1, 1)).normalized()
        );
        assert!(s.lead().is_negative());
    }

    #[test]
    fn nonpositive_decisions() {
        // -(x-1/2)^2 <= 0 everywhere (touches 0): yes.
        let touch = p(&[-1, 4, -4]);
        assert!(nonpositive_on(&touch, &ratio(-1, 1), &ratio(1, 1)));
        // -(x-1/2)^2 + 1/100 is positive near 1/2.
        let bump = touch.add(&Poly::constant(ratio(1, 25)));
        assert!(!nonpositive_on(&bump, &ratio(-1, 1), &ratio(1, 1)));
        let w = positive_point(&bump, &ratio(-1, 1), &ratio(1, 1)).unwrap();
        assert!(bump.eval(&w).is_positive());
        // x - 1 on [-1, 1]: zero only at the endpoint.
        assert!(nonpositive_on(&p(&[-1, 1]), &ratio(-1, 1), &ratio(1, 1)));
        // x on [-1, 1]: positive on (0, 1].
        assert!(!nonpositive_on(&p(&[0, 1]), &ratio(-1, 1), &ratio(1, 1)));
        // A narrow peak a grid of 1000 points misses: 1e-12 - (x - 0.3183)^2.
        let c = ratio(3183, 10000);
        let peak = Poly::linear_root(c.clone())
            .mul(&Poly::linear_root(c))
            .scale(&ratio(-1, 1))
            .add(&Poly::constant(ratio(1, 1_000_000_000_000)));
        assert!(!nonpositive_on(&peak, &ratio(-1, 1), &ratio(1, 1)));
    }

    #[test]
    fn stability_tests() {
        // (z - 1/2)(z + 0.9): Schur; (z - 1/2)(z - 1): not.
        assert!(schur_stable(&p(&[-9, 8, 20])));
        assert!(!schur_stable(&p(&[1, -3, 2])));
        assert!(schur_stable(&p(&[0, 1])));
        // (s+1)(s+2)(s+3): Hurwitz; s^3 + s^2 + s + 2 is not (Routh: 1 - 2 < 0).
        assert!(hurwitz_stable(&p(&[6, 11, 6, 1])));
        assert!(!hurwitz_stable(&p(&[2, 1, 1, 1])));
        assert!(!hurwitz_stable(&p(&[0, 1, 1])));
    }

    #[test]
    fn chebyshev_polynomials() {
        let t = chebyshev(3);
        assert_eq!(t[2], p(&[-1, 0, 2]));
        assert_eq!(t[3], p(&[0, -3, 0, 4]));
    }
}
