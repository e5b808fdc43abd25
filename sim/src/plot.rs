//! SVG figures with plotters (SVG backend only: text is written as `<text>`
//! elements, so no font library or system font is needed).
//!
//! [`trace_svg`] draws the paper's kind of figure for one run: stacked panels
//! of positions, speeds and gaps (collision marked), and, per attack, the true
//! signal against the altered one. [`sweep_svg`] draws the minimum gap against
//! one varied value (line) or two (heat map).

use crate::export::{clean_time, hit_text, pair_text, vehicle_name};
use crate::metrics::Summary;
use crate::sweep::Sweep;
use crate::trace::Trace;
use platoon_model::Model;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A figure that could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError(e.to_string())
    }
}

/// Points per series at most: SVG files stay small for long runs.
pub const MAX_POINTS: usize = 4000;
/// Vehicles drawn at most in one panel (large platoons get an even subset).
pub const MAX_VEHICLES: usize = 24;

const WIDTH: u32 = 1100;
const PANEL_HEIGHT: u32 = 300;
const HEADER: u32 = 56;
/// Heat maps with more cells than this get no per-cell collision marks.
const MAX_MARKED_CELLS: usize = 2500;
const FONT: &str = "sans-serif";

/// Tableau-like colours, distinguishable when printed.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const COLLISION: RGBColor = RGBColor(200, 0, 0);
const ATTACK: RGBColor = RGBColor(110, 110, 110);

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// At most `max` points of `(t, y)`, keeping each bucket's minimum and maximum
/// (in time order) so that dips such as a closing gap survive.
pub fn decimate(t: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= max.max(4) {
        return (0..n).map(|i| (t[i], y[i])).collect();
    }
    let buckets = (max / 2).max(2);
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut start = 0;
    while start < n {
        let end = (start + size).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
        start = end;
    }
    if out.last().map(|p| p.0) != Some(t[n - 1]) {
        out.push((t[n - 1], y[n - 1]));
    }
    out
}

/// Which of `n` vehicles to draw: all when few, else an even subset with the first
/// and last and every vehicle in `must` (the colliding and the closest ones).
pub fn shown_vehicles(n: usize, must: &[usize], max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let k = max.max(2);
    let mut v: Vec<usize> = (0..k).map(|i| i * (n - 1) / (k - 1)).collect();
    v.extend(must.iter().copied().filter(|&m| m < n));
    v.sort_unstable();
    v.dedup();
    v
}

/// The y range of some series, padded, never empty.
fn y_range<'a>(series: impl Iterator<Item = &'a [(f64, f64)]>, include: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(_, y) in s {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    for &y in include {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        (hi - lo) * 0.05
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

struct Line {
    label: Option<String>,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

/// A vertical marker line across a panel.
struct VLine {
    t: f64,
    color: RGBColor,
    label: Option<String>,
}

struct Panel {
    title: String,
    y_desc: String,
    lines: Vec<Line>,
    /// Time intervals shaded (an attack's active steps).
    shade: Vec<(f64, f64)>,
    vlines: Vec<VLine>,
    zero_line: bool,
    /// A cross at a point (the collision in the gap panel).
    cross: Option<(f64, f64)>,
}

/// A title and a grey subtitle, left-aligned above the rest of the figure.
fn header<'a>(
    root: &DrawingArea<SVGBackend<'a>, Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<SVGBackend<'a>, Shift>, PlotError> {
    let (top, body) = root.split_vertically(HEADER);
    top.draw(&Text::new(
        title.to_string(),
        (12, 8),
        (FONT, 25).into_font().color(&BLACK),
    ))?;
    top.draw(&Text::new(
        subtitle.to_string(),
        (12, 34),
        (FONT, 16).into_font().color(&BLACK.mix(0.7)),
    ))?;
    Ok(body)
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    x: (f64, f64),
    p: &Panel,
) -> Result<(), PlotError> {
    let include: Vec<f64> = p
        .zero_line
        .then_some(0.0)
        .into_iter()
        .chain(p.cross.map(|c| c.1))
        .collect();
    let (y0, y1) = y_range(p.lines.iter().map(|l| l.points.as_slice()), &include);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 21))
        .margin(8)
        .margin_right(16)
        .x_label_area_size(40)
        .y_label_area_size(72)
        .build_cartesian_2d(x.0..x.1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(p.y_desc.as_str())
        .max_light_lines(3)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()?;
    chart.draw_series(
        p.shade
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], COLLISION.mix(0.07).filled())),
    )?;
    if p.zero_line {
        chart.draw_series(LineSeries::new(
            [(x.0, 0.0), (x.1, 0.0)],
            BLACK.stroke_width(1),
        ))?;
    }
    let mut labelled = false;
    for l in &p.lines {
        let c = l.color;
        let s = chart.draw_series(LineSeries::new(
            l.points.iter().copied(),
            c.stroke_width(l.width),
        ))?;
        if let Some(label) = &l.label {
            labelled = true;
            s.label(format!("{label}  ")).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
            });
        }
    }
    for v in &p.vlines {
        let c = v.color;
        let s = chart.draw_series(DashedLineSeries::new(
            [(v.t, y0), (v.t, y1)],
            6,
            4,
            c.stroke_width(2),
        ))?;
        if let Some(label) = &v.label {
            labelled = true;
            s.label(format!("{label}  ")).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
            });
        }
    }
    if let Some(pt) = p.cross {
        chart.draw_series(std::iter::once(Cross::new(
            pt,
            7,
            COLLISION.stroke_width(3),
        )))?;
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .draw()?;
    }
    Ok(())
}

