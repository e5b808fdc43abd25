//! `platoon cosim`: run an INTO-CPS multi-model of FMI 2.0 Co-Simulation FMUs
//! with a Maestro-like fixed-step Jacobi master, optionally rerouting
//! connections through our attack automata.

use super::{CliError, CliResult, EXIT_FAILURE, EXIT_OK, EXIT_VIOLATED};
use crate::cli::Format;
use clap::Args;
use platoon_fmi::import::platoon::NotAPlatoon;
use platoon_fmi::import::{AttackSpec, Coe, Cosim, CosimError, CsvSink, MultiModel, Sink};
use platoon_model::attack::{AttackKind, AttackSemantics};
use platoon_model::Model;
use platoon_sim::export::{clean_time, hit_text, pair_text};
use platoon_sim::Summary;
use std::path::{Path, PathBuf};

const ATTACK_HELP: &str = "\
Attacks: --attack \"{A}.a.p -> {B}.b.q\" reroutes that connection of the
multi-model through the model's attack automaton (no FMU needed): B.b.q then
sees A.a.p + value while the attack is active, one step late like an attack
FMU; every other consumer of A.a.p still sees the true value. Repeat --attack
for several attacks. Each --attack-* flag is given once (it applies to every
attack) or once per --attack (the i-th applies to the i-th attack). Settings
can also follow the connection: \"{A}.a.p -> {B}.b.q; kind=periodic; value=-9;
time=10; period=1.5\". Attack i appears in the CSV as {NAME}.NAME.output
(default names Attack, Attack2, ...).

Exit codes: 0 done; 10 a collision (when the outputs name a platoon: the
leader's and the followers' x); 1 a NaN or infinite output (the run stops
there, naming instance, variable and time); 2 bad input or a failing FMU call.

Example (the authors' acc_C1C2_period cell on our exported platoon):
  platoon fmu multimodel paper/nominal --out mm/
  platoon cosim mm/mm.json --coe mm/coe.json --csv out.csv \\
    --attack \"{Cacc}.cacc1.accdes -> {Cacc}.cacc2.acc_prec\" \\
    --attack-kind periodic --attack-value -9 --attack-time 10 --attack-period 1.5";

#[derive(Args, Debug)]
#[command(after_long_help = ATTACK_HELP)]
pub struct CosimArgs {
    /// The multi-model (INTO-CPS mm.json: fmus, connections, parameters).
    #[arg(value_name = "MM.json")]
    pub mm: PathBuf,
    /// Co-simulation configuration: startTime, endTime, algorithm.size (defaults 0, 100, 0.1).
    #[arg(long, value_name = "COE.json")]
    pub coe: Option<PathBuf>,
    /// Folder holding the FMU files (default: beside mm.json, then the INTO-CPS project's FMUs/).
    #[arg(long, value_name = "DIR")]
    pub fmus: Option<PathBuf>,
    /// Override the end time (s).
    #[arg(long, value_name = "T", value_parser = finite)]
    pub end: Option<f64>,
    /// Override the step size (s).
    #[arg(long, value_name = "H", value_parser = finite)]
    pub step: Option<f64>,
    #[command(flatten)]
    pub attacks: Box<AttackFlags>,
    /// Write the results as Maestro's CSV (time,step-size,{FMU}.instance.port,...).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Load this shared library (RTLD_GLOBAL) before the FMUs: PythonFMU FMUs
    /// need libpython, e.g. --preload "$(python3 -c 'import sysconfig as s; print(s.get_config_var("LIBDIR") + "/" + s.get_config_var("INSTSONAME"))')".
    #[arg(long, value_name = "LIB.so")]
    pub preload: Vec<PathBuf>,
    /// Echo every message the FMUs log.
    #[arg(long)]
    pub verbose: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// The attack flags (boxed in [`CosimArgs`]: they are many).
#[derive(Args, Debug)]
pub struct AttackFlags {
    /// Reroute a connection through an attack: "{A}.a.p -> {B}.b.q[; key=value...]".
    #[arg(long = "attack", value_name = "FROM -> TO")]
    pub attack: Vec<String>,
    /// permanent | periodic | window | none (default permanent).
    #[arg(long = "attack-kind", value_name = "KIND")]
    pub attack_kind: Vec<String>,
    /// What the attack adds to its input while active.
    #[arg(long = "attack-value", value_name = "V", allow_hyphen_values = true, value_parser = finite)]
    pub attack_value: Vec<f64>,
    /// When the attack starts (s).
    #[arg(long = "attack-time", value_name = "T", value_parser = finite)]
    pub attack_time: Vec<f64>,
    /// On/off time of a periodic attack (s).
    #[arg(long = "attack-period", value_name = "P", value_parser = finite)]
    pub attack_period: Vec<f64>,
    /// Last active time of a window attack (s).
    #[arg(long = "attack-end", value_name = "T", value_parser = finite)]
    pub attack_end: Vec<f64>,
    /// authors-fmu (default) | paper-listing.
    #[arg(long = "attack-semantics", value_name = "S")]
    pub attack_semantics: Vec<String>,
    /// Instance name of the attack in the results.
    #[arg(long = "attack-name", value_name = "NAME")]
    pub attack_name: Vec<String>,
}

/// A finite number (clap names the flag when this fails; exit 2).
fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(format!("{x} is not a finite number")),
        Err(e) => Err(format!("not a number ({e})")),
    }
}

