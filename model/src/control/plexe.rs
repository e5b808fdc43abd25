//! Plexe's controllers as SUMO's `MSCFModel_CC` computes them (`_acc`, `_cc`,
//! `_cacc`, `_ploeg`, `_flatbed`), each in SUMO's operation order, with
//! Plexe's default gains. `gap` is the radar's: the predecessor's rear bumper
//! minus our front, (x_prec - len_prec) - x.

use super::gain::Gain;
use crate::domain::Domain;
use serde::{Deserialize, Serialize};

/// The cruise control that Plexe's ACC falls back to when it would accelerate
/// harder (`_cc`, Rajamani eq. 5.5 with Ki = 0): clamp(-kp (v - speed), -decel, accel).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cruise {
    pub speed: f64,
    pub kp: f64,
    pub accel: f64,
    pub decel: f64,
    /// The radar's range (m): beyond it only the cruise control acts.
    pub range: f64,
}

/// Plexe's ACC (Rajamani eq. 6.18): radar only, no V2V.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Acc<K = f64> {
    /// Time headway T_h (s); Plexe's default 1.5.
    pub headway: K,
    /// lambda; Plexe's default 0.1.
    pub lambda: K,
    pub cruise: Option<Cruise>,
}

/// Plexe's CACC (Rajamani eq. 7.39) with the radar's gap: weights in Plexe's
/// order of evaluation (`createVehicleVariables`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlexeCacc<K = f64> {
    pub a: [K; 5],
    /// The design (C1, xi, wn) the weights come from.
    pub design: [f64; 3],
    /// Constant spacing (m); Plexe's default 5.
    pub spacing: K,
}

/// Ploeg's constant time-gap controller: it integrates its commanded acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ploeg<K = f64> {
    /// Time gap h (s), kp, kd; Plexe's defaults 0.5, 0.2, 0.7.
    pub headway: K,
    pub kp: K,
    pub kd: K,
}

/// The flatbed controller (leader-relative time gap).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flatbed<K = f64> {
    /// ka, kv, kp, h (s), d (m); Plexe's defaults 2.4, 0.6, 12, 4, 5.
    pub ka: K,
    pub kv: K,
    pub kp: K,
    pub headway: K,
    pub d: K,
}

/// Plexe's CACC weights from (C1, xi, wn) as `createVehicleVariables` computes them.
pub fn plexe_cacc_weights(c1: f64, xi: f64, wn: f64) -> [f64; 5] {
    let root = (xi * xi - 1.0).sqrt();
    [
        1.0 - c1,
        c1,
        -(2.0 * xi - c1 * (xi + root)) * wn,
        -(xi + root) * wn * c1,
        -wn * wn,
    ]
}

/// [`plexe_cacc_weights`] where C1 or wn are model values (a range of
/// them): the same operations in the same order, so a sound domain encloses
/// the weights the simulator computes for every C1 and wn of the range.
pub fn plexe_cacc_weights_in<D: Domain>(c1: &D, xi: f64, wn: &D) -> [D; 5] {
    let root = (xi * xi - 1.0).sqrt();
    let c = c1.clone().scale(xi + root);
    [
        c1.clone().scale(-1.0).add_const(1.0),
        c1.clone(),
        c.scale(-1.0).add_const(2.0 * xi).scale(-1.0).mul(wn),
        wn.clone().scale(-(xi + root)).mul(c1),
        wn.clone().scale(-1.0).mul(wn),
    ]
}

/// `_acc`, and with a cruise control `_v`'s choice between them.
#[inline(always)]
pub fn acc_law<D: Domain, K: Gain<D>>(g: &Acc<K>, gap: &D, v: &D, v_prec: &D) -> D {
    let spacing_term = g.headway.axpy(gap.clone().scale(-1.0), v).add_const(2.0);
    // -(1/T_h) y, as fl(fl(-1/T_h) y) = -fl(fl(1/T_h) y).
    let acc = g
        .headway
        .divides(g.lambda.axpy(v.sub(v_prec), &spacing_term))
        .scale(-1.0);
    match g.cruise {
        None => acc,
        Some(c) => {
            let cc = v
                .clone()
                .add_const(-c.speed)
                .scale(-c.kp)
                .clamp(-c.decel, c.accel);
            let nearer = cc.min(&acc);
            gap.select_gt(c.range, cc, nearer)
        }
    }
}

/// `_cacc`: a1 acc_prec + a2 acc_leader + a3 (v - v_prec) + a4 (v - v_leader) + a5 (spacing - gap).
#[inline(always)]
pub fn cacc_plexe_law<D: Domain, K: Gain<D>>(
    g: &PlexeCacc<K>,
    gap: &D,
    v: &D,
    v_prec: &D,
    acc_prec: &D,
    v_leader: &D,
    acc_leader: &D,
) -> D {
    let [a1, a2, a3, a4, a5] = &g.a;
    let epsilon = g.spacing.added(gap.clone().scale(-1.0));
    let epsilon_dot = v.sub(v_prec);
    let acc = K::lin2(a1, acc_prec, a2, acc_leader);
    let acc = a3.axpy(acc, &epsilon_dot);
    let acc = a4.axpy(acc, &v.sub(v_leader));
    a5.axpy(acc, &epsilon)
}