/// Time intervals where an `.active` column is 1 (each step counts as [t_k, t_k+1]).
fn active_intervals(t: &[f64], active: &[f64], h: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (k, &a) in active.iter().enumerate() {
        if a != 0.0 {
            let (s, e) = (t[k], t[k] + h);
            match out.last_mut() {
                Some(last) if (last.1 - s).abs() < h * 1e-6 => last.1 = e,
                _ => out.push((s, e)),
            }
        }
    }
    out
}

/// The unit of a signal from its port name.
fn unit_of(signal: &str) -> &'static str {
    match signal.rsplit('.').next() {
        Some("x") => "position (m)",
        Some("v") => "speed (m/s)",
        Some("a" | "accdes" | "accel") => "acceleration (m/s²)",
        _ => "value",
    }
}

fn column(trace: &Trace, name: &str) -> Result<Vec<f64>, PlotError> {
    trace
        .column(name)
        .ok_or_else(|| PlotError(format!("the trace has no column `{name}`")))
}

/// The vehicles a run's figure draws, and how it says so.
struct Shown {
    vehicles: Vec<usize>,
    /// " (k of n vehicles shown)" when not all are, else empty.
    subset: String,
    /// Whether lines get a legend entry (few vehicles).
    legend: bool,
}

impl Shown {
    /// All vehicles when few, else an even subset with the colliding and the closest ones.
    fn of(model: &Model, summary: &Summary) -> Shown {
        let n = model.cars.len();
        let mut must: Vec<usize> = Vec::new();
        if let Some(c) = &summary.collision {
            must.extend([c.front, c.rear]);
        }
        if let Some(g) = summary
            .min_gaps
            .iter()
            .min_by(|a, b| a.gap.total_cmp(&b.gap))
        {
            must.extend([g.front, g.rear]);
        }
        let vehicles = shown_vehicles(n + 1, &must, MAX_VEHICLES);
        let subset = if vehicles.len() < n + 1 {
            format!(" ({} of {} vehicles shown)", vehicles.len(), n + 1)
        } else {
            String::new()
        };
        let legend = vehicles.len() <= 12;
        Shown {
            vehicles,
            subset,
            legend,
        }
    }
}

/// Markers shared by all panels: the attack's start and the collision.
fn markers(model: &Model, summary: &Summary, t: &[f64]) -> Vec<VLine> {
    let mut vlines = Vec::new();
    let starts: Vec<f64> = model
        .attacks
        .iter()
        .filter_map(|a| a.schedule.as_ref()?.first_active())
        .filter(|&k| k < t.len())
        .map(|k| t[k])
        .collect();
    if let Some(&s) = starts.iter().min_by(|a, b| a.total_cmp(b)) {
        vlines.push(VLine {
            t: s,
            color: ATTACK,
            label: Some(format!("attack active from t = {} s", clean_time(s))),
        });
    }
    if let Some(c) = &summary.collision {
        vlines.push(VLine {
            t: c.time,
            color: COLLISION,
            label: Some(format!(
                "collision t = {} s: {}",
                clean_time(c.time),
                hit_text(c)
            )),
        });
    }
    vlines
}

