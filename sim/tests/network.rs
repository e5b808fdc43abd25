//! `[network]`: the defaults of every V2V message link. It is the same
//! scenario as one `[[link]]` per message connection (the controllers'
//! inputs but their own car's `x` and `v_me`), car by car in the slots'
//! order, bit for bit in the simulated trace; a connection's own
//! `[[link]]` replaces the default there; a car's own position and speed
//! are never delayed.

use platoon_model::{control::slot, InPort, Model};

const PLATOON: &str = include_str!("../../specs/links/network-latency.toml");

/// The bundled spec without its `[network]` table, `extra` in its place.
fn with(extra: &str) -> String {
    let head = PLATOON.split("[network]").next().unwrap();
    format!("{head}{extra}\n")
}

fn load(text: &str, sets: &[(&str, &str)]) -> Model {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    platoon_model::load("network.toml", text, &sets).unwrap_or_else(|e| panic!("{e}"))
}

fn values(m: &Model) -> Vec<u64> {
    let (t, _) = platoon_sim::record(m, false).expect("runs");
    t.values.iter().map(|v| v.to_bits()).collect()
}

/// The message connections of the paper's platoon (leader-predecessor
/// topology, point-mass cars), in the order `[network]` expands them.
fn message_connections() -> Vec<String> {
    let mut each = Vec::new();
    for i in 1..=3 {
        let prec = match i {
            1 => "leader".to_string(),
            i => format!("car{}", i - 1),
        };
        let prec_acc = match i {
            1 => "leader.a".to_string(),
            i => format!("cacc{}.accdes", i - 1),
        };
        for (from, input) in [
            ("leader.a".to_string(), "acc_leader"),
            (prec_acc, "acc_prec"),
            ("leader.x".to_string(), "x_leader"),
            (format!("{prec}.x"), "x_prec"),
            ("leader.v".to_string(), "v_leader"),
            (format!("{prec}.v"), "v_prec"),
        ] {
            each.push(format!("{from} -> cacc{i}.{input}"));
        }
    }
    each
}

fn links(fields: &str, skip: &str) -> String {
    message_connections()
        .iter()
        .filter(|c| c.as_str() != skip)
        .map(|c| format!("[[link]]\non = \"{c}\"\n{fields}\n"))
        .collect()
}

#[test]
fn a_network_latency_is_one_link_per_message_connection() {
    let net = load(PLATOON, &[]);
    let each = load(&with(&links("latency = 0.5", "")), &[]);
    assert_eq!(net.attacks.len(), 18);
    let names: Vec<String> = message_connections()
        .iter()
        .map(|c| format!("net.{}", c.split(" -> ").nth(1).unwrap()))
        .collect();
    let got: Vec<&str> = net.attacks.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(got, names);
    for (a, b) in net.attacks.iter().zip(&each.attacks) {
        assert_eq!(
            (a.from, a.to, a.input),
            (b.from, b.to, b.input),
            "{}",
            a.name
        );
    }
    assert_eq!(values(&net), values(&each), "bit for bit");
    // The default changed with --set, before the expansion.
    let late = load(PLATOON, &[("network.latency", "2")]);
    let each = load(&with(&links("latency = 2", "")), &[]);
    assert_eq!(values(&late), values(&each));
    assert_ne!(values(&late), values(&net));
    let line = net.semantics_line();
    assert!(
        line.contains("network: every V2V message link (18 of them, net.caccI.<input>) 0.5 s late"),
        "{line}"
    );
}

#[test]
fn a_network_beacon_with_loss_and_latency_expands_the_same() {
    let fields = "beacon = 0.5\nphase = 0.2\nlatency = 0.2";
    let net = load(&with(&format!("[network]\n{fields}")), &[]);
    let each = load(&with(&links(fields, "")), &[]);
    assert_eq!(
        net.attacks.len(),
        36,
        "a beacon unit and a latency unit each"
    );
    assert_eq!(net.attacks[1].name, "net.cacc1.acc_leader.latency");
    assert_eq!(net.attacks[0].beacon, each.attacks[0].beacon);
    assert_eq!(values(&net), values(&each), "bit for bit");
    // A loss is the network's choice (simulated with a sequence): the same units.
    let lossy = "loss = { max_burst = 0.3, max_lost = 1 }";
    let net_l = load(&with(&format!("[network]\n{lossy}")), &[]);
    let each_l = load(&with(&links(lossy, "")), &[]);
    assert_eq!(net_l.attacks.len(), 18);
    for (a, b) in net_l.attacks.iter().zip(&each_l.attacks) {
        assert_eq!(
            (a.from, a.to, a.bounds, a.beacon),
            (b.from, b.to, b.bounds, b.beacon)
        );
        assert_eq!(format!("{:?}", a.value), format!("{:?}", b.value));
    }
    let line = net.semantics_line();
    assert!(
        line.contains("a message every 0.5 s at phase 0.2 s"),
        "{line}"
    );
    assert!(line.contains(", then 0.2 s late"), "{line}");
}

