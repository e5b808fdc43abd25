//! `simulate` and `sweep`: the f64 runs, with the documents of
//! `platoon simulate --format json` and `platoon sweep --format json`.

use crate::errors::{Failure, Outcome};
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_report::simulate::{evaluate, Document};
use platoon_sim::export::SummaryDocument;
use platoon_sim::sweep::{run_sweep, Grid, PointModels, VARY_SYNTAX};
use platoon_sim::Trace;

/// The properties asked for, else the scenario's own (as `simulate --property`).
pub fn properties(model: &Model, asked: Option<&[String]>) -> Outcome<Vec<Property>> {
    let names = match asked {
        Some(a) => a.to_vec(),
        None => platoon_report::properties::scenario_names(model),
    };
    Ok(platoon_report::properties::resolve_all(&names, model)?)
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
    let doc = Document {
        summary: SummaryDocument::new(model, &summary),
        properties: evaluate(model, &trace, &props),
    };
    let doc = serde_json::to_string(&doc)
        .map_err(|e| Failure::input(format!("cannot write the summary: {e}"), None))?;
    let text = platoon_sim::export::summary_text(model, &summary);
    Ok((doc, text, trace))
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
