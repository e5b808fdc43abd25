//! Soundness, by property-based testing: random scenarios and boxes, random
//! points inside them. The simulated trajectory lies inside the enclosure at
//! every step, for both domains; no point inside a PROVED box violates the
//! property; every REFUTED counterexample violates it when replayed, at a
//! point of the box; a certified threshold's proved side holds and its unsafe
//! side replays.
//!
//! The distributions reach the odd cases an outside red team samples: 0 to 4
//! attacks on any connection (ones the law ignores, the actuator, several on
//! one port, chained through each other), typed decimal starts and start
//! ranges (18.9 is not 189 * 0.1), every automaton and semantics with either
//! sign, periods that do and do not divide, several uncertain parameters at
//! once, 1 to 20 followers, horizons past 300 steps, every built-in property,
//! and extreme each-step sequences (bang-bang) besides random ones; and
//! Plexe's vehicles (engine lag, SUMO's clamps) with a law per car (Rajamani,
//! ACC with and without its cruise control, Plexe's CACC, PLOEG, flatbed),
//! own engines, initial accelerations, the three topologies, and cars that
//! fall back to ACC at a time or while their V2V data is stale; ramps (capped or not), jams (the receiver
//! holds the last delivered value), delays and replays (of one step, of a few,
//! of longer than the horizon; with start ranges, chained, several at once)
//! among the attacks, delays whose lag is a range (chosen per step, or one
//! unknown lag; of width 0, past the horizon), chosen jams with and without
//! bounds (bursts, totals, dwells of 0, 1 and more steps; a bounded jam's
//! run bit for bit the unbounded one's), and links after them: a latency,
//! a beacon period (of one step too; a phase at the period's last step, or
//! a range of phases), a loss (unbounded, or with bursts, totals and dwells
//! of 0 and more steps; under stale-data fallbacks too), or a beacon with
//! its latency in one table; and 0 to 3
//! detectors of every kind (range, rate, kinematic, radar gap and speed, the
//! paper's sanity check) on any car and stream, tolerances as points, ranges
//! or 0, monitoring or falling back to ACC, with the stealthy version of the
//! property half the time; and bounded radar noise (on the gap, the
//! predecessor's speed or both, fresh at every step) that every radar
//! reader (Plexe's laws, ACC fallbacks, radar checks) sees, sampled random
//! and bang-bang like each-step values.
//!
//! `PLATOON_SOUNDNESS_CASES` scales the number of cases.

use platoon_model::attack::Schedule;
use platoon_model::property::{resolve, stealthy, Property, BUILTINS};
use platoon_model::radar::Played;
use platoon_model::{AttackValue, Model, Param, ParamId};
use platoon_reach::engine::shape_table;
use platoon_reach::selfcheck::alarmed_under_stealth;
use platoon_reach::threshold::{threshold, ThresholdOptions, ThresholdOutcome};
use platoon_reach::tuning::tolerance_threshold;
use platoon_reach::verify::{atom_trace, root_boxes, verify, DomainKind, Outcome, VerifyOptions};
use platoon_reach::worst::{ridden, worst, WorstOptions};
use platoon_reach::{AffineReach, Algorithm, IntervalReach, ReachError, RunOptions, Spec};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::sync::Arc;

/// A connection an attack may sit on: (from, to, magnitude scale of its
/// values), as the wiring makes it: with engines the accelerations sent are
/// the vehicles' commanded `u`; the topology says which vehicle each car's
/// `*_leader` inputs read (0 the leader, 1 the predecessor, 2 two ahead).
fn connections(n: usize, engine: bool, topology: usize) -> Vec<(String, String, f64)> {
    let c = |f: &str, t: &str, s: f64| (f.to_string(), t.to_string(), s);
    let name = |v: usize| {
        if v == 0 {
            "leader".to_string()
        } else {
            format!("car{v}")
        }
    };
    let acc = |v: usize| match (v, engine) {
        (0, false) => "leader.a".to_string(),
        (0, true) => "leader.u".to_string(),
        (v, false) => format!("cacc{v}.accdes"),
        (v, true) => format!("car{v}.u"),
    };
    let lead = |i: usize| match topology {
        0 => 0,
        1 => i - 1,
        _ => i.saturating_sub(2),
    };
    let mut v = Vec::new();
    for i in 1..=n.min(4) {
        let (p, l) = (i - 1, lead(i));
        let to = |port: &str| format!("cacc{i}.{port}");
        v.push(c(&acc(p), &to("acc_prec"), 3.0));
        v.push(c(&format!("{}.x", name(p)), &to("x_prec"), 30.0));
        v.push(c(&format!("{}.v", name(p)), &to("v_prec"), 10.0));
        v.push(c(&acc(l), &to("acc_leader"), 3.0));
        v.push(c(&format!("{}.v", name(l)), &to("v_leader"), 10.0));
        // Rajamani's law does not read x_leader, Plexe's laws ignore more:
        // an attack there must change nothing.
        v.push(c(&format!("{}.x", name(l)), &to("x_leader"), 30.0));
        v.push(c(&format!("car{i}.x"), &to("x"), 10.0));
        v.push(c(&format!("car{i}.v"), &to("v_me"), 5.0));
        v.push(c(&format!("cacc{i}.accdes"), &format!("car{i}.accel"), 3.0));
    }
    v
}

/// Plexe's vehicles and a controller per car: the engine's tau, accel and
/// decel (some cars with their own), the topology, and per car a law kind
/// (0 Rajamani, 1 ACC, 2 Plexe's CACC, 3 PLOEG, 4 flatbed) with gains drawn
/// around Plexe's defaults.
#[derive(Debug, Clone)]
struct PlexeDraw {
    engine: (f64, f64, f64),
    /// When some cars fall back to ACC (a fraction of the horizon).
    fallback: Option<f64>,
    topology: usize,
    leader_own: Option<f64>,
    cars: Vec<(usize, f64, Option<f64>, bool)>,
    /// Per car, a gain given as a range: (which, relative half-width).
    ranged: Vec<Option<(usize, f64)>>,
}

fn plexe_draw() -> impl Strategy<Value = PlexeDraw> {
    (
        (0.05f64..1.0, 1.0f64..3.5, 1.5f64..9.0),
        (0usize..3, proptest::option::of(0.0f64..1.0)),
        proptest::option::of(0.05f64..1.0),
        proptest::collection::vec(
            (
                0usize..5,
                0.0f64..1.0,
                proptest::option::of(0.05f64..1.0),
                any::<bool>(),
            ),
            20,
        ),
        proptest::collection::vec(
            prop_oneof![
                3 => Just(None),
                1 => (0usize..5, prop_oneof![Just(0.0), Just(1e-9), Just(0.005), Just(0.02)])
                    .prop_map(Some),
            ],
            20,
        ),
    )
        .prop_map(
            |(engine, (topology, fallback), leader_own, cars, ranged)| PlexeDraw {
                engine,
                fallback,
                topology,
                leader_own,
                cars,
                ranged,
            },
        )
}

/// One car's `controller = { ... }` table; `g` in [0, 1] scales the gains;
/// with `fallback`, it switches to ACC at that time.
fn controller_table(
    kind: usize,
    g: f64,
    cruise: bool,
    ranged: Option<(usize, f64)>,
    fallback: Option<&str>,
) -> String {
    let table = law_table(kind, g, cruise, ranged);
    match fallback {
        None => table,
        Some(t) => table.replacen(
            " }",
            &format!(
                ", fallback = {{ {} = {t}, headway = {} }} }}",
                if g > 0.5 { "stale" } else { "at" },
                1.0 + g
            ),
            1,
        ),
    }
}

