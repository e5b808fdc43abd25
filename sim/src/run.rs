//! The f64 interpretation of the model: the simulator.

use platoon_model::attack::Schedule;
use platoon_model::choice::Chooses;
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{AttackValue, Channel, Model, ParamId};
use std::ops::ControlFlow;
use std::sync::Arc;

/// Why a model cannot be simulated as given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("{name} is uncertain ([{lo}, {hi}]); a simulation needs one value")]
    Uncertain { name: String, lo: f64, hi: f64 },
    #[error("{}; a simulation needs one choice per step", chosen_text(.unit, *.chooses, *.lo, *.hi))]
    Chosen {
        /// The attack unit (an attack, or a lossy link).
        unit: String,
        chooses: Chooses,
        /// The range of the choice: a value, a lag in seconds, or [0, 1].
        lo: f64,
        hi: f64,
    },
    #[error("{name} has a value per step ({len} values) but the run has {steps} steps")]
    ShortSequence {
        name: String,
        len: usize,
        steps: usize,
    },
    #[error("{name}: {error}")]
    BadChoice {
        name: String,
        #[source]
        error: platoon_model::ChoiceError,
    },
    #[error("the simulation diverged at t = {time} s ({signal} = {value}): the model left the range of f64")]
    Diverged {
        time: f64,
        signal: String,
        value: f64,
    },
    #[error("a trace of {rows} rows x {columns} columns is more than this tool holds in memory (at most {limit} values)")]
    TooLarge {
        rows: usize,
        columns: usize,
        limit: usize,
    },
}

impl SimError {
    pub fn help(&self) -> Option<String> {
        match self {
            SimError::Uncertain { name, .. } => Some(format!(
                "give a number (e.g. --set {name}=...), or use `platoon verify` to analyse the whole range"
            )),
            SimError::Chosen { unit, chooses, .. } => Some(chosen_help(unit, *chooses)),
            SimError::TooLarge { .. } => Some("increase h, shorten T, or drop the trace output".into()),
            _ => None,
        }
    }
}

/// What unit `unit` chooses at every step, in words.
fn chosen_text(unit: &str, chooses: Chooses, lo: f64, hi: f64) -> String {
    match chooses {
        Chooses::Value | Chooses::Lag => {
            let unit_s = if chooses == Chooses::Lag { " s" } else { "" };
            format!(
                "{unit}.{} is chosen afresh at every active step in [{lo}, {hi}]{unit_s}",
                chooses.name()
            )
        }
        Chooses::Jam => format!("{unit} jams at the active steps its attacker chooses"),
        Chooses::Loss => {
            format!("link {unit} loses the messages the network chooses, within its loss bounds")
        }
    }
}

/// How to give unit `unit`'s choices to a simulation.
fn chosen_help(unit: &str, chooses: Chooses) -> String {
    let one = match chooses {
        Chooses::Value => format!("one value per step; or one value for every step with --set {unit}.value=..."),
        Chooses::Lag => format!("one lag in seconds per step; or one lag with --set {unit}.lag=... --set {unit}.chosen=false"),
        Chooses::Jam => format!("1 jams, 0 delivers, one per step; or jam at every active step with --set {unit}.chosen=false"),
        Chooses::Loss => "the network's choices: 1 loses, 0 delivers, one per step".to_string(),
    };
    format!("give the choices with --sequence {unit}=FILE ({one}), or use `platoon verify` or `platoon worst` to cover every choice")
}

/// The simulator's inputs at each step.
pub struct SimDrive<'m> {
    model: &'m Model,
    schedules: Vec<Arc<Schedule>>,
}

impl<'m> SimDrive<'m> {
    pub fn new(model: &'m Model) -> Result<Self, SimError> {
        let mut schedules = Vec::with_capacity(model.attacks.len());
        for (j, a) in model.attacks.iter().enumerate() {
            match &a.schedule {
                Some(s) => schedules.push(s.clone()),
                None => return Err(uncertain(model, ParamId::AttackTime(j))),
            }
            match &a.value {
                AttackValue::Const(p) if p.point().is_none() => {
                    return Err(uncertain(model, ParamId::AttackValue(j)))
                }
                AttackValue::EachStep(lo, hi) => {
                    return Err(SimError::Chosen {
                        unit: a.name.clone(),
                        chooses: Chooses::of(a).unwrap_or(Chooses::Value),
                        lo: *lo,
                        hi: *hi,
                    })
                }
                AttackValue::Sequence(v) if v.len() < model.steps + 1 => {
                    return Err(SimError::ShortSequence {
                        name: a.name.clone(),
                        len: v.len(),
                        steps: model.steps + 1,
                    })
                }
                _ => {}
            }
            check_choices(model, j)?;
        }
        for p in &model.radar.played {
            if p.values.len() < model.steps + 1 {
                return Err(SimError::ShortSequence {
                    name: model.noise_name(p.car, p.channel),
                    len: p.values.len(),
                    steps: model.steps + 1,
                });
            }
        }
        Ok(SimDrive { model, schedules })
    }
}

