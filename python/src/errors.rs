//! The library crates' typed errors as the Python exceptions of `platoon.errors`.
//!
//! Work runs with the GIL released and returns a [`Failure`]; only when the
//! GIL is held again does it become a Python exception (the classes live in
//! Python, so they can inherit from both `PlatoonError` and `ValueError`).

use platoon_model::error::ScenarioError;
use platoon_model::property::PropertyError;
use platoon_model::Origin;
use platoon_reach::ReachError;
use platoon_sim::SimError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Why a call failed, with the library's own error where there is one.
#[derive(Debug)]
pub enum Failure {
    Scenario(ScenarioError),
    /// A property that does not resolve; the prefix says where it came from.
    Property(PropertyError),
    Sim(SimError),
    Reach(ReachError),
    /// A bad argument of the Python call (an option out of range, a bad vary key).
    Input {
        message: String,
        help: Option<String>,
    },
}

pub type Outcome<T> = Result<T, Failure>;

impl Failure {
    pub fn input(message: impl Into<String>, help: impl Into<Option<String>>) -> Self {
        Failure::Input {
            message: message.into(),
            help: help.into(),
        }
    }

    /// The Python class raised (`ScenarioError`, ...), also the `error_kind` of a grid row.
    pub fn class(&self) -> &'static str {
        match self {
            Failure::Scenario(_) => "ScenarioError",
            Failure::Property(_) => "PropertyError",
            Failure::Sim(_) => "SimError",
            Failure::Reach(_) => "ReachError",
            Failure::Input { .. } => "InputError",
        }
    }

    /// The message as the CLI prints it (with its "help:" line, as `Display` gives).
    pub fn text(&self) -> String {
        match self {
            Failure::Scenario(e) => e.to_string(),
            Failure::Property(e) => e.to_string(),
            Failure::Sim(e) => match e.help() {
                Some(h) => format!("{e}\n  help: {h}"),
                None => e.to_string(),
            },
            Failure::Reach(e) => match e.help() {
                Some(h) => format!("{e}\n  help: {h}"),
                None => e.to_string(),
            },
            Failure::Input { message, help } => match help {
                Some(h) => format!("{message}\n  help: {h}"),
                None => message.clone(),
            },
        }
    }

    fn help(&self) -> Option<String> {
        match self {
            Failure::Scenario(e) => e.help.clone(),
            Failure::Property(e) => e.help.clone(),
            Failure::Sim(e) => e.help(),
            Failure::Reach(e) => e.help(),
            Failure::Input { help, .. } => help.clone(),
        }
    }

    /// The attributes of the exception beyond `message` and `help`.
    fn fill(&self, kw: &Bound<'_, PyDict>) -> PyResult<()> {
        match self {
            Failure::Scenario(e) => {
                let (line, column, key) = match &e.origin {
                    Origin::File { line, column } => (Some(*line), Some(*column), None),
                    Origin::Set { key } => (None, None, Some(key.clone())),
                    Origin::Nowhere => (None, None, None),
                };
                kw.set_item("file", e.source_name.clone())?;
                kw.set_item("line", line)?;
                kw.set_item("column", column)?;
                kw.set_item("key", key)?;
                kw.set_item("field", e.field.clone())?;
            }
            Failure::Property(e) => {
                kw.set_item("formula", e.formula.clone())?;
                kw.set_item("column", e.column)?;
                kw.set_item("property", e.property.clone())?;
            }
            Failure::Reach(e) => kw.set_item("is_input", e.is_input())?,
            Failure::Sim(_) | Failure::Input { .. } => {}
        }
        Ok(())
    }

    /// The Python exception (an instance of `platoon.errors.<class>`).
    pub fn into_py(self, py: Python<'_>) -> PyErr {
        match self.exception(py) {
            Ok(e) => e,
            Err(e) => e,
        }
    }

    fn exception(&self, py: Python<'_>) -> PyResult<PyErr> {
        let class = py.import("platoon.errors")?.getattr(self.class())?;
        let kw = PyDict::new(py);
        kw.set_item("help", self.help())?;
        self.fill(&kw)?;
        let value = class.call((self.text(),), Some(&kw))?;
        Ok(PyErr::from_value(value))
    }
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Scenario(e)
    }
}

impl From<PropertyError> for Failure {
    fn from(e: PropertyError) -> Self {
        Failure::Property(e)
    }
}

impl From<platoon_report::ReportError> for Failure {
    /// A property keeps its class (`PropertyError`, with its column), a
    /// scenario its own; the other refusals are bad arguments of the call.
    fn from(e: platoon_report::ReportError) -> Self {
        use platoon_report::ReportError as R;
        match e {
            R::Scenario(e) => Failure::Scenario(e),
            R::Property(e) | R::CutWindow(e) => Failure::Property(e),
            e => Failure::input(e.to_string(), e.help()),
        }
    }
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        Failure::Sim(e)
    }
}

impl From<ReachError> for Failure {
    fn from(e: ReachError) -> Self {
        Failure::Reach(e)
    }
}

/// Runs `f` with the GIL released (other Python threads run meanwhile) and
/// raises its failure as a Python exception.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Outcome<T> + Send) -> PyResult<T> {
    py.detach(f).map_err(|e| e.into_py(py))
}
