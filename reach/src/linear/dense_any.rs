//! Dense time under any-time switching: every measurable switching signal
//! (the mode may change at any instant, within a step too) and every
//! measurable input in its box.
//!
//! **The relaxation.** Every mode is `A_m = Ā + s_m Δ + R_m` with Ā and Δ the
//! f64 half-sum and half-difference of the first and last modes (s = -1, +1;
//! 0 for the others) and `|R_m| <= r` entrywise, bounded in interval
//! arithmetic from the decimals the scenario wrote; likewise `B_m = B̄ + (B_m
//! - B̄)` with `|B_m - B̄| <= r_B`. A run under any switching signal is then a
//! run of `x' = Ā x + B̄ u + s(t) Δ x + e(t)` with `|s| <= 1` measurable and
//! `|e| <= r |x| + r_B |u|` (the minimum dwells are relaxed: a superset).
//!
//! **One step** from x_k (variation of constants, τ in [0, h]):
//! `x_{k+1} = e^{Āh} x_k + ∫ e^{Ā(h-τ)} B̄ u + [∫ s(τ) K(τ) dτ] x_k + c_k`
//! with `K(τ) = e^{Ā(h-τ)} Δ e^{Āτ}` and
//! `c_k = ∫ e^{Ā(h-τ)} (s Δ (x(τ) - e^{Āτ} x_k) + e) dτ`.
//! 1. The first two terms are the dense step of the mean mode (Ā, B̄):
//!    [`Steps::fixed`] made dense by [`ModeBounds`] (`dense.rs`).
//! 2. `∫ s K` by the lens of `dense.rs` ([`super::dense::Within::Lens`]) with
//!    r = 1: `K(h/2) a + K'(h/2) b` plus at most `h³/24 max |K''|`, where
//!    `(a, b) = (∫ s, ∫ (τ - h/2) s)` lies in the zonotope with generators
//!    (h/2, h²/8), (h/2, -h²/8), (0, h²/16). So the term is
//!    `Σ_i σ_i G_i x_k` with three fresh symbols σ_i per step, `G_1, G_2 =
//!    (h/2) K_m ± (h²/8) K'_m`, `G_3 = (h²/16) K'_m`; `K'(τ) = e^{Ā(h-τ)} C
//!    e^{Āτ}` with `C = ΔĀ - ĀΔ`, `K'' = e^{Ā(h-τ)} (CĀ - ĀC) e^{Āτ}`. As in the
//!    sampled relaxation (`step.rs`), `σ_i G_i c` are generators and the
//!    bilinear rest `σ_i G_i G ξ` keeps its largest products as generators
//!    (fresh symbols), the others boxed.
//! 3. `|c_k| <= E |Δ| E W h²/2 + h E (r X + r_B u_abs)` per state, where
//!    `E >= |e^{Āσ}|` on [0, h] (the series of |Ā|), `X >= |x(τ)|` over the
//!    step and `W = (|B̄| + r_B) u_abs + (|Δ| + r) X` (so that
//!    `|x(τ) - e^{Āτ} x_k| <= τ E W`). X is an a-priori bound: with
//!    `M = |Ā| + |Δ| + r` and `b = (|B̄| + r_B) u_abs`, `|x|` is at most the
//!    solution of `y' = M y + b` from `y(0) = |x_k|` (comparison, M
//!    non-negative), which grows, so `X = e^{Mh} |x_k| + h e^{Mh} b` (the
//!    series of M, its tail bounded) bounds it over the step.
//! 4. The f64 simulator's runs (a mode per step, the input held) are dense
//!    runs but for its rounding and its matrices' distance to the exact
//!    e^{A_m h}: [`Steps::sim_deviation`], a box per step.
//!
//! **Between the samples**, `x(kh + t) = e^{Āt} x_k + ∫_0^t e^{Ā(t-τ)} B̄ u +
//! ∫_0^t e^{Ā(t-τ)} (s Δ x + e)`: the mean mode's bounds over the instants
//! (`dense.rs`, item 2) plus the box `h E ((|Δ| + r) X + r_B u_abs)`.

use super::dense::{
    geometric, mul, norm_inf, Along, DenseError, Functional, ModeBounds, Within, TERMS,
};
use super::step::Steps;
use super::zonotope::{abs_mat_vec, gamma, map_rows, mat_vec, up, Zonotope};
use super::{LinearOptions, LinearReachError};
use inari::Interval;
use platoon_model::linear::expm::decimal;
use platoon_model::linear::{LinearSystem, Mode, Switching};
use platoon_model::rigorous::point as pt;

