//! The one step function of the model, generic over the numeric domain.
//!
//! Simulation (f64), float32 emulation and reachability (intervals, affine
//! forms) all run this code; nothing else in the project computes the control
//! law, a unit's dynamics or an attack's effect.

pub use crate::control::cacc_law;
use crate::control::{law_output, Coef, Fallback, Law, Own, Trigger};
use crate::detector::{stealthy_inputs, watch, Seen};
use crate::domain::Domain;
use crate::model::{
    Algebraic, AttackShape, AttackUnit, AttackValue, InPort, Integrator, Lag, Layout, Master, Model,
};
use crate::radar::{reading, Channel};
use crate::vehicle::{plexe_move, Engine, Moved};

/// The initial values and leader-profile parameters of one run, in domain `D`.
#[derive(Clone, Debug)]
pub struct Instance<D> {
    pub leader_x0: D,
    pub leader_v0: D,
    pub amplitude: D,
    pub offset: D,
    pub car_x0: Vec<D>,
    pub car_v0: Vec<D>,
    /// Every detector's tolerance (0 for checks without one).
    pub tolerance: Vec<D>,
    /// Each car's law with its gains as this run's values, for the cars
    /// whose gains are given as ranges (empty, or none, for the others: they
    /// run the model's law).
    pub tuned: Vec<Option<Law<Coef<D>>>>,
}

/// What a run supplies at every step besides the model: the attacks' values
/// and activity, and the leader's profile shape, each in the run's domain.
pub trait Drive<D: Domain> {
    /// Whether attack `j` alters its input at step `k`.
    fn active(&self, j: usize, k: usize) -> bool;
    /// The value attack `j` adds at step `k` (only asked when active).
    fn attack_value(&mut self, j: usize, k: usize) -> D;
    /// The leader profile's shape at step `k`.
    fn shape(&mut self, k: usize) -> D;
    /// The noise on car `car`'s radar channel `c` at evaluation step `k`, in
    /// [-bound, bound] (only asked when [`Model::noisy`]).
    fn radar_noise(&mut self, car: usize, c: Channel, k: usize) -> D;
}

/// One step of a vehicle (leader or car) with applied acceleration `u`:
/// actuator limits, then forward Euler or zero-order hold.
#[inline(always)]
pub fn vehicle_step<D: Domain>(
    integrator: Integrator,
    h: f64,
    limits: Option<(f64, f64)>,
    x: &D,
    v: &D,
    u: &D,
) -> (D, D) {
    let limited;
    let u = match limits {
        Some((lo, hi)) => {
            limited = u.clone().clamp(lo, hi);
            &limited
        }
        None => u,
    };
    let x1 = x.clone().axpy(h, v);
    let x1 = match integrator {
        Integrator::Euler => x1,
        Integrator::Zoh => x1.axpy(h * h / 2.0, u),
    };
    (x1, v.clone().axpy(h, u))
}

/// The leader's acceleration at step `k`: offset + amplitude * shape_k.
#[inline(always)]
pub fn leader_accel<D: Domain, R: Drive<D>>(inst: &Instance<D>, drive: &mut R, k: usize) -> D {
    inst.offset.add(&inst.amplitude.mul(&drive.shape(k)))
}

/// An attack unit's output: its input, plus `value` while active.
#[inline(always)]
pub fn alter<D: Domain>(input: &D, value: Option<D>) -> D {
    match value {
        Some(v) => input.add(&v),
        None => input.clone(),
    }
}

/// The laws a controller may run at a step: the car's (or its fallback's
/// in force), the car's with its gains as the run's values when they are
/// ranges, and the fallback selected by how stale the network's choices
/// leave the data (`by_choice`: its ACC and the staleness, above 0.5 stale).
struct Laws<'a, D> {
    in_force: &'a Law,
    tuned: Option<&'a Law<Coef<D>>>,
    by_choice: Option<&'a (Law, D)>,
}

