//! The figure of an enclosure (`verify --tube-plot`): per vehicle, its gap,
//! position and speed as a filled band between the certified bounds, with a
//! few simulated runs of the box on top and the collision line gap = 0.
//!
//! Interval enclosures can grow to 1e20 and beyond; an axis is then clipped to
//! a few times the range of the simulated runs, and the panel's title says so
//! and gives the band's true extent.

use crate::export::TubeTable;
use platoon_model::{AttackValue, Model};
use platoon_sim::export::{clean_time, pair_text, vehicle_name};
use platoon_sim::plot::{decimate, shown_vehicles, PlotError, MAX_POINTS};
use platoon_sim::Trace;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Follower rows drawn at most (large platoons get an even subset).
pub const MAX_ROWS: usize = 8;
/// A clipped axis shows the simulated runs' range widened by this many spans each way.
pub const CLIP_SPANS: f64 = 1.5;

const WIDTH: u32 = 1500;
const PANEL_HEIGHT: u32 = 250;
const HEADER: u32 = 88;
const FONT: &str = "sans-serif";
const BAND: RGBColor = RGBColor(31, 119, 180);
const SAMPLE: RGBColor = RGBColor(90, 90, 90);
const CENTRE: RGBColor = RGBColor(0, 0, 0);
const COLLISION: RGBColor = RGBColor(200, 0, 0);
const ATTACK: RGBColor = RGBColor(110, 110, 110);

pub use crate::samples::{samples, Sample};

/// One panel: a band, sampled runs, markers.
struct Panel {
    title: String,
    y_desc: String,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// (is the centre, values per step).
    runs: Vec<(bool, Vec<f64>)>,
    zero_line: bool,
}

/// The y range shown and, when the band is clipped, the band's extent.
fn y_axis(p: &Panel) -> ((f64, f64), Option<(f64, f64)>) {
    let finite = |v: &[f64]| -> (f64, f64) {
        v.iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let band = (
        p.lo.iter().copied().fold(f64::INFINITY, f64::min),
        p.hi.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let mut s = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, r) in &p.runs {
        let (a, b) = finite(r);
        s = (s.0.min(a), s.1.max(b));
    }
    if p.zero_line {
        s = (s.0.min(0.0), s.1.max(0.0));
    }
    let (mut lo, mut hi, mut clipped) = (band.0, band.1, false);
    if s.0.is_finite() && s.1.is_finite() {
        let span = (s.1 - s.0).max(s.0.abs().max(s.1.abs()) * 0.05).max(1e-6);
        let (cl, ch) = (s.0 - CLIP_SPANS * span, s.1 + CLIP_SPANS * span);
        if lo.is_nan() || lo < cl {
            lo = cl;
            clipped = true;
        }
        if hi.is_nan() || hi > ch {
            hi = ch;
            clipped = true;
        }
    } else {
        // No run to go by: keep the finite part of the band, within ±1e6.
        let (a, b) = (finite(&p.lo).0, finite(&p.hi).1);
        let (a, b) = (a.max(-1e6), b.min(1e6));
        clipped = !(band.0 >= a && band.1 <= b);
        (lo, hi) = if a <= b { (a, b) } else { (-1.0, 1.0) };
    }
    if p.zero_line {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let pad = if hi > lo {
        (hi - lo) * 0.04
    } else {
        lo.abs().max(1.0) * 0.05
    };
    ((lo - pad, hi + pad), clipped.then_some(band))
}

/// The band as one polygon (upper edge forward, lower edge back), each side
/// aggregated outward over buckets so that no excursion is lost.
fn band_polygon(t: &[f64], lo: &[f64], hi: &[f64], y: (f64, f64)) -> Vec<(f64, f64)> {
    let n = t.len().min(lo.len()).min(hi.len());
    let clamp = |v: f64, nan: f64| if v.is_nan() { nan } else { v.clamp(y.0, y.1) };
    let size = n.div_ceil(MAX_POINTS / 2).max(1);
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    let mut start = 0;
    while start < n {
        let end = (start + size).min(n);
        let l = lo[start..end].iter().copied().fold(f64::INFINITY, f64::min);
        let h = hi[start..end]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let (l, h) = (clamp(l, y.0), clamp(h, y.1));
        let (a, b) = (t[start], t[end - 1]);
        upper.push((a, h));
        lower.push((a, l));
        if b != a {
            upper.push((b, h));
            lower.push((b, l));
        }
        start = end;
    }
    upper.extend(lower.into_iter().rev());
    upper
}

fn short(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "+inf" } else { "-inf" }.into()
    } else if x.abs() >= 1e5 || (x != 0.0 && x.abs() < 1e-3) {
        format!("{x:.2e}")
    } else {
        format!("{x:.2}")
    }
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    t: &[f64],
    p: &Panel,
    attack_start: Option<f64>,
) -> Result<(), PlotError> {
    let (y, clipped) = y_axis(p);
    let title = match clipped {
        Some((a, b)) => format!("{} (clipped; band {} to {})", p.title, short(a), short(b)),
        None => p.title.clone(),
    };
    let x = (t[0], t[t.len() - 1].max(t[0] + 1e-9));
    let mut chart = ChartBuilder::on(area)
        .caption(&title, (FONT, 17))
        .margin(6)
        .margin_right(14)
        .x_label_area_size(34)
        .y_label_area_size(64)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(p.y_desc.as_str())
        .max_light_lines(2)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    chart.draw_series(std::iter::once(Polygon::new(
        band_polygon(t, &p.lo, &p.hi, y),
        BAND.mix(0.28).filled(),
    )))?;
    let clamp = |v: f64| v.clamp(y.0, y.1);
    for (centre, r) in p
        .runs
        .iter()
        .filter(|r| !r.0)
        .chain(p.runs.iter().filter(|r| r.0))
    {
        let pts: Vec<(f64, f64)> = decimate(t, r, MAX_POINTS)
            .into_iter()
            .map(|(a, b)| (a, clamp(b)))
            .collect();
        let (c, w) = if *centre {
            (CENTRE.mix(1.0), 2)
        } else {
            (SAMPLE.mix(0.7), 1)
        };
        chart.draw_series(LineSeries::new(pts, c.stroke_width(w)))?;
    }
    if p.zero_line {
        chart.draw_series(DashedLineSeries::new(
            [(x.0, 0.0), (x.1, 0.0)],
            8,
            4,
            COLLISION.stroke_width(2),
        ))?;
    }
    if let Some(a) = attack_start.filter(|&a| a >= x.0 && a <= x.1) {
        chart.draw_series(DashedLineSeries::new(
            [(a, y.0), (a, y.1)],
            5,
            4,
            ATTACK.stroke_width(1),
        ))?;
    }
    Ok(())
}

