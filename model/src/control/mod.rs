//! The controllers: one module per law family, each with its constants, its
//! design rule and the law generic over [`Domain`]; this file holds what they
//! share: the controller unit's input ports ([`CACC_INPUTS`], [`slot`]), the
//! choice of law ([`Law`], [`ControllerKind`]) and its one evaluation
//! ([`law_output`]), the only place `step` calls.
//!
//! Every controller unit has the same eight inputs; a law reads the ones it
//! needs ([`Law::reads`]). Plexe's laws also read their own car's actual and
//! commanded acceleration ([`Own`]), which exist only on cars with an engine.

pub mod gain;
pub mod plexe;
pub mod rajamani;

use crate::domain::Domain;
use crate::model::Precision;
use crate::radar::{Channel, Radar};
pub use gain::{Coef, Gain, GainName, GainNameError};
pub use plexe::{Acc, Cruise, Flatbed, PlexeCacc, Ploeg};
pub use rajamani::{cacc_law, rajamani_weights, rajamani_weights_in, Gains, GainsError};
use serde::{Deserialize, Serialize};

/// The eight CACC inputs, in this order (model.md).
pub const CACC_INPUTS: [&str; 8] = [
    "acc_leader",
    "acc_prec",
    "x",
    "x_leader",
    "x_prec",
    "v_leader",
    "v_me",
    "v_prec",
];

pub mod slot {
    pub const ACC_LEADER: usize = 0;
    pub const ACC_PREC: usize = 1;
    pub const X: usize = 2;
    pub const X_LEADER: usize = 3;
    pub const X_PREC: usize = 4;
    pub const V_LEADER: usize = 5;
    pub const V_ME: usize = 6;
    pub const V_PREC: usize = 7;
    /// The inputs that carry a V2V message: every one but the car's own
    /// position `x` and speed `v_me` (on board). Whatever the wiring feeds
    /// them (the leader's or another car's outputs, a controller's
    /// `accdes`), `[network]` puts a link on each.
    pub const MESSAGES: [usize; 6] = [ACC_LEADER, ACC_PREC, X_LEADER, X_PREC, V_LEADER, V_PREC];
}

/// Which law a controller unit runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Rajamani's CACC as the paper's authors coded it (the default).
    Rajamani,
    /// Plexe's ACC: radar gap and relative speed only.
    Acc,
    /// Plexe's CACC: Rajamani's law with the radar's gap.
    CaccPlexe,
    /// Ploeg's constant time-gap CACC.
    Ploeg,
    /// Plexe's flatbed controller.
    Flatbed,
}

impl ControllerKind {
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::Rajamani,
        ControllerKind::Acc,
        ControllerKind::CaccPlexe,
        ControllerKind::Ploeg,
        ControllerKind::Flatbed,
    ];
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Rajamani => "rajamani",
            ControllerKind::Acc => "acc",
            ControllerKind::CaccPlexe => "cacc-plexe",
            ControllerKind::Ploeg => "ploeg",
            ControllerKind::Flatbed => "flatbed",
        }
    }
}

crate::attack::named_enum!(ControllerKind);

/// A controller's law with its constants: numbers (`K = f64`, the model's),
/// or an analysed run's [`Coef`]s where a scenario gives ranges of them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Law<K = f64> {
    Rajamani(Gains<K>),
    Acc(Acc<K>),
    CaccPlexe(PlexeCacc<K>),
    Ploeg(Ploeg<K>),
    Flatbed(Flatbed<K>),
}

/// A degraded mode: the controller runs Plexe's ACC on its radar inputs
/// instead of its law (CACC to ACC when V2V is not trusted).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fallback {
    pub acc: Acc,
    pub trigger: Trigger,
}

/// When a fallback is in force.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Trigger {
    /// From this step on.
    From(usize),
    /// While the V2V data it reads is older than this many steps (a jammed
    /// link delivers nothing: its age grows until it delivers again).
    Stale(usize),
}

