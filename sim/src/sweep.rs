//! Parameter sweeps: `--vary KEY=START:STOP:STEP` or `KEY=V1,V2,...` axes,
//! their cartesian product, one simulation per point in parallel, and the
//! table of results (text, CSV, JSON).

use crate::batch::{summarize_lanes, LaneRuns, LANES};
use crate::export::{clean_time, Fixed, Shortest, Vehicle};
use crate::metrics::Summary;
use crate::run::SimError;
use platoon_model::{Model, Param, ParamId};
use rayon::prelude::*;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};

/// More runs than this is almost certainly a typo in a step.
pub const MAX_RUNS: usize = 10_000_000;

/// What a varied key looks like, for error messages (the binary names its flag).
pub const VARY_SYNTAX: &str = "expected KEY=START:STOP:STEP (both ends included, STEP > 0) or KEY=V1,V2,..., e.g. attack1.value=0:40:0.5 or attack1.attack_time=10,20,30";

/// A varied key (`KEY=RANGE`) that cannot be used; says which and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{arg}: {message}")]
pub struct VaryError {
    pub arg: String,
    pub message: String,
}

impl VaryError {
    fn new(arg: &str, message: impl Into<String>) -> Self {
        VaryError {
            arg: arg.to_string(),
            message: message.into(),
        }
    }
    pub fn help(&self) -> &'static str {
        VARY_SYNTAX
    }
}

/// One varied scenario key and its values, in sweep order.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<f64>,
}

/// Decimal places written in a number (`0.25` -> 2, `1e-3` -> 3, `5` -> 0).
fn decimals(s: &str) -> i32 {
    let s = s.trim().to_ascii_lowercase();
    let (mant, exp) = match s.split_once('e') {
        Some((m, e)) => (m.to_string(), e.parse::<i32>().unwrap_or(0)),
        None => (s.clone(), 0),
    };
    let frac = mant.split_once('.').map_or(0, |(_, f)| f.len() as i32);
    (frac - exp).clamp(0, 17)
}

/// `start + i * step`, rounded to the decimals the user wrote, so that
/// `0:1:0.1` gives 0.3 and not 0.30000000000000004.
fn grid_value(start: f64, step: f64, i: usize, places: i32) -> f64 {
    let v = start + i as f64 * step;
    let r: f64 = format!("{v:.*}", places as usize).parse().unwrap_or(v);
    // -0.0 prints as "-0" in tables; make it 0.
    r + 0.0
}

fn number(arg: &str, what: &str, s: &str) -> Result<f64, VaryError> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(VaryError::new(arg, format!("{what} `{s}` is not finite"))),
        Err(_) => Err(VaryError::new(
            arg,
            format!("{what} `{}` is not a number", s.trim()),
        )),
    }
}

impl Axis {
    /// Parses `KEY=START:STOP:STEP` or `KEY=V1,V2,...`.
    ///
    /// A range has `floor((STOP - START) / STEP) + 1` values `START + i*STEP`
    /// (computed from the index, not by repeated addition, and rounded to the
    /// decimals written), so STOP is included when STEP divides the range and
    /// no value ever exceeds STOP.
    pub fn parse(arg: &str) -> Result<Axis, VaryError> {
        let Some((key, spec)) = arg.split_once('=') else {
            return Err(VaryError::new(arg, "missing `=`"));
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(VaryError::new(arg, "missing KEY before `=`"));
        }
        let spec = spec.trim();
        if spec.is_empty() {
            return Err(VaryError::new(arg, "no values after `=`"));
        }
        let values = if spec.contains(':') {
            let parts: Vec<&str> = spec.split(':').collect();
            let [a, b, c] = parts[..] else {
                return Err(VaryError::new(
                    arg,
                    format!(
                        "a range has three parts START:STOP:STEP, found {}",
                        parts.len()
                    ),
                ));
            };
            let start = number(arg, "START", a)?;
            let stop = number(arg, "STOP", b)?;
            let step = number(arg, "STEP", c)?;
            if step <= 0.0 {
                return Err(VaryError::new(
                    arg,
                    format!("STEP must be > 0, found {step}"),
                ));
            }
            if stop < start {
                return Err(VaryError::new(
                    arg,
                    format!("STOP ({stop}) is smaller than START ({start})"),
                ));
            }
            let q = (stop - start) / step;
            // The tolerance forgives representation noise such as (0.3 - 0) / 0.1 = 2.9999999999999996.
            let q = (q + 1e-9 * q.max(1.0)).floor();
            if !q.is_finite() || q >= MAX_RUNS as f64 {
                return Err(VaryError::new(
                    arg,
                    format!("{:.0} values: at most {MAX_RUNS} runs are allowed", q + 1.0),
                ));
            }
            let n = q as usize + 1;
            let places = decimals(a).max(decimals(b)).max(decimals(c));
            (0..n).map(|i| grid_value(start, step, i, places)).collect()
        } else {
            spec.split(',')
                .map(|s| number(arg, "value", s))
                .collect::<Result<Vec<f64>, _>>()?
        };
        Ok(Axis {
            key: key.to_string(),
            values,
        })
    }
}

