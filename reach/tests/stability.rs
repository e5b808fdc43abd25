//! Certified string stability (`platoon_reach::stability`) on the bundled
//! Plexe scenarios: the extraction against the simulator, the closed forms
//! (ACC: T_h >= 2 tau in continuous time, its exact discrete counterpart;
//! PLOEG: Gamma = 1 / (T_h s + 1)), and python-control's norms
//! (tests/data/control/reference.json, from tools/control/string_stability.py).

use platoon_model::Model;
use platoon_reach::stability::extract::{linearise, Linearised};
use platoon_reach::stability::poly::{f, Q};
use platoon_reach::stability::{analyse, MinTimeGap, Report, TimeModel, Verdict};
use serde_json::Value;

const BUNDLED: [(&str, &str); 4] = [
    ("acc", "acc"),
    ("cacc", "cacc-plexe"),
    ("ploeg", "ploeg"),
    ("flatbed", "flatbed"),
];
const TIMES: [TimeModel; 2] = [TimeModel::Discrete, TimeModel::Continuous];

fn plexe_with(name: &str, sets: &[(&str, &str)]) -> Model {
    let path = format!("{}/../specs/plexe/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    platoon_model::load(&path, &text, &sets).unwrap()
}

fn plexe(name: &str) -> Model {
    plexe_with(name, &[])
}

fn bracket(r: &Report) -> (f64, f64) {
    match r.min_time_gap.as_ref().unwrap() {
        MinTimeGap::Bracket { lo, hi } => (*lo, *hi),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_bundled_controllers_are_string_stable_with_norm_one() {
    for (spec, _) in BUNDLED {
        for t in TIMES {
            let r = analyse(&plexe(spec), t).unwrap();
            assert_eq!(r.verdict, Verdict::StringStable, "{spec} {t:?}");
            // |Gamma(0)| = 1 exactly and the peak is there: the bracket is [1, 1].
            let n = r.norm.unwrap();
            assert_eq!((n.lo, n.hi), (1.0, 1.0), "{spec} {t:?}");
            assert_eq!(r.car, 2);
        }
    }
}

/// ACC in continuous time: Gamma = (s + l) / (tau T s^3 + T s^2 + (1 + l T) s + l),
/// and |D|² - |N|² = w² (l² T² + T (T - 2 tau (1 + l T)) w² + tau² T² w⁴) >= 0
/// for every w iff T >= 2 tau (whatever l): the smallest time gap is 2 tau = 1 s.
#[test]
fn acc_continuous_time_gap_is_twice_the_lag() {
    let r = analyse(&plexe("acc"), TimeModel::Continuous).unwrap();
    let (lo, hi) = bracket(&r);
    assert!(lo < 1.0 && 1.0 <= hi && hi - lo <= 1e-3, "({lo}, {hi}]");
    // Gamma's coefficients are the closed form's (T = 1.5, l = 0.1, tau = 0.5).
    let (t, l, tau) = (1.5, 0.1, 0.5);
    let k = tau * t;
    assert_close(&r.num, &[l / k, 1.0 / k], 1e-12);
    assert_close(&r.den, &[l / k, (1.0 + l * t) / k, t / k, 1.0], 1e-12);
}

/// ACC as SUMO runs it (the command from the previous step's state, the lag
/// alpha = h / (tau + h), Euler speed then position): |N|² - |D|² =
/// (x - 1) R(1 - x) with R(u) = c0 + c1 u + c2 u², c0 = 2T h⁴ l² (T + h),
/// c1 = 4T h² B, c2 = 8T² tau (tau + h), B = T (1 - h l - 2 l tau) - (2 tau + h + h l tau).
/// String stable iff R >= 0 on [0, 2]: near the threshold iff
/// B >= -2 l sqrt(T (T + h) tau (tau + h)). With l = 0 that is T >= 2 tau + h;
/// as h -> 0 it is T >= 2 tau.
fn acc_discrete_threshold(h: f64, tau: f64, l: f64) -> f64 {
    let g = |t: f64| {
        t * (1.0 - h * l - 2.0 * l * tau) - (2.0 * tau + h + h * l * tau)
            + 2.0 * l * (t * (t + h) * tau * (tau + h)).sqrt()
    };
    let (mut lo, mut hi) = (2.0 * tau - 0.1, 2.0 * tau + 2.0 * h + 0.1);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if g(m) >= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    hi
}

#[test]
fn acc_discrete_time_gap_is_the_closed_form() {
    for h in ["0.1", "0.01"] {
        let m = plexe_with("acc", &[("h", h)]);
        let r = analyse(&m, TimeModel::Discrete).unwrap();
        let (lo, hi) = bracket(&r);
        let star = acc_discrete_threshold(m.h, 0.5, 0.1);
        assert!(
            lo < star && star <= hi && hi - lo <= 1e-3,
            "h {h}: T* {star} not in ({lo}, {hi}]"
        );
    }
    // Without a lag (tau = 0) R is linear in u: string stable iff R(2) >= 0,
    // T_h >= h (2 + h l) / (2 - h l); and in continuous time every T_h.
    let m = plexe_with("acc", &[("engine.tau", "0")]);
    let (lo, hi) = bracket(&analyse(&m, TimeModel::Discrete).unwrap());
    let star = 0.1 * (2.0 + 0.01) / (2.0 - 0.01);
    assert!(
        lo < star && star <= hi,
        "tau 0: T* {star} not in ({lo}, {hi}]"
    );
    let c = analyse(&m, TimeModel::Continuous).unwrap();
    assert!(
        matches!(c.min_time_gap, Some(MinTimeGap::Every { .. })),
        "{c:?}"
    );
    // Between 2 tau + h/2 and 2 tau + h at h = 0.1: 1.1001...
    let star = acc_discrete_threshold(0.1, 0.5, 0.1);
    assert!(1.1 < star && star < 1.101, "{star}");
}

/// The degraded platoon of `plexe/cacc-jam-fallback` (every car on its
/// fallback ACC: T_h 1.2 s, lambda 2), at the ACC's own equilibrium gap
/// (2 + 1.2 * 25 = 32 m), against the same closed form.
#[test]
fn the_fallback_acc_is_analysed_at_its_own_equilibrium() {
    use platoon_reach::stability::{analyse_fallback, Mode};
    assert_eq!(
        analyse_fallback(&plexe("acc"), TimeModel::Discrete).unwrap(),
        None
    );
    let m = plexe("cacc-jam-fallback");
    let r = analyse_fallback(&m, TimeModel::Discrete).unwrap().unwrap();
    assert_eq!(
        (r.mode, r.controller),
        (Mode::Fallback, platoon_model::ControllerKind::Acc)
    );
    assert!((r.point.gap - 32.0).abs() < 1e-9, "{:?}", r.point);
    let (lo, hi) = bracket(&r);
    let star = acc_discrete_threshold(0.1, 0.5, 2.0);
    assert!(lo < star && star <= hi, "T* {star} not in ({lo}, {hi}]");
    let c = analyse_fallback(&m, TimeModel::Continuous)
        .unwrap()
        .unwrap();
    let (lo, hi) = bracket(&c);
    assert!(lo < 1.0 && 1.0 <= hi, "({lo}, {hi}]");
    assert_eq!(analyse(&m, TimeModel::Discrete).unwrap().mode, Mode::Law);
}

#[test]
fn acc_below_its_time_gap_is_not_string_stable_with_a_witness() {
    for t in TIMES {
        let r = analyse(&plexe_with("acc", &[("controller.headway", "0.8")]), t).unwrap();
        let n = r.norm.unwrap();
        assert!(n.hi - n.lo <= 1e-6 && n.lo > 1.0, "{n:?}");
        match r.verdict {
            Verdict::NotStringStable { omega, gain } => {
                assert!(gain > 1.0 && gain <= n.hi, "{gain} {n:?}");
                assert!(omega > 0.0 && omega.is_finite());
            }
            v => panic!("{v:?}"),
        }
    }
}

/// Ploeg et al. 2011: with u_prec fed forward and no delay, Gamma = 1 / (T_h s + 1)
/// whatever kp, kd and tau: string stable at every positive time gap.
#[test]
fn ploeg_continuous_is_ploegs_closed_form() {
    let r = analyse(&plexe("ploeg"), TimeModel::Continuous).unwrap();
    assert_close(&r.num, &[2.0], 1e-12);
    assert_close(&r.den, &[2.0, 1.0], 1e-12);
    assert!(matches!(r.min_time_gap, Some(MinTimeGap::Every { hi }) if hi <= 1e-3));
    // In SUMO's discrete time u_prec arrives a step late: a positive
    // threshold, max over [-1, 1] of B / -A where |N|² - |D|² =
    // -20 T (x - 1) (T A(x) + B(x)) (tools/control/closed_forms.py, SymPy on
    // a model written there): 0.152067211570344...
    let d = analyse(&plexe("ploeg"), TimeModel::Discrete).unwrap();
    let (lo, hi) = bracket(&d);
    let star = 0.152_067_211_570_344_16;
    assert!(
        lo < star && star <= hi && hi - lo <= 1e-3,
        "T* {star} not in ({lo}, {hi}]"
    );
}

fn assert_close(got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{got:?} vs {want:?}"
        );
    }
}

fn reference() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/control/reference.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn case_model(case: &str) -> Model {
    match case {
        "acc-0.8" => plexe_with("acc", &[("controller.headway", "0.8")]),
        "cacc-plexe" => plexe("cacc"),
        "rajamani" => paper(&[("precision", "f64")]),
        other => plexe(other),
    }
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// python-control's `system_norm(p = inf)` (float, uncertified) on the same
/// systems lies in the certified bracket, to 1e-6.
#[test]
fn norms_agree_with_python_control() {
    let refs = reference();
    let systems = refs["systems"].as_array().unwrap();
    assert_eq!(systems.len(), 12);
    for s in systems {
        let case = s["case"].as_str().unwrap();
        let t = match s["time"].as_str().unwrap() {
            "discrete" => TimeModel::Discrete,
            _ => TimeModel::Continuous,
        };
        let r = analyse(&case_model(case), t).unwrap();
        // The same system python-control was given.
        assert_close(&r.num, &floats(&s["num"]), 1e-15);
        assert_close(&r.den, &floats(&s["den"]), 1e-15);
        let n = r.norm.unwrap();
        let py = s["hinf"].as_f64().unwrap();
        assert!(
            n.lo - 1e-6 <= py && py <= n.hi + 1e-6,
            "{case} {t:?}: {py} vs {n:?}"
        );
        if let Some(cf) = s.get("closed_form") {
            // The literature's Gamma is the extracted one.
            assert_close(&r.num, &floats(&cf["num"]), 1e-12);
            assert_close(&r.den, &floats(&cf["den"]), 1e-12);
        }
    }
    let gap = floats(&refs["acc_continuous_min_time_gap"]);
    let (lo, hi) = bracket(&analyse(&plexe("acc"), TimeModel::Continuous).unwrap());
    assert!(
        gap[0] - 1e-3 <= hi && lo <= gap[1] + 1e-3,
        "{gap:?} vs ({lo}, {hi}]"
    );
}

/// Car `i`'s state (x, v, a, u) at row `r` of a trace.
fn state(m: &Model, row: &[f64], car: usize) -> [f64; 4] {
    let l = m.layout;
    let o = |k: usize| row[1 + k];
    if car == 0 {
        return [o(0), o(1), o(2), o(l.leader_u())];
    }
    let i = car - 1;
    [o(l.car_x(i)), o(l.car_v(i)), o(l.car_a(i)), o(l.car_u(i))]
}

fn dot(k: &[Q; 4], y: [f64; 4]) -> f64 {
    k.iter().zip(y).map(|(c, x)| f(c) * x).sum()
}

/// One step of the linearisation: the law's command, then the vehicle.
fn predict(l: &Linearised, len: f64, own: [f64; 4], prec: [f64; 4], lead: [f64; 4]) -> Vec<f64> {
    // The law is affine; at the operating point (own x = 0) it commands 0.
    let p = &l.point;
    let spacing = prec[0] - own[0];
    let rel = |y: [f64; 4], x0: f64| [y[0] - x0, y[1] - p.speed, y[2], y[3]];
    let shift = own[0];
    let u = dot(&l.own, rel(own, shift))
        + dot(&l.prec, rel(prec, shift + spacing))
        + dot(&l.leader, rel(lead, lead[0]))
        + dot(&l.prec, [spacing - (p.gap + len), 0.0, 0.0, 0.0]);
    let v = &l.vehicle;
    (0..4)
        .map(|r| v.a[r].iter().zip(own).map(|(c, x)| f(c) * x).sum::<f64>() + f(&v.b[r]) * u)
        .collect()
}

/// The extracted discrete model (the Jacobians of `plexe_move` and the law)
/// reproduces every step of the f64 simulation of the scenario (its leader's
/// profile, every follower behind a follower, 120 s), which stays unsaturated:
/// an affine model is its own linearisation, so only rounding separates them.
/// Then its forced response over the whole run (the last car's linear model
/// alone, fed the simulated predecessor and leader) stays on the simulation.
#[test]
fn extraction_matches_the_simulated_response() {
    for (spec, _) in BUNDLED {
        let m = plexe(spec);
        let law = m.caccs[1].law;
        let l = linearise(&m, 1, &law, TimeModel::Discrete).unwrap();
        let (trace, _) = platoon_sim::record(&m, false).unwrap();
        let mut worst = 0.0f64;
        for r in 0..trace.rows() - 1 {
            let (row, next) = (trace.row(r), trace.row(r + 1));
            for car in 2..=m.cars.len() {
                let got = predict(
                    &l,
                    m.vehicle_length(car - 1),
                    state(&m, row, car),
                    state(&m, row, car - 1),
                    state(&m, row, 0),
                );
                let want = state(&m, next, car);
                for k in 0..4 {
                    let scale = if k == 0 { 1.0 + want[0].abs() } else { 1.0 };
                    worst = worst.max((got[k] - want[k]).abs() / scale);
                }
            }
        }
        assert!(worst < 1e-9, "{spec}: worst deviation {worst}");
        // The forced response: the last car run by the linear model alone
        // from its initial state, driven by its predecessor's and the
        // leader's simulated trajectories, stays on the simulated one.
        let last = m.cars.len();
        let mut own = state(&m, trace.row(0), last);
        let mut drift = 0.0f64;
        for r in 0..trace.rows() - 1 {
            let row = trace.row(r);
            let len = m.vehicle_length(last - 1);
            let next = predict(&l, len, own, state(&m, row, last - 1), state(&m, row, 0));
            own = [next[0], next[1], next[2], next[3]];
            let want = state(&m, trace.row(r + 1), last);
            drift = drift
                .max((own[0] - want[0]).abs())
                .max((own[1] - want[1]).abs());
        }
        assert!(
            drift < 1e-6,
            "{spec}: the forced response drifts by {drift}"
        );
        // The leader's terms: only the laws that read the leader have them.
        let reads_leader = l.leader.iter().any(|c| f(c) != 0.0);
        assert_eq!(reads_leader, matches!(spec, "cacc" | "flatbed"), "{spec}");
    }
}

fn paper(sets: &[(&str, &str)]) -> Model {
    let text = include_str!("../../specs/paper/nominal.toml");
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    platoon_model::load("paper", text, &sets).unwrap()
}

/// Rajamani's CACC on the authors' point-mass cars, in doubles: his closed
/// form e_i / e_{i-1} = (a1 s² - a3 s - a5) / (s² - (a3 + a4) s - a5)
/// (Rajamani 2012, sec. 7.8), string stable with norm 1; and in discrete time
/// under both masters.
#[test]
fn rajamani_in_doubles_is_rajamanis_closed_form() {
    let [a1, _, a3, a4, a5] = [0.5, 0.5, -0.3, -0.1, -0.04];
    let m = paper(&[("precision", "f64")]);
    let r = analyse(&m, TimeModel::Continuous).unwrap();
    assert_close(&r.num, &[-a5, -a3, a1], 1e-12);
    assert_close(&r.den, &[-a5, -(a3 + a4), 1.0], 1e-12);
    assert_eq!(r.verdict, Verdict::StringStable);
    for master in ["jacobi", "synchronous"] {
        let m = paper(&[("precision", "f64"), ("master", master)]);
        let r = analyse(&m, TimeModel::Discrete).unwrap();
        assert_eq!(r.verdict, Verdict::StringStable, "{master}");
        let n = r.norm.unwrap();
        assert_eq!((n.lo, n.hi), (1.0, 1.0));
    }
    // The authors' float32 law is not linear: refused with the reason.
    let e = analyse(&paper(&[]), TimeModel::Discrete).unwrap_err();
    assert!(e.to_string().contains("float32"), "{e}");
}

/// The point-mass extraction against the simulator: every step of the
/// paper's nominal run (in doubles) where the actuator limits do not bind,
/// under both masters (Jacobi: the command waits a step in its port).
#[test]
fn point_mass_extraction_matches_the_simulated_response() {
    for master in ["jacobi", "synchronous"] {
        let m = paper(&[("precision", "f64"), ("master", master)]);
        let l = linearise(&m, 1, &m.caccs[1].law, TimeModel::Discrete).unwrap();
        let (trace, _) = platoon_sim::record(&m, false).unwrap();
        let (lo, hi) = m.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let lay = m.layout;
        let jacobi = master == "jacobi";
        let mut checked = 0;
        for r in 0..trace.rows() - 1 {
            let (row, next) = (trace.row(r), trace.row(r + 1));
            let o = |row: &[f64], k: usize| row[1 + k];
            for i in 1..m.cars.len() {
                let u = o(if jacobi { next } else { row }, lay.accdes(i));
                if u <= lo || u >= hi {
                    continue;
                }
                // The law's output from row r (the predecessor's command as read).
                let (x, v) = (o(row, lay.car_x(i)), o(row, lay.car_v(i)));
                let (xp, vp) = (o(row, lay.car_x(i - 1)), o(row, lay.car_v(i - 1)));
                let up = o(row, lay.accdes(i - 1));
                let s = l.point.gap + m.vehicle_length(i);
                let sp = l.point.speed;
                let law = f(&l.own[1]) * (v - sp)
                    + f(&l.prec[0]) * (xp - x - s)
                    + f(&l.prec[1]) * (vp - sp)
                    + f(&l.prec[3]) * up
                    + f(&l.leader[1]) * (o(row, 1) - sp)
                    + f(&l.leader[2]) * o(row, 2);
                assert!(
                    (law - u).abs() < 1e-9,
                    "{master} row {r} car{}: {law} vs {u}",
                    i + 1
                );
                // The vehicle's next state.
                let w: Vec<f64> = if jacobi {
                    vec![x, v, o(row, lay.accdes(i))]
                } else {
                    vec![x, v]
                };
                let input = if jacobi { u } else { o(row, lay.accdes(i)) };
                for (k, want) in [o(next, lay.car_x(i)), o(next, lay.car_v(i))]
                    .iter()
                    .enumerate()
                {
                    let a = &l.vehicle.a[k];
                    let got: f64 = a.iter().zip(&w).map(|(c, y)| f(c) * y).sum::<f64>()
                        + f(&l.vehicle.b[k]) * input;
                    assert!(
                        (got - want).abs() < 1e-9 * (1.0 + want.abs()),
                        "{master} row {r}: {got} vs {want}"
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 1000, "{master}: {checked}");
    }
}

#[test]
fn scenarios_outside_the_analysis_are_refused_with_the_reason() {
    // At standstill SUMO's max(0, v + u TS) binds: no Jacobian there.
    let sets = [("leader.v0", "0"), ("followers.v0", "0")];
    let e = analyse(&plexe_with("acc", &sets), TimeModel::Discrete).unwrap_err();
    assert!(e.to_string().contains("no Jacobian"), "{e}");
    // A law whose cruise control is what acts at the equilibrium (its speed
    // below the platoon's): the clamp binds or it is no equilibrium.
    let e = analyse(
        &plexe_with("acc", &[("controller.cruise_speed", "20")]),
        TimeModel::Discrete,
    );
    assert!(e.is_err(), "{e:?}");
}
