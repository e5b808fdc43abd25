//! `--set KEY=VALUE` overrides: the value normalised to TOML, the key
//! resolved to a table (`carN`, an attack's name, or a top-level table), and
//! the parsed value's spans shifted to where it lives in the override arena.

use super::ctx::format_float;
use super::MAX_FOLLOWERS;
use crate::error::{did_you_mean, Origin, ScenarioError, SourceMap};
use std::ops::Range;
use toml::de::{DeArray, DeTable, DeValue};
use toml::Spanned;

/// `periodic` is the string "periodic", `.5` the number 0.5: what a shell user means.
pub(super) fn normalise_value(value: &str) -> String {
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

const ALIASES: [(&str, &str); 3] = [("horizon", "T"), ("start", "attack_time"), ("lag", "delay")];

/// A field given under both its names (`T` and `horizon`, `attack_time` and
/// `start`): serde would say "duplicate field `T`" at 1:1; name both, with their lines.
pub(super) fn check_aliases(map: &SourceMap, root: &DeTable) -> Result<(), ScenarioError> {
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

pub(super) fn apply_override<'a>(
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
        table = car_table(map, table, n, &span)?;
        rest = &parts[1..];
    } else if parts.len() > 1
        && (!TOP_LEVEL_TABLES.contains(&parts[0]) || names_a_unit_field(table, &parts))
    {
        table = attack_table(map, table, parts[0], &span)?;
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

/// The `[[car]]` table `carN` addresses; with `followers.count` and no
/// `[[car]]`, the count's empty tables are made first.
fn car_table<'t, 'a>(
    map: &SourceMap,
    table: &'t mut DeTable<'a>,
    n: usize,
    span: &Range<usize>,
) -> Result<&'t mut DeTable<'a>, ScenarioError> {
    let err = |msg: String, help: Option<String>| map.error(Some(span.clone()), None, msg, help);
    let key_of = |s: &str| -> Spanned<toml::de::DeString<'a>> {
        Spanned::new(span.clone(), s.to_string().into())
    };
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
    Ok(t)
}

/// The `[[attack]]`, `[[link]]` or `[[detector]]` table named `unit` (its
/// `name`, or `attackN`, `linkN`, `detectorN` by position).
fn attack_table<'t, 'a>(
    map: &SourceMap,
    table: &'t mut DeTable<'a>,
    unit: &str,
    span: &Range<usize>,
) -> Result<&'t mut DeTable<'a>, ScenarioError> {
    let err = |msg: String, help: Option<String>| map.error(Some(span.clone()), None, msg, help);
    let mut found = None;
    let mut names = Vec::new();
    for kind in UNIT_ARRAYS {
        let Some(DeValue::Array(units)) = table.get(kind).map(|a| a.get_ref()) else {
            continue;
        };
        for (i, a) in units.iter().enumerate() {
            let name = a
                .get_ref()
                .get("name")
                .and_then(|n| n.get_ref().as_str())
                .map(str::to_string)
                .unwrap_or_else(|| format!("{kind}{}", i + 1));
            if name == unit && found.is_none() {
                found = Some((kind, i));
            }
            names.push(name);
        }
    }
    let Some((kind, i)) = found else {
        let mut cands: Vec<&str> = TOP_LEVEL_TABLES.to_vec();
        cands.extend(names.iter().map(String::as_str));
        let help = match did_you_mean(unit, cands.iter().copied()) {
            Some(c) => format!("did you mean `{c}`?"),
            None if names.is_empty() => {
                "the scenario has no [[attack]], [[link]] or [[detector]]; tables are: ".to_string()
                    + &TOP_LEVEL_TABLES.join(", ")
            }
            None => format!("the attacks, links and detectors are: {}", names.join(", ")),
        };
        return Err(err(
            format!("no attack, link, detector or table is named `{unit}`"),
            Some(help),
        ));
    };
    let Some(DeValue::Array(units)) = table.get_mut(kind).map(|a| a.get_mut()) else {
        unreachable!("found above");
    };
    let Some(DeValue::Table(t)) = units.get_mut(i).map(|a| a.get_mut()) else {
        return Err(err(format!("[[{kind}]] entries must be tables"), None));
    };
    Ok(t)
}

/// The `[radar]` table's fields: `radar.<field>` is the table's, any other
/// `radar.<field>` is a unit's when a unit is named `radar` (a radar check
/// often is).
const RADAR_FIELDS: [&str; 3] = ["gap_noise", "speed_noise", "seed"];

/// Whether a key that starts with a table's name (`radar`) means a unit of
/// that name: one exists and the field is not the table's.
fn names_a_unit_field(table: &DeTable, parts: &[&str]) -> bool {
    parts[0] == "radar"
        && !RADAR_FIELDS.contains(&parts[1])
        && UNIT_ARRAYS.iter().any(|kind| {
            let Some(DeValue::Array(units)) = table.get(*kind).map(|a| a.get_ref()) else {
                return false;
            };
            units.iter().any(|a| {
                a.get_ref().get("name").and_then(|n| n.get_ref().as_str()) == Some(parts[0])
            })
        })
}

/// The arrays of unit tables a `--set` key's first part may name.
const UNIT_ARRAYS: [&str; 3] = ["attack", "link", "detector"];

/// Most dot-separated parts in a `--set` key (`leader.profile.amplitude` has 3).
const MAX_KEY_DEPTH: usize = 8;

/// Tables a dotted `--set` key may start with (anything else names an attack).
const TOP_LEVEL_TABLES: [&str; 10] = [
    "leader",
    "followers",
    "gains",
    "limits",
    "broken",
    "car",
    "engine",
    "controller",
    "radar",
    "network",
];
