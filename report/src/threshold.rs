//! `threshold`'s document: the certified bracket [safe, unsafe] of one
//! attack's value (or a tolerance's, a gain's), with its counterexample.

use crate::cex::CexDoc;
use crate::verify::Range;
use platoon_reach::threshold::{ThresholdOutcome, ThresholdReport};
use serde::Serialize;

/// `threshold --format json`: one document per threshold.
#[derive(Serialize)]
pub struct ThresholdDoc<'a> {
    pub scenario: &'a str,
    pub source: &'a str,
    pub semantics: &'a str,
    pub horizon: f64,
    pub attack: &'a str,
    pub connection: &'a str,
    /// The attacker chooses a value afresh at every active step.
    pub each_step: bool,
    /// The other uncertain parameters: the bracket holds for every value of them.
    pub over: Vec<Range>,
    pub property: &'a str,
    pub formula: &'a str,
    pub direction: &'static str,
    /// Where the search starts when not at 0: a gain's scenario value
    /// (`safe`, `unsafe` and `max` are then values of the gain).
    pub from: Option<f64>,
    pub eps: f64,
    pub max: f64,
    /// `certified`, `no-violation`, `violated-without-attack` or `unknown`.
    pub outcome: ThresholdOutcome,
    pub safe: Option<f64>,
    #[serde(rename = "unsafe")]
    pub unsafe_: Option<f64>,
    pub counterexample: Option<CexDoc>,
    pub method: &'static str,
    pub reach_passes: usize,
    pub simulations: usize,
    pub reason: Option<&'a str>,
    pub elapsed_ms: f64,
}

impl<'a> ThresholdDoc<'a> {
    /// The document of `r`; `counterexample` is its document (the front
    /// end's, for its replay).
    pub fn new(r: &'a ThresholdReport, counterexample: Option<CexDoc>) -> Self {
        ThresholdDoc {
            scenario: &r.scenario,
            source: &r.source,
            semantics: &r.semantics,
            horizon: r.horizon,
            attack: &r.attack,
            connection: &r.connection,
            each_step: r.each_step,
            over: (r.over.iter())
                .map(|(name, lo, hi)| Range::new(name, *lo, *hi))
                .collect(),
            property: &r.property,
            formula: &r.formula,
            direction: r.direction.name(),
            from: r.from,
            eps: r.eps,
            max: r.max,
            outcome: r.outcome,
            safe: r.safe,
            unsafe_: r.unsafe_,
            counterexample,
            method: r.method.name(),
            reach_passes: r.reach_passes,
            simulations: r.simulations,
            reason: r.reason.as_deref(),
            elapsed_ms: r.elapsed_ms,
        }
    }
}
