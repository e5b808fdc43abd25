//! A law's constants as the law multiplies them: numbers (the simulator and
//! every analysis of fixed gains), or, where the scenario gives a gain as a
//! range, model values of the analysis' domain (a gain is one unknown
//! constant over the whole run, so it is one value shared by every step).
//!
//! The laws are written once over [`Gain`]: `f64` gains run today's
//! operations exactly (bit for bit the same floats), and [`Coef`] gains run
//! the same expressions with a product of two model values where a range is
//! given. A reciprocal the law takes of a gain (`1 / headway`) is its own
//! value, enclosed over the range ([`Coef::Range`]).

use crate::domain::Domain;
use serde::{Deserialize, Serialize};

/// A constant of a law, in the way the law uses it.
pub trait Gain<D: Domain> {
    /// `k x`, as `x.scale(k)`.
    fn times(&self, x: D) -> D;
    /// `x / k`, as `x.scale(1 / k)`.
    fn divides(&self, x: D) -> D;
    /// `acc + k x`, as `acc.axpy(k, x)`.
    fn axpy(&self, acc: D, x: &D) -> D;
    /// `x + k`, as `x.add_const(k)`.
    fn added(&self, x: D) -> D;
    /// `x - k`, as `x.add_const(-k)`.
    fn subtracted(&self, x: D) -> D;
    /// `-k`.
    fn negated(&self) -> Self;
    /// `a x + b y`, as `D::lin2(a, x, b, y)`.
    fn lin2(a: &Self, x: &D, b: &Self, y: &D) -> D;
}

impl<D: Domain> Gain<D> for f64 {
    #[inline(always)]
    fn times(&self, x: D) -> D {
        x.scale(*self)
    }
    #[inline(always)]
    fn divides(&self, x: D) -> D {
        x.scale(1.0 / *self)
    }
    #[inline(always)]
    fn axpy(&self, acc: D, x: &D) -> D {
        acc.axpy(*self, x)
    }
    #[inline(always)]
    fn added(&self, x: D) -> D {
        x.add_const(*self)
    }
    #[inline(always)]
    fn subtracted(&self, x: D) -> D {
        x.add_const(-*self)
    }
    #[inline(always)]
    fn negated(&self) -> Self {
        -*self
    }
    #[inline(always)]
    fn lin2(a: &Self, x: &D, b: &Self, y: &D) -> D {
        D::lin2(*a, x, *b, y)
    }
}

/// A gain of an analysed run: a number, or a range of it as model values.
#[derive(Clone, Debug)]
pub enum Coef<D> {
    Num(f64),
    /// The gain `k` over its range, and `recip` enclosing `1 / k` and its
    /// float `fl(1 / k)` for every `k` of the range.
    Range {
        k: D,
        recip: D,
    },
}

impl<D: Domain> Gain<D> for Coef<D> {
    #[inline(always)]
    fn times(&self, x: D) -> D {
        match self {
            Coef::Num(k) => k.times(x),
            Coef::Range { k, .. } => k.mul(&x),
        }
    }
    #[inline(always)]
    fn divides(&self, x: D) -> D {
        match self {
            Coef::Num(k) => k.divides(x),
            Coef::Range { recip, .. } => recip.mul(&x),
        }
    }
    #[inline(always)]
    fn axpy(&self, acc: D, x: &D) -> D {
        match self {
            Coef::Num(k) => acc.axpy(*k, x),
            Coef::Range { k, .. } => acc.add(&k.mul(x)),
        }
    }
    #[inline(always)]
    fn added(&self, x: D) -> D {
        match self {
            Coef::Num(k) => x.add_const(*k),
            Coef::Range { k, .. } => x.add(k),
        }
    }
    #[inline(always)]
    fn subtracted(&self, x: D) -> D {
        match self {
            Coef::Num(k) => x.add_const(-k),
            Coef::Range { k, .. } => x.sub(k),
        }
    }
    fn negated(&self) -> Self {
        match self {
            Coef::Num(k) => Coef::Num(-k),
            Coef::Range { k, recip } => Coef::Range {
                k: k.clone().scale(-1.0),
                recip: recip.clone().scale(-1.0),
            },
        }
    }
    #[inline(always)]
    fn lin2(a: &Self, x: &D, b: &Self, y: &D) -> D {
        match (a, b) {
            (Coef::Num(a), Coef::Num(b)) => D::lin2(*a, x, *b, y),
            _ => a.times(x.clone()).add(&b.times(y.clone())),
        }
    }
}

