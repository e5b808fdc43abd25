//! The exported C API called directly (the same code the FMU binary runs):
//! independent instances in one process, state machine and bad-input errors,
//! FMU state save/restore, and modelDescription.xml read back.

use platoon_fmi::export::*;
use platoon_fmi::fmi2::{self, CallbackFunctions, ERROR, OK};
use platoon_fmi::import::fmu::ModelDescription;
use platoon_fmi::spec::{self, Kind};
use platoon_model::attack::{AttackKind, AttackSemantics, Automaton, Timing};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: i32,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU passes a NUL-terminated message valid for the call.
    let m = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(m);
}

fn callbacks() -> CallbackFunctions {
    let plain: fmi2::PlainLoggerFn = logger;
    CallbackFunctions {
        // SAFETY: same pointer size and fixed arguments; see fmi2::PlainLoggerFn.
        logger: Some(unsafe { std::mem::transmute::<fmi2::PlainLoggerFn, fmi2::LoggerFn>(plain) }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

/// A resources folder for a unit kind, as `platoon fmu` writes it.
fn resources(kind: Kind) -> (tempfile::TempDir, CString) {
    let dir = tempfile::tempdir().unwrap();
    let r = Resource {
        kind,
        scenario: None,
        source: None,
        sets: vec![],
    };
    std::fs::write(
        dir.path().join(RESOURCE_FILE),
        serde_json::to_string(&r).unwrap(),
    )
    .unwrap();
    let uri = CString::new(format!("file://{}", dir.path().display())).unwrap();
    (dir, uri)
}

fn instantiate(name: &str, guid: &str, uri: &CString, cb: &CallbackFunctions) -> fmi2::Component {
    instantiate_as(fmi2::CO_SIMULATION, name, guid, uri.as_ptr(), cb)
}

/// `fmi2Instantiate` of any FMU type, with any resource location (null too).
fn instantiate_as(
    ty: fmi2::FmiType,
    name: &str,
    guid: &str,
    uri: fmi2::FmiString,
    cb: &CallbackFunctions,
) -> fmi2::Component {
    let n = CString::new(name).unwrap();
    let g = CString::new(guid).unwrap();
    fmi2Instantiate(n.as_ptr(), ty, g.as_ptr(), uri, cb, 0, 0)
}

fn vr(name: &str) -> u32 {
    spec::attack().index(name).unwrap() as u32
}

fn set_real(c: fmi2::Component, name: &str, v: f64) -> i32 {
    fmi2SetReal(c, &vr(name), 1, &v)
}

fn get_real(c: fmi2::Component, name: &str) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(fmi2GetReal(c, &vr(name), 1, &mut v), OK);
    v
}

#[test]
fn two_attack_instances_in_one_process_are_independent() {
    let cb = callbacks();
    let (_dir, uri) = resources(Kind::Attack);
    let guid = spec::attack().guid();
    let a = instantiate("a", &guid, &uri, &cb);
    let b = instantiate("b", &guid, &uri, &cb);
    assert!(!a.is_null() && !b.is_null() && a != b);
    assert_eq!(set_real(a, "attack_value", 1.0), OK);
    assert_eq!(set_real(a, "attack_time", 0.0), OK);
    assert_eq!(set_real(b, "attack_value", 100.0), OK);
    assert_eq!(set_real(b, "attack_time", 1.0), OK);
    assert_eq!(fmi2SetInteger(b, &vr("kind"), 1, &2), OK);
    for c in [a, b] {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 10.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(get_real(c, "output"), 0.0);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }
    let timing = |kind, t| Timing {
        kind,
        semantics: AttackSemantics::AuthorsFmu,
        attack_time: t,
        period: 1.5,
        end: 100.0,
        h: 0.1,
    };
    let mut ta = Automaton::new(timing(AttackKind::Permanent, 0.0));
    let mut tb = Automaton::new(timing(AttackKind::Periodic, 1.0));
    let mut saved: fmi2::FmuState = std::ptr::null_mut();
    let mut replay = vec![];
    for k in 0..100 {
        let input = k as f64 * 0.5;
        for c in [a, b] {
            assert_eq!(set_real(c, "input", input), OK);
        }
        // Interleaved steps of the two instances.
        assert_eq!(fmi2DoStep(b, k as f64 * 0.1, 0.1, 1), OK);
        assert_eq!(fmi2DoStep(a, k as f64 * 0.1, 0.1, 1), OK);
        let ea = input + if ta.tick() { 1.0 } else { 0.0 };
        let eb = input + if tb.tick() { 100.0 } else { 0.0 };
        assert_eq!(get_real(a, "output"), ea, "a at step {k}");
        assert_eq!(get_real(b, "output"), eb, "b at step {k}");
        if k == 40 {
            assert_eq!(fmi2GetFMUstate(b, &mut saved), OK);
        }
        if k > 40 && k <= 60 {
            replay.push(eb);
        }
    }
    // Restore b to step 40 and redo 41..=60: the same outputs.
    assert_eq!(fmi2SetFMUstate(b, saved), OK);
    for (i, k) in (41..=60).enumerate() {
        assert_eq!(set_real(b, "input", k as f64 * 0.5), OK);
        assert_eq!(fmi2DoStep(b, k as f64 * 0.1, 0.1, 1), OK);
        assert_eq!(get_real(b, "output"), replay[i], "replayed step {k}");
    }
    assert_eq!(fmi2FreeFMUstate(b, &mut saved), OK);
    assert!(saved.is_null());
    for c in [a, b] {
        assert_eq!(fmi2Terminate(c), OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn bad_calls_return_errors_with_messages() {
    let cb = callbacks();
    let (_dir, uri) = resources(Kind::Attack);
    // Wrong GUID: no instance, and a message saying why.
    let c = instantiate("x", "{00000000-0000-0000-0000-000000000000}", &uri, &cb);
    assert!(c.is_null());
    assert!(LOG
        .lock()
        .unwrap()
        .iter()
        .any(|m| m.contains("GUID mismatch")));
    // Wrong kind of FMU: Model Exchange.
    let guid = spec::attack().guid();
    let me = instantiate_as(fmi2::MODEL_EXCHANGE, "me", &guid, uri.as_ptr(), &cb);
    assert!(me.is_null());

    let c = instantiate("x", &spec::attack().guid(), &uri, &cb);
    assert!(!c.is_null());
    // Not an item of the enumeration.
    assert_eq!(fmi2SetInteger(c, &vr("kind"), 1, &7), ERROR);
    assert!(LOG
        .lock()
        .unwrap()
        .iter()
        .any(|m| m.contains("kind = 7 is not one of")));
    // A Real through the Integer call, an unknown value reference, null arrays.
    assert_eq!(fmi2SetInteger(c, &vr("attack_value"), 1, &1), ERROR);
    let mut v = 0.0;
    assert_eq!(fmi2GetReal(c, &999, 1, &mut v), ERROR);
    assert_eq!(fmi2GetReal(c, std::ptr::null(), 1, &mut v), ERROR);
    assert_eq!(
        fmi2GetReal(std::ptr::null_mut(), &vr("output"), 1, &mut v),
        ERROR
    );
    // State machine: no step before initialisation; no output set after it.
    assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ERROR);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    assert_eq!(set_real(c, "output", 3.0), ERROR);
    assert_eq!(set_real(c, "attack_value", 3.0), ERROR);
    // A communication step other than step_size.
    assert_eq!(fmi2DoStep(c, 0.0, 0.05, 1), ERROR);
    assert!(LOG.lock().unwrap().iter().any(|m| m.contains("step_size")));
    fmi2FreeInstance(c);
    fmi2FreeInstance(std::ptr::null_mut());
}

#[test]
fn model_descriptions_read_back() {
    for kind in [Kind::Attack, Kind::Leader, Kind::Car, Kind::Cacc] {
        let spec = spec::unit(kind).unwrap();
        let xml = platoon_fmi::xml::model_description(&spec, kind.identifier());
        let md = ModelDescription::parse(&xml, kind.name()).unwrap();
        assert_eq!(md.guid, spec.guid());
        assert_eq!(md.model_identifier, kind.identifier());
        assert_eq!(md.vars.len(), spec.vars.len());
        for (i, v) in md.vars.iter().enumerate() {
            assert_eq!(v.vr as usize, i);
            assert_eq!(v.name, spec.vars[i].name);
        }
        // The authors' Attack FMU ports and parameters are all there.
        if kind == Kind::Attack {
            for n in [
                "input",
                "output",
                "attack_time",
                "attack_value",
                "step_size",
            ] {
                assert!(md.var(n).is_some(), "{n}");
            }
            assert_eq!(md.var("output").unwrap().causality, "output");
        }
    }
    // GUIDs differ between kinds and are well formed.
    let g: Vec<String> = [Kind::Attack, Kind::Leader, Kind::Car, Kind::Cacc]
        .iter()
        .map(|k| spec::unit(*k).unwrap().guid())
        .collect();
    for (i, a) in g.iter().enumerate() {
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
        assert!(g[i + 1..].iter().all(|b| b != a));
    }
}

#[test]
fn resource_uris_and_variable_names() {
    assert_eq!(
        uri_to_path("file:///tmp/a%20b/resources").unwrap(),
        std::path::PathBuf::from("/tmp/a b/resources")
    );
    assert_eq!(
        uri_to_path("file:/tmp/x").unwrap(),
        std::path::PathBuf::from("/tmp/x")
    );
    assert_eq!(
        uri_to_path("http://example.org/x").unwrap_err().to_string(),
        "the resource location `http://example.org/x` is not a file: URI"
    );
    assert_eq!(
        uri_to_path("file:///tmp/%FF").unwrap_err().to_string(),
        "`file:///tmp/%FF` is not UTF-8"
    );
    assert_eq!(spec::structured_name("attack1.output"), "attack1.output");
    assert_eq!(
        spec::structured_name("my-attack.output"),
        "'my-attack'.output"
    );
}

/// Whether the logger received exactly `message`.
fn logged(message: &str) -> bool {
    LOG.lock().unwrap().iter().any(|m| m == message)
}

fn assert_logged(message: &str) {
    assert!(
        logged(message),
        "not logged: {message:?}\nlogged: {:#?}",
        LOG.lock().unwrap()
    );
}

/// The C boundary logs `{call}: {error}`; these are the exact texts importers see.
#[test]
fn logged_error_messages_are_exact() {
    let cb = callbacks();
    let (dir, uri) = resources(Kind::Attack);
    let guid = spec::attack().guid();
    let zero = "{00000000-0000-0000-0000-000000000000}";
    assert!(instantiate("x", zero, &uri, &cb).is_null());
    assert_logged(&format!(
        "fmi2Instantiate: GUID mismatch: the importer passed {zero}, the FMU's resources give {guid} (modelDescription.xml and resources/ come from different FMUs)"
    ));
    let http = CString::new("http://example.org/x").unwrap();
    assert!(instantiate("x", &guid, &http, &cb).is_null());
    assert_logged(
        "fmi2Instantiate: the resource location `http://example.org/x` is not a file: URI",
    );
    let me = instantiate_as(fmi2::MODEL_EXCHANGE, "x", &guid, uri.as_ptr(), &cb);
    assert!(me.is_null());
    assert_logged("fmi2Instantiate: this FMU supports Co-Simulation only (fmi2CoSimulation)");
    let none = instantiate_as(fmi2::CO_SIMULATION, "x", &guid, std::ptr::null(), &cb);
    assert!(none.is_null());
    assert_logged(
        "fmi2Instantiate: no resource location given (this FMU reads its unit kind from resources/)",
    );

    // Unreadable and malformed resources, and start values that do not fit.
    let empty = tempfile::tempdir().unwrap();
    let empty_uri = CString::new(format!("file://{}", empty.path().display())).unwrap();
    assert!(instantiate("x", &guid, &empty_uri, &cb).is_null());
    let file = empty.path().join(RESOURCE_FILE);
    let io = std::fs::read_to_string(&file).unwrap_err();
    assert_logged(&format!(
        "fmi2Instantiate: cannot read {}: {io}",
        file.display()
    ));
    std::fs::write(&file, "{").unwrap();
    assert!(instantiate("x", &guid, &empty_uri, &cb).is_null());
    let json = serde_json::from_str::<Resource>("{").unwrap_err();
    assert_logged(&format!("fmi2Instantiate: {}: {json}", file.display()));
    let sets = vec![("nope".to_string(), "1".to_string())];
    let r = Resource {
        kind: Kind::Attack,
        scenario: None,
        source: None,
        sets: sets.clone(),
    };
    std::fs::write(&file, serde_json::to_string(&r).unwrap()).unwrap();
    assert!(instantiate("x", &guid, &empty_uri, &cb).is_null());
    let start = spec::attack().with_starts(&sets).unwrap_err();
    assert_logged(&format!("fmi2Instantiate: {}: {start}", file.display()));

    let c = instantiate("x", &guid, &uri, &cb);
    assert!(!c.is_null());
    assert_eq!(fmi2SetBoolean(c, &vr("active"), 1, &1), ERROR);
    assert_logged(
        "fmi2SetBoolean: variable `active` (local discrete) cannot be set before initialisation",
    );
    assert_eq!(fmi2SetInteger(c, &vr("kind"), 1, &7), ERROR);
    assert_logged(
        "fmi2SetInteger: kind = 7 is not one of 0 = none, 1 = permanent, 2 = periodic, 3 = window",
    );
    assert_eq!(fmi2SetInteger(c, &vr("attack_value"), 1, &1), ERROR);
    assert_logged(&format!(
        "fmi2SetInteger: variable `attack_value` (value reference {}) is not of type Integer",
        vr("attack_value")
    ));
    let mut v = 0.0;
    assert_eq!(fmi2GetReal(c, &999, 1, &mut v), ERROR);
    assert_logged("fmi2GetReal: no variable has value reference 999");
    assert_eq!(fmi2GetReal(c, std::ptr::null(), 1, &mut v), ERROR);
    assert_logged("fmi2GetReal: null array");
    assert_eq!(fmi2SetString(c, &0, 1, std::ptr::null()), ERROR);
    assert_logged("fmi2SetString: no String variable has value reference 0");
    assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ERROR);
    assert_logged("fmi2DoStep: fmi2DoStep before fmi2ExitInitializationMode");
    assert_eq!(fmi2ExitInitializationMode(c), ERROR);
    assert_logged("fmi2ExitInitializationMode: not in initialisation mode");
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2EnterInitializationMode(c), ERROR);
    assert_logged("fmi2EnterInitializationMode: only allowed once, after fmi2Instantiate");
    assert_eq!(set_real(c, "output", 1.0), ERROR);
    assert_logged(
        "fmi2SetReal: variable `output` (output continuous) cannot be set in initialisation mode",
    );
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
    assert_logged("fmi2SetupExperiment: only allowed before initialisation");
    assert_eq!(set_real(c, "attack_value", 3.0), ERROR);
    assert_logged(
        "fmi2SetReal: variable `attack_value` (parameter fixed) cannot be set after initialisation (only inputs can)",
    );
    assert_eq!(fmi2DoStep(c, 0.0, 0.05, 1), ERROR);
    assert_logged(
        "fmi2DoStep: this unit advances by h = 0.1 s (the step_size parameter) at every step, but fmi2DoStep was called at t = 0 with a step of 0.05 s; use a fixed communication step of 0.1 s (or change the step_size parameter)",
    );
    assert_eq!(set_real(c, "input", 3.0), ERROR);
    assert_logged(
        "fmi2SetReal: variable `input` (input continuous) cannot be set after the instance terminated or failed",
    );
    assert_eq!(fmi2GetFMUstate(c, std::ptr::null_mut()), ERROR);
    assert_logged("fmi2GetFMUstate: null state pointer");
    assert_eq!(fmi2SetFMUstate(c, std::ptr::null_mut()), ERROR);
    assert_logged("fmi2SetFMUstate: null state");
    let mut size = 0;
    assert_eq!(
        fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), &mut size),
        ERROR
    );
    assert_logged("fmi2SerializedFMUstateSize: not supported (canSerializeFMUstate = false)");
    assert_eq!(
        fmi2GetDirectionalDerivative(
            c,
            std::ptr::null(),
            0,
            std::ptr::null(),
            0,
            std::ptr::null(),
            std::ptr::null_mut()
        ),
        ERROR
    );
    assert_logged(
        "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative = false)",
    );
    assert_eq!(fmi2CancelStep(c), ERROR);
    assert_logged("fmi2CancelStep: no asynchronous step to cancel");
    fmi2FreeInstance(c);

    // A state of another kind of unit.
    let (_ldir, luri) = resources(Kind::Leader);
    let l = instantiate("l", &spec::leader().guid(), &luri, &cb);
    let a = instantiate("a", &guid, &uri, &cb);
    assert!(!l.is_null() && !a.is_null());
    let mut saved: fmi2::FmuState = std::ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(l, &mut saved), OK);
    assert_eq!(fmi2SetFMUstate(a, saved), ERROR);
    assert_logged("fmi2SetFMUstate: the state belongs to another kind of unit");
    assert_eq!(fmi2FreeFMUstate(l, &mut saved), OK);
    fmi2FreeInstance(l);
    fmi2FreeInstance(a);
    drop(dir);
}
