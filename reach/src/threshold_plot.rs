//! The certified threshold drawn against one varied parameter (a line with the
//! bracket as a band) or two (a heat map): the design-space exploration the
//! paper leaves as future work.

use crate::threshold::{ThresholdOutcome, ThresholdReport};
use platoon_sim::plot::{cell_edges, key_desc, sorted_distinct, PlotError};
use plotters::prelude::*;

const FONT: &str = "sans-serif";
const SAFE: RGBColor = RGBColor(31, 119, 180);
const UNSAFE: RGBColor = RGBColor(200, 0, 0);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// An SVG of the thresholds of `reports` at `points` (one or two varied `keys`).
pub fn threshold_svg(
    scenario: &str,
    keys: &[String],
    points: &[Vec<f64>],
    reports: &[ThresholdReport],
) -> Result<String, PlotError> {
    match keys.len() {
        1 => line(scenario, &keys[0], points, reports),
        2 => heat(scenario, keys, points, reports),
        k => Err(PlotError(format!(
            "a threshold map shows one or two varied keys, found {k}"
        ))),
    }
}

/// The value shown for a point: the safe side of the bracket, the max when nothing fails.
fn shown(r: &ThresholdReport) -> Option<f64> {
    match r.outcome {
        ThresholdOutcome::Certified | ThresholdOutcome::Unknown => r.safe.or(r.unsafe_),
        ThresholdOutcome::NoViolation => Some(r.max),
        ThresholdOutcome::ViolatedWithoutAttack => Some(0.0),
    }
}

