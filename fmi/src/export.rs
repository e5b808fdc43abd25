//! The FMI 2.0 Co-Simulation C API of every exported FMU, by hand.
//!
//! Each instance lives on the heap behind its `fmi2Component`; there is no
//! global state, so any number of instances (of any unit kind) can share a
//! process. The kind comes from `resources/platoon-fmu.json`; the GUID the
//! importer passes must equal the hash of what the FMU exposes. No panic
//! crosses the boundary: every entry point runs under `catch_unwind`.

// The entry points are called from C under the FMI 2.0 calling convention,
// which is their safety contract; marking them `unsafe fn` would say nothing more.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use crate::fmi2::{self, *};

use crate::spec::{self, Causality, FmuSpec, Kind, StartError, Value, VarType, Variability};
use crate::units::{Engine, UnitError};
use platoon_model::ScenarioError;
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// `resources/platoon-fmu.json`: which unit an FMU is.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Resource {
    pub kind: Kind,
    /// For `platoon`: the scenario file in resources/, the name it was loaded
    /// under and the overrides given at export; for a unit, its parameters'
    /// start values given at export.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sets: Vec<(String, String)>,
}

pub const RESOURCE_FILE: &str = "platoon-fmu.json";

/// Why a call of the FMU's C API fails. The C boundary logs it as
/// `{call}: {error}` (see `with`); nothing else formats it.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A file of the resources folder (platoon-fmu.json or the scenario) cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// platoon-fmu.json is not a [`Resource`].
    #[error("{}: {source}", path.display())]
    Resource {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The start values given at export do not fit the unit.
    #[error("{}: {source}", path.display())]
    Starts {
        path: PathBuf,
        #[source]
        source: StartError,
    },
    /// A platoon FMU's scenario does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("internal: unit without a spec")]
    NoUnitSpec(Kind),
    #[error("the resource location `{0}` is not a file: URI")]
    NotFileUri(String),
    #[error("`{0}` is not UTF-8")]
    NotUtf8(String),
    #[error("this FMU supports Co-Simulation only (fmi2CoSimulation)")]
    NotCoSimulation(FmiType),
    #[error("no resource location given (this FMU reads its unit kind from resources/)")]
    NoResourceLocation,
    #[error("GUID mismatch: the importer passed {given}, the FMU's resources give {ours} (modelDescription.xml and resources/ come from different FMUs)")]
    GuidMismatch { given: String, ours: String },
    /// The unit cannot be built from its parameters, or cannot step; also a
    /// value outside an enumeration ([`UnitError::NotAnItem`]).
    #[error(transparent)]
    Unit(#[from] UnitError),
    #[error("no variable has value reference {0}")]
    NoVariable(ValueReference),
    #[error("no String variable has value reference {0}")]
    NoStringVariable(ValueReference),
    #[error("variable `{name}` (value reference {vr}) is not of type {want}")]
    WrongType {
        name: String,
        vr: ValueReference,
        want: CallType,
    },
    #[error(
        "variable `{name}` ({} {}) cannot be set {}",
        causality.name(),
        variability.name(),
        mode.when_set()
    )]
    NotSettable {
        name: String,
        causality: Causality,
        variability: Variability,
        mode: Mode,
    },
    #[error("null array")]
    NullArray,
    #[error("only allowed before initialisation")]
    SetupAfterInstantiation,
    #[error("only allowed once, after fmi2Instantiate")]
    InitialisedTwice,
    #[error("not in initialisation mode")]
    NotInitialising,
    #[error("fmi2DoStep before fmi2ExitInitializationMode")]
    StepBeforeInitialisation,
    #[error("internal: no engine after initialisation")]
    NoEngine,
    /// A communication step other than the unit's own `h`.
    #[error(
        "this unit advances by h = {h} s ({}) at every step, but fmi2DoStep was called at t = {t} with a step of {step} s; use a fixed communication step of {h} s (or change {})",
        step_fix(*kind),
        step_fix(*kind)
    )]
    StepSize {
        kind: Kind,
        h: f64,
        t: f64,
        step: f64,
    },
    #[error("null state pointer")]
    NullStatePointer,
    #[error("null state")]
    NullState,
    #[error("the state belongs to another kind of unit")]
    StateOfOtherKind { state: Kind, unit: Kind },
    #[error("not supported ({0})")]
    Unsupported(Capability),
    #[error("no asynchronous step to cancel")]
    NoStepToCancel,
}

