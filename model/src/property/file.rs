//! Property files: TOML made of `[[property]]` entries (`name`, `formula`),
//! checked for syntax with errors located in the file.

use super::compile::BUILTINS;
use super::parse::{parse, KEYWORDS};
use crate::error::{did_you_mean, ScenarioError, SourceMap};
use crate::model::PropertySource;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    property: Option<Vec<Spanned<RawProperty>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProperty {
    name: Spanned<String>,
    formula: Spanned<String>,
}

/// Whether other formulas can refer to `s` by name: a word of letters, digits
/// and `_`, starting with a letter or `_`, with single inner dashes.
pub fn is_property_name(s: &str) -> bool {
    let mut segs = s.split('-');
    let first_ok = segs.next().is_some_and(|f| {
        f.chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
    });
    first_ok
        && s.split('-').all(|seg| {
            !seg.is_empty() && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
        && !KEYWORDS.contains(&s)
}

/// Reads a TOML file of `[[property]]` entries, checking names and formula syntax.
/// Signals and references are checked later, against a model, by `resolve`.
pub fn parse_property_file(
    source_name: &str,
    text: &str,
) -> Result<Vec<PropertySource>, ScenarioError> {
    let map = SourceMap::new(source_name, text);
    let raw: RawFile = toml::from_str(text).map_err(|e| toml_error(&map, e))?;
    let mut out: Vec<PropertySource> = Vec::new();
    for (i, p) in raw.property.iter().flatten().enumerate() {
        let p = p.get_ref();
        let name = p.name.get_ref();
        let field = |f: &str| Some(format!("property[{}].{f}", i + 1));
        if !is_property_name(name) {
            let msg = if KEYWORDS.contains(&name.as_str()) {
                format!("`{name}` is a keyword, not a property name")
            } else {
                format!("`{name}` is not a property name")
            };
            return Err(map.error(
                Some(p.name.span()),
                field("name"),
                msg,
                Some("use letters, digits, _ and -, starting with a letter, so that other formulas can refer to it".to_string()),
            ));
        }
        if BUILTINS.iter().any(|b| b.0 == name) {
            return Err(map.error(
                Some(p.name.span()),
                field("name"),
                format!("`{name}` is a built-in property"),
                Some("give your property another name".to_string()),
            ));
        }
        if out.iter().any(|q| q.name == *name) {
            return Err(map.error(
                Some(p.name.span()),
                field("name"),
                format!("two properties are named `{name}`"),
                None,
            ));
        }
        let formula = p.formula.get_ref();
        if let Err(e) = parse(formula) {
            let span = p.formula.span();
            let at = formula_offset(text, span.clone(), formula, e.column).unwrap_or(span.start);
            return Err(map.error(Some(at..at + 1), field("formula"), e.message, e.help));
        }
        out.push(PropertySource {
            name: name.clone(),
            formula: formula.clone(),
        });
    }
    Ok(out)
}

/// Byte offset in the file of `column` of the formula, when the TOML string is
/// written without escapes (so the file holds the formula verbatim).
fn formula_offset(
    text: &str,
    span: std::ops::Range<usize>,
    formula: &str,
    column: usize,
) -> Option<usize> {
    let raw = text.get(span.clone())?;
    let inner = raw
        .strip_prefix('"')
        .and_then(|r| r.strip_suffix('"'))
        .or_else(|| raw.strip_prefix('\'').and_then(|r| r.strip_suffix('\'')))?;
    if inner != formula {
        return None;
    }
    let byte = formula
        .char_indices()
        .nth(column.saturating_sub(1))
        .map_or(formula.len(), |(b, _)| b);
    Some(span.start + 1 + byte)
}

fn toml_error(map: &SourceMap, e: toml::de::Error) -> ScenarioError {
    let msg = e.message().trim().to_string();
    let mut help = None;
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        if let Some((word, expected)) = rest.split_once('`') {
            let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            help = Some(match did_you_mean(word, candidates.iter().copied()) {
                Some(c) => format!("did you mean `{c}`?"),
                None => format!("the fields allowed here are: {}", candidates.join(", ")),
            });
        }
    }
    map.error(e.span(), None, msg, help)
}
