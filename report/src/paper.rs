//! The paper's Section 4 study: its 12 cells (speed, acceleration, position
//! attacks; plus and minus; permanent and periodic), the bundled scenario of
//! each, its certified crash threshold, and one row of `paper.json` per cell.

use crate::error::ReportError;
use platoon_model::property::Property;
use platoon_model::{Model, ParamId};
use platoon_reach::threshold::{
    threshold, SearchDirection, ThresholdOptions, ThresholdOutcome, ThresholdReport,
};
use platoon_reach::ReachError;
use platoon_sim::Summary;
use serde::Serialize;

/// The paper's 12 cells: (signal, sign, kind), in the order of its table.
pub const CELLS: [(&str, &str, &str); 12] = [
    ("speed", "plus", "permanent"),
    ("speed", "plus", "periodic"),
    ("speed", "minus", "permanent"),
    ("speed", "minus", "periodic"),
    ("acceleration", "plus", "permanent"),
    ("acceleration", "plus", "periodic"),
    ("acceleration", "minus", "permanent"),
    ("acceleration", "minus", "periodic"),
    ("position", "plus", "permanent"),
    ("position", "plus", "periodic"),
    ("position", "minus", "permanent"),
    ("position", "minus", "periodic"),
];

/// The bundled scenario of a cell: `paper/speed-plus-permanent`.
pub fn cell_name(signal: &str, sign: &str, kind: &str) -> String {
    format!("paper/{signal}-{sign}-{kind}")
}

/// The text of a bundled scenario the study needs.
pub fn bundled_text(name: &str) -> Result<&'static str, ReportError> {
    crate::specs::bundled(name)
        .map(|(_, t)| t)
        .ok_or_else(|| ReportError::MissingBundled(name.to_string()))
}

/// A cell's model on the authors' platoon, on their semantics or the synchronous one.
pub fn cell_model(
    signal: &str,
    sign: &str,
    kind: &str,
    synchronous: bool,
) -> Result<Model, ReportError> {
    let name = cell_name(signal, sign, kind);
    let text = bundled_text(&name)?;
    let sets = match synchronous {
        true => vec![("master".to_string(), "\"synchronous\"".to_string())],
        false => vec![],
    };
    Ok(platoon_model::load(
        &format!("bundled:{name}"),
        text,
        &sets,
    )?)
}

/// The certified threshold of a cell's attack (the first), searched on the
/// side of its sign.
pub fn cell_threshold(
    model: &Model,
    property: &Property,
    sign: &str,
    eps: f64,
) -> Result<ThresholdReport, ReachError> {
    let direction = match sign {
        "minus" => SearchDirection::Down,
        _ => SearchDirection::Up,
    };
    let opts = ThresholdOptions::default()
        .eps(eps)
        .direction(Some(direction));
    threshold(model, property, 0, &opts)
}

/// A threshold bracket: [0, safe] proved, unsafe refuted.
#[derive(Serialize, Clone, Copy)]
pub struct Bracket {
    pub safe: f64,
    #[serde(rename = "unsafe")]
    pub unsafe_: f64,
}

/// One row of paper.json.
#[derive(Serialize)]
pub struct Cell {
    pub signal: &'static str,
    pub sign: &'static str,
    pub kind: &'static str,
    pub probe_value: f64,
    pub collision: bool,
    /// [front, rear] vehicle indices, 0 = leader.
    pub cars: Option<[usize; 2]>,
    pub time_after_attack: Option<f64>,
    pub broken: bool,
    /// Positive magnitudes; null when nothing collides up to the default maximum.
    pub threshold: Option<Bracket>,
    /// CERTIFIED, PROVED (no collision up to the maximum), REFUTED or UNKNOWN.
    pub threshold_outcome: &'static str,
    pub threshold_max: f64,
    pub scenario: String,
    pub semantics: String,
    pub horizon: f64,
    pub attack_time: f64,
    pub connection: String,
}

impl Cell {
    /// The row of a cell `(signal, sign, kind)` named `scenario`: its run at
    /// the probe value (`summary`) and its threshold `t`.
    pub fn new(
        (signal, sign, kind): (&'static str, &'static str, &'static str),
        scenario: String,
        model: &Model,
        summary: &Summary,
        t: ThresholdReport,
    ) -> Self {
        let c = summary.collision.as_ref();
        Cell {
            signal,
            sign,
            kind,
            probe_value: model.param(ParamId::AttackValue(0)).lo(),
            collision: c.is_some(),
            cars: c.map(|c| [c.front, c.rear]),
            time_after_attack: c
                .and_then(|c| c.after_attack)
                .map(|t| (t * 1e9).round() / 1e9),
            broken: summary.broken.unwrap_or(false),
            threshold: bracket(&t),
            threshold_outcome: t.outcome.name(),
            threshold_max: t.max,
            scenario,
            semantics: model.semantics_line(),
            horizon: model.horizon(),
            attack_time: model.attack_start_time(0),
            connection: t.connection,
        }
    }
}

/// The bracket a row shows: the search's, or [0, 0] when the platoon
/// collides without attack; none when nothing collides up to the maximum.
fn bracket(t: &ThresholdReport) -> Option<Bracket> {
    match (t.outcome, t.safe, t.unsafe_) {
        (ThresholdOutcome::Certified | ThresholdOutcome::Unknown, Some(s), Some(u)) => {
            Some(Bracket {
                safe: s,
                unsafe_: u,
            })
        }
        (ThresholdOutcome::ViolatedWithoutAttack, _, _) => Some(Bracket {
            safe: 0.0,
            unsafe_: 0.0,
        }),
        _ => None,
    }
}
