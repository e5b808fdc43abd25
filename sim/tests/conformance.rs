//! Our model is the authors' model: the 8 INTO-CPS Maestro traces, every x,
//! speed and accdes column of every row, within 1e-9 (xprec_SC_inf: 1e-5, one
//! float32 rounding tie).

use platoon_sim::maestro::our_column as ours;
use platoon_sim::record;
use platoon_testkit::compare::assert_close;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// One compared column: its name, our values and the Maestro values, row by row.
#[derive(Clone)]
struct Pair {
    name: String,
    ours: Vec<f64>,
    theirs: Vec<f64>,
}

/// Our trace of `specs/conformance/<name>.toml` and the authors' Maestro CSV,
/// paired column by column (time first).
fn pairs(name: &str) -> Vec<Pair> {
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
    let rows: Vec<Vec<f64>> = lines
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1001, "{name}");
    assert_eq!(trace.rows(), 1001, "{name}");
    let pair = |name: String, i: usize, j: usize| Pair {
        name,
        ours: (0..rows.len()).map(|r| trace.row(r)[j]).collect(),
        theirs: rows.iter().map(|f| f[i]).collect(),
    };
    let mut out = vec![pair("time".into(), 0, 0)];
    for (i, c) in header.iter().enumerate() {
        if let Some(o) = ours(c) {
            let j = trace
                .column_index(&o)
                .unwrap_or_else(|| panic!("{name}: no column {o}"));
            out.push(pair(o, i, j));
        }
    }
    // x, speed and accdes of every unit must be compared.
    let compared = out
        .iter()
        .filter(|p| p.name.ends_with(".x") || p.name.ends_with(".v") || p.name.ends_with(".accdes"))
        .count();
    assert_eq!(compared, 4 * 2 + 3, "{name}");
    out
}

/// Every pair within `tol` (time within 1e-9), NaN-safe: a non-finite value fails.
fn compare(name: &str, pairs: &[Pair], tol: f64) {
    for p in pairs {
        let tol = if p.name == "time" { 1e-9 } else { tol };
        assert_close(&format!("{name}: {}", p.name), &p.ours, &p.theirs, tol);
    }
}

fn check(name: &str, tol: f64) {
    compare(name, &pairs(name), tol);
}

/// The comparison cannot be fooled by a NaN: one injected into any compared
/// column, on either side, fails it (a fold with `e > worst` would pass).
#[test]
fn a_nan_in_any_compared_column_fails() {
    let clean = pairs("acc_SC_period");
    compare("clean", &clean, 1e-9);
    for k in 0..clean.len() {
        for side in 0..2 {
            let mut bad = clean.clone();
            let col = if side == 0 {
                &mut bad[k].ours
            } else {
                &mut bad[k].theirs
            };
            col[500] = f64::NAN;
            let failed = std::panic::catch_unwind(|| compare("nan", &bad, 1e-9)).is_err();
            assert!(failed, "a NaN in {} (side {side}) passed", clean[k].name);
        }
    }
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