/// The cartesian product of the axes; the last axis varies fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub axes: Vec<Axis>,
    len: usize,
}

impl Grid {
    /// Parses every `--vary` argument and checks the product's size.
    pub fn parse(args: &[String]) -> Result<Grid, VaryError> {
        let axes = args
            .iter()
            .map(|a| Axis::parse(a))
            .collect::<Result<Vec<_>, _>>()?;
        Grid::new(axes, args)
    }

    fn new(axes: Vec<Axis>, args: &[String]) -> Result<Grid, VaryError> {
        let whole = args.join(" ");
        if axes.is_empty() {
            return Err(VaryError::new("", "nothing to vary"));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(VaryError::new(
                    &args[i],
                    format!("`{}` is varied twice", a.key),
                ));
            }
        }
        let len = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_RUNS)
            .ok_or_else(|| {
                VaryError::new(
                    &whole,
                    format!(
                        "the product has {} runs; at most {MAX_RUNS} are allowed",
                        axes.iter()
                            .map(|a| a.values.len().to_string())
                            .collect::<Vec<_>>()
                            .join(" x ")
                    ),
                )
            })?;
        Ok(Grid { axes, len })
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn keys(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.key.clone()).collect()
    }

    /// The values of run `i`, one per axis.
    pub fn point(&self, mut i: usize) -> Vec<f64> {
        let mut p = vec![0.0; self.axes.len()];
        for (d, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len();
            p[d] = a.values[i % n];
            i /= n;
        }
        p
    }

    /// Run `i` as `--set` overrides (`{}` formatting: `14`, not `14.0`, so integer keys work).
    pub fn overrides(&self, i: usize) -> Vec<(String, String)> {
        self.axes
            .iter()
            .zip(self.point(i))
            .map(|(a, v)| (a.key.clone(), format!("{v}")))
            .collect()
    }
}

/// The outcome of one run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// One value per axis.
    pub values: Vec<f64>,
    pub collision: bool,
    pub collision_time: Option<f64>,
    pub after_attack: Option<f64>,
    /// Vehicles of the first collision (0 = leader).
    pub front: Option<usize>,
    pub rear: Option<usize>,
    /// The smallest gap over all pairs and steps, and where.
    pub min_gap: f64,
    pub min_gap_front: usize,
    pub min_gap_rear: usize,
    pub min_gap_time: f64,
    pub broken: Option<bool>,
    pub broken_cars: Vec<usize>,
}

impl SweepRow {
    pub fn new(values: Vec<f64>, s: &Summary) -> Self {
        let worst = s.min_gaps.iter().min_by(|a, b| a.gap.total_cmp(&b.gap));
        SweepRow {
            values,
            collision: s.collision.is_some(),
            collision_time: s.collision.as_ref().map(|c| clean_time(c.time)),
            after_attack: s
                .collision
                .as_ref()
                .and_then(|c| c.after_attack)
                .map(clean_time),
            front: s.collision.as_ref().map(|c| c.front),
            rear: s.collision.as_ref().map(|c| c.rear),
            min_gap: worst.map_or(f64::INFINITY, |g| g.gap),
            min_gap_front: worst.map_or(0, |g| g.front),
            min_gap_rear: worst.map_or(0, |g| g.rear),
            min_gap_time: worst.map_or(0.0, |g| clean_time(g.time)),
            broken: s.broken,
            broken_cars: s.broken_cars.clone(),
        }
    }

    /// "car2 hit car1", or "" without a collision.
    pub fn pair(&self) -> String {
        let mut s = String::new();
        self.write_pair(&mut s);
        s
    }

    fn write_pair(&self, o: &mut String) {
        if let (Some(f), Some(r)) = (self.front, self.rear) {
            Vehicle(r).push_to(o);
            o.push_str(" hit ");
            Vehicle(f).push_to(o);
        }
    }

    /// Appends the row's CSV line: the values, then [`CSV_COLUMNS`]
    /// (pushed, not `write!`: 20 000 rows of a sweep cost as much as a
    /// tenth of its simulation through the formatting machinery).
    fn write_csv(&self, o: &mut String) {
        let mut int = itoa::Buffer::new();
        for &v in &self.values {
            Shortest(v).push_to(o);
            o.push(',');
        }
        o.push_str(yes_no(self.collision));
        for t in [self.collision_time, self.after_attack] {
            o.push(',');
            if let Some(t) = t {
                Shortest(t).push_to(o);
            }
        }
        for v in [self.front, self.rear] {
            o.push(',');
            if let Some(v) = v {
                o.push_str(int.format(v));
            }
        }
        o.push(',');
        self.write_pair(o);
        o.push(',');
        Shortest(self.min_gap).push_to(o);
        for v in [self.min_gap_front, self.min_gap_rear] {
            o.push(',');
            o.push_str(int.format(v));
        }
        o.push(',');
        Shortest(self.min_gap_time).push_to(o);
        o.push(',');
        o.push_str(broken_text(self.broken));
        o.push(',');
        for (n, &c) in self.broken_cars.iter().enumerate() {
            if n > 0 {
                o.push(' ');
            }
            o.push_str(int.format(c));
        }
        o.push('\n');
    }

