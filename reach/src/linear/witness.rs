//! Worst runs of a linear system: for a target (an atom at a step, pushed
//! down or up) and a mode sequence, the optimal inputs are bang-bang from the
//! signs of the adjoint (`λ_k = c`, `λ_j = Φ_j^T λ_{j+1}`, input coefficient
//! `Γ_j^T λ_{j+1}`); under any-time switching the mode sequence is searched
//! (constant, one and two switches on a grid, then block flips and single
//! flips until none makes the goal worse: a local optimum).

use platoon_model::linear::{LinearSystem, Switching};
use platoon_model::property::Direction;
use platoon_sim::linear::LinearSim;

/// What to push: `Σ c_i x_i` at `step`, down (`Minimize`) or up.
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    pub terms: Vec<(f64, usize)>,
    pub step: usize,
    pub direction: Direction,
}

/// An initial state, one input vector per step, and a mode per step.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub x0: Vec<f64>,
    pub inputs: Vec<Vec<f64>>,
    pub modes: Vec<usize>,
    /// The f64 estimate of the pushed expression (sign as in the goal's direction: smaller is worse).
    pub value: f64,
}

/// The bang-bang plan of `goal` under `modes` (inputs after the goal's step are the lower bounds).
pub fn bang_bang(sys: &LinearSystem, sim: &LinearSim, modes: &[usize], goal: &Goal) -> Plan {
    let lows: Vec<f64> = sys.inputs.iter().map(|r| r.lo).collect();
    let mut inputs = vec![lows; sys.steps];
    let (value, x0) = adjoint(sys, sim, modes, goal, |j, q, u| inputs[j][q] = u);
    Plan {
        x0,
        inputs,
        modes: modes.to_vec(),
        value,
    }
}

/// The value of [`bang_bang`]'s plan only (what the mode search compares).
fn plan_value(sys: &LinearSystem, sim: &LinearSim, modes: &[usize], goal: &Goal) -> f64 {
    adjoint(sys, sim, modes, goal, |_, _, _| {}).0
}

/// The adjoint pass from the goal's step back to step 0: each step's input
/// (step j, input q, value) handed to `input`, and the plan's value and
/// initial state.
fn adjoint(
    sys: &LinearSystem,
    sim: &LinearSim,
    modes: &[usize],
    goal: &Goal,
    input: impl FnMut(usize, usize, f64),
) -> (f64, Vec<f64>) {
    let start = Walk {
        step: goal.step.min(sys.steps),
        lam: goal_costate(sys, goal),
        value: 0.0,
    };
    adjoint_from(sys, sim, modes, start, input, |_, _, _| {})
}

/// The costate at the goal's step: the goal's terms, signed by its direction.
fn goal_costate(sys: &LinearSystem, goal: &Goal) -> Vec<f64> {
    let sign = match goal.direction {
        Direction::Minimize => 1.0,
        Direction::Maximize => -1.0,
    };
    let mut lam = vec![0.0; sys.n()];
    for &(c, i) in &goal.terms {
        lam[i] += sign * c;
    }
    lam
}

/// Where an adjoint pass stands: before step `step - 1`, with the costate
/// `λ_step` and the value of the steps from `step` on.
#[derive(Clone)]
struct Walk {
    step: usize,
    lam: Vec<f64>,
    value: f64,
}

/// [`adjoint`] from `start` down to step 0, handing each point it passes
/// (the step j + 1, `λ_{j+1}` and the value so far, before step j) to `at`.
fn adjoint_from(
    sys: &LinearSystem,
    sim: &LinearSim,
    modes: &[usize],
    start: Walk,
    mut input: impl FnMut(usize, usize, f64),
    mut at: impl FnMut(usize, &[f64], f64),
) -> (f64, Vec<f64>) {
    let (n, p) = (sys.n(), sys.p());
    let Walk {
        step,
        mut lam,
        mut value,
    } = start;
    let mut next = vec![0.0; n];
    // Φᵀ by rows, so that `Φᵀ λ` reads each row contiguously.
    let phi_t: Vec<Vec<f64>> = sim
        .phi
        .iter()
        .map(|phi| (0..n * n).map(|k| phi[(k % n) * n + k / n]).collect())
        .collect();
    for j in (0..step).rev() {
        at(j + 1, &lam, value);
        let (phi, gam) = (&phi_t[modes[j]], &sim.gamma[modes[j]]);
        for (q, r) in sys.inputs.iter().enumerate() {
            let w: f64 = (0..n).map(|i| gam[i * p + q] * lam[i]).sum();
            let u = if w > 0.0 { r.lo } else { r.hi };
            input(j, q, u);
            value += w * u;
        }
        for (col, out) in next.iter_mut().enumerate() {
            let row = &phi[col * n..(col + 1) * n];
            *out = row.iter().zip(&lam).map(|(a, l)| a * l).sum();
        }
        std::mem::swap(&mut lam, &mut next);
    }
    let x0: Vec<f64> = sys
        .initial
        .iter()
        .zip(&lam)
        .map(|(&(lo, hi), &l)| if l > 0.0 { lo } else { hi })
        .collect();
    value += x0.iter().zip(&lam).map(|(x, l)| x * l).sum::<f64>();
    (value, x0)
}

