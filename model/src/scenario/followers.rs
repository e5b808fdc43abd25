//! Followers: how many, their cars (initial state, length) with the
//! defaults a car not given in full takes, and their controllers' gains.

use super::ctx::{Ctx, Num, WHOLE};
use super::raw::{RawCar, RawFollowers, RawGains, RawParam, RawScenario};
use super::{MAX_FOLLOWERS, S};
use crate::error::ScenarioError;
use crate::model::{Car, GainName, Gains, Leader, Param};
use std::ops::Range;

/// The compiled followers, car i's controller and target spacing at index i.
pub(super) struct Followers {
    pub(super) cars: Vec<Car>,
    pub(super) gains: Vec<Gains>,
    pub(super) target_spacing: Vec<f64>,
    /// Each car's Rajamani gains given as ranges (C1, wn, d).
    pub(super) ranges: Vec<Vec<(GainName, Param)>>,
}

/// `[followers]`, `[[car]]` and `[gains]` (with each car's own `gains`).
pub(super) fn compile_followers(
    c: &Ctx,
    raw: &RawScenario,
    leader: &Leader,
    f32: bool,
) -> Result<Followers, ScenarioError> {
    let fol = raw.followers.as_ref();
    let cars_raw = raw.car.as_deref().unwrap_or(&[]);
    let n_cars = follower_count(c, fol, cars_raw)?;
    let leader_length = raw
        .leader
        .as_ref()
        .and_then(|l| l.get_ref().length.as_ref());
    let defaults = follower_defaults(c, fol, raw.gains.as_ref(), leader_length, leader)?;
    compile_cars(c, cars_raw, n_cars, leader, defaults, f32)
}

/// `followers.count`, or the number of `[[car]]` tables (both agree when given).
fn follower_count(
    c: &Ctx,
    fol: Option<&S<RawFollowers>>,
    cars_raw: &[S<RawCar>],
) -> Result<usize, ScenarioError> {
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
                fol.map_or(WHOLE, |f| f.span()),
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
    Ok(n_cars)
}

