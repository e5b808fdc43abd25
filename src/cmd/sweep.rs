//! `platoon sweep`.

use super::{CliError, CliResult};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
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
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(_a: SweepArgs) -> CliResult {
    Err(CliError::other("sweep is not implemented yet"))
}
