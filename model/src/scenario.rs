//! Scenario files: TOML read with serde (`deny_unknown_fields`), `--set`
//! overrides, and compilation into a validated [`Model`].
//!
//! Every error names the file, line and column (or the `--set` key), what was
//! expected and what was found.

use crate::attack::{AttackKind, AttackSemantics, Schedule, Timing};
use crate::error::{did_you_mean, Origin, ScenarioError, SourceMap};
use crate::model::*;
use crate::property::fmt_num;
use serde::de::{self, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;
use toml::de::{DeArray, DeTable, DeValue};
use toml::Spanned;

/// Largest platoon we accept: the output vector and per-car tables stay small.
pub const MAX_FOLLOWERS: usize = 100_000;
/// Largest number of steps (a schedule bit per step and attack, a sine per step).
pub const MAX_STEPS: usize = 100_000_000;
pub const MAX_ATTACKS: usize = 1_000;
/// Largest steps x attacks: the attack schedules are built at load time (about
/// half a second and 12.5 MB per 1e8 attack-steps in a release build).
pub const MAX_ATTACK_STEPS: usize = 100_000_000;

type S<T> = Spanned<T>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<S<String>>,
    description: Option<String>,
    h: Option<S<f64>>,
    #[serde(rename = "T", alias = "horizon")]
    horizon: Option<S<f64>>,
    // Named choices are read as strings and matched in `Ctx::choice`: serde's
    // own enum errors for a non-string ("wanted string or table") say nothing useful.
    master: Option<S<String>>,
    integrator: Option<S<String>>,
    precision: Option<S<String>>,
    wiring: Option<S<String>>,
    leader: Option<S<RawLeader>>,
    followers: Option<S<RawFollowers>>,
    car: Option<Vec<S<RawCar>>>,
    gains: Option<S<RawGains>>,
    limits: Option<S<RawLimits>>,
    connections: Option<Vec<S<String>>>,
    attack: Option<Vec<S<RawAttack>>>,
    broken: Option<S<RawBroken>>,
    property: Option<Vec<S<RawProperty>>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum Wiring {
    /// The authors' multi-model wiring (model.md).
    Authors,
    /// No connection but those listed: every input must be connected explicitly.
    None,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLeader {
    x0: Option<S<RawParam>>,
    v0: Option<S<RawParam>>,
    length: Option<S<f64>>,
    profile: Option<S<RawProfile>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum ProfileKind {
    Sine,
    Constant,
    Piecewise,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    kind: S<String>,
    amplitude: Option<S<RawParam>>,
    frequency: Option<S<f64>>,
    phase: Option<S<f64>>,
    offset: Option<S<RawParam>>,
    accel: Option<S<RawAccel>>,
    times: Option<S<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFollowers {
    count: Option<S<i64>>,
    x0: Option<S<f64>>,
    spacing: Option<S<f64>>,
    v0: Option<S<RawParam>>,
    length: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCar {
    x0: Option<S<RawParam>>,
    v0: Option<S<RawParam>>,
    length: Option<S<f64>>,
    gains: Option<S<RawGains>>,
}

#[derive(Debug, Default, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct RawGains {
    #[serde(rename = "C1", alias = "c1")]
    c1: Option<S<f64>>,
    xi: Option<S<f64>>,
    wn: Option<S<f64>>,
    a1: Option<S<f64>>,
    a2: Option<S<f64>>,
    a3: Option<S<f64>>,
    a4: Option<S<f64>>,
    a5: Option<S<f64>>,
    d: Option<S<f64>>,
    len: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    accel_min: Option<S<f64>>,
    accel_max: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAttack {
    name: Option<S<String>>,
    on: S<String>,
    kind: Option<S<String>>,
    semantics: Option<S<String>>,
    #[serde(alias = "start")]
    attack_time: Option<S<RawParam>>,
    period: Option<S<f64>>,
    end: Option<S<f64>>,
    value: Option<S<RawValue>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBroken {
    window: Option<S<f64>>,
    tolerance: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProperty {
    name: S<String>,
    formula: S<String>,
}

/// A number, or an interval `[lo, hi]` of possible values.
#[derive(Debug, Clone, Copy)]
struct RawParam(Param);

/// `value = 14`, `value = [0, 14]`, or `value = { each_step = [lo, hi] }`.
#[derive(Debug, Clone)]
enum RawValue {
    Param(Param),
    EachStep(f64, f64),
}

/// A piecewise profile's accelerations (a list), or a constant profile's (a number).
#[derive(Debug, Clone)]
enum RawAccel {
    One(Param),
    Many(Vec<f64>),
}

fn interval_from_seq<'de, A: SeqAccess<'de>>(mut seq: A) -> Result<(f64, f64), A::Error> {
    let lo: f64 = seq
        .next_element()?
        .ok_or_else(|| de::Error::custom("an interval needs two numbers [lo, hi], found []"))?;
    let hi: f64 = seq
        .next_element()?
        .ok_or_else(|| de::Error::custom("an interval needs two numbers [lo, hi], found one"))?;
    if seq.next_element::<IgnoredAny>()?.is_some() {
        return Err(de::Error::custom(
            "an interval has exactly two numbers [lo, hi], found more",
        ));
    }
    Ok((lo, hi))
}

impl<'de> Deserialize<'de> for RawParam {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawParam;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an interval [lo, hi]")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RawParam, A::Error> {
                let (lo, hi) = interval_from_seq(seq)?;
                Ok(RawParam(Param::Range(lo, hi)))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawValue {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number, an interval [lo, hi], or { each_step = [lo, hi] }")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RawValue, A::Error> {
                let (lo, hi) = interval_from_seq(seq)?;
                Ok(RawValue::Param(Param::Range(lo, hi)))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawValue, A::Error> {
                struct Pair(f64, f64);
                impl<'de> Deserialize<'de> for Pair {
                    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                        struct PV;
                        impl<'de> Visitor<'de> for PV {
                            type Value = Pair;
                            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                                f.write_str("an interval [lo, hi]")
                            }
                            fn visit_seq<A: SeqAccess<'de>>(
                                self,
                                seq: A,
                            ) -> Result<Pair, A::Error> {
                                let (lo, hi) = interval_from_seq(seq)?;
                                Ok(Pair(lo, hi))
                            }
                        }
                        d.deserialize_seq(PV)
                    }
                }
                let mut out = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "each_step" {
                        return Err(de::Error::unknown_field(&key, &["each_step"]));
                    }
                    let Pair(lo, hi) = map.next_value()?;
                    out = Some(RawValue::EachStep(lo, hi));
                }
                out.ok_or_else(|| de::Error::missing_field("each_step"))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawAccel {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawAccel;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number (constant profile) or a list of numbers (piecewise profile)")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAccel, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(RawAccel::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Reads a scenario from TOML text, applying `--set KEY=VALUE` overrides.
pub fn load(
    source_name: &str,
    text: &str,
    overrides: &[(String, String)],
) -> Result<Model, ScenarioError> {
    let mut map = SourceMap::new(source_name, text);
    // Override values live after the file in one arena, so every span maps back to its origin.
    let mut arena = String::from(text);
    let mut ranges = Vec::with_capacity(overrides.len());
    for (key, value) in overrides {
        let value = normalise_value(value);
        if value.is_empty() {
            return Err(ScenarioError {
                source_name: source_name.to_string(),
                origin: Origin::Set { key: key.clone() },
                field: None,
                message: "the value is empty".into(),
                help: Some(format!("write {key}=VALUE")),
            });
        }
        let start = map.add_override(key, value.len());
        arena.push('\n');
        debug_assert_eq!(arena.len(), start);
        arena.push_str(&value);
        ranges.push(start..start + value.len());
    }
    let mut root = DeTable::parse(&arena[..text.len()]).map_err(|e| toml_error(&map, e))?;
    check_aliases(&map, root.get_ref())?;
    for ((key, _), r) in overrides.iter().zip(ranges) {
        apply_override(&map, root.get_mut(), key, &arena[r.clone()], r)?;
    }
    check_shapes(&map, root.get_ref())?;
    let raw = RawScenario::deserialize(toml::de::Deserializer::from(root))
        .map_err(|e| toml_error(&map, e))?;
    compile(raw, &map)
}

/// Tables must be tables: serde would read `leader = [1, 2]` as a struct by
/// position, and say "invalid length 2, expected struct RawLeader".
fn check_shapes(map: &SourceMap, root: &DeTable) -> Result<(), ScenarioError> {
    fn article(v: &DeValue) -> String {
        let t = v.type_str();
        let a = if t.starts_with(['a', 'i']) { "an" } else { "a" };
        format!("{a} {t}")
    }
    let table = |v: &Spanned<DeValue>, field: &str, help: &str| {
        if v.get_ref().is_table() {
            Ok(())
        } else {
            Err(map.error(
                Some(v.span()),
                Some(field.to_string()),
                format!("expected a table, found {}", article(v.get_ref())),
                Some(help.to_string()),
            ))
        }
    };
    for key in ["leader", "followers", "gains", "limits", "broken"] {
        if let Some(v) = root.get(key) {
            table(v, key, &format!("write a [{key}] table"))?;
        }
    }
    let profile = root
        .get("leader")
        .and_then(|l| l.get_ref().as_table())
        .and_then(|l| l.get("profile"));
    if let Some(p) = profile {
        table(
            p,
            "leader.profile",
            "write profile = { kind = \"sine\", amplitude = 1.2, frequency = 0.05 }",
        )?;
    }
    for key in ["car", "attack", "property"] {
        let Some(v) = root.get(key) else { continue };
        let Some(items) = v.get_ref().as_array() else {
            return Err(map.error(
                Some(v.span()),
                Some(key.to_string()),
                format!(
                    "expected [[{key}]] tables (an array of tables), found {}",
                    article(v.get_ref())
                ),
                Some(format!("write one [[{key}]] table per {key}")),
            ));
        };
        for (i, item) in items.iter().enumerate() {
            let field = format!("{key}[{}]", i + 1);
            table(item, &field, &format!("each {key} is a [[{key}]] table"))?;
            if key == "car" {
                if let Some(g) = item.get_ref().get("gains") {
                    table(
                        g,
                        &format!("car{}.gains", i + 1),
                        "write a [car.gains] table after the [[car]], or gains = { C1 = 0.5 }",
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// `periodic` is the string "periodic", `.5` the number 0.5: what a shell user means.
fn normalise_value(value: &str) -> String {
    let v = value.trim();
    // What starts like an array, a table or a string was meant as TOML: let its error show.
    if v.is_empty() || v.starts_with(['[', '{', '"', '\'']) || DeValue::parse(v).is_ok() {
        return v.to_string();
    }
    match v.parse::<f64>() {
        Ok(x) => format_float(x),
        Err(_) => toml_string(v),
    }
}

/// `s` as a TOML basic string (Rust's `{:?}` escapes, e.g. `\u{301}`, are not TOML's).
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            ch if ch.is_control() => out.push_str(&format!("\\u{:04X}", ch as u32)),
            ch => out.push(ch),
        }
    }
    out.push('"');
    out
}

fn toml_error(map: &SourceMap, e: toml::de::Error) -> ScenarioError {
    let msg = plain_types(e.message().trim());
    let help = suggestion(&msg).or_else(|| missing_help(&msg));
    // Every error serde reports here carries a span; the file's start is the fallback.
    map.error(Some(e.span().unwrap_or(0..0)), None, msg, help)
}

/// Turns serde's "unknown field `x`, expected one of `a`, `b`" (or variant) into a suggestion.
fn suggestion(msg: &str) -> Option<String> {
    for prefix in ["unknown field `", "unknown variant `"] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            if let Some((word, expected)) = rest.split_once('`') {
                let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
                return match did_you_mean(word, candidates.iter().copied()) {
                    Some(c) => Some(format!("did you mean `{c}`?")),
                    None if prefix.contains("field") => Some(format!(
                        "the fields allowed here are: {}",
                        candidates.join(", ")
                    )),
                    None => Some(format!("use one of: {}", candidates.join(", "))),
                };
            }
        }
    }
    None
}

/// What to write for the required fields serde reports missing.
fn missing_help(msg: &str) -> Option<String> {
    let field = msg.strip_prefix("missing field `")?.strip_suffix('`')?;
    Some(
        match field {
            "on" => "give the connection the attack sits on, e.g. on = \"car1.x -> cacc2.x_prec\"",
            "kind" => "give the profile's kind: \"sine\", \"constant\" or \"piecewise\"",
            "name" => {
                "give the property a name other formulas can refer to, e.g. name = \"safe-gap\""
            }
            "formula" => "give the formula, e.g. formula = \"always gap.car1 > 2\"",
            _ => return None,
        }
        .to_string(),
    )
}

/// serde's Rust type names in TOML's words: "expected f64" is "expected a number".
fn plain_types(msg: &str) -> String {
    let mut m = msg.to_string();
    for (rust, toml) in [
        ("expected f64", "expected a number"),
        ("expected i64", "expected an integer"),
        ("expected a sequence", "expected an array"),
        ("expected a map", "expected a table"),
        ("invalid type: sequence", "invalid type: array"),
        ("invalid type: map", "invalid type: table"),
        (" as i64", ""),
    ] {
        m = m.replace(rust, toml);
    }
    if let Some(at) = m.find("expected struct Raw") {
        m.truncate(at);
        m.push_str("expected a table");
    }
    // TOML integers are 64-bit: serde reports a larger one as an i128 or u64 of the wrong type.
    for wide in [" as i128", " as u64"] {
        if let Some((found, expected)) = m.split_once(wide) {
            let found = found
                .trim_start_matches("invalid type: ")
                .trim_start_matches("invalid value: ");
            let expected = expected.trim_start_matches(", ");
            return format!("{expected}, found {found}, beyond TOML's 64-bit integers");
        }
    }
    if let Some(rest) = m.strip_prefix("invalid value: integer `") {
        if let Some((digits, expected)) = rest.split_once("`, ") {
            if digits.parse::<i64>().is_err() {
                return format!("{expected}, found {digits}, beyond TOML's 64-bit integers");
            }
        }
    }
    m
}

fn shift<'a>(v: &mut Spanned<DeValue<'a>>, base: usize) {
    let span = v.span();
    let span = span.start + base..span.end + base;
    let mut inner = std::mem::replace(v.get_mut(), DeValue::Boolean(false));
    match &mut inner {
        DeValue::Array(a) => {
            for e in a.iter_mut() {
                shift(e, base);
            }
        }
        DeValue::Table(t) => {
            let old = std::mem::take(t);
            for (k, mut val) in old {
                shift(&mut val, base);
                let ks = k.span();
                t.insert(
                    Spanned::new(ks.start + base..ks.end + base, k.into_inner()),
                    val,
                );
            }
        }
        _ => {}
    }
    *v = Spanned::new(span, inner);
}

const ALIASES: [(&str, &str); 2] = [("horizon", "T"), ("start", "attack_time")];

/// A field given under both its names (`T` and `horizon`, `attack_time` and
/// `start`): serde would say "duplicate field `T`" at 1:1; name both, with their lines.
fn check_aliases(map: &SourceMap, root: &DeTable) -> Result<(), ScenarioError> {
    let line = |span: Range<usize>| match map.origin(Some(span)) {
        Origin::File { line, .. } => format!("line {line}"),
        _ => "an override".to_string(),
    };
    let check = |table: &DeTable, prefix: &str| -> Result<(), ScenarioError> {
        for (alias, name) in ALIASES {
            let find = |k: &str| table.iter().find(|(key, _)| key.get_ref().as_ref() == k);
            if let (Some((ka, _)), Some((kn, _))) = (find(alias), find(name)) {
                let (first, second) = if ka.span().start < kn.span().start {
                    ((alias, ka.span()), (name, kn.span()))
                } else {
                    ((name, kn.span()), (alias, ka.span()))
                };
                return Err(map.error(
                    Some(second.1.clone()),
                    None,
                    format!(
                        "both `{prefix}{}` ({}) and `{prefix}{}` ({}) are given; `{alias}` is another name for `{name}`",
                        first.0,
                        line(first.1),
                        second.0,
                        line(second.1)
                    ),
                    Some(format!("keep one of them (`{name}`)")),
                ));
            }
        }
        Ok(())
    };
    check(root, "")?;
    if let Some(attacks) = root.get("attack").and_then(|a| a.get_ref().as_array()) {
        for a in attacks.iter() {
            if let Some(t) = a.get_ref().as_table() {
                check(t, "attack.")?;
            }
        }
    }
    Ok(())
}

fn apply_override<'a>(
    map: &SourceMap,
    root: &mut DeTable<'a>,
    key: &str,
    value: &'a str,
    span: Range<usize>,
) -> Result<(), ScenarioError> {
    let err = |msg: String, help: Option<String>| map.error(Some(span.clone()), None, msg, help);
    let parts: Vec<&str> = key.split('.').collect();
    if key.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(err(
            format!("`{key}` is not a key"),
            Some("write KEY=VALUE with a dotted key, e.g. attack1.value=14 or h=0.01".into()),
        ));
    }
    // The deepest scenario key is car1.gains.C1; bound what a key may build (and later drop).
    if parts.len() > MAX_KEY_DEPTH {
        return Err(err(
            format!(
                "`{key}` has {} parts; no scenario key has more than {MAX_KEY_DEPTH}",
                parts.len()
            ),
            Some("e.g. attack1.value, car2.gains.C1, leader.profile.amplitude".into()),
        ));
    }
    let key_of = |s: &str| -> Spanned<toml::de::DeString<'a>> {
        Spanned::new(span.clone(), s.to_string().into())
    };
    let mut table: &mut DeTable<'a> = root;
    let mut rest = &parts[..];
    // First segment: `carN` or an attack's name address array elements.
    if let Some(n) = parts[0]
        .strip_prefix("car")
        .and_then(|n| n.parse::<usize>().ok())
    {
        if n == 0 {
            return Err(err(
                "cars are numbered from 1 (car1 follows the leader)".into(),
                None,
            ));
        }
        if table.get("car").is_none() {
            let count = table
                .get("followers")
                .and_then(|f| f.get_ref().get("count"))
                .and_then(|c| c.get_ref().as_integer())
                .and_then(|i| i.as_str().parse::<usize>().ok())
                .unwrap_or(0)
                .min(MAX_FOLLOWERS);
            let mut arr = DeArray::new();
            for _ in 0..count {
                arr.push(Spanned::new(span.clone(), DeValue::Table(DeTable::new())));
            }
            table.insert(
                key_of("car"),
                Spanned::new(span.clone(), DeValue::Array(arr)),
            );
        }
        let Some(DeValue::Array(cars)) = table.get_mut("car").map(|c| c.get_mut()) else {
            return Err(err(
                "`car` in the scenario is not a list of [[car]] tables".into(),
                None,
            ));
        };
        let len = cars.len();
        let Some(car) = cars.get_mut(n - 1) else {
            return Err(err(
                format!("car{n} does not exist: the scenario has {len} followers"),
                Some(if len == 0 {
                    "give the followers first, e.g. followers.count=3".to_string()
                } else {
                    format!("use car1..car{len}")
                }),
            ));
        };
        let DeValue::Table(t) = car.get_mut() else {
            return Err(err(
                format!("car{n} in the scenario is not a [[car]] table"),
                None,
            ));
        };
        table = t;
        rest = &parts[1..];
    } else if parts.len() > 1 && !TOP_LEVEL_TABLES.contains(&parts[0]) {
        let mut found = None;
        let mut names = Vec::new();
        if let Some(DeValue::Array(attacks)) = table.get("attack").map(|a| a.get_ref()) {
            for (i, a) in attacks.iter().enumerate() {
                let name = a
                    .get_ref()
                    .get("name")
                    .and_then(|n| n.get_ref().as_str())
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("attack{}", i + 1));
                if name == parts[0] {
                    found = Some(i);
                }
                names.push(name);
            }
        }
        let Some(i) = found else {
            let mut cands: Vec<&str> = TOP_LEVEL_TABLES.to_vec();
            cands.extend(names.iter().map(String::as_str));
            let help = match did_you_mean(parts[0], cands.iter().copied()) {
                Some(c) => format!("did you mean `{c}`?"),
                None if names.is_empty() => {
                    "the scenario has no [[attack]]; tables are: ".to_string()
                        + &TOP_LEVEL_TABLES.join(", ")
                }
                None => format!("the attacks are: {}", names.join(", ")),
            };
            return Err(err(
                format!("no attack or table is named `{}`", parts[0]),
                Some(help),
            ));
        };
        let Some(DeValue::Array(attacks)) = table.get_mut("attack").map(|a| a.get_mut()) else {
            unreachable!("found above");
        };
        let Some(DeValue::Table(t)) = attacks.get_mut(i).map(|a| a.get_mut()) else {
            return Err(err("[[attack]] entries must be tables".into(), None));
        };
        table = t;
        rest = &parts[1..];
    }
    if rest.is_empty() {
        return Err(err(
            format!("`{key}` names a table, not a value"),
            Some("add the field, e.g. attack1.value".into()),
        ));
    }
    for seg in &rest[..rest.len() - 1] {
        let entry = table
            .entry(key_of(seg))
            .or_insert_with(|| Spanned::new(span.clone(), DeValue::Table(DeTable::new())));
        match entry.get_mut() {
            DeValue::Table(t) => table = t,
            _ => return Err(err(format!("`{seg}` is a value, not a table"), None)),
        }
    }
    let last = rest[rest.len() - 1];
    for (a, b) in ALIASES {
        if last == a || last == b {
            table.remove(a);
            table.remove(b);
        }
    }
    let mut v = DeValue::parse(value)
        .map_err(|e| err(format!("not a TOML value: {}", e.message().trim()), None))?;
    shift(&mut v, span.start);
    table.insert(key_of(last), v);
    Ok(())
}

/// Most dot-separated parts in a `--set` key (`leader.profile.amplitude` has 3).
const MAX_KEY_DEPTH: usize = 8;

/// Tables a dotted `--set` key may start with (anything else names an attack).
const TOP_LEVEL_TABLES: [&str; 6] = ["leader", "followers", "gains", "limits", "broken", "car"];

/// A float as TOML writes it (`nan`, `inf`, `-inf`; Rust prints `NaN`).
fn format_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// A number in a message: `1e300`, not three hundred digits ([`fmt_num`]).
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&fmt_num(self.0))
    }
}

