//! `worst`'s document: the certified bracket [lower, upper] of an
//! invariant's smallest value over the box (lower proved, upper reached by a
//! replayed witness), on the same box as `verify`'s.

use crate::cex::CexDoc;
use crate::verify::BoxDoc;
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::worst::WorstReport;
use platoon_sim::export::clean_time;
use serde::Serialize;

/// A file `worst` was asked to write (the witness's trace), and whether it did.
#[derive(Serialize)]
pub struct FileDoc {
    pub flag: &'static str,
    pub path: String,
    pub written: bool,
}

/// `worst --format json`.
#[derive(Serialize)]
pub struct Document {
    pub scenario: String,
    pub source: String,
    pub semantics: String,
    pub h: f64,
    pub horizon: f64,
    pub steps: usize,
    pub domain: &'static str,
    /// The method that gave the bracket (the affine rounding refined when bisection could not).
    pub method: platoon_reach::Method,
    #[serde(rename = "box")]
    pub box_: BoxDoc,
    pub property: String,
    pub formula: String,
    pub atoms: Vec<String>,
    pub stealthy: bool,
    /// `certified` when the bracket is within eps, else `unknown` (as threshold's).
    pub outcome: &'static str,
    pub exit_code: i32,
    /// Every run of the set keeps every atom at or above it; null when
    /// unbounded, or when no run is stealthy.
    pub lower: Option<f64>,
    /// Every run of the set raises an alarm (a stealthy question about nothing).
    pub no_stealthy_run: bool,
    pub lower_atom: Option<String>,
    pub lower_time: Option<f64>,
    /// The witness's value: a replayed run reaches it.
    pub upper: Option<f64>,
    pub witness: Option<CexDoc>,
    pub eps: f64,
    pub stop: &'static str,
    /// Why the bracket stays open (the front end may add how to close it).
    pub reason: Option<String>,
    pub boxes: usize,
    pub splits: usize,
    pub files: Vec<FileDoc>,
    pub elapsed_ms: f64,
}

impl Document {
    /// The document of `r` on `model` for `p`; `exit_code` is the front
    /// end's for the outcome, `witness` the witness's document (the front
    /// end's, for its replay).
    pub fn new(
        model: &Model,
        p: &Property,
        r: &WorstReport,
        exit_code: i32,
        witness: Option<CexDoc>,
        files: Vec<FileDoc>,
        elapsed_ms: f64,
    ) -> Document {
        let c = &r.covers;
        let atom = |i: usize| p.atoms().get(i).map(|x| x.text().to_string());
        Document {
            scenario: c.scenario.clone(),
            source: c.source.clone(),
            semantics: c.semantics.clone(),
            h: model.h,
            horizon: c.horizon,
            steps: c.steps,
            domain: c.method.name(),
            method: c.method,
            box_: BoxDoc::of(c),
            property: c.property.clone(),
            formula: c.formula.clone(),
            atoms: p.atoms().iter().map(|x| x.text().to_string()).collect(),
            stealthy: r.stealthy,
            outcome: if r.certified { "certified" } else { "unknown" },
            exit_code,
            lower: r.lower.is_finite().then_some(r.lower),
            no_stealthy_run: r.stealthy && r.lower == f64::INFINITY,
            lower_atom: r.lower_at.and_then(|(i, _)| atom(i)),
            lower_time: r.lower_at.map(|(_, t)| clean_time(t)),
            upper: r.upper,
            witness,
            eps: r.eps,
            stop: r.stop.name(),
            reason: r.reason.clone(),
            boxes: r.boxes,
            splits: r.splits,
            files,
            elapsed_ms,
        }
    }
}
