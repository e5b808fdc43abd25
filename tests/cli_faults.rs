//! Bad input and faults (issue 8, items 1, 3, 4, 10, 11, 12, 13 and the
//! clearer messages): the built binary, as users and shells run it.

mod common;
use common::*;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCENARIO: &str = "h = 0.1\nT = 20\n[followers]\ncount = 3\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nattack_time = 10\nvalue = 2.5\n";

/// A temporary folder holding `s.toml` (the scenario above).
fn scenario_dir() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    std::fs::write(&s, SCENARIO).unwrap();
    (dir, s)
}

fn assert_refused_onto_input(o: &Out, input: &Path, what: &str) {
    assert_eq!(o.code, 2, "{what}: {}", o.stderr);
    assert!(
        o.stderr.contains("would destroy the input"),
        "{what}: {}",
        o.stderr
    );
    assert_eq!(
        std::fs::read_to_string(input).unwrap(),
        SCENARIO,
        "{what}: the input changed"
    );
}

// ---- 1. an output onto an input -------------------------------------------

#[test]
fn an_output_onto_an_input_is_refused_everywhere() {
    let (dir, s) = scenario_dir();
    let d = dir.path();
    let sa = path_arg(&s);
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate", sa, "--csv", sa],
        vec!["simulate", sa, "--json", sa],
        vec!["simulate", sa, "--csv", "./s.toml"],
        vec!["verify", sa, "--cex-csv", sa],
        vec!["sweep", sa, "--vary", "attack1.value=1,2", "--csv", sa],
        vec![
            "threshold",
            sa,
            "--vary",
            "gains.wn=0.2,0.3",
            "--csv",
            "s.toml",
        ],
    ];
    for args in &cases {
        let o = platoon_in(d, args);
        assert_refused_onto_input(&o, &s, &args.join(" "));
    }
    // Through a symlink, and onto --properties.
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&s, &link).unwrap();
    let o = platoon_in(d, &["simulate", sa, "--csv", "link.csv"]);
    assert_refused_onto_input(&o, &s, "through a symlink");
    let props = d.join("p.toml");
    let ptext = "[[property]]\nname = \"p\"\nformula = \"always gap.car1 > 0\"\n";
    std::fs::write(&props, ptext).unwrap();
    let o = platoon_in(
        d,
        &[
            "verify",
            "paper/nominal",
            "--properties",
            "p.toml",
            "--tube-csv",
            "p.toml",
        ],
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("--properties file"), "{}", o.stderr);
    assert_eq!(std::fs::read_to_string(&props).unwrap(), ptext);
    // Different files are fine.
    let o = platoon_in(d, &["simulate", sa, "--csv", "out.csv"]);
    assert!(o.code == 0 || o.code == 10, "{}", o.stderr);
    assert!(d.join("out.csv").is_file());
}

#[test]
fn cosim_and_fmu_refuse_an_output_onto_their_input() {
    let (dir, s) = scenario_dir();
    let d = dir.path();
    let mm = d.join("mm.json");
    std::fs::write(&mm, "{}").unwrap();
    let o = platoon_in(d, &["cosim", "mm.json", "--csv", "mm.json"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("would destroy the input"), "{}", o.stderr);
    assert_eq!(std::fs::read_to_string(&mm).unwrap(), "{}");
    let o = platoon_in(d, &["fmu", "platoon", path_arg(&s), "--out", "s.toml"]);
    assert_refused_onto_input(&o, &s, "fmu platoon");
}

// ---- 11. figures are .svg --------------------------------------------------

#[test]
fn figures_with_another_extension_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        vec!["simulate", "paper/nominal", "--plot", "map.png"],
        vec![
            "sweep",
            "paper/nominal",
            "--vary",
            "gains.wn=0.2",
            "--plot",
            "map.png",
        ],
        vec!["verify", "paper/nominal", "--tube-plot", "tube.pdf"],
        vec![
            "threshold",
            "paper/acceleration-plus-permanent",
            "--vary",
            "gains.wn=0.2",
            "--plot",
            "map",
        ],
    ] {
        let o = platoon_in(d, &args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains("SVG only"), "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains(".svg"), "{}", o.stderr);
    }
    assert_eq!(std::fs::read_dir(d).unwrap().count(), 0, "nothing written");
}

// ---- 12. one exit code for an output that cannot be written ----------------

