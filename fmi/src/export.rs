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

use crate::spec::{self, Causality, FmuSpec, Kind, Value, VarType};
use crate::units::Engine;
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

/// Reads the spec an FMU was generated from, out of its resources folder.
pub fn spec_from_resources(dir: &Path) -> Result<FmuSpec, String> {
    let file = dir.join(RESOURCE_FILE);
    let text = std::fs::read_to_string(&file)
        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let r: Resource =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    match r.kind {
        Kind::Platoon => {
            let name = r.scenario.as_deref().unwrap_or("scenario.toml");
            let path = dir.join(name);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            spec::platoon(spec::ScenarioSource {
                source: r.source.unwrap_or_else(|| name.to_string()),
                text,
                sets: r.sets,
            })
            .map_err(|e| e.to_string())
        }
        k => spec::unit(k)
            .ok_or_else(|| "internal: unit without a spec".to_string())?
            .with_starts(&r.sets)
            .map_err(|e| format!("{}: {e}", file.display())),
    }
}

/// A `file:` URI (as FMI importers pass the resource location) to a path.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| format!("the resource location `{uri}` is not a file: URI"))?;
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
    let s = String::from_utf8(out).map_err(|_| format!("`{uri}` is not UTF-8"))?;
    Ok(PathBuf::from(s))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    Failed,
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
    fn ensure_built(&mut self) -> Result<(), String> {
        if self.dirty || self.engine.is_none() {
            let mut e =
                Engine::build(&self.spec, &self.values, self.stop).map_err(|e| e.to_string())?;
            e.initial_outputs(&self.spec, &mut self.values);
            self.engine = Some(e);
            self.dirty = false;
        }
        Ok(())
    }

    fn var(&self, vr: ValueReference, want: &str) -> Result<usize, String> {
        let i = vr as usize;
        let v = self
            .spec
            .vars
            .get(i)
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        let ok = matches!(
            (v.ty, want),
            (VarType::Real, "Real")
                | (VarType::Integer | VarType::Enum(_), "Integer")
                | (VarType::Boolean, "Boolean")
        );
        if ok {
            Ok(i)
        } else {
            Err(format!(
                "variable `{}` (value reference {vr}) is not of type {want}",
                v.name
            ))
        }
    }

    fn before_get(&mut self) -> Result<(), String> {
        if self.mode == Mode::Initialization {
            self.ensure_built()?;
        }
        Ok(())
    }

    fn check_set(&mut self, i: usize) -> Result<(), String> {
        let v = &self.spec.vars[i];
        let ok = match self.mode {
            Mode::Instantiated => v.is_settable_before_init(),
            Mode::Initialization => v.is_settable_in_init(),
            Mode::Step => v.causality == Causality::Input,
            Mode::Terminated | Mode::Failed => false,
        };
        if !ok {
            return Err(format!(
                "variable `{}` ({} {}) cannot be set {}",
                v.name,
                v.causality.name(),
                v.variability.name(),
                match self.mode {
                    Mode::Instantiated => "before initialisation",
                    Mode::Initialization => "in initialisation mode",
                    Mode::Step => "after initialisation (only inputs can)",
                    _ => "after the instance terminated or failed",
                }
            ));
        }
        if v.causality == Causality::Parameter {
            self.dirty = true;
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if self.mode != Mode::Step {
            return Err("fmi2DoStep before fmi2ExitInitializationMode".into());
        }
        let Some(engine) = self.engine.as_mut() else {
            return Err("internal: no engine after initialisation".into());
        };
        let own = engine.h();
        if own.is_finite() && (h - own).abs() > 1e-9 * own {
            self.mode = Mode::Failed;
            let fix = if self.spec.kind == Kind::Platoon {
                "the scenario's h"
            } else {
                "the step_size parameter"
            };
            return Err(format!(
                "this unit advances by h = {own} s ({fix}) at every step, but fmi2DoStep was called at t = {t} with a step of {h} s; use a fixed communication step of {own} s (or change {fix})"
            ));
        }
        if let Err(e) = engine.step(&self.spec, &mut self.values) {
            self.mode = Mode::Failed;
            return Err(e.to_string());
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

/// Runs `f` on the instance behind `c`, turning errors and panics into a logged status.
fn with(
    c: fmi2::Component,
    what: &str,
    f: impl FnOnce(&mut Instance) -> Result<Status, String>,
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
        Ok(Err(msg)) => {
            comp.log(ERROR, "logStatusError", &format!("{what}: {msg}"));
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
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err("null array".into())
    } else {
        // SAFETY: guaranteed by the caller (the FMI calling convention).
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err("null array".into())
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
) -> Result<Box<Instance>, String> {
    if fmu_type != CO_SIMULATION {
        return Err("this FMU supports Co-Simulation only (fmi2CoSimulation)".into());
    }
    let resources = resources
        .ok_or("no resource location given (this FMU reads its unit kind from resources/)")?;
    let dir = uri_to_path(resources)?;
    let spec = spec_from_resources(&dir)?;
    let ours = spec.guid();
    if ours != guid {
        return Err(format!(
            "GUID mismatch: the importer passed {guid}, the FMU's resources give {ours} (modelDescription.xml and resources/ come from different FMUs)"
        ));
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
            Err(msg) => {
                // Log through a throwaway instance shell so the message reaches the importer.
                if let Some(logger) = callbacks.logger {
                    let n = CString::new(name).unwrap_or_default();
                    let m = format_safe(&format!("fmi2Instantiate: {msg}"));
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
            return Err("only allowed before initialisation".into());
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
            return Err("only allowed once, after fmi2Instantiate".into());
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
            return Err("not in initialisation mode".into());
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
            *o = comp.values[comp.var(*r, "Real")?].real();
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
            *o = comp.values[comp.var(*r, "Integer")?].int();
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
            *o = comp.values[comp.var(*r, "Boolean")?].bool() as Boolean;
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
            Some(r) => Err(format!("no String variable has value reference {r}")),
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
            let i = comp.var(*r, "Real")?;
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
            let i = comp.var(*r, "Integer")?;
            if let VarType::Enum(e) = comp.spec.vars[i].ty {
                if e.item(*v).is_none() {
                    let items: Vec<String> = e
                        .items
                        .iter()
                        .map(|i| format!("{} = {}", i.1, i.0))
                        .collect();
                    return Err(format!(
                        "{} = {v} is not one of {}",
                        comp.spec.vars[i].name,
                        items.join(", ")
                    ));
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
            let i = comp.var(*r, "Boolean")?;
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
            Some(r) => Err(format!("no String variable has value reference {r}")),
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: fmi2::Component, state: *mut FmuState) -> Status {
    with(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return Err("null state pointer".into());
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
            return Err("null state".into());
        }
        // SAFETY: a non-null state given back to us came from fmi2GetFMUstate.
        let snap = unsafe { &*(state as *const Snapshot) };
        if snap.kind != comp.spec.kind {
            return Err("the state belongs to another kind of unit".into());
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
        Err("not supported (canSerializeFMUstate = false)".into())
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
        Err("not supported (canSerializeFMUstate = false)".into())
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
        Err("not supported (canSerializeFMUstate = false)".into())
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
        Err("not supported (providesDirectionalDerivative = false)".into())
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
        Err("not supported (canInterpolateInputs = false)".into())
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
        Err("not supported (maxOutputDerivativeOrder = 0)".into())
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
    with(c, "fmi2CancelStep", |_| {
        Err("no asynchronous step to cancel".into())
    })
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
