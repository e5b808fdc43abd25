//! `platoon verify`: prove or refute properties for every value in the
//! scenario's parameter box, with the engine's verdicts only (PROVED from a
//! certified enclosure, REFUTED from a replayed counterexample), and optionally
//! the counterexample's trace and the box's enclosure as CSV/SVG files.

mod files;
mod json;
pub(crate) mod linear;
mod text;

use files::*;
use json::*;
use text::*;

pub(crate) use json::BoxDoc;
pub(crate) use text::box_lines;

use super::cex::{atom_text, cex_doc, replay_command, Played};
use super::outputs::{self, written};
use super::print_stdout;
use super::{
    load, scenario_file, CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN, EXIT_VIOLATED,
};
use crate::cli::{Format, ScenarioArgs};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use platoon_model::choice::Chooses;
use platoon_model::property::{self, Property};
use platoon_model::{Model, PropertySource};
use platoon_reach::export::TubeTable;
use platoon_reach::verify::{
    verify_with_progress, Counterexample, DomainKind, Outcome, StartOf, StopReason, Undecided,
    VerifyOptions, VerifyReport,
};
use platoon_sim::export::{self, clean_time};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct VerifyArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A built-in (no-collision, authors-accident, safe-distance, platoon-intact), a
    /// [[property]] name, or a formula; repeat for several. Default: every property of
    /// the scenario and of --properties, else no-collision.
    #[arg(long = "property", value_name = "NAME|FORMULA")]
    pub property: Vec<String>,
    /// Only the stealthy attacks count: a run during which some detector
    /// raises its alarm satisfies every property (a counterexample keeps every
    /// detector silent to the horizon).
    #[arg(long)]
    pub stealthy: bool,
    /// A TOML file of [[property]] entries (name, formula) to verify or refer to.
    #[arg(long, value_name = "FILE")]
    pub properties: Option<PathBuf>,
    /// Sound domain of the enclosures: affine forms, or plain intervals (the baseline).
    #[arg(long, value_enum, default_value_t = DomainArg::Affine)]
    pub domain: DomainArg,
    /// Bisections of the parameter box allowed per property before answering UNKNOWN.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 64,
        allow_negative_numbers = true
    )]
    pub max_splits: usize,
    /// Give up with UNKNOWN after this many seconds per property (default: no limit).
    #[arg(long, value_name = "SECONDS", value_parser = parse_timeout, allow_negative_numbers = true)]
    pub timeout: Option<f64>,
    /// Write the counterexample's trace (columns as `simulate --csv`).
    #[arg(long, value_name = "FILE")]
    pub cex_csv: Option<PathBuf>,
    /// Draw the counterexample's run (as `simulate --plot`).
    #[arg(long, value_name = "FILE.svg")]
    pub cex_plot: Option<PathBuf>,
    /// Write the enclosure of the whole box: time, then <signal>.lo,<signal>.hi per output, gap and atom.
    #[arg(long, value_name = "FILE")]
    pub tube_csv: Option<PathBuf>,
    /// Draw the enclosure as bands, with simulated runs of the box on top.
    #[arg(long, value_name = "FILE.svg")]
    pub tube_plot: Option<PathBuf>,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum DomainArg {
    Affine,
    Interval,
}

impl From<DomainArg> for DomainKind {
    fn from(d: DomainArg) -> Self {
        match d {
            DomainArg::Affine => DomainKind::Affine,
            DomainArg::Interval => DomainKind::Interval,
        }
    }
}

/// Seconds, finite and positive (clap reports the error with exit 2).
pub fn parse_timeout(s: &str) -> Result<f64, String> {
    let t: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !t.is_finite() || t <= 0.0 || Duration::try_from_secs_f64(t).is_err() {
        return Err(format!(
            "`{s}`: give a positive, finite number of seconds, e.g. 30 or 0.5"
        ));
    }
    Ok(t)
}

/// Undecided sub-boxes listed in the text report (JSON lists all).
const TEXT_UNDECIDED: usize = 5;
/// Simulated points of the box drawn on the tube plot and checked against the tube.
const SAMPLES: usize = 9;

/// The scenario's properties followed by the file's (a name in both must mean the same).
pub(crate) fn library(model: &Model, file: Option<&Path>) -> Result<Vec<PropertySource>, CliError> {
    let mut lib = model.properties.clone();
    let Some(path) = file else {
        return Ok(lib);
    };
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{name}: cannot read: {e}"), None))?;
    for p in property::parse_property_file(&name, &text)? {
        match lib.iter().find(|q| q.name == p.name) {
            Some(q) if q.formula != p.formula => {
                return Err(CliError::input(
                    format!(
                        "{name}: property `{}` is also in the scenario, with another formula",
                        p.name
                    ),
                    Some("rename one of them".to_string()),
                ))
            }
            Some(_) => {}
            None => lib.push(p),
        }
    }
    Ok(lib)
}

