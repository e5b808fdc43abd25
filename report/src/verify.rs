//! `verify`'s document: the box a verdict covers, one result per property
//! (its verdict, margin, counterexample, undecided sub-boxes), the files
//! written. `worst` shows the same box ([`BoxDoc`]).

use crate::cex::{atom_text, CexDoc};
use platoon_model::choice::Chooses;
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::verify::{Coverage, Outcome, StartRange, Undecided, VerifyReport};
use platoon_sim::export::clean_time;
use serde::Serialize;

/// A parameter's range.
#[derive(Serialize)]
pub struct Range {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
}

impl Range {
    pub fn new(name: &str, lo: f64, hi: f64) -> Self {
        Range {
            name: name.to_string(),
            lo,
            hi,
        }
    }
}

/// An attacker that chooses afresh at every active step.
#[derive(Serialize)]
pub struct EachStepDoc {
    pub attack: String,
    /// `value`, `lag` (seconds) or `jam` (a choice in [0, 1]: above 0.5 jams).
    pub chooses: Chooses,
    pub lo: f64,
    pub hi: f64,
}

/// The box a verdict covers.
#[derive(Serialize)]
pub struct BoxDoc {
    /// No uncertain parameter: one run, verified with the sound enclosure.
    pub degenerate: bool,
    pub parameters: Vec<Range>,
    pub each_step: Vec<EachStepDoc>,
    /// The radar's noise on each channel a car reads: in [-bound, bound], fresh at every step.
    pub radar_noise: Vec<NoiseDoc>,
    /// Each uncertain start, `of` an attack's `attack_time` or a link
    /// beacon's `phase` (reach's `StartRange`, as the Python package gives it).
    pub attack_times: Vec<StartRange>,
}

/// The bound of one noisy radar channel.
#[derive(Serialize)]
pub struct NoiseDoc {
    /// `radar.car2.gap`
    pub name: String,
    pub bound: f64,
}

impl BoxDoc {
    /// The box a verdict covers: the parameters' ranges, the each-step
    /// attackers, the radar noise and the uncertain starts.
    pub fn of(c: &Coverage) -> Self {
        let (parameters, each_step) = (&c.parameters, &c.each_step);
        let (radar_noise, attack_times) = (&c.radar_noise, &c.attack_times);
        BoxDoc {
            degenerate: parameters.is_empty()
                && each_step.is_empty()
                && radar_noise.is_empty()
                && attack_times.is_empty(),
            parameters: parameters
                .iter()
                .map(|d| Range::new(&d.name, d.lo, d.hi))
                .collect(),
            each_step: each_step
                .iter()
                .map(|e| EachStepDoc {
                    attack: e.attack.clone(),
                    chooses: e.chooses,
                    lo: e.lo,
                    hi: e.hi,
                })
                .collect(),
            radar_noise: radar_noise
                .iter()
                .map(|(name, bound)| NoiseDoc {
                    name: name.clone(),
                    bound: *bound,
                })
                .collect(),
            attack_times: attack_times.clone(),
        }
    }
}

/// The smallest bound over the undecided boxes.
#[derive(Serialize)]
pub struct BoundDoc {
    /// Smallest certified lower bound of the robustness over the undecided boxes
    /// (negative: the enclosure reaches the violation); null when unbounded.
    pub bound: Option<f64>,
    /// The enclosure is unbounded there (-inf): it diverged.
    pub unbounded: bool,
    pub atom: Option<usize>,
    pub atom_text: Option<String>,
    pub time: Option<f64>,
}

/// An attack's start chosen in an undecided box.
#[derive(Serialize)]
pub struct StartChoice {
    pub attack: String,
    pub time: f64,
}

/// A sub-box the search left undecided.
#[derive(Serialize)]
pub struct UndecidedDoc {
    pub parameters: Vec<Range>,
    pub attack_starts: Vec<StartChoice>,
    /// False for boxes left when the timeout expired.
    pub analysed: bool,
    /// Certified robustness lower bound; null when unbounded or not analysed.
    pub bound: Option<f64>,
    pub atom: Option<usize>,
    pub atom_text: Option<String>,
    pub time: Option<f64>,
}

impl UndecidedDoc {
    fn new(model: &Model, p: &Property, u: &Undecided) -> Self {
        UndecidedDoc {
            parameters: (u.subbox.dims.iter())
                .map(|d| Range::new(&d.name, d.lo, d.hi))
                .collect(),
            attack_starts: (u.subbox.starts.iter())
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
        }
    }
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
    /// PROVED: the smallest certified lower bound of the robustness over the box.
    pub margin: Option<f64>,
    /// PROVED: where the margin is attained: the atom's text and the time.
    pub margin_atom: Option<String>,
    pub margin_time: Option<f64>,
    pub counterexample: Option<CexDoc>,
    pub smallest_bound: Option<BoundDoc>,
    pub undecided: Vec<UndecidedDoc>,
    pub boxes_proved: usize,
    pub splits: usize,
    pub elapsed_ms: f64,
}