#[test]
fn an_output_path_that_cannot_be_used_exits_2_in_every_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("file"), "x").unwrap();
    let bad = "no/such/folder/out.csv";
    let bad_svg = "no/such/folder/out.svg";
    for args in [
        vec!["simulate", "paper/nominal", "--csv", bad],
        vec!["simulate", "paper/nominal", "--plot", bad_svg],
        vec![
            "sweep",
            "paper/nominal",
            "--vary",
            "gains.wn=0.2",
            "--csv",
            bad,
        ],
        vec!["verify", "paper/speed-plus-permanent", "--cex-csv", bad],
        vec!["verify", "paper/nominal", "--tube-csv", bad],
        vec![
            "threshold",
            "paper/acceleration-plus-permanent",
            "--vary",
            "gains.wn=0.2",
            "--csv",
            bad,
        ],
        vec!["paper", "--out", "file/sub"],
        vec!["fmu", "attack", "--out", "no/such/folder/a.fmu"],
        vec!["cosim", "mm.json", "--csv", bad],
    ] {
        if args[0] == "cosim" {
            let o = platoon_in(d, &["fmu", "multimodel", "paper/nominal", "--out", "."]);
            assert_eq!(o.code, 0, "{}", o.stderr);
        }
        let o = platoon_in(d, &args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(
            o.stderr.contains("no/such/folder") || o.stderr.contains("file/sub"),
            "{args:?}: {}",
            o.stderr
        );
        assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    }
}

// ---- 10. atomic writes keep the mode; in place where no temporary file fits -

#[test]
fn an_atomic_write_keeps_the_files_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.csv");
    std::fs::write(&out, "old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    let o = platoon_in(
        dir.path(),
        &["simulate", "paper/nominal", "--csv", "trace.csv"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    assert!(std::fs::read_to_string(&out).unwrap().starts_with("time,"));
}

/// Runs platoon as an unprivileged user when we are root (root may create
/// files in any folder), else as ourselves.
fn unprivileged(dir: &Path, args: &[&str]) -> Out {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let mut c = if root {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]);
        c.arg(env!("CARGO_BIN_EXE_platoon"));
        c
    } else {
        Command::new(env!("CARGO_BIN_EXE_platoon"))
    };
    let o = c.args(args).current_dir(dir).output().unwrap();
    Out {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

#[test]
fn a_writable_file_in_a_read_only_folder_is_written_in_place() {
    use std::os::unix::fs::PermissionsExt;
    let base = tempfile::tempdir().unwrap();
    let dir = base.path().join("ro");
    std::fs::create_dir(&dir).unwrap();
    let out = dir.join("trace.csv");
    std::fs::write(&out, "old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o666)).unwrap();
    std::fs::set_permissions(base.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    let o = unprivileged(&dir, &["simulate", "paper/nominal", "--csv", "trace.csv"]);
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("time,"), "{}", &text[..text.len().min(40)]);
    assert_eq!(text.lines().count(), 1002);
    // A new file there still cannot be made: exit 2, naming it.
    let o = unprivileged(&dir, &["simulate", "paper/nominal", "--csv", "new.csv"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("new.csv"), "{}", o.stderr);
}

// ---- 3. interrupted writes leave no temporary file -------------------------

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n.ends_with(".partial"))
        .collect()
}

/// Starts a large write (about 290 MB of CSV), sends `signal` once its
/// temporary file exists, and returns the exit code.
fn interrupt_a_large_write(signal: &str) -> (i32, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args([
            "simulate",
            "paper/nominal",
            "--set",
            "h=0.001",
            "--set",
            "T=1000",
            "--csv",
            "big.csv",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while temporaries(dir.path()).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its write began"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no temporary file");
        std::thread::sleep(Duration::from_millis(5));
    }
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let code = child.wait().unwrap().code().unwrap_or(-1);
    (code, dir)
}

#[test]
fn sigint_and_sigterm_remove_the_temporary_file() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let (got, dir) = interrupt_a_large_write(signal);
        assert_eq!(got, code, "SIG{signal}");
        assert_eq!(temporaries(dir.path()), Vec::<String>::new(), "SIG{signal}");
        assert!(!dir.path().join("big.csv").exists(), "SIG{signal}");
    }
}

// ---- 4. a closed stdout is a quiet exit ------------------------------------

/// Runs platoon with its stdout a pipe whose reader is already gone.
fn closed_stdout(dir: &Path, args: &[&str]) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (child.wait().unwrap().code().unwrap_or(-1), err)
}

