//! `platoon simulate` and `platoon sweep` as users run them: the built binary,
//! its exit codes, stdout, and the files it writes.

mod common;
use common::*;
use serde_json::Value;

/// Maestro column -> ours, for the x, speed and accdes columns compared.
fn ours(col: &str) -> Option<String> {
    platoon_sim::maestro::our_column(col)
        .filter(|c| c.ends_with(".x") || c.ends_with(".v") || c.ends_with(".accdes"))
}

/// The CSV written by `simulate --csv` reproduces the authors' Maestro trace.
fn conformance(name: &str, tol: f64) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let spec = format!("specs/conformance/{name}.toml");
    let out = platoon(&["simulate", &spec, "--csv", path_arg(&csv)]);
    assert!(out.code == 0 || out.code == 10, "{name}: {}", out.stderr);
    let (header, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 1001, "{name}");
    let maestro = std::fs::read_to_string(
        root()
            .join("tests/data/pisa-maestro")
            .join(name)
            .join("outputs.csv"),
    )
    .unwrap();
    let mut lines = maestro.lines();
    let theirs: Vec<&str> = lines.next().unwrap().split(',').collect();
    let map: Vec<(usize, usize, String)> = theirs
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let o = ours(c)?;
            let j = header
                .iter()
                .position(|h| *h == o)
                .unwrap_or_else(|| panic!("{name}: no column {o} in our CSV"));
            Some((i, j, o))
        })
        .collect();
    // x and v of the leader and 3 cars, accdes of 3 controllers.
    assert_eq!(map.len(), 11, "{name}: {map:?}");
    let mut n = 0;
    for (r, line) in lines.enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert!((rows[r][0] - f[0]).abs() < 1e-9, "{name}: time at row {r}");
        for (i, j, o) in &map {
            let e = (rows[r][*j] - f[*i]).abs();
            assert!(
                e <= tol,
                "{name}: {o} at t = {} differs by {e:e} ({} vs Maestro {})",
                f[0],
                rows[r][*j],
                f[*i]
            );
        }
        n += 1;
    }
    assert_eq!(n, 1001, "{name}");
}

#[test]
fn conformance_standardplatooning() {
    conformance("standardplatooning", 1e-9);
}
#[test]
fn conformance_acc_c1c2_inf() {
    conformance("acc_C1C2_inf", 1e-9);
}
#[test]
fn conformance_acc_c1c2_period() {
    conformance("acc_C1C2_period", 1e-9);
}
#[test]
fn conformance_acc_sc_period() {
    conformance("acc_SC_period", 1e-9);
}
#[test]
fn conformance_acc_sc_inf() {
    conformance("acc_SC_inf", 1e-9);
}
#[test]
fn conformance_acc_lc_period() {
    conformance("acc_LC_period", 1e-9);
}
#[test]
fn conformance_xprec_lc_period() {
    conformance("xprec_LC_period", 1e-9);
}
#[test]
fn conformance_xprec_sc_inf() {
    conformance("xprec_SC_inf", 1e-5);
}

