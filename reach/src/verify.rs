//! Verdicts: PROVED from a rigorous enclosure, REFUTED only with a
//! counterexample the simulator replays and that really violates the property,
//! otherwise UNKNOWN with the reason. Refinement bisects the parameter box.

use crate::affine::Affine;
use crate::engine::{shape_table, Capture, RunOptions, Symbols};
use crate::error::{Enumerated, Enumerates, ReachError};
use crate::method::{AffineReach, Algorithm, Method, Problem};
use crate::spec::{Check, Spec, Truth, Tube};
use inari::Interval;
use platoon_model::choice::Chooses;
use platoon_model::property::AtomBounds;
use platoon_model::radar::Played;
use platoon_model::{AttackValue, Model, Param, ParamId};
use platoon_sim::Trace;
use serde::Serialize;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub use crate::method::DomainKind;

/// How hard to try.
#[derive(Clone, Debug)]
#[must_use]
pub struct VerifyOptions {
    /// The domain and its parameters.
    pub method: Method,
    /// Bisections of the parameter box allowed before giving up with UNKNOWN.
    pub max_splits: usize,
    pub timeout: Option<Duration>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            method: Method::default(),
            max_splits: 64,
            timeout: None,
        }
    }
}

impl VerifyOptions {
    /// The domain with its default parameters.
    pub fn domain(mut self, d: DomainKind) -> Self {
        self.method = Method::of(d);
        self
    }
    pub fn method(mut self, m: Method) -> Self {
        self.method = m;
        self
    }
    pub fn max_splits(mut self, n: usize) -> Self {
        self.max_splits = n;
        self
    }
    pub fn timeout(mut self, t: Option<Duration>) -> Self {
        self.timeout = t;
        self
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Outcome {
    Proved,
    Refuted,
    Unknown,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Proved => "PROVED",
            Outcome::Refuted => "REFUTED",
            Outcome::Unknown => "UNKNOWN",
        }
    }
}

/// Why the search ended (as egg's `StopReason`): each reason carries its data
/// and has one wording, its `Display`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StopReason {
    /// Every box proved, or a counterexample confirmed.
    Decided,
    /// The allowed bisections were all used.
    SplitBudget { splits: usize },
    /// The wall-clock budget expired.
    Timeout { seconds: f64 },
    /// Undecided boxes that cannot be split (no constant uncertain parameter left to bisect).
    NothingToSplit,
    /// The enclosure blew up: its critical bound reached `bound` (beyond [`DIVERGED_BOUND`]);
    /// bisection would not help.
    Diverged { bound: f64 },
}

impl StopReason {
    /// The reason's name in reports (`decided`, `split-budget`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::Decided => "decided",
            StopReason::SplitBudget { .. } => "split-budget",
            StopReason::Timeout { .. } => "timeout",
            StopReason::NothingToSplit => "nothing-to-split",
            StopReason::Diverged { .. } => "diverged",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Decided => f.write_str("every box was decided"),
            StopReason::SplitBudget { splits } => {
                write!(f, "{splits} bisections did not decide every box")
            }
            StopReason::Timeout { seconds } => {
                write!(f, "the timeout ({seconds} s) expired before every box was decided")
            }
            StopReason::NothingToSplit => f.write_str(
                "the enclosure reaches the violation but no simulated point violates it, and no constant parameter is left to bisect",
            ),
            StopReason::Diverged { bound } => write!(
                f,
                "the enclosure diverged (a bound of {bound:e}, beyond {DIVERGED_BOUND:e}), which bisecting a parameter does not repair"
            ),
        }
    }
}

/// One uncertain parameter of the box.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dim {
    pub id: ParamId,
    pub name: String,
    pub lo: f64,
    pub hi: f64,
}

/// A sub-box: the constant parameters' ranges and one choice of every uncertain attack start.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SubBox {
    pub dims: Vec<Dim>,
    /// (attack index, attack_time) for attacks whose start is uncertain.
    pub starts: Vec<(usize, f64)>,
}

impl SubBox {
    /// The model restricted to this box.
    pub fn apply(&self, m: &Model) -> Model {
        let mut m = m.clone();
        for d in &self.dims {
            m.set_param(
                d.id,
                if d.lo == d.hi {
                    Param::Point(d.lo)
                } else {
                    Param::Range(d.lo, d.hi)
                },
            );
        }
        for &(j, t) in &self.starts {
            m.set_param(ParamId::AttackTime(j), Param::Point(t));
        }
        m
    }

    pub(crate) fn split(&self, dim: usize) -> (SubBox, SubBox) {
        let d = &self.dims[dim];
        let mid = d.lo + (d.hi - d.lo) / 2.0;
        let mut a = self.clone();
        let mut b = self.clone();
        a.dims[dim].hi = mid;
        b.dims[dim].lo = mid;
        (a, b)
    }
}