/// The same markers without legend entries (only the gap panel labels them).
fn unlabelled(v: &[VLine]) -> Vec<VLine> {
    v.iter()
        .map(|l| VLine {
            t: l.t,
            color: l.color,
            label: None,
        })
        .collect()
}

/// One line per shown vehicle of the trace column `col(v)` of vehicle `v`.
fn vehicle_lines(
    trace: &Trace,
    t: &[f64],
    shown: &Shown,
    col: &dyn Fn(usize) -> usize,
) -> Vec<Line> {
    shown
        .vehicles
        .iter()
        .map(|&v| {
            let c = 1 + col(v);
            let y: Vec<f64> = (0..trace.rows()).map(|r| trace.row(r)[c]).collect();
            Line {
                label: shown.legend.then(|| vehicle_name(v)),
                color: color(v),
                width: if v == 0 { 2 } else { 1 },
                points: decimate(t, &y, MAX_POINTS),
            }
        })
        .collect()
}

/// The positions and speeds panels.
fn vehicle_panels(
    trace: &Trace,
    t: &[f64],
    shown: &Shown,
    model: &Model,
    vlines: &[VLine],
) -> Vec<Panel> {
    let l = model.layout;
    let subset = &shown.subset;
    vec![
        Panel {
            title: format!("Positions of the vehicles (front bumper){subset}"),
            y_desc: "position x (m)".into(),
            lines: vehicle_lines(trace, t, shown, &|v| l.vehicle_x(v)),
            shade: Vec::new(),
            vlines: unlabelled(vlines),
            zero_line: false,
            cross: None,
        },
        Panel {
            title: format!("Speeds{subset}"),
            y_desc: "speed v (m/s)".into(),
            lines: vehicle_lines(trace, t, shown, &|v| l.vehicle_v(v)),
            shade: Vec::new(),
            vlines: unlabelled(vlines),
            zero_line: false,
            cross: None,
        },
    ]
}

/// The gaps panel, with the collision's markers, labelled, and its cross.
fn gap_panel(
    trace: &Trace,
    t: &[f64],
    shown: &Shown,
    summary: &Summary,
    vlines: Vec<VLine>,
) -> Result<Panel, PlotError> {
    let gap_lines = shown
        .vehicles
        .iter()
        .filter(|&&v| v >= 1)
        .map(|&v| {
            let y = column(trace, &format!("gap.car{v}"))?;
            Ok(Line {
                label: shown.legend.then(|| pair_text(v - 1, v)),
                color: color(v),
                width: 1,
                points: decimate(t, &y, MAX_POINTS),
            })
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    let gap_title = match &summary.collision {
        Some(c) => format!(
            "Gaps x_prec - x - len_prec: collision at t = {} s, {}",
            clean_time(c.time),
            hit_text(c)
        ),
        None => "Gaps x_prec - x - len_prec: no collision".to_string(),
    };
    Ok(Panel {
        title: gap_title,
        y_desc: "gap (m)".into(),
        lines: gap_lines,
        shade: Vec::new(),
        vlines,
        zero_line: true,
        cross: summary.collision.as_ref().map(|c| (c.time, c.gap)),
    })
}

/// One attack's panel: the true signal against the altered one, its active steps shaded.
fn attack_panel(
    model: &Model,
    trace: &Trace,
    t: &[f64],
    a: &platoon_model::AttackUnit,
) -> Result<Panel, PlotError> {
    let input = model.output_name(a.input as usize);
    let output = format!("{}.output", a.name);
    let truth = column(trace, &input)?;
    let altered = column(trace, &output)?;
    let active = column(trace, &format!("{}.active", a.name))?;
    let target = model.input_name(a.to);
    Ok(Panel {
        title: format!(
            "{} on {} -> {}: true vs altered (shaded: attack active)",
            a.name,
            model.output_name(a.from as usize),
            target
        ),
        y_desc: unit_of(&input).into(),
        lines: vec![
            Line {
                label: Some(format!("true: {input}")),
                color: color(0),
                width: 2,
                points: decimate(t, &truth, MAX_POINTS),
            },
            Line {
                label: Some(format!("altered: {output} (seen by {target})")),
                color: COLLISION,
                width: 1,
                points: decimate(t, &altered, MAX_POINTS),
            },
        ],
        shade: active_intervals(t, &active, model.h),
        vlines: Vec::new(),
        zero_line: false,
        cross: None,
    })
}

/// The figure: a header with the run's outcome above the panels, stacked.
fn render(
    model: &Model,
    summary: &Summary,
    x: (f64, f64),
    panels: &[Panel],
) -> Result<String, PlotError> {
    let height = HEADER + PANEL_HEIGHT * panels.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let outcome = match &summary.collision {
            Some(c) => format!(
                "collision at t = {} s ({})",
                clean_time(c.time),
                hit_text(c)
            ),
            None => "no collision".into(),
        };
        let body = header(
            &root,
            &format!("{}: {outcome}", model.name),
            &model.semantics_line(),
        )?;
        let areas = body.split_evenly((panels.len(), 1));
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(area, x, p)?;
        }
        root.present()?;
    }
    Ok(svg)
}

