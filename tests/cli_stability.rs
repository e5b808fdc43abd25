//! `platoon stability` on the bundled Plexe scenarios: verdicts, certified
//! numbers, the JSON document and exit codes.

mod common;
use common::*;
use serde_json::Value;

fn json(args: &[&str]) -> (i32, Value) {
    let mut all = vec!["stability"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--format", "json"]);
    let o = platoon(&all);
    let v =
        serde_json::from_str(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}{}", o.stdout, o.stderr));
    (o.code, v)
}

fn report<'a>(doc: &'a Value, time: &str) -> &'a Value {
    doc["reports"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["time"] == time)
        .unwrap()
}

#[test]
fn ploeg_is_string_stable_with_its_time_gaps() {
    let (code, doc) = json(&["specs/plexe/ploeg.toml"]);
    assert_eq!(code, 0);
    assert_eq!(doc["string_stable"], true);
    let d = report(&doc, "discrete");
    assert_eq!(d["verdict"], "string-stable");
    assert_eq!(d["controller"], "ploeg");
    assert_eq!(d["transfer"], "acceleration");
    assert_eq!(d["h"], 0.1);
    assert_eq!(
        (d["norm"]["lo"].as_f64(), d["norm"]["hi"].as_f64()),
        (Some(1.0), Some(1.0))
    );
    // SUMO's one-step-late u_prec: the smallest time gap is in (0.151, 0.153].
    let g = &d["min_time_gap"];
    assert_eq!(g["kind"], "bracket");
    let (lo, hi) = (g["lo"].as_f64().unwrap(), g["hi"].as_f64().unwrap());
    assert!(0.151 < lo && hi < 0.153 && hi - lo <= 1e-3, "{g}");
    // Ploeg et al.: 1 / (T_h s + 1) in continuous time, stable at every T_h.
    let c = report(&doc, "continuous");
    assert_eq!(c["min_time_gap"]["kind"], "every");
    assert_eq!(c["den"], serde_json::json!([2.0, 1.0]));
}

#[test]
fn acc_text_names_the_method_and_what_it_covers() {
    let o = platoon(&["stability", "specs/plexe/acc.toml"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    for want in [
        "acc (discrete), car2 behind car1",
        "discrete, h = 0.1 s, SUMO's CC update (vehicle::plexe_move): lag tau = 0.5 s",
        "linearised at 25 m/s, gap 39.5 m, a = u = 0",
        "continuous, x' = v, v' = a, a' = (u - a) / tau, tau = 0.5 s",
        "STRING STABLE",
        "H-inf norm [1.000000000, 1.000000000]",
        "Sturm sequences",
        "time gap   1.5 s; smallest string-stable: in (1.100",
        "time gap   1.5 s; smallest string-stable: in (0.999",
    ] {
        assert!(o.stdout.contains(want), "{want}:\n{}", o.stdout);
    }
}

#[test]
fn acc_below_twice_its_lag_is_not_string_stable() {
    let (code, doc) = json(&[
        "plexe/acc",
        "--set",
        "controller.headway=0.8",
        "--time",
        "continuous",
    ]);
    assert_eq!(code, 10);
    assert_eq!(doc["string_stable"], false);
    let r = report(&doc, "continuous");
    assert_eq!(r["verdict"], "not-string-stable");
    assert!(r["gain"].as_f64().unwrap() > 1.0);
    let (lo, hi) = (
        r["norm"]["lo"].as_f64().unwrap(),
        r["norm"]["hi"].as_f64().unwrap(),
    );
    // python-control: 1.037503564 (tests/data/control/reference.json).
    assert!(
        lo <= 1.037503564 && 1.037503564 <= hi && hi - lo <= 1e-6,
        "[{lo}, {hi}]"
    );
    // T_h >= 2 tau = 1 s.
    let g = &r["min_time_gap"];
    assert!(
        g["lo"].as_f64().unwrap() < 1.0 && 1.0 <= g["hi"].as_f64().unwrap(),
        "{g}"
    );
    assert_eq!(doc["reports"].as_array().unwrap().len(), 1);
}

#[test]
fn scenarios_it_does_not_cover_are_input_errors() {
    let o = platoon(&["stability", "paper/position-minus-permanent"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("bundled:paper/position-minus-permanent: car2's law has no Jacobian at the operating point: a rounding to float32"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("--set precision=f64"), "{}", o.stderr);
    // In doubles, Rajamani's law on the authors' point masses is covered.
    let o = platoon(&[
        "stability",
        "paper/position-minus-permanent",
        "--set",
        "precision=f64",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains("rajamani (continuous), car2 behind car1"),
        "{}",
        o.stdout
    );
    let o = platoon(&["stability", "no/such/spec"]);
    assert_eq!(o.code, 2);
}

/// The README's string-stability table is what the command prints.
#[test]
fn the_readme_table_is_what_stability_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for (spec, label) in [
        ("plexe/acc", "ACC (T_h 1.5)"),
        ("plexe/ploeg", "PLOEG (T_h 0.5)"),
    ] {
        let (_, doc) = json(&[spec]);
        for time in ["discrete", "continuous"] {
            let g = &report(&doc, time)["min_time_gap"];
            let cell = match g["kind"].as_str().unwrap() {
                "bracket" => format!(
                    "({:.4}, {:.4}]",
                    g["lo"].as_f64().unwrap(),
                    g["hi"].as_f64().unwrap()
                ),
                _ => "every T_h > 0".to_string(),
            };
            let row = format!("| {label} | {time} | string stable | [1, 1] | {cell}");
            assert!(readme.contains(&row), "README lacks: {row}");
        }
    }
}