/// Locations of the pieces being compiled, for error messages.
struct Ctx<'a> {
    map: &'a SourceMap,
}

impl Ctx<'_> {
    fn err(
        &self,
        span: Range<usize>,
        field: &str,
        msg: impl Into<String>,
        help: impl Into<Option<String>>,
    ) -> ScenarioError {
        self.map
            .error(Some(span), Some(field.to_string()), msg, help)
    }

    fn finite(&self, v: &S<f64>, field: &str) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("expected a finite number, found {}", Num(x)),
                None,
            ))
        }
    }

    fn positive(&self, v: &S<f64>, field: &str) -> Result<f64, ScenarioError> {
        let x = self.finite(v, field)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("expected a number > 0, found {}", Num(x)),
                None,
            ))
        }
    }

    /// One of an enum's kebab-case names, or `default` when not given.
    fn choice<T: serde::de::DeserializeOwned>(
        &self,
        v: &Option<S<String>>,
        field: &str,
        default: T,
    ) -> Result<T, ScenarioError> {
        use serde::de::IntoDeserializer;
        let Some(v) = v else { return Ok(default) };
        let d: de::value::StrDeserializer<'_, de::value::Error> =
            v.get_ref().as_str().into_deserializer();
        T::deserialize(d).map_err(|e| {
            let msg = e.to_string();
            let help = suggestion(&msg);
            self.err(v.span(), field, msg, help)
        })
    }

    fn param(&self, v: &S<RawParam>, field: &str) -> Result<Param, ScenarioError> {
        check_param(v.get_ref().0).map_err(|m| self.err(v.span(), field, m, None))
    }
}

