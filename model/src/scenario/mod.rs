//! Scenario files: TOML read with serde (`deny_unknown_fields`), `--set`
//! overrides, and compilation into a validated [`Model`].
//!
//! Every error names the file, line and column (or the `--set` key), what was
//! expected and what was found.
//!
//! One file per concern: `raw` (the serde types), `overrides` (`--set`),
//! `diagnostics` (TOML errors in the file's words), `ctx` (located errors and
//! checked numbers), then one per section of the model, in the order
//! `compile` builds it: `grid`, `leader`, `followers` (with their gains),
//! `properties` (with `[limits]` and `[broken]`), `wiring` (and unit names),
//! `attacks`, `detectors`, `radar` (the noise bounds).

mod attacks;
mod controllers;
pub(crate) mod ctx;
mod detectors;
pub(crate) mod diagnostics;
mod followers;
mod grid;
mod leader;
mod links;
mod overrides;
pub(crate) mod properties;
mod radar;
mod raw;
mod vehicles;
mod wiring;

#[cfg(test)]
mod tests;

use crate::error::{Origin, ScenarioError, SourceMap};
use crate::model::*;
use ctx::Ctx;
use diagnostics::{check_shapes, toml_error};
use overrides::{apply_override, check_aliases, normalise_value};
use raw::RawScenario;
use serde::Deserialize;
use toml::de::DeTable;
use toml::Spanned;

/// Largest platoon we accept: the output vector and per-car tables stay small.
pub const MAX_FOLLOWERS: usize = 100_000;
/// Largest number of steps (a schedule bit per step and attack, a sine per step).
pub const MAX_STEPS: usize = 100_000_000;
pub const MAX_ATTACKS: usize = 1_000;
/// Largest steps x attacks: the attack schedules are built at load time (about
/// half a second and 12.5 MB per 1e8 attack-steps in a release build).
pub const MAX_ATTACK_STEPS: usize = 100_000_000;

pub(crate) type S<T> = Spanned<T>;

/// Reads a scenario from TOML text, applying `--set KEY=VALUE` overrides.
pub fn load(
    source_name: &str,
    text: &str,
    overrides: &[(String, String)],
) -> Result<Model, ScenarioError> {
    with_root(source_name, text, overrides, check_aliases, |map, root| {
        check_shapes(map, root.get_ref())?;
        let raw = RawScenario::deserialize(toml::de::Deserializer::from(root))
            .map_err(|e| toml_error(map, e))?;
        compile(raw, map)
    })
}

/// Parses `text`, splices the `--set` overrides into it (after `pre` checks
/// the file's own table) and hands the table to `f`: the one path from text to
/// TOML every scenario kind takes, so that every span maps back to the file
/// or to the `--set` key it came from.
pub(crate) fn with_root<T>(
    source_name: &str,
    text: &str,
    overrides: &[(String, String)],
    pre: impl FnOnce(&SourceMap, &DeTable) -> Result<(), ScenarioError>,
    f: impl FnOnce(&SourceMap, Spanned<DeTable>) -> Result<T, ScenarioError>,
) -> Result<T, ScenarioError> {
    let mut map = SourceMap::new(source_name, text);
    // Override values live after the file in one arena, so every span maps back to its origin.
    let mut arena = String::from(text);
    let mut ranges = Vec::with_capacity(overrides.len());
    for (key, value) in overrides {
        let value = normalise_value(value);
        if value.is_empty() {
            return Err(ScenarioError {
                source_name: source_name.to_string(),
                origin: Origin::Set { key: key.clone() },
                field: None,
                message: "the value is empty".into(),
                help: Some(format!("write {key}=VALUE")),
            });
        }
        let start = map.add_override(key, value.len());
        arena.push('\n');
        debug_assert_eq!(arena.len(), start);
        arena.push_str(&value);
        ranges.push(start..start + value.len());
    }
    let mut root = DeTable::parse(&arena[..text.len()]).map_err(|e| toml_error(&map, e))?;
    pre(&map, root.get_ref())?;
    for ((key, _), r) in overrides.iter().zip(ranges) {
        apply_override(&map, root.get_mut(), key, &arena[r.clone()], r)?;
    }
    f(&map, root)
}

