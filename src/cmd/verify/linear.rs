//! `platoon verify` on a `kind = "linear"` scenario (the ARCH-COMP platoon and
//! other linear hybrid systems): the zonotope reach's verdict per property,
//! the certified worst value of every atom, the counterexample replayed by the
//! simulator (CSV with `--cex-csv`), text or JSON in verify's document shape.

use super::{num, print_stdout, CliError, CliResult, VerifyArgs};
use super::{EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN, EXIT_VIOLATED};
use crate::cli::Format;
use crate::cmd::outputs::written;
use crate::cmd::parse_sets;
use platoon_model::linear::{load_linear, LinearSystem, TimeSemantics};
use platoon_model::property::{self, Property, StateScope};
use platoon_model::PropertySource;
use platoon_reach::linear::{verify_linear, LinearOptions, LinearReachError, LinearReport};
use platoon_reach::Outcome;
use platoon_report::linear::verify::{document, overall, worst_docs};
use platoon_report::verify::FileDoc;
use platoon_sim::export;
use std::fmt::Write as _;
use std::time::Instant;

/// Flags of `verify` that speak of parameter boxes or figures of the platoon.
fn refuse_platoon_flags(a: &VerifyArgs) -> Result<(), CliError> {
    let bad = [
        ("--cex-plot", a.cex_plot.is_some()),
        ("--tube-csv", a.tube_csv.is_some()),
        ("--tube-plot", a.tube_plot.is_some()),
    ];
    if let Some((flag, _)) = bad.iter().find(|b| b.1) {
        return Err(CliError::input(
            format!("{flag} is for platoon scenarios; this one is a linear hybrid system"),
            Some("use --cex-csv for the counterexample's trace".into()),
        ));
    }
    Ok(())
}

/// Verifies every wanted property of a linear scenario (its text already read).
pub(super) fn run(a: &VerifyArgs, name: &str, text: &str, t0: Instant) -> CliResult {
    refuse_platoon_flags(a)?;
    let sets = parse_sets(&a.scenario.set)?;
    let sys = load_linear(name, text, &sets)?;
    let props = properties(a, &sys)?;
    let opts = LinearOptions::verdict();
    let mut results = Vec::new();
    for p in props {
        let t = Instant::now();
        let r = verify_linear(&sys, &p, &opts).map_err(|e| reach_error(&sys, e, "verify"))?;
        results.push((p, r, t.elapsed().as_secs_f64()));
    }
    let mut files = Vec::new();
    cex_file(a, &sys, &results, &mut files)?;
    let outcome = overall(&results);
    let code = match outcome {
        Outcome::Refuted => EXIT_VIOLATED,
        Outcome::Unknown => EXIT_UNKNOWN,
        Outcome::Proved => EXIT_OK,
    };
    let elapsed = t0.elapsed().as_secs_f64();
    match a.format {
        Format::Text => print_stdout(&report(&sys, &results, &files, elapsed))?,
        Format::Json => {
            let doc = document(&sys, &results, files, (outcome, code), elapsed);
            let s = serde_json::to_string_pretty(&doc).map_err(|e| CliError {
                code: EXIT_FAILURE,
                message: format!("cannot print the report: {e}"),
                help: None,
            })?;
            print_stdout(&format!("{s}\n"))?;
        }
    }
    Ok(code)
}

/// A reach error in words: a question dense time does not cover is the
/// input's (exit 2), anything else a failure.
pub(crate) fn reach_error(sys: &LinearSystem, e: LinearReachError, what: &str) -> CliError {
    match e {
        LinearReachError::Dense(d) => CliError::input(
            format!("cannot {what} {}: {d}", sys.name),
            Some("dense time is set by `time = \"dense\"` or --set time=dense".into()),
        ),
        e => CliError::other(format!("cannot {what} {}: {e}", sys.name)),
    }
}

/// `--property` values (names or formulas over the states), else every property of the scenario.
fn properties(a: &VerifyArgs, sys: &LinearSystem) -> Result<Vec<Property>, CliError> {
    let lib = state_library(sys, a.properties.as_deref())?;
    let wanted: Vec<String> = if a.property.is_empty() {
        lib.iter().map(|p| p.name.clone()).collect()
    } else {
        a.property.clone()
    };
    if wanted.is_empty() {
        return Err(CliError::input(
            format!("{}: no property to verify", sys.name),
            Some("give --property FORMULA over the states, or add a [[property]]".into()),
        ));
    }
    wanted
        .iter()
        .map(|w| resolve_over_states(w, sys, &lib))
        .collect()
}

/// The properties a linear scenario's questions may name: its own, then a
/// `--properties` file's.
pub(crate) fn state_library(
    sys: &LinearSystem,
    file: Option<&std::path::Path>,
) -> Result<Vec<PropertySource>, CliError> {
    let mut lib: Vec<PropertySource> = sys.properties.clone();
    if let Some(path) = file {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::input(format!("{name}: cannot read: {e}"), None))?;
        lib.extend(property::parse_property_file(&name, &text)?);
    }
    Ok(lib)
}

