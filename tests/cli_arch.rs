//! `platoon verify` on the bundled ARCH-COMP platoon instances (linear hybrid
//! scenarios): verdicts, exit codes, the JSON document, the worst spacing
//! errors and the counterexample CSV.

mod common;
use common::*;

/// (bundled name, verdict, exit code).
const INSTANCES: [(&str, &str, i32); 5] = [
    ("arch/plad01-bnd42", "PROVED", 0),
    ("arch/plad01-bnd30", "PROVED", 0),
    ("arch/plaa01-bnd42", "PROVED", 0),
    ("arch/plaa01-bnd50", "PROVED", 0),
    ("arch/plan01-bnd50", "PROVED", 0),
];

#[test]
fn every_bundled_instance_has_its_verdict_and_exit_code() {
    for (name, verdict, code) in INSTANCES {
        let o = platoon(&["verify", name]);
        assert_eq!(o.code, code, "{name}: {}{}", o.stdout, o.stderr);
        assert!(o.stdout.starts_with(verdict), "{name}: {}", o.stdout);
        assert!(
            o.stdout.contains("sampled time (step h = 0.1 s"),
            "{}",
            o.stdout
        );
        assert!(o.stdout.contains("exact zero-order hold"), "{}", o.stdout);
        // The file path and the bundled name are the same instance.
        let file = format!("specs/{name}.toml");
        let f = platoon(&["verify", &file]);
        assert_eq!(f.code, code);
        assert_eq!(f.stdout.lines().next(), o.stdout.lines().next());
    }
}

#[test]
fn the_json_report_has_verify_s_shape_and_the_certified_worst() {
    let o = platoon(&["verify", "arch/plad01-bnd30", "--format", "json"]);
    assert_eq!(o.code, 0);
    let j = json(&o);
    assert_eq!(j["outcome"], "PROVED");
    assert_eq!(j["exit_code"], 0);
    assert_eq!(j["kind"], "linear");
    assert_eq!(j["steps"], 200);
    let r = &j["results"][0];
    assert_eq!(r["property"], "bnd30");
    assert_eq!(r["outcome"], "PROVED");
    let w = &r["worst"][0];
    assert_eq!(w["expression"], "e1");
    let (lo, hi) = (
        w["lower"].as_f64().unwrap(),
        w["achieved"].as_f64().unwrap(),
    );
    assert!(
        lo <= hi && hi - lo <= 1e-3 && (lo - -26.846215).abs() < 1e-5,
        "{w}"
    );
    assert_eq!(w["certified_1e3"], true);
    assert!((r["margin"].as_f64().unwrap() - 3.153785).abs() < 1e-5);
}

#[test]
fn a_refuted_bound_writes_the_replayed_counterexample() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("cex.csv");
    let o = platoon(&[
        "verify",
        "arch/plad01-bnd30",
        "--property",
        "always (e1 >= -26.8)",
        "--cex-csv",
        path_arg(&csv),
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .starts_with("REFUTED  always (e1 >= -26.8): e1 >= -26.8 fails at t = 13.8 s"),
        "{}",
        o.stdout
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,mode,u,e1,de1,a1,e2,de2,a2,e3,de3,a3"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 201);
    let e1: Vec<f64> = rows.iter().map(|r| r[3].parse().unwrap()).collect();
    let min = e1.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min < -26.8 && (min - -26.846215).abs() < 1e-5, "{min}");
    assert_eq!(rows[0][1], "connected");
    assert_eq!(rows[60][1], "disconnected");
    assert!(
        rows[..200].iter().all(|r| r[2] == "-9" || r[2] == "1"),
        "bang-bang inputs"
    );
}

