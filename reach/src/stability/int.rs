//! Sturm sequences on integer coefficients (a primitive pseudo-remainder
//! sequence): the same decisions as [`super::poly`] without a gcd at every
//! rational operation, which is what makes a decision take microseconds.
//! Every scaling is by a positive integer, so signs, and with them Sturm
//! counts, are those of the rational sequence.

use super::poly::{Poly, Q};
use num_bigint::{BigInt, Sign};
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

/// A polynomial with integer coefficients, from the constant term up.
pub type IPoly = Vec<BigInt>;

/// `p` times the positive lcm of its denominators.
pub fn to_int(p: &Poly) -> IPoly {
    let l = p
        .coeffs()
        .iter()
        .fold(BigInt::one(), |l, c| l.lcm(c.denom()));
    p.coeffs()
        .iter()
        .map(|c| c.numer() * (&l / c.denom()))
        .collect()
}

/// The rational polynomial equal to `p`.
pub fn to_poly(p: &IPoly) -> Poly {
    Poly::new(p.iter().map(|c| Q::from_integer(c.clone())).collect())
}

pub fn add(a: &IPoly, b: &IPoly) -> IPoly {
    let z = BigInt::zero();
    let n = a.len().max(b.len());
    trim(
        (0..n)
            .map(|k| a.get(k).unwrap_or(&z) + b.get(k).unwrap_or(&z))
            .collect(),
    )
}

pub fn scale(a: &IPoly, c: &BigInt) -> IPoly {
    trim(a.iter().map(|x| x * c).collect())
}

