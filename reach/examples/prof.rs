use platoon_reach::engine::shape_table;
use platoon_reach::*;
fn main() {
    let text = std::fs::read_to_string("specs/paper/acceleration-minus-permanent.toml").unwrap();
    let m = platoon_model::load("x", &text, &[("attack1.value".into(), "[-9, 0]".into())]).unwrap();
    let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(200);
    let t = std::time::Instant::now();
    let shapes = shape_table(&m);
    println!("shapes {:?}", t.elapsed());
    let t = std::time::Instant::now();
    for _ in 0..n {
        let fp = AffineReach::default().flowpipe(
            &platoon_reach::Problem::new(&m, &spec, &shapes),
            RunOptions::default(),
        );
        std::hint::black_box(fp);
    }
    println!("flowpipe {:?}", t.elapsed() / n as u32);
    if std::env::args().nth(2).as_deref() == Some("affine") {
        return;
    }
    let t = std::time::Instant::now();
    for _ in 0..n {
        let fp = IntervalReach.flowpipe(
            &platoon_reach::Problem::new(&m, &spec, &shapes),
            RunOptions::default(),
        );
        std::hint::black_box(fp);
    }
    println!("interval {:?}", t.elapsed() / n as u32);
}
