//! The exact worst value of a linear functional at one step over every mode
//! sequence and every input, by a best-first search over costates.
//!
//! For `x_{j+1} = Φ_{m_j} x_j + Γ_{m_j} u_j`, the minimum of `dᵀ x_k` over the
//! inputs of one mode sequence is `Σ_j min_u (Γ_{m_j}ᵀ p_{j+1})ᵀ u + min_{x0} p_0ᵀ x0`
//! with the costates `p_k = d`, `p_j = Φ_{m_j}ᵀ p_{j+1}`. The search goes
//! backwards from step k over pairs (costate p at step j, accumulated c of the
//! steps j..k), ordered by the lower bound `c + min_{x ∈ R_j} pᵀ x` where `R_j`
//! is the zonotope enclosure at step j (which contains every exact and every
//! simulated state there) reduced to `LinearOptions::exact_generators`
//! generators, the others boxed into its error box ([`Reduced`]: it contains
//! the enclosure), intersected with the enclosure's box: the bound is
//! `pᵀ c - Σ_j |pᵀ g_j| - Σ_i |p_i| E_i` rounded outward, or the box's where
//! that is larger (the initial step is its box). The box alone was too loose
//! to cut the any-time PLAA01's pairs in the directions their costates part
//! in; the zonotope keeps those directions' correlations. The cut, the merge
//! and the frontier's bound use it; the re-anchoring of `back` keeps the box,
//! its costate difference being an interval centred on zero, whose worst over
//! a set depends only on the set's `|x_i|`, which the box gives. A pair at
//! step 0 popped first is
//! the optimum: every other pair's completions are at least its bound (A*,
//! the bound is admissible). Pairs whose bound reaches a cutoff (the best
//! replayed value, less a tolerance) are never expanded: the step cannot be
//! worse than the cutoff.
//!
//! Soundness: Φ and Γ are the rigorous interval enclosures (`expm.rs`), so
//! the interval costates contain those of the exact matrices and of the
//! simulator's midpoints; c is accumulated with outward rounding and, per
//! step, less `|p_{j+1}|ᵀ ε_j` where `ε_j` bounds the simulator's rounding of
//! that step (γ times `|Φ̃| |x_j| + |Γ̃| |u|`, `|x_j|` from the enclosure), so
//! the bound holds for the exact zero-order hold and for every f64 run.
//! Minimum dwells are relaxed (a superset of the sequences: still sound); the
//! initial mode and fixed switching are kept.

use super::zonotope::{gamma, up, Zonotope};
use inari::Interval;
use platoon_model::linear::{IMat, LinearSystem, Switching};
use std::collections::HashMap;

fn pt(x: f64) -> Interval {
    Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE)
}

