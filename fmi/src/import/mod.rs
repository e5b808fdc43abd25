//! Running INTO-CPS multi-models: a fixed-step Jacobi master that behaves
//! like Maestro, with optional attacks on connections run natively by the
//! model's attack automaton.
//!
//! Order of calls (as Maestro's fixed-step Jacobi algorithm):
//! instantiate every instance (each from its own unpacked copy of its FMU);
//! fmi2SetupExperiment(start, stop); set the start value of every parameter
//! that has one (modelDescription.xml, see [`start`]); set the multi-model's
//! parameters; fmi2EnterInitializationMode; set the start value of every input
//! that has one; one exchange of outputs to inputs; fmi2ExitInitializationMode;
//! row at t = start. Then every step: get all outputs, set all inputs,
//! fmi2DoStep(t, h) on every instance, t += h, row. So every connection delays
//! by one step, and a link through an attack by two, exactly as the model's
//! `jacobi` master (model.md). A NaN or infinite output stops the run
//! ([`CosimError::NonFinite`]) after its row.

pub mod fmu;
pub mod platoon;
pub mod start;

use crate::Error;
use fmu::{Instance, VarKind};
use platoon_model::attack::{AttackKind, AttackSemantics, Automaton, Timing};
use platoon_model::Model;
use platoon_sim::Summary;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a co-simulation stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CosimError {
    /// An FMU call failed, or the results could not be written.
    #[error(transparent)]
    Fmi(#[from] Error),
    /// An output is NaN or infinite (its row was still written).
    #[error("{instance}: output `{variable}` is {value} at t = {time} s (step {step}); the co-simulation stopped there")]
    NonFinite {
        instance: String,
        variable: String,
        value: f64,
        time: f64,
        step: usize,
    },
}

/// `coe.json`: the co-simulation configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coe {
    pub start: f64,
    pub end: f64,
    pub h: f64,
}

impl Default for Coe {
    fn default() -> Self {
        Coe {
            start: 0.0,
            end: 100.0,
            h: 0.1,
        }
    }
}

impl Coe {
    pub fn parse(text: &str, what: &str) -> Result<Coe, Error> {
        let v: Json = serde_json::from_str(text)
            .map_err(|e| Error::new(format!("{what}: not JSON: {e}"), None))?;
        let num = |x: Option<&Json>, name: &str, default: f64| -> Result<f64, Error> {
            match x {
                None | Some(Json::Null) => Ok(default),
                Some(j) => j.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    Error::new(
                        format!("{what}: `{name}` must be a number, found {j}"),
                        None,
                    )
                }),
            }
        };
        let d = Coe::default();
        let algo = v.get("algorithm");
        if let Some(t) = algo.and_then(|a| a.get("type")).and_then(|t| t.as_str()) {
            if t != "fixed-step" {
                return Err(Error::new(
                    format!(
                        "{what}: algorithm type `{t}`; `platoon cosim` runs the fixed-step master"
                    ),
                    Some(
                        "set \"algorithm\": {\"type\": \"fixed-step\", \"size\": 0.1}".to_string(),
                    ),
                ));
            }
        }
        let coe = Coe {
            start: num(v.get("startTime"), "startTime", d.start)?,
            end: num(v.get("endTime"), "endTime", d.end)?,
            h: num(algo.and_then(|a| a.get("size")), "algorithm.size", d.h)?,
        };
        coe.check(what)?;
        Ok(coe)
    }

    pub fn check(&self, what: &str) -> Result<(), Error> {
        if self.h.is_nan() || self.h <= 0.0 || !self.h.is_finite() {
            return Err(Error::new(
                format!("{what}: the step size must be > 0, found {}", self.h),
                None,
            ));
        }
        if self.end < self.start {
            return Err(Error::new(
                format!(
                    "{what}: endTime {} is before startTime {}",
                    self.end, self.start
                ),
                None,
            ));
        }
        if (self.end - self.start) / self.h > 1e8 {
            return Err(Error::new(
                format!("{what}: more than 10^8 steps"),
                Some("increase the step size".to_string()),
            ));
        }
        Ok(())
    }

    /// Steps from start to end.
    pub fn steps(&self) -> usize {
        ((self.end - self.start) / self.h).round() as usize
    }
}

/// `{Key}.instance.port`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PortName {
    pub key: String,
    pub instance: String,
    pub port: String,
}

