//! Attacks, in file order: each reroutes one existing connection through
//! itself (`A.p -> attack.input`, `attack.output -> B.q`), with its timing
//! on the step grid and the value it adds.

use super::ctx::{on_grid, Ctx, Num};
use super::grid::Grid;
use super::raw::{RawAttack, RawLink, RawParam, RawValue, Shape};
use super::wiring::{Names, Wires};
use super::{MAX_ATTACKS, MAX_ATTACK_STEPS, S};
use crate::attack::{AttackKind, AttackSemantics, Schedule, Timing};
use crate::choice::JamBounds;
use crate::error::ScenarioError;
use crate::model::{
    place_history, AttackShape, AttackUnit, AttackValue, InPort, Lag, Layout, Param, Ramp,
};
use std::ops::Range;
use std::sync::Arc;

/// The compiled attacks and the output layout with them in it.
pub(super) struct Attacks {
    pub(super) units: Vec<AttackUnit>,
    pub(super) layout: Layout,
}

pub(super) fn compile_attacks(
    c: &Ctx,
    raw_attacks: &[S<RawAttack>],
    raw_links: &[S<RawLink>],
    grid: &Grid,
    n_cars: usize,
    wires: &mut Wires,
) -> Result<Attacks, ScenarioError> {
    let steps = grid.steps;
    check_unit_count(c, raw_attacks, raw_links, steps)?;
    let mut layout = Layout {
        followers: n_cars,
        attacks: unit_count(raw_attacks, raw_links),
        engine: wires.engine,
        detectors: 0,
        history: 0,
    };
    let mut names = Names {
        n: n_cars,
        attacks: Vec::new(),
        engine: wires.engine,
    };
    let mut attacks = Vec::with_capacity(layout.attacks);
    for (j, ra) in raw_attacks.iter().enumerate() {
        let unit = compile_attack(c, j, ra, &names, grid, layout, wires)?;
        names.attacks.push(unit.name.clone());
        attacks.push(unit);
    }
    // Links after the attacks: next to their receivers (the network
    // delivers late what the attacker sent).
    let mut owner = Vec::new();
    for (l, rl) in raw_links.iter().enumerate() {
        let j = attacks.len();
        for unit in super::links::compile_link(c, l, j, rl, &names, grid, layout, wires)? {
            names.attacks.push(unit.name.clone());
            attacks.push(unit);
            owner.push(l);
        }
    }
    debug_assert_eq!(
        layout.attacks,
        attacks.len(),
        "unit_count counts every unit"
    );
    place_history(&mut attacks, &mut layout, steps);
    check_history(c, raw_attacks, (raw_links, &owner), &attacks, layout)?;
    Ok(Attacks {
        units: attacks,
        layout,
    })
}

/// The attack units of the tables: one per attack, one or two per link.
fn unit_count(raw_attacks: &[S<RawAttack>], raw_links: &[S<RawLink>]) -> usize {
    raw_attacks.len()
        + raw_links
            .iter()
            .map(|l| super::links::link_units(l.get_ref()))
            .sum::<usize>()
}

/// Refuses more attack units (attacks and links) than the tool holds, or
/// than their schedules (a bit per step each) may take, blaming the first
/// table over.
fn check_unit_count(
    c: &Ctx,
    raw_attacks: &[S<RawAttack>],
    raw_links: &[S<RawLink>],
    steps: usize,
) -> Result<(), ScenarioError> {
    let total = unit_count(raw_attacks, raw_links);
    // The table of unit i: links may have two units each.
    let owners: Vec<usize> = (0..raw_links.len())
        .flat_map(|l| std::iter::repeat_n(l, super::links::link_units(raw_links[l].get_ref())))
        .collect();
    let blame = |i: usize| match raw_attacks.get(i) {
        Some(a) => (a.span(), format!("attack[{}]", i + 1)),
        None => {
            let l = owners[(i - raw_attacks.len()).min(owners.len() - 1)];
            (raw_links[l].span(), format!("link[{}]", l + 1))
        }
    };
    if total > MAX_ATTACKS {
        let (span, field) = blame(MAX_ATTACKS);
        return Err(c.err(
            span,
            &field,
            format!("{total} attacks is more than this tool holds (at most {MAX_ATTACKS})"),
            Some(format!(
                "this is [[attack]] or [[link]] table {}",
                MAX_ATTACKS + 1
            )),
        ));
    }
    // Each unit's schedule holds a bit per step and is built here: bound the total.
    let most = MAX_ATTACK_STEPS / steps;
    if total > most {
        let (span, field) = blame(most);
        return Err(c.err(
            span,
            &field,
            format!(
                "{total} attacks over {steps} steps is more than this tool holds (steps x attacks at most {MAX_ATTACK_STEPS}, so at most {most} at this h and T)"
            ),
            Some("increase h, shorten T, or use fewer attacks".into()),
        ));
    }
    Ok(())
}

