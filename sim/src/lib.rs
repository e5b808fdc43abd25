//! Simulation of the platoon model on f64 (with the model's float32 option):
//! master algorithms, traces, metrics, export, plots and sweeps.

pub mod metrics;
pub mod run;
pub mod trace;

pub use metrics::{summarize, Collision, Metrics, MinGap, Summary};
pub use run::{point_instance, run, Observer, RunEnd, SimDrive, SimError};
pub use trace::{record, Trace};