impl<D: Domain> Laws<'_, D> {
    /// The controller's output on inputs `inp`. A method, not a closure:
    /// `inline(always)` keeps the f64 and lane runs' law in the step (an
    /// outlined closure cost 13 % of a sweep).
    #[inline(always)]
    fn evaluate(
        &self,
        m: &Model,
        inp: [&D; 8],
        radar: Option<&crate::radar::Radar<D>>,
        own: Option<Own<'_, D>>,
    ) -> D {
        let u = match self.tuned {
            Some(t) => tuned_output(t, m, inp, radar, own),
            None => law_output(self.in_force, m.precision, m.h, inp, radar, own),
        };
        match self.by_choice {
            Some((acc, stale)) => {
                let degraded = law_output(acc, m.precision, m.h, inp, radar, own);
                stale.select_gt(0.5, degraded, u)
            }
            None => u,
        }
    }
}

/// A law whose gains are a run's values ([`Instance::tuned`]): only sound
/// domains have them. Out of line, so that the f64 and lane runs, which
/// never do, carry one law evaluation in their step.
#[inline(never)]
fn tuned_output<D: Domain>(
    t: &Law<Coef<D>>,
    m: &Model,
    inp: [&D; 8],
    radar: Option<&crate::radar::Radar<D>>,
    own: Option<Own<'_, D>>,
) -> D {
    law_output(t, m.precision, m.h, inp, radar, own)
}

/// Controller `i`'s output at step `k` from the outputs `from`, with its
/// detectors' new alarms and memories (`before`: the outputs of the previous
/// evaluation, none at the first). The car's radar reading, when anything
/// reads it, is made once here ([`reading`]) from the true values in `from`.
#[inline(always)]
fn cacc_output<D: Domain, R: Drive<D>>(
    m: &Model,
    i: usize,
    k: usize,
    from: &[D],
    before: Option<&[D]>,
    inst: &Instance<D>,
    drive: &mut R,
) -> (D, Vec<(usize, D)>) {
    let c = &m.caccs[i];
    let fallback = Fallback::in_force(c.fallback.as_ref(), k, |n| data_older_than(m, i, k, n));
    // Stale or not by the network's choices: both laws, selected.
    let by_choice = match (&fallback, c.fallback) {
        (
            None,
            Some(Fallback {
                acc,
                trigger: Trigger::Stale(n),
            }),
        ) => stale_by_choice(m, i, k, n, drive).map(|s| (Law::Acc(acc), s)),
        _ => None,
    };
    let tuned = inst.tuned.get(i).and_then(Option::as_ref);
    let l = m.layout;
    // Written out, not `array::map` (not always inlined: a call per controller and step).
    let at = |s: usize| &from[c.inputs[s] as usize];
    let inp = [at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7)];
    let own = || {
        l.engine.then(|| Own {
            a: &from[l.car_a(i)],
            u: &from[l.car_u(i)],
        })
    };
    let radar = m.reads_any_radar(i).then(|| reading(m, i, k, from, drive));
    let radar = radar.as_ref();
    // A fallback in force replaces the car's law, tuned or not.
    let tuned = tuned.filter(|_| fallback.is_none());
    let in_force = fallback.as_ref().unwrap_or(&c.law);
    let law = Laws {
        in_force,
        tuned,
        by_choice: by_choice.as_ref(),
    };
    if m.detectors.is_empty() {
        return (law.evaluate(m, inp, radar, own()), Vec::new());
    }
    let seen = Seen {
        inputs: inp,
        from,
        before,
        radar,
    };
    let kept;
    let mut inp = inp;
    if m.assume_stealthy {
        kept = stealthy_inputs(m, i, k, &seen, &inst.tolerance);
        inp = core::array::from_fn(|s| &kept[s]);
    }
    let u = law.evaluate(m, inp, radar, own());
    // The detectors judge the messages as they came (and remember them): on
    // a run silent so far they are the kept ones, and where every run of a
    // box fires, the alarm is certain, which a stealthy question counts.
    let watched = watch(m, i, k, &seen, &inst.tolerance);
    let u = match watched.fallback {
        Some((alarm, acc)) => {
            let on = on_radar(m, i, inp, from);
            let degraded = law_output(&Law::Acc(acc), m.precision, m.h, on, radar, own());
            alarm.select_gt(0.5, degraded, u)
        }
        None => u,
    };
    (u, watched.store)
}