/// Most history slots (delays and replays together) a scenario may carry:
/// every step copies them all, in every domain.
pub const MAX_HISTORY: usize = 100_000;

/// Refuses more history slots than [`MAX_HISTORY`], blaming the delay that
/// goes over.
fn check_history(
    c: &Ctx,
    raw: &[S<RawAttack>],
    (links, owner): (&[S<RawLink>], &[usize]),
    attacks: &[AttackUnit],
    layout: Layout,
) -> Result<(), ScenarioError> {
    let held = |a: &AttackUnit| a.history.end - layout.outputs();
    let Some(j) = attacks.iter().position(|a| held(a) > MAX_HISTORY) else {
        return Ok(());
    };
    let a = &attacks[j];
    let (span, key) = match raw.get(j) {
        Some(r) => {
            let r2 = r.get_ref();
            (r2.delay.as_ref().map_or(r.span(), |d| d.span()), "delay")
        }
        None => {
            let l = &links[owner[j - raw.len()]];
            let r = l.get_ref();
            match (&r.loss, a.beacon.is_some()) {
                (Some(loss), true) => (loss.span(), "loss"),
                _ => (r.latency.as_ref().map_or(l.span(), |d| d.span()), "latency"),
            }
        }
    };
    Err(c.err(
        span,
        &format!("{}.{key}", a.name),
        format!(
            "the delays, replays and latencies up to {} keep {} past values, more than this tool holds (at most {MAX_HISTORY})",
            a.name,
            held(a)
        ),
        Some("use shorter delays, fewer of them, or a larger h".into()),
    ))
}

/// One `[[attack]]` table: what it is called, where it is, and its kind.
struct Table<'r> {
    raw: &'r RawAttack,
    /// The whole table, blamed for a field it lacks.
    span: Range<usize>,
    name: String,
    kind: AttackKind,
}

fn compile_attack(
    c: &Ctx,
    j: usize,
    ra: &S<RawAttack>,
    names: &Names,
    grid: &Grid,
    layout: Layout,
    wires: &mut Wires,
) -> Result<AttackUnit, ScenarioError> {
    let (h, steps) = (grid.h, grid.steps);
    let span = ra.span();
    let ra = ra.get_ref();
    let name = attack_name(c, j, &ra.name, names)?;
    let field = |f: &str| format!("{name}.{f}");
    let kind = c.choice(&ra.kind, &field("kind"), AttackKind::Permanent)?;
    let semantics = c.choice(
        &ra.semantics,
        &field("semantics"),
        AttackSemantics::AuthorsFmu,
    )?;
    let t = Table {
        raw: ra,
        span,
        name,
        kind,
    };
    let at = attack_start(c, &t, grid)?;
    let period = attack_period(c, &t, grid)?;
    let end = attack_end(c, &t, grid, at)?;
    let value = attack_value(c, &t)?;
    let shape = attack_shape(c, &t, &value, grid)?;
    let value = chosen(c, &t, shape, grid)?.unwrap_or(value);
    let bounds = jam_bounds(c, &t, shape, &value, grid)?;
    let (from, to) = reroute(c, &t, j, names, layout, wires)?;
    let timing = Timing {
        kind,
        semantics,
        attack_time: at.lo(),
        period,
        end,
        h,
    };
    let schedule = at.point().map(|_| Arc::new(Schedule::build(timing, steps)));
    Ok(AttackUnit {
        name: t.name,
        from,
        to,
        input: from,
        timing,
        attack_time: at,
        schedule,
        value,
        shape,
        bounds,
        history: 0..0,
        beacon: None,
        network: false,
    })
}