impl SimDrive<'_> {
    /// Attack `j`'s value at step `k` ([`Drive::attack_value`], without `&mut`:
    /// the lanes of a batch share one drive).
    #[inline(always)]
    pub fn value(&self, j: usize, k: usize) -> f64 {
        match &self.model.attacks[j].value {
            AttackValue::Const(p) => p.lo(),
            AttackValue::Sequence(v) => v[k],
            AttackValue::EachStep(lo, _) => *lo,
        }
    }

    /// Car `car`'s radar noise on channel `c` at step `k` ([`Drive::radar_noise`], without `&mut`).
    #[inline(always)]
    pub fn noise(&self, car: usize, c: Channel, k: usize) -> f64 {
        self.model.radar.value(car, c, k)
    }

    /// The leader profile's shape at step `k` ([`Drive::shape`], without `&mut`).
    #[inline(always)]
    pub fn shape_at(&self, k: usize) -> f64 {
        self.model.leader.profile.shape_sim(k, self.model.h)
    }
}

impl Drive<f64> for SimDrive<'_> {
    #[inline(always)]
    fn active(&self, j: usize, k: usize) -> bool {
        self.schedules[j].active(k)
    }
    #[inline(always)]
    fn attack_value(&mut self, j: usize, k: usize) -> f64 {
        self.value(j, k)
    }
    #[inline(always)]
    fn shape(&mut self, k: usize) -> f64 {
        self.shape_at(k)
    }
    /// The played sequence of a replayed counterexample, else the seeded noise.
    #[inline(always)]
    fn radar_noise(&mut self, car: usize, c: Channel, k: usize) -> f64 {
        self.noise(car, c, k)
    }
}

/// Refuses choices attack `j`'s attacker may not make: a jam's outside [0,
/// 1] or breaking its bounds, a lag off the grid or outside its range (one
/// lag for the whole run, or one per step).
fn check_choices(model: &Model, j: usize) -> Result<(), SimError> {
    let a = &model.attacks[j];
    if !platoon_model::choice::is_choice(a) {
        return Ok(());
    }
    let Some(s) = a.schedule.as_deref() else {
        return Ok(());
    };
    let constant;
    let seq: &[f64] = match &a.value {
        AttackValue::Sequence(v) => v,
        AttackValue::Const(p) => {
            constant = vec![p.lo(); model.steps + 1];
            &constant
        }
        AttackValue::EachStep(..) => return Ok(()),
    };
    platoon_model::choice::check(a, seq, s, model.h).map_err(|error| SimError::BadChoice {
        name: a.name.clone(),
        error,
    })
}

fn uncertain(m: &Model, id: ParamId) -> SimError {
    let p = m.param(id);
    SimError::Uncertain {
        name: m.param_name(id),
        lo: p.lo(),
        hi: p.hi(),
    }
}

/// Initial values and profile parameters of a fully specified model.
pub fn point_instance(m: &Model) -> Result<Instance<f64>, SimError> {
    let get = |id: ParamId| m.param(id).point().ok_or_else(|| uncertain(m, id));
    for (i, c) in m.caccs.iter().enumerate() {
        if let Some(&(g, _)) = c.ranges.first() {
            return Err(uncertain(m, ParamId::Gain(i, g)));
        }
    }
    Ok(Instance {
        leader_x0: get(ParamId::LeaderX0)?,
        leader_v0: get(ParamId::LeaderV0)?,
        amplitude: get(ParamId::Amplitude)?,
        offset: get(ParamId::Offset)?,
        car_x0: (0..m.cars.len())
            .map(|i| get(ParamId::CarX0(i)))
            .collect::<Result<_, _>>()?,
        car_v0: (0..m.cars.len())
            .map(|i| get(ParamId::CarV0(i)))
            .collect::<Result<_, _>>()?,
        tolerance: (0..m.detectors.len())
            .map(|d| get(ParamId::Tolerance(d)))
            .collect::<Result<_, _>>()?,
        tuned: Vec::new(),
    })
}

/// Sees the outputs of every unit at every step; may stop the run.
pub trait Observer {
    fn observe(&mut self, m: &Model, k: usize, outputs: &[f64]) -> ControlFlow<()>;
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunEnd {
    /// The last step observed.
    pub last_step: usize,
    pub stopped_early: bool,
}

/// Runs the model from step 0 to its horizon (or until the observer stops it).
pub fn run<O: Observer>(m: &Model, obs: &mut O) -> Result<RunEnd, SimError> {
    let inst = point_instance(m)?;
    let mut drive = SimDrive::new(m)?;
    let mut cur = step::initial(m, &inst, &mut drive);
    let mut next = cur.clone();
    for k in 0..=m.steps {
        if obs.observe(m, k, &cur).is_break() {
            return Ok(RunEnd {
                last_step: k,
                stopped_early: k < m.steps,
            });
        }
        if k < m.steps {
            step::step(m, k, &cur, &mut next, &inst, &mut drive);
            std::mem::swap(&mut cur, &mut next);
        }
    }
    Ok(RunEnd {
        last_step: m.steps,
        stopped_early: false,
    })
}
