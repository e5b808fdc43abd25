//! `platoon verify`: prove or refute properties for every value in the
//! scenario's parameter box, with the engine's verdicts only (PROVED from a
//! certified enclosure, REFUTED from a replayed counterexample), and optionally
//! the counterexample's trace and the box's enclosure as CSV/SVG files.

use super::cex::{atom_text, involved, replay_command, CexDoc, Played};
use super::outputs::{self, written};
use super::print_stdout;
use super::{
    load, scenario_file, CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_UNKNOWN, EXIT_VIOLATED,
};
use crate::cli::{Format, ScenarioArgs};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use platoon_model::property::{self, Property};
use platoon_model::{Model, PropertySource};
use platoon_reach::export::TubeTable;
use platoon_reach::verify::{
    verify_with_progress, Counterexample, DomainKind, Outcome, StopReason, Undecided,
    VerifyOptions, VerifyReport,
};
use platoon_sim::export::{self, clean_time};
use serde::Serialize;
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
fn library(model: &Model, file: Option<&Path>) -> Result<Vec<PropertySource>, CliError> {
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

fn stop_name(s: StopReason) -> &'static str {
    s.name()
}

/// The library's reason, with the flag that changes it (only the binary knows the flags).
fn stop_hint(s: StopReason) -> String {
    match s {
        StopReason::SplitBudget { .. } => format!("{s} (raise --max-splits)"),
        StopReason::Timeout { .. } => format!("{s} (raise --timeout)"),
        _ => s.to_string(),
    }
}

