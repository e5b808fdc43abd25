//! `platoon paper`: the paper's Section 4 study in one command. For each of the
//! 12 cells (speed, acceleration, position attacks; plus and minus; permanent
//! and periodic) at the paper's probe value: collision or not, which cars, how
//! long after the attack started, broken platoon or not; and the certified
//! crash threshold of the cell. With `--controller`, the same 12 attacks on
//! the Plexe platoon of that controller (specs/plexe/, SUMO's semantics), so
//! controllers compare cell by cell.

use super::outputs::{bad_path, written};
use super::print_stdout;
use super::{CliError, CliResult, EXIT_FAILURE, EXIT_INPUT, EXIT_OK, EXIT_UNKNOWN};
use crate::cli::Format;
use clap::{Args, ValueEnum};
use platoon_model::Model;
use platoon_reach::threshold::default_max;
use platoon_report::paper::{
    bundled_text, cell_model as cell_model_of, cell_name, cell_threshold, Cell, CELLS,
};
use platoon_report::question::{check_eps, check_positive, decimals};
use platoon_report::Front;
use platoon_sim::export;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum Semantics {
    /// The authors' INTO-CPS co-simulation: Jacobi master, one-step delays.
    #[default]
    Authors,
    /// Ideal discrete time: no delay through controllers and attacks.
    Synchronous,
}

/// The platoon the study attacks: the authors' (Rajamani's CACC on point
/// masses) or a Plexe platoon (specs/plexe/, SUMO's `CC` model).
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum StudyController {
    /// The paper's own platoon.
    #[default]
    Rajamani,
    /// Plexe's ACC (radar only).
    Acc,
    /// Plexe's CACC (Rajamani's law with the radar gap).
    CaccPlexe,
    /// Ploeg's time-gap CACC.
    Ploeg,
    /// Plexe's flatbed controller.
    Flatbed,
}

impl StudyController {
    /// The bundled Plexe scenario, for the Plexe controllers.
    fn plexe_spec(self) -> Option<&'static str> {
        match self {
            StudyController::Rajamani => None,
            StudyController::Acc => Some("plexe/acc"),
            StudyController::CaccPlexe => Some("plexe/cacc"),
            StudyController::Ploeg => Some("plexe/ploeg"),
            StudyController::Flatbed => Some("plexe/flatbed"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            StudyController::Rajamani => "rajamani",
            StudyController::Acc => "acc",
            StudyController::CaccPlexe => "cacc-plexe",
            StudyController::Ploeg => "ploeg",
            StudyController::Flatbed => "flatbed",
        }
    }
}

#[derive(Args, Debug)]
pub struct PaperArgs {
    /// Folder for paper.json and one SVG figure per cell [default: paper-results
    /// for the authors' semantics, paper-results-synchronous for the synchronous one].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the results of a study on the other semantics in --out.
    #[arg(long)]
    pub force: bool,
    /// Master semantics of the study (of the authors' platoon; the Plexe
    /// platoons of --controller run on SUMO's).
    #[arg(long, value_enum, default_value_t)]
    pub semantics: Semantics,
    /// The platoon attacked: the paper's, or the Plexe platoon of a controller
    /// (the same 12 attacks: the leader's speed to car1, car1's commanded
    /// acceleration to car2, car1's position to car2's controller).
    #[arg(long, value_enum, default_value_t)]
    pub controller: StudyController,
    /// Width of the certified threshold brackets (at least 64 ulps of the widest
    /// search range, 100 m: 1.43e-12).
    #[arg(
        long,
        value_name = "E",
        default_value_t = 1e-3,
        allow_negative_numbers = true
    )]
    pub eps: f64,
    /// `text`: a Markdown table; `json`: the paper.json document, and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// A row of paper.json with what the command writes beside it.
struct Row {
    cell: Cell,
    /// The cell's run at its probe value, as SVG.
    figure: String,
    /// The study's settings, for the table's head.
    study: String,
}

/// What a study runs on: the authors' platoon on a master semantics, or a Plexe platoon.
#[derive(Copy, Clone, Debug)]
struct Study {
    semantics: Semantics,
    controller: StudyController,
}

/// The bundled scenario of a cell, on the study's platoon and semantics.
fn cell_model(
    signal: &str,
    sign: &str,
    kind: &str,
    study: Study,
) -> Result<(String, Model), CliError> {
    let name = cell_name(signal, sign, kind);
    let Some(plexe) = study.controller.plexe_spec() else {
        let synchronous = study.semantics == Semantics::Synchronous;
        return Ok((name, cell_model_of(signal, sign, kind, synchronous)?));
    };
    let paper = cell_model_of(signal, sign, kind, false)?;
    let composed = bundled_text(plexe)?.to_string() + &plexe_attack(&paper, signal)?;
    let label = format!("{plexe} + {name}");
    let model = platoon_model::load(&format!("bundled:{label}"), &composed, &[])?;
    Ok((label, model))
}

