//! On the linear model (f64 precision, no limits), affine forms are exact up
//! to rounding: for a constant attack value in [lo, hi], the enclosure of every
//! gap at every step equals the hull of the two vertex simulations (value = lo,
//! value = hi) to within 1e-9 relative. Intervals are not (the wrapping effect).

use platoon_reach::engine::shape_table;
use platoon_reach::{AffineReach, Algorithm, IntervalReach, RunOptions};
use std::path::PathBuf;

fn cell(name: &str) -> (String, f64) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../specs/paper")
        .join(format!("{name}.toml"));
    let text = std::fs::read_to_string(p).unwrap();
    let probe = text
        .lines()
        .find_map(|l| l.strip_prefix("value = "))
        .unwrap()
        .parse()
        .unwrap();
    (text, probe)
}

const CELLS: [&str; 12] = [
    "speed-plus-permanent",
    "speed-plus-periodic",
    "speed-minus-permanent",
    "speed-minus-periodic",
    "acceleration-plus-permanent",
    "acceleration-plus-periodic",
    "acceleration-minus-permanent",
    "acceleration-minus-periodic",
    "position-plus-permanent",
    "position-plus-periodic",
    "position-minus-permanent",
    "position-minus-periodic",
];

#[test]
fn affine_gap_enclosures_are_the_vertex_hull() {
    for name in CELLS {
        let (text, probe) = cell(name);
        let (lo, hi) = if probe > 0.0 {
            (0.0, probe)
        } else {
            (probe, 0.0)
        };
        let sets = |v: String| {
            vec![
                ("precision".to_string(), "\"f64\"".to_string()),
                ("attack1.value".to_string(), v),
            ]
        };
        let m = platoon_model::load(name, &text, &sets(format!("[{lo}, {hi}]"))).unwrap();
        let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
        let fp = AffineReach::default().flowpipe(
            &platoon_reach::Problem::new(&m, &spec, &shape_table(&m)),
            RunOptions::default(),
        );
        let vertex = |v: f64| {
            let mv = platoon_model::load(name, &text, &sets(format!("{v}"))).unwrap();
            platoon_sim::record(&mv, false).unwrap().0
        };
        let (a, b) = (vertex(lo), vertex(hi));
        let gap0 = a.column_index("gap.car1").unwrap();
        let mut worst = 0.0f64;
        for k in 0..=m.steps {
            for i in 0..3 {
                let (ga, gb) = (a.row(k)[gap0 + i], b.row(k)[gap0 + i]);
                let (elo, ehi) = fp.atoms.get(k, i);
                let scale = ga.abs().max(gb.abs()).max(1.0);
                let err = ((elo - ga.min(gb)).abs()).max((ehi - ga.max(gb)).abs()) / scale;
                worst = worst.max(err);
                assert!(
                    err <= 1e-9,
                    "{name}: gap.car{} at step {k}: [{elo}, {ehi}] vs vertices {ga}, {gb}",
                    i + 1
                );
            }
        }
        assert!(worst > 0.0 || lo == hi, "{name}: suspiciously exact");
        eprintln!("{name}: worst relative deviation {worst:.2e}");
    }
}

#[test]
fn intervals_are_wider_at_the_horizon() {
    let (text, probe) = cell("position-minus-permanent");
    let m = platoon_model::load(
        "x",
        &text,
        &[
            ("precision".into(), "\"f64\"".into()),
            ("attack1.value".into(), format!("[{probe}, 0]")),
        ],
    )
    .unwrap();
    let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
    let shapes = shape_table(&m);
    let aff = AffineReach::default().flowpipe(
        &platoon_reach::Problem::new(&m, &spec, &shapes),
        RunOptions::default(),
    );
    let iv = IntervalReach.flowpipe(
        &platoon_reach::Problem::new(&m, &spec, &shapes),
        RunOptions::default(),
    );
    let w = |fp: &platoon_reach::Flowpipe, k: usize, a: usize| {
        let (lo, hi) = fp.atoms.get(k, a);
        hi - lo
    };
    // Before the attack both are points; long after it intervals have lost all precision.
    assert!(w(&iv, 50, 0) < 1e-9);
    assert!(
        w(&iv, m.steps, 2) > 1e6 * w(&aff, m.steps, 2),
        "{} vs {}",
        w(&iv, m.steps, 2),
        w(&aff, m.steps, 2)
    );
}
