//! Dense time (`time = "dense"`) for linear scenarios with fixed switching at
//! step boundaries: every instant of [0, T] and every measurable input with
//! values in its box, varying arbitrarily within a step. Any-time switching
//! (modes changing at any instant) builds on these bounds: `dense_any.rs`.
//!
//! Per mode (A, B, step h, input box U = c ± r, u_abs = max |u|):
//!
//! 1. **Inputs varying within a step.** `x_{k+1} = Φ x_k + Γ ū + w` where ū
//!    is the input's mean over the step (in U, so `Γ ū` is the sampled step
//!    that `Steps::fixed` encloses) and `w = ∫_0^h M(τ) (u - c) dτ` with
//!    `M(τ) = e^{Aτ} B - Γ / h = Σ_{k≥1} A^k B (τ^k / k! - h^k / (k+1)!)`, so
//!    `|w| <= Σ_{k≥1} c_k |A^k B| r` with `c_k = ∫_0^h |τ^k/k! - h^k/(k+1)!| dτ
//!    = 2 g τ0 k / (k+1)` (g = h^k/(k+1)!, τ0 = h (k+1)^{-1/k} <= h the root),
//!    hence `c_1 = h²/4` and `c_k <= 2 h^{k+1} k / ((k+1) (k+1)!)`; terms
//!    beyond [`TERMS`] are bounded by `‖A‖∞^k ‖|B| r‖∞` and a geometric
//!    series. This box, one fresh generator per state after every step
//!    ([`Within::Box`]), makes the set of step k+1 contain every dense-time
//!    state at (k+1) h. The default, [`Within::Lens`], encloses the inputs'
//!    whole share `∫ e^{Aτ} B (u - c)` instead by its first-order expansion at
//!    h/2 in three generators per input (the lemma at [`Within::Lens`]) and a
//!    remainder of order h³: on PLAD01 at h = 0.1 it keeps 14.76 of the
//!    sampled margin 15.15 where the box keeps 13.81.
//! 2. **Between the samples.** For t in [0, h],
//!    `x(kh + t) = (1 - t/h) x_k + (t/h) (I + hA) x_k + R(t) x_k
//!    + Σ_{k≥0} A^k B ∫_0^t (t-s)^k/k! u(s) ds` with `R(t) = e^{At} - I - tA`,
//!    `|R(t)| <= R̄ = Σ_{k≥2} |A^k| h^k / k!` (plus tail). The first two terms
//!    are a convex combination of x_k and (I + hA) x_k, so a functional d
//!    over them lies in the hull of its ranges over X_k and (I + hA) X_k;
//!    each input integral lies in `h^{k+1}/(k+1)! [min(0, lo), max(0, hi)]`
//!    (the weight is non-negative and at most h^{k+1}/(k+1)! for t <= h).
//!    This set is contained in the Ω_k of the design note, the sum of
//!    `(I + (h/2) A) X`, `[-h/2, h/2] (A X)`, `B [min(0, h lo), max(0, h hi)]`
//!    and `box(R̄ abs(X) + Σ_{k≥1} abs(A^k B) h^{k+1}/(k+1)! u_abs)`, whose
//!      bound on d is never lower (per generator, the magnitudes of the half-sum
//!      and the half-difference of two numbers add up to the larger magnitude),
//!      and tighter.
//!
//! The tube entry of step k (k < steps) is the hull of an atom's ranges over
//! X_k and over the instants of [kh, (k+1)h]; the last entry is X_steps
//! alone. `always` of a propositional body over the whole horizon, PROVED
//! from these hulls, holds at every instant: each instant's atom values lie
//! in the product of its step's hulls, on which the body's three-valued truth
//! is sound. Every bound is computed in outward-rounded interval arithmetic
//! (inari) from the decimals the scenario wrote, or with the a-priori
//! rounding bounds of `zonotope.rs`.

use super::costate::Enclosures;
use super::step::Steps;
use super::zonotope::{up, Zonotope};
use super::{LinearOptions, LinearReachError};
use inari::Interval;
use platoon_model::linear::expm::decimal;
use platoon_model::linear::{LinearSystem, Mode, Switching};
use platoon_model::property::{AtomTube, Property};
use platoon_model::rigorous::point as pt;

