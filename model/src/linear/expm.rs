//! The rigorous zero-order-hold discretisation of `x' = A x + B u`:
//! interval enclosures of `Φ = e^{Ah}` and `Γ = ∫_0^h e^{As} ds B`.
//!
//! Both are blocks of one exponential, `exp([[A, B], [0, 0]] h) = [[Φ, Γ], [0, I]]`,
//! so one interval Taylor series (with a rigorous remainder bound, after
//! scaling by 2^-s so that the series converges fast, then s interval
//! squarings) encloses them. Never a float `expm`: every operation is
//! outward-rounded (inari), and the coefficients and h are widened by one ulp
//! around their parsed f64 so that the decimals the user wrote are enclosed
//! (a decimal such as 1.6050 or 0.1 is within half an ulp of its parse).

use inari::Interval;

/// A dense interval matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct IMat {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<Interval>,
}

fn pt(x: f64) -> Interval {
    crate::rigorous::point(x)
}

/// The decimal the user wrote, enclosed: integers (exact in f64) stay points,
/// anything else is widened by one ulp each side.
pub fn decimal(x: f64) -> Interval {
    if x == x.round() && x.abs() < 2f64.powi(53) {
        return pt(x);
    }
    Interval::try_from((x.next_down(), x.next_up())).unwrap_or(Interval::ENTIRE)
}

impl IMat {
    pub fn zeros(rows: usize, cols: usize) -> Self {
        IMat {
            rows,
            cols,
            data: vec![pt(0.0); rows * cols],
        }
    }

    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m.data[i * n + i] = pt(1.0);
        }
        m
    }

    pub fn get(&self, i: usize, j: usize) -> Interval {
        self.data[i * self.cols + j]
    }

    fn mul(&self, o: &IMat) -> IMat {
        let mut r = IMat::zeros(self.rows, o.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self.get(i, k);
                if a == pt(0.0) {
                    continue;
                }
                for j in 0..o.cols {
                    r.data[i * o.cols + j] += a * o.get(k, j);
                }
            }
        }
        r
    }

    fn scale(&self, c: Interval) -> IMat {
        IMat {
            data: self.data.iter().map(|&x| x * c).collect(),
            ..self.clone()
        }
    }

    fn add(&self, o: &IMat) -> IMat {
        IMat {
            data: self
                .data
                .iter()
                .zip(&o.data)
                .map(|(&a, &b)| a + b)
                .collect(),
            ..self.clone()
        }
    }

    /// An upper bound of the infinity norm (largest row sum of magnitudes).
    fn norm_inf(&self) -> f64 {
        (0..self.rows)
            .map(|i| {
                (0..self.cols)
                    .map(|j| pt(self.get(i, j).mag()))
                    .fold(pt(0.0), |a, b| a + b)
                    .sup()
            })
            .fold(0.0, f64::max)
    }

    /// The midpoints, for the f64 simulator.
    pub fn mid(&self) -> Vec<f64> {
        self.data.iter().map(|x| x.mid()).collect()
    }

    /// The radii (upper bounds of `|x - mid|` over each entry).
    pub fn rad(&self) -> Vec<f64> {
        self.data
            .iter()
            .map(|x| {
                let m = x.mid();
                (pt(x.sup()) - pt(m)).sup().max((pt(m) - pt(x.inf())).sup())
            })
            .collect()
    }

    /// The largest entry width.
    pub fn max_width(&self) -> f64 {
        self.data.iter().map(|x| x.wid()).fold(0.0, f64::max)
    }
}

/// Terms of the Taylor series; with `‖X‖ <= 1/2` the remainder is below 2^-60 ‖X‖^K / K!.
const TERMS: u32 = 24;

/// An enclosure of `e^X` for every real matrix in `x` (square).
pub fn expm(x: &IMat) -> IMat {
    let norm = x.norm_inf();
    // Scale so that the norm is at most 1/2: s squarings afterwards.
    let mut s = 0u32;
    while norm / 2f64.powi(s as i32) > 0.5 && s < 1000 {
        s += 1;
    }
    let y = x.scale(pt(2f64.powi(-(s as i32))));
    let rho = norm / 2f64.powi(s as i32);
    let mut e = taylor(&y, rho);
    for _ in 0..s {
        e = e.mul(&e);
    }
    e
}