/// `shape`: an offset (the default), a ramp (with its `cap`: the value is a
/// rate of drift), a jam (no value), or a delay or a replay (no value, their
/// `delay`).
fn attack_shape(
    c: &Ctx,
    t: &Table,
    value: &AttackValue,
    grid: &Grid,
) -> Result<AttackShape, ScenarioError> {
    let ra = t.raw;
    let field = |f: &str| format!("{}.{f}", t.name);
    let shape = c.choice(&ra.shape, &field("shape"), Shape::Offset)?;
    if shape != Shape::Ramp {
        if let Some(cap) = &ra.cap {
            return Err(c.err(
                cap.span(),
                &field("cap"),
                "`cap` bounds a ramp's offset; this attack adds its value",
                Some(
                    "add shape = \"ramp\" (the value is then a rate per second), or drop cap"
                        .to_string(),
                ),
            ));
        }
    }
    if !matches!(shape, Shape::Delay | Shape::Replay) {
        if let Some(d) = &ra.delay {
            return Err(c.err(
                d.span(),
                &field("delay"),
                "`delay` is how late a delay's messages arrive, or how far back a replay reaches",
                Some("add shape = \"delay\" or shape = \"replay\", or drop delay".to_string()),
            ));
        }
    }
    let shape = match shape {
        Shape::Offset => return Ok(AttackShape::Offset),
        Shape::Ramp => return ramp(c, t, value),
        Shape::Jam => AttackShape::Jam,
        Shape::Delay => AttackShape::Delay(match &ra.delay {
            Some(d) => lag_range(c, t, d, grid)?,
            None => lag(c, t, grid)?,
        }),
        Shape::Replay => AttackShape::Replay(lag(c, t, grid)?),
    };
    no_value(c, t, value, shape)?;
    Ok(shape)
}

/// `chosen = true` on a jam: at every active step the attacker chooses to
/// jam (1) or to let the message through (0), an each-step value in [0, 1].
/// On a delay with a range of lags: the lag (s) it picks at every active
/// step. Without `chosen`, a delay's range is one lag, unknown: a constant
/// range of the value.
fn chosen(
    c: &Ctx,
    t: &Table,
    shape: AttackShape,
    grid: &Grid,
) -> Result<Option<AttackValue>, ScenarioError> {
    let on = t.raw.chosen.as_ref().is_some_and(|ch| *ch.get_ref());
    if let AttackShape::Delay(Lag {
        steps,
        shortest: Some(lo),
    }) = shape
    {
        let seconds = |d: usize| crate::choice::lag_seconds(d, grid.h);
        let (lo, hi) = (seconds(lo), seconds(steps));
        return Ok(Some(if on {
            AttackValue::EachStep(lo, hi)
        } else {
            AttackValue::Const(Param::Range(lo, hi))
        }));
    }
    let Some(ch) = &t.raw.chosen else {
        return Ok(None);
    };
    let field = format!("{}.chosen", t.name);
    match shape {
        AttackShape::Jam => Ok(on.then_some(AttackValue::EachStep(0.0, 1.0))),
        AttackShape::Delay(_) if !on => Ok(None),
        AttackShape::Delay(l) => Err(c.err(
            ch.span(),
            &field,
            format!(
                "`chosen` lets the attacker pick a delay's lag at every step from a range; this delay has one lag ({} s)",
                Num(l.steps as f64 * grid.h)
            ),
            Some(format!(
                "give the range, e.g. lag = [{}, {}], or drop chosen",
                Num(grid.h),
                Num(l.steps as f64 * grid.h)
            )),
        )),
        _ => Err(c.err(
            ch.span(),
            &field,
            "`chosen` says that the attacker picks the steps a jam is jammed, or a delay's lag at every step; this attack is neither",
            Some("add shape = \"jam\" (or a delay with lag = [lo, hi]), or drop chosen".to_string()),
        )),
    }
}

