use platoon_reach::engine::Rounding;
use platoon_reach::method::{AffineReach, Method};
use platoon_reach::worst::{worst, WorstOptions};
fn main() {
    let text = std::fs::read_to_string("specs/detectors/each-step-radar.toml").unwrap();
    let mut m = platoon_model::load("x", &text, &[]).unwrap();
    m.assume_stealthy = true;
    let p = platoon_model::property::resolve("always[10.1,] (gap.car2 > 0)", &m).unwrap();
    for (w, g) in [(16, 16), (4, 64), (1, 256), (1, 1000), (4, 250), (16, 63)] {
        let t = std::time::Instant::now();
        let o = WorstOptions::default().max_splits(0).method(Method::Affine(
            AffineReach::default().with_rounding(Rounding {
                window: w,
                generations: g,
            }),
        ));
        let r = worst(&m, &p, &o).unwrap();
        println!("w{w} g{g}: [{}, {:?}] {:?}", r.lower, r.upper, t.elapsed());
    }
}
