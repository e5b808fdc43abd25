//! `platoon verify`.

use super::{CliError, CliResult};
use clap::Args;

#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// (not implemented yet)
    pub rest: Vec<String>,
}

pub fn run(_a: VerifyArgs) -> CliResult {
    Err(CliError::other("`verify` is not implemented yet"))
}