/// A chosen jam's bounds (`max_burst`, `max_jammed`, `min_dwell`: seconds,
/// whole steps, 0 allowed), refused on anything else.
fn jam_bounds(
    c: &Ctx,
    t: &Table,
    shape: AttackShape,
    value: &AttackValue,
    grid: &Grid,
) -> Result<JamBounds, ScenarioError> {
    let ra = t.raw;
    let chosen_jam = shape == AttackShape::Jam && matches!(value, AttackValue::EachStep(..));
    let mut b = JamBounds::default();
    for (key, v, slot) in [
        ("max_burst", &ra.max_burst, &mut b.max_burst),
        ("max_jammed", &ra.max_jammed, &mut b.max_jammed),
        ("min_dwell", &ra.min_dwell, &mut b.min_dwell),
    ] {
        let Some(v) = v else { continue };
        let field = format!("{}.{key}", t.name);
        if !chosen_jam {
            let (what, hint) = if shape == AttackShape::Jam {
                (
                    format!("`{key}` bounds the steps the attacker chooses to jam; this jam jams every active step"),
                    format!("add chosen = true, or drop {key}"),
                )
            } else {
                (
                    format!("`{key}` bounds a chosen jam's steps; this attack is no jam"),
                    format!("add shape = \"jam\" and chosen = true, or drop {key}"),
                )
            };
            return Err(c.err(v.span(), &field, what, Some(hint)));
        }
        let x = c.finite(v, &field)?;
        let n = on_grid(c, x, grid.h, v.span(), &field)?;
        *slot = Some(usize::try_from(n).unwrap_or(usize::MAX));
    }
    Ok(b)
}

/// Refuses a value on a shape that delivers none of its own (a jam, a
/// delay, a replay: they only withhold or reorder what the link carries).
fn no_value(
    c: &Ctx,
    t: &Table,
    value: &AttackValue,
    shape: AttackShape,
) -> Result<(), ScenarioError> {
    let none = matches!(value, AttackValue::Const(Param::Point(x)) if *x == 0.0);
    let Some(v) = t.raw.value.as_ref().filter(|_| !none) else {
        return Ok(());
    };
    let (what, hint) = match shape {
        AttackShape::Jam => (
            "a jam delivers nothing, so it has no value",
            "drop value (while active the receiver holds the last value it got)",
        ),
        AttackShape::Delay(_) => (
            "a delay delivers the link's own messages late, so it has no value",
            "drop value, or put an offset attack on this attack's output",
        ),
        _ => (
            "a replay delivers the link's own earlier messages, so it has no value",
            "drop value, or put an offset attack on this attack's output",
        ),
    };
    Err(c.err(
        v.span(),
        &format!("{}.value", t.name),
        what,
        Some(hint.to_string()),
    ))
}

/// A ramp's value (one rate) and its `cap`.
fn ramp(c: &Ctx, t: &Table, value: &AttackValue) -> Result<AttackShape, ScenarioError> {
    let ra = t.raw;
    let field = |f: &str| format!("{}.{f}", t.name);
    if let (AttackValue::EachStep(..), Some(v)) = (value, &ra.value) {
        return Err(c.err(
            v.span(),
            &field("value"),
            "a ramp's value is one rate (a number or an interval), not a value per step",
            Some("write value = 0.5 or value = [0, 0.5]".to_string()),
        ));
    }
    let cap = match &ra.cap {
        None => f64::INFINITY,
        Some(v) => c.positive(v, &field("cap"))?,
    };
    Ok(AttackShape::Ramp(Ramp { cap }))
}

/// A delay's or a replay's `delay`: at least one step, a whole number of
/// steps (longer than the horizon is allowed: a delay's late messages then
/// never arrive, a replay keeps the link's first value).
fn lag(c: &Ctx, t: &Table, grid: &Grid) -> Result<Lag, ScenarioError> {
    let field = LagField {
        unit: &t.name,
        key: "delay",
        needs: "a delay or a replay needs `delay`",
        table: &t.span,
    };
    let Some(d) = &t.raw.delay else {
        return parse_lag(c, None, &field, grid);
    };
    match d.get_ref().0 {
        Param::Point(x) => parse_lag(c, Some(&S::new(d.span(), x)), &field, grid),
        Param::Range(..) => Err(c.err(
            d.span(),
            &format!("{}.delay", t.name),
            "a replay reaches back one lag, not a range of them",
            Some("give one lag, e.g. delay = 10 (a range of lags is a delay's)".to_string()),
        )),
    }
}