impl Fallback {
    /// The fallback's law when it is in force at step `k` (else the car's own
    /// law is); `older_than(n)` says whether the controller's data is more
    /// than `n` steps old.
    #[inline(always)]
    pub fn in_force(
        fallback: Option<&Fallback>,
        k: usize,
        older_than: impl Fn(usize) -> bool,
    ) -> Option<Law> {
        match fallback.map(|f| (f, f.trigger)) {
            Some((f, Trigger::From(s))) if k >= s => Some(Law::Acc(f.acc)),
            Some((f, Trigger::Stale(n))) if older_than(n) => Some(Law::Acc(f.acc)),
            _ => None,
        }
    }
}

/// The car's own actual (`a`) and commanded (`u`) acceleration.
pub struct Own<'a, D> {
    pub a: &'a D,
    pub u: &'a D,
}

// By hand: derived, they would ask `D: Copy` of references.
impl<D> Clone for Own<'_, D> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<D> Copy for Own<'_, D> {}

impl<K> Law<K> {
    pub fn kind(&self) -> ControllerKind {
        match self {
            Law::Rajamani(_) => ControllerKind::Rajamani,
            Law::Acc(_) => ControllerKind::Acc,
            Law::CaccPlexe(_) => ControllerKind::CaccPlexe,
            Law::Ploeg(_) => ControllerKind::Ploeg,
            Law::Flatbed(_) => ControllerKind::Flatbed,
        }
    }

    /// The authors' gains, for the laws that have them (the FMU controller unit).
    pub fn rajamani(&self) -> Option<&Gains<K>> {
        match self {
            Law::Rajamani(g) => Some(g),
            _ => None,
        }
    }

    /// The input slots the law reads (the others are wired but ignored);
    /// Plexe's laws also read the radar ([`Law::reads_radar`]).
    pub fn reads(&self) -> &'static [usize] {
        use slot::*;
        match self {
            Law::Rajamani(_) => &[ACC_LEADER, ACC_PREC, X, X_PREC, V_LEADER, V_ME, V_PREC],
            Law::Acc(_) => &[V_ME],
            Law::CaccPlexe(_) => &[ACC_LEADER, ACC_PREC, V_LEADER, V_ME, V_PREC],
            Law::Ploeg(_) => &[ACC_PREC, V_ME],
            Law::Flatbed(_) => &[V_LEADER, V_ME, V_PREC],
        }
    }

    /// Whether the law reads the radar's channel `c` (every Plexe law its
    /// gap; ACC and PLOEG also the predecessor's speed, as SUMO's `_v` passes
    /// them: docs/sumo-cc.md, section 6).
    #[inline]
    pub fn reads_radar(&self, c: Channel) -> bool {
        match (self, c) {
            (Law::Rajamani(_), _) => false,
            (_, Channel::Gap) => true,
            (Law::Acc(_) | Law::Ploeg(_), Channel::Speed) => true,
            (Law::CaccPlexe(_) | Law::Flatbed(_), Channel::Speed) => false,
        }
    }

    /// Whether the law reads its car's own accelerations (needs a car with an engine).
    pub fn needs_engine(&self) -> bool {
        matches!(self, Law::Ploeg(_) | Law::Flatbed(_))
    }
}

/// The radar's gap: (x_prec - len_prec) - x, as SUMO's leader search computes it.
#[inline(always)]
pub fn radar_gap<D: Domain>(x_prec: &D, len_prec: f64, x: &D) -> D {
    x_prec.clone().add_const(-len_prec).sub(x)
}