/// An undecided box and how close it came.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Undecided {
    pub subbox: SubBox,
    /// Lower bound of the critical atom (negative: the enclosure reaches violation).
    pub margin: f64,
    pub atom: Option<usize>,
    pub time: Option<f64>,
}

/// A parameter point whose simulation violates the property.
#[derive(Clone, Debug, Serialize)]
pub struct Counterexample {
    pub point: Vec<(String, f64)>,
    /// Values an each-step attacker chose: (attack, [(time, value)] at its
    /// active steps), then the radar's noise: (`radar.car2.gap`, [(time,
    /// value)] at every evaluation of the car's controller).
    pub each_step: Vec<(String, Vec<(f64, f64)>)>,
    pub step: usize,
    pub time: f64,
    /// Violation time minus the earliest attack_time.
    pub after_attack: Option<f64>,
    /// (front, rear) vehicles of the violated atom (0 = leader).
    pub vehicles: Option<(usize, usize)>,
    pub atom: Option<usize>,
    /// The violated atom's value there (e.g. the gap).
    pub value: f64,
    /// The concrete scenario that was replayed.
    #[serde(skip)]
    pub model: Model,
    #[serde(skip)]
    pub trace: Trace,
}

impl Counterexample {
    /// "car2 hit car1" for a gap atom of `p` (the rear car ran into the front
    /// one), "car2 reached car1's position (headway <= 0)" for a headway atom,
    /// else the vehicles the atom compares.
    pub fn involved(&self, model: &Model, p: &platoon_model::property::Property) -> Option<String> {
        use platoon_sim::export::vehicle_name;
        let (front, rear) = self.vehicles?;
        let atom = p.atoms().get(self.atom?)?;
        let l = model.layout;
        let terms = atom.terms();
        let diff = terms.len() == 2
            && terms
                .iter()
                .any(|&(k, o)| k == 1.0 && o == l.vehicle_x(front))
            && terms
                .iter()
                .any(|&(k, o)| k == -1.0 && o == l.vehicle_x(rear));
        let consecutive = rear == front + 1;
        let gap = diff && consecutive && atom.constant() == -model.vehicle_length(front);
        let headway = diff && consecutive && atom.constant() == 0.0;
        Some(if gap {
            format!("{} hit {}", vehicle_name(rear), vehicle_name(front))
        } else if headway {
            format!(
                "{} reached {}'s position (headway <= 0)",
                vehicle_name(rear),
                vehicle_name(front)
            )
        } else {
            format!("{} and {}", vehicle_name(front), vehicle_name(rear))
        })
    }
}

/// Everything a verdict says about what was verified.
#[derive(Clone, Debug, Serialize)]
pub struct VerifyReport {
    /// What the verdict covers: the model, its semantics, the horizon, the box.
    #[serde(flatten)]
    pub covers: Coverage,
    pub outcome: Outcome,
    pub stop: StopReason,
    /// Why the outcome is not PROVED/REFUTED, in words.
    pub reason: Option<String>,
    /// Smallest certified lower bound of the property's atoms over the proved boxes.
    pub margin: Option<f64>,
    /// Where that margin is attained: (atom, time), when it is one atom's bound.
    pub margin_at: Option<(usize, f64)>,
    pub boxes_proved: usize,
    pub splits: usize,
    pub undecided: Vec<Undecided>,
    pub counterexample: Option<Counterexample>,
    pub elapsed_ms: f64,
}

/// An undecided box whose certified bound is below minus this (in the atom's
/// units, metres for gaps) has an enclosure blown far beyond the model's scale.
pub const WRAPPING_BOUND: f64 = 1e3;

/// Largest number of attack-start combinations enumerated.
pub const MAX_START_CHOICES: usize = 100_000;

