//! Simulation of the platoon model on f64 (with the model's float32 option):
//! master algorithms, traces, metrics, export, plots and sweeps.

pub mod batch;
pub mod export;
pub mod linear;
pub mod maestro;
pub mod metrics;
pub mod plot;
pub mod run;
pub mod simd;
pub mod sweep;
pub mod trace;

pub use metrics::{summarize, Collision, Metrics, MinGap, Summary};
pub use run::{point_instance, run, Observer, RunEnd, SimDrive, SimError};
pub use trace::{record, Trace};