/// A delay's `lag` (or `delay`): one (a fixed lag) or a range `[lo, hi]`,
/// both ends lags on the grid of at least one step.
fn lag_range(c: &Ctx, t: &Table, l: &S<RawParam>, grid: &Grid) -> Result<Lag, ScenarioError> {
    let key = "delay";
    let f = LagField {
        unit: &t.name,
        key,
        needs: "a delay needs `lag`",
        table: &t.span,
    };
    let p = c.param(l, &format!("{}.{key}", t.name))?;
    let end = |x: f64| parse_lag(c, Some(&S::new(l.span(), x)), &f, grid);
    match p {
        Param::Point(x) => end(x),
        Param::Range(lo, hi) => Ok(Lag {
            steps: end(hi)?.steps,
            shortest: Some(end(lo)?.steps),
        }),
    }
}

/// Where a lag is written: its unit, key, what is missing without it, and
/// the table blamed then.
pub(super) struct LagField<'a> {
    pub(super) unit: &'a str,
    pub(super) key: &'a str,
    pub(super) needs: &'a str,
    pub(super) table: &'a Range<usize>,
}

/// A lag in seconds: at least one step, a whole number of steps (longer
/// than the horizon is allowed).
pub(super) fn parse_lag(
    c: &Ctx,
    d: Option<&S<f64>>,
    f: &LagField,
    grid: &Grid,
) -> Result<Lag, ScenarioError> {
    let (key, h) = (f.key, grid.h);
    let field = format!("{}.{key}", f.unit);
    let Some(d) = d else {
        return Err(c.err(
            f.table.clone(),
            f.unit,
            f.needs,
            Some(format!(
                "give it in seconds, a multiple of h, e.g. {key} = {}",
                Num(10.0 * h)
            )),
        ));
    };
    let x = c.finite(d, &field)?;
    let short = |what: String| {
        let hint = format!("use at least one step, {key} = {}", Num(h));
        c.err(d.span(), &field, what, Some(hint))
    };
    if x <= 0.0 {
        return Err(short(format!(
            "a {key} of {} s reaches no earlier message",
            Num(x)
        )));
    }
    if x < h * (1.0 - 1e-9) {
        return Err(short(format!(
            "a {key} of {} s is shorter than one step h = {} s",
            Num(x),
            Num(h)
        )));
    }
    let steps = on_grid(c, x, h, d.span(), &field)?;
    Ok(Lag::fixed(
        usize::try_from(steps).unwrap_or(usize::MAX).max(1),
    ))
}

/// The attack's `name`, checked, or the first free `attackN` from its position.
fn attack_name(
    c: &Ctx,
    j: usize,
    name: &Option<S<String>>,
    names: &Names,
) -> Result<String, ScenarioError> {
    unit_name(c, "attack", j, name, names)
}

/// A `[[kind]]` table's `name`, checked, or the first free `kindN` from its
/// position `j` among those tables.
pub(super) fn unit_name(
    c: &Ctx,
    kind: &str,
    j: usize,
    name: &Option<S<String>>,
    names: &Names,
) -> Result<String, ScenarioError> {
    Ok(match name {
        Some(n) => {
            let s = n.get_ref().clone();
            let field = format!("{kind}[{}].name", j + 1);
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
            let mut s = format!("{kind}{k}");
            while names.attacks.contains(&s) {
                k += 1;
                s = format!("{kind}{k}");
            }
            s
        }
    })
}