    /// Appends the row's cells of [`Sweep::table`].
    fn table_cells(&self, c: &mut Cells) {
        for &v in &self.values {
            Shortest(v).push_to(&mut c.text);
            c.end();
        }
        c.text.push_str(yes_no(self.collision));
        c.end();
        for t in [self.collision_time, self.after_attack] {
            if let Some(t) = t {
                Shortest(t).push_to(&mut c.text);
            }
            c.end();
        }
        self.write_pair(&mut c.text);
        c.end();
        c.cell(format_args!("{}", Fixed(self.min_gap, 4)));
        Vehicle(self.min_gap_front).push_to(&mut c.text);
        c.text.push('-');
        Vehicle(self.min_gap_rear).push_to(&mut c.text);
        c.end();
        Shortest(self.min_gap_time).push_to(&mut c.text);
        c.end();
        if self.broken == Some(true) {
            c.text.push_str("yes (");
            for (n, &v) in self.broken_cars.iter().enumerate() {
                if n > 0 {
                    c.text.push(' ');
                }
                Vehicle(v).push_to(&mut c.text);
            }
            c.text.push(')');
        } else {
            c.text.push_str(broken_text(self.broken));
        }
        c.end();
    }
}

/// The cells of some rows of a table, in one string (a `String` per cell
/// costs more than its formatting on a sweep of many rows).
#[derive(Default)]
struct Cells {
    text: String,
    /// Where each cell ends in `text`.
    ends: Vec<usize>,
}

impl Cells {
    /// Ends the cell written into `text` since the last one.
    fn end(&mut self) {
        self.ends.push(self.text.len());
    }

    fn cell(&mut self, v: std::fmt::Arguments<'_>) {
        let _ = self.text.write_fmt(v);
        self.end();
    }

    fn get(&self, n: usize) -> &str {
        let start = if n == 0 { 0 } else { self.ends[n - 1] };
        &self.text[start..self.ends[n]]
    }

    /// The widest cell of each of the `cols` columns, in chars.
    fn widths(&self, cols: usize) -> Vec<usize> {
        let mut w = vec![0; cols];
        for n in 0..self.ends.len() {
            w[n % cols] = w[n % cols].max(width(self.get(n)));
        }
        w
    }

    /// The rows right-aligned to `widths`, two spaces apart, without
    /// trailing spaces, one line each.
    fn lines(&self, widths: &[usize]) -> String {
        let mut o = String::with_capacity(self.text.len() * 2);
        for row in 0..self.ends.len() / widths.len() {
            let start = o.len();
            for (j, w) in widths.iter().enumerate() {
                let cell = self.get(row * widths.len() + j);
                let sep = if j == 0 { 0 } else { 2 };
                let pad = sep + w.saturating_sub(width(cell));
                for _ in 0..pad / SPACES.len() {
                    o.push_str(SPACES);
                }
                o.push_str(&SPACES[..pad % SPACES.len()]);
                o.push_str(cell);
            }
            let line = o[start..].trim_end().len();
            o.truncate(start + line);
            o.push('\n');
        }
        o
    }
}

/// A cell's width on a terminal, in chars (most cells are ASCII: bytes).
fn width(cell: &str) -> usize {
    match cell.is_ascii() {
        true => cell.len(),
        false => cell.chars().count(),
    }
}

const SPACES: &str = "                                ";

/// Rows per task when a large sweep's CSV and table are formatted in parallel.
const ROWS_PER_TASK: usize = 1024;

/// A finished sweep: the keys and one row per run, in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub keys: Vec<String>,
    pub rows: Vec<SweepRow>,
}

/// Runs every point of `grid` in parallel (rayon), in grid order.
///
/// `run` gets the point's `--set` overrides. `tick` is called after each run
/// (for a progress bar). After the first failure the remaining runs are
/// skipped; the failure with the lowest index among those that ran is
/// returned with that index.
pub fn run_grid<E, F, T>(grid: &Grid, run: F, tick: T) -> Result<Sweep, (usize, E)>
where
    E: Send,
    F: Fn(&[(String, String)]) -> Result<Summary, E> + Sync,
    T: Fn() + Sync,
{
    let failed = AtomicBool::new(false);
    let results: Vec<Option<Result<SweepRow, E>>> = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            if failed.load(Ordering::Relaxed) {
                return None;
            }
            let r = run(&grid.overrides(i)).map(|s| SweepRow::new(grid.point(i), &s));
            if r.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            tick();
            Some(r)
        })
        .collect();
    collect_rows(grid, results)
}

