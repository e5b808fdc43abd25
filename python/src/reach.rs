//! `verify`, `threshold`, `worst` and `paper`: the reach engines, with the
//! documents of `platoon verify|threshold|worst|paper --format json` (built
//! by `platoon_report`, as the binary's; a Python call writes no files, and
//! its counterexamples replay as Python calls).

use crate::errors::{Failure, Outcome};
use platoon_model::property::{self, Property};
use platoon_model::Model;
use platoon_reach::threshold::{
    default_max, threshold as certify, SearchDirection, ThresholdOptions, ThresholdReport,
};
use platoon_reach::verify::{
    verify as prove, Counterexample, DomainKind, Outcome as Verdict, VerifyOptions,
};
use platoon_reach::worst::{worst as bracket, WorstOptions, WorstReport};
use platoon_report::cex::CexDoc;
use platoon_report::paper::{cell_model, cell_name, cell_threshold, Cell, CELLS};
use platoon_report::properties;
use platoon_report::question::{attack_index, check_eps, check_positive};
use platoon_report::threshold::ThresholdDoc;
use platoon_report::verify::{self as verify_doc, Budget, Document, ResultDoc};
use platoon_report::worst::Document as WorstDoc;
use platoon_report::Front;
use platoon_sim::Trace;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// What `verify` is asked (the CLI's flags, as Python arguments).
pub struct VerifyAsk {
    pub properties: Option<Vec<String>>,
    pub domain: String,
    pub max_splits: usize,
    pub timeout: Option<f64>,
    /// Only the attacks no detector notices count (`--stealthy`).
    pub stealthy: bool,
}

/// What `threshold` is asked.
pub struct ThresholdAsk {
    pub attack: Option<String>,
    pub direction: Option<String>,
    pub property: String,
    pub eps: f64,
    pub max: Option<f64>,
    pub timeout: Option<f64>,
    pub stealthy: bool,
    /// Search this detector's tolerance instead of an attack's value.
    pub tolerance: Option<String>,
    /// Search this gain (`car2.controller.kd`) from its value towards `max`.
    pub gain: Option<String>,
}

fn timeout(t: Option<f64>) -> Outcome<Option<Duration>> {
    match t {
        None => Ok(None),
        Some(s) => match Duration::try_from_secs_f64(s) {
            Ok(d) if s > 0.0 => Ok(Some(d)),
            _ => Err(Failure::input(
                format!("timeout {s}: give a positive, finite number of seconds, e.g. 30 or 0.5"),
                None,
            )),
        },
    }
}

// ---- counterexamples -----------------------------------------------------

/// The Python call that replays a counterexample (none when an each-step attacker played).
fn replay_call(c: &Counterexample) -> Option<String> {
    c.each_step.is_empty().then(|| {
        let sets: Vec<String> = c.point.iter().map(|(n, v)| format!("{n:?}: {v}")).collect();
        if sets.is_empty() {
            "simulate(scenario)".to_string()
        } else {
            format!("simulate(scenario.with_set({{{}}}))", sets.join(", "))
        }
    })
}

/// The counterexample's document, its replay the Python call.
fn cex_doc(model: &Model, p: &Property, c: &Counterexample) -> CexDoc {
    CexDoc::new(model, p, c, replay_call(c))
}

/// A document as JSON text.
pub fn to_json(doc: &impl serde::Serialize) -> Outcome<String> {
    serde_json::to_string(doc)
        .map_err(|e| Failure::input(format!("cannot write the report: {e}"), None))
}

// ---- verify --------------------------------------------------------------

/// The properties to verify: those asked, else the scenario's, else `no-collision`.
fn verify_properties(model: &Model, asked: Option<&[String]>) -> Outcome<Vec<Property>> {
    let wanted: Vec<String> = match asked {
        Some(a) if !a.is_empty() => a.to_vec(),
        _ if !model.properties.is_empty() => properties::scenario_names(model),
        _ => vec!["no-collision".to_string()],
    };
    Ok(properties::resolve_all(&wanted, model)?)
}

/// `domain="affine"|"interval"`, as the CLI's `--domain`.
fn domain_kind(d: &str) -> Outcome<DomainKind> {
    match d {
        "affine" => Ok(DomainKind::Affine),
        "interval" => Ok(DomainKind::Interval),
        d => Err(Failure::input(
            format!("domain `{d}`: expected `affine` or `interval`"),
            None,
        )),
    }
}

/// The CLI's exit code of a verdict, as the document states it.
fn exit_code(outcome: Verdict) -> i32 {
    match outcome {
        Verdict::Refuted => 10,
        Verdict::Unknown => 5,
        Verdict::Proved => 0,
    }
}

