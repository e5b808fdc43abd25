//! Linear hybrid systems (`kind = "linear"` scenarios): named states, modes
//! `x' = A_m x + B_m u` with a bounded input, an initial box, a horizon and a
//! step h, and switching rules (fixed times, any time, any time with a minimum
//! dwell). The ARCH-COMP platoon benchmark (PLAD01, PLAA01) is one.
//!
//! Semantics (stated in every verdict, [`LinearSystem::semantics_line`]),
//! [`TimeSemantics`]: sampled time (the default): discrete time with step h;
//! the input is held constant over each step (exact zero-order hold); the
//! mode is chosen at step boundaries and governs the step it starts;
//! properties are checked at the grid times k h. Dense time (`time =
//! "dense"`, fixed switching only): every instant of [0, T], every measurable
//! input in its box.

pub mod expm;
mod load;

pub use expm::{discretise, Discretised, IMat};
pub use load::{is_linear, load_linear};

use crate::model::PropertySource;

/// One mode's continuous dynamics, row-major as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    pub name: String,
    /// n x n.
    pub a: Vec<f64>,
    /// n x p.
    pub b: Vec<f64>,
}

/// One input's range: every value in `[lo, hi]`, chosen anew at every step.
#[derive(Clone, Debug, PartialEq)]
pub struct InputRange {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
}

/// Which instants a verdict covers (`time = "sampled"` or `"dense"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeSemantics {
    /// The states at the steps k h, the input held constant over each step
    /// (exact zero-order hold).
    #[default]
    Sampled,
    /// Every instant of [0, T], every measurable input with values in its box
    /// (varying arbitrarily within a step); fixed switching at step boundaries.
    Dense,
}

impl TimeSemantics {
    /// The value of the scenario field `time`.
    pub fn name(self) -> &'static str {
        match self {
            TimeSemantics::Sampled => "sampled",
            TimeSemantics::Dense => "dense",
        }
    }

    /// How a verdict names it: "sampled time" or "dense time".
    pub fn words(self) -> &'static str {
        match self {
            TimeSemantics::Sampled => "sampled time",
            TimeSemantics::Dense => "dense time",
        }
    }
}

/// When modes change (at step boundaries).
#[derive(Clone, Debug, PartialEq)]
pub enum Switching {
    /// `(first step, mode)` segments, sorted, the first at step 0.
    Fixed(Vec<(usize, usize)>),
    /// The mode may change at any step boundary; mode m, once entered, is
    /// kept at least `min_dwell[m]` steps (a run cut by the horizon excepted);
    /// the first mode is `initial`, or any when `None`.
    Any {
        initial: Option<usize>,
        min_dwell: Vec<usize>,
    },
}

/// How a mode sequence breaks a system's switching rule (the first step that
/// does, [`LinearSystem::admissible`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SwitchingError {
    #[error("{modes} modes for {steps} steps")]
    StepCount { modes: usize, steps: usize },
    #[error("step {step}: no mode {mode}")]
    NoMode { step: usize, mode: usize },
    #[error("step {step}: the schedule fixes another mode")]
    NotScheduled { step: usize },
    #[error("step 0: not the initial mode")]
    NotInitial,
    #[error("step {step}: leaves mode {mode} after {kept} steps, its minimum dwell is {need}")]
    Dwell {
        step: usize,
        mode: usize,
        kept: usize,
        need: usize,
    },
}

/// A compiled linear hybrid scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSystem {
    pub name: String,
    pub description: String,
    pub source: String,
    pub states: Vec<String>,
    pub inputs: Vec<InputRange>,
    pub modes: Vec<Mode>,
    /// `[lo, hi]` per state.
    pub initial: Vec<(f64, f64)>,
    pub h: f64,
    pub steps: usize,
    pub switching: Switching,
    /// Sampled (the default) or dense time.
    pub time: TimeSemantics,
    pub properties: Vec<PropertySource>,
}

impl LinearSystem {
    pub fn n(&self) -> usize {
        self.states.len()
    }

    pub fn p(&self) -> usize {
        self.inputs.len()
    }

    /// Time of step k, without binary noise (20, not 20.000000000000004).
    pub fn time(&self, k: usize) -> f64 {
        crate::model::round_time(k as f64 * self.h, self.h)
    }

    pub fn horizon(&self) -> f64 {
        self.time(self.steps)
    }

    /// Every mode discretised rigorously with this system's h.
    pub fn discretise(&self) -> Vec<Discretised> {
        self.modes
            .iter()
            .map(|m| discretise(&m.a, &m.b, self.n(), self.p(), self.h))
            .collect()
    }

