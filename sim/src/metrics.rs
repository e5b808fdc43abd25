//! What users read off a run: collisions, minimum gaps, spacing errors, broken platoons.

use crate::run::{Observer, SimError};
use platoon_model::{step, Model};
use serde::Serialize;
use std::ops::ControlFlow;

/// The first step at which a gap closed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Collision {
    pub step: usize,
    pub time: f64,
    /// Vehicle indices: 0 = leader, i = car i.
    pub front: usize,
    pub rear: usize,
    pub gap: f64,
    /// Time of the colliding step minus the (earliest) attack's `attack_time`,
    /// rounded as [`Model::time`] rounds (8.4, not 8.399999999999999).
    pub after_attack: Option<f64>,
}

/// Where a run that collided then left the range of f64 (a gap of -inf is a
/// collision; the run ends there).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    pub time: f64,
    pub signal: String,
    pub value: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MinGap {
    pub front: usize,
    pub rear: usize,
    pub gap: f64,
    pub time: f64,
}

/// When a detector first raised its alarm (none: it stayed silent over the
/// steps run).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstAlarm {
    pub detector: String,
    pub step: Option<usize>,
    pub time: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub collision: Option<Collision>,
    /// First step where x_prec - x <= 0 (the authors' Accident.py metric, lengths ignored).
    pub authors_accident: Option<Collision>,
    pub min_gaps: Vec<MinGap>,
    /// x_prec - x - (len + d) of every car at the last step run.
    pub final_spacing: Vec<f64>,
    /// Cars whose spacing error stayed outside the tolerance at every step of the
    /// final window (the steps of `platoon-intact`'s window: see `BrokenSpec`).
    pub broken_cars: Vec<usize>,
    /// None when the run stopped before the final window.
    pub broken: Option<bool>,
    pub last_step: usize,
    pub stopped_at_collision: bool,
    /// The run collided and then diverged there: it ends at that step.
    pub diverged: Option<Divergence>,
    /// Every detector's first alarm, in the scenario's order.
    pub alarms: Vec<FirstAlarm>,
}

/// Computes a [`Summary`] while a run goes.
pub struct Metrics {
    stop_at_collision: bool,
    window_start: usize,
    tolerance: f64,
    attack_time: Option<f64>,
    collision: Option<Collision>,
    authors: Option<Collision>,
    min_gaps: Vec<MinGap>,
    /// Step of each minimum gap (its time is computed once, at the end: not in the hot loop).
    min_steps: Vec<usize>,
    outside: Vec<bool>,
    last_spacing: Vec<f64>,
    last_step: usize,
    diverged: Option<SimError>,
    first_alarms: Vec<Option<usize>>,
}

impl Metrics {
    pub fn new(m: &Model, stop_at_collision: bool) -> Self {
        let n = m.cars.len();
        Metrics {
            stop_at_collision,
            // The same first step as `platoon-intact`'s always[T - window, T].
            window_start: m.broken_window_start(),
            tolerance: m.broken.tolerance,
            attack_time: m.first_attack_time(),
            collision: None,
            authors: None,
            min_gaps: (0..n)
                .map(|i| MinGap {
                    front: i,
                    rear: i + 1,
                    gap: f64::INFINITY,
                    time: 0.0,
                })
                .collect(),
            min_steps: vec![0; n],
            outside: vec![true; n],
            last_spacing: vec![0.0; n],
            last_step: 0,
            diverged: None,
            first_alarms: vec![None; m.detectors.len()],
        }
    }

