//! Bounded radar noise (issues 10 and 12) through the built binary: the
//! bundled noisy scenarios' verdicts, a counterexample that names the noise
//! it used and replays, the noise in every verdict's semantics line, and the
//! errors of a bad `[radar]` table.

mod common;
use common::*;

fn run_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let o = platoon(&a);
    (o.code, json(&o))
}

#[test]
fn a_stealthy_attacker_behind_a_noisy_radar_check_is_proved_harmless() {
    let (code, j) = run_json(&["verify", "detectors/each-step-radar-noise", "--stealthy"]);
    assert_eq!(code, 0, "{j}");
    let r = &j["results"][0];
    assert_eq!(r["outcome"], "PROVED", "{r}");
    let margin = r["margin"].as_f64().unwrap();
    // Below the exact radar's 5.99 m: the attacker hides behind the noise too.
    assert!((5.79..5.8).contains(&margin), "{margin}");
    assert!(
        j["semantics"]
            .as_str()
            .unwrap()
            .contains("radar noise: |gap| <= 0.5 m"),
        "{j}"
    );
    let noise = &j["box"]["radar_noise"];
    assert_eq!(noise[0]["name"], "radar.car2.gap", "{j}");
    assert_eq!(noise[0]["bound"], 0.5, "{j}");
    assert_eq!(j["box"]["degenerate"], false);
}

#[test]
fn the_certified_tolerance_shrinks_with_the_noise() {
    let (code, j) = run_json(&[
        "threshold",
        "detectors/each-step-radar-noise",
        "--stealthy",
        "--tolerance",
        "radar",
        "--max",
        "40",
    ]);
    assert_eq!(code, 5, "{j}");
    let safe = j["safe"].as_f64().unwrap();
    // 0.5 m below the exact radar's 6.51 m: the noise bound.
    assert!((6.0..6.02).contains(&safe), "{safe}");
    // The exact radar's is larger.
    let (_, j) = run_json(&[
        "threshold",
        "detectors/each-step-radar",
        "--stealthy",
        "--tolerance",
        "radar",
        "--max",
        "40",
    ]);
    assert!(j["safe"].as_f64().unwrap() > 6.5, "{j}");
}

