//! Recognising a platoon in a multi-model's results, so that `platoon cosim`
//! reports collisions as `platoon simulate` does, with the simulator's own
//! metrics ([`platoon_sim::Metrics`]) on a model of the same vehicles.
//!
//! A platoon is recognised from the output columns: the leader's and every
//! follower's position, named as our multi-models name them
//! (`{Leader}.leader.x`, `{Car}.car2.x`) or as the authors' do
//! (`{LeadCar}.LeadCar.x`, `{SimpleCar2}.SimpleCar2.x`). Vehicle lengths and
//! target gaps come from the controllers (controller i holds the length of
//! vehicle i - 1 and car i's gap: our `{Cacc}.caccI.len`/`.d`, the authors'
//! `precVehicleLenght`/`targetDistance`), as the multi-model or else the
//! FMU's start value gives them; 4 m and 15 m where neither does.

use super::Column;
use platoon_model::Model;
use platoon_sim::{Metrics, Observer, Summary};

/// Why no collision check can be done.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NotAPlatoon {
    #[error("no leader position column ({{Leader}}.leader.x or {{LeadCar}}.LeadCar.x)")]
    NoLeader,
    #[error("no follower position column ({{Car}}.car1.x or {{SimpleCar1}}.SimpleCar1.x)")]
    NoFollowers,
    #[error("cars {have} have positions but car{missing} has none")]
    Hole { have: String, missing: usize },
    #[error("the platoon's model could not be built: {0}")]
    Model(String),
    #[error("the summary was already taken")]
    Taken,
}

/// The vehicle a position column belongs to: 0 = leader, i = car i.
fn vehicle_of(column: &str) -> Option<usize> {
    let ours = column.split_once("}.").map(|(_, rest)| rest.to_string());
    let name = platoon_sim::maestro::our_column(column).or(ours)?;
    let unit = name.strip_suffix(".x")?;
    if unit == "leader" {
        return Some(0);
    }
    unit.strip_prefix("car")?
        .parse()
        .ok()
        .filter(|&i: &usize| i >= 1)
}

/// Column index of each vehicle's position, leader first.
pub fn positions(columns: &[Column]) -> Result<Vec<usize>, NotAPlatoon> {
    let mut found: Vec<(usize, usize)> = columns
        .iter()
        .enumerate()
        .filter_map(|(c, col)| Some((vehicle_of(&col.name)?, c)))
        .collect();
    found.sort();
    found.dedup_by_key(|f| f.0);
    if found.first().map(|f| f.0) != Some(0) {
        return Err(NotAPlatoon::NoLeader);
    }
    if found.len() < 2 {
        return Err(NotAPlatoon::NoFollowers);
    }
    if let Some(i) = (0..found.len()).find(|&i| found[i].0 != i) {
        let have: Vec<String> = found[1..i].iter().map(|f| f.0.to_string()).collect();
        return Err(NotAPlatoon::Hole {
            have: have.join(", "),
            missing: i,
        });
    }
    Ok(found.into_iter().map(|f| f.1).collect())
}

/// What controller i (1-based) says: (length of vehicle i - 1, car i's gap).
pub type Geometry = Vec<(Option<f64>, Option<f64>)>;

fn scenario_text(h: f64, steps: usize, geometry: &Geometry) -> String {
    let len = |i: usize| geometry.get(i).and_then(|g| g.0).unwrap_or(4.0);
    let mut t = format!(
        "name = \"cosim\"\nh = {h:?}\nT = {:?}\n[leader]\nlength = {:?}\n",
        steps as f64 * h,
        len(0)
    );
    for (i, g) in geometry.iter().enumerate() {
        let d = g.1.unwrap_or(15.0);
        t += &format!(
            "[[car]]\nx0 = {:?}\nv0 = 0.0\nlength = {:?}\ngains = {{ d = {d:?} }}\n",
            -10.0 * (i as f64 + 1.0),
            len(i + 1)
        );
    }
    t
}

