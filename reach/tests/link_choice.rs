//! The enclosures of the attacker's choices on a link, on runs picked to
//! reach their edges: a bounded jam's full bursts (the receiver then holds
//! the oldest message the bound allows) and a chosen lag's extremes, each
//! simulated run inside both domains' tubes at every step, attack outputs
//! included; and the bounded enclosure tighter than the unbounded one.

use platoon_model::property::resolve;
use platoon_model::{AttackValue, Model};
use platoon_reach::engine::shape_table;
use platoon_reach::{AffineReach, Algorithm, IntervalReach, Problem, RunOptions};
use std::sync::Arc;

const BASE: &str = "h = 0.1\nT = 30\nmaster = \"MASTER\"\n[leader]\nx0 = 60.0\nv0 = 10.0\n[gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n[[car]]\nx0 = 41.0\nv0 = 10.0\n[[car]]\nx0 = 22.0\nv0 = 10.0\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 5\n";

fn model(master: &str, attack: &str) -> Model {
    let text = BASE.replace("MASTER", master) + attack;
    platoon_model::load("case.toml", &text, &[]).unwrap()
}

/// Every output of `point`'s run inside both tubes of `boxed`; the widest
/// attack-output enclosure of the affine tube.
fn inside(boxed: &Model, point: &Model) -> f64 {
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
    let attack = boxed.layout.attack(0);
    let mut widest: f64 = 0.0;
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
                if o == attack && *name == "affine" {
                    widest = widest.max(hi - lo);
                }
            }
        }
    }
    widest
}

fn played(m: &Model, seq: Vec<f64>) -> Model {
    let mut p = m.clone();
    p.attacks[0].value = AttackValue::Sequence(Arc::new(seq));
    p
}

#[test]
fn a_bounded_jam_holding_its_oldest_message_is_enclosed() {
    for master in ["synchronous", "jacobi"] {
        for burst in 1..=4usize {
            let m = model(
                master,
                &format!(
                    "shape = \"jam\"\nchosen = true\nmax_burst = {}\n",
                    burst as f64 / 10.0
                ),
            );
            let s = m.attacks[0].schedule.clone().unwrap();
            // Full bursts, one message through between them, from the first
            // active step; and bursts shifted by one step.
            for shift in 0..2 {
                let seq: Vec<f64> = (0..=m.steps)
                    .map(|k| {
                        let on = s.active(k) && (k + shift) % (burst + 1) != 0;
                        if on {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let seq = platoon_model::choice::admissible(&m.attacks[0], &seq, &s, m.h);
                assert!(platoon_model::choice::check(&m.attacks[0], &seq, &s, m.h).is_ok());
                let longest = seq.split(|&v| v < 0.5).map(|r| r.len()).max().unwrap();
                assert_eq!(longest, burst, "{master}: the run reaches its bound");
                inside(&m, &played(&m, seq.clone()));
                // The bound restricts the choices, not what they do: the
                // same run as the unbounded jam's, bit for bit.
                let mut free = m.clone();
                free.attacks[0].bounds = Default::default();
                free.set_shape(0, free.attacks[0].shape);
                assert_eq!(
                    ports(&played(&m, seq.clone())),
                    ports(&played(&free, seq)),
                    "{master}, burst {burst}"
                );
            }
        }
    }
}

/// The ports' outputs of `m`'s run, row by row (no history slots: a
/// bounded jam keeps some, the unbounded none).
fn ports(m: &Model) -> Vec<Vec<u64>> {
    let (trace, _) = platoon_sim::record(m, false).unwrap();
    (0..trace.rows())
        .map(|k| {
            trace.row(k)[1..1 + m.layout.outputs()]
                .iter()
                .map(|v| v.to_bits())
                .collect()
        })
        .collect()
}

#[test]
fn a_burst_bound_keeps_the_held_value_within_the_last_messages() {
    // Unbounded, a jam of chosen steps may hold car1's position from the
    // attack's start: the enclosure of what car2 reads spans the whole
    // drive. With bursts of at most 0.3 s it spans about four steps' drive
    // (10 m/s, 0.1 s steps).
    let unbounded = model("synchronous", "shape = \"jam\"\nchosen = true\n");
    let bounded = model(
        "synchronous",
        "shape = \"jam\"\nchosen = true\nmax_burst = 0.3\n",
    );
    let all = |m: &Model| played(m, vec![0.0; m.steps + 1]);
    let wide = inside(&unbounded, &all(&unbounded));
    let narrow = inside(&bounded, &all(&bounded));
    assert!(wide > 100.0, "unbounded: {wide}");
    assert!(narrow < 6.0, "bounded: {narrow}");
}

#[test]
fn a_chosen_lag_at_its_extremes_is_enclosed() {
    for master in ["synchronous", "jacobi"] {
        for (lo, hi) in [(1usize, 1usize), (1, 3), (2, 5), (250, 400)] {
            let m = model(
                master,
                &format!(
                    "shape = \"delay\"\nlag = [{}, {}]\nchosen = true\n",
                    lo as f64 / 10.0,
                    hi as f64 / 10.0
                ),
            );
            let h = m.h;
            for pattern in 0..3 {
                let seq: Vec<f64> = (0..=m.steps)
                    .map(|k| {
                        let d = match pattern {
                            0 => hi,
                            1 => {
                                if k % 7 < 3 {
                                    lo
                                } else {
                                    hi
                                }
                            }
                            _ => lo + k % (hi - lo + 1),
                        };
                        d as f64 * h
                    })
                    .collect();
                let p = played(&m, seq.clone());
                inside(&m, &p);
                if master == "synchronous" {
                    delivered_as_defined(&p, &seq);
                }
            }
            // One lag d at every step is the delay of lag d, bit for bit.
            for d in [lo, hi] {
                let fixed = model(
                    master,
                    &format!("shape = \"delay\"\ndelay = {}\n", d as f64 / 10.0),
                );
                let chosen = played(&m, vec![d as f64 * h; m.steps + 1]);
                assert_eq!(
                    ports(&chosen),
                    ports(&fixed),
                    "{master}, lag {d} of [{lo}, {hi}]"
                );
            }
        }
    }
}

/// On the synchronous master, what the receiver of a delay of chosen lags
/// `seq` gets, from the definition: at an active step k the input of step
/// k - d_k when every step from it to k is active (it was sent during this
/// burst), else the last value it got; inactive, the input.
fn delivered_as_defined(m: &Model, seq: &[f64]) {
    let (trace, _) = platoon_sim::record(m, false).unwrap();
    let a = &m.attacks[0];
    let s = a.schedule.clone().unwrap();
    let (inp, out) = (1 + a.input as usize, 1 + m.layout.attack(0));
    for (k, &lag) in seq.iter().enumerate().take(m.steps + 1) {
        let d = (lag / m.h).round() as usize;
        let want = if !s.active(k) {
            trace.row(k)[inp]
        } else if k >= d && (k - d..=k).all(|i| s.active(i)) {
            trace.row(k - d)[inp]
        } else if k == 0 {
            trace.row(0)[inp]
        } else {
            trace.row(k - 1)[out]
        };
        assert_eq!(
            trace.row(k)[out].to_bits(),
            want.to_bits(),
            "step {k}, lag {d}"
        );
    }
}
