//! `platoon threshold`.

use super::{CliError, CliResult};
use clap::Args;

#[derive(Args, Debug)]
pub struct ThresholdArgs {
    /// (not implemented yet)
    pub rest: Vec<String>,
}

pub fn run(_a: ThresholdArgs) -> CliResult {
    Err(CliError::other("`threshold` is not implemented yet"))
}