/// What sets a unit's `h`, for [`ExportError::StepSize`].
fn step_fix(kind: Kind) -> &'static str {
    if kind == Kind::Platoon {
        "the scenario's h"
    } else {
        "the step_size parameter"
    }
}

/// The variable type a get or set call is for (`fmi2GetReal`: `Real`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CallType {
    Real,
    Integer,
    Boolean,
}

impl std::fmt::Display for CallType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CallType::Real => "Real",
            CallType::Integer => "Integer",
            CallType::Boolean => "Boolean",
        })
    }
}

/// An optional FMI capability this FMU does not have, as its
/// modelDescription.xml declares it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Capability {
    SerializeState,
    DirectionalDerivative,
    InterpolateInputs,
    OutputDerivatives,
}

impl std::fmt::Display for Capability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Capability::SerializeState => "canSerializeFMUstate = false",
            Capability::DirectionalDerivative => "providesDirectionalDerivative = false",
            Capability::InterpolateInputs => "canInterpolateInputs = false",
            Capability::OutputDerivatives => "maxOutputDerivativeOrder = 0",
        })
    }
}

/// Reads the spec an FMU was generated from, out of its resources folder.
pub fn spec_from_resources(dir: &Path) -> Result<FmuSpec, ExportError> {
    let read = |path: PathBuf| match std::fs::read_to_string(&path) {
        Ok(text) => Ok(text),
        Err(source) => Err(ExportError::Read { path, source }),
    };
    let file = dir.join(RESOURCE_FILE);
    let text = read(file.clone())?;
    let r: Resource = match serde_json::from_str(&text) {
        Ok(r) => r,
        Err(source) => return Err(ExportError::Resource { path: file, source }),
    };
    match r.kind {
        Kind::Platoon => {
            let name = r.scenario.as_deref().unwrap_or("scenario.toml");
            let text = read(dir.join(name))?;
            Ok(spec::platoon(spec::ScenarioSource {
                source: r.source.unwrap_or_else(|| name.to_string()),
                text,
                sets: r.sets,
            })?)
        }
        k => spec::unit(k)
            .ok_or(ExportError::NoUnitSpec(k))?
            .with_starts(&r.sets)
            .map_err(|source| ExportError::Starts { path: file, source }),
    }
}

/// A `file:` URI (as FMI importers pass the resource location) to a path.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, ExportError> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| ExportError::NotFileUri(uri.to_string()))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("");
            if let Ok(b) = u8::from_str_radix(hex, 16) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let s = String::from_utf8(out).map_err(|_| ExportError::NotUtf8(uri.to_string()))?;
    Ok(PathBuf::from(s))
}

/// Where an instance is in FMI 2.0's Co-Simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    Failed,
}

impl Mode {
    /// When a refused set happened, for [`ExportError::NotSettable`].
    fn when_set(self) -> &'static str {
        match self {
            Mode::Instantiated => "before initialisation",
            Mode::Initialization => "in initialisation mode",
            Mode::Step => "after initialisation (only inputs can)",
            Mode::Terminated | Mode::Failed => "after the instance terminated or failed",
        }
    }
}

/// One FMU instance.
pub struct Instance {
    name: CString,
    callbacks: CallbackFunctions,
    logging_on: bool,
    spec: FmuSpec,
    values: Vec<Value>,
    mode: Mode,
    engine: Option<Engine>,
    /// Parameters changed since the engine was built.
    dirty: bool,
    stop: Option<f64>,
    time: f64,
}

/// What fmi2GetFMUstate saves.
#[derive(Clone)]
struct Snapshot {
    kind: Kind,
    values: Vec<Value>,
    mode: Mode,
    engine: Option<Engine>,
    dirty: bool,
    stop: Option<f64>,
    time: f64,
}

