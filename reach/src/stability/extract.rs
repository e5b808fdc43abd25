//! The linearisation of one follower of a scenario at its equilibrium: the
//! vehicle's state-space model (discrete: the Jacobian of
//! `vehicle::plexe_move`, or of `step::vehicle_step` for point masses;
//! continuous: the lag a' = (u - a) / tau, or x'' = u) and the law's gains
//! (the Jacobian of `control::law_output`), read through the scenario's own
//! wiring (attack units pass their input: the nominal platoon).

use super::jacobian::{var_of, Lin, Role, INPUT};
use super::poly::{f, q, Q};
use super::transfer::Vehicle;
use super::{StabilityError, TimeModel};
use num_traits::{One, Zero};
use platoon_model::control::{law_output, Own};
use platoon_model::radar::Radar;
use platoon_model::step::vehicle_step;
use platoon_model::vehicle::{plexe_move, Engine};
use platoon_model::{Law, Master, Model, OutPort};

/// The equilibrium a car is linearised at: every car at `speed`, no
/// acceleration, at its law's spacing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OperatingPoint {
    /// m/s: the leader's initial speed (the middle of its range).
    pub speed: f64,
    /// m: the car's radar gap to its predecessor there.
    pub gap: f64,
}

/// A follower's linear model: its vehicle and its law's gains on its own,
/// its predecessor's and the leader's quantities (x, v, a, u).
#[derive(Clone, Debug)]
pub struct Linearised {
    pub vehicle: Vehicle,
    pub own: [Q; 4],
    pub prec: [Q; 4],
    pub leader: [Q; 4],
    pub point: OperatingPoint,
}

/// Car `i` (0-based, with a follower ahead of it) with law `law`.
pub fn linearise(
    m: &Model,
    i: usize,
    law: &Law,
    time: TimeModel,
) -> Result<Linearised, StabilityError> {
    let (g, point) = gains(m, i, law, time)?;
    let vehicle = match (m.cars[i].engine, time) {
        (Some(e), TimeModel::Discrete) => discrete_vehicle(&e, m.h, point.speed, i)?,
        (Some(e), TimeModel::Continuous) if e.tau > 0.0 => continuous_vehicle(&e, g.integrating),
        // No lag: a = u, the point mass's model.
        (Some(_), TimeModel::Continuous) if !g.integrating => continuous_point_mass(),
        (Some(_), TimeModel::Continuous) => return Err(StabilityError::NoLag { car: i + 1 }),
        (None, TimeModel::Discrete) => point_mass(m, point.speed, i)?,
        (None, TimeModel::Continuous) => continuous_point_mass(),
    };
    Ok(Linearised {
        vehicle,
        own: g.own,
        prec: g.prec,
        leader: g.leader,
        point,
    })
}

/// A law's gains on its own, its predecessor's and the leader's (x, v, a, u),
/// and whether (in continuous time) it integrates: u' = K y rather than u = K y.
#[derive(Clone, Debug)]
pub struct LawGains {
    pub own: [Q; 4],
    pub prec: [Q; 4],
    pub leader: [Q; 4],
    pub integrating: bool,
}

/// The law's Jacobian alone (the vehicle's does not depend on the law's gains).
pub fn gains(
    m: &Model,
    i: usize,
    law: &Law,
    time: TimeModel,
) -> Result<(LawGains, OperatingPoint), StabilityError> {
    let point = operating_point(m, i, law)?;
    let g = match time {
        TimeModel::Discrete => {
            let (own, prec, leader) = law_gains(m, i, law, m.h, &point)?;
            LawGains {
                own,
                prec,
                leader,
                integrating: false,
            }
        }
        TimeModel::Continuous => continuous_gains(m, i, law, &point)?,
    };
    Ok((g, point))
}

/// The law's time gap (s), for the laws that have one.
pub fn headway(law: &Law) -> Option<f64> {
    match law {
        Law::Acc(g) => Some(g.headway),
        Law::Ploeg(g) => Some(g.headway),
        _ => None,
    }
}