fn check_param(p: Param) -> Result<Param, String> {
    match p {
        Param::Point(x) if !x.is_finite() => {
            Err(format!("expected a finite number, found {}", Num(x)))
        }
        Param::Range(lo, hi) if !lo.is_finite() || !hi.is_finite() => Err(format!(
            "expected finite bounds, found [{}, {}]",
            Num(lo),
            Num(hi)
        )),
        Param::Range(lo, hi) if lo > hi => Err(format!(
            "an interval needs lo <= hi, found [{}, {}]",
            Num(lo),
            Num(hi)
        )),
        p => Ok(p),
    }
}

fn opt_f64(c: &Ctx, v: &Option<S<f64>>, field: &str, default: f64) -> Result<f64, ScenarioError> {
    v.as_ref().map_or(Ok(default), |v| c.finite(v, field))
}

fn on_grid(c: &Ctx, v: f64, h: f64, span: Range<usize>, field: &str) -> Result<u64, ScenarioError> {
    let n = v / h;
    if v < 0.0 {
        return Err(c.err(
            span,
            field,
            format!("expected a time >= 0, found {}", Num(v)),
            None,
        ));
    }
    if (n - n.round()).abs() > 1e-9 * n.abs().max(1.0) {
        return Err(c.err(
            span,
            field,
            format!("{} s is not on the step grid of h = {} s", Num(v), Num(h)),
            Some(format!(
                "use a multiple of h, e.g. {} or {}",
                grid_time(n.floor(), h),
                grid_time(n.ceil(), h)
            )),
        ));
    }
    Ok(n.round() as u64)
}

/// Step `k`'s time k h as the shortest decimal that is still on the grid
/// (10.6, not 10.600000000000001), for hints a user can paste back.
fn grid_time(k: f64, h: f64) -> String {
    let t = k * h;
    for digits in 0..=17 {
        let s = format!("{t:.digits$}");
        let back: f64 = s.parse().unwrap_or(f64::NAN);
        if ((back / h) - k).abs() <= 1e-9 * k.abs().max(1.0) {
            return s;
        }
    }
    Num(t).to_string()
}

/// Authors' leader (model.md).
fn default_profile() -> Profile {
    Profile {
        shape: Shape::Sine {
            frequency: 0.05,
            phase: 0.0,
        },
        amplitude: Param::Point(1.2),
        offset: Param::Point(-0.01),
    }
}