/// One legend row under the title, for every panel at once (a legend inside a
/// panel would hide the band).
fn legend_row(
    area: &DrawingArea<SVGBackend, Shift>,
    domain: &str,
    attack_start: Option<f64>,
    each_step: bool,
) -> Result<(), PlotError> {
    let y = HEADER as i32 - 16;
    let font = (FONT, 14).into_font().color(&BLACK);
    let mut x = 12;
    let item = |x: &mut i32, mark: &dyn Fn(i32) -> Result<(), PlotError>, text: String| {
        mark(*x)?;
        area.draw(&Text::new(text.clone(), (*x + 24, y - 7), font.clone()))?;
        *x += 24 + 7 * text.chars().count() as i32 + 28;
        Ok::<(), PlotError>(())
    };
    item(
        &mut x,
        &|x| {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 18, y + 6)],
                BAND.mix(0.4).filled(),
            ))?;
            Ok(())
        },
        format!("certified enclosure ({domain})"),
    )?;
    let line = |c: RGBAColor, w: u32| {
        move |x: i32| -> Result<(), PlotError> {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 18, y)],
                c.stroke_width(w),
            ))?;
            Ok(())
        }
    };
    item(
        &mut x,
        &line(CENTRE.mix(1.0), 2),
        "simulated: centre of the box".into(),
    )?;
    item(
        &mut x,
        &line(SAMPLE.mix(0.7), 1),
        if each_step {
            "simulated: corners (random each-step values at their bounds)".into()
        } else {
            "simulated: corners of the box".into()
        },
    )?;
    item(
        &mut x,
        &line(COLLISION.mix(1.0), 2),
        "collision: gap = 0".into(),
    )?;
    if let Some(a) = attack_start {
        item(
            &mut x,
            &line(ATTACK.mix(1.0), 1),
            format!("earliest attack start, t = {} s", clean_time(a)),
        )?;
    }
    Ok(())
}