impl PortName {
    pub fn parse(s: &str) -> Result<PortName, Error> {
        let bad = || {
            Error::new(
                format!("`{s}` is not a port name"),
                Some("write {FmuKey}.instance.variable, e.g. {Car}.car1.x".to_string()),
            )
        };
        let s = s.trim();
        if !s.starts_with('{') {
            return Err(bad());
        }
        let close = s.find("}.").ok_or_else(bad)?;
        let key = &s[..=close];
        let rest = &s[close + 2..];
        let (instance, port) = rest.split_once('.').ok_or_else(bad)?;
        if instance.is_empty() || port.is_empty() {
            return Err(bad());
        }
        Ok(PortName {
            key: key.to_string(),
            instance: instance.to_string(),
            port: port.to_string(),
        })
    }
    pub fn label(&self) -> String {
        format!("{}.{}", self.key, self.instance)
    }
}

impl std::fmt::Display for PortName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}.{}", self.key, self.instance, self.port)
    }
}

/// `mm.json`: FMUs, connections and parameters.
#[derive(Clone, Debug)]
pub struct MultiModel {
    pub fmus: BTreeMap<String, String>,
    pub connections: Vec<(PortName, Vec<PortName>)>,
    pub parameters: Vec<(PortName, Json)>,
}

impl MultiModel {
    pub fn parse(text: &str, what: &str) -> Result<MultiModel, Error> {
        let v: Json = serde_json::from_str(text)
            .map_err(|e| Error::new(format!("{what}: not JSON: {e}"), None))?;
        let obj = |name: &str| -> Result<serde_json::Map<String, Json>, Error> {
            match v.get(name) {
                None => Ok(Default::default()),
                Some(Json::Object(m)) => Ok(m.clone()),
                Some(_) => Err(Error::new(
                    format!("{what}: `{name}` must be an object"),
                    None,
                )),
            }
        };
        let in_ctx = |e: Error| Error::new(format!("{what}: {}", e.message), e.help);
        let mut fmus = BTreeMap::new();
        for (k, f) in obj("fmus")? {
            let f = f
                .as_str()
                .ok_or_else(|| Error::new(format!("{what}: fmus.{k} must be a file name"), None))?;
            fmus.insert(k, f.to_string());
        }
        if fmus.is_empty() {
            return Err(Error::new(
                format!("{what}: no FMUs (`fmus` is empty)"),
                None,
            ));
        }
        let mut connections = vec![];
        for (from, to) in obj("connections")? {
            let from = PortName::parse(&from).map_err(in_ctx)?;
            let list = to.as_array().ok_or_else(|| {
                Error::new(
                    format!("{what}: connections.{from} must be a list of inputs"),
                    None,
                )
            })?;
            let mut targets = vec![];
            for t in list {
                let t = t.as_str().ok_or_else(|| {
                    Error::new(
                        format!("{what}: connections.{from} must list port names"),
                        None,
                    )
                })?;
                targets.push(PortName::parse(t).map_err(in_ctx)?);
            }
            connections.push((from, targets));
        }
        let mut parameters = vec![];
        for (k, val) in obj("parameters")? {
            parameters.push((PortName::parse(&k).map_err(in_ctx)?, val));
        }
        Ok(MultiModel {
            fmus,
            connections,
            parameters,
        })
    }
}

/// An attack rerouting `from -> to` through the model's attack automaton.
#[derive(Clone, Debug, PartialEq)]
pub struct AttackSpec {
    /// Instance name in the results: `{name}.name.output`.
    pub name: String,
    pub from: String,
    pub to: String,
    pub kind: AttackKind,
    pub semantics: AttackSemantics,
    pub attack_time: f64,
    pub period: f64,
    /// Last active time of a window attack (default: the end time).
    pub end: Option<f64>,
    pub value: f64,
}

/// Where a value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Src {
    /// Output slot `slot` (of wire type `kind`) of instance `inst`.
    Out {
        inst: usize,
        kind: VarKind,
        slot: usize,
    },
    Attack(usize),
}

/// The outputs of one instance, fetched in one call per type.
#[derive(Default)]
struct Outputs {
    real_vr: Vec<u32>,
    /// Variable names of the Real outputs (for errors).
    real_name: Vec<String>,
    real: Vec<f64>,
    int_vr: Vec<u32>,
    int: Vec<i32>,
    bool_vr: Vec<u32>,
    boolean: Vec<i32>,
}

/// The inputs of one instance, set in one call per type.
#[derive(Default)]
struct Inputs {
    real_vr: Vec<u32>,
    real_src: Vec<Src>,
    real: Vec<f64>,
    int_vr: Vec<u32>,
    int_src: Vec<Src>,
    int: Vec<i32>,
    bool_vr: Vec<u32>,
    bool_src: Vec<Src>,
    boolean: Vec<i32>,
}

struct NativeAttack {
    spec: AttackSpec,
    automaton: Automaton,
    input: Src,
    output: f64,
}

/// A column of the results.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub kind: VarKind,
}

