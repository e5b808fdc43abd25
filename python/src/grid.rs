//! Grid cells for `platoon.dse`: one row per point of a chunk, each computed
//! by the same library calls as the CLI's map for that point. A cell that
//! fails is a row with its error, so one bad point never loses a chunk.

use crate::errors::{Failure, Outcome};
use crate::reach::{self, ThresholdAsk, VerifyAsk};
use crate::scenario::Scenario;
use platoon_model::Model;
use platoon_sim::sweep::SweepRow;
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{json, Map, Value};

/// A grid's options (the keyword arguments of `platoon.dse.grid`).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CellOptions {
    attack: Option<String>,
    direction: Option<String>,
    property: Option<String>,
    properties: Option<Vec<String>>,
    eps: Option<f64>,
    max: Option<f64>,
    timeout: Option<f64>,
    domain: Option<String>,
    max_splits: Option<usize>,
    stop_at_collision: Option<bool>,
}

/// The task of every cell of a grid.
pub enum Task {
    Threshold(ThresholdAsk),
    Verify(VerifyAsk),
    Simulate { stop_at_collision: bool },
}

impl Task {
    /// Reads the task name and its options (JSON), refusing unknown ones.
    pub fn parse(task: &str, options: &str) -> Outcome<Task> {
        let o: CellOptions = serde_json::from_str(options)
            .map_err(|e| Failure::input(format!("grid options: {e}"), None))?;
        Ok(match task {
            "threshold" => Task::Threshold(ThresholdAsk {
                attack: o.attack,
                direction: o.direction,
                property: o.property.unwrap_or_else(|| "no-collision".into()),
                eps: o.eps.unwrap_or(1e-3),
                max: o.max,
                timeout: o.timeout,
            }),
            "verify" => Task::Verify(VerifyAsk {
                properties: o.properties.or(o.property.map(|p| vec![p])),
                domain: o.domain.unwrap_or_else(|| "affine".into()),
                max_splits: o.max_splits.unwrap_or(64),
                timeout: o.timeout,
            }),
            "simulate" => Task::Simulate {
                stop_at_collision: o.stop_at_collision.unwrap_or(false),
            },
            t => {
                return Err(Failure::input(
                    format!("task `{t}`: expected `threshold`, `verify` or `simulate`"),
                    None,
                ))
            }
        })
    }

    fn run(&self, model: &Model) -> Outcome<Value> {
        match self {
            Task::Threshold(ask) => {
                let (r, _) = reach::threshold_report(model, ask)?;
                let c = r.counterexample.as_ref();
                Ok(json!({
                    "outcome": r.outcome,
                    "safe": r.safe,
                    "unsafe": r.unsafe_,
                    "time_after_attack": c.and_then(|c| c.after_attack).map(|t| (t * 1e9).round() / 1e9),
                    "front": c.and_then(|c| c.vehicles).map(|v| v.0),
                    "rear": c.and_then(|c| c.vehicles).map(|v| v.1),
                    "method": r.method.name(),
                    "reach_passes": r.reach_passes,
                    "simulations": r.simulations,
                    "elapsed_ms": r.elapsed_ms,
                }))
            }
            Task::Verify(ask) => {
                let (doc, _) = reach::verify(model, ask)?;
                let first = &doc["results"][0];
                Ok(json!({
                    "outcome": doc["outcome"],
                    "property": first["property"],
                    "stop": first["stop"],
                    "margin": first["margin"],
                    "time_after_attack": first["counterexample"]["after_attack"],
                    "boxes_proved": first["boxes_proved"],
                    "splits": first["splits"],
                    "elapsed_ms": doc["elapsed_ms"],
                }))
            }
            Task::Simulate { stop_at_collision } => {
                let s = platoon_sim::summarize(model, *stop_at_collision)?;
                let r = SweepRow::new(Vec::new(), &s);
                Ok(json!({
                    "collision": r.collision,
                    "collision_time": r.collision_time,
                    "after_attack": r.after_attack,
                    "front": r.front,
                    "rear": r.rear,
                    "pair": r.collision.then(|| r.pair()),
                    "min_gap": r.min_gap,
                    "min_gap_front": r.min_gap_front,
                    "min_gap_rear": r.min_gap_rear,
                    "min_gap_time": r.min_gap_time,
                    "broken": r.broken,
                    "broken_cars": r.broken_cars,
                }))
            }
        }
    }
}

/// One cell: its values, the task's fields, and `error`/`error_kind` (null when it ran).
fn cell(scenario: &Scenario, task: &Task, keys: &[String], point: &[f64]) -> Value {
    // `{}` formatting, as the CLI's grids write a point's overrides.
    let extra: Vec<(String, String)> = keys
        .iter()
        .zip(point)
        .map(|(k, v)| (k.clone(), format!("{v}")))
        .collect();
    let result = scenario.with_extra(&extra).and_then(|m| task.run(&m));
    let mut row = Map::new();
    for (k, v) in keys.iter().zip(point) {
        row.insert(k.clone(), json!(v));
    }
    match result {
        Ok(Value::Object(fields)) => {
            row.extend(fields);
            row.insert("error".into(), Value::Null);
            row.insert("error_kind".into(), Value::Null);
        }
        Ok(_) => {}
        Err(e) => {
            row.insert("error".into(), json!(e.text()));
            row.insert("error_kind".into(), json!(e.class()));
        }
    }
    Value::Object(row)
}

/// Every cell of `points`, on `threads` threads (1: in order on this one,
/// which is what a Dask worker process wants).
pub fn cells(
    scenario: &Scenario,
    task: &Task,
    keys: &[String],
    points: &[Vec<f64>],
    threads: usize,
) -> Outcome<String> {
    if points.iter().any(|p| p.len() != keys.len()) {
        return Err(Failure::input(
            format!("every point needs {} values, one per key", keys.len()),
            None,
        ));
    }
    let rows: Vec<Value> = if threads <= 1 {
        points
            .iter()
            .map(|p| cell(scenario, task, keys, p))
            .collect()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Failure::input(format!("threads {threads}: {e}"), None))?;
        pool.install(|| {
            points
                .par_iter()
                .map(|p| cell(scenario, task, keys, p))
                .collect()
        })
    };
    Ok(Value::Array(rows).to_string())
}