/// The figure as an SVG document: a row for the leader (x, v, a) and one per
/// shown follower (gap, x, v). `runs` are simulated traces of points of the
/// box (label `centre` drawn bold); `headline` is the figure's title.
pub fn tube_svg(
    model: &Model,
    table: &TubeTable,
    runs: &[(String, Trace)],
    headline: &str,
) -> Result<String, PlotError> {
    let t = &table.times;
    if t.is_empty() {
        return Err(PlotError("the enclosure is empty".into()));
    }
    let n = model.cars.len();
    let cars: Vec<usize> = shown_vehicles(n, &[], MAX_ROWS)
        .into_iter()
        .map(|i| i + 1)
        .collect();
    let panel = |col: &str, title: String, y_desc: &str, zero: bool| -> Result<Panel, PlotError> {
        let c = table
            .column(col)
            .ok_or_else(|| PlotError(format!("the enclosure has no column `{col}`")))?;
        let (lo, hi) = table.series(c);
        let runs = runs
            .iter()
            .filter_map(|(label, tr)| Some((label == "centre", tr.column(col)?)))
            .collect();
        Ok(Panel {
            title,
            y_desc: y_desc.into(),
            lo,
            hi,
            runs,
            zero_line: zero,
        })
    };
    let mut rows: Vec<Vec<Panel>> = vec![vec![
        panel("leader.x", "leader: position x".into(), "x (m)", false)?,
        panel("leader.v", "leader: speed v".into(), "v (m/s)", false)?,
        panel(
            "leader.a",
            "leader: acceleration a".into(),
            "a (m/s²)",
            false,
        )?,
    ]];
    for &i in &cars {
        rows.push(vec![
            panel(
                &format!("gap.car{i}"),
                format!("gap {}", pair_text(i - 1, i)),
                "gap, bumper to bumper (m)",
                true,
            )?,
            panel(
                &format!("car{i}.x"),
                format!("{}: position x", vehicle_name(i)),
                "x (m)",
                false,
            )?,
            panel(
                &format!("car{i}.v"),
                format!("{}: speed v", vehicle_name(i)),
                "v (m/s)",
                false,
            )?,
        ]);
    }
    let attack_start = model.first_attack_time();
    let subset = if cars.len() < n {
        format!(" ({} of {n} followers shown)", cars.len())
    } else {
        String::new()
    };
    let subtitle = format!(
        "{}; {} runs simulated{subset}; {} reachability run(s); axes are clipped to {CLIP_SPANS} spans around the simulated runs where a band is wider",
        model.semantics_line(),
        runs.len(),
        table.runs
    );
    let height = HEADER + PANEL_HEIGHT * rows.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, body) = root.split_vertically(HEADER);
        top.draw(&Text::new(
            headline.to_string(),
            (12, 8),
            (FONT, 23).into_font().color(&BLACK),
        ))?;
        top.draw(&Text::new(
            subtitle,
            (12, 36),
            (FONT, 13).into_font().color(&BLACK.mix(0.7)),
        ))?;
        let each_step = model
            .attacks
            .iter()
            .any(|a| matches!(a.value, AttackValue::EachStep(..)));
        legend_row(&top, table.domain, attack_start, each_step)?;
        let areas = body.split_evenly((rows.len(), 3));
        for (area, p) in areas.iter().zip(rows.iter().flatten()) {
            draw_panel(area, t, p, attack_start)?;
        }
        root.present()?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_axes_say_so() {
        let p = Panel {
            title: "t".into(),
            y_desc: "y".into(),
            lo: vec![-1e20, 0.0],
            hi: vec![1e20, 1.0],
            runs: vec![(true, vec![0.0, 1.0])],
            zero_line: false,
        };
        let ((lo, hi), clipped) = y_axis(&p);
        assert_eq!(clipped, Some((-1e20, 1e20)));
        assert!(lo > -3.0 && hi < 4.0, "{lo} {hi}");
        let q = Panel {
            lo: vec![-0.5, 0.0],
            hi: vec![0.5, 1.5],
            ..p
        };
        let ((lo, hi), clipped) = y_axis(&q);
        assert_eq!(clipped, None);
        assert!(lo < -0.5 && hi > 1.5);
    }
}
