//! Detectors and stealthy attacks (issue 12) through the built binary: the
//! bundled `detectors/` scenarios, their alarms, `--stealthy`, fallbacks, and
//! the errors of a bad `[[detector]]` table.

mod common;
use common::*;

fn run_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let o = platoon(&a);
    (o.code, json(&o))
}

#[test]
fn the_sanity_check_catches_minus_14_m_three_steps_after_the_attack() {
    let (code, j) = run_json(&["simulate", "detectors/position-sanity"]);
    assert_eq!(code, 0);
    let alarm = &j["summary"]["alarms"][0];
    assert_eq!(alarm["detector"], "sanity");
    assert_eq!(alarm["step"], 103);
    assert_eq!(alarm["time"], 10.3);
    // Silent without the attack.
    let (_, j) = run_json(&[
        "simulate",
        "detectors/position-sanity",
        "--set",
        "attack1.value=0",
    ]);
    assert_eq!(j["summary"]["alarms"][0]["step"], serde_json::Value::Null);
}

#[test]
fn the_largest_offset_the_sanity_check_misses_is_certified() {
    let (code, j) = run_json(&[
        "threshold",
        "detectors/position-sanity",
        "--property",
        "always (alarm.sanity < 0.5)",
    ]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["outcome"], "certified");
    let (safe, unsafe_) = (j["safe"].as_f64().unwrap(), j["unsafe"].as_f64().unwrap());
    assert!((13.5266..13.5267).contains(&safe), "{safe}");
    assert!((13.5271..13.5272).contains(&unsafe_), "{unsafe_}");
    assert_eq!(j["counterexample"]["time"], 10.3);
}

#[test]
fn no_undetected_minus_offset_collides_but_an_undetected_plus_offset_does() {
    let (code, j) = run_json(&[
        "verify",
        "detectors/position-sanity",
        "--set",
        "attack1.value=[-100,0]",
        "--stealthy",
    ]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["results"][0]["property"], "no-collision (stealthy)");
    assert_eq!(j["results"][0]["outcome"], "PROVED");
    // A claimed gap only grows with a plus offset: the check never fires, +50 collides.
    let (code, j) = run_json(&[
        "verify",
        "detectors/position-sanity",
        "--set",
        "attack1.value=[0,100]",
        "--stealthy",
    ]);
    assert_eq!(code, 10, "{j}");
    let cex = &j["results"][0]["counterexample"];
    assert_eq!(cex["point"][0]["value"], 50.0, "{cex}");
    // The replay's alarm stays silent and it collides.
    let (_, s) = run_json(&[
        "simulate",
        "detectors/position-sanity",
        "--set",
        "attack1.value=50",
    ]);
    assert_eq!(s["summary"]["alarms"][0]["step"], serde_json::Value::Null);
    assert!(s["summary"]["collision"].is_object(), "{s}");
}

