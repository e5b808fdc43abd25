//! Links (`[[link]]`): the network, not an attack. Each is put on one
//! connection, next to its receiver (after any attack on the connection),
//! active from step 0 for good, as up to two units in this order:
//! - a beacon (`beacon`, `phase`) and loss (`loss`): one jam of the
//!   network ([`Beacon`]) that delivers the sender's value only at its
//!   message steps the network does not choose to lose, the last one held
//!   in between (a jam's `held`, docs/link-attacks.md);
//! - a latency (`latency`): every message arrives `latency` seconds late,
//!   and before the first one does the receiver has the link's first value
//!   (`AttackShape::Latency`).
//!
//! The beacon comes first: what is sent (and not lost) then travels for the
//! latency, so the receiver at step k has the last message sent by k - d.

use super::attacks::{parse_lag, reroute_unit, unit_name, LagField, Unit};
use super::ctx::{on_grid, Ctx, Num};
use super::grid::Grid;
use super::raw::{RawLink, RawLoss, RawNetwork};
use super::wiring::{Names, Wires};
use super::S;
use crate::attack::{AttackKind, AttackSemantics, Schedule, Timing};
use crate::choice::JamBounds;
use crate::error::ScenarioError;
use crate::model::{AttackShape, AttackUnit, AttackValue, Beacon, Lag, Layout, Param};
use std::sync::Arc;

/// How many attack units `[[link]]` table `rl` becomes (at least one: a
/// table with nothing is refused when compiled).
pub(super) fn link_units(rl: &RawLink) -> usize {
    let beacon = rl.beacon.is_some() || rl.loss.is_some() || rl.phase.is_some();
    (usize::from(rl.latency.is_some()) + usize::from(beacon)).max(1)
}

/// `[[link]]` table `l`, its first attack unit `j`: its units in order.
#[allow(clippy::too_many_arguments)]
pub(super) fn compile_link(
    c: &Ctx,
    l: usize,
    j: usize,
    rl: &S<RawLink>,
    names: &Names,
    grid: &Grid,
    layout: Layout,
    wires: &mut Wires,
) -> Result<Vec<AttackUnit>, ScenarioError> {
    let span = rl.span();
    let raw = rl.get_ref();
    let name = match (&raw.name, raw.network) {
        (Some(n), true) => n.get_ref().clone(),
        _ => unit_name(c, "link", l, &raw.name, names)?,
    };
    let Values { beacon, latency } = link_values(c, &name, "a link", raw, &span, grid)?;
    let mut units = Vec::new();
    if let Some(b) = beacon {
        let place = Unit {
            on: &raw.on,
            name: &name,
            j,
            after_attacks: true,
        };
        let mut unit = link_unit(c, &place, names, grid, layout, wires)?;
        unit.shape = AttackShape::Jam;
        unit.beacon = Some(b.beacon);
        unit.attack_time = b.phase;
        unit.schedule = b.phase.point().and(unit.schedule);
        if let Some(bounds) = b.loss {
            unit.value = AttackValue::EachStep(0.0, 1.0);
            unit.bounds = bounds;
        }
        units.push(unit);
    }
    if let Some(lag) = latency {
        // Beside a beacon, the latency is its own unit, `<link>.latency`.
        let unit_name = match units.is_empty() {
            true => name.clone(),
            false => format!("{name}.latency"),
        };
        let place = Unit {
            on: &raw.on,
            name: &unit_name,
            j: j + units.len(),
            after_attacks: true,
        };
        let mut unit = link_unit(c, &place, names, grid, layout, wires)?;
        unit.shape = AttackShape::Latency(lag);
        units.push(unit);
    }
    for u in &mut units {
        u.network = raw.network;
    }
    Ok(units)
}

