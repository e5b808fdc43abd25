//! A counterexample (or a witness) as every document writes it: the point
//! of the box, what each-step attackers played, where and how the property
//! fails, and how to replay it (the front end's own command or call).

use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::verify::Counterexample;
use platoon_sim::export::{clean_time, vehicle_name};
use serde::Serialize;

/// One parameter's value at the counterexample.
#[derive(Serialize)]
pub struct PointValue {
    pub name: String,
    pub value: f64,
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

/// The two vehicles of a collision, by name.
#[derive(Serialize)]
pub struct Pair {
    pub front: String,
    pub rear: String,
}

/// A counterexample as every command writes it in JSON.
#[derive(Serialize)]
pub struct CexDoc {
    pub point: Vec<PointValue>,
    pub each_step: Vec<Played>,
    pub step: usize,
    pub time: f64,
    pub after_attack: Option<f64>,
    pub vehicles: Option<Pair>,
    /// "car2 hit car1" for a gap atom.
    pub involved: Option<String>,
    pub atom: Option<usize>,
    pub atom_text: Option<String>,
    /// The violated atom's value at the violation (e.g. the gap, m).
    pub value: f64,
    /// How the front end replays it (a `platoon simulate` command, a Python
    /// call), when no each-step attacker played.
    pub replay: Option<String>,
}

impl CexDoc {
    /// The counterexample `c` of `p` on `model`, replayed by `replay`
    /// (the front end's; only it knows its commands).
    pub fn new(model: &Model, p: &Property, c: &Counterexample, replay: Option<String>) -> Self {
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
            replay,
        }
    }
}

/// The text of atom `atom` of `p`, if there is one.
pub fn atom_text(p: &Property, atom: Option<usize>) -> Option<String> {
    atom.and_then(|a| p.atoms().get(a))
        .map(|a| a.text().to_string())
}