    pub fn finish(mut self, m: &Model) -> Result<Summary, SimError> {
        let diverged = match self.diverged.take() {
            // Without a collision before it, a diverged run has no answer.
            Some(e) if self.collision.is_none() => return Err(e),
            Some(SimError::Diverged {
                time,
                signal,
                value,
            }) => Some(Divergence {
                time,
                signal,
                value,
            }),
            _ => None,
        };
        for (g, &k) in self.min_gaps.iter_mut().zip(&self.min_steps) {
            g.time = m.time(k);
        }
        let reached_window = self.last_step >= m.steps;
        let broken_cars: Vec<usize> = if reached_window {
            (0..self.outside.len())
                .filter(|&i| self.outside[i])
                .map(|i| i + 1)
                .collect()
        } else {
            Vec::new()
        };
        Ok(Summary {
            stopped_at_collision: self.stop_at_collision
                && self.collision.is_some()
                && self.last_step < m.steps,
            collision: self.collision,
            authors_accident: self.authors,
            min_gaps: self.min_gaps,
            final_spacing: self.last_spacing,
            broken: reached_window.then_some(!broken_cars.is_empty()),
            broken_cars,
            last_step: self.last_step,
            diverged,
            alarms: m
                .detectors
                .iter()
                .zip(&self.first_alarms)
                .map(|(d, &k)| FirstAlarm {
                    detector: d.name.clone(),
                    step: k,
                    time: k.map(|k| m.time(k)),
                })
                .collect(),
        })
    }

    fn contact(&self, m: &Model, k: usize, i: usize, gap: f64) -> Collision {
        let time = m.time(k);
        Collision {
            step: k,
            time,
            front: i,
            rear: i + 1,
            gap,
            after_attack: self.attack_time.map(|t| m.round_time(time - t)),
        }
    }
}