impl Instance {
    fn log(&self, status: Status, category: &str, msg: &str) {
        if status == OK && !self.logging_on {
            return;
        }
        let Some(logger) = self.callbacks.logger else {
            return;
        };
        let cat = CString::new(category).unwrap_or_default();
        let msg = format_safe(msg);
        // SAFETY: the importer gave this logger for this instance; every pointer
        // is a valid NUL-terminated string that outlives the call, and the
        // message has no conversion specifications (see `format_safe`).
        unsafe {
            logger(
                self.callbacks.component_environment,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                msg.as_ptr(),
            )
        }
    }

    /// Builds the engine from the current parameters if they changed.
    fn ensure_built(&mut self) -> Result<(), ExportError> {
        if self.dirty || self.engine.is_none() {
            let mut e = Engine::build(&self.spec, &self.values, self.stop)?;
            e.initial_outputs(&self.spec, &mut self.values);
            self.engine = Some(e);
            self.dirty = false;
        }
        Ok(())
    }

    fn var(&self, vr: ValueReference, want: CallType) -> Result<usize, ExportError> {
        let i = vr as usize;
        let v = self.spec.vars.get(i).ok_or(ExportError::NoVariable(vr))?;
        let ok = matches!(
            (v.ty, want),
            (VarType::Real, CallType::Real)
                | (VarType::Integer | VarType::Enum(_), CallType::Integer)
                | (VarType::Boolean, CallType::Boolean)
        );
        if ok {
            Ok(i)
        } else {
            Err(ExportError::WrongType {
                name: v.name.clone(),
                vr,
                want,
            })
        }
    }

    fn before_get(&mut self) -> Result<(), ExportError> {
        if self.mode == Mode::Initialization {
            self.ensure_built()?;
        }
        Ok(())
    }

    fn check_set(&mut self, i: usize) -> Result<(), ExportError> {
        let v = &self.spec.vars[i];
        let ok = match self.mode {
            Mode::Instantiated => v.is_settable_before_init(),
            Mode::Initialization => v.is_settable_in_init(),
            Mode::Step => v.causality == Causality::Input,
            Mode::Terminated | Mode::Failed => false,
        };
        if !ok {
            return Err(ExportError::NotSettable {
                name: v.name.clone(),
                causality: v.causality,
                variability: v.variability,
                mode: self.mode,
            });
        }
        if v.causality == Causality::Parameter {
            self.dirty = true;
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ExportError> {
        if self.mode != Mode::Step {
            return Err(ExportError::StepBeforeInitialisation);
        }
        let Some(engine) = self.engine.as_mut() else {
            return Err(ExportError::NoEngine);
        };
        let own = engine.h();
        if own.is_finite() && (h - own).abs() > 1e-9 * own {
            self.mode = Mode::Failed;
            return Err(ExportError::StepSize {
                kind: self.spec.kind,
                h: own,
                t,
                step: h,
            });
        }
        if let Err(e) = engine.step(&self.spec, &mut self.values) {
            self.mode = Mode::Failed;
            return Err(e.into());
        }
        self.time = t + h;
        Ok(())
    }
}

/// The message as a printf format with no conversions (`%` doubled): right
/// both for loggers that expand formats and for those that print it as is.
fn format_safe(msg: &str) -> CString {
    CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default()
}

fn cstr<'a>(p: FmiString) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null fmi2String arguments are NUL-terminated C strings
        // that the caller keeps alive for the duration of the call.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Runs `f` on the instance behind `c`, turning errors and panics into a
/// logged status: the one place an [`ExportError`] becomes text.
fn with(
    c: fmi2::Component,
    what: &str,
    f: impl FnOnce(&mut Instance) -> Result<Status, ExportError>,
) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi2Component handed to us was returned by
    // fmi2Instantiate (a Box<Instance>) and not yet freed; the importer calls
    // one instance from one thread at a time (FMI 2.0, 2.1.4).
    let comp = unsafe { &mut *(c as *mut Instance) };
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => {
            comp.log(ERROR, "logStatusError", &format!("{what}: {e}"));
            ERROR
        }
        Err(_) => {
            comp.mode = Mode::Failed;
            comp.log(FATAL, "logStatusError", &format!("{what}: internal error"));
            FATAL
        }
    }
}

