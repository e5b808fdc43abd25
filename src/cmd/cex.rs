//! Counterexamples as the commands show them: one JSON form for `verify` and
//! `threshold`, the vehicles involved in words, and the replay command.

use crate::cli::ScenarioArgs;
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::verify::Counterexample;
use platoon_sim::export::{clean_time, vehicle_name};
use serde::Serialize;

#[derive(Serialize)]
struct PointValue {
    name: String,
    value: f64,
}

/// What an each-step attacker played in a counterexample.
#[derive(Serialize)]
pub struct Played {
    pub attack: String,
    pub active_steps: usize,
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    /// [time, value] at every active step.
    pub values: Vec<(f64, f64)>,
}

impl Played {
    pub fn new(attack: &str, values: &[(f64, f64)]) -> Self {
        let v = || values.iter().map(|p| p.1);
        let n = values.len();
        Played {
            attack: attack.to_string(),
            active_steps: n,
            from: values.first().map(|p| p.0),
            to: values.last().map(|p| p.0),
            min: v().reduce(f64::min),
            max: v().reduce(f64::max),
            mean: (n > 0).then(|| v().sum::<f64>() / n as f64),
            values: values.to_vec(),
        }
    }
}

#[derive(Serialize)]
struct Pair {
    front: String,
    rear: String,
}

/// A counterexample as every command writes it in JSON.
#[derive(Serialize)]
pub struct CexDoc {
    point: Vec<PointValue>,
    each_step: Vec<Played>,
    step: usize,
    time: f64,
    after_attack: Option<f64>,
    vehicles: Option<Pair>,
    /// "car2 hit car1" for a gap atom.
    pub(crate) involved: Option<String>,
    atom: Option<usize>,
    atom_text: Option<String>,
    /// The violated atom's value at the violation (e.g. the gap, m).
    value: f64,
    /// A `platoon simulate` command that replays it, when no each-step attacker played.
    pub(crate) replay: Option<String>,
}

impl CexDoc {
    pub fn new(model: &Model, p: &Property, c: &Counterexample, scenario: &ScenarioArgs) -> Self {
        CexDoc {
            point: c
                .point
                .iter()
                .map(|(n, x)| PointValue {
                    name: n.clone(),
                    value: *x,
                })
                .collect(),
            each_step: c.each_step.iter().map(|(n, s)| Played::new(n, s)).collect(),
            step: c.step,
            time: clean_time(c.time),
            after_attack: c.after_attack.map(clean_time),
            vehicles: c.vehicles.map(|(f, r)| Pair {
                front: vehicle_name(f),
                rear: vehicle_name(r),
            }),
            involved: c.involved(model, p),
            atom: c.atom,
            atom_text: atom_text(p, c.atom),
            value: c.value,
            replay: replay_command(scenario, c),
        }
    }
}

pub(crate) fn atom_text(p: &Property, atom: Option<usize>) -> Option<String> {
    atom.and_then(|a| p.atoms().get(a))
        .map(|a| a.text().to_string())
}

/// `platoon simulate` with the user's scenario and overrides, the point's values replacing theirs.
pub fn replay_command(a: &ScenarioArgs, c: &Counterexample) -> Option<String> {
    if !c.each_step.is_empty() {
        return None;
    }
    let mut words = vec!["platoon".to_string(), "simulate".into(), quote(&a.scenario)];
    for s in &a.set {
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k.trim());
        if !c.point.iter().any(|(n, _)| n == key) {
            words.push("--set".into());
            words.push(quote(s));
        }
    }
    for (n, v) in &c.point {
        words.push("--set".into());
        words.push(quote(&format!("{n}={v}")));
    }
    Some(words.join(" "))
}

/// Single-quoted for a POSIX shell when needed.
fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
