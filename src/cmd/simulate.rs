//! `platoon simulate`: one run, its summary on stdout, and optionally the
//! trace as CSV/JSON and the paper's figure as SVG (each written atomically).

use super::outputs::{self, written};
use super::{load, print_stdout, scenario_file, CliError, CliResult, EXIT_OK, EXIT_VIOLATED};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use platoon_model::property::{resolve, AtomTrace, Property};
use platoon_model::Model;
use platoon_sim::export::{self, SummaryDocument};
use platoon_sim::Trace;
use serde::Serialize;
use std::path::PathBuf;

/// A property's verdict on the simulated run (quantitative robustness semantics).
#[derive(Serialize)]
struct PropertyResult {
    name: String,
    formula: String,
    satisfied: bool,
    robustness: f64,
    /// Time of the step that decides the verdict (for a violated `always`, its first violation).
    decided_at: f64,
}

#[derive(Serialize)]
struct Document<'a> {
    #[serde(flatten)]
    summary: SummaryDocument<'a>,
    properties: Vec<PropertyResult>,
}

/// The properties asked for: `--property` values, else the scenario's own.
fn properties(model: &Model, asked: &[String]) -> Result<Vec<Property>, CliError> {
    let names: Vec<String> = if asked.is_empty() {
        model.properties.iter().map(|p| p.name.clone()).collect()
    } else {
        asked.to_vec()
    };
    names
        .iter()
        .map(|n| {
            let p = resolve(n, model).map_err(|e| CliError::input(e.to_string(), None))?;
            super::refuse_cut_windows(&p)?;
            Ok(p)
        })
        .collect()
}

fn evaluate(model: &Model, trace: &Trace, props: &[Property]) -> Vec<PropertyResult> {
    let n = model.layout.outputs();
    props
        .iter()
        .map(|p| {
            let rows = (0..trace.rows()).map(|r| &trace.row(r)[1..1 + n]);
            let t = AtomTrace::from_outputs(p, model, rows);
            let e = p.evaluate(&t);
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

fn properties_text(results: &[PropertyResult]) -> String {
    let mut s = String::new();
    for r in results {
        s += &format!(
            "property   {}: {} (robustness {:.6}, decided at t = {} s)\n           {}\n",
            r.name,
            if r.satisfied { "holds" } else { "VIOLATED" },
            r.robustness,
            r.decided_at,
            r.formula
        );
    }
    s
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the trace as CSV: time, every unit output, gap.carN, <attack>.active; one row per step.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the trace and summary as JSON: {scenario, source, semantics, summary, columns, rows}.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw positions, speeds, gaps and the attacked signal as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// End the run at the first collision.
    #[arg(long)]
    pub stop_at_collision: bool,
    /// Evaluate a property on the run (a built-in, a scenario property, or a formula):
    /// its robustness and where it is decided. Default: the scenario's [[property]] list.
    #[arg(long, value_name = "NAME|FORMULA")]
    pub property: Vec<String>,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(a: SimulateArgs) -> CliResult {
    outputs::check_inputs(
        &[("scenario file", scenario_file(&a.scenario.scenario))],
        &[
            ("--csv", &a.csv, false),
            ("--json", &a.json, false),
            ("--plot", &a.plot, true),
        ],
    )?;
    let model = load(&a.scenario, &[])?;
    let props = properties(&model, &a.property)?;
    let wants_trace = a.csv.is_some() || a.json.is_some() || a.plot.is_some() || !props.is_empty();
    let mut results = Vec::new();
    let summary = if wants_trace {
        let (trace, summary) = platoon_sim::record(&model, a.stop_at_collision)?;
        results = evaluate(&model, &trace, &props);
        if let Some(p) = &a.csv {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_csv(&trace, w)
            }))?;
        }
        if let Some(p) = &a.json {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_json(&model, &trace, &summary, w)
            }))?;
        }
        if let Some(p) = &a.plot {
            let svg = platoon_sim::plot::trace_svg(&model, &trace, &summary)
                .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
            written(export::write_atomic(p, svg.as_bytes()))?;
        }
        summary
    } else {
        platoon_sim::summarize(&model, a.stop_at_collision)?
    };
    let violated = summary.collision.is_some() || results.iter().any(|r| !r.satisfied);
    match a.format {
        Format::Text => {
            print_stdout(&(export::summary_text(&model, &summary) + &properties_text(&results)))?
        }
        Format::Json => {
            let doc = Document {
                summary: SummaryDocument::new(&model, &summary),
                properties: results,
            };
            let text = serde_json::to_string_pretty(&doc)
                .map_err(|e| CliError::other(format!("cannot print the summary: {e}")))?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(if violated { EXIT_VIOLATED } else { EXIT_OK })
}
