//! Delays and replays on a link, value by value on a tiny run: h = 1 s, the
//! leader's speed 10 + k at step k (exact), attacked on `leader.v ->
//! cacc1.v_leader`; what `attack1.output` delivers on both masters.

use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Model, Origin, ParamId};

/// The leader accelerates at 1 m/s^2 from 10 m/s: its speed at step k is 10 + k.
fn scenario(master: &str, attack: &str) -> String {
    format!(
        "h = 1
T = 12
master = \"{master}\"
[leader]
v0 = 10
profile = {{ kind = \"sine\", amplitude = 0, frequency = 0.05, phase = 0, offset = 1 }}
[followers]
count = 1
[[attack]]
on = \"leader.v -> cacc1.v_leader\"
{attack}
"
    )
}

fn load(master: &str, attack: &str) -> Model {
    platoon_model::load("lag.toml", &scenario(master, attack), &[])
        .unwrap_or_else(|e| panic!("{e}"))
}

struct TestDrive<'m>(&'m Model);

impl Drive<f64> for TestDrive<'_> {
    fn active(&self, j: usize, k: usize) -> bool {
        self.0.attacks[j]
            .schedule
            .as_ref()
            .is_some_and(|s| s.active(k))
    }
    fn attack_value(&mut self, j: usize, _k: usize) -> f64 {
        match &self.0.attacks[j].value {
            AttackValue::Const(p) => p.lo(),
            _ => unreachable!("point scenarios only"),
        }
    }
    fn shape(&mut self, k: usize) -> f64 {
        self.0.leader.profile.shape_sim(k, self.0.h)
    }
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> f64 {
        self.0.radar.value(car, c, k)
    }
}

/// `attack1.output` at every step 0..=T, from the model's own step function.
fn delivered(m: &Model) -> Vec<f64> {
    let p = |id| m.param(id).lo();
    let inst = Instance {
        leader_x0: p(ParamId::LeaderX0),
        leader_v0: p(ParamId::LeaderV0),
        amplitude: p(ParamId::Amplitude),
        offset: p(ParamId::Offset),
        car_x0: vec![p(ParamId::CarX0(0))],
        car_v0: vec![p(ParamId::CarV0(0))],
        tolerance: vec![],
        tuned: vec![],
    };
    let mut d = TestDrive(m);
    let mut cur = step::initial(m, &inst, &mut d);
    let mut next = cur.clone();
    let out = m.layout.attack(0);
    let mut v = vec![cur[out]];
    for k in 0..m.steps {
        step::step(m, k, &cur, &mut next, &inst, &mut d);
        std::mem::swap(&mut cur, &mut next);
        assert_eq!(cur[1], 11.0 + k as f64, "the leader's speed");
        v.push(cur[out]);
    }
    v
}

const SYNC: &str = "synchronous";
const JACOBI: &str = "jacobi";

#[test]
fn a_delay_holds_then_delivers_late_synchronous() {
    let m = load(SYNC, "shape = \"delay\"\ndelay = 2\nattack_time = 3");
    // Active from step 3: steps 3 and 4 hold 12 (sent at 2), then step t gets t - 2.
    let want = [
        10., 11., 12., 12., 12., 13., 14., 15., 16., 17., 18., 19., 20.,
    ];
    assert_eq!(delivered(&m), want);
    assert_eq!(m.layout.len(), m.layout.outputs() + 2, "two history slots");
    assert!(
        m.semantics_line().contains("delay (2 s late"),
        "{}",
        m.semantics_line()
    );
}

#[test]
fn a_delay_holds_then_delivers_late_jacobi() {
    let m = load(JACOBI, "shape = \"delay\"\ndelay = 2\nattack_time = 3");
    // Jacobi: output k + 1 from step k's input. Steps 3 and 4 hold (12, the
    // output of step 2's input), step 5's output at 6 is step 3's input, 13.
    let want = [
        0., 10., 11., 12., 12., 12., 13., 14., 15., 16., 17., 18., 19.,
    ];
    assert_eq!(delivered(&m), want);
}

#[test]
fn a_delay_that_ends_delivers_fresh_values_again() {
    let m = load(
        SYNC,
        "shape = \"delay\"\ndelay = 2\nkind = \"window\"\nattack_time = 3\nend = 6",
    );
    // Late messages sent at 5 and 6 are still in flight at 7: dropped.
    let want = [
        10., 11., 12., 12., 12., 13., 14., 17., 18., 19., 20., 21., 22.,
    ];
    assert_eq!(delivered(&m), want);
}

