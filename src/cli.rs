//! Command-line interface (clap derive). Exit codes: 0 holds/proved,
//! 10 violated/refuted, 5 unknown, 2 usage or input error, 1 other failure.

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(
    name = "platoon",
    version,
    about = "Model checker and simulator for CACC platoons under data-alteration attacks"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    #[default]
    Text,
    Json,
}

/// A scenario file, or the name of a bundled one (`platoon specs` lists them).
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario TOML file, or a bundled scenario such as `paper/position-minus-permanent`.
    pub scenario: String,
    /// Override a scalar of the scenario: `attack1.value=14`, `h=0.01`, `car2.x0=16`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a scenario: trace, collisions, metrics (exit 10 when cars collide).
    Simulate(crate::cmd::simulate::SimulateArgs),
    /// Simulate the cartesian product of parameter values, in parallel.
    Sweep(crate::cmd::sweep::SweepArgs),
    /// Prove or refute collision-freedom (and other properties) for every value in the scenario's ranges.
    Verify(crate::cmd::verify::VerifyArgs),
    /// Certified attack threshold: the smallest attack value that can make a property fail.
    Threshold(crate::cmd::threshold::ThresholdArgs),
    /// Redo the paper's Section 4 study: 12 attack cells, collisions, certified thresholds.
    Paper(crate::cmd::paper::PaperArgs),
    /// Export attack automata, units or whole scenarios as FMI 2.0 Co-Simulation FMUs.
    Fmu(crate::cmd::fmu::FmuArgs),
    /// Run an INTO-CPS multi-model of FMUs with a Maestro-like Jacobi master (and our attacks).
    Cosim(crate::cmd::cosim::CosimArgs),
    /// List the bundled scenarios, or print one.
    Specs(SpecsArgs),
}

#[derive(Args, Debug)]
pub struct SpecsArgs {
    /// Print this bundled scenario instead of listing them.
    pub name: Option<String>,
}
