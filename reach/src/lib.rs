//! Sound reachability of the platoon model: interval and affine domains over
//! the model's own step function, three-valued verdicts with counterexamples
//! replayed by the simulator, refinement, and certified attack thresholds.

pub mod affine;
pub mod duration;
pub mod engine;
pub mod error;
pub mod export;
pub mod interval;
pub mod linear;
pub mod method;
pub mod plot;
pub mod samples;
pub mod selfcheck;
pub mod spec;
pub mod stability;
pub mod threshold;
pub mod threshold_plot;
pub mod tuning;
pub mod verify;
pub mod worst;

pub use affine::Affine;
pub use engine::{Capture, Flowpipe, RunOptions};
pub use error::{Escape, ReachError};
pub use interval::Iv;
pub use method::{AffineReach, Algorithm, DomainKind, IntervalReach, Method, Problem};
pub use spec::{Check, Spec, Truth, Tube};
pub use verify::{verify, Counterexample, Outcome, StopReason, VerifyOptions, VerifyReport};

#[cfg(test)]
mod testing {
    use platoon_model::Model;

    /// The paper's speed +14 m/s permanent cell with `sets` overrides (for unit tests).
    pub fn speed_plus_permanent(sets: &[(&str, &str)]) -> Model {
        let text = include_str!("../../specs/paper/speed-plus-permanent.toml");
        let sets: Vec<(String, String)> = sets
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        platoon_model::load("speed-plus-permanent", text, &sets).unwrap()
    }
}