#[test]
fn a_slow_ramp_slips_past_the_rate_check_and_collides() {
    let (code, j) = run_json(&["threshold", "detectors/speed-ramp-rate", "--stealthy"]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["outcome"], "certified");
    assert_eq!(j["attack"], "attack1's drift rate");
    let unsafe_ = j["unsafe"].as_f64().unwrap();
    assert!((0.0742..0.0743).contains(&unsafe_), "{unsafe_}");
    let rate = format!("attack1.value={unsafe_}");
    let (code, s) = run_json(&["simulate", "detectors/speed-ramp-rate", "--set", &rate]);
    assert_eq!(code, 10);
    assert_eq!(s["summary"]["alarms"][0]["step"], serde_json::Value::Null);
    assert_eq!(s["summary"]["collision"]["step"], 999);
    // The bundled 1 m/s per s ramp is caught, late.
    let (_, s) = run_json(&["simulate", "detectors/speed-ramp-rate"]);
    assert_eq!(s["summary"]["alarms"][0]["step"], 235);
    // The rate check's tolerance: the text says what is searched.
    let o = platoon(&[
        "threshold",
        "detectors/speed-ramp-rate",
        "--stealthy",
        "--tolerance",
        "rate",
        "--max",
        "2",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("CERTIFIED threshold of rate's tolerance: between 0.212891 and 0.213867")
            && o.stdout
                .contains("\n  PROVED:  every tolerance in [0, 0.212890625] keeps"),
        "{}",
        o.stdout
    );
}

#[test]
fn falling_back_to_acc_on_the_radar_is_proved_and_monitoring_is_refuted() {
    let (code, j) = run_json(&["verify", "detectors/position-radar-fallback"]);
    assert_eq!(code, 0, "{j}");
    let r = &j["results"][0];
    assert_eq!(r["outcome"], "PROVED");
    let margin = r["margin"].as_f64().unwrap();
    assert!(margin > 3.0, "{margin}");
    assert!(j["semantics"]
        .as_str()
        .unwrap()
        .contains("radar (radar-gap on car2 tolerance 3, fallback to acc (headway 1.5 s)"));
    let (code, j) = run_json(&[
        "verify",
        "detectors/position-radar-fallback",
        "--set",
        "radar.response=monitor",
    ]);
    assert_eq!(code, 10, "{j}");
}

#[test]
fn no_stealthy_each_step_attacker_collides_though_an_unconstrained_one_does() {
    let (code, j) = run_json(&["verify", "detectors/each-step-radar", "--stealthy"]);
    assert_eq!(code, 0, "{j}");
    let r = &j["results"][0];
    assert_eq!(r["outcome"], "PROVED");
    let margin = r["margin"].as_f64().unwrap();
    // The start's 5.99 m gap (car2-car3 at 0.3 s): no silent attacker gets closer.
    assert!((5.98..=5.99).contains(&margin), "{margin}");
    let (code, j) = run_json(&["verify", "detectors/each-step-radar"]);
    assert_eq!(code, 10);
    assert!(j["results"][0]["counterexample"]["each_step"].is_array());
}

#[test]
fn stealthy_without_a_detector_is_an_input_error() {
    let o = platoon(&["verify", "paper/position-plus-permanent", "--stealthy"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("has no detector"), "{}", o.stderr);
    assert!(o.stderr.contains("[[detector]]"), "{}", o.stderr);
}

fn with_detector(table: &str) -> Out {
    let dir = std::env::temp_dir().join(format!("platoon-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base =
        std::fs::read_to_string(root().join("specs/paper/position-plus-permanent.toml")).unwrap();
    let path = dir.join(format!("d{}.toml", table.len()));
    std::fs::write(&path, format!("{base}\n[[detector]]\n{table}")).unwrap();
    platoon(&["simulate", path_arg(&path)])
}

#[test]
fn bad_detector_tables_are_located_with_a_hint() {
    let o = with_detector("on = \"car9\"\nkind = \"sanity\"\n");
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("detector[1].on") && o.stderr.contains("car9"),
        "{}",
        o.stderr
    );
    let o = with_detector("on = \"car2\"\nkind = \"rate\"\ntolerance = 1\n");
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("watches one input stream"),
        "{}",
        o.stderr
    );
    let o = with_detector("on = \"car2\"\nkind = \"radar-gap\"\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("needs its tolerance"), "{}", o.stderr);
    let o = with_detector("on = \"car2\"\nkind = \"radar-gap\"\ntolerance = -1\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains(">= 0"), "{}", o.stderr);
    let o = with_detector("on = \"cacc2.x_prec\"\nkind = \"range\"\nlo = 5\nhi = 1\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("the range is empty"), "{}", o.stderr);
    let o = with_detector("on = \"car2\"\nkind = \"sanity\"\nname = \"attack1\"\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("already taken"), "{}", o.stderr);
    let o = with_detector("on = \"car2\"\nkind = \"sanityy\"\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("detector[1].kind"), "{}", o.stderr);
    let o = with_detector("on = \"cacc2.x_prec\"\nkind = \"sanity\"\nresponse = \"fallback\"\n");
    assert_eq!(
        o.code, 10,
        "a sanity check on a stream's car is fine: {}",
        o.stderr
    );
}

#[test]
fn the_radar_checks_tolerance_is_certified_safe_up_to_4_4_m_for_stealthy_attackers() {
    let (code, j) = run_json(&[
        "threshold",
        "detectors/each-step-radar",
        "--stealthy",
        "--tolerance",
        "radar",
        "--max",
        "40",
    ]);
    // Every tolerance up to 6.51 m is PROVED; at 20 m a silent attacker collides
    // (replayed); in between no witness is found yet: UNKNOWN, exit 5.
    assert_eq!(code, 5, "{j}");
    assert_eq!(j["attack"], "radar's tolerance");
    let safe = j["safe"].as_f64().unwrap();
    assert!((6.5..6.52).contains(&safe), "{safe}");
    assert_eq!(j["unsafe"], 20.0);
    assert!(j["counterexample"].is_object());
    let o = platoon(&[
        "threshold",
        "detectors/position-sanity",
        "--tolerance",
        "sanity",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("no tolerance to search"), "{}", o.stderr);
    let o = platoon(&[
        "threshold",
        "detectors/each-step-radar",
        "--tolerance",
        "radr",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("did you mean `radar`"), "{}", o.stderr);
}

/// The band-riding stealthy attacker of `detectors/each-step-radar`: cacc2
/// reads x_prec = x1_k + w_k one step older than the radar's x1_{k+1}, so
/// the radar's residual is w_k - (x1_{k+1} - x1_k), and the offset
/// w_k = x1_{k+1} - x1_k + 3 (minus 1e-6) keeps it silent at its edge (car1
/// does not depend on the attack). tools/ellipsoid/stealthy_bound.py finds it the linear model's
/// worst case: the smallest car1-car2 gap 11.8038 m at 97.6 s, the upper end
/// of the stealthy bracket whose lower end is verify's margin 7.46 m.
#[test]
fn the_band_riding_stealthy_attacker_is_silent_and_brackets_the_margin() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = dir.path().join("nominal.csv");
    let o = platoon(&[
        "simulate",
        "detectors/each-step-radar",
        "--set",
        "attack1.value=0",
        "--csv",
        path_arg(&nominal),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (header, rows) = read_csv(&nominal);
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    let (x1, active) = (col("car1.x"), col("attack1.active"));
    let mut seq = String::new();
    for k in 0..rows.len() {
        let w = if k + 1 < rows.len() && rows[k][active] > 0.5 {
            rows[k + 1][x1] - rows[k][x1] + 3.0 - 1e-6
        } else {
            0.0
        };
        seq += &format!("{w:?}\n");
    }
    let file = dir.path().join("band.txt");
    std::fs::write(&file, &seq).unwrap();
    let sequence = format!("attack1={}", path_arg(&file));
    let run = |extra: &[&str]| {
        let mut a = vec![
            "simulate",
            "detectors/each-step-radar",
            "--sequence",
            &sequence,
            "--property",
            "always[10.1, 100] (gap.car2 > 0)",
        ];
        a.extend(extra);
        a.extend(["--format", "json"]);
        let o = platoon(&a);
        (o.code, json(&o))
    };
    let (code, j) = run(&[]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["summary"]["alarms"][0]["step"], serde_json::Value::Null);
    let gap = j["properties"][0]["robustness"].as_f64().unwrap();
    assert!((11.8035..11.8041).contains(&gap), "{gap}");
    // verify's certified lower bound of the same property is below it (sound,
    // 4.3 m conservative with the default rounding; `worst` closes the bracket).
    let (code, v) = run_json(&[
        "verify",
        "detectors/each-step-radar",
        "--stealthy",
        "--property",
        "always[10.1, 100] (gap.car2 > 0)",
    ]);
    assert_eq!(code, 0, "{v}");
    let margin = v["results"][0]["margin"].as_f64().unwrap();
    assert!(margin < gap && (7.45..7.46).contains(&margin), "{margin}");
    // 1 mm above the band at one step, the radar fires.
    let mut over: Vec<String> = seq.lines().map(String::from).collect();
    let w: f64 = over[300].parse().unwrap();
    over[300] = format!("{:?}", w + 1e-3 + 1e-6);
    std::fs::write(&file, over.join("\n") + "\n").unwrap();
    let (_, j) = run(&[]);
    assert_eq!(j["summary"]["alarms"][0]["step"], 302);
}

#[test]
fn a_sequence_replays_per_step_values_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("three.txt");
    std::fs::write(
        &file,
        "# a constant 3 m\n".to_string() + &"3\n".repeat(1001),
    )
    .unwrap();
    let seq = format!("attack1={}", path_arg(&file));
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    let o = platoon(&[
        "simulate",
        "detectors/each-step-radar",
        "--sequence",
        &seq,
        "--csv",
        path_arg(&a),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = platoon(&[
        "simulate",
        "detectors/each-step-radar",
        "--set",
        "attack1.value=3",
        "--csv",
        path_arg(&b),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap()
    );
    let refused = |arg: &str, needle: &str| {
        let o = platoon(&["simulate", "detectors/each-step-radar", "--sequence", arg]);
        assert_eq!(o.code, 2, "{arg}: {}", o.stderr);
        assert!(o.stderr.contains(needle), "{arg}: {}", o.stderr);
    };
    refused("attack1", "expected ATTACK=FILE");
    refused(&format!("atk={}", path_arg(&file)), "its attacks: attack1");
    std::fs::write(&file, "3\n".repeat(10)).unwrap();
    refused(
        &seq,
        "10 values, but the run has steps 0..1000 (1001 values)",
    );
    std::fs::write(&file, "3\n".repeat(1000) + "nan\n").unwrap();
    refused(&seq, "line 1001: `nan` is not a finite number");
    refused(
        &format!("attack1={}", path_arg(&dir.path().join("missing.txt"))),
        "missing.txt",
    );
}

#[test]
fn the_speed_cell_against_a_rate_and_a_radar_check() {
    let (code, j) = run_json(&["simulate", "detectors/speed-rate-radar"]);
    assert_eq!(code, 10, "the paper's +14 collides");
    let alarms = j["summary"]["alarms"].as_array().unwrap();
    assert!(alarms.iter().all(|a| a["step"] == 103), "{alarms:?}");
    let (code, j) = run_json(&[
        "verify",
        "detectors/speed-rate-radar",
        "--stealthy",
        "--set",
        "attack1.value=[0,14]",
        "--set",
        "attack2.value=[0,14]",
    ]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["results"][0]["outcome"], "PROVED");
    let (code, j) = run_json(&[
        "threshold",
        "detectors/speed-rate-radar",
        "--stealthy",
        "--tolerance",
        "rate",
        "--max",
        "20",
        "--set",
        "attack1.value=[0,14]",
        "--set",
        "attack2.value=0",
    ]);
    assert_eq!(code, 0, "{j}");
    let (safe, unsafe_) = (j["safe"].as_f64().unwrap(), j["unsafe"].as_f64().unwrap());
    assert!(
        (5.816..5.8167).contains(&safe) && unsafe_ - safe <= 1e-3,
        "{safe} {unsafe_}"
    );
}