fn iv(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// What the search needs of a step's enclosure: the box of its states, the
/// enclosure itself with few generators, and the bound of the simulator's
/// rounding on the step that starts there.
#[derive(Clone, Debug)]
pub struct StepBox {
    pub states: Vec<Interval>,
    /// Per state, a bound of the simulator's rounding error of the step from here.
    pub sim_err: Vec<f64>,
    /// The step's zonotope reduced to a few generators (it contains the
    /// enclosure, error box included); none when the search keeps to the box.
    pub zono: Option<Reduced>,
}

/// A zonotope `{c + G s : s ∈ [-1, 1]^g} ⊕ [-E, E]` that contains a step's
/// enclosure: its `g` least flat generators kept, the others boxed into E
/// (Girard's reduction, sound: the box of a sum of generators contains it).
#[derive(Clone, Debug)]
pub struct Reduced {
    center: Vec<f64>,
    /// The generators by rows: `rows[i][j]` is state i of generator j.
    rows: Vec<Vec<f64>>,
    err: Vec<f64>,
    /// Per state, an upper bound of `|c_i| + Σ_j |g_ij| + E_i` (of `|x_i|` over the set).
    mag: Vec<f64>,
    /// `rest[b][i]`: an upper bound of `Σ_{j >= b BLOCK} |g_ij|` (the blocks not yet summed).
    rest: Vec<Vec<f64>>,
}

/// Generators summed at a time by [`Reduced::bound`] before it checks whether to stop.
const BLOCK: usize = 32;

impl Reduced {
    /// `z` with at most `g` generators.
    pub fn of(z: &Zonotope, g: usize) -> Self {
        let (n, m) = (z.n, z.count());
        let mut order: Vec<usize> = (0..m).collect();
        if g < m {
            let mut key = vec![0.0f64; m];
            let mut li = vec![0.0f64; m];
            for r in &z.rows {
                for (j, x) in r.iter().enumerate() {
                    key[j] += x.abs();
                    li[j] = li[j].max(x.abs());
                }
            }
            for (k, l) in key.iter_mut().zip(&li) {
                *k -= l;
            }
            order.select_nth_unstable_by(g, |&a, &b| key[b].total_cmp(&key[a]));
        }
        let (kept, boxed) = order.split_at_mut(g.min(m));
        // The largest first, so that a partial sum soon shows a bound short of a cut.
        let norm = |j: usize| -> f64 { z.rows.iter().map(|r| r[j].abs()).sum() };
        let mut kept: Vec<(f64, usize)> = kept.iter().map(|&j| (norm(j), j)).collect();
        kept.sort_by(|a, b| b.0.total_cmp(&a.0));
        let kept: Vec<usize> = kept.into_iter().map(|x| x.1).collect();
        let boxed = &*boxed;
        let rows: Vec<Vec<f64>> = z
            .rows
            .iter()
            .map(|r| kept.iter().map(|&j| r[j]).collect())
            .collect();
        let err: Vec<f64> = (0..n)
            .map(|i| {
                let s: f64 = boxed.iter().map(|&j| z.rows[i][j].abs()).sum();
                up(z.err[i] + s, boxed.len() + 1)
            })
            .collect();
        let mag = (0..n)
            .map(|i| {
                let a: f64 = rows[i].iter().map(|x| x.abs()).sum();
                up(z.center[i].abs() + up(a, kept.len()) + err[i], 3)
            })
            .collect();
        let blocks = kept.len().div_ceil(BLOCK);
        let mut rest = vec![vec![0.0; n]; blocks + 1];
        for b in (0..blocks).rev() {
            for i in 0..n {
                let part = &rows[i][b * BLOCK..((b + 1) * BLOCK).min(kept.len())];
                let s: f64 = part.iter().map(|x| x.abs()).sum();
                rest[b][i] = up(rest[b + 1][i] + up(s, part.len()), 2);
            }
        }
        Reduced {
            center: z.center.clone(),
            rows,
            err,
            mag,
            rest,
        }
    }

    /// How many generators.
    pub fn count(&self) -> usize {
        self.rows.first().map_or(0, Vec::len)
    }

    /// A lower bound of `c + min pᵀ x` over the set, rounded down, or none
    /// when that is surely below `below`: the generators are summed by blocks,
    /// largest first, and the sum stops once the part summed shows the bound
    /// below `below` (none), or once the part summed plus the blocks left
    /// bounded by their rows' magnitudes (`rest`) shows it at least `above`
    /// (that weaker bound). At the end, the bound of [`Reduced::min`].
    pub fn bound(&self, p: &[f64], c: f64, below: f64, above: f64) -> Option<f64> {
        let n = self.center.len();
        let k = self.count();
        let (mut mid, mut e, mut m) = (0.0, 0.0, 0.0);
        for (i, &d) in p.iter().enumerate().take(n) {
            mid += d * self.center[i];
            e += d.abs() * self.err[i];
            m += d.abs() * self.mag[i];
        }
        let (e, slack) = (up(e, n), up(gamma(n + 2) * up(m, n), 2));
        // c + mid - r rounded down, for an upper bound r of the spread and the error box.
        let lower = |r: f64| (pt(c) + pt((mid - up(r + e + slack, 3)).next_down())).inf();
        let mut spread = 0.0;
        let mut t = [0.0; BLOCK];
        for (b, start) in (0..k).step_by(BLOCK).enumerate() {
            let len = BLOCK.min(k - start);
            let t = &mut t[..len];
            t.fill(0.0);
            for (i, &d) in p.iter().enumerate() {
                if d != 0.0 {
                    for (a, g) in t.iter_mut().zip(&self.rows[i][start..start + len]) {
                        *a += d * g;
                    }
                }
            }
            spread += t.iter().map(|x| x.abs()).sum::<f64>();
            if start + len == k {
                break;
            }
            // The f64 sums of non-negative terms only grow, so the whole
            // spread is at least this part: the bound is below `c + mid - spread`.
            // (In f64 first: the interval check only where it may hold.)
            if c + mid - spread < below && (pt(c) + pt(mid) - pt(spread)).sup() < below {
                return None;
            }
            // The blocks left add at most Σ_i |p_i| rest_i to the spread.
            let mut left = 0.0;
            for (d, r) in p.iter().zip(&self.rest[b + 1]) {
                left += d.abs() * r;
            }
            if c + mid - (spread + left + e + slack) >= above {
                let v = lower(up(up(spread, k) + up(left, n), 2));
                if v >= above {
                    return Some(v);
                }
            }
        }
        let v = lower(up(spread, k));
        (v >= below).then_some(v)
    }

    /// A lower bound of `min (p - q)ᵀ x` over the set (q may be absent: 0),
    /// for the exact difference of the f64 vectors p and q:
    /// `dᵀ c - Σ_j |dᵀ g_j| - Σ_i |d_i| E_i` with d = fl(p - q), less
    /// `(γ_n + 2u) Σ |d_i| mag_i` for the rounding of d and of the dot
    /// products (each within γ_n of its exact value relative to Σ |d_i| |·|).
    pub fn min(&self, p: &[f64], q: Option<&[f64]>) -> f64 {
        let n = self.center.len();
        let k = self.count();
        let mut t = vec![0.0; k];
        let (mut mid, mut e, mut m) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let d = match q {
                Some(q) => p[i] - q[i],
                None => p[i],
            };
            mid += d * self.center[i];
            e += d.abs() * self.err[i];
            m += d.abs() * self.mag[i];
            if d != 0.0 {
                for (a, g) in t.iter_mut().zip(&self.rows[i]) {
                    *a += d * g;
                }
            }
        }
        let spread: f64 = t.iter().map(|x| x.abs()).sum();
        let slack = up(gamma(n + 2) * up(m, n), 2);
        let r = up(up(spread, k) + up(e, n) + slack, 3);
        (mid - r).next_down()
    }
}