/// Like [`run_grid`], with the runs of [`LANES`] consecutive points simulated
/// together ([`summarize_lanes`]: each lane bit for bit its scalar run) when
/// their models differ only in initial states and attack values, as a sweep
/// of attack values does; otherwise one by one. `load` builds a point's model.
pub fn run_grid_batched<E, L, T>(
    grid: &Grid,
    load: L,
    stop_at_collision: bool,
    tick: T,
) -> Result<Sweep, (usize, E)>
where
    E: Send + From<SimError>,
    L: Fn(&[(String, String)]) -> Result<Model, E> + Sync,
    T: Fn() + Sync,
{
    let failed = AtomicBool::new(false);
    let n = grid.len();
    let batches: Vec<Vec<Option<Result<SweepRow, E>>>> = (0..n.div_ceil(LANES))
        .into_par_iter()
        .map(|b| {
            let points = b * LANES..n.min((b + 1) * LANES);
            if failed.load(Ordering::Relaxed) {
                return points.map(|_| None).collect();
            }
            let rows = batch_rows(grid, points, &load, stop_at_collision);
            if rows.iter().any(|r| r.is_err()) {
                failed.store(true, Ordering::Relaxed);
            }
            rows.into_iter()
                .map(|r| {
                    tick();
                    Some(r)
                })
                .collect()
        })
        .collect();
    collect_rows(grid, batches.into_iter().flatten().collect())
}

/// The rows of one batch of points: loaded, then simulated together when all load.
fn batch_rows<E, L>(
    grid: &Grid,
    points: std::ops::Range<usize>,
    load: &L,
    stop_at_collision: bool,
) -> Vec<Result<SweepRow, E>>
where
    E: From<SimError>,
    L: Fn(&[(String, String)]) -> Result<Model, E>,
{
    let models: Vec<Result<Model, E>> = points.clone().map(|i| load(&grid.overrides(i))).collect();
    let summaries: Vec<Result<Summary, E>> = if models.iter().all(|m| m.is_ok()) {
        let ms: Vec<&Model> = models.iter().filter_map(|m| m.as_ref().ok()).collect();
        summarize_lanes(&ms, stop_at_collision)
            .into_iter()
            .map(|s| s.map_err(E::from))
            .collect()
    } else {
        models
            .into_iter()
            .map(|m| m.and_then(|m| Ok(crate::summarize(&m, stop_at_collision)?)))
            .collect()
    };
    points
        .zip(summaries)
        .map(|(i, s)| s.map(|s| SweepRow::new(grid.point(i), &s)))
        .collect()
}

/// The model of each point of a grid: loaded from the scenario with the
/// point's overrides or, when every varied key is an attack's constant value
/// (`attack1.value`), the first point's model with the values set, which
/// skips parsing the scenario again (about as costly as a run). The shortcut
/// is taken only if it gives exactly the loaded model at the grid's first
/// and last points; a value that loading would treat otherwise (none: an
/// attack value is any finite number, and grid values are) still goes through
/// `load`.
pub struct PointModels<L> {
    load: L,
    shortcut: Option<(Model, Vec<ParamId>)>,
}

impl<L, E> PointModels<L>
where
    L: Fn(&[(String, String)]) -> Result<Model, E>,
{
    pub fn new(grid: &Grid, load: L) -> Self {
        let shortcut = Self::shortcut(grid, &load);
        PointModels { load, shortcut }
    }

    /// Whether points skip the scenario's parsing.
    pub fn is_shortcut(&self) -> bool {
        self.shortcut.is_some()
    }

    fn shortcut(grid: &Grid, load: &L) -> Option<(Model, Vec<ParamId>)> {
        if grid.is_empty() {
            return None;
        }
        let base = load(&grid.overrides(0)).ok()?;
        let ids = grid
            .keys()
            .iter()
            .map(|k| {
                (0..base.attacks.len())
                    .map(ParamId::AttackValue)
                    .find(|&id| base.param_name(id) == *k && base.param(id).point().is_some())
            })
            .collect::<Option<Vec<_>>>()?;
        let same = [0, grid.len() - 1].iter().all(|&i| {
            let loaded = load(&grid.overrides(i)).ok();
            loaded.as_ref() == Some(&with_values(&base, &ids, &grid.point(i)))
        });
        same.then_some((base, ids))
    }

    /// The model of the point with these overrides (as [`Grid::overrides`] writes them).
    pub fn model(&self, overrides: &[(String, String)]) -> Result<Model, E> {
        if let Some((base, ids)) = &self.shortcut {
            // `{}` of an f64 parses back to the same f64.
            let values: Option<Vec<f64>> = overrides.iter().map(|(_, v)| v.parse().ok()).collect();
            if let Some(values) = values.filter(|v| v.len() == ids.len()) {
                return Ok(with_values(base, ids, &values));
            }
        }
        (self.load)(overrides)
    }
}

