//! Wiring and names: which output feeds each input (the authors' wiring,
//! then the explicit `connections`), unit and port names both ways, and the
//! synchronous master's evaluation order.

use super::ctx::{Ctx, WHOLE};
use super::raw::{RawScenario, Topology, Wiring};
use crate::error::{did_you_mean, Origin, ScenarioError};
use crate::model::*;
use std::collections::HashMap;
use std::ops::Range;

/// The source of every input as far as it is known: the controllers' and
/// cars' inputs (`None` until something feeds them) and the attacks' inputs.
pub(super) struct Wires {
    /// The vehicles have engines (their accelerations are outputs).
    pub(super) engine: bool,
    pub(super) car_accel: Vec<Option<u32>>,
    pub(super) cacc_in: Vec<[Option<u32>; 8]>,
    pub(super) attack_in: Vec<u32>,
}

/// The wiring before any attack: every car's and controller's input has a source.
pub(super) fn compile_wiring(
    c: &Ctx,
    raw: &RawScenario,
    n_cars: usize,
    engine: bool,
) -> Result<Wires, ScenarioError> {
    let wiring = c.choice(&raw.wiring, "wiring", Wiring::Authors)?;
    let topology = c.choice(&raw.topology, "topology", Topology::LeaderPredecessor)?;
    let mut wires = Wires {
        engine,
        car_accel: vec![None; n_cars],
        cacc_in: vec![[None; 8]; n_cars],
        attack_in: Vec::new(),
    };
    match (wiring, &raw.topology) {
        (Wiring::Authors, _) => authors_wiring(&mut wires, topology),
        (Wiring::None, Some(t)) => {
            return Err(c.err(
                t.span(),
                "topology",
                "a topology is a wiring; wiring = \"none\" connects only the listed connections",
                Some("drop topology, or wiring = \"none\"".to_string()),
            ))
        }
        (Wiring::None, None) => {}
    }
    connect(c, raw, &mut wires)?;
    check_complete(c, raw, &wires)?;
    Ok(wires)
}

/// The authors' multi-model wiring (model.md): every controller reads the
/// leader, the vehicle ahead and its own car; every car applies its
/// controller's output. The topology says which vehicle the `*_leader` inputs
/// read: the leader, the predecessor, or the vehicle two ahead. A vehicle's
/// acceleration as a controller receives it is, without engines, the
/// leader's profile or the controller's output; with engines, the vehicle's
/// commanded acceleration `u` (Plexe's default, `ccca`).
fn authors_wiring(wires: &mut Wires, topology: Topology) {
    let Wires {
        engine,
        car_accel,
        cacc_in,
        ..
    } = wires;
    let n_cars = car_accel.len();
    let l = Layout {
        followers: n_cars,
        attacks: 0,
        engine: *engine,
        detectors: 0,
        history: 0,
    };
    // Outputs of vehicle `v` (0 = leader): position, speed, acceleration as sent.
    let vehicle = |v: usize| -> [usize; 3] {
        let acc = match (v, *engine) {
            (0, false) => Layout::LEADER_A,
            (0, true) => l.leader_u(),
            (v, false) => l.accdes(v - 1),
            (v, true) => l.car_u(v - 1),
        };
        [l.vehicle_x(v), l.vehicle_v(v), acc]
    };
    for i in 0..n_cars {
        let u = |x: usize| Some(x as u32);
        let lead = match topology {
            Topology::LeaderPredecessor => 0,
            Topology::Predecessor => i,
            Topology::TwoPredecessor => i.saturating_sub(1),
        };
        let [x, v, a] = vehicle(lead);
        cacc_in[i][slot::X_LEADER] = u(x);
        cacc_in[i][slot::V_LEADER] = u(v);
        cacc_in[i][slot::ACC_LEADER] = u(a);
        let [x, v, a] = vehicle(i);
        cacc_in[i][slot::X_PREC] = u(x);
        cacc_in[i][slot::V_PREC] = u(v);
        cacc_in[i][slot::ACC_PREC] = u(a);
        cacc_in[i][slot::X] = u(l.car_x(i));
        cacc_in[i][slot::V_ME] = u(l.car_v(i));
        car_accel[i] = u(l.accdes(i));
    }
}