/// A controller's output (its desired acceleration) from its eight inputs
/// (V2V messages and the car's own position and speed) and its car's radar
/// reading (`radar`: what the Plexe laws read of the vehicle ahead, given
/// whenever the law [`Law::reads_radar`]); `own` is the car's accelerations
/// when it has an engine.
#[inline(always)]
pub fn law_output<D: Domain, K: Gain<D>>(
    law: &Law<K>,
    precision: Precision,
    h: f64,
    i: [&D; 8],
    radar: Option<&Radar<D>>,
    own: Option<Own<'_, D>>,
) -> D {
    use slot::*;
    let radar = || radar.expect("a law that reads the radar is given a reading");
    let gap = || &radar().gap;
    let own = || own.expect("a law that reads its own accelerations runs on a car with an engine");
    match law {
        Law::Rajamani(g) => cacc_law(g, precision, i),
        Law::Acc(g) => plexe::acc_law(g, gap(), i[V_ME], &radar().pred_speed),
        Law::CaccPlexe(g) => plexe::cacc_plexe_law(
            g,
            gap(),
            i[V_ME],
            i[V_PREC],
            i[ACC_PREC],
            i[V_LEADER],
            i[ACC_LEADER],
        ),
        Law::Ploeg(g) => {
            let o = own();
            let v_prec = &radar().pred_speed;
            plexe::ploeg_law(g, h, gap(), i[V_ME], o.a, o.u, v_prec, i[ACC_PREC])
        }
        Law::Flatbed(g) => {
            let o = own();
            plexe::flatbed_law(g, gap(), i[V_ME], o.a, i[V_PREC], i[V_LEADER])
        }
    }
}

impl Law {
    /// The law for an analysed run: the gains `value` gives (those given as
    /// ranges) as its values, the others as the numbers they are.
    pub fn tuned<D: Domain>(&self, value: impl Fn(GainName) -> Option<Coef<D>>) -> Law<Coef<D>> {
        use GainName::*;
        let c = |name: GainName, x: f64| value(name).unwrap_or(Coef::Num(x));
        match *self {
            Law::Rajamani(g) => Law::Rajamani(Gains {
                a: tuned_weights(g.a, g.design, value(C1), value(Wn), rajamani_weights_in),
                len: g.len,
                d: c(D, g.d),
                design: g.design,
            }),
            Law::Acc(g) => Law::Acc(Acc {
                headway: c(Headway, g.headway),
                lambda: c(Lambda, g.lambda),
                cruise: g.cruise,
            }),
            Law::CaccPlexe(g) => Law::CaccPlexe(PlexeCacc {
                a: tuned_weights(
                    g.a,
                    Some(g.design),
                    value(C1),
                    value(Wn),
                    plexe::plexe_cacc_weights_in,
                ),
                design: g.design,
                spacing: c(Spacing, g.spacing),
            }),
            Law::Ploeg(g) => Law::Ploeg(Ploeg {
                headway: c(Headway, g.headway),
                kp: c(Kp, g.kp),
                kd: c(Kd, g.kd),
            }),
            Law::Flatbed(g) => Law::Flatbed(Flatbed {
                ka: c(Ka, g.ka),
                kv: c(Kv, g.kv),
                kp: c(Kp, g.kp),
                headway: c(Headway, g.headway),
                d: c(D, g.d),
            }),
        }
    }

    /// The law's gain `name`, where it has one that may be given as a range.
    pub fn gain_mut(&mut self, name: GainName) -> Option<&mut f64> {
        use GainName::*;
        match (self, name) {
            (Law::Rajamani(g), C1) => g.design.as_mut().map(|d| &mut d[0]),
            (Law::Rajamani(g), Wn) => g.design.as_mut().map(|d| &mut d[2]),
            (Law::Rajamani(g), D) => Some(&mut g.d),
            (Law::Acc(g), Headway) => Some(&mut g.headway),
            (Law::Acc(g), Lambda) => Some(&mut g.lambda),
            (Law::CaccPlexe(g), Spacing) => Some(&mut g.spacing),
            (Law::CaccPlexe(g), C1) => Some(&mut g.design[0]),
            (Law::CaccPlexe(g), Wn) => Some(&mut g.design[2]),
            (Law::Ploeg(g), Headway) => Some(&mut g.headway),
            (Law::Ploeg(g), Kp) => Some(&mut g.kp),
            (Law::Ploeg(g), Kd) => Some(&mut g.kd),
            (Law::Flatbed(g), Ka) => Some(&mut g.ka),
            (Law::Flatbed(g), Kv) => Some(&mut g.kv),
            (Law::Flatbed(g), Kp) => Some(&mut g.kp),
            (Law::Flatbed(g), Headway) => Some(&mut g.headway),
            (Law::Flatbed(g), D) => Some(&mut g.d),
            _ => None,
        }
    }