/// Every point of `grid` with the models of `models`, as [`run_grid_batched`]
/// with `models.model` computes it, but without a model per point when the
/// points differ only in attack values ([`PointModels::is_shortcut`]): the
/// batches then share the first point's model ([`LaneRuns`]) and differ in
/// their lanes' values only.
pub fn run_sweep<E, L, T>(
    grid: &Grid,
    models: &PointModels<L>,
    stop_at_collision: bool,
    tick: T,
) -> Result<Sweep, (usize, E)>
where
    E: Send + From<SimError>,
    L: Fn(&[(String, String)]) -> Result<Model, E> + Sync,
    T: Fn() + Sync,
{
    let by_model = || run_grid_batched(grid, |o| models.model(o), stop_at_collision, &tick);
    let Some((base, ids)) = &models.shortcut else {
        return by_model();
    };
    match LaneRuns::new(base, ids.clone(), stop_at_collision) {
        // Tracing the steps costs about what compiling saves on 4 batches.
        Ok(Some(runs)) if grid.len() > 4 * LANES => run_lanes(grid, &runs.compiled(), &tick),
        Ok(Some(runs)) => run_lanes(grid, &runs, &tick),
        Ok(None) => by_model(),
        // Every point has the first point's model but for its values: all fail alike.
        Err(e) => Err((0, e.into())),
    }
}

/// The rows of `grid`'s points run by `runs`, [`LANES`] per task.
fn run_lanes<E, T>(grid: &Grid, runs: &LaneRuns<'_>, tick: &T) -> Result<Sweep, (usize, E)>
where
    E: Send + From<SimError>,
    T: Fn() + Sync,
{
    let failed = AtomicBool::new(false);
    let n = grid.len();
    let batches: Vec<Vec<Option<Result<SweepRow, E>>>> = (0..n.div_ceil(LANES))
        .into_par_iter()
        .map(|b| {
            let points = b * LANES..n.min((b + 1) * LANES);
            if failed.load(Ordering::Relaxed) {
                return points.map(|_| None).collect();
            }
            let values: Vec<Vec<f64>> = points.map(|i| grid.point(i)).collect();
            let refs: Vec<&[f64]> = values.iter().map(Vec::as_slice).collect();
            let summaries = runs.summarize(&refs);
            if summaries.iter().any(|s| s.is_err()) {
                failed.store(true, Ordering::Relaxed);
            }
            values
                .into_iter()
                .zip(summaries)
                .map(|(v, s)| {
                    tick();
                    Some(s.map(|s| SweepRow::new(v, &s)).map_err(E::from))
                })
                .collect()
        })
        .collect();
    collect_rows(grid, batches.into_iter().flatten().collect())
}

fn with_values(base: &Model, ids: &[ParamId], values: &[f64]) -> Model {
    let mut m = base.clone();
    for (&id, &v) in ids.iter().zip(values) {
        m.set_param(id, Param::Point(v));
    }
    m
}

/// The rows in grid order, or the failure with the lowest index among the runs that ran.
fn collect_rows<E>(
    grid: &Grid,
    results: Vec<Option<Result<SweepRow, E>>>,
) -> Result<Sweep, (usize, E)> {
    let mut rows = Vec::with_capacity(results.len());
    let mut first_err = None;
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Some(Ok(row)) => rows.push(row),
            Some(Err(e)) => {
                first_err = Some((i, e));
                break;
            }
            None => {}
        }
    }
    match first_err {
        Some(e) => Err(e),
        None => Ok(Sweep {
            keys: grid.keys(),
            rows,
        }),
    }
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn broken_text(b: Option<bool>) -> &'static str {
    match b {
        Some(true) => "yes",
        Some(false) => "no",
        None => "unknown",
    }
}

/// Columns of the sweep table after the varied keys.
const TABLE_COLUMNS: [&str; 8] = [
    "collision",
    "t (s)",
    "after attack (s)",
    "pair",
    "min gap (m)",
    "between",
    "at t (s)",
    "broken",
];

/// Columns of the sweep CSV after the varied keys.
pub const CSV_COLUMNS: [&str; 12] = [
    "collision",
    "collision_time",
    "after_attack",
    "front",
    "rear",
    "pair",
    "min_gap",
    "min_gap_front",
    "min_gap_rear",
    "min_gap_time",
    "broken",
    "broken_cars",
];

impl Sweep {
    pub fn any_collision(&self) -> bool {
        self.rows.iter().any(|r| r.collision)
    }

    /// One row per run: the keys, then [`CSV_COLUMNS`]; empty cells for "none";
    /// `broken_cars` separated by spaces. Numbers in shortest round-trip form.
    pub fn csv(&self) -> String {
        let mut header: Vec<&str> = self.keys.iter().map(String::as_str).collect();
        header.extend(CSV_COLUMNS);
        let mut o = header.join(",") + "\n";
        let parts: Vec<String> = self
            .rows
            .par_chunks(ROWS_PER_TASK)
            .map(|rows| {
                let mut s = String::with_capacity(rows.len() * 100);
                rows.iter().for_each(|r| r.write_csv(&mut s));
                s
            })
            .collect();
        parts.iter().for_each(|p| o.push_str(p));
        o
    }

