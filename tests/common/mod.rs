//! What the CLI tests share: running the built binary, reading what it writes.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A finished `platoon` run.
pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `platoon ARGS` in `dir`.
pub fn platoon_in(dir: &Path, args: &[&str]) -> Out {
    let out = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the platoon binary runs");
    Out {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `platoon ARGS` in the repository (so `specs/...` paths resolve).
pub fn platoon(args: &[&str]) -> Out {
    platoon_in(&root(), args)
}

pub fn path_arg(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}

/// The whole text as one JSON document (fails on anything else in it).
pub fn parse_json(s: &str) -> Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not one JSON document ({e}):\n{s}"))
}

/// The whole of stdout as one JSON document.
pub fn json(o: &Out) -> Value {
    parse_json(&o.stdout)
}

/// (header, rows) of a CSV of numbers, `#` comment lines skipped.
pub fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or_else(|_| panic!("not a number: {v}")))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Runs `platoon args`, which must refuse its input (exit 2) with every
/// one of `needles` in its error.
pub fn assert_refused(args: &[&str], needles: &[&str]) {
    let o = platoon(args);
    assert_eq!(o.code, 2, "{args:?}: {}{}", o.stdout, o.stderr);
    for n in needles {
        assert!(o.stderr.contains(n), "{args:?}: no `{n}` in {}", o.stderr);
    }
}
