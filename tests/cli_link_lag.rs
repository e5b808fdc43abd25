//! Delays, replays and link latencies through the built binary: the bundled
//! `attacks/` and `links/` scenarios' verdicts, exit codes, collision times
//! and certified lags, and what a delayed receiver gets, row by row of the CSV.

mod common;
use common::*;

#[test]
fn a_delayed_speed_from_any_start_in_a_range_is_proved() {
    let o = platoon(&["verify", "attacks/delay-speed"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .starts_with("PROVED   no-collision: holds for every run of the box"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains(
            "delay (5 s late, the last delivered value held until the first late one arrives)"
        ),
        "{}",
        o.stdout
    );
}

#[test]
fn a_replayed_position_is_refuted_with_its_collision() {
    let o = platoon(&["verify", "attacks/replay-position"]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "REFUTED  no-collision: car3 hit car2 at t = 15.3 s (5.3 s after the attack started)"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("replay (what the link carried 10 s earlier"),
        "{}",
        o.stdout
    );
}

#[test]
fn a_delay_and_a_replay_have_certified_lags() {
    let o = platoon(&["threshold", "attacks/delay-position"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.starts_with(
            "CERTIFIED threshold of attack1's delay (s): between 8.800000 and 8.900000"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("every delay (s) in [0, 8.8] keeps `no-collision`"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains("8.9 violates it at t = 22.8 s, 12.8 s after the attack started, car3 hit car2 (replayed by the simulator)"),
        "{}",
        o.stdout
    );
    let o = platoon(&["threshold", "attacks/replay-position", "--max", "20"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.starts_with(
            "CERTIFIED threshold of attack1's replay lag (s): between 6.700000 and 6.800000"
        ),
        "{}",
        o.stdout
    );
}

#[test]
fn the_csv_shows_the_held_then_late_position_and_no_history_column() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let o = platoon(&[
        "simulate",
        "attacks/delay-position",
        "--csv",
        path_arg(&csv),
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("collision  YES at t = 22.4 s (step 224), 12.4 s after the attack started: car3 hit car2"),
        "{}",
        o.stdout
    );
    let (header, rows) = read_csv(&csv);
    assert_eq!(
        header.len(),
        18,
        "time, 13 ports, 3 gaps, 1 activity: {header:?}"
    );
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (x, out, active) = (col("car1.x"), col("attack1.output"), col("attack1.active"));
    let s = (0..rows.len()).find(|&k| rows[k][active] == 1.0).unwrap();
    assert_eq!(s, 101, "the authors' FMU starts at step 101 for 10 s");
    // Jacobi: output k + 1 from step k. Held from s to s + 89, then 90 steps late.
    for k in s..s + 90 {
        assert_eq!(rows[k + 1][out], rows[s - 1][x], "held at step {k}");
    }
    for k in s + 90..rows.len() - 1 {
        assert_eq!(rows[k + 1][out], rows[k - 90][x], "late at step {k}");
    }
}

#[test]
fn a_delay_off_the_grid_is_refused_with_the_key() {
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.delay=0.05",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr
            .contains("--set attack1.delay: a delay of 0.05 s is shorter than one step h = 0.1 s"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("delay = 0.1"), "{}", o.stderr);
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.value=3",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("so it has no value"), "{}", o.stderr);
}

#[test]
fn links_with_a_latency_verify_and_have_a_certified_latency() {
    let o = platoon(&["verify", "links/latency-car2"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with("PROVED   no-collision"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("links: position car1.x -> cacc2.x_prec 0.5 s late; speed"),
        "{}",
        o.stdout
    );
    // All three 5 s late.
    let o = platoon(&[
        "verify",
        "links/latency-car2",
        "--set",
        "position.latency=5",
        "--set",
        "speed.latency=5",
        "--set",
        "acceleration.latency=5",
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .starts_with("REFUTED  no-collision: car3 hit car2 at t = 7 s"),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "threshold",
        "links/latency-car2",
        "--attack",
        "position",
        "--max",
        "20",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.starts_with(
            "CERTIFIED threshold of position's latency (s): between 7.300000 and 7.400000"
        ),
        "{}",
        o.stdout
    );
}

#[test]
fn a_threshold_picks_the_one_attack_not_a_link() {
    let o = platoon(&["threshold", "links/latency-car2", "--max", "1"]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains("the scenario has no [[attack]]"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("name a [[link]]"), "{}", o.stderr);
    // With an attack besides the links, the attack is the default.
    let text = include_str!("../specs/links/latency-car2.toml").to_string()
        + "\n[[attack]]\non = \"leader.v -> cacc1.v_leader\"\nattack_time = 10\nvalue = 2\n";
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, text).unwrap();
    let o = platoon(&["threshold", path_arg(&f), "--max", "30"]);
    assert!(
        o.stdout
            .starts_with("CERTIFIED threshold of attack1: between 5.882378 and 5.882628"),
        "{}{}",
        o.stdout,
        o.stderr
    );
}

#[test]
fn a_jam_whose_steps_the_attacker_chooses_is_verified_over_every_choice() {
    let jam = [
        "--set",
        "attack1.shape=\"jam\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.chosen=true",
    ];
    let run = |scenario: &str| {
        let mut args = vec!["verify", scenario, "--format", "json"];
        args.extend(jam);
        let o = platoon(&args);
        (o.code, json(&o))
    };
    // car1's position for car2: the worst choice is to jam throughout (car3 hits car2 at 21.5 s).
    let (code, j) = run("paper/position-plus-permanent");
    assert_eq!(code, 10, "{j}");
    let c = &j["results"][0]["counterexample"];
    assert_eq!(c["time"], 21.5);
    assert_eq!(c["each_step"][0]["active_steps"], 900);
    assert!(j["semantics"]
        .as_str()
        .unwrap()
        .contains("at the active steps the attacker chooses"));
    // The leader's speed for car1: jammed throughout it is PROVED; over every
    // choice of steps the enclosure is too loose and no sampled choice collides.
    let (code, j) = run("paper/speed-plus-permanent");
    assert_eq!(code, 5, "{j}");
    // `chosen` belongs to jams, and a chosen jam has no duration to certify.
    let o = platoon(&[
        "verify",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.chosen=true",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("attack1.chosen"), "{}", o.stderr);
    let mut args = vec!["threshold", "paper/speed-plus-permanent"];
    args.extend(jam);
    let o = platoon(&args);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("no duration"), "{}", o.stderr);
}