/// Watches the rows of a co-simulation for collisions.
pub struct Watch {
    pub model: Model,
    columns: Vec<usize>,
    outputs: Vec<f64>,
    metrics: Metrics,
    attack_time: Option<f64>,
}

impl Watch {
    /// `geometry[i]` for controller i + 1; `attack_time`: the earliest attack start.
    pub fn new(
        columns: &[Column],
        h: f64,
        steps: usize,
        geometry: &Geometry,
        attack_time: Option<f64>,
    ) -> Result<Watch, NotAPlatoon> {
        let cols = positions(columns)?;
        let mut geo = geometry.clone();
        geo.resize(cols.len() - 1, (None, None));
        let text = scenario_text(h, steps, &geo);
        let model = platoon_model::load("cosim", &text, &[])
            .map_err(|e| NotAPlatoon::Model(e.to_string()))?;
        let metrics = Metrics::new(&model, false);
        Ok(Watch {
            outputs: vec![0.0; model.layout.len()],
            model,
            columns: cols,
            metrics,
            attack_time,
        })
    }

    /// Row `k` of the results (values in column order).
    pub fn observe(&mut self, k: usize, row: &[f64]) {
        let l = self.model.layout;
        for (v, &c) in self.columns.iter().enumerate() {
            self.outputs[l.vehicle_x(v)] = row[c];
        }
        let _ = self.metrics.observe(&self.model, k, &self.outputs);
    }

    /// The run's summary: first collision, minimum gaps, spacing errors.
    pub fn finish(self) -> Result<Summary, platoon_sim::SimError> {
        let mut s = self.metrics.finish(&self.model)?;
        let m = &self.model;
        for c in s.collision.iter_mut().chain(s.authors_accident.iter_mut()) {
            c.after_attack = self.attack_time.map(|t| m.round_time(c.time - t));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::fmu::VarKind;

    fn cols(names: &[&str]) -> Vec<Column> {
        names
            .iter()
            .map(|n| Column {
                name: n.to_string(),
                kind: VarKind::Real,
            })
            .collect()
    }

    #[test]
    fn both_namings_are_recognised() {
        let ours = cols(&[
            "{Car}.car1.x",
            "{Car}.car1.v",
            "{Leader}.leader.x",
            "{Car}.car2.x",
        ]);
        assert_eq!(positions(&ours), Ok(vec![2, 0, 3]));
        let theirs = cols(&["{LeadCar}.LeadCar.x", "{SimpleCar1}.SimpleCar1.x"]);
        assert_eq!(positions(&theirs), Ok(vec![0, 1]));
        assert_eq!(
            positions(&cols(&["{SimpleCar1}.SimpleCar1.x"])),
            Err(NotAPlatoon::NoLeader)
        );
        assert_eq!(
            positions(&cols(&["{Leader}.leader.x", "{Car}.car2.x"])),
            Err(NotAPlatoon::Hole {
                have: String::new(),
                missing: 1
            })
        );
    }

    #[test]
    fn a_closing_gap_is_the_simulators_collision() {
        let c = cols(&["{Leader}.leader.x", "{Car}.car1.x"]);
        let geo = vec![(Some(5.0), Some(10.0))];
        let mut w = Watch::new(&c, 0.1, 3, &geo, Some(0.1)).expect("platoon");
        // Leader length 5: gaps 5, 1, 0 (contact), -1.
        for (k, x1) in [0.0, 4.0, 5.0, 6.0].into_iter().enumerate() {
            w.observe(k, &[10.0, x1]);
        }
        let s = w.finish().expect("summary");
        let hit = s.collision.expect("collision");
        assert_eq!((hit.step, hit.front, hit.rear, hit.gap), (2, 0, 1, 0.0));
        assert_eq!(hit.after_attack, Some(0.1));
        assert_eq!(s.min_gaps[0].gap, -1.0);
    }
}
