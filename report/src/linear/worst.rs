//! `worst --format json` on a linear scenario: per atom of the invariant,
//! the certified minimum of its expression over every run and step and the
//! value a replayed bang-bang run reaches.

use super::expression;
use crate::worst::FileDoc;
use platoon_model::linear::{LinearSystem, Switching, TimeSemantics};
use platoon_model::property::Property;
use platoon_reach::linear::{ExactSearch, LinearReport};
use serde::Serialize;

/// One atom's bracket: its expression (without the atom's constant) is at
/// least `lower` on every run and step, and a replayed run reaches `upper`.
#[derive(Serialize)]
pub struct AtomDoc {
    pub atom: String,
    pub expression: String,
    pub lower: f64,
    pub upper: f64,
    pub width: f64,
    pub certified: bool,
    /// Where the lower bound is attained.
    pub time: f64,
    /// `closed`, `budget` (the search ran out of pairs), or `off`.
    pub search: &'static str,
    pub pairs: usize,
    pub reason: Option<String>,
}

/// `worst --format json` on a linear scenario.
#[derive(Serialize)]
pub struct Document {
    pub scenario: String,
    pub source: String,
    pub kind: &'static str,
    pub semantics: String,
    /// `sampled` or `dense`.
    pub time: &'static str,
    /// Dense time: why the brackets come from the enclosure alone.
    pub note: Option<&'static str>,
    pub h: f64,
    pub horizon: f64,
    pub steps: usize,
    pub property: String,
    pub formula: String,
    /// `certified` when every atom's bracket is within eps, else `unknown`.
    pub outcome: &'static str,
    pub exit_code: i32,
    pub atoms: Vec<AtomDoc>,
    pub eps: f64,
    pub files: Vec<FileDoc>,
    pub elapsed_ms: f64,
}

impl Document {
    /// The brackets `atoms` of `p` on `sys`; `exit_code` is the front end's.
    pub fn new(
        sys: &LinearSystem,
        p: &Property,
        atoms: Vec<AtomDoc>,
        eps: f64,
        exit_code: i32,
        files: Vec<FileDoc>,
        elapsed_ms: f64,
    ) -> Self {
        let certified = atoms.iter().all(|d| d.certified);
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
            outcome: if certified { "certified" } else { "unknown" },
            exit_code,
            atoms,
            eps,
            files,
            elapsed_ms,
        }
    }
}

/// Each atom's bracket of `r`, certified when within `eps`.
pub fn atom_docs(sys: &LinearSystem, p: &Property, r: &LinearReport, eps: f64) -> Vec<AtomDoc> {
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