/// The explicit `connections`, port to port, at most one per input.
fn connect(c: &Ctx, raw: &RawScenario, wires: &mut Wires) -> Result<(), ScenarioError> {
    let map = c.map;
    let engine = wires.engine;
    let Wires {
        car_accel, cacc_in, ..
    } = wires;
    let n_cars = car_accel.len();
    let names = Names {
        n: n_cars,
        attacks: Vec::new(),
        engine,
    };
    let mut explicit: HashMap<InPort, Range<usize>> = HashMap::new();
    for (ci, conn) in raw.connections.iter().flatten().enumerate() {
        let field = format!("connections[{ci}]");
        let (from, to) = names
            .connection(conn.get_ref())
            .map_err(|(m, h)| c.err(conn.span(), &field, m, h))?;
        if let Some(prev) = explicit.get(&to) {
            let at = match map.origin(Some(prev.clone())) {
                Origin::File { line, .. } => format!(" (line {line})"),
                _ => String::new(),
            };
            return Err(c.err(
                conn.span(),
                &field,
                format!(
                    "{} already has a source: an earlier connection{at} feeds it",
                    names.input_name(to)
                ),
                Some("an input takes exactly one connection; remove one of them".into()),
            ));
        }
        explicit.insert(to, conn.span());
        match to {
            InPort::CarAccel(i) => car_accel[i] = Some(from),
            InPort::Cacc(i, s) => cacc_in[i][s] = Some(from),
            InPort::Attack(_) => unreachable!("connections cannot name attack units"),
        }
    }
    Ok(())
}

/// Every car's and controller's input must have a source.
fn check_complete(c: &Ctx, raw: &RawScenario, wires: &Wires) -> Result<(), ScenarioError> {
    let Wires {
        car_accel, cacc_in, ..
    } = wires;
    let n_cars = car_accel.len();
    let mut missing = Vec::new();
    for i in 0..n_cars {
        if car_accel[i].is_none() {
            missing.push(format!("car{}.accel", i + 1));
        }
        for s in 0..8 {
            if cacc_in[i][s].is_none() {
                missing.push(format!("cacc{}.{}", i + 1, CACC_INPUTS[s]));
            }
        }
    }
    if !missing.is_empty() {
        let span = raw.wiring.as_ref().map_or(WHOLE, |w| w.span());
        let shown: Vec<_> = missing.iter().take(6).cloned().collect();
        return Err(c.err(
            span,
            "wiring",
            format!(
                "{} inputs have no source: {}{}",
                missing.len(),
                shown.join(", "),
                if missing.len() > 6 { ", ..." } else { "" }
            ),
            Some("connect them in `connections`, or use wiring = \"authors\"".into()),
        ));
    }
    Ok(())
}

/// The controllers with their gains and inputs, the cars' inputs, and each
/// attack's input as the later attacks left it.
pub(super) fn assemble(
    wires: Wires,
    laws: Vec<super::controllers::CarLaw>,
    attacks: &mut [AttackUnit],
) -> (Vec<Cacc>, Vec<u32>) {
    let Wires {
        car_accel,
        cacc_in,
        attack_in: att_input,
        ..
    } = wires;
    // Output indices computed before attacks existed stay valid: attacks come last in the layout.
    let caccs: Vec<Cacc> = cacc_in
        .into_iter()
        .zip(laws)
        .map(|(inp, l)| Cacc {
            law: l.law,
            ranges: l.ranges,
            fallback: l.fallback,
            inputs: inp.map(|s| s.expect("checked above")),
        })
        .collect();
    let car_accel: Vec<u32> = car_accel
        .into_iter()
        .map(|s| s.expect("checked above"))
        .collect();
    for (j, a) in attacks.iter_mut().enumerate() {
        a.input = att_input[j];
        a.from = att_input[j];
    }
    (caccs, car_accel)
}

/// The synchronous master's evaluation order (empty for Jacobi).
pub(super) fn master_order(
    c: &Ctx,
    raw: &RawScenario,
    master: Master,
    caccs: &[Cacc],
    attacks: &[AttackUnit],
    layout: Layout,
) -> Result<Vec<Algebraic>, ScenarioError> {
    Ok(if master == Master::Synchronous {
        sync_order(caccs, attacks, layout).map_err(|cycle| {
            let span = raw.master.as_ref().map_or(WHOLE, |m| m.span());
            c.err(
                span,
                "master",
                format!(
                    "the synchronous master cannot order an algebraic loop: {}",
                    cycle.join(" -> ")
                ),
                Some(
                    "use master = \"jacobi\" (every connection delays one step), or break the loop"
                        .into(),
                ),
            )
        })?
    } else {
        Vec::new()
    })
}

/// Names of units and ports for parsing and messages.
pub(super) struct Names {
    pub(super) n: usize,
    pub(super) attacks: Vec<String>,
    /// Vehicles have engines: `leader.u`, `carN.a`, `carN.u` exist.
    pub(super) engine: bool,
}

impl Names {
    pub(super) fn is_builtin(&self, s: &str) -> bool {
        s == "leader"
            || self.car_index(s, "car").is_some()
            || self.car_index(s, "cacc").is_some()
            || s == "gap"
            || s == "spacing"
            // `[network]`'s table and its links' names (`net.cacc2.x_prec`).
            || s == "network"
            || s == "net"
    }

