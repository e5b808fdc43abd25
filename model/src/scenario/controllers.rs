//! Controllers: each car's law from `[controller]` with the car's own
//! `controller = { ... }` over it (a car may run another kind: heterogeneous
//! platoons). Rajamani's law, the default, keeps its gains in `[gains]`; the
//! other kinds take theirs in the controller table, Plexe's defaults otherwise.

use super::ctx::{Ctx, Num, WHOLE};
use super::raw::{RawController, RawParam, RawScenario};
use super::S;
use crate::control::plexe::plexe_cacc_weights;
use crate::control::GainName;
use crate::control::{
    Acc, ControllerKind, Cruise, Fallback, Flatbed, Law, PlexeCacc, Ploeg, Trigger,
};
use crate::error::ScenarioError;
use crate::model::{Gains, Param, Precision};

/// A car's law, the gains of it given as ranges, and its fallback.
pub(super) struct CarLaw {
    pub(super) law: Law,
    pub(super) ranges: Vec<(GainName, Param)>,
    pub(super) fallback: Option<Fallback>,
}

/// What a car's law must fit: the platoon's vehicles and the controllers' precision.
pub(super) struct Fit<'a> {
    pub(super) h: f64,
    pub(super) engine: bool,
    pub(super) precision: Precision,
    /// Vehicle lengths, the leader's first.
    pub(super) lengths: &'a [f64],
}

/// The gains each kind takes (the others are refused), with Plexe's defaults.
fn gains_of(kind: ControllerKind) -> &'static [(&'static str, f64)] {
    match kind {
        ControllerKind::Rajamani => &[],
        ControllerKind::Acc => &[
            ("headway", 1.5),
            ("lambda", 0.1),
            ("cruise_speed", f64::NAN), // no default: no cruise control
            ("cruise_kp", 1.0),
            ("cruise_accel", 1.5),
            ("cruise_decel", 1.5),
            ("radar_range", 250.0),
        ],
        ControllerKind::CaccPlexe => &[("C1", 0.5), ("xi", 1.0), ("wn", 0.2), ("spacing", 5.0)],
        ControllerKind::Ploeg => &[("headway", 0.5), ("kp", 0.2), ("kd", 0.7)],
        ControllerKind::Flatbed => &[
            ("ka", 2.4),
            ("kv", 0.6),
            ("kp", 12.0),
            ("headway", 4.0),
            ("d", 5.0),
        ],
    }
}

/// One car's controller table: its own, or the global one with its own fields over it.
struct Table<'a> {
    global: Option<&'a RawController>,
    own: Option<&'a RawController>,
    car: usize,
    /// How errors name the own table: `car2.controller`, or a fallback's.
    own_field: String,
}

impl<'a> Table<'a> {
    fn kind_field(&self) -> Option<(&'a S<String>, String)> {
        match self.own.and_then(|o| o.kind.as_ref()) {
            Some(k) => Some((k, format!("{}.kind", self.own_field))),
            None => self
                .global
                .and_then(|g| g.kind.as_ref())
                .map(|k| (k, "controller.kind".to_string())),
        }
    }

    /// Whether the global table applies: the car names no other kind.
    fn inherits(&self) -> bool {
        let own_kind = self.own.and_then(|o| o.kind.as_ref()).map(|k| k.get_ref());
        let global_kind = self
            .global
            .and_then(|g| g.kind.as_ref())
            .map(|k| k.get_ref());
        own_kind.is_none() || own_kind == global_kind
    }

    /// The gain `name` and the field it is blamed on.
    fn get(&self, name: &str) -> Option<(&'a S<RawParam>, String)> {
        if let Some(v) = self.own.and_then(|o| o.get(name)) {
            return Some((v, format!("{}.{name}", self.own_field)));
        }
        if !self.inherits() {
            return None;
        }
        self.global
            .and_then(|g| g.get(name))
            .map(|v| (v, format!("controller.{name}")))
    }

    /// Every gain given for this car, with its field.
    fn given(&self) -> Vec<(&'static str, &'a S<RawParam>, String)> {
        let names = RawController::default().fields().map(|(n, _)| n);
        names
            .into_iter()
            .filter_map(|n| self.get(n).map(|(v, f)| (n, v, f)))
            .collect()
    }
}