/// A car's law table; `ranged` = (which of its rangeable gains, relative
/// half-width) gives that gain as an interval around its value (width 0
/// included: a range whose ends meet).
fn law_table(kind: usize, g: f64, cruise: bool, ranged: Option<(usize, f64)>) -> String {
    let at = |lo: f64, hi: f64| lo + g * (hi - lo);
    let (name, fields, rangeable): (&str, Vec<(&str, f64)>, &[&str]) = match kind {
        0 => return "{ kind = \"rajamani\" }".to_string(),
        1 => (
            "acc",
            vec![("headway", at(0.8, 2.0)), ("lambda", at(0.1, 0.4))],
            &["headway", "lambda"],
        ),
        2 => (
            "cacc-plexe",
            vec![
                ("C1", at(0.2, 0.8)),
                ("xi", at(1.0, 1.5)),
                ("wn", at(0.1, 0.5)),
                ("spacing", at(3.0, 8.0)),
            ],
            &["C1", "wn", "spacing"],
        ),
        3 => (
            "ploeg",
            vec![
                ("headway", at(0.3, 1.0)),
                ("kp", at(0.1, 0.5)),
                ("kd", at(0.3, 1.0)),
            ],
            &["headway", "kp", "kd"],
        ),
        _ => (
            "flatbed",
            vec![
                ("ka", at(1.0, 3.0)),
                ("kv", at(0.3, 1.0)),
                ("kp", at(2.0, 12.0)),
                ("headway", at(1.0, 4.0)),
                ("d", at(3.0, 8.0)),
            ],
            &["ka", "kv", "kp", "headway", "d"],
        ),
    };
    let chosen = ranged.map(|(i, w)| (rangeable[i % rangeable.len()], w));
    let mut t = format!("{{ kind = \"{name}\"");
    for (n, x) in fields {
        match chosen {
            Some((c, w)) if c == n => {
                t += &format!(", {n} = [{}, {}]", x * (1.0 - w), x * (1.0 + w))
            }
            _ => t += &format!(", {n} = {x}"),
        }
    }
    if cruise && kind == 1 {
        t += ", cruise_speed = 22.0";
    }
    t + " }"
}

/// A time as a user types it: the shortest decimal of `k h` (18.9, never 18.900000000000002).
fn typed(k: usize, h: f64) -> String {
    let t = k as f64 * h;
    (0..=6)
        .map(|d| format!("{t:.d$}"))
        .find(|s| (s.parse::<f64>().unwrap() / h - k as f64).abs() < 1e-9)
        .unwrap_or_else(|| format!("{t}"))
}

#[derive(Debug, Clone)]
struct AttackDraw {
    conn: usize,
    kind: usize,
    listing: bool,
    start: f64,
    start_range: Option<usize>,
    period_steps: usize,
    window: f64,
    value: (f64, f64, u8),
    /// A ramp (the value is a rate), with a cap or none.
    ramp: Option<Option<f64>>,
    /// A jam (denial of service) instead of an offset.
    jam: bool,
    /// A delay (false) or a replay (true) of this many steps instead of an offset.
    lag: Option<(bool, usize)>,
    /// A `[[link]]` with this latency (steps) on the same connection, after the attacks.
    link: Option<usize>,
    /// A `[[link]]` beacon and loss on the same connection (with the latency
    /// above in the same table when both are drawn).
    net: Option<NetDraw>,
}

/// A link's beacon period (steps, 1 often), its phase (a point, at the
/// period's last step too, or a range of phases) and a loss, bounded or not.
#[derive(Debug, Clone)]
struct NetDraw {
    period: usize,
    /// The phase's low end and, for a range, its width (both cut to the period).
    phase: (usize, Option<usize>),
    /// Bounds (steps) of max_burst, max_lost, min_dwell; none: no loss.
    loss: Option<(Option<usize>, Option<usize>, Option<usize>)>,
}

fn net_draw() -> impl Strategy<Value = Option<NetDraw>> {
    prop_oneof![4 => Just(None), 1 => net_fields().prop_map(Some)]
}

/// A link's beacon period, phase (a point or a range) and losses.
fn net_fields() -> impl Strategy<Value = NetDraw> {
    let period = prop_oneof![2 => Just(1usize), 3 => 2usize..6, 1 => 6usize..12];
    let phase = (
        0usize..12,
        prop_oneof![2 => Just(None), 1 => (0usize..12).prop_map(Some)],
    );
    let bound = || prop_oneof![1 => Just(None), 1 => (0usize..8).prop_map(Some)];
    let loss = prop_oneof![1 => Just(None), 2 => (bound(), bound(), bound()).prop_map(Some)];
    (period, phase, loss).prop_map(|(period, (lo, w), loss)| {
        // Phases in [0, period): the last one half the time a point is drawn at it.
        let lo = if lo >= period { period - 1 } else { lo };
        let w = w.map(|w| w.min(period - 1 - lo));
        // A dwell longer than a burst fits no outage: the loader refuses it.
        let loss = loss.map(|(l, k, d)| match (l, d) {
            (Some(l), Some(d)) if l > 0 && d > l => (Some(l), k, Some(l)),
            _ => (l, k, d),
        });
        NetDraw {
            period,
            phase: (lo, w),
            loss,
        }
    })
}

/// Latencies of one step, a few, and longer than any drawn horizon.
fn link_draw() -> impl Strategy<Value = Option<usize>> {
    let steps = prop_oneof![3 => 1usize..6, 1 => 401usize..600];
    prop_oneof![5 => Just(None), 1 => steps.prop_map(Some)]
}

/// Lags of one step, of a few, and longer than any drawn horizon (400 steps).
fn lag_draw() -> impl Strategy<Value = Option<(bool, usize)>> {
    let steps = prop_oneof![2 => Just(1usize), 3 => 2usize..30, 1 => 401usize..2000];
    prop_oneof![4 => Just(None), 1 => (any::<bool>(), steps).prop_map(Some)]
}

fn attack_draw() -> impl Strategy<Value = AttackDraw> {
    (
        0usize..64,
        0usize..5,
        any::<bool>(),
        0.0f64..1.0,
        prop_oneof![3 => Just(None), 1 => (1usize..12).prop_map(Some)],
        1usize..20,
        0.0f64..1.0,
        (-1.0f64..1.0, 0.0f64..1.0, 0u8..4),
        (
            prop_oneof![3 => Just(None), 1 => proptest::option::of(0.1f64..2.0).prop_map(Some)],
            proptest::bool::weighted(0.25),
            lag_draw(),
            link_draw(),
            net_draw(),
        ),
    )
        .prop_map(
            |(
                conn,
                kind,
                listing,
                start,
                start_range,
                period_steps,
                window,
                value,
                (ramp, jam, lag, link, net),
            )| {
                AttackDraw {
                    ramp,
                    jam,
                    lag,
                    link,
                    net,
                    conn,
                    kind,
                    listing,
                    start,
                    start_range,
                    period_steps,
                    window,
                    value,
                }
            },
        )
}

#[derive(Debug, Clone)]
struct Case {
    text: String,
    property: String,
    followers: usize,
    /// Only the stealthy runs count (`verify --stealthy`), when the case has detectors.
    stealthy: bool,
    /// Uniform numbers in [0, 1] to pick sample points.
    picks: Vec<f64>,
}

fn scenario() -> impl Strategy<Value = Case> {
    with_detectors(scenario_of(
        prop_oneof![6 => 1usize..=4, 2 => 5usize..=8, 1 => 9usize..=16].boxed(),
        0..=4,
    ))
}