/// Controller `i`'s inputs with its own position and speed as the car
/// knows them (the true values in `from`), not as wired: what an alarmed
/// car's ACC reads besides its radar ([`crate::radar::Radar`]), since the alarm says the
/// wired data is not to be trusted.
#[inline(always)]
fn on_radar<'a, D>(m: &Model, i: usize, mut inp: [&'a D; 8], from: &'a [D]) -> [&'a D; 8] {
    use crate::control::slot::{V_ME, X};
    let l = m.layout;
    inp[X] = &from[l.car_x(i)];
    inp[V_ME] = &from[l.car_v(i)];
    inp
}

/// Stores a controller's output and its detectors' state.
#[inline(always)]
fn store_cacc<D>(o: &mut [D], accdes: usize, (u, detectors): (D, Vec<(usize, D)>)) {
    o[accdes] = u;
    for (slot, v) in detectors {
        o[slot] = v;
    }
}

/// The step whose delivery controller `i`, evaluated at step `k`, reads:
/// step k on the synchronous master; k - 2 on the Jacobi one, where the
/// attack unit and the controller each delay one step (none yet before).
fn last_delivery(m: &Model, k: usize) -> Option<usize> {
    match m.master {
        Master::Synchronous => Some(k),
        Master::Jacobi => k.checked_sub(2),
    }
}

/// Whether the V2V data controller `i` reads at step `k` is more than `n`
/// steps old, whatever the choices: some jam on one of its inputs has
/// been active for more than `n` steps up to the step whose delivery it
/// reads ([`last_delivery`]), or a link's beacon has sent nothing for as
/// long, or a delay of more than `n` steps has (its data is as old as a
/// jam's until the first late message arrives, then `lag` steps old), or a
/// link's latency of more than `n` steps has (the same ages from the run's
/// start). A replay forges fresh data: it never looks stale. A jam whose
/// steps are chosen (a link's loss) is [`stale_by_choice`]'s. Looks back
/// at most n + 1 steps.
fn data_older_than(m: &Model, i: usize, k: usize, n: usize) -> bool {
    let Some(last) = last_delivery(m, k) else {
        return false;
    };
    let window = n.saturating_add(1);
    m.attacks
        .iter()
        .filter(|a| ages_beyond(a.shape, n) && feeds(a, i) && !chosen_jam(a))
        .filter_map(|a| a.schedule.as_ref().map(|s| (a, s)))
        .any(|(a, s)| {
            let undelivered = |k: usize| s.active(k) && (a.beacon.is_none() || a.silent(k));
            (0..=last)
                .rev()
                .take(window)
                .take_while(|&k| undelivered(k))
                .count()
                > n
        })
}

/// Whether unit `a` feeds controller `i`.
fn feeds(a: &AttackUnit, i: usize) -> bool {
    matches!(a.to, InPort::Cacc(c, _) if c == i)
}

/// Whether unit `a` is a jam whose steps a choice picks (a chosen jam, a
/// link's loss).
fn chosen_jam(a: &AttackUnit) -> bool {
    a.shape == AttackShape::Jam && crate::choice::is_choice(a)
}

/// Where controller `i`'s data at step `k` is more than `n` steps old by
/// the choices of a chosen jam on one of its inputs (a link's losses): a
/// value above 0.5 exactly there. Per such jam, the least over the last
/// n + 1 steps up to [`last_delivery`] of "nothing delivered": 1 at a step
/// its beacon is silent, the choice (above 0.5: lost) elsewhere; the
/// greatest over the jams. The stale trigger's count of a jam's run, read
/// through the choices: in f64 the same count; in sound domains, where a
/// choice is open, both laws joined. None when no chosen jam can make it
/// stale (none feeds the car, the window reaches before step 0 or an
/// inactive step of the jam, or its bounds keep its gaps within n steps,
/// [`AttackUnit::held_window`]).
fn stale_by_choice<D: Domain, R: Drive<D>>(
    m: &Model,
    i: usize,
    k: usize,
    n: usize,
    drive: &mut R,
) -> Option<D> {
    let last = last_delivery(m, k)?;
    let first = last.checked_sub(n)?;
    let mut stale: Option<D> = None;
    for (j, a) in m.attacks.iter().enumerate() {
        if !(chosen_jam(a) && feeds(a, i) && (first..=last).all(|s| drive.active(j, s))) {
            continue;
        }
        // Its bounds keep every gap within n steps: never stale (exactly,
        // on the admissible runs the simulator plays).
        if a.held_window().is_some_and(|w| w <= n) {
            continue;
        }
        let lost = |s: usize, drive: &mut R| match a.silent(s) {
            true => D::constant(1.0),
            false => drive.attack_value(j, s),
        };
        let mut all = lost(first, drive);
        for s in first + 1..=last {
            all = all.min(&lost(s, drive));
        }
        stale = Some(match stale {
            None => all,
            Some(x) => crate::domain::max_by_mins([&x, &all]),
        });
    }
    stale
}

