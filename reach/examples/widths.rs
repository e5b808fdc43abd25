//! The README's table: gap enclosure widths of Affine and Interval against the
//! exact spread (the two vertex simulations), f64 precision.
use platoon_reach::engine::shape_table;
use platoon_reach::{AffineReach, Algorithm, IntervalReach, RunOptions};

fn main() {
    println!("| cell (value range) | gap | t (s) | exact spread (vertex runs) | Affine width | Interval width |");
    println!("|---|---|---:|---:|---:|---:|");
    for (cell, range, atom) in [
        ("position-minus-permanent", "[-14, 0]", 1usize),
        ("acceleration-plus-permanent", "[0, 2.5]", 1),
        ("speed-plus-periodic", "[0, 14]", 0),
    ] {
        let text = std::fs::read_to_string(format!("specs/paper/{cell}.toml")).unwrap();
        let sets = |v: &str| {
            vec![
                ("precision".to_string(), "\"f64\"".to_string()),
                ("attack1.value".to_string(), v.to_string()),
            ]
        };
        let m = platoon_model::load(cell, &text, &sets(range)).unwrap();
        let p = platoon_model::property::resolve("no-collision", &m).unwrap();
        let sh = shape_table(&m);
        let a = AffineReach::default().flowpipe(
            &platoon_reach::Problem::new(&m, &p, &sh),
            RunOptions::default(),
        );
        let i = IntervalReach.flowpipe(
            &platoon_reach::Problem::new(&m, &p, &sh),
            RunOptions::default(),
        );
        let bounds: Vec<f64> = range
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(|s| s.trim().parse().unwrap())
            .collect();
        let run = |v: f64| {
            platoon_sim::record(
                &platoon_model::load(cell, &text, &sets(&format!("{v}"))).unwrap(),
                false,
            )
            .unwrap()
            .0
        };
        let (lo, hi) = (run(bounds[0]), run(bounds[1]));
        let c = lo.column_index(&format!("gap.car{}", atom + 1)).unwrap();
        for t in [20.0, 50.0, 100.0] {
            let k = (t / m.h).round() as usize;
            let spread = (lo.row(k)[c] - hi.row(k)[c]).abs();
            let w = |fp: &platoon_reach::Flowpipe| {
                let (l, h) = fp.atoms.get(k, atom);
                h - l
            };
            println!(
                "| {cell} {range} | gap.car{} | {t} | {:.6} | {:.6} | {:.3e} |",
                atom + 1,
                spread,
                w(&a),
                w(&i)
            );
        }
    }
}
