//! What each exported FMU exposes: its variables, their FMI attributes and
//! start values. One table per unit kind drives both the modelDescription.xml
//! written by `platoon fmu` and the FMU's runtime (value reference = index in
//! the table), so the two cannot disagree; the GUID is a hash of the table.

use platoon_model::{AttackValue, Model, ParamId, ScenarioError, Shape};
use serde::{Deserialize, Serialize};

/// The unit an FMU implements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// The attack automaton on one connection (drop-in for the authors' Attack FMU).
    Attack,
    Leader,
    Car,
    Cacc,
    /// A whole scenario in one FMU.
    Platoon,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Attack => "attack",
            Kind::Leader => "leader",
            Kind::Car => "car",
            Kind::Cacc => "cacc",
            Kind::Platoon => "platoon",
        }
    }

    /// The default modelIdentifier (and .so name) of this kind.
    pub fn identifier(self) -> &'static str {
        match self {
            Kind::Attack => "Attack",
            Kind::Leader => "Leader",
            Kind::Car => "Car",
            Kind::Cacc => "Cacc",
            Kind::Platoon => "Platoon",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// An FMI enumeration type: items with their integer values.
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    pub name: &'static str,
    pub items: &'static [(&'static str, i32, &'static str)],
}

impl EnumType {
    pub fn item(&self, value: i32) -> Option<&'static str> {
        self.items.iter().find(|i| i.1 == value).map(|i| i.0)
    }
    pub fn value(&self, name: &str) -> Option<i32> {
        self.items.iter().find(|i| i.0 == name).map(|i| i.1)
    }
}

pub static ATTACK_KIND: EnumType = EnumType {
    name: "AttackKind",
    items: &[
        ("none", 0, "never active: output = input"),
        ("permanent", 1, "active from attack_time on"),
        (
            "periodic",
            2,
            "on for a period, off for a period, from attack_time on",
        ),
        ("window", 3, "active on [attack_time, end]"),
    ],
};

pub static ATTACK_SEMANTICS: EnumType = EnumType {
    name: "AttackSemantics",
    items: &[
        (
            "authors-fmu",
            1,
            "the authors' C Attack FMU: accumulated double time, float32 period counter",
        ),
        (
            "paper-listing",
            2,
            "the paper's Python listing, on integer steps",
        ),
    ],
};

pub static INTEGRATOR: EnumType = EnumType {
    name: "Integrator",
    items: &[
        ("euler", 1, "forward Euler: x' = x + h v, v' = v + h u"),
        (
            "zoh",
            2,
            "exact zero-order hold: x' = x + h v + h^2/2 u, v' = v + h u",
        ),
    ],
};

pub static PRECISION: EnumType = EnumType {
    name: "Precision",
    items: &[
        ("f64", 1, "double precision throughout"),
        (
            "f32-cacc",
            2,
            "the authors' C controller: inputs, parameters and output in float32, arithmetic in double",
        ),
    ],
};

pub static GAIN_FORM: EnumType = EnumType {
    name: "GainForm",
    items: &[
        (
            "rajamani",
            1,
            "a1..a5 computed from C1, xi, wn as a scenario does",
        ),
        (
            "direct",
            2,
            "a1..a5 given directly, as a scenario takes them (float32-rounded under f32-cacc)",
        ),
        (
            "compiled",
            3,
            "a1..a5 used verbatim by the law (what `platoon fmu multimodel` writes)",
        ),
    ],
};

pub static PROFILE: EnumType = EnumType {
    name: "Profile",
    items: &[
        (
            "sine",
            1,
            "a(t) = offset + amplitude sin(2 pi frequency t + phase)",
        ),
        ("constant", 2, "a(t) = offset"),
    ],
};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    Enum(&'static EnumType),
}

/// A value of a variable; Enumerations are integers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Int(i32),
    Bool(bool),
}