fn compile(raw: RawScenario, map: &SourceMap) -> Result<Model, ScenarioError> {
    let c = Ctx { map };
    // Whole-scenario errors with nothing more precise to blame point at the file's start.
    let whole = 0..0;
    let h = raw.h.as_ref().map_or(Ok(0.1), |v| c.positive(v, "h"))?;
    let horizon = raw
        .horizon
        .as_ref()
        .map_or(Ok(100.0), |v| c.positive(v, "T"))?;
    // The step count is T/h: blame T when given, unless only h came from --set
    // (the user just changed it); blame h when T is the default.
    let from_set = |span: Range<usize>| matches!(map.origin(Some(span)), Origin::Set { .. });
    let (hspan, hfield) = match (&raw.horizon, &raw.h) {
        (Some(t), Some(h)) if from_set(h.span()) && !from_set(t.span()) => (h.span(), "h"),
        (Some(t), _) => (t.span(), "T"),
        (None, Some(h)) => (h.span(), "h"),
        (None, None) => (whole.clone(), "T"),
    };
    let n = horizon / h;
    if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "the horizon T = {} s is not a whole number of steps of h = {} s ({} steps)",
                Num(horizon),
                Num(h),
                Num(n)
            ),
            Some(if n.floor() >= 1.0 {
                format!(
                    "use T = {} or T = {}",
                    grid_time(n.floor(), h),
                    grid_time(n.ceil(), h)
                )
            } else {
                format!("use T = {}", grid_time(n.ceil(), h))
            }),
        ));
    }
    if n.round() < 1.0 {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "the horizon T = {} s is shorter than one step h = {} s",
                Num(horizon),
                Num(h)
            ),
            None,
        ));
    }
    if n.round() > MAX_STEPS as f64 {
        return Err(c.err(
            hspan,
            hfield,
            format!(
                "T / h = {} steps is more than this tool holds (at most {MAX_STEPS} steps)",
                Num(n.round())
            ),
            Some("increase h or shorten T".into()),
        ));
    }
    let steps = n.round() as usize;
    let master = c.choice(&raw.master, "master", Master::Jacobi)?;
    let integrator = c.choice(&raw.integrator, "integrator", Integrator::Euler)?;
    let precision = c.choice(&raw.precision, "precision", Precision::F64)?;
    let f32 = precision == Precision::F32Cacc;

    // Leader.
    let (leader, leader_span) = match &raw.leader {
        None => (
            Leader {
                x0: Param::Point(40.0),
                v0: Param::Point(10.0),
                length: 4.0,
                profile: default_profile(),
            },
            whole.clone(),
        ),
        Some(l) => {
            let span = l.span();
            let l = l.get_ref();
            let profile = match &l.profile {
                None => default_profile(),
                Some(p) => compile_profile(&c, p)?,
            };
            (
                Leader {
                    x0: l
                        .x0
                        .as_ref()
                        .map_or(Ok(Param::Point(40.0)), |v| c.param(v, "leader.x0"))?,
                    v0: l
                        .v0
                        .as_ref()
                        .map_or(Ok(Param::Point(10.0)), |v| c.param(v, "leader.v0"))?,
                    length: l
                        .length
                        .as_ref()
                        .map_or(Ok(4.0), |v| c.positive(v, "leader.length"))?,
                    profile,
                },
                span,
            )
        }
    };
    let _ = leader_span;

    // Followers.
    let fol = raw.followers.as_ref();
    let count = match fol.and_then(|f| f.get_ref().count.as_ref()) {
        Some(cnt) => {
            let v = *cnt.get_ref();
            if v < 1 {
                return Err(c.err(
                    cnt.span(),
                    "followers.count",
                    format!("a platoon needs at least one follower, found {v}"),
                    None,
                ));
            }
            if v as u64 > MAX_FOLLOWERS as u64 {
                return Err(c.err(
                    cnt.span(),
                    "followers.count",
                    format!("{v} followers is more than this tool holds (at most {MAX_FOLLOWERS})"),
                    None,
                ));
            }
            Some((v as usize, cnt.span()))
        }
        None => None,
    };
    let cars_raw = raw.car.as_deref().unwrap_or(&[]);
    let n_cars = match (count, cars_raw.len()) {
        (Some((n, span)), k) if k > 0 && k != n => {
            return Err(c.err(
                span,
                "followers.count",
                format!("followers.count = {n} but the scenario has {k} [[car]] tables"),
                Some("drop followers.count or give one [[car]] table per follower".into()),
            ))
        }
        (Some((n, _)), _) => n,
        (None, 0) => {
            return Err(c.err(
                fol.map_or(whole.clone(), |f| f.span()),
                "followers",
                "the scenario has no followers: expected [followers] count = N or [[car]] tables, found neither",
                Some("add [followers] count = N, or one [[car]] table per follower".to_string()),
            ))
        }
        (None, k) => k,
    };
    if n_cars > MAX_FOLLOWERS {
        return Err(c.err(
            cars_raw[MAX_FOLLOWERS].span(),
            &format!("car{}", MAX_FOLLOWERS + 1),
            format!("{n_cars} followers is more than this tool holds (at most {MAX_FOLLOWERS})"),
            Some(format!("this is [[car]] table {}", MAX_FOLLOWERS + 1)),
        ));
    }
    let f = fol.map(|f| f.get_ref());
    let def_len = match f.and_then(|f| f.length.as_ref()) {
        Some(v) => c.positive(v, "followers.length")?,
        None => 4.0,
    };
    let def_v0 = match f.and_then(|f| f.v0.as_ref()) {
        Some(v) => c.param(v, "followers.v0")?,
        None => leader.v0,
    };
    let global_gains = raw
        .gains
        .as_ref()
        .map(|g| g.get_ref().clone())
        .unwrap_or_default();
    let def_d = opt_f64(&c, &global_gains.d, "gains.d", 15.0)?;
    let spacing = match f.and_then(|f| f.spacing.as_ref()) {
        Some(v) => c.positive(v, "followers.spacing")?,
        None => def_len + def_d,
    };
    let first_x0 = match f.and_then(|f| f.x0.as_ref()) {
        Some(v) => Some(c.finite(v, "followers.x0")?),
        None => None,
    };

    // Where each default comes from, to blame it when a value derived from it overflows.
    let fol_span = fol.map_or(whole.clone(), |f| f.span());
    let given = |v: Option<&S<f64>>, field: &str, otherwise: &Length| -> Length {
        v.map_or(otherwise.clone(), |v| Length {
            value: *v.get_ref(),
            span: v.span(),
            field: field.to_string(),
        })
    };
    let def_length = given(
        f.and_then(|f| f.length.as_ref()),
        "followers.length",
        &Length {
            value: def_len,
            span: fol_span.clone(),
            field: "followers".into(),
        },
    );
    let mut prec = given(
        raw.leader
            .as_ref()
            .and_then(|l| l.get_ref().length.as_ref()),
        "leader.length",
        &Length {
            value: leader.length,
            span: whole.clone(),
            field: "leader".into(),
        },
    );
    let spacing_at = match f.and_then(|f| f.spacing.as_ref()) {
        Some(v) => (v.span(), "followers.spacing"),
        None => (fol_span.clone(), "followers"),
    };

    let mut cars = Vec::with_capacity(n_cars);
    let mut gains = Vec::with_capacity(n_cars);
    let mut target_spacing = Vec::with_capacity(n_cars);
    for i in 0..n_cars {
        let rc = cars_raw.get(i).map(|r| r.get_ref());
        // Named as `--set` addresses it.
        let field = |f: &str| format!("car{}.{f}", i + 1);
        let length = match rc.and_then(|r| r.length.as_ref()) {
            Some(v) => c.positive(v, &field("length"))?,
            None => def_len,
        };
        let prev_x0 = if i == 0 {
            leader.x0.mid()
        } else {
            cars.last().map_or(0.0, |c: &Car| c.x0.mid())
        };
        let x0 = match rc.and_then(|r| r.x0.as_ref()) {
            Some(v) => c.param(v, &field("x0"))?,
            None => {
                let x = match (i, first_x0) {
                    (0, Some(x)) => x,
                    _ => prev_x0 - spacing,
                };
                if !x.is_finite() {
                    return Err(c.err(
                        spacing_at.0.clone(),
                        spacing_at.1,
                        format!(
                            "car{}'s default position, the previous vehicle's {} minus the spacing {}, is not a finite number",
                            i + 1,
                            Num(prev_x0),
                            Num(spacing)
                        ),
                        Some(format!("give car{}.x0, or a smaller spacing", i + 1)),
                    ));
                }
                Param::Point(x)
            }
        };
        let v0 = match rc.and_then(|r| r.v0.as_ref()) {
            Some(v) => c.param(v, &field("v0"))?,
            None => def_v0,
        };
        let own = rc.and_then(|r| r.gains.as_ref()).map(|g| g.get_ref());
        let merged = merge_gains(&global_gains, own);
        let g = compile_gains(&c, &merged, own, &prec, f32, i)?;
        let d = opt_f64(&c, &merged.d, "gains.d", 15.0)?;
        let target = prec.value + d;
        if !target.is_finite() {
            return Err(c.err(
                prec.span.clone(),
                &prec.field,
                format!(
                    "car{}'s target spacing, the length {} plus the gap d = {}, is not a finite number",
                    i + 1,
                    Num(prec.value),
                    Num(d)
                ),
                None,
            ));
        }
        target_spacing.push(target);
        gains.push(g);
        prec = given(
            rc.and_then(|r| r.length.as_ref()),
            &field("length"),
            &def_length,
        );
        cars.push(Car { x0, v0, length });
    }

    let limits = match &raw.limits {
        None => None,
        Some(l) => {
            let span = l.span();
            let l = l.get_ref();
            let lo = opt_f64(&c, &l.accel_min, "limits.accel_min", f64::NEG_INFINITY)?;
            let hi = opt_f64(&c, &l.accel_max, "limits.accel_max", f64::INFINITY)?;
            if l.accel_min.is_none() && l.accel_max.is_none() {
                return Err(c.err(
                    span,
                    "limits",
                    "an empty [limits] table",
                    Some("give accel_min and/or accel_max".to_string()),
                ));
            }
            if lo > hi {
                return Err(c.err(
                    span,
                    "limits",
                    format!("accel_min = {} is above accel_max = {}", Num(lo), Num(hi)),
                    None,
                ));
            }
            Some((lo, hi))
        }
    };

    // Wiring.
    let layout0 = Layout {
        followers: n_cars,
        attacks: 0,
    };
    let wiring = c.choice(&raw.wiring, "wiring", Wiring::Authors)?;
    let mut car_accel: Vec<Option<u32>> = vec![None; n_cars];
    let mut cacc_in: Vec<[Option<u32>; 8]> = vec![[None; 8]; n_cars];
    if wiring == Wiring::Authors {
        for i in 0..n_cars {
            let l = layout0;
            let u = |x: usize| Some(x as u32);
            cacc_in[i][slot::ACC_LEADER] = u(Layout::LEADER_A);
            cacc_in[i][slot::V_LEADER] = u(Layout::LEADER_V);
            cacc_in[i][slot::X_LEADER] = u(Layout::LEADER_X);
            if i == 0 {
                cacc_in[i][slot::ACC_PREC] = u(Layout::LEADER_A);
                cacc_in[i][slot::V_PREC] = u(Layout::LEADER_V);
                cacc_in[i][slot::X_PREC] = u(Layout::LEADER_X);
            } else {
                cacc_in[i][slot::ACC_PREC] = u(l.accdes(i - 1));
                cacc_in[i][slot::V_PREC] = u(l.car_v(i - 1));
                cacc_in[i][slot::X_PREC] = u(l.car_x(i - 1));
            }
            cacc_in[i][slot::X] = u(l.car_x(i));
            cacc_in[i][slot::V_ME] = u(l.car_v(i));
            car_accel[i] = u(l.accdes(i));
        }
    }
    let names = Names {
        n: n_cars,
        attacks: Vec::new(),
    };
    let mut explicit: HashMap<InPort, Range<usize>> = HashMap::new();
    for (ci, conn) in raw.connections.iter().flatten().enumerate() {
        let field = format!("connections[{ci}]");
        let (from, to) = names
            .connection(conn.get_ref())
            .map_err(|(m, h)| c.err(conn.span(), &field, m, h))?;
        if let Some(prev) = explicit.get(&to) {
            let at = match map.origin(Some(prev.clone())) {
                Origin::File { line, .. } => format!(" (line {line})"),
                _ => String::new(),
            };
            return Err(c.err(
                conn.span(),
                &field,
                format!(
                    "{} already has a source: an earlier connection{at} feeds it",
                    names.input_name(to)
                ),
                Some("an input takes exactly one connection; remove one of them".into()),
            ));
        }
        explicit.insert(to, conn.span());
        match to {
            InPort::CarAccel(i) => car_accel[i] = Some(from),
            InPort::Cacc(i, s) => cacc_in[i][s] = Some(from),
            InPort::Attack(_) => unreachable!("connections cannot name attack units"),
        }
    }
    let mut missing = Vec::new();
    for i in 0..n_cars {
        if car_accel[i].is_none() {
            missing.push(format!("car{}.accel", i + 1));
        }
        for s in 0..8 {
            if cacc_in[i][s].is_none() {
                missing.push(format!("cacc{}.{}", i + 1, CACC_INPUTS[s]));
            }
        }
    }
    if !missing.is_empty() {
        let span = raw.wiring.as_ref().map_or(whole.clone(), |w| w.span());
        let shown: Vec<_> = missing.iter().take(6).cloned().collect();
        return Err(c.err(
            span,
            "wiring",
            format!(
                "{} inputs have no source: {}{}",
                missing.len(),
                shown.join(", "),
                if missing.len() > 6 { ", ..." } else { "" }
            ),
            Some("connect them in `connections`, or use wiring = \"authors\"".into()),
        ));
    }

    // Attacks, in file order; each reroutes one existing connection through itself.
    let raw_attacks = raw.attack.as_deref().unwrap_or(&[]);
    if raw_attacks.len() > MAX_ATTACKS {
        return Err(c.err(
            raw_attacks[MAX_ATTACKS].span(),
            &format!("attack[{}]", MAX_ATTACKS + 1),
            format!(
                "{} attacks is more than this tool holds (at most {MAX_ATTACKS})",
                raw_attacks.len()
            ),
            Some(format!("this is [[attack]] table {}", MAX_ATTACKS + 1)),
        ));
    }
    // Each attack's schedule holds a bit per step and is built here: bound the total.
    if let Some(extra) = raw_attacks.get(MAX_ATTACK_STEPS / steps) {
        return Err(c.err(
            extra.span(),
            &format!("attack[{}]", MAX_ATTACK_STEPS / steps + 1),
            format!(
                "{} attacks over {steps} steps is more than this tool holds (steps x attacks at most {MAX_ATTACK_STEPS}, so at most {} at this h and T)",
                raw_attacks.len(),
                MAX_ATTACK_STEPS / steps
            ),
            Some("increase h, shorten T, or use fewer attacks".into()),
        ));
    }
    let m_att = raw_attacks.len();
    let layout = Layout {
        followers: n_cars,
        attacks: m_att,
    };
    let mut names = Names {
        n: n_cars,
        attacks: Vec::new(),
    };
    let mut attacks = Vec::with_capacity(m_att);
    let mut att_input: Vec<u32> = Vec::new();
    for (j, ra) in raw_attacks.iter().enumerate() {
        let span = ra.span();
        let ra = ra.get_ref();
        let name = match &ra.name {
            Some(n) => {
                let s = n.get_ref().clone();
                let field = format!("attack[{}].name", j + 1);
                if s.is_empty()
                    || !s
                        .chars()
                        .next()
                        .is_some_and(|ch| ch.is_ascii_alphabetic() || ch == '_')
                    || !s
                        .chars()
                        .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
                {
                    return Err(c.err(
                        n.span(),
                        &field,
                        format!("`{s}` is not a unit name"),
                        Some("use letters, digits, _ and -, starting with a letter".into()),
                    ));
                }
                if names.is_builtin(&s) || names.attacks.contains(&s) {
                    return Err(c.err(
                        n.span(),
                        &field,
                        format!("the name `{s}` is already taken by another unit"),
                        Some("give every attack its own name".into()),
                    ));
                }
                s
            }
            None => {
                let mut k = j + 1;
                let mut s = format!("attack{k}");
                while names.attacks.contains(&s) {
                    k += 1;
                    s = format!("attack{k}");
                }
                s
            }
        };
        let field = |f: &str| format!("{name}.{f}");
        let kind = c.choice(&ra.kind, &field("kind"), AttackKind::Permanent)?;
        let semantics = c.choice(
            &ra.semantics,
            &field("semantics"),
            AttackSemantics::AuthorsFmu,
        )?;
        let at = match &ra.attack_time {
            Some(v) => c.param(v, &field("attack_time"))?,
            None if kind == AttackKind::None => Param::Point(0.0),
            None => {
                return Err(c.err(
                    span.clone(),
                    &name,
                    "missing field `attack_time`",
                    Some("give the time (s) the attack starts, e.g. attack_time = 10".into()),
                ))
            }
        };
        if let Some(v) = &ra.attack_time {
            on_grid(&c, at.lo(), h, v.span(), &field("attack_time"))?;
            on_grid(&c, at.hi(), h, v.span(), &field("attack_time"))?;
            if at.hi() > horizon {
                return Err(c.err(
                    v.span(),
                    &field("attack_time"),
                    format!(
                        "the attack starts at {} s, after the horizon T = {} s",
                        Num(at.hi()),
                        Num(horizon)
                    ),
                    None,
                ));
            }
        }
        let period = match &ra.period {
            Some(p) => {
                let x = c.finite(p, &field("period"))?;
                if x < h * (1.0 - 1e-9) {
                    return Err(c.err(
                        p.span(),
                        &field("period"),
                        format!(
                            "a period of {} s is shorter than one step h = {} s",
                            Num(x),
                            Num(h)
                        ),
                        None,
                    ));
                }
                // Also keeps the listing's step arithmetic s + (c + 1) P far from overflow.
                if x > horizon {
                    return Err(c.err(
                        p.span(),
                        &field("period"),
                        format!(
                            "a period of {} s is longer than the horizon T = {} s",
                            Num(x),
                            Num(horizon)
                        ),
                        Some("with a period that long the attack never switches off: use kind = \"permanent\" or a shorter period".into()),
                    ));
                }
                on_grid(&c, x, h, p.span(), &field("period"))?;
                if kind != AttackKind::Periodic {
                    return Err(c.err(
                        p.span(),
                        &field("period"),
                        format!("a {} attack has no period", kind.name()),
                        Some("set kind = \"periodic\" or drop period".into()),
                    ));
                }
                x
            }
            None if kind == AttackKind::Periodic => {
                return Err(c.err(
                    span.clone(),
                    &name,
                    "a periodic attack needs `period`",
                    Some("e.g. period = 1.5 (the authors' value)".into()),
                ))
            }
            None => 1.5,
        };
        let end = match &ra.end {
            Some(e) => {
                let x = c.finite(e, &field("end"))?;
                if kind != AttackKind::Window {
                    return Err(c.err(
                        e.span(),
                        &field("end"),
                        format!("a {} attack has no end", kind.name()),
                        Some("set kind = \"window\" or drop end".into()),
                    ));
                }
                on_grid(&c, x, h, e.span(), &field("end"))?;
                if x < at.hi() {
                    return Err(c.err(
                        e.span(),
                        &field("end"),
                        format!(
                            "the window ends at {} s, before it starts at {} s",
                            Num(x),
                            Num(at.hi())
                        ),
                        None,
                    ));
                }
                x
            }
            None if kind == AttackKind::Window => {
                return Err(c.err(
                    span.clone(),
                    &name,
                    "a window attack needs `end`",
                    Some("e.g. end = 20: active on [attack_time, end]".into()),
                ))
            }
            None => horizon,
        };
        let value =
            match &ra.value {
                Some(v) => match v.get_ref() {
                    RawValue::Param(p) => AttackValue::Const(
                        check_param(*p).map_err(|m| c.err(v.span(), &field("value"), m, None))?,
                    ),
                    RawValue::EachStep(lo, hi) => {
                        check_param(Param::Range(*lo, *hi))
                            .map_err(|m| c.err(v.span(), &field("value"), m, None))?;
                        AttackValue::EachStep(*lo, *hi)
                    }
                },
                None if kind == AttackKind::None => AttackValue::Const(Param::Point(0.0)),
                None => return Err(c.err(
                    span.clone(),
                    &name,
                    "missing field `value`",
                    Some(
                        "give what the attack adds, e.g. value = 14, or value = [0, 14] to verify"
                            .into(),
                    ),
                )),
            };
        let (from, to) = names
            .connection(ra.on.get_ref())
            .map_err(|(m, hl)| c.err(ra.on.span(), &field("on"), m, hl))?;
        let current = match to {
            InPort::CarAccel(i) => car_accel[i],
            InPort::Cacc(i, s) => cacc_in[i][s],
            InPort::Attack(k) => Some(att_input[k]),
        };
        if current != Some(from) {
            let fed = current.map_or("nothing".to_string(), |s| {
                names.output_name(s as usize, layout)
            });
            return Err(c.err(
                ra.on.span(),
                &field("on"),
                format!(
                    "there is no connection {}: {} is fed by {fed}",
                    ra.on.get_ref().trim(),
                    names.input_name(to)
                ),
                Some(format!(
                    "attack an existing connection, e.g. on = \"{fed} -> {}\"",
                    names.input_name(to)
                )),
            ));
        }
        let out = layout.attack(j) as u32;
        // Reroute: A.p -> attack.input, attack.output -> B.q (every other consumer of A.p is untouched).
        match to {
            InPort::CarAccel(i) => car_accel[i] = Some(out),
            InPort::Cacc(i, s) => cacc_in[i][s] = Some(out),
            InPort::Attack(k) => att_input[k] = out,
        }
        att_input.push(from);
        let timing = Timing {
            kind,
            semantics,
            attack_time: at.lo(),
            period,
            end,
            h,
        };
        let schedule = at.point().map(|_| Arc::new(Schedule::build(timing, steps)));
        attacks.push(AttackUnit {
            name: name.clone(),
            from,
            to,
            input: from,
            timing,
            attack_time: at,
            schedule,
            value,
        });
        names.attacks.push(name);
    }
    // Output indices computed before attacks existed stay valid: attacks come last in the layout.
    let caccs: Vec<Cacc> = cacc_in
        .into_iter()
        .zip(gains)
        .map(|(inp, gains)| Cacc {
            gains,
            inputs: inp.map(|s| s.expect("checked above")),
        })
        .collect();
    let car_accel: Vec<u32> = car_accel
        .into_iter()
        .map(|s| s.expect("checked above"))
        .collect();
    for (j, a) in attacks.iter_mut().enumerate() {
        a.input = att_input[j];
        a.from = att_input[j];
    }

    let order = if master == Master::Synchronous {
        sync_order(&caccs, &attacks, layout).map_err(|cycle| {
            let span = raw.master.as_ref().map_or(whole.clone(), |m| m.span());
            c.err(
                span,
                "master",
                format!(
                    "the synchronous master cannot order an algebraic loop: {}",
                    cycle.join(" -> ")
                ),
                Some(
                    "use master = \"jacobi\" (every connection delays one step), or break the loop"
                        .into(),
                ),
            )
        })?
    } else {
        Vec::new()
    };

    let broken = match &raw.broken {
        None => BrokenSpec {
            window: 10.0_f64.min(horizon),
            tolerance: 1.0,
        },
        Some(b) => {
            let b = b.get_ref();
            let window = match &b.window {
                Some(w) => {
                    let x = c.positive(w, "broken.window")?;
                    if x > horizon {
                        return Err(c.err(
                            w.span(),
                            "broken.window",
                            format!(
                                "the window {} s is longer than the horizon {} s",
                                Num(x),
                                Num(horizon)
                            ),
                            None,
                        ));
                    }
                    x
                }
                None => 10.0_f64.min(horizon),
            };
            let tolerance = match &b.tolerance {
                Some(t) => c.positive(t, "broken.tolerance")?,
                None => 1.0,
            };
            BrokenSpec { window, tolerance }
        }
    };

    let mut properties = Vec::new();
    for (i, p) in raw.property.iter().flatten().enumerate() {
        let p = p.get_ref();
        let name = p.name.get_ref().clone();
        let field = |f: &str| format!("property[{}].{f}", i + 1);
        check_property_name(&c, &p.name, &field("name"))?;
        if properties.iter().any(|q: &PropertySource| q.name == name) {
            return Err(c.err(
                p.name.span(),
                &field("name"),
                format!("two properties are named `{name}`"),
                Some("give every property its own name".into()),
            ));
        }
        // Syntax now, with the file position; signals and names are resolved against the model later.
        let formula = p.formula.get_ref();
        if let Err(e) = crate::property::parse(formula) {
            return Err(c.err(
                p.formula.span(),
                &field("formula"),
                format!(
                    "the formula of `{name}` does not parse: column {}: {}",
                    e.column, e.message
                ),
                e.help,
            ));
        }
        properties.push(PropertySource {
            name,
            formula: formula.clone(),
        });
    }

    let name = raw
        .name
        .as_ref()
        .map(|n| n.get_ref().clone())
        .unwrap_or_else(|| {
            std::path::Path::new(&map.name)
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        });
    Ok(Model {
        name,
        description: raw.description.unwrap_or_default(),
        source: map.name.clone(),
        h,
        steps,
        master,
        integrator,
        precision,
        leader,
        cars,
        caccs,
        car_accel,
        attacks,
        limits,
        order,
        target_spacing,
        broken,
        properties,
        layout,
    })
}