fn scenario_of(
    followers: BoxedStrategy<usize>,
    attacks: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = Case> {
    scenario_with(followers, attacks, attack_draw().boxed())
}

/// Attacks that are all the attacker's choices on a link: a delay whose lag
/// varies (chosen per step, or one unknown lag; ranges of width 0 to 4
/// steps, from one step to past the horizon), or a chosen jam, bounded or
/// not (bursts, totals and dwells of 0, 1 and more steps).
fn choice_draw() -> impl Strategy<Value = AttackDraw> {
    (attack_draw(), 0usize..4, 1usize..12).prop_map(|(mut a, pick, d)| {
        a.ramp = None;
        a.link = a.link.filter(|_| pick == 0);
        a.net = a.net.filter(|_| pick != 1);
        let d = if a.period_steps % 5 == 0 { 400 + d } else { d };
        if pick < 2 {
            a.lag = Some((false, a.lag.map_or(d, |l| l.1)));
            a.value.2 = 1 + (pick as u8 + a.period_steps as u8) % 2;
        } else {
            a.lag = None;
            a.jam = true;
            a.value.2 = 0;
            a.period_steps |= 1;
        }
        a
    })
}

fn choice_scenario() -> impl Strategy<Value = Case> {
    with_detectors(scenario_with(
        (1usize..=5).boxed(),
        1..=3,
        choice_draw().boxed(),
    ))
}

fn scenario_with(
    followers: BoxedStrategy<usize>,
    attacks: std::ops::RangeInclusive<usize>,
    draw: BoxedStrategy<AttackDraw>,
) -> impl Strategy<Value = Case> {
    (
        followers,
        prop_oneof![Just(0.1), Just(0.05), Just(0.2), Just(0.25), Just(0.5)],
        prop_oneof![5 => 20usize..=160, 1 => 300usize..=400],
        (any::<bool>(), any::<bool>(), any::<bool>()),
        (0.0f64..2.0, -0.2f64..0.2, 5.0f64..20.0),
        (0.2f64..0.8, 1.0f64..1.6, 0.1f64..0.6, 5.0f64..20.0),
        proptest::option::of((-9.0f64..-2.0, 1.0f64..5.0)),
        proptest::collection::vec((8.0f64..25.0, 0.0f64..20.0), 20),
        proptest::collection::vec(draw, attacks),
        (any::<u8>(), 0usize..BUILTINS.len()),
        proptest::collection::vec(0.0f64..1.0, 96),
        (
            prop_oneof![2 => Just(None), 1 => plexe_draw().prop_map(Some)],
            noise_draw(),
            network_draw(),
        ),
    )
        .prop_map(
            |(
                n,
                h,
                steps,
                modes,
                leader,
                gains,
                limits,
                cars,
                draws,
                (unc, prop),
                picks,
                (plexe, noise, network),
            )| {
                let (sync, zoh, f32) = modes;
                // Plexe's vehicles move as SUMO does (no zoh, no [limits]);
                // only Rajamani's law has the float32 controller.
                let engine = plexe.is_some();
                let mut t = format!(
                    "h = {h}\nT = {}\nmaster = \"{}\"\nintegrator = \"{}\"\nprecision = \"{}\"\n",
                    typed(steps, h),
                    if sync { "synchronous" } else { "jacobi" },
                    if zoh && !engine { "zoh" } else { "euler" },
                    if f32 && !engine { "f32-cacc" } else { "f64" }
                );
                let limits = if engine { None } else { limits };
                let fallback_at = plexe
                    .as_ref()
                    .and_then(|p| p.fallback)
                    .map(|f| typed(((f * steps as f64) as usize).min(steps), h));
                t += &leader_and_cars(
                    n,
                    leader,
                    gains,
                    limits,
                    &cars,
                    unc,
                    plexe.as_ref(),
                    fallback_at.as_deref(),
                    f32 && !engine,
                );
                let topology = plexe.as_ref().map_or(0, |p| p.topology);
                t += &attacks_text(n, h, steps, &draws, engine, topology);
                if let Some((gap, speed)) = noise {
                    t += &format!("\n[radar]\ngap_noise = {gap}\nspeed_noise = {speed}\n");
                }
                if let Some((latency, net)) = &network {
                    // A phase range is every generated link's: with more
                    // than one follower its roots (2^(6 n)) cost minutes.
                    let mut net = net.clone();
                    if let Some(d) = net.as_mut().filter(|_| n > 1) {
                        d.phase.1 = None;
                    }
                    t += &network_text(*latency, net.as_ref(), h);
                }
                Case {
                    text: t,
                    property: BUILTINS[prop].0.to_string(),
                    followers: n,
                    stealthy: false,
                    picks,
                }
            },
        )
}

/// `[network]`'s latency (steps) and its beacon, phase and loss (a link's).
type NetworkDraw = (Option<usize>, Option<NetDraw>);

/// A `[network]` table (every V2V message link not drawn its own
/// `[[link]]`): a latency (steps: one, a few, past the horizon) and the
/// fields of a drawn link: a beacon (at a phase, at its last step, or over
/// a range of two phases, which every generated link draws on its own:
/// kept for one follower only), losses (bounded or not); any of them, or
/// several.
fn network_draw() -> impl Strategy<Value = Option<NetworkDraw>> {
    let latency = prop_oneof![
        1 => Just(None),
        3 => (1usize..6).prop_map(Some),
        1 => (401usize..450).prop_map(Some),
    ];
    let net = prop_oneof![
        1 => Just(None),
        1 => net_fields().prop_map(|mut n| {
            n.phase.1 = n.phase.1.map(|w| w.min(1));
            Some(n)
        }),
    ];
    let network = (latency, net).prop_map(|(l, n)| match (l, n) {
        (None, None) => (Some(1), None),
        ln => ln,
    });
    prop_oneof![5 => Just(None), 1 => network.prop_map(Some)]
}

/// `[network]`'s text: its latency and its link fields.
fn network_text(latency: Option<usize>, net: Option<&NetDraw>, h: f64) -> String {
    let mut t = "\n[network]\n".to_string();
    if let Some(d) = latency {
        t += &format!("latency = {}\n", typed(d, h));
    }
    if let Some(n) = net {
        t += &net_text(n, h);
    }
    t
}

/// The radar's noise bounds (gap m, speed m/s), either possibly 0, or no
/// `[radar]` table (the exact radar).
fn noise_draw() -> impl Strategy<Value = Option<(f64, f64)>> {
    prop_oneof![
        2 => Just(None),
        1 => (
            prop_oneof![1 => Just(0.0), 3 => 0.001f64..1.5],
            prop_oneof![1 => Just(0.0), 3 => 0.001f64..0.6],
        )
            .prop_map(Some),
    ]
}

/// A detector: (kind, car pick, stream slot, tolerance, tolerance as a
/// range, fallback response, range bounds).
type DetectorDraw = (usize, f64, usize, f64, bool, bool, (f64, f64));

fn detector_draw() -> impl Strategy<Value = DetectorDraw> {
    (
        0usize..6,
        0.0f64..1.0,
        0usize..8,
        prop_oneof![Just(0.0), 0.0f64..0.5, 0.5f64..20.0],
        any::<bool>(),
        any::<bool>(),
        (-50.0f64..20.0, 0.0f64..400.0),
    )
}

/// Cases with 0 to 3 detectors (every kind, either response, tolerances
/// that are points or ranges, some at 0) and, half the time with detectors,
/// the stealthy version of the property.
fn with_detectors(cases: impl Strategy<Value = Case>) -> impl Strategy<Value = Case> {
    (
        cases,
        prop_oneof![2 => Just(vec![]), 3 => proptest::collection::vec(detector_draw(), 1..=3)],
        any::<bool>(),
    )
        .prop_map(|(mut case, draws, stealthy)| {
            for (d, draw) in draws.iter().enumerate() {
                case.text += &detector_text(d, case.followers, draw);
            }
            case.stealthy = stealthy && !draws.is_empty();
            case
        })
}

fn detector_text(
    d: usize,
    n: usize,
    &(kind, car, slot, tol, range, fallback, (lo, span)): &DetectorDraw,
) -> String {
    const KINDS: [&str; 6] = [
        "range",
        "rate",
        "kinematic",
        "radar-gap",
        "radar-speed",
        "sanity",
    ];
    let car = 1 + ((car * n as f64) as usize).min(n - 1);
    let on = match kind {
        0 | 1 => format!("cacc{car}.{}", platoon_model::CACC_INPUTS[slot]),
        _ => format!("car{car}"),
    };
    let tolerance = match (kind, range) {
        (0 | 5, _) => String::new(),
        (_, true) => format!("tolerance = [{}, {}]\n", tol / 2.0, tol),
        (_, false) => format!("tolerance = {tol}\n"),
    };
    let bounds = match kind {
        0 => format!("lo = {lo}\nhi = {}\n", lo + span),
        _ => String::new(),
    };
    let response = if fallback { "fallback" } else { "monitor" };
    format!(
        "\n[[detector]]\nname = \"d{d}\"\non = \"{on}\"\nkind = \"{}\"\n{tolerance}{bounds}response = \"{response}\"\n",
        KINDS[kind]
    )
}

/// The leader, gains, limits and cars; `unc` bits make several of them uncertain at once.
#[allow(clippy::too_many_arguments)]
fn leader_and_cars(
    n: usize,
    (amp, off, lv0): (f64, f64, f64),
    (c1, xi, wn, d): (f64, f64, f64, f64),
    limits: Option<(f64, f64)>,
    cars: &[(f64, f64)],
    unc: u8,
    plexe: Option<&PlexeDraw>,
    fallback_at: Option<&str>,
    f32_law: bool,
) -> String {
    let bit = |b: u8| unc & (1 << b) != 0 && unc % 3 == 0;
    let range = |on: bool, lo: f64, hi: f64| {
        if on {
            format!("[{lo}, {hi}]")
        } else {
            format!("{hi}")
        }
    };
    let mut t = format!(
        "[leader]\nx0 = 60.0\nv0 = {}\nprofile = {{ kind = \"sine\", amplitude = {}, frequency = 0.05, offset = {} }}\n",
        range(bit(0), lv0 - 1.0, lv0),
        range(bit(1), amp * 0.5, amp),
        range(bit(2), off - 0.1, off),
    );
    // Rajamani's C1, wn and d as ranges (in doubles: the float32 law refuses them).
    let gain = |b: u8, lo: f64, hi: f64| range(bit(b) && !f32_law, lo, hi);
    t += &format!(
        "[gains]\nC1 = {}\nxi = {xi}\nwn = {}\nd = {}\n",
        gain(5, c1 * 0.98, c1),
        gain(6, wn * 0.97, wn),
        gain(7, d - 0.5, d)
    );
    if let Some((lo, hi)) = limits {
        t += &format!("[limits]\naccel_min = {lo}\naccel_max = {hi}\n");
    }
    if let Some(p) = plexe {
        let (tau, accel, decel) = p.engine;
        t += &format!("[engine]\ntau = {tau}\naccel = {accel}\ndecel = {decel}\n");
        // A top-level key: before every table.
        t = format!(
            "topology = \"{}\"\n{t}",
            ["leader-predecessor", "predecessor", "two-predecessor"][p.topology]
        );
    }
    let mut x = 60.0;
    for (i, (gap, v0)) in cars.iter().take(n).enumerate() {
        x -= gap + 4.0;
        let xs = range(bit(3) && i == 0, x - 1.0, x);
        let vs = range(bit(4) && i + 1 == n, *v0, v0 + 0.5);
        t += &format!("[[car]]\nx0 = {xs}\nv0 = {vs}\n");
        if let Some(p) = plexe {
            let (kind, g, own_tau, cruise) = p.cars[i % p.cars.len()];
            let fb = fallback_at.filter(|_| i % 2 == 0);
            let ranged = p.ranged[i % p.ranged.len()];
            t += &format!(
                "controller = {}\n",
                controller_table(kind, g, cruise, ranged, fb)
            );
            if let Some(tau) = own_tau {
                t += &format!("engine = {{ tau = {tau} }}\na0 = {}\n", g - 0.5);
            }
        }
    }
    if let Some(tau) = plexe.and_then(|p| p.leader_own) {
        t = t.replacen(
            "[leader]\n",
            &format!("[leader]\nengine = {{ tau = {tau} }}\n"),
            1,
        );
    }
    t
}

/// The attacks; a port already attacked is attacked again through the last
/// attack unit that feeds it (a chain), as the loader's wiring requires.
fn attacks_text(
    n: usize,
    h: f64,
    steps: usize,
    draws: &[AttackDraw],
    engine: bool,
    topology: usize,
) -> String {
    let conns = connections(n, engine, topology);
    let mut fed_by: Vec<(String, String)> = Vec::new(); // (port, attack unit feeding it)
    let mut t = String::new();
    for (j, a) in draws.iter().enumerate() {
        let name = format!("attack{}", j + 1);
        let (from, to, scale) = &conns[a.conn % conns.len()];
        let from = match fed_by.iter().rev().find(|(p, _)| p == to) {
            Some((_, unit)) => format!("{unit}.output"),
            None => from.clone(),
        };
        fed_by.push((to.clone(), name.clone()));
        let kind = ["permanent", "periodic", "window", "permanent", "none"][a.kind];
        let s = ((a.start * steps as f64) as usize).min(steps);
        let start = match a.start_range {
            Some(w) if s + w <= steps => format!("[{}, {}]", typed(s, h), typed(s + w, h)),
            _ => typed(s, h),
        };
        let (v, width, form) = a.value;
        let (lo, hi) = (v * scale, v * scale + width * scale);
        let value = match form {
            0 => format!("{lo}"),
            1 | 2 => format!("[{lo}, {hi}]"),
            _ => format!("{{ each_step = [{lo}, {hi}] }}"),
        };
        t += &format!(
            "[[attack]]\nname = \"{name}\"\non = \"{from} -> {to}\"\nkind = \"{kind}\"\nsemantics = \"{}\"\nattack_time = {start}\nvalue = {value}\n",
            if a.listing { "paper-listing" } else { "authors-fmu" }
        );
        if kind == "periodic" {
            t += &format!("period = {}\n", typed(a.period_steps, h));
        }
        if let Some((replay, d)) = a.lag {
            // A delay or a replay delivers the link's own values: no value.
            // A delay's lag is sometimes a range [d, d + w] (w from 0: width
            // 0 too), chosen at every step or one unknown lag.
            let shape = if replay { "replay" } else { "delay" };
            let w = (width * 5.0) as usize;
            let lag = match (replay, form) {
                (false, 1) => format!(
                    "lag = [{}, {}]\nchosen = true\n",
                    typed(d, h),
                    typed(d + w, h)
                ),
                (false, 2) => format!("lag = [{}, {}]\n", typed(d, h), typed(d + w.min(3), h)),
                _ => format!("delay = {}\n", typed(d, h)),
            };
            t = t.replacen(
                &format!("value = {value}\n"),
                &format!("shape = \"{shape}\"\n{lag}"),
                1,
            );
        } else if let (Some(cap), 0..=2) = (a.ramp, form) {
            t += "shape = \"ramp\"\n";
            if let Some(c) = cap {
                t += &format!("cap = {}\n", c * scale);
            }
        } else if a.jam && form == 0 {
            // A jam holds the last delivered value: it has no value; half the
            // time the attacker chooses its steps.
            // A chosen jam is sometimes bounded (bursts of 0 to 6 steps,
            // 0 to 27 jammed steps in all, dwells of 0 to 3 steps).
            let chosen = if a.period_steps % 2 == 1 {
                let mut c = "chosen = true\n".to_string();
                if width < 0.7 {
                    c += &format!("max_burst = {}\n", typed((width * 10.0) as usize, h));
                }
                if v > 0.3 {
                    c += &format!("max_jammed = {}\n", typed(((v - 0.3) * 40.0) as usize, h));
                }
                if v < -0.4 {
                    c += &format!("min_dwell = {}\n", typed(((-v - 0.4) * 8.0) as usize, h));
                }
                c
            } else {
                String::new()
            };
            t = t.replacen(
                &format!("value = {value}\n"),
                &format!("shape = \"jam\"\n{chosen}"),
                1,
            );
        }
        if kind == "window" {
            let end =
                (s + a.start_range.unwrap_or(0) + (a.window * steps as f64) as usize).min(steps);
            t += &format!("end = {}\n", typed(end, h));
        }
    }
    // Links after every attack, on the connections as written (a link sits
    // after the attacks on its connection).
    for a in draws {
        if a.link.is_none() && a.net.is_none() {
            continue;
        }
        let (from, to, _) = &conns[a.conn % conns.len()];
        t += &format!("[[link]]\non = \"{from} -> {to}\"\n");
        if let Some(d) = a.link {
            t += &format!("latency = {}\n", typed(d, h));
        }
        if let Some(n) = &a.net {
            t += &net_text(n, h);
        }
    }
    t
}

/// A link's `beacon`, `phase` and `loss` fields.
fn net_text(n: &NetDraw, h: f64) -> String {
    let mut t = String::new();
    if n.period > 1 || n.phase.1.is_some() || n.loss.is_none() {
        t += &format!("beacon = {}\n", typed(n.period, h));
        t += &match n.phase {
            (lo, Some(w)) => format!("phase = [{}, {}]\n", typed(lo, h), typed(lo + w, h)),
            (0, None) => String::new(),
            (lo, None) => format!("phase = {}\n", typed(lo, h)),
        };
    }
    if let Some((l, k, d)) = n.loss {
        let b: Vec<String> = [("max_burst", l), ("max_lost", k), ("min_dwell", d)]
            .into_iter()
            .filter_map(|(key, v)| v.map(|v| format!("{key} = {}", typed(v, h))))
            .collect();
        t += &format!("loss = {{ {} }}\n", b.join(", "));
    }
    t
}

/// A question too large to enumerate is refused, which is no verdict to check.
/// The most roots (start schedules times unknown lags) a verdict check verifies.
const MAX_VERDICT_ROOTS: usize = 256;

fn too_many(e: &ReachError) -> bool {
    matches!(
        e,
        ReachError::TooManyStarts { .. } | ReachError::TooManyStartCombinations { .. }
    )
}

fn load(case: &Case) -> Result<(Model, Property), TestCaseError> {
    let mut m = platoon_model::load("case.toml", &case.text, &[]).map_err(|e| {
        // A jam of chosen steps on a car that falls back on stale data is
        // refused by design (the age would follow the choices).
        if e.message.contains("falls back on stale data") {
            TestCaseError::reject("a chosen jam under a stale-data fallback")
        } else {
            TestCaseError::fail(format!("{e}\n{}", case.text))
        }
    })?;
    let p = resolve_case(&case.property, &m)?;
    let p = match stealthy(&p, &m, &[]).filter(|_| case.stealthy) {
        Some(s) => s.map_err(|e| TestCaseError::fail(e.to_string()))?,
        None => p,
    };
    m.assume_stealthy = case.stealthy;
    Ok((m, p))
}

/// The case's property; a spacing property cannot read a car whose spacing
/// (a standstill distance or a time gap) is a range: the compiler refuses it
/// with the reason, and such a case checks no-collision instead.
fn resolve_case(name: &str, m: &Model) -> Result<Property, TestCaseError> {
    let spacing_range = m
        .caccs
        .iter()
        .any(|c| c.ranges.iter().any(|r| r.0.sets_spacing()));
    match resolve(name, m) {
        Ok(p) => Ok(p),
        Err(e) if spacing_range && e.to_string().contains("is a range") => {
            resolve("no-collision", m).map_err(|e| TestCaseError::fail(e.to_string()))
        }
        Err(e) => Err(TestCaseError::fail(e.to_string())),
    }
}

/// A concrete model at picks inside the box: starts anywhere in their range
/// (any double, not only typed ones), values often at the bounds, each-step
/// values and the radar's noise random or bang-bang.
fn sample(m: &Model, picks: &mut impl Iterator<Item = f64>) -> Model {
    let mut c = m.clone();
    let bang = picks.next().unwrap_or(0.5) < 0.5;
    c.radar.played = m
        .noisy_channels()
        .into_iter()
        .map(|(i, ch)| {
            let b = m.radar.bound(ch);
            let values = (0..=m.steps)
                .map(|_| {
                    let u = picks.next().unwrap_or(0.5);
                    let u = if bang { (u > 0.5) as u8 as f64 } else { u };
                    (b * (2.0 * u - 1.0)).clamp(-b, b)
                })
                .collect();
            Played {
                car: i,
                channel: ch,
                values: Arc::new(values),
            }
        })
        .collect();
    for id in m.uncertain() {
        let p = m.param(id);
        let at = |u: f64| (p.lo() + u * (p.hi() - p.lo())).clamp(p.lo(), p.hi());
        match id {
            ParamId::AttackValue(j) if matches!(m.attacks[j].value, AttackValue::EachStep(..)) => {
                let seq: Vec<f64> = (0..=m.steps)
                    .map(|_| {
                        let u = picks.next().unwrap_or(0.5);
                        at(if bang { (u > 0.5) as u8 as f64 } else { u })
                    })
                    .collect();
                c.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
            }
            _ => {
                let u = picks.next().unwrap_or(0.5);
                let u = match u {
                    u if u < 0.15 => 0.0,
                    u if u > 0.85 => 1.0,
                    u => (u - 0.15) / 0.7,
                };
                c.set_param(id, Param::Point(at(u)));
            }
        }
    }
    // Only choices the attacker may make: lags on the grid, a bounded
    // jam's bounds kept (the schedules are known now).
    for a in &mut c.attacks {
        if let (AttackValue::Sequence(v), Some(s)) = (&a.value, &a.schedule) {
            let v = platoon_model::choice::admissible(a, v, s, m.h);
            a.value = AttackValue::Sequence(Arc::new(v));
        }
    }
    platoon_reach::verify::admissible_lags(&mut c);
    c
}

/// Whether root box `b` holds `point`: the same schedules, and each of its
/// parameters (an enumerated lag among them) covering the point's value.
fn holds(m: &Model, b: &platoon_reach::verify::SubBox, point: &Model) -> bool {
    let applied = b.apply(m);
    let beacons = |m: &Model| m.attacks.iter().map(|a| a.beacon).collect::<Vec<_>>();
    schedules(&applied) == schedules(point)
        && beacons(&applied) == beacons(point)
        && b.dims.iter().all(|d| {
            let v = point.param(d.id).lo();
            d.lo <= v && v <= d.hi
        })
}

fn schedules(m: &Model) -> Vec<Option<Arc<Schedule>>> {
    m.attacks.iter().map(|a| a.schedule.clone()).collect()
}

fn check_containment(case: &Case) -> Result<(), TestCaseError> {
    let (m, spec) = load(case)?;
    let boxes = match root_boxes(&m) {
        Ok(b) => b,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(e.to_string())),
    };
    let mut picks = case.picks.iter().copied().cycle();
    let stealthy_each_step = m.assume_stealthy
        && m.attacks
            .iter()
            .any(|a| matches!(a.value, AttackValue::EachStep(..)));
    for _ in 0..3 {
        let point = sample(&m, &mut picks);
        // Half the time under stealth, the sample ridden along the detectors'
        // bands: a run the enclosure must hold to the horizon, not only up
        // to a first alarm.
        let ride = stealthy_each_step && picks.next().unwrap_or(0.0) < 0.5;
        let point = match ride.then(|| ridden(&point, &m)).flatten() {
            Some(r) => r,
            None => point,
        };
        // The enumerated start choice whose schedules are the point's.
        let b = boxes.iter().find(|b| holds(&m, b, &point));
        let Some(b) = b else {
            return Err(TestCaseError::fail(format!(
                "the starts of {:?} give a schedule no enumerated choice has\n{}",
                point
                    .attacks
                    .iter()
                    .map(|a| a.attack_time)
                    .collect::<Vec<_>>(),
                case.text
            )));
        };
        let mb = b.apply(&m);
        let shapes = shape_table(&mb);
        let opts = RunOptions {
            record_outputs: true,
            capture: platoon_reach::Capture::None,
        };
        let tubes = [
            (
                "affine",
                AffineReach::default()
                    .flowpipe(&platoon_reach::Problem::new(&mb, &spec, &shapes), opts),
            ),
            (
                "interval",
                IntervalReach.flowpipe(&platoon_reach::Problem::new(&mb, &spec, &shapes), opts),
            ),
        ];
        let (trace, _) =
            platoon_sim::record(&point, false).map_err(|e| TestCaseError::fail(e.to_string()))?;
        // A bounded jam's bounds restrict the choices, not what they do:
        // the same run without them, bit for bit.
        if point.attacks.iter().any(|a| a.bounds.any()) {
            let mut free = point.clone();
            for j in 0..free.attacks.len() {
                free.attacks[j].bounds = Default::default();
                free.set_shape(j, free.attacks[j].shape);
            }
            let (other, _) = platoon_sim::record(&free, false)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let n = m.layout.outputs();
            for k in 0..=m.steps {
                let (a, b) = (&trace.row(k)[..=n], &other.row(k)[..=n]);
                let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                prop_assert!(same, "bounds changed the run at step {k}\n{}", case.text);
            }
        }
        // The ports' outputs (history slots are no column; they feed the attacks' outputs).
        let n_out = m.layout.outputs();
        for (name, fp) in &tubes {
            for k in 0..=m.steps {
                let row = trace.row(k);
                // Under stealth the enclosure covers a run up to its first alarm.
                if alarmed_under_stealth(&m, &row[1..]) {
                    break;
                }
                for o in 0..n_out {
                    let (lo, hi) = fp.output(k, o);
                    let v = row[1 + o];
                    prop_assert!(
                        lo <= v && v <= hi,
                        "{name}: {} = {v} outside [{lo}, {hi}] at step {k}\n{}",
                        m.output_name(o),
                        case.text
                    );
                }
                for a in 0..spec.atoms().len() {
                    let (lo, hi) = fp.atoms.get(k, a);
                    let v: f64 = Spec::atom_value(&spec, &m, a, &row[1..1 + n_out]);
                    prop_assert!(
                        lo <= v && v <= hi,
                        "{name}: atom {a} = {v} outside [{lo}, {hi}] at step {k}\n{}",
                        case.text
                    );
                }
            }
        }
    }
    Ok(())
}