/// The cell's attack on a Plexe platoon: the same automaton and value, on the
/// Plexe wiring's port of the same signal (accelerations travel as `car1.u`).
fn plexe_attack(paper: &Model, signal: &str) -> Result<String, CliError> {
    let a = &paper.attacks[0];
    let on = match signal {
        "speed" => "leader.v -> cacc1.v_leader",
        "acceleration" => "car1.u -> cacc2.acc_prec",
        _ => "car1.x -> cacc2.x_prec",
    };
    let value = a
        .attack_time
        .point()
        .zip(paper.param(platoon_model::ParamId::AttackValue(0)).point())
        .ok_or_else(|| CliError::other(format!("{}: the paper's cell is not a point", a.name)))?;
    let t = a.timing;
    let mut s = format!(
        "\n[[attack]]\nname = \"{}\"\non = \"{on}\"\nkind = \"{}\"\nsemantics = \"{}\"\nattack_time = {:?}\nvalue = {:?}\n",
        a.name,
        t.kind.name(),
        t.semantics.name(),
        value.0,
        value.1
    );
    if t.kind == platoon_model::AttackKind::Periodic {
        s += &format!("period = {:?}\n", t.period);
    }
    Ok(s)
}

/// The widest threshold search range of the 12 cells (the bound for --eps).
fn widest_range(study: Study) -> Result<f64, CliError> {
    CELLS.iter().try_fold(0.0f64, |w, &(sig, sign, kind)| {
        let (_, m) = cell_model(sig, sign, kind, study)?;
        Ok(w.max(default_max(&m, 0)))
    })
}

/// The folder of the results: --out, else one per semantics.
fn out_dir(a: &PaperArgs) -> PathBuf {
    a.out.clone().unwrap_or_else(|| {
        if a.controller != StudyController::Rajamani {
            return PathBuf::from(format!("paper-results-{}", a.controller.name()));
        }
        PathBuf::from(match a.semantics {
            Semantics::Authors => "paper-results",
            Semantics::Synchronous => "paper-results-synchronous",
        })
    })
}

/// Refuses to replace the results of a study on other semantics without --force.
fn check_previous(dir: &Path, semantics: &str, force: bool) -> Result<(), CliError> {
    let file = dir.join("paper.json");
    let Ok(text) = std::fs::read_to_string(&file) else {
        return Ok(());
    };
    let previous = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v[0]["semantics"].as_str().map(str::to_string));
    match previous {
        Some(p) if p != semantics && !force => Err(CliError::input(
            format!(
                "{}: holds the results of a study on other semantics ({p}); this run would replace them",
                file.display()
            ),
            Some("give another --out DIR, or --force to replace them".to_string()),
        )),
        _ => Ok(()),
    }
}

