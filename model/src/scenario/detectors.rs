//! `[[detector]]` tables, in file order: what each watches (`on`), its check
//! with its tolerance, and its response (monitor, or fallback to ACC).

use super::ctx::{Ctx, Num};
use super::raw::{DetectorKind, RawDetector, RawResponse};
use super::S;
use crate::control::{Acc, Fallback, CACC_INPUTS};
use crate::detector::{Check, Detector, Response};
use crate::error::ScenarioError;
use crate::model::{Cacc, Param};

/// Plexe's ACC gains (headway 1.5 s, lambda 0.1): a fallback detector's ACC
/// on a car without a `fallback` table of its own.
const PLEXE_ACC: Acc = Acc {
    headway: 1.5,
    lambda: 0.1,
    cruise: None,
};

/// Compiles the detectors; `taken` are the unit names a detector may not reuse.
pub(super) fn compile_detectors(
    c: &Ctx,
    raw: &[S<RawDetector>],
    caccs: &[Cacc],
    taken: impl Fn(&str) -> bool,
) -> Result<Vec<Detector>, ScenarioError> {
    let mut out: Vec<Detector> = Vec::with_capacity(raw.len());
    for (k, r) in raw.iter().enumerate() {
        let field = format!("detector[{}]", k + 1);
        let d = compile_one(c, r.get_ref(), &field, k, caccs)?;
        if taken(&d.name) || out.iter().any(|o| o.name == d.name) {
            let span = r.get_ref().name.as_ref().map_or(r.span(), |n| n.span());
            return Err(c.err(
                span,
                &format!("{field}.name"),
                format!("the name `{}` is already taken", d.name),
                Some("give every detector a name of its own, not a unit's or an attack's".into()),
            ));
        }
        out.push(d);
    }
    Ok(out)
}

fn compile_one(
    c: &Ctx,
    r: &RawDetector,
    field: &str,
    k: usize,
    caccs: &[Cacc],
) -> Result<Detector, ScenarioError> {
    let kind: DetectorKind = c.choice(
        &Some(r.kind.clone()),
        &format!("{field}.kind"),
        DetectorKind::Range,
    )?;
    let (car, slot) = watched(c, &r.on, &format!("{field}.on"), caccs.len())?;
    let needs_stream = matches!(kind, DetectorKind::Range | DetectorKind::Rate);
    let slot = match (needs_stream, slot) {
        (true, Some(s)) => s,
        (true, None) => {
            return Err(c.err(
                r.on.span(),
                &format!("{field}.on"),
                "a range or rate check watches one input stream",
                Some(format!(
                    "write on = \"cacc{}.x_prec\" (or another input: {})",
                    car + 1,
                    CACC_INPUTS.join(", ")
                )),
            ))
        }
        (false, _) => 0,
    };
    let check = check(c, r, field, kind, slot)?;
    let name = match &r.name {
        Some(n) => checked_name(c, n, &format!("{field}.name"))?,
        None => format!("detector{}", k + 1),
    };
    let response = match c.choice(
        &r.response,
        &format!("{field}.response"),
        RawResponse::Monitor,
    )? {
        RawResponse::Monitor => Response::Monitor,
        RawResponse::Fallback => Response::Fallback(fallback_acc(caccs[car].fallback.as_ref())),
    };
    Ok(Detector {
        name,
        car,
        check,
        response,
    })
}

/// The car's own fallback ACC if it has one, else Plexe's defaults.
fn fallback_acc(f: Option<&Fallback>) -> Acc {
    f.map_or(PLEXE_ACC, |f| f.acc)
}

/// `caccN.<input>` (car N - 1 and the slot) or `carN` / `caccN` (no slot).
fn watched(
    c: &Ctx,
    on: &S<String>,
    field: &str,
    n: usize,
) -> Result<(usize, Option<usize>), ScenarioError> {
    let text = on.get_ref().as_str();
    let (unit, port) = match text.split_once('.') {
        Some((u, p)) => (u, Some(p)),
        None => (text, None),
    };
    let bad = |msg: String| {
        c.err(
            on.span(),
            field,
            msg,
            Some(format!(
                "write on = \"caccN.x_prec\" for one stream or on = \"carN\", N = 1 .. {n}"
            )),
        )
    };
    let number = unit
        .strip_prefix("cacc")
        .or_else(|| unit.strip_prefix("car"))
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|&i| (1..=n).contains(&i))
        .ok_or_else(|| bad(format!("`{unit}` is not a follower of this platoon")))?;
    let slot = match port {
        None => None,
        Some(p) => Some(CACC_INPUTS.iter().position(|&s| s == p).ok_or_else(|| {
            bad(format!(
                "`{p}` is not an input of cacc{number} ({})",
                CACC_INPUTS.join(", ")
            ))
        })?),
    };
    Ok((number - 1, slot))
}