/// The slices behind an (array, length) pair, or an error for a null array.
///
/// SAFETY (for callers): `p` must point to `n` valid elements when non-null.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], ExportError> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(ExportError::NullArray)
    } else {
        // SAFETY: guaranteed by the caller (the FMI calling convention).
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], ExportError> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(ExportError::NullArray)
    } else {
        // SAFETY: guaranteed by the caller (the FMI calling convention).
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> FmiString {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> FmiString {
    c"2.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: fmi2::Component,
    logging_on: Boolean,
    _n: usize,
    _categories: *const FmiString,
) -> Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        comp.logging_on = logging_on != FALSE;
        Ok(OK)
    })
}

fn instantiate(
    name: &str,
    fmu_type: FmiType,
    guid: &str,
    resources: Option<&str>,
    callbacks: CallbackFunctions,
    logging_on: bool,
) -> Result<Box<Instance>, ExportError> {
    if fmu_type != CO_SIMULATION {
        return Err(ExportError::NotCoSimulation(fmu_type));
    }
    let resources = resources.ok_or(ExportError::NoResourceLocation)?;
    let dir = uri_to_path(resources)?;
    let spec = spec_from_resources(&dir)?;
    let ours = spec.guid();
    if ours != guid {
        return Err(ExportError::GuidMismatch {
            given: guid.to_string(),
            ours,
        });
    }
    Ok(Box::new(Instance {
        name: CString::new(name).unwrap_or_default(),
        callbacks,
        logging_on,
        values: spec.starts(),
        spec,
        mode: Mode::Instantiated,
        engine: None,
        dirty: true,
        stop: None,
        time: 0.0,
    }))
}