fn cell(
    key: (&'static str, &'static str, &'static str),
    study: Study,
    eps: f64,
) -> Result<Row, CliError> {
    let (signal, sign, kind) = key;
    let (name, model) = cell_model(signal, sign, kind, study)?;
    let (trace, summary) = platoon_sim::record(&model, false)?;
    let property = platoon_model::property::resolve("no-collision", &model)
        .map_err(|e| CliError::other(e.to_string()))?;
    let t = cell_threshold(&model, &property, sign, eps).map_err(CliError::from)?;
    let figure = platoon_sim::plot::trace_svg(&model, &trace, &summary)
        .map_err(|e| CliError::other(format!("{name}: {e}")))?;
    Ok(Row {
        cell: Cell::new(key, name, &model, &summary, t),
        figure,
        study: study_line(&model),
    })
}

/// The settings of a study's model, as the table's head says them.
fn study_line(model: &Model) -> String {
    format!(
        "master {}, integrator {}, precision {}, h = {} s, horizon {} s ({} steps), attack automaton {}",
        model.master.name(),
        model.integrator.name(),
        model.precision.name(),
        model.h,
        model.horizon(),
        model.steps,
        model.attacks[0].timing.semantics.name()
    )
}

fn cars_text(c: &Cell) -> String {
    match c.cars {
        Some([f, r]) => format!(
            "{} hit {}",
            export::vehicle_name(r),
            export::vehicle_name(f)
        ),
        None => "-".into(),
    }
}

fn table(rows: &[Row], study: Study, eps: f64, elapsed: f64) -> String {
    let mut s = String::new();
    let first = &rows[0];
    let on = match (study.controller, study.semantics) {
        (StudyController::Rajamani, Semantics::Authors) => {
            "the authors' (INTO-CPS Maestro) semantics".to_string()
        }
        (StudyController::Rajamani, Semantics::Synchronous) => {
            "the synchronous semantics".to_string()
        }
        (c, _) => format!("Plexe's {} platoon (SUMO's semantics)", c.name()),
    };
    s += &format!(
        "Paper Section 4 study on {on}: {}; every attack from t = {} s.\n",
        first.study, first.cell.attack_time,
    );
    s += &format!(
        "Threshold: smallest |value| that can make two cars collide, certified to {eps}: [0, safe] PROVED collision-free, unsafe REFUTED by a replayed simulation.\n\n"
    );
    s += "| attacked signal | sign | kind | probe value | collision | cars | after attack (s) | broken | certified threshold [safe, unsafe] |\n";
    s += "|---|---|---|---:|---|---|---:|---|---|\n";
    for c in rows.iter().map(|r| &r.cell) {
        let d = decimals(eps);
        let thr = match (c.threshold_outcome, c.threshold) {
            ("CERTIFIED", Some(b)) => format!("[{:.d$}, {:.d$}]", b.safe, b.unsafe_),
            ("PROVED", _) => format!("none up to {}", c.threshold_max),
            ("REFUTED", _) => "0 (collides without attack)".into(),
            (_, Some(b)) => format!("UNKNOWN in [{:.d$}, {:.d$}]", b.safe, b.unsafe_),
            _ => "UNKNOWN".into(),
        };
        s += &format!(
            "| {} ({}) | {} | {} | {:+} | {} | {} | {} | {} | {} |\n",
            c.signal,
            c.connection,
            c.sign,
            c.kind,
            c.probe_value,
            if c.collision { "yes" } else { "no" },
            cars_text(c),
            c.time_after_attack.map_or("-".into(), |t| format!("{t}")),
            if c.broken { "yes" } else { "no" },
            thr
        );
    }
    s += &format!("\n12 cells in {elapsed:.0} ms.\n");
    s
}

pub fn run(a: PaperArgs) -> CliResult {
    check_positive(Front::Cli, "eps", a.eps)?;
    let study = Study {
        semantics: a.semantics,
        controller: a.controller,
    };
    if study.controller != StudyController::Rajamani && study.semantics != Semantics::Authors {
        return Err(CliError::input(
            "--semantics chooses the master of the authors' platoon; the Plexe platoons of --controller run on SUMO's semantics",
            Some("drop --semantics, or drop --controller".to_string()),
        ));
    }
    check_eps(Front::Cli, a.eps, widest_range(study)?, false)?;
    let out = out_dir(&a);
    let (_, first) = cell_model(CELLS[0].0, CELLS[0].1, CELLS[0].2, study)?;
    check_previous(&out, &first.semantics_line(), a.force)?;
    let t0 = Instant::now();
    let rows: Vec<Row> = CELLS
        .par_iter()
        .map(|&key| cell(key, study, a.eps))
        .collect::<Result<_, _>>()?;
    let cells: Vec<&Cell> = rows.iter().map(|r| &r.cell).collect();
    let elapsed = t0.elapsed().as_secs_f64() * 1e3;
    std::fs::create_dir_all(&out).map_err(|e| CliError {
        code: if bad_path(&e) {
            EXIT_INPUT
        } else {
            EXIT_FAILURE
        },
        message: format!("{}: cannot create the folder: {e}", out.display()),
        help: None,
    })?;
    let json =
        serde_json::to_string_pretty(&cells).map_err(|e| CliError::other(e.to_string()))? + "\n";
    written(export::write_atomic(
        &out.join("paper.json"),
        json.as_bytes(),
    ))?;
    for r in &rows {
        let c = &r.cell;
        let file = out.join(format!("{}-{}-{}.svg", c.signal, c.sign, c.kind));
        written(export::write_atomic(&file, r.figure.as_bytes()))?;
    }
    match a.format {
        Format::Json => print_stdout(&json)?,
        Format::Text => {
            print_stdout(&table(&rows, study, a.eps, elapsed))?;
            print_stdout(&format!(
                "Wrote {} and 12 figures.\n",
                out.join("paper.json").display()
            ))?;
        }
    }
    let undecided = cells.iter().any(|c| c.threshold_outcome == "UNKNOWN");
    Ok(if undecided { EXIT_UNKNOWN } else { EXIT_OK })
}