/// Each section in turn, in the order its errors are reported; each returns
/// its piece of the model and what the later sections need.
fn compile(raw: RawScenario, map: &SourceMap) -> Result<Model, ScenarioError> {
    let c = Ctx { map };
    let grid = grid::compile_grid(&c, &raw)?;
    let mut leader = leader::compile_leader(&c, &raw.leader)?;
    let mut fleet = followers::compile_followers(&c, &raw, &leader, grid.f32())?;
    let engine = vehicles::compile_vehicles(&c, &raw, &mut leader, &mut fleet.cars)?;
    let lengths: Vec<f64> = std::iter::once(leader.length)
        .chain(fleet.cars.iter().map(|car| car.length))
        .collect();
    let fit = controllers::Fit {
        h: grid.h,
        engine,
        precision: grid.precision,
        lengths: &lengths,
    };
    let mut time_gap = Vec::with_capacity(fleet.cars.len());
    let laws = controllers::compile_controllers(
        &c,
        &raw,
        fleet.gains.into_iter().zip(fleet.ranges).collect(),
        &fit,
        &mut fleet.target_spacing,
        &mut time_gap,
    )?;
    let limits = properties::compile_limits(&c, &raw.limits)?;
    vehicles::check_point_mass_options(&c, &raw, engine)?;
    let mut wires = wiring::compile_wiring(&c, &raw, fleet.cars.len(), engine)?;
    let raw_attacks = raw.attack.as_deref().unwrap_or(&[]);
    let mut raw_links = raw.link.clone().unwrap_or_default();
    if let Some(network) = &raw.network {
        let generated = links::network_links(&c, network, &raw_links, &wires, &grid)?;
        raw_links.extend(generated);
    }
    let raw_links = &raw_links[..];
    let attacks::Attacks {
        units: mut attacks,
        mut layout,
    } = attacks::compile_attacks(
        &c,
        raw_attacks,
        raw_links,
        &grid,
        fleet.cars.len(),
        &mut wires,
    )?;
    let (caccs, car_accel) = wiring::assemble(wires, laws, &mut attacks);
    attacks::refuse_chosen_jams_on_stale_fallbacks(&c, raw_attacks, &attacks, &caccs)?;
    let taken = |s: &str| {
        matches!(s, "leader" | "gap" | "spacing" | "headway" | "alarm")
            || ["car", "cacc"].iter().any(|p| {
                s.strip_prefix(p)
                    .is_some_and(|n| n.parse::<usize>().is_ok())
            })
            || attacks.iter().any(|a| a.name == s)
    };
    let detectors =
        detectors::compile_detectors(&c, raw.detector.as_deref().unwrap_or(&[]), &caccs, taken)?;
    layout.detectors = detectors.len();
    // The detectors' outputs come before the history slots: place them again.
    place_history(&mut attacks, &mut layout, grid.steps);
    let order = wiring::master_order(&c, &raw, grid.master, &caccs, &attacks, layout)?;
    let radar = radar::compile_radar(&c, &raw.radar)?;
    let broken = properties::compile_broken(&c, &raw.broken, grid.horizon)?;
    let properties = properties::compile_properties(&c, &raw.property)?;
    let name = raw
        .name
        .as_ref()
        .map(|n| n.get_ref().clone())
        .unwrap_or_else(|| {
            std::path::Path::new(&map.name)
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        });
    Ok(Model {
        name,
        description: raw.description.unwrap_or_default(),
        source: map.name.clone(),
        h: grid.h,
        steps: grid.steps,
        master: grid.master,
        integrator: grid.integrator,
        precision: grid.precision,
        leader,
        cars: fleet.cars,
        caccs,
        car_accel,
        attacks,
        detectors,
        limits,
        order,
        target_spacing: fleet.target_spacing,
        time_gap,
        broken,
        properties,
        layout,
        assume_stealthy: false,
        radar,
    })
}