/// Series terms kept exactly (the rest is a geometric tail).
pub const TERMS: u32 = 15;

/// Why dense time does not cover a question.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DenseError {
    /// [`flowpipe`] follows a fixed schedule; any-time switching has its own (`dense_any.rs`).
    #[error(
        "this dense flowpipe follows fixed switching; any-time switching runs dense_any::flowpipe"
    )]
    NotFixed,
    #[error("dense time covers invariants only, `always` over the whole horizon of a formula without temporal operators inside; `{property}` is not one: use time = \"sampled\" for it")]
    NotInvariant { property: String },
    #[error("dense time: in mode {mode}, h ‖A‖∞ = {ha} is too large for the series bounds (at most {limit}); use a smaller h")]
    StepTooLong { mode: String, ha: f64, limit: f64 },
}

/// Per step and functional `[lo, hi]`, and the largest generator count.
pub type Ranges = (Vec<Vec<(f64, f64)>>, usize);

/// A linear functional `Σ c_i x_i + constant` whose range is wanted.
#[derive(Clone, Debug, PartialEq)]
pub struct Functional {
    pub terms: Vec<(f64, usize)>,
    pub constant: f64,
}

/// Whether dense time covers `p` (an invariant), under either switching.
pub fn check(p: &Property) -> Result<(), DenseError> {
    if !p.is_global_invariant() {
        return Err(DenseError::NotInvariant {
            property: p.name().unwrap_or(p.text()).to_string(),
        });
    }
    Ok(())
}

/// The dense-time tube of every atom of `p` (see the module's doc), its
/// largest generator count, and no boxes for the exact search (which is
/// sampled-time and does not run in dense time).
pub fn tube(
    sys: &LinearSystem,
    steps: &Steps,
    p: &Property,
    opts: &LinearOptions,
) -> Result<(AtomTube, usize, Enclosures), LinearReachError> {
    check(p)?;
    let fs: Vec<Functional> = p
        .atoms()
        .iter()
        .map(|a| Functional {
            terms: a.terms().to_vec(),
            constant: a.constant(),
        })
        .collect();
    let (rows, most) = ranges(sys, steps, opts, &fs)?;
    let mut t = AtomTube::new(p);
    for r in &rows {
        t.push_bounds(r);
    }
    Ok((t, most, Enclosures::default()))
}

/// Per step k (0..=steps) and functional, `[lo, hi]` over every dense-time
/// state of the instants [kh, (k+1) h] (the last step: at T), and the largest
/// generator count.
pub fn ranges(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    fs: &[Functional],
) -> Result<Ranges, LinearReachError> {
    ranges_with(sys, steps, opts, fs, Within::default())
}

/// [`ranges`] with the inputs' variation within a step enclosed as `within` says.
pub fn ranges_with(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    fs: &[Functional],
    within: Within,
) -> Result<Ranges, LinearReachError> {
    if matches!(sys.switching, Switching::Any { .. }) {
        // The any-time step encloses the inputs' variation by the lens.
        return super::dense_any::ranges(sys, steps, opts, fs);
    }
    let modes = mode_bounds(sys, steps, within)?;
    let along: Vec<Vec<Along>> = modes
        .iter()
        .map(|b| fs.iter().map(|f| b.along(f)).collect())
        .collect();
    let mut out = Vec::with_capacity(sys.steps + 1);
    let mut most = 0;
    flowpipe(sys, steps, opts, &modes, |k, z, mode| {
        most = most.max(z.count());
        let hull = z.hull_abs();
        let row: Vec<(f64, f64)> = match mode {
            Some(m) => fs
                .iter()
                .zip(&along[m])
                .map(|(f, a)| a.range(z, &hull, f))
                .collect(),
            None => fs
                .iter()
                .map(|f| z.range_with(&f.terms, f.constant, &hull))
                .collect(),
        };
        out.push(finite(k, row)?);
        Ok(())
    })?;
    Ok((out, most))
}

/// Step k's ranges, or the divergence they show.
pub(super) fn finite(k: usize, row: Vec<(f64, f64)>) -> Result<Vec<(f64, f64)>, LinearReachError> {
    if row.iter().any(|r| !r.0.is_finite() || !r.1.is_finite()) {
        return Err(LinearReachError::Diverged { step: k });
    }
    Ok(row)
}