/// The per-step boxes (and reduced zonotopes) of a flowpipe, recorded as it runs.
#[derive(Clone, Debug, Default)]
pub struct Enclosures {
    pub steps: Vec<StepBox>,
    /// Generators kept per step's zonotope (0: the search bounds over the boxes only).
    pub generators: usize,
}

impl Enclosures {
    /// Enclosures whose steps keep their zonotope with `generators` generators (0: none).
    pub fn new(generators: usize) -> Self {
        Enclosures {
            steps: Vec::new(),
            generators,
        }
    }

    /// Records the box of `z` (step `steps.len()`) and its reduced zonotope;
    /// `abs_phi`, `abs_gamma` are the entrywise max over the modes of the
    /// simulator's |Φ̃|, |Γ̃|.
    pub fn record(&mut self, z: &Zonotope, abs_phi: &[f64], abs_gamma: &[f64], u_abs: &[f64]) {
        let n = z.n;
        let hull = z.hull_abs();
        let states = (0..n)
            .map(|i| {
                let (lo, hi) = z.range_with(&[(1.0, i)], 0.0, &hull);
                iv(lo, hi)
            })
            .collect();
        let p = u_abs.len();
        let g = gamma(n + p + 2);
        let sim_err = (0..n)
            .map(|i| {
                let mut s = 0.0;
                for j in 0..n {
                    s += abs_phi[i * n + j] * hull[j];
                }
                for q in 0..p {
                    s += abs_gamma[i * p + q] * u_abs[q];
                }
                up(g * up(s, n + p), 2)
            })
            .collect();
        let zono = (self.generators > 0 && !self.steps.is_empty())
            .then(|| Reduced::of(z, self.generators));
        self.steps.push(StepBox {
            states,
            sim_err,
            zono,
        });
    }
}