/// The same law with time gap `t`.
pub fn with_headway(law: &Law, t: f64) -> Law {
    let mut l = *law;
    match &mut l {
        Law::Acc(g) => g.headway = t,
        Law::Ploeg(g) => g.headway = t,
        _ => {}
    }
    l
}

fn operating_point(m: &Model, i: usize, law: &Law) -> Result<OperatingPoint, StabilityError> {
    let speed = m.leader.v0.mid();
    // Below this the update's max(0, .) and its 1e-4 TS cut are in reach of
    // any perturbation: the operating point must be a moving platoon.
    if speed <= 0.0 {
        return Err(StabilityError::Standstill { speed });
    }
    let spacing = m.target_spacing[i] + headway(law).unwrap_or(0.0) * speed;
    let guess = OperatingPoint {
        speed,
        gap: spacing - m.vehicle_length(i),
    };
    // The law is affine in the gap: its equilibrium is one Newton step from
    // the scenario's target spacing (which a fallback's ACC does not share).
    let at = law_form(m, i, law, m.h, &guess)?;
    let slope = f(&at.coef[var_of(Role::Prec, 0)]);
    if slope == 0.0 {
        return Ok(guess);
    }
    Ok(OperatingPoint {
        gap: guess.gap - at.nominal / slope,
        ..guess
    })
}

type Gains = ([Q; 4], [Q; 4], [Q; 4]);

/// The law's Jacobian at the operating point with step `step`.
fn law_form(
    m: &Model,
    i: usize,
    law: &Law,
    step: f64,
    p: &OperatingPoint,
) -> Result<Lin, StabilityError> {
    let spacing = p.gap + m.vehicle_length(i);
    let nominal = |role: Role, k: usize| match (role, k) {
        (Role::Own, 0) => 0.0,
        (Role::Prec, 0) => spacing,
        (Role::Leader, 0) => spacing * (i + 1) as f64,
        (_, 1) => p.speed,
        _ => 0.0,
    };
    let var = |role: Role, k: usize| Lin::var(var_of(role, k), nominal(role, k));
    let inputs: Vec<Lin> = (0..8)
        .map(|s| resolve(m, i, s).map(|(r, k)| var(r, k)))
        .collect::<Result<_, _>>()?;
    let refs: [&Lin; 8] = std::array::from_fn(|s| &inputs[s]);
    let (a, u) = (var(Role::Own, 2), var(Role::Own, 3));
    let own = Some(Own { a: &a, u: &u });
    // The radar measures the vehicle ahead (the leader for the first car), noise-free.
    let ahead = if i == 0 { Role::Leader } else { Role::Prec };
    let radar = Radar::measure(
        &var(ahead, 0),
        m.vehicle_length(i),
        &var(Role::Own, 0),
        &var(ahead, 1),
        None,
        None,
    );
    let out = law_output(law, m.precision, step, refs, Some(&radar), own);
    if let Some(why) = out.binds {
        return Err(StabilityError::NotLinear {
            car: i + 1,
            what: "law",
            why,
        });
    }
    Ok(out)
}

fn gains_of(l: &Lin) -> Gains {
    let pick = |r: Role| std::array::from_fn(|k| l.coef[var_of(r, k)].clone());
    (pick(Role::Own), pick(Role::Prec), pick(Role::Leader))
}

/// The discrete law's gains, checking that the operating point is its equilibrium.
fn law_gains(
    m: &Model,
    i: usize,
    law: &Law,
    step: f64,
    p: &OperatingPoint,
) -> Result<Gains, StabilityError> {
    let out = law_form(m, i, law, step, p)?;
    if out.nominal.abs() > 1e-6 {
        return Err(StabilityError::NotEquilibrium {
            car: i + 1,
            speed: p.speed,
            command: out.nominal,
        });
    }
    Ok(gains_of(&out))
}