    /// Sets gain `name` to `x`, with what derives from it (Plexe CACC's
    /// weights from its design); false when the law has no such gain.
    pub fn set_gain(&mut self, name: GainName, x: f64) -> bool {
        let Some(g) = self.gain_mut(name) else {
            return false;
        };
        *g = x;
        match self {
            Law::CaccPlexe(g) => {
                let [c1, xi, wn] = g.design;
                g.a = plexe::plexe_cacc_weights(c1, xi, wn);
            }
            Law::Rajamani(g) => {
                if let Some([c1, xi, wn]) = g.design {
                    // The design was checked when loaded, and C1 and wn enter
                    // the weights as products: finite ones stay finite.
                    g.a = rajamani_weights(c1, xi, wn).unwrap_or(g.a);
                }
            }
            _ => {}
        }
        true
    }

    /// The names of the law's gains that may be given as ranges.
    pub fn gain_names(&self) -> Vec<&'static str> {
        GainName::ALL
            .into_iter()
            .filter(|&g| self.gain(g).is_some())
            .map(GainName::name)
            .collect()
    }

    /// The gain of the law named `name` in the file, if it may be a range.
    pub fn gain_named(&self, name: &str) -> Option<GainName> {
        GainName::from_name(name).filter(|&g| self.gain(g).is_some())
    }

    /// The law's gain `name`, where it has one that may be given as a range.
    pub fn gain(&self, name: GainName) -> Option<f64> {
        let mut law = *self;
        law.gain_mut(name).map(|x| *x)
    }

    /// The time gap of the law's spacing policy (0 for constant spacing).
    pub fn time_gap(&self) -> f64 {
        match self {
            Law::Acc(g) => g.headway,
            Law::Ploeg(g) => g.headway,
            _ => 0.0,
        }
    }

    /// The distance the law keeps at standstill beyond the predecessor's
    /// length (for the `spacing` signal): CACC's constant spacing, flatbed's
    /// d, 2 m for the time-gap laws (plus their time gap times the car's
    /// speed); none for Rajamani's (its gains' target gap).
    pub fn standstill(&self) -> Option<f64> {
        match self {
            Law::Rajamani(_) => None,
            Law::Acc(_) | Law::Ploeg(_) => Some(2.0),
            Law::CaccPlexe(g) => Some(g.spacing),
            Law::Flatbed(g) => Some(g.d),
        }
    }
}

/// A design's weights for an analysed run: numbers when C1 and wn are,
/// else the design's operations on their values (`weights_in`: Rajamani's
/// or Plexe's). A weight is never divided by: its reciprocal is anything.
fn tuned_weights<D: Domain>(
    a: [f64; 5],
    design: Option<[f64; 3]>,
    c1: Option<Coef<D>>,
    wn: Option<Coef<D>>,
    weights_in: fn(&D, f64, &D) -> [D; 5],
) -> [Coef<D>; 5] {
    let value = |c: Option<Coef<D>>, x: f64| match c {
        Some(Coef::Range { k, .. }) => k,
        _ => D::constant(x),
    };
    let Some([c1_0, xi, wn_0]) = design.filter(|_| c1.is_some() || wn.is_some()) else {
        return a.map(Coef::Num);
    };
    let w = weights_in(&value(c1, c1_0), xi, &value(wn, wn_0));
    w.map(|k| Coef::Range {
        k,
        recip: D::enclosing(0.0, inari::Interval::ENTIRE),
    })
}