impl Value {
    pub fn real(self) -> f64 {
        match self {
            Value::Real(x) => x,
            Value::Int(i) => i as f64,
            Value::Bool(b) => b as i32 as f64,
        }
    }
    pub fn int(self) -> i32 {
        match self {
            Value::Int(i) => i,
            Value::Real(x) => x as i32,
            Value::Bool(b) => b as i32,
        }
    }
    pub fn bool(self) -> bool {
        match self {
            Value::Bool(b) => b,
            Value::Int(i) => i != 0,
            Value::Real(x) => x != 0.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// Omitted for inputs (their initial is implied).
    pub initial: Option<Initial>,
    pub start: Option<Value>,
    pub unit: Option<&'static str>,
    pub description: String,
    /// For outputs computed at initialisation: the parameters they depend on
    /// (`None`: on all of them).
    pub depends: Option<Vec<String>>,
}

impl Var {
    fn param(name: &str, start: Value, ty: VarType, unit: Option<&'static str>, d: &str) -> Var {
        Var {
            name: name.into(),
            ty,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(start),
            unit,
            description: d.into(),
            depends: None,
        }
    }
    fn real(name: &str, start: f64, unit: Option<&'static str>, d: &str) -> Var {
        Var::param(name, Value::Real(start), VarType::Real, unit, d)
    }
    fn choice(name: &str, e: &'static EnumType, start: &str, d: &str) -> Var {
        let v = e.value(start).unwrap_or(e.items[0].1);
        Var::param(name, Value::Int(v), VarType::Enum(e), None, d)
    }
    fn input(name: &str, unit: Option<&'static str>, d: &str) -> Var {
        Var {
            name: name.into(),
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: Some(Value::Real(0.0)),
            unit,
            description: d.into(),
            depends: None,
        }
    }
    /// An output whose initial value follows from parameters.
    fn calculated(name: &str, unit: Option<&'static str>, d: &str, deps: Option<&[&str]>) -> Var {
        Var {
            name: name.into(),
            ty: VarType::Real,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: None,
            unit,
            description: d.into(),
            depends: deps.map(|d| d.iter().map(|s| s.to_string()).collect()),
        }
    }
    /// An output that starts at a given value (0 for controllers and attacks, model.md).
    fn exact_output(name: &str, v: Variability, unit: Option<&'static str>, d: &str) -> Var {
        Var {
            name: name.into(),
            ty: VarType::Real,
            causality: Causality::Output,
            variability: v,
            initial: Some(Initial::Exact),
            start: Some(Value::Real(0.0)),
            unit,
            description: d.into(),
            depends: None,
        }
    }

    pub fn is_settable_before_init(&self) -> bool {
        self.causality == Causality::Input || self.initial == Some(Initial::Exact)
    }
    pub fn is_settable_in_init(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.initial == Some(Initial::Exact))
    }
}

/// A scenario as a whole-platoon FMU carries it in resources/.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSource {
    /// The name it was loaded under (for messages).
    pub source: String,
    pub text: String,
    /// `--set` overrides given at export.
    #[serde(default)]
    pub sets: Vec<(String, String)>,
}

impl ScenarioSource {
    pub fn load(&self, extra: &[(String, String)]) -> Result<Model, ScenarioError> {
        let mut sets = self.sets.clone();
        sets.extend_from_slice(extra);
        platoon_model::load(&self.source, &self.text, &sets)
    }
}

/// Everything an FMU of one kind exposes.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuSpec {
    pub kind: Kind,
    pub model_name: String,
    pub description: String,
    pub vars: Vec<Var>,
    /// Default experiment: step and stop time.
    pub h: f64,
    pub stop: f64,
    /// The scenario of a whole-platoon FMU.
    pub scenario: Option<ScenarioSource>,
    /// Parameter start values given at export (`platoon fmu attack --start
    /// kind=periodic`), already applied to `vars`; kept for resources/.
    pub overrides: Vec<(String, String)>,
}

