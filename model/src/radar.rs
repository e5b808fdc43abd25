//! The on-board radar: what a car measures of the vehicle ahead, and its
//! bounded noise (beyond-the-paper.md, section 2: radar readings are on board,
//! a V2V attacker cannot alter them; they may carry a bounded noise).
//!
//! [`reading`] is the one place a radar reading is computed: the Plexe laws'
//! gap (and ACC's and PLOEG's predecessor speed), the radar-gap and
//! radar-speed detectors and the ACC fallback all read it. A reading is the
//! true gap and predecessor speed plus that step's noise, `|n| <= bound`, a
//! fresh value at every evaluation of the car's controller; the run's
//! [`Drive`] supplies it ([`Drive::radar_noise`]): one symbol per car, channel
//! and step in a reach run (like an each-step attack value), a seeded
//! pseudo-random sequence in a simulation ([`RadarNoise::seeded`]), or the
//! explicit sequence of a counterexample being replayed
//! ([`RadarNoise::played`]). A bound of 0 (the default) is the exact radar:
//! no noise is asked for and the reading is the true values, bit for bit.

use crate::control::radar_gap;
use crate::domain::Domain;
use crate::model::Model;
use crate::step::Drive;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// What a radar measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Channel {
    /// The gap to the predecessor's rear bumper (m).
    Gap,
    /// The predecessor's speed (m/s); the relative speed is it minus the car's own.
    Speed,
}

impl Channel {
    pub const ALL: [Channel; 2] = [Channel::Gap, Channel::Speed];

    pub fn name(self) -> &'static str {
        match self {
            Channel::Gap => "gap",
            Channel::Speed => "speed",
        }
    }
}

/// A car's radar reading at one evaluation of its controller.
#[derive(Clone, Debug)]
pub struct Radar<D> {
    /// (x_prec - len_prec) - x, plus the gap noise.
    pub gap: D,
    /// v_prec plus the speed noise: the relative speed the radar measures is
    /// this minus the car's own speed.
    pub pred_speed: D,
}

impl<D: Domain> Radar<D> {
    /// The reading of a car at `x` behind a vehicle at `x_prec` (length
    /// `len_prec`) moving at `v_prec`, with each channel's noise if it has one.
    #[inline(always)]
    pub fn measure(
        x_prec: &D,
        len_prec: f64,
        x: &D,
        v_prec: &D,
        gap_noise: Option<D>,
        speed_noise: Option<D>,
    ) -> Radar<D> {
        let gap = radar_gap(x_prec, len_prec, x);
        Radar {
            gap: match gap_noise {
                Some(n) => gap.add(&n),
                None => gap,
            },
            pred_speed: match speed_noise {
                Some(n) => v_prec.add(&n),
                None => v_prec.clone(),
            },
        }
    }

    /// The relative speed the radar measures for a car at speed `v`: pred_speed - v.
    #[inline(always)]
    pub fn relative_speed(&self, v: &D) -> D {
        self.pred_speed.sub(v)
    }
}

/// Car `i`'s radar reading at evaluation step `k` from the outputs `from`
/// (the true positions and speeds), the noise of each noisy channel it reads
/// from `drive`.
#[inline(always)]
pub fn reading<D: Domain, R: Drive<D>>(
    m: &Model,
    i: usize,
    k: usize,
    from: &[D],
    drive: &mut R,
) -> Radar<D> {
    let l = m.layout;
    let mut noise = |c: Channel| m.noisy(i, c).then(|| drive.radar_noise(i, c, k));
    let gap_noise = noise(Channel::Gap);
    let speed_noise = noise(Channel::Speed);
    Radar::measure(
        &from[l.vehicle_x(i)],
        m.vehicle_length(i),
        &from[l.car_x(i)],
        &from[l.vehicle_v(i)],
        gap_noise,
        speed_noise,
    )
}

/// The radar's noise bounds (every car's the same), and what a simulation plays.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RadarNoise {
    /// |gap noise| <= this (m); 0: the exact gap.
    pub gap: f64,
    /// |speed noise| <= this (m/s); 0: the exact speed.
    pub speed: f64,
    /// The seed of the simulated noise ([`RadarNoise::seeded`]).
    pub seed: u64,
    /// Explicit noise sequences (index = evaluation step) that a simulation
    /// plays instead of the seeded one: a counterexample or a sample.
    pub played: Vec<Played>,
}

