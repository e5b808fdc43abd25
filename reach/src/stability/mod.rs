//! Certified string stability of a scenario's linear controllers: whether
//! |Gamma| <= 1 at every frequency, the H-infinity norm of Gamma bracketed to
//! 1e-6, and for time-gap laws the smallest string-stable time gap to 1e-3 s,
//! each decision exact (rational arithmetic and Sturm sequences on the
//! frequency polynomial |N|² - gamma² |D|², never a frequency grid).
//!
//! Gamma comes from the model's own code ([`extract`]: the Jacobians of
//! `control::law_output` and `vehicle::plexe_move` at the platoon's
//! equilibrium) through [`transfer::gamma`].

pub mod extract;
pub mod int;
pub mod jacobian;
pub mod poly;
pub mod transfer;

use extract::{headway, linearise, with_headway, Linearised, OperatingPoint};
use num_traits::{One, Signed, Zero};

use int::IPoly;
use num_bigint::BigInt;
use platoon_model::{ControllerKind, Law, Model, OutPort};
use poly::{f, nonpositive_on, positive_point, q, ratio, root_bound, Poly, Q};
use serde::Serialize;
use thiserror::Error;

/// Discrete time (the scenario's step, SUMO's update) or continuous time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeModel {
    Discrete,
    Continuous,
}

impl TimeModel {
    pub fn name(self) -> &'static str {
        match self {
            TimeModel::Discrete => "discrete",
            TimeModel::Continuous => "continuous",
        }
    }
}

/// Why a scenario's string stability cannot be decided.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StabilityError {
    #[error("string stability needs two followers or more (a follower behind a follower); the scenario has {0}")]
    TooFewFollowers(usize),
    #[error("car{car}'s {gain} is a range [{lo}, {hi}]: the certified norm is of one law; give the gain a number (and compare values with --set)")]
    GainRange {
        car: usize,
        gain: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("car{car} and car{prec} differ ({what}): Gamma between consecutive cars assumes a homogeneous platoon")]
    Heterogeneous {
        car: usize,
        prec: usize,
        what: &'static str,
    },
    #[error("car{car}'s {what} has no Jacobian at the operating point: {why} there")]
    NotLinear {
        car: usize,
        what: &'static str,
        why: &'static str,
    },
    #[error("the operating point is at standstill ({speed} m/s): SUMO's update clamps the speed at 0 there (max(0, v + a TS)), which has no Jacobian")]
    Standstill { speed: f64 },
    #[error("car{car}'s law commands {command} m/s² at its equilibrium spacing at {speed} m/s: not an equilibrium")]
    NotEquilibrium {
        car: usize,
        speed: f64,
        command: f64,
    },
    #[error("car{car}'s input {input} reads {from}: only its own, its predecessor's and the leader's quantities are covered")]
    Topology {
        car: usize,
        input: &'static str,
        from: String,
    },
    #[error("car{car}'s engine has no lag (tau = 0): its command is its acceleration, and the law integrates it")]
    NoLag { car: usize },
    #[error("car{car}'s law depends on its step other than as u + step * rate: it has no continuous-time form")]
    NoContinuousForm { car: usize },
}

/// What Gamma is the transfer of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transfer {
    /// a_i / a_{i-1} (Ploeg et al. 2011), for laws that read only the car
    /// ahead; for a homogeneous platoon also the spacing-error transfer.
    Acceleration,
    /// e_i / e_{i-1} between consecutive followers (Rajamani 2012, sec. 7.8):
    /// the leader's terms cancel in the difference.
    SpacingError,
}

/// A closed bracket `[lo, hi]` of a certified value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bracket {
    pub lo: f64,
    pub hi: f64,
}

/// The verdict on |Gamma| <= 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "kebab-case")]
pub enum Verdict {
    /// |Gamma| <= 1 at every frequency (and the car's loop is stable).
    StringStable,
    /// |Gamma| > 1 at `omega` (rad/s): `gain` there (exact, then rounded).
    NotStringStable { omega: f64, gain: f64 },
    /// The car's own loop has a pole outside the stability region: Gamma's
    /// H-infinity norm is infinite.
    Unstable,
}