/// Every car's law, and the target spacing of the cars whose law is not Rajamani's.
pub(super) fn compile_controllers(
    c: &Ctx,
    raw: &RawScenario,
    rajamani: Vec<(Gains, Vec<(GainName, Param)>)>,
    m: &Fit,
    target_spacing: &mut [f64],
    time_gap: &mut Vec<f64>,
) -> Result<Vec<CarLaw>, ScenarioError> {
    let global = raw.controller.as_ref().map(|t| t.get_ref());
    let raw_cars = raw.car.as_deref().unwrap_or(&[]);
    let mut laws = Vec::with_capacity(rajamani.len());
    for (i, (gains, gain_ranges)) in rajamani.into_iter().enumerate() {
        let rc = raw_cars.get(i).map(|r| r.get_ref());
        let t = Table {
            global,
            own: rc.and_then(|r| r.controller.as_ref()).map(|o| o.get_ref()),
            car: i,
            own_field: format!("car{}.controller", i + 1),
        };
        let kind = match t.kind_field() {
            Some((k, field)) => c.choice(&Some(k.clone()), &field, ControllerKind::Rajamani)?,
            None => ControllerKind::Rajamani,
        };
        check_fields(c, &t, kind)?;
        check_no_trigger(c, &t)?;
        if kind != ControllerKind::Rajamani {
            if let Some(g) = rc.and_then(|r| r.gains.as_ref()) {
                return Err(c.err(
                    g.span(),
                    &format!("car{}.gains", i + 1),
                    format!("[car.gains] are Rajamani's; car{} runs {kind}", i + 1),
                    Some(format!("write {kind}'s gains in its controller table")),
                ));
            }
        }
        let law = law(c, &t, kind, gains)?;
        check_fits(c, raw, m, &t, &law)?;
        let ranges = match kind {
            ControllerKind::Rajamani => gain_ranges,
            _ => ranges(c, &t, &law)?,
        };
        if let Some(s) = law.standstill() {
            target_spacing[i] = m.lengths[i] + s;
        }
        time_gap.push(law.time_gap());
        laws.push(CarLaw {
            law,
            ranges,
            fallback: fallback(c, &t, m.h)?,
        });
    }
    Ok(laws)
}

/// `at` and `stale` say when a fallback acts: only in a `fallback` table.
fn check_no_trigger(c: &Ctx, t: &Table) -> Result<(), ScenarioError> {
    for (table, field) in [
        (t.own, format!("car{}.controller", t.car + 1)),
        (t.global, "controller".to_string()),
    ] {
        let Some(table) = table else { continue };
        for (name, v) in [("at", &table.at), ("stale", &table.stale)] {
            if let Some(v) = v {
                return Err(c.err(
                    v.span(),
                    &format!("{field}.{name}"),
                    format!("`{name}` says when a fallback acts; it belongs in the fallback table"),
                    Some(format!("write fallback = {{ {name} = ... }} in {field}")),
                ));
            }
        }
    }
    Ok(())
}

/// A gain the kind does not take is an error, not silently ignored.
fn check_fields(c: &Ctx, t: &Table, kind: ControllerKind) -> Result<(), ScenarioError> {
    let allowed = gains_of(kind);
    for (name, v, field) in t.given() {
        if allowed.iter().any(|(n, _)| *n == name) {
            continue;
        }
        let help = if kind == ControllerKind::Rajamani {
            "Rajamani's gains (C1, xi, wn, d, ...) are written in [gains] or [car.gains]; or set controller.kind".to_string()
        } else {
            let names: Vec<&str> = allowed.iter().map(|(n, _)| *n).collect();
            format!("the gains of {kind} are: {}", names.join(", "))
        };
        return Err(c.err(
            v.span(),
            &field,
            format!("controller {kind} has no gain `{name}`"),
            Some(help),
        ));
    }
    Ok(())
}

