//! Certified string stability on the bundled Plexe scenarios.

use platoon_reach::stability::{analyse, TimeModel};

fn plexe(name: &str) -> platoon_model::Model {
    let path = format!("{}/../specs/plexe/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    platoon_model::load(&path, &text, &[]).unwrap()
}

#[test]
fn print_all() {
    for n in ["acc", "cacc", "ploeg", "flatbed"] {
        for t in [TimeModel::Discrete, TimeModel::Continuous] {
            let m = plexe(n);
            let s = std::time::Instant::now();
            let r = analyse(&m, t);
            println!("{n} {t:?} {:?} {:?}", s.elapsed(), r);
        }
    }
}

#[test]
fn timing_parts() {
    use platoon_reach::stability::gamma_of;
    for n in ["acc", "ploeg"] {
        let m = plexe(n);
        let law = m.caccs[1].law;
        let s = std::time::Instant::now();
        let (g, _) = gamma_of(&m, 1, &law, TimeModel::Discrete).unwrap();
        println!("{n} gamma {:?}", s.elapsed());
        let s = std::time::Instant::now();
        let v = g.verdict();
        println!("{n} verdict {:?} {v:?}", s.elapsed());
        let s = std::time::Instant::now();
        let b = g.norm(1e-6);
        println!("{n} norm {:?} {b:?}", s.elapsed());
        let s = std::time::Instant::now();
        let b = g.bounded_by(&platoon_reach::stability::poly::ratio(1, 1));
        println!("{n} one decision {:?} {b:?} {:?}", s.elapsed(), g.num);
    }
}

#[test]
fn timing_gap_parts() {
    use platoon_reach::stability::{extract, Gamma};
    let m = plexe("ploeg");
    let law = m.caccs[1].law;
    let l = extract::linearise(&m, 1, &law, TimeModel::Discrete).unwrap();
    let s = std::time::Instant::now();
    let v = platoon_reach::stability::vehicle_transfer(&l.vehicle);
    println!("transfer {:?}", s.elapsed());
    let s = std::time::Instant::now();
    let (g, _) = extract::gains(
        &m,
        1,
        &extract::with_headway(&law, 0.3),
        TimeModel::Discrete,
    )
    .unwrap();
    println!("gains {:?}", s.elapsed());
    let s = std::time::Instant::now();
    let gm = Gamma::of(&v, &g.own, &g.prec, TimeModel::Discrete, m.h);
    println!("of {:?}", s.elapsed());
    let s = std::time::Instant::now();
    let st = gm.internally_stable();
    println!("schur {:?} {st}", s.elapsed());
    let s = std::time::Instant::now();
    let b = gm.bounded_by(&platoon_reach::stability::poly::ratio(1, 1));
    println!("bounded {:?} {b}", s.elapsed());
}