#[no_mangle]
pub extern "C" fn fmi2Instantiate(
    instance_name: FmiString,
    fmu_type: FmiType,
    guid: FmiString,
    resource_location: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> fmi2::Component {
    let r = catch_unwind(|| {
        let callbacks = if functions.is_null() {
            CallbackFunctions {
                logger: None,
                allocate_memory: None,
                free_memory: None,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            }
        } else {
            // SAFETY: a non-null `functions` points to the importer's
            // fmi2CallbackFunctions; we copy it (function pointers and env).
            unsafe { *functions }
        };
        let name = cstr(instance_name).unwrap_or("instance");
        let guid = cstr(guid).unwrap_or("");
        match instantiate(
            name,
            fmu_type,
            guid,
            cstr(resource_location),
            callbacks,
            logging_on != FALSE,
        ) {
            Ok(b) => Box::into_raw(b) as fmi2::Component,
            Err(e) => {
                // Log through a throwaway instance shell so the message reaches the importer.
                if let Some(logger) = callbacks.logger {
                    let n = CString::new(name).unwrap_or_default();
                    let m = format_safe(&format!("fmi2Instantiate: {e}"));
                    // SAFETY: as in Component::log.
                    unsafe {
                        logger(
                            callbacks.component_environment,
                            n.as_ptr(),
                            ERROR,
                            c"logStatusError".as_ptr(),
                            m.as_ptr(),
                        )
                    }
                }
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: fmi2::Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and the
        // importer frees each instance once.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    });
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2::Component,
    _tolerance_defined: Boolean,
    _tolerance: Real,
    start_time: Real,
    stop_time_defined: Boolean,
    stop_time: Real,
) -> Status {
    with(c, "fmi2SetupExperiment", |comp| {
        if comp.mode != Mode::Instantiated {
            return Err(ExportError::SetupAfterInstantiation);
        }
        if start_time != 0.0 {
            comp.log(
                WARNING,
                "logStatusWarning",
                &format!("start time {start_time} s: this unit counts steps from 0 whatever the start time"),
            );
        }
        comp.time = start_time;
        comp.stop = (stop_time_defined != FALSE).then_some(stop_time - start_time);
        comp.dirty = true;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2::Component) -> Status {
    with(c, "fmi2EnterInitializationMode", |comp| {
        if comp.mode != Mode::Instantiated {
            return Err(ExportError::InitialisedTwice);
        }
        comp.mode = Mode::Initialization;
        comp.dirty = true;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2::Component) -> Status {
    with(c, "fmi2ExitInitializationMode", |comp| {
        if comp.mode != Mode::Initialization {
            return Err(ExportError::NotInitialising);
        }
        comp.ensure_built()?;
        comp.mode = Mode::Step;
        comp.log(OK, "logAll", "initialised");
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: fmi2::Component) -> Status {
    with(c, "fmi2Terminate", |comp| {
        comp.mode = Mode::Terminated;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: fmi2::Component) -> Status {
    with(c, "fmi2Reset", |comp| {
        comp.values = comp.spec.starts();
        comp.mode = Mode::Instantiated;
        comp.engine = None;
        comp.dirty = true;
        comp.stop = None;
        comp.time = 0.0;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetReal(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut Real,
) -> Status {
    with(c, "fmi2GetReal", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        comp.before_get()?;
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            *o = comp.values[comp.var(*r, CallType::Real)?].real();
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetInteger(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut Integer,
) -> Status {
    with(c, "fmi2GetInteger", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        comp.before_get()?;
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            *o = comp.values[comp.var(*r, CallType::Integer)?].int();
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetBoolean(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut Boolean,
) -> Status {
    with(c, "fmi2GetBoolean", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        comp.before_get()?;
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            *o = comp.values[comp.var(*r, CallType::Boolean)?].bool() as Boolean;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *mut FmiString,
) -> Status {
    with(c, "fmi2GetString", |_comp| {
        // SAFETY: FMI guarantees `vr` has `nvr` elements.
        let vr = unsafe { slice(vr, nvr)? };
        match vr.first() {
            None => Ok(OK),
            Some(r) => Err(ExportError::NoStringVariable(*r)),
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetReal(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const Real,
) -> Status {
    with(c, "fmi2SetReal", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, val) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        for (r, v) in vr.iter().zip(val) {
            let i = comp.var(*r, CallType::Real)?;
            comp.check_set(i)?;
            comp.values[i] = Value::Real(*v);
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetInteger(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const Integer,
) -> Status {
    with(c, "fmi2SetInteger", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, val) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        for (r, v) in vr.iter().zip(val) {
            let i = comp.var(*r, CallType::Integer)?;
            if let VarType::Enum(e) = comp.spec.vars[i].ty {
                if e.item(*v).is_none() {
                    return Err(UnitError::NotAnItem {
                        name: comp.spec.vars[i].name.clone(),
                        value: *v,
                        of: e,
                    }
                    .into());
                }
            }
            comp.check_set(i)?;
            comp.values[i] = Value::Int(*v);
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetBoolean(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const Boolean,
) -> Status {
    with(c, "fmi2SetBoolean", |comp| {
        // SAFETY: FMI guarantees `vr` and `value` have `nvr` elements.
        let (vr, val) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        for (r, v) in vr.iter().zip(val) {
            let i = comp.var(*r, CallType::Boolean)?;
            comp.check_set(i)?;
            comp.values[i] = Value::Bool(*v != FALSE);
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: fmi2::Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *const FmiString,
) -> Status {
    with(c, "fmi2SetString", |_comp| {
        // SAFETY: FMI guarantees `vr` has `nvr` elements.
        let vr = unsafe { slice(vr, nvr)? };
        match vr.first() {
            None => Ok(OK),
            Some(r) => Err(ExportError::NoStringVariable(*r)),
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: fmi2::Component, state: *mut FmuState) -> Status {
    with(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return Err(ExportError::NullStatePointer);
        }
        let snap = Snapshot {
            kind: comp.spec.kind,
            values: comp.values.clone(),
            mode: comp.mode,
            engine: comp.engine.clone(),
            dirty: comp.dirty,
            stop: comp.stop,
            time: comp.time,
        };
        // SAFETY: `state` is non-null and points to the importer's fmi2FMUstate
        // slot; if it holds a state of ours we reuse (overwrite) it.
        unsafe {
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Snapshot));
            }
            *state = Box::into_raw(Box::new(snap)) as FmuState;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: fmi2::Component, state: FmuState) -> Status {
    with(c, "fmi2SetFMUstate", |comp| {
        if state.is_null() {
            return Err(ExportError::NullState);
        }
        // SAFETY: a non-null state given back to us came from fmi2GetFMUstate.
        let snap = unsafe { &*(state as *const Snapshot) };
        if snap.kind != comp.spec.kind {
            return Err(ExportError::StateOfOtherKind {
                state: snap.kind,
                unit: comp.spec.kind,
            });
        }
        comp.values = snap.values.clone();
        comp.mode = snap.mode;
        comp.engine = snap.engine.clone();
        comp.dirty = snap.dirty;
        comp.stop = snap.stop;
        comp.time = snap.time;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2FreeFMUstate(c: fmi2::Component, state: *mut FmuState) -> Status {
    with(c, "fmi2FreeFMUstate", |_comp| {
        if state.is_null() {
            return Ok(OK);
        }
        // SAFETY: `state` points to a slot holding null or a state from fmi2GetFMUstate.
        unsafe {
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Snapshot));
                *state = std::ptr::null_mut();
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2::Component,
    _state: FmuState,
    _size: *mut usize,
) -> Status {
    with(c, "fmi2SerializedFMUstateSize", |_| {
        Err(ExportError::Unsupported(Capability::SerializeState))
    })
}

#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: fmi2::Component,
    _state: FmuState,
    _bytes: *mut Byte,
    _size: usize,
) -> Status {
    with(c, "fmi2SerializeFMUstate", |_| {
        Err(ExportError::Unsupported(Capability::SerializeState))
    })
}

#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2::Component,
    _bytes: *const Byte,
    _size: usize,
    _state: *mut FmuState,
) -> Status {
    with(c, "fmi2DeSerializeFMUstate", |_| {
        Err(ExportError::Unsupported(Capability::SerializeState))
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2::Component,
    _unknown: *const ValueReference,
    _nu: usize,
    _known: *const ValueReference,
    _nk: usize,
    _dv_known: *const Real,
    _dv_unknown: *mut Real,
) -> Status {
    with(c, "fmi2GetDirectionalDerivative", |_| {
        Err(ExportError::Unsupported(Capability::DirectionalDerivative))
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2::Component,
    _vr: *const ValueReference,
    _nvr: usize,
    _order: *const Integer,
    _value: *const Real,
) -> Status {
    with(c, "fmi2SetRealInputDerivatives", |_| {
        Err(ExportError::Unsupported(Capability::InterpolateInputs))
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2::Component,
    _vr: *const ValueReference,
    _nvr: usize,
    _order: *const Integer,
    _value: *mut Real,
) -> Status {
    with(c, "fmi2GetRealOutputDerivatives", |_| {
        Err(ExportError::Unsupported(Capability::OutputDerivatives))
    })
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: fmi2::Component,
    current_communication_point: Real,
    communication_step_size: Real,
    _no_set_prior: Boolean,
) -> Status {
    with(c, "fmi2DoStep", |comp| {
        comp.do_step(current_communication_point, communication_step_size)?;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: fmi2::Component) -> Status {
    with(c, "fmi2CancelStep", |_| Err(ExportError::NoStepToCancel))
}

#[no_mangle]
pub extern "C" fn fmi2GetStatus(
    c: fmi2::Component,
    _kind: StatusKind,
    value: *mut Status,
) -> Status {
    with(c, "fmi2GetStatus", |_| {
        if !value.is_null() {
            // SAFETY: non-null out pointer from the importer.
            unsafe { *value = OK };
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(
    c: fmi2::Component,
    kind: StatusKind,
    value: *mut Real,
) -> Status {
    with(c, "fmi2GetRealStatus", |comp| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: non-null out pointer from the importer.
        unsafe { *value = comp.time };
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(
    c: fmi2::Component,
    _kind: StatusKind,
    _value: *mut Integer,
) -> Status {
    with(c, "fmi2GetIntegerStatus", |_| Ok(DISCARD))
}

#[no_mangle]
pub extern "C" fn fmi2GetBooleanStatus(
    c: fmi2::Component,
    kind: StatusKind,
    value: *mut Boolean,
) -> Status {
    with(c, "fmi2GetBooleanStatus", |_| {
        if kind != TERMINATED || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: non-null out pointer from the importer.
        unsafe { *value = FALSE };
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: fmi2::Component,
    _kind: StatusKind,
    _value: *mut FmiString,
) -> Status {
    with(c, "fmi2GetStringStatus", |_| Ok(DISCARD))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_the_ones_importers_see() {
        assert_eq!(
            uri_to_path("http://example.org/r").unwrap_err().to_string(),
            "the resource location `http://example.org/r` is not a file: URI"
        );
        let e = ExportError::GuidMismatch {
            given: "{a}".into(),
            ours: "{b}".into(),
        };
        assert_eq!(
            e.to_string(),
            "GUID mismatch: the importer passed {a}, the FMU's resources give {b} (modelDescription.xml and resources/ come from different FMUs)"
        );
        let step = |kind| ExportError::StepSize {
            kind,
            h: 0.1,
            t: 2.5,
            step: 0.05,
        };
        assert_eq!(
            step(Kind::Attack).to_string(),
            "this unit advances by h = 0.1 s (the step_size parameter) at every step, but fmi2DoStep was called at t = 2.5 with a step of 0.05 s; use a fixed communication step of 0.1 s (or change the step_size parameter)"
        );
        assert_eq!(
            step(Kind::Platoon).to_string(),
            "this unit advances by h = 0.1 s (the scenario's h) at every step, but fmi2DoStep was called at t = 2.5 with a step of 0.05 s; use a fixed communication step of 0.1 s (or change the scenario's h)"
        );
        let set = |mode| ExportError::NotSettable {
            name: "attack_value".into(),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            mode,
        };
        assert_eq!(
            set(Mode::Step).to_string(),
            "variable `attack_value` (parameter fixed) cannot be set after initialisation (only inputs can)"
        );
        assert_eq!(
            set(Mode::Terminated).to_string(),
            "variable `attack_value` (parameter fixed) cannot be set after the instance terminated or failed"
        );
        let wrong = ExportError::WrongType {
            name: "kind".into(),
            vr: 5,
            want: CallType::Boolean,
        };
        assert_eq!(
            wrong.to_string(),
            "variable `kind` (value reference 5) is not of type Boolean"
        );
        let item: ExportError = UnitError::NotAnItem {
            name: "kind".into(),
            value: 7,
            of: &spec::ATTACK_KIND,
        }
        .into();
        assert_eq!(
            item.to_string(),
            "kind = 7 is not one of 0 = none, 1 = permanent, 2 = periodic, 3 = window"
        );
        assert_eq!(
            ExportError::Unsupported(Capability::OutputDerivatives).to_string(),
            "not supported (maxOutputDerivativeOrder = 0)"
        );
    }

    #[test]
    fn unreadable_resources_carry_their_file() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(RESOURCE_FILE);
        match spec_from_resources(dir.path()) {
            Err(ExportError::Read { path, source }) => {
                assert_eq!(path, file);
                assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
            }
            other => panic!("{other:?}"),
        }
        std::fs::write(&file, r#"{"kind": "car", "sets": [["no_such", "1"]]}"#).unwrap();
        let e = spec_from_resources(dir.path()).unwrap_err();
        let ExportError::Starts { path, source } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(path, &file);
        assert!(matches!(source, StartError::NoParameter { name, .. } if name == "no_such"));
        assert_eq!(e.to_string(), format!("{}: {source}", file.display()));
        std::fs::write(&file, r#"{"kind": "platoon"}"#).unwrap();
        let e = spec_from_resources(dir.path()).unwrap_err();
        let ExportError::Read { path, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(path, &dir.path().join("scenario.toml"));
        assert!(e
            .to_string()
            .starts_with(&format!("cannot read {}: ", path.display())));
    }
}