/// The smallest string-stable time gap.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum MinTimeGap {
    /// Not string stable at `lo` (or `lo` = 0), string stable at `hi` (s).
    Bracket { lo: f64, hi: f64 },
    /// String stable at every time gap tried, down to `hi` (s).
    Every { hi: f64 },
    /// Not string stable at any time gap up to `tried` (s), the largest
    /// tried (64 s, or the last before the law stops being linear).
    None { tried: f64 },
}

/// Which law of the cars a report is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The cars' own law.
    Law,
    /// Their degraded mode (every car on its fallback ACC).
    Fallback,
}

/// One controller's certified string stability in one time model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The follower analysed (1-based), behind car `car - 1`.
    pub car: usize,
    pub controller: ControllerKind,
    pub mode: Mode,
    pub time: TimeModel,
    /// The step (s) in discrete time.
    pub h: Option<f64>,
    pub transfer: Transfer,
    /// The vehicle model the law was closed with, in words.
    pub vehicle: String,
    pub point: OperatingPoint,
    #[serde(flatten)]
    pub verdict: Verdict,
    /// sup |Gamma| (None when unstable).
    pub norm: Option<Bracket>,
    /// For time-gap laws.
    pub min_time_gap: Option<MinTimeGap>,
    /// The law's time gap (s), for time-gap laws.
    pub time_gap: Option<f64>,
    /// Gamma's reduced coefficients, from the constant term up, in z or s
    /// (rounded to doubles, for other tools; decisions use the exact ones).
    pub num: Vec<f64>,
    pub den: Vec<f64>,
}

/// Width of the H-infinity norm's bracket.
pub const NORM_TOL: f64 = 1e-6;
/// Width of the minimum time gap's bracket (s).
pub const GAP_TOL: f64 = 1e-3;
/// Largest time gap tried (s).
const GAP_MAX: f64 = 64.0;

/// The transfer Gamma = N / D of one linearisation, exact, with the
/// frequency domain it is checked on.
pub struct Gamma {
    pub time: TimeModel,
    pub h: f64,
    /// The car's closed-loop characteristic polynomial D.
    pub closed_loop: Poly,
    /// N (not reduced: D's roots, hence N / D's common factors, are inside
    /// the stability region whenever |Gamma| is asked about).
    pub num: Poly,
    /// |N|² and |D|² in the frequency variable, on integers.
    mag_num: IPoly,
    mag_den: IPoly,
}

impl Gamma {
    pub fn new(l: &Linearised, time: TimeModel, h: f64) -> Self {
        Gamma::of(&vehicle_transfer(&l.vehicle), &l.own, &l.prec, time, h)
    }

    /// From the vehicle's transfer (d, n_q, integer: [`vehicle_transfer`])
    /// and the law's gains, scaled by one positive integer (N and D alike,
    /// so Gamma is unchanged) to integers: no rational gcd on this path.
    pub fn of(
        vehicle: &(Poly, [Poly; 4]),
        own: &[Q; 4],
        prec: &[Q; 4],
        time: TimeModel,
        h: f64,
    ) -> Self {
        let c = int::common_scale(own.iter().chain(prec));
        let ints = |k: &[Q; 4]| k.clone().map(|x| (x * &c).to_integer());
        let (own, prec) = (ints(own), ints(prec));
        let d = int::to_int(&vehicle.0);
        let n: Vec<IPoly> = vehicle.1.iter().map(int::to_int).collect();
        let weigh = |k: &[BigInt; 4]| {
            n.iter()
                .zip(k)
                .fold(Vec::new(), |s, (p, g)| int::add(&s, &int::scale(p, g)))
        };
        let num = weigh(&prec);
        let den = int::add(
            &int::scale(&d, &c.to_integer()),
            &int::scale(&weigh(&own), &BigInt::from(-1)),
        );
        let mag = match time {
            TimeModel::Discrete => transfer::magnitude_on_circle_int,
            TimeModel::Continuous => transfer::magnitude_on_axis_int,
        };
        Gamma {
            time,
            h,
            mag_num: mag(&num),
            mag_den: mag(&den),
            closed_loop: int::to_poly(&den),
            num: int::to_poly(&num),
        }
    }

    /// Gamma with its common factors cancelled, the denominator monic.
    pub fn reduced(&self) -> (Poly, Poly) {
        transfer::reduced(&self.num, &self.closed_loop)
    }

