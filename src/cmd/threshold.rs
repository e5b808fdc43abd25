//! `platoon threshold`: the smallest attack value that can make a property
//! fail, certified by a proof below and a replayed counterexample above; with
//! `--vary`, mapped against one or two parameters.

use super::cex::{atom_text, cex_doc};
use super::outputs::{self, written};
use super::print_stdout;
use super::verify::num;
use super::{
    parse_sets, scenario_file, scenario_text, CliError, CliResult, EXIT_OK, EXIT_UNKNOWN,
    EXIT_VIOLATED,
};
use crate::cli::{Format, ScenarioArgs};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::threshold::{
    default_max, threshold, SearchDirection, Searched, ThresholdOptions, ThresholdOutcome,
    ThresholdReport,
};
use platoon_report::question::{attack_index, check_eps, check_positive, decimals};
use platoon_report::threshold::ThresholdDoc;
use platoon_report::Front;
use platoon_sim::export;
use platoon_sim::sweep::{Grid, VARY_SYNTAX};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum DirectionArg {
    Up,
    Down,
}

#[derive(Args, Debug)]
pub struct ThresholdArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The attack whose value is searched (default: the scenario's only attack).
    #[arg(long, value_name = "NAME")]
    pub attack: Option<String>,
    /// Search positive (up) or negative (down) values; default: the sign of the scenario's value.
    #[arg(long, value_enum)]
    pub direction: Option<DirectionArg>,
    /// The property that must hold (a built-in, a scenario property, or a formula).
    #[arg(long, value_name = "NAME|FORMULA", default_value = "no-collision")]
    pub property: String,
    /// Only the stealthy attacks count: a run during which some detector
    /// raises its alarm satisfies the property.
    #[arg(long)]
    pub stealthy: bool,
    /// Search the tolerance of this detector instead of an attack's value:
    /// the largest for which the property holds (every tolerance in [0, t]
    /// PROVED, a larger one REFUTED and replayed); --max bounds it (default:
    /// ten times the scenario's tolerance, at least 1).
    #[arg(long, value_name = "DETECTOR", conflicts_with = "attack")]
    pub tolerance: Option<String>,
    /// Search a controller's gain instead of an attack's value
    /// (`car2.controller.kp`): the farthest value from its scenario value
    /// towards --max (required: the far end, above or below) for which the
    /// property holds for every gain in between (PROVED), a farther one
    /// REFUTED and replayed.
    #[arg(long, value_name = "carN.controller.GAIN", conflicts_with_all = ["attack", "tolerance"])]
    pub gain: Option<String>,
    /// Largest width of the certified bracket [safe, unsafe]; at least 64 ulps
    /// of the search range's maximum (1.43e-13 for 10), below which f64
    /// bisection cannot separate values.
    #[arg(
        long,
        value_name = "E",
        default_value_t = 1e-3,
        allow_negative_numbers = true
    )]
    pub eps: f64,
    /// Largest |value| searched (default: speed 50 m/s, acceleration 10 m/s^2, position 100 m).
    #[arg(long, value_name = "VALUE", allow_negative_numbers = true)]
    pub max: Option<f64>,
    /// Give up after this many seconds (per point of --vary) with UNKNOWN and
    /// the bracket established so far (exit 5). Default: no limit.
    #[arg(long, value_name = "SECONDS", value_parser = super::verify::parse_timeout)]
    pub timeout: Option<f64>,
    /// Map the threshold against one or two parameters: KEY=START:STOP:STEP or KEY=v1,v2,...
    #[arg(long, value_name = "KEY=RANGE")]
    pub vary: Vec<String>,
    /// With --vary: one row per point.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// With --vary: the threshold against the varied key (line) or keys (heat map).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// `text` for people; `json` prints one JSON document (with --vary, an
    /// array of rows) and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

fn options(a: &ThresholdArgs) -> Result<ThresholdOptions, CliError> {
    check_positive(Front::Cli, "eps", a.eps)?;
    if let Some(m) = a.max {
        check_positive(Front::Cli, "max", m)?;
    }
    Ok(ThresholdOptions::default()
        .eps(a.eps)
        .max(a.max)
        .timeout(a.timeout.map(std::time::Duration::from_secs_f64))
        .direction(a.direction.map(|d| match d {
            DirectionArg::Up => SearchDirection::Up,
            DirectionArg::Down => SearchDirection::Down,
        })))
}