/// The law with its gains: those given, else Plexe's defaults.
fn law(c: &Ctx, t: &Table, kind: ControllerKind, rajamani: Gains) -> Result<Law, ScenarioError> {
    let g = |name: &str| -> Result<f64, ScenarioError> {
        let default = gains_of(kind)
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(f64::NAN, |(_, d)| *d);
        match t.get(name) {
            Some((v, field)) => Ok(c.param(v, &field)?.mid()),
            None => Ok(default),
        }
    };
    let positive = |name: &str| -> Result<f64, ScenarioError> {
        let x = g(name)?;
        let lo = t.get(name).map_or(x, |(v, _)| v.get_ref().0.lo());
        if lo > 0.0 {
            return Ok(x);
        }
        let (span, field) = t
            .get(name)
            .map_or((WHOLE, format!("controller.{name}")), |(v, f)| {
                (v.span(), f)
            });
        Err(c.err(
            span,
            &field,
            format!("expected a number > 0, found {}", Num(lo)),
            None,
        ))
    };
    Ok(match kind {
        ControllerKind::Rajamani => Law::Rajamani(rajamani),
        ControllerKind::Acc => {
            // The cruise control acts only when its speed is given.
            let cruise = match t.get("cruise_speed") {
                None => None,
                Some(_) => Some(Cruise {
                    speed: g("cruise_speed")?,
                    kp: g("cruise_kp")?,
                    accel: positive("cruise_accel")?,
                    decel: positive("cruise_decel")?,
                    range: positive("radar_range")?,
                }),
            };
            Law::Acc(Acc {
                headway: positive("headway")?,
                lambda: g("lambda")?,
                cruise,
            })
        }
        ControllerKind::CaccPlexe => {
            let xi = g("xi")?;
            if xi < 1.0 {
                let (span, field) = t
                    .get("xi")
                    .map_or((WHOLE, "controller.xi".to_string()), |(v, f)| (v.span(), f));
                return Err(c.err(
                    span,
                    &field,
                    format!(
                        "the damping ratio must be >= 1 (the law takes sqrt(xi^2 - 1)), found {}",
                        Num(xi)
                    ),
                    None,
                ));
            }
            let (c1, wn) = (g("C1")?, g("wn")?);
            Law::CaccPlexe(PlexeCacc {
                a: plexe_cacc_weights(c1, xi, wn),
                design: [c1, xi, wn],
                spacing: g("spacing")?,
            })
        }
        ControllerKind::Ploeg => Law::Ploeg(Ploeg {
            headway: positive("headway")?,
            kp: g("kp")?,
            kd: g("kd")?,
        }),
        ControllerKind::Flatbed => Law::Flatbed(Flatbed {
            ka: g("ka")?,
            kv: g("kv")?,
            kp: g("kp")?,
            headway: g("headway")?,
            d: g("d")?,
        }),
    })
}

/// The gains given as ranges `[lo, hi]`: only those a law multiplies or
/// adds (its `headway`, `kp`, ...: [`GainName`]) may be, for analysis.
fn ranges(c: &Ctx, t: &Table, law: &Law) -> Result<Vec<(GainName, Param)>, ScenarioError> {
    let mut ranges = Vec::new();
    for (name, v, field) in t.given() {
        let p = c.param(v, &field)?;
        if p.point().is_some() {
            continue;
        }
        let Some(gain) = law.gain_named(name) else {
            let kind = law.kind();
            let takes = law.gain_names();
            let help = match takes.is_empty() {
                true => format!("give {name} a number ({kind} takes no gain as a range)"),
                false => format!(
                    "give {name} a number; the gains of {kind} a range may be given for are: {}",
                    takes.join(", ")
                ),
            };
            return Err(c.err(
                v.span(),
                &field,
                format!("{kind}'s {name} takes a number, not a range: the law depends on it nonlinearly or through a branch, which the analysis does not enclose"),
                Some(help),
            ));
        };
        ranges.push((gain, p));
    }
    Ok(ranges)
}