#[test]
fn a_periodic_delay_restarts_its_hold_at_every_burst() {
    let m = load(
        SYNC,
        "shape = \"delay\"\ndelay = 1\nkind = \"periodic\"\nsemantics = \"paper-listing\"\nattack_time = 2\nperiod = 3",
    );
    // The listing's bursts are P + 1 steps: active at 2..=5 and 8..=11. Each
    // burst holds at its first step, then delivers one step late.
    let want = [
        10., 11., 11., 12., 13., 14., 16., 17., 17., 18., 19., 20., 22.,
    ];
    assert_eq!(delivered(&m), want);
}

#[test]
fn a_delay_longer_than_the_horizon_never_delivers() {
    let m = load(SYNC, "shape = \"delay\"\ndelay = 1e300\nattack_time = 3");
    let want = [
        10., 11., 12., 12., 12., 12., 12., 12., 12., 12., 12., 12., 12.,
    ];
    assert_eq!(delivered(&m), want);
    // The history is bounded by the run, not by the lag.
    assert_eq!(m.layout.history, m.steps + 1);
}

#[test]
fn a_replay_delivers_what_the_link_carried_earlier_synchronous() {
    let m = load(SYNC, "shape = \"replay\"\ndelay = 2\nattack_time = 3");
    let want = [
        10., 11., 12., 11., 12., 13., 14., 15., 16., 17., 18., 19., 20.,
    ];
    assert_eq!(delivered(&m), want);
    assert!(m
        .semantics_line()
        .contains("replay (what the link carried 2 s earlier"));
}

#[test]
fn a_replay_delivers_what_the_link_carried_earlier_jacobi() {
    let m = load(JACOBI, "shape = \"replay\"\ndelay = 2\nattack_time = 3");
    let want = [
        0., 10., 11., 12., 11., 12., 13., 14., 15., 16., 17., 18., 19.,
    ];
    assert_eq!(delivered(&m), want);
}

#[test]
fn a_replay_before_its_lag_has_passed_delivers_the_first_value() {
    let m = load(SYNC, "shape = \"replay\"\ndelay = 5\nattack_time = 3");
    // Steps 3..=5 reach before step 0: the link's first value, 10.
    let want = [
        10., 10., 10., 10., 10., 10., 11., 12., 13., 14., 15., 16., 17.,
    ];
    assert_eq!(&delivered(&m)[3..], &want[3..]);
    assert_eq!(&delivered(&m)[..3], &[10., 11., 12.]);
}

#[test]
fn a_replay_from_step_zero_on_the_jacobi_master() {
    let m = load(JACOBI, "shape = \"replay\"\ndelay = 1\nattack_time = 0");
    let want = [
        0., 10., 10., 11., 12., 13., 14., 15., 16., 17., 18., 19., 20.,
    ];
    assert_eq!(delivered(&m), want);
}

#[test]
fn two_lags_on_one_link_compose() {
    // attack2 replays attack1's delayed output: their histories are apart.
    let text = scenario(SYNC, "shape = \"delay\"\ndelay = 1\nattack_time = 3")
        + "[[attack]]\non = \"attack1.output -> cacc1.v_leader\"\nshape = \"replay\"\ndelay = 2\nattack_time = 6\n";
    let m = platoon_model::load("lag.toml", &text, &[]).unwrap();
    assert_eq!(
        m.attacks[0].history,
        m.layout.outputs()..m.layout.outputs() + 1
    );
    assert_eq!(m.attacks[1].history, m.layout.outputs() + 1..m.layout.len());
    let first = delivered(&m);
    // attack1 delivers [10, 11, 12, 12, 13, 14, 15, ...]; attack2 from step 6 what it carried 2 steps before.
    assert_eq!(
        first,
        [10., 11., 12., 12., 13., 14., 15., 16., 17., 18., 19., 20., 21.]
    );
    let p = |id| m.param(id).lo();
    let inst = Instance {
        leader_x0: p(ParamId::LeaderX0),
        leader_v0: p(ParamId::LeaderV0),
        amplitude: p(ParamId::Amplitude),
        offset: p(ParamId::Offset),
        car_x0: vec![p(ParamId::CarX0(0))],
        car_v0: vec![p(ParamId::CarV0(0))],
        tolerance: vec![],
        tuned: vec![],
    };
    let mut d = TestDrive(&m);
    let mut cur = step::initial(&m, &inst, &mut d);
    let mut next = cur.clone();
    let mut second = vec![cur[m.layout.attack(1)]];
    for k in 0..m.steps {
        step::step(&m, k, &cur, &mut next, &inst, &mut d);
        std::mem::swap(&mut cur, &mut next);
        second.push(cur[m.layout.attack(1)]);
    }
    assert_eq!(
        second,
        [10., 11., 12., 12., 13., 14., 13., 14., 15., 16., 17., 18., 19.]
    );
}