/// Every mode's [`ModeBounds`], or why dense time cannot bound them.
pub fn mode_bounds(
    sys: &LinearSystem,
    steps: &Steps,
    within: Within,
) -> Result<Vec<ModeBounds>, DenseError> {
    sys.modes
        .iter()
        .map(|m| ModeBounds::new(sys, steps, m, within))
        .collect()
}

/// Calls `f(k, X_k, mode of step k)` for k = 0..=steps (no mode at the last):
/// X_k contains every dense-time state at time k h (the sampled step of
/// `Steps::fixed`, its inputs' share then made dense by [`ModeBounds`]).
pub fn flowpipe(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    modes: &[ModeBounds],
    mut f: impl FnMut(usize, &Zonotope, Option<usize>) -> Result<(), LinearReachError>,
) -> Result<(), LinearReachError> {
    let mut z = Zonotope::from_box(&sys.initial);
    let flush = ((opts.error_flush / sys.h).round() as usize).max(1);
    for k in 0..sys.steps {
        let Some(m) = sys.fixed_mode(k) else {
            return Err(DenseError::NotFixed.into());
        };
        f(k, &z, Some(m))?;
        if k % flush == 0 {
            z.flush_err();
        }
        let first_input = z.count();
        z = steps.fixed(&z, m);
        modes[m].add_variation(&mut z, first_input);
        z.reduce(opts.max_generators.max(2 * sys.n()));
    }
    f(sys.steps, &z, None)
}

/// How a step encloses the inputs' variation within it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Within {
    /// The sampled step's generator `Γ̃ r` for the mean input, plus the box
    /// `Σ c_k |A^k B| r` per state (fresh generators): item 1 of the module doc.
    Box,
    /// Tighter (the default): the input's whole share `∫ F(τ) v(τ) dτ`, with
    /// F(τ) = e^{Aτ} B_j and v = u_j - c_j, by F's first-order expansion at h/2,
    /// `F_m a + F'_m b` with `(a, b) = (∫ v, ∫ (τ - h/2) v)`, plus the remainder
    /// `r h³/24 max |A² e^{Aσ} B_j|`. The set of (a, b) over |v| <= r (support
    /// `r ∫ |α + β (τ - h/2)| dτ`) lies in the zonotope with generators
    /// (hr/2, h²r/8), (hr/2, -h²r/8), (0, h²r/16): with x = |α| / (|β| h) the
    /// supports are `|β| h² (1/4 + x²)` (x <= 1/2; `|α| h` beyond) and
    /// `|β| h² (max(x, 1/4) + 1/16)`, and `x + 1/16 >= 1/4 + x²` on [1/4, 3/4].
    /// Its three generators replace the sampled step's `Γ̃ r`; the box's
    /// first-order term `h²/4 |AB| r` per state is gone.
    #[default]
    Lens,
}

/// One input's share of a step in [`Within::Lens`]: the three generators
/// (midpoints) and per state what they and the remainder miss.
#[derive(Clone, Debug)]
struct Lens {
    gens: [Vec<f64>; 3],
    err: Vec<f64>,
}

