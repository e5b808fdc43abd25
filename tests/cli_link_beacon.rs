//! Links with a beacon period and a loss through the built binary: the
//! bundled `links/beacon-car2` and `links/lossy-car2` (Plexe's CACC, car2's
//! V2V links from car1, a stale-data fallback after 0.5 s): what simulate
//! shows, verify's verdicts over every phase and every loss pattern (exit
//! 0, 10, 5), the witnesses replayed by `simulate --sequence`, the JSON
//! shape, and the located errors (exit 2).

mod common;
use common::*;
use serde_json::Value;

const BEACON: &str = "links/beacon-car2";
const LOSSY: &str = "links/lossy-car2";

fn run(args: &[&str]) -> Out {
    platoon(args)
}

#[test]
fn simulate_shows_the_held_values_between_messages() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let o = run(&[
        "simulate",
        BEACON,
        "--set",
        "acc.phase=0.2",
        "--set",
        "speed.phase=0.2",
        "--csv",
        path_arg(&csv),
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("collision  no"), "{}", o.stdout);
    let (head, rows) = read_csv(&csv);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (speed, v1) = (col("speed.output"), col("car1.v"));
    for (k, r) in rows.iter().enumerate() {
        // Messages at steps 2, 7, 12, ...: car1's speed then, held until the next.
        let sent = if k < 2 { 0 } else { k - (k - 2) % 5 };
        let want = rows[sent][v1];
        assert_eq!(r[speed].to_bits(), want.to_bits(), "step {k}");
    }
}

