//! `simulate`'s document: the run's summary and each property's verdict on
//! the recorded trace (quantitative robustness semantics).

use platoon_model::property::{AtomTrace, Property};
use platoon_model::Model;
use platoon_sim::export::SummaryDocument;
use platoon_sim::Trace;
use serde::Serialize;

/// A property's verdict on the simulated run.
#[derive(Serialize)]
pub struct PropertyResult {
    pub name: String,
    pub formula: String,
    pub satisfied: bool,
    pub robustness: f64,
    /// Time of the step that decides the verdict (for a violated `always`, its first violation).
    pub decided_at: f64,
}

/// `simulate --format json` (without the trace's rows).
#[derive(Serialize)]
pub struct Document<'a> {
    #[serde(flatten)]
    pub summary: SummaryDocument<'a>,
    pub properties: Vec<PropertyResult>,
}

/// Each property evaluated on the trace's outputs.
pub fn evaluate(model: &Model, trace: &Trace, props: &[Property]) -> Vec<PropertyResult> {
    let n = model.layout.outputs();
    props
        .iter()
        .map(|p| {
            let rows = (0..trace.rows()).map(|r| &trace.row(r)[1..1 + n]);
            let e = p.evaluate(&AtomTrace::from_outputs(p, model, rows));
            PropertyResult {
                name: p.name().unwrap_or("formula").to_string(),
                formula: p.text().to_string(),
                satisfied: e.satisfied,
                robustness: e.robustness,
                decided_at: model.time(e.decided_at),
            }
        })
        .collect()
}