/// A scenario property's name must be one other formulas can refer to, and not a built-in's.
fn check_property_name(c: &Ctx, name: &S<String>, field: &str) -> Result<(), ScenarioError> {
    let s = name.get_ref();
    if crate::property::BUILTINS.iter().any(|b| b.0 == s) {
        return Err(c.err(
            name.span(),
            field,
            format!(
                "`{s}` is the name of a built-in property; a scenario property cannot shadow it"
            ),
            Some("give your property another name".into()),
        ));
    }
    if !crate::property::is_property_name(s) {
        // A word-shaped name that is still refused is one of the language's keywords.
        let word = s.split('-').all(|seg| {
            !seg.is_empty()
                && seg
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        }) && s.starts_with(|ch: char| ch.is_ascii_alphabetic() || ch == '_');
        let msg = if word {
            format!("expected a property name, found the keyword `{s}`")
        } else {
            format!("expected a property name, found `{s}`")
        };
        return Err(c.err(
            name.span(),
            field,
            msg,
            Some("use letters, digits, _ and single inner dashes, starting with a letter or _ (e.g. `safe-gap`), so that formulas can refer to it".into()),
        ));
    }
    Ok(())
}

fn compile_profile(c: &Ctx, p: &S<RawProfile>) -> Result<Profile, ScenarioError> {
    let span = p.span();
    let p = p.get_ref();
    let kind: ProfileKind = c.choice(
        &Some(p.kind.clone()),
        "leader.profile.kind",
        ProfileKind::Sine,
    )?;
    let reject = |present: bool, name: &str, s: Range<usize>| -> Result<(), ScenarioError> {
        if present {
            Err(c.err(
                s,
                &format!("leader.profile.{name}"),
                format!("a {kind:?} profile has no `{name}`").to_lowercase(),
                None,
            ))
        } else {
            Ok(())
        }
    };
    let sp = |o: &Option<S<f64>>| o.as_ref().map_or(span.clone(), |v| v.span());
    match kind {
        ProfileKind::Sine => {
            reject(
                p.accel.is_some(),
                "accel",
                p.accel.as_ref().map_or(span.clone(), |v| v.span()),
            )?;
            reject(
                p.times.is_some(),
                "times",
                p.times.as_ref().map_or(span.clone(), |v| v.span()),
            )?;
            let frequency = opt_f64(c, &p.frequency, "leader.profile.frequency", 0.05)?;
            if frequency < 0.0 {
                return Err(c.err(
                    sp(&p.frequency),
                    "leader.profile.frequency",
                    format!("expected a frequency >= 0 Hz, found {}", Num(frequency)),
                    None,
                ));
            }
            Ok(Profile {
                shape: Shape::Sine {
                    frequency,
                    phase: opt_f64(c, &p.phase, "leader.profile.phase", 0.0)?,
                },
                amplitude: p.amplitude.as_ref().map_or(Ok(Param::Point(1.2)), |v| {
                    c.param(v, "leader.profile.amplitude")
                })?,
                offset: p.offset.as_ref().map_or(Ok(Param::Point(-0.01)), |v| {
                    c.param(v, "leader.profile.offset")
                })?,
            })
        }
        ProfileKind::Constant => {
            for (present, name, s) in [
                (
                    p.amplitude.is_some(),
                    "amplitude",
                    p.amplitude.as_ref().map(|v| v.span()),
                ),
                (
                    p.frequency.is_some(),
                    "frequency",
                    p.frequency.as_ref().map(|v| v.span()),
                ),
                (
                    p.phase.is_some(),
                    "phase",
                    p.phase.as_ref().map(|v| v.span()),
                ),
                (
                    p.offset.is_some(),
                    "offset",
                    p.offset.as_ref().map(|v| v.span()),
                ),
                (
                    p.times.is_some(),
                    "times",
                    p.times.as_ref().map(|v| v.span()),
                ),
            ] {
                reject(present, name, s.unwrap_or(span.clone()))?;
            }
            let accel = match &p.accel {
                None => Param::Point(0.0),
                Some(a) => match a.get_ref() {
                    RawAccel::One(x) => check_param(*x)
                        .map_err(|m| c.err(a.span(), "leader.profile.accel", m, None))?,
                    RawAccel::Many(_) => {
                        return Err(c.err(
                            a.span(),
                            "leader.profile.accel",
                            "a constant profile takes one number",
                            Some("use kind = \"piecewise\" with times = [...] for a list".into()),
                        ))
                    }
                },
            };
            Ok(Profile {
                shape: Shape::Zero,
                amplitude: Param::Point(0.0),
                offset: accel,
            })
        }
        ProfileKind::Piecewise => {
            for (present, name, s) in [
                (
                    p.frequency.is_some(),
                    "frequency",
                    p.frequency.as_ref().map(|v| v.span()),
                ),
                (
                    p.phase.is_some(),
                    "phase",
                    p.phase.as_ref().map(|v| v.span()),
                ),
            ] {
                reject(present, name, s.unwrap_or(span.clone()))?;
            }
            let Some(times) = &p.times else {
                return Err(c.err(
                    span,
                    "leader.profile",
                    "a piecewise profile needs `times` and `accel`",
                    Some("e.g. times = [0, 20, 40], accel = [0.5, 0, -0.5]".into()),
                ));
            };
            let accel = match &p.accel {
                Some(a) => match a.get_ref() {
                    RawAccel::Many(v) => v.clone(),
                    RawAccel::One(_) => {
                        return Err(c.err(
                            a.span(),
                            "leader.profile.accel",
                            "a piecewise profile takes a list of accelerations",
                            None,
                        ))
                    }
                },
                None => {
                    return Err(c.err(
                        span,
                        "leader.profile",
                        "a piecewise profile needs `accel`",
                        None,
                    ))
                }
            };
            let t = times.get_ref();
            if t.len() != accel.len() || t.is_empty() {
                return Err(c.err(
                    times.span(),
                    "leader.profile.times",
                    format!(
                        "{} times but {} accelerations: give one acceleration per segment start",
                        t.len(),
                        accel.len()
                    ),
                    None,
                ));
            }
            if t[0] != 0.0 {
                return Err(c.err(
                    times.span(),
                    "leader.profile.times",
                    format!("the first segment must start at 0, found {}", Num(t[0])),
                    None,
                ));
            }
            if t.iter().chain(&accel).any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0])
            {
                return Err(c.err(
                    times.span(),
                    "leader.profile.times",
                    "times must be finite and strictly increasing, accelerations finite",
                    None,
                ));
            }
            Ok(Profile {
                shape: Shape::Piecewise {
                    times: t.clone(),
                    accel,
                },
                amplitude: p.amplitude.as_ref().map_or(Ok(Param::Point(1.0)), |v| {
                    c.param(v, "leader.profile.amplitude")
                })?,
                offset: p.offset.as_ref().map_or(Ok(Param::Point(0.0)), |v| {
                    c.param(v, "leader.profile.offset")
                })?,
            })
        }
    }
}

