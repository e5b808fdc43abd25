//! `platoon simulate`.

use super::{load, CliResult, EXIT_OK, EXIT_VIOLATED};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the trace as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the trace and summary as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw positions, speeds, gaps and the attacked signal as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// End the run at the first collision.
    #[arg(long)]
    pub stop_at_collision: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(a: SimulateArgs) -> CliResult {
    let model = load(&a.scenario, &[])?;
    let summary = platoon_sim::summarize(&model, a.stop_at_collision)?;
    println!(
        "{}",
        serde_json::to_string_pretty(&summary).unwrap_or_default()
    );
    Ok(if summary.collision.is_some() {
        EXIT_VIOLATED
    } else {
        EXIT_OK
    })
}