fn compute(
    m: &Model,
    a: &ThresholdArgs,
    opts: &ThresholdOptions,
) -> Result<(ThresholdReport, Property), CliError> {
    if let Some(name) = &a.tolerance {
        return tuning(m, a, name, opts);
    }
    if let Some(name) = &a.gain {
        return gain_margin(m, a, name, opts);
    }
    let j = attack_index(Front::Cli, m, a.attack.as_deref())?;
    let max = a.max.unwrap_or_else(|| default_max(m, j));
    check_eps(Front::Cli, a.eps, max, true)?;
    let (property, stealthy_model) = question(m, a)?;
    let m = stealthy_model.as_ref().unwrap_or(m);
    // A jam, a delay or a replay has no value: its threshold counts steps.
    let r = if m.attacks[j].shape.valueless() {
        platoon_reach::duration::counted_threshold(m, &property, j, opts)
    } else {
        threshold(m, &property, j, opts)
    }
    .map_err(|e| CliError::from(e).context(&m.attacks[j].name))?;
    Ok((r, property))
}

/// `--tolerance NAME`: the certified largest tolerance of a detector.
fn tuning(
    m: &Model,
    a: &ThresholdArgs,
    name: &str,
    opts: &ThresholdOptions,
) -> Result<(ThresholdReport, Property), CliError> {
    let Some(d) = m.detector_index(name) else {
        let names: Vec<&str> = m.detectors.iter().map(|d| d.name.as_str()).collect();
        let help = match platoon_model::error::did_you_mean(name, names.iter().copied()) {
            Some(c) => format!("did you mean `{c}`?"),
            None if names.is_empty() => "add a [[detector]] table with a tolerance".into(),
            None => format!("the detectors are: {}", names.join(", ")),
        };
        return Err(CliError::input(
            format!("--tolerance {name}: the scenario has no such detector"),
            Some(help),
        ));
    };
    let (property, stealthy_model) = question(m, a)?;
    let m = stealthy_model.as_ref().unwrap_or(m);
    let r = platoon_reach::tuning::tolerance_threshold(m, &property, d, opts)
        .map_err(|e| CliError::from(e).context(name))?;
    Ok((r, property))
}

/// `--gain carN.controller.GAIN`: how far the gain may be from its value.
fn gain_margin(
    m: &Model,
    a: &ThresholdArgs,
    name: &str,
    opts: &ThresholdOptions,
) -> Result<(ThresholdReport, Property), CliError> {
    let gain = parse_gain(m, name)?;
    let Some(to) = a.max else {
        return Err(CliError::input(
            format!("--gain {name} needs --max: the far end of the gains searched"),
            Some(format!("e.g. --gain {name} --max 0.5 (from the scenario's value up to 0.5, or down if it is below)")),
        ));
    };
    let (property, stealthy_model) = question(m, a)?;
    let m = stealthy_model.as_ref().unwrap_or(m);
    let r = platoon_reach::tuning::gain_threshold(m, &property, gain, to, opts)
        .map_err(|e| CliError::from(e).context(name))?;
    Ok((r, property))
}

/// `carN.controller.GAIN` as a car and a gain its law has.
fn parse_gain(m: &Model, name: &str) -> Result<(usize, platoon_model::GainName), CliError> {
    m.gain_named(name).map_err(|e| {
        let help = match e {
            platoon_model::control::GainNameError::Float32 => {
                "search it with --set 'precision=\"f64\"'".to_string()
            }
            _ => "write carN.controller.GAIN, e.g. car2.controller.kp, or carN.gains.GAIN for Rajamani's (C1, wn, d)".to_string(),
        };
        CliError::input(format!("--gain {name}: {e}"), Some(help))
    })
}

/// The property asked, and with `--stealthy` the model its analysis runs on.
fn question(m: &Model, a: &ThresholdArgs) -> Result<(Property, Option<Model>), CliError> {
    let property = platoon_model::property::resolve(&a.property, m)
        .map_err(|e| CliError::input(e.to_string(), None))?;
    super::refuse_cut_windows(&property)?;
    let (mut props, stealthy_model) =
        super::stealthy_if(a.stealthy, vec![property], m, &m.properties)?;
    Ok((props.remove(0), stealthy_model))
}

