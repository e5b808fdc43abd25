//! `platoon cosim`.

use super::{CliError, CliResult};
use clap::Args;

#[derive(Args, Debug)]
pub struct CosimArgs {
    /// (not implemented yet)
    pub rest: Vec<String>,
}

pub fn run(_a: CosimArgs) -> CliResult {
    Err(CliError::other("`cosim` is not implemented yet"))
}
