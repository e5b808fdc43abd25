//! Helpers shared by the tests/fmi_*.rs integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn platoon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(args)
        .output()
        .expect("run platoon")
}

/// Runs platoon and insists on exit 0.
pub fn ok(args: &[&str]) -> String {
    let out = platoon(args);
    assert!(
        out.status.success(),
        "platoon {args:?} failed ({:?}):\n{}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("platoon-fmi-test-")
        .tempdir()
        .expect("temp dir")
}

pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `platoon simulate`'s trace of a scenario file (the simulator's recorder).
pub fn record(scenario: &Path, sets: &[(&str, &str)]) -> platoon_sim::Trace {
    let text = std::fs::read_to_string(scenario).expect("scenario");
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let m = platoon_model::load(s(scenario), &text, &sets).expect("load scenario");
    platoon_sim::record(&m, false).expect("simulate").0
}

/// A CSV as header and columns of numbers (true/false as 1/0).
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(|c| c.trim_matches('"').to_string())
            .collect();
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        Csv { header, rows }
    }

    pub fn col(&self, name: &str) -> Vec<f64> {
        let c = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows
            .iter()
            .map(|r| match r[c].as_str() {
                "true" | "True" => 1.0,
                "false" | "False" => 0.0,
                x => x.parse().unwrap_or_else(|_| panic!("{name}: `{x}`")),
            })
            .collect()
    }

    pub fn text_col(&self, name: &str) -> Vec<String> {
        let c = self.header.iter().position(|h| h == name).expect(name);
        self.rows.iter().map(|r| r[c].clone()).collect()
    }
}

/// Largest |a - b| over two equally long series (panics on length mismatch, and
/// on a NaN or infinite value on either side: `f64::max` would skip a NaN).
pub fn max_diff(what: &str, a: &[f64], b: &[f64]) -> f64 {
    platoon_testkit::compare::max_abs_diff(what, a, b).diff
}

/// The trace column an INTO-CPS column `{Key}.instance.port` of our multi-model is.
pub fn trace_name(col: &str) -> String {
    let rest = col.split_once("}.").map_or(col, |x| x.1);
    rest.to_string()
}

/// Python with FMPy (and PythonFMU), or None when the user asked to skip.
///
/// Absent Python/FMPy is a failure with instructions, unless
/// PLATOON_SKIP_PYTHON_TESTS=1 is set outside CI (CI always runs these).
pub fn python() -> Option<String> {
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import fmpy, pythonfmu"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return Some(py);
    }
    let skip = std::env::var("PLATOON_SKIP_PYTHON_TESTS").is_ok_and(|v| v == "1");
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false");
    if skip && !ci {
        eprintln!("skipped: no FMPy/PythonFMU for `{py}` (PLATOON_SKIP_PYTHON_TESTS=1)");
        return None;
    }
    panic!(
        "these tests need Python 3 with FMPy and PythonFMU (`{py} -c 'import fmpy, pythonfmu'` failed): \
         run `bash .ci/fmi-setup.sh` (pip install fmpy pythonfmu), or set PLATOON_SKIP_PYTHON_TESTS=1 to skip them locally"
    );
}

pub fn run_python(py: &str, args: &[&str]) -> String {
    let out = Command::new(py).args(args).output().expect("run python");
    assert!(
        out.status.success(),
        "{py} {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// libpython for `--preload` (PythonFMU binaries need it loaded globally).
pub fn libpython(py: &str) -> String {
    run_python(
        py,
        &[
            "-c",
            "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('INSTSONAME')))",
        ],
    )
    .trim()
    .to_string()
}

/// Largest |a - b| over two equally long series, NaN when any difference is
/// NaN or infinite (so `assert!(d <= tol)` fails on it).
pub fn worst_diff(what: &str, a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: {} vs {} rows", a.len(), b.len());
    let mut worst: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        let e = (x - y).abs();
        if !e.is_finite() {
            return f64::NAN;
        }
        worst = worst.max(e);
    }
    worst
}

/// The authors' Maestro results and FMUs: `../shared/conformance/pisa-maestro`
/// beside the repository (CI clones the repository beside a copy of shared/).
pub fn pisa() -> PathBuf {
    let dir = root().join("../shared/conformance/pisa-maestro");
    assert!(
        dir.join("fmus/LeadCar.fmu").is_file(),
        "the authors' fixtures are missing: expected {} (shared/ beside the repository)",
        dir.display()
    );
    dir
}

/// The 8 multi-models of the authors' repository.
pub const PISA: [&str; 8] = [
    "standardplatooning",
    "acc_C1C2_inf",
    "acc_C1C2_period",
    "acc_SC_period",
    "acc_SC_inf",
    "acc_LC_period",
    "xprec_LC_period",
    "xprec_SC_inf",
];

/// Every column and row of Maestro's `outputs.csv` against ours (same column
/// names); the worst difference (NaN if any value is not finite).
pub fn worst_against_maestro(what: &str, ours: &Csv, maestro: &Csv) -> f64 {
    assert_eq!(ours.rows.len(), maestro.rows.len(), "{what}: rows");
    assert_eq!(
        ours.text_col("time"),
        maestro.text_col("time"),
        "{what}: accumulated time as Maestro prints it"
    );
    let mut worst: f64 = 0.0;
    for col in maestro.header.iter() {
        let d = worst_diff(col, &ours.col(col), &maestro.col(col));
        assert!(d <= 1e-12, "{what}: {col} differs from Maestro by {d}");
        worst = worst.max(d);
    }
    worst
}

/// `platoon` with its exit code, stdout and stderr.
pub fn platoon_code(args: &[&str]) -> (Option<i32>, String, String) {
    let out = platoon(args);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The authors' FMUs with our attack FMU written as their two attack FMUs.
pub fn drop_in_folder(dir: &Path) -> PathBuf {
    let d = dir.join("fmus");
    std::fs::create_dir_all(&d).expect("mkdir");
    for entry in std::fs::read_dir(pisa().join("fmus")).expect("fmus") {
        let path = entry.expect("entry").path();
        let name = path.file_name().expect("name").to_owned();
        if !name.to_string_lossy().starts_with("Attack") {
            std::fs::copy(&path, d.join(name)).expect("copy");
        }
    }
    ok(&["fmu", "attack", "--out", s(&d.join("Attack_fmu_inf.fmu"))]);
    ok(&[
        "fmu",
        "attack",
        "--out",
        s(&d.join("Attack_fmu.fmu")),
        "--start",
        "kind=periodic",
        "--start",
        "period=1.5",
    ]);
    d
}
