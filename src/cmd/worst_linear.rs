//! `platoon worst` on a `kind = "linear"` scenario: per atom of the
//! invariant, the certified minimum of its expression over every run and
//! step (the zonotope's bound, tightened by the exact costate search) and the
//! value a replayed bang-bang run reaches; text or JSON.

use super::verify::linear::{expression, reach_error, resolve_over_states, state_library};
use super::verify::num;
use super::worst::{file_lines, FileDoc, WorstArgs};
use super::{parse_sets, print_stdout, CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN};
use crate::cli::Format;
use crate::cmd::outputs::written;
use platoon_model::linear::{load_linear, LinearSystem, Switching, TimeSemantics};
use platoon_model::property::Property;
use platoon_reach::linear::{verify_linear, ExactSearch, LinearOptions, LinearReport};
use platoon_sim::export;
use serde::Serialize;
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
    let doc = Document::new(&sys, &p, atoms, a.eps, code, files, t0);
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

/// One atom's bracket: its expression (without the atom's constant) is at
/// least `lower` on every run and step, and a replayed run reaches `upper`.
#[derive(Serialize)]
struct AtomDoc {
    atom: String,
    expression: String,
    lower: f64,
    upper: f64,
    width: f64,
    certified: bool,
    /// Where the lower bound is attained.
    time: f64,
    /// `closed`, `budget` (the search ran out of pairs), or `off`.
    search: &'static str,
    pairs: usize,
    reason: Option<String>,
}

/// `worst --format json` on a linear scenario.
#[derive(Serialize)]
struct Document {
    scenario: String,
    source: String,
    kind: &'static str,
    semantics: String,
    /// `sampled` or `dense`.
    time: &'static str,
    /// Dense time: why the brackets come from the enclosure alone.
    note: Option<&'static str>,
    h: f64,
    horizon: f64,
    steps: usize,
    property: String,
    formula: String,
    /// `certified` when every atom's bracket is within eps, else `unknown`.
    outcome: &'static str,
    exit_code: i32,
    atoms: Vec<AtomDoc>,
    eps: f64,
    files: Vec<FileDoc>,
    elapsed_ms: f64,
}

impl Document {
    fn new(
        sys: &LinearSystem,
        p: &Property,
        atoms: Vec<AtomDoc>,
        eps: f64,
        code: i32,
        files: Vec<FileDoc>,
        t0: Instant,
    ) -> Self {
        Document {
            scenario: sys.name.clone(),
            source: sys.source.clone(),
            kind: "linear",
            semantics: sys.semantics_line(),
            time: sys.time.name(),
            note: (sys.time == TimeSemantics::Dense).then_some(DENSE_NOTE),
            h: sys.h,
            horizon: sys.horizon(),
            steps: sys.steps,
            property: p.name().unwrap_or(p.text()).to_string(),
            formula: p.text().to_string(),
            outcome: if code == EXIT_OK {
                "certified"
            } else {
                "unknown"
            },
            exit_code: code,
            atoms,
            eps,
            files,
            elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
        }
    }
}

fn atom_docs(sys: &LinearSystem, p: &Property, r: &LinearReport, eps: f64) -> Vec<AtomDoc> {
    r.worst
        .iter()
        .map(|w| {
            let a = &p.atoms()[w.atom];
            let (lower, upper) = (w.lower - a.constant(), w.achieved - a.constant());
            let certified = upper - lower <= eps;
            let (search, pairs) = match w.search {
                ExactSearch::Off => ("off", 0),
                ExactSearch::Closed { pairs } => ("closed", pairs),
                ExactSearch::BudgetSpent { pairs } => ("budget", pairs),
            };
            AtomDoc {
                atom: a.text().to_string(),
                expression: expression(sys, a.terms()),
                lower,
                upper,
                width: upper - lower,
                certified,
                time: sys.time(w.step),
                search,
                pairs,
                reason: (!certified).then(|| reason(sys, search, pairs)),
            }
        })
        .collect()
}

/// What `worst` says in dense time.
const DENSE_NOTE: &str = "dense time: the exact search is sampled-time and does not run; each bracket is the dense enclosure's bound and the value of a replayed sampled run (an admissible dense-time run)";

/// Why a bracket stays open.
fn reason(sys: &LinearSystem, search: &str, pairs: usize) -> String {
    if sys.time == TimeSemantics::Dense {
        return "dense time: the bracket is the dense enclosure's bound and a replayed run's value (no exact search)".to_string();
    }
    let dwell = match &sys.switching {
        Switching::Any { min_dwell, .. } if min_dwell.iter().any(|&d| d > 0) => {
            " (minimum dwells are relaxed in the bound, so its sequence may not be replayable)"
        }
        _ => "",
    };
    match search {
        "budget" => format!(
            "the exact search ran out of pairs ({pairs} made; they double per step back unless cut at the replayed value), so steps keep the zonotope's bound{dwell}"
        ),
        _ => format!("the exact search closed but the bracket is wider than eps{dwell}"),
    }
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
