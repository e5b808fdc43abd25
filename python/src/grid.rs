//! Grid cells for `platoon.dse`: one row per point of a chunk, each computed
//! by the same library calls as the CLI's map for that point. A cell that
//! fails is a row with its error, so one bad point never loses a chunk.

use crate::errors::{Failure, Outcome};
use crate::reach::{self, ThresholdAsk, VerifyAsk};
use crate::scenario::Scenario;
use platoon_model::Model;
use platoon_sim::batch::{summarize_lanes, LANES};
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
    stealthy: Option<bool>,
    tolerance: Option<String>,
    gain: Option<String>,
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
                stealthy: o.stealthy.unwrap_or(false),
                tolerance: o.tolerance,
                gain: o.gain,
            }),
            "verify" => Task::Verify(VerifyAsk {
                properties: o.properties.or(o.property.map(|p| vec![p])),
                domain: o.domain.unwrap_or_else(|| "affine".into()),
                max_splits: o.max_splits.unwrap_or(64),
                timeout: o.timeout,
                stealthy: o.stealthy.unwrap_or(false),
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
                let first = &doc.results[0];
                let cex = first.counterexample.as_ref();
                Ok(json!({
                    "outcome": doc.outcome,
                    "property": first.property,
                    "stop": first.stop,
                    "margin": first.margin,
                    "time_after_attack": cex.and_then(|c| c.after_attack),
                    "boxes_proved": first.boxes_proved,
                    "splits": first.splits,
                    "elapsed_ms": doc.elapsed_ms,
                }))
            }
            Task::Simulate { stop_at_collision } => Ok(simulate_fields(&platoon_sim::summarize(
                model,
                *stop_at_collision,
            )?)),
        }
    }
}

/// A simulate cell's fields: the sweep's columns.
fn simulate_fields(s: &platoon_sim::Summary) -> Value {
    let r = SweepRow::new(Vec::new(), s);
    json!({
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
    })
}

/// A point as overrides, with `{}` formatting as the CLI's grids write them.
fn overrides(keys: &[String], point: &[f64]) -> Vec<(String, String)> {
    keys.iter()
        .zip(point)
        .map(|(k, v)| (k.clone(), format!("{v}")))
        .collect()
}

/// One cell: its values, the task's fields, and `error`/`error_kind` (null when it ran).
fn cell(scenario: &Scenario, task: &Task, keys: &[String], point: &[f64]) -> Value {
    let result = scenario
        .with_extra(&overrides(keys, point))
        .and_then(|m| task.run(&m));
    row(keys, point, result)
}

/// Simulate cells of up to [`LANES`] points, simulated together when all load
/// and share their schedules (each exactly its scalar run).
fn simulate_batch(
    scenario: &Scenario,
    stop_at_collision: bool,
    keys: &[String],
    points: &[Vec<f64>],
) -> Vec<Value> {
    let models: Vec<Outcome<Model>> = points
        .iter()
        .map(|p| scenario.with_extra(&overrides(keys, p)))
        .collect();
    if !models.iter().all(|m| m.is_ok()) {
        return points
            .iter()
            .map(|p| cell(scenario, &Task::Simulate { stop_at_collision }, keys, p))
            .collect();
    }
    let refs: Vec<&Model> = models.iter().filter_map(|m| m.as_ref().ok()).collect();
    summarize_lanes(&refs, stop_at_collision)
        .into_iter()
        .zip(points)
        .map(|(s, p)| {
            row(
                keys,
                p,
                s.map(|s| simulate_fields(&s)).map_err(Failure::from),
            )
        })
        .collect()
}

/// A cell's row from its result.
fn row(keys: &[String], point: &[f64], result: Outcome<Value>) -> Value {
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
    // Simulate cells go LANES at a time (batched); the others one by one.
    let chunk = |c: &[Vec<f64>]| -> Vec<Value> {
        match task {
            Task::Simulate { stop_at_collision } => {
                simulate_batch(scenario, *stop_at_collision, keys, c)
            }
            _ => c.iter().map(|p| cell(scenario, task, keys, p)).collect(),
        }
    };
    let rows: Vec<Value> = if threads <= 1 {
        points.chunks(LANES).flat_map(chunk).collect()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Failure::input(format!("threads {threads}: {e}"), None))?;
        pool.install(|| points.par_chunks(LANES).flat_map_iter(chunk).collect())
    };
    Ok(Value::Array(rows).to_string())
}
