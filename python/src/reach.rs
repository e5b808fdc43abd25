//! `verify`, `threshold` and `paper`: the reach engines, with documents in the
//! shapes of `platoon verify|threshold|paper --format json` (the binary owns
//! those shapes; these mirror them field for field, minus the files written).

use crate::errors::{Failure, Outcome};
use platoon_model::property::{self, Property};
use platoon_model::Model;
use platoon_reach::threshold::{
    default_max, threshold as certify, SearchDirection, ThresholdOptions, ThresholdReport,
};
use platoon_reach::verify::{
    verify as prove, Counterexample, Coverage, DomainKind, Outcome as Verdict, VerifyOptions,
    VerifyReport,
};
use platoon_reach::worst::{worst as bracket, WorstOptions, WorstReport};
use platoon_report::paper::{cell_model, cell_name, cell_threshold, Cell, CELLS};
use platoon_report::properties;
use platoon_report::question::{attack_index, check_eps, check_positive};
use platoon_report::Front;
use platoon_sim::export::{clean_time, vehicle_name};
use platoon_sim::Trace;
use rayon::prelude::*;
use serde_json::{json, Value};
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

fn atom_text(p: &Property, atom: Option<usize>) -> Option<String> {
    atom.and_then(|a| p.atoms().get(a))
        .map(|a| a.text().to_string())
}

fn played(attack: &str, values: &[(f64, f64)]) -> Value {
    let v = || values.iter().map(|p| p.1);
    let n = values.len();
    json!({
        "attack": attack,
        "active_steps": n,
        "from": values.first().map(|p| p.0),
        "to": values.last().map(|p| p.0),
        "min": v().reduce(f64::min),
        "max": v().reduce(f64::max),
        "mean": (n > 0).then(|| v().sum::<f64>() / n as f64),
        "values": values,
    })
}

/// The counterexample as the CLI's `CexDoc`; `replay` is the Python call that replays it.
fn cex_doc(model: &Model, p: &Property, c: &Counterexample) -> Value {
    let replay = c.each_step.is_empty().then(|| {
        let sets: Vec<String> = c.point.iter().map(|(n, v)| format!("{n:?}: {v}")).collect();
        if sets.is_empty() {
            "simulate(scenario)".to_string()
        } else {
            format!("simulate(scenario.with_set({{{}}}))", sets.join(", "))
        }
    });
    json!({
        "point": c.point.iter().map(|(n, x)| json!({"name": n, "value": x})).collect::<Vec<_>>(),
        "each_step": c.each_step.iter().map(|(n, s)| played(n, s)).collect::<Vec<_>>(),
        "step": c.step,
        "time": clean_time(c.time),
        "after_attack": c.after_attack.map(clean_time),
        "vehicles": c.vehicles.map(|(f, r)| json!({"front": vehicle_name(f), "rear": vehicle_name(r)})),
        "involved": c.involved(model, p),
        "atom": c.atom,
        "atom_text": atom_text(p, c.atom),
        "value": c.value,
        "replay": replay,
    })
}

// ---- verify --------------------------------------------------------------

fn range(name: &str, lo: f64, hi: f64) -> Value {
    json!({"name": name, "lo": lo, "hi": hi})
}

/// The CLI's `box`: the parameters' ranges, the each-step attackers, the
/// radar noise and the uncertain starts of what a verdict covers.
fn box_doc(c: &Coverage) -> Value {
    let (parameters, each_step) = (&c.parameters, &c.each_step);
    let (radar_noise, attack_times) = (&c.radar_noise, &c.attack_times);
    json!({
        "degenerate": parameters.is_empty() && each_step.is_empty() && radar_noise.is_empty() && attack_times.is_empty(),
        "parameters": parameters.iter().map(|d| range(&d.name, d.lo, d.hi)).collect::<Vec<_>>(),
        "each_step": each_step.iter().map(|e| json!({"attack": e.attack, "chooses": e.chooses, "lo": e.lo, "hi": e.hi})).collect::<Vec<_>>(),
        "radar_noise": radar_noise.iter().map(|(n, b)| json!({"name": n, "bound": b})).collect::<Vec<_>>(),
        "attack_times": attack_times,
    })
}

fn bound_fields(margin: f64, atom: Option<usize>, time: Option<f64>, p: &Property) -> Value {
    json!({
        "bound": margin.is_finite().then_some(margin),
        "unbounded": !margin.is_finite(),
        "atom": atom,
        "atom_text": atom_text(p, atom),
        "time": time.map(clean_time),
    })
}

