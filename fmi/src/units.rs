//! What each FMU computes, built from its parameter values. Every formula is
//! the model's own: `vehicle_step`, `cacc_law`, `leader_accel`, `alter`, the
//! attack [`Automaton`], and for whole scenarios the generic `step`.

use crate::spec::{self, FmuSpec, Kind, Value};
use platoon_model::attack::UnknownName;
use platoon_model::attack::{AttackKind, AttackSemantics, Automaton, Timing};
use platoon_model::control::{rajamani_weights, GainsError};
use platoon_model::step::{self, Drive, Instance};
use platoon_model::{Gains, Integrator, Model, Param, Precision, Profile, ScenarioError, Shape};
use platoon_sim::SimError;

/// Why a unit cannot be built from its parameters, or cannot step.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UnitError {
    #[error("internal: no variable `{0}`")]
    NoVariable(String),
    #[error("{name} must be a finite number, found {value}")]
    NotFinite { name: String, value: f64 },
    #[error("{name} must be > 0, found {value}")]
    NotPositive { name: String, value: f64 },
    #[error("{name} = {value} is not one of {}", items(of))]
    NotAnItem {
        name: String,
        value: i32,
        of: &'static spec::EnumType,
    },
    #[error(transparent)]
    UnknownName(#[from] UnknownName),
    #[error(
        "{name} = {value}: expected a finite number within float32's range (precision f32-cacc)"
    )]
    OutsideF32 { name: String, value: f64 },
    #[error(transparent)]
    Gains(#[from] GainsError),
    #[error("frequency must be >= 0 Hz, found {0}")]
    NegativeFrequency(f64),
    #[error("accel_min = {lo} is above accel_max = {hi}")]
    AccelLimits { lo: f64, hi: f64 },
    #[error("internal: a platoon FMU without its scenario")]
    NoScenario,
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("the scenario ends at T = {horizon} s ({steps} steps); give a later stop time to fmi2SetupExperiment")]
    PastHorizon { horizon: f64, steps: usize },
}

/// An enumeration's items as `value = name`, for [`UnitError::NotAnItem`].
fn items(e: &spec::EnumType) -> String {
    let items: Vec<String> = e
        .items
        .iter()
        .map(|i| format!("{} = {}", i.1, i.0))
        .collect();
    items.join(", ")
}

/// A unit's state between steps.
#[derive(Clone, Debug)]
pub enum Engine {
    Attack(AttackUnit),
    Leader(LeaderUnit),
    Car(CarUnit),
    Cacc(CaccUnit),
    Platoon(Box<PlatoonUnit>),
}

/// Reads parameters by name from the current values.
struct Params<'a> {
    spec: &'a FmuSpec,
    values: &'a [Value],
}

impl Params<'_> {
    fn idx(&self, name: &str) -> Result<usize, UnitError> {
        self.spec
            .index(name)
            .ok_or_else(|| UnitError::NoVariable(name.to_string()))
    }
    fn real(&self, name: &str) -> Result<f64, UnitError> {
        let value = self.values[self.idx(name)?].real();
        if value.is_finite() {
            Ok(value)
        } else {
            let name = name.to_string();
            Err(UnitError::NotFinite { name, value })
        }
    }
    fn positive(&self, name: &str) -> Result<f64, UnitError> {
        let value = self.real(name)?;
        if value > 0.0 {
            Ok(value)
        } else {
            let name = name.to_string();
            Err(UnitError::NotPositive { name, value })
        }
    }
    fn choice(&self, name: &str, of: &'static spec::EnumType) -> Result<&'static str, UnitError> {
        let value = self.values[self.idx(name)?].int();
        of.item(value).ok_or_else(|| UnitError::NotAnItem {
            name: name.to_string(),
            value,
            of,
        })
    }
    fn bool(&self, name: &str) -> Result<bool, UnitError> {
        Ok(self.values[self.idx(name)?].bool())
    }
}

fn integrator(p: &Params, name: &str) -> Result<Integrator, UnitError> {
    Ok(p.choice(name, &spec::INTEGRATOR)?.parse()?)
}

/// Shortest round-trip form of a finite double, valid TOML.
fn toml_f64(x: f64) -> String {
    format!("{x:?}")
}

