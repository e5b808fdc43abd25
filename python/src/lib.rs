//! `platoon._platoon`: the Rust core of the Python package. Every call goes to
//! the library crates (`platoon-model`, `platoon-sim`, `platoon-reach`,
//! `platoon-report`) with the GIL released; results cross as
//! `platoon-report`'s JSON documents (the CLI's own) and traces as raw f64
//! bytes (numpy views them without another copy). The typed, documented API
//! is `platoon/__init__.py` on top of this module.

mod errors;
mod grid;
mod reach;
mod runs;
mod scenario;

use errors::detached;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use scenario::Scenario;

/// A trace as (columns, row-major f64 bytes in native order).
type RawTrace<'py> = (Vec<String>, Bound<'py, PyBytes>);

fn raw_trace<'py>(py: Python<'py>, t: &platoon_sim::Trace) -> PyResult<RawTrace<'py>> {
    let bytes = PyBytes::new_with(py, t.values.len() * 8, |buf| {
        for (b, v) in buf.chunks_exact_mut(8).zip(&t.values) {
            b.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })?;
    Ok((t.columns.clone(), bytes))
}

/// The bundled scenarios: (name, description).
#[pyfunction]
fn specs() -> Vec<(String, String)> {
    scenario::bundled_list()
}

/// The TOML text of a bundled scenario, or None.
#[pyfunction]
fn spec_text(name: &str) -> Option<String> {
    scenario::bundled_text(name)
}

/// One recorded run: (document JSON, the CLI's text summary, (columns, trace bytes)).
#[pyfunction]
#[pyo3(signature = (scenario, properties = None, stop_at_collision = false))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    properties: Option<Vec<String>>,
    stop_at_collision: bool,
) -> PyResult<(String, String, RawTrace<'py>)> {
    let (doc, text, trace) = detached(py, || {
        runs::simulate(&scenario.model, properties.as_deref(), stop_at_collision)
    })?;
    Ok((doc, text, raw_trace(py, &trace)?))
}

/// The paper's figure of one run (SVG text), as `platoon simulate --plot`.
#[pyfunction]
#[pyo3(signature = (scenario, stop_at_collision = false))]
fn simulate_svg(py: Python<'_>, scenario: &Scenario, stop_at_collision: bool) -> PyResult<String> {
    detached(py, || {
        let (trace, summary) = platoon_sim::record(&scenario.model, stop_at_collision)?;
        platoon_sim::plot::trace_svg(&scenario.model, &trace, &summary)
            .map_err(|e| errors::Failure::input(format!("cannot draw the run: {e}"), None))
    })
}

/// Verifies properties over the scenario's box: (document JSON, counterexample traces).
#[pyfunction]
#[pyo3(signature = (scenario, properties = None, domain = "affine".to_string(), max_splits = 64, timeout = None, stealthy = false))]
fn verify<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    properties: Option<Vec<String>>,
    domain: String,
    max_splits: usize,
    timeout: Option<f64>,
    stealthy: bool,
) -> PyResult<(String, Vec<Option<RawTrace<'py>>>)> {
    let ask = reach::VerifyAsk {
        properties,
        domain,
        max_splits,
        timeout,
        stealthy,
    };
    let (doc, traces) = detached(py, || {
        let (doc, traces) = reach::verify(&scenario.model, &ask)?;
        Ok((reach::to_json(&doc)?, traces))
    })?;
    let traces = traces
        .iter()
        .map(|t| t.as_ref().map(|t| raw_trace(py, t)).transpose())
        .collect::<PyResult<Vec<_>>>()?;
    Ok((doc, traces))
}