/// Whether an attack of this shape, active long enough, makes the data its
/// receiver gets more than `n` steps old.
fn ages_beyond(shape: AttackShape, n: usize) -> bool {
    match shape {
        AttackShape::Jam => true,
        AttackShape::Delay(lag) | AttackShape::Latency(lag) => lag.steps > n,
        _ => false,
    }
}

/// Attack `j`'s output at step `k` from its input in `from`; `held` is its
/// own previous output (what a jammed receiver keeps; none at step 0). Step
/// `k` is the step whose input it reads: the synchronous master delivers the
/// result at step k, the Jacobi one at k + 1. The one place that says what a
/// receiver gets from an attacked link.
#[inline(always)]
fn attack_output<D: Domain, R: Drive<D>>(
    m: &Model,
    j: usize,
    k: usize,
    from: &[D],
    held: Option<&D>,
    drive: &mut R,
) -> D {
    let a = &m.attacks[j];
    let input = &from[a.input as usize];
    if !drive.active(j, k) {
        return input.clone();
    }
    match a.shape {
        AttackShape::Jam => jammed(a, j, k, (from, held), input, drive),
        AttackShape::Delay(lag) if lag.varies() => varying_delay(a, j, k, lag, (from, held), drive),
        AttackShape::Delay(lag) if !sent_while_active(a, lag.steps, k) => {
            held.unwrap_or(input).clone()
        }
        AttackShape::Delay(_) | AttackShape::Replay(_) | AttackShape::Latency(_) => {
            lagged(a, from).clone()
        }
        AttackShape::Offset => alter(input, Some(drive.attack_value(j, k))),
        AttackShape::Ramp(r) => {
            let first = a.schedule.as_ref().and_then(|s| s.first_active());
            let v = r.offset(drive.attack_value(j, k), k, first.unwrap_or(k), m.h);
            alter(input, Some(v))
        }
    }
}

/// What a jam delivers while active: nothing (the held value), or, when
/// the attacker chooses the steps (`chosen`, an each-step value in [0, 1]),
/// the held value where it chose 1 and the fresh input where it chose 0;
/// sound domains join both where the choice is open. When the runs of
/// jammed steps last at most L steps ([`crate::JamBounds::window`]), the held
/// value is one of the link's last L inputs (its history slots): it is
/// brought within their range by [`Domain::kept_in`], a no-op on every
/// admissible run (the simulator refuses the others), which keeps a sound
/// enclosure from growing over the whole attack. Before step L a jam may
/// still hold the attack's value from before the run (its initial output on
/// the Jacobi master): there the held value is kept as it is. A link's
/// beacon ([`crate::model::Beacon`]) forces the held value at the steps it
/// sends nothing; its window counts those steps too
/// ([`AttackUnit::held_window`]).
#[inline(always)]
fn jammed<D: Domain, R: Drive<D>>(
    a: &AttackUnit,
    j: usize,
    k: usize,
    (from, held): (&[D], Option<&D>),
    input: &D,
    drive: &mut R,
) -> D {
    let held = held.unwrap_or(input);
    let silent = a.silent(k);
    match a.value {
        AttackValue::EachStep(..) | AttackValue::Sequence(_) => {
            let held = match a.held_window() {
                Some(0) => return input.clone(),
                Some(w) if k >= w && a.history.len() >= w => {
                    let window = &from[a.history.start..a.history.start + w];
                    within(held, window)
                }
                _ => held.clone(),
            };
            if silent {
                return held;
            }
            drive.attack_value(j, k).select_gt(0.5, held, input.clone())
        }
        // A link's beacon delivers at its message steps.
        AttackValue::Const(_) if a.beacon.is_some() && !silent => input.clone(),
        AttackValue::Const(_) => held.clone(),
    }
}