/// `[network]` expanded: one link per message connection (car by car, in
/// [`slot::MESSAGES`](crate::control::slot::MESSAGES)'s order) that no `[[link]]` of `explicit` is on,
/// named `net.caccI.<input>` (a name no user's unit may take: `net` is
/// reserved, and a user's name has no dot). Its values are checked once,
/// as `network.<key>`, with the link's own checks; each generated link
/// carries the table's spans, so a later error points at `[network]`.
/// Called before the attacks are compiled: `wires` holds the wiring as
/// written, and a link sits after any attack on its connection.
pub(super) fn network_links(
    c: &Ctx,
    network: &S<RawNetwork>,
    explicit: &[S<RawLink>],
    wires: &Wires,
    grid: &Grid,
) -> Result<Vec<S<RawLink>>, ScenarioError> {
    let span = network.span();
    let n = network.get_ref();
    let template = RawLink {
        name: None,
        on: S::new(span.clone(), String::new()),
        latency: n.latency.clone(),
        beacon: n.beacon.clone(),
        phase: n.phase.clone(),
        loss: n.loss.clone(),
        network: true,
    };
    // The link's checks, named `network.latency` and so on.
    link_values(c, "network", "[network]", &template, &span, grid)?;
    let n_cars = wires.cacc_in.len();
    let names = Names {
        n: n_cars,
        attacks: Vec::new(),
        engine: wires.engine,
    };
    let layout = Layout {
        followers: n_cars,
        attacks: 0,
        engine: wires.engine,
        detectors: 0,
        history: 0,
    };
    // The inputs a `[[link]]` of its own is on keep it (an `on` that does
    // not parse is reported when that link is compiled).
    let own: Vec<crate::model::InPort> = explicit
        .iter()
        .filter_map(|l| names.connection(l.get_ref().on.get_ref()).ok())
        .map(|(_, to)| to)
        .collect();
    let mut links = Vec::new();
    for (i, inputs) in wires.cacc_in.iter().enumerate() {
        for s in crate::control::slot::MESSAGES {
            let to = crate::model::InPort::Cacc(i, s);
            let Some(from) = inputs[s] else { continue };
            if own.contains(&to) {
                continue;
            }
            let input = names.input_name(to);
            let mut link = template.clone();
            link.name = Some(S::new(span.clone(), format!("net.{input}")));
            link.on = S::new(
                span.clone(),
                format!("{} -> {input}", names.output_name(from as usize, layout)),
            );
            links.push(S::new(span.clone(), link));
        }
    }
    Ok(links)
}

/// A link's values as checked: its beacon (with phase and loss) and its
/// latency, each if given.
struct Values {
    beacon: Option<Compiled>,
    latency: Option<Lag>,
}

/// The one check of a link's values, for a `[[link]]` (`name` its unit,
/// `table` "a link") and for `[network]` (`name` "network", `table`
/// "[network]"), so the same bad value reads the same in either: fields
/// are `<name>.<key>`, and a table with none of `latency`, `beacon` and
/// `loss` is blamed at `span`.
fn link_values(
    c: &Ctx,
    name: &str,
    table: &str,
    raw: &RawLink,
    span: &std::ops::Range<usize>,
    grid: &Grid,
) -> Result<Values, ScenarioError> {
    let beacon = compile_beacon(c, name, raw, grid)?;
    let latency = match &raw.latency {
        Some(d) => {
            let field = LagField {
                unit: name,
                key: "latency",
                needs: "",
                table: span,
            };
            Some(parse_lag(c, Some(d), &field, grid)?)
        }
        None => None,
    };
    if beacon.is_none() && latency.is_none() {
        return Err(c.err(
            span.clone(),
            name,
            format!("{table} needs `latency`, `beacon` or `loss`"),
            Some({
                let steps = |n: f64| Num(crate::model::round_time(n * grid.h, grid.h));
                format!(
                    "e.g. latency = {} (s late), beacon = {} (a message every {} s) or loss = {{ max_burst = {} }}",
                    steps(10.0),
                    steps(10.0),
                    steps(10.0),
                    steps(3.0)
                )
            }),
        ));
    }
    Ok(Values { beacon, latency })
}

/// A link's unit put on its connection, active at every step from 0 (the
/// paper listing's permanent automaton), delivering its input until its
/// shape is set.
fn link_unit(
    c: &Ctx,
    place: &Unit,
    names: &Names,
    grid: &Grid,
    layout: Layout,
    wires: &mut Wires,
) -> Result<AttackUnit, ScenarioError> {
    let (from, to, input) = reroute_unit(c, place, names, layout, wires)?;
    let timing = Timing {
        kind: AttackKind::Permanent,
        semantics: AttackSemantics::PaperListing,
        attack_time: 0.0,
        period: 1.5,
        end: grid.horizon,
        h: grid.h,
    };
    Ok(AttackUnit {
        name: place.name.to_string(),
        from,
        to,
        input,
        timing,
        attack_time: Param::Point(0.0),
        schedule: Some(Arc::new(Schedule::build(timing, grid.steps))),
        value: AttackValue::Const(Param::Point(0.0)),
        shape: AttackShape::Offset,
        bounds: Default::default(),
        history: 0..0,
        beacon: None,
        network: false,
    })
}

/// A link's beacon as compiled: its period and first phase, the phase as
/// given (a point or a range, seconds), and the loss bounds if it loses.
struct Compiled {
    beacon: Beacon,
    phase: Param,
    loss: Option<JamBounds>,
}