/// A law that reads its car's accelerations needs an engine; the float32
/// controller is the authors' Rajamani only.
fn check_fits(
    c: &Ctx,
    raw: &RawScenario,
    m: &Fit,
    t: &Table,
    law: &Law,
) -> Result<(), ScenarioError> {
    let kind = law.kind();
    let (span, field) = t
        .kind_field()
        .map_or((WHOLE, "controller".to_string()), |(k, f)| (k.span(), f));
    if law.needs_engine() && !m.engine {
        return Err(c.err(
            span,
            &field,
            format!("controller {kind} reads its car's actual acceleration, and point-mass cars have none"),
            Some("give the vehicles an engine: an [engine] table (tau, accel, decel)".into()),
        ));
    }
    if kind != ControllerKind::Rajamani && m.precision == Precision::F32Cacc {
        let span = raw.precision.as_ref().map_or(span, |p| p.span());
        return Err(c.err(
            span,
            "precision",
            format!("precision = \"f32-cacc\" is the authors' float32 Rajamani controller; car{} runs {kind}", t.car + 1),
            Some("use precision = \"f64\"".into()),
        ));
    }
    Ok(())
}

/// The car's `fallback` (its own table's, else the global one's): ACC from a grid time on.
fn fallback(c: &Ctx, t: &Table, h: f64) -> Result<Option<Fallback>, ScenarioError> {
    let own = t
        .own
        .and_then(|o| o.fallback.as_ref())
        .map(|f| (f, format!("car{}.controller.fallback", t.car + 1)));
    let global = || {
        t.inherits()
            .then(|| t.global.and_then(|g| g.fallback.as_ref()))
            .flatten()
            .map(|f| (f, "controller.fallback".to_string()))
    };
    let Some((raw, field)) = own.or_else(global) else {
        return Ok(None);
    };
    let table = raw.get_ref();
    if let Some(k) = table.kind.as_ref().filter(|k| k.get_ref() != "acc") {
        return Err(c.err(
            k.span(),
            &format!("{field}.kind"),
            format!(
                "a fallback runs Plexe's ACC, found kind = {:?}",
                k.get_ref()
            ),
            Some("drop kind (the fallback is always acc)".to_string()),
        ));
    }
    if let Some(f) = &table.fallback {
        return Err(c.err(
            f.span(),
            &format!("{field}.fallback"),
            "a fallback has no fallback of its own",
            None,
        ));
    }
    let trigger = match (&table.at, &table.stale) {
        (Some(at), None) => {
            let time = c.finite(at, &format!("{field}.at"))?;
            let step = super::ctx::on_grid(c, time, h, at.span(), &format!("{field}.at"))?;
            Trigger::From(usize::try_from(step).unwrap_or(usize::MAX))
        }
        (None, Some(stale)) => {
            let time = c.finite(stale, &format!("{field}.stale"))?;
            let steps = super::ctx::on_grid(c, time, h, stale.span(), &format!("{field}.stale"))?;
            Trigger::Stale(usize::try_from(steps).unwrap_or(usize::MAX))
        }
        (Some(_), Some(stale)) => {
            return Err(c.err(
                stale.span(),
                &format!("{field}.stale"),
                "a fallback starts at a time (`at`) or on stale data (`stale`), not both",
                Some("drop one of them".to_string()),
            ))
        }
        (None, None) => {
            return Err(c.err(
                raw.span(),
                &field,
                "a fallback needs when it acts: `at` (a time) or `stale` (an age of the V2V data)",
                Some("write fallback = { at = 30.0 } (ACC from 30 s on) or fallback = { stale = 0.5 } (ACC while the data is older than 0.5 s)".to_string()),
            ))
        }
    };
    let acc = Table {
        global: None,
        own: Some(table),
        car: t.car,
        own_field: field.clone(),
    };
    check_fields(c, &acc, ControllerKind::Acc)?;
    if let Some((_, v, f)) = acc
        .given()
        .into_iter()
        .find(|(_, v, _)| v.get_ref().0.point().is_none())
    {
        return Err(c.err(
            v.span(),
            &f,
            "a fallback's gains take numbers, not ranges",
            Some(
                "give a number (analyse a range of the car's own law's gains instead)".to_string(),
            ),
        ));
    }
    let no_gains = Gains {
        a: [0.0; 5],
        len: 0.0,
        d: 0.0,
        design: None,
    };
    let Law::Acc(acc) = law(c, &acc, ControllerKind::Acc, no_gains)? else {
        unreachable!("an ACC table gives an ACC law");
    };
    Ok(Some(Fallback { acc, trigger }))
}
