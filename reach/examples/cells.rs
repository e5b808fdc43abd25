use platoon_reach::*;
use std::time::Instant;

fn main() {
    for f in std::fs::read_dir("specs/paper").unwrap() {
        let p = f.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if name == "nominal" {
            continue;
        }
        let probe: f64 = text
            .lines()
            .find_map(|l| l.strip_prefix("value = "))
            .unwrap()
            .parse()
            .unwrap();
        let range = if probe > 0.0 {
            format!("[0, {probe}]")
        } else {
            format!("[{probe}, 0]")
        };
        let m =
            platoon_model::load(&name, &text, &[("attack1.value".into(), range.clone())]).unwrap();
        let spec = platoon_model::property::resolve("no-collision", &m).unwrap();
        for d in [DomainKind::Affine, DomainKind::Interval] {
            let t = Instant::now();
            let r = verify::verify(&m, &spec, &VerifyOptions::default().domain(d)).unwrap();
            let cex = r
                .counterexample
                .as_ref()
                .map(|c| {
                    format!(
                        "{:?} t={} {:?} gap={:.3}",
                        c.point, c.time, c.vehicles, c.value
                    )
                })
                .unwrap_or_default();
            println!(
                "{name:32} {range:12} {:8} {:8} splits={:3} margin={:?} {:?} {}",
                d.name(),
                r.outcome.name(),
                r.splits,
                r.margin.map(|m| (m * 1000.0).round() / 1000.0),
                t.elapsed(),
                cex
            );
        }
    }
}
