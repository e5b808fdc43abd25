//! Sound reachability of the platoon model: interval and affine domains over
//! the model's own step function, three-valued verdicts with counterexamples
//! replayed by the simulator, refinement, and certified attack thresholds.

pub mod affine;
pub mod engine;
pub mod export;
pub mod interval;
pub mod plot;
pub mod spec;
pub mod threshold;
pub mod threshold_plot;
pub mod verify;

pub use affine::Affine;
pub use engine::{AffineReach, Algorithm, Capture, Flowpipe, IntervalReach, RunOptions};
pub use interval::Iv;
pub use spec::{Check, Spec, Truth, Tube};
pub use verify::{
    verify, Counterexample, DomainKind, Outcome, StopReason, VerifyOptions, VerifyReport,
};