/// A gain a scenario may give as a range for analysis, by its name in the
/// controller table (or Rajamani's `[gains]`). The others take numbers only:
/// xi (the weights take its square root, which the domains do not enclose),
/// the cruise control's (a branch), a fallback's, and any of the float32
/// controller's (it rounds them first).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GainName {
    Headway,
    Lambda,
    Spacing,
    Kp,
    Kd,
    Ka,
    Kv,
    D,
    /// A CACC design's (Rajamani's, Plexe's): its weights are products of C1 and wn.
    C1,
    Wn,
}

impl GainName {
    pub const ALL: [GainName; 10] = [
        GainName::Headway,
        GainName::Lambda,
        GainName::Spacing,
        GainName::Kp,
        GainName::Kd,
        GainName::Ka,
        GainName::Kv,
        GainName::D,
        GainName::C1,
        GainName::Wn,
    ];

    pub fn name(self) -> &'static str {
        match self {
            GainName::Headway => "headway",
            GainName::Lambda => "lambda",
            GainName::Spacing => "spacing",
            GainName::Kp => "kp",
            GainName::Kd => "kd",
            GainName::Ka => "ka",
            GainName::Kv => "kv",
            GainName::D => "d",
            GainName::C1 => "C1",
            GainName::Wn => "wn",
        }
    }

    pub fn from_name(name: &str) -> Option<GainName> {
        GainName::ALL.into_iter().find(|g| g.name() == name)
    }

    /// Whether the gain sets the spacing a car keeps (its standstill
    /// distance or its time gap), which the `spacing` signal subtracts.
    pub fn sets_spacing(self) -> bool {
        matches!(self, GainName::Headway | GainName::Spacing | GainName::D)
    }
}

/// Why a name is not one car's gain (`car2.controller.kp`, `car2.gains.wn`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GainNameError {
    #[error("not of the form carN.controller.GAIN (or carN.gains.GAIN, Rajamani's)")]
    Form,
    #[error("the followers are car1 .. car{0}")]
    NoSuchCar(usize),
    #[error("car{car}'s {kind} has no gain `{gain}` to search (its gains that may be: {has})")]
    NoSuchGain {
        car: usize,
        kind: &'static str,
        gain: String,
        has: String,
    },
    #[error("precision = \"f32-cacc\" rounds Rajamani's gains to float32 before the law")]
    Float32,
}

impl crate::Model {
    /// The car and gain `name` names: `carN.controller.GAIN` (or
    /// `carN.gains.GAIN`), a gain of that car's law a range may be given for.
    pub fn gain_named(&self, name: &str) -> Result<(usize, GainName), GainNameError> {
        let mut parts = name.trim().split('.');
        let (Some(car), Some("controller" | "gains"), Some(g), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(GainNameError::Form);
        };
        let n = self.caccs.len();
        let i = car
            .strip_prefix("car")
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|&k| (1..=n).contains(&k))
            .ok_or(GainNameError::NoSuchCar(n))?
            - 1;
        let law = &self.caccs[i].law;
        if law.rajamani().is_some() && self.precision == crate::Precision::F32Cacc {
            return Err(GainNameError::Float32);
        }
        match law.gain_named(g) {
            Some(g) => Ok((i, g)),
            None => {
                let has = law.gain_names();
                Err(GainNameError::NoSuchGain {
                    car: i + 1,
                    kind: law.kind().name(),
                    gain: g.to_string(),
                    has: if has.is_empty() {
                        "none".into()
                    } else {
                        has.join(", ")
                    },
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_gains_are_the_scalar_operations() {
        let x = 0.3_f64;
        assert_eq!(Gain::<f64>::times(&0.7, x), 0.7 * x);
        assert_eq!(Gain::<f64>::divides(&1.5, x), (1.0 / 1.5) * x);
        assert_eq!(Gain::<f64>::axpy(&0.7, 2.0, &x), 2.0 + 0.7 * x);
        assert_eq!(Gain::<f64>::added(&5.0, x), x + 5.0);
        let c = Coef::<f64>::Range { k: 0.7, recip: 2.0 };
        assert_eq!(c.times(x), 0.7 * x);
        assert_eq!(c.divides(x), 2.0 * x);
        assert_eq!(c.added(x), x + 0.7);
    }

    #[test]
    fn names_round_trip() {
        for g in GainName::ALL {
            assert_eq!(GainName::from_name(g.name()), Some(g));
        }
        assert_eq!(GainName::from_name("xi"), None);
    }
}