    /// The mode of step k under fixed switching (None for any-time switching).
    pub fn fixed_mode(&self, k: usize) -> Option<usize> {
        match &self.switching {
            Switching::Fixed(segs) => segs.iter().rev().find(|s| s.0 <= k).map(|s| s.1),
            Switching::Any { .. } => None,
        }
    }

    /// Whether a mode per step (`steps` of them) obeys the switching rule;
    /// `Err` says the first step that does not.
    pub fn admissible(&self, modes: &[usize]) -> Result<(), SwitchingError> {
        if modes.len() != self.steps {
            return Err(SwitchingError::StepCount {
                modes: modes.len(),
                steps: self.steps,
            });
        }
        if let Some(step) = modes.iter().position(|&m| m >= self.modes.len()) {
            let mode = modes[step];
            return Err(SwitchingError::NoMode { step, mode });
        }
        match &self.switching {
            Switching::Fixed(_) => {
                match (0..self.steps).find(|&k| self.fixed_mode(k) != Some(modes[k])) {
                    Some(step) => Err(SwitchingError::NotScheduled { step }),
                    None => Ok(()),
                }
            }
            Switching::Any { initial, min_dwell } => {
                if let (Some(i), Some(&m0)) = (initial, modes.first()) {
                    if *i != m0 {
                        return Err(SwitchingError::NotInitial);
                    }
                }
                dwell_ok(modes, min_dwell)
            }
        }
    }

    /// One line: what a verdict about this system means.
    pub fn semantics_line(&self) -> String {
        let switching = match &self.switching {
            Switching::Fixed(segs) => {
                let parts: Vec<String> = segs
                    .iter()
                    .map(|&(k, m)| format!("{} from {} s", self.modes[m].name, self.time(k)))
                    .collect();
                format!("fixed switching ({})", parts.join(", "))
            }
            Switching::Any { initial, min_dwell } => {
                let first =
                    initial.map_or("either mode".to_string(), |m| self.modes[m].name.clone());
                let dwell: Vec<String> = min_dwell
                    .iter()
                    .zip(&self.modes)
                    .filter(|(d, _)| **d > 0)
                    .map(|(d, m)| format!("{} kept at least {} s", m.name, self.time(*d)))
                    .collect();
                let dwell = if dwell.is_empty() {
                    "no minimum dwell".to_string()
                } else {
                    dwell.join(", ")
                };
                match self.time {
                    TimeSemantics::Sampled => format!(
                        "any-time switching at step boundaries (starting in {first}, {dwell})"
                    ),
                    TimeSemantics::Dense => format!(
                        "any-time switching at any instant, within the steps too (starting in {first}, {dwell}; enclosed as every measurable switching signal, the dwells relaxed)"
                    ),
                }
            }
        };
        match self.time {
            TimeSemantics::Sampled => format!(
                "linear hybrid, sampled time (step h = {} s, properties checked at k h), input held over each step (exact zero-order hold), {switching}, horizon {} s ({} steps)",
                self.h,
                self.horizon(),
                self.steps
            ),
            TimeSemantics::Dense => format!(
                "linear hybrid, dense time (every instant of [0, {}] s, enclosed with step h = {} s), every measurable input in its box (varying within a step), {switching}, horizon {} s ({} steps)",
                self.horizon(),
                self.h,
                self.horizon(),
                self.steps
            ),
        }
    }
}

/// Every run of a mode m but the last lasts at least `min_dwell[m]` steps.
fn dwell_ok(modes: &[usize], min_dwell: &[usize]) -> Result<(), SwitchingError> {
    let mut start = 0;
    for k in 1..modes.len() {
        if modes[k] != modes[k - 1] {
            let need = min_dwell.get(modes[k - 1]).copied().unwrap_or(0);
            if k - start < need {
                return Err(SwitchingError::Dwell {
                    step: k,
                    mode: modes[k - 1],
                    kept: k - start,
                    need,
                });
            }
            start = k;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_dwell_names_its_step_mode_and_bound() {
        let e = dwell_ok(&[0, 0, 1, 1], &[3, 0]).unwrap_err();
        assert_eq!(
            e,
            SwitchingError::Dwell {
                step: 2,
                mode: 0,
                kept: 2,
                need: 3
            }
        );
        assert_eq!(
            e.to_string(),
            "step 2: leaves mode 0 after 2 steps, its minimum dwell is 3"
        );
    }
}