pub fn mul(a: &IPoly, b: &IPoly) -> IPoly {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut c = vec![BigInt::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    trim(c)
}

fn trim(mut p: IPoly) -> IPoly {
    while p.last().is_some_and(Zero::is_zero) {
        p.pop();
    }
    p
}

/// `p` divided by the gcd of its coefficients (positive).
fn primitive(p: IPoly) -> IPoly {
    let g = p.iter().fold(BigInt::zero(), |g, c| g.gcd(c));
    if g.is_zero() || g.is_one() {
        return p;
    }
    p.into_iter().map(|c| c / &g).collect()
}

/// The sign of `p(n / d)` (d > 0): of `sum c_k n^k d^(deg - k)`.
fn sign_at(p: &IPoly, n: &BigInt, d: &BigInt) -> Sign {
    let Some(top) = p.last() else {
        return Sign::NoSign;
    };
    let mut acc = top.clone();
    let mut dp = BigInt::one();
    for c in p.iter().rev().skip(1) {
        dp *= d;
        acc = acc * n + c * &dp;
    }
    acc.sign()
}

/// `-(a mod b)` up to a positive factor, primitive.
fn neg_prem(a: &IPoly, b: &IPoly) -> IPoly {
    let lb = b.last().expect("nonzero divisor").clone();
    let mut r = a.clone();
    let mut flips = false;
    while r.len() >= b.len() && !r.is_empty() {
        let lr = r.last().unwrap().clone();
        let k = r.len() - b.len();
        for c in r.iter_mut() {
            *c *= &lb;
        }
        for (j, bj) in b.iter().enumerate() {
            r[k + j] -= &lr * bj;
        }
        r = trim(r);
        flips ^= lb.is_negative();
    }
    let r = if flips {
        r
    } else {
        r.into_iter().map(|c| -c).collect()
    };
    primitive(r)
}

fn derivative(p: &IPoly) -> IPoly {
    trim(
        p.iter()
            .enumerate()
            .skip(1)
            .map(|(k, c)| c * BigInt::from(k))
            .collect(),
    )
}

/// A Sturm sequence of `p`; its last member is `gcd(p, p')` up to a factor.
fn sturm(p: &IPoly) -> Vec<IPoly> {
    let mut seq = vec![p.clone(), primitive(derivative(p))];
    while !seq[seq.len() - 1].is_empty() {
        let n = seq.len();
        let r = neg_prem(&seq[n - 2], &seq[n - 1]);
        seq.push(r);
    }
    seq.pop();
    seq
}

fn variations(seq: &[IPoly], n: &BigInt, d: &BigInt) -> usize {
    let mut last = Sign::NoSign;
    let mut count = 0;
    for s in seq.iter().map(|p| sign_at(p, n, d)) {
        if s != Sign::NoSign {
            if last != Sign::NoSign && s != last {
                count += 1;
            }
            last = s;
        }
    }
    count
}

/// `p / (d x - n)`, exact (Gauss: the quotient of an integer polynomial by a
/// primitive factor is an integer polynomial).
fn div_linear(p: &IPoly, n: &BigInt, d: &BigInt) -> IPoly {
    let deg = p.len() - 1;
    let mut q = vec![BigInt::zero(); deg];
    let mut carry = BigInt::zero();
    for k in (1..=deg).rev() {
        // p_k = d q_{k-1} - n q_k.
        let qk = (&p[k] + &carry) / d;
        carry = n * &qk;
        q[k - 1] = qk;
    }
    q
}

/// The decision of [`super::poly::nonpositive_on`] when `p` is square-free
/// once its roots at the ends are divided out; `None` otherwise.
pub fn nonpositive_on(p: &Poly, a: &Q, b: &Q) -> Option<bool> {
    nonpositive_on_int(&to_int(p), a, b)
}

/// [`nonpositive_on`] on integer coefficients.
pub fn nonpositive_on_int(full: &IPoly, a: &Q, b: &Q) -> Option<bool> {
    if full.is_empty() {
        return Some(true);
    }
    let mut t = full.clone();
    for r in [a, b] {
        let g = r.numer().gcd(r.denom());
        let (n, d) = (r.numer() / &g, r.denom() / &g);
        while t.len() > 1 && sign_at(&t, &n, &d) == Sign::NoSign {
            t = div_linear(&t, &n, &d);
        }
    }
    if t.len() > 1 {
        let seq = sturm(&t);
        if seq.last().is_some_and(|g| g.len() > 1) {
            return None;
        }
        let inside = variations(&seq, a.numer(), a.denom()).saturating_sub(variations(
            &seq,
            b.numer(),
            b.denom(),
        ));
        if inside > 0 {
            return Some(false);
        }
    }
    let mid = (a + b) / Q::from_integer(BigInt::from(2));
    Some(sign_at(full, mid.numer(), mid.denom()) == Sign::Minus)
}

/// Whether every root of `p` is strictly inside the unit circle: the
/// Schur-Cohn recursion of [`super::poly::schur_stable`] on integers.
pub fn schur_stable(p: &Poly) -> bool {
    let mut p = primitive(to_int(p));
    while p.len() > 1 {
        let (a0, an) = (p[0].clone(), p[p.len() - 1].clone());
        if a0.abs() >= an.abs() {
            return false;
        }
        let reduced: IPoly = p
            .iter()
            .zip(p.iter().rev())
            .map(|(c, r)| &an * c - &a0 * r)
            .collect();
        p = primitive(trim(reduced[1..].to_vec()));
    }
    !p.is_empty()
}

/// `p` with its denominators cleared by a positive factor (ratios kept
/// when the same factor scales several: see [`common_scale`]).
pub fn common_scale<'a>(ps: impl Iterator<Item = &'a Q>) -> Q {
    Q::from_integer(ps.fold(BigInt::one(), |l, c| l.lcm(c.denom())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::poly::{nonpositive_on_rational, ratio};

    #[test]
    fn agrees_with_the_rational_decision() {
        let cases: [&[i64]; 6] = [
            &[-1, 4, -4],
            &[-1, 1],
            &[0, 1],
            &[-3, 0, 1],
            &[1, 0, -5, 0, 4],
            &[-2, 1, 1],
        ];
        for c in cases {
            let p = Poly::new(c.iter().map(|&x| ratio(x, 3)).collect());
            for (a, b) in [(ratio(-1, 1), ratio(1, 1)), (ratio(0, 1), ratio(7, 2))] {
                let want = nonpositive_on_rational(&p, &a, &b);
                if let Some(got) = nonpositive_on(&p, &a, &b) {
                    assert_eq!(got, want, "{c:?} on [{a}, {b}]");
                }
            }
        }
    }

    #[test]
    fn schur_agrees_with_the_rational_test() {
        use crate::stability::poly::schur_stable as rational;
        for c in [
            &[-9i64, 8, 20][..],
            &[1, -3, 2],
            &[0, 1],
            &[1, 1, 4],
            &[3, 0, 0, 4],
        ] {
            let p = Poly::new(c.iter().map(|&x| ratio(x, 7)).collect());
            assert_eq!(schur_stable(&p), rational(&p), "{c:?}");
        }
    }

    proptest::proptest! {
        /// On random polynomials (repeated and endpoint roots included), the
        /// integer path, the rational path and a witness agree.
        #[test]
        fn decisions_agree(
            roots in proptest::collection::vec(-4i64..=4, 0..5),
            extra in proptest::collection::vec(-9i64..=9, 1..4),
            sign in proptest::bool::ANY,
        ) {
            let mut p = Poly::new(extra.iter().map(|&c| ratio(c, 2)).collect());
            for r in &roots {
                p = p.mul(&Poly::linear_root(ratio(*r, 4)));
            }
            if sign {
                p = p.scale(&ratio(-1, 1));
            }
            let (a, b) = (ratio(-1, 1), ratio(1, 1));
            let want = nonpositive_on_rational(&p, &a, &b);
            if let Some(got) = nonpositive_on(&p, &a, &b) {
                proptest::prop_assert_eq!(got, want);
            }
            match crate::stability::poly::positive_point(&p, &a, &b) {
                Some(x) => {
                    proptest::prop_assert!(!want);
                    proptest::prop_assert!(p.eval(&x) > Q::zero());
                }
                None => proptest::prop_assert!(want),
            }
            // A grid never sees a positive value where the decision says none.
            if want {
                for k in 0..=200 {
                    proptest::prop_assert!(p.eval(&ratio(k - 100, 100)) <= Q::zero());
                }
            }
        }
    }

    #[test]
    fn exact_linear_division() {
        // (3x - 2)(x + 1) = 3x^2 + x - 2.
        let p: IPoly = [-2, 1, 3].map(BigInt::from).to_vec();
        let q = div_linear(&p, &BigInt::from(2), &BigInt::from(3));
        assert_eq!(q, [1, 1].map(BigInt::from).to_vec());
    }
}