#[test]
fn csv_header_and_one_row_per_step() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let out = platoon(&[
        "simulate",
        "paper/position-minus-permanent",
        "--csv",
        path_arg(&csv),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let (header, rows) = read_csv(&csv);
    let expected = "time,leader.x,leader.v,leader.a,car1.x,car1.v,car2.x,car2.v,car3.x,car3.v,\
                    cacc1.accdes,cacc2.accdes,cacc3.accdes,attack1.output,gap.car1,gap.car2,gap.car3,attack1.active";
    assert_eq!(header.join(","), expected);
    assert_eq!(rows.len(), 1001);
    assert_eq!(
        rows[0][..10],
        [0.0, 40.0, 10.0, -0.01, 25.0, 5.0, 15.0, 5.0, 5.0, 5.0]
    );
    assert_eq!(rows[1000][0], 100.0);
    // The authors' FMU attack is first active at step 101 (t = 10.1 s).
    let active = header.iter().position(|h| h == "attack1.active").unwrap();
    assert_eq!(rows[100][active], 0.0);
    assert_eq!(rows[101][active], 1.0);
    // Gaps are x_prec - x - 4.
    let g2 = header.iter().position(|h| h == "gap.car2").unwrap();
    for r in [0, 500, 1000] {
        assert_eq!(rows[r][g2], rows[r][4] - rows[r][6] - 4.0);
    }
}

#[test]
fn exit_codes() {
    let ok = platoon(&["simulate", "paper/nominal"]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    let hit = platoon(&["simulate", "paper/speed-plus-permanent"]);
    assert_eq!(hit.code, 10, "{}", hit.stderr);
    let bad = platoon(&["simulate", "paper/nominal", "--set", "gains.wnn=0.3"]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("gains.wnn"), "{}", bad.stderr);
    assert!(bad.stdout.is_empty());
    let bad = platoon(&["simulate", "paper/nominal", "--set", "h"]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--set h"), "{}", bad.stderr);
    let missing = platoon(&["simulate", "no/such/scenario.toml"]);
    assert_eq!(missing.code, 2);
    assert!(
        missing.stderr.contains("no/such/scenario.toml"),
        "{}",
        missing.stderr
    );
}

#[test]
fn known_collisions_in_text_and_json() {
    let t = platoon(&["simulate", "paper/speed-plus-permanent"]);
    assert_eq!(t.code, 10);
    assert!(
        t.stdout.contains(
            "collision  YES at t = 18.2 s (step 182), 8.2 s after the attack started: car1 hit leader"
        ),
        "{}",
        t.stdout
    );
    assert!(t.stdout.contains("broken     YES: car1"), "{}", t.stdout);
    let j = platoon(&[
        "simulate",
        "paper/acceleration-minus-permanent",
        "--format",
        "json",
    ]);
    assert_eq!(j.code, 10);
    let v = parse_json(&j.stdout);
    let c = &v["summary"]["collision"];
    assert_eq!(c["step"], 187);
    assert_eq!(c["time"], 18.7);
    assert_eq!(
        (c["front"].as_u64(), c["rear"].as_u64()),
        (Some(2), Some(3))
    );
    assert!(c["gap"].as_f64().unwrap() <= 0.0);
    assert!((c["after_attack"].as_f64().unwrap() - 8.7).abs() < 1e-9);
    assert_eq!(v["collision_text"], "car3 hit car2");
    assert_eq!(v["scenario"], "paper-acceleration-minus-permanent");
    assert_eq!(v["source"], "bundled:paper/acceleration-minus-permanent");
    assert!(v["semantics"]
        .as_str()
        .unwrap()
        .starts_with("master jacobi"));
    let n = parse_json(&platoon(&["simulate", "paper/nominal", "--format", "json"]).stdout);
    assert_eq!(n["summary"]["collision"], Value::Null);
    assert_eq!(n["summary"]["broken"], false);
    assert_eq!(n["summary"]["min_gaps"].as_array().unwrap().len(), 3);
}

#[test]
fn json_file_matches_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, js) = (dir.path().join("t.csv"), dir.path().join("t.json"));
    let out = platoon(&[
        "simulate",
        "paper/speed-plus-periodic",
        "--csv",
        path_arg(&csv),
        "--json",
        path_arg(&js),
        "--format",
        "json",
    ]);
    assert_eq!(out.code, 10, "{}", out.stderr);
    // stdout is the summary document alone.
    let stdout = parse_json(&out.stdout);
    assert_eq!(stdout["summary"]["collision"]["time"], 27.6);
    let doc = parse_json(&std::fs::read_to_string(&js).unwrap());
    for key in [
        "scenario",
        "source",
        "semantics",
        "summary",
        "columns",
        "rows",
    ] {
        assert!(doc.get(key).is_some(), "no {key} in the JSON file");
    }
    assert_eq!(doc["summary"], stdout["summary"]);
    let (header, rows) = read_csv(&csv);
    let cols: Vec<&str> = doc["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(cols, header);
    assert_eq!(doc["rows"].as_array().unwrap().len(), 1001);
    // serde_json's default float parser may be off by one ulp: read the numbers
    // of the (compact) rows with Rust's exact parser, and compare bit for bit.
    let raw = std::fs::read_to_string(&js).unwrap();
    let start = raw.find("\"rows\":[[").unwrap() + "\"rows\":[[".len();
    let end = raw[start..].find("]]").unwrap() + start;
    let jrows: Vec<Vec<f64>> = raw[start..end]
        .split("],[")
        .map(|r| r.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(jrows.len(), 1001);
    for (r, row) in rows.iter().enumerate() {
        let same = jrows[r]
            .iter()
            .zip(row)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same && jrows[r].len() == row.len(), "row {r}");
    }
}

#[test]
fn plot_is_svg_with_the_collision() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("fig.svg");
    let out = platoon(&[
        "simulate",
        "paper/position-plus-permanent",
        "--plot",
        path_arg(&svg),
    ]);
    assert_eq!(out.code, 10, "{}", out.stderr);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert!(text.trim_end().ends_with("</svg>"));
    assert!(text.contains("collision t = 17.4 s: car2 hit car1"));
    assert!(text.contains("time (s)"));
    assert!(text.contains("gap (m)"));
    assert!(text.contains("true: car1.x"));
    assert!(text.contains("altered: attack1.output"));
    // Written atomically: no temporary file left beside it.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1);
}

#[test]
fn stop_at_collision_ends_the_csv_at_the_collision_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let out = platoon(&[
        "simulate",
        "paper/speed-plus-permanent",
        "--stop-at-collision",
        "--csv",
        path_arg(&csv),
    ]);
    assert_eq!(out.code, 10, "{}", out.stderr);
    assert!(out.stdout.contains("stopped at the collision, t = 18.2 s"));
    let (header, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 183);
    let g1 = header.iter().position(|h| h == "gap.car1").unwrap();
    let last = rows.last().unwrap();
    assert_eq!(last[0], 18.2);
    assert!(last[g1] <= 0.0);
    assert!(rows[181][g1] > 0.0);
}

