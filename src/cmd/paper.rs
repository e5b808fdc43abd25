//! `platoon paper`.

use super::{CliError, CliResult};
use clap::Args;

#[derive(Args, Debug)]
pub struct PaperArgs {
    /// (not implemented yet)
    pub rest: Vec<String>,
}

pub fn run(_a: PaperArgs) -> CliResult {
    Err(CliError::other("`paper` is not implemented yet"))
}