/// The law's constants from a controller unit's parameters, by the control
/// module's design rule; float32 precision rounds what the authors' C code
/// keeps in float32 (every given parameter but compiled weights).
fn cacc_gains(p: &Params, precision: Precision, form: &str) -> Result<Gains, UnitError> {
    let f32 = precision == Precision::F32Cacc;
    let r = |name: &str| -> Result<f64, UnitError> {
        let value = p.real(name)?;
        let y = if f32 { value as f32 as f64 } else { value };
        if y.is_finite() {
            Ok(y)
        } else {
            let name = name.to_string();
            Err(UnitError::OutsideF32 { name, value })
        }
    };
    let mut a = [0.0; 5];
    match form {
        "compiled" => {
            for (k, a) in a.iter_mut().enumerate() {
                *a = p.real(&format!("a{}", k + 1))?;
            }
        }
        "direct" => {
            for (k, a) in a.iter_mut().enumerate() {
                *a = r(&format!("a{}", k + 1))?;
            }
        }
        _ => a = rajamani_weights(r("C1")?, r("xi")?, r("wn")?)?,
    }
    Ok(Gains {
        a,
        len: r("len")?,
        d: r("d")?,
        // An FMU unit runs one law: no range of its gains is analysed.
        design: None,
    })
}

#[derive(Clone, Debug)]
pub struct AttackUnit {
    automaton: Automaton,
    value: f64,
    input: usize,
    output: usize,
    active: usize,
    h: f64,
}

#[derive(Clone, Debug)]
pub struct LeaderUnit {
    inst: Instance<f64>,
    profile: Profile,
    integrator: Integrator,
    h: f64,
    k: usize,
}

#[derive(Clone, Debug)]
pub struct CarUnit {
    integrator: Integrator,
    limits: Option<(f64, f64)>,
    h: f64,
    accel: usize,
}

#[derive(Clone, Debug)]
pub struct CaccUnit {
    gains: Gains,
    precision: Precision,
    inputs: [usize; 8],
    output: usize,
}

#[derive(Clone, Debug)]
pub struct PlatoonUnit {
    model: Model,
    inst: Instance<f64>,
    cur: Vec<f64>,
    next: Vec<f64>,
    k: usize,
    /// Value reference of the first trace column (after the parameters).
    first_output: usize,
}

/// The leader profile's shape at each step, as the simulator computes it.
struct ShapeDrive<'a> {
    profile: &'a Profile,
    h: f64,
}

impl Drive<f64> for ShapeDrive<'_> {
    fn active(&self, _j: usize, _k: usize) -> bool {
        false
    }
    fn attack_value(&mut self, _j: usize, _k: usize) -> f64 {
        0.0
    }
    fn shape(&mut self, k: usize) -> f64 {
        self.profile.shape_sim(k, self.h)
    }
    /// A leader unit has no radar.
    fn radar_noise(&mut self, _car: usize, _c: platoon_model::Channel, _k: usize) -> f64 {
        0.0
    }
}

/// The unit's own step size: the automaton and integrators count in it.
pub fn step_size(spec: &FmuSpec, values: &[Value]) -> Option<f64> {
    spec.index("step_size").map(|i| values[i].real())
}

impl Engine {
    /// The step this unit advances by at every doStep.
    pub fn h(&self) -> f64 {
        match self {
            Engine::Attack(a) => a.h,
            Engine::Leader(l) => l.h,
            Engine::Car(c) => c.h,
            // Algebraic, one step late: any communication step will do.
            Engine::Cacc(_) => f64::NAN,
            Engine::Platoon(p) => p.model.h,
        }
    }

    /// Builds the unit from its parameters; `stop` extends a scenario's horizon.
    pub fn build(spec: &FmuSpec, values: &[Value], stop: Option<f64>) -> Result<Engine, UnitError> {
        let p = Params { spec, values };
        match spec.kind {
            Kind::Attack => attack_unit(&p),
            Kind::Leader => leader_unit(&p),
            Kind::Car => car_unit(&p),
            Kind::Cacc => cacc_unit(&p),
            Kind::Platoon => platoon_unit(spec, &p, stop),
        }
    }

    /// Writes the outputs at step 0.
    pub fn initial_outputs(&mut self, spec: &FmuSpec, values: &mut [Value]) {
        match self {
            Engine::Attack(a) => values[a.active] = Value::Bool(false),
            Engine::Leader(l) => {
                let mut drive = ShapeDrive {
                    profile: &l.profile,
                    h: l.h,
                };
                let a = step::leader_accel(&l.inst, &mut drive, 0);
                set_real(values, spec, "x", l.inst.leader_x0);
                set_real(values, spec, "v", l.inst.leader_v0);
                set_real(values, spec, "a", a);
            }
            Engine::Car(_) => {
                let (x0, v0) = (get_real(values, spec, "x0"), get_real(values, spec, "v0"));
                set_real(values, spec, "x", x0);
                set_real(values, spec, "v", v0);
            }
            Engine::Cacc(_) => {}
            Engine::Platoon(p) => p.write(values),
        }
    }