/// The figure of one run as an SVG document.
pub fn trace_svg(model: &Model, trace: &Trace, summary: &Summary) -> Result<String, PlotError> {
    let t = column(trace, "time")?;
    if t.is_empty() {
        return Err(PlotError("the trace is empty".into()));
    }
    let x = (t[0], t[t.len() - 1].max(t[0] + model.h));
    let shown = Shown::of(model, summary);
    let vlines = markers(model, summary, &t);
    let mut panels = vehicle_panels(trace, &t, &shown, model, &vlines);
    panels.push(gap_panel(trace, &t, &shown, summary, vlines)?);
    for a in &model.attacks {
        panels.push(attack_panel(model, trace, &t, a)?);
    }
    render(model, summary, x, &panels)
}

/// A colour for a minimum gap: reds below 0 (collision), yellow to blue above.
pub fn gap_color(g: f64, lo: f64, hi: f64) -> RGBColor {
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), s: f64| {
        let s = s.clamp(0.0, 1.0);
        RGBColor(
            (a.0 + (b.0 - a.0) * s).round() as u8,
            (a.1 + (b.1 - a.1) * s).round() as u8,
            (a.2 + (b.2 - a.2) * s).round() as u8,
        )
    };
    if g <= 0.0 {
        let s = if lo < 0.0 { g / lo } else { 1.0 };
        mix((250.0, 170.0, 160.0), (120.0, 0.0, 10.0), s)
    } else {
        let s = if hi > 0.0 { g / hi } else { 0.0 };
        mix((255.0, 240.0, 170.0), (20.0, 60.0, 150.0), s)
    }
}

