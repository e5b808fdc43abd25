//! The bundled `attacks/` scenarios of jams and drifts through the built
//! binary: what `simulate`, `verify` and `threshold` answer on each, and what
//! `simulate` says of an attacker whose choices it is not given.

mod common;
use common::*;

#[test]
fn a_jam_of_car1s_position_for_car2_collides_and_its_duration_is_certified() {
    let o = platoon(&["simulate", "attacks/jam-position"]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(
        o.stdout.contains("collision  YES at t = 21.5 s (step 215), 11.5 s after the attack started: car3 hit car2"),
        "{}",
        o.stdout
    );
    // Every start in [10, 12]: still refuted, the replay names its start.
    let o = platoon(&[
        "verify",
        "attacks/jam-position",
        "--set",
        "attack1.attack_time=[10,12]",
    ]);
    assert_eq!(o.code, 10, "{}", o.stdout);
    assert!(
        o.stdout.contains("with attack1.attack_time = 10"),
        "{}",
        o.stdout
    );
    let o = platoon(&["threshold", "attacks/jam-position", "--format", "json"]);
    assert_eq!(o.code, 0, "{}", o.stdout);
    let j = json(&o);
    assert_eq!(j["outcome"], "certified");
    assert_eq!(
        (j["safe"].as_f64(), j["unsafe"].as_f64()),
        (Some(10.8), Some(10.9))
    );
}

#[test]
fn a_drift_of_the_leaders_speed_collides_and_its_rate_is_certified() {
    let o = platoon(&["verify", "attacks/ramp-speed"]);
    assert_eq!(o.code, 10, "{}", o.stdout);
    assert!(
        o.stdout
            .starts_with("REFUTED  no-collision: car1 hit leader at t = 79.2 s"),
        "{}",
        o.stdout
    );
    let o = platoon(&["threshold", "attacks/ramp-speed", "--format", "json"]);
    assert_eq!(o.code, 0, "{}", o.stdout);
    let j = json(&o);
    let (safe, unsafe_) = (j["safe"].as_f64().unwrap(), j["unsafe"].as_f64().unwrap());
    assert!(
        safe > 0.0741 && safe < unsafe_ && unsafe_ < 0.0743,
        "[{safe}, {unsafe_}]"
    );
    assert!(unsafe_ - safe <= 1e-3);
}

#[test]
fn a_chosen_jam_in_short_bursts_is_proved_and_unbounded_refuted() {
    let o = platoon(&["verify", "attacks/chosen-jam-position"]);
    assert_eq!(o.code, 0, "{}", o.stdout);
    assert!(
        o.stdout.starts_with(
            "PROVED   no-collision: holds for every run of the box, certified margin 0.092197"
        ),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "verify",
        "attacks/chosen-jam-position",
        "--set",
        "attack1.max_burst=100",
    ]);
    assert_eq!(o.code, 10, "{}", o.stdout);
}

#[test]
fn simulating_a_chosen_attack_asks_for_its_choices() {
    let o = platoon(&["simulate", "attacks/chosen-jam-position"]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains(
            "attack1 jams at the active steps its attacker chooses; a simulation needs one choice per step"
        ),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr
            .contains("--sequence attack1=FILE (1 jams, 0 delivers"),
        "{}",
        o.stderr
    );
    // Jamming throughout breaks the 0.6 s bound: refused, the step named.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("jam.txt");
    std::fs::write(&f, "1\n".repeat(1001)).unwrap();
    let seq = format!("attack1={}", f.display());
    let o = platoon(&[
        "simulate",
        "attacks/chosen-jam-position",
        "--sequence",
        &seq,
    ]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr
            .contains("lasts 900 steps, more than max_burst = 0.6 s (6 steps)"),
        "{}",
        o.stderr
    );
    // A lossy link's losses are the network's choices.
    let o = platoon(&["simulate", "links/lossy-car2"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("link acc loses the messages the network chooses")
            && o.stderr
                .contains("--sequence acc=FILE (the network's choices: 1 loses, 0 delivers"),
        "{}",
        o.stderr
    );
    // An each-step value and a chosen lag say what they choose.
    let o = platoon(&[
        "simulate",
        "paper/position-plus-permanent",
        "--set",
        "attack1.value={ each_step = [0, 3] }",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("attack1.value is chosen afresh at every active step in [0, 3]"),
        "{}",
        o.stderr
    );
    let o = platoon(&[
        "simulate",
        "paper/position-plus-permanent",
        "--set",
        "attack1.shape=\"delay\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.lag=[0.1, 0.5]",
        "--set",
        "attack1.chosen=true",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("attack1.lag is chosen afresh at every active step in [0.1, 0.5] s"),
        "{}",
        o.stderr
    );
}