/// Receives the results row by row (as Maestro writes its CSV).
pub trait Sink {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error>;
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error>;
}

/// Writes Maestro's CSV: `time,step-size,{FMU}.instance.port,...`.
pub struct CsvSink<W: Write> {
    out: W,
    kinds: Vec<VarKind>,
    line: String,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            kinds: vec![],
            line: String::new(),
        }
    }
    pub fn into_inner(self) -> W {
        self.out
    }
    pub fn flush(&mut self) -> Result<(), Error> {
        self.out
            .flush()
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
}

/// A double as Maestro (Java) prints it: shortest round-trip, always with a point.
pub fn fmt_real(x: f64) -> String {
    format!("{x:?}")
}

impl<W: Write> Sink for CsvSink<W> {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error> {
        self.kinds = columns.iter().map(|c| c.kind).collect();
        let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
        writeln!(self.out, "time,step-size,{}", names.join(","))
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error> {
        use std::fmt::Write as _;
        self.line.clear();
        let _ = write!(self.line, "{},{}", fmt_real(t), fmt_real(step));
        for (v, k) in values.iter().zip(&self.kinds) {
            let _ = match k {
                VarKind::Boolean => write!(self.line, ",{}", *v != 0.0),
                VarKind::Integer | VarKind::Enumeration => write!(self.line, ",{}", *v as i64),
                _ => write!(self.line, ",{}", fmt_real(*v)),
            };
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
}

/// Collects the results in memory.
#[derive(Default)]
pub struct Table {
    pub columns: Vec<Column>,
    /// Per row: time, step size, values.
    pub rows: Vec<(f64, f64, Vec<f64>)>,
}

impl Sink for Table {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error> {
        self.rows.push((t, step, values.to_vec()));
        Ok(())
    }
}

extern "C" {
    fn dup(fd: i32) -> i32;
    fn dup2(from: i32, to: i32) -> i32;
}

/// Points file descriptor 1 at stderr for the rest of the process, so that
/// what FMUs print (the authors' controllers printf their gains every step)
/// cannot mix with a report on stdout; returns the original stdout.
pub fn fmu_stdout_to_stderr() -> Result<std::fs::File, Error> {
    use std::os::fd::FromRawFd;
    std::io::stdout()
        .flush()
        .map_err(|e| Error::new(format!("cannot flush stdout: {e}"), None))?;
    // SAFETY: dup and dup2 only duplicate descriptors; 1 and 2 are open in a
    // CLI process, and the new descriptor is owned by the File returned.
    unsafe {
        let saved = dup(1);
        if saved < 0 || dup2(2, 1) < 0 {
            return Err(Error::new(
                "cannot redirect the FMUs' stdout to stderr",
                None,
            ));
        }
        Ok(std::fs::File::from_raw_fd(saved))
    }
}

/// A library loaded with RTLD_GLOBAL for the rest of the process, so that FMUs
/// loaded later resolve their undefined symbols against it. PythonFMU's Linux
/// binaries need this for libpython (they do not link it; PythonFMU issue #202).
pub struct Preloaded(#[allow(dead_code)] libloading::os::unix::Library);

pub fn preload(path: &Path) -> Result<Preloaded, Error> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading a library runs its initialisers; the user asked for this
    // library to be loaded, and it stays loaded while FMUs may use it.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }
        .map(Preloaded)
        .map_err(|e| Error::new(format!("--preload {}: {e}", path.display()), None))
}

/// Where the FMU files of a multi-model are looked for.
pub fn fmu_path(file: &str, mm_dir: &Path, fmus_dir: Option<&Path>) -> Result<PathBuf, Error> {
    let file = file.strip_prefix("file:").unwrap_or(file);
    let p = Path::new(file);
    let mut candidates = vec![];
    if p.is_absolute() {
        candidates.push(p.to_path_buf());
    } else {
        if let Some(d) = fmus_dir {
            candidates.push(d.join(p));
        }
        candidates.push(mm_dir.join(p));
        // INTO-CPS projects: Multi-models/<mm>/mm.json beside FMUs/.
        if let Some(project) = mm_dir.parent().and_then(|d| d.parent()) {
            candidates.push(project.join("FMUs").join(p));
        }
    }
    candidates
        .iter()
        .find(|c| c.is_file())
        .cloned()
        .ok_or_else(|| {
            let list: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
            Error::new(
                format!("FMU `{file}` not found; looked for {}", list.join(", ")),
                Some("give the folder that holds the FMUs with --fmus DIR".to_string()),
            )
        })
}

/// A multi-model, loaded and ready to run.
pub struct Cosim {
    pub coe: Coe,
    instances: Vec<Instance>,
    outputs: Vec<Outputs>,
    inputs: Vec<Inputs>,
    attacks: Vec<NativeAttack>,
    /// Column sources, in column order.
    columns: Vec<(Column, Src)>,
    params: Vec<(usize, String, Json)>,
    t: f64,
    k: usize,
    row: Vec<f64>,
    /// Collision check on the rows (None once taken).
    watch: Option<Result<platoon::Watch, platoon::NotAPlatoon>>,
}

/// A Real parameter of the instance named `instance`: as the multi-model sets
/// it, else its start value.
fn real_param(instances: &[Instance], mm: &MultiModel, instance: &str, var: &str) -> Option<f64> {
    let set = mm
        .parameters
        .iter()
        .find(|(p, _)| p.instance == instance && p.port == var)
        .and_then(|(_, v)| v.as_f64());
    set.or_else(|| {
        let inst = instances
            .iter()
            .find(|i| i.label.ends_with(&format!("}}.{instance}")))?;
        inst.md.var(var)?.start.as_deref()?.trim().parse().ok()
    })
}

/// Controller i's (length of vehicle i - 1, car i's target gap), ours or the authors'.
fn geometry(instances: &[Instance], mm: &MultiModel) -> platoon::Geometry {
    (1..)
        .map(|i| {
            let ours = format!("cacc{i}");
            let theirs = format!("Controller{i}");
            let len = real_param(instances, mm, &ours, "len")
                .or_else(|| real_param(instances, mm, &theirs, "precVehicleLenght"));
            let d = real_param(instances, mm, &ours, "d")
                .or_else(|| real_param(instances, mm, &theirs, "targetDistance"));
            (len, d)
        })
        .take_while(|g| g.0.is_some() || g.1.is_some())
        .collect()
}

/// The earliest start of an attack: a native one, or a multi-model's `attack_time`.
fn first_attack_time(mm: &MultiModel, attacks: &[AttackSpec]) -> Option<f64> {
    let set = mm
        .parameters
        .iter()
        .filter(|(p, _)| p.port == "attack_time")
        .filter_map(|(_, v)| v.as_f64());
    set.chain(attacks.iter().map(|a| a.attack_time))
        .min_by(f64::total_cmp)
}

fn suggest<'a>(word: &str, names: impl IntoIterator<Item = &'a str>) -> Option<String> {
    platoon_model::error::did_you_mean(word, names).map(|c| format!("did you mean `{c}`?"))
}

/// `--fmus DIR` must be a folder (else every FMU would silently come from elsewhere).
fn check_fmus_dir(dir: Option<&Path>) -> Result<(), Error> {
    match dir {
        Some(d) if !d.is_dir() => Err(Error::new(
            format!(
                "the FMU folder {} does not exist or is not a folder",
                d.display()
            ),
            Some("give the folder that holds the multi-model's .fmu files".to_string()),
        )),
        _ => Ok(()),
    }
}

/// An attack adds a finite value (NaN would silently poison the whole run).
fn check_attack_values(attacks: &[AttackSpec]) -> Result<(), Error> {
    for a in attacks {
        let times = [Some(a.attack_time), Some(a.period), a.end];
        if !a.value.is_finite() || times.iter().flatten().any(|t| !t.is_finite()) {
            return Err(Error::new(
                format!(
                    "attack {} ({} -> {}): its value and times must be finite numbers",
                    a.name, a.from, a.to
                ),
                None,
            ));
        }
    }
    Ok(())
}

/// Instances are implied by mm.json: every instance a connection feeds must
/// also be a connection's source or have a parameter, and (when there are
/// connections) every parameter's instance must be connected. Otherwise a typo
/// (`{Cacc}.cac2.x_prec`) would silently create a new instance.
fn check_instances(mm: &MultiModel) -> Result<(), Error> {
    let sources: Vec<String> = mm.connections.iter().map(|(f, _)| f.label()).collect();
    let targets: Vec<String> = mm
        .connections
        .iter()
        .flat_map(|(_, t)| t.iter().map(PortName::label))
        .collect();
    let params: Vec<String> = mm.parameters.iter().map(|(p, _)| p.label()).collect();
    let mut known: Vec<&str> = sources.iter().chain(&params).map(String::as_str).collect();
    known.sort();
    known.dedup();
    let unknown = |what: String, label: &str, known: &[&str]| {
        let list = known.join(", ");
        let help = suggest(label, known.iter().copied())
            .map(|d| format!("{d} (instances: {list})"))
            .unwrap_or_else(|| format!("the multi-model's instances: {list}"));
        Error::new(what, Some(help))
    };
    for (from, to) in &mm.connections {
        if let Some(t) = to.iter().find(|t| !known.contains(&t.label().as_str())) {
            return Err(unknown(
                format!("connection {from} -> {t}: no instance {} (no connection comes from it and no parameter sets it)", t.label()),
                &t.label(),
                &known,
            ));
        }
    }
    let mut connected: Vec<&str> = sources.iter().chain(&targets).map(String::as_str).collect();
    connected.sort();
    connected.dedup();
    if let Some((p, _)) = mm
        .parameters
        .iter()
        .find(|(p, _)| !connected.is_empty() && !connected.contains(&p.label().as_str()))
    {
        return Err(unknown(
            format!("parameter {p}: no connected instance {}", p.label()),
            &p.label(),
            &connected,
        ));
    }
    Ok(())
}

impl Cosim {
    /// Unpacks and instantiates every instance the multi-model names, checks
    /// every connection, parameter and attack against the FMUs' variables.
    pub fn load(
        mm: &MultiModel,
        mm_dir: &Path,
        fmus_dir: Option<&Path>,
        coe: Coe,
        attacks: &[AttackSpec],
        echo_log: bool,
    ) -> Result<Cosim, Error> {
        coe.check("coe")?;
        check_fmus_dir(fmus_dir)?;
        check_instances(mm)?;
        check_attack_values(attacks)?;
        // Instances, in order of first mention (connections, then parameters).
        let mut labels: Vec<(String, String)> = vec![];
        let mut note = |p: &PortName| {
            if !labels.iter().any(|(k, i)| *k == p.key && *i == p.instance) {
                labels.push((p.key.clone(), p.instance.clone()));
            }
        };
        for (from, to) in &mm.connections {
            note(from);
            to.iter().for_each(&mut note);
        }
        for (p, _) in &mm.parameters {
            note(p);
        }
        let mut paths: BTreeMap<String, PathBuf> = BTreeMap::new();
        let mut instances = vec![];
        for (key, name) in &labels {
            let file = mm.fmus.get(key).ok_or_else(|| {
                Error::new(
                    format!("{key}.{name}: no FMU `{key}` in the multi-model's \"fmus\""),
                    suggest(key, mm.fmus.keys().map(|s| s.as_str())),
                )
            })?;
            let path = match paths.get(key) {
                Some(p) => p.clone(),
                None => {
                    let p = fmu_path(file, mm_dir, fmus_dir)?;
                    paths.insert(key.clone(), p.clone());
                    p
                }
            };
            let label = format!("{key}.{name}");
            let u = fmu::unpack(&path, &label)?;
            instances.push(Instance::new(&label, name, u, echo_log)?);
        }
        let index_of = |p: &PortName| {
            labels
                .iter()
                .position(|(k, i)| *k == p.key && *i == p.instance)
        };
        let var_of =
            |p: &PortName, want: &[&str], role: &str| -> Result<(usize, fmu::ScalarVar), Error> {
                let i = index_of(p)
                    .ok_or_else(|| Error::new(format!("`{p}`: no instance {}", p.label()), None))?;
                let md = &instances[i].md;
                let v = md.var(&p.port).ok_or_else(|| {
                    let mut names: Vec<&str> = md.vars.iter().map(|v| v.name.as_str()).collect();
                    names.sort();
                    Error::new(
                        format!(
                            "`{p}`: {} ({}) has no variable `{}`",
                            p.label(),
                            md.model_name,
                            p.port
                        ),
                        suggest(&p.port, names.iter().copied())
                            .or_else(|| Some(format!("its variables: {}", names.join(", ")))),
                    )
                })?;
                if !want.is_empty() && !want.contains(&v.causality.as_str()) {
                    return Err(Error::new(
                        format!(
                            "`{p}` is a {} variable; a connection's {role} must be {}",
                            v.causality,
                            want.join(" or ")
                        ),
                        None,
                    ));
                }
                Ok((i, v.clone()))
            };
        // Every output of every instance is fetched (and logged, as Maestro does).
        let mut outputs: Vec<Outputs> = (0..instances.len()).map(|_| Outputs::default()).collect();
        let mut columns: Vec<(Column, Src)> = vec![];
        let mut out_src: BTreeMap<(usize, u32, VarKind), Src> = BTreeMap::new();
        for (i, inst) in instances.iter().enumerate() {
            for v in inst.md.vars.iter().filter(|v| v.causality == "output") {
                let o = &mut outputs[i];
                let kind = v.kind.wire();
                let slot = match kind {
                    VarKind::Real => {
                        o.real_vr.push(v.vr);
                        o.real_name.push(v.name.clone());
                        o.real.push(0.0);
                        o.real.len() - 1
                    }
                    VarKind::Integer => {
                        o.int_vr.push(v.vr);
                        o.int.push(0);
                        o.int.len() - 1
                    }
                    VarKind::Boolean => {
                        o.bool_vr.push(v.vr);
                        o.boolean.push(0);
                        o.boolean.len() - 1
                    }
                    _ => continue,
                };
                let src = Src::Out {
                    inst: i,
                    kind,
                    slot,
                };
                out_src.insert((i, v.vr, kind), src);
                columns.push((
                    Column {
                        name: format!("{}.{}", inst.label, v.name),
                        kind: v.kind,
                    },
                    src,
                ));
            }
        }
        // Inputs and where each is fed from.
        let mut feeds: BTreeMap<(usize, String), (Src, PortName)> = BTreeMap::new();
        let mut input_vars: BTreeMap<(usize, String), fmu::ScalarVar> = BTreeMap::new();
        for (from, targets) in &mm.connections {
            let (fi, fv) = var_of(from, &["output"], "source")?;
            let src = *out_src.get(&(fi, fv.vr, fv.kind.wire())).ok_or_else(|| {
                Error::new(
                    format!("`{from}` is a {} output; connections carry Real, Integer and Boolean values", fv.kind.name()),
                    None,
                )
            })?;
            for to in targets {
                let (ti, tv) = var_of(to, &["input"], "target")?;
                if tv.kind.wire() != fv.kind.wire() {
                    return Err(Error::new(
                        format!(
                            "`{from}` ({}) cannot feed `{to}` ({})",
                            fv.kind.name(),
                            tv.kind.name()
                        ),
                        None,
                    ));
                }
                if let Some((_, other)) = feeds.get(&(ti, tv.name.clone())) {
                    return Err(Error::new(
                        format!("`{to}` is fed twice: by `{other}` and by `{from}`"),
                        None,
                    ));
                }
                feeds.insert((ti, tv.name.clone()), (src, from.clone()));
                input_vars.insert((ti, tv.name.clone()), tv);
            }
        }
        // Attacks: reroute one existing connection each, natively.
        let mut native: Vec<NativeAttack> = vec![];
        for a in attacks {
            let from = PortName::parse(&a.from)?;
            let to = PortName::parse(&a.to)?;
            let (fi, fv) = var_of(&from, &["output"], "source")?;
            let (ti, tv) = var_of(&to, &["input"], "target")?;
            if fv.kind != VarKind::Real {
                return Err(Error::new(
                    format!("attack on `{from}`: only Real connections can be attacked"),
                    None,
                ));
            }
            let Some((cur, cur_from)) = feeds.get(&(ti, tv.name.clone())).cloned() else {
                return Err(Error::new(
                    format!(
                        "attack {} -> {}: `{to}` is not connected in the multi-model",
                        a.from, a.to
                    ),
                    Some(
                        "attack an existing connection (see \"connections\" in mm.json)"
                            .to_string(),
                    ),
                ));
            };
            // Fed by `from` directly, or through earlier attacks on the same link.
            let original = out_src.get(&(fi, fv.vr, VarKind::Real)).copied();
            let ok = Some(cur) == original
                || matches!(cur, Src::Attack(k) if native[k].spec.from == a.from);
            if !ok {
                return Err(Error::new(
                    format!(
                        "there is no connection {} -> {}: `{to}` is fed by `{cur_from}`",
                        a.from, a.to
                    ),
                    Some(format!(
                        "attack an existing connection, e.g. \"{cur_from} -> {to}\""
                    )),
                ));
            }
            let j = native.len();
            let timing = Timing {
                kind: a.kind,
                semantics: a.semantics,
                attack_time: a.attack_time,
                period: a.period,
                end: a.end.unwrap_or(coe.end),
                h: coe.h,
            };
            native.push(NativeAttack {
                spec: a.clone(),
                automaton: Automaton::new(timing),
                input: cur,
                output: 0.0,
            });
            feeds.insert((ti, tv.name.clone()), (Src::Attack(j), from.clone()));
            columns.push((
                Column {
                    name: format!("{{{}}}.{}.output", a.name, a.name),
                    kind: VarKind::Real,
                },
                Src::Attack(j),
            ));
        }
        let mut inputs: Vec<Inputs> = (0..instances.len()).map(|_| Inputs::default()).collect();
        for ((ti, name), (src, _)) in &feeds {
            let v = &input_vars[&(*ti, name.clone())];
            let inp = &mut inputs[*ti];
            match v.kind.wire() {
                VarKind::Real => {
                    inp.real_vr.push(v.vr);
                    inp.real_src.push(*src);
                    inp.real.push(0.0);
                }
                VarKind::Integer => {
                    inp.int_vr.push(v.vr);
                    inp.int_src.push(*src);
                    inp.int.push(0);
                }
                _ => {
                    inp.bool_vr.push(v.vr);
                    inp.bool_src.push(*src);
                    inp.boolean.push(0);
                }
            }
        }
        let mut params = vec![];
        for (p, val) in &mm.parameters {
            let (i, _) = var_of(p, &[], "")?;
            params.push((i, p.port.clone(), val.clone()));
        }
        columns.sort_by(|a, b| a.0.name.cmp(&b.0.name));
        let n = columns.len();
        let cols: Vec<Column> = columns.iter().map(|c| c.0.clone()).collect();
        let watch = platoon::Watch::new(
            &cols,
            coe.h,
            coe.steps(),
            &geometry(&instances, mm),
            first_attack_time(mm, attacks),
        );
        Ok(Cosim {
            watch: Some(watch),
            coe,
            instances,
            outputs,
            inputs,
            attacks: native,
            columns,
            params,
            t: coe.start,
            k: 0,
            row: vec![0.0; n],
        })
    }