/// The worst plan for `goal` over the admissible mode sequences tried.
pub fn search(sys: &LinearSystem, sim: &LinearSim, goal: &Goal) -> Option<Plan> {
    let mut best: Option<Plan> = None;
    let consider = |modes: &[usize], best: &mut Option<Plan>| {
        if sys.admissible(modes).is_ok() {
            let value = plan_value(sys, sim, modes, goal);
            if best.as_ref().is_none_or(|b| value < b.value) {
                *best = Some(bang_bang(sys, sim, modes, goal));
            }
        }
    };
    for modes in candidates(sys) {
        consider(&modes, &mut best);
    }
    if matches!(sys.switching, Switching::Any { .. }) {
        improve(sys, sim, goal, &mut best);
    }
    best
}

/// Grid stride (steps) of the switch times tried.
fn stride(sys: &LinearSystem) -> usize {
    (sys.steps / 40).max(1)
}

/// The mode sequences tried first: fixed switching's one; otherwise every
/// constant sequence, every one-switch and two-switch (a b a) sequence on the grid.
fn candidates(sys: &LinearSystem) -> Vec<Vec<usize>> {
    let steps = sys.steps;
    if let Switching::Fixed(_) = sys.switching {
        return vec![(0..steps).map(|k| sys.fixed_mode(k).unwrap_or(0)).collect()];
    }
    let m = sys.modes.len();
    let s = stride(sys);
    let mut out = Vec::new();
    for a in 0..m {
        out.push(vec![a; steps]);
        for b in (0..m).filter(|&b| b != a) {
            for t1 in (s..steps).step_by(s) {
                let mut v = vec![a; steps];
                v[t1..].fill(b);
                out.push(v.clone());
                for t2 in (t1 + s..steps).step_by(s) {
                    let mut w = v.clone();
                    w[t2..].fill(a);
                    out.push(w);
                }
            }
        }
    }
    out
}

/// Rounds of flips at most per width: a guard, the flips stop when a round
/// changes nothing (PLAA01 on 20 s needed more than 4, whose cap left its
/// worst e1 1.1e-3 short of the local optimum).
const FLIP_ROUNDS: usize = 64;

/// Flips blocks of one grid stride, then single steps, while that makes the goal worse.
fn improve(sys: &LinearSystem, sim: &LinearSim, goal: &Goal, best: &mut Option<Plan>) {
    let Some(mut cur) = best.clone() else { return };
    let m = sys.modes.len();
    let last = goal.step.min(sys.steps);
    for width in [stride(sys), 1] {
        for _round in 0..FLIP_ROUNDS {
            let mut changed = false;
            let mut walks = walks(sys, sim, &cur.modes, goal);
            for start in (0..last).step_by(width) {
                for to in 0..m {
                    let mut modes = cur.modes.clone();
                    let end = (start + width).min(sys.steps);
                    if modes[start..end].iter().all(|&x| x == to) {
                        continue;
                    }
                    modes[start..end].fill(to);
                    if sys.admissible(&modes).is_err() {
                        continue;
                    }
                    // The steps from `end` on are the current plan's: start there.
                    let from = walks[end.min(last)].clone();
                    let value = adjoint_from(sys, sim, &modes, from, |_, _, _| {}, |_, _, _| {}).0;
                    if value < cur.value - 1e-12 * cur.value.abs().max(1.0) {
                        cur = bang_bang(sys, sim, &modes, goal);
                        walks = self::walks(sys, sim, &cur.modes, goal);
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }
    *best = Some(cur);
}

/// Every point of the adjoint pass of `modes`, by step (`walks[j]`: before
/// step j - 1; the last is the goal's step): a flip of steps below `end`
/// restarts from `walks[end]`, the same arithmetic as a whole pass.
fn walks(sys: &LinearSystem, sim: &LinearSim, modes: &[usize], goal: &Goal) -> Vec<Walk> {
    let last = goal.step.min(sys.steps);
    let mut out = vec![
        Walk {
            step: 0,
            lam: Vec::new(),
            value: 0.0,
        };
        last + 1
    ];
    out[last] = Walk {
        step: last,
        lam: goal_costate(sys, goal),
        value: 0.0,
    };
    let start = out[last].clone();
    adjoint_from(
        sys,
        sim,
        modes,
        start,
        |_, _, _| {},
        |step, lam, value| {
            out[step] = Walk {
                step,
                lam: lam.to_vec(),
                value,
            };
        },
    );
    out
}
