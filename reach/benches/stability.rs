//! Certified string stability of the bundled Plexe controllers: one
//! `stability::analyse` per controller and time model, as `platoon
//! stability` runs it (the verdict with its exact decision, the H-infinity
//! norm to 1e-6, for ACC and PLOEG the smallest time gap to 1e-3 s).
//! Target: under 10 ms each.
//!
//! `cargo bench -p platoon-reach --bench stability`

use divan::black_box;
use platoon_model::Model;
use platoon_reach::stability::{analyse, TimeModel};

fn main() {
    divan::main();
}

const SPECS: [(&str, &str); 4] = [
    ("acc", include_str!("../../specs/plexe/acc.toml")),
    ("cacc", include_str!("../../specs/plexe/cacc.toml")),
    ("ploeg", include_str!("../../specs/plexe/ploeg.toml")),
    ("flatbed", include_str!("../../specs/plexe/flatbed.toml")),
];

fn model(name: &str) -> Model {
    let text = SPECS.iter().find(|s| s.0 == name).unwrap().1;
    platoon_model::load(name, text, &[]).unwrap()
}

#[divan::bench(args = ["acc", "cacc", "ploeg", "flatbed"])]
fn discrete(bencher: divan::Bencher, name: &str) {
    let m = model(name);
    bencher.bench(|| analyse(black_box(&m), TimeModel::Discrete).unwrap());
}

#[divan::bench(args = ["acc", "cacc", "ploeg", "flatbed"])]
fn continuous(bencher: divan::Bencher, name: &str) {
    let m = model(name);
    bencher.bench(|| analyse(black_box(&m), TimeModel::Continuous).unwrap());
}
