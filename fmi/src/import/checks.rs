//! Checks of a multi-model and its attacks made before any FMU is loaded.

use super::{AttackSpec, MultiModel, PortName};
use crate::Error;
use std::path::Path;

/// "did you mean `..`?" for the closest of `names`, if one is close.
pub(super) fn suggest<'a>(word: &str, names: impl IntoIterator<Item = &'a str>) -> Option<String> {
    platoon_model::error::did_you_mean(word, names).map(|c| format!("did you mean `{c}`?"))
}

/// `--fmus DIR` must be a folder (else every FMU would silently come from elsewhere).
pub(super) fn check_fmus_dir(dir: Option<&Path>) -> Result<(), Error> {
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
pub(super) fn check_attack_values(attacks: &[AttackSpec]) -> Result<(), Error> {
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
pub(super) fn check_instances(mm: &MultiModel) -> Result<(), Error> {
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
