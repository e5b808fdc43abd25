use platoon_reach::engine::shape_table;
use platoon_reach::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec_path = &args[1];
    let sets: Vec<(String, String)> = args[2..]
        .iter()
        .map(|s| {
            let (a, b) = s.split_once('=').unwrap();
            (a.to_string(), b.to_string())
        })
        .collect();
    let text = std::fs::read_to_string(spec_path).unwrap();
    let m = platoon_model::load(spec_path, &text, &sets).unwrap();
    let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
    let shapes = shape_table(&m);
    for (name, fp) in [
        ("affine", {
            let t = Instant::now();
            let f = AffineReach::default().flowpipe(
                &platoon_reach::Problem::new(&m, &spec, &shapes),
                RunOptions::default(),
            );
            println!("affine {:?}", t.elapsed());
            f
        }),
        ("interval", {
            let t = Instant::now();
            let f = IntervalReach.flowpipe(
                &platoon_reach::Problem::new(&m, &spec, &shapes),
                RunOptions::default(),
            );
            println!("interval {:?}", t.elapsed());
            f
        }),
    ] {
        let c = spec.check(&fp.atoms);
        println!("{name}: {:?}", c);
        for k in [0, 100, 200, 500, 1000usize.min(m.steps)] {
            let row: Vec<String> = (0..spec.atoms().len())
                .map(|a| {
                    let (lo, hi) = fp.atoms.get(k, a);
                    format!("[{lo:.6}, {hi:.6}] w={:.3e}", hi - lo)
                })
                .collect();
            println!("  k={k}: {}", row.join("  "));
        }
    }
}
