//! `kind = "linear"` scenario files: serde types with spans, then checks with
//! located errors through the scenario loader's own machinery (`with_root`
//! for `--set`, `Ctx` for located messages, `toml_error` for serde's).

use super::{InputRange, LinearSystem, Mode, Switching, TimeSemantics};
use crate::error::ScenarioError;
use crate::model::PropertySource;
use crate::scenario::ctx::{on_grid, Ctx, Num, WHOLE};
use crate::scenario::diagnostics::toml_error;
use crate::scenario::properties::check_property_name;
use crate::scenario::{with_root, MAX_STEPS, S};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;

/// Largest state dimension (dense n x n matrices per mode).
pub const MAX_STATES: usize = 200;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLinear {
    kind: S<String>,
    name: Option<String>,
    description: Option<String>,
    h: Option<S<f64>>,
    #[serde(rename = "T")]
    horizon: S<f64>,
    states: S<Vec<String>>,
    input: Vec<S<RawInput>>,
    /// State name -> value or `[lo, hi]`; unlisted states start at 0.
    initial: Option<BTreeMap<S<String>, S<RawRange>>>,
    mode: Vec<S<RawMode>>,
    switching: S<RawSwitching>,
    /// `sampled` (default) or `dense`.
    time: Option<S<String>>,
    property: Option<Vec<S<RawProp>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInput {
    name: S<String>,
    lo: S<f64>,
    hi: S<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawRange {
    Point(f64),
    Range([f64; 2]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMode {
    name: S<String>,
    #[serde(rename = "A")]
    a: S<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    b: S<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSwitching {
    /// `fixed` or `any`.
    kind: S<String>,
    /// fixed: the times the modes start at (the first 0).
    at: Option<S<Vec<f64>>>,
    /// fixed: the mode from each time on.
    modes: Option<S<Vec<String>>>,
    /// any: the first mode (default: either).
    initial: Option<S<String>>,
    /// any: seconds a mode is kept at least once entered (default 0): one
    /// number for every mode, or a table `{ mode = seconds }`.
    min_dwell: Option<S<RawDwell>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawDwell {
    All(f64),
    Per(BTreeMap<String, f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProp {
    name: S<String>,
    formula: S<String>,
}

/// Whether a scenario text declares `kind = "linear"` (without compiling it).
pub fn is_linear(text: &str) -> bool {
    toml::de::DeTable::parse(text).is_ok_and(|t| {
        t.get_ref()
            .get("kind")
            .and_then(|v| v.get_ref().as_str())
            .is_some_and(|k| k == "linear")
    })
}

/// Reads a `kind = "linear"` scenario, applying `--set KEY=VALUE` overrides (e.g. `h=0.02`).
pub fn load_linear(
    source_name: &str,
    text: &str,
    overrides: &[(String, String)],
) -> Result<LinearSystem, ScenarioError> {
    with_root(
        source_name,
        text,
        overrides,
        |_, _| Ok(()),
        |map, root| {
            let raw = RawLinear::deserialize(toml::de::Deserializer::from(root))
                .map_err(|e| toml_error(map, e))?;
            compile(&Ctx { map }, raw)
        },
    )
}

fn compile(c: &Ctx, raw: RawLinear) -> Result<LinearSystem, ScenarioError> {
    if raw.kind.get_ref() != "linear" {
        return Err(c.err(
            raw.kind.span(),
            "kind",
            format!("expected \"linear\", found \"{}\"", raw.kind.get_ref()),
            None,
        ));
    }
    let states = compile_states(c, &raw.states)?;
    let h = match &raw.h {
        Some(h) => c.positive(h, "h")?,
        None => 0.1,
    };
    let t = c.positive(&raw.horizon, "T")?;
    let steps = on_grid(c, t, h, raw.horizon.span(), "T")? as usize;
    if steps == 0 || steps > MAX_STEPS {
        return Err(c.err(
            raw.horizon.span(),
            "T",
            format!("{steps} steps: expected 1 to {MAX_STEPS}"),
            None,
        ));
    }
    let inputs = compile_inputs(c, &raw.input)?;
    let modes = compile_modes(c, &raw.mode, states.len(), inputs.len())?;
    let initial = compile_initial(c, &raw.initial, &states)?;
    let switching = compile_switching(c, &raw.switching, &modes, h, steps)?;
    let time = compile_time(c, &raw.time)?;
    let properties = compile_props(c, &raw.property)?;
    let name = raw.name.unwrap_or_else(|| {
        std::path::Path::new(&c.map.name)
            .file_stem()
            .map_or("linear".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(LinearSystem {
        name,
        description: raw.description.unwrap_or_default(),
        source: c.map.name.clone(),
        states,
        inputs,
        modes,
        initial,
        h,
        steps,
        switching,
        time,
        properties,
    })
}

/// `time`: `sampled` (default) or `dense` (under either switching).
fn compile_time(c: &Ctx, raw: &Option<S<String>>) -> Result<TimeSemantics, ScenarioError> {
    let Some(v) = raw else {
        return Ok(TimeSemantics::Sampled);
    };
    let time = match v.get_ref().as_str() {
        "sampled" => TimeSemantics::Sampled,
        "dense" => TimeSemantics::Dense,
        other => {
            return Err(c.err(
                v.span(),
                "time",
                format!("unknown time semantics `{other}`: expected \"sampled\" or \"dense\""),
                Some(
                    "\"sampled\": the states at the steps k h, the input held over each step; \"dense\": every instant, inputs varying within a step".into(),
                ),
            ))
        }
    };
    Ok(time)
}

fn compile_states(c: &Ctx, raw: &S<Vec<String>>) -> Result<Vec<String>, ScenarioError> {
    let names = raw.get_ref();
    let bad = |msg: String| c.err(raw.span(), "states", msg, None);
    if names.is_empty() || names.len() > MAX_STATES {
        return Err(bad(format!(
            "{} states: expected 1 to {MAX_STATES}",
            names.len()
        )));
    }
    for (i, n) in names.iter().enumerate() {
        let word = n.starts_with(|ch: char| ch.is_ascii_alphabetic() || ch == '_')
            && n.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_');
        if !word || crate::property::parse(n).is_err() {
            return Err(bad(format!(
                "`{n}` cannot be a signal of a formula (letters, digits and _, starting with a letter, not a keyword)"
            )));
        }
        if names[..i].contains(n) {
            return Err(bad(format!("two states are named `{n}`")));
        }
    }
    Ok(names.clone())
}

fn compile_inputs(c: &Ctx, raw: &[S<RawInput>]) -> Result<Vec<InputRange>, ScenarioError> {
    let mut out: Vec<InputRange> = Vec::new();
    for (i, r) in raw.iter().enumerate() {
        let f = |s: &str| format!("input[{}].{s}", i + 1);
        let r = r.get_ref();
        let lo = c.finite(&r.lo, &f("lo"))?;
        let hi = c.finite(&r.hi, &f("hi"))?;
        if lo > hi {
            return Err(c.err(
                r.lo.span(),
                &f("lo"),
                format!("lo = {} is above hi = {}", Num(lo), Num(hi)),
                None,
            ));
        }
        let name = unique_name(
            c,
            out.iter().map(|o| &o.name),
            &r.name,
            &f("name"),
            "inputs",
        )?;
        out.push(InputRange { name, lo, hi });
    }
    Ok(out)
}

/// A matrix of `rows` rows of `cols` finite numbers, row-major.
fn matrix(
    c: &Ctx,
    raw: &S<Vec<Vec<f64>>>,
    field: &str,
    rows: usize,
    cols: usize,
) -> Result<Vec<f64>, ScenarioError> {
    let m = raw.get_ref();
    let bad = |msg: String| c.err(raw.span(), field, msg, None);
    if m.len() != rows {
        return Err(bad(format!(
            "{} rows, expected {rows} (one per state)",
            m.len()
        )));
    }
    let mut out = Vec::with_capacity(rows * cols);
    for (i, row) in m.iter().enumerate() {
        if row.len() != cols {
            return Err(bad(format!(
                "row {} has {} entries, expected {cols}",
                i + 1,
                row.len()
            )));
        }
        if let Some(x) = row.iter().find(|x| !x.is_finite()) {
            return Err(bad(format!(
                "row {}: expected finite numbers, found {}",
                i + 1,
                Num(*x)
            )));
        }
        out.extend_from_slice(row);
    }
    Ok(out)
}

fn compile_modes(
    c: &Ctx,
    raw: &[S<RawMode>],
    n: usize,
    p: usize,
) -> Result<Vec<Mode>, ScenarioError> {
    if raw.is_empty() {
        return Err(c.err(
            WHOLE,
            "mode",
            "no [[mode]]",
            Some("give at least one mode with A and B".into()),
        ));
    }
    let mut out: Vec<Mode> = Vec::new();
    for (i, r) in raw.iter().enumerate() {
        let f = |s: &str| format!("mode[{}].{s}", i + 1);
        let r = r.get_ref();
        let name = unique_name(c, out.iter().map(|m| &m.name), &r.name, &f("name"), "modes")?;
        let a = matrix(c, &r.a, &f("A"), n, n)?;
        let b = matrix(c, &r.b, &f("B"), n, p)?;
        out.push(Mode { name, a, b });
    }
    Ok(out)
}

fn compile_initial(
    c: &Ctx,
    raw: &Option<BTreeMap<S<String>, S<RawRange>>>,
    states: &[String],
) -> Result<Vec<(f64, f64)>, ScenarioError> {
    let mut out = vec![(0.0, 0.0); states.len()];
    for (k, v) in raw.iter().flatten() {
        let field = format!("initial.{}", k.get_ref());
        let Some(i) = states.iter().position(|s| s == k.get_ref()) else {
            let help = crate::error::did_you_mean(k.get_ref(), states.iter().map(String::as_str))
                .map(|s| format!("did you mean `{s}`?"));
            return Err(c.err(
                k.span(),
                &field,
                format!("no state `{}`", k.get_ref()),
                help,
            ));
        };
        let (lo, hi) = match *v.get_ref() {
            RawRange::Point(x) => (x, x),
            RawRange::Range([lo, hi]) => (lo, hi),
        };
        if !lo.is_finite() || !hi.is_finite() || lo > hi {
            return Err(c.err(
                v.span(),
                &field,
                format!(
                    "expected a finite number or [lo, hi] with lo <= hi, found [{}, {}]",
                    Num(lo),
                    Num(hi)
                ),
                None,
            ));
        }
        out[i] = (lo, hi);
    }
    Ok(out)
}

fn mode_index(
    c: &Ctx,
    modes: &[Mode],
    name: &str,
    span: Range<usize>,
    field: &str,
) -> Result<usize, ScenarioError> {
    modes.iter().position(|m| m.name == name).ok_or_else(|| {
        let help = crate::error::did_you_mean(name, modes.iter().map(|m| m.name.as_str()))
            .map(|s| format!("did you mean `{s}`?"))
            .or_else(|| {
                let names: Vec<&str> = modes.iter().map(|m| m.name.as_str()).collect();
                Some(format!("the modes are: {}", names.join(", ")))
            });
        c.err(span, field, format!("no mode `{name}`"), help)
    })
}

fn compile_switching(
    c: &Ctx,
    raw: &S<RawSwitching>,
    modes: &[Mode],
    h: f64,
    steps: usize,
) -> Result<Switching, ScenarioError> {
    let s = raw.get_ref();
    match s.kind.get_ref().as_str() {
        "fixed" => fixed(c, raw, modes, h, steps),
        "any" => {
            let initial = match &s.initial {
                Some(m) => Some(mode_index(
                    c,
                    modes,
                    m.get_ref(),
                    m.span(),
                    "switching.initial",
                )?),
                None => None,
            };
            let min_dwell = dwell(c, &s.min_dwell, modes, h)?;
            Ok(Switching::Any { initial, min_dwell })
        }
        other => Err(c.err(
            s.kind.span(),
            "switching.kind",
            format!("unknown switching `{other}`"),
            Some("use `fixed` (with at and modes) or `any` (with initial and min_dwell)".into()),
        )),
    }
}

/// Steps per mode from `min_dwell` (a number for all, or a table by mode name).
fn dwell(
    c: &Ctx,
    raw: &Option<S<RawDwell>>,
    modes: &[Mode],
    h: f64,
) -> Result<Vec<usize>, ScenarioError> {
    let Some(d) = raw else {
        return Ok(vec![0; modes.len()]);
    };
    let field = "switching.min_dwell";
    let steps = |v: f64| -> Result<usize, ScenarioError> {
        if !v.is_finite() {
            return Err(c.err(
                d.span(),
                field,
                format!("expected a finite time, found {}", Num(v)),
                None,
            ));
        }
        Ok(on_grid(c, v, h, d.span(), field)? as usize)
    };
    match d.get_ref() {
        RawDwell::All(v) => Ok(vec![steps(*v)?; modes.len()]),
        RawDwell::Per(map) => {
            let mut out = vec![0; modes.len()];
            for (name, v) in map {
                out[mode_index(c, modes, name, d.span(), field)?] = steps(*v)?;
            }
            Ok(out)
        }
    }
}

fn fixed(
    c: &Ctx,
    raw: &S<RawSwitching>,
    modes: &[Mode],
    h: f64,
    steps: usize,
) -> Result<Switching, ScenarioError> {
    let s = raw.get_ref();
    let (Some(at), Some(names)) = (&s.at, &s.modes) else {
        return Err(c.err(
            raw.span(),
            "switching",
            "fixed switching needs `at` and `modes`",
            Some("e.g. at = [0, 5], modes = [\"connected\", \"disconnected\"]".into()),
        ));
    };
    if at.get_ref().len() != names.get_ref().len() || at.get_ref().is_empty() {
        return Err(c.err(
            at.span(),
            "switching.at",
            format!(
                "{} times for {} modes: give one time per mode, the first 0",
                at.get_ref().len(),
                names.get_ref().len()
            ),
            None,
        ));
    }
    let mut segs: Vec<(usize, usize)> = Vec::new();
    for (&t, name) in at.get_ref().iter().zip(names.get_ref()) {
        let k = on_grid(c, t, h, at.span(), "switching.at")? as usize;
        if segs.last().is_some_and(|l| l.0 >= k) || (segs.is_empty() && k != 0) || k >= steps {
            return Err(c.err(
                at.span(),
                "switching.at",
                format!(
                    "the times must increase from 0 and stay before the horizon; found {}",
                    Num(t)
                ),
                None,
            ));
        }
        segs.push((
            k,
            mode_index(c, modes, name, names.span(), "switching.modes")?,
        ));
    }
    Ok(Switching::Fixed(segs))
}

fn compile_props(
    c: &Ctx,
    raw: &Option<Vec<S<RawProp>>>,
) -> Result<Vec<PropertySource>, ScenarioError> {
    let mut out: Vec<PropertySource> = Vec::new();
    for (i, p) in raw.iter().flatten().enumerate() {
        let p = p.get_ref();
        let f = |s: &str| format!("property[{}].{s}", i + 1);
        check_property_name(c, &p.name, &f("name"))?;
        let name = unique_name(
            c,
            out.iter().map(|q| &q.name),
            &p.name,
            &f("name"),
            "properties",
        )?;
        if let Err(e) = crate::property::parse(p.formula.get_ref()) {
            return Err(c.err(
                p.formula.span(),
                &f("formula"),
                format!(
                    "the formula of `{name}` does not parse: column {}: {}",
                    e.column, e.message
                ),
                e.help,
            ));
        }
        out.push(PropertySource {
            name,
            formula: p.formula.get_ref().clone(),
        });
    }
    Ok(out)
}

/// `name`, unless one of `taken` already has it (two `what` named alike).
fn unique_name<'a>(
    c: &Ctx,
    mut taken: impl Iterator<Item = &'a String>,
    name: &S<String>,
    field: &str,
    what: &str,
) -> Result<String, ScenarioError> {
    let n = name.get_ref();
    if taken.any(|t| t == n) {
        return Err(c.err(
            name.span(),
            field,
            format!("two {what} are named `{n}`"),
            None,
        ));
    }
    Ok(n.clone())
}
