//! `platoon fmu multimodel` + `platoon cosim`: our unit FMUs wired as the
//! scenario (the authors' platoon) under our Maestro-like master reproduce
//! `platoon simulate`, with and without `--attack`, and the authors' Maestro
//! CSVs; bad inputs fail with exit 2 and keep the partial CSV.

#[path = "fmi/common.rs"]
mod common;

use common::*;
use std::path::Path;

/// Runs `platoon cosim`, insisting on the exit code `platoon simulate` of
/// `scenario` gives (10 with a collision, else 0) and on the same collision line.
fn cosim_expecting(args: &[&str], scenario: &Path) -> String {
    let (code, out, err) = platoon_code(args);
    let sim = platoon(&["simulate", s(scenario)]);
    let sim_out = String::from_utf8_lossy(&sim.stdout);
    assert_eq!(
        code,
        sim.status.code(),
        "{args:?}:\n{out}\n{err}\nsimulate:\n{sim_out}"
    );
    let line = sim_out
        .lines()
        .find(|l| l.starts_with("collision"))
        .expect("simulate's collision line");
    assert!(out.lines().any(|l| l == line), "`{line}` not in:\n{out}");
    out
}

/// Every output column of the co-simulation against the same trace column of the simulator.
fn compare_with_trace(csv: &Csv, trace: &platoon_sim::Trace, rename: &[(&str, &str)]) -> f64 {
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for col in csv.header.iter().skip(2) {
        let mut name = trace_name(col);
        for (a, b) in rename {
            if col == a {
                name = b.to_string();
            }
        }
        let expected = trace
            .column(&name)
            .unwrap_or_else(|| panic!("no trace column {name} for {col}"));
        let d = max_diff(col, &csv.col(col), &expected);
        assert!(d <= 1e-12, "{col}: differs from the simulator by {d}");
        worst = worst.max(d);
        compared += 1;
    }
    // Every output port of the model was compared (not gap/active, which are derived).
    let ports = trace
        .columns
        .iter()
        .filter(|c| *c != "time" && !c.starts_with("gap.") && !c.ends_with(".active"))
        .count();
    assert_eq!(compared, ports, "columns {:?}", csv.header);
    let t = csv.col("time");
    let tt = trace.column("time").expect("time");
    assert!(max_diff("time", &t, &tt) < 1e-9);
    worst
}

/// Maestro's column names for the authors' units, as our multi-model names them.
fn ours(maestro: &str) -> String {
    let (key, rest) = maestro.split_once("}.").expect("{Key}.instance.port");
    let port = rest.rsplit('.').next().expect("port");
    let digit = key
        .chars()
        .filter(|c| c.is_ascii_digit())
        .collect::<String>();
    if key.starts_with("{LeadCar") {
        let p = match port {
            "speed" => "v",
            "accel" => "a",
            p => p,
        };
        format!("{{Leader}}.leader.{p}")
    } else if key.starts_with("{SimpleCar") {
        let p = if port == "speed" { "v" } else { port };
        format!("{{Car}}.car{digit}.{p}")
    } else if key.starts_with("{Controller") {
        format!("{{Cacc}}.cacc{digit}.{port}")
    } else if key.starts_with("{Attack") {
        "{Attack}.attack1.output".to_string()
    } else {
        panic!("unknown Maestro column {maestro}")
    }
}

#[test]
fn cosim_of_exported_units_reproduces_simulate_and_maestro() {
    let dir = tmp();
    for name in PISA {
        let scenario = root().join(format!("specs/conformance/{name}.toml"));
        let mm = dir.path().join(name);
        ok(&["fmu", "multimodel", s(&scenario), "--out", s(&mm)]);
        let csv_path = dir.path().join(format!("{name}.csv"));
        cosim_expecting(
            &[
                "cosim",
                s(&mm.join("mm.json")),
                "--coe",
                s(&mm.join("coe.json")),
                "--csv",
                s(&csv_path),
            ],
            &scenario,
        );
        let csv = Csv::read(&csv_path);
        assert_eq!(csv.rows.len(), 1001, "{name}");
        assert_eq!(&csv.header[..2], ["time", "step-size"]);
        compare_with_trace(&csv, &record(&scenario, &[]), &[]);

        // The authors' Maestro run of the same multi-model.
        let maestro =
            Csv::read(&root().join(format!("tests/data/pisa-maestro/{name}/outputs.csv")));
        assert_eq!(
            csv.text_col("time"),
            maestro.text_col("time"),
            "{name}: accumulated time as Maestro prints it"
        );
        assert_eq!(csv.col("step-size"), maestro.col("step-size"));
        let tol = if name == "xprec_SC_inf" { 1e-5 } else { 1e-9 };
        for col in maestro.header.iter().skip(2) {
            let d = max_diff(col, &csv.col(&ours(col)), &maestro.col(col));
            assert!(d <= tol, "{name}: {col} differs from Maestro by {d}");
        }
    }
}

