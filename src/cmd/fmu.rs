//! `platoon fmu`.

use super::{CliError, CliResult};
use clap::Args;

#[derive(Args, Debug)]
pub struct FmuArgs {
    /// (not implemented yet)
    pub rest: Vec<String>,
}

pub fn run(_a: FmuArgs) -> CliResult {
    Err(CliError::other("`fmu` is not implemented yet"))
}