/// A certified threshold: (document JSON, the counterexample's trace).
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (scenario, attack = None, direction = None, property = "no-collision".to_string(), eps = 1e-3, max = None, timeout = None, stealthy = false, tolerance = None, gain = None))]
fn threshold<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    attack: Option<String>,
    direction: Option<String>,
    property: String,
    eps: f64,
    max: Option<f64>,
    timeout: Option<f64>,
    stealthy: bool,
    tolerance: Option<String>,
    gain: Option<String>,
) -> PyResult<(String, Option<RawTrace<'py>>)> {
    let ask = reach::ThresholdAsk {
        attack,
        direction,
        property,
        eps,
        max,
        timeout,
        stealthy,
        tolerance,
        gain,
    };
    let (doc, trace) = detached(py, || {
        let (r, p) = reach::threshold_report(&scenario.model, &ask)?;
        let doc = reach::threshold_doc(&r, &p)?;
        Ok((doc, r.counterexample.map(|c| c.trace)))
    })?;
    let trace = trace.as_ref().map(|t| raw_trace(py, t)).transpose()?;
    Ok((doc, trace))
}

/// The certified worst value of an invariant: (document JSON, the witness's trace).
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (scenario, property = "no-collision".to_string(), stealthy = false, domain = "affine".to_string(), eps = 1e-3, max_splits = 64, timeout = None))]
fn worst<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    property: String,
    stealthy: bool,
    domain: String,
    eps: f64,
    max_splits: usize,
    timeout: Option<f64>,
) -> PyResult<(String, Option<RawTrace<'py>>)> {
    let ask = reach::WorstAsk {
        property,
        stealthy,
        domain,
        eps,
        max_splits,
        timeout,
    };
    let (doc, trace) = detached(py, || {
        let t0 = std::time::Instant::now();
        let (r, p, model) = reach::worst_report(&scenario.model, &ask)?;
        let doc = reach::worst_doc(&model, &p, &r, t0.elapsed().as_secs_f64() * 1e3)?;
        Ok((doc, r.witness.map(|w| w.trace)))
    })?;
    let trace = trace.as_ref().map(|t| raw_trace(py, t)).transpose()?;
    Ok((doc, trace))
}

/// The paper's study: `paper.json` (12 cells) as JSON.
#[pyfunction]
#[pyo3(signature = (semantics = "authors".to_string(), eps = 1e-3))]
fn paper(py: Python<'_>, semantics: String, eps: f64) -> PyResult<String> {
    detached(py, || reach::paper(&semantics, eps))
}

/// A parallel sweep: `sweep --format json`'s rows as JSON.
#[pyfunction]
#[pyo3(signature = (scenario, vary, stop_at_collision = false))]
fn sweep(
    py: Python<'_>,
    scenario: &Scenario,
    vary: Vec<String>,
    stop_at_collision: bool,
) -> PyResult<String> {
    detached(py, || runs::sweep(scenario, &vary, stop_at_collision))
}

/// The keys and points of a grid (`KEY=START:STOP:STEP` or `KEY=V1,V2,...`), in the CLI's order.
#[pyfunction]
fn grid_points(py: Python<'_>, vary: Vec<String>) -> PyResult<(Vec<String>, Vec<Vec<f64>>)> {
    detached(py, || {
        let g = runs::grid(&vary)?;
        Ok((g.keys(), (0..g.len()).map(|i| g.point(i)).collect()))
    })
}

/// Grid cells: one JSON row per point, errors as rows.
#[pyfunction]
#[pyo3(signature = (scenario, task, keys, points, options = "{}".to_string(), threads = 1))]
fn cells(
    py: Python<'_>,
    scenario: &Scenario,
    task: String,
    keys: Vec<String>,
    points: Vec<Vec<f64>>,
    options: String,
    threads: usize,
) -> PyResult<String> {
    detached(py, || {
        let task = grid::Task::parse(&task, &options)?;
        grid::cells(scenario, &task, &keys, &points, threads)
    })
}

#[pymodule]
fn _platoon(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(specs, m)?)?;
    m.add_function(wrap_pyfunction!(spec_text, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_svg, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(threshold, m)?)?;
    m.add_function(wrap_pyfunction!(worst, m)?)?;
    m.add_function(wrap_pyfunction!(paper, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(grid_points, m)?)?;
    m.add_function(wrap_pyfunction!(cells, m)?)?;
    Ok(())
}