/// Refuses `--vary` of the value whose threshold is searched: it would have no effect.
fn check_vary(m: &Model, a: &ThresholdArgs, keys: &[String]) -> Result<(), CliError> {
    if let Some(g) = &a.gain {
        return match keys.iter().find(|k| k.trim() == g.trim()) {
            None => Ok(()),
            Some(k) => Err(CliError::input(
                format!("--vary {k}: that is the gain whose threshold is searched"),
                Some("vary another parameter".into()),
            )),
        };
    }
    if let Some(t) = &a.tolerance {
        let searched = format!("{t}.tolerance");
        return match keys.iter().find(|k| k.trim() == searched) {
            None => Ok(()),
            Some(k) => Err(CliError::input(
                format!("--vary {k}: that is the tolerance whose threshold is searched"),
                Some("vary another parameter, e.g. an attack's value".into()),
            )),
        };
    }
    let j = attack_index(Front::Cli, m, a.attack.as_deref())?;
    let name = &m.attacks[j].name;
    let value = format!("{name}.value");
    match keys.iter().find(|k| k.trim() == value) {
        None => Ok(()),
        Some(k) => Err(CliError::input(
            format!(
                "--vary {k}: that is the value whose threshold is searched (over [0, max]), so varying it has no effect"
            ),
            Some(format!(
                "vary another parameter (e.g. --vary gains.wn=0.1:0.5:0.1), or use `platoon sweep --vary {k}=...` to simulate values of {name}"
            )),
        )),
    }
}

fn exit_code(outcome: ThresholdOutcome) -> i32 {
    match outcome {
        ThresholdOutcome::Certified | ThresholdOutcome::NoViolation => EXIT_OK,
        ThresholdOutcome::ViolatedWithoutAttack => EXIT_VIOLATED,
        ThresholdOutcome::Unknown => EXIT_UNKNOWN,
    }
}

fn fmt(x: Option<f64>, eps: f64) -> String {
    let d = decimals(eps).max(6);
    x.map_or("-".to_string(), |v| format!("{v:.d$}"))
}

