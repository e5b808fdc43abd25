//! `platoon stability`: certified string stability of a scenario's
//! controller, in discrete time (the scenario's step, SUMO's update) and in
//! continuous time: the verdict on |Gamma| <= 1 with a witness frequency, the
//! H-infinity norm bracketed to 1e-6 and, for time-gap laws, the smallest
//! string-stable time gap to 1e-3 s.

use super::{load, print_stdout, CliError, CliResult, EXIT_OK, EXIT_VIOLATED};
use crate::cli::{Format, ScenarioArgs};
use clap::{Args, ValueEnum};
use platoon_model::Model;
use platoon_reach::stability::{
    analyse, analyse_fallback, MinTimeGap, Mode, Report, StabilityError, TimeModel, Transfer,
    Verdict,
};
use serde::Serialize;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum Time {
    Discrete,
    Continuous,
    #[default]
    Both,
}

#[derive(Args, Debug)]
pub struct StabilityArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Which time model: the scenario's step (SUMO's update), continuous time, or both.
    #[arg(long, value_enum, default_value_t)]
    pub time: Time,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// What every report is: the method and what it covers.
const METHOD: &str = "exact rational arithmetic: |N|^2 - g^2 |D|^2 as a polynomial in x = cos(w h) on [-1, 1] (discrete) or in w^2 on [0, inf) (continuous), decided by Sturm sequences on its odd-multiplicity part; internal stability by Schur-Cohn / Routh; the norm by bisection on g, the time gap by bisection on T_h, each end decided exactly";

#[derive(Serialize)]
struct Document<'a> {
    scenario: &'a str,
    source: &'a str,
    method: &'static str,
    string_stable: bool,
    reports: &'a [Report],
}

pub fn run(a: StabilityArgs) -> CliResult {
    let model = load(&a.scenario, &[])?;
    let times: &[TimeModel] = match a.time {
        Time::Discrete => &[TimeModel::Discrete],
        Time::Continuous => &[TimeModel::Continuous],
        Time::Both => &[TimeModel::Discrete, TimeModel::Continuous],
    };
    let reports = reports(&model, times)
        .map_err(|e| CliError::input(format!("{}: {e}", model.source), Some(help(&e))))?;
    let stable = reports.iter().all(|r| r.verdict == Verdict::StringStable);
    match a.format {
        Format::Text => print_stdout(&text(&model.name, &reports))?,
        Format::Json => {
            let doc = Document {
                scenario: &model.name,
                source: &model.source,
                method: METHOD,
                string_stable: stable,
                reports: &reports,
            };
            let text = serde_json::to_string_pretty(&doc)
                .map_err(|e| CliError::other(format!("cannot print the report: {e}")))?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(if stable { EXIT_OK } else { EXIT_VIOLATED })
}

/// Per time model: the cars' law, then their fallback if they have one.
fn reports(model: &Model, times: &[TimeModel]) -> Result<Vec<Report>, StabilityError> {
    let mut all = Vec::new();
    for &t in times {
        all.push(analyse(model, t)?);
        all.extend(analyse_fallback(model, t)?);
    }
    Ok(all)
}

/// What to do about a scenario the analysis does not cover.
fn help(e: &StabilityError) -> String {
    match e {
        StabilityError::NotLinear { why, .. } if why.contains("float32") => {
            "the analysis linearises the law as computed; --set precision=f64 analyses the law in doubles".to_string()
        }
        StabilityError::Standstill { .. } => "give the leader a positive speed (--set leader.v0=...)".to_string(),
        _ => "string stability covers laws that are linear at an unsaturated equilibrium (acc, cacc-plexe, ploeg, flatbed, rajamani in doubles), with each car reading only itself, its predecessor and the leader".to_string(),
    }
}

fn text(name: &str, reports: &[Report]) -> String {
    let mut s = format!("scenario   {name}\nmethod     {METHOD}\n");
    for r in reports {
        s += &report_text(r);
    }
    s
}

fn report_text(r: &Report) -> String {
    let time = match r.h {
        Some(h) => format!("discrete, h = {h} s, {}", r.vehicle),
        None => format!("continuous, {}", r.vehicle),
    };
    let gamma = match r.transfer {
        Transfer::Acceleration => "a_i / a_{i-1} (= spacing errors, homogeneous platoon)",
        Transfer::SpacingError => "e_i / e_{i-1} between followers (the leader's terms cancel)",
    };
    let verdict = match &r.verdict {
        Verdict::StringStable => "STRING STABLE: |Gamma| <= 1 at every frequency".to_string(),
        Verdict::NotStringStable { omega, gain } => {
            format!("NOT STRING STABLE: |Gamma({omega:.6} rad/s)| = {gain:.9} > 1")
        }
        Verdict::Unstable => "NOT STRING STABLE: the car's own loop is unstable".to_string(),
    };
    let norm = match &r.norm {
        Some(b) => format!("[{:.9}, {:.9}]", b.lo, b.hi),
        None => "infinite".to_string(),
    };
    let mode = match r.mode {
        Mode::Law => "",
        Mode::Fallback => " fallback",
    };
    let mut s = format!(
        "\n{}{mode} ({}), car{} behind car{}\n  covers     {time}\n             linearised at {} m/s, gap {} m, a = u = 0\n  Gamma      {gamma}\n  verdict    {verdict}\n  H-inf norm {norm}\n",
        r.controller,
        r.time.name(),
        r.car,
        r.car - 1,
        r.point.speed,
        r.point.gap,
    );
    if let (Some(t), Some(g)) = (r.time_gap, &r.min_time_gap) {
        let g = match g {
            MinTimeGap::Bracket { lo, hi } => format!("in ({lo:.6}, {hi:.6}] s"),
            MinTimeGap::Every { hi } => format!("every T_h tried, down to {hi:.6} s"),
            MinTimeGap::None { tried } => format!("none up to {tried} s"),
        };
        s += &format!("  time gap   {t} s; smallest string-stable: {g}\n");
    }
    s
}
