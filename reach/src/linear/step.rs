//! One sound step of a linear hybrid system on a [`Zonotope`]: a known mode
//! (fixed switching), or any of the modes (any-time switching) by a convex
//! relaxation with a fresh symbol per step.

use super::zonotope::{abs_mat_vec, gamma, map_rows, mat_vec, mid_rad, up, Zonotope};
use platoon_model::linear::LinearSystem;
use platoon_sim::linear::LinearSim;

/// The discretised modes: the simulator's f64 matrices and, per entry, how
/// far the rigorous enclosure reaches from them.
#[derive(Clone, Debug)]
pub struct Steps {
    pub n: usize,
    pub p: usize,
    pub sim: LinearSim,
    phi_rad: Vec<Vec<f64>>,
    gamma_rad: Vec<Vec<f64>>,
    pub(super) u_mid: Vec<f64>,
    pub(super) u_rad: Vec<f64>,
    /// Per input, max |u| over its range.
    pub(super) u_abs: Vec<f64>,
    pub(super) any: Option<Relaxed>,
}

/// Any-time switching as `Φ_σ = Φ̄ + s Δ + R_σ` with `s ∈ [-1, 1]` and `|R_σ| <= r_phi`
/// (likewise Γ): Φ̄ and Δ are the half-sum and half-difference of the first
/// and last modes' matrices; the other modes (if any) are residuals.
#[derive(Clone, Debug)]
pub(super) struct Relaxed {
    pub(super) phi: Vec<f64>,
    pub(super) delta: Vec<f64>,
    pub(super) r_phi: Vec<f64>,
    pub(super) gamma: Vec<f64>,
    pub(super) dgamma: Vec<f64>,
    pub(super) r_gamma: Vec<f64>,
    /// Entrywise max over the modes of |Φ̃_σ| and |Γ̃_σ| (the simulator's rounding).
    pub(super) abs_phi: Vec<f64>,
    pub(super) abs_gamma: Vec<f64>,
}

impl Steps {
    pub fn new(sys: &LinearSystem) -> Self {
        let d = sys.discretise();
        let sim = LinearSim::from_discretised(sys, &d);
        let (mut u_mid, mut u_rad, mut u_abs) = (vec![], vec![], vec![]);
        for r in &sys.inputs {
            let (c, rad) = mid_rad(r.lo, r.hi);
            u_mid.push(c);
            u_rad.push(rad);
            u_abs.push(r.lo.abs().max(r.hi.abs()));
        }
        let any = (sys.modes.len() > 1).then(|| relax(&sim, &d));
        Steps {
            n: sys.n(),
            p: sys.p(),
            phi_rad: d.iter().map(|m| m.phi.rad()).collect(),
            gamma_rad: d.iter().map(|m| m.gamma.rad()).collect(),
            sim,
            u_mid,
            u_rad,
            u_abs,
            any,
        }
    }

    /// Entrywise max over the modes of the simulator's |Φ̃| and |Γ̃|.
    pub fn abs_max(&self) -> (Vec<f64>, Vec<f64>) {
        let maxabs = |mats: &[Vec<f64>]| -> Vec<f64> {
            (0..mats[0].len())
                .map(|i| mats.iter().map(|m| m[i].abs()).fold(0.0, f64::max))
                .collect()
        };
        (maxabs(&self.sim.phi), maxabs(&self.sim.gamma))
    }

    /// Per state, how far one step of the f64 simulator from a state of
    /// magnitude at most `hull` can land from the exact step of its mode
    /// (any mode): `rad(Φ) hull + rad(Γ) u_abs` (its matrices are the
    /// enclosures' midpoints) plus its rounding, `γ (|Φ̃| hull + |Γ̃| u_abs)`.
    pub(super) fn sim_deviation(&self, hull: &[f64]) -> Vec<f64> {
        let g = gamma(self.n + self.p + 2);
        let mut out = vec![0.0f64; self.n];
        for m in 0..self.sim.phi.len() {
            let abs_phi: Vec<f64> = self.sim.phi[m].iter().map(|x| x.abs()).collect();
            let abs_gam: Vec<f64> = self.sim.gamma[m].iter().map(|x| x.abs()).collect();
            let rb = abs_mat_vec(&self.phi_rad[m], hull, self.n);
            let ru = abs_mat_vec(&self.gamma_rad[m], &self.u_abs, self.n);
            let pb = abs_mat_vec(&abs_phi, hull, self.n);
            let gu = abs_mat_vec(&abs_gam, &self.u_abs, self.n);
            for i in 0..self.n {
                let d = up(rb[i] + ru[i] + g * up(pb[i] + gu[i], 2), 4);
                out[i] = out[i].max(d);
            }
        }
        out
    }