fn input(e: platoon_fmi::Error) -> CliError {
    CliError::input(e.message, e.help)
}

/// The i-th of a per-attack flag: given once (for all) or once per attack.
fn pick<T: Clone>(flag: &str, v: &[T], i: usize, n: usize) -> Result<Option<T>, CliError> {
    match v.len() {
        0 => Ok(None),
        1 => Ok(Some(v[0].clone())),
        len if len == n => Ok(Some(v[i].clone())),
        len => Err(CliError::input(
            format!("{flag} is given {len} times for {n} attacks"),
            Some(format!(
                "give {flag} once (for every attack) or once per --attack"
            )),
        )),
    }
}

fn kind(s: &str) -> Result<AttackKind, CliError> {
    s.trim()
        .parse()
        .map_err(|e| CliError::input(format!("attack kind: {e}"), None))
}

fn semantics(s: &str) -> Result<AttackSemantics, CliError> {
    s.trim()
        .parse()
        .map_err(|e| CliError::input(format!("attack semantics: {e}"), None))
}

fn number(key: &str, v: &str) -> Result<f64, CliError> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| {
            CliError::input(
                format!("--attack ...; {key}={v}: not a finite number"),
                None,
            )
        })
}

fn attacks(a: &AttackFlags) -> Result<Vec<AttackSpec>, CliError> {
    let n = a.attack.len();
    let mut out = vec![];
    for (i, spec) in a.attack.iter().enumerate() {
        let mut parts = spec.split(';');
        let conn = parts.next().unwrap_or("");
        let (from, to) = conn.split_once("->").ok_or_else(|| {
            CliError::input(
                format!("--attack {spec}: expected \"{{A}}.a.p -> {{B}}.b.q\""),
                Some("e.g. --attack \"{Cacc}.cacc1.accdes -> {Cacc}.cacc2.acc_prec\"".to_string()),
            )
        })?;
        let mut k = pick("--attack-kind", &a.attack_kind, i, n)?
            .map(|s| kind(&s))
            .transpose()?;
        let mut sem = pick("--attack-semantics", &a.attack_semantics, i, n)?
            .map(|s| semantics(&s))
            .transpose()?;
        let mut value = pick("--attack-value", &a.attack_value, i, n)?;
        let mut time = pick("--attack-time", &a.attack_time, i, n)?;
        let mut period = pick("--attack-period", &a.attack_period, i, n)?;
        let mut end = pick("--attack-end", &a.attack_end, i, n)?;
        let mut name = pick("--attack-name", &a.attack_name, i, n)?;
        for item in parts.map(str::trim).filter(|s| !s.is_empty()) {
            let (key, v) = item.split_once('=').ok_or_else(|| {
                CliError::input(format!("--attack {spec}: `{item}` is not key=value"), None)
            })?;
            match key.trim() {
                "kind" => k = Some(kind(v)?),
                "semantics" => sem = Some(semantics(v)?),
                "value" => value = Some(number(key, v)?),
                "time" | "attack_time" | "start" => time = Some(number(key, v)?),
                "period" => period = Some(number(key, v)?),
                "end" => end = Some(number(key, v)?),
                "name" => name = Some(v.trim().to_string()),
                other => {
                    return Err(CliError::input(
                        format!("--attack {spec}: unknown setting `{other}`"),
                        Some(
                            "settings: kind, value, time, period, end, semantics, name".to_string(),
                        ),
                    ))
                }
            }
        }
        let kind = k.unwrap_or(AttackKind::Permanent);
        let label = format!("attack {} ({})", i + 1, conn.trim());
        let value = match (value, kind) {
            (Some(v), _) => v,
            (None, AttackKind::None) => 0.0,
            (None, _) => {
                return Err(CliError::input(
                    format!("{label} needs a value"),
                    Some("give --attack-value V (or `; value=V` after the connection)".to_string()),
                ))
            }
        };
        let attack_time = match (time, kind) {
            (Some(t), _) => t,
            (None, AttackKind::None) => 0.0,
            (None, _) => {
                return Err(CliError::input(
                    format!("{label} needs a start time"),
                    Some("give --attack-time T (the authors attack at 10 s)".to_string()),
                ))
            }
        };
        if kind == AttackKind::Periodic && period.is_none() {
            return Err(CliError::input(
                format!("{label}: a periodic attack needs a period"),
                Some("give --attack-period P (the authors' value is 1.5)".to_string()),
            ));
        }
        if kind == AttackKind::Window && end.is_none() {
            return Err(CliError::input(
                format!("{label}: a window attack needs an end"),
                Some("give --attack-end T: active on [attack time, T]".to_string()),
            ));
        }
        let period = period.unwrap_or(1.5);
        if period <= 0.0 {
            return Err(CliError::input(
                format!("{label}: the period must be > 0"),
                None,
            ));
        }
        let name = name.unwrap_or_else(|| {
            if i == 0 {
                "Attack".to_string()
            } else {
                format!("Attack{}", i + 1)
            }
        });
        if name.is_empty() || !name.chars().all(|c| c == '_' || c.is_ascii_alphanumeric()) {
            return Err(CliError::input(
                format!("{label}: name `{name}` must be letters, digits and _"),
                None,
            ));
        }
        if out.iter().any(|o: &AttackSpec| o.name == name) {
            return Err(CliError::input(
                format!("two attacks are named {name}"),
                None,
            ));
        }
        out.push(AttackSpec {
            name,
            from: from.trim().to_string(),
            to: to.trim().to_string(),
            kind,
            semantics: sem.unwrap_or(AttackSemantics::AuthorsFmu),
            attack_time,
            period,
            end,
            value,
        });
    }
    Ok(out)
}