/// Every bound of a dense any-time step that depends on the system only.
#[derive(Clone, Debug)]
pub struct AnyTime {
    n: usize,
    /// The mean mode (Ā, B̄) as a fixed-switching system, its steps and dense bounds.
    mean_steps: Steps,
    mean: ModeBounds,
    /// G_1, G_2, G_3 (n x n, f64 midpoints).
    g: [Vec<f64>; 3],
    /// Σ_i rad(G_i) and Σ_i |G_i| (entrywise, rounded up).
    g_rad: Vec<f64>,
    g_abs: Vec<f64>,
    /// `h³/24 E |CĀ - ĀC| E` (n x n).
    rem: Vec<f64>,
    /// `E |Δ| E h²/2` (n x n).
    couple: Vec<f64>,
    /// `h E` (n x n).
    he: Vec<f64>,
    /// `e^{Mh}` (upper bound, n x n) with `M = |Ā| + |Δ| + r`, and `|Δ| + r`.
    exp_grow: Vec<f64>,
    delta_r: Vec<f64>,
    /// Per state, `(|B̄| + r_B) u_abs` and `r_B u_abs`.
    drive: Vec<f64>,
    r_b_u: Vec<f64>,
    /// `r` (n x n).
    r: Vec<f64>,
    /// An upper bound of h.
    h: f64,
}

/// What a step needs of its start set: `|x_k|`, the a-priori bound X, its
/// image `(|Δ| + r) X` and the box added between the samples.
pub struct StepBound {
    hull: Vec<f64>,
    x: Vec<f64>,
    dx: Vec<f64>,
    between: Vec<f64>,
}

fn ivs(v: &[f64]) -> Vec<Interval> {
    v.iter().map(|&x| decimal(x)).collect()
}

fn sups(v: &[Interval]) -> Vec<f64> {
    v.iter().map(|x| x.sup()).collect()
}

fn mags(v: &[Interval]) -> Vec<Interval> {
    v.iter().map(|x| pt(x.mag())).collect()
}

/// `Σ_{k <= TERMS} A^k t^k / k!` plus the tail box per entry (‖A‖ t < TERMS + 2).
fn expm_series(a: &[Interval], n: usize, t: Interval, norm_a: f64) -> Vec<Interval> {
    let tail = geometric((pt(norm_a) * t).sup(), TERMS + 1, TERMS + 2);
    let mut out = vec![Interval::try_from((-tail, tail)).unwrap_or(Interval::ENTIRE); n * n];
    let mut term: Vec<Interval> = (0..n * n)
        .map(|i| pt(if i % (n + 1) == 0 { 1.0 } else { 0.0 }))
        .collect();
    for k in 0..=TERMS {
        if k > 0 {
            term = mul(a, &term, n, n, n);
            let f = t / pt(f64::from(k));
            term.iter_mut().for_each(|x| *x *= f);
        }
        for (o, x) in out.iter_mut().zip(&term) {
            *o += *x;
        }
    }
    out
}

fn add(a: &[Interval], b: &[Interval], sign: f64) -> Vec<Interval> {
    a.iter().zip(b).map(|(x, y)| *x + pt(sign) * *y).collect()
}

fn scale(a: &[Interval], s: Interval) -> Vec<Interval> {
    a.iter().map(|x| *x * s).collect()
}

/// `a v` for a non-negative n x n matrix and vector, rounded up.
fn apply(a: &[f64], v: &[f64]) -> Vec<f64> {
    abs_mat_vec(a, v, v.len())
}

