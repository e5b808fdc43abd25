//! A genuinely third-party FMU, built at test time with PythonFMU (PyPI):
//! tests/fmi/PyAttack.py, a Python attack FMU like the authors' UniFMU one,
//! runs under `platoon cosim` in place of our Attack FMU and gives the same
//! platoon; when it fails mid-run the error is reported (exit 2) and the rows
//! so far are kept.

#[path = "fmi/common.rs"]
mod common;

use common::*;
use std::path::Path;

#[test]
fn pythonfmu_attack_runs_under_cosim() {
    let Some(py) = python() else { return };
    let dir = tmp();
    let d = dir.path();
    let script = root().join("tests/fmi/PyAttack.py");
    run_python(
        &py,
        &["-m", "pythonfmu", "build", "-f", s(&script), "-d", s(d)],
    );
    assert!(d.join("PyAttack.fmu").is_file());

    let scenario = root().join("specs/conformance/xprec_SC_inf.toml");
    let mm = d.join("mm");
    ok(&["fmu", "multimodel", s(&scenario), "--out", s(&mm)]);
    std::fs::copy(d.join("PyAttack.fmu"), mm.join("PyAttack.fmu")).expect("copy");
    let text = std::fs::read_to_string(mm.join("mm.json")).expect("mm.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["fmus"]["{Attack}"] = "PyAttack.fmu".into();
    let params = v["parameters"].as_object_mut().expect("parameters");
    params.retain(|k, _| {
        !k.starts_with("{Attack}")
            || ["attack_time", "attack_value", "step_size"]
                .iter()
                .any(|p| k.ends_with(&format!(".{p}")))
    });
    let py_mm = mm.join("mm_py.json");
    std::fs::write(&py_mm, v.to_string()).expect("write");
    let coe = mm.join("coe.json");
    let lib = libpython(&py);

    // Without libpython the load fails with a hint.
    let out = platoon(&["cosim", s(&py_mm), "--coe", s(&coe)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--preload"), "{err}");

    let csv_path = d.join("py.csv");
    ok(&[
        "cosim",
        s(&py_mm),
        "--coe",
        s(&coe),
        "--preload",
        &lib,
        "--csv",
        s(&csv_path),
    ]);
    let csv = Csv::read(&csv_path);
    let trace = record(&scenario, &[]);
    assert_eq!(csv.rows.len(), 1001);
    for col in csv.header.iter().skip(2) {
        let name = trace_name(col);
        let dd = max_diff(col, &csv.col(col), &trace.column(&name).expect("column"));
        assert!(dd <= 1e-12, "{col}: {dd}");
    }
    let out = csv.col("{Attack}.attack1.output");
    let x = trace.column("car1.x").expect("car1.x");
    assert_eq!(out[102], x[101] - 14.0, "first active at step 101");

    // The Python FMU raising in fmi2DoStep from t = 5 s on.
    v["parameters"]["{Attack}.attack1.fail_at"] = 5.0.into();
    std::fs::write(&py_mm, v.to_string()).expect("write");
    let partial = d.join("partial.csv");
    let out = platoon(&[
        "cosim",
        s(&py_mm),
        "--coe",
        s(&coe),
        "--preload",
        &lib,
        "--csv",
        s(&partial),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("{Attack}.attack1") && err.contains("fmi2DoStep"),
        "{err}"
    );
    let kept = Csv::read(&partial);
    let t = kept.col("time");
    assert!((50..=52).contains(&t.len()), "{} rows kept", t.len());
    assert!(
        (t[t.len() - 1] - 5.0).abs() < 0.11,
        "last row at {}",
        t[t.len() - 1]
    );
}

/// Whether `platoon simulate` of the bundled conformance scenario collides.
fn simulate_collides(name: &str) -> bool {
    let scenario = root().join(format!("specs/conformance/{name}.toml"));
    let text = std::fs::read_to_string(&scenario).expect("scenario");
    let m = platoon_model::load(s(&scenario), &text, &[]).expect("load");
    platoon_sim::summarize(&m, false)
        .expect("simulate")
        .collision
        .is_some()
}

/// `platoon cosim` of one multi-model: the CSV, after checking the exit code
/// (10 exactly when the simulator's run of the same cell collides).
fn cosim_csv(mm: &Path, fmus: &Path, extra: &[&str], out: &Path, collides: bool) -> Csv {
    let coe = pisa().join("coe.json");
    let mut args = vec![
        "cosim",
        s(mm),
        "--coe",
        s(&coe),
        "--fmus",
        s(fmus),
        "--csv",
        s(out),
    ];
    args.extend_from_slice(extra);
    let (code, stdout, err) = platoon_code(&args);
    let want = if collides { 10 } else { 0 };
    assert_eq!(code, Some(want), "{args:?}:\n{stdout}\n{err}");
    let line = if collides {
        "collision  YES"
    } else {
        "collision  no"
    };
    assert!(stdout.contains(line), "{args:?}: no `{line}` in\n{stdout}");
    Csv::read(out)
}

#[test]
fn the_authors_fmus_reproduce_maestro_on_all_8_multimodels() {
    let dir = tmp();
    let p = pisa();
    for name in PISA {
        let out = dir.path().join(format!("{name}.csv"));
        let collides = simulate_collides(name);
        let ours = cosim_csv(
            &p.join(name).join("mm.json"),
            &p.join("fmus"),
            &[],
            &out,
            collides,
        );
        let maestro = Csv::read(&p.join(name).join("outputs.csv"));
        let d = worst_against_maestro(name, &ours, &maestro);
        eprintln!("{name}: worst difference from Maestro {d:e}");
    }
}

/// The attacked folders as --attack on the unattacked `standardplatooning`.
const ATTACKS: [(&str, &str); 6] = [
    ("xprec_SC_inf", "{SimpleCar1}.SimpleCar1.x -> {Controller2}.Controller2.in_x_prec; value=-14; time=10"),
    ("acc_SC_inf", "{Controller1}.Controller1.accdes -> {SimpleCar1}.SimpleCar1.accel; value=-2; time=10"),
    ("acc_C1C2_period", "{Controller1}.Controller1.accdes -> {Controller2}.Controller2.acc_prec; kind=periodic; value=-9; time=10; period=1.5"),
    ("acc_SC_period", "{Controller1}.Controller1.accdes -> {Controller2}.Controller2.acc_prec; kind=periodic; value=-9; time=10; period=1.5"),
    ("acc_LC_period", "{LeadCar}.LeadCar.accel -> {Controller1}.Controller1.acc_leader; kind=periodic; value=3; time=10; period=1.5"),
    ("xprec_LC_period", "{LeadCar}.LeadCar.x -> {Controller1}.Controller1.in_x_prec; kind=periodic; value=30; time=10; period=1.5"),
];

#[test]
fn attack_flags_on_standardplatooning_reproduce_the_attacked_folders() {
    let dir = tmp();
    let p = pisa();
    let mm = p.join("standardplatooning/mm.json");
    for (name, attack) in ATTACKS {
        let out = dir.path().join(format!("{name}.csv"));
        let collides = simulate_collides(name);
        let ours = cosim_csv(&mm, &p.join("fmus"), &["--attack", attack], &out, collides);
        let maestro = Csv::read(&p.join(name).join("outputs.csv"));
        let d = worst_against_maestro(name, &ours, &maestro);
        eprintln!("--attack for {name}: worst difference from Maestro {d:e}");
    }
}

#[test]
fn our_attack_fmu_drops_into_the_authors_multimodels() {
    let dir = tmp();
    let p = pisa();
    let fmus = drop_in_folder(dir.path());
    for name in PISA.iter().filter(|n| **n != "standardplatooning") {
        let out = dir.path().join(format!("{name}.csv"));
        let collides = simulate_collides(name);
        let ours = cosim_csv(&p.join(name).join("mm.json"), &fmus, &[], &out, collides);
        let maestro = Csv::read(&p.join(name).join("outputs.csv"));
        let d = worst_against_maestro(name, &ours, &maestro);
        eprintln!("our attack FMU in {name}: worst difference from Maestro {d:e}");
    }
}

#[test]
fn a_nan_output_stops_the_run_naming_instance_variable_and_time() {
    let dir = tmp();
    let p = pisa();
    let text = std::fs::read_to_string(p.join("standardplatooning/mm.json")).expect("mm");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    // xi < 1: sqrt(xi^2 - 1) is NaN in the authors' controller.
    v["parameters"]["{Controller2}.Controller2.dampingRatio"] = 0.5.into();
    let mm = dir.path().join("mm.json");
    std::fs::write(&mm, v.to_string()).expect("write");
    let csv = dir.path().join("nan.csv");
    let (code, _, err) = platoon_code(&[
        "cosim",
        s(&mm),
        "--fmus",
        s(&p.join("fmus")),
        "--csv",
        s(&csv),
    ]);
    assert_eq!(code, Some(1), "{err}");
    for needle in [
        "{Controller2}.Controller2",
        "`accdes`",
        "NaN",
        "t = 0.1 s",
        "nan.csv",
    ] {
        assert!(err.contains(needle), "`{needle}` not in:\n{err}");
    }
    // The rows up to and including the first NaN are kept.
    let kept = Csv::read(&csv);
    assert_eq!(kept.rows.len(), 2, "{err}");
    assert!(kept.col("{Controller2}.Controller2.accdes")[1].is_nan());
}

#[test]
fn without_recognisable_cars_no_collision_check_is_claimed() {
    let dir = tmp();
    let p = pisa();
    // The leader alone: no follower, so no gap to check.
    let mm = serde_json::json!({
        "fmus": { "{LeadCar}": "LeadCar.fmu" },
        "connections": {},
        "parameters": { "{LeadCar}.LeadCar.simple_car.x0": 40 }
    });
    let path = dir.path().join("leader.json");
    std::fs::write(&path, mm.to_string()).expect("write");
    let (code, out, err) = platoon_code(&["cosim", s(&path), "--fmus", s(&p.join("fmus"))]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("collision  not checked") && out.contains("no follower"),
        "{out}"
    );
}

#[test]
fn cosim_reports_the_collision_simulate_reports() {
    let p = pisa();
    let (code, out, err) = platoon_code(&[
        "cosim",
        s(&p.join("standardplatooning/mm.json")),
        "--fmus",
        s(&p.join("fmus")),
        "--attack",
        "{LeadCar}.LeadCar.speed -> {Controller1}.Controller1.speed_leader; value=14; time=10",
    ]);
    assert_eq!(code, Some(10), "{err}");
    let sim = platoon(&["simulate", "paper/speed-plus-permanent"]);
    assert_eq!(sim.status.code(), Some(10));
    let sim = String::from_utf8_lossy(&sim.stdout);
    let line = sim
        .lines()
        .find(|l| l.starts_with("collision"))
        .expect("simulate's collision line");
    assert!(
        line.contains("t = 18.2 s") && line.contains("car1 hit leader"),
        "{line}"
    );
    assert!(out.lines().any(|l| l == line), "`{line}` not in:\n{out}");
}

#[test]
fn what_the_authors_fmus_print_stays_off_the_json_on_stdout() {
    let p = pisa();
    let (code, out, err) = platoon_code(&[
        "cosim",
        s(&p.join("xprec_SC_inf/mm.json")),
        "--fmus",
        s(&p.join("fmus")),
        "--format",
        "json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("CACC: A1: 0.500000"),
        "their printf goes to stderr"
    );
    let v: serde_json::Value = serde_json::from_str(&out).expect("stdout is one JSON document");
    assert_eq!(v["rows"], 1001);
    assert_eq!(v["collisions"]["collision"], serde_json::Value::Null);
    let gap = v["collisions"]["min_gaps"][0]["gap"].as_f64().expect("gap");
    assert!(gap > 0.0 && gap.is_finite(), "{gap}");
}