    /// An aligned table for the terminal, and a line that counts the collisions.
    pub fn table(&self) -> String {
        let mut header = Cells::default();
        for k in &self.keys {
            header.cell(format_args!("{k}"));
        }
        for h in TABLE_COLUMNS {
            header.cell(format_args!("{h}"));
        }
        let cols = self.keys.len() + TABLE_COLUMNS.len();
        let mut parts: Vec<Cells> = vec![header];
        parts.par_extend(self.rows.par_chunks(ROWS_PER_TASK).map(|rows| {
            let mut c = Cells::default();
            rows.iter().for_each(|r| r.table_cells(&mut c));
            c
        }));
        let widths = parts.par_iter().map(|c| c.widths(cols)).reduce(
            || vec![0; cols],
            |a, b| a.iter().zip(&b).map(|(a, b)| *a.max(b)).collect(),
        );
        let lines: Vec<String> = parts.par_iter().map(|c| c.lines(&widths)).collect();
        let mut o: String = lines.concat();
        let hits = self.rows.iter().filter(|r| r.collision).count();
        let _ = writeln!(o, "{} runs, {} with a collision", self.rows.len(), hits);
        o
    }

    /// The rows as JSON objects (see [`RowJson`]).
    pub fn json_rows(&self) -> Vec<RowJson<'_>> {
        self.rows
            .iter()
            .map(|row| RowJson {
                keys: &self.keys,
                row,
            })
            .collect()
    }
}

/// One run as a flat JSON object: each varied key with its value, then
/// `collision` (bool), `collision_time`, `after_attack`, `front`, `rear`
/// (vehicle numbers, 0 = leader; null without a collision), `pair`
/// ("car2 hit car1" or null), `min_gap`, `min_gap_front`, `min_gap_rear`,
/// `min_gap_time`, `broken` (bool, null when unknown), `broken_cars`.
pub struct RowJson<'a> {
    keys: &'a [String],
    row: &'a SweepRow,
}