/// `attack_time`: a point or an interval of starts, on the grid and within the horizon.
fn attack_start(c: &Ctx, t: &Table, grid: &Grid) -> Result<Param, ScenarioError> {
    let (ra, span, name, kind) = (t.raw, &t.span, &t.name, t.kind);
    let (h, horizon) = (grid.h, grid.horizon);
    let field = |f: &str| format!("{name}.{f}");
    let at = match &ra.attack_time {
        Some(v) => c.param(v, &field("attack_time"))?,
        None if kind == AttackKind::None => Param::Point(0.0),
        None => {
            return Err(c.err(
                span.clone(),
                name,
                "missing field `attack_time`",
                Some("give the time (s) the attack starts, e.g. attack_time = 10".into()),
            ))
        }
    };
    if let Some(v) = &ra.attack_time {
        on_grid(c, at.lo(), h, v.span(), &field("attack_time"))?;
        on_grid(c, at.hi(), h, v.span(), &field("attack_time"))?;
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
    Ok(at)
}

/// A periodic attack's `period` (1.5 s, unused, for the others).
fn attack_period(c: &Ctx, t: &Table, grid: &Grid) -> Result<f64, ScenarioError> {
    let (ra, span, name, kind) = (t.raw, &t.span, &t.name, t.kind);
    let (h, horizon) = (grid.h, grid.horizon);
    let field = |f: &str| format!("{name}.{f}");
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
            on_grid(c, x, h, p.span(), &field("period"))?;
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
                name,
                "a periodic attack needs `period`",
                Some("e.g. period = 1.5 (the authors' value)".into()),
            ))
        }
        None => 1.5,
    };
    Ok(period)
}

/// A window attack's `end` (the horizon for the others).
fn attack_end(c: &Ctx, t: &Table, grid: &Grid, at: Param) -> Result<f64, ScenarioError> {
    let (ra, span, name, kind) = (t.raw, &t.span, &t.name, t.kind);
    let (h, horizon) = (grid.h, grid.horizon);
    let field = |f: &str| format!("{name}.{f}");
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
            on_grid(c, x, h, e.span(), &field("end"))?;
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
                name,
                "a window attack needs `end`",
                Some("e.g. end = 20: active on [attack_time, end]".into()),
            ))
        }
        None => horizon,
    };
    Ok(end)
}

/// What the attack adds: a constant (point or interval) or a value chosen each step.
fn attack_value(c: &Ctx, t: &Table) -> Result<AttackValue, ScenarioError> {
    let (ra, span, name, kind) = (t.raw, &t.span, &t.name, t.kind);
    let field = |f: &str| format!("{name}.{f}");
    let value = match &ra.value {
        Some(v) => match v.get_ref() {
            RawValue::Param(p) => {
                AttackValue::Const(c.checked_param(*p, v.span(), &field("value"))?)
            }
            RawValue::EachStep(lo, hi) => {
                c.checked_param(Param::Range(*lo, *hi), v.span(), &field("value"))?;
                AttackValue::EachStep(*lo, *hi)
            }
        },
        // A jam, a delay or a replay has no value (checked by `attack_shape`).
        None if kind == AttackKind::None
            || ra
                .shape
                .as_ref()
                .is_some_and(|s| matches!(s.get_ref().as_str(), "jam" | "delay" | "replay")) =>
        {
            AttackValue::Const(Param::Point(0.0))
        }
        None => {
            return Err(c.err(
                span.clone(),
                name,
                "missing field `value`",
                Some(
                    "give what the attack adds, e.g. value = 14, or value = [0, 14] to verify"
                        .into(),
                ),
            ))
        }
    };
    Ok(value)
}

/// Puts the attack on its connection `on`, which must exist as the wiring
/// (and the earlier attacks) left it; returns the connection's ends.
fn reroute(
    c: &Ctx,
    t: &Table,
    j: usize,
    names: &Names,
    layout: Layout,
    wires: &mut Wires,
) -> Result<(u32, InPort), ScenarioError> {
    let unit = Unit {
        on: &t.raw.on,
        name: &t.name,
        j,
        after_attacks: false,
    };
    reroute_unit(c, &unit, names, layout, wires).map(|(from, to, _)| (from, to))
}

/// A unit being put on a connection: its `on`, name, index among the
/// attack units, and whether it goes after the attacks already on it.
pub(super) struct Unit<'a> {
    pub(super) on: &'a S<String>,
    pub(super) name: &'a str,
    pub(super) j: usize,
    /// A link sits next to its receiver: `on` may be fed through attacks.
    pub(super) after_attacks: bool,
}

