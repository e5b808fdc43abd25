//! Recorded trajectories: one row per step, a column per signal.

use crate::metrics::Metrics;
use crate::run::{run, Observer, SimError};
use platoon_model::{step, Model};
use serde::Serialize;
use std::ops::ControlFlow;

/// Largest trace held in memory (f64 values).
pub const MAX_TRACE_VALUES: usize = 100_000_000;

/// `time`, every output port (`leader.x`, ..., `attack1.output`), `gap.car1..N`, `attack1.active`...
/// A delay's or a replay's history is state but no port: it has no column
/// (its values are the link's input, already a column, at earlier rows).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trace {
    pub columns: Vec<String>,
    /// Row-major values.
    pub values: Vec<f64>,
}

impl Trace {
    pub fn columns_of(m: &Model) -> Vec<String> {
        let mut c = vec!["time".to_string()];
        c.extend((0..m.layout.outputs()).map(|o| m.output_name(o)));
        c.extend((1..=m.cars.len()).map(|i| format!("gap.car{i}")));
        c.extend(m.attacks.iter().map(|a| format!("{}.active", a.name)));
        c
    }

    pub fn rows(&self) -> usize {
        self.values.len() / self.columns.len().max(1)
    }

    pub fn row(&self, r: usize) -> &[f64] {
        let w = self.columns.len();
        &self.values[r * w..(r + 1) * w]
    }

    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of one column, top to bottom.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.column_index(name)?;
        Some((0..self.rows()).map(|r| self.row(r)[c]).collect())
    }
}

/// Records every step into a [`Trace`], and the metrics alongside.
pub struct Recorder {
    pub trace: Trace,
    pub metrics: Metrics,
}

impl Observer for Recorder {
    fn observe(&mut self, m: &Model, k: usize, o: &[f64]) -> ControlFlow<()> {
        let v = &mut self.trace.values;
        v.push(m.time(k));
        v.extend_from_slice(&o[..m.layout.outputs()]);
        for i in 0..m.cars.len() {
            v.push(step::gap(m, o, i));
        }
        for a in &m.attacks {
            let active = a.schedule.as_ref().is_some_and(|s| s.active(k));
            v.push(if active { 1.0 } else { 0.0 });
        }
        self.metrics.observe(m, k, o)
    }
}

/// Runs `m`, recording every step.
pub fn record(
    m: &Model,
    stop_at_collision: bool,
) -> Result<(Trace, crate::metrics::Summary), SimError> {
    let columns = Trace::columns_of(m);
    let rows = m.steps + 1;
    if rows.saturating_mul(columns.len()) > MAX_TRACE_VALUES {
        return Err(SimError::TooLarge {
            rows,
            columns: columns.len(),
            limit: MAX_TRACE_VALUES,
        });
    }
    let mut rec = Recorder {
        trace: Trace {
            values: Vec::with_capacity(rows * columns.len()),
            columns,
        },
        metrics: Metrics::new(m, stop_at_collision),
    };
    run(m, &mut rec)?;
    let summary = rec.metrics.finish(m)?;
    Ok((rec.trace, summary))
}
