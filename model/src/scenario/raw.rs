//! The scenario file as serde reads it: every field optional and spanned,
//! with the deserializers for numbers-or-intervals (`RawParam`, `RawValue`,
//! `RawAccel`). Compilation into a [`crate::Model`] checks the values.

use super::S;
use crate::model::Param;
use serde::de::{self, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: Option<S<String>>,
    pub(super) description: Option<String>,
    pub(super) h: Option<S<f64>>,
    #[serde(rename = "T", alias = "horizon")]
    pub(super) horizon: Option<S<f64>>,
    // Named choices are read as strings and matched in `Ctx::choice`: serde's
    // own enum errors for a non-string ("wanted string or table") say nothing useful.
    pub(super) master: Option<S<String>>,
    pub(super) integrator: Option<S<String>>,
    pub(super) precision: Option<S<String>>,
    pub(super) wiring: Option<S<String>>,
    pub(super) topology: Option<S<String>>,
    pub(super) engine: Option<S<RawEngine>>,
    pub(super) controller: Option<S<RawController>>,
    pub(super) leader: Option<S<RawLeader>>,
    pub(super) followers: Option<S<RawFollowers>>,
    pub(super) car: Option<Vec<S<RawCar>>>,
    pub(super) gains: Option<S<RawGains>>,
    pub(super) limits: Option<S<RawLimits>>,
    pub(super) connections: Option<Vec<S<String>>>,
    pub(super) attack: Option<Vec<S<RawAttack>>>,
    pub(super) detector: Option<Vec<S<RawDetector>>>,
    pub(super) link: Option<Vec<S<RawLink>>>,
    pub(super) network: Option<S<RawNetwork>>,
    pub(super) radar: Option<S<RawRadar>>,
    pub(super) broken: Option<S<RawBroken>>,
    pub(super) property: Option<Vec<S<RawProperty>>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Wiring {
    /// The authors' multi-model wiring (model.md).
    Authors,
    /// No connection but those listed: every input must be connected explicitly.
    None,
}

/// Which vehicle the controllers' `*_leader` inputs read.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Topology {
    /// The platoon's leader (the authors' and Plexe's CACC).
    LeaderPredecessor,
    /// The predecessor (predecessor following).
    Predecessor,
    /// The vehicle two ahead (the leader for the first two cars).
    TwoPredecessor,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLeader {
    pub(super) x0: Option<S<RawParam>>,
    pub(super) v0: Option<S<RawParam>>,
    pub(super) length: Option<S<f64>>,
    pub(super) profile: Option<S<RawProfile>>,
    pub(super) engine: Option<S<RawEngine>>,
    pub(super) a0: Option<S<f64>>,
    pub(super) u0: Option<S<f64>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum ProfileKind {
    Sine,
    Constant,
    Piecewise,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProfile {
    pub(super) kind: S<String>,
    pub(super) amplitude: Option<S<RawParam>>,
    pub(super) frequency: Option<S<f64>>,
    pub(super) phase: Option<S<f64>>,
    pub(super) offset: Option<S<RawParam>>,
    pub(super) accel: Option<S<RawAccel>>,
    pub(super) times: Option<S<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFollowers {
    pub(super) count: Option<S<i64>>,
    pub(super) x0: Option<S<f64>>,
    pub(super) spacing: Option<S<f64>>,
    pub(super) v0: Option<S<RawParam>>,
    pub(super) length: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCar {
    pub(super) x0: Option<S<RawParam>>,
    pub(super) v0: Option<S<RawParam>>,
    pub(super) length: Option<S<f64>>,
    pub(super) gains: Option<S<RawGains>>,
    pub(super) engine: Option<S<RawEngine>>,
    pub(super) controller: Option<S<RawController>>,
    pub(super) a0: Option<S<f64>>,
    pub(super) u0: Option<S<f64>>,
}

/// `[engine]` (every vehicle's) or a vehicle's own `engine = { ... }`.
#[derive(Debug, Default, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEngine {
    pub(super) tau: Option<S<f64>>,
    pub(super) accel: Option<S<f64>>,
    pub(super) decel: Option<S<f64>>,
    pub(super) u_min: Option<S<f64>>,
    pub(super) u_max: Option<S<f64>>,
}

/// `[controller]` (every car's) or a car's own `controller = { ... }`: the
/// law's kind and its gains (which gains a kind takes: `scenario/controllers.rs`).
#[derive(Debug, Default, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawController {
    pub(super) kind: Option<S<String>>,
    pub(super) headway: Option<S<RawParam>>,
    pub(super) lambda: Option<S<RawParam>>,
    pub(super) cruise_speed: Option<S<RawParam>>,
    pub(super) cruise_kp: Option<S<RawParam>>,
    pub(super) cruise_accel: Option<S<RawParam>>,
    pub(super) cruise_decel: Option<S<RawParam>>,
    pub(super) radar_range: Option<S<RawParam>>,
    #[serde(rename = "C1", alias = "c1")]
    pub(super) c1: Option<S<RawParam>>,
    pub(super) xi: Option<S<RawParam>>,
    pub(super) wn: Option<S<RawParam>>,
    pub(super) spacing: Option<S<RawParam>>,
    pub(super) kp: Option<S<RawParam>>,
    pub(super) kd: Option<S<RawParam>>,
    pub(super) ka: Option<S<RawParam>>,
    pub(super) kv: Option<S<RawParam>>,
    pub(super) d: Option<S<RawParam>>,
    /// ACC (its gains, `at` or `stale`) instead of this law: the degraded mode.
    pub(super) fallback: Option<Box<S<RawController>>>,
    /// In a `fallback` table: ACC from this time on (s).
    pub(super) at: Option<S<f64>>,
    /// In a `fallback` table: ACC while the V2V data is older than this (s).
    pub(super) stale: Option<S<f64>>,
}

impl RawController {
    /// Every gain field, by its name in the file.
    pub(super) fn fields(&self) -> [(&'static str, &Option<S<RawParam>>); 16] {
        [
            ("headway", &self.headway),
            ("lambda", &self.lambda),
            ("cruise_speed", &self.cruise_speed),
            ("cruise_kp", &self.cruise_kp),
            ("cruise_accel", &self.cruise_accel),
            ("cruise_decel", &self.cruise_decel),
            ("radar_range", &self.radar_range),
            ("C1", &self.c1),
            ("xi", &self.xi),
            ("wn", &self.wn),
            ("spacing", &self.spacing),
            ("kp", &self.kp),
            ("kd", &self.kd),
            ("ka", &self.ka),
            ("kv", &self.kv),
            ("d", &self.d),
        ]
    }

    pub(super) fn get(&self, name: &str) -> Option<&S<RawParam>> {
        self.fields()
            .into_iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| v.as_ref())
    }
}

#[derive(Debug, Default, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGains {
    #[serde(rename = "C1", alias = "c1")]
    pub(super) c1: Option<S<RawParam>>,
    pub(super) xi: Option<S<RawParam>>,
    pub(super) wn: Option<S<RawParam>>,
    pub(super) a1: Option<S<RawParam>>,
    pub(super) a2: Option<S<RawParam>>,
    pub(super) a3: Option<S<RawParam>>,
    pub(super) a4: Option<S<RawParam>>,
    pub(super) a5: Option<S<RawParam>>,
    pub(super) d: Option<S<RawParam>>,
    pub(super) len: Option<S<RawParam>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLimits {
    pub(super) accel_min: Option<S<f64>>,
    pub(super) accel_max: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAttack {
    pub(super) name: Option<S<String>>,
    pub(super) on: S<String>,
    pub(super) kind: Option<S<String>>,
    pub(super) semantics: Option<S<String>>,
    #[serde(alias = "start")]
    pub(super) attack_time: Option<S<RawParam>>,
    pub(super) period: Option<S<f64>>,
    pub(super) end: Option<S<f64>>,
    pub(super) value: Option<S<RawValue>>,
    /// `offset` (the value is added) or `ramp` (the value is a rate).
    pub(super) shape: Option<S<String>>,
    /// A ramp's largest |offset|.
    pub(super) cap: Option<S<f64>>,
    /// A delay's or a replay's lag (s); a delay's may be a range `[lo, hi]`
    /// (chosen per step with `chosen`, else fixed but unknown). `lag` is
    /// the same field.
    #[serde(alias = "lag")]
    pub(super) delay: Option<S<RawParam>>,
    /// A jam whose every active step the attacker chooses (jam or deliver),
    /// or a delay whose lag it chooses at every active step.
    pub(super) chosen: Option<S<bool>>,
    /// A chosen jam's bounds (s, whole steps): the longest run of jammed
    /// steps, the jammed steps in all, the least time between switches.
    pub(super) max_burst: Option<S<f64>>,
    pub(super) max_jammed: Option<S<f64>>,
    pub(super) min_dwell: Option<S<f64>>,
}

/// A link with a latency (`[[link]]`): part of the network, not an attack.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLink {
    pub(super) name: Option<S<String>>,
    pub(super) on: S<String>,
    /// Seconds, a whole number of steps.
    pub(super) latency: Option<S<f64>>,
    /// Seconds between messages, a whole number of steps (>= 1).
    pub(super) beacon: Option<S<f64>>,
    /// The first message's time (s) in [0, beacon), or a range of them
    /// (every phase on the grid in it).
    pub(super) phase: Option<S<RawParam>>,
    /// Messages lost where the network chooses, within these bounds.
    pub(super) loss: Option<S<RawLoss>>,
    /// Made by the loader from `[network]` (its name is the loader's, not
    /// checked as a user's), never read from a file.
    #[serde(skip)]
    pub(super) network: bool,
}

/// `[network]`: the defaults of every V2V message link, a `[[link]]`
/// without `on` and `name` (`scenario/links.rs`, `network_links`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNetwork {
    pub(super) latency: Option<S<f64>>,
    pub(super) beacon: Option<S<f64>>,
    pub(super) phase: Option<S<RawParam>>,
    pub(super) loss: Option<S<RawLoss>>,
}

/// A link's `loss`: the bounds (s, whole steps) on the steps the network is
/// down (a chosen jam's `max_burst`, `max_jammed`, `min_dwell`); none: any.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoss {
    pub(super) max_burst: Option<S<f64>>,
    pub(super) max_lost: Option<S<f64>>,
    pub(super) min_dwell: Option<S<f64>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Shape {
    Offset,
    Ramp,
    Jam,
    Delay,
    Replay,
}

/// A `[[detector]]` table: what it watches (`on`), its check and response.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDetector {
    pub(super) name: Option<S<String>>,
    /// `caccN.<input>` for range and rate checks, `carN` for the others.
    pub(super) on: S<String>,
    pub(super) kind: S<String>,
    pub(super) lo: Option<S<f64>>,
    pub(super) hi: Option<S<f64>>,
    pub(super) tolerance: Option<S<RawParam>>,
    /// `monitor` (the default) or `fallback`.
    pub(super) response: Option<S<String>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum DetectorKind {
    Range,
    Rate,
    Kinematic,
    RadarGap,
    RadarSpeed,
    Sanity,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum RawResponse {
    Monitor,
    Fallback,
}

/// The `[radar]` table: the bounds of every car's radar noise, and the
/// seed of the noise a simulation plays.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRadar {
    pub(super) gap_noise: Option<S<f64>>,
    pub(super) speed_noise: Option<S<f64>>,
    pub(super) seed: Option<S<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBroken {
    pub(super) window: Option<S<f64>>,
    pub(super) tolerance: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProperty {
    pub(super) name: S<String>,
    pub(super) formula: S<String>,
}

/// A number, or an interval `[lo, hi]` of possible values.
#[derive(Debug, Clone, Copy)]
pub(super) struct RawParam(pub(super) Param);

/// `value = 14`, `value = [0, 14]`, or `value = { each_step = [lo, hi] }`.
#[derive(Debug, Clone)]
pub(super) enum RawValue {
    Param(Param),
    EachStep(f64, f64),
}

/// A piecewise profile's accelerations (a list), or a constant profile's (a number).
#[derive(Debug, Clone)]
pub(super) enum RawAccel {
    One(Param),
    Many(Vec<f64>),
}

fn interval_from_seq<'de, A: SeqAccess<'de>>(mut seq: A) -> Result<(f64, f64), A::Error> {
    let lo: f64 = seq
        .next_element()?
        .ok_or_else(|| de::Error::custom("an interval needs two numbers [lo, hi], found []"))?;
    let hi: f64 = seq
        .next_element()?
        .ok_or_else(|| de::Error::custom("an interval needs two numbers [lo, hi], found one"))?;
    if seq.next_element::<IgnoredAny>()?.is_some() {
        return Err(de::Error::custom(
            "an interval has exactly two numbers [lo, hi], found more",
        ));
    }
    Ok((lo, hi))
}

impl<'de> Deserialize<'de> for RawParam {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawParam;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an interval [lo, hi]")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawParam, E> {
                Ok(RawParam(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RawParam, A::Error> {
                let (lo, hi) = interval_from_seq(seq)?;
                Ok(RawParam(Param::Range(lo, hi)))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawValue {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number, an interval [lo, hi], or { each_step = [lo, hi] }")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawValue, E> {
                Ok(RawValue::Param(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<RawValue, A::Error> {
                let (lo, hi) = interval_from_seq(seq)?;
                Ok(RawValue::Param(Param::Range(lo, hi)))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawValue, A::Error> {
                struct Pair(f64, f64);
                impl<'de> Deserialize<'de> for Pair {
                    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                        struct PV;
                        impl<'de> Visitor<'de> for PV {
                            type Value = Pair;
                            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                                f.write_str("an interval [lo, hi]")
                            }
                            fn visit_seq<A: SeqAccess<'de>>(
                                self,
                                seq: A,
                            ) -> Result<Pair, A::Error> {
                                let (lo, hi) = interval_from_seq(seq)?;
                                Ok(Pair(lo, hi))
                            }
                        }
                        d.deserialize_seq(PV)
                    }
                }
                let mut out = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "each_step" {
                        return Err(de::Error::unknown_field(&key, &["each_step"]));
                    }
                    let Pair(lo, hi) = map.next_value()?;
                    out = Some(RawValue::EachStep(lo, hi));
                }
                out.ok_or_else(|| de::Error::missing_field("each_step"))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawAccel {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawAccel;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number (constant profile) or a list of numbers (piecewise profile)")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawAccel, E> {
                Ok(RawAccel::One(Param::Point(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAccel, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(RawAccel::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl RawGains {
    /// The field named as in the file (`C1`, `a3`, ...).
    pub(super) fn get(&self, name: &str) -> Option<&S<RawParam>> {
        match name {
            "C1" => self.c1.as_ref(),
            "xi" => self.xi.as_ref(),
            "wn" => self.wn.as_ref(),
            "a1" => self.a1.as_ref(),
            "a2" => self.a2.as_ref(),
            "a3" => self.a3.as_ref(),
            "a4" => self.a4.as_ref(),
            "a5" => self.a5.as_ref(),
            "d" => self.d.as_ref(),
            "len" => self.len.as_ref(),
            _ => None,
        }
    }
}