fn line(
    scenario: &str,
    key: &str,
    points: &[Vec<f64>],
    reports: &[ThresholdReport],
) -> Result<String, PlotError> {
    let mut pts: Vec<(f64, &ThresholdReport)> = points.iter().map(|p| p[0]).zip(reports).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.is_empty() {
        return Err(PlotError("nothing to draw".into()));
    }
    let (x0, x1) = (pts[0].0, pts[pts.len() - 1].0);
    let pad = if x1 > x0 { (x1 - x0) * 0.02 } else { 0.5 };
    let ymax = pts
        .iter()
        .filter_map(|(_, r)| r.unsafe_.or(shown(r)))
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.1;
    let attack = reports.first().map_or(String::new(), |r| {
        format!("{} ({})", r.attack, r.connection)
    });
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (title, body) = root.split_vertically(56);
        title
            .draw(&Text::new(
                format!("{scenario}: certified threshold of {attack} against {key}"),
                (12, 8),
                (FONT, 20),
            ))
            .map_err(err)?;
        title
            .draw(&Text::new(
                "blue: |value| <= safe PROVED; red: |value| = unsafe REFUTED by a replayed simulation; triangle: nothing fails up to the maximum; x: undecided".to_string(),
                (12, 34),
                (FONT, 13),
            ))
            .map_err(err)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(x0 - pad..x1 + pad, 0.0..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(key_desc(key))
            .y_desc(format!(
                "|attack value| at which the property can fail ({})",
                reports.first().map_or("", value_unit)
            ))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let safe: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|(x, r)| r.safe.map(|s| (*x, s)))
            .collect();
        let bad: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|(x, r)| r.unsafe_.map(|u| (*x, u)))
            .collect();
        chart
            .draw_series(LineSeries::new(safe.iter().copied(), SAFE.stroke_width(2)))
            .map_err(err)?
            .label("safe (proved)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], SAFE.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(bad.iter().copied(), UNSAFE.stroke_width(1)))
            .map_err(err)?
            .label("unsafe (counterexample)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], UNSAFE.stroke_width(1)));
        chart
            .draw_series(
                safe.iter()
                    .map(|&(x, y)| Circle::new((x, y), 3, SAFE.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                pts.iter()
                    .filter(|(_, r)| r.outcome == ThresholdOutcome::NoViolation)
                    .map(|(x, r)| TriangleMarker::new((*x, r.max.min(ymax)), 6, SAFE.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                pts.iter()
                    .filter(|(_, r)| r.outcome == ThresholdOutcome::Unknown)
                    .map(|(x, r)| {
                        Cross::new((*x, r.safe.unwrap_or(0.0)), 5, BLACK.stroke_width(2))
                    }),
            )
            .map_err(err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The unit of an attack value, from the port it alters (`x.. ` m, `v..` m/s, `acc..` m/s²).
fn value_unit(r: &ThresholdReport) -> &'static str {
    let port = r.connection.rsplit('.').next().unwrap_or("");
    if port.starts_with('v') {
        "m/s"
    } else if port.starts_with("acc") {
        "m/s²"
    } else if port.starts_with('x') {
        "m"
    } else {
        "unit of the attacked signal"
    }
}

/// White (0) to blue (the largest threshold): darker is safer.
fn shade(t: f64, max: f64) -> RGBColor {
    let f = if max > 0.0 {
        (t / max).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    RGBColor(mix(255, 8), mix(245, 48), mix(240, 107))
}

fn heat(
    scenario: &str,
    keys: &[String],
    points: &[Vec<f64>],
    reports: &[ThresholdReport],
) -> Result<String, PlotError> {
    let xs = sorted_distinct(points.iter().map(|p| p[0]));
    let ys = sorted_distinct(points.iter().map(|p| p[1]));
    if xs.is_empty() || ys.is_empty() {
        return Err(PlotError("nothing to draw".into()));
    }
    let (ex, ey) = (cell_edges(&xs), cell_edges(&ys));
    let max = reports.iter().filter_map(shown).fold(0.0f64, f64::max);
    let index = |v: &[f64], x: f64| v.partition_point(|&a| a < x);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (title, body) = root.split_vertically(56);
        title
            .draw(&Text::new(
                format!(
                    "{scenario}: certified threshold over {} and {}",
                    keys[0], keys[1]
                ),
                (12, 8),
                (FONT, 20),
            ))
            .map_err(err)?;
        title
            .draw(&Text::new(
                format!("colour: the proved-safe |value| (white 0 .. dark {max:.3}); o nothing fails up to the maximum; x undecided"),
                (12, 34),
                (FONT, 13),
            ))
            .map_err(err)?;
        let (main, bar) = body.split_horizontally(1100 - 170);
        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(key_desc(&keys[0]))
            .y_desc(key_desc(&keys[1]))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(points.iter().zip(reports).map(|(p, r)| {
                let (i, j) = (index(&xs, p[0]), index(&ys, p[1]));
                Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    shade(shown(r).unwrap_or(0.0), max).filled(),
                )
            }))
            .map_err(err)?;
        if points.len() <= 2500 {
            chart
                .draw_series(
                    points
                        .iter()
                        .zip(reports)
                        .filter(|(_, r)| r.outcome == ThresholdOutcome::NoViolation)
                        .map(|(p, _)| Circle::new((p[0], p[1]), 4, BLACK.stroke_width(1))),
                )
                .map_err(err)?;
            chart
                .draw_series(
                    points
                        .iter()
                        .zip(reports)
                        .filter(|(_, r)| r.outcome == ThresholdOutcome::Unknown)
                        .map(|(p, _)| Cross::new((p[0], p[1]), 4, BLACK.stroke_width(1))),
                )
                .map_err(err)?;
        }
        colour_bar(&bar, max, reports.first().map_or("", value_unit))?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The scale of the heat map: proved-safe |value| from 0 to `max`.
fn colour_bar(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    max: f64,
    unit: &str,
) -> Result<(), PlotError> {
    let top = if max > 0.0 { max } else { 1.0 };
    let mut cb = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom(56)
        .margin_right(90)
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, 0.0..top)
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(format!("proved-safe |value| ({unit})"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(err)?;
    let steps = 120;
    cb.draw_series((0..steps).map(|k| {
        let a = top * k as f64 / steps as f64;
        let b = top * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], shade((a + b) / 2.0, max).filled())
    }))
    .map_err(err)?;
    Ok(())
}
