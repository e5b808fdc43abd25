use platoon_reach::verify::{verify, VerifyOptions};
use std::time::Instant;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(100);
    let prec = std::env::args().nth(2).unwrap_or("f64".into());
    let text = format!("name = \"big\"\nh = 0.1\nT = 100\nprecision = \"{prec}\"\n[followers]\ncount = {n}\nv0 = 10\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nkind = \"permanent\"\nattack_time = 10\nvalue = {{ each_step = [-0.5, 0.5] }}\n");
    let m = platoon_model::load("big", &text, &[]).unwrap();
    let p = platoon_model::property::resolve("no-collision", &m).unwrap();
    let t = Instant::now();
    let r = verify(&m, &p, &VerifyOptions::default()).unwrap();
    println!(
        "{n} followers {prec}: {} in {:?} margin {:?} {:?}",
        r.outcome.name(),
        t.elapsed(),
        r.margin,
        r.reason
    );
}