fn check(
    c: &Ctx,
    r: &RawDetector,
    field: &str,
    kind: DetectorKind,
    slot: usize,
) -> Result<Check, ScenarioError> {
    let tolerance = || tolerance(c, r, field);
    let refuse = |v: Option<std::ops::Range<usize>>, key: &str| -> Result<(), ScenarioError> {
        match v {
            Some(span) => Err(c.err(
                span,
                &format!("{field}.{key}"),
                format!("a {} check has no `{key}`", r.kind.get_ref()),
                Some(format!("drop {key}")),
            )),
            None => Ok(()),
        }
    };
    if kind != DetectorKind::Range {
        refuse(r.lo.as_ref().map(|v| v.span()), "lo")?;
        refuse(r.hi.as_ref().map(|v| v.span()), "hi")?;
    }
    if matches!(kind, DetectorKind::Range | DetectorKind::Sanity) {
        refuse(r.tolerance.as_ref().map(|v| v.span()), "tolerance")?;
    }
    Ok(match kind {
        DetectorKind::Range => range(c, r, field, slot)?,
        DetectorKind::Rate => Check::Rate {
            slot,
            tolerance: tolerance()?,
        },
        DetectorKind::Kinematic => Check::Kinematic {
            tolerance: tolerance()?,
        },
        DetectorKind::RadarGap => Check::RadarGap {
            tolerance: tolerance()?,
        },
        DetectorKind::RadarSpeed => Check::RadarSpeed {
            tolerance: tolerance()?,
        },
        DetectorKind::Sanity => Check::Sanity,
    })
}

fn range(c: &Ctx, r: &RawDetector, field: &str, slot: usize) -> Result<Check, ScenarioError> {
    let bound = |v: &Option<S<f64>>, key: &str, default: f64| {
        v.as_ref()
            .map_or(Ok(default), |v| c.finite(v, &format!("{field}.{key}")))
    };
    let lo = bound(&r.lo, "lo", f64::NEG_INFINITY)?;
    let hi = bound(&r.hi, "hi", f64::INFINITY)?;
    if r.lo.is_none() && r.hi.is_none() {
        return Err(c.err(
            r.kind.span(),
            field,
            "a range check needs its bounds",
            Some("write lo = ..., hi = ... (either may be left out, but not both)".into()),
        ));
    }
    if lo > hi {
        let span = r.hi.as_ref().map_or(r.kind.span(), |v| v.span());
        return Err(c.err(
            span,
            &format!("{field}.hi"),
            format!("the range is empty: lo = {} > hi = {}", Num(lo), Num(hi)),
            Some("write lo <= hi".into()),
        ));
    }
    Ok(Check::Range { slot, lo, hi })
}

/// A tolerance: a number or an interval, >= 0.
fn tolerance(c: &Ctx, r: &RawDetector, field: &str) -> Result<Param, ScenarioError> {
    let key = format!("{field}.tolerance");
    let Some(v) = &r.tolerance else {
        return Err(c.err(
            r.kind.span(),
            field,
            format!("a {} check needs its tolerance", r.kind.get_ref()),
            Some("write tolerance = 0.5 (a number, or an interval [lo, hi] to analyse every tolerance in it)".into()),
        ));
    };
    let p = c.param(v, &key)?;
    if p.lo() < 0.0 {
        return Err(c.err(
            v.span(),
            &key,
            format!("a tolerance is >= 0, found {}", Num(p.lo())),
            None,
        ));
    }
    Ok(p)
}

fn checked_name(c: &Ctx, n: &S<String>, field: &str) -> Result<String, ScenarioError> {
    let s = n.get_ref();
    let ok = s
        .chars()
        .next()
        .is_some_and(|ch| ch.is_ascii_alphabetic() || ch == '_')
        && s.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if ok {
        Ok(s.clone())
    } else {
        Err(c.err(
            n.span(),
            field,
            format!("`{s}` is not a name a signal can carry"),
            Some("use letters, digits, `_` and `-`, starting with a letter (alarm.<name> is its signal)".into()),
        ))
    }
}