/// A number for people: 6 decimals at most, scientific when huge.
pub(crate) fn num(x: f64) -> String {
    if x.is_finite() && x.abs() >= 1e6 {
        format!("{x:.3e}")
    } else if x.is_finite() {
        format!("{x:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        x.to_string()
    }
}

// ---- JSON document -------------------------------------------------------

#[derive(Serialize)]
struct Range {
    name: String,
    lo: f64,
    hi: f64,
}

#[derive(Serialize)]
struct EachStepDoc {
    attack: String,
    lo: f64,
    hi: f64,
}

#[derive(Serialize)]
struct StartDoc {
    attack: String,
    lo: f64,
    hi: f64,
    schedules: usize,
}

#[derive(Serialize)]
struct BoxDoc {
    /// No uncertain parameter: one run, verified with the sound enclosure.
    degenerate: bool,
    parameters: Vec<Range>,
    each_step: Vec<EachStepDoc>,
    attack_times: Vec<StartDoc>,
}

impl BoxDoc {
    fn new(r: &VerifyReport) -> Self {
        BoxDoc {
            degenerate: r.parameters.is_empty()
                && r.each_step.is_empty()
                && r.attack_times.is_empty(),
            parameters: r
                .parameters
                .iter()
                .map(|d| Range {
                    name: d.name.clone(),
                    lo: d.lo,
                    hi: d.hi,
                })
                .collect(),
            each_step: r
                .each_step
                .iter()
                .map(|(a, lo, hi)| EachStepDoc {
                    attack: a.clone(),
                    lo: *lo,
                    hi: *hi,
                })
                .collect(),
            attack_times: r
                .attack_times
                .iter()
                .map(|(a, lo, hi, n)| StartDoc {
                    attack: a.clone(),
                    lo: *lo,
                    hi: *hi,
                    schedules: *n,
                })
                .collect(),
        }
    }
}

#[derive(Serialize)]
struct BoundDoc {
    /// Smallest certified lower bound of the robustness over the undecided boxes
    /// (negative: the enclosure reaches the violation); null when unbounded.
    bound: Option<f64>,
    /// The enclosure is unbounded there (-inf): it diverged.
    unbounded: bool,
    atom: Option<usize>,
    atom_text: Option<String>,
    time: Option<f64>,
}

#[derive(Serialize)]
struct StartChoice {
    attack: String,
    time: f64,
}

#[derive(Serialize)]
struct UndecidedDoc {
    parameters: Vec<Range>,
    attack_starts: Vec<StartChoice>,
    /// False for boxes left when the timeout expired.
    analysed: bool,
    /// Certified robustness lower bound; null when unbounded or not analysed.
    bound: Option<f64>,
    atom: Option<usize>,
    atom_text: Option<String>,
    time: Option<f64>,
}

#[derive(Serialize)]
struct ResultDoc {
    property: String,
    formula: String,
    atoms: Vec<String>,
    outcome: &'static str,
    stop: &'static str,
    reason: Option<String>,
    /// PROVED: the smallest certified lower bound of the robustness over the box.
    margin: Option<f64>,
    /// PROVED: where the margin is attained: the atom's text and the time.
    margin_atom: Option<String>,
    margin_time: Option<f64>,
    counterexample: Option<CexDoc>,
    smallest_bound: Option<BoundDoc>,
    undecided: Vec<UndecidedDoc>,
    boxes_proved: usize,
    splits: usize,
    elapsed_ms: f64,
}

#[derive(Serialize)]
struct FileDoc {
    flag: &'static str,
    path: String,
    written: bool,
    note: Option<String>,
}

#[derive(Serialize)]
struct Document {
    scenario: String,
    source: String,
    semantics: String,
    h: f64,
    horizon: f64,
    steps: usize,
    domain: &'static str,
    max_splits: usize,
    timeout_s: Option<f64>,
    #[serde(rename = "box")]
    box_: BoxDoc,
    /// Overall: REFUTED if any property is, else UNKNOWN if any is, else PROVED.
    outcome: &'static str,
    exit_code: i32,
    results: Vec<ResultDoc>,
    files: Vec<FileDoc>,
    elapsed_ms: f64,
}

// ---- building the results ------------------------------------------------

/// One verified property with what the report needs.
struct Verified {
    property: Property,
    report: VerifyReport,
}

impl Verified {
    fn smallest_bound(&self) -> Option<&Undecided> {
        self.report
            .undecided
            .iter()
            .filter(|u| u.atom.is_some())
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
    }
}

fn result_doc(a: &VerifyArgs, model: &Model, v: &Verified) -> ResultDoc {
    let r = &v.report;
    let p = &v.property;
    let counterexample = r
        .counterexample
        .as_ref()
        .map(|c| CexDoc::new(model, p, c, &a.scenario));
    let smallest_bound = v.smallest_bound().map(|u| BoundDoc {
        bound: u.margin.is_finite().then_some(u.margin),
        unbounded: !u.margin.is_finite(),
        atom: u.atom,
        atom_text: atom_text(p, u.atom),
        time: u.time.map(clean_time),
    });
    let undecided = r
        .undecided
        .iter()
        .map(|u| UndecidedDoc {
            parameters: u
                .subbox
                .dims
                .iter()
                .map(|d| Range {
                    name: d.name.clone(),
                    lo: d.lo,
                    hi: d.hi,
                })
                .collect(),
            attack_starts: u
                .subbox
                .starts
                .iter()
                .map(|&(j, t)| StartChoice {
                    attack: model.attacks[j].name.clone(),
                    time: clean_time(t),
                })
                .collect(),
            analysed: u.atom.is_some(),
            bound: u.margin.is_finite().then_some(u.margin),
            atom: u.atom,
            atom_text: atom_text(p, u.atom),
            time: u.time.map(clean_time),
        })
        .collect();
    ResultDoc {
        property: r.property.clone(),
        formula: r.formula.clone(),
        atoms: p.atoms().iter().map(|x| x.text().to_string()).collect(),
        outcome: r.outcome.name(),
        stop: stop_name(r.stop),
        reason: r.reason.clone(),
        margin: r.margin.filter(|_| r.outcome == Outcome::Proved),
        margin_atom: r
            .margin_at
            .filter(|_| r.outcome == Outcome::Proved)
            .and_then(|(a, _)| atom_text(p, Some(a))),
        margin_time: r
            .margin_at
            .filter(|_| r.outcome == Outcome::Proved)
            .map(|(_, t)| t),
        counterexample,
        smallest_bound,
        undecided,
        boxes_proved: r.boxes_proved,
        splits: r.splits,
        elapsed_ms: r.elapsed_ms,
    }
}

// ---- text ----------------------------------------------------------------

/// The first line about one property: the verdict in capitals, then the gist.
fn headline(model: &Model, v: &Verified) -> String {
    let r = &v.report;
    let name = &r.property;
    match r.outcome {
        Outcome::Proved => format!(
            "PROVED   {name}: holds for every run of the box, certified margin {}",
            r.margin.map_or("-".to_string(), num)
        ),
        Outcome::Refuted => {
            let Some(c) = &r.counterexample else {
                return format!("REFUTED  {name}");
            };
            let who = involved(model, &v.property, c)
                .map(|s| format!("{s} "))
                .unwrap_or_else(|| "violated ".to_string());
            let after = c
                .after_attack
                .map(|x| format!(" ({})", export::since_attack(x)))
                .unwrap_or_default();
            let point: Vec<String> = c.point.iter().map(|(n, x)| format!("{n} = {x}")).collect();
            let with = match (point.is_empty(), c.each_step.is_empty()) {
                (false, _) => format!(" with {}", point.join(", ")),
                (true, false) => " with the each-step values in the details".to_string(),
                (true, true) => String::new(),
            };
            format!(
                "REFUTED  {name}: {who}at t = {} s{after}{with}",
                clean_time(c.time)
            )
        }
        Outcome::Unknown => {
            let wrapped = r.method.kind() == DomainKind::Interval
                && v.smallest_bound().is_some_and(|u| {
                    u.margin.is_nan() || u.margin <= -platoon_reach::verify::WRAPPING_BOUND
                });
            let why = match r.stop {
                _ if wrapped => {
                    "the interval enclosure diverges (wrapping effect; try --domain affine)"
                        .to_string()
                }
                s => stop_hint(s),
            };
            let bound = v
                .smallest_bound()
                .map(|u| {
                    format!(
                        "; smallest certified bound {}{}{}",
                        num(u.margin),
                        atom_text(&v.property, u.atom)
                            .map(|t| format!(" ({t})"))
                            .unwrap_or_default(),
                        u.time
                            .map(|t| format!(" at t = {} s", clean_time(t)))
                            .unwrap_or_default()
                    )
                })
                .unwrap_or_default();
            format!("UNKNOWN  {name}: {why}{bound}")
        }
    }
}

fn box_lines(o: &mut String, b: &BoxDoc) {
    if b.degenerate {
        let _ = writeln!(
            o,
            "box        none: no parameter is uncertain, so the box is one point and the verdict is about one run (enclosed soundly all the same)"
        );
        return;
    }
    let mut first = true;
    let mut line = |o: &mut String, s: String| {
        let _ = writeln!(o, "{} {s}", if first { "box       " } else { "          " });
        first = false;
    };
    for d in &b.parameters {
        line(o, format!("{} in [{}, {}]", d.name, d.lo, d.hi));
    }
    for e in &b.each_step {
        line(
            o,
            format!(
                "{}.value chosen afresh at every active step in [{}, {}] (each-step attacker)",
                e.attack, e.lo, e.hi
            ),
        );
    }
    for s in &b.attack_times {
        line(
            o,
            format!(
                "{}.attack_time in [{}, {}]: every start in it, {} distinct schedules, each verified",
                s.attack, s.lo, s.hi, s.schedules
            ),
        );
    }
}

fn details(o: &mut String, a: &VerifyArgs, model: &Model, v: &Verified) {
    let r = &v.report;
    let p = &v.property;
    let _ = writeln!(o);
    let _ = writeln!(o, "property   {}", r.property);
    let _ = writeln!(o, "formula    {}", r.formula);
    match r.outcome {
        Outcome::Proved => {
            let _ = writeln!(
                o,
                "verdict    PROVED: every run of the box satisfies it (certified enclosure, {} domain)",
                r.method.name()
            );
            if let Some(m) = r.margin {
                let at = r
                    .margin_at
                    .and_then(|(a, t)| {
                        atom_text(&v.property, Some(a))
                            .map(|x| format!(", attained by `{x}` at t = {} s", clean_time(t)))
                    })
                    .unwrap_or_default();
                let _ = writeln!(
                    o,
                    "margin     {} (certified lower bound of the robustness over the box, in the atoms' units: m for gaps{at})",
                    num(m)
                );
            }
        }
        Outcome::Refuted => {
            let _ = writeln!(
                o,
                "verdict    REFUTED: a run of the box violates it (counterexample replayed by the simulator)"
            );
            if let Some(c) = &r.counterexample {
                for (n, x) in &c.point {
                    let _ = writeln!(o, "  point    {n} = {x}");
                }
                for (n, s) in &c.each_step {
                    let pl = Played::new(n, s);
                    let lo_hi =
                        model
                            .attacks
                            .iter()
                            .find(|x| &x.name == n)
                            .and_then(|x| match x.value {
                                platoon_model::AttackValue::EachStep(lo, hi) => Some((lo, hi)),
                                _ => None,
                            });
                    let at = |b: f64| s.iter().filter(|p| p.1 == b).count();
                    let ends = lo_hi
                        .map(|(lo, hi)| {
                            format!(
                                ", {} at the low bound, {} at the high bound",
                                at(lo),
                                at(hi)
                            )
                        })
                        .unwrap_or_default();
                    let _ = writeln!(
                        o,
                        "  played   {n}: {} active steps{}, values in [{}, {}], mean {}{ends} (every value: --format json)",
                        pl.active_steps,
                        match (pl.from, pl.to) {
                            (Some(f), Some(t)) => format!(" from t = {} s to {} s", clean_time(f), clean_time(t)),
                            _ => String::new(),
                        },
                        pl.min.map_or("-".into(), num),
                        pl.max.map_or("-".into(), num),
                        pl.mean.map_or("-".into(), num),
                    );
                }
                let after = c
                    .after_attack
                    .map(|x| format!(", {}", export::since_attack(x)))
                    .unwrap_or_default();
                let _ = writeln!(
                    o,
                    "  at       t = {} s (step {}){after}",
                    clean_time(c.time),
                    c.step
                );
                if let Some(who) = involved(model, p, c) {
                    let _ = writeln!(o, "  cars     {who}");
                }
                if let Some(t) = atom_text(p, c.atom) {
                    let _ = writeln!(o, "  atom     {t}: value {}", num(c.value));
                }
                if let Some(cmd) = replay_command(&a.scenario, c) {
                    let _ = writeln!(o, "  replay   {cmd}");
                }
            }
        }
        Outcome::Unknown => {
            let _ = writeln!(
                o,
                "verdict    UNKNOWN: neither proved nor refuted (stop: {})",
                stop_name(r.stop)
            );
            if let Some(reason) = &r.reason {
                let _ = writeln!(o, "reason     {reason}");
            }
            if let Some(u) = v.smallest_bound() {
                let _ = writeln!(
                    o,
                    "closest    certified bound {}{}{} (negative: the enclosure reaches the violation there)",
                    num(u.margin),
                    atom_text(p, u.atom)
                        .map(|t| format!(" of {t}"))
                        .unwrap_or_default(),
                    u.time
                        .map(|t| format!(" at t = {} s", clean_time(t)))
                        .unwrap_or_default()
                );
            }
            let n = r.undecided.len();
            let _ = writeln!(
                o,
                "undecided  {n} sub-box{}{}",
                if n == 1 { "" } else { "es" },
                if n > TEXT_UNDECIDED {
                    format!(" (first {TEXT_UNDECIDED} shown; --format json lists all)")
                } else {
                    String::new()
                }
            );
            for u in r.undecided.iter().take(TEXT_UNDECIDED) {
                let mut parts: Vec<String> = u
                    .subbox
                    .dims
                    .iter()
                    .map(|d| format!("{} in [{}, {}]", d.name, d.lo, d.hi))
                    .collect();
                parts.extend(u.subbox.starts.iter().map(|&(j, t)| {
                    format!("{} starts at {} s", model.attacks[j].name, clean_time(t))
                }));
                if parts.is_empty() {
                    parts.push("the whole box".into());
                }
                let bound = if u.atom.is_some() {
                    format!(
                        "bound {}{}",
                        num(u.margin),
                        u.time
                            .map(|t| format!(" at t = {} s", clean_time(t)))
                            .unwrap_or_default()
                    )
                } else {
                    "not analysed (timeout)".to_string()
                };
                let _ = writeln!(o, "  {}: {bound}", parts.join(", "));
            }
        }
    }
    let _ = writeln!(
        o,
        "search     {} split{}, {} box{} proved, {:.2} s",
        r.splits,
        if r.splits == 1 { "" } else { "s" },
        r.boxes_proved,
        if r.boxes_proved == 1 { "" } else { "es" },
        r.elapsed_ms / 1e3
    );
}

fn text_report(
    a: &VerifyArgs,
    model: &Model,
    results: &[Verified],
    files: &[FileDoc],
    elapsed: f64,
) -> String {
    let mut o = String::new();
    for v in results {
        let _ = writeln!(o, "{}", headline(model, v));
    }
    let _ = writeln!(o);
    let _ = writeln!(o, "scenario   {} ({})", model.name, model.source);
    let _ = writeln!(o, "semantics  {}", model.semantics_line());
    let _ = writeln!(
        o,
        "horizon    {} s, {} steps of h = {} s",
        model.horizon(),
        model.steps,
        model.h
    );
    if let Some(first) = results.first() {
        box_lines(&mut o, &BoxDoc::new(&first.report));
    }
    let _ = writeln!(
        o,
        "domain     {} (max {} splits per property{})",
        a.domain
            .to_possible_value()
            .map_or("?".into(), |v| v.get_name().to_string()),
        a.max_splits,
        a.timeout
            .map(|t| format!(", timeout {t} s per property"))
            .unwrap_or_default()
    );
    for v in results {
        details(&mut o, a, model, v);
    }
    if !files.is_empty() {
        let _ = writeln!(o);
        for f in files {
            let what = if f.written { "written" } else { "not written" };
            let note = f
                .note
                .as_deref()
                .map(|n| format!(": {n}"))
                .unwrap_or_default();
            let _ = writeln!(o, "{:<12}{} {what}{note}", f.flag, f.path);
        }
    }
    if results.len() > 1 {
        let _ = writeln!(o, "elapsed    {:.2} s in all", elapsed);
    }
    o
}

// ---- files ---------------------------------------------------------------

fn cex_files(
    a: &VerifyArgs,
    results: &[Verified],
    files: &mut Vec<FileDoc>,
) -> Result<(), CliError> {
    if a.cex_csv.is_none() && a.cex_plot.is_none() {
        return Ok(());
    }
    let refuted = results
        .iter()
        .find_map(|v| v.report.counterexample.as_ref().map(|c| (v, c)));
    let several = results
        .iter()
        .filter(|v| v.report.counterexample.is_some())
        .count()
        > 1;
    let note = |v: &Verified| {
        several.then(|| {
            format!(
                "the counterexample of `{}`, the first refuted property",
                v.report.property
            )
        })
    };
    // Each counterexample file: written from the first refuted property, or said absent.
    let mut cex_file = |flag: &'static str,
                        path: &Option<PathBuf>,
                        write: &dyn Fn(&Path, &Counterexample) -> Result<(), CliError>|
     -> Result<(), CliError> {
        let Some(p) = path else { return Ok(()) };
        let (written, note) = match refuted {
            Some((v, c)) => {
                write(p, c)?;
                (true, note(v))
            }
            None => (
                false,
                Some("no property was refuted, so there is no counterexample".into()),
            ),
        };
        files.push(FileDoc {
            flag,
            path: p.display().to_string(),
            written,
            note,
        });
        Ok(())
    };
    cex_file("--cex-csv", &a.cex_csv, &|p, c| {
        written(export::write_atomic_with(p, |w| {
            export::write_trace_csv(&c.trace, w)
        }))
    })?;
    cex_file("--cex-plot", &a.cex_plot, &|p, c| {
        let summary = platoon_sim::summarize(&c.model, false)?;
        let svg = platoon_sim::plot::trace_svg(&c.model, &c.trace, &summary)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))
    })?;
    Ok(())
}

