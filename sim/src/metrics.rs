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
    /// Time of the colliding step minus the (earliest) attack's `attack_time`.
    pub after_attack: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MinGap {
    pub front: usize,
    pub rear: usize,
    pub gap: f64,
    pub time: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub collision: Option<Collision>,
    /// First step where x_prec - x <= 0 (the authors' Accident.py metric, lengths ignored).
    pub authors_accident: Option<Collision>,
    pub min_gaps: Vec<MinGap>,
    /// x_prec - x - (len + d) of every car at the last step run.
    pub final_spacing: Vec<f64>,
    /// Cars whose spacing error stayed outside the tolerance over the final window.
    pub broken_cars: Vec<usize>,
    /// None when the run stopped before the final window.
    pub broken: Option<bool>,
    pub last_step: usize,
    pub stopped_at_collision: bool,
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
    outside: Vec<bool>,
    last_spacing: Vec<f64>,
    last_step: usize,
    diverged: Option<SimError>,
}

impl Metrics {
    pub fn new(m: &Model, stop_at_collision: bool) -> Self {
        let n = m.cars.len();
        let window = (m.broken.window / m.h).round() as usize;
        Metrics {
            stop_at_collision,
            window_start: m.steps.saturating_sub(window),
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
            outside: vec![true; n],
            last_spacing: vec![0.0; n],
            last_step: 0,
            diverged: None,
        }
    }

    pub fn finish(self, m: &Model) -> Result<Summary, SimError> {
        if let Some(e) = self.diverged {
            return Err(e);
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
            after_attack: self.attack_time.map(|t| time - t),
        }
    }
}

impl Observer for Metrics {
    #[inline]
    fn observe(&mut self, m: &Model, k: usize, o: &[f64]) -> ControlFlow<()> {
        self.last_step = k;
        let in_window = k >= self.window_start;
        let last = k == m.steps;
        for i in 0..m.cars.len() {
            let g = step::gap(m, o, i);
            if !g.is_finite() {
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
                mg.time = m.time(k);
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