#[test]
fn every_phase_is_verified_and_a_slow_beacon_is_refuted() {
    let o = run(&[
        "verify",
        BEACON,
        "--set",
        "acc.phase=[0, 0.1]",
        "--set",
        "speed.phase=0.2",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with("PROVED   no-collision"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains(
            "acc.phase in [0, 0.1]: every phase on the grid in it, 2 phases, each verified"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains(
            "links: acc car1.u -> cacc2.acc_prec a message every 0.5 s at every phase in [0, 0.1] s"
        ),
        "{}",
        o.stdout
    );
    // A message every second: the data is older than the timeout between
    // messages, car2 flaps between ACC and CACC, and car3 hits it.
    let o = run(&[
        "verify",
        BEACON,
        "--set",
        "acc.beacon=1",
        "--set",
        "speed.beacon=1",
        "--set",
        "acc.phase=0",
        "--set",
        "speed.phase=[0, 0.2]",
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("car3 hit car2"), "{}", o.stdout);
    let replay = o
        .stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("replay   platoon "))
        .expect("a replay command");
    assert!(replay.contains("--set speed.phase="), "{replay}");
    let args: Vec<&str> = replay.split(' ').collect();
    let o = run(&args);
    assert_eq!(o.code, 10, "the replay collides: {}{}", o.stdout, o.stderr);
}

/// The each-step choices of a counterexample as one `--sequence` file per link.
fn sequences(dir: &std::path::Path, cex: &Value) -> Vec<String> {
    let mut args = Vec::new();
    for e in cex["each_step"].as_array().unwrap() {
        let mut v = vec![0.0; 1201];
        for p in e["values"].as_array().unwrap() {
            v[(p[0].as_f64().unwrap() / 0.1).round() as usize] = p[1].as_f64().unwrap();
        }
        let name = e["attack"].as_str().unwrap();
        let f = dir.join(format!("{name}.txt"));
        let text: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
        std::fs::write(&f, text.join("\n") + "\n").unwrap();
        args.push("--sequence".to_string());
        args.push(format!("{name}={}", f.display()));
    }
    args
}

#[test]
fn short_bursts_of_loss_are_proved_and_longer_ones_refuted_and_replayed() {
    let o = run(&["verify", LOSSY, "--format", "json"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let d = json(&o);
    assert_eq!(d["outcome"], "PROVED");
    let each: Vec<&str> = d["box"]["each_step"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["attack"].as_str().unwrap())
        .collect();
    assert_eq!(each, ["acc", "speed"]);
    assert!(
        d["semantics"].as_str().unwrap().contains(
            "lost while the network is down, at the steps it chooses (at most 0.3 s in a row)"
        ),
        "{}",
        d["semantics"]
    );
    let set = [
        "--set",
        "acc.loss.max_burst=0.6",
        "--set",
        "speed.loss.max_burst=0.6",
    ];
    let mut args = vec!["verify", LOSSY, "--format", "json"];
    args.extend(set);
    let o = run(&args);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    let d = json(&o);
    assert_eq!(d["outcome"], "REFUTED");
    let cex = &d["results"][0]["counterexample"];
    let dir = tempfile::tempdir().unwrap();
    let seq = sequences(dir.path(), cex);
    let mut args: Vec<&str> = vec!["simulate", LOSSY];
    args.extend(set);
    args.extend(seq.iter().map(String::as_str));
    let o = run(&args);
    assert_eq!(o.code, 10, "the witness collides: {}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("car3 hit car2"), "{}", o.stdout);
    // Its bursts break the scenario's own 0.3 s: refused, at the line.
    let mut args: Vec<&str> = vec!["simulate", LOSSY];
    args.extend(seq.iter().map(String::as_str));
    let o = run(&args);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stderr.contains("acc: the outage at steps")
            && o.stderr.contains("more than max_burst = 0.3 s (3 steps)"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("max_lost"), "{}", o.stderr);
}

#[test]
fn bursts_between_the_two_are_unknown_with_a_reason() {
    let o = run(&[
        "verify",
        LOSSY,
        "--set",
        "acc.loss.max_burst=0.4",
        "--set",
        "speed.loss.max_burst=0.4",
    ]);
    assert_eq!(o.code, 5, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with("UNKNOWN  no-collision: "),
        "{}",
        o.stdout
    );
}

#[test]
fn bad_beacons_phases_and_losses_are_refused_with_the_field() {
    let cases = [
        (
            BEACON,
            "acc.beacon=0.15",
            "--set acc.beacon: 0.15 s is not on the step grid",
        ),
        (
            BEACON,
            "acc.beacon=0",
            "acc.beacon: a beacon period of 0 s is shorter than one step",
        ),
        (
            BEACON,
            "acc.phase=0.5",
            "acc.phase: a phase of 0.5 s is not within the beacon period [0, 0.5) s",
        ),
        (BEACON, "acc.phase=-0.1", "acc.phase: expected a time >= 0"),
        (
            LOSSY,
            "acc.phase=0.1",
            "acc.phase: a phase places a beacon's messages",
        ),
        (
            LOSSY,
            "acc.loss.max_burst=-1",
            "acc.loss.max_burst: expected a time >= 0",
        ),
        (
            LOSSY,
            "acc.loss.min_dwell=0.5",
            "acc.loss.min_dwell: an outage lasts at least min_dwell = 0.5 s",
        ),
        (LOSSY, "acc.loss.burst=1", "unknown field `burst`"),
    ];
    for (spec, set, says) in cases {
        let o = run(&["verify", spec, "--set", set]);
        assert_eq!(o.code, 2, "{set}: {}{}", o.stdout, o.stderr);
        assert!(o.stderr.contains(says), "{set}: {}", o.stderr);
        assert!(!o.stderr.contains("panicked"), "{set}: {}", o.stderr);
    }
    // Without a sequence a loss is no one run: the hint says how to play one.
    let o = run(&["simulate", LOSSY]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("--sequence acc=FILE"), "{}", o.stderr);
}

#[test]
fn threshold_searches_the_longest_burst_of_loss() {
    let o = run(&["threshold", LOSSY, "--attack", "acc", "--max", "0.2"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "PROVED: no value of acc's longest burst of loss (s) up to 0.2 makes `no-collision` fail"
        ),
        "{}",
        o.stdout
    );
    // A beacon alone loses nothing: no burst to search.
    let o = run(&["threshold", BEACON, "--attack", "acc"]);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert!(o.stderr.contains("without a loss"), "{}", o.stderr);
}

#[test]
fn a_bad_loss_sequence_is_refused_in_the_words_of_its_loss() {
    // lossy-car2: h = 0.1, T = 120 (1201 steps), both links down at most
    // 0.3 s in a row. `acc` is down at the steps given, `speed` never.
    let dir = tempfile::tempdir().unwrap();
    let simulate = |down: &[usize], value: &str, set: &[&str]| {
        let mut acc = vec!["0"; 1201];
        for &k in down {
            acc[k] = value;
        }
        let (a, s) = (dir.path().join("acc.txt"), dir.path().join("speed.txt"));
        std::fs::write(&a, acc.join("\n")).unwrap();
        std::fs::write(&s, vec!["0"; 1201].join("\n")).unwrap();
        let (a, s) = (
            format!("acc={}", a.display()),
            format!("speed={}", s.display()),
        );
        let mut args = vec!["simulate", LOSSY, "--sequence", &a, "--sequence", &s];
        for kv in set {
            args.extend(["--set", kv]);
        }
        let o = run(&args);
        assert_eq!(o.code, 2, "{down:?} {set:?}: {}{}", o.stdout, o.stderr);
        o.stderr
    };
    let cases: [(&[usize], &str, &[&str], &str); 4] = [
        (
            &[10, 11, 12, 13, 14],
            "1",
            &[],
            "line 14 (step 13): acc: the outage at steps 10..=14 (t = 1 to 1.4 s) lasts 5 steps, more than max_burst = 0.3 s (3 steps)",
        ),
        (
            &[10, 20, 30],
            "1",
            &["acc.loss.max_lost=0.2"],
            "line 31 (step 30): acc: the network is down 3 steps (the 3rd at step 30, t = 3 s), more than max_lost = 0.2 s (2 steps)",
        ),
        (
            &[10],
            "1",
            &["acc.loss.min_dwell=0.2"],
            "line 12 (step 11): acc: the network comes back up at step 11 (t = 1.1 s) after 1 step down, fewer than min_dwell = 0.2 s (2 steps)",
        ),
        (
            &[7],
            "2",
            &[],
            "line 8 (step 7): acc: the choice at step 7 (t = 0.7 s) is 2, not a number in [0, 1] (1 loses, 0 delivers)",
        ),
    ];
    for (down, value, set, says) in cases {
        let e = simulate(down, value, set);
        assert!(e.contains(says), "{set:?}: {e}");
        assert!(!e.contains("jam"), "a loss is no jam: {e}");
        assert!(
            e.contains("max_lost"),
            "the help names the loss's keys: {e}"
        );
    }
}

#[test]
fn phases_and_starts_over_the_cap_are_named_with_their_counts() {
    // The two links' 5 phases each times two attacks' 601 starts each.
    let attack = |on: &str| {
        format!("\n[[attack]]\non = \"{on}\"\nkind = \"permanent\"\nattack_time = [0, 60]\nvalue = 5.0\n")
    };
    let text = include_str!("../specs/links/beacon-car2.toml").to_string()
        + &attack("car1.x -> cacc2.x_prec")
        + &attack("car2.x -> cacc3.x_prec");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("many.toml");
    std::fs::write(&f, text).unwrap();
    let o = run(&["verify", path_arg(&f)]);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stderr.contains("more than 100000 combinations of schedules: attack1.attack_time (601 starts) x attack2.attack_time (601 starts) x acc.phase (5 phases) x speed.phase (5 phases)\n"),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr.contains("  help: narrow the attack_time ranges (or give points); narrow the [[link]] phase ranges (or give points)"),
        "{}",
        o.stderr
    );
}

#[test]
fn the_json_box_says_a_phase_from_an_attack_time() {
    let o = run(&[
        "verify",
        BEACON,
        "--set",
        "acc.phase=[0, 0.1]",
        "--set",
        "speed.phase=0.2",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert_eq!(
        json(&o)["box"]["attack_times"],
        serde_json::json!([{"attack": "acc", "of": "phase", "lo": 0.0, "hi": 0.1, "schedules": 2}])
    );
    // An attack's start range: the same shape, `of` its key.
    let o = run(&["verify", "attacks/delay-speed", "--format", "json"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert_eq!(
        json(&o)["box"]["attack_times"],
        serde_json::json!([{"attack": "attack1", "of": "attack_time", "lo": 10.0, "hi": 12.0, "schedules": 21}])
    );
}