#[test]
fn unwritable_output_is_exit_2_for_a_bad_path_and_1_for_a_failed_write() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("no-such-dir").join("t.csv");
    let out = platoon(&["simulate", "paper/nominal", "--csv", path_arg(&bad)]);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains(path_arg(&bad)), "{}", out.stderr);
    // A device that is full: the path is fine, the write fails midway.
    let out = platoon(&["simulate", "paper/nominal", "--csv", "/dev/full"]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(out.stderr.contains("/dev/full"), "{}", out.stderr);
}

fn sweep_json(args: &[&str]) -> (i32, Vec<Value>) {
    let mut a = vec!["sweep"];
    a.extend_from_slice(args);
    a.extend(["--format", "json"]);
    let out = platoon(&a);
    assert!(out.code == 0 || out.code == 10, "{}", out.stderr);
    let v = parse_json(&out.stdout);
    (out.code, v.as_array().unwrap().clone())
}

#[test]
fn sweep_product_rows_and_exit_code() {
    let (code, rows) = sweep_json(&[
        "paper/speed-plus-permanent",
        "--vary",
        "attack1.value=0:14:7",
        "--vary",
        "attack1.attack_time=10,20",
    ]);
    assert_eq!(code, 10);
    assert_eq!(rows.len(), 6);
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            (
                r["attack1.value"].as_f64().unwrap(),
                r["attack1.attack_time"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        pts,
        vec![
            (0.0, 10.0),
            (0.0, 20.0),
            (7.0, 10.0),
            (7.0, 20.0),
            (14.0, 10.0),
            (14.0, 20.0)
        ]
    );
    assert_eq!(rows[0]["collision"], false);
    assert_eq!(rows[4]["collision"], true);
    assert_eq!(rows[4]["collision_time"], 18.2);
    assert_eq!(rows[4]["pair"], "car1 hit leader");
    assert_eq!(rows[4]["after_attack"], 8.2);
    // No collision anywhere: exit 0.
    let (code, rows) = sweep_json(&[
        "paper/speed-plus-permanent",
        "--vary",
        "attack1.value=0:3:1",
    ]);
    assert_eq!(code, 0);
    assert_eq!(rows.len(), 4);
}

#[test]
fn sweep_agrees_with_simulate_and_is_monotone() {
    let (_, rows) = sweep_json(&[
        "paper/speed-plus-permanent",
        "--vary",
        "attack1.value=0:14:1",
    ]);
    assert_eq!(rows.len(), 15);
    let gaps: Vec<f64> = rows
        .iter()
        .map(|r| r["min_gap"].as_f64().unwrap())
        .collect();
    // Value 0 is the scenario with a harmless attack: the same min gap as simulate gives.
    let sim = parse_json(
        &platoon(&[
            "simulate",
            "paper/speed-plus-permanent",
            "--set",
            "attack1.value=0",
            "--format",
            "json",
        ])
        .stdout,
    );
    let sim_min = sim["summary"]["min_gaps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["gap"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(gaps[0], sim_min);
    assert_eq!(gaps[0], 6.0);
    // A bigger speed offset never widens the closest approach.
    assert!(gaps.windows(2).all(|w| w[1] <= w[0]), "{gaps:?}");
    // The first colliding value: 6 m/s (5 leaves 2.2 m).
    let first = rows.iter().position(|r| r["collision"] == true).unwrap();
    assert_eq!(rows[first]["attack1.value"], 6.0);
    assert!(rows[first..].iter().all(|r| r["collision"] == true));
    assert!((gaps[5] - 2.2061).abs() < 1e-3, "{}", gaps[5]);
}

#[test]
fn sweep_text_csv_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, svg) = (dir.path().join("s.csv"), dir.path().join("s.svg"));
    let out = platoon(&[
        "sweep",
        "paper/acceleration-minus-permanent",
        "--vary",
        "attack1.value=-9.5:-8.5:0.25",
        "--csv",
        path_arg(&csv),
        "--plot",
        path_arg(&svg),
    ]);
    assert_eq!(out.code, 10, "{}", out.stderr);
    assert!(
        out.stdout.contains("5 runs, 3 with a collision"),
        "{}",
        out.stdout
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 6);
    assert!(lines[0].starts_with("attack1.value,collision,"));
    assert!(lines[1].starts_with("-9.5,yes,"), "{}", lines[1]);
    assert!(lines[2].starts_with("-9.25,yes,"), "{}", lines[2]);
    // The paper's probe value -9 m/s^2 is the last that collides on this grid.
    assert!(lines[3].starts_with("-9,yes,"), "{}", lines[3]);
    assert!(lines[4].starts_with("-8.75,no,"), "{}", lines[4]);
    assert!(lines[5].starts_with("-8.5,no,"), "{}", lines[5]);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg"));
    assert!(plot.contains("minimum gap against attack1.value"));
}