fn read(path: &Path, what: &str) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{what} {}: cannot read: {e}", path.display()), None))
}

/// Writes rows to `FILE.partial` as they come; renamed to FILE at the end,
/// whether the run completed or failed (so a failed run leaves what it computed).
struct CsvOut {
    sink: CsvSink<std::io::BufWriter<std::fs::File>>,
    tmp: PathBuf,
    path: PathBuf,
    rows: usize,
    last_t: f64,
}

impl Sink for CsvOut {
    fn header(&mut self, c: &[platoon_fmi::import::Column]) -> Result<(), platoon_fmi::Error> {
        self.sink.header(c)
    }
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), platoon_fmi::Error> {
        self.rows += 1;
        self.last_t = t;
        self.sink.row(t, step, values)
    }
}

impl CsvOut {
    fn finish(&mut self) -> Result<(), CliError> {
        self.sink.flush().map_err(input)?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| {
            CliError::other(format!(
                "cannot move {} to {}: {e}",
                self.tmp.display(),
                self.path.display()
            ))
        })
    }
}

/// Counts rows when no CSV is asked for.
#[derive(Default)]
struct Count {
    rows: usize,
    last_t: f64,
}

impl Sink for Count {
    fn header(&mut self, _: &[platoon_fmi::import::Column]) -> Result<(), platoon_fmi::Error> {
        Ok(())
    }
    fn row(&mut self, t: f64, _: f64, _: &[f64]) -> Result<(), platoon_fmi::Error> {
        self.rows += 1;
        self.last_t = t;
        Ok(())
    }
}