    fn car_index(&self, unit: &str, prefix: &str) -> Option<usize> {
        let n: usize = unit.strip_prefix(prefix)?.parse().ok()?;
        // `car0` is no unit (cars count from 1); `then_some(n - 1)` would underflow first.
        n.checked_sub(1)
    }

    fn units_help(&self) -> String {
        let mut v = vec![
            "leader".to_string(),
            format!("car1..car{}", self.n),
            format!("cacc1..cacc{}", self.n),
        ];
        v.extend(self.attacks.iter().cloned());
        format!("the units are: {}", v.join(", "))
    }

    fn output(&self, unit: &str, port: &str) -> Result<u32, (String, Option<String>)> {
        let l = Layout {
            followers: self.n,
            attacks: self.attacks.len(),
            engine: self.engine,
            detectors: 0,
            history: 0,
        };
        let bad_port = |ports: &[&str], inputs: &[&str]| -> (String, Option<String>) {
            if inputs.contains(&port) {
                (
                    format!(
                        "`{unit}.{port}` is an input; a connection goes from an output to an input"
                    ),
                    Some(format!("the outputs of {unit} are: {}", ports.join(", "))),
                )
            } else {
                let help = did_you_mean(port, ports.iter().copied()).map_or(
                    format!("the outputs of {unit} are: {}", ports.join(", ")),
                    |c| format!("did you mean `{unit}.{c}`?"),
                );
                (format!("{unit} has no output `{port}`"), Some(help))
            }
        };
        if unit == "leader" {
            return match port {
                "x" => Ok(Layout::LEADER_X as u32),
                "v" => Ok(Layout::LEADER_V as u32),
                "a" => Ok(Layout::LEADER_A as u32),
                "u" if self.engine => Ok(l.leader_u() as u32),
                _ if self.engine => Err(bad_port(&["x", "v", "a", "u"], &[])),
                _ => Err(bad_port(&["x", "v", "a"], &[])),
            };
        }
        if let Some(i) = self.car_index(unit, "car") {
            self.check_car(unit, i)?;
            return match port {
                "x" => Ok(l.car_x(i) as u32),
                "v" => Ok(l.car_v(i) as u32),
                "a" if self.engine => Ok(l.car_a(i) as u32),
                "u" if self.engine => Ok(l.car_u(i) as u32),
                _ if self.engine => Err(bad_port(&["x", "v", "a", "u"], &["accel"])),
                _ => Err(bad_port(&["x", "v"], &["accel"])),
            };
        }
        if let Some(i) = self.car_index(unit, "cacc") {
            self.check_car(unit, i)?;
            return match port {
                "accdes" => Ok(l.accdes(i) as u32),
                _ => Err(bad_port(&["accdes"], &CACC_INPUTS)),
            };
        }
        if let Some(j) = self.attacks.iter().position(|a| a == unit) {
            return match port {
                "output" => Ok(l.attack(j) as u32),
                _ => Err(bad_port(&["output"], &["input"])),
            };
        }
        Err(self.unknown_unit(unit))
    }

    fn unknown_unit(&self, unit: &str) -> (String, Option<String>) {
        let mut cands: Vec<String> = vec!["leader".into()];
        for i in 1..=self.n.min(64) {
            cands.push(format!("car{i}"));
            cands.push(format!("cacc{i}"));
        }
        cands.extend(self.attacks.iter().cloned());
        let help = did_you_mean(unit, cands.iter().map(String::as_str))
            .map_or_else(|| self.units_help(), |c| format!("did you mean `{c}`?"));
        if unit == "car0" || unit == "cacc0" {
            return (
                format!("there is no unit `{unit}`: cars and controllers are numbered from 1"),
                Some(self.units_help()),
            );
        }
        (format!("there is no unit `{unit}`"), Some(help))
    }

    fn check_car(&self, unit: &str, i: usize) -> Result<(), (String, Option<String>)> {
        if i < self.n {
            Ok(())
        } else {
            Err((
                format!(
                    "there is no unit `{unit}`: the platoon has {} followers",
                    self.n
                ),
                Some(self.units_help()),
            ))
        }
    }