#[test]
fn a_refuted_run_under_noise_carries_its_noise_and_replays() {
    let dir = std::env::temp_dir().join(format!("platoon-noise-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("cex.csv");
    let (code, j) = run_json(&[
        "verify",
        "detectors/each-step-radar-noise",
        "--cex-csv",
        path_arg(&csv),
    ]);
    assert_eq!(code, 10, "{j}");
    let c = &j["results"][0]["counterexample"];
    let played = c["each_step"].as_array().unwrap();
    let noise = played
        .iter()
        .find(|p| p["attack"] == "radar.car2.gap")
        .unwrap_or_else(|| panic!("no noise sequence in {c}"));
    let values = noise["values"].as_array().unwrap();
    // Every evaluation of cacc2 (steps 1..=1000 on the Jacobi master), within the bound.
    assert_eq!(values.len(), 1000, "{noise}");
    assert!(values.iter().all(|v| v[1].as_f64().unwrap().abs() <= 0.5));
    // No `simulate` command can replay a noise sequence: none is offered.
    assert!(c["replay"].is_null(), "{c}");
    // The replayed trace violates where the counterexample says.
    let (header, rows) = read_csv(&csv);
    let gap = header.iter().position(|h| h == "gap.car2").unwrap();
    let step = c["step"].as_u64().unwrap() as usize;
    assert!(rows[step][gap] <= 0.0, "{}", rows[step][gap]);
    assert_eq!(c["involved"], "car2 hit car1");
}

#[test]
fn plexe_acc_under_radar_noise_is_proved_and_fails_with_a_large_speed_noise() {
    let (code, j) = run_json(&["verify", "plexe/acc-radar-noise"]);
    assert_eq!(code, 0, "{j}");
    let r = &j["results"][0];
    assert_eq!(r["outcome"], "PROVED", "{r}");
    let margin = r["margin"].as_f64().unwrap();
    assert!((31.2..31.3).contains(&margin), "{margin}");
    // ACC reads both channels on every car.
    let names: Vec<&str> = j["box"]["radar_noise"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "radar.car1.gap",
            "radar.car1.speed",
            "radar.car2.gap",
            "radar.car2.speed",
            "radar.car3.gap",
            "radar.car3.speed"
        ]
    );
    let (code, j) = run_json(&[
        "verify",
        "plexe/acc-radar-noise",
        "--set",
        "radar.speed_noise=4",
    ]);
    assert_eq!(code, 10, "{j}");
    let c = &j["results"][0]["counterexample"];
    assert_eq!(c["involved"], "car1 hit leader", "{c}");
    let speed = c["each_step"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["attack"] == "radar.car1.speed")
        .unwrap_or_else(|| panic!("no speed noise in {c}"));
    assert!(speed["values"]
        .as_array()
        .unwrap()
        .iter()
        .all(|v| v[1].as_f64().unwrap().abs() <= 4.0));
}

#[test]
fn simulate_plays_a_seeded_noise_and_an_exact_radar_by_default() {
    let csv = |name: &str, sets: &[&str]| {
        let dir = std::env::temp_dir().join(format!("platoon-noise-sim-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        let mut args = vec!["simulate", "plexe/acc", "--csv", path_arg(&path)];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = platoon(&args);
        assert_eq!(o.code, 0, "{}", o.stderr);
        read_csv(&path).1
    };
    let exact = csv("exact.csv", &[]);
    let zero = csv("zero.csv", &["radar.gap_noise=0"]);
    assert_eq!(exact, zero);
    let noisy = csv("noisy.csv", &["radar.gap_noise=0.2"]);
    assert_ne!(exact, noisy);
    let again = csv("again.csv", &["radar.gap_noise=0.2"]);
    assert_eq!(noisy, again, "the seeded noise is deterministic");
    let other = csv("other.csv", &["radar.gap_noise=0.2", "radar.seed=7"]);
    assert_ne!(noisy, other);
}

fn with_radar(table: &str) -> Out {
    let dir = std::env::temp_dir().join(format!("platoon-radar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root().join("specs/plexe/acc.toml")).unwrap();
    let path = dir.join(format!("r{}.toml", table.len()));
    std::fs::write(&path, format!("{base}\n[radar]\n{table}")).unwrap();
    platoon(&["simulate", path_arg(&path)])
}

#[test]
fn bad_radar_tables_are_located() {
    let o = with_radar("gap_noise = -0.2\n");
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("radar.gap_noise") && o.stderr.contains(">= 0"),
        "{}",
        o.stderr
    );
    // file:line:column of the value.
    assert!(o.stderr.contains(".toml:35:13:"), "{}", o.stderr);
    let o = with_radar("speed_noise = nan\n");
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("radar.speed_noise") && o.stderr.contains("finite"),
        "{}",
        o.stderr
    );
    let o = with_radar("gap_nosie = 0.2\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("gap_nosie"), "{}", o.stderr);
    let o = with_radar("seed = -1\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("radar.seed"), "{}", o.stderr);
    let o = platoon(&["simulate", "plexe/acc", "--set", "radar.gap_noise=-1"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("radar.gap_noise"), "{}", o.stderr);
}

#[test]
fn a_detector_named_radar_keeps_its_keys_beside_the_radar_table() {
    // `radar.response` is the detector's, `radar.gap_noise` the table's.
    let (code, j) = run_json(&[
        "verify",
        "detectors/each-step-radar",
        "--set",
        "radar.tolerance=2.5",
        "--set",
        "radar.gap_noise=0.1",
        "--stealthy",
    ]);
    assert_eq!(code, 0, "{j}");
    let sem = j["semantics"].as_str().unwrap();
    assert!(sem.contains("tolerance 2.5"), "{sem}");
    assert!(sem.contains("|gap| <= 0.1 m"), "{sem}");
}