/// `_ploeg` added to the stored commanded acceleration `u`:
/// u + (1/h (-u + kp (gap - (2 + h v)) + kd (v_prec - v - h a) + u_prec)) TS.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn ploeg_law<D: Domain, K: Gain<D>>(
    g: &Ploeg<K>,
    step: f64,
    gap: &D,
    v: &D,
    a: &D,
    u: &D,
    v_prec: &D,
    u_prec: &D,
) -> D {
    let distance =
        g.kp.times(gap.sub(&g.headway.times(v.clone()).add_const(2.0)));
    let speed = g.kd.times(v_prec.sub(v).sub(&g.headway.times(a.clone())));
    let sum = u.clone().scale(-1.0).add(&distance).add(&speed).add(u_prec);
    let du = g.headway.divides(sum).scale(step);
    u.add(&du)
}

/// `_flatbed`: -ka a + kv (v_prec - v) + kp (gap - d - h (v - v_leader)).
#[inline(always)]
pub fn flatbed_law<D: Domain, K: Gain<D>>(
    g: &Flatbed<K>,
    gap: &D,
    v: &D,
    a: &D,
    v_prec: &D,
    v_leader: &D,
) -> D {
    let spacing =
        g.d.subtracted(gap.clone())
            .sub(&g.headway.times(v.sub(v_leader)));
    let damping = K::lin2(&g.ka.negated(), a, &g.kv, &v_prec.sub(v));
    g.kp.axpy(damping, &spacing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plexe_weights_of_the_defaults() {
        // C1 0.5, xi 1, wn 0.2: (0.5, 0.5, -0.3, -0.1, -0.04) as Plexe rounds them.
        let a = plexe_cacc_weights(0.5, 1.0, 0.2);
        assert_eq!(a, [0.5, 0.5, -(2.0 - 0.5) * 0.2, -0.2 * 0.5, -0.2 * 0.2]);
    }

    #[test]
    fn acc_at_its_equilibrium_is_still() {
        // gap = 2 + T_h v at equal speeds: no acceleration.
        let g = Acc {
            headway: 1.5,
            lambda: 0.1,
            cruise: None,
        };
        let v = 20.0;
        assert_eq!(acc_law(&g, &(2.0 + 1.5 * v), &v, &v), 0.0);
        // 1 m closer: -(1/1.5) 0.1 (1) = -1/15.
        let u = acc_law(&g, &(1.0 + 1.5 * v), &v, &v);
        assert!((u + 0.1 / 1.5).abs() < 1e-15, "{u}");
    }

    #[test]
    fn acc_hands_over_to_the_cruise_control() {
        let cruise = Cruise {
            speed: 30.0,
            kp: 1.0,
            accel: 1.5,
            decel: 1.5,
            range: 250.0,
        };
        let g = Acc {
            headway: 1.5,
            lambda: 0.1,
            cruise: Some(cruise),
        };
        // Far behind its predecessor the ACC would accelerate hard; the cruise control caps it at 1.5.
        assert_eq!(acc_law(&g, &200.0, &20.0, &20.0), 1.5);
        // Beyond the radar's range only the cruise control acts, even above the cruise speed.
        assert_eq!(acc_law(&g, &300.0, &31.0, &20.0), -1.0);
        // Close behind, the ACC's braking wins.
        let u = acc_law(&g, &10.0, &20.0, &20.0);
        assert!(u < -1.0, "{u}");
    }

    #[test]
    fn ploeg_at_equilibrium_keeps_its_command() {
        let g = Ploeg {
            headway: 0.5,
            kp: 0.2,
            kd: 0.7,
        };
        let v = 20.0;
        // gap = 2 + h v, equal speeds, a = u = u_prec = 0.
        assert_eq!(
            ploeg_law(&g, 0.1, &(2.0 + 0.5 * v), &v, &0.0, &0.0, &v, &0.0),
            0.0
        );
        // u_prec = 1 pulls u up by TS/h = 0.2 per step.
        let u = ploeg_law(&g, 0.1, &(2.0 + 0.5 * v), &v, &0.0, &0.0, &v, &1.0);
        assert!((u - 0.2).abs() < 1e-15, "{u}");
    }

    #[test]
    fn flatbed_at_equilibrium_is_still() {
        let g = Flatbed {
            ka: 2.4,
            kv: 0.6,
            kp: 12.0,
            headway: 4.0,
            d: 5.0,
        };
        assert_eq!(flatbed_law(&g, &5.0, &20.0, &0.0, &20.0, &20.0), 0.0);
        assert_eq!(flatbed_law(&g, &6.0, &20.0, &0.0, &20.0, &20.0), 12.0);
    }
}
