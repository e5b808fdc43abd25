//! The README's promises, checked: its scenario example loads, and the commands
//! it shows run with the exit codes it says.
//!
//! The numbers compared here (the paper table's 5.8824 and 8.2 s, the cars
//! involved, the heat map's counts) are the tool's own outputs pasted into the
//! README: these tests keep the README a faithful snapshot of what the tool
//! prints, they do not check the model against independent facts. Those
//! independent checks are the authors' Maestro CSVs (tests/cli_simulate.rs)
//! and the analytic synchronous thresholds 6 / 1.2 / 15 (tests/cli_paper.rs).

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

/// The README's text with line breaks as spaces (sentences wrap).
fn flat(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn the_minimal_scenario_is_minimal_and_said_not_to_be_the_authors() {
    let m = platoon_model::load("min.toml", "[followers]\ncount = 3\n", &[]).unwrap();
    assert_eq!((m.cars.len(), m.steps, m.h), (3, 1000, 0.1));
    // Not the authors' setup, as the README says: f64 controllers, other starts.
    let text = flat(&readme());
    assert!(
        text.contains("`[followers] count = 3` is a valid scenario, but not the authors' setup")
    );
    assert_eq!(m.precision.name(), "f64");
    let nominal = std::process::Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args(["specs", "paper/nominal"])
        .output()
        .unwrap();
    let nominal = String::from_utf8_lossy(&nominal.stdout);
    assert!(nominal.contains("precision = \"f32-cacc\""), "{nominal}");
    assert!(text.contains("An `[[attack]]` needs `on`, `attack_time` and `value`"));
    let e = platoon_model::load(
        "a.toml",
        "[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nvalue = 1\n",
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("attack_time"), "{e}");
}

#[test]
fn the_conformance_command_names_its_csv_file() {
    let text = readme();
    assert!(
        !text.contains(".toml --csv`"),
        "a --csv without a file name"
    );
    assert!(text.contains("`platoon simulate specs/conformance/<name>.toml --csv out.csv`"));
}

#[test]
fn the_heat_map_example_says_what_it_prints() {
    let text = flat(&readme());
    let o = Command::new(env!("CARGO_BIN_EXE_platoon"))
        .args([
            "threshold",
            "paper/acceleration-plus-permanent",
            "--vary",
            "gains.C1=0.1:0.9:0.1",
            "--vary",
            "gains.wn=0.1:0.5:0.1",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    let count = |outcome: &str| rows.iter().filter(|r| r["outcome"] == outcome).count();
    let (c, p, u) = (count("certified"), count("no-violation"), count("unknown"));
    assert_eq!(c + p + u, rows.len());
    let claim = format!(
        "Of the {} points, {c} are CERTIFIED, at {p} no value up to 10 m/s² makes cars collide (PROVED, drawn at the top of the colour bar), and at {u} the float32 controller's rounding",
        rows.len()
    );
    assert!(text.contains(&claim), "README should say: {claim}");
    let code = if u > 0 { 5 } else { 0 };
    assert_eq!(o.status.code(), Some(code));
    assert!(text.contains(&format!("so the command exits with {code}")));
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
    for line in out.lines().take(4) {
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