/// What a car not given in full takes, and where each default comes from.
struct Defaults {
    len: f64,
    v0: Param,
    gains: RawGains,
    spacing: f64,
    first_x0: Option<f64>,
    /// A follower's length, for the target spacing of the car behind it.
    length: Length,
    /// The leader's length, for car1's target spacing.
    leader_length: Length,
    spacing_at: (Range<usize>, &'static str),
}

fn follower_defaults(
    c: &Ctx,
    fol: Option<&S<RawFollowers>>,
    raw_gains: Option<&S<RawGains>>,
    leader_length: Option<&S<f64>>,
    leader: &Leader,
) -> Result<Defaults, ScenarioError> {
    let f = fol.map(|f| f.get_ref());
    let def_len = match f.and_then(|f| f.length.as_ref()) {
        Some(v) => c.positive(v, "followers.length")?,
        None => 4.0,
    };
    let def_v0 = match f.and_then(|f| f.v0.as_ref()) {
        Some(v) => c.param(v, "followers.v0")?,
        None => leader.v0,
    };
    let global_gains = raw_gains.map(|g| g.get_ref().clone()).unwrap_or_default();
    let def_d = match &global_gains.d {
        Some(v) => c.param(v, "gains.d")?.mid(),
        None => 15.0,
    };
    let spacing = match f.and_then(|f| f.spacing.as_ref()) {
        Some(v) => c.positive(v, "followers.spacing")?,
        None => def_len + def_d,
    };
    let first_x0 = match f.and_then(|f| f.x0.as_ref()) {
        Some(v) => Some(c.finite(v, "followers.x0")?),
        None => None,
    };

    // Where each default comes from, to blame it when a value derived from it overflows.
    let fol_span = fol.map_or(WHOLE, |f| f.span());
    let def_length = given(
        f.and_then(|f| f.length.as_ref()),
        "followers.length",
        &Length {
            value: def_len,
            span: fol_span.clone(),
            field: "followers".into(),
        },
    );
    let prec = given(
        leader_length,
        "leader.length",
        &Length {
            value: leader.length,
            span: WHOLE,
            field: "leader".into(),
        },
    );
    let spacing_at = match f.and_then(|f| f.spacing.as_ref()) {
        Some(v) => (v.span(), "followers.spacing"),
        None => (fol_span.clone(), "followers"),
    };
    Ok(Defaults {
        len: def_len,
        v0: def_v0,
        gains: global_gains,
        spacing,
        first_x0,
        length: def_length,
        leader_length: prec,
        spacing_at,
    })
}

/// The length `v` where given, else `otherwise`.
fn given(v: Option<&S<f64>>, field: &str, otherwise: &Length) -> Length {
    v.map_or(otherwise.clone(), |v| Length {
        value: *v.get_ref(),
        span: v.span(),
        field: field.to_string(),
    })
}

/// Each car in turn: its initial state, its controller's gains, and its
/// target spacing behind the vehicle ahead (`prec`: that vehicle's length).
fn compile_cars(
    c: &Ctx,
    cars_raw: &[S<RawCar>],
    n_cars: usize,
    leader: &Leader,
    defaults: Defaults,
    f32: bool,
) -> Result<Followers, ScenarioError> {
    let Defaults {
        len: def_len,
        v0: def_v0,
        gains: global_gains,
        spacing,
        first_x0,
        length: def_length,
        leader_length: mut prec,
        spacing_at,
    } = defaults;
    let mut cars = Vec::with_capacity(n_cars);
    let mut gains = Vec::with_capacity(n_cars);
    let mut ranges = Vec::with_capacity(n_cars);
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
        let g = compile_gains(c, &merged, own, &prec, f32, i)?;
        ranges.push(gain_ranges(c, &merged)?);
        let d = match &merged.d {
            Some(v) => c.param(v, "gains.d")?.mid(),
            None => 15.0,
        };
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
        cars.push(Car {
            x0,
            v0,
            length,
            engine: None,
            a0: 0.0,
            u0: 0.0,
        });
    }
    Ok(Followers {
        cars,
        gains,
        ranges,
        target_spacing,
    })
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
    // A given value, finite and (for the float32 controller) within
    // float32's range; a range's midpoint (its range is the car's: `ranges`).
    let value = |v: &S<RawParam>, f: &str| -> Result<f64, ScenarioError> {
        let x = range_allowed(c, v, &field(f), f, f32)?.mid();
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
    let mut design = None;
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
        design = (!f32).then_some([c1, xi, wn]);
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
        design,
    })
}

/// A gain's value; a range only for C1, wn and d (the law multiplies or
/// adds them) and in doubles (the float32 controller rounds them first).
fn range_allowed(
    c: &Ctx,
    v: &S<RawParam>,
    field: &str,
    name: &str,
    f32: bool,
) -> Result<Param, ScenarioError> {
    let p = c.param(v, field)?;
    if p.point().is_some() {
        return Ok(p);
    }
    let (why, help) = if f32 {
        (
            "precision = \"f32-cacc\" rounds the gains to float32 before the law, which the analysis of a range does not enclose".to_string(),
            "give a number, or use precision = \"f64\" to analyse a range".to_string(),
        )
    } else if GainName::from_name(name)
        .is_some_and(|g| matches!(g, GainName::C1 | GainName::Wn | GainName::D))
    {
        return Ok(p);
    } else {
        (
            format!("Rajamani's {name} takes a number, not a range (the weights take sqrt(xi^2 - 1); a1..a5 and len are fixed)"),
            format!("give {name} a number; a range may be given for C1, wn and d"),
        )
    };
    Err(c.err(v.span(), field, why, Some(help)))
}

/// The gains of a car's merged `[gains]` given as ranges (checked by [`range_allowed`]).
fn gain_ranges(c: &Ctx, g: &RawGains) -> Result<Vec<(GainName, Param)>, ScenarioError> {
    let mut ranges = Vec::new();
    for (name, gain) in [
        ("C1", GainName::C1),
        ("wn", GainName::Wn),
        ("d", GainName::D),
    ] {
        if let Some(v) = g.get(name) {
            let p = c.param(v, &format!("gains.{name}"))?;
            if p.point().is_none() {
                ranges.push((gain, p));
            }
        }
    }
    Ok(ranges)
}
