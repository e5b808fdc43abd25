//! `platoon verify` as users run it: the built binary, its verdicts and exit
//! codes, the JSON document, and the counterexample and enclosure files,
//! cross-checked against `platoon simulate`.

mod common;
use common::*;
use serde_json::Value;

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// For REFUTED: who hit whom, and when (s).
type Hit = Option<(&'static str, f64)>;

/// (cell, box, expected verdict, hit). A regression snapshot: the verdicts,
/// cars and times are the tool's own outputs (cross-checked below against
/// `platoon simulate`, the same code), pinned so that a change is noticed;
/// they are not independent facts of the authors' model. The independent
/// checks are the Maestro CSVs (tests/cli_simulate.rs) and the analytic
/// synchronous thresholds (tests/cli_paper.rs).
const CELLS: [(&str, &str, &str, Hit); 12] = [
    (
        "speed-plus-permanent",
        "[0,14]",
        "REFUTED",
        Some(("car1 hit leader", 18.2)),
    ),
    ("speed-minus-permanent", "[-8,0]", "PROVED", None),
    (
        "speed-plus-periodic",
        "[0,14]",
        "REFUTED",
        Some(("car1 hit leader", 27.6)),
    ),
    ("speed-minus-periodic", "[-8,0]", "PROVED", None),
    (
        "acceleration-plus-permanent",
        "[0,2.5]",
        "REFUTED",
        Some(("car2 hit car1", 18.4)),
    ),
    (
        "acceleration-minus-permanent",
        "[-9,0]",
        "REFUTED",
        Some(("car3 hit car2", 18.7)),
    ),
    (
        "acceleration-plus-periodic",
        "[0,2.5]",
        "REFUTED",
        Some(("car2 hit car1", 33.2)),
    ),
    ("acceleration-minus-periodic", "[-9,0]", "PROVED", None),
    (
        "position-plus-permanent",
        "[0,40]",
        "REFUTED",
        Some(("car2 hit car1", 17.4)),
    ),
    ("position-minus-permanent", "[-14,0]", "PROVED", None),
    (
        "position-plus-periodic",
        "[0,40]",
        "REFUTED",
        Some(("car2 hit car1", 26.0)),
    ),
    ("position-minus-periodic", "[-14,0]", "PROVED", None),
];

/// Every paper cell over [0, probe] (or [probe, 0]) is decided, never UNKNOWN,
/// with the exit code of its verdict and the facts of its counterexample.
#[test]
fn paper_cells_are_decided() {
    for (cell, range, verdict, hit) in CELLS {
        let scenario = format!("paper/{cell}");
        let set = format!("attack1.value={range}");
        let o = platoon(&["verify", &scenario, "--set", &set, "--format", "json"]);
        let d = json(&o);
        let r = &d["results"][0];
        assert_eq!(r["outcome"], verdict, "{cell}: {}", o.stdout);
        assert_eq!(d["outcome"], verdict, "{cell}");
        let code = if verdict == "REFUTED" { 10 } else { 0 };
        assert_eq!(o.code, code, "{cell}: {}", o.stderr);
        assert_eq!(d["exit_code"], code);
        assert_eq!(r["property"], "no-collision");
        assert_eq!(r["stop"], "decided");
        let (lo, hi) = {
            let b = &d["box"]["parameters"][0];
            assert_eq!(b["name"], "attack1.value");
            (b["lo"].as_f64().unwrap(), b["hi"].as_f64().unwrap())
        };
        match hit {
            Some((who, t)) => {
                let c = &r["counterexample"];
                assert_eq!(c["involved"], who, "{cell}");
                assert_eq!(c["time"].as_f64(), Some(t), "{cell}");
                let after = c["after_attack"].as_f64().unwrap();
                assert!((after - (t - 10.0)).abs() < 1e-9, "{cell}: {after}");
                assert!(c["value"].as_f64().unwrap() <= 0.0, "{cell}: a gap <= 0");
                let v = c["point"][0]["value"].as_f64().unwrap();
                assert_eq!(c["point"][0]["name"], "attack1.value");
                assert!(lo <= v && v <= hi, "{cell}: {v} outside the box");
                assert!(r["margin"].is_null());
            }
            None => {
                let m = r["margin"].as_f64().unwrap();
                assert!(m > 0.0 && m <= 6.0 + 1e-9, "{cell}: margin {m}");
                assert!(r["counterexample"].is_null());
                assert_eq!(r["undecided"].as_array().unwrap().len(), 0);
            }
        }
    }
}

/// The counterexample of speed-plus-permanent over [0, 14] is a real run:
/// `simulate` at its point collides at the same time, between the same cars,
/// and its trace is the --cex-csv byte for byte.
#[test]
fn counterexample_replays_with_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let cex = dir.path().join("cex.csv");
    let svg = dir.path().join("cex.svg");
    let o = platoon(&[
        "verify",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.value=[0,14]",
        "--cex-csv",
        path_arg(&cex),
        "--cex-plot",
        path_arg(&svg),
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    let d = json(&o);
    let c = &d["results"][0]["counterexample"];
    let point = c["point"][0]["value"].as_f64().unwrap();
    let t = c["time"].as_f64().unwrap();
    let step = c["step"].as_u64().unwrap() as usize;
    assert_eq!(
        c["replay"],
        format!("platoon simulate paper/speed-plus-permanent --set attack1.value={point}")
    );
    let files = d["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert!(files.iter().all(|f| f["written"] == true));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));

    let (header, rows) = read_csv(&cex);
    assert_eq!(rows.len(), 1001, "steps + 1 rows");
    assert_eq!(header[0], "time");
    let g1 = col(&header, "gap.car1");
    assert!(
        rows[step][g1] <= 0.0,
        "the leader-car1 gap is closed at the violation"
    );
    assert!(rows[..step].iter().all(|r| r[g1] > 0.0), "and not before");
    assert_eq!(rows[step][0], t);

    let replay = dir.path().join("replay.csv");
    let set = format!("attack1.value={point}");
    let s = platoon(&[
        "simulate",
        "paper/speed-plus-permanent",
        "--set",
        &set,
        "--csv",
        path_arg(&replay),
        "--format",
        "json",
    ]);
    assert_eq!(s.code, 10, "the replay collides: {}", s.stderr);
    let sj = json(&s);
    assert_eq!(sj["summary"]["collision"]["time"].as_f64(), Some(t));
    assert_eq!(sj["collision_text"], "car1 hit leader");
    assert_eq!(
        std::fs::read(&cex).unwrap(),
        std::fs::read(&replay).unwrap(),
        "the counterexample trace is the simulator's"
    );
}

/// The text report: verdict first, in capitals, then what was verified.
#[test]
fn text_report_reads_verdict_first() {
    let o = platoon(&[
        "verify",
        "paper/position-minus-permanent",
        "--set",
        "attack1.value=[-14,0]",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let first = o.stdout.lines().next().unwrap();
    assert!(first.starts_with("PROVED   no-collision"), "{first}");
    for needle in [
        "scenario   paper-position-minus-permanent (bundled:paper/position-minus-permanent)",
        "semantics  master jacobi, integrator euler, precision f32-cacc, h = 0.1 s",
        "horizon    100 s, 1000 steps of h = 0.1 s",
        "box        attack1.value in [-14, 0]",
        "domain     affine",
        "formula    always (gap.car1 > 0 and gap.car2 > 0 and gap.car3 > 0)",
        "margin     ",
    ] {
        assert!(
            o.stdout.contains(needle),
            "missing `{needle}` in\n{}",
            o.stdout
        );
    }
    assert!(
        o.stderr.is_empty(),
        "no progress bar off a terminal: {}",
        o.stderr
    );
}

/// Interval boxes blow up over the paper's 100 s (the wrapping effect), so the
/// interval domain cannot decide what affine forms prove; over 5 s after the
/// attack starts both prove it.
#[test]
fn interval_domain_wraps_on_long_horizons() {
    let long = platoon(&[
        "verify",
        "paper/position-minus-permanent",
        "--set",
        "attack1.value=[-14,0]",
        "--domain",
        "interval",
        "--max-splits",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(long.code, 5, "{}", long.stderr);
    let d = json(&long);
    let r = &d["results"][0];
    assert_eq!(d["domain"], "interval");
    assert_eq!(r["outcome"], "UNKNOWN");
    // A diverged enclosure is not bisected: the split budget is left unused.
    assert_eq!(r["stop"], "diverged");
    assert_eq!(r["splits"], 0);
    let reason = r["reason"].as_str().unwrap();
    assert!(reason.contains("wrapping effect"), "{reason}");
    assert_eq!(r["undecided"].as_array().unwrap().len(), 1);
    // The enclosure is astronomically off, at the end of the run.
    let b = &r["smallest_bound"];
    assert!(
        b["bound"].is_null() || b["bound"].as_f64().unwrap() < -1e9,
        "{b}"
    );
    assert_eq!(b["time"].as_f64(), Some(100.0));

    let mut margins = Vec::new();
    for domain in ["affine", "interval"] {
        let o = platoon(&[
            "verify",
            "paper/position-minus-permanent",
            "--set",
            "attack1.value=[-14,0]",
            "--set",
            "T=15",
            "--domain",
            domain,
            "--format",
            "json",
        ]);
        assert_eq!(o.code, 0, "{domain}: {}", o.stdout);
        let d = json(&o);
        assert_eq!(d["results"][0]["outcome"], "PROVED", "{domain}");
        assert_eq!(d["steps"], 150);
        margins.push(d["results"][0]["margin"].as_f64().unwrap());
    }
    assert!(
        margins[1] > 0.0 && margins[1] <= margins[0] + 1e-9,
        "{margins:?}"
    );
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .map(String::as_str)
        .collect();
    k.sort_unstable();
    k
}

/// The JSON document's keys, on a degenerate box (no uncertain parameter) with several properties.
#[test]
fn json_document_keys_and_a_degenerate_box() {
    let o = platoon(&[
        "verify",
        "paper/nominal",
        "--property",
        "no-collision",
        "--property",
        "always car1.v < 10",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    let d = json(&o);
    assert_eq!(
        keys(&d),
        [
            "box",
            "domain",
            "elapsed_ms",
            "exit_code",
            "files",
            "h",
            "horizon",
            "max_splits",
            "outcome",
            "results",
            "scenario",
            "semantics",
            "source",
            "steps",
            "timeout_s"
        ]
    );
    assert_eq!(
        keys(&d["box"]),
        [
            "attack_times",
            "degenerate",
            "each_step",
            "parameters",
            "radar_noise"
        ]
    );
    assert_eq!(d["box"]["degenerate"], true);
    assert_eq!(d["outcome"], "REFUTED");
    let r = d["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(
        keys(&r[0]),
        [
            "atoms",
            "boxes_proved",
            "counterexample",
            "elapsed_ms",
            "formula",
            "margin",
            "margin_atom",
            "margin_time",
            "outcome",
            "property",
            "reason",
            "smallest_bound",
            "splits",
            "stop",
            "undecided"
        ]
    );
    assert_eq!(r[0]["outcome"], "PROVED");
    // The nominal gaps start at 6 m and never get closer (certified to rounding).
    let m = r[0]["margin"].as_f64().unwrap();
    assert!(m <= 6.0 && m > 6.0 - 1e-9, "{m}");
    assert_eq!(r[1]["property"], "formula");
    assert_eq!(r[1]["outcome"], "REFUTED");
    let c = &r[1]["counterexample"];
    assert_eq!(
        keys(c),
        [
            "after_attack",
            "atom",
            "atom_text",
            "each_step",
            "involved",
            "point",
            "replay",
            "step",
            "time",
            "value",
            "vehicles"
        ]
    );
    // car1 starts at 5 m/s and passes 10 m/s: not a gap, so no "hit".
    assert_eq!(c["atom_text"], "car1.v < 10");
    assert!(c["involved"].is_null());
    assert!(
        c["after_attack"].is_null(),
        "the nominal scenario has no attack"
    );
    assert_eq!(c["point"].as_array().unwrap().len(), 0);
    assert!(c["value"].as_f64().unwrap() <= 0.0);

    let t = platoon(&["verify", "paper/nominal"]);
    assert_eq!(t.code, 0);
    assert!(
        t.stdout
            .contains("box        none: no parameter is uncertain, so the box is one point"),
        "{}",
        t.stdout
    );
}

/// --tube-csv: two columns per signal, lo <= hi, and the simulations of the
/// box's centre and ends lie inside at every step; --tube-plot draws it.
#[test]
fn tube_csv_encloses_simulated_runs() {
    let dir = tempfile::tempdir().unwrap();
    let tube = dir.path().join("tube.csv");
    let svg = dir.path().join("tube.svg");
    let o = platoon(&[
        "verify",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.value=[0,14]",
        "--property",
        "safe-distance",
        "--tube-csv",
        path_arg(&tube),
        "--tube-plot",
        path_arg(&svg),
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(o.stdout.contains("--tube-csv  "), "{}", o.stdout);
    let text = std::fs::read_to_string(&tube).unwrap();
    assert!(text.starts_with("# platoon verify --tube-csv"));
    assert!(text.contains("# atom0 (property safe-distance): gap.car1 - 0.5*car1.v >= 0"));
    let (header, rows) = read_csv(&tube);
    assert_eq!(rows.len(), 1001);
    assert_eq!(header[0], "time");
    // 13 outputs, 3 gaps, 3 atoms.
    assert_eq!(header.len(), 1 + 2 * (13 + 3 + 3));
    for (i, pair) in header[1..].chunks(2).enumerate() {
        let base = pair[0].strip_suffix(".lo").expect(".lo first");
        assert_eq!(pair[1], format!("{base}.hi"), "column pair {i}");
    }
    for r in &rows {
        for c in (1..r.len()).step_by(2) {
            assert!(r[c] <= r[c + 1], "lo > hi in {} at t = {}", header[c], r[0]);
        }
    }
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.contains("<svg") && svg_text.contains("gap leader-car1"));

    for v in ["7", "0", "14"] {
        let run = dir.path().join(format!("run{v}.csv"));
        let set = format!("attack1.value={v}");
        let s = platoon(&[
            "simulate",
            "paper/speed-plus-permanent",
            "--set",
            &set,
            "--csv",
            path_arg(&run),
        ]);
        assert!(s.code == 0 || s.code == 10, "{}", s.stderr);
        let (sh, srows) = read_csv(&run);
        assert_eq!(srows.len(), rows.len());
        let mut compared = 0;
        for (si, name) in sh.iter().enumerate().skip(1) {
            let Some(lo) = header.iter().position(|h| *h == format!("{name}.lo")) else {
                continue;
            };
            compared += 1;
            for (k, (sr, tr)) in srows.iter().zip(&rows).enumerate() {
                assert!(
                    tr[lo] <= sr[si] && sr[si] <= tr[lo + 1],
                    "value {v}: {name} = {} at step {k} outside [{}, {}]",
                    sr[si],
                    tr[lo],
                    tr[lo + 1]
                );
            }
        }
        assert_eq!(compared, 16, "every output and gap is compared");
    }
}

/// No counterexample: the --cex files are not written, and the report says so.
#[test]
fn no_counterexample_no_files() {
    let dir = tempfile::tempdir().unwrap();
    let cex = dir.path().join("cex.csv");
    let svg = dir.path().join("cex.svg");
    let o = platoon(&[
        "verify",
        "paper/position-minus-permanent",
        "--set",
        "attack1.value=[-14,0]",
        "--cex-csv",
        path_arg(&cex),
        "--cex-plot",
        path_arg(&svg),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!cex.exists() && !svg.exists());
    assert!(
        o.stdout.contains("not written: no property was refuted"),
        "{}",
        o.stdout
    );
}

/// An each-step attacker (a fresh value in [lo, hi] at every active step) on
/// the acceleration link: within ±1 m/s² it cannot cause a collision; within
/// ±5 m/s² it can, and the counterexample plays mostly the high bound.
#[test]
fn each_step_attacker_is_decided() {
    let small = platoon(&[
        "verify",
        "paper/acceleration-plus-permanent",
        "--set",
        "attack1.value={ each_step = [-1, 1] }",
        "--format",
        "json",
    ]);
    assert_eq!(small.code, 0, "{}", small.stdout);
    let d = json(&small);
    assert_eq!(d["box"]["each_step"][0]["attack"], "attack1");
    assert_eq!(d["box"]["each_step"][0]["chooses"], "value");
    assert_eq!(d["box"]["each_step"][0]["lo"].as_f64(), Some(-1.0));
    assert_eq!(d["box"]["parameters"].as_array().unwrap().len(), 0);
    assert_eq!(d["box"]["degenerate"], false);
    let m = d["results"][0]["margin"].as_f64().unwrap();
    assert!(m > 1.0 && m < 6.0, "margin {m}");

    let large = platoon(&[
        "verify",
        "paper/acceleration-plus-permanent",
        "--set",
        "attack1.value={ each_step = [-5, 5] }",
        "--format",
        "json",
    ]);
    assert_eq!(large.code, 10, "{}", large.stdout);
    let d = json(&large);
    let c = &d["results"][0]["counterexample"];
    assert_eq!(c["involved"], "car2 hit car1");
    assert!(c["replay"].is_null(), "no --set replays a sequence");
    let played = &c["each_step"][0];
    assert_eq!(played["active_steps"], 900);
    assert_eq!(played["values"].as_array().unwrap().len(), 900);
    assert!(played["min"].as_f64().unwrap() >= -5.0 && played["max"].as_f64().unwrap() <= 5.0);
    assert!(
        played["mean"].as_f64().unwrap() > 0.0,
        "pushing car2 forward"
    );
}

/// Properties from a file are verified by default; exit 10 wins over 0.
#[test]
fn property_file_and_combined_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("props.toml");
    std::fs::write(
        &file,
        "[[property]]\nname = \"slow\"\nformula = \"always car1.v < 30\"\n\n\
         [[property]]\nname = \"close\"\nformula = \"always[20, 100] gap.car1 > 1\"\n",
    )
    .unwrap();
    let o = platoon(&[
        "verify",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.value=[0,14]",
        "--properties",
        path_arg(&file),
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    let d = json(&o);
    let r = d["results"].as_array().unwrap();
    let verdicts: Vec<(&str, &str)> = r
        .iter()
        .map(|x| {
            (
                x["property"].as_str().unwrap(),
                x["outcome"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(verdicts, [("slow", "PROVED"), ("close", "REFUTED")]);
}

/// A timeout that expires at once: UNKNOWN, with the box left unanalysed.
#[test]
fn timeout_gives_unknown() {
    let o = platoon(&[
        "verify",
        "paper/speed-plus-permanent",
        "--set",
        "attack1.value=[0,14]",
        "--timeout",
        "0.000001",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 5, "{}", o.stdout);
    let r = &json(&o)["results"][0];
    assert_eq!(r["stop"], "timeout");
    assert_eq!(r["undecided"][0]["analysed"], false);
    assert!(r["reason"].as_str().unwrap().contains("timeout"));
}

/// Input errors exit 2 with a message that says what is wrong.
#[test]
fn input_errors() {
    let cases: [(&[&str], &str); 7] = [
        (
            &["verify", "paper/nominal", "--property", "always gap.car1 >"],
            "column 18: expected a number, a signal or `(`",
        ),
        (
            &["verify", "paper/nominal", "--property", "no-colision"],
            "did you mean `no-collision`?",
        ),
        (
            &[
                "verify",
                "paper/nominal",
                "--property",
                "always gap.car7 > 0",
            ],
            "there is no car7",
        ),
        (
            &["verify", "paper/nominal", "--max-splits=-3"],
            "--max-splits",
        ),
        (
            &["verify", "paper/nominal", "--timeout", "NaN"],
            "positive, finite",
        ),
        (
            &[
                "verify",
                "paper/speed-plus-permanent",
                "--set",
                "attack1.value=[14,0]",
            ],
            "lo <= hi",
        ),
        (
            &[
                "verify",
                "paper/nominal",
                "--cex-csv",
                "a.csv",
                "--tube-csv",
                "a.csv",
            ],
            "both write",
        ),
    ];
    for (args, needle) in cases {
        let o = platoon(args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(
            o.stderr.contains(needle),
            "{args:?}: `{needle}` not in\n{}",
            o.stderr
        );
        assert!(o.stdout.is_empty(), "{args:?}: {}", o.stdout);
    }
    // The caret points at the column.
    let o = platoon(&["verify", "paper/nominal", "--property", "always gap.car1 >"]);
    assert!(
        o.stderr
            .contains("    always gap.car1 >\n                     ^"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_fallback_on_stale_data_proves_the_jammed_platoon_or_is_refused_with_a_replay() {
    let o = platoon(&["verify", "plexe/cacc-jam-fallback"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with("PROVED   no-collision"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("falling back to acc while V2V data is older than 0.5 s"),
        "{}",
        o.stdout
    );
    // Plexe's own ACC gains as the fallback: car2 brakes to open its gap, car3 hits it.
    let o = platoon(&[
        "verify",
        "plexe/cacc-jam-fallback",
        "--set",
        "controller.fallback.headway=1.5",
        "--set",
        "controller.fallback.lambda=0.1",
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains("car3 hit car2 at t = 16.8 s"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("replay   platoon simulate plexe/cacc-jam-fallback"),
        "{}",
        o.stdout
    );
}