/// Exit 2 for a failing FMU call (as for bad input), 1 for a non-finite output.
fn run_error(e: CosimError, kept: String) -> CliError {
    match e {
        CosimError::Fmi(e) => {
            let help = match e.help {
                Some(h) => format!("{h}; {kept}"),
                None => kept,
            };
            CliError::input(e.message, Some(help))
        }
        e @ CosimError::NonFinite { .. } => CliError {
            code: EXIT_FAILURE,
            message: e.to_string(),
            help: Some(format!(
                "{kept}; check that instance's parameters and inputs (--verbose echoes what the FMUs log)"
            )),
        },
    }
}

/// coe.json (or the defaults) with --end/--step applied.
fn configuration(a: &CosimArgs) -> Result<Coe, CliError> {
    let mut coe = match &a.coe {
        Some(p) => Coe::parse(
            &read(p, "co-simulation configuration")?,
            &p.display().to_string(),
        )
        .map_err(input)?,
        None => Coe::default(),
    };
    if let Some(e) = a.end {
        coe.end = e;
    }
    if let Some(h) = a.step {
        coe.h = h;
    }
    coe.check("--end/--step").map_err(input)?;
    Ok(coe)
}

/// Runs to the end (or the first failure), into --csv when asked; the number
/// of rows. A failure says which rows were kept.
fn execute(a: &CosimArgs, cosim: &mut Cosim, coe: Coe) -> Result<usize, CliError> {
    let (result, rows, last_t) = match &a.csv {
        Some(path) => {
            let tmp = PathBuf::from(format!("{}.partial", path.display()));
            let _partial = platoon_sim::export::track_temp(&tmp);
            let file = std::fs::File::create(&tmp).map_err(|e| {
                CliError::input(format!("--csv {}: cannot write: {e}", path.display()), None)
            })?;
            let mut out = CsvOut {
                sink: CsvSink::new(std::io::BufWriter::new(file)),
                tmp,
                path: path.clone(),
                rows: 0,
                last_t: coe.start,
            };
            let r = cosim.run(&mut out);
            out.finish()?;
            (r, out.rows, out.last_t)
        }
        None => {
            let mut c = Count::default();
            let r = cosim.run(&mut c);
            (r, c.rows, c.last_t)
        }
    };
    result.map_err(|e| {
        let kept = match &a.csv {
            Some(p) if rows > 0 => format!(
                "{} rows (t = {} .. {last_t} s) are in {}",
                rows,
                coe.start,
                p.display()
            ),
            Some(p) => format!("{} holds no row", p.display()),
            None => "no CSV was asked for (--csv FILE keeps the rows)".to_string(),
        };
        run_error(e, kept)
    })?;
    Ok(rows)
}

