//! `platoon specs [NAME]`: the bundled scenarios.

use super::{CliError, CliResult, EXIT_OK};
use crate::cli::SpecsArgs;
use crate::outln as println; // quiet on a closed stdout

pub fn run(a: SpecsArgs) -> CliResult {
    match a.name {
        None => {
            for (name, text) in platoon_report::specs::BUNDLED {
                let desc = platoon_report::specs::description(text);
                println!("{name:40} {desc}");
            }
            Ok(EXIT_OK)
        }
        Some(n) => match platoon_report::specs::bundled(&n) {
            Some((_, text)) => {
                super::print_stdout(text)?;
                Ok(EXIT_OK)
            }
            None => Err(CliError::input(
                format!("no bundled scenario `{n}`"),
                Some("`platoon specs` lists them".to_string()),
            )),
        },
    }
}
