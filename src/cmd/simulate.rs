//! `platoon simulate`: one run, its summary on stdout, and optionally the
//! trace as CSV/JSON and the paper's figure as SVG (each written atomically).

use super::outputs::{self, written};
use super::{load, print_stdout, scenario_file, CliError, CliResult, EXIT_OK, EXIT_VIOLATED};
use crate::cli::{Format, ScenarioArgs};
use clap::Args;
use platoon_model::choice::Chooses;
use platoon_model::property::Property;
use platoon_model::{AttackValue, Model};
use platoon_report::simulate::{evaluate, Document, PropertyResult};
use platoon_sim::export::{self, SummaryDocument};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The properties asked for: `--property` values, else the scenario's own.
fn properties(model: &Model, asked: &[String]) -> Result<Vec<Property>, CliError> {
    let names = match asked.is_empty() {
        true => platoon_report::properties::scenario_names(model),
        false => asked.to_vec(),
    };
    Ok(platoon_report::properties::resolve_all(&names, model)?)
}

fn properties_text(results: &[PropertyResult]) -> String {
    let mut s = String::new();
    for r in results {
        s += &format!(
            "property   {}: {} (robustness {:.6}, decided at t = {} s)\n           {}\n",
            r.name,
            if r.satisfied { "holds" } else { "VIOLATED" },
            r.robustness,
            r.decided_at,
            r.formula
        );
    }
    s
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the trace as CSV: time, every unit output, gap.carN, <attack>.active; one row per step.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the trace and summary as JSON: {scenario, source, semantics, summary, columns, rows}.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw positions, speeds, gaps and the attacked signal as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// End the run at the first collision.
    #[arg(long)]
    pub stop_at_collision: bool,
    /// Evaluate a property on the run (a built-in, a scenario property, or a formula):
    /// its robustness and where it is decided. Default: the scenario's [[property]] list.
    #[arg(long, value_name = "NAME|FORMULA")]
    pub property: Vec<String>,
    /// Replay a value per step for an attack: FILE holds one number per line
    /// for steps k = 0..N (N + 1 values; blank lines and `#` comments
    /// ignored), the value the attack adds at step k while its schedule has
    /// it active. Replaces the attack's `value` (an each-step range too);
    /// repeat for several attacks.
    #[arg(long, value_name = "ATTACK=FILE")]
    pub sequence: Vec<String>,
    /// `text` for people; `json` prints one JSON document and nothing else on stdout.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// The `--sequence` arguments split into attack names and files.
fn sequence_args(args: &[String]) -> Result<Vec<(&str, &Path)>, CliError> {
    args.iter()
        .map(|s| match s.split_once('=') {
            Some((name, file)) if !name.trim().is_empty() && !file.is_empty() => {
                Ok((name.trim(), Path::new(file)))
            }
            _ => Err(CliError::input(
                format!("--sequence {s}: expected ATTACK=FILE"),
                Some("e.g. --sequence attack1=values.txt (one value per step)".to_string()),
            )),
        })
        .collect()
}

/// The values of a `--sequence` file: one finite number per line, `#`
/// comments and blank lines skipped, exactly `steps + 1` of them.
fn parse_sequence(text: &str, file: &Path, steps: usize) -> Result<Vec<f64>, CliError> {
    let mut values = Vec::with_capacity(steps + 1);
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        match line.parse::<f64>() {
            Ok(v) if v.is_finite() => values.push(v),
            _ => {
                return Err(CliError::input(
                    format!(
                        "--sequence {}: line {}: `{line}` is not a finite number",
                        file.display(),
                        n + 1
                    ),
                    None,
                ))
            }
        }
    }
    if values.len() != steps + 1 {
        return Err(CliError::input(
            format!(
                "--sequence {}: {} values, but the run has steps 0..{steps} ({} values)",
                file.display(),
                values.len(),
                steps + 1
            ),
            Some("one value per line for every step k = 0..N, the inactive ones included (they are ignored)".to_string()),
        ));
    }
    Ok(values)
}

