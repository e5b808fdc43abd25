//! Links with a latency (`[[link]]`): the network, not an attack. Each is
//! a unit on one connection, next to its receiver (after any attack on the
//! connection), active from step 0 for good: every message arrives
//! `latency` seconds late, and before the first one does the receiver has
//! the link's first value (`AttackShape::Latency`).

use super::attacks::{parse_lag, reroute_unit, unit_name, LagField, Unit};
use super::ctx::Ctx;
use super::grid::Grid;
use super::raw::RawLink;
use super::wiring::{Names, Wires};
use super::S;
use crate::attack::{AttackKind, AttackSemantics, Schedule, Timing};
use crate::error::ScenarioError;
use crate::model::{AttackShape, AttackUnit, AttackValue, Layout, Param};
use std::sync::Arc;

/// `[[link]]` table `l`, attack unit `j`.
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
) -> Result<AttackUnit, ScenarioError> {
    let span = rl.span();
    let rl = rl.get_ref();
    let name = unit_name(c, "link", l, &rl.name, names)?;
    let field = LagField {
        unit: &name,
        key: "latency",
        needs: "a link needs `latency`",
        table: &span,
    };
    let lag = parse_lag(c, rl.latency.as_ref(), &field, grid)?;
    let unit = Unit {
        on: &rl.on,
        name: &name,
        j,
        after_attacks: true,
    };
    let (from, to, input) = reroute_unit(c, &unit, names, layout, wires)?;
    // Active at every step from 0: the paper listing's permanent automaton.
    let timing = Timing {
        kind: AttackKind::Permanent,
        semantics: AttackSemantics::PaperListing,
        attack_time: 0.0,
        period: 1.5,
        end: grid.horizon,
        h: grid.h,
    };
    Ok(AttackUnit {
        name,
        from,
        to,
        input,
        timing,
        attack_time: Param::Point(0.0),
        schedule: Some(Arc::new(Schedule::build(timing, grid.steps))),
        value: AttackValue::Const(Param::Point(0.0)),
        shape: AttackShape::Latency(lag),
        bounds: Default::default(),
        history: 0..0,
    })
}
