//! A genuinely third-party FMU, built at test time with PythonFMU (PyPI):
//! tests/fmi/PyAttack.py, a Python attack FMU like the authors' UniFMU one,
//! runs under `platoon cosim` in place of our Attack FMU and gives the same
//! platoon; when it fails mid-run the error is reported (exit 2) and the rows
//! so far are kept.

#[path = "fmi/common.rs"]
mod common;

use common::*;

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