/// Per-car gains override the global ones; giving a1..a5 switches a car to the direct form.
fn merge_gains(global: &RawGains, car: Option<&RawGains>) -> RawGains {
    let Some(car) = car else {
        return global.clone();
    };
    let mut m = global.clone();
    let direct = [&car.a1, &car.a2, &car.a3, &car.a4, &car.a5]
        .iter()
        .any(|a| a.is_some());
    let derived = [&car.c1, &car.xi, &car.wn].iter().any(|a| a.is_some());
    if direct {
        m.c1 = None;
        m.xi = None;
        m.wn = None;
    }
    if derived {
        m.a1 = None;
        m.a2 = None;
        m.a3 = None;
        m.a4 = None;
        m.a5 = None;
    }
    macro_rules! take {
        ($($f:ident),*) => {$( if car.$f.is_some() { m.$f = car.$f.clone(); } )*};
    }
    take!(c1, xi, wn, a1, a2, a3, a4, a5, d, len);
    m
}

/// The length of a vehicle and where it was given, for errors about its use.
#[derive(Clone)]
struct Length {
    value: f64,
    span: Range<usize>,
    field: String,
}

fn compile_gains(
    c: &Ctx,
    g: &RawGains,
    own: Option<&RawGains>,
    prec: &Length,
    f32: bool,
    car: usize,
) -> Result<Gains, ScenarioError> {
    // Blame the table a gain came from: the car's own [car.gains] or the global [gains].
    let field = |f: &str| {
        if own.is_some_and(|o| o.get(f).is_some()) {
            format!("car{}.gains.{f}", car + 1)
        } else {
            format!("gains.{f}")
        }
    };
    // A given value, finite and (for the float32 controller) within float32's range.
    let value = |v: &S<f64>, f: &str| -> Result<f64, ScenarioError> {
        let x = c.finite(v, &field(f))?;
        if !f32 {
            return Ok(x);
        }
        let y = x as f32 as f64;
        if y.is_finite() {
            Ok(y)
        } else {
            Err(c.err(
                v.span(),
                &field(f),
                format!(
                    "expected a number within float32's range (|x| <= {}), found {}",
                    format_args!("{:e}", f32::MAX),
                    Num(x)
                ),
                Some(
                    "precision = \"f32-cacc\" keeps the controller's parameters in float32".into(),
                ),
            ))
        }
    };
    let opt = |f: &str, default: f64| -> Result<f64, ScenarioError> {
        match g.get(f) {
            Some(v) => value(v, f),
            None if f32 => Ok(default as f32 as f64),
            None => Ok(default),
        }
    };
    let direct = [&g.a1, &g.a2, &g.a3, &g.a4, &g.a5];
    let given = direct.iter().filter(|a| a.is_some()).count();
    let a = if given > 0 {
        if let Some((name, x)) = ["C1", "xi", "wn"]
            .into_iter()
            .find_map(|f| g.get(f).map(|x| (f, x)))
        {
            return Err(c.err(
                x.span(),
                &field(name),
                "give either C1/xi/wn or a1..a5, not both",
                Some(format!("drop {name}, or drop a1..a5")),
            ));
        }
        if given < 5 {
            let (k, s) = direct
                .iter()
                .enumerate()
                .find_map(|(k, v)| v.as_ref().map(|v| (k, v.span())))
                .unwrap_or((0, 0..0));
            let missing: Vec<String> = (1..=5)
                .filter(|k| direct[k - 1].is_none())
                .map(|k| format!("a{k}"))
                .collect();
            return Err(c.err(
                s,
                &field(&format!("a{}", k + 1)),
                format!(
                    "the direct form needs all five gains a1..a5, found {given} (missing {})",
                    missing.join(", ")
                ),
                Some("the paper's formula is a1..a5 = (0.5, 0.5, 0, -K1, -K2)".into()),
            ));
        }
        let mut a = [0.0; 5];
        for (k, ak) in a.iter_mut().enumerate() {
            *ak = opt(&format!("a{}", k + 1), 0.0)?;
        }
        a
    } else {
        let c1 = opt("C1", 0.5)?;
        let xi = opt("xi", 1.0)?;
        let wn = opt("wn", 0.2)?;
        match crate::control::rajamani_weights(c1, xi, wn) {
            Ok(a) => a,
            Err(e @ crate::control::GainsError::DampingBelowOne(_)) => {
                let s = g.xi.as_ref().map_or(0..0, |v| v.span());
                return Err(c.err(
                    s,
                    &field("xi"),
                    e.to_string(),
                    Some("or give the five gains a1..a5 directly".into()),
                ));
            }
            Err(e) => {
                // The defaults give finite gains, so one of these was given.
                let (name, span) = ["xi", "wn", "C1"]
                    .into_iter()
                    .find_map(|f| g.get(f).map(|v| (f, v.span())))
                    .unwrap_or(("xi", 0..0));
                return Err(c.err(
                    span,
                    &field(name),
                    e.to_string(),
                    Some("use smaller C1, xi and wn, or give a1..a5 directly".into()),
                ));
            }
        }
    };
    let len = opt("len", prec.value)?;
    if !len.is_finite() {
        return Err(c.err(
            prec.span.clone(),
            &prec.field,
            format!(
                "expected a length within float32's range (at most {}), found {}",
                format_args!("{:e}", f32::MAX),
                Num(prec.value)
            ),
            Some(format!(
                "cacc{} takes it as `len` in float32 (precision = \"f32-cacc\"); or set gains.len",
                car + 1
            )),
        ));
    }
    Ok(Gains {
        a,
        len,
        d: opt("d", 15.0)?,
    })
}

