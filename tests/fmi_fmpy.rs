//! Every FMU `platoon fmu` writes passes FMPy's validation (schema, variable
//! names, ModelStructure, start values, causality/variability/initial) and
//! simulates under FMPy (fixed step 0.1 s) to the same numbers as `platoon
//! simulate` of the same scenario.

#[path = "fmi/common.rs"]
mod common;

use common::*;
use platoon_model::Model;
use serde_json::json;
use std::path::Path;

fn model(scenario: &Path) -> Model {
    let text = std::fs::read_to_string(scenario).expect("scenario");
    platoon_model::load(s(scenario), &text, &[]).expect("load")
}

fn column(trace: &platoon_sim::Trace, name: &str) -> Vec<f64> {
    trace
        .column(name)
        .unwrap_or_else(|| panic!("no trace column {name}"))
}

#[test]
fn fmpy_validates_and_simulates_every_exported_fmu() {
    let Some(py) = python() else { return };
    let dir = tmp();
    let d = dir.path();
    let fmu = |name: &str| d.join(name);
    ok(&["fmu", "attack", "--out", s(&fmu("Attack.fmu"))]);
    ok(&["fmu", "unit", "leader", "--out", s(&fmu("Leader.fmu"))]);
    ok(&["fmu", "unit", "car", "--out", s(&fmu("Car.fmu"))]);
    ok(&["fmu", "unit", "cacc", "--out", s(&fmu("Cacc.fmu"))]);
    let paper = root().join("specs/paper/position-minus-permanent.toml");
    ok(&["fmu", "platoon", s(&paper), "--out", s(&fmu("Platoon.fmu"))]);
    let periodic = root().join("specs/conformance/acc_C1C2_period.toml");
    ok(&[
        "fmu",
        "platoon",
        s(&periodic),
        "--set",
        "attack1.value=-5",
        "--out",
        s(&fmu("Periodic.fmu")),
    ]);

    // The attacked scenario whose units we run one at a time under FMPy.
    let m = model(&periodic);
    let trace = record(&periodic, &[]);
    let name = |o: u32| m.output_name(o as usize);
    let cacc2_inputs: serde_json::Map<String, serde_json::Value> = platoon_model::CACC_INPUTS
        .iter()
        .zip(m.caccs[1].inputs)
        .map(|(port, src)| (port.to_string(), json!(column(&trace, &name(src)))))
        .collect();
    let attack_input = name(m.attacks[0].input);
    let jobs = json!({ "jobs": [
        { "fmu": fmu("Platoon.fmu"), "out": d.join("platoon.csv"), "stop_time": 100.0, "step": 0.1 },
        { "fmu": fmu("Platoon.fmu"), "out": d.join("longer.csv"), "stop_time": 120.0, "step": 0.1 },
        { "fmu": fmu("Periodic.fmu"), "out": d.join("periodic.csv"), "stop_time": 100.0, "step": 0.1,
          "start_values": { "attack1.value": -9.0 } },
        { "fmu": fmu("Leader.fmu"), "out": d.join("leader.csv"), "stop_time": 100.0, "step": 0.1 },
        { "fmu": fmu("Car.fmu"), "out": d.join("car.csv"), "stop_time": 100.0, "step": 0.1,
          "start_values": { "x0": 15.0, "v0": 5.0 },
          "inputs": { "accel": column(&trace, &name(m.car_accel[1])) } },
        { "fmu": fmu("Cacc.fmu"), "out": d.join("cacc.csv"), "stop_time": 100.0, "step": 0.1,
          "start_values": { "precision": 2 },
          "inputs": cacc2_inputs },
        { "fmu": fmu("Attack.fmu"), "out": d.join("attack.csv"), "stop_time": 100.0, "step": 0.1,
          "start_values": { "kind": 2, "attack_value": -9.0, "attack_time": 10.0, "period": 1.5 },
          "inputs": { "input": column(&trace, &attack_input) } },
    ]});
    let job_file = d.join("jobs.json");
    std::fs::write(&job_file, jobs.to_string()).expect("jobs");
    let script = root().join("tests/fmi/fmpy_check.py");
    let out = run_python(&py, &[s(&script), s(&job_file)]);
    let problems: serde_json::Value =
        serde_json::from_str(out.lines().last().unwrap_or("{}")).expect("problems json");
    for (f, p) in problems.as_object().expect("object") {
        assert_eq!(p, &json!([]), "fmpy validate {f}");
    }
    assert_eq!(problems.as_object().map(|o| o.len()), Some(6));

    // A stop time past the scenario's horizon extends it (the attack stays on).
    let longer = Csv::read(&d.join("longer.csv"));
    assert_eq!(longer.rows.len(), 1201);
    let active = longer.col("attack1.active");
    assert_eq!(active[1200], 1.0);

    // The whole scenario: every trace column.
    let paper_trace = record(&paper, &[]);
    let csv = Csv::read(&d.join("platoon.csv"));
    assert_eq!(csv.rows.len(), 1001);
    for c in ["leader.x", "car3.x", "attack1.output"] {
        let first: Vec<f64> = longer.col(c)[..1001].to_vec();
        assert_eq!(max_diff(c, &first, &csv.col(c)), 0.0, "{c}");
    }
    assert_eq!(csv.header.len(), paper_trace.columns.len());
    for c in &paper_trace.columns {
        let dd = max_diff(c, &csv.col(c), &column(&paper_trace, c));
        assert!(dd <= 1e-12, "platoon FMU {c}: {dd}");
    }
    // Its parameters: exported with value -5, run with -9 = the scenario as written.
    let csv = Csv::read(&d.join("periodic.csv"));
    for c in &trace.columns {
        let dd = max_diff(c, &csv.col(c), &column(&trace, c));
        assert!(dd <= 1e-12, "periodic platoon FMU {c}: {dd}");
    }

    // Units one at a time, inputs from the simulator's trace.
    let leader = Csv::read(&d.join("leader.csv"));
    for (port, col) in [("x", "leader.x"), ("v", "leader.v"), ("a", "leader.a")] {
        let dd = max_diff(col, &leader.col(port), &column(&trace, col));
        assert!(dd <= 1e-12, "leader FMU {port}: {dd}");
    }
    let car = Csv::read(&d.join("car.csv"));
    for (port, col) in [("x", "car2.x"), ("v", "car2.v")] {
        let dd = max_diff(col, &car.col(port), &column(&trace, col));
        assert!(dd <= 1e-12, "car FMU {port}: {dd}");
    }
    let cacc = Csv::read(&d.join("cacc.csv"));
    let dd = max_diff(
        "cacc2",
        &cacc.col("accdes"),
        &column(&trace, "cacc2.accdes"),
    );
    assert!(dd <= 1e-12, "cacc FMU accdes: {dd}");
    let attack = Csv::read(&d.join("attack.csv"));
    let expected = column(&trace, "attack1.output");
    let dd = max_diff("attack", &attack.col("output"), &expected);
    assert!(dd <= 1e-12, "attack FMU output: {dd}");
    // And the attack did something: output_{k+1} = input_k - 9 while active.
    let input = column(&trace, &attack_input);
    let active = (0..1000)
        .filter(|&k| (expected[k + 1] - (input[k] - 9.0)).abs() < 1e-9)
        .count();
    assert!((400..=500).contains(&active), "{active} active steps");
}

