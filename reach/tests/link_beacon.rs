//! The enclosures of a link's beacon and loss, on runs picked to reach the
//! edges of its held window: the most messages lost in a row its bounds
//! allow (the receiver then holds the oldest value the window keeps), each
//! simulated run inside both domains' tubes at every step, the link's
//! output included; and, bit for bit, what the receiver gets against the
//! definition (docs/link-attacks.md, "Beacons and loss").

use platoon_model::property::resolve;
use platoon_model::{AttackValue, Model};
use platoon_reach::engine::shape_table;
use platoon_reach::{AffineReach, Algorithm, IntervalReach, Problem, RunOptions};
use std::sync::Arc;

const BASE: &str = "h = 0.1\nT = 30\nmaster = \"MASTER\"\n[leader]\nx0 = 60.0\nv0 = 10.0\n[gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n[[car]]\nx0 = 41.0\nv0 = 10.0\n[[car]]\nx0 = 22.0\nv0 = 10.0\n[[link]]\non = \"car1.x -> cacc2.x_prec\"\n";

fn model(master: &str, link: &str) -> Model {
    let text = BASE.replace("MASTER", master) + link;
    platoon_model::load("case.toml", &text, &[]).unwrap()
}

/// Every output of `point`'s run inside both tubes of `boxed`.
fn inside(boxed: &Model, point: &Model) {
    let spec = resolve("no-collision", boxed).unwrap();
    let shapes = shape_table(boxed);
    let opts = RunOptions {
        record_outputs: true,
        capture: platoon_reach::Capture::None,
    };
    let p = Problem::new(boxed, &spec, &shapes);
    let tubes = [
        ("affine", AffineReach::default().flowpipe(&p, opts)),
        ("interval", IntervalReach.flowpipe(&p, opts)),
    ];
    let (trace, _) = platoon_sim::record(point, false).unwrap();
    for (name, fp) in &tubes {
        for k in 0..=boxed.steps {
            for o in 0..boxed.layout.outputs() {
                let (lo, hi) = fp.output(k, o);
                let v = trace.row(k)[1 + o];
                assert!(
                    lo <= v && v <= hi,
                    "{name}: {} = {v} outside [{lo}, {hi}] at step {k}",
                    boxed.output_name(o)
                );
            }
        }
    }
}

fn played(m: &Model, seq: Vec<f64>) -> Model {
    let mut p = m.clone();
    p.attacks[0].value = AttackValue::Sequence(Arc::new(seq));
    p
}

/// On the synchronous master, what the receiver gets from the definition:
/// the input at a message step the network is up, else the last value it
/// got (the first input at step 0).
fn delivered_as_defined(m: &Model, seq: &[f64]) {
    let (trace, _) = platoon_sim::record(m, false).unwrap();
    let a = &m.attacks[0];
    let b = a.beacon.unwrap();
    let (inp, out) = (1 + a.input as usize, 1 + m.layout.attack(0));
    for (k, &c) in seq.iter().enumerate().take(m.steps + 1) {
        let want = if k % b.period == b.phase && c <= 0.5 {
            trace.row(k)[inp]
        } else if k == 0 {
            trace.row(0)[inp]
        } else {
            trace.row(k - 1)[out]
        };
        assert_eq!(trace.row(k)[out].to_bits(), want.to_bits(), "step {k}");
    }
}

/// The network down at `lost` consecutive messages from the `from`th one
/// on, repeating every `every` messages.
fn losing(m: &Model, from: usize, lost: usize, every: usize) -> Vec<f64> {
    let b = m.attacks[0].beacon.unwrap();
    (0..=m.steps)
        .map(|k| {
            let msg = k % b.period == b.phase;
            let i = k / b.period;
            f64::from(u8::from(msg && i >= from && (i - from) % every < lost))
        })
        .collect()
}

#[test]
fn the_most_messages_a_total_allows_lost_in_a_row_are_enclosed() {
    for master in ["synchronous", "jacobi"] {
        for (period, phase) in [(1, 0), (3, 0), (3, 2), (5, 1)] {
            for lost in 1..=3usize {
                let link = format!(
                    "beacon = {}\nphase = {}\nloss = {{ max_lost = {} }}\n",
                    period as f64 / 10.0,
                    phase as f64 / 10.0,
                    lost as f64 / 10.0
                );
                let m = model(master, &link);
                let w = m.attacks[0].held_window().unwrap();
                assert_eq!(w, (lost + 1) * period - 1, "{link}");
                let seq = losing(&m, 10, lost, 1000);
                let s = m.attacks[0].schedule.clone().unwrap();
                platoon_model::choice::check(&m.attacks[0], &seq, &s, m.h).unwrap();
                let point = played(&m, seq.clone());
                inside(&m, &point);
                if master == "synchronous" {
                    delivered_as_defined(&point, &seq);
                }
            }
        }
    }
}

#[test]
fn outages_up_to_their_burst_with_a_message_between_are_enclosed() {
    for master in ["synchronous", "jacobi"] {
        for (period, burst) in [(1, 3), (2, 3), (3, 4), (3, 6)] {
            let link = format!(
                "beacon = {}\nloss = {{ max_burst = {}, min_dwell = {} }}\n",
                period as f64 / 10.0,
                burst as f64 / 10.0,
                period as f64 / 10.0,
            );
            let m = model(master, &link);
            assert_eq!(m.attacks[0].held_window(), Some(burst + 2 * period - 2));
            // Down for the burst from the step after a message, then up for
            // a period (one message through), again.
            let s = m.attacks[0].schedule.clone().unwrap();
            let seq: Vec<f64> = (0..=m.steps)
                .map(|k| {
                    let r = (k + burst + period - 1) % (burst + period);
                    f64::from(u8::from(k > 20 && r < burst))
                })
                .collect();
            let seq = platoon_model::choice::admissible(&m.attacks[0], &seq, &s, m.h);
            platoon_model::choice::check(&m.attacks[0], &seq, &s, m.h).unwrap();
            assert!(seq.iter().filter(|&&c| c > 0.5).count() > 100, "{link}");
            let point = played(&m, seq.clone());
            inside(&m, &point);
            if master == "synchronous" {
                delivered_as_defined(&point, &seq);
            }
        }
    }
}

#[test]
fn a_beacon_alone_is_enclosed_exactly() {
    for master in ["synchronous", "jacobi"] {
        let m = model(master, "beacon = 0.4\nphase = 0.3\n");
        let seq = vec![0.0; m.steps + 1];
        inside(&m, &m);
        if master == "synchronous" {
            delivered_as_defined(&m, &seq);
        }
    }
}
