//! `platoon sweep`: the scenario run at every point of a cartesian product of
//! `--vary` values (each point = extra `--set` overrides), in parallel.

use super::outputs::{self, written};
use super::print_stdout;
use super::{
    parse_sets, scenario_file, scenario_text, CliError, CliResult, EXIT_OK, EXIT_VIOLATED,
};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use platoon_model::{Model, Origin, ScenarioError};
use platoon_sim::export;
use platoon_sim::sweep::{run_sweep, Grid, PointModels, VARY_SYNTAX};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// KEY=START:STOP:STEP (both ends included) or KEY=v1,v2,...; repeat for a product.
    #[arg(long, value_name = "KEY=RANGE", required = true)]
    pub vary: Vec<String>,
    /// One row per run.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Minimum gap against the varied value(s).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// End each run at its first collision (faster; min gap and broken then describe the run up to it).
    #[arg(long)]
    pub stop_at_collision: bool,
    /// `text`: a table; `json`: an array of row objects, and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// A loader error, saying `--vary KEY` when the bad value came from a varied key.
fn scenario_error(e: ScenarioError, vary_keys: &[String]) -> CliError {
    let key = match &e.origin {
        Origin::Set { key } if vary_keys.contains(key) => Some(key.clone()),
        _ => None,
    };
    let mut ce = CliError::from(e);
    if let Some(key) = key {
        if let Some(rest) = ce.message.strip_prefix(&format!("--set {key}: ")) {
            ce.message = format!("--vary {key}: {rest}");
        }
    }
    ce
}

pub fn run(a: SweepArgs) -> CliResult {
    let grid = Grid::parse(&a.vary).map_err(|e| {
        CliError::input(
            format!("--vary {e}"),
            Some(format!("--vary: {VARY_SYNTAX}")),
        )
    })?;
    if a.plot.is_some() && grid.axes.len() > 2 {
        return Err(CliError::input(
            format!(
                "--plot draws one or two varied keys, and {} are varied",
                grid.axes.len()
            ),
            Some("drop --plot, or vary at most two keys".to_string()),
        ));
    }
    outputs::check_inputs(
        &[("scenario file", scenario_file(&a.scenario.scenario))],
        &[("--csv", &a.csv, false), ("--plot", &a.plot, true)],
    )?;
    // Read the scenario once: every run sees the same text.
    let (name, text) = scenario_text(&a.scenario.scenario)?;
    let sets = parse_sets(&a.scenario.set)?;
    let keys = grid.keys();
    let model = |extra: &[(String, String)]| -> Result<Model, CliError> {
        let mut all = sets.clone();
        all.extend_from_slice(extra);
        platoon_model::load(&name, &text, &all).map_err(|e| scenario_error(e, &keys))
    };
    let models = PointModels::new(&grid, model);
    // A key or value the scenario rejects fails here, once, not once per run.
    platoon_sim::summarize(&models.model(&grid.overrides(0))?, a.stop_at_collision)?;

    let bar = ProgressBar::new(grid.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("sweep [{bar:30}] {human_pos}/{human_len} runs, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    // Runs of the same schedules (a sweep of attack values) are simulated
    // `LANES` at once; a sweep of attack values builds no model per point.
    let result = run_sweep(&grid, &models, a.stop_at_collision, || bar.inc(1));
    bar.finish_and_clear();
    let sweep = result.map_err(|(i, e)| {
        let point: Vec<String> = grid
            .overrides(i)
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        CliError {
            code: e.code,
            message: format!(
                "run {} of {} ({}): {}",
                i + 1,
                grid.len(),
                point.join(", "),
                e.message
            ),
            help: e.help,
        }
    })?;

    if let Some(p) = &a.csv {
        written(export::write_atomic(p, sweep.csv().as_bytes()))?;
    }
    if let Some(p) = &a.plot {
        let scenario = name.strip_prefix("bundled:").unwrap_or(&name);
        let svg = platoon_sim::plot::sweep_svg(&sweep, scenario)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))?;
    }
    match a.format {
        Format::Text => print_stdout(&sweep.table())?,
        Format::Json => {
            let text = serde_json::to_string_pretty(&sweep.json_rows())
                .map_err(|e| CliError::other(format!("cannot print the rows: {e}")))?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(if sweep.any_collision() {
        EXIT_VIOLATED
    } else {
        EXIT_OK
    })
}