/// The analysed undecided box of smallest bound, if any.
pub fn smallest_bound(r: &VerifyReport) -> Option<&Undecided> {
    r.undecided
        .iter()
        .filter(|u| u.atom.is_some())
        .min_by(|a, b| a.margin.total_cmp(&b.margin))
}

impl ResultDoc {
    /// The verdict `r` of `p`; `counterexample` is its document (the front
    /// end's, for its replay).
    pub fn new(
        model: &Model,
        p: &Property,
        r: &VerifyReport,
        counterexample: Option<CexDoc>,
    ) -> Self {
        let smallest_bound = smallest_bound(r).map(|u| BoundDoc {
            bound: u.margin.is_finite().then_some(u.margin),
            unbounded: !u.margin.is_finite(),
            atom: u.atom,
            atom_text: atom_text(p, u.atom),
            time: u.time.map(clean_time),
        });
        let proved = r.outcome == Outcome::Proved;
        let margin_at = r.margin_at.filter(|_| proved);
        ResultDoc {
            property: r.covers.property.clone(),
            formula: r.covers.formula.clone(),
            atoms: p.atoms().iter().map(|x| x.text().to_string()).collect(),
            outcome: r.outcome.name(),
            stop: r.stop.name(),
            reason: r.reason.clone(),
            margin: r.margin.filter(|_| proved),
            margin_atom: margin_at.and_then(|(a, _)| atom_text(p, Some(a))),
            margin_time: margin_at.map(|(_, t)| t),
            counterexample,
            smallest_bound,
            undecided: (r.undecided.iter())
                .map(|u| UndecidedDoc::new(model, p, u))
                .collect(),
            boxes_proved: r.boxes_proved,
            splits: r.splits,
            elapsed_ms: r.elapsed_ms,
        }
    }
}

/// A file a front end was asked to write, and whether it did.
#[derive(Serialize)]
pub struct FileDoc {
    pub flag: &'static str,
    pub path: String,
    pub written: bool,
    pub note: Option<String>,
}

/// The search's budget, as asked.
pub struct Budget {
    pub max_splits: usize,
    pub timeout_s: Option<f64>,
}

/// `verify --format json`.
#[derive(Serialize)]
pub struct Document {
    pub scenario: String,
    pub source: String,
    pub semantics: String,
    pub h: f64,
    pub horizon: f64,
    pub steps: usize,
    pub domain: &'static str,
    pub max_splits: usize,
    pub timeout_s: Option<f64>,
    #[serde(rename = "box")]
    pub box_: BoxDoc,
    /// Overall: REFUTED if any property is, else UNKNOWN if any is, else PROVED.
    pub outcome: &'static str,
    pub exit_code: i32,
    pub results: Vec<ResultDoc>,
    pub files: Vec<FileDoc>,
    pub elapsed_ms: f64,
}

/// The overall verdict: REFUTED if any property is, else UNKNOWN if any is, else PROVED.
pub fn overall<'a>(reports: impl IntoIterator<Item = &'a VerifyReport>) -> Outcome {
    let outcomes: Vec<Outcome> = reports.into_iter().map(|r| r.outcome).collect();
    [Outcome::Refuted, Outcome::Unknown]
        .into_iter()
        .find(|o| outcomes.contains(o))
        .unwrap_or(Outcome::Proved)
}

impl Document {
    /// The document of `results` on `model`, the box that of the first
    /// report (`covers`); `exit_code` is the front end's for `outcome`.
    pub fn new(
        model: &Model,
        covers: &Coverage,
        budget: Budget,
        (outcome, exit_code): (Outcome, i32),
        results: Vec<ResultDoc>,
        files: Vec<FileDoc>,
        elapsed_ms: f64,
    ) -> Self {
        Document {
            scenario: model.name.clone(),
            source: model.source.clone(),
            semantics: model.semantics_line(),
            h: model.h,
            horizon: model.horizon(),
            steps: model.steps,
            domain: covers.method.name(),
            max_splits: budget.max_splits,
            timeout_s: budget.timeout_s,
            box_: BoxDoc::of(covers),
            outcome: outcome.name(),
            exit_code,
            results,
            files,
            elapsed_ms,
        }
    }
}
