//! `platoon fmu`: export attack automata, units and whole scenarios as FMI 2.0
//! Co-Simulation FMUs (Linux x86_64), and scenarios as INTO-CPS multi-models.

use super::print_stdout;
use super::{load, CliError, CliResult, EXIT_OK};
use crate::cli::ScenarioArgs;
use clap::{Args, Subcommand, ValueEnum};
use platoon_fmi::{package, spec, Kind};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct FmuArgs {
    #[command(subcommand)]
    pub what: FmuCommand,
}

#[derive(Subcommand, Debug)]
pub enum FmuCommand {
    /// The attack automaton as an FMU: a drop-in for the authors' Attack FMU
    /// (ports input, output; parameters attack_time, attack_value, step_size,
    /// plus kind, semantics, period, end).
    Attack {
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        starts: StartArgs,
    },
    /// One unit of the platoon as an FMU (ports and parameters named as in the model).
    Unit {
        #[arg(value_enum)]
        unit: UnitKind,
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        starts: StartArgs,
    },
    /// A whole scenario as one FMU: outputs are every trace column of `platoon simulate`.
    Platoon {
        #[command(flatten)]
        scenario: ScenarioArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// A scenario as unit FMUs plus INTO-CPS mm.json and coe.json, wired as the
    /// scenario wires its units (run it with `platoon cosim DIR/mm.json --coe DIR/coe.json`).
    Multimodel {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Folder to write Leader.fmu, Car.fmu, Cacc.fmu, Attack.fmu, mm.json, coe.json into.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitKind {
    Leader,
    Car,
    Cacc,
}

#[derive(Args, Debug)]
pub struct OutArgs {
    /// The FMU file to write.
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
    /// modelIdentifier (names the binary inside); default: the file name's stem.
    #[arg(long, value_name = "ID")]
    pub model_identifier: Option<String>,
}

#[derive(Args, Debug)]
pub struct StartArgs {
    /// Another start value for a parameter, in modelDescription.xml and in the
    /// binary, e.g. --start kind=periodic --start period=1.5 (a drop-in for
    /// the authors' periodic Attack_fmu.fmu, whose multi-models set only
    /// attack_time, attack_value and step_size). Repeatable.
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub start: Vec<String>,
}

impl StartArgs {
    fn apply(&self, spec: spec::FmuSpec) -> Result<spec::FmuSpec, CliError> {
        let mut pairs = vec![];
        for s in &self.start {
            let (k, v) = s.split_once('=').ok_or_else(|| {
                CliError::input(
                    format!("--start {s}: expected NAME=VALUE"),
                    Some("e.g. --start kind=periodic".to_string()),
                )
            })?;
            pairs.push((k.trim().to_string(), v.trim().to_string()));
        }
        spec.with_starts(&pairs)
            .map_err(|e| CliError::input(format!("--start: {e}"), None))
    }
}

fn fmi_err(e: platoon_fmi::Error) -> CliError {
    CliError::input(e.message, e.help)
}

/// The FMU binary: exit 1 when none is found, 2 when the one given is no
/// x86-64 shared library exporting the fmi2 functions.
fn library() -> Result<PathBuf, CliError> {
    let lib = package::locate_library().map_err(|e| CliError {
        code: super::EXIT_FAILURE,
        message: e.message,
        help: e.help,
    })?;
    platoon_fmi::elf::check_fmu_binary(&lib).map_err(|e| {
        CliError::input(
            format!("the FMU binary {e}"),
            Some(format!(
                "point {} at {} (cargo builds it in target/release/deps/), or unset it",
                package::LIB_ENV,
                package::LIB_NAME
            )),
        )
    })?;
    Ok(lib)
}

fn write(spec: &spec::FmuSpec, out: &OutArgs) -> CliResult {
    let id = match &out.model_identifier {
        Some(id) => {
            let ok = id.starts_with(|c: char| c == '_' || c.is_ascii_alphabetic())
                && id.chars().all(|c| c == '_' || c.is_ascii_alphanumeric());
            if !ok {
                return Err(CliError::input(
                    format!("--model-identifier {id}: not a C identifier"),
                    Some("use letters, digits and _, e.g. Attack".to_string()),
                ));
            }
            id.clone()
        }
        None => package::identifier_from(&out.out, spec.kind),
    };
    check_out(&out.out)?;
    let lib = library()?;
    let _partial = platoon_sim::export::track_temp(&super::outputs::partial(&out.out));
    package::write_fmu(spec, &id, &lib, &out.out).map_err(fmi_err)?;
    print_stdout(&format!(
        "wrote {} ({} FMU, modelIdentifier {id}, GUID {}, {} variables)\n",
        out.out.display(),
        spec.kind.name(),
        spec.guid(),
        spec.vars.len()
    ))?;
    Ok(EXIT_OK)
}

fn check_out(out: &Path) -> Result<(), CliError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(CliError::input(
                format!(
                    "--out {}: the folder {} does not exist",
                    out.display(),
                    dir.display()
                ),
                None,
            ));
        }
    }
    Ok(())
}

pub fn run(a: FmuArgs) -> CliResult {
    match a.what {
        FmuCommand::Attack { out, starts } => write(&starts.apply(spec::attack())?, &out),
        FmuCommand::Unit { unit, out, starts } => {
            let kind = match unit {
                UnitKind::Leader => Kind::Leader,
                UnitKind::Car => Kind::Car,
                UnitKind::Cacc => Kind::Cacc,
            };
            let spec = spec::unit(kind).ok_or_else(|| CliError::other("internal: no spec"))?;
            write(&starts.apply(spec)?, &out)
        }
        FmuCommand::Platoon { scenario, out } => {
            super::outputs::check_inputs(
                &[("scenario file", super::scenario_file(&scenario.scenario))],
                &[("--out", &Some(out.out.clone()), false)],
            )?;
            // Load once here so that a bad scenario fails now, with locations.
            let model = load(&scenario, &[])?;
            platoon_sim::point_instance(&model)?;
            platoon_sim::SimDrive::new(&model)?;
            let (source, text) = super::scenario_text(&scenario.scenario)?;
            let sets = super::parse_sets(&scenario.set)?;
            let spec = spec::platoon(spec::ScenarioSource { source, text, sets })
                .map_err(|e| CliError::input(e.to_string(), None))?;
            write(&spec, &out)
        }
        FmuCommand::Multimodel { scenario, out } => {
            let model = load(&scenario, &[])?;
            let lib = library()?;
            let files = package::write_multimodel(&model, &lib, &out).map_err(fmi_err)?;
            let mut text = String::new();
            for f in &files {
                text += &format!("wrote {}\n", f.display());
            }
            text += &format!(
                "run it with: platoon cosim {} --coe {}\n",
                out.join("mm.json").display(),
                out.join("coe.json").display()
            );
            print_stdout(&text)?;
            Ok(EXIT_OK)
        }
    }
}