    pub fn columns(&self) -> Vec<Column> {
        self.columns.iter().map(|c| c.0.clone()).collect()
    }

    pub fn instances(&self) -> Vec<(String, String)> {
        self.instances
            .iter()
            .map(|i| (i.label.clone(), i.md.model_name.clone()))
            .collect()
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn step_index(&self) -> usize {
        self.k
    }

    /// Sets one variable of instance `i`; `what` names it in errors ("parameter").
    fn set_param(&mut self, i: usize, port: &str, val: &Json, what: &str) -> Result<(), Error> {
        let inst = &mut self.instances[i];
        let v = inst
            .md
            .var(port)
            .cloned()
            .ok_or_else(|| Error::new("internal: lost variable", None))?;
        let label = inst.label.clone();
        let bad = |want: &str| {
            Error::new(
                format!(
                    "{what} `{label}.{port}` is {}; {val} is not {want}",
                    v.kind.name()
                ),
                None,
            )
        };
        let ctx = |e: Error| Error::new(format!("{what} {label}.{port}: {}", e.message), e.help);
        match v.kind {
            VarKind::Real => {
                let x = val.as_f64().ok_or_else(|| bad("a number"))?;
                inst.set_real(&[v.vr], &[x]).map_err(ctx)
            }
            VarKind::Integer | VarKind::Enumeration => {
                let x = val
                    .as_i64()
                    .or_else(|| val.as_f64().filter(|x| x.fract() == 0.0).map(|x| x as i64))
                    .or_else(|| val.as_bool().map(|b| b as i64))
                    .and_then(|x| i32::try_from(x).ok())
                    .ok_or_else(|| bad("an integer"))?;
                inst.set_integer(&[v.vr], &[x]).map_err(ctx)
            }
            VarKind::Boolean => {
                let b = val
                    .as_bool()
                    .or_else(|| val.as_f64().map(|x| x != 0.0))
                    .ok_or_else(|| bad("a boolean"))?;
                inst.set_boolean(&[v.vr], &[b as i32]).map_err(ctx)
            }
            VarKind::String => {
                let s = val.as_str().ok_or_else(|| bad("a string"))?;
                inst.set_string(v.vr, s).map_err(ctx)
            }
        }
    }

    /// Sets the start value of every variable of every instance that takes one
    /// in `phase` (see [`start`]), except those the multi-model sets.
    fn apply_starts(
        &mut self,
        phase: start::Phase,
        params: &[(usize, String, Json)],
    ) -> Result<(), Error> {
        for i in 0..self.instances.len() {
            let inst = &self.instances[i];
            let list = start::starts(&inst.md, phase).map_err(|e| {
                Error::new(
                    format!("{}: {e}", inst.label),
                    Some("fix the FMU's modelDescription.xml, or set that variable in the multi-model's \"parameters\"".to_string()),
                )
            })?;
            for (name, val) in list {
                if !params.iter().any(|(j, p, _)| *j == i && *p == name) {
                    self.set_param(i, &name, &val, "start value of")?;
                }
            }
        }
        Ok(())
    }

    /// Fails on the first NaN or infinite Real output (in column order of instances).
    fn check_finite(&self) -> Result<(), CosimError> {
        for (inst, o) in self.instances.iter().zip(&self.outputs) {
            if let Some(j) = o.real.iter().position(|x| !x.is_finite()) {
                return Err(CosimError::NonFinite {
                    instance: inst.label.clone(),
                    variable: o.real_name[j].clone(),
                    value: o.real[j],
                    time: self.t,
                    step: self.k,
                });
            }
        }
        Ok(())
    }

    fn get_outputs(&mut self) -> Result<(), Error> {
        for (inst, o) in self.instances.iter_mut().zip(self.outputs.iter_mut()) {
            inst.get_real(&o.real_vr, &mut o.real)?;
            inst.get_integer(&o.int_vr, &mut o.int)?;
            inst.get_boolean(&o.bool_vr, &mut o.boolean)?;
        }
        Ok(())
    }

    fn value(&self, s: Src) -> f64 {
        match s {
            Src::Out { inst, kind, slot } => {
                let o = &self.outputs[inst];
                match kind {
                    VarKind::Real => o.real[slot],
                    VarKind::Integer => o.int[slot] as f64,
                    _ => o.boolean[slot] as f64,
                }
            }
            Src::Attack(j) => self.attacks[j].output,
        }
    }

    fn set_inputs(&mut self) -> Result<(), Error> {
        for i in 0..self.instances.len() {
            let mut inp = std::mem::take(&mut self.inputs[i]);
            for (v, s) in inp.real.iter_mut().zip(&inp.real_src) {
                *v = self.value(*s);
            }
            for (v, s) in inp.int.iter_mut().zip(&inp.int_src) {
                *v = self.value(*s) as i32;
            }
            for (v, s) in inp.boolean.iter_mut().zip(&inp.bool_src) {
                *v = self.value(*s) as i32;
            }
            let inst = &mut self.instances[i];
            let r = inst
                .set_real(&inp.real_vr, &inp.real)
                .and_then(|_| inst.set_integer(&inp.int_vr, &inp.int))
                .and_then(|_| inst.set_boolean(&inp.bool_vr, &inp.boolean));
            self.inputs[i] = inp;
            r?;
        }
        Ok(())
    }

    fn emit(&mut self, sink: &mut dyn Sink, step: f64) -> Result<(), Error> {
        for c in 0..self.columns.len() {
            self.row[c] = self.value(self.columns[c].1);
        }
        if let Some(Ok(w)) = &mut self.watch {
            w.observe(self.k, &self.row);
        }
        sink.row(self.t, step, &self.row)
    }

    /// Initialises every instance and writes the row at the start time.
    pub fn initialize(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        sink.header(&self.columns())?;
        let (start, end) = (self.coe.start, self.coe.end);
        for inst in &mut self.instances {
            inst.setup_experiment(start, Some(end))?;
        }
        let params = std::mem::take(&mut self.params);
        self.apply_starts(start::Phase::Instantiated, &params)?;
        for (i, port, val) in &params {
            self.set_param(*i, port, val, "parameter")?;
        }
        for inst in &mut self.instances {
            inst.enter_initialization_mode()?;
        }
        self.apply_starts(start::Phase::Initialization, &params)?;
        self.get_outputs()?;
        self.set_inputs()?;
        for inst in &mut self.instances {
            inst.exit_initialization_mode()?;
        }
        self.get_outputs()?;
        self.t = start;
        self.k = 0;
        self.emit(sink, 0.0)?;
        self.check_finite()
    }

    /// One step of the Jacobi master: inputs from the outputs at t, every
    /// instance and attack steps, outputs at t + h.
    pub fn step(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        let h = self.coe.h;
        self.set_inputs()?;
        for j in 0..self.attacks.len() {
            let input = self.value(self.attacks[j].input);
            let a = &mut self.attacks[j];
            let active = a.automaton.tick();
            a.output = platoon_model::step::alter(&input, active.then_some(a.spec.value));
        }
        let t = self.t;
        for inst in &mut self.instances {
            inst.do_step(t, h)?;
        }
        // Maestro accumulates time.
        self.t += h;
        self.k += 1;
        self.get_outputs()?;
        self.emit(sink, h)?;
        self.check_finite()
    }

    /// Runs from start to end time; stops at the first error (rows so far are in the sink).
    pub fn run(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        self.initialize(sink)?;
        for _ in 0..self.coe.steps() {
            self.step(sink)?;
        }
        for inst in &mut self.instances {
            inst.terminate()?;
        }
        Ok(())
    }

    /// Collisions, minimum gaps and spacing errors of the rows so far (as
    /// `platoon simulate` reports them), with the platoon's model; or why the
    /// multi-model's cars were not recognised. Once.
    pub fn platoon_summary(&mut self) -> Result<(Model, Summary), platoon::NotAPlatoon> {
        let w = self
            .watch
            .take()
            .unwrap_or(Err(platoon::NotAPlatoon::Taken))?;
        let model = w.model.clone();
        let s = w
            .finish()
            .map_err(|e| platoon::NotAPlatoon::Model(e.to_string()))?;
        Ok((model, s))
    }

    /// The latest row: column name and value.
    pub fn last_row(&self) -> Vec<(String, f64)> {
        self.columns
            .iter()
            .zip(&self.row)
            .map(|(c, v)| (c.0.name.clone(), *v))
            .collect()
    }
}