/// One mode's dense-time bounds.
#[derive(Clone, Debug)]
pub struct ModeBounds {
    n: usize,
    p: usize,
    h: Interval,
    a: Vec<Interval>,
    /// `A^k B` for k = 0..=TERMS (n x p each).
    akb: Vec<Vec<Interval>>,
    /// Per state, the input-variation bound `Σ c_k |A^k B| r` (+ tail), rounded up.
    pub variation: Vec<f64>,
    within: Within,
    /// Per input with a positive radius, in the order of `Steps::fixed`'s generators.
    lens: Vec<Lens>,
    /// `R̄` (n x n): `|e^{At} - I - tA| <= R̄` for t in [0, h].
    r_bar: Vec<f64>,
    /// `h Σ_{k>TERMS} h^k ‖A‖^k / (k+1)!` times `‖|B| u_abs‖∞`: the input series' tail per state.
    input_tail: f64,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// Input `j`'s [`Lens`] (`hk[k] = h^k / k!`, `ha >= h ‖A‖∞`, `norm_a >= ‖A‖∞`, radius `r`).
#[allow(clippy::too_many_arguments)]
fn lens(
    akb: &[Vec<Interval>],
    b: &[Interval],
    n: usize,
    p: usize,
    j: usize,
    h: Interval,
    ha: f64,
    norm_a: f64,
    r: f64,
    hk: &[Interval],
) -> Lens {
    let k_max = TERMS as usize;
    let bj = (0..n).map(|i| b[i * p + j].mag()).fold(0.0, f64::max);
    let half = h / pt(2.0);
    // F(h/2) = Σ_k A^k B_j (h/2)^k/k!, F'(h/2) = Σ_k A^{k+1} B_j (h/2)^k/k!; tails per
    // entry by ‖A‖^k ‖B_j‖∞ with ratio (ha/2)/(k+1).
    let tail_f = (pt(bj) * pt(geometric(ha / 2.0, TERMS + 1, TERMS + 2))).sup();
    let tail_d = (pt(norm_a) * pt(bj) * pt(geometric(ha / 2.0, TERMS, TERMS + 1))).sup();
    let sym = |t: f64| Interval::try_from((-t, t)).unwrap_or(Interval::ENTIRE);
    let mut f = vec![sym(tail_f); n];
    let mut d = vec![sym(tail_d); n];
    let mut w = pt(1.0); // (h/2)^k / k!
    for k in 0..=k_max {
        if k > 0 {
            w = w * half / pt(k as f64);
        }
        for i in 0..n {
            f[i] += akb[k][i * p + j] * w;
            if k < k_max {
                d[i] += akb[k + 1][i * p + j] * w;
            }
        }
    }
    // max over σ in [0, h] of |A² e^{Aσ} B_j| <= Σ_k |A^{k+2} B_j| h^k/k! + ‖A‖² ‖B_j‖ Σ_{k>=K-1} (ha)^k/k!.
    let tail_2 = (pt(norm_a) * pt(norm_a) * pt(bj) * pt(geometric(ha, TERMS - 1, TERMS))).sup();
    let q1 = h * pt(r) / pt(2.0);
    let q2 = h * h * pt(r) / pt(8.0);
    let q3 = h * h * pt(r) / pt(16.0);
    let q_rem = h * h * h * pt(r) / pt(24.0);
    let mut gens = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut err = vec![0.0; n];
    for i in 0..n {
        let mut second = pt(tail_2);
        for k in 0..=k_max - 2 {
            second += pt(akb[k + 2][i * p + j].mag()) * hk[k];
        }
        let g = [f[i] * q1 + d[i] * q2, f[i] * q1 - d[i] * q2, d[i] * q3];
        let mut miss = pt(second.sup()) * q_rem;
        for (out, gi) in gens.iter_mut().zip(g) {
            let m = gi.mid();
            out[i] = m;
            miss += pt((pt(gi.sup()) - pt(m))
                .sup()
                .max((pt(m) - pt(gi.inf())).sup()));
        }
        err[i] = miss.sup();
    }
    Lens { gens, err }
}

/// `ha^first / first! / (1 - ha / den)`, rounded up (ha < den).
pub(super) fn geometric(ha: f64, first: u32, den: u32) -> f64 {
    let x = pt(ha);
    let mut pow = pt(1.0);
    let mut fact = pt(1.0);
    for k in 1..=first {
        pow *= x;
        fact *= pt(f64::from(k));
    }
    (pow / fact / (pt(1.0) - x / pt(f64::from(den)))).sup()
}

pub(super) fn mul(a: &[Interval], b: &[Interval], n: usize, k: usize, m: usize) -> Vec<Interval> {
    let mut out = vec![pt(0.0); n * m];
    for i in 0..n {
        for l in 0..k {
            let x = a[i * k + l];
            for j in 0..m {
                out[i * m + j] += x * b[l * m + j];
            }
        }
    }
    out
}

/// Upper bound of the infinity norm of `m` (rows x cols), times `v` per column when given.
pub(super) fn norm_inf(m: &[Interval], rows: usize, cols: usize, v: Option<&[f64]>) -> f64 {
    (0..rows)
        .map(|i| {
            (0..cols)
                .map(|j| pt(m[i * cols + j].mag()) * pt(v.map_or(1.0, |v| v[j])))
                .fold(pt(0.0), |a, b| a + b)
                .sup()
        })
        .fold(0.0, f64::max)
}

impl ModeBounds {
    pub fn new(
        sys: &LinearSystem,
        steps: &Steps,
        mode: &Mode,
        within: Within,
    ) -> Result<Self, DenseError> {
        let (n, p) = (sys.n(), sys.p());
        let h = decimal(sys.h);
        let a: Vec<Interval> = mode.a.iter().map(|&x| decimal(x)).collect();
        let b: Vec<Interval> = mode.b.iter().map(|&x| decimal(x)).collect();
        let norm_a = norm_inf(&a, n, n, None);
        let ha = (h * pt(norm_a)).sup();
        let limit = f64::from(TERMS + 2) / 2.0;
        if ha.is_nan() || ha >= limit {
            return Err(DenseError::StepTooLong {
                mode: mode.name.clone(),
                ha,
                limit,
            });
        }
        let mut akb = vec![b.clone()];
        for k in 1..=TERMS as usize {
            let next = mul(&a, &akb[k - 1], n, n, p);
            akb.push(next);
        }
        // h^k / k! for k = 0..=TERMS + 1.
        let mut hk = vec![pt(1.0)];
        for k in 1..=TERMS + 1 {
            let prev = hk[k as usize - 1];
            hk.push(prev * h / pt(f64::from(k)));
        }
        // 1. The input variation: c_1 = h²/4, c_k <= 2 h^{k+1} k / ((k+1) (k+1)!) = 2 h (h^k/k!) k / (k+1)².
        let r = &steps.u_rad;
        let mut variation = vec![pt(0.0); n];
        for k in 1..=TERMS as usize {
            let kf = pt(k as f64);
            let c = if k == 1 {
                h * h / pt(4.0)
            } else {
                pt(2.0) * h * hk[k] * kf / ((kf + pt(1.0)) * (kf + pt(1.0)))
            };
            for (i, v) in variation.iter_mut().enumerate() {
                for j in 0..p {
                    *v += c * pt(akb[k][i * p + j].mag()) * pt(r[j]);
                }
            }
        }
        let br = norm_inf(&b, n, p, Some(r));
        // Σ_{k>K} 2 h (ha)^k/(k+1)! ‖|B| r‖: first term 2h ha^{K+1}/(K+2)!, ratio <= ha/(K+3).
        let ha_next = geometric(ha, TERMS + 1, TERMS + 3) / f64::from(TERMS + 2);
        let tail_w = (pt(2.0) * h * pt(ha_next.next_up()) * pt(br)).sup();
        let variation: Vec<f64> = variation.iter().map(|v| (*v + pt(tail_w)).sup()).collect();
        // 2. R̄ = Σ_{k=2}^{K} |A^k| h^k/k! + Σ_{k>K} (ha)^k/k! (per entry: |A^k|_il <= ‖A‖^k).
        let tail_r = geometric(ha, TERMS + 1, TERMS + 2);
        let mut r_bar = vec![pt(tail_r); n * n];
        let mut ak = a.clone();
        for hkk in hk.iter().take(TERMS as usize + 1).skip(2) {
            ak = mul(&a, &ak, n, n, n);
            for (rb, x) in r_bar.iter_mut().zip(&ak) {
                *rb += pt(x.mag()) * *hkk;
            }
        }
        let bu = norm_inf(&b, n, p, Some(&steps.u_abs));
        let input_tail = (h * pt(ha_next.next_up()) * pt(bu)).sup();
        let lens = (0..p)
            .filter(|&j| steps.u_rad[j] > 0.0)
            .map(|j| lens(&akb, &b, n, p, j, h, ha, norm_a, steps.u_rad[j], &hk))
            .collect();
        Ok(ModeBounds {
            within,
            lens,
            n,
            p,
            h,
            a,
            akb,
            variation,
            r_bar: r_bar.iter().map(|x| x.sup()).collect(),
            input_tail,
            lo: sys.inputs.iter().map(|u| u.lo).collect(),
            hi: sys.inputs.iter().map(|u| u.hi).collect(),
        })
    }