    /// Whether the car's own loop is asymptotically stable (exact).
    pub fn internally_stable(&self) -> bool {
        match self.time {
            TimeModel::Discrete => int::schur_stable(&self.closed_loop),
            TimeModel::Continuous => poly::hurwitz_stable(&self.closed_loop),
        }
    }

    /// |N|² - g |D|² in the frequency variable (times g's denominator),
    /// and the interval it is checked on: x = cos(w h) in [-1, 1], or
    /// y = w² in [0, B] with B past every root (its sign beyond B is its sign at B).
    fn excess(&self, g: &Q) -> (IPoly, Q, Q) {
        let p = int::add(
            &int::scale(&self.mag_num, g.denom()),
            &int::scale(&self.mag_den, &-g.numer()),
        );
        match self.time {
            TimeModel::Discrete => (p, -Q::one(), Q::one()),
            TimeModel::Continuous => {
                let b = root_bound(&int::to_poly(&p));
                (p, Q::zero(), b)
            }
        }
    }

    /// Whether |Gamma| <= gamma at every frequency, decided exactly.
    pub fn bounded_by(&self, gamma: &Q) -> bool {
        let (p, a, b) = self.excess(&(gamma * gamma));
        int::nonpositive_on_int(&p, &a, &b)
            .unwrap_or_else(|| nonpositive_on(&int::to_poly(&p), &a, &b))
    }

    /// A frequency (rad/s) where |Gamma| > 1, with |Gamma| there.
    pub fn witness(&self) -> Option<(f64, f64)> {
        let (p, a, b) = self.excess(&Q::one());
        let x = positive_point(&int::to_poly(&p), &a, &b)?;
        let (mn, md) = (int::to_poly(&self.mag_num), int::to_poly(&self.mag_den));
        let gain = (mn.eval(&x) / md.eval(&x)).abs();
        let omega = match self.time {
            TimeModel::Discrete => f(&x).clamp(-1.0, 1.0).acos() / self.h,
            TimeModel::Continuous => f(&x).sqrt(),
        };
        Some((omega, f(&gain).sqrt()))
    }