#[test]
fn set_shape_re_places_the_history() {
    let mut m = load(SYNC, "shape = \"delay\"\ndelay = 2\nattack_time = 3");
    m.set_shape(
        0,
        platoon_model::AttackShape::Delay(platoon_model::Lag::fixed(4)),
    );
    assert_eq!(m.layout.history, 4);
    assert_eq!(m.attacks[0].history, m.layout.outputs()..m.layout.len());
    let d = delivered(&m);
    assert_eq!(&d[3..9], &[12., 12., 12., 12., 13., 14.]);
    m.set_shape(0, platoon_model::AttackShape::Jam);
    assert_eq!(m.layout.len(), m.layout.outputs());
}

fn error(attack: &str) -> platoon_model::ScenarioError {
    match platoon_model::load("lag.toml", &scenario(SYNC, attack), &[]) {
        Ok(_) => panic!("loaded {attack}"),
        Err(e) => e,
    }
}

#[test]
fn bad_delays_are_refused_where_they_are_written() {
    // `[[attack]]` is line 9, `on` line 10, the fields from line 11.
    let cases = [
        (
            "shape = \"delay\"\ndelay = 0\nattack_time = 3",
            "reaches no earlier",
            12,
        ),
        (
            "shape = \"delay\"\ndelay = -2\nattack_time = 3",
            "reaches no earlier",
            12,
        ),
        (
            "shape = \"delay\"\ndelay = 1e-300\nattack_time = 3",
            "shorter than one step",
            12,
        ),
        (
            "shape = \"delay\"\ndelay = 0.5\nattack_time = 3",
            "shorter than one step",
            12,
        ),
        (
            "shape = \"replay\"\ndelay = 1.5\nattack_time = 3",
            "not on the step grid",
            12,
        ),
        (
            "shape = \"delay\"\ndelay = inf\nattack_time = 3",
            "finite",
            12,
        ),
        (
            "shape = \"delay\"\ndelay = nan\nattack_time = 3",
            "finite",
            12,
        ),
        ("delay = 2\nvalue = 1\nattack_time = 3", "how late", 11),
        (
            "shape = \"delay\"\ndelay = 2\nvalue = 1\nattack_time = 3",
            "no value",
            13,
        ),
        (
            "shape = \"replay\"\ndelay = 2\nvalue = 1\nattack_time = 3",
            "no value",
            13,
        ),
    ];
    for (attack, says, line) in cases {
        let e = error(attack);
        assert!(e.message.contains(says), "{attack}: {e}");
        assert!(
            matches!(e.origin, Origin::File { line: l, .. } if l == line),
            "{attack}: {e}"
        );
        assert!(
            e.help.is_some() || says == "finite",
            "{attack}: a hint: {e}"
        );
    }
    let e = error("shape = \"delay\"\nattack_time = 3");
    assert!(e.message.contains("needs `delay`"), "{e}");
    assert!(
        e.help.as_deref().unwrap_or("").contains("delay = 10"),
        "{e}"
    );
}

#[test]
fn too_much_history_is_refused() {
    let text = scenario(SYNC, "shape = \"delay\"\ndelay = 2\nattack_time = 3")
        .replace("h = 1\nT = 12", "h = 0.001\nT = 200");
    let long = |d: &str| text.replace("delay = 2", &format!("delay = {d}"));
    assert!(platoon_model::load("lag.toml", &long("100"), &[]).is_ok());
    let e = platoon_model::load("lag.toml", &long("100.001"), &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("attack1.delay"), "{e}");
    assert!(e.message.contains("at most 100000"), "{e}");
}

