//! Our model is the authors' model: the 8 INTO-CPS Maestro traces, every x,
//! speed and accdes column of every row, within 1e-9 (xprec_SC_inf: 1e-5, one
//! float32 rounding tie).

use platoon_sim::maestro::our_column as ours;
use platoon_sim::record;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn check(name: &str, tol: f64) {
    let spec = root()
        .join("specs/conformance")
        .join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&spec).unwrap();
    let model = platoon_model::load(&spec.display().to_string(), &text, &[]).unwrap();
    let (trace, _) = record(&model, false).unwrap();
    let csv = std::fs::read_to_string(
        root()
            .join("tests/data/pisa-maestro")
            .join(name)
            .join("outputs.csv"),
    )
    .unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let map: Vec<(usize, usize, String)> = header
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let o = ours(c)?;
            let j = trace
                .column_index(&o)
                .unwrap_or_else(|| panic!("{name}: no column {o}"));
            Some((i, j, o))
        })
        .collect();
    // x, speed and accdes of every unit must be compared.
    let compared = map
        .iter()
        .filter(|(_, _, o)| o.ends_with(".x") || o.ends_with(".v") || o.ends_with(".accdes"))
        .count();
    assert_eq!(compared, 4 * 2 + 3, "{name}");
    let mut rows = 0;
    let mut worst = (0.0f64, String::new(), 0.0);
    for (r, line) in lines.enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let ours = trace.row(r);
        assert!((ours[0] - f[0]).abs() < 1e-9, "{name}: time row {r}");
        for (i, j, o) in &map {
            let e = (ours[*j] - f[*i]).abs();
            if e > worst.0 {
                worst = (e, o.clone(), f[0]);
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 1001, "{name}");
    assert_eq!(trace.rows(), 1001, "{name}");
    assert!(
        worst.0 <= tol,
        "{name}: {} differs by {:e} at t = {}",
        worst.1,
        worst.0,
        worst.2
    );
}

#[test]
fn standardplatooning() {
    check("standardplatooning", 1e-9);
}
#[test]
fn acc_c1c2_inf() {
    check("acc_C1C2_inf", 1e-9);
}
#[test]
fn acc_c1c2_period() {
    check("acc_C1C2_period", 1e-9);
}
#[test]
fn acc_sc_period() {
    check("acc_SC_period", 1e-9);
}
#[test]
fn acc_sc_inf() {
    check("acc_SC_inf", 1e-9);
}
#[test]
fn acc_lc_period() {
    check("acc_LC_period", 1e-9);
}
#[test]
fn xprec_lc_period() {
    check("xprec_LC_period", 1e-9);
}
#[test]
fn xprec_sc_inf() {
    check("xprec_SC_inf", 1e-5);
}