impl AnyTime {
    pub fn new(sys: &LinearSystem) -> Result<Self, DenseError> {
        let (n, p) = (sys.n(), sys.p());
        let (first, last) = (&sys.modes[0], &sys.modes[sys.modes.len() - 1]);
        let half = |x: &[f64], y: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(y).map(|(a, b)| (b + s * a) / 2.0).collect()
        };
        let (a_bar, delta) = (half(&first.a, &last.a, 1.0), half(&first.a, &last.a, -1.0));
        let b_bar = half(&first.b, &last.b, 1.0);
        let mean_sys = LinearSystem {
            modes: vec![Mode {
                name: format!("the mean of {} and {}", first.name, last.name),
                a: a_bar.clone(),
                b: b_bar.clone(),
            }],
            switching: Switching::Fixed(vec![(0, 0)]),
            ..sys.clone()
        };
        let mean_steps = Steps::new(&mean_sys);
        let mean = ModeBounds::new(&mean_sys, &mean_steps, &mean_sys.modes[0], Within::Lens)?;
        let (a_iv, d_iv) = (
            ivs(&a_bar),
            delta.iter().map(|&x| pt(x)).collect::<Vec<_>>(),
        );
        let last_m = sys.modes.len() - 1;
        let mut r = vec![0.0f64; n * n];
        let mut r_b = vec![0.0f64; n * p];
        for (m, mode) in sys.modes.iter().enumerate() {
            let s = if m == 0 {
                -1.0
            } else if m == last_m {
                1.0
            } else {
                0.0
            };
            let res = add(&add(&ivs(&mode.a), &a_iv, -1.0), &d_iv, -s);
            for (o, x) in r.iter_mut().zip(&res) {
                *o = o.max(x.mag());
            }
            for (o, x) in r_b.iter_mut().zip(add(&ivs(&mode.b), &ivs(&b_bar), -1.0)) {
                *o = o.max(x.mag());
            }
        }
        let h = decimal(sys.h);
        let norm_a = norm_inf(&a_iv, n, n, None);
        let e_half = expm_series(&a_iv, n, h / pt(2.0), norm_a);
        let e_abs = sups(&expm_series(&mags(&a_iv), n, h, norm_a));
        let c = add(
            &mul(&d_iv, &a_iv, n, n, n),
            &mul(&a_iv, &d_iv, n, n, n),
            -1.0,
        );
        let k_mid = mul(&mul(&e_half, &d_iv, n, n, n), &e_half, n, n, n);
        let k_der = mul(&mul(&e_half, &c, n, n, n), &e_half, n, n, n);
        let (h2, h8, h16) = (h / pt(2.0), h * h / pt(8.0), h * h / pt(16.0));
        let gs = [
            add(&scale(&k_mid, h2), &scale(&k_der, h8), 1.0),
            add(&scale(&k_mid, h2), &scale(&k_der, h8), -1.0),
            scale(&k_der, h16),
        ];
        let mut g_rad = vec![0.0f64; n * n];
        let mut g_abs = vec![0.0f64; n * n];
        for g in &gs {
            for (i, x) in g.iter().enumerate() {
                let m = x.mid();
                g_rad[i] = up(
                    g_rad[i] + (pt(x.sup()) - pt(m)).sup().max((pt(m) - pt(x.inf())).sup()),
                    1,
                );
                g_abs[i] = up(g_abs[i] + x.mag(), 1);
            }
        }
        let g = gs.map(|g| g.iter().map(|x| x.mid()).collect());
        let e_iv: Vec<Interval> = e_abs.iter().map(|&x| pt(x)).collect();
        let d_abs = mags(&d_iv);
        let cc = mags(&add(
            &mul(&c, &a_iv, n, n, n),
            &mul(&a_iv, &c, n, n, n),
            -1.0,
        ));
        let h3 = h * h * h / pt(24.0);
        let rem = sups(&scale(&mul(&mul(&e_iv, &cc, n, n, n), &e_iv, n, n, n), h3));
        let couple = sups(&scale(
            &mul(&mul(&e_iv, &d_abs, n, n, n), &e_iv, n, n, n),
            h * h / pt(2.0),
        ));
        let he = sups(&scale(&e_iv, h));
        let abs_a = sups(&mags(&a_iv));
        let delta_r: Vec<f64> = delta
            .iter()
            .zip(&r)
            .map(|(d, x)| up(d.abs() + x, 1))
            .collect();
        let grow: Vec<Interval> = abs_a
            .iter()
            .zip(&delta_r)
            .map(|(a, d)| pt(up(a + d, 1)))
            .collect();
        let norm_m = norm_inf(&grow, n, n, None);
        let hm = (h * pt(norm_m)).sup();
        let limit = f64::from(TERMS + 2) / 2.0;
        if hm.is_nan() || hm >= limit {
            return Err(DenseError::StepTooLong {
                mode: "the modes' hull".into(),
                ha: hm,
                limit,
            });
        }
        let exp_grow = sups(&expm_series(&grow, n, h, norm_m));
        let b_abs: Vec<f64> = b_bar
            .iter()
            .zip(&r_b)
            .map(|(b, x)| up(b.abs() + x, 1))
            .collect();
        let u_abs = &mean_steps.u_abs;
        Ok(AnyTime {
            n,
            drive: abs_mat_vec(&b_abs, u_abs, n),
            r_b_u: abs_mat_vec(&r_b, u_abs, n),
            mean_steps,
            mean,
            g,
            g_rad,
            g_abs,
            rem,
            couple,
            he,
            exp_grow,
            delta_r,
            r,
            h: h.sup(),
        })
    }

    /// `|x_k|` and the a-priori bound `X = e^{Mh} |x_k| + h e^{Mh} b` of `|x|`
    /// over the step from `z` (the solution of `y' = M y + b` from |x_k| at
    /// h, which bounds |x| by comparison, M being non-negative, and grows),
    /// or none when X is not finite (the enclosure diverges).
    pub fn bound(&self, z: &Zonotope) -> Option<StepBound> {
        let hull = z.hull_abs();
        let grown = apply(&self.exp_grow, &hull);
        let driven = apply(&self.exp_grow, &self.drive);
        let x: Vec<f64> = (0..self.n)
            .map(|i| up(grown[i] + up(self.h * driven[i], 1), 2))
            .collect();
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        let dx = apply(&self.delta_r, &x);
        let w: Vec<f64> = (0..self.n).map(|i| up(dx[i] + self.r_b_u[i], 1)).collect();
        let between = apply(&self.he, &w);
        Some(StepBound {
            hull,
            x,
            dx,
            between,
        })
    }

    /// The set of step k+1 from `z` (step k) under any switching and any input.
    pub fn step(&self, steps: &Steps, z: &Zonotope, b: &StepBound, kept: usize) -> Zonotope {
        let mut out = self.mean_steps.fixed(z, 0);
        self.mean.add_variation(&mut out, z.count());
        let n = self.n;
        let mut dg: Vec<Vec<f64>> = vec![Vec::with_capacity(3 * z.count()); n];
        for g in &self.g {
            out.push(&mat_vec(g, &z.center, n));
            for (row, add) in dg.iter_mut().zip(map_rows(g, &z.rows)) {
                row.extend(add);
            }
        }
        let boxed = steps.bilinear(&dg, &mut out, kept);
        let w: Vec<f64> = (0..n).map(|i| up(self.drive[i] + b.dx[i], 1)).collect();
        let coupling = apply(&self.couple, &w);
        let rx = apply(&self.r, &b.x);
        let e = apply(
            &self.he,
            &(0..n)
                .map(|i| up(rx[i] + self.r_b_u[i], 1))
                .collect::<Vec<_>>(),
        );
        let rem = apply(&self.rem, &b.hull);
        let widths = apply(&self.g_rad, &b.hull);
        let errs = apply(&self.g_abs, &z.err);
        let round = apply(&self.g_abs, &b.hull);
        let sim = steps.sim_deviation(&b.hull);
        let g = 2.0 * gamma(n + 3);
        let m = z.count();
        for i in 0..n {
            let s = up(boxed[i], 3 * m + n)
                + coupling[i]
                + e[i]
                + rem[i]
                + widths[i]
                + errs[i]
                + g * round[i]
                + sim[i];
            let s = up(s, 8);
            if s > 0.0 {
                out.push_axis(i, s);
            }
        }
        out
    }

    /// A functional's bounds over the instants of a step (the mean mode's).
    pub fn along(&self, f: &Functional) -> Along {
        self.mean.along(f)
    }

    /// `[lo, hi]` of `f` over every instant of the step from `z` (`b` its bound).
    pub fn range(&self, z: &Zonotope, b: &StepBound, along: &Along, f: &Functional) -> (f64, f64) {
        let (lo, hi) = along.range(z, &b.hull, f);
        let mut s = 0.0;
        for &(c, i) in &f.terms {
            s += c.abs() * b.between[i];
        }
        let s = up(s, f.terms.len());
        ((pt(lo) - pt(s)).inf(), (pt(hi) + pt(s)).sup())
    }
}