/// Puts unit `u` on its connection `A.p -> B.q`: A.p's value (or, after
/// attacks, the last attack's output on it) -> unit.input, unit.output ->
/// B.q. Returns A.p, B.q and what feeds the unit.
pub(super) fn reroute_unit(
    c: &Ctx,
    u: &Unit,
    names: &Names,
    layout: Layout,
    wires: &mut Wires,
) -> Result<(u32, InPort, u32), ScenarioError> {
    let field = format!("{}.on", u.name);
    let Wires {
        car_accel,
        cacc_in,
        attack_in: att_input,
        ..
    } = wires;
    let (from, to) = names
        .connection(u.on.get_ref())
        .map_err(|(m, hl)| c.err(u.on.span(), &field, m, hl))?;
    let current = match to {
        InPort::CarAccel(i) => car_accel[i],
        InPort::Cacc(i, s) => cacc_in[i][s],
        InPort::Attack(k) => Some(att_input[k]),
    };
    let through = |mut o: u32| {
        // Back along the attacks on the connection to its source.
        while o != from && u.after_attacks {
            let Some(k) = (o as usize)
                .checked_sub(layout.attack(0))
                .filter(|&k| k < u.j)
            else {
                break;
            };
            o = att_input[k];
        }
        o == from
    };
    let Some(input) = current.filter(|&o| through(o)) else {
        let fed = current.map_or("nothing".to_string(), |s| {
            names.output_name(s as usize, layout)
        });
        return Err(c.err(
            u.on.span(),
            &field,
            format!(
                "there is no connection {}: {} is fed by {fed}",
                u.on.get_ref().trim(),
                names.input_name(to)
            ),
            Some(format!(
                "attack an existing connection, e.g. on = \"{fed} -> {}\"",
                names.input_name(to)
            )),
        ));
    };
    let out = layout.attack(u.j) as u32;
    // Reroute: A.p -> unit.input, unit.output -> B.q (every other consumer of A.p is untouched).
    match to {
        InPort::CarAccel(i) => car_accel[i] = Some(out),
        InPort::Cacc(i, s) => cacc_in[i][s] = Some(out),
        InPort::Attack(k) => att_input[k] = out,
    }
    att_input.push(input);
    Ok((from, to, input))
}

/// A stale-data fallback counts a jam's active steps from its schedule; a
/// jam whose steps the attacker chooses makes the data's age depend on the
/// choices, which that count does not follow: refused, with the way out.
pub(super) fn refuse_chosen_jams_on_stale_fallbacks(
    c: &Ctx,
    raw: &[S<RawAttack>],
    attacks: &[AttackUnit],
    caccs: &[crate::model::Cacc],
) -> Result<(), ScenarioError> {
    let stale = |i: usize| {
        caccs[i]
            .fallback
            .is_some_and(|f| matches!(f.trigger, crate::control::Trigger::Stale(_)))
    };
    for (a, r) in attacks.iter().zip(raw) {
        let chosen = a.shape == AttackShape::Jam && matches!(a.value, AttackValue::EachStep(..));
        let varying = matches!(a.shape, AttackShape::Delay(l) if l.varies());
        if let (true, InPort::Cacc(i, _)) = (chosen || varying, a.to) {
            if stale(i) {
                let rr = r.get_ref();
                let (span, key, what, hint) = if chosen {
                    (
                        rr.chosen.as_ref().map(|s| s.span()),
                        "chosen",
                        "a jam of chosen steps depends on the choices",
                        "drop chosen (a jam over its whole activity)",
                    )
                } else {
                    (
                        rr.delay.as_ref().map(|s| s.span()),
                        "delay",
                        "a delay whose lag varies depends on the lag",
                        "give one lag, delay = ...",
                    )
                };
                return Err(c.err(
                    span.unwrap_or_else(|| r.span()),
                    &format!("{}.{key}", a.name),
                    format!(
                        "car{} falls back on stale data, whose age under {what}",
                        i + 1
                    ),
                    Some(format!("{hint}, or give the fallback `at` a time")),
                ));
            }
        }
    }
    Ok(())
}