    /// Appends the inputs' generators `Γ u_rad` (one per input) for Γ (n x p).
    fn input_gens(&self, g: &[f64], z: &mut Zonotope) {
        for j in (0..self.p).filter(|&j| self.u_rad[j] > 0.0) {
            for (i, row) in z.rows.iter_mut().enumerate() {
                row.push(g[i * self.p + j] * self.u_rad[j]);
            }
        }
    }

    /// The error box of a step: `|M| E + extra`, plus the rounding of the
    /// reach's and the simulator's dot products (2 γ (|M| B + |N| U)), rounded up.
    fn err(
        &self,
        abs_m: &[f64],
        abs_n: &[f64],
        z: &Zonotope,
        b: &[f64],
        extra: &[f64],
    ) -> Vec<f64> {
        let me = abs_mat_vec(abs_m, &z.err, self.n);
        let mb = abs_mat_vec(abs_m, b, self.n);
        let nu = abs_mat_vec(abs_n, &self.u_abs, self.n);
        let g = 2.0 * gamma(self.n + self.p + 3);
        (0..self.n)
            .map(|i| up(me[i] + extra[i] + g * up(mb[i] + nu[i], 2), 4))
            .collect()
    }

    /// The exact step of mode `m` from every state of `z`, for every input.
    pub fn fixed(&self, z: &Zonotope, m: usize) -> Zonotope {
        let (phi, gam) = (&self.sim.phi[m], &self.sim.gamma[m]);
        let b = z.hull_abs();
        let mut center = mat_vec(phi, &z.center, self.n);
        let gu = mat_vec(gam, &self.u_mid, self.n);
        for (c, g) in center.iter_mut().zip(&gu) {
            *c += g;
        }
        let mut out = Zonotope {
            n: self.n,
            center,
            rows: map_rows(phi, &z.rows),
            err: Vec::new(),
        };
        self.input_gens(gam, &mut out);
        // The enclosure's width: (Φ - Φ̃) x and (Γ - Γ̃) u.
        let rb = abs_mat_vec(&self.phi_rad[m], &b, self.n);
        let ru = abs_mat_vec(&self.gamma_rad[m], &self.u_abs, self.n);
        let extra: Vec<f64> = rb.iter().zip(&ru).map(|(a, c)| up(a + c, 2)).collect();
        let abs_phi: Vec<f64> = phi.iter().map(|x| x.abs()).collect();
        let abs_gam: Vec<f64> = gam.iter().map(|x| x.abs()).collect();
        out.err = self.err(&abs_phi, &abs_gam, z, &b, &extra);
        out
    }

    /// Every mode's step from every state of `z`, for every input (any-time
    /// switching): `Φ̄ x + Γ̄ u + s (Δ x + δΓ u) + R`, where `s Δ c + s δΓ u_mid`
    /// is one fresh generator and the bilinear rest `s Δ G s'` is boxed into
    /// fresh per-state generators.
    pub fn any(&self, z: &Zonotope, kept: usize) -> Zonotope {
        let Some(r) = &self.any else {
            return self.fixed(z, 0);
        };
        let b = z.hull_abs();
        let mut center = mat_vec(&r.phi, &z.center, self.n);
        let gu = mat_vec(&r.gamma, &self.u_mid, self.n);
        for (c, g) in center.iter_mut().zip(&gu) {
            *c += g;
        }
        let mut out = Zonotope {
            n: self.n,
            center,
            rows: map_rows(&r.phi, &z.rows),
            err: Vec::new(),
        };
        self.input_gens(&r.gamma, &mut out);
        // s (Δ c + δΓ u_mid): exactly one symbol.
        let mut dc = mat_vec(&r.delta, &z.center, self.n);
        for (d, g) in dc.iter_mut().zip(mat_vec(&r.dgamma, &self.u_mid, self.n)) {
            *d += g;
        }
        // |s Δ G s'| <= Σ_j |Δ g_j|; |s δΓ u_rad t| <= |δΓ| u_rad; residuals R B + R_Γ U.
        let bx = self.bilinear(&map_rows(&r.delta, &z.rows), &mut out, kept);
        let du = abs_mat_vec(&r.dgamma, &self.u_rad, self.n);
        let de = abs_mat_vec(&r.delta, &z.err, self.n);
        let rb = abs_mat_vec(&r.r_phi, &b, self.n);
        let ru = abs_mat_vec(&r.r_gamma, &self.u_abs, self.n);
        let k = z.count() + self.n;
        // Rounding of Δ c, Δ g_j (and of the sums above) are covered as the reach's own dot products.
        let abs_delta: Vec<f64> = r.delta.iter().map(|x| x.abs()).collect();
        let dround = abs_mat_vec(&abs_delta, &b, self.n);
        let g = 2.0 * gamma(self.n + self.p + 3);
        for i in 0..self.n {
            let s = up(
                up(bx[i], k) + du[i] + de[i] + rb[i] + ru[i] + g * dround[i],
                6,
            );
            if s > 0.0 {
                out.push_axis(i, s);
            }
        }
        out.push(&dc);
        let mut abs_bar: Vec<f64> = r.phi.iter().map(|x| x.abs()).collect();
        for (a, m) in abs_bar.iter_mut().zip(&r.abs_phi) {
            *a += m;
        }
        let mut abs_gbar: Vec<f64> = r.gamma.iter().map(|x| x.abs()).collect();
        for (a, m) in abs_gbar.iter_mut().zip(&r.abs_gamma) {
            *a += m;
        }
        let abs_phi: Vec<f64> = r.phi.iter().map(|x| x.abs()).collect();
        // The error box moves by |Φ̄| (its |Δ| and R parts are in the boxes above);
        // the rounding term uses |Φ̄| + max |Φ̃_σ|, covering the reach's and the simulator's.
        let me = abs_mat_vec(&abs_phi, &z.err, self.n);
        let mb = abs_mat_vec(&abs_bar, &b, self.n);
        let nu = abs_mat_vec(&abs_gbar, &self.u_abs, self.n);
        out.err = (0..self.n)
            .map(|i| up(me[i] + g * up(mb[i] + nu[i], 2), 3))
            .collect();
        out
    }
}

