//! Rajamani's CACC as the paper's authors coded it: its constants
//! ([`Gains`]), the design rule that derives its weights
//! ([`rajamani_weights`]) and the law itself ([`cacc_law`]), in the authors'
//! evaluation order (float32 where their C code rounds).

use super::gain::Gain;
use super::slot;
use crate::domain::Domain;
use crate::model::Precision;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The control law's constants, as the law uses them (already float32 where the precision says so).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains<K = f64> {
    /// Weights of acc_prec, acc_leader, (v_me - v_prec), (v_me - v_leader), (x - x_prec + len + d).
    pub a: [K; 5],
    /// The preceding vehicle's length as the controller assumes it.
    pub len: f64,
    /// Target gap.
    pub d: K,
    /// The design (C1, xi, wn) the weights come from, in doubles: none
    /// when a1..a5 are given, or the law rounds its parameters to float32
    /// (then C1 and wn are no gains a range may be given for).
    #[serde(default)]
    pub design: Option<[f64; 3]>,
}

/// Why a design (C1, xi, wn) gives no usable weights.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GainsError {
    #[error("the damping ratio must be >= 1 (the law takes sqrt(xi^2 - 1)), found {0}")]
    DampingBelowOne(f64),
    #[error(
        "C1 = {c1}, xi = {xi}, wn = {wn} give gains that are not finite numbers: a1..a5 = {a:?}"
    )]
    NotFinite {
        c1: f64,
        xi: f64,
        wn: f64,
        a: [f64; 5],
    },
}

/// Rajamani's weights a1..a5 from the design parameters (model.md):
/// a1 = 1 - C1, a2 = C1, c = C1 (xi + sqrt(xi^2 - 1)), a3 = -(2 xi - c) wn,
/// a4 = -c wn, a5 = -wn^2, in double as the authors' `cacc()` computes them
/// (from parameters already rounded to float32 where the precision says so).
pub fn rajamani_weights(c1: f64, xi: f64, wn: f64) -> Result<[f64; 5], GainsError> {
    if xi < 1.0 {
        return Err(GainsError::DampingBelowOne(xi));
    }
    let c = c1 * (xi + (xi * xi - 1.0).sqrt());
    let a = [1.0 - c1, c1, -(2.0 * xi - c) * wn, -(c * wn), -(wn * wn)];
    if a.iter().all(|x| x.is_finite()) {
        Ok(a)
    } else {
        Err(GainsError::NotFinite { c1, xi, wn, a })
    }
}

/// [`rajamani_weights`] where C1 or wn are model values (a range of them):
/// the same operations in the same order, so a sound domain encloses the
/// weights the simulator computes for every C1 and wn of the range.
pub fn rajamani_weights_in<D: Domain>(c1: &D, xi: f64, wn: &D) -> [D; 5] {
    let c = c1.clone().scale(xi + (xi * xi - 1.0).sqrt());
    [
        c1.clone().scale(-1.0).add_const(1.0),
        c1.clone(),
        c.clone()
            .scale(-1.0)
            .add_const(2.0 * xi)
            .scale(-1.0)
            .mul(wn),
        c.mul(wn).scale(-1.0),
        wn.mul(wn).scale(-1.0),
    ]
}

/// Rajamani's CACC law in the authors' evaluation order (their `cacc()` C function).
#[inline(always)]
pub fn cacc_law<D: Domain, K: Gain<D>>(g: &Gains<K>, precision: Precision, input: [&D; 8]) -> D {
    let f32 = precision == Precision::F32Cacc;
    let rounded: [D; 8];
    let i: [&D; 8] = if f32 {
        // Written out, not `array::map`: that one is not always inlined,
        // and on a batch of lanes it then copies every input twice.
        let r = |s: usize| input[s].clone().round_f32();
        rounded = [r(0), r(1), r(2), r(3), r(4), r(5), r(6), r(7)];
        [
            &rounded[0],
            &rounded[1],
            &rounded[2],
            &rounded[3],
            &rounded[4],
            &rounded[5],
            &rounded[6],
            &rounded[7],
        ]
    } else {
        input
    };
    let [a1, a2, a3, a4, a5] = &g.a;
    // epsilon_i = x_i - x_prec + l_prec + targetDistance
    let eps = g.d.added(i[slot::X].sub(i[slot::X_PREC]).add_const(g.len));
    let de = i[slot::V_ME].sub(i[slot::V_PREC]);
    let dv0 = i[slot::V_ME].sub(i[slot::V_LEADER]);
    let acc = K::lin2(a1, i[slot::ACC_PREC], a2, i[slot::ACC_LEADER]);
    let acc = a3.axpy(acc, &de);
    let acc = a4.axpy(acc, &dv0);
    let acc = a5.axpy(acc, &eps);
    if f32 {
        acc.round_f32()
    } else {
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_authors_design_gives_model_md_weights() {
        // model.md: C1 = 0.5, xi = 1, wn = 0.2 give (0.5, 0.5, -0.3, -0.1, -0.04).
        let a = rajamani_weights(0.5, 1.0, 0.2).unwrap();
        let want = [0.5, 0.5, -0.3, -0.1, -0.04];
        for (x, w) in a.iter().zip(want) {
            assert!((x - w).abs() <= 1e-15, "{a:?}");
        }
    }

    #[test]
    fn designs_without_weights_are_refused() {
        assert_eq!(
            rajamani_weights(0.5, 0.9, 0.2),
            Err(GainsError::DampingBelowOne(0.9))
        );
        assert!(matches!(
            rajamani_weights(0.5, 1e200, 1e200),
            Err(GainsError::NotFinite { .. })
        ));
    }
}