/// Refuses a sequence of choices attack `j`'s attacker may not make (a
/// chosen jam's 0s and 1s within its bounds, a lag per step on the grid
/// within its range), at the line of the step that breaks it.
fn check_choices(model: &Model, j: usize, values: &[f64], file: &Path) -> Result<(), CliError> {
    let a = &model.attacks[j];
    let (true, Some(s)) = (platoon_model::choice::is_choice(a), a.schedule.as_deref()) else {
        return Ok(());
    };
    platoon_model::choice::check(a, values, s, model.h).map_err(|e| {
        let step = e.step();
        let help = match (a.shape, Chooses::jam_of(a)) {
            (platoon_model::AttackShape::Jam, Chooses::Loss) => "one choice per step: 1 loses (the network is down), 0 delivers, within the link's loss bounds (max_burst, max_lost, min_dwell)".to_string(),
            (platoon_model::AttackShape::Jam, _) => "one choice per step: 1 jams, 0 delivers, within the jam's bounds (max_burst, max_jammed, min_dwell)".to_string(),
            _ => {
                let p = model.param(platoon_model::ParamId::AttackValue(j));
                format!(
                    "one lag per step in seconds, a whole number of steps within [{}, {}]",
                    p.lo(),
                    p.hi()
                )
            }
        };
        CliError::input(
            format!(
                "--sequence {}: line {} (step {step}): {}: {e}",
                file.display(),
                step + 1,
                a.name
            ),
            Some(help),
        )
    })
}

/// Puts each `--sequence` on its attack.
fn replay_sequences(model: &mut Model, args: &[(&str, &Path)]) -> Result<(), CliError> {
    for &(name, file) in args {
        let Some(j) = model.attack_index(name) else {
            let names: Vec<&str> = model.attacks.iter().map(|a| a.name.as_str()).collect();
            return Err(CliError::input(
                format!("--sequence {name}=...: the scenario has no attack `{name}`"),
                Some(if names.is_empty() {
                    "the scenario has no [[attack]]".to_string()
                } else {
                    format!("its attacks: {}", names.join(", "))
                }),
            ));
        };
        let text = std::fs::read_to_string(file)
            .map_err(|e| CliError::input(format!("--sequence {}: {e}", file.display()), None))?;
        let values = parse_sequence(&text, file, model.steps)?;
        check_choices(model, j, &values, file)?;
        model.attacks[j].value = AttackValue::Sequence(Arc::new(values));
    }
    Ok(())
}

pub fn run(a: SimulateArgs) -> CliResult {
    let sequences = sequence_args(&a.sequence)?;
    let mut inputs = vec![("scenario file", scenario_file(&a.scenario.scenario))];
    inputs.extend(sequences.iter().map(|&(_, f)| ("--sequence file", Some(f))));
    outputs::check_inputs(
        &inputs,
        &[
            ("--csv", &a.csv, false),
            ("--json", &a.json, false),
            ("--plot", &a.plot, true),
        ],
    )?;
    let mut model = load(&a.scenario, &[])?;
    replay_sequences(&mut model, &sequences)?;
    let props = properties(&model, &a.property)?;
    let wants_trace = a.csv.is_some() || a.json.is_some() || a.plot.is_some() || !props.is_empty();
    let mut results = Vec::new();
    let summary = if wants_trace {
        let (trace, summary) = platoon_sim::record(&model, a.stop_at_collision)?;
        results = evaluate(&model, &trace, &props);
        if let Some(p) = &a.csv {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_csv(&trace, w)
            }))?;
        }
        if let Some(p) = &a.json {
            written(export::write_atomic_with(p, |w| {
                export::write_trace_json(&model, &trace, &summary, w)
            }))?;
        }
        if let Some(p) = &a.plot {
            let svg = platoon_sim::plot::trace_svg(&model, &trace, &summary)
                .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
            written(export::write_atomic(p, svg.as_bytes()))?;
        }
        summary
    } else {
        platoon_sim::summarize(&model, a.stop_at_collision)?
    };
    let violated = summary.collision.is_some() || results.iter().any(|r| !r.satisfied);
    match a.format {
        Format::Text => {
            print_stdout(&(export::summary_text(&model, &summary) + &properties_text(&results)))?
        }
        Format::Json => {
            let doc = Document {
                summary: SummaryDocument::new(&model, &summary),
                properties: results,
            };
            let text = serde_json::to_string_pretty(&doc)
                .map_err(|e| CliError::other(format!("cannot print the summary: {e}")))?;
            print_stdout(&format!("{text}\n"))?;
        }
    }
    Ok(if violated { EXIT_VIOLATED } else { EXIT_OK })
}