    /// One step: outputs at k + 1 from the inputs and state at k.
    pub fn step(&mut self, spec: &FmuSpec, values: &mut [Value]) -> Result<(), UnitError> {
        match self {
            Engine::Attack(a) => {
                let active = a.automaton.tick();
                let input = values[a.input].real();
                values[a.output] = Value::Real(step::alter(&input, active.then_some(a.value)));
                values[a.active] = Value::Bool(active);
            }
            Engine::Leader(l) => {
                let (x, v, a) = (
                    get_real(values, spec, "x"),
                    get_real(values, spec, "v"),
                    get_real(values, spec, "a"),
                );
                let (x, v) = step::vehicle_step(l.integrator, l.h, None, &x, &v, &a);
                l.k += 1;
                let mut drive = ShapeDrive {
                    profile: &l.profile,
                    h: l.h,
                };
                let a = step::leader_accel(&l.inst, &mut drive, l.k);
                set_real(values, spec, "x", x);
                set_real(values, spec, "v", v);
                set_real(values, spec, "a", a);
            }
            Engine::Car(c) => {
                let (x, v) = (get_real(values, spec, "x"), get_real(values, spec, "v"));
                let u = values[c.accel].real();
                let (x, v) = step::vehicle_step(c.integrator, c.h, c.limits, &x, &v, &u);
                set_real(values, spec, "x", x);
                set_real(values, spec, "v", v);
            }
            Engine::Cacc(c) => {
                let i = c.inputs.map(|vr| values[vr].real());
                let input = [&i[0], &i[1], &i[2], &i[3], &i[4], &i[5], &i[6], &i[7]];
                values[c.output] = Value::Real(step::cacc_law(&c.gains, c.precision, input));
            }
            Engine::Platoon(p) => {
                let m = &p.model;
                if p.k >= m.steps {
                    return Err(UnitError::PastHorizon {
                        horizon: m.horizon(),
                        steps: m.steps,
                    });
                }
                let mut drive = platoon_sim::SimDrive::new(m)?;
                step::step(m, p.k, &p.cur, &mut p.next, &p.inst, &mut drive);
                std::mem::swap(&mut p.cur, &mut p.next);
                p.k += 1;
                p.write(values);
            }
        }
        Ok(())
    }
}

/// An attack unit: its automaton's timing, the value it adds, its ports.
fn attack_unit(p: &Params) -> Result<Engine, UnitError> {
    let kind: AttackKind = p.choice("kind", &spec::ATTACK_KIND)?.parse()?;
    let semantics: AttackSemantics = p.choice("semantics", &spec::ATTACK_SEMANTICS)?.parse()?;
    let h = p.positive("step_size")?;
    let timing = Timing {
        kind,
        semantics,
        attack_time: p.real("attack_time")?,
        period: p.positive("period")?,
        end: p.real("end")?,
        h,
    };
    Ok(Engine::Attack(AttackUnit {
        h,
        automaton: Automaton::new(timing),
        value: p.real("attack_value")?,
        input: p.idx("input")?,
        output: p.idx("output")?,
        active: p.idx("active")?,
    }))
}

/// A leader unit: its start, profile shape and integrator.
fn leader_unit(p: &Params) -> Result<Engine, UnitError> {
    let shape = match p.choice("profile", &spec::PROFILE)? {
        "constant" => Shape::Zero,
        _ => {
            let frequency = p.real("frequency")?;
            if frequency < 0.0 {
                return Err(UnitError::NegativeFrequency(frequency));
            }
            Shape::Sine {
                frequency,
                phase: p.real("phase")?,
            }
        }
    };
    let amplitude = if shape == Shape::Zero {
        0.0
    } else {
        p.real("amplitude")?
    };
    let offset = p.real("offset")?;
    Ok(Engine::Leader(LeaderUnit {
        inst: Instance {
            leader_x0: p.real("x0")?,
            leader_v0: p.real("v0")?,
            amplitude,
            offset,
            car_x0: vec![],
            car_v0: vec![],
            tolerance: vec![],
            tuned: vec![],
        },
        profile: Profile {
            shape,
            amplitude: Param::Point(amplitude),
            offset: Param::Point(offset),
        },
        integrator: integrator(p, "integrator")?,
        h: p.positive("step_size")?,
        k: 0,
    }))
}