/// Whether the simulation of `point` violates `spec`.
fn violates(point: &Model, spec: &Property) -> Result<Option<usize>, TestCaseError> {
    let (trace, _) =
        platoon_sim::record(point, false).map_err(|e| TestCaseError::fail(e.to_string()))?;
    Ok(spec.violated_at(&atom_trace(point, spec, &trace)))
}

/// Every value of a counterexample's point lies in the box.
fn inside_box(m: &Model, point: &[(String, f64)], text: &str) -> Result<(), TestCaseError> {
    for (name, v) in point {
        let id = m
            .uncertain()
            .into_iter()
            .find(|&id| &m.param_name(id) == name)
            .ok_or_else(|| TestCaseError::fail(format!("{name} is not a box parameter")))?;
        let p = m.param(id);
        prop_assert!(
            p.lo() <= *v && *v <= p.hi(),
            "{name} = {v} outside the box\n{text}"
        );
    }
    Ok(())
}

fn check_verdicts(case: &Case) -> Result<(), TestCaseError> {
    let (m, spec) = load(case)?;
    // Uncertain starts and unknown lags of several attacks multiply into
    // up to 100 000 roots, each an ordinary verification: such a case's
    // roots are checked by the containment test, its verdict by the smaller
    // cases of the same family (a single root's cost times thousands would
    // take the run hours).
    if root_boxes(&m).is_ok_and(|b| b.len() > MAX_VERDICT_ROOTS) {
        return Ok(());
    }
    for domain in [DomainKind::Affine, DomainKind::Interval] {
        let r = match verify(
            &m,
            &spec,
            &VerifyOptions::default().domain(domain).max_splits(4),
        ) {
            Ok(r) => r,
            Err(e) if too_many(&e) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
        };
        match r.outcome {
            Outcome::Proved => {
                let mut picks = case.picks.iter().copied().cycle();
                for _ in 0..6 {
                    let point = sample(&m, &mut picks);
                    let v = violates(&point, &spec)?;
                    prop_assert!(
                        v.is_none(),
                        "{}: PROVED but a point violates {} at step {v:?}\n{}",
                        domain.name(),
                        case.property,
                        case.text
                    );
                    // The same sample ridden along the detectors' bands: a
                    // stealthy run to the horizon, not only up to an alarm.
                    let stealthy_each_step = m.assume_stealthy
                        && m.attacks
                            .iter()
                            .any(|a| matches!(a.value, AttackValue::EachStep(..)));
                    if let Some(ridden) = ridden(&point, &m).filter(|_| stealthy_each_step) {
                        let v = violates(&ridden, &spec)?;
                        prop_assert!(
                            v.is_none(),
                            "{}: PROVED but a band-riding run violates {} at step {v:?}\n{}",
                            domain.name(),
                            case.property,
                            case.text
                        );
                    }
                }
            }
            Outcome::Refuted => {
                let cex = r
                    .counterexample
                    .as_ref()
                    .expect("a refutation carries its counterexample");
                prop_assert!(cex.model.uncertain().is_empty(), "the replay is one run");
                let v = violates(&cex.model, &spec)?;
                prop_assert_eq!(v, Some(cex.step), "REFUTED must replay\n{}", case.text);
                inside_box(&m, &cex.point, &case.text)?;
                // Its choices are ones the attacker may make (a bounded
                // jam's bounds kept, lags on the grid in their range).
                for a in &cex.model.attacks {
                    if let (AttackValue::Sequence(v), Some(s)) = (&a.value, &a.schedule) {
                        let ok = platoon_model::choice::check(a, v, s, m.h);
                        prop_assert!(ok.is_ok(), "{}: {ok:?}\n{}", a.name, case.text);
                    }
                }
                let starts = m
                    .attacks
                    .iter()
                    .filter(|a| a.attack_time.point().is_none())
                    .count();
                let named = cex
                    .point
                    .iter()
                    .filter(|p| p.0.ends_with(".attack_time") || p.0.ends_with(".phase"))
                    .count();
                prop_assert_eq!(named, starts, "a counterexample names the start it used");
                // It names the noise it used, within its bounds, and replays it.
                for (i, ch) in m.noisy_channels() {
                    let name = m.noise_name(i, ch);
                    let b = m.radar.bound(ch);
                    let played = cex.each_step.iter().find(|p| p.0 == name);
                    prop_assert!(played.is_some(), "no {name} in the counterexample");
                    let p = cex
                        .model
                        .radar
                        .played
                        .iter()
                        .find(|p| (p.car, p.channel) == (i, ch));
                    prop_assert!(p.is_some(), "the replay plays no {name}");
                    prop_assert!(
                        p.unwrap().values.iter().all(|v| v.abs() <= b),
                        "{name} beyond its bound {b}\n{}",
                        case.text
                    );
                }
            }
            Outcome::Unknown => prop_assert!(r.reason.is_some(), "UNKNOWN without a reason"),
        }
    }
    Ok(())
}

