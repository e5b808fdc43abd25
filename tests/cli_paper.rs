//! `platoon paper` and `platoon threshold` as users run them: the study's
//! table and paper.json, certified brackets checked against `platoon
//! simulate`, threshold maps, exit codes and input errors.

mod common;
use common::*;
use serde_json::Value;

#[test]
fn paper_study_table_json_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    // Runs from a folder with no scenario files: everything it needs is bundled.
    let o = platoon_in(dir.path(), &["paper", "--format", "json", "--out", "study"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let d = json(&o);
    let cells = d.as_array().expect("a list");
    assert_eq!(cells.len(), 12);
    let on_disk: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("study/paper.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(on_disk, d, "stdout and paper.json are the same document");
    for c in cells {
        for k in [
            "signal",
            "sign",
            "kind",
            "probe_value",
            "collision",
            "cars",
            "time_after_attack",
            "broken",
            "threshold",
        ] {
            assert!(c.get(k).is_some(), "key {k} missing in {c}");
        }
        let name = format!(
            "{}-{}-{}",
            c["signal"].as_str().unwrap(),
            c["sign"].as_str().unwrap(),
            c["kind"].as_str().unwrap()
        );
        assert!(
            dir.path()
                .join("study")
                .join(format!("{name}.svg"))
                .is_file(),
            "{name}.svg"
        );
        // Collision facts agree with the threshold: the probe collides iff it is past the bracket.
        let probe = c["probe_value"].as_f64().unwrap().abs();
        match c["threshold"].as_object() {
            Some(t) => {
                let (safe, unsafe_) = (t["safe"].as_f64().unwrap(), t["unsafe"].as_f64().unwrap());
                assert!(
                    0.0 < safe && safe < unsafe_ && unsafe_ - safe <= 1e-3 * (1.0 + 1e-9),
                    "{name}: {t:?}"
                );
                if probe >= unsafe_ {
                    assert_eq!(c["collision"], true, "{name}");
                }
                if probe <= safe {
                    assert_eq!(c["collision"], false, "{name}");
                }
            }
            None => assert_eq!(
                c["collision"], false,
                "{name}: no threshold but a collision"
            ),
        }
        if c["collision"] == true {
            let cars = c["cars"].as_array().unwrap();
            assert_eq!(
                cars[1].as_u64().unwrap(),
                cars[0].as_u64().unwrap() + 1,
                "{name}: rear follows front"
            );
            assert!(c["time_after_attack"].as_f64().unwrap() > 0.0);
        } else {
            assert!(
                c["cars"].is_null() && c["time_after_attack"].is_null(),
                "{name}"
            );
        }
    }
    let cell = |n: &str| {
        cells
            .iter()
            .find(|c| {
                format!(
                    "{}-{}-{}",
                    c["signal"].as_str().unwrap(),
                    c["sign"].as_str().unwrap(),
                    c["kind"].as_str().unwrap()
                ) == n
            })
            .unwrap()
    };
    // Regression snapshot, not independent facts: these are the tool's own
    // outputs for the authors' model (the README's table), pinned so that a
    // change is noticed and explained. The independent checks are elsewhere:
    // the Maestro CSVs (tests/cli_simulate.rs) and the analytic synchronous
    // thresholds 6 / 1.2 / 15 (the next test).
    let sp = cell("speed-plus-permanent");
    assert_eq!(sp["cars"], serde_json::json!([0, 1]));
    assert_eq!(sp["time_after_attack"].as_f64(), Some(8.2));
    let t = sp["threshold"]["safe"].as_f64().unwrap();
    assert!((t - 5.8824).abs() < 1e-3, "{t}");
    assert!(cell("position-minus-permanent")["threshold"].is_null());
    assert_eq!(
        cell("acceleration-minus-permanent")["cars"],
        serde_json::json!([2, 3])
    );

    let text = platoon_in(dir.path(), &["paper", "--out", "study2"]);
    assert_eq!(text.code, 0);
    assert!(
        text.stdout.contains("| attacked signal | sign | kind |"),
        "{}",
        text.stdout
    );
    assert!(
        text.stdout
            .contains("master jacobi, integrator euler, precision f32-cacc"),
        "says which semantics"
    );
    assert!(text.stdout.contains("horizon 100 s"), "says which horizon");
    assert_eq!(
        text.stdout.matches("\n| ").count(),
        13,
        "header and 12 rows"
    );
}

#[test]
fn synchronous_semantics_moves_the_thresholds_to_the_steady_state_values() {
    let dir = tempfile::tempdir().unwrap();
    let o = platoon_in(
        dir.path(),
        &["paper", "--semantics", "synchronous", "--format", "json"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let d = json(&o);
    let safe = |n: &str| {
        d.as_array()
            .unwrap()
            .iter()
            .find(|c| {
                format!(
                    "{}-{}-{}",
                    c["signal"].as_str().unwrap(),
                    c["sign"].as_str().unwrap(),
                    c["kind"].as_str().unwrap()
                ) == n
            })
            .unwrap()["threshold"]["safe"]
            .as_f64()
            .unwrap()
    };
    // Independent facts (derived by hand from the control law, not from the tool):
    // without co-simulation delays a permanent offset is a static shift of car1's
    // (or car2's) equilibrium gap: d = 15 m is eaten by a speed offset of
    // d a5 / a4 = 6 m/s, an acceleration offset of d a5 / a1 = 1.2 m/s^2, a position offset of d.
    assert!((safe("speed-plus-permanent") - 6.0).abs() < 2e-3);
    assert!((safe("acceleration-plus-permanent") - 1.2).abs() < 2e-3);
    assert!((safe("position-plus-permanent") - 15.0).abs() < 2e-3);
}

#[test]
fn threshold_brackets_replay_in_simulate() {
    let dir = root();
    let o = platoon_in(
        &dir,
        &[
            "threshold",
            "paper/acceleration-minus-permanent",
            "--format",
            "json",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r = json(&o);
    assert_eq!(r["outcome"], "certified");
    assert_eq!(r["direction"], "down");
    let (safe, unsafe_) = (r["safe"].as_f64().unwrap(), r["unsafe"].as_f64().unwrap());
    assert!(unsafe_ - safe <= 1e-3 && unsafe_ > safe);
    let sim = |v: f64| {
        platoon_in(
            &dir,
            &[
                "simulate",
                "paper/acceleration-minus-permanent",
                "--set",
                &format!("attack1.value={v}"),
            ],
        )
        .code
    };
    assert_eq!(sim(-unsafe_), 10, "the unsafe side collides");
    assert_eq!(sim(-safe), 0, "the safe side does not");
    assert_eq!(sim(-safe / 2.0), 0);

    let t = platoon_in(
        &dir,
        &["threshold", "paper/speed-plus-permanent", "--eps", "0.01"],
    );
    assert_eq!(t.code, 0);
    assert!(
        t.stdout.starts_with("CERTIFIED threshold of attack1"),
        "{}",
        t.stdout
    );
    assert!(t.stdout.contains("car1 hit leader"), "{}", t.stdout);

    let none = platoon_in(&dir, &["threshold", "paper/position-minus-permanent"]);
    assert_eq!(none.code, 0);
    assert!(
        none.stdout
            .starts_with("PROVED: no value of attack1 up to -100"),
        "{}",
        none.stdout
    );
    assert!(none.stdout.contains("[-100, 0]"), "{}", none.stdout);
}

#[test]
fn threshold_map_against_a_parameter() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("map.csv");
    let svg = tmp.path().join("map.svg");
    let o = platoon_in(
        &root(),
        &[
            "threshold",
            "paper/position-plus-permanent",
            "--vary",
            "gains.wn=0.2,0.3",
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(
        rows[0],
        "gains.wn,outcome,safe,unsafe,time_after_attack,front,rear"
    );
    assert_eq!(rows.len(), 3);
    assert!(rows[1].starts_with("0.2,CERTIFIED,16.20"), "{}", rows[1]);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn threshold_input_errors() {
    let dir = root();
    for (args, needle) in [
        (vec!["threshold", "paper/nominal"], "no [[attack]]"),
        (
            vec![
                "threshold",
                "paper/speed-plus-permanent",
                "--attack",
                "atack1",
            ],
            "did you mean `attack1`",
        ),
        (
            vec!["threshold", "paper/speed-plus-permanent", "--eps", "-1"],
            "--eps",
        ),
        (
            vec![
                "threshold",
                "paper/speed-plus-permanent",
                "--property",
                "gap.car9 > 0",
            ],
            "no car9",
        ),
        (
            vec![
                "threshold",
                "paper/speed-plus-permanent",
                "--vary",
                "gains.wn=1:0:0.1",
            ],
            "--vary",
        ),
        (
            vec!["threshold", "paper/speed-plus-permanent", "--csv", "x.csv"],
            "--vary",
        ),
    ] {
        let o = platoon_in(&dir, &args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains(needle), "{args:?}: {}", o.stderr);
        assert!(o.stdout.is_empty());
    }
}
