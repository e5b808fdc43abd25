//! A zonotope with an error box, `{c + G s : s ∈ [-1, 1]^m} ⊕ [-E, E]`, over
//! f64 with a priori rounding bounds, and the sound steps of a linear system.
//!
//! Every operation computes its f64 result and bounds what that result
//! misses (the rounding of the reach's own arithmetic, the width of the
//! rigorous Φ and Γ enclosures, and the simulator's rounding) in `E`, so the
//! set contains every exact zero-order-hold run and every f64 simulated run.
//! Rounding bounds use γ_k = k u / (1 - k u) (u = 2^-53) for a sum of k
//! products; sums of magnitudes are inflated by [`up`] to cover their own rounding.

/// Unit roundoff of f64.
const U: f64 = 1.0 / 9_007_199_254_740_992.0;

/// γ_k: the relative error bound of a k-term dot product.
pub fn gamma(k: usize) -> f64 {
    let ku = k as f64 * U;
    ku / (1.0 - ku) * (1.0 + 4.0 * U)
}

/// `x` computed in f64 as a sum of `ops` non-negative terms, raised to cover
/// that computation's rounding (and underflow).
pub fn up(x: f64, ops: usize) -> f64 {
    x * (1.0 + (ops as f64 + 4.0) * 2.0 * U) + f64::MIN_POSITIVE
}

/// The set of states at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Zonotope {
    pub n: usize,
    pub center: Vec<f64>,
    /// The generator matrix by rows: `rows[i][j]` is state i of generator j
    /// (a step maps whole rows, `Φ̃ G` as n axpys over long rows).
    pub rows: Vec<Vec<f64>>,
    /// Error radius per state.
    pub err: Vec<f64>,
}

impl Zonotope {
    /// The box `[lo, hi]` per state (centre and radius rounded outward).
    pub fn from_box(b: &[(f64, f64)]) -> Self {
        let n = b.len();
        let mut z = Zonotope {
            n,
            center: vec![0.0; n],
            rows: vec![Vec::new(); n],
            err: vec![0.0; n],
        };
        for (i, &(lo, hi)) in b.iter().enumerate() {
            let (c, r) = if lo == hi { (lo, 0.0) } else { mid_rad(lo, hi) };
            z.center[i] = c;
            if r > 0.0 {
                z.push_axis(i, r);
            }
        }
        z
    }

    /// How many generators.
    pub fn count(&self) -> usize {
        self.rows.first().map_or(0, Vec::len)
    }

    /// Appends `r e_i`.
    pub fn push_axis(&mut self, i: usize, r: f64) {
        for (k, row) in self.rows.iter_mut().enumerate() {
            row.push(if k == i { r } else { 0.0 });
        }
    }

    /// Appends the generator `g` (n numbers).
    pub fn push(&mut self, g: &[f64]) {
        for (row, x) in self.rows.iter_mut().zip(g) {
            row.push(*x);
        }
    }