pub fn run(a: CosimArgs) -> CliResult {
    super::outputs::check_inputs(
        &[
            ("multi-model", Some(&a.mm)),
            ("--coe file", a.coe.as_deref()),
        ],
        &[("--csv", &a.csv, false)],
    )?;
    let text = read(&a.mm, "multi-model")?;
    let mm = MultiModel::parse(&text, &a.mm.display().to_string()).map_err(input)?;
    let coe = configuration(&a)?;
    let attacks = attacks(&a.attacks)?;
    let mut report_out = platoon_fmi::import::fmu_stdout_to_stderr().map_err(input)?;
    let _preloaded = a
        .preload
        .iter()
        .map(|p| platoon_fmi::import::preload(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let mm_dir =
        a.mm.parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."));
    let mut cosim =
        Cosim::load(&mm, &mm_dir, a.fmus.as_deref(), coe, &attacks, a.verbose).map_err(input)?;
    let rows = execute(&a, &mut cosim, coe)?;
    let platoon = cosim.platoon_summary();
    let collided = matches!(&platoon, Ok((_, s)) if s.collision.is_some());
    let text = match a.format {
        Format::Json => report_json(&a, &cosim, coe, rows, &attacks, &platoon)?,
        Format::Text => report_text(&a, &cosim, coe, rows, &attacks, &platoon),
    };
    print_to(&mut report_out, &text)?;
    Ok(if collided { EXIT_VIOLATED } else { EXIT_OK })
}

/// Writes the report to the original stdout; a closed pipe is a quiet end.
fn print_to(out: &mut std::fs::File, text: &str) -> Result<(), CliError> {
    use std::io::Write;
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::other(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

type PlatoonResult = Result<(Model, Summary), NotAPlatoon>;

/// The collision lines, worded as `platoon simulate` words them.
fn collision_text(platoon: &PlatoonResult) -> String {
    let (model, s) = match platoon {
        Ok(p) => p,
        Err(e) => {
            return format!(
                "collision  not checked: the multi-model's cars were not recognised ({e})\n"
            )
        }
    };
    let mut o = match &s.collision {
        Some(c) => {
            let after = match c.after_attack {
                Some(a) => format!(", {} s after the attack started", clean_time(a)),
                None => String::new(),
            };
            format!(
                "collision  YES at t = {} s (step {}){after}: {} (gap {:.4} m)\n",
                clean_time(c.time),
                c.step,
                hit_text(c),
                c.gap
            )
        }
        None => "collision  no\n".to_string(),
    };
    o += &format!(
        "minimum gap (bumper to bumper; lengths of leader..car N-1: {})\n",
        lengths(model)
    );
    for g in &s.min_gaps {
        o += &format!(
            "  {:<14} {:>12.4} m at t = {} s\n",
            pair_text(g.front, g.rear),
            g.gap,
            clean_time(g.time)
        );
    }
    o
}

fn lengths(m: &Model) -> String {
    let l: Vec<String> = (0..m.cars.len())
        .map(|v| format!("{} m", m.vehicle_length(v)))
        .collect();
    l.join(", ")
}

fn report_text(
    a: &CosimArgs,
    cosim: &Cosim,
    coe: Coe,
    rows: usize,
    attacks: &[AttackSpec],
    platoon: &PlatoonResult,
) -> String {
    let mut o = format!(
        "co-simulated {} instances, {} steps of {} s from t = {} to {} s (fixed-step Jacobi)\n",
        cosim.instances().len(),
        cosim.step_index(),
        coe.h,
        coe.start,
        platoon_fmi::import::fmt_real(cosim.time())
    );
    for x in attacks {
        o += &format!(
            "attack {}: {} -> {}, {} ({}), from {} s, value {}\n",
            x.name,
            x.from,
            x.to,
            x.kind.name(),
            x.semantics.name(),
            x.attack_time,
            x.value
        );
    }
    if let Some(p) = &a.csv {
        o += &format!("{} rows written to {}\n", rows, p.display());
    }
    o += &collision_text(platoon);
    o += "final values:\n";
    for (n, v) in cosim.last_row() {
        o += &format!("  {n} = {v}\n");
    }
    o
}

fn report_json(
    a: &CosimArgs,
    cosim: &Cosim,
    coe: Coe,
    rows: usize,
    attacks: &[AttackSpec],
    platoon: &PlatoonResult,
) -> Result<String, CliError> {
    let (collision, not_checked) = match platoon {
        Ok((_, s)) => (
            serde_json::json!({
                "collision": s.collision,
                "min_gaps": s.min_gaps,
                "authors_accident": s.authors_accident,
            }),
            None,
        ),
        Err(e) => (serde_json::Value::Null, Some(e.to_string())),
    };
    let report = serde_json::json!({
        "multimodel": a.mm,
        "start": coe.start,
        "end": cosim.time(),
        "step": coe.h,
        "steps": cosim.step_index(),
        "rows": rows,
        "instances": cosim.instances().iter().map(|(l, m)| serde_json::json!({"instance": l, "model": m})).collect::<Vec<_>>(),
        "attacks": attacks.iter().map(|x| serde_json::json!({
            "name": x.name, "from": x.from, "to": x.to, "kind": x.kind.name(),
            "semantics": x.semantics.name(), "attack_time": x.attack_time,
            "period": x.period, "end": x.end, "value": x.value,
        })).collect::<Vec<_>>(),
        "csv": a.csv,
        "collisions": collision,
        "collision_not_checked": not_checked,
        "final": cosim.last_row().iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    serde_json::to_string_pretty(&report)
        .map(|t| t + "\n")
        .map_err(|e| CliError::other(format!("cannot print the report: {e}")))
}