/// Which car's quantity input `slot` of car `i`'s controller reads (through
/// attack units, inactive in the nominal platoon).
fn resolve(m: &Model, i: usize, slot: usize) -> Result<(Role, usize), StabilityError> {
    let mut o = m.caccs[i].inputs[slot] as usize;
    while let Some(OutPort::Attack(j)) = m.layout.port(o) {
        o = m.attacks[j].input as usize;
    }
    let car = |j: usize| {
        if j == i {
            Ok(Role::Own)
        } else if j + 1 == i {
            Ok(Role::Prec)
        } else {
            Err(())
        }
    };
    let found = match m.layout.port(o) {
        Some(OutPort::LeaderX) => Ok((Role::Leader, 0)),
        Some(OutPort::LeaderV) => Ok((Role::Leader, 1)),
        Some(OutPort::LeaderA) => Ok((Role::Leader, 2)),
        Some(OutPort::LeaderU) => Ok((Role::Leader, 3)),
        Some(OutPort::CarX(j)) => car(j).map(|r| (r, 0)),
        Some(OutPort::CarV(j)) => car(j).map(|r| (r, 1)),
        Some(OutPort::CarA(j)) => car(j).map(|r| (r, 2)),
        Some(OutPort::CarU(j)) => car(j).map(|r| (r, 3)),
        // A point-mass predecessor's acceleration is its controller's output.
        Some(OutPort::Accdes(j)) if j + 1 == i => Ok((Role::Prec, 3)),
        _ => Err(()),
    };
    found.map_err(|()| StabilityError::Topology {
        car: i + 1,
        input: platoon_model::control::CACC_INPUTS[slot],
        from: m.output_name(o),
    })
}

/// The Jacobian of SUMO's update (`plexe_move`) at speed `v`, no acceleration:
/// states (x, v, a, u) after a step, input the controller's command.
fn discrete_vehicle(e: &Engine, h: f64, v: f64, i: usize) -> Result<Vehicle, StabilityError> {
    let st = |k: usize, nominal: f64| Lin::var(var_of(Role::Own, k), nominal);
    let u = Lin::var(INPUT, 0.0);
    let moved = plexe_move(e, h, false, &st(0, 0.0), &st(1, v), &st(2, 0.0), &u);
    let rows = [moved.x, moved.v, moved.a, moved.u];
    if let Some(why) = rows.iter().find_map(|r| r.binds) {
        return Err(StabilityError::NotLinear {
            car: i + 1,
            what: "vehicle",
            why,
        });
    }
    let a = rows
        .iter()
        .map(|r| {
            (0..4)
                .map(|k| r.coef[var_of(Role::Own, k)].clone())
                .collect()
        })
        .collect();
    let b = rows.iter().map(|r| r.coef[INPUT].clone()).collect();
    Ok(Vehicle {
        a,
        b,
        c: std::array::from_fn(|q| unit(4, q)),
        d: std::array::from_fn(|_| Q::zero()),
    })
}

/// A point-mass car (the authors' cars: `step::vehicle_step`, Euler or
/// zero-order hold, the actuator limits), its Jacobian at speed `v`. Under
/// the synchronous master a car moves with its controller's output of the
/// same step: states (x, v), input U, and the acceleration a = u = U read
/// without delay. Under the Jacobi master a controller's output waits a step
/// in its port: states (x, v, s) with s the command the car moves with and
/// s' = U, the law's output from this step's outputs.
fn point_mass(m: &Model, v: f64, i: usize) -> Result<Vehicle, StabilityError> {
    let jacobi = m.master == Master::Jacobi;
    let st = |k: usize, nominal: f64| Lin::var(var_of(Role::Own, k), nominal);
    let u = if jacobi {
        st(2, 0.0)
    } else {
        Lin::var(INPUT, 0.0)
    };
    let (x1, v1) = vehicle_step(m.integrator, m.h, m.limits, &st(0, 0.0), &st(1, v), &u);
    if let Some(why) = x1.binds.or(v1.binds) {
        return Err(StabilityError::NotLinear {
            car: i + 1,
            what: "vehicle",
            why,
        });
    }
    let z = Q::zero;
    if jacobi {
        let row = |r: &Lin| {
            (0..3)
                .map(|k| r.coef[var_of(Role::Own, k)].clone())
                .collect()
        };
        let a = vec![row(&x1), row(&v1), vec![z(), z(), z()]];
        let c = [unit(3, 0), unit(3, 1), unit(3, 2), unit(3, 2)];
        return Ok(Vehicle {
            a,
            b: unit(3, 2),
            c,
            d: std::array::from_fn(|_| z()),
        });
    }
    let row = |r: &Lin| {
        (0..2)
            .map(|k| r.coef[var_of(Role::Own, k)].clone())
            .collect()
    };
    let a = vec![row(&x1), row(&v1)];
    let b = vec![x1.coef[INPUT].clone(), v1.coef[INPUT].clone()];
    let c = [unit(2, 0), unit(2, 1), vec![z(), z()], vec![z(), z()]];
    Ok(Vehicle {
        a,
        b,
        c,
        d: [z(), z(), Q::one(), Q::one()],
    })
}