/// The rigorous matrices and the ranges a search runs over.
#[derive(Clone, Debug)]
pub struct Costates {
    n: usize,
    phi: Vec<IMat>,
    gamma: Vec<IMat>,
    inputs: Vec<Interval>,
    initial: Vec<Interval>,
    /// Per step, the modes the switching allows there (dwells relaxed).
    allowed: Vec<Vec<usize>>,
}

/// The result of one step's search.
#[derive(Clone, Debug, PartialEq)]
pub struct StepWorst {
    /// A lower bound of `dᵀ x_k` over every exact and simulated run.
    pub lower: f64,
    /// The best mode sequence found (steps 0..k), when the search reached step 0.
    pub modes: Option<Vec<usize>>,
    /// Pairs made.
    pub expanded: usize,
    /// The search stopped at its budget (the bound is the frontier's smallest).
    pub budget_hit: bool,
}

/// A pair: `c + pᵀ x_j` bounds below every run through it (p a point).
#[derive(Clone, Debug)]
struct Node {
    p: Vec<f64>,
    c: f64,
    path: u32,
}

const ROOT: u32 = u32::MAX;

/// How a step's search merges and cuts.
#[derive(Clone, Copy, Debug)]
pub struct SearchLimits {
    /// Pairs whose bound reaches this are dropped.
    pub cutoff: f64,
    /// The most the merges may lower the bound, over the whole search.
    pub merge_loss: f64,
    /// Pairs made at most.
    pub budget: usize,
}

impl Costates {
    pub fn new(sys: &LinearSystem) -> Self {
        let d = sys.discretise();
        let all: Vec<usize> = (0..sys.modes.len()).collect();
        let allowed = (0..sys.steps)
            .map(|k| match &sys.switching {
                Switching::Fixed(_) => vec![sys.fixed_mode(k).unwrap_or(0)],
                Switching::Any {
                    initial: Some(m), ..
                } if k == 0 => vec![*m],
                Switching::Any { .. } => all.clone(),
            })
            .collect();
        Costates {
            n: sys.n(),
            phi: d.iter().map(|m| m.phi.clone()).collect(),
            gamma: d.iter().map(|m| m.gamma.clone()).collect(),
            inputs: sys.inputs.iter().map(|r| iv(r.lo, r.hi)).collect(),
            initial: sys.initial.iter().map(|&(lo, hi)| iv(lo, hi)).collect(),
            allowed,
        }
    }

    /// The states' box at step j (the initial box at step 0).
    fn states<'e>(&'e self, j: usize, enc: &'e Enclosures) -> &'e [Interval] {
        if j == 0 {
            &self.initial
        } else {
            &enc.steps[j].states
        }
    }

    /// `min (p - q)ᵀ x` over the box of step j, rounded down (q may be absent: 0).
    fn box_min(&self, p: &[Interval], q: Option<&[f64]>, j: usize, enc: &Enclosures) -> f64 {
        let b = self.states(j, enc);
        let mut acc = pt(0.0);
        for (i, (pi, xi)) in p.iter().zip(b).enumerate() {
            let d = match q {
                Some(q) => *pi - pt(q[i]),
                None => *pi,
            };
            acc += d * *xi;
        }
        acc.inf()
    }

    /// `min (p - q)ᵀ x` over the states of step j for point vectors p and q
    /// (q may be absent: 0), rounded down: the larger of the box's and the
    /// reduced zonotope's bounds (both sound).
    fn set_min(&self, p: &[f64], q: Option<&[f64]>, j: usize, enc: &Enclosures) -> f64 {
        let pi: Vec<Interval> = p.iter().map(|&x| pt(x)).collect();
        let b = self.box_min(&pi, q, j, enc);
        match (j, &enc.steps.get(j).and_then(|s| s.zono.as_ref())) {
            (1.., Some(z)) => b.max(z.min(p, q)),
            _ => b,
        }
    }