/// Time after the attack started, rounded like reported times.
fn clean(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

/// ", 8.4 s after the attack started"; before the start, no negative time.
fn when(after_attack: Option<f64>) -> String {
    after_attack
        .map(|t| format!(", {}", export::since_attack(t)))
        .unwrap_or_default()
}

/// The property as users named it: its name, or the formula when it has none.
fn label(r: &ThresholdReport) -> &str {
    if r.property == "formula" {
        &r.formula
    } else {
        &r.property
    }
}

/// The human-readable report of one threshold.
pub fn text(r: &ThresholdReport, p: &Property) -> String {
    let unit = "";
    let sign = if r.direction == SearchDirection::Down && r.from.is_none() {
        "-"
    } else {
        ""
    };
    let mut s = String::new();
    let head = match r.outcome {
        ThresholdOutcome::Certified => format!(
            "CERTIFIED threshold of {}: between {sign}{} and {sign}{}{unit} (bracket width {:.2e} <= {})",
            r.attack,
            fmt(r.safe, r.eps),
            fmt(r.unsafe_, r.eps),
            r.unsafe_.zip(r.safe).map_or(f64::NAN, |(u, s)| (u - s).abs()),
            r.eps
        ),
        ThresholdOutcome::NoViolation => format!(
            "PROVED: no value of {} up to {sign}{} makes `{}` fail",
            r.attack,
            r.max,
            label(r)
        ),
        ThresholdOutcome::ViolatedWithoutAttack => format!(
            "REFUTED without attack: `{}` fails with {} = 0, so it has no threshold",
            label(r),
            r.attack
        ),
        ThresholdOutcome::Unknown => format!(
            "UNKNOWN threshold of {}: safe up to {sign}{}, fails at {sign}{}",
            r.attack,
            fmt(r.safe, r.eps),
            fmt(r.unsafe_, r.eps)
        ),
    };
    s += &head;
    s += "\n";
    if let Some(safe) = r.safe {
        let range = match (r.from, r.direction) {
            (Some(b), _) => format!("[{}, {}]", b.min(safe), b.max(safe)),
            (None, SearchDirection::Up) => format!("[0, {safe}]"),
            (None, SearchDirection::Down) => format!("[-{safe}, 0]"),
        };
        // The quantity searched: "every value", "every drift rate",
        // "every jam duration (s)", "every tolerance"...
        let noun = r.searched.noun();
        let what = match r.each_step {
            true => format!("every sequence of per-step {noun}s"),
            false => format!("every {noun}"),
        };
        s += &format!(
            "  PROVED:  {what} in {range} keeps `{}` for the whole horizon\n",
            label(r)
        );
    }
    if let (Some(u), Some(c)) = (r.unsafe_, &r.counterexample) {
        let what = if r.each_step {
            match r.searched {
                Searched::Value => format!("a sequence of {} values within {sign}{u}", r.attack),
                _ => format!("a sequence of {}s within {sign}{u}", r.attack),
            }
        } else {
            format!("{} = {sign}{u}", r.attack)
        };
        // Only a gap atom is a collision; other atoms name what failed, below.
        let who = c
            .involved(&c.model, p)
            .filter(|w| w.contains(" hit "))
            .map(|w| format!(", {w}"))
            .unwrap_or_default();
        s += &format!(
            "  REFUTED: {what} violates it at t = {} s{}{who} (replayed by the simulator)\n",
            clean(c.time),
            when(c.after_attack)
        );
        if let Some(atom) = atom_text(p, c.atom) {
            s += &format!(
                "  failed:    `{atom}` at t = {} s: left side minus right side = {}{}\n",
                clean(c.time),
                num(c.value),
                c.involved(&c.model, p)
                    .filter(|w| !w.contains(" hit "))
                    .map(|w| format!(" ({w})"))
                    .unwrap_or_default()
            );
        }
    }
    if let Some(reason) = &r.reason {
        s += &format!("  reason:  {reason}\n");
    }
    if !r.over.is_empty() {
        let over: Vec<String> = r
            .over
            .iter()
            .map(|(n, lo, hi)| format!("{n} in [{lo}, {hi}]"))
            .collect();
        s += &format!(
            "  box:       {} (proved for all of it; the counterexample is one point of it)\n",
            over.join(", ")
        );
    }
    s += &format!(
        "  attack:    {} on {}, direction {}\n",
        r.attack,
        r.connection,
        r.direction.name()
    );
    s += &format!("  property:  {}: {}\n", r.property, r.formula);
    s += &format!("  scenario:  {} ({})\n", r.scenario, r.source);
    s += &format!("  semantics: {}\n", r.semantics);
    s += &format!(
        "  method:    {} ({} reach pass{}, {} simulation{}), {:.1} ms\n",
        r.method.name(),
        r.reach_passes,
        if r.reach_passes == 1 { "" } else { "es" },
        r.simulations,
        if r.simulations == 1 { "" } else { "s" },
        r.elapsed_ms
    );
    s
}

#[derive(Serialize)]
struct Row {
    values: Vec<f64>,
    #[serde(flatten)]
    report: serde_json::Value,
}

/// The report as JSON (`platoon_report::threshold`'s document), its
/// counterexample replayed from `scenario`.
fn report_json(r: &ThresholdReport, property: &str, scenario: &ScenarioArgs) -> serde_json::Value {
    let counterexample = r.counterexample.as_ref().and_then(|c| {
        let p = platoon_model::property::resolve(property, &c.model).ok()?;
        Some(cex_doc(&c.model, &p, c, scenario))
    });
    serde_json::to_value(ThresholdDoc::new(r, counterexample)).unwrap_or_default()
}

/// The scenario arguments of one point of a map (its keys set to its values).
fn at_point(scenario: &ScenarioArgs, keys: &[String], values: &[f64]) -> ScenarioArgs {
    let mut set = scenario.set.clone();
    set.extend(keys.iter().zip(values).map(|(k, v)| format!("{k}={v}")));
    ScenarioArgs {
        scenario: scenario.scenario.clone(),
        set,
    }
}

pub fn run(a: ThresholdArgs) -> CliResult {
    let opts = options(&a)?;
    outputs::check_inputs(
        &[("scenario file", scenario_file(&a.scenario.scenario))],
        &[("--csv", &a.csv, false), ("--plot", &a.plot, true)],
    )?;
    let (name, txt) = scenario_text(&a.scenario.scenario)?;
    let sets = parse_sets(&a.scenario.set)?;
    if a.vary.is_empty() {
        if a.csv.is_some() || a.plot.is_some() {
            return Err(CliError::input(
                "--csv and --plot map a threshold against --vary; give --vary KEY=RANGE",
                None,
            ));
        }
        let model = platoon_model::load(&name, &txt, &sets)?;
        let (r, property) = compute(&model, &a, &opts)?;
        match a.format {
            Format::Text => print_stdout(&text(&r, &property))?,
            Format::Json => {
                let doc = report_json(&r, &a.property, &a.scenario);
                print_stdout(&(serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"))?
            }
        }
        return Ok(exit_code(r.outcome));
    }

    let grid = Grid::parse(&a.vary).map_err(|e| {
        CliError::input(
            format!("--vary {e}"),
            Some(format!("--vary: {VARY_SYNTAX}")),
        )
    })?;
    if grid.axes.len() > 2 {
        return Err(CliError::input(
            format!(
                "a threshold map varies one or two keys, found {}",
                grid.axes.len()
            ),
            None,
        ));
    }
    check_vary(&platoon_model::load(&name, &txt, &sets)?, &a, &grid.keys())?;
    let one = |i: usize| -> Result<ThresholdReport, CliError> {
        let mut all = sets.clone();
        all.extend(grid.overrides(i));
        let model = platoon_model::load(&name, &txt, &all)?;
        compute(&model, &a, &opts).map(|(r, _)| r)
    };
    // An input error shows once, at the first point.
    let first = one(0)?;
    let bar = ProgressBar::new(grid.len() as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "threshold [{bar:30}] {human_pos}/{human_len} points, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.inc(1);
    let rest: Vec<Result<ThresholdReport, CliError>> = (1..grid.len())
        .into_par_iter()
        .map(|i| {
            let r = one(i);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut reports = vec![first];
    for (i, r) in rest.into_iter().enumerate() {
        reports.push(r.map_err(|e| CliError {
            message: format!("point {}: {}", i + 2, e.message),
            ..e
        })?);
    }
    let keys = grid.keys();
    let points: Vec<Vec<f64>> = (0..grid.len()).map(|i| grid.point(i)).collect();
    if let Some(p) = &a.csv {
        let mut csv = keys.join(",") + ",outcome,safe,unsafe,time_after_attack,front,rear\n";
        for (v, r) in points.iter().zip(&reports) {
            let c = r.counterexample.as_ref();
            let vals: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            csv += &format!(
                "{},{},{},{},{},{},{}\n",
                vals.join(","),
                r.outcome.name(),
                r.safe.map_or(String::new(), |x| x.to_string()),
                r.unsafe_.map_or(String::new(), |x| x.to_string()),
                c.and_then(|c| c.after_attack)
                    .map_or(String::new(), |t| clean(t).to_string()),
                c.and_then(|c| c.vehicles)
                    .map_or(String::new(), |v| v.0.to_string()),
                c.and_then(|c| c.vehicles)
                    .map_or(String::new(), |v| v.1.to_string()),
            );
        }
        written(export::write_atomic(p, csv.as_bytes()))?;
    }
    if let Some(p) = &a.plot {
        let scenario = name.strip_prefix("bundled:").unwrap_or(&name);
        let svg = platoon_reach::threshold_plot::threshold_svg(scenario, &keys, &points, &reports)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))?;
    }
    match a.format {
        Format::Json => {
            let rows: Vec<Row> = points
                .iter()
                .zip(&reports)
                .map(|(v, r)| Row {
                    values: v.clone(),
                    report: report_json(r, &a.property, &at_point(&a.scenario, &keys, v)),
                })
                .collect();
            print_stdout(&(serde_json::to_string_pretty(&rows).unwrap_or_default() + "\n"))?;
        }
        Format::Text => {
            let mut s = format!(
                "{:>14}  {:>10}  {:>12}  {:>12}\n",
                keys.join(" x "),
                "outcome",
                "safe",
                "unsafe"
            );
            for (v, r) in points.iter().zip(&reports) {
                let vals: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
                s += &format!(
                    "{:>14}  {:>10}  {:>12}  {:>12}\n",
                    vals.join(" x "),
                    r.outcome.name(),
                    fmt(r.safe, r.eps),
                    fmt(r.unsafe_, r.eps)
                );
            }
            print_stdout(&s)?;
        }
    }
    let worst = reports
        .iter()
        .map(|r| exit_code(r.outcome))
        .max_by_key(|&c| match c {
            EXIT_VIOLATED => 2,
            EXIT_UNKNOWN => 1,
            _ => 0,
        })
        .unwrap_or(EXIT_OK);
    Ok(worst)
}
