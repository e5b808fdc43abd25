//! The start values the master applies before initialisation (as Maestro does).
//!
//! FMI 2.0 (section 2.2.7, attribute `start`) says an FMU holds its start
//! values itself after fmi2Instantiate ("calling fmi2SetXXX to set start
//! values is only necessary, if a different value as stored in the xml file is
//! desired"). Some FMUs do not (the authors' PVSio-web controllers leave their
//! parameters uninitialised and compute NaN), so the master sets them anyway:
//! every parameter with a start (variability fixed or tunable) in the
//! Instantiated state, where FMI 2.0 allows setting variables with initial =
//! exact or approx (every parameter's initial is exact); every input with a
//! start in Initialization Mode, where FMI 2.0 allows setting inputs.

use super::fmu::{ModelDescription, ScalarVar, VarKind};
use serde_json::Value as Json;

/// When a start value is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Before fmi2EnterInitializationMode: parameters.
    Instantiated,
    /// After fmi2EnterInitializationMode, before the first exchange: inputs.
    Initialization,
}

/// A start value that is not a value of its variable's type.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "variable `{variable}` has start=\"{start}\" in modelDescription.xml, which is not a {kind}"
)]
pub struct BadStart {
    pub variable: String,
    pub start: String,
    pub kind: &'static str,
}

/// Whether `v`'s start value is applied in `phase`.
pub fn applies(v: &ScalarVar, phase: Phase) -> bool {
    if v.start.is_none() {
        return false;
    }
    match phase {
        Phase::Instantiated => {
            v.causality == "parameter"
                && matches!(v.variability.as_str(), "fixed" | "tunable")
                && !matches!(v.initial.as_deref(), Some("calculated"))
        }
        Phase::Initialization => v.causality == "input",
    }
}

/// The start value of `v` as the JSON value a multi-model parameter would be.
pub fn value(v: &ScalarVar) -> Result<Json, BadStart> {
    let text = v.start.as_deref().unwrap_or("").trim();
    let bad = || BadStart {
        variable: v.name.clone(),
        start: text.to_string(),
        kind: v.kind.name(),
    };
    match v.kind {
        VarKind::Real => text
            .parse::<f64>()
            .ok()
            .and_then(|x| serde_json::Number::from_f64(x).map(Json::Number))
            .ok_or_else(bad),
        VarKind::Integer | VarKind::Enumeration => text
            .parse::<i32>()
            .map(|x| Json::from(x as i64))
            .map_err(|_| bad()),
        VarKind::Boolean => match text {
            "true" | "1" => Ok(Json::Bool(true)),
            "false" | "0" => Ok(Json::Bool(false)),
            _ => Err(bad()),
        },
        VarKind::String => Ok(Json::String(text.to_string())),
    }
}

/// Every variable whose start value is applied in `phase`, with that value.
pub fn starts(md: &ModelDescription, phase: Phase) -> Result<Vec<(String, Json)>, BadStart> {
    md.vars
        .iter()
        .filter(|v| applies(v, phase))
        .map(|v| Ok((v.name.clone(), value(v)?)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(causality: &str, variability: &str, kind: VarKind, start: Option<&str>) -> ScalarVar {
        ScalarVar {
            name: "p".into(),
            vr: 1,
            kind,
            causality: causality.into(),
            variability: variability.into(),
            initial: None,
            start: start.map(str::to_string),
        }
    }

    #[test]
    fn parameters_before_and_inputs_in_initialisation() {
        let p = var("parameter", "fixed", VarKind::Real, Some("0.5"));
        assert!(applies(&p, Phase::Instantiated));
        assert!(!applies(&p, Phase::Initialization));
        let i = var("input", "continuous", VarKind::Real, Some("0"));
        assert!(applies(&i, Phase::Initialization));
        assert!(!applies(&i, Phase::Instantiated));
        for skip in [
            var("parameter", "constant", VarKind::Real, Some("1")),
            var("parameter", "fixed", VarKind::Real, None),
            var("calculatedParameter", "fixed", VarKind::Real, Some("1")),
            var("local", "continuous", VarKind::Real, Some("1")),
        ] {
            assert!(!applies(&skip, Phase::Instantiated), "{skip:?}");
            assert!(!applies(&skip, Phase::Initialization), "{skip:?}");
        }
    }

    #[test]
    fn start_values_by_type() {
        let v = |k, s| value(&var("parameter", "fixed", k, Some(s)));
        assert_eq!(v(VarKind::Real, "0.2"), Ok(Json::from(0.2)));
        assert_eq!(v(VarKind::Integer, "3"), Ok(Json::from(3)));
        assert_eq!(v(VarKind::Boolean, "true"), Ok(Json::Bool(true)));
        assert_eq!(v(VarKind::String, "a b"), Ok(Json::from("a b")));
        let e = v(VarKind::Real, "fast").unwrap_err();
        assert!(e.to_string().contains("start=\"fast\""), "{e}");
        assert!(v(VarKind::Real, "nan").is_err(), "NaN is no JSON number");
        assert!(v(VarKind::Integer, "1.5").is_err());
    }
}
