//! `platoon worst` through the built binary: certified brackets of the
//! smallest gap, unconstrained and stealthy, their witnesses (replayed), and
//! the errors of a question that is not an invariant.

mod common;
use common::*;

fn run_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let o = platoon(&a);
    (o.code, json(&o))
}

fn bracket(j: &serde_json::Value) -> (f64, f64) {
    (j["lower"].as_f64().unwrap(), j["upper"].as_f64().unwrap())
}

#[test]
fn the_each_step_attacker_forces_a_gap_of_minus_23_8_m_certified() {
    let (code, j) = run_json(&["worst", "detectors/each-step-radar"]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["outcome"], "certified");
    let (lo, hi) = bracket(&j);
    assert!(hi - lo <= 1e-3 && lo <= hi, "[{lo}, {hi}]");
    assert!((-23.7975..-23.7968).contains(&lo), "{lo}");
    let w = &j["witness"];
    assert_eq!(w["value"].as_f64().unwrap(), hi);
    assert_eq!(w["involved"], "car2 hit car1");
    let played = w["each_step"][0]["values"].as_array().unwrap();
    assert_eq!(played.len(), 900, "one value per active step");
    assert!(
        w["replay"].is_null(),
        "an each-step witness is in the JSON, not a command"
    );
}

#[test]
fn below_the_radar_check_no_attacker_pushes_closer_than_the_start() {
    let (code, j) = run_json(&["worst", "detectors/each-step-radar", "--stealthy"]);
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["stealthy"], true);
    let (lo, hi) = bracket(&j);
    assert!(hi - lo <= 1e-3, "[{lo}, {hi}]");
    // The start (car2-car3 at 5.99 m after 0.3 s) is the worst any silent attacker gets.
    assert!((5.989..=5.99).contains(&lo), "{lo}");
    let w = &j["witness"];
    assert_eq!(w["value"].as_f64().unwrap(), hi);
    assert!(w["involved"].as_str().is_some());
}

#[test]
fn after_the_transient_the_attacker_riding_the_band_is_the_worst_certified() {
    let (code, j) = run_json(&[
        "worst",
        "detectors/each-step-radar",
        "--stealthy",
        "--property",
        "always[10.1,] (gap.car2 > 0)",
    ]);
    assert_eq!(code, 0, "{j}");
    let (lo, hi) = bracket(&j);
    // The linear model's exact worst (tools/ellipsoid) is 11.8038 m: the
    // attacker who sends car1's newest position plus 3 m at every step.
    assert!(
        hi - lo <= 1e-3 && (11.8035..11.8039).contains(&lo),
        "[{lo}, {hi}]"
    );
    let played: Vec<f64> = j["witness"]["each_step"][0]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    // Above the 3 m tolerance: the radar sees car1 one step later than cacc2 does.
    let riding = played.iter().filter(|&&v| v > 3.0 && v < 5.0).count();
    assert!(
        riding > 800,
        "{riding} of {} values ride the band",
        played.len()
    );
}

#[test]
fn an_open_bracket_says_why() {
    let (code, j) = run_json(&[
        "worst",
        "detectors/each-step-radar",
        "--stealthy",
        "--property",
        "always[10.1,] (gap.car3 > 0)",
    ]);
    assert_eq!(code, 5, "{j}");
    assert_eq!(j["outcome"], "unknown");
    let (lo, hi) = bracket(&j);
    // The exact worst of the linear model is 12.5677 m, which the witness reaches.
    assert!(
        lo > 12.4 && (12.5676..12.5678).contains(&hi),
        "[{lo}, {hi}]"
    );
    let why = j["reason"].as_str().unwrap();
    assert!(
        why.contains("no constant parameter is left to bisect"),
        "{why}"
    );
}

#[test]
fn the_stealthy_ramp_worst_case_replays_from_its_command() {
    let (code, j) = run_json(&[
        "worst",
        "detectors/speed-ramp-rate",
        "--stealthy",
        "--set",
        "attack1.value=[0,0.2]",
    ]);
    assert_eq!(code, 0, "{j}");
    let (lo, hi) = bracket(&j);
    assert!(hi - lo <= 1e-3, "[{lo}, {hi}]");
    assert!((-19.934..-19.931).contains(&hi), "{hi}");
    let replay = j["witness"]["replay"].as_str().unwrap();
    assert!(replay.contains("--set attack1.value=0.2"), "{replay}");
    // The replayed run collides where the witness says, with its detector silent.
    let o = platoon(&[
        "simulate",
        "detectors/speed-ramp-rate",
        "--set",
        "attack1.value=0.2",
        "--format",
        "json",
    ]);
    assert_eq!(o.code, 10);
    let s = json(&o);
    let gaps = s["summary"]["min_gaps"].as_array().unwrap();
    let min = gaps
        .iter()
        .map(|g| g["gap"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(min, hi, "{}", s["summary"]);
    assert!(
        s["summary"]["alarms"][0]["step"].is_null(),
        "{}",
        s["summary"]["alarms"]
    );
}

#[test]
fn a_point_that_raises_an_alarm_has_no_stealthy_run() {
    let (code, j) = run_json(&["worst", "detectors/position-sanity", "--stealthy"]);
    assert_eq!(code, 5, "{j}");
    assert!(j["upper"].is_null() && j["witness"].is_null());
    let why = j["reason"].as_str().unwrap();
    assert!(why.contains("there is no stealthy run"), "{why}");
}

#[test]
fn a_property_that_is_not_an_invariant_is_an_input_error() {
    let o = platoon(&[
        "worst",
        "paper/speed-plus-permanent",
        "--property",
        "eventually (gap.car1 > 0)",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("is not an invariant"), "{}", o.stderr);
    let o = platoon(&["worst", "paper/speed-plus-permanent", "--eps", "0"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("eps"), "{}", o.stderr);
}

/// The tube of a stealthy question covers each run up to its first alarm:
/// the box's centre (a constant 20 m offset the radar catches) is checked
/// against it only that far, not reported as a soundness bug.
#[test]
fn a_stealthy_tube_checks_its_samples_up_to_their_first_alarm() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("tube.csv");
    let o = platoon(&[
        "verify",
        "detectors/each-step-radar",
        "--stealthy",
        "--tube-csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .contains("gap.car2.lo"));
}

#[test]
fn boxes_that_always_raise_an_alarm_bound_nothing_so_the_speed_cell_is_certified() {
    let (code, j) = run_json(&[
        "worst",
        "detectors/speed-rate-radar",
        "--stealthy",
        "--set",
        "attack1.value=[0,14]",
        "--set",
        "attack2.value=[0,14]",
    ]);
    assert_eq!(code, 0, "{j}");
    let (lo, hi) = bracket(&j);
    // The largest silent offsets (0.201 m/s) barely move the start's 5.977 m.
    assert!(
        hi - lo <= 1e-3 && (5.976..5.978).contains(&lo),
        "[{lo}, {hi}]"
    );
    assert_eq!(j["no_stealthy_run"], false);
    let (code, j) = run_json(&[
        "worst",
        "detectors/position-sanity",
        "--stealthy",
        "--set",
        "attack1.value=[-30,-20]",
    ]);
    assert_eq!(code, 5, "{j}");
    assert_eq!(j["no_stealthy_run"], true, "{j}");
}