    fn input(&self, unit: &str, port: &str) -> Result<InPort, (String, Option<String>)> {
        let bad_port = |ports: &[&str], outputs: &[&str]| -> (String, Option<String>) {
            if outputs.contains(&port) {
                (format!("`{unit}.{port}` is an output; a connection goes from an output to an input"), Some(format!("the inputs of {unit} are: {}", ports.join(", "))))
            } else {
                let help = did_you_mean(port, ports.iter().copied()).map_or(
                    format!("the inputs of {unit} are: {}", ports.join(", ")),
                    |c| format!("did you mean `{unit}.{c}`?"),
                );
                (format!("{unit} has no input `{port}`"), Some(help))
            }
        };
        if unit == "leader" {
            return Err((
                "the leader has no inputs (its acceleration is its profile)".into(),
                None,
            ));
        }
        if let Some(i) = self.car_index(unit, "car") {
            self.check_car(unit, i)?;
            return match port {
                "accel" => Ok(InPort::CarAccel(i)),
                _ => Err(bad_port(&["accel"], &["x", "v"])),
            };
        }
        if let Some(i) = self.car_index(unit, "cacc") {
            self.check_car(unit, i)?;
            return match CACC_INPUTS.iter().position(|p| *p == port) {
                Some(s) => Ok(InPort::Cacc(i, s)),
                None => Err(bad_port(&CACC_INPUTS, &["accdes"])),
            };
        }
        if let Some(j) = self.attacks.iter().position(|a| a == unit) {
            return match port {
                "input" => Ok(InPort::Attack(j)),
                _ => Err(bad_port(&["input"], &["output"])),
            };
        }
        Err(self.unknown_unit(unit))
    }

    /// `"A.p -> B.q"`.
    pub(super) fn connection(&self, s: &str) -> Result<(u32, InPort), (String, Option<String>)> {
        let Some((a, b)) = s.split_once("->") else {
            return Err((
                format!("`{s}` is not a connection"),
                Some("write \"unit.port -> unit.port\", e.g. \"car1.x -> cacc2.x_prec\"".into()),
            ));
        };
        let port = |p: &str| -> Result<(String, String), (String, Option<String>)> {
            let p = p.trim();
            match p.split_once('.') {
                Some((u, q)) if !u.is_empty() && !q.is_empty() && !q.contains('.') => {
                    Ok((u.to_string(), q.to_string()))
                }
                _ => Err((
                    format!("`{p}` is not a port"),
                    Some("write unit.port, e.g. car1.x".into()),
                )),
            }
        };
        let (ua, pa) = port(a)?;
        let (ub, pb) = port(b)?;
        Ok((self.output(&ua, &pa)?, self.input(&ub, &pb)?))
    }

    pub(super) fn input_name(&self, p: InPort) -> String {
        p.name(|j| self.attacks[j].clone())
    }

    /// The output's name while attacks are still being named (an attack's
    /// output can only be wired once that attack is named).
    pub(super) fn output_name(&self, o: usize, l: Layout) -> String {
        if o >= l.attack(0) {
            return self
                .attacks
                .get(o - l.attack(0))
                .map_or("?".into(), |a| format!("{a}.output"));
        }
        l.port(o).map_or("?".into(), |p| p.name(|_| String::new()))
    }
}

/// Dependency order of the algebraic units, or the units of a loop.
fn sync_order(
    caccs: &[Cacc],
    attacks: &[AttackUnit],
    l: Layout,
) -> Result<Vec<Algebraic>, Vec<String>> {
    let n = caccs.len();
    let m = attacks.len();
    let node_of = |o: u32| -> Option<usize> {
        let o = o as usize;
        if o >= l.accdes(0) && o < l.accdes(0) + n {
            Some(o - l.accdes(0))
        } else if m > 0 && o >= l.attack(0) {
            Some(n + o - l.attack(0))
        } else {
            None
        }
    };
    let deps: Vec<Vec<usize>> = (0..n + m)
        .map(|u| {
            if u < n {
                caccs[u].inputs.iter().filter_map(|&s| node_of(s)).collect()
            } else {
                node_of(attacks[u - n].input).into_iter().collect()
            }
        })
        .collect();
    // Depth-first topological sort, deterministic in unit order.
    let mut state = vec![0u8; n + m];
    let mut order = Vec::with_capacity(n + m);
    let name = |u: usize| {
        if u < n {
            format!("cacc{}", u + 1)
        } else {
            attacks[u - n].name.clone()
        }
    };
    for start in 0..n + m {
        if state[start] != 0 {
            continue;
        }
        let mut stack = vec![(start, 0usize)];
        state[start] = 1;
        while let Some(&mut (u, ref mut next)) = stack.last_mut() {
            if *next < deps[u].len() {
                let d = deps[u][*next];
                *next += 1;
                match state[d] {
                    0 => {
                        state[d] = 1;
                        stack.push((d, 0));
                    }
                    1 => {
                        let pos = stack.iter().position(|&(x, _)| x == d).unwrap_or(0);
                        let mut cycle: Vec<String> =
                            stack[pos..].iter().map(|&(x, _)| name(x)).collect();
                        cycle.push(name(d));
                        cycle.reverse();
                        return Err(cycle);
                    }
                    _ => {}
                }
            } else {
                state[u] = 2;
                order.push(if u < n {
                    Algebraic::Cacc(u)
                } else {
                    Algebraic::Attack(u - n)
                });
                stack.pop();
            }
        }
    }
    Ok(order)
}
