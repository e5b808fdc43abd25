//! What a co-simulation is given: `coe.json` ([`Coe`]), `mm.json`
//! ([`MultiModel`], its port names [`PortName`]) and the attacks to reroute
//! connections through ([`AttackSpec`]).

use crate::Error;
use platoon_model::attack::{AttackKind, AttackSemantics};
use serde_json::Value as Json;
use std::collections::BTreeMap;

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
