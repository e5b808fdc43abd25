//! TOML diagnostics: serde's messages in the file's words, with a
//! suggestion or what to write, and the shape checks serde cannot word well.

use crate::error::{did_you_mean, ScenarioError, SourceMap};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

pub(crate) fn toml_error(map: &SourceMap, e: toml::de::Error) -> ScenarioError {
    let msg = plain_types(e.message().trim());
    let help = suggestion(&msg).or_else(|| missing_help(&msg));
    // Every error serde reports here carries a span; the file's start is the fallback.
    map.error(Some(e.span().unwrap_or(0..0)), None, msg, help)
}

/// Turns serde's "unknown field `x`, expected one of `a`, `b`" (or variant) into a suggestion.
pub(crate) fn suggestion(msg: &str) -> Option<String> {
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

/// Tables must be tables: serde would read `leader = [1, 2]` as a struct by
/// position, and say "invalid length 2, expected struct RawLeader".
pub(super) fn check_shapes(map: &SourceMap, root: &DeTable) -> Result<(), ScenarioError> {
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
    for key in [
        "leader",
        "followers",
        "gains",
        "limits",
        "broken",
        "engine",
        "controller",
        "radar",
        "network",
    ] {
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
    for key in ["car", "attack", "link", "property"] {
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