/// The link's `beacon`, `phase` and `loss`, checked; none without them.
/// A loss without a beacon is a beacon of one step (a message every step).
fn compile_beacon(
    c: &Ctx,
    name: &str,
    raw: &RawLink,
    grid: &Grid,
) -> Result<Option<Compiled>, ScenarioError> {
    if raw.beacon.is_none() && raw.loss.is_none() && raw.phase.is_none() {
        return Ok(None);
    }
    let period = match &raw.beacon {
        Some(b) => beacon_period(c, name, b, grid)?,
        None => 1,
    };
    let phase = compile_phase(c, name, raw, period, grid)?;
    let loss = match &raw.loss {
        Some(l) => Some(loss_bounds(c, name, l, grid)?),
        None => None,
    };
    let first = (phase.lo() / grid.h).round() as usize;
    Ok(Some(Compiled {
        beacon: Beacon {
            period,
            phase: first,
        },
        phase,
        loss,
    }))
}

/// The beacon's period in steps: at least one, a whole number of them.
fn beacon_period(c: &Ctx, name: &str, b: &S<f64>, grid: &Grid) -> Result<usize, ScenarioError> {
    let field = format!("{name}.beacon");
    let x = c.finite(b, &field)?;
    if x < grid.h * (1.0 - 1e-9) {
        return Err(c.err(
            b.span(),
            &field,
            format!(
                "a beacon period of {} s is shorter than one step h = {} s",
                Num(x),
                Num(grid.h)
            ),
            Some(format!(
                "a message at most every step: beacon = {} or a multiple of it",
                Num(grid.h)
            )),
        ));
    }
    let steps = on_grid(c, x, grid.h, b.span(), &field)?;
    Ok(usize::try_from(steps).unwrap_or(usize::MAX).max(1))
}

/// The beacon's `phase` (s): a point or a range of whole steps in [0,
/// beacon). Default 0.
fn compile_phase(
    c: &Ctx,
    name: &str,
    raw: &RawLink,
    period: usize,
    grid: &Grid,
) -> Result<Param, ScenarioError> {
    let field = format!("{name}.phase");
    let Some(v) = &raw.phase else {
        return Ok(Param::Point(0.0));
    };
    if raw.beacon.is_none() {
        return Err(c.err(
            v.span(),
            &field,
            "a phase places a beacon's messages; this link has no beacon (a message every step)",
            Some("add beacon = <seconds between messages>, or drop phase".to_string()),
        ));
    }
    let p = c.param(v, &field)?;
    for x in [p.lo(), p.hi()] {
        let steps = on_grid(c, x, grid.h, v.span(), &field)?;
        if steps >= period as u64 {
            let beacon = period as f64 * grid.h;
            return Err(c.err(
                v.span(),
                &field,
                format!(
                    "a phase of {} s is not within the beacon period [0, {}) s",
                    Num(x),
                    Num(crate::model::round_time(beacon, grid.h))
                ),
                Some(format!(
                    "a phase is in [0, beacon), e.g. phase = {} or phase = [0, {}]",
                    Num(0.0),
                    Num(crate::model::round_time(beacon - grid.h, grid.h))
                )),
            ));
        }
    }
    Ok(p)
}

/// A loss's bounds: `max_burst`, `max_lost`, `min_dwell` (s, whole steps,
/// 0 allowed), the chosen jam's [`JamBounds`]. A dwell longer than the
/// longest burst leaves no outage but one the horizon cuts: refused.
fn loss_bounds(
    c: &Ctx,
    name: &str,
    l: &S<RawLoss>,
    grid: &Grid,
) -> Result<JamBounds, ScenarioError> {
    let raw = l.get_ref();
    let mut b = JamBounds::default();
    for (key, v, slot) in [
        ("max_burst", &raw.max_burst, &mut b.max_burst),
        ("max_lost", &raw.max_lost, &mut b.max_jammed),
        ("min_dwell", &raw.min_dwell, &mut b.min_dwell),
    ] {
        let Some(v) = v else { continue };
        let field = format!("{name}.loss.{key}");
        let x = c.finite(v, &field)?;
        let n = on_grid(c, x, grid.h, v.span(), &field)?;
        *slot = Some(usize::try_from(n).unwrap_or(usize::MAX));
    }
    if let (Some(burst), Some(dwell), Some(v)) = (b.max_burst, b.min_dwell, &raw.min_dwell) {
        if burst > 0 && dwell > burst {
            return Err(c.err(
                v.span(),
                &format!("{name}.loss.min_dwell"),
                format!(
                    "an outage lasts at least min_dwell = {} s and at most max_burst = {} s: none fits",
                    Num(crate::model::round_time(dwell as f64 * grid.h, grid.h)),
                    Num(crate::model::round_time(burst as f64 * grid.h, grid.h))
                ),
                Some("give min_dwell <= max_burst".to_string()),
            ));
        }
    }
    Ok(b)
}