/// `v` brought within the range of `window` (non-empty): `v` itself when
/// it lies there, which is exact in f64 (min and max of copies).
#[inline(always)]
fn within<D: Domain>(v: &D, window: &[D]) -> D {
    let lo = window[1..].iter().fold(window[0].clone(), |a, x| a.min(x));
    let hi = crate::domain::max_by_mins(window);
    v.kept_in(Some(&lo), Some(&hi))
}

/// A delay whose lag varies: the attack's value at step `k` is the lag in
/// seconds (chosen at every step, or one unknown lag for the whole run),
/// and the receiver gets what a delay of that lag delivers: the input of
/// step k - d, if it was sent during the current burst of activity, else
/// the last value it got. Written as a chain of selections on the lag, one
/// per candidate, exact in f64 (it picks the candidate of lag d) and, in
/// sound domains, the hull of the candidates the lag's range allows.
#[inline(always)]
fn varying_delay<D: Domain, R: Drive<D>>(
    a: &AttackUnit,
    j: usize,
    k: usize,
    lag: Lag,
    (from, held): (&[D], Option<&D>),
    drive: &mut R,
) -> D {
    let input = &from[a.input as usize];
    let held = held.unwrap_or(input);
    let lo = lag.shortest.unwrap_or(lag.steps);
    let candidate = |d: usize| -> D {
        if sent_while_active(a, d, k) {
            lagged_by(a, from, d).clone()
        } else {
            held.clone()
        }
    };
    let chosen = drive.attack_value(j, k);
    let h = a.timing.h;
    (lo + 1..=lag.steps).fold(candidate(lo), |acc, d| {
        chosen.select_gt((d as f64 - 0.5) * h, candidate(d), acc)
    })
}

/// Whether the message a delay delivers at step `k`, the input of step
/// k - lag, was sent while the attack was active (every step of k - lag..=k
/// is active): only those are delayed; older ones were delivered on time, so
/// until the first delayed one arrives the receiver holds the last it got.
#[inline(always)]
fn sent_while_active(a: &AttackUnit, lag: usize, k: usize) -> bool {
    let Some(sent) = k.checked_sub(lag) else {
        return false;
    };
    a.schedule
        .as_ref()
        .is_some_and(|s| s.active_throughout(sent, k))
}

/// The link's input `d` steps before the step being evaluated (d >= 1), as
/// attack `a`'s history holds it: slot d - 1, or the oldest slot when the
/// history is shorter (it then holds the first value).
#[inline(always)]
fn lagged_by<'a, D>(a: &AttackUnit, from: &'a [D], d: usize) -> &'a D {
    let slot = d.min(a.history.len()).saturating_sub(1);
    match a.history.len() {
        0 => &from[a.input as usize],
        _ => &from[a.history.start + slot],
    }
}

/// The link's input `lag` steps before the step being evaluated, as attack
/// `a`'s history holds it (the first value for steps before the run's start);
/// without history (a lag of 0 steps) the input itself.
#[inline(always)]
fn lagged<'a, D>(a: &AttackUnit, from: &'a [D]) -> &'a D {
    match a.history.clone().last() {
        Some(s) => &from[s],
        None => &from[a.input as usize],
    }
}

/// Attack `j`'s history at step 0: every slot its input then (an input
/// before the run is its first value).
fn start_history<D: Domain>(m: &Model, j: usize, o: &mut [D]) {
    let a = &m.attacks[j];
    for s in a.history.clone() {
        o[s] = o[a.input as usize].clone();
    }
}

/// Attack `j`'s history one step on: the input of step k (in `cur`) newest,
/// the others one slot older, the oldest dropped. Exact copies.
fn shift_history<D: Domain>(m: &Model, j: usize, cur: &[D], next: &mut [D]) {
    let a = &m.attacks[j];
    let Some(first) = a.history.clone().next() else {
        return;
    };
    next[first] = cur[a.input as usize].clone();
    let end = a.history.end;
    next[first + 1..end].clone_from_slice(&cur[first..end - 1]);
}