/// The box of a model: its constant uncertain parameters, and one start for
/// every distinct schedule of each attack whose start is uncertain (see
/// [`Timing::start_representatives`](platoon_model::attack::Timing::start_representatives)).
pub fn root_boxes(m: &Model) -> Result<Vec<SubBox>, ReachError> {
    let mut dims = Vec::new();
    let mut start_sets: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut lag_sets: Vec<(Dim, Vec<f64>)> = Vec::new();
    for id in m.uncertain() {
        match id {
            ParamId::AttackTime(j) => start_sets.push((j, start_choices(m, j)?)),
            ParamId::AttackValue(j) if matches!(m.attacks[j].value, AttackValue::EachStep(..)) => {}
            // A fixed but unknown lag: each lag of its range, in turn (a
            // finite set; as a range, the chain of selections on it would
            // join every lag's message).
            ParamId::AttackValue(j) if lag_choices(m, j).is_some() => {
                let p = m.param(id);
                let dim = Dim {
                    id,
                    name: m.param_name(id),
                    lo: p.lo(),
                    hi: p.hi(),
                };
                lag_sets.push((dim, lag_choices(m, j).unwrap_or_default()));
            }
            id => {
                let p = m.param(id);
                dims.push(Dim {
                    id,
                    name: m.param_name(id),
                    lo: p.lo(),
                    hi: p.hi(),
                });
            }
        }
    }
    let total = start_sets
        .iter()
        .map(|(_, v)| v.len())
        .chain(lag_sets.iter().map(|(_, v)| v.len()))
        .try_fold(1usize, |n, len| n.checked_mul(len))
        .filter(|&n| n <= MAX_START_CHOICES);
    if total.is_none() {
        let starts = start_sets.iter().map(|(j, v)| {
            let a = &m.attacks[*j];
            Enumerated {
                name: m.param_name(ParamId::AttackTime(*j)),
                count: v.len(),
                of: match StartOf::of(a) {
                    StartOf::Phase => Enumerates::Phase,
                    StartOf::AttackTime => Enumerates::Start,
                },
                network: a.network,
            }
        });
        let lags = lag_sets.iter().map(|(d, v)| Enumerated {
            name: d.name.clone(),
            count: v.len(),
            of: Enumerates::Lag,
            network: false,
        });
        return Err(ReachError::TooManyStartCombinations {
            limit: MAX_START_CHOICES,
            factors: starts.chain(lags).collect(),
        });
    }
    let mut boxes = vec![SubBox {
        dims,
        starts: Vec::new(),
    }];
    for (j, times) in start_sets {
        boxes = boxes
            .into_iter()
            .flat_map(|b| {
                times.iter().map(move |&t| {
                    let mut b = b.clone();
                    b.starts.push((j, t));
                    b
                })
            })
            .collect();
    }
    for (dim, lags) in lag_sets {
        boxes = boxes
            .into_iter()
            .flat_map(|b| {
                let dim = dim.clone();
                lags.iter().map(move |&d| {
                    let mut b = b.clone();
                    b.dims.push(Dim {
                        lo: d,
                        hi: d,
                        ..dim.clone()
                    });
                    b
                })
            })
            .collect();
    }
    Ok(boxes)
}

/// The lags (s) of attack `j`'s fixed but unknown lag, one per step of its
/// range; None unless it is a delay with a range of lags that is no
/// per-step choice.
pub fn lag_choices(m: &Model, j: usize) -> Option<Vec<f64>> {
    let a = &m.attacks[j];
    let platoon_model::AttackShape::Delay(l) = a.shape else {
        return None;
    };
    let lo = l.shortest?;
    matches!(a.value, AttackValue::Const(_)).then(|| {
        (lo..=l.steps)
            .map(|d| platoon_model::choice::lag_seconds(d, m.h))
            .collect()
    })
}

/// The box the roots cover together: each parameter's range over all of
/// them (an enumerated lag is a point in each root).
fn whole_box(roots: &[SubBox]) -> Vec<Dim> {
    let mut dims = roots.first().map(|b| b.dims.clone()).unwrap_or_default();
    for b in roots.iter().skip(1) {
        for (d, e) in dims.iter_mut().zip(&b.dims) {
            d.lo = d.lo.min(e.lo);
            d.hi = d.hi.max(e.hi);
        }
    }
    dims
}

/// How many distinct starts of attack `j` the boxes enumerate.
fn distinct_starts(boxes: &[SubBox], j: usize) -> usize {
    let mut t: Vec<f64> = boxes
        .iter()
        .flat_map(|b| b.starts.iter().filter(|s| s.0 == j).map(|s| s.1))
        .collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    t.len()
}

/// One start of attack `j` per distinct schedule its `attack_time` range produces.
pub fn start_choices(m: &Model, j: usize) -> Result<Vec<f64>, ReachError> {
    let a = &m.attacks[j];
    // A link's beacon: every phase on the grid of its range.
    if let Some(phases) = a.phase_choices(m.h) {
        return Ok(phases);
    }
    let (lo, hi) = (a.attack_time.lo(), a.attack_time.hi());
    a.timing
        .start_representatives(lo, hi, m.steps, MAX_START_CHOICES)
        .ok_or_else(|| ReachError::TooManyStarts {
            attack: a.name.clone(),
            lo,
            hi,
            limit: MAX_START_CHOICES,
        })
}

