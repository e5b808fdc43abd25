//! `platoon.Scenario`: a scenario's text, its overrides and the model they
//! load to. Loading happens once, when the object is made, so a bad file or
//! override raises `ScenarioError` at the line that made it.

use crate::errors::{Failure, Outcome};
use platoon_model::error::{did_you_mean, ScenarioError};
use platoon_model::{Model, Origin};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString, PyTuple};
use std::path::PathBuf;

use platoon_report::specs;

/// A loaded scenario: a TOML text (a file, a bundled spec or a string) plus
/// `--set`-style overrides. Immutable: `with_set` returns a new one.
#[pyclass(frozen, module = "platoon._platoon")]
#[derive(Clone)]
pub struct Scenario {
    /// What was asked for: a path, a bundled name, or `<string>`.
    pub arg: String,
    /// The source name errors and reports use (`bundled:paper/nominal`, a path).
    pub source_name: String,
    pub text: String,
    pub sets: Vec<(String, String)>,
    pub model: Model,
}

impl Scenario {
    pub fn new(
        arg: String,
        source_name: String,
        text: String,
        sets: Vec<(String, String)>,
    ) -> Outcome<Self> {
        let model = platoon_model::load(&source_name, &text, &sets)?;
        Ok(Scenario {
            arg,
            source_name,
            text,
            sets,
            model,
        })
    }

    /// The model with extra overrides (a grid cell), loaded from the same text.
    pub fn with_extra(&self, extra: &[(String, String)]) -> Outcome<Model> {
        let mut all = self.sets.clone();
        all.extend_from_slice(extra);
        Ok(platoon_model::load(&self.source_name, &self.text, &all)?)
    }
}

/// An error about the scenario argument itself (no line: the file is not there).
fn argument_error(arg: &str, message: &str, help: String) -> Failure {
    Failure::Scenario(ScenarioError {
        source_name: arg.to_string(),
        origin: Origin::Nowhere,
        field: None,
        message: message.to_string(),
        help: Some(help),
    })
}

/// The text of a path or bundled name, as the CLI reads its scenario argument.
fn scenario_text(arg: &str) -> Outcome<(String, String)> {
    let path = std::path::Path::new(arg);
    if path.is_dir() {
        return Err(argument_error(
            arg,
            "is a directory, not a scenario file",
            "give a TOML file in it, or a bundled scenario (`platoon.specs()` lists them)".into(),
        ));
    }
    if path.is_file() {
        return std::fs::read_to_string(path)
            .map(|t| (arg.to_string(), t))
            .map_err(|e| {
                argument_error(arg, &format!("cannot read: {e}"), "check the path".into())
            });
    }
    if let Some((name, text)) = specs::bundled(arg) {
        return Ok((format!("bundled:{name}"), text.to_string()));
    }
    let names = specs::BUNDLED.iter().map(|(n, _)| *n);
    let help = did_you_mean(arg, names)
        .map(|c| format!("did you mean the bundled scenario `{c}`?"))
        .unwrap_or_else(|| {
            "give a TOML file, or a bundled scenario (`platoon.specs()` lists them)".into()
        });
    Err(argument_error(
        arg,
        "no such file or bundled scenario",
        help,
    ))
}

/// A Python value as the text of a `--set` value: numbers as the CLI's sweep
/// writes them (`14`, not `14.0`, so integer fields take them), booleans as
/// TOML's `true`/`false`, strings unchanged.
fn value_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(v.extract::<bool>()?.to_string());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>();
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        return Ok(format!("{}", v.extract::<f64>()?));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "a set value must be a number, a bool or a string, not {}",
        v.get_type().name()?
    )))
}

/// The names and one-line descriptions of the bundled scenarios.
pub fn bundled_list() -> Vec<(String, String)> {
    specs::BUNDLED
        .iter()
        .map(|(name, text)| (name.to_string(), specs::description(text).to_string()))
        .collect()
}

/// The TOML text of a bundled scenario, or None.
pub fn bundled_text(name: &str) -> Option<String> {
    specs::bundled(name).map(|(_, t)| t.to_string())
}

#[pymethods]
impl Scenario {
    /// Loads a TOML file, or a bundled scenario by name (`paper/speed-plus-permanent`).
    #[staticmethod]
    fn load(py: Python<'_>, path_or_name: PathBuf) -> PyResult<Scenario> {
        let arg = path_or_name.to_string_lossy().into_owned();
        let (name, text) = scenario_text(&arg).map_err(|e| e.into_py(py))?;
        Scenario::new(arg, name, text, Vec::new()).map_err(|e| e.into_py(py))
    }

    /// Loads a scenario from its TOML text; `name` is what errors call it.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(py: Python<'_>, text: String, name: &str) -> PyResult<Scenario> {
        Scenario::new(name.to_string(), name.to_string(), text, Vec::new())
            .map_err(|e| e.into_py(py))
    }

    /// A new scenario with `--set` overrides, e.g. `{"attack1.value": 3.0}`.
    fn with_set(&self, py: Python<'_>, overrides: &Bound<'_, PyDict>) -> PyResult<Scenario> {
        let mut sets = self.sets.clone();
        for (k, v) in overrides.iter() {
            sets.push((k.extract::<String>()?, value_text(&v)?));
        }
        let s = self.clone();
        Scenario::new(s.arg, s.source_name, s.text, sets).map_err(|e| e.into_py(py))
    }

    /// Rebuilds a pickled scenario (Dask ships scenarios to workers this way).
    #[staticmethod]
    fn _restore(
        py: Python<'_>,
        arg: String,
        source_name: String,
        text: String,
        sets: Vec<(String, String)>,
    ) -> PyResult<Scenario> {
        Scenario::new(arg, source_name, text, sets).map_err(|e| e.into_py(py))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let restore = py.get_type::<Scenario>().getattr("_restore")?;
        let args = (
            self.arg.clone(),
            self.source_name.clone(),
            self.text.clone(),
            self.sets.clone(),
        );
        (restore, args).into_pyobject(py)
    }

    /// The scenario's name (its `name` field).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }
    /// Where it was read from: a path, `bundled:<name>`, or the name given to `from_toml`.
    #[getter]
    fn source(&self) -> String {
        self.source_name.clone()
    }
    #[getter]
    fn text(&self) -> String {
        self.text.clone()
    }
    /// The overrides applied, in order, as (key, value text).
    #[getter]
    fn sets(&self) -> Vec<(String, String)> {
        self.sets.clone()
    }
    /// Master, integrator and precision in words.
    #[getter]
    fn semantics(&self) -> String {
        self.model.semantics_line()
    }
    /// Step size in seconds.
    #[getter]
    fn h(&self) -> f64 {
        self.model.h
    }
    #[getter]
    fn steps(&self) -> usize {
        self.model.steps
    }
    /// The horizon in seconds (steps x h).
    #[getter]
    fn horizon(&self) -> f64 {
        self.model.horizon()
    }
    /// The attacks' names, in order.
    #[getter]
    fn attacks(&self) -> Vec<String> {
        self.model.attacks.iter().map(|a| a.name.clone()).collect()
    }
    /// The number of followers.
    #[getter]
    fn cars(&self) -> usize {
        self.model.cars.len()
    }
    /// The scenario's own [[property]] names.
    #[getter]
    fn properties(&self) -> Vec<String> {
        self.model
            .properties
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    fn __repr__(&self) -> String {
        let sets: Vec<String> = self.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        if sets.is_empty() {
            format!("Scenario({:?})", self.source_name)
        } else {
            format!(
                "Scenario({:?}, set={{{}}})",
                self.source_name,
                sets.join(", ")
            )
        }
    }
}