/// The tiny run with `links` (`[[link]]` tables) after its one attack.
fn with_links(master: &str, attack: &str, links: &str) -> Model {
    let text = scenario(master, attack) + links;
    platoon_model::load("lag.toml", &text, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// What unit `j` delivers at every step.
fn delivered_by(m: &Model, j: usize) -> Vec<f64> {
    let p = |id| m.param(id).lo();
    let inst = Instance {
        leader_x0: p(ParamId::LeaderX0),
        leader_v0: p(ParamId::LeaderV0),
        amplitude: p(ParamId::Amplitude),
        offset: p(ParamId::Offset),
        car_x0: vec![p(ParamId::CarX0(0))],
        car_v0: vec![p(ParamId::CarV0(0))],
        tolerance: vec![],
        tuned: vec![],
    };
    let mut d = TestDrive(m);
    let mut cur = step::initial(m, &inst, &mut d);
    let mut next = cur.clone();
    let mut v = vec![cur[m.layout.attack(j)]];
    for k in 0..m.steps {
        step::step(m, k, &cur, &mut next, &inst, &mut d);
        std::mem::swap(&mut cur, &mut next);
        v.push(cur[m.layout.attack(j)]);
    }
    v
}

const NO_ATTACK: &str = "kind = \"none\"";

#[test]
fn a_link_latency_delivers_every_message_late_from_the_start() {
    let link = "[[link]]\non = \"leader.v -> cacc1.v_leader\"\nlatency = 2\n";
    let m = with_links(SYNC, NO_ATTACK, link);
    assert_eq!(m.attacks[1].name, "link1");
    let want = [
        10., 10., 10., 11., 12., 13., 14., 15., 16., 17., 18., 19., 20.,
    ];
    assert_eq!(delivered_by(&m, 1), want);
    // Jacobi: the inactive attack unit before the link delays one step (its
    // output at step 0 is 0, the link's first value).
    let m = with_links(JACOBI, NO_ATTACK, link);
    let want = [0., 0., 0., 0., 10., 11., 12., 13., 14., 15., 16., 17., 18.];
    assert_eq!(delivered_by(&m, 1), want);
    let line = m.semantics_line();
    // It sits after the attack unit on the connection: its input is that unit's output.
    assert!(
        line.contains("links: link1 attack1.output -> cacc1.v_leader 2 s late"),
        "{line}"
    );
    assert!(!line.contains("attacks: link1"), "{line}");
}

#[test]
fn a_link_sits_after_the_attacks_on_its_connection() {
    // The attacker adds 100 at steps 3 and 4; the network delivers that one step late.
    let attack =
        "value = 100\nkind = \"window\"\nsemantics = \"paper-listing\"\nattack_time = 3\nend = 4";
    let link = "[[link]]\nname = \"radio\"\non = \"leader.v -> cacc1.v_leader\"\nlatency = 1\n";
    let m = with_links(SYNC, attack, link);
    assert_eq!(
        m.attacks[1].input as usize,
        m.layout.attack(0),
        "fed by the attack"
    );
    assert_eq!(
        m.caccs[0].inputs[5] as usize,
        m.layout.attack(1),
        "feeds the receiver"
    );
    let want = [
        10., 10., 11., 12., 113., 114., 15., 16., 17., 18., 19., 20., 21.,
    ];
    assert_eq!(delivered_by(&m, 1), want);
    assert_eq!(m.first_attack_time(), Some(3.0), "a link is not an attack");
}

#[test]
fn bad_links_are_refused_where_they_are_written() {
    let load =
        |link: &str| platoon_model::load("lag.toml", &(scenario(SYNC, NO_ATTACK) + link), &[]);
    // `[[link]]` is line 12, its fields from line 13.
    let e = load("[[link]]\non = \"leader.v -> cacc1.v_leader\"\n").unwrap_err();
    assert!(e.message.contains("a link needs `latency`"), "{e}");
    assert!(
        e.help.as_deref().unwrap_or("").contains("latency = 10"),
        "{e}"
    );
    let e = load("[[link]]\non = \"leader.v -> cacc1.v_leader\"\nlatency = 0\n").unwrap_err();
    assert!(
        e.message
            .contains("a latency of 0 s reaches no earlier message"),
        "{e}"
    );
    assert!(matches!(e.origin, Origin::File { line: 14, .. }), "{e}");
    let e = load("[[link]]\non = \"leader.x -> cacc1.v_leader\"\nlatency = 1\n").unwrap_err();
    assert!(e.message.contains("there is no connection"), "{e}");
    assert_eq!(e.field.as_deref(), Some("link1.on"), "{e}");
    let e = load("[[link]]\non = \"leader.v -> cacc1.v_leader\"\ndelay = 1\n").unwrap_err();
    assert!(e.message.contains("delay"), "{e}");
    let sets = [("link1.latency".to_string(), "3".to_string())];
    let text =
        scenario(SYNC, NO_ATTACK) + "[[link]]\non = \"leader.v -> cacc1.v_leader\"\nlatency = 1\n";
    let m = platoon_model::load("lag.toml", &text, &sets).unwrap();
    assert_eq!(
        m.attacks[1].shape.lag().map(|l| l.steps),
        Some(3),
        "--set link1.latency"
    );
}
