//! The f64 simulator of linear hybrid systems (`kind = "linear"`).
//!
//! It steps `x_{k+1} = Φ̃_m x_k + Γ̃_m u_k` where Φ̃, Γ̃ are the midpoints of
//! the rigorous zero-order-hold enclosures (`model::linear::expm`), each row
//! evaluated in one fixed order, a dot product of n + p terms accumulated
//! left to right (`Φ̃_i0 x_0`, then `Φ̃_i1 x_1`, ..., then `Γ̃_i0 u_0`, ...).
//! The reach (`reach::linear`) bounds that order's rounding error (γ_{n+p}
//! times the sum of magnitudes) and the distance from Φ̃ to every matrix of
//! the enclosure, so every run of this simulator lies in its enclosure.

use platoon_model::linear::{Discretised, LinearSystem, Switching, SwitchingError};
use platoon_model::property::{AtomTrace, Evaluation, Property};
use std::fmt::Write as _;

/// What a linear run cannot be.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearSimError {
    #[error("{inputs} input vectors for {steps} steps")]
    InputCount { inputs: usize, steps: usize },
    #[error("step {step}: input {name} = {value} is outside [{lo}, {hi}]")]
    InputOutside {
        step: usize,
        name: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("the mode sequence breaks the switching rule: {0}")]
    Modes(#[from] SwitchingError),
    #[error("initial state {name} = {value} is outside [{lo}, {hi}]")]
    InitialOutside {
        name: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("the run left the range of f64 at step {step}")]
    Diverged { step: usize },
}

/// The f64 matrices of every mode (midpoints of the rigorous enclosures).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSim {
    pub n: usize,
    pub p: usize,
    /// Per mode, n x n row-major.
    pub phi: Vec<Vec<f64>>,
    /// Per mode, n x p row-major.
    pub gamma: Vec<Vec<f64>>,
}

impl LinearSim {
    pub fn new(sys: &LinearSystem) -> Self {
        Self::from_discretised(sys, &sys.discretise())
    }

    /// The midpoints of `d`, the system's own discretisation (computed once by a caller that also needs its radii).
    pub fn from_discretised(sys: &LinearSystem, d: &[Discretised]) -> Self {
        LinearSim {
            n: sys.n(),
            p: sys.p(),
            phi: d.iter().map(|m| m.phi.mid()).collect(),
            gamma: d.iter().map(|m| m.gamma.mid()).collect(),
        }
    }

    /// One step in the documented evaluation order.
    pub fn step(&self, x: &[f64], mode: usize, u: &[f64]) -> Vec<f64> {
        let (phi, gamma) = (&self.phi[mode], &self.gamma[mode]);
        (0..self.n)
            .map(|i| {
                let mut acc = 0.0;
                for (j, xj) in x.iter().enumerate() {
                    acc += phi[i * self.n + j] * xj;
                }
                for (j, uj) in u.iter().enumerate() {
                    acc += gamma[i * self.p + j] * uj;
                }
                acc
            })
            .collect()
    }
}

/// A simulated run: states at steps 0..=steps, the mode and input of each step.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearTrace {
    pub h: f64,
    pub states: Vec<Vec<f64>>,
    pub modes: Vec<usize>,
    pub inputs: Vec<Vec<f64>>,
}

/// Simulates `sys` from `x0` with an input vector and a mode per step, after
/// checking that they are admissible (in the bounds, the switching rule kept).
pub fn simulate(
    sys: &LinearSystem,
    sim: &LinearSim,
    x0: &[f64],
    inputs: &[Vec<f64>],
    modes: &[usize],
) -> Result<LinearTrace, LinearSimError> {
    check(sys, x0, inputs, modes)?;
    let mut states = Vec::with_capacity(sys.steps + 1);
    states.push(x0.to_vec());
    for k in 0..sys.steps {
        let x = sim.step(&states[k], modes[k], &inputs[k]);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(LinearSimError::Diverged { step: k + 1 });
        }
        states.push(x);
    }
    Ok(LinearTrace {
        h: sys.h,
        states,
        modes: modes.to_vec(),
        inputs: inputs.to_vec(),
    })
}

fn check(
    sys: &LinearSystem,
    x0: &[f64],
    inputs: &[Vec<f64>],
    modes: &[usize],
) -> Result<(), LinearSimError> {
    for (i, (&v, &(lo, hi))) in x0.iter().zip(&sys.initial).enumerate() {
        if !(lo..=hi).contains(&v) {
            let name = sys.states[i].clone();
            return Err(LinearSimError::InitialOutside {
                name,
                value: v,
                lo,
                hi,
            });
        }
    }
    if inputs.len() != sys.steps || inputs.iter().any(|u| u.len() != sys.p()) {
        return Err(LinearSimError::InputCount {
            inputs: inputs.len(),
            steps: sys.steps,
        });
    }
    for (step, u) in inputs.iter().enumerate() {
        for (r, &value) in sys.inputs.iter().zip(u) {
            if !(r.lo..=r.hi).contains(&value) {
                return Err(LinearSimError::InputOutside {
                    step,
                    name: r.name.clone(),
                    value,
                    lo: r.lo,
                    hi: r.hi,
                });
            }
        }
    }
    sys.admissible(modes).map_err(LinearSimError::Modes)
}

/// The mode sequence of fixed switching (the one admissible sequence), or
/// `fallback` everywhere under any-time switching.
pub fn default_modes(sys: &LinearSystem, fallback: usize) -> Vec<usize> {
    match sys.switching {
        Switching::Fixed(_) => (0..sys.steps)
            .map(|k| sys.fixed_mode(k).unwrap_or(fallback))
            .collect(),
        Switching::Any { .. } => vec![fallback; sys.steps],
    }
}

impl LinearTrace {
    /// Every atom of `p` at every step (in the atoms' own evaluation order).
    pub fn atom_trace(&self, p: &Property) -> AtomTrace {
        let mut t = AtomTrace::new(p);
        for x in &self.states {
            let v: Vec<f64> = p.atoms().iter().map(|a| a.value::<f64>(x)).collect();
            t.push_values(&v);
        }
        t
    }

    /// The property's quantitative evaluation on this run.
    pub fn evaluate(&self, p: &Property) -> Evaluation {
        p.evaluate(&self.atom_trace(p))
    }

    /// CSV: time, mode, the inputs, the states (one row per step; the last
    /// row's mode and inputs are empty: no step starts there).
    pub fn csv(&self, sys: &LinearSystem) -> String {
        let mut s = String::from("time,mode");
        for i in &sys.inputs {
            let _ = write!(s, ",{}", i.name);
        }
        for n in &sys.states {
            let _ = write!(s, ",{n}");
        }
        s.push('\n');
        for (k, x) in self.states.iter().enumerate() {
            let _ = write!(s, "{}", sys.time(k));
            match (self.modes.get(k), self.inputs.get(k)) {
                (Some(&m), Some(u)) => {
                    let _ = write!(s, ",{}", sys.modes[m].name);
                    for v in u {
                        let _ = write!(s, ",{v}");
                    }
                }
                _ => {
                    s.push(',');
                    s.push_str(&",".repeat(sys.p()));
                }
            }
            for v in x {
                let _ = write!(s, ",{v}");
            }
            s.push('\n');
        }
        s
    }
}