fn result_doc(model: &Model, p: &Property, r: &VerifyReport) -> Value {
    let proved = r.outcome == Verdict::Proved;
    let smallest = r
        .undecided
        .iter()
        .filter(|u| u.atom.is_some())
        .min_by(|a, b| a.margin.total_cmp(&b.margin))
        .map(|u| bound_fields(u.margin, u.atom, u.time, p));
    let undecided: Vec<Value> = r
        .undecided
        .iter()
        .map(|u| {
            json!({
                "parameters": u.subbox.dims.iter().map(|d| range(&d.name, d.lo, d.hi)).collect::<Vec<_>>(),
                "attack_starts": u.subbox.starts.iter()
                    .map(|&(j, t)| json!({"attack": model.attacks[j].name, "time": clean_time(t)}))
                    .collect::<Vec<_>>(),
                // False for boxes left when the timeout expired.
                "analysed": u.atom.is_some(),
                "bound": u.margin.is_finite().then_some(u.margin),
                "atom": u.atom,
                "atom_text": atom_text(p, u.atom),
                "time": u.time.map(clean_time),
            })
        })
        .collect();
    json!({
        "property": r.covers.property,
        "formula": r.covers.formula,
        "atoms": p.atoms().iter().map(|x| x.text().to_string()).collect::<Vec<_>>(),
        "outcome": r.outcome.name(),
        "stop": r.stop.name(),
        "reason": r.reason,
        "margin": r.margin.filter(|_| proved),
        "margin_atom": r.margin_at.filter(|_| proved).and_then(|(a, _)| atom_text(p, Some(a))),
        "margin_time": r.margin_at.filter(|_| proved).map(|(_, t)| t),
        "counterexample": r.counterexample.as_ref().map(|c| cex_doc(model, p, c)),
        "smallest_bound": smallest,
        "undecided": undecided,
        "boxes_proved": r.boxes_proved,
        "splits": r.splits,
        "elapsed_ms": r.elapsed_ms,
    })
}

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

/// The verify document and each result's counterexample trace (or None).
pub fn verify(model: &Model, ask: &VerifyAsk) -> Outcome<(Value, Vec<Option<Trace>>)> {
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
    let any = |o: Verdict| reports.iter().any(|r| r.outcome == o);
    let (outcome, code) = if any(Verdict::Refuted) {
        (Verdict::Refuted, 10)
    } else if any(Verdict::Unknown) {
        (Verdict::Unknown, 5)
    } else {
        (Verdict::Proved, 0)
    };
    let first = &reports[0];
    let doc = json!({
        "scenario": model.name,
        "source": model.source,
        "semantics": model.semantics_line(),
        "h": model.h,
        "horizon": model.horizon(),
        "steps": model.steps,
        "domain": first.covers.method.name(),
        "max_splits": ask.max_splits,
        "timeout_s": ask.timeout,
        "box": box_doc(&first.covers),
        "outcome": outcome.name(),
        "exit_code": code,
        "results": props.iter().zip(&reports).map(|(p, r)| result_doc(model, p, r)).collect::<Vec<_>>(),
        // The CLI lists the files it wrote; a Python call writes none.
        "files": [],
        "elapsed_ms": t0.elapsed().as_secs_f64() * 1e3,
    });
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

/// The `threshold --format json` document.
pub fn threshold_doc(r: &ThresholdReport, p: &Property) -> Value {
    json!({
        "scenario": r.scenario,
        "source": r.source,
        "semantics": r.semantics,
        "horizon": r.horizon,
        "attack": r.attack,
        "connection": r.connection,
        "each_step": r.each_step,
        "over": r.over.iter().map(|(n, lo, hi)| range(n, *lo, *hi)).collect::<Vec<_>>(),
        "property": r.property,
        "formula": r.formula,
        "direction": r.direction.name(),
        "from": r.from,
        "eps": r.eps,
        "max": r.max,
        // serde's name (`certified`, `no-violation`, ...), as the CLI's document.
        "outcome": r.outcome,
        "safe": r.safe,
        "unsafe": r.unsafe_,
        "counterexample": r.counterexample.as_ref().map(|c| cex_doc(&c.model, p, c)),
        "method": r.method.name(),
        "reach_passes": r.reach_passes,
        "simulations": r.simulations,
        "reason": r.reason,
        "elapsed_ms": r.elapsed_ms,
    })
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
pub fn paper(semantics: &str, eps: f64) -> Outcome<Value> {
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
    let cells = cells.into_iter().collect::<Outcome<Vec<_>>>()?;
    serde_json::to_value(cells)
        .map_err(|e| Failure::input(format!("cannot write the cells: {e}"), None))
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

/// The `worst --format json` document (minus the files written).
pub fn worst_doc(model: &Model, p: &Property, r: &WorstReport, elapsed_ms: f64) -> Value {
    let c = &r.covers;
    let atom = |i: usize| p.atoms().get(i).map(|x| x.text().to_string());
    json!({
        "scenario": c.scenario,
        "source": c.source,
        "semantics": c.semantics,
        "h": model.h,
        "horizon": c.horizon,
        "steps": c.steps,
        "domain": c.method.name(),
        "method": c.method,
        "box": box_doc(c),
        "property": c.property,
        "formula": c.formula,
        "atoms": p.atoms().iter().map(|x| x.text().to_string()).collect::<Vec<_>>(),
        "stealthy": r.stealthy,
        "outcome": if r.certified { "certified" } else { "unknown" },
        "exit_code": if r.certified { 0 } else { 5 },
        "lower": r.lower.is_finite().then_some(r.lower),
        "no_stealthy_run": r.stealthy && r.lower == f64::INFINITY,
        "lower_atom": r.lower_at.and_then(|(i, _)| atom(i)),
        "lower_time": r.lower_at.map(|(_, t)| clean_time(t)),
        "upper": r.upper,
        "witness": r.witness.as_ref().map(|w| cex_doc(model, p, w)),
        "eps": r.eps,
        "stop": r.stop.name(),
        "reason": r.reason,
        "boxes": r.boxes,
        "splits": r.splits,
        "files": [],
        "elapsed_ms": elapsed_ms,
    })
}
