//! Regressions of the soundness defects an outside audit found: `verify` said
//! PROVED and `threshold` CERTIFIED while a point of the box collided in our
//! own simulator. Each command now refutes with a counterexample whose printed
//! replay command runs and collides.

mod common;

use common::*;

/// The paper's acceleration cell with two attacks that add 0 on inputs the law
/// never reads (three attacks in all: the layout bug's trigger).
fn three_attacks(dir: &std::path::Path) -> String {
    let base = std::fs::read_to_string(root().join("specs/paper/acceleration-plus-permanent.toml"))
        .expect("bundled scenario");
    let mut text = base.replace("value = 2.5", "value = [0, 1.2]");
    for (name, on) in [
        ("attack2", "leader.x -> cacc2.x_leader"),
        ("attack3", "leader.x -> cacc3.x_leader"),
    ] {
        text += &format!(
            "\n[[attack]]\nname = \"{name}\"\non = \"{on}\"\nkind = \"permanent\"\nattack_time = 10.0\nvalue = 0\n"
        );
    }
    let p = dir.join("three.toml");
    std::fs::write(&p, text).unwrap();
    path_arg(&p).to_string()
}

/// The replay command a refutation prints, run as a user would paste it.
fn replay_collides(o: &Out) {
    let line = o
        .stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("replay   platoon "))
        .unwrap_or_else(|| panic!("no replay line in\n{}", o.stdout));
    let args = shell_words(line);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = platoon(&args);
    assert_eq!(r.code, 10, "the replay collides:\n{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("collision  YES"), "{}", r.stdout);
}

/// Splits a printed command line (single quotes only, as the tool prints them).
fn shell_words(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in s.chars() {
        match c {
            '\'' => quoted = !quoted,
            ' ' if !quoted => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[test]
fn a_typed_start_range_covers_its_own_start() {
    for (spec, t, range) in [
        (
            "specs/paper/acceleration-plus-permanent.toml",
            "T=27.4",
            "attack1.attack_time=[18.9,19]",
        ),
        (
            "specs/paper/speed-plus-periodic.toml",
            "T=35.3",
            "attack1.attack_time=[18.9,19.5]",
        ),
    ] {
        let o = platoon(&["verify", spec, "--set", t, "--set", range]);
        assert_eq!(o.code, 10, "REFUTED, not PROVED:\n{}{}", o.stdout, o.stderr);
        assert!(o.stdout.starts_with("REFUTED"), "{}", o.stdout);
        assert!(
            o.stdout.contains("point    attack1.attack_time = 18.9"),
            "{}",
            o.stdout
        );
        assert!(
            o.stdout.contains("distinct schedules, each verified"),
            "{}",
            o.stdout
        );
        replay_collides(&o);
    }
}

#[test]
fn the_start_itself_collides() {
    // The independent fact behind the case above: start 18.9 collides by 27.4 s.
    let o = platoon(&[
        "simulate",
        "specs/paper/acceleration-plus-permanent.toml",
        "--set",
        "T=27.4",
        "--set",
        "attack1.attack_time=18.9",
    ]);
    assert_eq!(o.code, 10, "{}", o.stdout);
}

#[test]
fn three_attacks_are_refuted_in_both_domains() {
    let dir = tempfile::tempdir().unwrap();
    let s = three_attacks(dir.path());
    for domain in ["affine", "interval"] {
        let o = platoon(&["verify", &s, "--domain", domain]);
        assert_ne!(o.code, 0, "{domain}: never PROVED:\n{}", o.stdout);
        assert!(!o.stdout.contains("PROVED"), "{domain}:\n{}", o.stdout);
    }
    let o = platoon(&["verify", &s]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    replay_collides(&o);
    let sim = platoon(&["simulate", &s, "--set", "attack1.value=1.2"]);
    assert_eq!(sim.code, 10, "the audit's point collides:\n{}", sim.stdout);
}

#[test]
fn three_attacks_threshold_is_below_the_colliding_point() {
    let dir = tempfile::tempdir().unwrap();
    let s = three_attacks(dir.path());
    let o = platoon(&["threshold", &s, "--attack", "attack1", "--format", "json"]);
    let r = json(&o);
    let safe = r["safe"].as_f64().expect("a proved side");
    let unsafe_ = r["unsafe"].as_f64().expect("an unsafe side");
    assert!(safe < 1.2 && safe < unsafe_, "{r}");
    assert!(
        unsafe_ <= 1.2 + 1e-3,
        "1.2 collides, so the threshold is at most that: {r}"
    );
    // Every value up to `safe` is collision-free in simulation.
    for v in [0.0, safe / 2.0, safe] {
        let set = format!("attack1.value={v}");
        let sim = platoon(&["simulate", &s, "--set", &set]);
        assert_eq!(
            sim.code, 0,
            "value {v} <= safe {safe} collides:\n{}",
            sim.stdout
        );
    }
    let set = format!("attack1.value={unsafe_}");
    assert_eq!(platoon(&["simulate", &s, "--set", &set]).code, 10);
}

#[test]
fn threshold_stops_at_its_timeout() {
    // An each-step attacker whose periodic start ranges over 6 s: thousands of
    // distinct schedules, each an affine pass (seconds of work in all).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("slow.toml");
    std::fs::write(
        &p,
        "h = 0.1\nT = 100\n[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nkind = \"periodic\"\nperiod = 1.5\nattack_time = [10, 16]\nvalue = { each_step = [0, 5] }\n",
    )
    .unwrap();
    let o = platoon(&["threshold", path_arg(&p), "--timeout", "0.3"]);
    assert_eq!(
        o.code, 5,
        "UNKNOWN at the timeout:\n{}{}",
        o.stdout, o.stderr
    );
    assert!(
        o.stdout.contains("the timeout (0.3 s) expired"),
        "{}",
        o.stdout
    );
}
