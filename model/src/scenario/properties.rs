//! What a run is judged by: the scenario's named properties, the `[broken]`
//! table, and the actuator `[limits]` on the applied acceleration.

use super::ctx::{opt_f64, Ctx, Num};
use super::raw::{RawBroken, RawLimits, RawProperty};
use super::S;
use crate::error::ScenarioError;
use crate::model::{BrokenSpec, PropertySource};

/// `[limits]`: the applied acceleration's bounds, if any.
pub(super) fn compile_limits(
    c: &Ctx,
    raw: &Option<S<RawLimits>>,
) -> Result<Option<(f64, f64)>, ScenarioError> {
    Ok(match raw {
        None => None,
        Some(l) => {
            let span = l.span();
            let l = l.get_ref();
            let lo = opt_f64(c, &l.accel_min, "limits.accel_min", f64::NEG_INFINITY)?;
            let hi = opt_f64(c, &l.accel_max, "limits.accel_max", f64::INFINITY)?;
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
    })
}

/// `[broken]`: when the platoon counts as broken.
pub(super) fn compile_broken(
    c: &Ctx,
    raw: &Option<S<RawBroken>>,
    horizon: f64,
) -> Result<BrokenSpec, ScenarioError> {
    Ok(match raw {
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
    })
}

/// The `[[property]]` tables: names checked, formulas parsed (resolved against the model later).
pub(super) fn compile_properties(
    c: &Ctx,
    raw: &Option<Vec<S<RawProperty>>>,
) -> Result<Vec<PropertySource>, ScenarioError> {
    let mut properties = Vec::new();
    for (i, p) in raw.iter().flatten().enumerate() {
        let p = p.get_ref();
        let name = p.name.get_ref().clone();
        let field = |f: &str| format!("property[{}].{f}", i + 1);
        check_property_name(c, &p.name, &field("name"))?;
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
    Ok(properties)
}

/// A scenario property's name must be one other formulas can refer to, and not a built-in's.
pub(crate) fn check_property_name(
    c: &Ctx,
    name: &S<String>,
    field: &str,
) -> Result<(), ScenarioError> {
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