/// A `--start NAME=VALUE` that does not fit the FMU.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StartError {
    #[error("`{name}` is not a parameter of this FMU; its parameters: {have}")]
    NoParameter { name: String, have: String },
    #[error("`{name}={value}`: expected {expected}")]
    BadValue {
        name: String,
        value: String,
        expected: String,
    },
}

impl Var {
    /// `text` as a value of this variable (an enumeration takes an item's name or number).
    fn parse(&self, text: &str) -> Result<Value, StartError> {
        let t = text.trim();
        let bad = |expected: String| StartError::BadValue {
            name: self.name.clone(),
            value: text.to_string(),
            expected,
        };
        match self.ty {
            VarType::Real => t
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(Value::Real)
                .ok_or_else(|| bad("a finite number".into())),
            VarType::Integer => t
                .parse()
                .map(Value::Int)
                .map_err(|_| bad("an integer".into())),
            VarType::Boolean => match t {
                "true" | "1" => Ok(Value::Bool(true)),
                "false" | "0" => Ok(Value::Bool(false)),
                _ => Err(bad("true or false".into())),
            },
            VarType::Enum(e) => e
                .value(t)
                .or_else(|| t.parse().ok().filter(|v| e.item(*v).is_some()))
                .map(Value::Int)
                .ok_or_else(|| {
                    let items: Vec<&str> = e.items.iter().map(|i| i.0).collect();
                    bad(format!("one of {}", items.join(", ")))
                }),
        }
    }
}

impl FmuSpec {
    /// The same FMU with other start values for some parameters.
    pub fn with_starts(mut self, starts: &[(String, String)]) -> Result<FmuSpec, StartError> {
        for (name, text) in starts {
            let i = self
                .vars
                .iter()
                .position(|v| v.name == *name && v.causality == Causality::Parameter)
                .ok_or_else(|| StartError::NoParameter {
                    name: name.clone(),
                    have: self_params(&self.vars),
                })?;
            let value = self.vars[i].parse(text)?;
            self.vars[i].start = Some(value);
            self.overrides.push((name.clone(), text.clone()));
        }
        Ok(self)
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }

    /// Start values, indexed by value reference.
    pub fn starts(&self) -> Vec<Value> {
        self.vars
            .iter()
            .map(|v| {
                v.start.unwrap_or(match v.ty {
                    VarType::Real => Value::Real(0.0),
                    VarType::Integer | VarType::Enum(_) => Value::Int(0),
                    VarType::Boolean => Value::Bool(false),
                })
            })
            .collect()
    }

    /// A name-based GUID: FNV-1a (128 bit) over everything the FMU exposes and
    /// its scenario, so a modelDescription and a binary that disagree are caught
    /// at fmi2Instantiate.
    pub fn guid(&self) -> String {
        let mut text = format!("platoon-fmi/1;{};{}\n", self.kind.name(), self.model_name);
        for (vr, v) in self.vars.iter().enumerate() {
            text.push_str(&format!(
                "{vr};{};{:?};{:?};{:?};{:?};{:?}\n",
                v.name, v.ty, v.causality, v.variability, v.initial, v.start
            ));
        }
        if let Some(s) = &self.scenario {
            text.push_str(&s.text);
            for (k, v) in &s.sets {
                text.push_str(&format!("\n--set {k}={v}"));
            }
        }
        let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
        for b in text.bytes() {
            h ^= b as u128;
            h = h.wrapping_mul(0x0000000001000000000000000000013B);
        }
        // RFC 4122 layout: version 8 (custom), variant 10.
        let h = (h & !(0xf << 76)) | (0x8 << 76);
        let h = (h & !(0x3 << 62)) | (0x2 << 62);
        let x = format!("{h:032x}");
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &x[0..8],
            &x[8..12],
            &x[12..16],
            &x[16..20],
            &x[20..32]
        )
    }
}

