//! `threshold`, `paper` and property windows on bad input (issue 8, items 2,
//! 6, 7, 9, and the README's `paper --semantics` overwrite): the built binary.

mod common;
use common::*;
use std::time::{Duration, Instant};

// ---- 2. an eps the arithmetic cannot separate ------------------------------

#[test]
fn an_eps_below_what_f64_separates_is_refused_at_once() {
    let t0 = Instant::now();
    let o = platoon(&[
        "threshold",
        "paper/acceleration-plus-permanent",
        "--eps",
        "1e-15",
    ]);
    assert!(t0.elapsed() < Duration::from_secs(10), "it ran");
    assert_eq!(o.code, 2, "{}", o.stderr);
    // 64 ulps of the range's maximum, 10 m/s^2: 64 * 2.22e-16 * 10 = 1.42e-13, rounded up.
    assert!(
        o.stderr.contains("over the search range [0, 10]")
            && o.stderr.contains("the smallest accepted is 1.43e-13"),
        "{}",
        o.stderr
    );
    // Relative to the range: with --max 1 the floor is ten times lower.
    let o = platoon(&[
        "threshold",
        "paper/acceleration-plus-permanent",
        "--eps",
        "1e-15",
        "--max",
        "1",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("1.43e-14"), "{}", o.stderr);
    // The smallest accepted value is accepted, and the search ends.
    let o = platoon(&[
        "threshold",
        "paper/acceleration-plus-permanent",
        "--eps",
        "1.43e-13",
    ]);
    assert!(o.code == 0 || o.code == 5, "{}", o.stderr);
}

#[test]
fn paper_refuses_a_tiny_eps_and_prints_brackets_to_its_width() {
    let dir = tempfile::tempdir().unwrap();
    let o = platoon_in(dir.path(), &["paper", "--eps", "1e-12"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("the smallest accepted is 1.43e-12"),
        "{}",
        o.stderr
    );
    assert!(!dir.path().join("paper-results").exists());
    // Where a bracket is printed, its two ends are distinguishable.
    let o = platoon_in(dir.path(), &["paper", "--eps", "1e-9"]);
    assert!(o.code == 0 || o.code == 5, "{}", o.stderr);
    for row in o
        .stdout
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(" in ["))
    {
        let inside = &row[row.rfind('[').unwrap() + 1..row.rfind(']').unwrap()];
        let (lo, hi) = inside.split_once(", ").unwrap();
        assert_ne!(lo, hi, "{row}");
        assert!(lo.split('.').nth(1).unwrap().len() >= 10, "{row}");
    }
}

// ---- 6. what failed, never an invented collision ---------------------------

#[test]
fn a_violation_without_attack_names_the_property_atom_and_time() {
    let o = platoon(&[
        "threshold",
        "paper/acceleration-plus-permanent",
        "--property",
        "always gap.car1 > 100",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    let out = &o.stdout;
    assert!(
        out.starts_with("REFUTED without attack: `always gap.car1 > 100` fails with attack1 = 0"),
        "{out}"
    );
    // The initial gap is 40 - 25 - 4 = 11 m: 11 - 100 = -89 at t = 0.
    assert!(
        out.contains("failed:    `gap.car1 > 100` at t = 0 s: left side minus right side = -89"),
        "{out}"
    );
    assert!(!out.contains(" hit "), "no collision happened: {out}");
    assert!(!out.contains("-10 s"), "{out}");
    assert!(out.contains("10 s before the attack started"), "{out}");
}

#[test]
fn verify_and_simulate_never_print_a_negative_time_after_the_attack() {
    let o = platoon(&[
        "verify",
        "paper/acceleration-plus-permanent",
        "--property",
        "always gap.car1 > 100",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(
        o.stdout.contains("10 s before the attack started"),
        "{}",
        o.stdout
    );
    assert!(!o.stdout.contains("-10 s"), "{}", o.stdout);
    // A collision before the attack starts (car1 starts inside the leader).
    let o = platoon(&[
        "simulate",
        "paper/acceleration-plus-permanent",
        "--set",
        "car1.x0=37",
        "--set",
        "attack1.attack_time=90",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(
        o.stdout.contains("s before the attack started"),
        "{}",
        o.stdout
    );
}

#[test]
fn a_collision_counterexample_still_says_who_hit_whom() {
    let o = platoon(&["threshold", "paper/acceleration-plus-permanent"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("after the attack started, car2 hit car1"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains("failed:    `gap.car2 > 0` at t = "),
        "{}",
        o.stdout
    );
}

// ---- 7. varying the thresholded value --------------------------------------

#[test]
fn varying_the_thresholded_value_is_refused() {
    let o = platoon(&[
        "threshold",
        "paper/acceleration-plus-permanent",
        "--vary",
        "attack1.value=1,2",
    ]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr
            .contains("--vary attack1.value: that is the value whose threshold is searched"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("platoon sweep"), "{}", o.stderr);
    assert!(o.stdout.is_empty());
}

// ---- 9. a window past the horizon ------------------------------------------

#[test]
fn a_window_past_the_horizon_is_refused_with_its_column() {
    for cmd in ["simulate", "verify", "threshold"] {
        let scenario = if cmd == "threshold" {
            "paper/acceleration-plus-permanent"
        } else {
            "paper/nominal"
        };
        let o = platoon(&[cmd, scenario, "--property", "always[0,1000] gap.car1 > 0"]);
        assert_eq!(o.code, 2, "{cmd}: {}", o.stdout);
        assert!(
            o.stderr.contains(
                "column 7: the window [0, 1000] ends past the horizon T = 100 s (it would be cut there)"
            ),
            "{cmd}: {}",
            o.stderr
        );
        assert!(o.stderr.contains("e.g. [0, 100]"), "{cmd}: {}", o.stderr);
    }
    // Nested windows add up: [20, 30] inside [0, 80] reaches 110 s.
    let o = platoon(&[
        "verify",
        "paper/nominal",
        "--property",
        "always[20,80] eventually[0,30] gap.car1 > 0",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("at 110 s, past the horizon"),
        "{}",
        o.stderr
    );
    // Up to the horizon is fine, and so is a longer run.
    let o = platoon(&[
        "verify",
        "paper/nominal",
        "--property",
        "always[0,100] gap.car1 > 0",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = platoon(&[
        "simulate",
        "paper/nominal",
        "--set",
        "T=1000",
        "--property",
        "always[0,1000] gap.car1 > 0",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
}

// ---- README: paper --semantics synchronous does not overwrite the authors' study

#[test]
fn paper_keeps_one_folder_per_semantics_and_does_not_replace_another_study() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = platoon_in(d, &["paper", "--format", "json"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = platoon_in(
        d,
        &["paper", "--semantics", "synchronous", "--format", "json"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let master = |dir: &str| {
        let text = std::fs::read_to_string(d.join(dir).join("paper.json")).unwrap();
        let v = parse_json(&text);
        v[0]["semantics"].as_str().unwrap().to_string()
    };
    assert!(master("paper-results").starts_with("master jacobi"));
    assert!(master("paper-results-synchronous").starts_with("master synchronous"));
    // An explicit --out holding the other semantics' results needs --force.
    let o = platoon_in(d, &["paper", "--out", "paper-results-synchronous"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("--force"), "{}", o.stderr);
    assert!(master("paper-results-synchronous").starts_with("master synchronous"));
    let o = platoon_in(
        d,
        &["paper", "--out", "paper-results-synchronous", "--force"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(master("paper-results-synchronous").starts_with("master jacobi"));
}

#[test]
fn a_jam_has_a_certified_duration_and_a_ramp_a_certified_rate() {
    let o = platoon(&[
        "threshold",
        "paper/position-plus-permanent",
        "--set",
        "attack1.shape=\"jam\"",
        "--set",
        "attack1.value=0",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.starts_with(
            "CERTIFIED threshold of attack1's jam duration (s): between 10.800000 and 10.900000"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains("every jam duration (s) in [0, 10.8]"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("car3 hit car2"), "{}", o.stdout);
    assert!(o.stdout.contains("method:    enumeration"), "{}", o.stdout);
    // From a range of starts a window's fixed end would shorten later jams: refused.
    let o = platoon(&[
        "threshold",
        "paper/position-plus-permanent",
        "--set",
        "attack1.shape=\"jam\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.attack_time=[10, 12]",
    ]);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stderr.contains("attack1.attack_time is a range"),
        "{}",
        o.stderr
    );
    let o = platoon(&[
        "threshold",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.shape=\"ramp\"",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v = json(&o);
    let (safe, unsafe_) = (v["safe"].as_f64().unwrap(), v["unsafe"].as_f64().unwrap());
    assert!(
        (0.0741..0.0742).contains(&safe) && (0.0742..0.0743).contains(&unsafe_),
        "{v}"
    );
    assert!(
        v["semantics"]
            .as_str()
            .unwrap()
            .contains("ramp (value = rate)"),
        "{v}"
    );
    assert_eq!(v["attack"], "attack1's drift rate");
    // The text says what a ramp's value is: its drift rate.
    let o = platoon(&["threshold", "attacks/ramp-speed"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    for says in [
        "CERTIFIED threshold of attack1's drift rate: between 0.074148 and 0.074273",
        "\n  PROVED:  every drift rate in [0, 0.0741481",
        "\n  REFUTED: attack1's drift rate = 0.0742731",
        "\n  attack:    attack1's drift rate on leader.v -> cacc1.v_leader, direction up",
    ] {
        assert!(o.stdout.contains(says), "{says}: {}", o.stdout);
    }
    assert!(!o.stdout.contains("every value"), "{}", o.stdout);
}
