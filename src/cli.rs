//! Command-line interface (clap derive). Exit codes: 0 holds/proved,
//! 10 violated/refuted, 5 unknown, 2 usage or input error, 1 other failure.

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(
    name = "platoon",
    version,
    about = "Model checker and simulator for CACC platoons under data-alteration attacks",
    after_help = "Exit codes: 0 holds / proved, 10 violated / refuted (a collision), 5 unknown, 2 usage or input error, 1 other failure; 130 / 143 when interrupted by SIGINT / SIGTERM. `platoon COMMAND --help` says each command's codes and defaults."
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
    ///
    /// Exit codes: 0 no collision and every property holds; 10 a collision or a
    /// property violated (a run whose gap becomes -inf collided: 10, with the
    /// divergence noted); 2 usage or input error; 1 other failure (the run left
    /// the range of f64 without a collision).
    #[command(after_help = AFTER_HELP)]
    Simulate(crate::cmd::simulate::SimulateArgs),
    /// Simulate the cartesian product of parameter values, in parallel.
    ///
    /// Exit codes: 0 no run collides; 10 a run collides; 2 usage or input error;
    /// 1 other failure.
    #[command(after_help = AFTER_HELP)]
    Sweep(crate::cmd::sweep::SweepArgs),
    /// Prove or refute collision-freedom (and other properties) for every value in the scenario's ranges.
    ///
    /// Exit codes: 0 every property PROVED; 10 a property REFUTED (with a
    /// replayed counterexample); 5 UNKNOWN (and none refuted); 2 usage or input
    /// error; 1 other failure (also an internal soundness check that failed).
    ///
    /// A `kind = "linear"` scenario (a linear hybrid system such as the
    /// ARCH-COMP platoon, `arch/plad01-bnd42`) is decided in sampled time by
    /// zonotope reach, with the certified worst value of every atom, or in
    /// dense time with `--set time=dense` (fixed switching, invariants).
    #[command(after_help = AFTER_HELP)]
    Verify(crate::cmd::verify::VerifyArgs),
    /// Certified attack threshold: the smallest attack value that can make a property fail.
    ///
    /// Exit codes: 0 CERTIFIED, or PROVED up to --max (no threshold); 10 the
    /// property fails without attack; 5 UNKNOWN (bracket wider than --eps); with
    /// --vary the worst point decides (10, then 5, then 0); 2 usage or input
    /// error; 1 other failure.
    #[command(after_help = AFTER_HELP)]
    Threshold(crate::cmd::threshold::ThresholdArgs),
    /// Certified worst case: the smallest gap (or value of an invariant's atoms) any attack of the set can force.
    ///
    /// A bracket [lower, upper]: every run of the set keeps the atoms at or
    /// above `lower` (proved from sound enclosures, bisecting the box), and a
    /// replayed run, the witness, reaches `upper`. With --stealthy, over the
    /// runs that keep every detector silent, the witness too.
    ///
    /// Exit codes: 0 CERTIFIED (the bracket is within --eps); 5 UNKNOWN (wider,
    /// with the reason); 2 usage or input error (also a property that is not
    /// an invariant); 1 other failure (also an internal soundness check that failed).
    #[command(after_help = AFTER_HELP)]
    Worst(crate::cmd::worst::WorstArgs),
    /// Redo the paper's Section 4 study: 12 attack cells, collisions, certified thresholds.
    ///
    /// Exit codes: 0 every cell's threshold decided; 5 a threshold UNKNOWN; 2
    /// usage or input error (also results of the other semantics in --out,
    /// without --force); 1 other failure.
    #[command(after_help = AFTER_HELP)]
    Paper(crate::cmd::paper::PaperArgs),
    /// Export attack automata, units or whole scenarios as FMI 2.0 Co-Simulation FMUs.
    ///
    /// Exit codes: 0 written; 2 usage or input error; 1 other failure (e.g. the
    /// FMI library is not found).
    #[command(after_help = AFTER_HELP)]
    Fmu(crate::cmd::fmu::FmuArgs),
    /// Run an INTO-CPS multi-model of FMUs with a Maestro-like Jacobi master (and our attacks).
    ///
    /// Exit codes: 0 the co-simulation ran to its end; 2 usage or input error
    /// (also an FMU that fails); 1 other failure.
    #[command(after_help = AFTER_HELP)]
    Cosim(crate::cmd::cosim::CosimArgs),
    /// Certified string stability of the scenario's controller: |Gamma| <= 1 at every frequency?
    ///
    /// Decided exactly (rational arithmetic, Sturm sequences; no frequency
    /// grid) on the model's own law and vehicle linearised at the platoon's
    /// equilibrium, in discrete time (the scenario's step) and continuous
    /// time. Prints the verdict (a witness frequency where |Gamma| > 1), the
    /// H-infinity norm bracketed to 1e-6 and, for ACC and PLOEG, the smallest
    /// string-stable time gap to 1e-3 s.
    ///
    /// Exit codes: 0 string stable (in every time model asked); 10 not
    /// string stable; 2 usage or input error (also a scenario the analysis
    /// does not cover: the authors' float32 law, a saturated operating
    /// point, a standstill); 1 other failure.
    Stability(crate::cmd::stability::StabilityArgs),
    /// List the bundled scenarios, or print one.
    ///
    /// Exit codes: 0 listed or printed; 2 no such bundled scenario.
    Specs(SpecsArgs),
}

/// What every writing subcommand's help ends with.
const AFTER_HELP: &str = "Outputs: written atomically (a temporary file, then a rename; an existing file keeps its mode; a file in a folder that takes no new file is written in place), never onto an input file (refused with exit 2), figures as .svg only. An output that cannot be written exits with 2 when its path cannot be used (missing folder, no permission, a directory) and with 1 when writing fails midway (disk full, I/O error). SIGINT/SIGTERM remove the temporary files and exit with 130/143. A closed stdout (`| head`) ends the output quietly.";

#[derive(Args, Debug)]
pub struct SpecsArgs {
    /// Print this bundled scenario instead of listing them.
    pub name: Option<String>,
}
