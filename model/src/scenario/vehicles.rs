//! Vehicles: with an `[engine]` table (or any vehicle's own `engine`), every
//! vehicle is Plexe's, with a first-order engine lag and SUMO's update; each
//! vehicle's engine is the global one with its own fields over it
//! (heterogeneous platoons). Without, every vehicle is a point mass.

use super::ctx::{Ctx, Num, WHOLE};
use super::raw::{RawEngine, RawScenario};
use super::S;
use crate::error::ScenarioError;
use crate::model::{Car, Engine, Leader};

/// SUMO's vType defaults for a passenger car (accel 2.6, decel 4.5).
const DEFAULT_ACCEL: f64 = 2.6;
const DEFAULT_DECEL: f64 = 4.5;

/// Gives every vehicle its engine and initial accelerations, or checks that
/// none asks for one; returns whether the platoon has engines.
pub(super) fn compile_vehicles(
    c: &Ctx,
    raw: &RawScenario,
    leader: &mut Leader,
    cars: &mut [Car],
) -> Result<bool, ScenarioError> {
    let global = raw.engine.as_ref().map(|e| e.get_ref());
    let rl = raw.leader.as_ref().map(|l| l.get_ref());
    let raw_cars = raw.car.as_deref().unwrap_or(&[]);
    let any = global.is_some()
        || rl.is_some_and(|l| l.engine.is_some())
        || raw_cars.iter().any(|r| r.get_ref().engine.is_some());
    if !any {
        let leader_acc = rl.and_then(|l| l.a0.as_ref().or(l.u0.as_ref()).map(|v| (v, "leader")));
        let car_acc = raw_cars.iter().enumerate().find_map(|(i, r)| {
            let r = r.get_ref();
            r.a0.as_ref().or(r.u0.as_ref()).map(|v| (v, i))
        });
        if let Some((v, who)) = leader_acc {
            return Err(no_engine(c, v, who));
        }
        if let Some((v, i)) = car_acc {
            return Err(no_engine(c, v, &format!("car{}", i + 1)));
        }
        return Ok(false);
    }
    let own = rl.and_then(|l| l.engine.as_ref());
    leader.engine = Some(engine(c, global, own, "leader")?);
    leader.a0 = initial(c, rl.and_then(|l| l.a0.as_ref()), "leader.a0")?;
    leader.u0 = initial(c, rl.and_then(|l| l.u0.as_ref()), "leader.u0")?;
    for (i, car) in cars.iter_mut().enumerate() {
        let rc = raw_cars.get(i).map(|r| r.get_ref());
        let who = format!("car{}", i + 1);
        car.engine = Some(engine(c, global, rc.and_then(|r| r.engine.as_ref()), &who)?);
        car.a0 = initial(c, rc.and_then(|r| r.a0.as_ref()), &format!("{who}.a0"))?;
        car.u0 = initial(c, rc.and_then(|r| r.u0.as_ref()), &format!("{who}.u0"))?;
    }
    Ok(true)
}

fn no_engine(c: &Ctx, v: &S<f64>, who: &str) -> ScenarioError {
    c.err(
        v.span(),
        who,
        format!("{who} has an initial acceleration, but the vehicles have no engine (point masses have no acceleration state)"),
        Some("add an [engine] table (Plexe's vehicles: tau, accel, decel), or drop a0/u0".into()),
    )
}

fn initial(c: &Ctx, v: Option<&S<f64>>, field: &str) -> Result<f64, ScenarioError> {
    v.map_or(Ok(0.0), |v| c.finite(v, field))
}

/// One vehicle's engine: its own fields over the global ones over the defaults.
fn engine(
    c: &Ctx,
    global: Option<&RawEngine>,
    own: Option<&S<RawEngine>>,
    who: &str,
) -> Result<Engine, ScenarioError> {
    let pick = |f: fn(&RawEngine) -> &Option<S<f64>>, name: &str| {
        let mine = own.and_then(|o| f(o.get_ref()).as_ref());
        match mine {
            Some(v) => Some((v, format!("{who}.engine.{name}"))),
            None => global
                .and_then(|g| f(g).as_ref())
                .map(|v| (v, format!("engine.{name}"))),
        }
    };
    let number =
        |f: fn(&RawEngine) -> &Option<S<f64>>, name: &str, default: f64, lo: f64| match pick(
            f, name,
        ) {
            None => Ok(default),
            Some((v, field)) => {
                let x = c.finite(v, &field)?;
                if x >= lo {
                    Ok(x)
                } else {
                    Err(c.err(
                        v.span(),
                        &field,
                        format!("expected a number >= {}, found {}", Num(lo), Num(x)),
                        None,
                    ))
                }
            }
        };
    let e = Engine {
        tau: number(|e| &e.tau, "tau", Engine::PLEXE_TAU, 0.0)?,
        accel: number(|e| &e.accel, "accel", DEFAULT_ACCEL, f64::MIN_POSITIVE)?,
        decel: number(|e| &e.decel, "decel", DEFAULT_DECEL, f64::MIN_POSITIVE)?,
        u_min: number(|e| &e.u_min, "u_min", -Engine::PLEXE_U_BOUND, f64::MIN)?,
        u_max: number(|e| &e.u_max, "u_max", Engine::PLEXE_U_BOUND, f64::MIN)?,
    };
    if e.u_min > e.u_max {
        let span = pick(|e| &e.u_min, "u_min").map_or(WHOLE, |(v, _)| v.span());
        return Err(c.err(
            span,
            &format!("{who}.engine.u_min"),
            format!(
                "the commanded acceleration's bounds need u_min <= u_max, found [{}, {}]",
                Num(e.u_min),
                Num(e.u_max)
            ),
            None,
        ));
    }
    Ok(e)
}

/// `[limits]` and `integrator = "zoh"` are the point-mass cars'; Plexe's
/// vehicles have their engine's accel/decel and move as SUMO does.
pub(super) fn check_point_mass_options(
    c: &Ctx,
    raw: &RawScenario,
    engine: bool,
) -> Result<(), ScenarioError> {
    if !engine {
        return Ok(());
    }
    if let Some(l) = &raw.limits {
        return Err(c.err(
            l.span(),
            "limits",
            "[limits] bound a point-mass car's acceleration; these vehicles have engines",
            Some("bound them with engine.accel and engine.decel".to_string()),
        ));
    }
    if let Some(i) = raw.integrator.as_ref().filter(|i| i.get_ref() != "euler") {
        return Err(c.err(
            i.span(),
            "integrator",
            format!("integrator = {:?} is for point-mass cars; Plexe's vehicles move as SUMO does (x + h v', v' = v + h a)", i.get_ref()),
            Some("drop integrator".to_string()),
        ));
    }
    Ok(())
}
