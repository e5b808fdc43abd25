//! Running INTO-CPS multi-models: a fixed-step Jacobi master that behaves
//! like Maestro, with optional attacks on connections run natively by the
//! model's attack automaton.
//!
//! Order of calls (as Maestro's fixed-step Jacobi algorithm):
//! instantiate every instance (each from its own unpacked copy of its FMU);
//! fmi2SetupExperiment(start, stop); set the start value of every parameter
//! that has one (modelDescription.xml, see [`start`]); set the multi-model's
//! parameters; fmi2EnterInitializationMode; set the start value of every input
//! that has one; one exchange of outputs to inputs; fmi2ExitInitializationMode;
//! row at t = start. Then every step: get all outputs, set all inputs,
//! fmi2DoStep(t, h) on every instance, t += h, row. So every connection delays
//! by one step, and a link through an attack by two, exactly as the model's
//! `jacobi` master (model.md). A NaN or infinite output stops the run
//! ([`CosimError::NonFinite`]) after its row.

mod checks;
mod config;
pub mod fmu;
mod load;
mod master;
pub mod platoon;
mod process;
mod sink;
pub mod start;
mod wiring;

pub use config::{AttackSpec, Coe, MultiModel, PortName};
pub use load::fmu_path;
pub use process::{fmu_stdout_to_stderr, preload, Preloaded};
pub use sink::{fmt_real, Column, CsvSink, Sink, Table};

use crate::Error;
use checks::suggest;
use fmu::Instance;
use serde_json::Value as Json;
use wiring::{Inputs, NativeAttack, Outputs, Src};

/// Why a co-simulation stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CosimError {
    /// An FMU call failed, or the results could not be written.
    #[error(transparent)]
    Fmi(#[from] Error),
    /// An output is NaN or infinite (its row was still written).
    #[error("{instance}: output `{variable}` is {value} at t = {time} s (step {step}); the co-simulation stopped there")]
    NonFinite {
        instance: String,
        variable: String,
        value: f64,
        time: f64,
        step: usize,
    },
}

/// A multi-model, loaded and ready to run.
pub struct Cosim {
    pub coe: Coe,
    instances: Vec<Instance>,
    outputs: Vec<Outputs>,
    inputs: Vec<Inputs>,
    attacks: Vec<NativeAttack>,
    /// Column sources, in column order.
    columns: Vec<(Column, Src)>,
    params: Vec<(usize, String, Json)>,
    t: f64,
    k: usize,
    row: Vec<f64>,
    /// Collision check on the rows (None once taken).
    watch: Option<Result<platoon::Watch, platoon::NotAPlatoon>>,
}