fn self_params(vars: &[Var]) -> String {
    let names: Vec<&str> = vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| v.name.as_str())
        .collect();
    names.join(", ")
}

const M: Option<&str> = Some("m");
const MS: Option<&str> = Some("m/s");
const MS2: Option<&str> = Some("m/s2");
const S: Option<&str> = Some("s");

pub fn attack() -> FmuSpec {
    let vars = vec![
        Var::input("input", None, "the true value on the attacked connection"),
        Var::exact_output(
            "output",
            Variability::Continuous,
            None,
            "input + attack_value while active (one step late, as the authors' FMU)",
        ),
        Var::real("attack_time", 10.0, S, "when the attack starts (s)"),
        Var::real(
            "attack_value",
            0.0,
            None,
            "what the attack adds to its input while active",
        ),
        Var::real(
            "step_size",
            0.1,
            S,
            "the step the automaton counts in (must equal the communication step)",
        ),
        Var::choice(
            "kind",
            &ATTACK_KIND,
            "permanent",
            "when the attack is active",
        ),
        Var::choice(
            "semantics",
            &ATTACK_SEMANTICS,
            "authors-fmu",
            "which published automaton fixes the exact steps",
        ),
        Var::real("period", 1.5, S, "on and off time of a periodic attack (s)"),
        Var::real("end", 100.0, S, "last active time of a window attack (s)"),
        Var {
            name: "active".into(),
            ty: VarType::Boolean,
            causality: Causality::Local,
            variability: Variability::Discrete,
            initial: Some(Initial::Calculated),
            start: None,
            unit: None,
            description: "whether the last step altered the input".into(),
            depends: None,
        },
    ];
    FmuSpec {
        kind: Kind::Attack,
        model_name: "platoon.Attack".into(),
        description: "Data-alteration attack on one connection: output = input + attack_value while the attack automaton is active".into(),
        vars,
        h: 0.1,
        stop: 100.0,
        scenario: None,
        overrides: vec![],
    }
}

pub fn leader() -> FmuSpec {
    let vars = vec![
        Var::calculated("x", M, "front bumper position", Some(&["x0"])),
        Var::calculated("v", MS, "speed", Some(&["v0"])),
        Var::calculated(
            "a",
            MS2,
            "acceleration profile a(t)",
            Some(&["profile", "amplitude", "frequency", "phase", "offset"]),
        ),
        Var::real("x0", 40.0, M, "initial position"),
        Var::real("v0", 10.0, MS, "initial speed"),
        Var::choice(
            "profile",
            &PROFILE,
            "sine",
            "shape of the acceleration profile",
        ),
        Var::real("amplitude", 1.2, MS2, "amplitude of the sine"),
        Var::real("frequency", 0.05, Some("Hz"), "frequency of the sine"),
        Var::real("phase", 0.0, Some("rad"), "phase of the sine"),
        Var::real("offset", -0.01, MS2, "constant part of the acceleration"),
        Var::choice(
            "integrator",
            &INTEGRATOR,
            "euler",
            "position and speed update",
        ),
        Var::real(
            "step_size",
            0.1,
            S,
            "the unit's step h (must equal the communication step)",
        ),
    ];
    FmuSpec {
        kind: Kind::Leader,
        model_name: "platoon.Leader".into(),
        description: "The platoon leader: a(t) = offset + amplitude sin(2 pi f t + phase); x, v integrated with step h".into(),
        vars,
        h: 0.1,
        stop: 100.0,
        scenario: None,
        overrides: vec![],
    }
}