/// Verifies `spec` on `model` for every parameter value in its ranges.
pub fn verify<S: Spec>(
    model: &Model,
    spec: &S,
    opts: &VerifyOptions,
) -> Result<VerifyReport, ReachError> {
    verify_with_progress(model, spec, opts, &mut |_, _| {})
}

/// As [`verify`], calling `progress(boxes done, boxes queued)` as it goes.
pub fn verify_with_progress<S: Spec>(
    model: &Model,
    spec: &S,
    opts: &VerifyOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VerifyReport, ReachError> {
    let t0 = Instant::now();
    let roots = root_boxes(model)?;
    let shapes = shape_table(model);
    let mut r = Refinement {
        problem: Problem::new(model, spec, &shapes),
        opts,
        // A counterexample names every parameter the user gave as a range, starts included.
        reported: reported_params(model),
        report: new_report(model, spec, opts, &roots),
        // Breadth first: a split budget refines the whole box evenly, not one corner.
        queue: roots.into_iter().collect(),
    };
    let mut done = 0;
    while let Some(b) = r.queue.pop_front() {
        progress(done, r.queue.len() + 1);
        if opts.timeout.is_some_and(|t| t0.elapsed() > t) {
            r.time_out(b);
            break;
        }
        done += 1;
        if r.decide(b, done)? {
            break;
        }
    }
    let mut report = r.finish();
    report.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(report)
}

/// What an analysis covers: the model, its semantics and horizon, the
/// property, the method, and the sets (the box, the each-step attackers, the
/// uncertain starts). Verify and worst-case reports both state it.
#[derive(Clone, Debug, Serialize)]
pub struct Coverage {
    pub scenario: String,
    pub source: String,
    pub semantics: String,
    pub horizon: f64,
    pub steps: usize,
    pub method: Method,
    pub property: String,
    pub formula: String,
    /// The whole box.
    pub parameters: Vec<Dim>,
    /// Attacks that choose afresh at every active step, and what.
    pub each_step: Vec<EachStep>,
    /// Radar channels with a fresh noise every step: (name, bound).
    pub radar_noise: Vec<(String, f64)>,
    /// Units whose start is uncertain: an attack's `attack_time`, a
    /// link beacon's `phase`.
    pub attack_times: Vec<StartRange>,
}

/// An uncertain start that a verdict covers start by start: unit
/// `attack`'s range [lo, hi], what it is (`of`), and the distinct
/// schedules (a beacon's phases) enumerated in it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartRange {
    pub attack: String,
    pub of: StartOf,
    pub lo: f64,
    pub hi: f64,
    pub schedules: usize,
}

/// What an uncertain start is, named by the key it is written with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartOf {
    /// An attack's `attack_time`: every start in it.
    AttackTime,
    /// A link beacon's `phase`: every phase on the grid in it.
    Phase,
}

impl StartOf {
    /// What unit `a`'s start is: a beacon's phase, or an attack's start.
    pub fn of(a: &platoon_model::AttackUnit) -> StartOf {
        match a.beacon {
            Some(_) => StartOf::Phase,
            None => StartOf::AttackTime,
        }
    }

    /// The key it is written with.
    pub fn key(self) -> &'static str {
        match self {
            StartOf::AttackTime => "attack_time",
            StartOf::Phase => "phase",
        }
    }
}

impl Coverage {
    pub fn new<S: Spec>(model: &Model, spec: &S, method: Method, roots: &[SubBox]) -> Coverage {
        Coverage {
            scenario: model.name.clone(),
            source: model.source.clone(),
            semantics: model.semantics_line(),
            horizon: model.horizon(),
            steps: model.steps,
            method,
            property: spec.name(),
            formula: spec.formula(),
            parameters: whole_box(roots),
            each_step: EachStep::of(model),
            radar_noise: model
                .noisy_channels()
                .into_iter()
                .map(|(i, c)| (model.noise_name(i, c), model.radar.bound(c)))
                .collect(),
            attack_times: model
                .attacks
                .iter()
                .enumerate()
                .filter(|(_, a)| a.attack_time.point().is_none())
                .map(|(j, a)| StartRange {
                    attack: a.name.clone(),
                    of: StartOf::of(a),
                    lo: a.attack_time.lo(),
                    hi: a.attack_time.hi(),
                    schedules: distinct_starts(roots, j),
                })
                .collect(),
        }
    }
}

/// An attacker that chooses afresh at every active step: its `chooses`
/// (a value, a lag in seconds, or to jam: a choice in [0, 1]) in [lo, hi].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EachStep {
    pub attack: String,
    pub chooses: Chooses,
    pub lo: f64,
    pub hi: f64,
}

