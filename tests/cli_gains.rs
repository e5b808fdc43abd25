//! Gains given as ranges (issue 10): `verify` over every gain of a range,
//! a counterexample at one gain that replays, `threshold --gain` certifying
//! how far a gain may be from its design value, and the refusals where a
//! range cannot be analysed (a simulation, C1, a fallback's gains, a
//! spacing signal that subtracts an uncertain spacing).

mod common;
use common::*;

const MARGIN: &str = "plexe/ploeg-gain-margin";

#[test]
fn every_gain_of_a_range_is_proved_collision_free() {
    let o = platoon(&[
        "verify",
        MARGIN,
        "--set",
        "car2.controller.kd=[0.3,0.7]",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let j = json(&o);
    let r = &j["results"][0];
    assert_eq!(r["outcome"], "PROVED", "{r}");
    let margin = r["margin"].as_f64().unwrap();
    // Measured 1.943 m (kd = 0.7 alone: 2.98 m).
    assert!((1.9..2.0).contains(&margin), "{margin}");
    assert!(j.to_string().contains("car2.controller.kd"), "{j}");
}

#[test]
fn plexe_caccs_weights_follow_a_range_of_its_design() {
    // C1 and wn enter the weights through products: each weight is the
    // design's operations on the range.
    for (set, lo, hi) in [
        ("car2.controller.C1=[0.3,0.7]", 4.2, 4.3),
        ("controller.wn=[0.18,0.22]", 2.25, 2.3),
    ] {
        let o = platoon(&["verify", "plexe/cacc", "--set", set, "--format", "json"]);
        assert_eq!(o.code, 0, "{set}: {}", o.stderr);
        let j = json(&o);
        let margin = j["results"][0]["margin"].as_f64().unwrap();
        assert!((lo..hi).contains(&margin), "{set}: {margin}");
    }
}

#[test]
fn rajamanis_design_in_doubles_has_ranges_and_a_certified_margin() {
    let cell = [
        "paper/acceleration-plus-permanent",
        "--set",
        "precision=\"f64\"",
        "--set",
        "attack1.value=1.0",
    ];
    fn with<'a>(cell: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [cell, extra].concat()
    }
    let o = platoon(
        &[
            &["verify"][..],
            &with(&cell, &["--set", "gains.C1=[0.45,0.55]"]),
        ]
        .concat(),
    );
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains("car2.gains.C1 in [0.45, 0.55]"),
        "{}",
        o.stdout
    );
    // wn from 0.2 down: every wn in [0.1852, 0.2] PROVED, 0.1844 collides.
    let o = platoon(
        &[
            &["threshold"][..],
            &with(
                &cell,
                &[
                    "--gain",
                    "car2.gains.wn",
                    "--max",
                    "0.1",
                    "--format",
                    "json",
                ],
            ),
        ]
        .concat(),
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let j = json(&o);
    assert_eq!(j["outcome"], "certified", "{j}");
    let (safe, unsafe_) = (j["safe"].as_f64().unwrap(), j["unsafe"].as_f64().unwrap());
    assert!((0.1850..0.1855).contains(&safe), "{safe}");
    assert!(
        (0.1840..0.1850).contains(&unsafe_) && unsafe_ < safe,
        "{unsafe_}"
    );
    // The authors' float32 law rounds the gains first: refused.
    let o = platoon(&["verify", "paper/nominal", "--set", "gains.C1=[0.45,0.55]"]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains("rounds the gains to float32"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_gain_too_low_is_refuted_at_one_gain_that_replays() {
    let o = platoon(&["verify", MARGIN, "--set", "car2.controller.kd=[0.1,0.7]"]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains("car2 hit car1 at t = 16.5 s"),
        "{}",
        o.stdout
    );
    let replay = o
        .stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("replay   platoon "))
        .expect("a replay command");
    assert!(replay.contains("--set car2.controller.kd=0.1"), "{replay}");
    let args: Vec<&str> = replay.split_whitespace().collect();
    let r = platoon(&args);
    assert_eq!(r.code, 10, "the replay collides: {}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("car2 hit car1"), "{}", r.stdout);
}

#[test]
fn the_damping_gain_has_a_certified_margin() {
    let o = platoon(&[
        "threshold",
        MARGIN,
        "--gain",
        "car2.controller.kd",
        "--max",
        "0.1",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let j = json(&o);
    assert_eq!(j["outcome"], "certified", "{j}");
    assert_eq!(j["from"], 0.7);
    assert_eq!(j["direction"], "down");
    let (safe, unsafe_) = (j["safe"].as_f64().unwrap(), j["unsafe"].as_f64().unwrap());
    // Every kd in [0.1914, 0.7] PROVED, kd = 0.1908 collides (replayed).
    assert!((0.1910..0.1915).contains(&safe), "{safe}");
    assert!(
        (0.1905..0.1910).contains(&unsafe_) && unsafe_ < safe,
        "{unsafe_}"
    );
    let replay = j["counterexample"]["replay"].as_str().unwrap();
    assert!(replay.contains("car2.controller.kd="), "{replay}");
    let text = platoon(&[
        "threshold",
        MARGIN,
        "--gain",
        "car2.controller.kd",
        "--max",
        "0.1",
    ]);
    assert!(
        text.stdout.contains("every value in [0.19140625"),
        "{}",
        text.stdout
    );
    assert!(text.stdout.contains(", 0.7] keeps"), "{}", text.stdout);
}

#[test]
fn ranges_that_cannot_be_analysed_are_refused_with_the_way_out() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["simulate", MARGIN, "--set", "car2.controller.kd=[0.1,0.7]"],
            "car2.controller.kd is uncertain ([0.1, 0.7]); a simulation needs one value",
        ),
        (
            &["verify", "plexe/cacc", "--set", "controller.xi=[1,1.2]"],
            "cacc-plexe's xi takes a number, not a range",
        ),
        (
            &["verify", "plexe/cacc-jam-fallback", "--set", "controller.fallback.lambda=[1,2]"],
            "a fallback's gains take numbers, not ranges",
        ),
        (
            &[
                "verify",
                MARGIN,
                "--set",
                "car2.controller.headway=[0.4,0.6]",
                "--property",
                "always (abs(spacing.car2) <= 5)",
            ],
            "`spacing.car2` subtracts the spacing car2 keeps, and its headway is a range [0.4, 0.6]",
        ),
        (
            &["threshold", MARGIN, "--gain", "car2.controller.C1", "--max", "1"],
            "car2's ploeg has no gain `C1` to search (its gains that may be: headway, kp, kd)",
        ),
        (
            &["threshold", MARGIN, "--gain", "car2.controller.kd"],
            "--gain car2.controller.kd needs --max",
        ),
    ];
    for (args, message) in cases {
        let o = platoon(args);
        assert_eq!(o.code, 2, "{args:?}: {}{}", o.stdout, o.stderr);
        assert!(o.stderr.contains(message), "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains("help: "), "{args:?}: {}", o.stderr);
    }
}
