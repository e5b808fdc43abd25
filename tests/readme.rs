//! The README's promises, checked: its scenario example loads, and the commands
//! it shows run with the exit codes it says.

use std::process::Command;

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

#[test]
fn the_scenario_example_is_a_valid_scenario() {
    let text = readme();
    let start = text.find("```toml\n").expect("a TOML example") + "```toml\n".len();
    let end = start + text[start..].find("```").unwrap();
    let toml = &text[start..end];
    let m = platoon_model::load("README.md", toml, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.cars.len(), 2);
    assert_eq!(m.properties.len(), 1);
    assert_eq!(m.limits, Some((-9.0, 5.0)));
    // The documented override forms work on it.
    for (k, v) in [
        ("attack1.value", "3"),
        ("h", "0.05"),
        ("car2.x0", "16"),
        ("gains.wn", "0.3"),
        ("attack1.value", "[0, 14]"),
    ] {
        platoon_model::load("README.md", toml, &[(k.into(), v.into())])
            .unwrap_or_else(|e| panic!("--set {k}={v}: {e}"));
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my.toml");
    std::fs::write(&file, toml).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(["simulate", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0) | Some(10)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_minimal_scenario_is_minimal() {
    let m = platoon_model::load("min.toml", "[followers]\ncount = 3\n", &[]).unwrap();
    assert_eq!((m.cars.len(), m.steps, m.h), (3, 1000, 0.1));
}

#[test]
fn the_worked_example_commands_say_what_the_readme_says() {
    let text = readme();
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_platoon"))
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (code, out) = run(&["simulate", "paper/speed-plus-permanent"]);
    assert_eq!(code, 10);
    let line = out.lines().find(|l| l.starts_with("collision")).unwrap();
    assert!(text.contains(line), "README shows: {line}");
    let (code, out) = run(&[
        "verify",
        "paper/acceleration-plus-permanent",
        "--set",
        "attack1.value=[0,1]",
    ]);
    assert_eq!(code, 0);
    assert!(text.contains(out.lines().next().unwrap()), "{out}");
    let (code, out) = run(&["threshold", "paper/acceleration-plus-permanent"]);
    assert_eq!(code, 0);
    assert!(text.contains(out.lines().next().unwrap()), "{out}");
    let (code, out) = run(&[
        "threshold",
        "paper/acceleration-minus-permanent",
        "--set",
        "attack1.value={ each_step = [-1, 0] }",
    ]);
    assert_eq!(code, 0);
    for line in out.lines().take(3) {
        assert!(text.contains(line), "README lacks: {line}");
    }
}

#[test]
fn the_paper_table_in_the_readme_is_what_platoon_paper_prints() {
    let text = readme();
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(["paper", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let out = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 13);
    for r in rows {
        assert!(text.contains(r), "README lacks the row: {r}");
    }
}
