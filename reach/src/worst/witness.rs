//! Witnesses of a worst case: runs of the box to replay. The vertices of the
//! critical atom's affine form and the box's centre; for a question about
//! stealthy runs, a loud one pulled towards no attack as a whole (one scale,
//! by bisection), or ridden along the detectors' bands step by step (each
//! each-step value lowered just enough that the steps which judge it stay
//! silent): the attacker who sends as much as the band lets through.

use crate::affine::Affine;
use crate::engine::Symbols;
use crate::method::AffineReach;
use crate::verify::concrete;
use platoon_model::detector::first_judged;
use platoon_model::step::{self, Instance};
use platoon_model::{AttackValue, Model, Param};
use platoon_sim::{point_instance, SimDrive};
use std::sync::Arc;

/// The runs of box `mb` tried as witnesses: both vertices of the critical
/// atom's form (each-step attackers at their bounds), then the centre.
pub(super) fn candidates(mb: &Model, form: Option<&Affine>) -> Vec<Model> {
    let symbols = Symbols::new(mb, AffineReach::rounding_for(mb));
    let mut c = Vec::with_capacity(3);
    if let Some(f) = form {
        for sign in [1.0, -1.0] {
            c.push(concrete(mb, &symbols, |id| {
                -sign * f.coefficient(id).signum()
            }));
        }
    }
    c.push(concrete(mb, &symbols, |_| 0.0));
    c
}

/// `candidate` with every attack value moved to `c` of the way from the
/// value of its range nearest 0 (no attack, when the range allows it) to the
/// candidate's: `c = 1` is the candidate, `c = 0` the mildest attack.
pub(super) fn towards_no_attack(candidate: &Model, boxed: &Model, c: f64) -> Model {
    let mut m = candidate.clone();
    for (j, a) in boxed.attacks.iter().enumerate() {
        let (lo, hi) = match a.value {
            AttackValue::Const(p) => (p.lo(), p.hi()),
            AttackValue::EachStep(lo, hi) => (lo, hi),
            AttackValue::Sequence(_) => continue,
        };
        let mild = 0.0_f64.clamp(lo, hi);
        let pull = |v: f64| (mild + c * (v - mild)).clamp(lo, hi);
        m.attacks[j].value = match &candidate.attacks[j].value {
            AttackValue::Const(p) => AttackValue::Const(Param::Point(pull(p.lo()))),
            AttackValue::Sequence(v) => {
                AttackValue::Sequence(Arc::new(v.iter().map(|&x| pull(x)).collect()))
            }
            other => other.clone(),
        };
    }
    admissible(m)
}

/// `m` with only choices its attackers may make (lags on the grid, a
/// bounded jam's bounds kept).
fn admissible(mut m: Model) -> Model {
    for a in &mut m.attacks {
        if let (AttackValue::Sequence(v), Some(s)) = (&a.value, &a.schedule) {
            let v = platoon_model::choice::admissible(a, v, s, m.h);
            a.value = AttackValue::Sequence(Arc::new(v));
        }
    }
    crate::verify::admissible_lags(&mut m);
    m
}

/// Whether some detector's alarm is raised somewhere in the trace.
pub(super) fn raises_alarm(m: &Model, trace: &platoon_sim::Trace) -> bool {
    let l = m.layout;
    (0..trace.rows()).any(|r| {
        let row = trace.row(r);
        (0..m.detectors.len()).any(|d| row[1 + l.alarm(d)] > 0.5)
    })
}

/// Bisections of each ridden value (2^-24 of its range: 2.4e-6 m of 40 m).
const RIDE_BISECTIONS: usize = 24;

/// `candidate` ridden along the detectors' bands: at each active step, in
/// order, every each-step attack value is kept if the run stays silent
/// through the steps that judge it (the value held over them), else lowered
/// towards its range's value nearest 0 by bisection to the last silent one.
/// The run is stepped once, each trial from the state of its step, so the
/// prefix stays what was ridden. `None` when the candidate cannot be simulated.
pub fn ridden(candidate: &Model, boxed: &Model) -> Option<Model> {
    let mut m = candidate.clone();
    let inst = point_instance(&m).ok()?;
    let mut cur = step::initial(&m, &inst, &mut SimDrive::new(&m).ok()?);
    // The state in which a value's judgement shows: the detector judges at
    // the step the controller reads it, one after the attack unit's on the
    // Jacobi master, and its alarm is in the state after that.
    let lookahead = first_judged(m.master).max(1);
    for k in 0..m.steps {
        let until = (k + lookahead).min(m.steps);
        for (j, a) in boxed.attacks.iter().enumerate() {
            let (AttackValue::EachStep(lo, hi), Some(s)) = (&a.value, &a.schedule) else {
                continue;
            };
            if s.active(k) {
                let mild = 0.0_f64.clamp(*lo, *hi);
                let v = ridden_value(&m, &inst, &cur, (j, k, until), mild)?;
                set_from(&mut m, j, k, k, v);
            }
        }
        let mut next = cur.clone();
        step::step(&m, k, &cur, &mut next, &inst, &mut SimDrive::new(&m).ok()?);
        cur = next;
    }
    Some(m)
}

/// The value of attack `j` at step `k` nearest its candidate value, towards
/// `mild`, that keeps steps k + 1 ..= until silent from state `cur`.
fn ridden_value(
    m: &Model,
    inst: &Instance<f64>,
    cur: &[f64],
    (j, k, until): (usize, usize, usize),
    mild: f64,
) -> Option<f64> {
    let AttackValue::Sequence(seq) = &m.attacks[j].value else {
        return None;
    };
    let wanted = seq[k];
    let silent = |v: f64| -> Option<bool> {
        let mut t = m.clone();
        set_from(&mut t, j, k, until, v);
        let mut drive = SimDrive::new(&t).ok()?;
        let (mut state, mut next) = (cur.to_vec(), cur.to_vec());
        for s in k..until {
            step::step(&t, s, &state, &mut next, inst, &mut drive);
            std::mem::swap(&mut state, &mut next);
            if alarmed(&t, &state) {
                return Some(false);
            }
        }
        Some(true)
    };
    if silent(wanted)? {
        return Some(wanted);
    }
    if !silent(mild)? {
        return Some(mild);
    }
    let (mut quiet, mut loud) = (mild, wanted);
    for _ in 0..RIDE_BISECTIONS {
        let mid = quiet + (loud - quiet) / 2.0;
        if silent(mid)? {
            quiet = mid;
        } else {
            loud = mid;
        }
    }
    Some(quiet)
}

/// Attack `j`'s sequence with `v` at steps `from ..= to`.
fn set_from(m: &mut Model, j: usize, from: usize, to: usize, v: f64) {
    if let AttackValue::Sequence(seq) = &m.attacks[j].value {
        let mut s = (**seq).clone();
        s[from..=to].fill(v);
        let a = &m.attacks[j];
        if let Some(sch) = &a.schedule {
            s = platoon_model::choice::admissible(a, &s, sch, m.h);
        }
        m.attacks[j].value = AttackValue::Sequence(Arc::new(s));
    }
}

/// Whether some detector's alarm is raised in this state.
fn alarmed(m: &Model, state: &[f64]) -> bool {
    let l = m.layout;
    (0..m.detectors.len()).any(|d| state[l.alarm(d)] > 0.5)
}