#[test]
fn a_closed_stdout_is_a_quiet_exit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (code, err) = closed_stdout(d, &["fmu", "attack", "--out", "q.fmu"]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert!(d.join("q.fmu").is_file());
    let (code, err) = closed_stdout(d, &["fmu", "multimodel", "paper/nominal", "--out", "mm"]);
    assert_eq!((code, err.as_str()), (0, ""));
    let (code, err) = closed_stdout(
        d,
        &["cosim", "mm/mm.json", "--coe", "mm/coe.json", "--end", "2"],
    );
    assert_eq!((code, err.as_str()), (0, ""));
    for args in [
        vec!["specs"],
        vec!["specs", "paper/nominal"],
        vec!["--help"],
        vec!["verify", "paper/nominal"],
        vec!["threshold", "paper/acceleration-plus-permanent"],
        vec!["sweep", "paper/nominal", "--vary", "gains.wn=0.1,0.2"],
        vec!["paper", "--out", "study"],
    ] {
        let (code, err) = closed_stdout(d, &args);
        assert_eq!((code, err.as_str()), (0, ""), "{args:?}");
    }
    // The verdict still decides the exit code.
    let (code, err) = closed_stdout(d, &["simulate", "paper/speed-plus-permanent"]);
    assert_eq!((code, err.as_str()), (10, ""));
    assert!(temporaries(d).is_empty());
}

// ---- 13. a collision is a collision, also when the run then diverges -------

#[test]
fn a_gap_of_minus_infinity_is_a_collision() {
    let o = platoon(&[
        "simulate",
        "paper/acceleration-plus-permanent",
        "--set",
        "attack1.value=3.5e38",
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("collision  YES at t = 10.5 s (step 105), 0.5 s after the attack started: car2 hit car1 (gap -inf m)"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("diverged   at t = 10.5 s (gap.car2 = -inf)"),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "simulate",
        "paper/acceleration-plus-permanent",
        "--set",
        "attack1.value=3.5e38",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 10);
    let v = json(&o);
    assert_eq!(v["summary"]["diverged"]["signal"], "gap.car2");
    assert_eq!(v["summary"]["collision"]["step"], 105);
}

// ---- clearer messages -------------------------------------------------------

#[test]
fn messages_say_what_is_wrong() {
    let (dir, _) = scenario_dir();
    let d = dir.path();
    // A negative timeout reaches the validator.
    let o = platoon(&["verify", "paper/nominal", "--timeout", "-1"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("give a positive, finite number of seconds"),
        "{}",
        o.stderr
    );
    assert!(!o.stderr.contains("unexpected argument"), "{}", o.stderr);
    // A directory as the scenario.
    let o = platoon_in(d, &["simulate", "."]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains(".: is a directory"), "{}", o.stderr);
    // T and horizon both given: both named, with their lines.
    std::fs::write(
        d.join("th.toml"),
        "T = 100\nh = 0.1\nhorizon = 50\n[followers]\ncount = 3\n",
    )
    .unwrap();
    let o = platoon_in(d, &["simulate", "th.toml"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("th.toml:3:1: both `T` (line 1) and `horizon` (line 3) are given"),
        "{}",
        o.stderr
    );
    // A 100 kB --set key is not echoed in full.
    let key = "k".repeat(100_000);
    for set in [format!("{key}=1"), format!("attack1.{key}=1"), key.clone()] {
        let o = platoon(&["simulate", "paper/nominal", "--set", &set]);
        assert_eq!(o.code, 2);
        assert!(o.stderr.len() < 2_000, "{} bytes", o.stderr.len());
        assert!(o.stderr.contains("characters)"), "{}", o.stderr);
    }
    // Nor a huge --vary key or property name.
    for args in [
        vec!["sweep", "paper/nominal", "--vary", &key],
        vec!["simulate", "paper/nominal", "--property", &key],
    ] {
        let o = platoon(&args);
        assert_eq!(o.code, 2);
        assert!(o.stderr.len() < 4_000, "{} bytes", o.stderr.len());
    }
}

// ---- README and help: every --help states exit codes and the output rule ---

#[test]
fn every_help_states_the_exit_codes_and_the_output_rule() {
    for cmd in [
        "simulate",
        "sweep",
        "verify",
        "threshold",
        "paper",
        "fmu",
        "cosim",
        "specs",
    ] {
        let o = platoon(&[cmd, "--help"]);
        assert_eq!(o.code, 0, "{cmd}");
        let words = o.stdout.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(words.contains("Exit codes: 0 "), "{cmd}: {}", o.stdout);
        assert!(words.contains(" 2 "), "{cmd}");
        if cmd != "specs" {
            let short = platoon(&[cmd, "-h"]);
            // Help text wraps with the terminal's width: compare words.
            let words = short
                .stdout
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ");
            assert!(
                words.contains("when its path cannot be used"),
                "{cmd} -h: {}",
                short.stdout
            );
        }
    }
    let o = platoon(&["--help"]);
    let words = o.stdout.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(words.contains("Exit codes: 0 holds / proved, 10 violated / refuted"));
}