fn export_nominal(dir: &Path) -> std::path::PathBuf {
    let mm = dir.join("nominal");
    let scenario = root().join("specs/conformance/standardplatooning.toml");
    ok(&["fmu", "multimodel", s(&scenario), "--out", s(&mm)]);
    mm
}

#[test]
fn cosim_attack_flags_reproduce_the_scenario_attacks() {
    let dir = tmp();
    let mm = export_nominal(dir.path());
    let (mmj, coe) = (mm.join("mm.json"), mm.join("coe.json"));
    let cases: [(&str, Vec<&str>); 3] = [
        (
            "acc_C1C2_period",
            vec![
                "--attack",
                "{Cacc}.cacc1.accdes -> {Cacc}.cacc2.acc_prec",
                "--attack-kind",
                "periodic",
                "--attack-value",
                "-9",
                "--attack-time",
                "10",
                "--attack-period",
                "1.5",
            ],
        ),
        (
            "xprec_SC_inf",
            vec!["--attack", "{Car}.car1.x -> {Cacc}.cacc2.x_prec; value=-14; time=10"],
        ),
        (
            "acc_LC_period",
            vec![
                "--attack",
                "{Leader}.leader.a -> {Cacc}.cacc1.acc_leader; kind=periodic; value=3; time=10; period=1.5",
            ],
        ),
    ];
    for (name, flags) in cases {
        let csv_path = dir.path().join(format!("{name}.csv"));
        let mut args = vec!["cosim", s(&mmj), "--coe", s(&coe), "--csv", s(&csv_path)];
        args.extend(flags.iter().copied());
        let scenario = root().join(format!("specs/conformance/{name}.toml"));
        let out = cosim_expecting(&args, &scenario);
        assert!(out.contains("attack Attack"), "{out}");
        let csv = Csv::read(&csv_path);
        assert!(csv.header.contains(&"{Attack}.Attack.output".to_string()));
        compare_with_trace(
            &csv,
            &record(&scenario, &[]),
            &[("{Attack}.Attack.output", "attack1.output")],
        );
    }
    // Without the attack the same multi-model is the nominal platoon, and the
    // attack does change the attacked controller's output.
    let plain = dir.path().join("plain.csv");
    ok(&["cosim", s(&mmj), "--coe", s(&coe), "--csv", s(&plain)]);
    let attacked = Csv::read(&dir.path().join("acc_C1C2_period.csv"));
    let plain = Csv::read(&plain);
    let d = max_diff(
        "cacc2",
        &plain.col("{Cacc}.cacc2.accdes"),
        &attacked.col("{Cacc}.cacc2.accdes"),
    );
    assert!(d > 1.0, "the attack changed cacc2.accdes by only {d}");
}

fn expect_input_error(args: &[&str], needles: &[&str]) -> String {
    let out = platoon(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in:\n{err}");
    }
    err
}

