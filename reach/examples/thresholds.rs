use platoon_reach::threshold::{threshold, ThresholdOptions};
use std::time::Instant;

fn main() {
    let mut names: Vec<_> = std::fs::read_dir("specs/paper")
        .unwrap()
        .map(|f| f.unwrap().path())
        .collect();
    names.sort();
    let total = Instant::now();
    for p in names {
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if name == "nominal" {
            continue;
        }
        let mut sets = vec![];
        if let Some(prec) = std::env::args().nth(1) {
            sets.push(("precision".to_string(), format!("\"{prec}\"")));
        }
        let m = platoon_model::load(&name, &text, &sets).unwrap();
        let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
        let t = Instant::now();
        let r = threshold(&m, &spec, 0, &ThresholdOptions::default()).unwrap();
        println!(
            "{name:32} {:10} safe={:?} unsafe={:?} method={} passes={} sims={} {:?} {}",
            r.outcome.name(),
            r.safe,
            r.unsafe_,
            r.method,
            r.reach_passes,
            r.simulations,
            t.elapsed(),
            r.reason.unwrap_or_default()
        );
    }
    println!("total {:?}", total.elapsed());
}