/// `--property` `wanted` (a name of `lib` or a formula over the states) on `sys`.
pub(crate) fn resolve_over_states(
    wanted: &str,
    sys: &LinearSystem,
    lib: &[PropertySource],
) -> Result<Property, CliError> {
    let scope = StateScope {
        names: &sys.states,
        h: sys.h,
        steps: sys.steps,
    };
    let p = property::resolve_states(wanted, &scope, lib)
        .map_err(|e| CliError::input(format!("--property: {e}"), None))?;
    super::super::refuse_cut_windows(&p)?;
    Ok(p)
}

fn cex_file(
    a: &VerifyArgs,
    sys: &LinearSystem,
    results: &[(Property, LinearReport, f64)],
    files: &mut Vec<FileDoc>,
) -> Result<(), CliError> {
    let Some(path) = &a.cex_csv else {
        return Ok(());
    };
    let cex = results.iter().find_map(|r| r.1.counterexample.as_ref());
    let (written_, note) = match cex {
        Some(c) => {
            let csv = c.trace.csv(sys);
            written(export::write_atomic(path, csv.as_bytes()))?;
            (true, None)
        }
        None => (
            false,
            Some("no property was refuted, so there is no counterexample".to_string()),
        ),
    };
    files.push(FileDoc {
        flag: "--cex-csv",
        path: path.display().to_string(),
        written: written_,
        note,
    });
    Ok(())
}

fn headline(sys: &LinearSystem, p: &Property, r: &LinearReport) -> String {
    let name = p.name().unwrap_or(p.text());
    match r.outcome {
        Outcome::Proved => {
            let (instants, inputs) = match sys.time {
                TimeSemantics::Sampled => (
                    format!("at every step (sampled time, h = {} s)", sys.h),
                    "every input sequence",
                ),
                TimeSemantics::Dense => (
                    format!(
                        "at every instant of [0, {}] s (dense time, enclosed with step h = {} s)",
                        sys.horizon(),
                        sys.h
                    ),
                    "every measurable input signal",
                ),
            };
            format!(
                "PROVED   {name}: holds {instants} for {inputs}{}, certified margin {}",
                switching_words(sys),
                r.margin.map_or("-".into(), num)
            )
        }
        Outcome::Refuted => match &r.counterexample {
            Some(c) => format!(
                "REFUTED  {name}: {} fails at t = {} s on a run the simulator replays (robustness {})",
                p.atoms()[c.atom].text(),
                sys.time(c.step),
                num(c.robustness)
            ),
            None => format!("REFUTED  {name}"),
        },
        Outcome::Unknown => format!(
            "UNKNOWN  {name}: {}",
            r.reason.as_deref().unwrap_or("undecided")
        ),
    }
}

fn switching_words(sys: &LinearSystem) -> &'static str {
    match sys.switching {
        platoon_model::linear::Switching::Fixed(_) => "",
        platoon_model::linear::Switching::Any { .. } => " and every admissible switching",
    }
}

fn report(
    sys: &LinearSystem,
    results: &[(Property, LinearReport, f64)],
    files: &[FileDoc],
    elapsed: f64,
) -> String {
    let mut o = String::new();
    for (p, r, _) in results {
        let _ = writeln!(o, "{}", headline(sys, p, r));
    }
    let _ = writeln!(o, "scenario   {} ({})", sys.name, sys.source);
    let _ = writeln!(o, "semantics  {}", sys.semantics_line());
    for (p, r, secs) in results {
        let _ = writeln!(
            o,
            "property   {}: {} ({} generators at most, {:.1} ms)",
            p.name().unwrap_or("formula"),
            p.text(),
            r.generators,
            secs * 1e3
        );
        for w in worst_docs(sys, p, r) {
            let cert = if w.certified_1e3 {
                "certified to 1e-3"
            } else {
                "NOT certified to 1e-3"
            };
            let _ = writeln!(
                o,
                "  worst {:<10} in [{}, {}] (width {:.1e}, {cert}; bound attained near t = {} s)",
                w.expression,
                num(w.lower),
                num(w.achieved),
                w.width,
                w.time
            );
        }
        if let Some(c) = &r.counterexample {
            let _ = writeln!(
                o,
                "  counterexample: x0 = {:?}, bang-bang inputs and modes in --cex-csv / --format json",
                c.trace.states[0]
            );
        }
    }
    for f in files {
        let what = if f.written { "written" } else { "not written" };
        let _ = writeln!(
            o,
            "file       {} {} {what}{}",
            f.flag,
            f.path,
            f.note
                .as_ref()
                .map(|n| format!(": {n}"))
                .unwrap_or_default()
        );
    }
    let _ = writeln!(o, "elapsed    {:.1} ms", elapsed * 1e3);
    o
}
