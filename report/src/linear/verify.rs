//! `verify --format json` on a linear scenario: verify's document shape, its
//! results with the certified worst value of every atom.

use super::expression;
use crate::verify::FileDoc;
use platoon_model::linear::LinearSystem;
use platoon_model::property::Property;
use platoon_reach::linear::{LinearReport, LinearRun};
use platoon_reach::Outcome;
use serde::Serialize;

/// `verify --format json` on a linear scenario.
#[derive(Serialize)]
pub struct Document {
    pub scenario: String,
    pub source: String,
    pub kind: &'static str,
    pub semantics: String,
    /// `sampled` or `dense`: which instants and inputs the verdicts cover.
    pub time: &'static str,
    pub h: f64,
    pub horizon: f64,
    pub steps: usize,
    pub domain: &'static str,
    pub outcome: &'static str,
    pub exit_code: i32,
    pub results: Vec<ResultDoc>,
    pub files: Vec<FileDoc>,
    pub elapsed_ms: f64,
}

/// One property's verdict.
#[derive(Serialize)]
pub struct ResultDoc {
    pub property: String,
    pub formula: String,
    pub atoms: Vec<String>,
    pub outcome: &'static str,
    pub stop: &'static str,
    pub reason: Option<String>,
    pub margin: Option<f64>,
    pub counterexample: Option<CexDoc>,
    pub worst: Vec<WorstDoc>,
    pub generators: usize,
    pub elapsed_ms: f64,
}

/// The certified minimum of one atom's expression (without its constant) over every run and step.
#[derive(Serialize)]
pub struct WorstDoc {
    pub atom: String,
    pub expression: String,
    /// Rigorous lower bound from the enclosure.
    pub lower: f64,
    /// The value a replayed run reaches.
    pub achieved: f64,
    pub width: f64,
    pub certified_1e3: bool,
    pub time: f64,
}

/// A replayed run that violates the property.
#[derive(Serialize)]
pub struct CexDoc {
    pub time: f64,
    pub atom: String,
    pub robustness: f64,
    pub x0: Vec<f64>,
    /// One per step: the input vector and the mode name.
    pub inputs: Vec<Vec<f64>>,
    pub modes: Vec<String>,
}

/// Each atom's worst value of `r`.
pub fn worst_docs(sys: &LinearSystem, p: &Property, r: &LinearReport) -> Vec<WorstDoc> {
    r.worst
        .iter()
        .map(|w| {
            let a = &p.atoms()[w.atom];
            let (lower, achieved) = (w.lower - a.constant(), w.achieved - a.constant());
            WorstDoc {
                atom: a.text().to_string(),
                expression: expression(sys, a.terms()),
                lower,
                achieved,
                width: achieved - lower,
                certified_1e3: achieved - lower <= 1e-3,
                time: sys.time(w.step),
            }
        })
        .collect()
}

fn cex_doc(sys: &LinearSystem, p: &Property, c: &LinearRun) -> CexDoc {
    CexDoc {
        time: sys.time(c.step),
        atom: p.atoms()[c.atom].text().to_string(),
        robustness: c.robustness,
        x0: c.trace.states[0].clone(),
        inputs: c.trace.inputs.clone(),
        modes: (c.trace.modes.iter())
            .map(|&m| sys.modes[m].name.clone())
            .collect(),
    }
}

/// The verdict `r` of `p`, found in `secs` seconds.
pub fn result_doc(sys: &LinearSystem, p: &Property, r: &LinearReport, secs: f64) -> ResultDoc {
    ResultDoc {
        property: p.name().unwrap_or(p.text()).to_string(),
        formula: p.text().to_string(),
        atoms: p.atoms().iter().map(|a| a.text().to_string()).collect(),
        outcome: r.outcome.name(),
        stop: if r.outcome == Outcome::Unknown {
            "undecided"
        } else {
            "decided"
        },
        reason: r.reason.clone(),
        margin: r.margin,
        counterexample: r.counterexample.as_ref().map(|c| cex_doc(sys, p, c)),
        worst: worst_docs(sys, p, r),
        generators: r.generators,
        elapsed_ms: secs * 1e3,
    }
}

/// The overall verdict: REFUTED if any property is, else UNKNOWN if any is, else PROVED.
pub fn overall(results: &[(Property, LinearReport, f64)]) -> Outcome {
    let any = |o: Outcome| results.iter().any(|r| r.1.outcome == o);
    [Outcome::Refuted, Outcome::Unknown]
        .into_iter()
        .find(|&o| any(o))
        .unwrap_or(Outcome::Proved)
}

/// The document of every (property, report, seconds) of `sys`; `exit_code`
/// is the front end's for `outcome`.
pub fn document(
    sys: &LinearSystem,
    results: &[(Property, LinearReport, f64)],
    files: Vec<FileDoc>,
    (outcome, exit_code): (Outcome, i32),
    elapsed: f64,
) -> Document {
    Document {
        scenario: sys.name.clone(),
        source: sys.source.clone(),
        kind: "linear",
        semantics: sys.semantics_line(),
        time: sys.time.name(),
        h: sys.h,
        horizon: sys.horizon(),
        steps: sys.steps,
        domain: "zonotope",
        outcome: outcome.name(),
        exit_code,
        results: (results.iter())
            .map(|(p, r, s)| result_doc(sys, p, r, *s))
            .collect(),
        files,
        elapsed_ms: elapsed * 1e3,
    }
}