/// A point mass in continuous time: x' = v, v' = U, and a = u = U.
fn continuous_point_mass() -> Vehicle {
    let z = Q::zero;
    Vehicle {
        a: vec![vec![z(), Q::one()], vec![z(), z()]],
        b: vec![z(), Q::one()],
        c: [unit(2, 0), unit(2, 1), vec![z(), z()], vec![z(), z()]],
        d: [z(), z(), Q::one(), Q::one()],
    }
}

fn unit(n: usize, k: usize) -> Vec<Q> {
    (0..n)
        .map(|j| if j == k { Q::one() } else { Q::zero() })
        .collect()
}

/// Continuous time: x' = v, v' = a, a' = (u - a) / tau (the lag whose
/// backward-Euler step is SUMO's alpha = dt / (tau + dt)); an integrating
/// law's command u is a state too, driven by the law: u' = K y.
fn continuous_vehicle(e: &Engine, integrating: bool) -> Vehicle {
    let r = q(e.tau).recip();
    let z = Q::zero;
    if !integrating {
        let a = vec![
            vec![z(), Q::one(), z()],
            vec![z(), z(), Q::one()],
            vec![z(), z(), -r.clone()],
        ];
        let c = [unit(3, 0), unit(3, 1), unit(3, 2), vec![z(), z(), z()]];
        let d = [z(), z(), z(), Q::one()];
        return Vehicle {
            a,
            b: vec![z(), z(), r],
            c,
            d,
        };
    }
    let a = vec![
        vec![z(), Q::one(), z(), z()],
        vec![z(), z(), Q::one(), z()],
        vec![z(), z(), -r.clone(), r],
        vec![z(), z(), z(), z()],
    ];
    Vehicle {
        a,
        b: unit(4, 3),
        c: std::array::from_fn(|q| unit(4, q)),
        d: std::array::from_fn(|_| Q::zero()),
    }
}

/// A law that does not depend on its step is algebraic, u = K y; one that
/// is `u + step f` (PLOEG) integrates: u' = f, its output at step 1 minus
/// its output at step 0.
fn continuous_gains(
    m: &Model,
    i: usize,
    law: &Law,
    p: &OperatingPoint,
) -> Result<LawGains, StabilityError> {
    let at0 = law_form(m, i, law, 0.0, p)?;
    let at1 = law_form(m, i, law, 1.0, p)?;
    let (rate, integrating) = if at0.coef == at1.coef {
        (at1, false)
    } else if at0.coef == unit(at0.coef.len(), var_of(Role::Own, 3)) {
        let rate = Lin {
            nominal: at1.nominal - at0.nominal,
            coef: at1.coef.iter().zip(&at0.coef).map(|(x, y)| x - y).collect(),
            binds: None,
        };
        (rate, true)
    } else {
        return Err(StabilityError::NoContinuousForm { car: i + 1 });
    };
    if rate.nominal.abs() > 1e-6 {
        return Err(StabilityError::NotEquilibrium {
            car: i + 1,
            speed: p.speed,
            command: rate.nominal,
        });
    }
    let (own, prec, leader) = gains_of(&rate);
    Ok(LawGains {
        own,
        prec,
        leader,
        integrating,
    })
}