impl Serialize for RowJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let r = self.row;
        let mut m = s.serialize_map(Some(self.keys.len() + 12))?;
        for (k, v) in self.keys.iter().zip(&r.values) {
            m.serialize_entry(k, v)?;
        }
        m.serialize_entry("collision", &r.collision)?;
        m.serialize_entry("collision_time", &r.collision_time)?;
        m.serialize_entry("after_attack", &r.after_attack)?;
        m.serialize_entry("front", &r.front)?;
        m.serialize_entry("rear", &r.rear)?;
        m.serialize_entry("pair", &r.collision.then(|| r.pair()))?;
        m.serialize_entry("min_gap", &r.min_gap)?;
        m.serialize_entry("min_gap_front", &r.min_gap_front)?;
        m.serialize_entry("min_gap_rear", &r.min_gap_rear)?;
        m.serialize_entry("min_gap_time", &r.min_gap_time)?;
        m.serialize_entry("broken", &r.broken)?;
        m.serialize_entry("broken_cars", &r.broken_cars)?;
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{Collision, MinGap};

    #[test]
    fn ranges_count_from_the_index() {
        let a = Axis::parse("attack1.value=0:40:0.5").unwrap();
        assert_eq!(a.key, "attack1.value");
        assert_eq!(a.values.len(), 81);
        assert_eq!(a.values[0], 0.0);
        assert_eq!(a.values[29], 14.5);
        assert_eq!(a.values[80], 40.0);
        let a = Axis::parse("x=0:1:0.1").unwrap();
        assert_eq!(a.values.len(), 11);
        assert_eq!(a.values[3], 0.3);
        assert_eq!(a.values[10], 1.0);
        let a = Axis::parse("x=-0.3:0.3:0.1").unwrap();
        assert_eq!(a.values, vec![-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]);
        assert_eq!(a.values[3].to_bits(), 0.0f64.to_bits());
        // STEP not dividing the range: STOP is not exceeded.
        let a = Axis::parse("x=0:10:3").unwrap();
        assert_eq!(a.values, vec![0.0, 3.0, 6.0, 9.0]);
        let a = Axis::parse("x=5:5:1").unwrap();
        assert_eq!(a.values, vec![5.0]);
        let a = Axis::parse("x=0:1e-3:2.5e-4").unwrap();
        assert_eq!(a.values, vec![0.0, 0.00025, 0.0005, 0.00075, 0.001]);
        let a = Axis::parse(" x = 14, -8 ,2.5").unwrap();
        assert_eq!(a.key, "x");
        assert_eq!(a.values, vec![14.0, -8.0, 2.5]);
    }

    #[test]
    fn bad_syntax_is_explained() {
        let msg = |s: &str| Axis::parse(s).unwrap_err().to_string();
        assert_eq!(msg("attack1.value"), "attack1.value: missing `=`");
        assert!(msg("=1,2").contains("missing KEY"));
        assert!(msg("x=").contains("no values"));
        assert!(msg("x=0:1:0").contains("STEP must be > 0"));
        assert!(msg("x=0:1:-1").contains("STEP must be > 0"));
        assert!(msg("x=2:1:0.1").contains("STOP (1) is smaller than START (2)"));
        assert!(msg("x=0:1").contains("three parts"));
        assert!(msg("x=a:1:1").contains("START `a` is not a number"));
        assert!(msg("x=1,two").contains("value `two` is not a number"));
        assert!(msg("x=0:inf:1").contains("not finite"));
        assert!(msg("x=0:1e9:1e-3").contains("at most 10000000 runs"));
        let e = Grid::parse(&["a=0:9999:1".into(), "b=0:9999:1".into()]).unwrap_err();
        assert!(e.message.contains("10000 x 10000"), "{e}");
        let e = Grid::parse(&["a=1,2".into(), "a=3".into()]).unwrap_err();
        assert!(e.message.contains("varied twice"), "{e}");
    }

    #[test]
    fn product_last_axis_fastest() {
        let g = Grid::parse(&["a=1,2".into(), "b=0:20:10".into()]).unwrap();
        assert_eq!(g.len(), 6);
        let pts: Vec<Vec<f64>> = (0..6).map(|i| g.point(i)).collect();
        assert_eq!(
            pts,
            vec![
                vec![1.0, 0.0],
                vec![1.0, 10.0],
                vec![1.0, 20.0],
                vec![2.0, 0.0],
                vec![2.0, 10.0],
                vec![2.0, 20.0]
            ]
        );
        assert_eq!(
            g.overrides(4),
            vec![("a".into(), "2".into()), ("b".into(), "10".into())]
        );
    }

    fn summary(collide_at: Option<f64>, gaps: &[f64]) -> Summary {
        Summary {
            collision: collide_at.map(|t| Collision {
                step: (t * 10.0) as usize,
                time: t,
                front: 1,
                rear: 2,
                gap: -0.1,
                after_attack: Some(t - 10.0),
            }),
            authors_accident: None,
            min_gaps: gaps
                .iter()
                .enumerate()
                .map(|(i, &g)| MinGap {
                    front: i,
                    rear: i + 1,
                    gap: g,
                    time: 1.0 + i as f64,
                })
                .collect(),
            final_spacing: vec![0.0; gaps.len()],
            broken_cars: vec![2],
            broken: Some(true),
            last_step: 1000,
            stopped_at_collision: false,
            diverged: None,
            alarms: vec![],
        }
    }

    #[test]
    fn rows_in_grid_order_and_first_error() {
        let g = Grid::parse(&["v=0:9:1".into()]).unwrap();
        let s = run_grid(
            &g,
            |o: &[(String, String)]| {
                let v: f64 = o[0].1.parse().unwrap();
                Ok::<_, String>(summary((v >= 5.0).then_some(18.4), &[3.0, 2.0 - v, 1.0]))
            },
            || {},
        )
        .unwrap();
        assert_eq!(s.rows.len(), 10);
        assert_eq!(s.rows[7].values, vec![7.0]);
        assert_eq!(s.rows[7].min_gap, -5.0);
        assert_eq!((s.rows[7].min_gap_front, s.rows[7].min_gap_rear), (1, 2));
        assert_eq!(s.rows[0].min_gap, 1.0);
        assert_eq!(s.rows[0].min_gap_rear, 3);
        assert!(s.any_collision());
        assert_eq!(s.rows[5].pair(), "car2 hit car1");
        assert_eq!(s.rows[5].after_attack, Some(8.4));
        let e = run_grid(
            &g,
            |o: &[(String, String)]| {
                if o[0].1 == "3" || o[0].1 == "8" {
                    Err(o[0].1.clone())
                } else {
                    Ok(summary(None, &[1.0]))
                }
            },
            || {},
        )
        .unwrap_err();
        // Either failure may run first (the rest are then skipped); the lowest index that ran is reported.
        assert!(e.0 == 3 || e.0 == 8, "{e:?}");
    }

    /// The table and the CSV as written before they were formatted in
    /// parallel chunks: a `String` per cell, `format!` padding.
    fn by_cells(sweep: &Sweep) -> (String, String) {
        use crate::export::{pair_text, vehicle_name};
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        let mut csv = String::new();
        let mut header: Vec<String> = sweep.keys.clone();
        header.extend(CSV_COLUMNS.iter().map(|s| s.to_string()));
        let _ = writeln!(csv, "{}", header.join(","));
        let mut rows: Vec<Vec<String>> = vec![sweep.keys.clone()];
        rows[0].extend(TABLE_COLUMNS.iter().map(|s| s.to_string()));
        for r in &sweep.rows {
            let mut c: Vec<String> = r.values.iter().map(|v| format!("{v}")).collect();
            let mut t = c.clone();
            c.push(yes_no(r.collision).into());
            c.push(opt(r.collision_time));
            c.push(opt(r.after_attack));
            c.push(r.front.map_or(String::new(), |v| v.to_string()));
            c.push(r.rear.map_or(String::new(), |v| v.to_string()));
            c.push(r.pair());
            c.push(format!("{}", r.min_gap));
            c.push(r.min_gap_front.to_string());
            c.push(r.min_gap_rear.to_string());
            c.push(format!("{}", r.min_gap_time));
            c.push(broken_text(r.broken).into());
            let cars: Vec<String> = r.broken_cars.iter().map(|c| c.to_string()).collect();
            c.push(cars.join(" "));
            let _ = writeln!(csv, "{}", c.join(","));
            t.push(yes_no(r.collision).into());
            t.push(opt(r.collision_time));
            t.push(opt(r.after_attack));
            t.push(r.pair());
            t.push(format!("{:.4}", r.min_gap));
            t.push(pair_text(r.min_gap_front, r.min_gap_rear));
            t.push(format!("{}", r.min_gap_time));
            t.push(match r.broken {
                Some(true) => {
                    let cars: Vec<String> =
                        r.broken_cars.iter().map(|&c| vehicle_name(c)).collect();
                    format!("yes ({})", cars.join(" "))
                }
                b => broken_text(b).into(),
            });
            rows.push(t);
        }
        let widths: Vec<usize> = (0..rows[0].len())
            .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
            .collect();
        let mut table = String::new();
        for r in &rows {
            let line: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            let _ = writeln!(table, "{}", line.join("  ").trim_end());
        }
        let hits = sweep.rows.iter().filter(|r| r.collision).count();
        let _ = writeln!(
            table,
            "{} runs, {} with a collision",
            sweep.rows.len(),
            hits
        );
        (csv, table)
    }

    #[test]
    fn chunked_table_and_csv_are_the_cell_by_cell_ones() {
        // Several chunks whose widest cells differ, two keys (one not ASCII),
        // rows with and without collisions, broken, unbroken and unknown.
        let rows = (0..3 * ROWS_PER_TASK + 17)
            .map(|i| {
                let v = i as f64 * 0.37 - 400.0;
                let hit = (i % 7 == 3).then_some(10.0 + i as f64 * 1e-3);
                let mut s = summary(hit, &[3.0, -v * 1e-3, 1.0 / (1.0 + i as f64)]);
                s.broken = [Some(true), Some(false), None][i % 3];
                s.broken_cars = if i % 3 == 0 {
                    vec![1, i % 4 + 2]
                } else {
                    vec![]
                };
                let wide = if i == 2 * ROWS_PER_TASK + 5 {
                    1e21
                } else {
                    -0.0
                };
                SweepRow::new(vec![v, wide], &s)
            })
            .collect();
        let sweep = Sweep {
            keys: vec!["attack1.value".into(), "düse.x0".into()],
            rows,
        };
        let (csv, table) = by_cells(&sweep);
        assert_eq!(sweep.csv(), csv);
        assert_eq!(sweep.table(), table);
        let empty = Sweep {
            keys: vec!["k".into()],
            rows: vec![],
        };
        assert_eq!((empty.csv(), empty.table()), by_cells(&empty));
    }

    #[test]
    fn csv_table_and_json_agree() {
        let sweep = Sweep {
            keys: vec!["attack1.value".into()],
            rows: vec![
                SweepRow::new(vec![0.0], &summary(None, &[3.0, 2.5])),
                SweepRow::new(vec![2.5], &summary(Some(18.4), &[3.0, -0.25])),
            ],
        };
        let csv = sweep.csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "attack1.value,collision,collision_time,after_attack,front,rear,pair,min_gap,min_gap_front,min_gap_rear,min_gap_time,broken,broken_cars");
        assert_eq!(lines[1], "0,no,,,,,,2.5,1,2,2,yes,2");
        assert_eq!(
            lines[2],
            "2.5,yes,18.4,8.4,1,2,car2 hit car1,-0.25,1,2,2,yes,2"
        );
        let t = sweep.table();
        assert!(t.contains("car2 hit car1"), "{t}");
        assert!(t.ends_with("2 runs, 1 with a collision\n"), "{t}");
        let j = serde_json::to_value(sweep.json_rows()).unwrap();
        assert_eq!(j[1]["attack1.value"], 2.5);
        assert_eq!(j[1]["collision"], true);
        assert_eq!(j[1]["pair"], "car2 hit car1");
        assert_eq!(j[0]["pair"], serde_json::Value::Null);
        assert_eq!(j[0]["min_gap"], 2.5);
    }
}