/// Per step k (0..=steps) and functional, `[lo, hi]` over every dense-time
/// state of the instants [kh, (k+1) h] under any switching (the last step:
/// at T), and the largest generator count.
pub fn ranges(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    fs: &[Functional],
) -> Result<super::dense::Ranges, LinearReachError> {
    let any = AnyTime::new(sys)?;
    let along: Vec<Along> = fs.iter().map(|f| any.along(f)).collect();
    let mut out = Vec::with_capacity(sys.steps + 1);
    let mut most = 0;
    flowpipe(sys, steps, opts, &any, |k, z, b| {
        most = most.max(z.count());
        let row: Vec<(f64, f64)> = match b {
            Some(b) => fs
                .iter()
                .zip(&along)
                .map(|(f, a)| any.range(z, b, a, f))
                .collect(),
            None => fs.iter().map(|f| z.range(&f.terms, f.constant)).collect(),
        };
        out.push(super::dense::finite(k, row)?);
        Ok(())
    })?;
    Ok((out, most))
}

/// Calls `f(k, X_k, bound of step k)` for k = 0..=steps (no bound at the
/// last): X_k contains every dense-time state at k h under any switching.
pub fn flowpipe(
    sys: &LinearSystem,
    steps: &Steps,
    opts: &LinearOptions,
    any: &AnyTime,
    mut f: impl FnMut(usize, &Zonotope, Option<&StepBound>) -> Result<(), LinearReachError>,
) -> Result<(), LinearReachError> {
    let mut z = Zonotope::from_box(&sys.initial);
    let flush = ((opts.error_flush / sys.h).round() as usize).max(1);
    for k in 0..sys.steps {
        if k % flush == 0 {
            z.flush_err();
        }
        let Some(b) = any.bound(&z) else {
            return Err(LinearReachError::Diverged { step: k });
        };
        f(k, &z, Some(&b))?;
        z = any.step(steps, &z, &b, opts.bilinear_kept);
        z.reduce(opts.max_generators.max(2 * sys.n()));
    }
    f(sys.steps, &z, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::linear::load_linear;

    /// The modes `Ā ∓ Δ` with Ā a rotation at 3 rad/s and Δ = diag(1, -1),
    /// h = 0.2: Ā and Δ do not commute, so `K(τ) = e^{Ā(h-τ)} Δ e^{Āτ}` bends
    /// within the step and the lens's first order misses part of `∫ s K`.
    fn bent() -> LinearSystem {
        let text = "kind = \"linear\"\nh = 0.2\nT = 1\nstates = [\"x1\", \"x2\"]\ntime = \"dense\"\n[[input]]\nname = \"u\"\nlo = 0\nhi = 0\n[[mode]]\nname = \"a\"\nA = [[-1, 3], [-3, 1]]\nB = [[0], [0]]\n[[mode]]\nname = \"b\"\nA = [[1, 3], [-3, -1]]\nB = [[0], [0]]\n[switching]\nkind = \"any\"\n";
        load_linear("bent", text, &[]).unwrap()
    }

    /// `sup_s dᵀ (∫ s K) x = ∫ |dᵀ K(τ) x| dτ` (s = its sign), by the midpoint
    /// rule, with `e^{Āτ}` the rotation by 3τ.
    fn exact_support(d: [f64; 2], x: [f64; 2], h: f64) -> f64 {
        let rot = |t: f64| {
            [
                [(3.0 * t).cos(), (3.0 * t).sin()],
                [-(3.0 * t).sin(), (3.0 * t).cos()],
            ]
        };
        let steps = 20_000;
        let dt = h / f64::from(steps);
        (0..steps)
            .map(|j| {
                let t = (f64::from(j) + 0.5) * dt;
                let (r, l) = (rot(t), rot(h - t));
                let y = [
                    r[0][0] * x[0] + r[0][1] * x[1],
                    r[1][0] * x[0] + r[1][1] * x[1],
                ];
                let y = [y[0], -y[1]];
                let z = [
                    l[0][0] * y[0] + l[0][1] * y[1],
                    l[1][0] * y[0] + l[1][1] * y[1],
                ];
                (d[0] * z[0] + d[1] * z[1]).abs() * dt
            })
            .sum()
    }

    /// The three generators and the remainder hold `sup_s dᵀ (∫ s K) x` in
    /// 48 directions, within 1.5 times it plus 0.05. (In these directions the
    /// first order alone holds it too, by 23 % at least: the remainder is
    /// there for the proof, not seen needed.)
    #[test]
    fn the_switching_share_holds_the_exact_support() {
        let sys = bent();
        let any = AnyTime::new(&sys).unwrap();
        for k in 0..24 {
            let a = f64::from(k) * std::f64::consts::PI / 12.0;
            for (d, x) in [
                ([a.cos(), a.sin()], [1.0, 0.0]),
                ([1.0, 0.0], [a.cos(), a.sin()]),
            ] {
                let lens: f64 = any
                    .g
                    .iter()
                    .map(|g| {
                        (d[0] * (g[0] * x[0] + g[1] * x[1]) + d[1] * (g[2] * x[0] + g[3] * x[1]))
                            .abs()
                    })
                    .sum();
                let ax = [x[0].abs(), x[1].abs()];
                let extra = |m: &[f64]| {
                    d[0].abs() * (m[0] * ax[0] + m[1] * ax[1])
                        + d[1].abs() * (m[2] * ax[0] + m[3] * ax[1])
                };
                let exact = exact_support(d, x, 0.2);
                let bound = lens + extra(&any.rem) + extra(&any.g_rad);
                assert!(
                    exact <= bound * (1.0 + 1e-9),
                    "d {d:?} x {x:?}: {exact} > {bound}"
                );
                assert!(
                    bound <= 1.5 * exact + 0.01,
                    "d {d:?} x {x:?}: {bound} vs {exact}"
                );
            }
        }
    }
}