    /// Per state, `Σ_j |g_j,i|` (not rounded).
    fn abs_sums(&self) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.iter().map(|x| x.abs()).sum())
            .collect()
    }

    /// Per state, an upper bound of `|x|` over the set.
    pub fn hull_abs(&self) -> Vec<f64> {
        let m = self.count();
        self.abs_sums()
            .iter()
            .enumerate()
            .map(|(i, s)| up(self.center[i].abs() + s + self.err[i], m + 2))
            .collect()
    }

    /// Per state, the radius `Σ |g_i| + E_i` (rounded up).
    pub fn radius(&self) -> Vec<f64> {
        let m = self.count();
        self.abs_sums()
            .iter()
            .enumerate()
            .map(|(i, s)| up(s + self.err[i], m + 1))
            .collect()
    }

    /// `[lo, hi]` of `Σ c_i x_i + c0` over the set (sound).
    pub fn range(&self, terms: &[(f64, usize)], c0: f64) -> (f64, f64) {
        self.range_with(terms, c0, &self.hull_abs())
    }

    /// [`Zonotope::range`] given this set's [`Zonotope::hull_abs`].
    pub fn range_with(&self, terms: &[(f64, usize)], c0: f64, hull: &[f64]) -> (f64, f64) {
        let mut mid = c0;
        for &(c, i) in terms {
            mid += c * self.center[i];
        }
        let spread: f64 = match terms {
            [(c, i)] => self.rows[*i].iter().map(|x| (c * x).abs()).sum(),
            _ => {
                let mut t = vec![0.0; self.count()];
                for &(c, i) in terms {
                    for (a, x) in t.iter_mut().zip(&self.rows[i]) {
                        *a += c * x;
                    }
                }
                t.iter().map(|x| x.abs()).sum()
            }
        };
        let mut mag = c0.abs();
        let mut e = 0.0;
        for &(c, i) in terms {
            mag += c.abs() * hull[i];
            e += c.abs() * self.err[i];
        }
        let m = self.count();
        let k = terms.len() + m + 4;
        let slack = up(2.0 * gamma(k) * up(mag, k), 2);
        let r = up(spread + e, m + terms.len()) + slack;
        ((mid - r).next_down(), (mid + r).next_up())
    }

    /// Moves the error box into n fresh axis-aligned generators, which later
    /// steps map exactly by Φ̃ (the box itself is mapped by |Φ̃|, which grows
    /// when |Φ̃| has a spectral radius above 1 even for a stable Φ).
    pub fn flush_err(&mut self) {
        for i in 0..self.n {
            if self.err[i] > 0.0 {
                self.push_axis(i, self.err[i]);
                self.err[i] = 0.0;
            }
        }
    }

    /// Replaces the generators beyond `max` (the flattest, by ‖g‖₁ - ‖g‖∞) by their box:
    /// Girard's reduction, sound as a zonotope contains each of its generators' boxes.
    pub fn reduce(&mut self, max: usize) {
        let (n, m) = (self.n, self.count());
        if m <= max || max < n {
            return;
        }
        let keep = max - n;
        let mut l1 = vec![0.0f64; m];
        let mut li = vec![0.0f64; m];
        for r in &self.rows {
            for (j, x) in r.iter().enumerate() {
                l1[j] += x.abs();
                li[j] = li[j].max(x.abs());
            }
        }
        let key = |j: usize| l1[j] - li[j];
        let mut order: Vec<usize> = (0..m).collect();
        order.select_nth_unstable_by(keep, |&a, &b| key(b).total_cmp(&key(a)));
        let (kept, boxed) = order.split_at(keep);
        let mut rows: Vec<Vec<f64>> = self
            .rows
            .iter()
            .map(|r| kept.iter().map(|&j| r[j]).collect())
            .collect();
        for (i, row) in self.rows.iter().enumerate() {
            let s: f64 = boxed.iter().map(|&j| row[j].abs()).sum();
            let r = up(s, boxed.len());
            if r > 0.0 {
                for (k, out) in rows.iter_mut().enumerate() {
                    out.push(if k == i { r } else { 0.0 });
                }
            }
        }
        self.rows = rows;
    }
}

/// `M G` by rows (M n x n row-major): row i is `Σ_l M[i, l] G_l`, accumulated
/// in the order l = 0 .. n for every entry.
pub fn map_rows(m: &[f64], rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = rows.len();
    let len = rows.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| {
            let mut out = vec![0.0; len];
            for (l, row) in rows.iter().enumerate() {
                let a = m[i * n + l];
                if a != 0.0 {
                    for (o, x) in out.iter_mut().zip(row) {
                        *o += a * x;
                    }
                }
            }
            out
        })
        .collect()
}

/// `(c, r)` with `[lo, hi] ⊆ [c - r, c + r]`.
pub fn mid_rad(lo: f64, hi: f64) -> (f64, f64) {
    let c = lo / 2.0 + hi / 2.0;
    let r = (hi - c).max(c - lo);
    (c, r.next_up().max(0.0))
}

/// `y = M v` (n x k row-major times length k) in f64.
pub fn mat_vec(m: &[f64], v: &[f64], rows: usize) -> Vec<f64> {
    let k = v.len();
    (0..rows)
        .map(|i| {
            let mut acc = 0.0;
            for j in 0..k {
                acc += m[i * k + j] * v[j];
            }
            acc
        })
        .collect()
}

/// `|M| v` for non-negative v, rounded up.
pub fn abs_mat_vec(m: &[f64], v: &[f64], rows: usize) -> Vec<f64> {
    let k = v.len();
    (0..rows)
        .map(|i| {
            let mut acc = 0.0;
            for j in 0..k {
                acc += m[i * k + j].abs() * v[j];
            }
            up(acc, k)
        })
        .collect()
}