#[test]
fn a_link_of_its_own_overrides_the_network_default() {
    let own = "[[link]]\nname = \"position\"\non = \"car1.x -> cacc2.x_prec\"\nlatency = 9.3\n";
    let net = load(&with(&format!("{own}[network]\nlatency = 0.5")), &[]);
    assert_eq!(net.attacks.len(), 18);
    assert_eq!(net.attacks[0].name, "position");
    assert!(net.attacks.iter().all(|a| a.name != "net.cacc2.x_prec"));
    // The loader marks what `[network]` made; the user's own link is not.
    assert!(!net.attacks[0].network);
    assert!(net.attacks[1..].iter().all(|a| a.network));
    let each = load(
        &with(&format!(
            "{own}{}",
            links("latency = 0.5", "car1.x -> cacc2.x_prec")
        )),
        &[],
    );
    assert_eq!(values(&net), values(&each), "bit for bit");
    let line = net.semantics_line();
    assert!(
        line.contains("(17 of them, net.caccI.<input>; 1 more has a [[link]] of its own)"),
        "{line}"
    );
    assert!(
        line.contains("position car1.x -> cacc2.x_prec 9.3 s late"),
        "{line}"
    );
    // Not the default: the position link 9.3 s late alone crashes car3.
    let (_, s) = platoon_sim::record(&net, false).unwrap();
    assert!(s.collision.is_some(), "car3 hits car2");
    let (_, s) = platoon_sim::record(&load(PLATOON, &[("network.latency", "9.3")]), false).unwrap();
    assert!(s.collision.is_none(), "every link 9.3 s late: no collision");
}

#[test]
fn a_cars_own_position_and_speed_are_never_delayed() {
    let m = load(PLATOON, &[("network.latency", "5")]);
    for a in &m.attacks {
        let InPort::Cacc(_, s) = a.to else {
            panic!("{} is not on a controller input", a.name)
        };
        assert!(
            s != slot::X && s != slot::V_ME,
            "{} delays an own input",
            a.name
        );
    }
    // The controllers read their own car's outputs directly.
    for (i, c) in m.caccs.iter().enumerate() {
        assert_eq!(c.inputs[slot::X] as usize, m.layout.car_x(i));
        assert_eq!(c.inputs[slot::V_ME] as usize, m.layout.car_v(i));
    }
}

#[test]
fn with_engines_and_another_topology_the_wiring_says_the_sources() {
    // Plexe's vehicles send their commanded acceleration `u`; predecessor
    // following: the `*_leader` inputs read the predecessor.
    let text = include_str!("../../specs/links/beacon-car2.toml");
    let head = text.split("[[link]]").next().unwrap();
    let text = format!("topology = \"predecessor\"\n{head}\n[network]\nlatency = 0.3\n");
    let m = load(&text, &[]);
    let on = |name: &str| {
        let a = m.attacks.iter().find(|a| a.name == name).unwrap();
        format!(
            "{} -> {}",
            m.output_name(a.from as usize),
            m.input_name(a.to)
        )
    };
    assert_eq!(on("net.cacc2.acc_prec"), "car1.u -> cacc2.acc_prec");
    assert_eq!(on("net.cacc2.acc_leader"), "car1.u -> cacc2.acc_leader");
    assert_eq!(on("net.cacc1.v_leader"), "leader.v -> cacc1.v_leader");
    let cars = m.cars.len();
    assert_eq!(m.attacks.len(), 6 * cars);
    // The same tables written out run bit for bit alike.
    let each: String = m
        .attacks
        .iter()
        .map(|a| format!("[[link]]\non = \"{}\"\nlatency = 0.3\n", on(&a.name)))
        .collect();
    let written = load(&format!("topology = \"predecessor\"\n{head}\n{each}"), &[]);
    assert_eq!(values(&m), values(&written));
}
