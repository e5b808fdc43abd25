//! Loading a multi-model: its instances (each unpacked from its FMU and
//! instantiated), their wiring and parameters, checked against the FMUs'
//! variables, into a [`Cosim`] ready to run.

use super::checks::{check_attack_values, check_fmus_dir, check_instances};
use super::fmu::{self, Instance};
use super::wiring::{self, Vars};
use super::{platoon, suggest, AttackSpec, Coe, Column, Cosim, MultiModel, PortName};
use crate::Error;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// Instances, in order of first mention (connections, then parameters): `(key, instance)`.
fn instance_labels(mm: &MultiModel) -> Vec<(String, String)> {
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
    labels
}

/// Unpacks and instantiates every instance (each from its own copy of its FMU).
fn instantiate(
    mm: &MultiModel,
    labels: &[(String, String)],
    mm_dir: &Path,
    fmus_dir: Option<&Path>,
    echo_log: bool,
) -> Result<Vec<Instance>, Error> {
    let mut paths: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut instances = vec![];
    for (key, name) in labels {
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
    Ok(instances)
}

/// The multi-model's parameters: instance, variable name, value.
fn parameters(mm: &MultiModel, vars: &Vars) -> Result<Vec<(usize, String, Json)>, Error> {
    let mut params = vec![];
    for (p, val) in &mm.parameters {
        let (i, _) = vars.var(p, &[], "")?;
        params.push((i, p.port.clone(), val.clone()));
    }
    Ok(params)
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
        let labels = instance_labels(mm);
        let instances = instantiate(mm, &labels, mm_dir, fmus_dir, echo_log)?;
        let vars = Vars {
            labels: &labels,
            instances: &instances,
        };
        let (outputs, mut columns, out_src) = wiring::outputs(&instances);
        let (mut feeds, input_vars) = wiring::connections(mm, &vars, &out_src)?;
        let native =
            wiring::reroute_attacks(attacks, coe, &vars, &out_src, &mut feeds, &mut columns)?;
        let inputs = wiring::inputs(instances.len(), &feeds, &input_vars);
        let params = parameters(mm, &vars)?;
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
}