/// Our attack FMU in place of the authors' two attack FMUs, inside their
/// multi-models, under an FMPy-driven Jacobi master (tests/fmi/fmpy_master.py):
/// Maestro's results within 1e-12. And the periodic one holds its baked-in
/// start values in its binary (FMPy's simulate_fmu sets only what it is given).
#[test]
fn our_attack_fmu_drops_into_the_authors_multimodels_under_fmpy() {
    let Some(py) = python() else { return };
    let dir = tmp();
    let p = pisa();
    let fmus = drop_in_folder(dir.path());
    let master = root().join("tests/fmi/fmpy_master.py");
    for name in PISA.iter().filter(|n| **n != "standardplatooning") {
        let out = dir.path().join(format!("{name}.csv"));
        let mm = p.join(name).join("mm.json");
        run_python(
            &py,
            &[
                s(&master),
                s(&mm),
                s(&p.join("coe.json")),
                s(&fmus),
                s(&out),
            ],
        );
        let maestro = Csv::read(&p.join(name).join("outputs.csv"));
        let ours = Csv::read(&out);
        let d = worst_against_maestro(name, &ours, &maestro);
        eprintln!("FMPy master, our attack FMU in {name}: worst difference {d:e}");
    }

    let maestro = Csv::read(&p.join("acc_C1C2_period/outputs.csv"));
    let input = maestro.col("{Controller1}.Controller1.accdes");
    let jobs = json!({ "jobs": [
        { "fmu": fmus.join("Attack_fmu.fmu"), "out": dir.path().join("alone.csv"),
          "stop_time": 100.0, "step": 0.1,
          "start_values": { "attack_value": -9.0, "attack_time": 10.0 },
          "inputs": { "input": input } },
    ]});
    let job_file = dir.path().join("jobs.json");
    std::fs::write(&job_file, jobs.to_string()).expect("jobs");
    let out = run_python(
        &py,
        &[s(&root().join("tests/fmi/fmpy_check.py")), s(&job_file)],
    );
    let problems: serde_json::Value =
        serde_json::from_str(out.lines().last().unwrap_or("{}")).expect("problems json");
    for (f, pr) in problems.as_object().expect("object") {
        assert_eq!(pr, &json!([]), "fmpy validate {f}");
    }
    let alone = Csv::read(&dir.path().join("alone.csv"));
    let d = worst_diff(
        "output",
        &alone.col("output"),
        &maestro.col("{Attack}.Attack.output"),
    );
    assert!(d <= 1e-12, "the periodic drop-in alone under FMPy: {d}");
}