/// `Σ_{k<=K} Y^k / k!` by Horner's rule, plus `[-r, r]` on every entry where
/// `r = ρ^{K+1} / (K+1)! / (1 - ρ / (K+2))` bounds the tail's norm (`‖Y‖ <= ρ < 1`),
/// hence each of its entries.
fn taylor(y: &IMat, rho: f64) -> IMat {
    let n = y.rows;
    let id = IMat::identity(n);
    let mut acc = id.clone();
    for k in (1..=TERMS).rev() {
        acc = id.add(&y.mul(&acc).scale(pt(1.0) / pt(f64::from(k))));
    }
    let mut r = pt(rho);
    let mut fact = pt(1.0);
    let mut pow = pt(1.0);
    for k in 1..=TERMS + 1 {
        pow *= r;
        fact *= pt(f64::from(k));
    }
    r = pow / fact / (pt(1.0) - pt(rho) / pt(f64::from(TERMS + 2)));
    let tail = Interval::try_from((-r.sup(), r.sup())).unwrap_or(Interval::ENTIRE);
    IMat {
        data: acc.data.iter().map(|&a| a + tail).collect(),
        ..acc
    }
}

/// One mode discretised: `x_{k+1} = Φ x_k + Γ u_k` (enclosures).
#[derive(Clone, Debug, PartialEq)]
pub struct Discretised {
    /// n x n.
    pub phi: IMat,
    /// n x p.
    pub gamma: IMat,
}

/// Encloses the exact zero-order hold of `x' = A x + B u` over a step of `h`
/// (A n x n and B n x p, row-major, as the decimals written; see [`decimal`]).
pub fn discretise(a: &[f64], b: &[f64], n: usize, p: usize, h: f64) -> Discretised {
    let m = n + p;
    let hi = decimal(h);
    let mut big = IMat::zeros(m, m);
    for i in 0..n {
        for j in 0..n {
            big.data[i * m + j] = decimal(a[i * n + j]) * hi;
        }
        for j in 0..p {
            big.data[i * m + n + j] = decimal(b[i * p + j]) * hi;
        }
    }
    let e = expm(&big);
    let mut phi = IMat::zeros(n, n);
    let mut gamma = IMat::zeros(n, p);
    for i in 0..n {
        for j in 0..n {
            phi.data[i * n + j] = e.get(i, j);
        }
        for j in 0..p {
            gamma.data[i * p + j] = e.get(i, n + j);
        }
    }
    Discretised { phi, gamma }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_exponential_is_enclosed_tightly() {
        // e^{-1} = 0.36787944117144233...
        let x = IMat {
            rows: 1,
            cols: 1,
            data: vec![pt(-1.0)],
        };
        let e = expm(&x).get(0, 0);
        assert!(e.inf() <= 0.367_879_441_171_442_3 && 0.367_879_441_171_442_4 <= e.sup());
        assert!(e.wid() < 1e-14, "width {}", e.wid());
    }

    #[test]
    fn double_integrator_hold_is_exact_polynomial() {
        // x'' = u: Φ = [[1, h], [0, 1]], Γ = [h^2/2, h].
        let d = discretise(&[0.0, 1.0, 0.0, 0.0], &[0.0, 1.0], 2, 1, 0.5);
        for (got, want) in d.phi.data.iter().zip([1.0, 0.5, 0.0, 1.0]) {
            assert!(got.contains(want) && got.wid() < 1e-14, "{got:?} vs {want}");
        }
        assert!(d.gamma.get(0, 0).contains(0.125) && d.gamma.get(1, 0).contains(0.5));
    }

    #[test]
    fn large_steps_scale_and_square() {
        let x = IMat {
            rows: 1,
            cols: 1,
            data: vec![pt(10.0)],
        };
        let e = expm(&x).get(0, 0);
        // e^10 = 22026.465794806718
        assert!(e.contains(22026.465794806718), "{e:?}");
        assert!(e.wid() / 22026.0 < 1e-12);
    }
}
