//! Per-step cost of an attack unit under our Maestro-like master: our Attack
//! FMU (Rust cdylib), a PythonFMU attack FMU (tests/fmi/PyAttack.py, built
//! here if Python has PythonFMU), and the native automaton the master runs for
//! `--attack`. Each FMU instance has its output wired to its own input, so a
//! step is what the master does per unit: fmi2SetReal, fmi2DoStep, fmi2GetReal.
//! The FMPy side is tests/fmi/fmpy_bench.py.

use platoon_fmi::import::{self, Coe, Column, Cosim, MultiModel, Sink};
use platoon_fmi::{package, spec};
use platoon_model::attack::{AttackKind, AttackSemantics, Automaton, Timing};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn main() {
    divan::main();
}

struct Discard;

impl Sink for Discard {
    fn header(&mut self, _: &[Column]) -> Result<(), platoon_fmi::Error> {
        Ok(())
    }
    fn row(&mut self, _: f64, _: f64, _: &[f64]) -> Result<(), platoon_fmi::Error> {
        Ok(())
    }
}

fn workdir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().expect("temp dir"))
        .path()
}

fn self_loop(fmu: &str, extra: &str) -> Cosim {
    let text = format!(
        r#"{{"fmus": {{"{{A}}": "{fmu}"}},
            "connections": {{"{{A}}.a.output": ["{{A}}.a.input"]}},
            "parameters": {{"{{A}}.a.attack_time": 0.0, "{{A}}.a.attack_value": 1.0,
                            "{{A}}.a.step_size": 0.1 {extra}}}}}"#
    );
    let mm = MultiModel::parse(&text, "bench").expect("mm");
    let coe = Coe {
        start: 0.0,
        end: 1e7,
        h: 0.1,
    };
    let mut c = Cosim::load(&mm, workdir(), None, coe, &[], false).expect("load");
    c.initialize(&mut Discard).expect("init");
    c
}

#[divan::bench]
fn our_attack_fmu_under_our_master(b: divan::Bencher) {
    let out = workdir().join("Attack.fmu");
    let lib = package::locate_library().expect("libplatoon_fmi.so");
    package::write_fmu(&spec::attack(), "Attack", &lib, &out).expect("write");
    let mut c = self_loop("Attack.fmu", "");
    b.bench_local(|| c.step(&mut Discard).expect("step"));
}

#[divan::bench]
fn native_attack_automaton(b: divan::Bencher) {
    let mut a = Automaton::new(Timing {
        kind: AttackKind::Permanent,
        semantics: AttackSemantics::AuthorsFmu,
        attack_time: 0.0,
        period: 1.5,
        end: 1e9,
        h: 0.1,
    });
    let mut x = 0.0f64;
    b.bench_local(|| {
        let active = a.tick();
        x = platoon_model::step::alter(divan::black_box(&x), active.then_some(1.0));
        x
    });
}

fn python_fmu() -> Option<(PathBuf, String)> {
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fmi/PyAttack.py");
    let built = Command::new(&py)
        .args(["-m", "pythonfmu", "build", "-f"])
        .arg(&script)
        .arg("-d")
        .arg(workdir())
        .output()
        .ok()?;
    if !built.status.success() {
        return None;
    }
    let lib = Command::new(&py)
        .args([
            "-c",
            "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('INSTSONAME')))",
        ])
        .output()
        .ok()?;
    Some((
        workdir().join("PyAttack.fmu"),
        String::from_utf8_lossy(&lib.stdout).trim().to_string(),
    ))
}

#[divan::bench]
fn python_attack_fmu_under_our_master(b: divan::Bencher) {
    let Some((_fmu, libpython)) = python_fmu() else {
        eprintln!("python_attack_fmu_under_our_master: skipped (no Python with PythonFMU)");
        return;
    };
    // Kept for the whole process: the FMU resolves its Python symbols against it.
    let pre = import::preload(Path::new(&libpython)).expect("preload libpython");
    std::mem::forget(pre);
    let mut c = self_loop("PyAttack.fmu", "");
    b.bench_local(|| c.step(&mut Discard).expect("step"));
}

/// `platoon cosim` of the authors' 8-FMU multi-model with their own FMUs
/// (../shared/conformance/pisa-maestro, xprec_SC_inf): one 100 s run, loading
/// and unpacking included. The FMPy side: tests/fmi/fmpy_master.py.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn authors_multimodel_per_100s_run(b: divan::Bencher) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/conformance/pisa-maestro");
    let Ok(text) = std::fs::read_to_string(dir.join("xprec_SC_inf/mm.json")) else {
        eprintln!("skipped: no {}", dir.display());
        return;
    };
    let mm = MultiModel::parse(&text, "mm.json").expect("mm");
    let mm_dir = dir.join("xprec_SC_inf");
    let fmus = dir.join("fmus");
    b.bench_local(|| {
        let mut c =
            Cosim::load(&mm, &mm_dir, Some(&fmus), Coe::default(), &[], false).expect("load");
        c.run(&mut Discard).expect("run")
    });
}