#[test]
fn the_step_is_settable_and_errors_are_located() {
    let o = platoon(&["verify", "arch/plad01-bnd42", "--set", "h=0.02"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("step h = 0.02 s") && o.stdout.contains("(1000 steps)"));
    let o = platoon(&["verify", "arch/plad01-bnd42", "--set", "h=0.3"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("not on the step grid"), "{}", o.stderr);
    let o = platoon(&[
        "verify",
        "arch/plad01-bnd42",
        "--property",
        "always (x1 >= -42)",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("unknown signal `x1`"), "{}", o.stderr);
    let o = platoon(&["verify", "arch/plad01-bnd42", "--tube-plot", "t.svg"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("--tube-plot is for platoon scenarios"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_bound_between_the_enclosure_and_the_worst_run_is_unknown_with_its_data() {
    let o = platoon(&[
        "verify",
        "arch/plaa01-bnd42",
        "--property",
        "always (e1 >= -30)",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 5, "{}{}", o.stdout, o.stderr);
    let j = json(&o);
    assert_eq!(j["outcome"], "UNKNOWN");
    let r = &j["results"][0];
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.contains("convex combination") && reason.contains("robustness 2.67"),
        "{reason}"
    );
    let w = &r["worst"][0];
    assert!(
        w["lower"].as_f64().unwrap() < -30.0 && w["achieved"].as_f64().unwrap() > -30.0,
        "{w}"
    );
    assert_eq!(w["certified_1e3"], false);
}

#[test]
fn worst_on_a_linear_scenario_brackets_every_atom_with_the_exact_search() {
    // One second of PLAA01: 2^10 mode sequences, searched to the end.
    let o = platoon(&[
        "worst",
        "arch/plaa01-bnd42",
        "--set",
        "T=1",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    let j = json(&o);
    assert_eq!(j["kind"], "linear");
    assert_eq!(j["outcome"], "certified");
    assert_eq!(j["property"], "bnd42");
    let atoms = j["atoms"].as_array().unwrap();
    assert_eq!(atoms.len(), 3);
    for (a, want) in atoms.iter().zip([-3.537244, -0.881044, -0.072741]) {
        let (lo, hi) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
        assert!(lo <= hi && hi - lo <= 1e-3, "{a}");
        assert!((hi - want).abs() < 1e-5, "{a}");
        assert_eq!(a["search"], "closed");
    }
    let t = platoon(&["worst", "arch/plaa01-bnd42", "--set", "T=1"]);
    assert_eq!(t.code, 0);
    assert!(
        t.stdout.contains("worst      e1         CERTIFIED"),
        "{}",
        t.stdout
    );
    let s = platoon(&["worst", "arch/plaa01-bnd42", "--stealthy"]);
    assert_eq!(s.code, 2);
    assert!(
        s.stderr.contains("--stealthy is for platoon scenarios"),
        "{}",
        s.stderr
    );
}

/// The margin of `verify NAME` with `sets`, from its JSON document.
fn margin(name: &str, sets: &[&str]) -> (f64, serde_json::Value) {
    let mut args = vec!["verify", name, "--format", "json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = platoon(&args);
    assert_eq!(o.code, 0, "{name} {sets:?}: {}{}", o.stdout, o.stderr);
    let j = json(&o);
    (j["results"][0]["margin"].as_f64().unwrap(), j)
}

#[test]
fn plad01_in_dense_time_is_proved_with_a_smaller_margin() {
    for name in ["arch/plad01-bnd42", "arch/plad01-bnd30"] {
        let o = platoon(&["verify", name, "--set", "time=dense"]);
        assert_eq!(o.code, 0, "{name}: {}{}", o.stdout, o.stderr);
        assert!(
            o.stdout.starts_with("PROVED")
                && o.stdout
                    .contains("holds at every instant of [0, 20] s (dense time")
                && o.stdout.contains("certified margin"),
            "{}",
            o.stdout
        );
        assert!(
            o.stdout.contains("semantics  linear hybrid, dense time")
                && !o.stdout.contains("sampled time"),
            "{}",
            o.stdout
        );
        let (sampled, js) = margin(name, &[]);
        let (dense, jd) = margin(name, &["time=dense"]);
        assert_eq!(js["time"], "sampled");
        assert_eq!(jd["time"], "dense");
        assert!(
            jd["semantics"].as_str().unwrap().contains("dense time"),
            "{jd}"
        );
        assert!(
            js["semantics"].as_str().unwrap().contains("sampled time"),
            "{js}"
        );
        // Dense time covers more runs and instants: a smaller margin, still positive.
        assert!(
            0.0 < dense && dense < sampled - 1e-3,
            "{name}: dense {dense}, sampled {sampled}"
        );
        assert!(
            sampled - dense < 2.0,
            "{name}: dense {dense}, sampled {sampled}"
        );
        // The printed margin is the JSON's.
        let printed = o.stdout.lines().next().unwrap().rsplit(' ').next().unwrap();
        assert!(
            (printed.parse::<f64>().unwrap() - dense).abs() < 1e-5,
            "{printed} vs {dense}"
        );
    }
}

/// PLAA01 in dense time: a jammer that switches at any instant, as ARCH's
/// main entries read it, decided from the step h = 0.05 (PROVED at BND50).
#[test]
fn dense_time_covers_switching_at_any_instant() {
    let o = platoon(&[
        "verify",
        "arch/plaa01-bnd50",
        "--set",
        "time=dense",
        "--set",
        "h=0.05",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.starts_with("PROVED"), "{}", o.stdout);
    for needle in [
        "dense time (every instant of [0, 20] s",
        "any-time switching at any instant, within the steps too",
        "every measurable switching signal",
    ] {
        assert!(o.stdout.contains(needle), "{needle}: {}", o.stdout);
    }
}

#[test]
fn dense_time_refuses_what_it_does_not_cover() {
    let dense = ["verify", "arch/plad01-bnd42", "--set", "time=dense"];
    assert_refused(
        &["verify", "arch/plad01-bnd42", "--set", "time=densee"],
        &["time", "`densee`", "\"sampled\" or \"dense\""],
    );
    // A switch time off the step grid (5 s with h = 0.4 s).
    assert_refused(
        &[&dense[..], &["--set", "h=0.4"]].concat(),
        &["switching.at", "not on the step grid"],
    );
    assert_refused(
        &[&dense[..], &["--property", "always[0, 10] (e1 >= -42)"]].concat(),
        &["covers invariants only"],
    );
}

#[test]
fn worst_in_dense_time_says_the_exact_search_does_not_run() {
    let o = platoon(&["worst", "arch/plad01-bnd42", "--set", "time=dense"]);
    // The brackets are the enclosure's bound and a replayed run: wider than eps.
    assert_eq!(o.code, 5, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("dense time: the exact search is sampled-time and does not run"),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "worst",
        "arch/plad01-bnd42",
        "--set",
        "time=dense",
        "--format",
        "json",
    ]);
    let j = json(&o);
    assert_eq!(j["time"], "dense");
    let a = &j["atoms"][0];
    assert_eq!(a["search"], "off");
    let (lo, hi) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
    // The replayed sampled worst run (e1 = -26.846215) is a dense-time run too.
    assert!(lo < -26.846215 && (hi - -26.846215).abs() < 1e-5, "{a}");
}
