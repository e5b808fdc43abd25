//! Reachability speed (release, one core): one verify of a paper cell over the
//! 100 s horizon with affine forms (target < 10 ms), the same with intervals,
//! the certified threshold of a cell, the whole 12-cell threshold study, and a
//! 100-follower platoon with an each-step attacker on one connection (target
//! < 1 s), PLOEG cells, detectors, stealthy worst cases and a bounded jammer.
//!
//! `cargo bench -p platoon-reach`

use divan::{black_box, Bencher};
use platoon_model::property::{resolve, Property};
use platoon_model::Model;
use platoon_reach::threshold::{threshold, ThresholdOptions};
use platoon_reach::verify::{verify, DomainKind, VerifyOptions};

fn main() {
    divan::main();
}

const CELLS: [(&str, &str, f64); 12] = [
    (
        "speed-plus-permanent",
        include_str!("../../specs/paper/speed-plus-permanent.toml"),
        14.0,
    ),
    (
        "speed-plus-periodic",
        include_str!("../../specs/paper/speed-plus-periodic.toml"),
        14.0,
    ),
    (
        "speed-minus-permanent",
        include_str!("../../specs/paper/speed-minus-permanent.toml"),
        -8.0,
    ),
    (
        "speed-minus-periodic",
        include_str!("../../specs/paper/speed-minus-periodic.toml"),
        -8.0,
    ),
    (
        "acceleration-plus-permanent",
        include_str!("../../specs/paper/acceleration-plus-permanent.toml"),
        2.5,
    ),
    (
        "acceleration-plus-periodic",
        include_str!("../../specs/paper/acceleration-plus-periodic.toml"),
        2.5,
    ),
    (
        "acceleration-minus-permanent",
        include_str!("../../specs/paper/acceleration-minus-permanent.toml"),
        -9.0,
    ),
    (
        "acceleration-minus-periodic",
        include_str!("../../specs/paper/acceleration-minus-periodic.toml"),
        -9.0,
    ),
    (
        "position-plus-permanent",
        include_str!("../../specs/paper/position-plus-permanent.toml"),
        40.0,
    ),
    (
        "position-plus-periodic",
        include_str!("../../specs/paper/position-plus-periodic.toml"),
        40.0,
    ),
    (
        "position-minus-permanent",
        include_str!("../../specs/paper/position-minus-permanent.toml"),
        -14.0,
    ),
    (
        "position-minus-periodic",
        include_str!("../../specs/paper/position-minus-periodic.toml"),
        -14.0,
    ),
];

/// A paper cell with its value widened to [0, probe] (or [probe, 0]).
fn cell(i: usize) -> (Model, Property) {
    let (name, text, probe) = CELLS[i];
    let range = if probe > 0.0 {
        format!("[0, {probe}]")
    } else {
        format!("[{probe}, 0]")
    };
    let m = platoon_model::load(name, text, &[("attack1.value".into(), range)])
        .expect("paper cells load");
    let p = resolve("no-collision", &m).expect("built-in");
    (m, p)
}

/// Verify one paper cell (value in [0, probe]) with affine forms: PROVED or REFUTED.
#[divan::bench(args = [0, 2, 6, 10])]
fn verify_paper_cell_affine(bencher: Bencher, i: usize) {
    let (m, p) = cell(i);
    let opts = VerifyOptions::default();
    bencher.bench_local(|| black_box(verify(black_box(&m), &p, &opts).expect("verifies")));
}

/// The same with the interval domain (no refinement): the baseline, UNKNOWN on 100 s.
#[divan::bench(args = [0, 10])]
fn verify_paper_cell_interval(bencher: Bencher, i: usize) {
    let (m, p) = cell(i);
    let opts = VerifyOptions::default()
        .domain(DomainKind::Interval)
        .max_splits(0);
    bencher.bench_local(|| black_box(verify(black_box(&m), &p, &opts).expect("verifies")));
}

/// The certified threshold of one cell (eps = 1e-3).
#[divan::bench(args = [0, 6, 9])]
fn threshold_paper_cell(bencher: Bencher, i: usize) {
    let (name, text, _) = CELLS[i];
    let m = platoon_model::load(name, text, &[]).expect("loads");
    let p = resolve("no-collision", &m).expect("built-in");
    let opts = ThresholdOptions::default();
    bencher.bench_local(|| black_box(threshold(black_box(&m), &p, 0, &opts).expect("threshold")));
}

/// All 12 certified thresholds of the paper's study, one after the other (one core).
#[divan::bench(sample_count = 10)]
fn threshold_all_12_cells(bencher: Bencher) {
    let models: Vec<(Model, Property)> = CELLS
        .iter()
        .map(|(name, text, _)| {
            let m = platoon_model::load(name, text, &[]).expect("loads");
            let p = resolve("no-collision", &m).expect("built-in");
            (m, p)
        })
        .collect();
    let opts = ThresholdOptions::default();
    bencher.bench_local(|| {
        for (m, p) in &models {
            black_box(threshold(m, p, 0, &opts).expect("threshold"));
        }
    });
}

/// A 100-follower platoon, f64, an each-step attacker on cacc1.accdes -> cacc2.acc_prec
/// choosing any value in [-0.5, 0.5] m/s^2 at every step from 10 s: PROVED.
#[divan::bench(sample_count = 5)]
fn verify_100_followers_each_step(bencher: Bencher) {
    let text = "name = \"big\"\nh = 0.1\nT = 100\nprecision = \"f64\"\n[followers]\ncount = 100\nv0 = 10\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nkind = \"permanent\"\nattack_time = 10\nvalue = { each_step = [-0.5, 0.5] }\n";
    let m = platoon_model::load("big", text, &[]).expect("loads");
    let p = resolve("no-collision", &m).expect("built-in");
    let opts = VerifyOptions::default();
    bencher.bench_local(|| black_box(verify(&m, &p, &opts).expect("verifies")));
}

