//! `platoon worst`: the certified worst case of an invariant (by default the
//! smallest gap any attack of the set can force), bracketed by a proof below
//! and a replayed run above, optionally over the stealthy runs only.

use super::cex::cex_doc;
use super::outputs::{self, written};
use super::verify::{
    box_lines, library, num, parse_timeout, resolve_properties, stop_hint, DomainArg,
};
use super::{
    load, print_stdout, scenario_file, CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN,
};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::verify::VerifyOptions;
use platoon_reach::worst::{worst, WorstOptions, WorstReport};
use platoon_report::worst::Document;
use platoon_sim::export;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct WorstArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The invariant whose worst value is bracketed: a built-in (no-collision:
    /// the smallest gap), a [[property]] name, or a formula `always (...)` of
    /// atoms joined by `and`.
    #[arg(
        long = "property",
        value_name = "NAME|FORMULA",
        default_value = "no-collision"
    )]
    pub property: String,
    /// Only the stealthy runs count: the bracket is over the runs during which
    /// every detector stays silent to the horizon, and so is the witness.
    #[arg(long)]
    pub stealthy: bool,
    /// A TOML file of [[property]] entries (name, formula) to refer to.
    #[arg(long, value_name = "FILE")]
    pub properties: Option<PathBuf>,
    /// Sound domain of the enclosures.
    #[arg(long, value_enum, default_value_t = DomainArg::Affine)]
    pub domain: DomainArg,
    /// Width of the bracket to reach, in the atoms' units (metres for gaps).
    #[arg(long, value_name = "WIDTH", default_value_t = 1e-3)]
    pub eps: f64,
    /// Bisections of the parameter box allowed (for every method tried together).
    #[arg(long, value_name = "N", default_value_t = 64)]
    pub max_splits: usize,
    /// Stop with the bracket reached after this many seconds.
    #[arg(long, value_name = "SECONDS", value_parser = parse_timeout)]
    pub timeout: Option<f64>,
    /// Write the witness's trace (columns as `simulate --csv`).
    #[arg(long, value_name = "FILE")]
    pub witness_csv: Option<PathBuf>,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(a: WorstArgs) -> CliResult {
    let t0 = Instant::now();
    outputs::check_inputs(
        &[
            ("scenario file", scenario_file(&a.scenario.scenario)),
            ("--properties file", a.properties.as_deref()),
        ],
        &[("--witness-csv", &a.witness_csv, false)],
    )?;
    let (name, source) = super::scenario_text(&a.scenario.scenario)?;
    if platoon_model::linear::is_linear(&source) {
        return super::worst_linear::run(&a, &name, &source, t0);
    }
    let model = load(&a.scenario, &[])?;
    let lib = library(&model, a.properties.as_deref())?;
    let property = resolve_properties(std::slice::from_ref(&a.property), &model, &lib)?.remove(0);
    let (_, stealthy_model) = super::stealthy_if(a.stealthy, vec![property.clone()], &model, &lib)?;
    let model = stealthy_model.unwrap_or(model);
    let opts = WorstOptions::default()
        .method(VerifyOptions::default().domain(a.domain.into()).method)
        .eps(a.eps)
        .max_splits(a.max_splits)
        .timeout(a.timeout.map(Duration::from_secs_f64));
    let report = worst(&model, &property, &opts).map_err(|e| {
        CliError::from(e).context(format!("cannot bracket the worst case of {}", model.name))
    })?;
    let code = if report.certified {
        EXIT_OK
    } else {
        EXIT_UNKNOWN
    };
    let mut files = Vec::new();
    if let Some(p) = &a.witness_csv {
        let w = report.witness.as_ref();
        if let Some(w) = w {
            written(export::write_atomic_with(p, |out| {
                export::write_trace_csv(&w.trace, out)
            }))?;
        }
        files.push(FileDoc {
            flag: "--witness-csv",
            path: p.display().to_string(),
            written: w.is_some(),
        });
    }
    let doc = document(&a, &model, &property, &report, code, files, t0);
    match a.format {
        Format::Text => print_stdout(&text(&doc, &report)),
        Format::Json => {
            let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError {
                code: EXIT_FAILURE,
                message: format!("cannot print the report: {e}"),
                help: None,
            })?;
            print_stdout(&format!("{text}\n"))
        }
    }?;
    Ok(code)
}