/// A car unit: its integrator and acceleration limits.
fn car_unit(p: &Params) -> Result<Engine, UnitError> {
    let limits = if p.bool("limits")? {
        let (lo, hi) = (p.real("accel_min")?, p.real("accel_max")?);
        if lo > hi {
            return Err(UnitError::AccelLimits { lo, hi });
        }
        Some((lo, hi))
    } else {
        None
    };
    p.real("x0")?;
    p.real("v0")?;
    Ok(Engine::Car(CarUnit {
        integrator: integrator(p, "integrator")?,
        limits,
        h: p.positive("step_size")?,
        accel: p.idx("accel")?,
    }))
}

/// A controller unit: its precision, gains and input slots.
fn cacc_unit(p: &Params) -> Result<Engine, UnitError> {
    let precision: Precision = p.choice("precision", &spec::PRECISION)?.parse()?;
    let form = p.choice("gains", &spec::GAIN_FORM)?;
    let gains = cacc_gains(p, precision, form)?;
    let mut inputs = [0; 8];
    for (s, name) in platoon_model::CACC_INPUTS.iter().enumerate() {
        inputs[s] = p.idx(name)?;
    }
    Ok(Engine::Cacc(CaccUnit {
        gains,
        precision,
        inputs,
        output: p.idx("accdes")?,
    }))
}

/// A whole scenario: its model with the FMU's parameter values, horizon
/// extended to `stop`, and its state at step 0.
fn platoon_unit(spec: &FmuSpec, p: &Params, stop: Option<f64>) -> Result<Engine, UnitError> {
    let scenario = spec.scenario.as_ref().ok_or(UnitError::NoScenario)?;
    let base = scenario.load(&[])?;
    let mut sets = vec![];
    if let Some(stop) = stop {
        if stop > base.horizon() * (1.0 + 1e-12) {
            let steps = (stop / base.h - 1e-9).ceil();
            sets.push(("T".to_string(), toml_f64(steps * base.h)));
        }
    }
    let mut model = scenario.load(&sets)?;
    let params = spec::platoon_params(&base);
    for (vr, (id, _)) in params.iter().enumerate() {
        model.set_param(*id, Param::Point(p.real(&spec.vars[vr].name)?));
    }
    let inst = platoon_sim::point_instance(&model)?;
    let mut drive = platoon_sim::SimDrive::new(&model)?;
    let cur = step::initial(&model, &inst, &mut drive);
    let next = cur.clone();
    Ok(Engine::Platoon(Box::new(PlatoonUnit {
        model,
        inst,
        cur,
        next,
        k: 0,
        first_output: params.len(),
    })))
}

impl PlatoonUnit {
    /// Every trace column but time, as the simulator's recorder writes them.
    fn write(&self, values: &mut [Value]) {
        let m = &self.model;
        let mut vr = self.first_output;
        // The ports' outputs; history slots have no column (as in traces).
        for &x in &self.cur[..m.layout.outputs()] {
            values[vr] = Value::Real(x);
            vr += 1;
        }
        for i in 0..m.cars.len() {
            values[vr] = Value::Real(step::gap(m, &self.cur, i));
            vr += 1;
        }
        for a in &m.attacks {
            let active = a.schedule.as_ref().is_some_and(|s| s.active(self.k));
            values[vr] = Value::Real(if active { 1.0 } else { 0.0 });
            vr += 1;
        }
    }
}

fn get_real(values: &[Value], spec: &FmuSpec, name: &str) -> f64 {
    spec.index(name).map_or(0.0, |i| values[i].real())
}

fn set_real(values: &mut [Value], spec: &FmuSpec, name: &str, x: f64) {
    if let Some(i) = spec.index(name) {
        values[i] = Value::Real(x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_integer_outside_an_enumeration_lists_its_items() {
        let spec = spec::unit(Kind::Car).unwrap();
        let mut values = spec.starts();
        values[spec.index("integrator").unwrap()] = Value::Int(9);
        let e = Engine::build(&spec, &values, None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "integrator = 9 is not one of 1 = euler, 2 = zoh"
        );
        let UnitError::NotAnItem { name, value, .. } = e else {
            panic!("{e:?}")
        };
        assert_eq!((name.as_str(), value), ("integrator", 9));
    }

    #[test]
    fn accel_limits_the_wrong_way_round_name_both() {
        let e = UnitError::AccelLimits { lo: 2.0, hi: -3.0 };
        assert_eq!(e.to_string(), "accel_min = 2 is above accel_max = -3");
    }
}