impl EachStep {
    /// The model's each-step attackers.
    pub fn of(model: &Model) -> Vec<EachStep> {
        model
            .attacks
            .iter()
            .filter_map(|a| match (&a.value, Chooses::of(a)) {
                (&AttackValue::EachStep(lo, hi), Some(chooses)) => Some(EachStep {
                    attack: a.name.clone(),
                    chooses,
                    lo,
                    hi,
                }),
                _ => None,
            })
            .collect()
    }
}

/// What a verification says before any box is decided.
fn new_report<S: Spec>(
    model: &Model,
    spec: &S,
    opts: &VerifyOptions,
    roots: &[SubBox],
) -> VerifyReport {
    VerifyReport {
        covers: Coverage::new(model, spec, opts.method, roots),
        outcome: Outcome::Unknown,
        stop: StopReason::Decided,
        reason: None,
        margin: None,
        margin_at: None,
        boxes_proved: 0,
        splits: 0,
        undecided: Vec::new(),
        counterexample: None,
        elapsed_ms: 0.0,
    }
}

/// The state of one verification: the boxes left and what is established.
struct Refinement<'a, S> {
    problem: Problem<'a, S>,
    opts: &'a VerifyOptions,
    reported: Vec<ParamId>,
    report: VerifyReport,
    queue: std::collections::VecDeque<SubBox>,
}

impl<S: Spec> Refinement<'_, S> {
    /// The timeout expired: this box and every queued one are left undecided.
    fn time_out(&mut self, b: SubBox) {
        self.report.stop = StopReason::Timeout {
            seconds: self.opts.timeout.map_or(0.0, |t| t.as_secs_f64()),
        };
        let unanalysed = |subbox| Undecided {
            subbox,
            margin: f64::NEG_INFINITY,
            atom: None,
            time: None,
        };
        self.report.undecided.push(unanalysed(b));
        let rest: Vec<SubBox> = self.queue.drain(..).collect();
        self.report
            .undecided
            .extend(rest.into_iter().map(unanalysed));
    }

    /// Encloses box `b` (the `n`-th decided): proved, refuted (returns true:
    /// the search is over), or split or left undecided.
    fn decide(&mut self, b: SubBox, n: usize) -> Result<bool, ReachError> {
        let (model, spec) = (self.problem.model, self.problem.spec);
        let mb = b.apply(model);
        let fp = self.opts.method.flowpipe(
            &self.problem.on(&mb),
            RunOptions {
                record_outputs: false,
                capture: Capture::MinLower,
            },
        );
        let check = spec.check(&fp.atoms);
        if check.truth == Truth::True {
            crate::selfcheck::check_box(&mb, spec, &fp.atoms, n as u64)
                .map_err(ReachError::Escape)?;
            self.proved(&check, &fp.atoms);
            return Ok(false);
        }
        // Look for a counterexample around the most falsifying atom, with affine forms.
        let (cex, form) = search_counterexample(
            &mb,
            spec,
            self.problem.shapes,
            &check,
            self.opts,
            fp.captured,
            &self.reported,
        );
        if let Some(cex) = cex {
            self.report.outcome = Outcome::Refuted;
            self.report.counterexample = Some(cex);
            self.report.stop = StopReason::Decided;
            self.report.undecided.clear();
            return Ok(true);
        }
        self.refine(b, &mb, &check, &fp.atoms, form.as_ref());
        Ok(false)
    }

    fn proved(&mut self, check: &Check, atoms: &Tube) {
        let r = &mut self.report;
        r.boxes_proved += 1;
        if r.margin.is_none_or(|m| check.margin < m) {
            r.margin = Some(check.margin);
            r.margin_at =
                margin_location(atoms, check.margin).map(|(a, k)| (a, self.problem.model.time(k)));
        }
    }

    /// Bisects an undecided box, or keeps it undecided with why.
    fn refine(
        &mut self,
        b: SubBox,
        mb: &Model,
        check: &Check,
        atoms: &Tube,
        form: Option<&Affine>,
    ) {
        // An enclosure that has blown up (the interval domain's wrapping effect) is not
        // rescued by bisecting a parameter: stop splitting it. Unless the model has
        // detectors: a hull of both laws where a box straddles an alarm's firing
        // blows up too, and bisecting the box is what separates the runs that
        // fire from those that do not. Nor when a law's gain is a range: its
        // product with the state is charged with the range's width times the
        // state's, which compounds step by step, and bisecting the gain is
        // what shrinks it.
        let bound = undecided_bound(check, atoms);
        let gains = mb.caccs.iter().any(|c| !c.ranges.is_empty());
        let diverged =
            (bound.is_nan() || bound.abs() >= DIVERGED_BOUND) && mb.detectors.is_empty() && !gains;
        let dim = if diverged {
            None
        } else {
            choose_split(&b, form, mb)
        };
        let r = &mut self.report;
        if diverged && r.stop == StopReason::Decided {
            r.stop = StopReason::Diverged { bound };
        }
        match dim {
            Some(d) if r.splits < self.opts.max_splits => {
                r.splits += 1;
                let (lo, hi) = b.split(d);
                self.queue.push_back(lo);
                self.queue.push_back(hi);
            }
            _ => {
                if dim.is_none() && r.stop == StopReason::Decided {
                    r.stop = StopReason::NothingToSplit;
                } else if dim.is_some() {
                    r.stop = StopReason::SplitBudget { splits: r.splits };
                }
                let model = self.problem.model;
                r.undecided.push(Undecided {
                    subbox: b,
                    margin: bound,
                    atom: check.critical.map(|c| c.0),
                    time: check.critical.map(|c| model.time(c.1)),
                });
            }
        }
    }

    /// PROVED when no box is left undecided (and none refuted), else UNKNOWN with the reason.
    fn finish(self) -> VerifyReport {
        let mut report = self.report;
        if report.outcome == Outcome::Refuted {
            return report;
        }
        if report.undecided.is_empty() {
            report.outcome = Outcome::Proved;
            report.stop = StopReason::Decided;
        } else {
            report.outcome = Outcome::Unknown;
            report.reason = Some(unknown_reason(&report, self.problem.model));
        }
        report
    }
}