#[test]
fn cosim_errors_are_input_errors_and_keep_the_partial_csv() {
    let dir = tmp();
    let mm = export_nominal(dir.path());
    let coe = mm.join("coe.json");
    let text = std::fs::read_to_string(mm.join("mm.json")).expect("mm.json");
    let variant = |name: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
        f(&mut v);
        let p = mm.join(name);
        std::fs::write(&p, serde_json::to_string_pretty(&v).expect("json")).expect("write");
        p
    };

    // A missing FMU.
    let p = variant("missing.json", &|v| v["fmus"]["{Car}"] = "Nope.fmu".into());
    expect_input_error(&["cosim", s(&p)], &["Nope.fmu", "not found", "looked for"]);

    // A variable that does not exist.
    let p = variant("novar.json", &|v| {
        v["parameters"]["{Car}.car1.speed0"] = 3.into();
    });
    expect_input_error(
        &["cosim", s(&p)],
        &["{Car}.car1", "no variable `speed0`", "v0"],
    );

    // An FMU with Windows binaries only, and one with an aarch64 library.
    let xml = "<?xml version=\"1.0\"?><fmiModelDescription fmiVersion=\"2.0\" modelName=\"W\" guid=\"{0}\"><CoSimulation modelIdentifier=\"W\"/><ModelVariables/><ModelStructure/></fmiModelDescription>";
    platoon_fmi::package::write_zip(
        &mm.join("Win.fmu"),
        &[
            ("modelDescription.xml".into(), xml.as_bytes().to_vec()),
            ("binaries/win64/W.dll".into(), b"MZ".to_vec()),
        ],
    )
    .expect("zip");
    let p = variant("win.json", &|v| v["fmus"]["{Car}"] = "Win.fmu".into());
    expect_input_error(&["cosim", s(&p)], &["no Linux x86_64 binary", "win64"]);
    let mut elf = vec![0u8; 64];
    elf[..4].copy_from_slice(b"\x7fELF");
    elf[4] = 2;
    elf[18] = 183;
    platoon_fmi::package::write_zip(
        &mm.join("Arm.fmu"),
        &[
            ("modelDescription.xml".into(), xml.as_bytes().to_vec()),
            ("binaries/linux64/W.so".into(), elf),
        ],
    )
    .expect("zip");
    let p = variant("arm.json", &|v| v["fmus"]["{Car}"] = "Arm.fmu".into());
    expect_input_error(&["cosim", s(&p)], &["aarch64"]);

    // An attack on a connection the multi-model does not have.
    expect_input_error(
        &[
            "cosim",
            s(&mm.join("mm.json")),
            "--attack",
            "{Car}.car1.x -> {Cacc}.cacc3.x_prec",
            "--attack-value",
            "1",
            "--attack-time",
            "10",
        ],
        &["no connection", "{Car}.car2.x"],
    );

    // An FMU call that fails mid-run: the rows computed so far are kept.
    let p = variant("badstep.json", &|v| {
        v["parameters"]["{Car}.car2.step_size"] = 0.05.into();
    });
    let csv = dir.path().join("partial.csv");
    let err = expect_input_error(
        &["cosim", s(&p), "--coe", s(&coe), "--csv", s(&csv)],
        &[
            "{Car}.car2",
            "fmi2DoStep",
            "fmi2Error",
            "step_size",
            "partial.csv",
        ],
    );
    let kept = Csv::read(&csv);
    assert_eq!(kept.rows.len(), 1, "{err}");
    assert_eq!(kept.col("{Car}.car2.x"), vec![15.0]);

    // A parameter the FMU rejects (xi < 1) fails in initialisation with its message.
    let p = variant("badxi.json", &|v| {
        v["parameters"]["{Cacc}.cacc1.gains"] = 1.into();
        v["parameters"]["{Cacc}.cacc1.xi"] = 0.5.into();
    });
    expect_input_error(&["cosim", s(&p)], &["{Cacc}.cacc1", "xi", ">= 1"]);
}

#[test]
fn fmu_export_errors() {
    let dir = tmp();
    // The FMU binary cannot be found: exit 1, naming what was looked for.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(["fmu", "attack", "--out", s(&dir.path().join("A.fmu"))])
        .env("PLATOON_FMI_LIB", "/nonexistent/libplatoon_fmi.so")
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("/nonexistent/libplatoon_fmi.so"), "{err}");
    assert!(!dir.path().join("A.fmu").exists());
    // A scenario with an uncertain parameter cannot become a simulating FMU.
    let scenario = root().join("specs/paper/position-minus-permanent.toml");
    expect_input_error(
        &[
            "fmu",
            "platoon",
            s(&scenario),
            "--set",
            "attack1.value=[-20, -10]",
            "--out",
            s(&dir.path().join("P.fmu")),
        ],
        &["attack1.value", "uncertain"],
    );
    // A multi-model needs the Jacobi master.
    expect_input_error(
        &[
            "fmu",
            "multimodel",
            s(&scenario),
            "--set",
            "master=synchronous",
            "--out",
            s(&dir.path().join("mm")),
        ],
        &["synchronous", "Jacobi"],
    );
}

/// Issue 8, item 5: non-finite attack numbers, a missing FMU folder and a
/// connection to an instance that exists nowhere else are refused (exit 2).
#[test]
fn cosim_refuses_non_finite_attacks_missing_folders_and_unknown_instances() {
    let dir = tmp();
    let mm = export_nominal(dir.path());
    let mmj = mm.join("mm.json");
    let conn = "{Car}.car1.x -> {Cacc}.cacc2.x_prec";
    for v in ["nan", "NaN", "inf", "-inf"] {
        expect_input_error(
            &[
                "cosim",
                s(&mmj),
                "--attack",
                conn,
                "--attack-value",
                v,
                "--attack-time",
                "10",
            ],
            &["--attack-value", "finite"],
        );
    }
    expect_input_error(
        &[
            "cosim",
            s(&mmj),
            "--attack",
            &format!("{conn}; value=nan; time=10"),
        ],
        &["value=nan", "finite"],
    );
    expect_input_error(
        &[
            "cosim",
            s(&mmj),
            "--attack",
            conn,
            "--attack-value",
            "1",
            "--attack-time",
            "inf",
        ],
        &["--attack-time", "finite"],
    );
    expect_input_error(&["cosim", s(&mmj), "--end", "nan"], &["--end", "finite"]);
    expect_input_error(
        &["cosim", s(&mmj), "--fmus", "/nope"],
        &["/nope", "does not exist"],
    );

    // A typo in a connection's target instance.
    let text = std::fs::read_to_string(&mmj).expect("mm.json");
    assert!(text.contains("\"{Cacc}.cacc2.x_prec\""), "{text}");
    let typo = mm.join("typo.json");
    std::fs::write(
        &typo,
        text.replace("\"{Cacc}.cacc2.x_prec\"", "\"{Cacc}.cac2.x_prec\""),
    )
    .expect("write");
    expect_input_error(
        &["cosim", s(&typo)],
        &[
            "{Car}.car1.x -> {Cacc}.cac2.x_prec",
            "no instance {Cacc}.cac2",
            "did you mean `{Cacc}.cacc2`?",
            "{Leader}.leader",
        ],
    );
    // A parameter of an instance that nothing connects.
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["parameters"]["{Car}.car9.x0"] = 3.into();
    let lone = mm.join("lone.json");
    std::fs::write(&lone, v.to_string()).expect("write");
    expect_input_error(
        &["cosim", s(&lone)],
        &["{Car}.car9.x0", "no connected instance"],
    );
}

