//! `verify --format json`: the document's shape (one struct per concept).

use super::*;

#[derive(Serialize)]
pub(crate) struct Range {
    pub(crate) name: String,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

#[derive(Serialize)]
pub(crate) struct EachStepDoc {
    pub(crate) attack: String,
    /// `value`, `lag` (seconds) or `jam` (a choice in [0, 1]: above 0.5 jams).
    pub(crate) chooses: Chooses,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

#[derive(Serialize)]
pub(crate) struct BoxDoc {
    /// No uncertain parameter: one run, verified with the sound enclosure.
    pub(crate) degenerate: bool,
    pub(crate) parameters: Vec<Range>,
    pub(crate) each_step: Vec<EachStepDoc>,
    /// The radar's noise on each channel a car reads: in [-bound, bound], fresh at every step.
    pub(crate) radar_noise: Vec<NoiseDoc>,
    /// Each uncertain start, `of` an attack's `attack_time` or a link
    /// beacon's `phase` (reach's `StartRange`, as the Python package gives it).
    pub(crate) attack_times: Vec<StartRange>,
}

#[derive(Serialize)]
pub(crate) struct NoiseDoc {
    /// `radar.car2.gap`
    pub(crate) name: String,
    pub(crate) bound: f64,
}

impl BoxDoc {
    /// The box a verdict covers: the parameters' ranges, the each-step
    /// attackers, the radar noise and the uncertain starts.
    pub(crate) fn of(c: &Coverage) -> Self {
        let (parameters, each_step) = (&c.parameters, &c.each_step);
        let (radar_noise, attack_times) = (&c.radar_noise, &c.attack_times);
        BoxDoc {
            degenerate: parameters.is_empty()
                && each_step.is_empty()
                && radar_noise.is_empty()
                && attack_times.is_empty(),
            parameters: parameters
                .iter()
                .map(|d| Range {
                    name: d.name.clone(),
                    lo: d.lo,
                    hi: d.hi,
                })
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

#[derive(Serialize)]
pub(super) struct BoundDoc {
    /// Smallest certified lower bound of the robustness over the undecided boxes
    /// (negative: the enclosure reaches the violation); null when unbounded.
    pub(super) bound: Option<f64>,
    /// The enclosure is unbounded there (-inf): it diverged.
    pub(super) unbounded: bool,
    pub(super) atom: Option<usize>,
    pub(super) atom_text: Option<String>,
    pub(super) time: Option<f64>,
}

#[derive(Serialize)]
pub(super) struct StartChoice {
    pub(super) attack: String,
    pub(super) time: f64,
}

#[derive(Serialize)]
pub(super) struct UndecidedDoc {
    pub(super) parameters: Vec<Range>,
    pub(super) attack_starts: Vec<StartChoice>,
    /// False for boxes left when the timeout expired.
    pub(super) analysed: bool,
    /// Certified robustness lower bound; null when unbounded or not analysed.
    pub(super) bound: Option<f64>,
    pub(super) atom: Option<usize>,
    pub(super) atom_text: Option<String>,
    pub(super) time: Option<f64>,
}

#[derive(Serialize)]
pub(super) struct ResultDoc {
    pub(super) property: String,
    pub(super) formula: String,
    pub(super) atoms: Vec<String>,
    pub(super) outcome: &'static str,
    pub(super) stop: &'static str,
    pub(super) reason: Option<String>,
    /// PROVED: the smallest certified lower bound of the robustness over the box.
    pub(super) margin: Option<f64>,
    /// PROVED: where the margin is attained: the atom's text and the time.
    pub(super) margin_atom: Option<String>,
    pub(super) margin_time: Option<f64>,
    pub(super) counterexample: Option<CexDoc>,
    pub(super) smallest_bound: Option<BoundDoc>,
    pub(super) undecided: Vec<UndecidedDoc>,
    pub(super) boxes_proved: usize,
    pub(super) splits: usize,
    pub(super) elapsed_ms: f64,
}

#[derive(Serialize)]
pub(super) struct FileDoc {
    pub(super) flag: &'static str,
    pub(super) path: String,
    pub(super) written: bool,
    pub(super) note: Option<String>,
}

#[derive(Serialize)]
pub(super) struct Document {
    pub(super) scenario: String,
    pub(super) source: String,
    pub(super) semantics: String,
    pub(super) h: f64,
    pub(super) horizon: f64,
    pub(super) steps: usize,
    pub(super) domain: &'static str,
    pub(super) max_splits: usize,
    pub(super) timeout_s: Option<f64>,
    #[serde(rename = "box")]
    pub(super) box_: BoxDoc,
    /// Overall: REFUTED if any property is, else UNKNOWN if any is, else PROVED.
    pub(super) outcome: &'static str,
    pub(super) exit_code: i32,
    pub(super) results: Vec<ResultDoc>,
    pub(super) files: Vec<FileDoc>,
    pub(super) elapsed_ms: f64,
}

pub(super) fn result_doc(a: &VerifyArgs, model: &Model, v: &Verified) -> ResultDoc {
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
        property: r.covers.property.clone(),
        formula: r.covers.formula.clone(),
        atoms: p.atoms().iter().map(|x| x.text().to_string()).collect(),
        outcome: r.outcome.name(),
        stop: r.stop.name(),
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