/// Evaluates the algebraic units (controllers, attacks) at step `k` in place,
/// in dependency order: the synchronous master.
/// `prev` holds the previous step's outputs (none at step 0).
fn algebraic<D: Domain, R: Drive<D>>(
    m: &Model,
    k: usize,
    prev: Option<&[D]>,
    o: &mut [D],
    inst: &Instance<D>,
    drive: &mut R,
) {
    let l = m.layout;
    for &u in &m.order {
        match u {
            Algebraic::Cacc(i) => {
                let out = cacc_output(m, i, k, o, prev, inst, drive);
                store_cacc(o, l.accdes(i), out)
            }
            Algebraic::Attack(j) => {
                if prev.is_none() {
                    start_history(m, j, o);
                }
                let held = prev.map(|p| &p[l.attack(j)]);
                o[l.attack(j)] = attack_output(m, j, k, o, held, drive)
            }
        }
    }
}

/// The outputs of every unit at step 0.
pub fn initial<D: Domain, R: Drive<D>>(m: &Model, inst: &Instance<D>, drive: &mut R) -> Vec<D> {
    let l = m.layout;
    let mut o = vec![D::constant(0.0); l.len()];
    o[Layout::LEADER_X] = inst.leader_x0.clone();
    o[Layout::LEADER_V] = inst.leader_v0.clone();
    o[Layout::LEADER_A] = leader_accel(inst, drive, 0);
    for i in 0..m.cars.len() {
        o[l.car_x(i)] = inst.car_x0[i].clone();
        o[l.car_v(i)] = inst.car_v0[i].clone();
    }
    if l.engine {
        o[Layout::LEADER_A] = D::constant(m.leader.a0);
        o[l.leader_u()] = D::constant(m.leader.u0);
        for (i, car) in m.cars.iter().enumerate() {
            o[l.car_a(i)] = D::constant(car.a0);
            o[l.car_u(i)] = D::constant(car.u0);
        }
    }
    match m.master {
        Master::Synchronous => algebraic(m, 0, None, &mut o, inst, drive),
        Master::Jacobi => (0..m.attacks.len()).for_each(|j| start_history(m, j, &mut o)),
    }
    o
}

/// Outputs at step `k + 1` from outputs `cur` at step `k`.
pub fn step<D: Domain, R: Drive<D>>(
    m: &Model,
    k: usize,
    cur: &[D],
    next: &mut [D],
    inst: &Instance<D>,
    drive: &mut R,
) {
    if m.layout.engine {
        move_plexe_vehicles(m, k, cur, next, inst, drive);
    } else {
        move_point_masses(m, k, cur, next, inst, drive);
    }
    let l = m.layout;
    for j in 0..m.attacks.len() {
        shift_history(m, j, cur, next);
    }
    match m.master {
        Master::Jacobi => {
            for i in 0..m.caccs.len() {
                let out = cacc_output(m, i, k + 1, cur, Some(cur), inst, drive);
                store_cacc(next, l.accdes(i), out);
            }
            for j in 0..m.attacks.len() {
                next[l.attack(j)] = attack_output(m, j, k, cur, Some(&cur[l.attack(j)]), drive);
            }
        }
        Master::Synchronous => algebraic(m, k + 1, Some(cur), next, inst, drive),
    }
}

/// The leader and the cars as point masses: the leader's acceleration is
/// its profile, a car's is its input (limited); Euler or zero-order hold.
fn move_point_masses<D: Domain, R: Drive<D>>(
    m: &Model,
    k: usize,
    cur: &[D],
    next: &mut [D],
    inst: &Instance<D>,
    drive: &mut R,
) {
    let l = m.layout;
    let h = m.h;
    let (x, v) = vehicle_step(
        m.integrator,
        h,
        None,
        &cur[Layout::LEADER_X],
        &cur[Layout::LEADER_V],
        &cur[Layout::LEADER_A],
    );
    next[Layout::LEADER_X] = x;
    next[Layout::LEADER_V] = v;
    next[Layout::LEADER_A] = leader_accel(inst, drive, k + 1);
    for i in 0..m.cars.len() {
        let u = &cur[m.car_accel[i] as usize];
        let (x, v) = vehicle_step(
            m.integrator,
            h,
            m.limits,
            &cur[l.car_x(i)],
            &cur[l.car_v(i)],
            u,
        );
        next[l.car_x(i)] = x;
        next[l.car_v(i)] = v;
    }
}