impl RawGains {
    /// The field named as in the file (`C1`, `a3`, ...).
    fn get(&self, name: &str) -> Option<&S<f64>> {
        match name {
            "C1" => self.c1.as_ref(),
            "xi" => self.xi.as_ref(),
            "wn" => self.wn.as_ref(),
            "a1" => self.a1.as_ref(),
            "a2" => self.a2.as_ref(),
            "a3" => self.a3.as_ref(),
            "a4" => self.a4.as_ref(),
            "a5" => self.a5.as_ref(),
            "d" => self.d.as_ref(),
            "len" => self.len.as_ref(),
            _ => None,
        }
    }
}

/// Names of units and ports for parsing and messages.
struct Names {
    n: usize,
    attacks: Vec<String>,
}

impl Names {
    fn is_builtin(&self, s: &str) -> bool {
        s == "leader"
            || self.car_index(s, "car").is_some()
            || self.car_index(s, "cacc").is_some()
            || s == "gap"
            || s == "spacing"
    }

    fn car_index(&self, unit: &str, prefix: &str) -> Option<usize> {
        let n: usize = unit.strip_prefix(prefix)?.parse().ok()?;
        // `car0` is no unit (cars count from 1); `then_some(n - 1)` would underflow first.
        n.checked_sub(1)
    }

    fn units_help(&self) -> String {
        let mut v = vec![
            "leader".to_string(),
            format!("car1..car{}", self.n),
            format!("cacc1..cacc{}", self.n),
        ];
        v.extend(self.attacks.iter().cloned());
        format!("the units are: {}", v.join(", "))
    }

    fn output(&self, unit: &str, port: &str) -> Result<u32, (String, Option<String>)> {
        let l = Layout {
            followers: self.n,
            attacks: self.attacks.len(),
        };
        let bad_port = |ports: &[&str], inputs: &[&str]| -> (String, Option<String>) {
            if inputs.contains(&port) {
                (
                    format!(
                        "`{unit}.{port}` is an input; a connection goes from an output to an input"
                    ),
                    Some(format!("the outputs of {unit} are: {}", ports.join(", "))),
                )
            } else {
                let help = did_you_mean(port, ports.iter().copied()).map_or(
                    format!("the outputs of {unit} are: {}", ports.join(", ")),
                    |c| format!("did you mean `{unit}.{c}`?"),
                );
                (format!("{unit} has no output `{port}`"), Some(help))
            }
        };
        if unit == "leader" {
            return match port {
                "x" => Ok(Layout::LEADER_X as u32),
                "v" => Ok(Layout::LEADER_V as u32),
                "a" => Ok(Layout::LEADER_A as u32),
                _ => Err(bad_port(&["x", "v", "a"], &[])),
            };
        }
        if let Some(i) = self.car_index(unit, "car") {
            self.check_car(unit, i)?;
            return match port {
                "x" => Ok(l.car_x(i) as u32),
                "v" => Ok(l.car_v(i) as u32),
                _ => Err(bad_port(&["x", "v"], &["accel"])),
            };
        }
        if let Some(i) = self.car_index(unit, "cacc") {
            self.check_car(unit, i)?;
            return match port {
                "accdes" => Ok(l.accdes(i) as u32),
                _ => Err(bad_port(&["accdes"], &CACC_INPUTS)),
            };
        }
        if let Some(j) = self.attacks.iter().position(|a| a == unit) {
            return match port {
                "output" => Ok(l.attack(j) as u32),
                _ => Err(bad_port(&["output"], &["input"])),
            };
        }
        Err(self.unknown_unit(unit))
    }

    fn unknown_unit(&self, unit: &str) -> (String, Option<String>) {
        let mut cands: Vec<String> = vec!["leader".into()];
        for i in 1..=self.n.min(64) {
            cands.push(format!("car{i}"));
            cands.push(format!("cacc{i}"));
        }
        cands.extend(self.attacks.iter().cloned());
        let help = did_you_mean(unit, cands.iter().map(String::as_str))
            .map_or_else(|| self.units_help(), |c| format!("did you mean `{c}`?"));
        if unit == "car0" || unit == "cacc0" {
            return (
                format!("there is no unit `{unit}`: cars and controllers are numbered from 1"),
                Some(self.units_help()),
            );
        }
        (format!("there is no unit `{unit}`"), Some(help))
    }

    fn check_car(&self, unit: &str, i: usize) -> Result<(), (String, Option<String>)> {
        if i < self.n {
            Ok(())
        } else {
            Err((
                format!(
                    "there is no unit `{unit}`: the platoon has {} followers",
                    self.n
                ),
                Some(self.units_help()),
            ))
        }
    }

    fn input(&self, unit: &str, port: &str) -> Result<InPort, (String, Option<String>)> {
        let bad_port = |ports: &[&str], outputs: &[&str]| -> (String, Option<String>) {
            if outputs.contains(&port) {
                (format!("`{unit}.{port}` is an output; a connection goes from an output to an input"), Some(format!("the inputs of {unit} are: {}", ports.join(", "))))
            } else {
                let help = did_you_mean(port, ports.iter().copied()).map_or(
                    format!("the inputs of {unit} are: {}", ports.join(", ")),
                    |c| format!("did you mean `{unit}.{c}`?"),
                );
                (format!("{unit} has no input `{port}`"), Some(help))
            }
        };
        if unit == "leader" {
            return Err((
                "the leader has no inputs (its acceleration is its profile)".into(),
                None,
            ));
        }
        if let Some(i) = self.car_index(unit, "car") {
            self.check_car(unit, i)?;
            return match port {
                "accel" => Ok(InPort::CarAccel(i)),
                _ => Err(bad_port(&["accel"], &["x", "v"])),
            };
        }
        if let Some(i) = self.car_index(unit, "cacc") {
            self.check_car(unit, i)?;
            return match CACC_INPUTS.iter().position(|p| *p == port) {
                Some(s) => Ok(InPort::Cacc(i, s)),
                None => Err(bad_port(&CACC_INPUTS, &["accdes"])),
            };
        }
        if let Some(j) = self.attacks.iter().position(|a| a == unit) {
            return match port {
                "input" => Ok(InPort::Attack(j)),
                _ => Err(bad_port(&["input"], &["output"])),
            };
        }
        Err(self.unknown_unit(unit))
    }

    /// `"A.p -> B.q"`.
    fn connection(&self, s: &str) -> Result<(u32, InPort), (String, Option<String>)> {
        let Some((a, b)) = s.split_once("->") else {
            return Err((
                format!("`{s}` is not a connection"),
                Some("write \"unit.port -> unit.port\", e.g. \"car1.x -> cacc2.x_prec\"".into()),
            ));
        };
        let port = |p: &str| -> Result<(String, String), (String, Option<String>)> {
            let p = p.trim();
            match p.split_once('.') {
                Some((u, q)) if !u.is_empty() && !q.is_empty() && !q.contains('.') => {
                    Ok((u.to_string(), q.to_string()))
                }
                _ => Err((
                    format!("`{p}` is not a port"),
                    Some("write unit.port, e.g. car1.x".into()),
                )),
            }
        };
        let (ua, pa) = port(a)?;
        let (ub, pb) = port(b)?;
        Ok((self.output(&ua, &pa)?, self.input(&ub, &pb)?))
    }