/// Enclosure bounds beyond this magnitude mean the enclosure diverged.
pub const DIVERGED_BOUND: f64 = 1e9;

/// The (atom, step) whose lower bound is the certified margin, when one is.
fn margin_location(atoms: &Tube, margin: f64) -> Option<(usize, usize)> {
    (0..atoms.steps())
        .flat_map(|k| (0..atoms.atoms()).map(move |a| (a, k)))
        .find(|&(a, k)| atoms.get(k, a).0 == margin)
}

/// The certified robustness lower bound of an undecided box: the bound of its
/// critical atom at the critical step (the check states a margin only when TRUE).
fn undecided_bound(check: &Check, atoms: &Tube) -> f64 {
    match check.critical {
        Some((a, k)) if !check.margin.is_finite() && k < atoms.steps() => {
            let (lo, hi) = atoms.get(k, a);
            let b = if check.minimize { lo } else { -hi };
            if b.is_nan() {
                f64::NEG_INFINITY
            } else {
                b
            }
        }
        _ => check.margin,
    }
}

fn unknown_reason(r: &VerifyReport, m: &Model) -> String {
    let worst = r
        .undecided
        .iter()
        .filter(|u| u.margin.is_finite())
        .min_by(|a, b| a.margin.total_cmp(&b.margin));
    let mut s = r.stop.to_string();
    if let Some(w) = worst {
        if let (Some(a), Some(t)) = (w.atom, w.time) {
            let b = if w.margin.abs() < 1e6 {
                format!("{:.6}", w.margin)
            } else {
                format!("{:.3e}", w.margin)
            };
            s += &format!("; the smallest certified bound is {b} (atom {a}) at t = {t} s");
        }
    }
    // An interval bound thousands of metres off is the wrapping effect, not the box.
    let diverged = r
        .undecided
        .iter()
        .any(|u| u.atom.is_some() && (u.margin.is_nan() || u.margin <= -WRAPPING_BOUND));
    if r.covers.method.kind() == DomainKind::Interval && diverged {
        s += "; the interval enclosure diverges (the wrapping effect: an interval box of the state widens by a constant factor at every step, so its bounds grow exponentially with the horizon and no practical bisection recovers them); the affine domain keeps the correlations";
    }
    if m.precision == platoon_model::Precision::F32Cacc || m.limits.is_some() {
        s += "; the model has nonlinear parts (float32 rounding or actuator limits), enclosed with extra error terms";
    }
    s
}

/// The dimension to bisect: the one the critical atom depends on most, else the widest.
pub(crate) fn choose_split(b: &SubBox, form: Option<&Affine>, m: &Model) -> Option<usize> {
    let splittable: Vec<usize> = (0..b.dims.len())
        .filter(|&i| b.dims[i].hi > b.dims[i].lo)
        .collect();
    if splittable.is_empty() {
        return None;
    }
    if let Some(f) = form {
        let symbols = Symbols::new(m, AffineReach::rounding_for(m));
        let best = splittable
            .iter()
            .filter_map(|&i| {
                symbols
                    .param_symbol(b.dims[i].id)
                    .map(|s| (i, f.coefficient(s).abs()))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, w)) = best {
            if w > 0.0 {
                return Some(i);
            }
        }
    }
    splittable.into_iter().max_by(|&i, &j| {
        let wi = b.dims[i].hi - b.dims[i].lo;
        let wj = b.dims[j].hi - b.dims[j].lo;
        wi.total_cmp(&wj)
    })
}