/// Issue 8, item 8: the FMU binary must be an x86-64 shared library that
/// exports the fmi2 functions; a text file is refused before anything is written.
#[test]
fn fmu_refuses_a_binary_that_is_no_fmi_library() {
    let dir = tmp();
    let props = dir.path().join("props.toml");
    std::fs::write(&props, "[a]\nb = 1\n").expect("write");
    let libc = [
        "/lib/x86_64-linux-gnu/libc.so.6",
        "/usr/lib/x86_64-linux-gnu/libc.so.6",
    ]
    .into_iter()
    .find(|p| Path::new(p).is_file())
    .expect("libc.so.6 (a shared library without fmi2 symbols)");
    let cases = [
        (s(&props).to_string(), "not an ELF file"),
        (libc.to_string(), "does not export fmi2Instantiate"),
    ];
    for (lib, needle) in cases {
        let out_fmu = dir.path().join("V.fmu");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_platoon"))
            .args(["fmu", "attack", "--out", s(&out_fmu)])
            .env("PLATOON_FMI_LIB", &lib)
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{lib}: {err}");
        assert!(
            err.contains(needle) && err.contains("PLATOON_FMI_LIB"),
            "{err}"
        );
        assert!(!out_fmu.exists(), "{lib}: an FMU was written");
    }
}

#[test]
fn fmu_start_values_are_checked_and_baked_in() {
    let dir = tmp();
    let a = dir.path().join("A.fmu");
    expect_input_error(
        &["fmu", "attack", "--out", s(&a), "--start", "kind=weekly"],
        &["kind=weekly", "periodic"],
    );
    expect_input_error(
        &["fmu", "attack", "--out", s(&a), "--start", "input=1"],
        &["`input` is not a parameter", "attack_value"],
    );
    expect_input_error(
        &[
            "fmu",
            "attack",
            "--out",
            s(&a),
            "--start",
            "attack_value=nan",
        ],
        &["attack_value=nan", "finite"],
    );
    ok(&[
        "fmu",
        "attack",
        "--out",
        s(&a),
        "--start",
        "kind=periodic",
        "--start",
        "period=2",
    ]);
    let u = platoon_fmi::import::fmu::unpack(&a, "A").expect("unpack");
    let start = |n: &str| u.md.var(n).and_then(|v| v.start.clone());
    assert_eq!(start("kind").as_deref(), Some("2"));
    assert_eq!(
        start("period").and_then(|p| p.parse::<f64>().ok()),
        Some(2.0)
    );
}

/// Issue 8, items 1 and 4 for cosim and fmu: `--csv` onto the multi-model (also
/// through a symlink) is refused, and a closed stdout is a quiet exit.
#[test]
fn cosim_keeps_its_inputs_and_a_closed_stdout_is_quiet() {
    let dir = tmp();
    let mm = export_nominal(dir.path());
    let mmj = mm.join("mm.json");
    let before = std::fs::read(&mmj).expect("mm.json");
    let link = dir.path().join("out.csv");
    std::os::unix::fs::symlink(&mmj, &link).expect("symlink");
    for csv in [&mmj, &link] {
        expect_input_error(
            &["cosim", s(&mmj), "--csv", s(csv)],
            &["--csv", "that is the multi-model"],
        );
    }
    let coe = mm.join("coe.json");
    expect_input_error(
        &["cosim", s(&mmj), "--coe", s(&coe), "--csv", s(&coe)],
        &["that is the --coe file"],
    );
    assert_eq!(std::fs::read(&mmj).expect("mm.json"), before);

    let fmu = dir.path().join("q.fmu");
    for args in [
        vec!["cosim", s(&mmj)],
        vec!["fmu", "attack", "--out", s(&fmu)],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_platoon"))
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