/// The verify document (JSON) and each result's counterexample trace (or None).
pub fn verify(model: &Model, ask: &VerifyAsk) -> Outcome<(Document, Vec<Option<Trace>>)> {
    let t0 = Instant::now();
    let domain = domain_kind(&ask.domain)?;
    let props = verify_properties(model, ask.properties.as_deref())?;
    let (props, stealthy_model) = stealthy_question(model, props, ask.stealthy)?;
    let model = stealthy_model.as_ref().unwrap_or(model);
    let opts = VerifyOptions::default()
        .domain(domain)
        .max_splits(ask.max_splits)
        .timeout(timeout(ask.timeout)?);
    let mut reports = Vec::with_capacity(props.len());
    for p in &props {
        reports.push(prove(model, p, &opts)?);
    }
    let outcome = verify_doc::overall(&reports);
    let results = (props.iter().zip(&reports))
        .map(|(p, r)| {
            let cex = r.counterexample.as_ref().map(|c| cex_doc(model, p, c));
            ResultDoc::new(model, p, r, cex)
        })
        .collect();
    let budget = Budget {
        max_splits: ask.max_splits,
        timeout_s: ask.timeout,
    };
    let verdict = (outcome, exit_code(outcome));
    let covers = &reports[0].covers;
    // The CLI lists the files it wrote; a Python call writes none.
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    let doc = Document::new(model, covers, budget, verdict, results, vec![], elapsed_ms);
    let traces = reports
        .into_iter()
        .map(|r| r.counterexample.map(|c| c.trace))
        .collect();
    Ok((doc, traces))
}

// ---- threshold -----------------------------------------------------------

fn direction(d: Option<&str>) -> Outcome<Option<SearchDirection>> {
    match d {
        None => Ok(None),
        Some("up") => Ok(Some(SearchDirection::Up)),
        Some("down") => Ok(Some(SearchDirection::Down)),
        Some(d) => Err(Failure::input(
            format!("direction `{d}`: expected `up` or `down`"),
            None,
        )),
    }
}

/// With `stealthy`, the properties over stealthy runs only and the model
/// their analysis runs on (as the CLI's `--stealthy`).
fn stealthy_question(
    model: &Model,
    props: Vec<Property>,
    stealthy: bool,
) -> Outcome<(Vec<Property>, Option<Model>)> {
    if !stealthy {
        return Ok((props, None));
    }
    match property::stealthy_question(&props, model, &model.properties) {
        Some(r) => r.map(|(p, m)| (p, Some(m))).map_err(Failure::Property),
        None => Err(Failure::input(
            format!(
                "stealthy: scenario `{}` has no detector to stay below",
                model.name
            ),
            Some("add a [[detector]] table, or drop stealthy".into()),
        )),
    }
}

/// `tolerance=NAME`: the certified largest tolerance of a detector.
fn tolerance_report(
    model: &Model,
    ask: &ThresholdAsk,
    name: &str,
    opts: &ThresholdOptions,
) -> Outcome<(ThresholdReport, Property)> {
    let d = model.detector_index(name).ok_or_else(|| {
        let names: Vec<&str> = model.detectors.iter().map(|d| d.name.as_str()).collect();
        Failure::input(
            format!("tolerance {name}: the scenario has no such detector"),
            Some(format!("the detectors are: {}", names.join(", "))),
        )
    })?;
    let property = property::resolve(&ask.property, model)?;
    let (mut props, m) = stealthy_question(model, vec![property], ask.stealthy)?;
    let model = m.as_ref().unwrap_or(model);
    let property = props.remove(0);
    let r = platoon_reach::tuning::tolerance_threshold(model, &property, d, opts)?;
    Ok((r, property))
}

/// `gain=NAME`: how far a gain may be from its value towards `max`.
fn gain_report(
    model: &Model,
    ask: &ThresholdAsk,
    name: &str,
    opts: &ThresholdOptions,
) -> Outcome<(ThresholdReport, Property)> {
    let gain = model
        .gain_named(name)
        .map_err(|e| Failure::input(format!("gain {name}: {e}"), None))?;
    let to = ask.max.ok_or_else(|| {
        Failure::input(
            format!("gain {name} needs max: the far end of the gains searched"),
            Some(format!("e.g. threshold(s, gain=\"{name}\", max=0.5)")),
        )
    })?;
    let property = property::resolve(&ask.property, model)?;
    let (mut props, m) = stealthy_question(model, vec![property], ask.stealthy)?;
    let model = m.as_ref().unwrap_or(model);
    let property = props.remove(0);
    let r = platoon_reach::tuning::gain_threshold(model, &property, gain, to, opts)?;
    Ok((r, property))
}

