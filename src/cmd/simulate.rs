//! `platoon simulate`: one run, its summary on stdout, and optionally the
//! trace as CSV/JSON and the paper's figure as SVG (each written atomically).

use super::{load, CliError, CliResult, EXIT_OK, EXIT_VIOLATED};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use platoon_sim::export::{self, SummaryDocument};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the trace as CSV: time, every unit output, gap.carN, <attack>.active; one row per step.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the trace and summary as JSON: {scenario, source, semantics, summary, columns, rows}.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw positions, speeds, gaps and the attacked signal as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// End the run at the first collision.
    #[arg(long)]
    pub stop_at_collision: bool,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// Prints to stdout; a closed pipe (`| head`) ends the output quietly instead of panicking.
pub(crate) fn print_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::other(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Maps a failed write to exit 1 with the file named.
fn written(r: Result<(), export::WriteError>) -> Result<(), CliError> {
    r.map_err(|e| CliError::other(e.to_string()))
}

/// Two outputs to one path would silently keep only the last one.
fn check_distinct(paths: &[(&str, &Option<PathBuf>)]) -> Result<(), CliError> {
    let given: Vec<(&str, &Path)> = paths
        .iter()
        .filter_map(|(f, p)| p.as_deref().map(|p| (*f, p)))
        .collect();
    for (i, (fa, pa)) in given.iter().enumerate() {
        for (fb, pb) in &given[..i] {
            if pa == pb {
                return Err(CliError::input(
                    format!("{fb} and {fa} both write {}", pa.display()),
                    Some("give each output its own file".to_string()),
                ));
            }
        }
    }
    Ok(())
}

pub fn run(a: SimulateArgs) -> CliResult {
    check_distinct(&[("--csv", &a.csv), ("--json", &a.json), ("--plot", &a.plot)])?;
    let model = load(&a.scenario, &[])?;
    let wants_trace = a.csv.is_some() || a.json.is_some() || a.plot.is_some();
    let summary = if wants_trace {
        let (trace, summary) = platoon_sim::record(&model, a.stop_at_collision)?;
        if let Some(p) = &a.csv {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_csv(&trace, w)
            }))?;
        }
        if let Some(p) = &a.json {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_json(&model, &trace, &summary, w)
            }))?;
        }
        if let Some(p) = &a.plot {
            let svg = platoon_sim::plot::trace_svg(&model, &trace, &summary)
                .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
            written(export::write_atomic(p, svg.as_bytes()))?;
        }
        summary
    } else {
        platoon_sim::summarize(&model, a.stop_at_collision)?
    };
    match a.format {
        Format::Text => print_stdout(&export::summary_text(&model, &summary))?,
        Format::Json => {
            let doc = SummaryDocument::new(&model, &summary);
            let text = serde_json::to_string_pretty(&doc)
                .map_err(|e| CliError::other(format!("cannot print the summary: {e}")))?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(if summary.collision.is_some() {
        EXIT_VIOLATED
    } else {
        EXIT_OK
    })
}