    /// The smallest bound `c + min pᵀ x` of the pairs of step j (and `start`):
    /// the pairs in the order of their box bounds, the zonotope's bound
    /// computed only while the box's is below the smallest so far, and only
    /// as far as it can lower it.
    fn front(&self, level: &[Node], start: f64, j: usize, enc: &Enclosures) -> f64 {
        let mut boxed: Vec<(f64, usize)> = level
            .iter()
            .enumerate()
            .map(|(i, nd)| {
                let pi: Vec<Interval> = nd.p.iter().map(|&x| pt(x)).collect();
                ((pt(nd.c) + pt(self.box_min(&pi, None, j, enc))).inf(), i)
            })
            .collect();
        boxed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut m = start;
        for (b, i) in boxed {
            if b >= m {
                // Sorted: every pair left has a box bound at least b.
                return m.min(b);
            }
            let nd = &level[i];
            let v = match enc.steps.get(j).and_then(|s| s.zono.as_ref()) {
                // Stopped at a bound of at least m, which m does not need.
                Some(z) if j > 0 => z.bound(&nd.p, nd.c, f64::NEG_INFINITY, m),
                _ => None,
            };
            m = m.min(v.map_or(b, |v| b.max(v)));
        }
        m
    }

    /// `c + min pᵀ x` over the states of step j, rounded down, where it
    /// decides the cut: the box's bound where it reaches `cutoff` or where the
    /// zonotope's cannot, else the zonotope's ([`Reduced::bound`] stops as
    /// soon as the cut is decided: a few blocks of generators for most pairs).
    fn cut_bound(&self, p: &[f64], c: f64, cutoff: f64, j: usize, enc: &Enclosures) -> f64 {
        let pi: Vec<Interval> = p.iter().map(|&x| pt(x)).collect();
        let b = (pt(c) + pt(self.box_min(&pi, None, j, enc))).inf();
        let z = match enc.steps.get(j).and_then(|s| s.zono.as_ref()) {
            Some(z) if j > 0 && b < cutoff => z,
            _ => return b,
        };
        z.bound(p, c, cutoff, cutoff).map_or(b, |v| b.max(v))
    }

    /// The pair of step j from the pair of step j + 1 under mode m: the
    /// inputs' and the simulator's rounding's worst share of step j, then
    /// the costate `Φ_mᵀ p` re-anchored at its f64 midpoint (the enclosure's
    /// width paid into c over the box of step j).
    fn back(&self, node: &Node, m: usize, j: usize, enc: &Enclosures) -> (Vec<f64>, f64) {
        let n = self.n;
        let (phi, gam) = (&self.phi[m], &self.gamma[m]);
        let p: Vec<Interval> = node.p.iter().map(|&x| pt(x)).collect();
        let mut acc = pt(node.c);
        for (q, u) in self.inputs.iter().enumerate() {
            let g = (0..n).fold(pt(0.0), |a, i| a + gam.get(i, q) * p[i]);
            acc += g * *u;
        }
        for (pi, e) in node.p.iter().zip(&enc.steps[j].sim_err) {
            acc -= pt(pi.abs()) * pt(*e);
        }
        let q: Vec<Interval> = (0..n)
            .map(|l| (0..n).fold(pt(0.0), |a, i| a + phi.get(i, l) * p[i]))
            .collect();
        let mid: Vec<f64> = q.iter().map(|x| x.mid()).collect();
        acc += pt(self.box_min(&q, Some(&mid), j, enc));
        (mid, acc.inf())
    }