/// Minimising vertex of the critical atom's affine form, then the box centre:
/// each candidate is simulated, and only a simulated violation counts.
fn search_counterexample<S: Spec>(
    m: &Model,
    spec: &S,
    shapes: &[Interval],
    check: &Check,
    opts: &VerifyOptions,
    captured: Option<(usize, usize, Affine)>,
    reported: &[ParamId],
) -> (Option<Counterexample>, Option<Affine>) {
    let Some((atom, k)) = check.critical else {
        return (None, None);
    };
    let rounding = opts
        .method
        .affine()
        .and_then(|a| a.rounding)
        .unwrap_or_else(|| AffineReach::rounding_for(m));
    let form = match captured {
        Some((a, s, f)) if (a, s) == (atom, k) => f,
        _ => {
            let fp = AffineReach::default().with_rounding(rounding).flowpipe(
                &Problem::new(m, spec, shapes),
                RunOptions {
                    record_outputs: false,
                    capture: Capture::At(atom, k),
                },
            );
            match fp.captured {
                Some((_, _, f)) => f,
                None => return (None, None),
            }
        }
    };
    let symbols = Symbols::new(m, rounding);
    let vertex =
        |sign: f64| -> Model { concrete(m, &symbols, |id| -sign * form.coefficient(id).signum()) };
    let mut candidates = vec![vertex(1.0), concrete(m, &symbols, |_| 0.0), vertex(-1.0)];
    if m.attacks.iter().any(|a| a.bounds.any()) {
        // A bounded jam's longest first burst alone (jamming again later
        // may help the receiver: a fresh message in between).
        candidates.push(first_bursts(&candidates[2]));
    }
    for candidate in candidates {
        if let Some(c) = replay(&candidate, spec, reported) {
            return (Some(c), Some(form));
        }
    }
    (None, Some(form))
}

/// `m` with every bounded jam's choices cut after their first run of
/// jammed steps (still admissible: the run is whole, and a dwell binds no
/// run of delivered steps that ends no jam).
pub fn first_bursts(m: &Model) -> Model {
    let mut c = m.clone();
    for a in c.attacks.iter_mut().filter(|a| a.bounds.any()) {
        if let AttackValue::Sequence(v) = &a.value {
            let mut v = (**v).clone();
            if let Some(first) = v.iter().position(|&x| x > 0.5) {
                let end = (first..v.len()).find(|&k| v[k] <= 0.5).unwrap_or(v.len());
                v[end..].fill(0.0);
            }
            a.value = AttackValue::Sequence(Arc::new(v));
        }
    }
    c
}

/// The parameters a counterexample reports: every range of `m` but the
/// each-step values (reported as their sequences).
pub fn reported_params(m: &Model) -> Vec<ParamId> {
    m.uncertain()
        .into_iter()
        .filter(|id| !matches!(id, ParamId::AttackValue(j) if matches!(m.attacks[*j].value, AttackValue::EachStep(..))))
        .collect()
}

/// The concrete model at ε (per symbol id) in [-1, 1].
pub fn concrete(m: &Model, symbols: &Symbols, eps: impl Fn(usize) -> f64) -> Model {
    let mut c = m.clone();
    for &(pid, id, lo, hi) in &symbols.params {
        let e = eps(id).clamp(-1.0, 1.0);
        let mid = lo + (hi - lo) / 2.0;
        let v = (mid + e * (hi - lo) / 2.0).clamp(lo, hi);
        c.set_param(pid, Param::Point(v));
    }
    for (j, a) in m.attacks.iter().enumerate() {
        if let AttackValue::EachStep(lo, hi) = a.value {
            let mut seq = vec![0.0; m.steps + 1];
            for (k, slot) in seq.iter_mut().enumerate() {
                if let Some(&id) = symbols.each_step.get(&(j, k)) {
                    let e = eps(id).clamp(-1.0, 1.0);
                    let mid = lo + (hi - lo) / 2.0;
                    *slot = (mid + e * (hi - lo) / 2.0).clamp(lo, hi);
                }
            }
            if let Some(s) = &a.schedule {
                seq = platoon_model::choice::admissible(a, &seq, s, m.h);
            }
            c.attacks[j].value = AttackValue::Sequence(Arc::new(seq));
        }
    }
    admissible_lags(&mut c);
    c.radar.played = m
        .noisy_channels()
        .into_iter()
        .map(|(i, ch)| {
            let b = m.radar.bound(ch);
            let seq = (0..=m.steps)
                .map(|k| match symbols.noise.get(&(i, ch, k)) {
                    Some(&id) => (eps(id).clamp(-1.0, 1.0) * b).clamp(-b, b),
                    None => 0.0,
                })
                .collect();
            Played {
                car: i,
                channel: ch,
                values: Arc::new(seq),
            }
        })
        .collect();
    c
}