impl Observer for Metrics {
    #[inline]
    fn observe(&mut self, m: &Model, k: usize, o: &[f64]) -> ControlFlow<()> {
        self.last_step = k;
        for (d, first) in self.first_alarms.iter_mut().enumerate() {
            if first.is_none() && o[m.layout.alarm(d)] > 0.5 {
                *first = Some(k);
            }
        }
        let in_window = k >= self.window_start;
        let last = k == m.steps;
        for i in 0..m.cars.len() {
            let g = step::gap(m, o, i);
            if !g.is_finite() {
                // A gap of -inf is still a collision (cars ran into each other).
                if g < 0.0 && self.collision.is_none() {
                    self.collision = Some(self.contact(m, k, i, g));
                }
                self.diverged = Some(SimError::Diverged {
                    time: m.time(k),
                    signal: format!("gap.car{}", i + 1),
                    value: g,
                });
                return ControlFlow::Break(());
            }
            let mg = &mut self.min_gaps[i];
            if g < mg.gap {
                mg.gap = g;
                self.min_steps[i] = k;
            }
            if g <= 0.0 && self.collision.is_none() {
                self.collision = Some(self.contact(m, k, i, g));
            }
            if self.authors.is_none() {
                let hw = step::headway(m, o, i);
                if hw <= 0.0 {
                    self.authors = Some(self.contact(m, k, i, hw));
                }
            }
            if in_window || last {
                let e = step::spacing(m, o, i);
                if in_window {
                    self.outside[i] &= e.abs() > self.tolerance;
                }
                self.last_spacing[i] = e;
            }
        }
        if self.stop_at_collision && self.collision.is_some() {
            for i in 0..m.cars.len() {
                self.last_spacing[i] = step::spacing(m, o, i);
            }
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// Runs `m` and summarises it.
pub fn summarize(m: &Model, stop_at_collision: bool) -> Result<Summary, SimError> {
    let mut metrics = Metrics::new(m, stop_at_collision);
    crate::run::run(m, &mut metrics)?;
    metrics.finish(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::property::{resolve, AtomTrace};

    fn model(text: &str) -> Model {
        platoon_model::load("t.toml", text, &[]).unwrap()
    }

    #[test]
    fn after_attack_is_rounded_like_time() {
        let m = model(
            "h = 0.1\nT = 100\n[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10\nvalue = -14\n",
        );
        let metrics = Metrics::new(&m, false);
        // 18.4 - 10 is 8.399999999999999 in binary.
        assert_ne!(m.time(184) - 10.0, 8.4);
        let c = metrics.contact(&m, 184, 1, -0.1);
        assert_eq!(c.time, 18.4);
        assert_eq!(c.after_attack, Some(8.4));
        assert_eq!(
            serde_json::to_value(&c).unwrap()["after_attack"].to_string(),
            "8.4"
        );
        // A collision simulated from a paper cell.
        let m = model(include_str!(
            "../../specs/paper/acceleration-minus-permanent.toml"
        ));
        let s = summarize(&m, false).unwrap();
        let c = s.collision.unwrap();
        assert_eq!((c.step, c.time, c.after_attack), (187, 18.7, Some(8.7)));
    }

    /// The first step of `platoon-intact`'s window: the deciding step of an
    /// `always` violated at every step is the first step of its window.
    fn intact_window_start(m: &Model) -> usize {
        let p = resolve("platoon-intact", m).unwrap();
        let mut trace = AtomTrace::new(&p);
        for _ in 0..=m.steps {
            trace.push_values(&vec![-1.0; p.atoms().len()]);
        }
        let e = p.evaluate(&trace);
        assert!(!e.satisfied);
        e.decided_at
    }

    #[test]
    fn broken_window_is_platoon_intacts_window() {
        // (h, T, window, first step of the window)
        for (h, t, window, start) in [
            (0.1, 100.0, 10.0, 900),
            (0.1, 100.0, 9.7, 903),
            // Off the grid: T - window = 89.95 rounds up to 90 s.
            (0.1, 100.0, 10.05, 900),
            // round(window / h) would give 101 steps, i.e. start at 899 (89.9 s < T - window).
            (0.1, 100.0, 10.06, 900),
            (0.05, 20.0, 5.01, 300),
            (0.3, 30.0, 3.3, 89),
            (0.1, 100.0, 100.0, 0),
            (0.1, 1.0, 0.01, 10),
        ] {
            let m = model(&format!(
                "h = {h}\nT = {t}\n[followers]\ncount = 2\n[broken]\nwindow = {window}\n"
            ));
            let metrics = Metrics::new(&m, false);
            assert_eq!(metrics.window_start, start, "h {h} T {t} window {window}");
            assert_eq!(m.broken_window_start(), start);
            assert_eq!(
                intact_window_start(&m),
                start,
                "h {h} T {t} window {window}"
            );
        }
    }

    struct Outputs(Vec<Vec<f64>>);

    impl Observer for Outputs {
        fn observe(&mut self, _: &Model, _: usize, o: &[f64]) -> ControlFlow<()> {
            self.0.push(o.to_vec());
            ControlFlow::Continue(())
        }
    }

    /// (broken cars, platoon-intact) of `m`, and both recomputed from their definitions.
    fn verdicts(m: &Model) -> ((Vec<usize>, bool), (Vec<usize>, bool)) {
        let s = summarize(m, false).unwrap();
        let mut out = Outputs(Vec::new());
        crate::run::run(m, &mut out).unwrap();
        let p = resolve("platoon-intact", m).unwrap();
        let at = AtomTrace::from_outputs(&p, m, out.0.iter().map(Vec::as_slice));
        let window = m.broken_window_start()..=m.steps;
        let tol = m.broken.tolerance;
        let e = |k: usize, i: usize| step::spacing(m, &out.0[k], i).abs();
        let broken = (0..m.cars.len())
            .filter(|&i| window.clone().all(|k| e(k, i) > tol))
            .map(|i| i + 1)
            .collect();
        let intact = (0..m.cars.len()).all(|i| window.clone().all(|k| e(k, i) <= tol));
        ((s.broken_cars, p.satisfied(&at)), (broken, intact))
    }

    #[test]
    fn broken_and_intact_ask_different_questions() {
        // (spec, tolerance, broken cars, platoon-intact)
        for (spec, tol, broken, intact) in [
            (
                include_str!("../../specs/paper/nominal.toml"),
                1.0,
                vec![],
                true,
            ),
            // Neither: the errors are not all inside ±0.05, nor any outside at every step.
            (
                include_str!("../../specs/paper/nominal.toml"),
                0.05,
                vec![],
                false,
            ),
            (
                include_str!("../../specs/paper/position-minus-periodic.toml"),
                1.0,
                vec![2],
                false,
            ),
            (
                include_str!("../../specs/paper/speed-minus-permanent.toml"),
                1.0,
                vec![1],
                false,
            ),
        ] {
            let mut m = model(spec);
            m.broken.tolerance = tol;
            let (got, by_definition) = verdicts(&m);
            assert_eq!(got, (broken, intact), "{} ±{tol}", m.name);
            assert_eq!(got, by_definition, "{} ±{tol}", m.name);
        }
    }
}