fn check_threshold(case: &Case) -> Result<(), TestCaseError> {
    let (m, spec) = load(case)?;
    let Some(j) = m.attacks.iter().position(|a| {
        a.timing.kind != platoon_model::AttackKind::None
            && !a.shape.valueless()
            && !matches!(a.value, AttackValue::Sequence(_))
    }) else {
        return Ok(());
    };
    // A bounded search: a timed-out one is UNKNOWN with the bracket so far,
    // whose proved side and counterexample are checked all the same.
    let opts = ThresholdOptions::default()
        .eps(1e-2)
        .max(Some(20.0))
        .timeout(Some(CASE_BUDGET));
    let r = match threshold(&m, &spec, j, &opts) {
        Ok(r) => r,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
    };
    let mut picks = case.picks.iter().copied().cycle();
    let at_magnitude = |t: f64| -> Model {
        let mut c = m.clone();
        let v = match r.direction {
            platoon_reach::threshold::SearchDirection::Up => (0.0, t),
            platoon_reach::threshold::SearchDirection::Down => (-t, 0.0),
        };
        let p = if v.0 == v.1 {
            Param::Point(v.0)
        } else {
            Param::Range(v.0, v.1)
        };
        c.set_param(ParamId::AttackValue(j), p);
        c
    };
    if let Some(safe) = r.safe {
        let proved = at_magnitude(safe);
        for _ in 0..4 {
            let point = sample(&proved, &mut picks);
            let v = violates(&point, &spec)?;
            prop_assert!(
                v.is_none(),
                "{:?}: [0, {safe}] proved but a point violates at step {v:?}\n{}",
                r.outcome,
                case.text
            );
        }
    }
    if let Some(c) = &r.counterexample {
        prop_assert!(
            matches!(
                r.outcome,
                ThresholdOutcome::Certified
                    | ThresholdOutcome::Unknown
                    | ThresholdOutcome::ViolatedWithoutAttack
            ),
            "a counterexample with outcome {:?}",
            r.outcome
        );
        prop_assert_eq!(
            violates(&c.model, &spec)?,
            Some(c.step),
            "the unsafe side must replay\n{}",
            case.text
        );
    }
    Ok(())
}