/// One certified threshold and its property.
pub fn threshold_report(model: &Model, ask: &ThresholdAsk) -> Outcome<(ThresholdReport, Property)> {
    if let Some(name) = &ask.gain {
        let opts = ThresholdOptions::default()
            .eps(ask.eps)
            .timeout(timeout(ask.timeout)?);
        return gain_report(model, ask, name, &opts);
    }
    if let Some(m) = ask.max {
        check_positive(Front::Python, "max", m)?;
    }
    let opts = ThresholdOptions::default()
        .eps(ask.eps)
        .max(ask.max)
        .timeout(timeout(ask.timeout)?)
        .direction(direction(ask.direction.as_deref())?);
    if let Some(name) = &ask.tolerance {
        return tolerance_report(model, ask, name, &opts);
    }
    let j = attack_index(Front::Python, model, ask.attack.as_deref())?;
    check_positive(Front::Python, "eps", ask.eps)?;
    let max = ask.max.unwrap_or_else(|| default_max(model, j));
    check_eps(Front::Python, ask.eps, max, true)?;
    let property = properties::resolve(&ask.property, model)?;
    let (mut props, m) = stealthy_question(model, vec![property], ask.stealthy)?;
    let model = m.as_ref().unwrap_or(model);
    let property = props.remove(0);
    // As the CLI: a jam, a delay or a replay has no value, its threshold counts steps.
    let r = if model.attacks[j].shape.valueless() {
        platoon_reach::duration::counted_threshold(model, &property, j, &opts)?
    } else {
        certify(model, &property, j, &opts)?
    };
    Ok((r, property))
}

/// The `threshold --format json` document (JSON).
pub fn threshold_doc(r: &ThresholdReport, p: &Property) -> Outcome<String> {
    let cex = r.counterexample.as_ref().map(|c| cex_doc(&c.model, p, c));
    to_json(&ThresholdDoc::new(r, cex))
}

// ---- paper ---------------------------------------------------------------

/// One row of `paper.json`.
fn paper_cell(
    key: (&'static str, &'static str, &'static str),
    synchronous: bool,
    eps: f64,
) -> Outcome<Cell> {
    let (signal, sign, kind) = key;
    let model = cell_model(signal, sign, kind, synchronous)?;
    let summary = platoon_sim::summarize(&model, false)?;
    let property = property::resolve("no-collision", &model)?;
    let t = cell_threshold(&model, &property, sign, eps)?;
    Ok(Cell::new(
        key,
        cell_name(signal, sign, kind),
        &model,
        &summary,
        t,
    ))
}

/// The 12 cells of the paper's study in parallel: `paper.json`'s rows.
pub fn paper(semantics: &str, eps: f64) -> Outcome<String> {
    let synchronous = match semantics {
        "authors" => false,
        "synchronous" => true,
        s => {
            return Err(Failure::input(
                format!("semantics `{s}`: expected `authors` or `synchronous`"),
                None,
            ))
        }
    };
    let widest = CELLS.iter().try_fold(0.0f64, |w, &(a, b, c)| {
        Ok::<_, Failure>(w.max(default_max(&cell_model(a, b, c, synchronous)?, 0)))
    })?;
    check_positive(Front::Python, "eps", eps)?;
    check_eps(Front::Python, eps, widest, true)?;
    let cells: Vec<Outcome<Cell>> = CELLS
        .par_iter()
        .map(|&c| paper_cell(c, synchronous, eps))
        .collect();
    to_json(&cells.into_iter().collect::<Outcome<Vec<_>>>()?)
}

// ---- worst ---------------------------------------------------------------

/// What `worst` is asked.
pub struct WorstAsk {
    pub property: String,
    pub stealthy: bool,
    pub domain: String,
    pub eps: f64,
    pub max_splits: usize,
    pub timeout: Option<f64>,
}

/// The certified bracket of the worst value and its property.
pub fn worst_report(model: &Model, ask: &WorstAsk) -> Outcome<(WorstReport, Property, Model)> {
    check_positive(Front::Python, "eps", ask.eps)?;
    let property = property::resolve(&ask.property, model)?;
    // As the CLI: the invariant stays as asked; the model assumes stealth,
    // and the search restricts its bracket to the silent runs.
    let (_, m) = stealthy_question(model, vec![property.clone()], ask.stealthy)?;
    let model = m.unwrap_or_else(|| model.clone());
    let opts = WorstOptions::default()
        .method(
            VerifyOptions::default()
                .domain(domain_kind(&ask.domain)?)
                .method,
        )
        .eps(ask.eps)
        .max_splits(ask.max_splits)
        .timeout(timeout(ask.timeout)?);
    let r = bracket(&model, &property, &opts)?;
    Ok((r, property, model))
}

/// The `worst --format json` document (JSON, minus the files written).
pub fn worst_doc(model: &Model, p: &Property, r: &WorstReport, elapsed_ms: f64) -> Outcome<String> {
    let code = if r.certified { 0 } else { 5 };
    let witness = r.witness.as_ref().map(|w| cex_doc(model, p, w));
    to_json(&WorstDoc::new(
        model,
        p,
        r,
        code,
        witness,
        vec![],
        elapsed_ms,
    ))
}
