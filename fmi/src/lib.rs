//! FMI 2.0 Co-Simulation interop for the platoon model.
//!
//! - Export: the model's units (leader, car, CACC), its attack automata and
//!   whole scenarios as FMUs. This crate's cdylib is the binary inside every
//!   FMU ([`export`] is its C API); [`spec`] says what each FMU exposes and
//!   [`package`] writes the zip and INTO-CPS multi-models.
//! - Import: [`import`] runs INTO-CPS multi-models of FMUs with a fixed-step
//!   Jacobi master that behaves like Maestro, and can reroute connections
//!   through our attack automata.

pub mod elf;
pub mod export;
pub mod fmi2;
pub mod import;
pub mod package;
pub mod spec;
pub mod units;
pub mod xml;

pub use spec::{FmuSpec, Kind};

/// A failure with a message for the user and, where there is one, how to fix it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct Error {
    pub message: String,
    pub help: Option<String>,
}

impl Error {
    pub fn new(message: impl Into<String>, help: impl Into<Option<String>>) -> Self {
        Error {
            message: message.into(),
            help: help.into(),
        }
    }
}