/// Wall-clock budget of one threshold search in these tests (a rare case with
/// long histories and each-step symbols can take minutes otherwise).
const CASE_BUDGET: std::time::Duration = std::time::Duration::from_secs(10);

fn cases(default: u32) -> u32 {
    std::env::var("PLATOON_SOUNDNESS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn run(
    cases: u32,
    strategy: impl Strategy<Value = Case>,
    check: fn(&Case) -> Result<(), TestCaseError>,
) {
    let mut runner = TestRunner::new(Config {
        cases,
        ..Config::default()
    });
    runner.run(&strategy, |c| check(&c)).unwrap();
}

#[test]
fn simulations_lie_inside_the_enclosures() {
    run(cases(1500), scenario(), check_containment);
}

#[test]
fn verdicts_agree_with_simulation() {
    run(cases(1500), scenario(), check_verdicts);
}

/// The attacker's choices on links alone, several at once: delays of a lag
/// chosen per step or unknown, chosen jams with and without bounds.
#[test]
fn link_choices_lie_inside_and_agree_with_simulation() {
    run(cases(1500) / 3, choice_scenario(), check_containment);
    run(cases(1500) / 3, choice_scenario(), check_verdicts);
}

#[test]
fn thresholds_agree_with_simulation() {
    run(
        cases(1500) / 5,
        with_detectors(scenario_of((1usize..=4).boxed(), 1..=3)),
        check_threshold,
    );
}

/// A worst-case bracket (`platoon worst`): no sampled run of the box (a
/// silent one, when the question is stealthy) goes below its lower end, and
/// its witness replays, silent when it must be, to exactly its upper end.
fn check_worst(case: &Case) -> Result<(), TestCaseError> {
    let (mut m, _) = load(case)?;
    let p = resolve_case(&case.property, &m)?;
    let Some(inv) = p.invariant() else {
        return Ok(());
    };
    m.assume_stealthy = case.stealthy && !m.detectors.is_empty();
    let opts = WorstOptions::default()
        .eps(0.05)
        .max_splits(4)
        .timeout(Some(CASE_BUDGET));
    let r = match worst(&m, &p, &opts) {
        Ok(r) => r,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
    };
    prop_assert!(!r.lower.is_nan(), "a NaN lower bound\n{}", case.text);
    let lowest = |point: &Model| -> Result<Option<f64>, TestCaseError> {
        let (trace, _) =
            platoon_sim::record(point, false).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let n_out = point.layout.outputs();
        let alarmed =
            (0..trace.rows()).any(|k| alarmed_under_stealth(point, &trace.row(k)[1..1 + n_out]));
        if alarmed {
            return Ok(None);
        }
        let atoms = atom_trace(point, &p, &trace);
        let last = inv.last.min(atoms.steps() - 1);
        Ok((inv.first..=last)
            .flat_map(|k| inv.atoms.iter().map(move |&a| (a, k)))
            .map(|(a, k)| atoms.get(k, a).0)
            .reduce(f64::min))
    };
    let mut picks = case.picks.iter().copied().cycle();
    for _ in 0..6 {
        let point = sample(&m, &mut picks);
        if let Some(v) = lowest(&point)? {
            prop_assert!(
                v >= r.lower,
                "a run reaches {v}, below the certified lower end {}\n{}",
                r.lower,
                case.text
            );
        }
    }
    if let (Some(w), Some(u)) = (&r.witness, r.upper) {
        inside_box(&m, &w.point, &case.text)?;
        prop_assert!(
            r.lower <= u,
            "the bracket [{}, {u}] is empty\n{}",
            r.lower,
            case.text
        );
        let replayed = lowest(&w.model)?;
        prop_assert_eq!(
            replayed,
            Some(u),
            "the witness must replay (silent) to its value\n{}",
            case.text
        );
    }
    Ok(())
}

#[test]
fn worst_cases_agree_with_simulation() {
    run(
        cases(1500) / 10,
        with_detectors(scenario_of((1usize..=4).boxed(), 0..=3)),
        check_worst,
    );
}

/// A detector's certified tolerance (`threshold --tolerance`): sampled points
/// at tolerances in [0, safe] keep the property (stealthy or not, monitors
/// or fallbacks); the unsafe side replays.
fn check_tuning(case: &Case) -> Result<(), TestCaseError> {
    let (m, spec) = load(case)?;
    let Some(d) = m
        .detectors
        .iter()
        .position(|d| d.check.tolerance().is_some())
    else {
        return Ok(());
    };
    let opts = ThresholdOptions::default()
        .eps(0.05)
        .max(Some(10.0))
        .timeout(Some(CASE_BUDGET));
    let r = match tolerance_threshold(&m, &spec, d, &opts) {
        Ok(r) => r,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
    };
    let mut picks = case.picks.iter().copied().cycle();
    if let Some(safe) = r.safe {
        for _ in 0..4 {
            let mut point = sample(&m, &mut picks);
            let u = picks.next().unwrap_or(0.5);
            let t = if u < 0.3 { safe } else { safe * u };
            point.set_param(ParamId::Tolerance(d), Param::Point(t));
            let v = violates(&point, &spec)?;
            prop_assert!(
                v.is_none(),
                "tolerances [0, {safe}] proved but {t} violates at step {v:?}\n{}",
                case.text
            );
        }
    }
    if let Some(c) = &r.counterexample {
        prop_assert_eq!(
            violates(&c.model, &spec)?,
            Some(c.step),
            "the unsafe tolerance must replay\n{}",
            case.text
        );
    }
    Ok(())
}

#[test]
fn tolerances_agree_with_simulation() {
    run(
        cases(1500) / 10,
        with_detectors(scenario_of((1usize..=4).boxed(), 0..=3)),
        check_tuning,
    );
}

/// A jam's certified duration: the first refuted duration replays as a
/// violation, and sampled runs of the longest proved one do not violate.
fn check_jam_duration(case: &Case) -> Result<(), TestCaseError> {
    let (mut m, spec) = load(case)?;
    let Some(j) = m.attacks.iter().position(|a| {
        a.timing.kind != platoon_model::AttackKind::None
            && a.attack_time.point().is_some()
            && a.beacon.is_none()
    }) else {
        return Ok(());
    };
    // Whatever the case drew for it, this attack becomes a jam.
    m.set_shape(j, platoon_model::AttackShape::Jam);
    m.attacks[j].value = AttackValue::Const(Param::Point(0.0));
    let opts = ThresholdOptions::default()
        .max(Some(20.0 * m.h))
        .timeout(Some(CASE_BUDGET));
    let r = match platoon_reach::duration::jam_duration(&m, &spec, j, &opts) {
        Ok(r) => r,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
    };
    let steps = |t: f64| (t / m.h).round() as usize;
    if let (Some(u), ThresholdOutcome::Certified) = (r.unsafe_, r.outcome) {
        let c = r
            .counterexample
            .as_ref()
            .expect("a refuted duration has a counterexample");
        prop_assert!(
            violates(&c.model, &spec)?.is_some(),
            "the refuted jam replays"
        );
        prop_assert!(platoon_reach::duration::jam_of(&m, j, steps(u)).is_some());
    }
    if let Some(s) = r.safe.filter(|&s| s > 0.0) {
        if let Some(jm) = platoon_reach::duration::jam_of(&m, j, steps(s)) {
            let mut picks = case.picks.iter().copied().cycle();
            for _ in 0..3 {
                let point = sample(&jm, &mut picks);
                prop_assert!(
                    violates(&point, &spec)?.is_none(),
                    "a sample of a proved jam duration violates\n{}",
                    case.text
                );
            }
        }
    }
    Ok(())
}

/// A delay's or a replay's certified lag: the first refuted lag replays as
/// a violation, and sampled runs of the longest proved one do not violate
/// (any start, a start range included: the lag is the same for every start).
fn check_lag_threshold(case: &Case) -> Result<(), TestCaseError> {
    use platoon_model::{AttackShape, Lag};
    let (mut m, spec) = load(case)?;
    let Some(j) = m
        .attacks
        .iter()
        .position(|a| a.timing.kind != platoon_model::AttackKind::None && a.beacon.is_none())
    else {
        return Ok(());
    };
    // Whatever the case drew for it, this attack becomes a delay or a replay
    // (a link's beacon and loss unit stays what it is).
    let lag = Lag::fixed(1);
    let replay = case.picks[0] < 0.5;
    m.set_shape(
        j,
        if replay {
            AttackShape::Replay(lag)
        } else {
            AttackShape::Delay(lag)
        },
    );
    m.attacks[j].value = AttackValue::Const(Param::Point(0.0));
    let opts = ThresholdOptions::default()
        .max(Some(12.0 * m.h))
        .timeout(Some(CASE_BUDGET));
    let r = match platoon_reach::duration::counted_threshold(&m, &spec, j, &opts) {
        Ok(r) => r,
        Err(e) if too_many(&e) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", case.text))),
    };
    let steps = |t: f64| (t / m.h).round() as usize;
    if let Some(c) = r.counterexample.as_ref() {
        prop_assert!(
            violates(&c.model, &spec)?.is_some(),
            "the refuted lag replays\n{}",
            case.text
        );
    }
    if let Some(s) = r.safe.filter(|&s| s > 0.0) {
        let lm = platoon_reach::duration::lag_of(&m, j, steps(s)).expect("a lag");
        let mut picks = case.picks.iter().copied().cycle();
        for _ in 0..3 {
            let point = sample(&lm, &mut picks);
            prop_assert!(
                violates(&point, &spec)?.is_none(),
                "a sample of a proved lag of {s} s violates\n{}",
                case.text
            );
        }
    }
    Ok(())
}

#[test]
fn lag_thresholds_agree_with_simulation() {
    run(
        cases(1500) / 10,
        scenario_of((1usize..=4).boxed(), 1..=3),
        check_lag_threshold,
    );
}

#[test]
fn jam_durations_agree_with_simulation() {
    run(
        cases(1500) / 5,
        with_detectors(scenario_of((1usize..=4).boxed(), 1..=3)),
        check_jam_duration,
    );
}

/// Large platoons take another rounding scheme (fewer symbol generations).
#[test]
fn large_platoons_lie_inside_the_enclosures() {
    run(
        cases(1500) / 20,
        scenario_of((17usize..=20).boxed(), 0..=4),
        check_containment,
    );
}

/// Three or four attacks at once, the family of the bug where rounding symbols
/// overwrote an attack value's symbol (PROVED while the simulator collided).
#[test]
fn many_attacks_lie_inside_the_enclosures() {
    run(
        cases(1500) / 5,
        with_detectors(scenario_of((1usize..=6).boxed(), 3..=4)),
        |c| check_containment(c).and_then(|_| check_verdicts(c)),
    );
}

/// The containment check sees the radar's noise: a bang-bang noisy run of
/// Plexe's ACC lies inside the noisy enclosure, and outside the exact
/// radar's (so a reach that dropped the noise would fail the proptests).
#[test]
fn noisy_runs_leave_the_exact_radars_enclosure_but_not_their_own() {
    let text = include_str!("../../specs/plexe/acc.toml");
    let sets = [
        ("T".to_string(), "10".to_string()),
        ("radar.gap_noise".to_string(), "0.3".to_string()),
        ("radar.speed_noise".to_string(), "0.1".to_string()),
    ];
    let m = platoon_model::load("acc.toml", text, &sets).unwrap();
    let spec = resolve("no-collision", &m).unwrap();
    assert_eq!(m.noisy_channels().len(), 6);
    let mut picks = [0.9, 0.1, 0.7, 0.2, 0.95, 0.3].iter().copied().cycle();
    let point = sample(&m, &mut picks);
    let (trace, _) = platoon_sim::record(&point, false).unwrap();
    let opts = RunOptions {
        record_outputs: true,
        capture: platoon_reach::Capture::None,
    };
    let outside = |boxed: &Model| {
        let shapes = shape_table(boxed);
        let fp = AffineReach::default()
            .flowpipe(&platoon_reach::Problem::new(boxed, &spec, &shapes), opts);
        (0..=m.steps)
            .flat_map(|k| (0..m.layout.outputs()).map(move |o| (k, o)))
            .filter(|&(k, o)| {
                let (lo, hi) = fp.output(k, o);
                let v = trace.row(k)[1 + o];
                !(lo <= v && v <= hi)
            })
            .count()
    };
    assert_eq!(outside(&m), 0, "a noisy run outside its enclosure");
    let mut exact = m.clone();
    exact.radar = Default::default();
    assert!(outside(&exact) > 0, "the noise changed nothing");
}