pub fn car() -> FmuSpec {
    let vars = vec![
        Var::input("accel", MS2, "commanded acceleration"),
        Var::calculated("x", M, "front bumper position", Some(&["x0"])),
        Var::calculated("v", MS, "speed", Some(&["v0"])),
        Var::real("x0", 25.0, M, "initial position"),
        Var::real("v0", 5.0, MS, "initial speed"),
        Var::choice(
            "integrator",
            &INTEGRATOR,
            "euler",
            "position and speed update",
        ),
        Var::param(
            "limits",
            Value::Bool(false),
            VarType::Boolean,
            None,
            "clamp the applied acceleration to [accel_min, accel_max]",
        ),
        Var::real(
            "accel_min",
            -10.0,
            MS2,
            "lowest applied acceleration (with limits)",
        ),
        Var::real(
            "accel_max",
            10.0,
            MS2,
            "highest applied acceleration (with limits)",
        ),
        Var::real(
            "step_size",
            0.1,
            S,
            "the unit's step h (must equal the communication step)",
        ),
    ];
    FmuSpec {
        kind: Kind::Car,
        model_name: "platoon.Car".into(),
        description: "A follower vehicle: applies its input acceleration over each step".into(),
        vars,
        h: 0.1,
        stop: 100.0,
        scenario: None,
        overrides: vec![],
    }
}

pub fn cacc() -> FmuSpec {
    let units = [MS2, MS2, M, M, M, MS, MS, MS];
    let mut vars: Vec<Var> = platoon_model::CACC_INPUTS
        .iter()
        .zip(units)
        .map(|(n, u)| Var::input(n, u, "CACC input (model.md)"))
        .collect();
    vars.push(Var::exact_output(
        "accdes",
        Variability::Discrete,
        MS2,
        "desired acceleration: the law of the inputs of the previous step",
    ));
    vars.extend([
        Var::choice(
            "precision",
            &PRECISION,
            "f64",
            "arithmetic of the controller",
        ),
        Var::choice("gains", &GAIN_FORM, "rajamani", "how a1..a5 are given"),
        Var::real("C1", 0.5, None, "weight of the leader's acceleration"),
        Var::real("xi", 1.0, None, "damping ratio (>= 1)"),
        Var::real("wn", 0.2, Some("Hz"), "bandwidth"),
        Var::real(
            "a1",
            0.5,
            None,
            "weight of acc_prec (gains = direct/compiled)",
        ),
        Var::real(
            "a2",
            0.5,
            None,
            "weight of acc_leader (gains = direct/compiled)",
        ),
        Var::real(
            "a3",
            -0.3,
            None,
            "weight of v_me - v_prec (gains = direct/compiled)",
        ),
        Var::real(
            "a4",
            -0.1,
            None,
            "weight of v_me - v_leader (gains = direct/compiled)",
        ),
        Var::real(
            "a5",
            -0.04,
            None,
            "weight of x - x_prec + len + d (gains = direct/compiled)",
        ),
        Var::real("len", 4.0, M, "length of the preceding vehicle"),
        Var::real("d", 15.0, M, "target gap"),
    ]);
    FmuSpec {
        kind: Kind::Cacc,
        model_name: "platoon.Cacc".into(),
        description: "Rajamani's CACC law as the authors implement it (model.md)".into(),
        vars,
        h: 0.1,
        stop: 100.0,
        scenario: None,
        overrides: vec![],
    }
}

/// The scalar parameters of a scenario that a whole-platoon FMU exposes.
pub fn platoon_params(m: &Model) -> Vec<(ParamId, f64)> {
    let mut ids = vec![
        ParamId::LeaderX0,
        ParamId::LeaderV0,
        ParamId::Amplitude,
        ParamId::Offset,
    ];
    for i in 0..m.cars.len() {
        ids.push(ParamId::CarX0(i));
        ids.push(ParamId::CarV0(i));
    }
    for j in 0..m.attacks.len() {
        if matches!(m.attacks[j].value, AttackValue::Const(_)) {
            ids.push(ParamId::AttackValue(j));
        }
        ids.push(ParamId::AttackTime(j));
    }
    let tuned = (0..m.detectors.len()).filter(|&d| m.detectors[d].check.tolerance().is_some());
    ids.extend(tuned.map(ParamId::Tolerance));
    ids.into_iter()
        .filter_map(|id| m.param(id).point().map(|p| (id, p)))
        .collect()
}