#[test]
fn sweep_input_errors_are_exit_2_and_reported_once() {
    for (arg, says) in [
        ("attack1.value", "missing `=`"),
        ("attack1.value=0:14:0", "STEP must be > 0"),
        ("attack1.value=14:0:1", "smaller than START"),
        ("attack1.value=0:1e9:1e-3", "at most 10000000 runs"),
        ("attack1.value=one,two", "not a number"),
    ] {
        let out = platoon(&["sweep", "paper/nominal", "--vary", arg]);
        assert_eq!(out.code, 2, "{arg}: {}", out.stderr);
        assert!(
            out.stderr.contains(&format!("--vary {arg}")),
            "{arg}: {}",
            out.stderr
        );
        assert!(out.stderr.contains(says), "{arg}: {}", out.stderr);
        assert!(
            out.stderr.contains("KEY=START:STOP:STEP"),
            "{arg}: {}",
            out.stderr
        );
    }
    let out = platoon(&[
        "sweep",
        "paper/speed-plus-permanent",
        "--vary",
        "attack1.vaule=0:40:0.5",
    ]);
    assert_eq!(out.code, 2);
    assert_eq!(out.stderr.matches("error:").count(), 1, "{}", out.stderr);
    assert!(
        out.stderr.contains("--vary attack1.vaule"),
        "{}",
        out.stderr
    );
    assert!(
        out.stderr.contains("did you mean `value`"),
        "{}",
        out.stderr
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn sweep_stop_at_collision_reports_the_contact_gap() {
    let (code, rows) = sweep_json(&[
        "paper/speed-plus-permanent",
        "--vary",
        "attack1.value=5,14",
        "--stop-at-collision",
    ]);
    assert_eq!(code, 10);
    // Without a collision the run is whole; with one it ends at t = 18.2 s, so
    // the min gap is the contact gap and "broken" is unknown.
    assert_eq!(rows[0]["collision"], false);
    assert_eq!(rows[0]["broken"], true);
    assert_eq!(rows[1]["collision_time"], 18.2);
    assert_eq!(rows[1]["min_gap_time"], 18.2);
    assert!((rows[1]["min_gap"].as_f64().unwrap() + 0.1698).abs() < 1e-4);
    assert_eq!(rows[1]["broken"], Value::Null);
}