/// Edges of heat-map cells centred on sorted distinct `values`.
pub fn cell_edges(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n == 1 {
        return vec![values[0] - 0.5, values[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(values[0] - (values[1] - values[0]) / 2.0);
    for i in 1..n {
        e.push((values[i - 1] + values[i]) / 2.0);
    }
    e.push(values[n - 1] + (values[n - 1] - values[n - 2]) / 2.0);
    e
}

/// The distinct values, sorted.
pub fn sorted_distinct(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup();
    v
}

/// A varied key with its unit, for axis labels: `gains.wn (rad/s)`. Keys
/// whose unit depends on the scenario (an attack's `value`) stay bare.
pub fn key_desc(key: &str) -> String {
    let last = key.rsplit('.').next().unwrap_or(key);
    let unit = match last {
        "x0" | "d" | "length" | "tolerance" => "m",
        "v0" => "m/s",
        "h" | "T" | "horizon" | "attack_time" | "start" | "period" | "end" | "window" => "s",
        "wn" => "rad/s",
        "frequency" => "Hz",
        "amplitude" | "offset" | "accel" | "accel_min" | "accel_max" => "m/s²",
        "phase" => "rad",
        "C1" | "xi" | "a1" | "a2" => "dimensionless",
        _ => return key.to_string(),
    };
    format!("{key} ({unit})")
}

/// Minimum gap against the varied value(s): a line for one key, a heat map for two.
pub fn sweep_svg(sweep: &Sweep, scenario: &str) -> Result<String, PlotError> {
    match sweep.keys.len() {
        1 => sweep_line(sweep, scenario),
        2 => sweep_heat(sweep, scenario),
        k => Err(PlotError(format!(
            "a sweep plot shows one or two varied keys, this sweep has {k}"
        ))),
    }
}

fn sweep_line(sweep: &Sweep, scenario: &str) -> Result<String, PlotError> {
    let key = &sweep.keys[0];
    let mut pts: Vec<(f64, f64, bool)> = sweep
        .rows
        .iter()
        .map(|r| (r.values[0], r.min_gap, r.collision))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.is_empty() {
        return Err(PlotError("the sweep has no runs".into()));
    }
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
    let (y0, y1) = y_range(std::iter::once(xy.as_slice()), &[0.0]);
    let (x0, x1) = (pts[0].0, pts[pts.len() - 1].0);
    let pad = if x1 > x0 { (x1 - x0) * 0.02 } else { 0.5 };
    let hits = pts.iter().filter(|p| p.2).count();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let body = header(
            &root,
            &format!("{scenario}: minimum gap against {key}"),
            &format!("{hits} of {} runs collide (marked x); gap = x_prec - x - len_prec, minimum over all pairs and steps", pts.len()),
        )?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .margin_right(20)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(x0 - pad..x1 + pad, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(key_desc(key))
            .y_desc("minimum gap over the run (m)")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()?;
        chart.draw_series(LineSeries::new(
            [(x0 - pad, 0.0), (x1 + pad, 0.0)],
            BLACK.stroke_width(1),
        ))?;
        chart
            .draw_series(LineSeries::new(
                xy.iter().copied(),
                color(0).stroke_width(2),
            ))?
            .label("minimum gap  ")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color(0).stroke_width(2)));
        if pts.len() <= 5000 {
            chart.draw_series(
                pts.iter()
                    .filter(|p| !p.2)
                    .map(|p| Circle::new((p.0, p.1), 3, color(0).filled())),
            )?;
        }
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.2)
                    .map(|p| Cross::new((p.0, p.1), 5, COLLISION.stroke_width(2))),
            )?
            .label("collision  ")
            .legend(|(x, y)| Cross::new((x + 9, y), 5, COLLISION.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .draw()?;
        root.present()?;
    }
    Ok(svg)
}

fn sweep_heat(sweep: &Sweep, scenario: &str) -> Result<String, PlotError> {
    let (kx, ky) = (&sweep.keys[0], &sweep.keys[1]);
    let xs = sorted_distinct(sweep.rows.iter().map(|r| r.values[0]));
    let ys = sorted_distinct(sweep.rows.iter().map(|r| r.values[1]));
    if xs.is_empty() || ys.is_empty() {
        return Err(PlotError("the sweep has no runs".into()));
    }
    let (ex, ey) = (cell_edges(&xs), cell_edges(&ys));
    let finite = sweep
        .rows
        .iter()
        .map(|r| r.min_gap)
        .filter(|g| g.is_finite());
    let lo = finite.clone().fold(0.0f64, f64::min);
    let hi = finite.fold(0.0f64, f64::max);
    let index = |v: &[f64], x: f64| v.partition_point(|&a| a < x);
    let hits = sweep.rows.iter().filter(|r| r.collision).count();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 760)).into_drawing_area();
        root.fill(&WHITE)?;
        let body = header(
            &root,
            &format!("{scenario}: minimum gap over {kx} and {ky}"),
            &format!(
                "{hits} of {} runs collide{}; gap = x_prec - x - len_prec, minimum over all pairs and steps",
                sweep.rows.len(),
                if sweep.rows.len() <= MAX_MARKED_CELLS { " (marked x)" } else { "" }
            ),
        )?;
        let (main, bar) = body.split_horizontally(WIDTH - 150);
        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(key_desc(kx))
            .y_desc(key_desc(ky))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()?;
        chart.draw_series(sweep.rows.iter().map(|r| {
            let (i, j) = (index(&xs, r.values[0]), index(&ys, r.values[1]));
            Rectangle::new(
                [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                gap_color(r.min_gap, lo, hi).filled(),
            )
        }))?;
        if sweep.rows.len() <= MAX_MARKED_CELLS {
            chart.draw_series(sweep.rows.iter().filter(|r| r.collision).map(|r| {
                Cross::new(
                    (r.values[0], r.values[1]),
                    4,
                    BLACK.mix(0.6).stroke_width(1),
                )
            }))?;
        }
        // Colour bar.
        let (b0, b1) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 1.0, hi + 1.0)
        };
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(56)
            .margin_right(70)
            .y_label_area_size(0)
            .right_y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, b0..b1)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("minimum gap (m)")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()?;
        let steps = 120;
        cb.draw_series((0..steps).map(|s| {
            let a = b0 + (b1 - b0) * s as f64 / steps as f64;
            let b = b0 + (b1 - b0) * (s + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                gap_color((a + b) / 2.0, lo, hi).filled(),
            )
        }))?;
        cb.draw_series(LineSeries::new(
            [(0.0, 0.0), (1.0, 0.0)],
            BLACK.stroke_width(2),
        ))?;
        root.present()?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{Grid, SweepRow};

    #[test]
    fn axis_labels_carry_units() {
        assert_eq!(key_desc("gains.wn"), "gains.wn (rad/s)");
        assert_eq!(key_desc("car2.x0"), "car2.x0 (m)");
        assert_eq!(key_desc("attack1.attack_time"), "attack1.attack_time (s)");
        assert_eq!(key_desc("gains.C1"), "gains.C1 (dimensionless)");
        assert_eq!(key_desc("attack1.value"), "attack1.value");
    }

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let t: Vec<f64> = (0..100_001).map(|k| k as f64 * 0.001).collect();
        let mut y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        y[54_321] = -42.0;
        let d = decimate(&t, &y, 1000);
        assert!(d.len() <= 1002, "{}", d.len());
        assert!(d.contains(&(t[54_321], -42.0)));
        assert_eq!(d[0], (0.0, 0.0));
        assert_eq!(d.last().map(|p| p.0), Some(100.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(decimate(&t[..10], &y[..10], 1000).len(), 10);
    }

    #[test]
    fn vehicle_subsets() {
        assert_eq!(shown_vehicles(4, &[], 24), vec![0, 1, 2, 3]);
        let v = shown_vehicles(1025, &[512, 513, 700], 24);
        assert_eq!(v[0], 0);
        assert_eq!(*v.last().unwrap(), 1024);
        assert!(v.contains(&513) && v.contains(&700));
        assert!(v.len() <= 27);
    }

    #[test]
    fn colours_and_cells() {
        assert_eq!(gap_color(-10.0, -10.0, 20.0), RGBColor(120, 0, 10));
        assert_eq!(gap_color(20.0, -10.0, 20.0), RGBColor(20, 60, 150));
        assert_eq!(cell_edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(cell_edges(&[2.0]), vec![1.5, 2.5]);
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        assert_eq!(
            active_intervals(&t, &[0.0, 1.0, 1.0, 0.0, 1.0], 0.1),
            vec![(0.1, 0.30000000000000004), (0.4, 0.5)]
        );
    }

    #[test]
    fn sweep_plots_are_svg() {
        let g = Grid::parse(&["a=0:2:1".into(), "b=1,2".into()]).unwrap();
        let s = crate::metrics::Summary {
            collision: None,
            authors_accident: None,
            min_gaps: vec![crate::metrics::MinGap {
                front: 0,
                rear: 1,
                gap: 3.0,
                time: 1.0,
            }],
            final_spacing: vec![0.0],
            broken_cars: vec![],
            broken: Some(false),
            last_step: 10,
            stopped_at_collision: false,
            diverged: None,
            alarms: vec![],
        };
        let rows: Vec<SweepRow> = (0..g.len())
            .map(|i| SweepRow::new(g.point(i), &s))
            .collect();
        let sweep = Sweep {
            keys: g.keys(),
            rows,
        };
        let svg = sweep_svg(&sweep, "t").unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        assert!(svg.contains("<rect"));
        assert!(svg.contains("\na\n</text>"), "x label");
        let one = Sweep {
            keys: vec!["a".into()],
            rows: sweep.rows[..3]
                .iter()
                .cloned()
                .map(|mut r| {
                    r.values.truncate(1);
                    r
                })
                .collect(),
        };
        let svg = sweep_svg(&one, "t").unwrap();
        assert!(svg.contains("minimum gap against a"));
        let three = Sweep {
            keys: vec!["a".into(), "b".into(), "c".into()],
            rows: vec![],
        };
        assert!(sweep_svg(&three, "t").is_err());
    }
}