/// Certified threshold of an offset on PLOEG's received u_pred (Plexe's
/// platoon, 4 vehicles, 120 s): the example question.
#[divan::bench(sample_count = 10)]
fn ploeg_u_pred_threshold(bencher: divan::Bencher) {
    let text = include_str!("../../specs/plexe/ploeg.toml").to_string()
        + "\n[[attack]]\nname = \"attack1\"\non = \"car1.u -> cacc2.acc_prec\"\nkind = \"permanent\"\nattack_time = 10.0\nvalue = 1.0\n";
    let m = platoon_model::load("ploeg", &text, &[]).expect("loads");
    let p = platoon_model::property::resolve("no-collision", &m).expect("property");
    bencher.bench(|| {
        platoon_reach::threshold::threshold(
            divan::black_box(&m),
            &p,
            0,
            &platoon_reach::threshold::ThresholdOptions::default(),
        )
    });
}

/// A PLOEG attack cell (an offset of 2 m/s² on car2's received u_pred from
/// 10 s, `plexe/ploeg-gain-margin`) over 100 s: PROVED (target < 20 ms);
/// and over every kd of car2 in [0.3, 0.7] (PROVED, bisecting the gain).
#[divan::bench(args = ["cell", "kd-range"], sample_count = 10)]
fn verify_ploeg_cell(bencher: Bencher, case: &str) {
    let text = include_str!("../../specs/plexe/ploeg-gain-margin.toml");
    let mut set = vec![("T".to_string(), "100".to_string())];
    if case == "kd-range" {
        set.push(("car2.controller.kd".to_string(), "[0.3, 0.7]".to_string()));
    }
    let m = platoon_model::load("ploeg", text, &set).expect("loads");
    let p = resolve("no-collision", &m).expect("built-in");
    let opts = VerifyOptions::default();
    bencher.bench(|| black_box(verify(&m, &p, &opts).expect("verifies")));
}

/// Stealthy attacks (issue 12): an each-step attacker in [0, 40] m on car1's
/// position seen by cacc2 from 10 s, over 100 s, below a 3 m radar
/// cross-check: PROVED that none collides (target < 1 s); and the fallback
/// design (offsets in [4, 100] m caught, ACC on the radar): PROVED.
#[divan::bench(args = ["each-step-radar", "position-radar-fallback"], sample_count = 10)]
fn verify_detectors(bencher: Bencher, name: &str) {
    let text = match name {
        "each-step-radar" => include_str!("../../specs/detectors/each-step-radar.toml"),
        _ => include_str!("../../specs/detectors/position-radar-fallback.toml"),
    };
    let mut m = platoon_model::load(name, text, &[]).expect("loads");
    let p = resolve("no-collision", &m).expect("built-in");
    let p = match name {
        "each-step-radar" => {
            m.assume_stealthy = true;
            platoon_model::property::stealthy(&p, &m, &[])
                .expect("has detectors")
                .expect("compiles")
        }
        _ => p,
    };
    let opts = VerifyOptions::default();
    bencher.bench_local(|| {
        let r = verify(black_box(&m), &p, &opts).expect("verifies");
        assert_eq!(r.outcome, platoon_reach::verify::Outcome::Proved);
        black_box(r)
    });
}

/// The worst stealthy damage (issue 12): the certified bracket of the
/// smallest gap any each-step attacker in [0, 40] m below the 3 m radar
/// check can force over 100 s (target < 1 s): over the whole run, and of
/// car1-car2 after the attack starts (the band-riding witness, the rounding
/// refined); and the unconstrained attacker's for comparison.
#[divan::bench(args = ["stealthy", "stealthy-car1-car2-after-attack", "unconstrained"], sample_count = 10)]
fn worst_each_step_radar(bencher: Bencher, question: &str) {
    let text = include_str!("../../specs/detectors/each-step-radar.toml");
    let mut m = platoon_model::load("each-step-radar", text, &[]).expect("loads");
    m.assume_stealthy = question.starts_with("stealthy");
    let p = match question {
        "stealthy-car1-car2-after-attack" => "always[10.1,] (gap.car2 > 0)",
        _ => "no-collision",
    };
    let p = resolve(p, &m).expect("compiles");
    let opts = platoon_reach::worst::WorstOptions::default();
    bencher.bench_local(|| {
        let r = platoon_reach::worst::worst(black_box(&m), &p, &opts).expect("brackets");
        assert!(r.certified, "{:?}", r.reason);
        black_box(r)
    });
}

/// A bounded any-time jammer on the paper's 4-car platoon over 100 s (issue
/// 11): car1's position for car2 jammed at the steps the attacker chooses,
/// in bursts of at most 0.6 s (PROVED, margin 0.09 m), and unbounded
/// (REFUTED by jamming throughout, the witness replayed).
#[divan::bench(args = ["max_burst=0.6", "unbounded"], sample_count = 10)]
fn verify_bounded_jammer(bencher: Bencher, case: &str) {
    let text = include_str!("../../specs/paper/position-plus-permanent.toml");
    let mut set: Vec<(String, String)> = [
        ("attack1.shape", "\"jam\""),
        ("attack1.value", "0"),
        ("attack1.chosen", "true"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    if let Some(b) = case.strip_prefix("max_burst=") {
        set.push(("attack1.max_burst".to_string(), b.to_string()));
    }
    let m = platoon_model::load("jammer", text, &set).expect("loads");
    let p = resolve("no-collision", &m).expect("built-in");
    let opts = VerifyOptions::default();
    bencher.bench(|| black_box(verify(&m, &p, &opts).expect("verifies")));
}
