//! A link's beacon period and loss, value by value on a tiny run: h = 1 s,
//! the leader's speed 10 + k at step k (exact), on `leader.v ->
//! cacc1.v_leader`; what the link delivers on both masters, and the age a
//! stale-data fallback reads from it (compared, bit for bit, with the
//! jams that withhold the same steps).

use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Model, Origin, ParamId};
use std::sync::Arc;

/// The leader accelerates at 1 m/s^2 from 10 m/s: its speed at step k is
/// 10 + k. `extra`: the link or attack tables (and a controller).
fn scenario(master: &str, extra: &str) -> String {
    format!(
        "h = 1
T = 12
master = \"{master}\"
[leader]
v0 = 10
profile = {{ kind = \"sine\", amplitude = 0, frequency = 0.05, phase = 0, offset = 1 }}
[followers]
count = 1
{extra}
"
    )
}

fn load(master: &str, extra: &str) -> Model {
    platoon_model::load("beacon.toml", &scenario(master, extra), &[])
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A link on the leader's speed for cacc1 with `fields`.
fn link(fields: &str) -> String {
    format!("[[link]]\non = \"leader.v -> cacc1.v_leader\"\n{fields}\n")
}

/// Lost (1) at these steps of 0..=12, delivered (0) elsewhere.
fn lost_at(steps: &[usize]) -> Vec<f64> {
    (0..=12)
        .map(|k| f64::from(u8::from(steps.contains(&k))))
        .collect()
}

/// `m` with unit `j`'s each-step choices replaced by `seq`.
fn playing(mut m: Model, j: usize, seq: Vec<f64>) -> Model {
    m.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
    m
}

struct TestDrive<'m>(&'m Model);

impl Drive<f64> for TestDrive<'_> {
    fn active(&self, j: usize, k: usize) -> bool {
        self.0.attacks[j]
            .schedule
            .as_ref()
            .is_some_and(|s| s.active(k))
    }
    fn attack_value(&mut self, j: usize, k: usize) -> f64 {
        match &self.0.attacks[j].value {
            AttackValue::Const(p) => p.lo(),
            AttackValue::Sequence(v) => v[k],
            AttackValue::EachStep(..) => unreachable!("a sequence is played"),
        }
    }
    fn shape(&mut self, k: usize) -> f64 {
        self.0.leader.profile.shape_sim(k, self.0.h)
    }
    fn radar_noise(&mut self, car: usize, c: platoon_model::Channel, k: usize) -> f64 {
        self.0.radar.value(car, c, k)
    }
}

/// Every output at every step 0..=T, from the model's own step function.
fn run(m: &Model) -> Vec<Vec<f64>> {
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
    let mut rows = vec![cur.clone()];
    for k in 0..m.steps {
        step::step(m, k, &cur, &mut next, &inst, &mut d);
        std::mem::swap(&mut cur, &mut next);
        rows.push(cur.clone());
    }
    rows
}

/// What unit `j` delivers at every step.
fn delivered(m: &Model, j: usize) -> Vec<f64> {
    let o = m.layout.attack(j);
    run(m).iter().map(|r| r[o]).collect()
}

const SYNC: &str = "synchronous";
const JACOBI: &str = "jacobi";

#[test]
fn a_beacon_delivers_at_its_phase_and_holds_in_between_synchronous() {
    let m = load(SYNC, &link("beacon = 3\nphase = 1"));
    // Messages at 1, 4, 7, 10; before the first the link's first value.
    let want = [
        10., 11., 11., 11., 14., 14., 14., 17., 17., 17., 20., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
    assert!(m.attacks[0].is_link() && m.attacks_proper().is_empty());
    let line = m.semantics_line();
    assert!(
        line.contains("links: link1 leader.v -> cacc1.v_leader a message every 3 s at phase 1 s"),
        "{line}"
    );
}

#[test]
fn a_beacon_delivers_at_its_phase_and_holds_in_between_jacobi() {
    let m = load(JACOBI, &link("beacon = 3\nphase = 1"));
    // Jacobi: output k + 1 from step k's input; before the first message
    // the unit's initial output, 0.
    let want = [
        0., 0., 11., 11., 11., 14., 14., 14., 17., 17., 17., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
}

#[test]
fn a_beacon_of_one_step_is_no_beacon() {
    let m = load(SYNC, &link("beacon = 1"));
    let want: Vec<f64> = (0..=12).map(|k| 10.0 + k as f64).collect();
    assert_eq!(delivered(&m, 0), want);
}

#[test]
fn a_lost_message_is_not_delivered_and_the_last_one_is_held() {
    let lossy = link("beacon = 3\nphase = 1\nloss = { max_burst = 2 }");
    // The network is down at 4 and 5: the message of 4 is lost (5 sends none).
    let m = playing(load(SYNC, &lossy), 0, lost_at(&[4, 5]));
    let want = [
        10., 11., 11., 11., 11., 11., 11., 17., 17., 17., 20., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
    let m = playing(load(JACOBI, &lossy), 0, lost_at(&[4, 5]));
    let want = [
        0., 0., 11., 11., 11., 11., 11., 11., 17., 17., 17., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
    // Down only between messages: nothing lost.
    let m = playing(load(SYNC, &lossy), 0, lost_at(&[2, 3, 8]));
    let want = [
        10., 11., 11., 11., 14., 14., 14., 17., 17., 17., 20., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
    let line = m.semantics_line();
    assert!(
        line.contains(
            "lost while the network is down, at the steps it chooses (at most 2 s in a row)"
        ),
        "{line}"
    );
}

#[test]
fn a_beacon_then_its_latency() {
    let m = load(SYNC, &link("beacon = 3\nphase = 1\nlatency = 2"));
    assert_eq!(m.attacks[1].name, "link1.latency");
    let beacon = [
        10., 11., 11., 11., 14., 14., 14., 17., 17., 17., 20., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), beacon);
    // What was sent by k - 2 (the link's first value before step 2).
    let late = [
        10., 10., 10., 11., 11., 11., 14., 14., 14., 17., 17., 17., 20.,
    ];
    assert_eq!(delivered(&m, 1), late);
}

#[test]
fn a_beacon_after_an_attack_holds_the_attacker_s_message() {
    let extra = "[[attack]]\non = \"leader.v -> cacc1.v_leader\"\nattack_time = 5\nvalue = 100\n"
        .to_string()
        + &link("beacon = 2");
    let m = load(SYNC, &extra);
    let want = [
        10., 10., 12., 12., 14., 14., 116., 116., 118., 118., 120., 120., 122.,
    ];
    assert_eq!(delivered(&m, 1), want);
}

/// Plexe's CACC on car1 with a stale-data fallback of `stale` s, and `extra`.
fn with_fallback(stale: u32, extra: &str) -> String {
    format!("[controller]\nkind = \"cacc-plexe\"\nfallback = {{ stale = {stale} }}\n{extra}")
}

fn plexe(master: &str, extra: &str) -> Model {
    load(master, &format!("[engine]\ntau = 0.5\n{extra}"))
}

/// The stale trigger reads a loss's choices as a jam's run: a loss at the
/// steps 3..=6 runs bit for bit like a jam active on them, on both masters.
#[test]
fn a_stale_fallback_sees_losses_as_it_sees_jams() {
    for master in [SYNC, JACOBI] {
        for stale in [1, 2, 4] {
            let jam = with_fallback(
                stale,
                "[[attack]]\non = \"leader.v -> cacc1.v_leader\"\nshape = \"jam\"\nkind = \"window\"\nattack_time = 3\nend = 6\n",
            );
            let loss = with_fallback(stale, &link("loss = {}"));
            let jammed = run(&plexe(master, &jam));
            let lost = run(&playing(plexe(master, &loss), 0, lost_at(&[3, 4, 5, 6])));
            assert_eq!(jammed, lost, "{master}, stale = {stale}");
            // And the fallback acts: without it the run differs.
            let bare = link("loss = {}");
            let unfallen = run(&playing(
                plexe(
                    master,
                    &format!("[controller]\nkind = \"cacc-plexe\"\n{bare}"),
                ),
                0,
                lost_at(&[3, 4, 5, 6]),
            ));
            // A run of 4 steps is stale for a timeout of fewer.
            assert_eq!(
                unfallen == lost,
                stale >= 4,
                "{master}, stale = {stale}: the fallback acts"
            );
        }
    }
}

/// A beacon's gaps are the stale trigger's like losses: a beacon of 3
/// steps runs bit for bit like a loss at every step it sends nothing.
#[test]
fn a_stale_fallback_sees_beacon_gaps_as_losses() {
    for master in [SYNC, JACOBI] {
        for stale in [1, 2] {
            let beacon = run(&plexe(
                master,
                &with_fallback(stale, &link("beacon = 3\nphase = 2")),
            ));
            let silent: Vec<usize> = (0..=12).filter(|k| k % 3 != 2).collect();
            let loss = with_fallback(stale, &link("loss = {}"));
            let lost = run(&playing(plexe(master, &loss), 0, lost_at(&silent)));
            assert_eq!(beacon, lost, "{master}, stale = {stale}");
            let bare = format!(
                "[controller]\nkind = \"cacc-plexe\"\n{}",
                link("beacon = 3\nphase = 2")
            );
            // Gaps of 2 steps are stale for a timeout of 1 step only.
            let acts = run(&plexe(master, &bare)) != beacon;
            assert_eq!(
                acts,
                stale == 1,
                "{master}, stale = {stale}: the fallback acts"
            );
        }
    }
}

#[test]
fn a_phase_range_is_every_phase() {
    let m = load(SYNC, &link("beacon = 4\nphase = [1, 3]"));
    assert_eq!(m.attacks[0].phase_choices(m.h), Some(vec![1.0, 2.0, 3.0]));
    assert!(m.attacks[0].schedule.is_none());
    assert_eq!(m.param_name(ParamId::AttackTime(0)), "link1.phase");
    assert!(m.semantics_line().contains("every phase in [1, 3] s"));
    let mut m = m;
    m.set_param(ParamId::AttackTime(0), platoon_model::Param::Point(2.0));
    let want = [
        10., 10., 12., 12., 12., 12., 16., 16., 16., 16., 20., 20., 20.,
    ];
    assert_eq!(delivered(&m, 0), want);
}

#[test]
fn the_held_window_counts_beacon_gaps() {
    let w = |fields: &str| load(SYNC, &link(fields)).attacks[0].held_window();
    assert_eq!(w("loss = { max_burst = 2 }"), Some(2));
    assert_eq!(w("beacon = 3\nloss = { max_burst = 2 }"), None);
    assert_eq!(
        w("beacon = 3\nloss = { max_burst = 2, min_dwell = 2 }"),
        None
    );
    assert_eq!(
        w("beacon = 3\nloss = { max_burst = 4, min_dwell = 3 }"),
        Some(8)
    );
    assert_eq!(w("beacon = 3\nloss = { max_lost = 2 }"), Some(8));
    assert_eq!(
        w("beacon = 3\nloss = { max_lost = 1, max_burst = 4, min_dwell = 3 }"),
        Some(5)
    );
    assert_eq!(w("beacon = 3\nloss = { max_burst = 0 }"), Some(2));
    assert_eq!(w("loss = { max_burst = 0 }"), Some(0));
}

fn error(fields: &str) -> platoon_model::ScenarioError {
    match platoon_model::load("beacon.toml", &scenario(SYNC, &link(fields)), &[]) {
        Ok(_) => panic!("loaded {fields}"),
        Err(e) => e,
    }
}

#[test]
fn bad_beacons_phases_and_losses_are_located() {
    // `[[link]]` is line 9, `on` line 10, the fields from line 11.
    let cases = [
        ("beacon = 0", "link1.beacon", "shorter than one step", 11),
        ("beacon = -2", "link1.beacon", "shorter than one step", 11),
        ("beacon = 1.5", "link1.beacon", "not on the step grid", 11),
        ("beacon = nan", "link1.beacon", "finite", 11),
        (
            "beacon = 3\nphase = 3",
            "link1.phase",
            "not within the beacon period [0, 3) s",
            12,
        ),
        (
            "beacon = 3\nphase = [1, 4]",
            "link1.phase",
            "not within",
            12,
        ),
        (
            "beacon = 3\nphase = -1",
            "link1.phase",
            "expected a time >= 0",
            12,
        ),
        (
            "beacon = 3\nphase = 0.5",
            "link1.phase",
            "not on the step grid",
            12,
        ),
        ("phase = 1", "link1.phase", "has no beacon", 11),
        (
            "loss = { max_burst = -1 }",
            "link1.loss.max_burst",
            ">= 0",
            11,
        ),
        (
            "loss = { max_lost = 0.5 }",
            "link1.loss.max_lost",
            "not on the step grid",
            11,
        ),
        (
            "loss = { max_burst = 2, min_dwell = 3 }",
            "link1.loss.min_dwell",
            "none fits",
            11,
        ),
        ("loss = { burst = 2 }", "", "unknown field", 11),
        ("", "link1", "needs `latency`, `beacon` or `loss`", 9),
    ];
    for (fields, field, says, line) in cases {
        let e = error(fields);
        assert!(e.message.contains(says), "{fields}: {e}");
        if !field.is_empty() {
            assert_eq!(e.field.as_deref(), Some(field), "{fields}: {e}");
        }
        assert!(
            matches!(e.origin, Origin::File { line: l, .. } if l == line),
            "{fields}: {e}"
        );
    }
}

#[test]
fn set_keys_reach_the_link() {
    let text = scenario(SYNC, &link("beacon = 3"));
    let set = |kv: &[(&str, &str)]| {
        let o: Vec<(String, String)> = kv
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        platoon_model::load("beacon.toml", &text, &o)
    };
    let m = set(&[("link1.phase", "2"), ("link1.loss.max_burst", "2")]).unwrap();
    assert_eq!(m.attacks[0].beacon.map(|b| b.phase), Some(2));
    assert_eq!(m.attacks[0].bounds.max_burst, Some(2));
    let e = set(&[("link1.phase", "5")]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("link1.phase"), "{e}");
    assert!(matches!(e.origin, Origin::Set { .. }), "{e:?}");
}
