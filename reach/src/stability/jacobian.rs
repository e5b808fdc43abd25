//! The exact Jacobian of the model's own code at an operating point: a
//! [`Domain`] whose values are linear forms with exact rational
//! coefficients over a few variables, carried beside the f64 nominal value
//! that decides the branches (clamps, `min`, the radar's range). Running
//! `control::law_output` and `vehicle::plexe_move` on it gives the matrices
//! the simulator's code implies, not a second copy of a law.
//!
//! Where a branch is at a tie, or a clamp binds at the operating point, the
//! derivative of that value is not the law's: the value records why
//! ([`Lin::binds`]) and the extraction refuses it.

use super::poly::{q, Q};
use num_traits::Zero;
use platoon_model::Domain;

/// The quantities of one vehicle the laws read: position, speed, actual and
/// commanded acceleration.
pub const QUANTITIES: [&str; 4] = ["x", "v", "a", "u"];
/// Whose quantity a variable is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Own = 0,
    Prec = 1,
    Leader = 2,
}
/// The variable of the vehicle's input (the controller's command).
pub const INPUT: usize = 12;
const NV: usize = 13;

/// The variable of `role`'s quantity `k` (an index into [`QUANTITIES`]).
pub fn var_of(role: Role, k: usize) -> usize {
    role as usize * 4 + k
}

/// A linear form with exact coefficients, its f64 nominal value, and the
/// first reason (if any) its derivative is not defined.
#[derive(Clone, Debug)]
pub struct Lin {
    pub nominal: f64,
    pub coef: Vec<Q>,
    pub binds: Option<&'static str>,
}

impl Lin {
    /// Variable `k` at its nominal value.
    pub fn var(k: usize, nominal: f64) -> Self {
        let mut coef = vec![Q::zero(); NV];
        coef[k] = Q::from_integer(1.into());
        Lin {
            nominal,
            coef,
            binds: None,
        }
    }
    fn map(&self, nominal: f64, c: impl Fn(&Q) -> Q) -> Self {
        Lin {
            nominal,
            coef: self.coef.iter().map(c).collect(),
            binds: self.binds,
        }
    }
    fn zip(&self, o: &Lin, nominal: f64, c: impl Fn(&Q, &Q) -> Q) -> Self {
        Lin {
            nominal,
            coef: self
                .coef
                .iter()
                .zip(&o.coef)
                .map(|(a, b)| c(a, b))
                .collect(),
            binds: self.binds.or(o.binds),
        }
    }
    fn flagged(mut self, why: &'static str) -> Self {
        self.binds = self.binds.or(Some(why));
        self
    }
    fn is_constant(&self) -> bool {
        self.coef.iter().all(Zero::is_zero)
    }
}

impl Domain for Lin {
    fn constant(c: f64) -> Self {
        Lin {
            nominal: c,
            coef: vec![Q::zero(); NV],
            binds: None,
        }
    }
    fn enclosing(sim: f64, _exact: inari::Interval) -> Self {
        Lin::constant(sim)
    }
    fn add(&self, rhs: &Self) -> Self {
        self.zip(rhs, self.nominal + rhs.nominal, |a, b| a + b)
    }
    fn sub(&self, rhs: &Self) -> Self {
        self.zip(rhs, self.nominal - rhs.nominal, |a, b| a - b)
    }
    fn add_const(self, c: f64) -> Self {
        Lin {
            nominal: self.nominal + c,
            ..self
        }
    }
    fn scale(self, c: f64) -> Self {
        let k = q(c);
        self.map(c * self.nominal, |a| a * &k)
    }
    fn axpy(self, a: f64, x: &Self) -> Self {
        let k = q(a);
        self.zip(x, self.nominal + a * x.nominal, |s, y| s + y * &k)
    }
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        let (ka, kb) = (q(a), q(b));
        x.zip(y, a * x.nominal + b * y.nominal, |s, t| s * &ka + t * &kb)
    }
    fn mul(&self, rhs: &Self) -> Self {
        let n = self.nominal * rhs.nominal;
        match (self.is_constant(), rhs.is_constant()) {
            (true, _) => rhs.map(n, |a| a * q(self.nominal)),
            (_, true) => self.map(n, |a| a * q(rhs.nominal)),
            _ => self
                .zip(rhs, n, |a, _| a.clone())
                .flagged("a product of two model values"),
        }
    }
    fn round_f32(self) -> Self {
        self.flagged("a rounding to float32 (the authors' precision): not linear")
    }
    fn clamp(self, lo: f64, hi: f64) -> Self {
        let x = self.nominal;
        if lo < x && x < hi {
            self
        } else {
            Lin::constant(x.clamp(lo, hi)).flagged("a clamp that binds")
        }
    }
    fn div_const(self, c: f64) -> Self {
        let k = q(c);
        self.map(self.nominal / c, |a| a / &k)
    }
    fn recovered_rate(_new: &Self, _old: &Self, _h: f64, rate: &Self) -> Self {
        // Exactly `rate` in real arithmetic (the trait's contract).
        rate.clone()
    }
    fn min(&self, rhs: &Self) -> Self {
        if self.nominal < rhs.nominal {
            self.clone()
        } else if rhs.nominal < self.nominal || self.coef == rhs.coef {
            rhs.clone()
        } else {
            rhs.clone().flagged("a min at a tie")
        }
    }
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        if self.nominal > threshold {
            then
        } else if self.nominal < threshold {
            otherwise
        } else {
            otherwise.flagged("a branch at its threshold (the radar's range)")
        }
    }
    fn inf(&self) -> f64 {
        self.nominal
    }
    fn sup(&self) -> f64 {
        self.nominal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::poly::ratio;

    #[test]
    fn linear_forms_are_exact() {
        let x = Lin::var(0, 2.0);
        let y = Lin::var(1, 3.0);
        let z = Lin::lin2(0.1, &x, 0.3, &y).add_const(1.0).div_const(0.1);
        // 0.1 and 0.3 as doubles, divided by the double 0.1: x + (0.3/0.1) y exactly, not 3 y.
        assert_eq!(z.coef[0], Q::from_integer(1.into()));
        assert_eq!(z.coef[1], q(0.3) / q(0.1));
        assert!(z.binds.is_none());
        assert_ne!(z.coef[1], ratio(3, 1));
    }

    #[test]
    fn branches_follow_the_nominal_value() {
        let x = Lin::var(0, 2.0);
        assert!(x.clone().clamp(-1.0, 5.0).binds.is_none());
        assert!(x.clone().clamp(-1.0, 2.0).binds.is_some());
        let c = Lin::constant(1.0);
        assert!(x.min(&c).is_constant());
        assert!(x.min(&Lin::var(1, 2.0)).binds.is_some());
    }
}