    /// sup |Gamma| bracketed to `tol` by bisection on gamma (dyadic
    /// rationals), each side decided by [`Gamma::bounded_by`]; it starts
    /// from the exact |Gamma| at the ends of the frequency range (a DC gain
    /// of exactly 1 gives the bracket [1, 1]).
    pub fn norm(&self, tol: f64) -> Bracket {
        let mut lo = self.end_gain();
        if self.bounded_by(&lo) {
            return Bracket {
                lo: down(&lo),
                hi: up(&lo),
            };
        }
        let mut hi = if lo.is_zero() {
            Q::one()
        } else {
            &lo * ratio(2, 1)
        };
        while !self.bounded_by(&hi) {
            lo = hi.clone();
            hi = &hi * ratio(2, 1);
        }
        let tol = q(tol);
        while &hi - &lo > tol {
            let mid = (&lo + &hi) / ratio(2, 1);
            if self.bounded_by(&mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Bracket {
            lo: down(&lo),
            hi: up(&hi),
        }
    }

    /// A rational lower bound of |Gamma| at w = 0 and (discrete) w = pi / h:
    /// exact where |Gamma|² there is a rational square.
    fn end_gain(&self) -> Q {
        let ends = match self.time {
            TimeModel::Discrete => vec![Q::one(), -Q::one()],
            TimeModel::Continuous => vec![Q::zero()],
        };
        let (mn, md) = (int::to_poly(&self.mag_num), int::to_poly(&self.mag_den));
        ends.iter()
            .map(|x| sqrt_down(&(mn.eval(x) / md.eval(x))))
            .fold(Q::zero(), |a, b| a.max(b))
    }

    /// The verdict on |Gamma| <= 1.
    pub fn verdict(&self) -> Verdict {
        if !self.internally_stable() {
            return Verdict::Unstable;
        }
        match self.witness() {
            None => Verdict::StringStable,
            Some((omega, gain)) => Verdict::NotStringStable { omega, gain },
        }
    }
}

/// A rational `r <= sqrt(x)` (x >= 0): the exact root of a rational square,
/// else the double nearest it, lowered until its square is at most x.
fn sqrt_down(x: &Q) -> Q {
    let (n, d) = (x.numer().sqrt(), x.denom().sqrt());
    if &n * &n == *x.numer() && &d * &d == *x.denom() {
        return Q::new(n, d);
    }
    let mut r = f(x).sqrt();
    while q(r) * q(r) > *x {
        r = r.next_down();
    }
    q(r.max(0.0))
}

/// A vehicle's transfer (d, n_q), scaled by one positive integer so that
/// every coefficient is an integer.
pub fn vehicle_transfer(v: &transfer::Vehicle) -> (Poly, [Poly; 4]) {
    let (d, n) = v.transfer_int();
    let all = d.coeffs().iter().chain(n.iter().flat_map(|p| p.coeffs()));
    let c = int::common_scale(all);
    (d.scale(&c), n.map(|p| p.scale(&c)))
}

/// What the vehicle model of car `i` is, for reports.
fn vehicle_words(m: &Model, i: usize, time: TimeModel) -> String {
    let master = match m.master {
        platoon_model::Master::Jacobi => "Jacobi master: a command waits a step in its port",
        platoon_model::Master::Synchronous => "synchronous master",
    };
    match (m.cars[i].engine, time) {
        (Some(e), TimeModel::Discrete) => format!(
            "SUMO's CC update (vehicle::plexe_move): lag tau = {} s, command from the previous step's state",
            e.tau
        ),
        (Some(e), TimeModel::Continuous) => {
            format!("x' = v, v' = a, a' = (u - a) / tau, tau = {} s", e.tau)
        }
        (None, TimeModel::Discrete) => format!(
            "point masses (step::vehicle_step, {}), {master}",
            m.integrator.name()
        ),
        (None, TimeModel::Continuous) => "point masses: x' = v, v' = u".to_string(),
    }
}

/// The largest double <= x.
fn down(x: &Q) -> f64 {
    let v = f(x);
    if q(v) > *x {
        v.next_down()
    } else {
        v
    }
}

/// The smallest double >= x.
fn up(x: &Q) -> f64 {
    let v = f(x);
    if q(v) < *x {
        v.next_up()
    } else {
        v
    }
}

/// The followers analysed: the first car behind a follower; the others must
/// have the same law and engine (a homogeneous platoon) to share its Gamma.
fn analysed_car(m: &Model) -> Result<usize, StabilityError> {
    let n = m.cars.len();
    if n < 2 {
        return Err(StabilityError::TooFewFollowers(n));
    }
    for (i, c) in m.caccs.iter().enumerate() {
        if let Some(&(g, p)) = c.ranges.first() {
            return Err(StabilityError::GainRange {
                car: i + 1,
                gain: g.name(),
                lo: p.lo(),
                hi: p.hi(),
            });
        }
    }
    for i in 2..n {
        let (car, prec) = (i + 1, i);
        if m.caccs[i].law != m.caccs[1].law {
            return Err(StabilityError::Heterogeneous {
                car,
                prec,
                what: "laws",
            });
        }
        if m.cars[i].engine != m.cars[1].engine {
            return Err(StabilityError::Heterogeneous {
                car,
                prec,
                what: "engines",
            });
        }
    }
    if m.cars[0].engine != m.cars[1].engine {
        return Err(StabilityError::Heterogeneous {
            car: 2,
            prec: 1,
            what: "engines",
        });
    }
    for i in 0..n {
        check_actuation(m, i)?;
    }
    Ok(1)
}

/// Car `i`'s engine takes its own controller's output (through inactive
/// attack units), as Gamma assumes.
fn check_actuation(m: &Model, i: usize) -> Result<(), StabilityError> {
    let mut o = m.car_accel[i] as usize;
    while let Some(OutPort::Attack(j)) = m.layout.port(o) {
        o = m.attacks[j].input as usize;
    }
    match m.layout.port(o) {
        Some(OutPort::Accdes(c)) if c == i => Ok(()),
        _ => Err(StabilityError::Topology {
            car: i + 1,
            input: "accel",
            from: m.output_name(o),
        }),
    }
}

/// Gamma of car `i` with `law` in `time`.
pub fn gamma_of(
    m: &Model,
    i: usize,
    law: &Law,
    time: TimeModel,
) -> Result<(Gamma, Linearised), StabilityError> {
    let l = linearise(m, i, law, time)?;
    Ok((Gamma::new(&l, time, m.h), l))
}

/// The smallest string-stable time gap by bisection (each end decided
/// exactly; string stability is taken to be monotone in the time gap between
/// them, as the closed forms are). The vehicle's transfer is the same at
/// every time gap: only the law's Jacobian is redone.
fn min_time_gap(
    m: &Model,
    i: usize,
    law: &Law,
    time: TimeModel,
    vehicle: &(Poly, [Poly; 4]),
) -> Result<MinTimeGap, StabilityError> {
    let t0 = headway(law).expect("a time-gap law");
    let stable = |t: f64| -> Result<bool, StabilityError> {
        let (g, _) = extract::gains(m, i, &with_headway(law, t), time)?;
        let g = Gamma::of(vehicle, &g.own, &g.prec, time, m.h);
        Ok(g.internally_stable() && g.bounded_by(&Q::one()))
    };
    // Upwards until string stable; a time gap where the law stops being
    // linear (its spacing beyond the radar's range: the cruise control
    // acts) ends the search there.
    let mut hi = t0;
    let mut tried = t0;
    loop {
        match stable(hi) {
            Ok(true) => break,
            Ok(false) if hi < GAP_MAX => {}
            Ok(false) => return Ok(MinTimeGap::None { tried: hi }),
            Err(e) if hi == t0 => return Err(e),
            Err(_) => return Ok(MinTimeGap::None { tried }),
        }
        tried = hi;
        hi = (2.0 * hi).min(GAP_MAX);
    }
    let mut lo = 0.0;
    while hi - lo > GAP_TOL {
        let mid = 0.5 * (lo + hi);
        if stable(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(if lo == 0.0 {
        MinTimeGap::Every { hi }
    } else {
        MinTimeGap::Bracket { lo, hi }
    })
}

/// The certified string stability of the scenario's controller in `time`.
pub fn analyse(m: &Model, time: TimeModel) -> Result<Report, StabilityError> {
    let i = analysed_car(m)?;
    analyse_law(m, i, &m.caccs[i].law, Mode::Law, time)
}

/// The same for the degraded platoon, when the cars have a fallback ACC
/// (the same one on every car behind a follower).
pub fn analyse_fallback(m: &Model, time: TimeModel) -> Result<Option<Report>, StabilityError> {
    let i = analysed_car(m)?;
    let acc = |c: &platoon_model::Cacc| c.fallback.map(|f| f.acc);
    let Some(fallback) = acc(&m.caccs[i]) else {
        return Ok(None);
    };
    if m.caccs[i..].iter().any(|c| acc(c) != Some(fallback)) {
        return Err(StabilityError::Heterogeneous {
            car: i + 2,
            prec: i + 1,
            what: "fallbacks",
        });
    }
    analyse_law(m, i, &Law::Acc(fallback), Mode::Fallback, time).map(Some)
}

fn analyse_law(
    m: &Model,
    i: usize,
    law: &Law,
    mode: Mode,
    time: TimeModel,
) -> Result<Report, StabilityError> {
    let law = *law;
    let l = linearise(m, i, &law, time)?;
    let vehicle = vehicle_transfer(&l.vehicle);
    let g = Gamma::of(&vehicle, &l.own, &l.prec, time, m.h);
    let verdict = g.verdict();
    let norm = (verdict != Verdict::Unstable).then(|| g.norm(NORM_TOL));
    let min_time_gap = match headway(&law) {
        Some(_) => Some(min_time_gap(m, i, &law, time, &vehicle)?),
        None => None,
    };
    let (num, den) = g.reduced();
    let transfer = if l.leader.iter().all(Zero::is_zero) {
        Transfer::Acceleration
    } else {
        Transfer::SpacingError
    };
    let coeffs = |p: &Poly| p.coeffs().iter().map(f).collect();
    Ok(Report {
        car: i + 1,
        controller: law.kind(),
        mode,
        time,
        h: (time == TimeModel::Discrete).then_some(m.h),
        transfer,
        vehicle: vehicle_words(m, i, time),
        point: l.point,
        verdict,
        norm,
        min_time_gap,
        time_gap: headway(&law),
        num: coeffs(&num),
        den: coeffs(&den),
    })
}