/// One car's explicit noise on one channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Played {
    pub car: usize,
    pub channel: Channel,
    pub values: Arc<Vec<f64>>,
}

impl RadarNoise {
    /// The bound of a channel's noise.
    pub fn bound(&self, c: Channel) -> f64 {
        match c {
            Channel::Gap => self.gap,
            Channel::Speed => self.speed,
        }
    }

    /// Whether any channel is noisy.
    pub fn any(&self) -> bool {
        self.gap > 0.0 || self.speed > 0.0
    }

    /// The noise a simulation plays on car `car`'s channel `c` at evaluation
    /// step `k`: the explicit sequence if there is one, else the seeded value.
    pub fn value(&self, car: usize, c: Channel, k: usize) -> f64 {
        match self.played.iter().find(|p| p.car == car && p.channel == c) {
            Some(p) => p.values.get(k).copied().unwrap_or(0.0),
            None => self.seeded(car, c, k),
        }
    }

    /// A pseudo-random value uniform in [-bound, bound], a function of
    /// (seed, car, channel, step) alone (SplitMix64 of their mix), so any
    /// step can be asked in any order.
    pub fn seeded(&self, car: usize, c: Channel, k: usize) -> f64 {
        let b = self.bound(c);
        if b <= 0.0 {
            return 0.0;
        }
        let lane = (car as u64) << 1 | (c == Channel::Speed) as u64;
        let mut z = self
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(lane.wrapping_mul(0xD1B5_4A32_D192_ED03))
            .wrapping_add((k as u64).wrapping_mul(0x8CB9_2BA7_2F3D_8DD7));
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits in [0, 1), then onto [-b, b] (clamped against rounding).
        let u = (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        (b * (2.0 * u - 1.0)).clamp(-b, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_noise_is_within_its_bound_and_varies() {
        let r = RadarNoise {
            gap: 0.2,
            speed: 0.05,
            ..Default::default()
        };
        let g: Vec<f64> = (0..1000).map(|k| r.seeded(1, Channel::Gap, k)).collect();
        assert!(g.iter().all(|x| x.abs() <= 0.2));
        assert!(g.iter().any(|&x| x > 0.15) && g.iter().any(|&x| x < -0.15));
        let s: Vec<f64> = (0..1000).map(|k| r.seeded(1, Channel::Speed, k)).collect();
        assert!(s.iter().all(|x| x.abs() <= 0.05));
        assert_ne!(r.seeded(0, Channel::Gap, 5), r.seeded(1, Channel::Gap, 5));
        let other = RadarNoise {
            seed: 1,
            ..r.clone()
        };
        assert_ne!(
            r.seeded(1, Channel::Gap, 5),
            other.seeded(1, Channel::Gap, 5)
        );
        // No bound, no noise.
        assert_eq!(RadarNoise::default().seeded(0, Channel::Gap, 3), 0.0);
    }

    #[test]
    fn played_sequences_replace_the_seeded_ones() {
        let r = RadarNoise {
            gap: 1.0,
            played: vec![Played {
                car: 2,
                channel: Channel::Gap,
                values: Arc::new(vec![0.5, -1.0]),
            }],
            ..Default::default()
        };
        assert_eq!(r.value(2, Channel::Gap, 1), -1.0);
        assert_eq!(r.value(1, Channel::Gap, 1), r.seeded(1, Channel::Gap, 1));
    }

    #[test]
    fn an_exact_reading_is_the_true_values() {
        let r = Radar::measure(&50.0, 4.0, &30.0, &20.0, None, None);
        assert_eq!(r.gap, 16.0);
        assert_eq!(r.relative_speed(&18.0), 2.0);
        let n = Radar::measure(&50.0, 4.0, &30.0, &20.0, Some(0.25), Some(-0.5));
        assert_eq!(n.gap, 16.25);
        assert_eq!(n.pred_speed, 19.5);
    }
}