    /// The certified minimum of `Σ c_i x_i` at step `k` (up to the merges'
    /// loss), or a bound at least `cutoff` when no run goes below it.
    ///
    /// Level by level backwards, every pair is expanded by every allowed mode;
    /// pairs whose bound over the step's box reaches the cutoff are dropped
    /// (their bound kept), the rest merged by cell: a pair (p', c') moved to
    /// its cell's anchor p becomes (p, c' + min (p' - p)ᵀ x), sound for every
    /// x in the box and at most the cell's share of `merge_loss` lower.
    pub fn worst_at(
        &self,
        terms: &[(f64, usize)],
        k: usize,
        enc: &Enclosures,
        lim: SearchLimits,
    ) -> StepWorst {
        let mut d = vec![0.0; self.n];
        for &(c, i) in terms {
            d[i] += c;
        }
        let mut level = vec![Node {
            p: d,
            c: 0.0,
            path: ROOT,
        }];
        let mut arena: Vec<(u32, u8)> = Vec::new();
        let mut dropped = f64::INFINITY;
        let mut made = 0usize;
        let share = lim.merge_loss / k.max(1) as f64;
        for j in (0..k).rev() {
            let cell = self.cell_size(j, enc, share);
            let mut anchors: Vec<Node> = Vec::new();
            let mut index: HashMap<Vec<i64>, usize> = HashMap::new();
            for node in &level {
                for &m in &self.allowed[j] {
                    made += 1;
                    let (p, c) = self.back(node, m, j, enc);
                    let lb = self.cut_bound(&p, c, lim.cutoff, j, enc);
                    if lb.is_nan() || lb >= lim.cutoff {
                        dropped = dropped.min(if lb.is_nan() { f64::NEG_INFINITY } else { lb });
                        continue;
                    }
                    arena.push((node.path, m as u8));
                    let path = (arena.len() - 1) as u32;
                    self.merge(Node { p, c, path }, cell, j, enc, &mut anchors, &mut index);
                }
            }
            level = anchors;
            if made >= lim.budget && j > 0 {
                let front = self.front(&level, dropped, j, enc);
                return StepWorst {
                    lower: front,
                    modes: None,
                    expanded: made,
                    budget_hit: true,
                };
            }
        }
        let mut best: Option<(f64, u32)> = None;
        for nd in &level {
            let v = (pt(nd.c) + pt(self.set_min(&nd.p, None, 0, enc))).inf();
            if best.is_none_or(|b| v < b.0) {
                best = Some((v, nd.path));
            }
        }
        let lower = best.map_or(f64::INFINITY, |b| b.0).min(dropped);
        StepWorst {
            lower,
            modes: best
                .filter(|b| b.0 < lim.cutoff)
                .map(|b| unwind(&arena, b.1)),
            expanded: made,
            budget_hit: false,
        }
    }

    /// The costate cell width of step j: a move within a cell changes
    /// `pᵀ x` by at most `share` over the step's box.
    fn cell_size(&self, j: usize, enc: &Enclosures, share: f64) -> f64 {
        let mag = self
            .states(j, enc)
            .iter()
            .fold(pt(0.0), |a, x| a + pt(x.mag()))
            .sup();
        if mag > 0.0 {
            share / mag
        } else {
            f64::INFINITY
        }
    }

    /// Adds `nd` to its cell's anchor (re-anchored, the smaller c kept), or
    /// makes it the anchor of a new cell.
    fn merge(
        &self,
        nd: Node,
        cell: f64,
        j: usize,
        enc: &Enclosures,
        anchors: &mut Vec<Node>,
        index: &mut HashMap<Vec<i64>, usize>,
    ) {
        let key: Vec<i64> = if cell.is_finite() {
            nd.p.iter().map(|x| (x / cell).floor() as i64).collect()
        } else {
            vec![0; self.n]
        };
        match index.get(&key) {
            Some(&a) => {
                let anchor = &mut anchors[a];
                let c = (pt(nd.c) + pt(self.set_min(&nd.p, Some(&anchor.p), j, enc))).inf();
                if c < anchor.c {
                    anchor.c = c;
                    anchor.path = nd.path;
                }
            }
            None => {
                index.insert(key, anchors.len());
                anchors.push(nd);
            }
        }
    }
}

/// The modes of steps 0.. of a path (the last expansion is step 0).
fn unwind(arena: &[(u32, u8)], mut at: u32) -> Vec<usize> {
    let mut modes = Vec::new();
    while at != ROOT {
        let (parent, m) = arena[at as usize];
        modes.push(m as usize);
        at = parent;
    }
    modes
}