pub(super) use platoon_report::worst::FileDoc;

/// The text report's `file` lines.
pub(super) fn file_lines(o: &mut String, files: &[FileDoc]) {
    for f in files {
        let what = if f.written {
            "written"
        } else {
            "not written: no witness"
        };
        let _ = writeln!(o, "file       {} {} ({what})", f.flag, f.path);
    }
}

/// `platoon_report::worst`'s document, its witness replayed by `platoon
/// simulate` and its reason saying which flag closes the bracket.
fn document(
    a: &WorstArgs,
    model: &Model,
    p: &Property,
    r: &WorstReport,
    code: i32,
    files: Vec<FileDoc>,
    t0: Instant,
) -> Document {
    let witness = r
        .witness
        .as_ref()
        .map(|w| cex_doc(model, p, w, &a.scenario));
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut doc = Document::new(model, p, r, code, witness, files, elapsed_ms);
    doc.reason = doc.reason.map(|s| with_hint(&s, r));
    doc
}

/// The library's reason with the flag that changes it.
fn with_hint(reason: &str, r: &WorstReport) -> String {
    let plain = r.stop.to_string();
    reason.replace(&plain, &stop_hint(r.stop))
}

fn text(d: &Document, r: &WorstReport) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "scenario   {} ({})", d.scenario, d.source);
    let _ = writeln!(o, "semantics  {}", d.semantics);
    box_lines(&mut o, &d.box_);
    let _ = writeln!(o, "property   {}: {}", d.property, d.formula);
    if d.stealthy {
        let _ = writeln!(
            o,
            "runs       the stealthy ones only: every detector silent to the horizon"
        );
    }
    let bracket = match (d.lower, d.upper) {
        _ if d.no_stealthy_run => "none: no run of the set is stealthy".to_string(),
        (Some(l), Some(u)) => format!("[{}, {}]", num(l), num(u)),
        (None, Some(u)) => format!("[-inf, {}]", num(u)),
        (Some(l), None) => format!("[{}, no witness]", num(l)),
        (None, None) => "[-inf, no witness]".to_string(),
    };
    let _ = writeln!(
        o,
        "worst      {}  {bracket} (the smallest value of the atoms over the runs; eps {})",
        d.outcome.to_uppercase(),
        d.eps
    );
    if let (Some(l), Some(atom), Some(t)) = (d.lower, &d.lower_atom, d.lower_time) {
        let _ = writeln!(
            o,
            "lower      every run keeps every atom at or above {} (proved; lowest bound: {atom} at t = {t} s)",
            num(l)
        );
    }
    if let (Some(w), Some(cex)) = (&r.witness, &d.witness) {
        let atom = w
            .atom
            .and_then(|i| d.atoms.get(i))
            .map_or("", |s| s.as_str());
        let _ = writeln!(
            o,
            "witness    a replayed run reaches {} ({atom} at t = {} s{})",
            num(w.value),
            export::clean_time(w.time),
            cex.involved
                .as_ref()
                .filter(|_| w.value <= 0.0)
                .map_or(String::new(), |i| format!(", {i}"))
        );
        for (n, v) in &w.point {
            let _ = writeln!(o, "           {n} = {v}");
        }
        for (n, s) in &w.each_step {
            let vals = s.iter().map(|p| p.1);
            let lo = vals.clone().fold(f64::INFINITY, f64::min);
            let hi = vals.fold(f64::NEG_INFINITY, f64::max);
            let _ = writeln!(
                o,
                "           {n} plays {} values in [{}, {}] (the JSON has them all)",
                s.len(),
                num(lo),
                num(hi)
            );
        }
        if let Some(cmd) = &cex.replay {
            let _ = writeln!(o, "replay     {cmd}");
        }
    }
    if let Some(why) = &d.reason {
        let _ = writeln!(o, "open       {why}");
    }
    file_lines(&mut o, &d.files);
    let _ = writeln!(
        o,
        "search     {} boxes, {} splits, {} domain, {:.1} ms",
        d.boxes, d.splits, d.domain, d.elapsed_ms
    );
    o
}