/// A structured-convention name: each dotted part an identifier or a quoted name.
pub fn structured_name(name: &str) -> String {
    name.split('.')
        .map(|part| {
            let ident = part
                .chars()
                .next()
                .is_some_and(|c| c == '_' || c.is_ascii_alphabetic())
                && part.chars().all(|c| c == '_' || c.is_ascii_alphanumeric());
            if ident {
                part.to_string()
            } else {
                format!("'{}'", part.replace('\\', "\\\\").replace('\'', "\\'"))
            }
        })
        .collect::<Vec<_>>()
        .join(".")
}

fn column_unit(name: &str) -> Option<&'static str> {
    if name.starts_with("gap.") || name.ends_with(".x") {
        M
    } else if name.ends_with(".v") {
        MS
    } else if name.ends_with(".a") || name.ends_with(".accdes") {
        MS2
    } else {
        None
    }
}

/// The whole scenario as one FMU: its scalar parameters, and every trace column as an output.
pub fn platoon(scenario: ScenarioSource) -> Result<FmuSpec, ScenarioError> {
    let m = scenario.load(&[])?;
    let mut vars = Vec::new();
    for (id, p) in platoon_params(&m) {
        let name = m.param_name(id);
        let unit = match id {
            ParamId::LeaderX0 | ParamId::CarX0(_) => M,
            ParamId::LeaderV0 | ParamId::CarV0(_) => MS,
            ParamId::Amplitude | ParamId::Offset => MS2,
            ParamId::AttackTime(_) => S,
            ParamId::AttackValue(_) | ParamId::Tolerance(_) | ParamId::Gain(..) => None,
        };
        vars.push(Var::real(
            &structured_name(&name),
            p,
            unit,
            "scenario parameter",
        ));
    }
    for c in platoon_sim::Trace::columns_of(&m).iter().skip(1) {
        let mut v = Var::calculated(&structured_name(c), column_unit(c), "trace column", None);
        if c.ends_with(".active")
            || c.ends_with(".accdes")
            || c.ends_with(".output")
            || c.starts_with("alarm.")
        {
            v.variability = Variability::Discrete;
        }
        if c.ends_with(".active") {
            v.description = "1 while the attack alters its input at this step".into();
        }
        vars.push(v);
    }
    let profile = match m.leader.profile.shape {
        Shape::Sine { .. } => "sine",
        Shape::Zero => "constant",
        Shape::Piecewise { .. } => "piecewise",
    };
    Ok(FmuSpec {
        kind: Kind::Platoon,
        model_name: format!("platoon.{}", m.name),
        description: format!(
            "Scenario {} ({}): {}; {profile} leader profile",
            m.name,
            m.description,
            m.semantics_line()
        ),
        vars,
        h: m.h,
        stop: m.horizon(),
        scenario: Some(scenario),
        overrides: vec![],
    })
}

/// The spec of a unit kind (not `platoon`, which needs a scenario).
pub fn unit(kind: Kind) -> Option<FmuSpec> {
    match kind {
        Kind::Attack => Some(attack()),
        Kind::Leader => Some(leader()),
        Kind::Car => Some(car()),
        Kind::Cacc => Some(cacc()),
        Kind::Platoon => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use platoon_model::Origin;

    #[test]
    fn a_bad_override_of_a_platoon_fmu_is_a_located_scenario_error() {
        let scenario = ScenarioSource {
            source: "periodic.toml".into(),
            text: include_str!("../../specs/paper/acceleration-plus-periodic.toml").into(),
            sets: vec![("T".into(), "-1".into())],
        };
        let e = platoon(scenario).unwrap_err();
        assert_eq!(e.origin, Origin::Set { key: "T".into() });
        assert!(e.to_string().starts_with("--set T: "), "{e}");
    }
}
