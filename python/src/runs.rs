//! `simulate` and `sweep`: the f64 runs, with the documents of
//! `platoon simulate --format json` and `platoon sweep --format json`.

use crate::errors::{Failure, Outcome};
use platoon_model::property::{resolve, AtomTrace, Property};
use platoon_model::Model;
use platoon_sim::export::SummaryDocument;
use platoon_sim::sweep::{run_sweep, Grid, PointModels, VARY_SYNTAX};
use platoon_sim::Trace;
use serde_json::{json, Value};

/// The properties asked for, else the scenario's own (as `simulate --property`).
pub fn properties(model: &Model, asked: Option<&[String]>) -> Outcome<Vec<Property>> {
    let names: Vec<String> = match asked {
        Some(a) => a.to_vec(),
        None => model.properties.iter().map(|p| p.name.clone()).collect(),
    };
    names
        .iter()
        .map(|n| {
            let p = resolve(n, model)?;
            if let Some(e) = p.cut_windows().first() {
                return Err(Failure::Property(e.clone()));
            }
            Ok(p)
        })
        .collect()
}

/// A property's verdict on a run, as in `simulate`'s JSON `properties`.
fn evaluate(model: &Model, trace: &Trace, props: &[Property]) -> Vec<Value> {
    let n = model.layout.outputs();
    props
        .iter()
        .map(|p| {
            let rows = (0..trace.rows()).map(|r| &trace.row(r)[1..1 + n]);
            let t = AtomTrace::from_outputs(p, model, rows);
            let e = p.evaluate(&t);
            json!({
                "name": p.name().unwrap_or("formula"),
                "formula": p.text(),
                "satisfied": e.satisfied,
                "robustness": e.robustness,
                "decided_at": model.time(e.decided_at),
            })
        })
        .collect()
}

/// One recorded run: the `simulate --format json` document (without its rows),
/// the CLI's text summary, and the trace.
pub fn simulate(
    model: &Model,
    asked: Option<&[String]>,
    stop_at_collision: bool,
) -> Outcome<(String, String, Trace)> {
    let props = properties(model, asked)?;
    let (trace, summary) = platoon_sim::record(model, stop_at_collision)?;
    let mut doc = serde_json::to_value(SummaryDocument::new(model, &summary))
        .map_err(|e| Failure::input(format!("cannot write the summary: {e}"), None))?;
    let results = evaluate(model, &trace, &props);
    let text = platoon_sim::export::summary_text(model, &summary);
    doc["properties"] = Value::Array(results);
    Ok((doc.to_string(), text, trace))
}

/// The grid of `vary` arguments (`KEY=START:STOP:STEP` or `KEY=V1,V2,...`).
pub fn grid(vary: &[String]) -> Outcome<Grid> {
    Grid::parse(vary)
        .map_err(|e| Failure::input(format!("vary {e}"), Some(format!("vary: {VARY_SYNTAX}"))))
}

/// Every point of the grid simulated in parallel: `sweep --format json`'s rows.
pub fn sweep(
    scenario: &crate::scenario::Scenario,
    vary: &[String],
    stop_at_collision: bool,
) -> Outcome<String> {
    let grid = grid(vary)?;
    let models = PointModels::new(&grid, |extra: &[(String, String)]| {
        scenario.with_extra(extra)
    });
    // A key or value the scenario rejects fails here, once, not once per run.
    platoon_sim::summarize(&models.model(&grid.overrides(0))?, stop_at_collision)?;
    // Runs of the same schedules (a sweep of attack values) are simulated
    // `LANES` at once; a sweep of attack values builds no model per point.
    let sweep = run_sweep(&grid, &models, stop_at_collision, || {}).map_err(|(_, e)| e)?;
    serde_json::to_string(&sweep.json_rows())
        .map_err(|e| Failure::input(format!("cannot write the rows: {e}"), None))
}