    /// Makes the sampled step `z` (from `Steps::fixed`, whose input
    /// generators start at column `first_input`) contain every dense-time
    /// state at the step's end (see [`Within`]).
    pub fn add_variation(&self, z: &mut Zonotope, first_input: usize) {
        match self.within {
            Within::Box => {
                for (i, &w) in self.variation.iter().enumerate() {
                    if w > 0.0 {
                        z.push_axis(i, w);
                    }
                }
            }
            Within::Lens => {
                for (c, l) in self.lens.iter().enumerate() {
                    for (i, row) in z.rows.iter_mut().enumerate() {
                        row[first_input + c] = l.gens[0][i];
                    }
                    z.push(&l.gens[1]);
                    z.push(&l.gens[2]);
                    for (e, x) in z.err.iter_mut().zip(&l.err) {
                        *e = up(*e + x, 1);
                    }
                }
            }
        }
    }

    /// What a functional needs over the instants of a step of this mode.
    pub(super) fn along(&self, f: &Functional) -> Along {
        let (n, p) = (self.n, self.p);
        let mut d = vec![pt(0.0); n];
        for &(c, i) in &f.terms {
            d[i] += pt(c);
        }
        // v = d^T (I + h A).
        let mut v_mid = Vec::new();
        let mut v_rad = vec![0.0; n];
        for l in 0..n {
            let mut s = pt(0.0);
            for (i, di) in d.iter().enumerate() {
                s += *di * self.a[i * n + l];
            }
            let v = d[l] + self.h * s;
            let m = v.mid();
            v_rad[l] = (pt(v.sup()) - pt(m)).sup().max((pt(m) - pt(v.inf())).sup());
            if m != 0.0 {
                v_mid.push((m, l));
            }
        }
        // |d|^T R̄.
        let rem: Vec<f64> = (0..n)
            .map(|l| {
                d.iter()
                    .enumerate()
                    .map(|(i, di)| pt(di.mag()) * pt(self.r_bar[i * n + l]))
                    .fold(pt(0.0), |a, b| a + b)
                    .sup()
            })
            .collect();
        // Σ_k d^T A^k B h^{k+1}/(k+1)! [min(0, lo), max(0, hi)] + the tail.
        let mut input = pt(0.0);
        let mut w = pt(1.0); // h^{k+1}/(k+1)!
        for (k, akb) in self.akb.iter().enumerate() {
            w = w * self.h / pt((k + 1) as f64);
            for j in 0..p {
                let mut c = pt(0.0);
                for (i, di) in d.iter().enumerate() {
                    c += *di * akb[i * p + j];
                }
                let u = Interval::try_from((self.lo[j].min(0.0), self.hi[j].max(0.0)))
                    .unwrap_or(Interval::ENTIRE);
                input += c * u * w;
            }
        }
        let d1 = d.iter().fold(pt(0.0), |a, x| a + pt(x.mag()));
        let tail = (d1 * pt(self.input_tail)).sup();
        input += Interval::try_from((-tail, tail)).unwrap_or(Interval::ENTIRE);
        Along {
            v_mid,
            v_rad,
            rem,
            input,
        }
    }
}

/// A functional's bounds over the instants of a step of one mode.
#[derive(Clone, Debug)]
pub struct Along {
    /// `d^T (I + h A)`: midpoints (non-zero, as atom terms) and radii.
    v_mid: Vec<(f64, usize)>,
    v_rad: Vec<f64>,
    /// `|d|^T R̄`.
    rem: Vec<f64>,
    /// The inputs' share over every t in [0, h].
    input: Interval,
}

impl Along {
    /// `[lo, hi]` of `f` over `x(kh + t)`, t in [0, h], x_k in `z`; contains `f` over `z`.
    pub(super) fn range(&self, z: &Zonotope, hull: &[f64], f: &Functional) -> (f64, f64) {
        let (xl, xh) = z.range_with(&f.terms, f.constant, hull);
        let (yl, yh) = z.range_with(&self.v_mid, f.constant, hull);
        let mut s = 0.0;
        for (l, hl) in hull.iter().enumerate() {
            s += (self.v_rad[l] + self.rem[l]) * hl;
        }
        let widen = up(s, 2 * hull.len() + 1);
        let lo = (pt(xl.min(yl)) + pt(self.input.inf()) - pt(widen)).inf();
        let hi = (pt(xh.max(yh)) + pt(self.input.sup()) + pt(widen)).sup();
        (lo.min(xl), hi.max(xh))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::linear::load_linear;
    use platoon_model::property::{resolve_states, StateScope};

    fn scalar(time: &str) -> LinearSystem {
        let text = format!(
            "kind = \"linear\"\nh = 0.1\nT = 1\nstates = [\"x\"]\ntime = \"{time}\"\n[[input]]\nname = \"u\"\nlo = -1\nhi = 1\n[[mode]]\nname = \"m\"\nA = [[-1]]\nB = [[1]]\n[switching]\nkind = \"fixed\"\nat = [0]\nmodes = [\"m\"]\n"
        );
        load_linear("scalar", &text, &[]).unwrap()
    }

    #[test]
    fn the_input_variation_bound_is_above_the_exact_sup_and_within_twice_it() {
        // x' = -x + u, |u| <= 1: M(τ) = e^{-τ} - g with g = (1 - e^{-h})/h,
        // positive before its root τ0 = -ln g; ∫|M| = 2 ∫_0^τ0 M = 2 (1 - e^{-τ0} - g τ0),
        // attained by u = sign M.
        let sys = scalar("dense");
        let steps = Steps::new(&sys);
        let b = ModeBounds::new(&sys, &steps, &sys.modes[0], Within::Box).unwrap();
        let h: f64 = 0.1;
        let g = (1.0 - (-h).exp()) / h;
        let t0 = -g.ln();
        let exact = 2.0 * (1.0 - (-t0).exp() - g * t0);
        let w = b.variation[0];
        assert!(exact > 2.3e-3 && exact < 2.5e-3, "{exact}");
        assert!(w >= exact, "{w} < {exact}");
        assert!(w <= 2.0 * exact, "{w} > 2 x {exact}");
        // In fact within 15 % (c_1 = h²/4 is exact; c_2 |A² B| adds 9 %).
        assert!(w <= 1.15 * exact, "{w} vs {exact}");
    }

    #[test]
    fn between_samples_the_exact_solution_is_inside() {
        // From x0 = 0 with u = 1 the solution is 1 - e^{-t}; with u = -1 its negative.
        let sys = scalar("dense");
        let steps = Steps::new(&sys);
        let f = Functional {
            terms: vec![(1.0, 0)],
            constant: 0.0,
        };
        let (rows, _) = ranges(&sys, &steps, &LinearOptions::default(), &[f]).unwrap();
        for (k, row) in rows.iter().enumerate().take(sys.steps) {
            let (lo, hi) = row[0];
            for j in 0..=20 {
                let t = (k as f64 + f64::from(j) / 20.0) * 0.1;
                let x = 1.0 - (-t).exp();
                assert!(
                    lo <= -x && x <= hi,
                    "step {k}, t = {t}: ±{x} outside [{lo}, {hi}]"
                );
            }
            // Not wildly loose: over the step the reachable set is [-(1 - e^{-t1}), 1 - e^{-t1}]
            // (t1 its end). The bound takes the state's part and the inputs' part at their
            // worst instants separately (the state's own decay within the step, h |a| x = 0.1 x,
            // is not credited), and it pays the variation boxes of the steps so far, which the
            // mean input and the variation cannot both reach (up to 0.0027 / (1 - e^{-h}) = 0.028).
            let t1 = (k + 1) as f64 * 0.1;
            let sup = 1.0 - (-t1).exp();
            assert!(hi <= 1.1 * sup + 0.04, "step {k}: {hi} vs {sup}");
        }
    }

    #[test]
    fn only_global_invariants_are_covered() {
        let sys = scalar("dense");
        let scope = StateScope {
            names: &sys.states,
            h: sys.h,
            steps: sys.steps,
        };
        let p = |f: &str| resolve_states(f, &scope, &[]).unwrap();
        assert_eq!(check(&p("always (x <= 2 or x >= 3)")), Ok(()));
        assert_eq!(check(&p("always[0, 1] (x <= 2)")), Ok(()));
        for f in [
            "always[0, 0.5] (x <= 2)",
            "eventually (x <= 2)",
            "always (eventually (x >= 0))",
        ] {
            let e = check(&p(f)).unwrap_err();
            assert!(matches!(e, DenseError::NotInvariant { .. }), "{f}");
            assert!(e.to_string().contains("covers invariants only"), "{e}");
        }
    }
}
