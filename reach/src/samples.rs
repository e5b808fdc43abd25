//! Sample points of a parameter box, for the figures (`verify --tube-plot`
//! draws them on the bands) and the self-checks (each must lie inside the
//! box's enclosure): one generator, so both look at the same points.

use platoon_model::radar::Played;
use platoon_model::{AttackValue, Model, Param, ParamId};
use std::sync::Arc;

/// A point of the box to simulate on top of the bands.
#[derive(Clone, Debug)]
pub struct Sample {
    /// `centre`, `corner 3`, ...
    pub label: String,
    pub model: Model,
}

/// A small deterministic generator (SplitMix64): figures are reproducible.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn coin(&mut self) -> bool {
        self.next() >> 63 == 1
    }
    /// Uniform in [-b, b].
    fn within(&mut self, b: f64) -> f64 {
        let u = (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        (b * (2.0 * u - 1.0)).clamp(-b, b)
    }
}

/// Points of the box: its centre first, then corners (all of them when at most
/// `max - 1`, else the all-low and all-high corners and random others). An
/// each-step attacker plays its mid value at the centre and a random sequence
/// of its bounds (bang-bang) at every corner. The radar's noise is 0 at the
/// centre, and at the corners in turn a random sequence of its bounds
/// (bang-bang) and a uniformly random one. An uncertain attack start is a
/// parameter like any other: its corners are the range's ends, which are
/// starts the range covers (never rounded to the grid).
pub fn samples(model: &Model, max: usize, seed: u64) -> Vec<Sample> {
    let dims: Vec<(ParamId, f64, f64)> = model
        .uncertain()
        .into_iter()
        .filter(|id| !matches!(id, ParamId::AttackValue(j) if matches!(model.attacks[*j].value, AttackValue::EachStep(..))))
        .map(|id| {
            let p = model.param(id);
            (id, p.lo(), p.hi())
        })
        .collect();
    let each_step: Vec<(usize, f64, f64)> = model
        .attacks
        .iter()
        .enumerate()
        .filter_map(|(j, a)| match a.value {
            AttackValue::EachStep(lo, hi) => Some((j, lo, hi)),
            _ => None,
        })
        .collect();
    let noisy = model.noisy_channels();
    let mut rng = SplitMix(seed);
    let mut corner = 0usize;
    let mut point = |pick: &dyn Fn(usize, f64, f64) -> f64, rng: Option<&mut SplitMix>| {
        let mut m = model.clone();
        for (i, &(id, lo, hi)) in dims.iter().enumerate() {
            m.set_param(id, Param::Point(pick(i, lo, hi)));
        }
        let mut rng = rng;
        for &(j, lo, hi) in &each_step {
            let seq: Vec<f64> = (0..=model.steps)
                .map(|_| match rng.as_deref_mut() {
                    Some(r) => {
                        if r.coin() {
                            hi
                        } else {
                            lo
                        }
                    }
                    None => lo + (hi - lo) / 2.0,
                })
                .collect();
            // Only choices the attacker may make: lags on the grid, a
            // bounded jam's bounds kept.
            let a = &model.attacks[j];
            let seq = match &a.schedule {
                Some(s) => platoon_model::choice::admissible(a, &seq, s, model.h),
                None => seq,
            };
            m.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
        }
        crate::verify::admissible_lags(&mut m);
        let bang_bang = corner % 2 == 0;
        if rng.is_some() {
            corner += 1;
        }
        m.radar.played = noisy
            .iter()
            .map(|&(i, c)| {
                let b = model.radar.bound(c);
                let values = (0..=model.steps)
                    .map(|_| match rng.as_deref_mut() {
                        Some(r) if bang_bang => {
                            if r.coin() {
                                b
                            } else {
                                -b
                            }
                        }
                        Some(r) => r.within(b),
                        None => 0.0,
                    })
                    .collect();
                Played {
                    car: i,
                    channel: c,
                    values: Arc::new(values),
                }
            })
            .collect();
        m
    };
    let mut out = vec![Sample {
        label: "centre".into(),
        model: point(&|_, lo, hi| lo + (hi - lo) / 2.0, None),
    }];
    if dims.is_empty() && each_step.is_empty() && noisy.is_empty() {
        return out;
    }
    let d = dims.len();
    let want = max.saturating_sub(1).max(1);
    let corners: Vec<u64> = if d < 63 && (1u64 << d) <= want as u64 {
        (0..(1u64 << d)).collect()
    } else {
        let mut c = vec![0, u64::MAX];
        while c.len() < want {
            c.push(rng.next());
        }
        c
    };
    // With only each-step attackers and noise, every "corner" is another random sequence.
    let n = if d == 0 { want } else { corners.len() };
    for i in 0..n {
        let bits = corners.get(i).copied().unwrap_or(0);
        let m = point(
            &|k, lo, hi| if (bits >> (k % 64)) & 1 == 1 { hi } else { lo },
            Some(&mut rng),
        );
        out.push(Sample {
            label: format!("corner {}", i + 1),
            model: m,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::speed_plus_permanent as model;

    #[test]
    fn samples_are_the_centre_and_corners() {
        let m = model(&[("attack1.value", "[0, 14]"), ("car1.x0", "[24, 26]")]);
        let s = samples(&m, 9, 1);
        assert_eq!(s.len(), 5);
        assert_eq!(s[0].model.param(ParamId::AttackValue(0)), Param::Point(7.0));
        assert_eq!(s[0].model.param(ParamId::CarX0(0)), Param::Point(25.0));
        let mut corners: Vec<(f64, f64)> = s[1..]
            .iter()
            .map(|x| {
                (
                    x.model.param(ParamId::AttackValue(0)).lo(),
                    x.model.param(ParamId::CarX0(0)).lo(),
                )
            })
            .collect();
        corners.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            corners,
            [(0.0, 24.0), (0.0, 26.0), (14.0, 24.0), (14.0, 26.0)]
        );
        assert!(s.iter().all(|x| x.model.uncertain().is_empty()));
    }

    #[test]
    fn each_step_samples_play_their_bounds() {
        let m = model(&[("attack1.value", "{ each_step = [-1, 1] }")]);
        let s = samples(&m, 5, 7);
        assert_eq!(s.len(), 5);
        let AttackValue::Sequence(c) = &s[0].model.attacks[0].value else {
            panic!("the centre plays a sequence")
        };
        assert!(c.iter().all(|&v| v == 0.0));
        let AttackValue::Sequence(r) = &s[1].model.attacks[0].value else {
            panic!("a corner plays a sequence")
        };
        assert!(r.iter().all(|&v| v == 1.0 || v == -1.0));
        assert!(r.contains(&1.0) && r.contains(&-1.0));
    }

    #[test]
    fn uncertain_starts_are_sampled_at_the_range_ends_not_the_grid() {
        // 18.9 is the typed start; the grid value 189 * 0.1 is 18.900000000000002.
        let m = model(&[("attack1.attack_time", "[18.9, 19]")]);
        let s = samples(&m, 5, 3);
        let starts: Vec<f64> = s
            .iter()
            .map(|x| x.model.param(ParamId::AttackTime(0)).lo())
            .collect();
        assert!(starts.contains(&18.9), "{starts:?}");
        assert!(starts.contains(&19.0), "{starts:?}");
        assert!(
            starts.iter().all(|&t| (18.9..=19.0).contains(&t)),
            "{starts:?}"
        );
    }
}