/// The properties to verify, resolved against the model (errors point at the column).
fn properties(
    a: &VerifyArgs,
    model: &Model,
    lib: &[PropertySource],
) -> Result<Vec<Property>, CliError> {
    let wanted: Vec<String> = if !a.property.is_empty() {
        a.property.clone()
    } else if !lib.is_empty() {
        lib.iter().map(|p| p.name.clone()).collect()
    } else {
        vec!["no-collision".to_string()]
    };
    resolve_properties(&wanted, model, lib)
}

/// Built-in names, `[[property]]` names or formulas, resolved against the model.
pub(crate) fn resolve_properties(
    wanted: &[String],
    model: &Model,
    lib: &[PropertySource],
) -> Result<Vec<Property>, CliError> {
    wanted
        .iter()
        .map(|w| {
            let p = property::resolve_in(w, model, lib).map_err(|e| {
                // The error's own help (did you mean ...) is in its display.
                let help =
                    (e.help.is_none() && e.message.starts_with("unknown property")).then(|| {
                        let names: Vec<&str> = property::BUILTINS
                            .iter()
                            .map(|b| b.0)
                            .chain(lib.iter().map(|p| p.name.as_str()))
                            .collect();
                        format!("properties known here: {}", names.join(", "))
                    });
                CliError::input(format!("--property: {e}"), help)
            })?;
            super::refuse_cut_windows(&p)?;
            Ok(p)
        })
        .collect()
}

/// A bar on stderr while boxes are processed, only for a terminal.
fn progress_bar(property: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1);
    if let Ok(style) =
        ProgressStyle::with_template("verify {msg} [{bar:30}] {pos}/{len} boxes, {elapsed} elapsed")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(property.to_string());
    bar
}

/// The library's reason, with the flag that changes it (only the binary knows the flags).
pub(crate) fn stop_hint(s: StopReason) -> String {
    match s {
        StopReason::SplitBudget { .. } => format!("{s} (raise --max-splits)"),
        StopReason::Timeout { .. } => format!("{s} (raise --timeout)"),
        _ => s.to_string(),
    }
}

pub(crate) use platoon_report::numbers::num;

// ---- JSON document -------------------------------------------------------

/// One verified property with what the report needs.
struct Verified {
    property: Property,
    report: VerifyReport,
}

impl Verified {
    fn smallest_bound(&self) -> Option<&Undecided> {
        platoon_report::verify::smallest_bound(&self.report)
    }
}

pub fn run(a: VerifyArgs) -> CliResult {
    let t0 = Instant::now();
    outputs::check_inputs(
        &[
            ("scenario file", scenario_file(&a.scenario.scenario)),
            ("--properties file", a.properties.as_deref()),
        ],
        &[
            ("--cex-csv", &a.cex_csv, false),
            ("--cex-plot", &a.cex_plot, true),
            ("--tube-csv", &a.tube_csv, false),
            ("--tube-plot", &a.tube_plot, true),
        ],
    )?;
    let (name, text) = super::scenario_text(&a.scenario.scenario)?;
    if platoon_model::linear::is_linear(&text) {
        return linear::run(&a, &name, &text, t0);
    }
    let model = load(&a.scenario, &[])?;
    let lib = library(&model, a.properties.as_deref())?;
    let props = properties(&a, &model, &lib)?;
    let (props, stealthy_model) = super::stealthy_if(a.stealthy, props, &model, &lib)?;
    let model = stealthy_model.unwrap_or(model);
    let opts = VerifyOptions::default()
        .domain(a.domain.into())
        .max_splits(a.max_splits)
        .timeout(a.timeout.map(Duration::from_secs_f64));

    let mut results = Vec::with_capacity(props.len());
    for property in props {
        let bar = progress_bar(Property::name(&property).unwrap_or("formula"));
        let report = verify_with_progress(&model, &property, &opts, &mut |done, queued| {
            bar.set_length((done + queued) as u64);
            bar.set_position(done as u64);
        });
        bar.finish_and_clear();
        let report = report
            .map_err(|e| CliError::from(e).context(format!("cannot verify {}", model.name)))?;
        results.push(Verified { property, report });
    }

    let mut files = Vec::new();
    cex_files(&a, &results, &mut files)?;
    tube_files(&a, &model, &results, &opts, &mut files)?;

    let outcome = platoon_report::verify::overall(results.iter().map(|v| &v.report));
    let code = match outcome {
        Outcome::Refuted => EXIT_VIOLATED,
        Outcome::Unknown => EXIT_UNKNOWN,
        Outcome::Proved => EXIT_OK,
    };
    let elapsed = t0.elapsed().as_secs_f64();
    match a.format {
        Format::Text => print_stdout(&text_report(&a, &model, &results, &files, elapsed))?,
        Format::Json => {
            let budget = Budget {
                max_splits: a.max_splits,
                timeout_s: a.timeout,
            };
            let docs = results.iter().map(|v| result_doc(&a, &model, v)).collect();
            let covers = &results[0].report.covers;
            let doc = Document::new(
                &model,
                covers,
                budget,
                (outcome, code),
                docs,
                files,
                elapsed * 1e3,
            );
            let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError {
                code: EXIT_FAILURE,
                message: format!("cannot print the report: {e}"),
                help: None,
            })?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(code)
}
