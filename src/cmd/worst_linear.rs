//! `platoon worst` on a `kind = "linear"` scenario: per atom of the
//! invariant, the certified minimum of its expression over every run and
//! step (the zonotope's bound, tightened by the exact costate search) and the
//! value a replayed bang-bang run reaches; text or JSON.

use super::verify::linear::{reach_error, resolve_over_states, state_library};
use super::verify::num;
use super::worst::{file_lines, FileDoc, WorstArgs};
use super::{parse_sets, print_stdout, CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN};
use crate::cli::Format;
use crate::cmd::outputs::written;
use platoon_model::linear::{load_linear, LinearSystem, TimeSemantics};
use platoon_model::property::Property;
use platoon_reach::linear::{verify_linear, LinearOptions};
use platoon_report::linear::worst::{atom_docs, Document};
use platoon_sim::export;
use std::fmt::Write as _;
use std::time::Instant;

/// Pairs the exact search may make per atom (verify's default is smaller;
/// checked per step back, so a search may exceed it by one step's pairs).
/// It closes PLAA01 on 1.5 s (65 000 pairs for e1) in about a second.
const WORST_BUDGET: usize = 150_000;

/// Brackets the worst value of every atom of the invariant (its text already read).
pub fn run(a: &WorstArgs, name: &str, text: &str, t0: Instant) -> CliResult {
    refuse_flags(a)?;
    let sys = load_linear(name, text, &parse_sets(&a.scenario.set)?)?;
    let p = invariant(a, &sys)?;
    // The exact search is sampled-time: in dense time it does not run.
    let dense = sys.time == TimeSemantics::Dense;
    let opts = LinearOptions {
        exact_budget: if dense { 0 } else { WORST_BUDGET },
        exact_tolerance: a.eps / 4.0,
        ..LinearOptions::default()
    };
    let r = verify_linear(&sys, &p, &opts)
        .map_err(|e| reach_error(&sys, e, "bracket the worst case of"))?;
    let atoms = atom_docs(&sys, &p, &r, a.eps);
    let certified = atoms.iter().all(|d| d.certified);
    let code = if certified { EXIT_OK } else { EXIT_UNKNOWN };
    let mut files = Vec::new();
    if let Some(path) = &a.witness_csv {
        if let Some(run) = &r.worst_run {
            written(export::write_atomic(path, run.trace.csv(&sys).as_bytes()))?;
        }
        files.push(FileDoc {
            flag: "--witness-csv",
            path: path.display().to_string(),
            written: r.worst_run.is_some(),
        });
    }
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    let doc = Document::new(&sys, &p, atoms, a.eps, code, files, elapsed_ms);
    match a.format {
        Format::Text => print_stdout(&text_report(&doc)),
        Format::Json => {
            let s = serde_json::to_string_pretty(&doc).map_err(|e| CliError {
                code: EXIT_FAILURE,
                message: format!("cannot print the report: {e}"),
                help: None,
            })?;
            print_stdout(&format!("{s}\n"))
        }
    }?;
    Ok(code)
}

/// Flags of `worst` that speak of platoon runs.
fn refuse_flags(a: &WorstArgs) -> Result<(), CliError> {
    if a.stealthy {
        return Err(CliError::input(
            "--stealthy is for platoon scenarios with detectors; this one is a linear hybrid system".to_string(),
            None,
        ));
    }
    Ok(())
}

/// `--property` (a name, a formula over the states), or the scenario's first
/// property when left at the platoon default; it must be an invariant.
fn invariant(a: &WorstArgs, sys: &LinearSystem) -> Result<Property, CliError> {
    let lib = state_library(sys, a.properties.as_deref())?;
    let wanted = match (a.property.as_str(), lib.first()) {
        ("no-collision", Some(first)) => first.name.clone(),
        (w, _) => w.to_string(),
    };
    let p = resolve_over_states(&wanted, sys, &lib)?;
    if p.invariant().is_none() {
        return Err(CliError::input(
            format!("--property {wanted}: not an invariant"),
            Some("worst brackets `always (...)` of atoms joined by `and`".into()),
        ));
    }
    Ok(p)
}

fn text_report(d: &Document) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "scenario   {} ({})", d.scenario, d.source);
    let _ = writeln!(o, "semantics  {}", d.semantics);
    let _ = writeln!(o, "property   {}: {}", d.property, d.formula);
    if let Some(note) = d.note {
        let _ = writeln!(o, "note       {note}");
    }
    for w in &d.atoms {
        let cert = if w.certified { "CERTIFIED" } else { "UNKNOWN" };
        let _ = writeln!(
            o,
            "worst      {:<10} {cert}  [{}, {}] (width {:.1e}, eps {}; bound at t = {} s; exact search {}, {} pairs)",
            w.expression,
            num(w.lower),
            num(w.upper),
            w.width,
            d.eps,
            w.time,
            w.search,
            w.pairs
        );
        if let Some(why) = &w.reason {
            let _ = writeln!(o, "open       {why}");
        }
    }
    file_lines(&mut o, &d.files);
    let _ = writeln!(o, "elapsed    {:.1} ms", d.elapsed_ms);
    o
}