/// Every vehicle as Plexe's (SUMO's `CC` model): the leader commands its
/// profile, a car its input; both through their engine ([`plexe_move`]).
fn move_plexe_vehicles<D: Domain, R: Drive<D>>(
    m: &Model,
    k: usize,
    cur: &[D],
    next: &mut [D],
    inst: &Instance<D>,
    drive: &mut R,
) {
    let l = m.layout;
    let u = leader_accel(inst, drive, k);
    let leader = engine_of(m.leader.engine);
    let moved = plexe_move(
        &leader,
        m.h,
        true,
        &cur[Layout::LEADER_X],
        &cur[Layout::LEADER_V],
        &cur[Layout::LEADER_A],
        &u,
    );
    store(
        next,
        Layout::LEADER_X,
        Layout::LEADER_V,
        Layout::LEADER_A,
        l.leader_u(),
        moved,
    );
    for (i, car) in m.cars.iter().enumerate() {
        let moved = plexe_move(
            &engine_of(car.engine),
            m.h,
            false,
            &cur[l.car_x(i)],
            &cur[l.car_v(i)],
            &cur[l.car_a(i)],
            &cur[m.car_accel[i] as usize],
        );
        store(next, l.car_x(i), l.car_v(i), l.car_a(i), l.car_u(i), moved);
    }
}

/// A vehicle's engine in an engine layout (every vehicle has one there).
#[inline(always)]
fn engine_of(e: Option<Engine>) -> Engine {
    e.expect("the loader gives every vehicle an engine when the layout has engines")
}

#[inline(always)]
fn store<D: Domain>(o: &mut [D], x: usize, v: usize, a: usize, u: usize, moved: Moved<D>) {
    o[x] = moved.x;
    o[v] = moved.v;
    o[a] = moved.a;
    o[u] = moved.u;
}

/// Bumper gap in front of car `i` (0-based): x_prec - x - len_prec.
#[inline(always)]
pub fn gap<D: Domain>(m: &Model, o: &[D], i: usize) -> D {
    GapTerms::of(m, i).gap(o)
}

/// What car `i`'s [`gap`] is made of: `o[front].sub(&o[rear]).add_const(plus)`.
/// For observers that compute it their own way on many lanes at once (the
/// operations in this order are the gap, bit for bit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GapTerms {
    /// The slot of the position of the vehicle in front.
    pub front: usize,
    /// The slot of car `i`'s position.
    pub rear: usize,
    /// Minus the length of the vehicle in front.
    pub plus: f64,
}

impl GapTerms {
    #[inline(always)]
    pub fn of(m: &Model, i: usize) -> Self {
        let l = m.layout;
        GapTerms {
            front: l.vehicle_x(i),
            rear: l.car_x(i),
            plus: -m.vehicle_length(i),
        }
    }

    #[inline(always)]
    pub fn gap<D: Domain>(self, o: &[D]) -> D {
        self.apply(&o[self.front], &o[self.rear])
    }

    /// The gap of the positions `front` and `rear`.
    #[inline(always)]
    pub fn apply<D: Domain>(self, front: &D, rear: &D) -> D {
        front.sub(rear).add_const(self.plus)
    }
}

/// Spacing error of car `i` (0-based): x_prec - x - (len + d), and minus
/// the time gap times its speed for time-gap laws.
#[inline(always)]
pub fn spacing<D: Domain>(m: &Model, o: &[D], i: usize) -> D {
    let l = m.layout;
    let s = o[l.vehicle_x(i)]
        .sub(&o[l.car_x(i)])
        .add_const(-m.target_spacing[i]);
    match m.time_gap[i] {
        0.0 => s,
        t => s.axpy(-t, &o[l.car_v(i)]),
    }
}

/// x_prec - x of car `i` (the authors' accident metric ignores the length).
#[inline(always)]
pub fn headway<D: Domain>(m: &Model, o: &[D], i: usize) -> D {
    let l = m.layout;
    o[l.vehicle_x(i)].sub(&o[l.car_x(i)])
}