/// The enclosure files. Simulated points of the box are checked against the
/// enclosure: one outside it would be a soundness bug, reported as a failure.
fn tube_files(
    a: &VerifyArgs,
    model: &Model,
    results: &[Verified],
    opts: &VerifyOptions,
    files: &mut Vec<FileDoc>,
) -> Result<(), CliError> {
    if a.tube_csv.is_none() && a.tube_plot.is_none() {
        return Ok(());
    }
    let props: Vec<&Property> = results.iter().map(|v| &v.property).collect();
    let table = TubeTable::compute(model, &props, opts)?;
    let samples: Vec<(String, platoon_sim::Trace)> =
        platoon_reach::plot::samples(model, SAMPLES, 1)
            .into_iter()
            .filter_map(|s| {
                platoon_sim::record(&s.model, false)
                    .ok()
                    .map(|(t, _)| (s.label, t))
            })
            .collect();
    for (label, trace) in &samples {
        if let Some(out) = table.first_outside(trace) {
            return Err(CliError::other(format!(
                "internal error: the simulated run at the {label} of the box leaves the enclosure: {} = {} at t = {} s, outside [{}, {}]; please report this soundness bug",
                out.column,
                out.value,
                clean_time(model.time(out.step)),
                out.lo,
                out.hi
            )));
        }
    }
    if let Some(p) = &a.tube_csv {
        let mut preamble = vec![
            "platoon verify --tube-csv: certified enclosure [lo, hi] of every output, gap and property atom over the whole parameter box".to_string(),
            format!("scenario: {} ({})", model.name, model.source),
            format!("semantics: {}", model.semantics_line()),
            format!(
                "domain: {}; {} reachability run(s) joined (one per attack-start choice)",
                table.domain, table.runs
            ),
        ];
        if let Some(first) = results.first() {
            let b = BoxDoc::new(&first.report);
            let mut parts: Vec<String> = b
                .parameters
                .iter()
                .map(|d| format!("{} in [{}, {}]", d.name, d.lo, d.hi))
                .collect();
            parts.extend(
                b.each_step
                    .iter()
                    .map(|e| format!("{}.value each step in [{}, {}]", e.attack, e.lo, e.hi)),
            );
            parts.extend(
                b.attack_times
                    .iter()
                    .map(|s| format!("{}.attack_time in [{}, {}]", s.attack, s.lo, s.hi)),
            );
            preamble.push(format!(
                "box: {}",
                if parts.is_empty() {
                    "one point (no uncertain parameter)".to_string()
                } else {
                    parts.join("; ")
                }
            ));
        }
        for v in results {
            preamble.push(format!(
                "property {}: {}",
                v.report.property, v.report.formula
            ));
        }
        written(export::write_atomic_with(p, |w| {
            table.write_csv(&preamble, w)
        }))?;
        files.push(FileDoc {
            flag: "--tube-csv",
            path: p.display().to_string(),
            written: true,
            note: None,
        });
    }
    if let Some(p) = &a.tube_plot {
        let verdicts: Vec<String> = results
            .iter()
            .map(|v| format!("{} {}", v.report.property, v.report.outcome.name()))
            .collect();
        let headline = format!(
            "{}: enclosure of every run of the box ({}); {}",
            model.name,
            table.domain,
            verdicts.join(", ")
        );
        let svg = platoon_reach::plot::tube_svg(model, &table, &samples, &headline)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))?;
        files.push(FileDoc {
            flag: "--tube-plot",
            path: p.display().to_string(),
            written: true,
            note: Some(format!(
                "{} simulated runs drawn on the bands",
                samples.len()
            )),
        });
    }
    Ok(())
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
    let model = load(&a.scenario, &[])?;
    let lib = library(&model, a.properties.as_deref())?;
    let props = properties(&a, &model, &lib)?;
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

    let any = |o: Outcome| results.iter().any(|v| v.report.outcome == o);
    let (outcome, code) = if any(Outcome::Refuted) {
        (Outcome::Refuted, EXIT_VIOLATED)
    } else if any(Outcome::Unknown) {
        (Outcome::Unknown, EXIT_UNKNOWN)
    } else {
        (Outcome::Proved, EXIT_OK)
    };
    let elapsed = t0.elapsed().as_secs_f64();
    match a.format {
        Format::Text => print_stdout(&text_report(&a, &model, &results, &files, elapsed))?,
        Format::Json => {
            let first = &results[0].report;
            let doc = Document {
                scenario: model.name.clone(),
                source: model.source.clone(),
                semantics: model.semantics_line(),
                h: model.h,
                horizon: model.horizon(),
                steps: model.steps,
                domain: first.method.name(),
                max_splits: a.max_splits,
                timeout_s: a.timeout,
                box_: BoxDoc::new(first),
                outcome: outcome.name(),
                exit_code: code,
                results: results.iter().map(|v| result_doc(&a, &model, v)).collect(),
                files,
                elapsed_ms: elapsed * 1e3,
            };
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