impl Steps {
    /// The bilinear term `Σ_g (s s_g) Δ g` with a fresh symbol per product:
    /// the `kept` largest columns of `ΔG` become generators of `out` (their
    /// correlation across states kept: this is what proves PLAA01-BND42), the
    /// rest is boxed (returned, per state).
    pub(super) fn bilinear(&self, dg: &[Vec<f64>], out: &mut Zonotope, kept: usize) -> Vec<f64> {
        let m = dg.first().map_or(0, Vec::len);
        let mut norms = vec![0.0f64; m];
        for row in dg {
            for (a, d) in norms.iter_mut().zip(row) {
                *a += d.abs();
            }
        }
        let mut order: Vec<usize> = (0..m).collect();
        if kept < m {
            order.select_nth_unstable_by(kept, |&a, &b| norms[b].total_cmp(&norms[a]));
        }
        let mut boxed = vec![true; m];
        for &j in &order[..kept.min(m)] {
            let g: Vec<f64> = dg.iter().map(|r| r[j]).collect();
            out.push(&g);
            boxed[j] = false;
        }
        dg.iter()
            .map(|row| {
                let mut rest = 0.0;
                for (d, b) in row.iter().zip(&boxed) {
                    if *b {
                        rest += d.abs();
                    }
                }
                rest
            })
            .collect()
    }
}

/// Φ̄, Δ and the residual bound of every mode (entrywise, rounded up).
fn relax(sim: &LinearSim, d: &[platoon_model::linear::Discretised]) -> Relaxed {
    let last = sim.phi.len() - 1;
    let half = |a: &[f64], b: &[f64], sign: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| (y + sign * x) / 2.0).collect()
    };
    let phi = half(&sim.phi[0], &sim.phi[last], 1.0);
    let delta = half(&sim.phi[0], &sim.phi[last], -1.0);
    let gamma = half(&sim.gamma[0], &sim.gamma[last], 1.0);
    let dgamma = half(&sim.gamma[0], &sim.gamma[last], -1.0);
    let resid = |mats: &[Vec<f64>], bar: &[f64], del: &[f64], rads: Vec<Vec<f64>>| -> Vec<f64> {
        let mut out = vec![0.0f64; bar.len()];
        for (s, (m, rad)) in mats.iter().zip(rads).enumerate() {
            let sign = if s == 0 {
                -1.0
            } else if s == last {
                1.0
            } else {
                0.0
            };
            for i in 0..bar.len() {
                let diff = (m[i] - bar[i] - sign * del[i]).abs();
                let round = 8.0 * U * (m[i].abs() + bar[i].abs() + del[i].abs());
                out[i] = out[i].max(up(diff + round + rad[i], 3));
            }
        }
        out
    };
    let r_phi = resid(
        &sim.phi,
        &phi,
        &delta,
        d.iter().map(|m| m.phi.rad()).collect(),
    );
    let r_gamma = resid(
        &sim.gamma,
        &gamma,
        &dgamma,
        d.iter().map(|m| m.gamma.rad()).collect(),
    );
    let maxabs = |mats: &[Vec<f64>]| -> Vec<f64> {
        (0..mats[0].len())
            .map(|i| mats.iter().map(|m| m[i].abs()).fold(0.0, f64::max))
            .collect()
    };
    Relaxed {
        abs_phi: maxabs(&sim.phi),
        abs_gamma: maxabs(&sim.gamma),
        phi,
        delta,
        r_phi,
        gamma,
        dgamma,
        r_gamma,
    }
}

const U: f64 = 1.0 / 9_007_199_254_740_992.0;