    fn input_name(&self, p: InPort) -> String {
        match p {
            InPort::CarAccel(i) => format!("car{}.accel", i + 1),
            InPort::Cacc(i, s) => format!("cacc{}.{}", i + 1, CACC_INPUTS[s]),
            InPort::Attack(j) => format!("{}.input", self.attacks[j]),
        }
    }

    fn output_name(&self, o: usize, l: Layout) -> String {
        let n = self.n;
        match o {
            0 => "leader.x".into(),
            1 => "leader.v".into(),
            2 => "leader.a".into(),
            o if o < 3 + 2 * n => format!(
                "car{}.{}",
                (o - 3) / 2 + 1,
                if (o - 3) % 2 == 0 { "x" } else { "v" }
            ),
            o if o < 3 + 3 * n => format!("cacc{}.accdes", o - 3 - 2 * n + 1),
            o => self
                .attacks
                .get(o - l.attack(0))
                .map_or("?".into(), |a| format!("{a}.output")),
        }
    }
}

/// Dependency order of the algebraic units, or the units of a loop.
fn sync_order(
    caccs: &[Cacc],
    attacks: &[AttackUnit],
    l: Layout,
) -> Result<Vec<Algebraic>, Vec<String>> {
    let n = caccs.len();
    let m = attacks.len();
    let node_of = |o: u32| -> Option<usize> {
        let o = o as usize;
        if o >= l.accdes(0) && o < l.accdes(0) + n {
            Some(o - l.accdes(0))
        } else if m > 0 && o >= l.attack(0) {
            Some(n + o - l.attack(0))
        } else {
            None
        }
    };
    let deps: Vec<Vec<usize>> = (0..n + m)
        .map(|u| {
            if u < n {
                caccs[u].inputs.iter().filter_map(|&s| node_of(s)).collect()
            } else {
                node_of(attacks[u - n].input).into_iter().collect()
            }
        })
        .collect();
    // Depth-first topological sort, deterministic in unit order.
    let mut state = vec![0u8; n + m];
    let mut order = Vec::with_capacity(n + m);
    let name = |u: usize| {
        if u < n {
            format!("cacc{}", u + 1)
        } else {
            attacks[u - n].name.clone()
        }
    };
    for start in 0..n + m {
        if state[start] != 0 {
            continue;
        }
        let mut stack = vec![(start, 0usize)];
        state[start] = 1;
        while let Some(&mut (u, ref mut next)) = stack.last_mut() {
            if *next < deps[u].len() {
                let d = deps[u][*next];
                *next += 1;
                match state[d] {
                    0 => {
                        state[d] = 1;
                        stack.push((d, 0));
                    }
                    1 => {
                        let pos = stack.iter().position(|&(x, _)| x == d).unwrap_or(0);
                        let mut cycle: Vec<String> =
                            stack[pos..].iter().map(|&(x, _)| name(x)).collect();
                        cycle.push(name(d));
                        cycle.reverse();
                        return Err(cycle);
                    }
                    _ => {}
                }
            } else {
                state[u] = 2;
                order.push(if u < n {
                    Algebraic::Cacc(u)
                } else {
                    Algebraic::Attack(u - n)
                });
                stack.pop();
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const PAPER: &str = r#"
name = "t"
h = 0.1
T = 100
master = "jacobi"
precision = "f32-cacc"
[[car]]
x0 = 25
v0 = 5
[[car]]
x0 = 15
v0 = 5
[[car]]
x0 = 5
v0 = 5
[[attack]]
on = "car1.x -> cacc2.x_prec"
kind = "permanent"
attack_time = 10
value = -14
"#;

    fn err(text: &str, sets: &[(&str, &str)]) -> ScenarioError {
        let sets: Vec<(String, String)> = sets
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        load("s.toml", text, &sets).expect_err("should fail")
    }

    #[test]
    fn paper_scenario_compiles_with_authors_gains() {
        let m = load("s.toml", PAPER, &[]).unwrap();
        assert_eq!(m.steps, 1000);
        assert_eq!(m.cars.len(), 3);
        assert_eq!(m.units(), 8);
        let g = m.caccs[0].gains;
        // float32 wn = 0.2 promoted: a5 = -(wn*wn) in double.
        let wn = 0.2f32 as f64;
        assert_eq!(g.a, [0.5, 0.5, -1.5 * wn, -(0.5 * wn), -(wn * wn)]);
        let a = &m.attacks[0];
        assert_eq!(a.name, "attack1");
        assert_eq!(m.caccs[1].inputs[slot::X_PREC] as usize, m.layout.attack(0));
        assert_eq!(a.input as usize, m.layout.car_x(0));
        // other consumers of car1.x still see the truth
        assert_eq!(m.caccs[0].inputs[slot::X] as usize, m.layout.car_x(0));
        assert_eq!(a.schedule.as_ref().unwrap().first_active(), Some(101));
    }

    #[test]
    fn overrides_apply_and_are_located() {
        let m = load(
            "s.toml",
            PAPER,
            &[
                ("attack1.value".into(), "14".into()),
                ("h".into(), "0.05".into()),
                ("car2.x0".into(), "16".into()),
            ],
        )
        .unwrap();
        assert_eq!(m.attacks[0].value, AttackValue::Const(Param::Point(14.0)));
        assert_eq!(m.steps, 2000);
        assert_eq!(m.cars[1].x0, Param::Point(16.0));
        let m = load(
            "s.toml",
            PAPER,
            &[
                ("attack1.kind".into(), "periodic".into()),
                ("attack1.period".into(), "1.5".into()),
            ],
        )
        .unwrap();
        assert_eq!(m.attacks[0].timing.kind, AttackKind::Periodic);
        let m = load(
            "s.toml",
            PAPER,
            &[("attack1.value".into(), "[0, 14]".into())],
        )
        .unwrap();
        assert_eq!(
            m.attacks[0].value,
            AttackValue::Const(Param::Range(0.0, 14.0))
        );
        let e = err(PAPER, &[("attack1.vaule", "3")]);
        assert_eq!(
            e.origin,
            Origin::Set {
                key: "attack1.vaule".into()
            }
        );
        assert!(e.to_string().contains("did you mean `value`"), "{e}");
        let e = err(PAPER, &[("h", "-1")]);
        assert_eq!(e.origin, Origin::Set { key: "h".into() });
        let e = err(PAPER, &[("attack2.value", "1")]);
        assert!(
            e.message.contains("no attack or table is named `attack2`"),
            "{e}"
        );
        let e = err(PAPER, &[("car9.x0", "1")]);
        assert!(e.message.contains("car9 does not exist"), "{e}");
        let e = err(PAPER, &[("attack1.value", "[1, 2, 3]")]);
        assert_eq!(
            e.origin,
            Origin::Set {
                key: "attack1.value".into()
            }
        );
        let e = err(PAPER, &[("master", "jacobii")]);
        assert!(e.to_string().contains("did you mean `jacobi`"), "{e}");
    }

    #[test]
    fn count_followers_and_set_materialises_cars() {
        let text = "[followers]\ncount = 4\n";
        let m = load("s.toml", text, &[]).unwrap();
        assert_eq!(m.cars.len(), 4);
        assert_eq!(m.cars[0].x0, Param::Point(40.0 - 19.0));
        assert_eq!(m.cars[3].x0, Param::Point(40.0 - 4.0 * 19.0));
        let m = load("s.toml", text, &[("car3.v0".into(), "7".into())]).unwrap();
        assert_eq!(m.cars[2].v0, Param::Point(7.0));
        assert_eq!(m.cars[1].v0, Param::Point(10.0));
    }

    #[test]
    fn located_errors() {
        let e = err("h = 0.1\nT = 100.05\n[followers]\ncount = 3\n", &[]);
        assert_eq!(e.origin, Origin::File { line: 2, column: 5 });
        assert!(e.message.contains("not a whole number of steps"), "{e}");
        let e = err("[followers]\ncount = 0\n", &[]);
        assert!(e.message.contains("at least one follower"), "{e}");
        let e = err("", &[]);
        assert!(e.message.contains("no followers"), "{e}");
        let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc3.x_prec\"\nattack_time = 10\nvalue = 1\n", &[]);
        assert!(e.message.contains("cacc3.x_prec is fed by car2.x"), "{e}");
        assert_eq!(e.origin, Origin::File { line: 4, column: 6 });
        let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_perc\"\nattack_time = 10\nvalue = 1\n", &[]);
        assert!(e.to_string().contains("did you mean `cacc2.x_prec`"), "{e}");
        let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10.05\nvalue = 1\n", &[]);
        assert!(e.message.contains("not on the step grid"), "{e}");
        let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nkind = \"periodic\"\nperiod = 0.01\nattack_time = 10\nvalue = 1\n", &[]);
        assert!(e.message.contains("shorter than one step"), "{e}");
        let e = err("connections = [\"car1.x -> cacc3.x_prec\", \"car2.x -> cacc3.x_prec\"]\n[followers]\ncount = 3\n", &[]);
        assert!(e.message.contains("already has a source"), "{e}");
        let e = err("h = nan\n[followers]\ncount = 3\n", &[]);
        assert!(e.message.contains("finite"), "{e}");
        let e = err("[followers]\ncount = 1000000\n", &[]);
        assert!(e.message.contains("at most 100000"), "{e}");
        let e = err("master = \"synchronous\"\nconnections = [\"cacc2.accdes -> cacc1.acc_prec\"]\n[followers]\ncount = 2\n", &[]);
        assert!(e.message.contains("algebraic loop"), "{e}");
    }

    #[test]
    fn synchronous_order_is_topological() {
        let text = "master = \"synchronous\"\n[followers]\ncount = 3\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nattack_time = 10\nvalue = 1\n";
        let m = load("s.toml", text, &[]).unwrap();
        let pos = |u: Algebraic| m.order.iter().position(|&x| x == u).unwrap();
        assert!(pos(Algebraic::Cacc(0)) < pos(Algebraic::Attack(0)));
        assert!(pos(Algebraic::Attack(0)) < pos(Algebraic::Cacc(1)));
        assert!(pos(Algebraic::Cacc(1)) < pos(Algebraic::Cacc(2)));
    }
}