/// `m` with every one unknown lag (a constant value of a delay whose lag
/// varies) a lag on the grid within its range: the nearest to the value.
pub fn admissible_lags(m: &mut Model) {
    let h = m.h;
    for a in &mut m.attacks {
        if let (platoon_model::AttackShape::Delay(l), AttackValue::Const(Param::Point(v))) =
            (a.shape, a.value.clone())
        {
            if l.varies() {
                a.value =
                    AttackValue::Const(Param::Point(platoon_model::choice::snap_lag(l, v, h)));
            }
        }
    }
}

/// `m` with every noisy radar channel's noise as an explicit sequence: the
/// one it plays already, else the seeded one a simulation would play. A
/// counterexample then names all the noise its run used.
pub fn with_played_noise(m: &Model) -> Model {
    let mut c = m.clone();
    c.radar.played = m
        .noisy_channels()
        .into_iter()
        .map(|(i, ch)| Played {
            car: i,
            channel: ch,
            values: Arc::new((0..=m.steps).map(|k| m.radar.value(i, ch, k)).collect()),
        })
        .collect();
    c
}

/// The first step at which the controllers are evaluated (and read their
/// radar): 0 on the synchronous master, 1 on the Jacobi one.
fn first_evaluation(m: &Model) -> usize {
    match m.master {
        platoon_model::Master::Synchronous => 0,
        platoon_model::Master::Jacobi => 1,
    }
}

/// Simulates a concrete model; a counterexample only if the simulation violates the property.
/// `uncertain` names the parameters to report (those that were ranges).
pub fn replay<S: Spec>(m: &Model, spec: &S, uncertain: &[ParamId]) -> Option<Counterexample> {
    let played;
    let m = if m.radar.any() {
        played = with_played_noise(m);
        &played
    } else {
        m
    };
    let (trace, _) = platoon_sim::record(m, false).ok()?;
    let atoms = atom_trace(m, spec, &trace);
    let k = spec.violated_at(&atoms)?;
    let (atom, value) = (0..atoms.atoms())
        .map(|a| (a, atoms.get(k, a).0))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((0, f64::NAN));
    Some(described_run(m, spec, uncertain, trace, (atom, k, value)))
}

/// A simulated run of `m` as reports name it: the reported parameters'
/// values, the each-step attackers' sequences, and `at` = (atom, step, value).
pub(crate) fn described_run<S: Spec>(
    m: &Model,
    spec: &S,
    uncertain: &[ParamId],
    trace: Trace,
    (atom, k, value): (usize, usize, f64),
) -> Counterexample {
    let time = m.time(k);
    let point = uncertain
        .iter()
        .filter_map(|&pid| m.param(pid).point().map(|v| (m.param_name(pid), v)))
        .collect();
    let each_step = m
        .attacks
        .iter()
        .filter_map(|a| match (&a.value, &a.schedule) {
            (AttackValue::Sequence(v), Some(s)) => Some((
                a.name.clone(),
                (0..v.len())
                    .filter(|&k| s.active(k))
                    .map(|k| (m.time(k), v[k]))
                    .collect(),
            )),
            _ => None,
        })
        .chain(m.radar.played.iter().map(|p| {
            (
                m.noise_name(p.car, p.channel),
                (first_evaluation(m)..p.values.len())
                    .map(|k| (m.time(k), p.values[k]))
                    .collect(),
            )
        }))
        .collect();
    Counterexample {
        point,
        each_step,
        step: k,
        time,
        after_attack: m.first_attack_time().map(|t| time - t),
        vehicles: spec.vehicles(atom, m),
        atom: Some(atom),
        value,
        model: m.clone(),
        trace,
    }
}

/// The atoms of `spec` along a simulated trace, as a point tube.
pub fn atom_trace<S: Spec>(m: &Model, spec: &S, trace: &Trace) -> Tube {
    let n_out = m.layout.outputs();
    let mut t = Tube::with_atoms(spec.atoms());
    for r in 0..trace.rows() {
        let o = &trace.row(r)[1..1 + n_out];
        t.push_step((0..spec.atoms()).map(|a| {
            let v: f64 = spec.atom_value(m, a, o);
            (v, v)
        }));
    }
    t
}
