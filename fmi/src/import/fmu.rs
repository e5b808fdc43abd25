//! Loading one FMI 2.0 Co-Simulation FMU: its modelDescription.xml, its Linux
//! binary (each instance from its own extracted copy, so instances never share
//! a library's globals), and its C API.

use crate::fmi2::{self, *};
use crate::Error;
use std::collections::HashMap;
use std::ffi::{c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum VarKind {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarKind {
    pub fn name(self) -> &'static str {
        match self {
            VarKind::Real => "Real",
            VarKind::Integer => "Integer",
            VarKind::Boolean => "Boolean",
            VarKind::String => "String",
            VarKind::Enumeration => "Enumeration",
        }
    }
    /// Integer and Enumeration travel through fmi2Get/SetInteger alike.
    pub fn wire(self) -> VarKind {
        if self == VarKind::Enumeration {
            VarKind::Integer
        } else {
            self
        }
    }
}

#[derive(Clone, Debug)]
pub struct ScalarVar {
    pub name: String,
    pub vr: u32,
    pub kind: VarKind,
    pub causality: String,
    pub variability: String,
    /// The `initial` attribute, when given.
    pub initial: Option<String>,
    pub start: Option<String>,
}

/// What the importer needs from modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub guid: String,
    pub model_identifier: String,
    pub generation_tool: String,
    pub vars: Vec<ScalarVar>,
    pub by_name: HashMap<String, usize>,
    pub default_step: Option<f64>,
}

impl ModelDescription {
    pub fn parse(text: &str, what: &str) -> Result<ModelDescription, Error> {
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            Error::new(
                format!("{what}: modelDescription.xml is not valid XML: {e}"),
                None,
            )
        })?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(Error::new(
                format!("{what}: modelDescription.xml has no fmiModelDescription"),
                None,
            ));
        }
        let version = root.attribute("fmiVersion").unwrap_or("");
        if version != "2.0" {
            return Err(Error::new(
                format!("{what} is an FMI {version} FMU; `platoon cosim` runs FMI 2.0 Co-Simulation FMUs"),
                None,
            ));
        }
        let cs = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .ok_or_else(|| {
                Error::new(
                    format!("{what} has no CoSimulation interface (Model Exchange only?)"),
                    Some("export it as a Co-Simulation FMU".to_string()),
                )
            })?;
        let model_identifier = cs
            .attribute("modelIdentifier")
            .ok_or_else(|| {
                Error::new(format!("{what}: CoSimulation has no modelIdentifier"), None)
            })?
            .to_string();
        let default_step = root
            .children()
            .find(|n| n.has_tag_name("DefaultExperiment"))
            .and_then(|d| d.attribute("stepSize"))
            .and_then(|s| s.trim().parse().ok());
        let mut vars = Vec::new();
        let mut by_name = HashMap::new();
        if let Some(mv) = root.children().find(|n| n.has_tag_name("ModelVariables")) {
            for sv in mv.children().filter(|n| n.has_tag_name("ScalarVariable")) {
                let name = sv.attribute("name").unwrap_or("").to_string();
                let vr = sv
                    .attribute("valueReference")
                    .and_then(|v| v.trim().parse::<u32>().ok())
                    .ok_or_else(|| {
                        Error::new(
                            format!("{what}: variable `{name}` has no valid valueReference"),
                            None,
                        )
                    })?;
                let Some(ty) = sv.children().find(|n| n.is_element()) else {
                    return Err(Error::new(
                        format!("{what}: variable `{name}` has no type element"),
                        None,
                    ));
                };
                let kind = match ty.tag_name().name() {
                    "Real" => VarKind::Real,
                    "Integer" => VarKind::Integer,
                    "Boolean" => VarKind::Boolean,
                    "String" => VarKind::String,
                    "Enumeration" => VarKind::Enumeration,
                    other => {
                        return Err(Error::new(
                            format!("{what}: variable `{name}` has unknown type {other}"),
                            None,
                        ))
                    }
                };
                by_name.insert(name.clone(), vars.len());
                vars.push(ScalarVar {
                    name,
                    vr,
                    kind,
                    causality: sv.attribute("causality").unwrap_or("local").to_string(),
                    variability: sv
                        .attribute("variability")
                        .unwrap_or("continuous")
                        .to_string(),
                    initial: sv.attribute("initial").map(str::to_string),
                    start: ty.attribute("start").map(str::to_string),
                });
            }
        }
        Ok(ModelDescription {
            model_name: root.attribute("modelName").unwrap_or("").to_string(),
            guid: root.attribute("guid").unwrap_or("").to_string(),
            model_identifier,
            generation_tool: root.attribute("generationTool").unwrap_or("").to_string(),
            vars,
            by_name,
            default_step,
        })
    }

    pub fn var(&self, name: &str) -> Option<&ScalarVar> {
        self.by_name.get(name).map(|&i| &self.vars[i])
    }
}

type InstantiateFn = unsafe extern "C" fn(
    FmiString,
    FmiType,
    FmiString,
    FmiString,
    *const ImporterCallbacks,
    Boolean,
    Boolean,
) -> fmi2::Component;
type FreeInstanceFn = unsafe extern "C" fn(fmi2::Component);
type SetupExperimentFn =
    unsafe extern "C" fn(fmi2::Component, Boolean, Real, Real, Boolean, Real) -> Status;
type ModeFn = unsafe extern "C" fn(fmi2::Component) -> Status;
type GetRealFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *mut Real) -> Status;
type GetIntegerFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *mut Integer) -> Status;
type GetBooleanFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *mut Boolean) -> Status;
type SetRealFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *const Real) -> Status;
type SetIntegerFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *const Integer) -> Status;
type SetBooleanFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *const Boolean) -> Status;
type SetStringFn =
    unsafe extern "C" fn(fmi2::Component, *const ValueReference, usize, *const FmiString) -> Status;
type DoStepFn = unsafe extern "C" fn(fmi2::Component, Real, Real, Boolean) -> Status;

/// The FMI functions the master calls, resolved from one loaded binary.
#[derive(Clone, Copy)]
struct Api {
    instantiate: InstantiateFn,
    free_instance: FreeInstanceFn,
    setup_experiment: SetupExperimentFn,
    enter_initialization_mode: ModeFn,
    exit_initialization_mode: ModeFn,
    terminate: ModeFn,
    get_real: GetRealFn,
    get_integer: GetIntegerFn,
    get_boolean: GetBooleanFn,
    set_real: SetRealFn,
    set_integer: SetIntegerFn,
    set_boolean: SetBooleanFn,
    set_string: SetStringFn,
    do_step: DoStepFn,
}

/// Messages an instance logged, kept to explain a failing call.
#[derive(Default)]
pub struct LogSink {
    messages: Mutex<Vec<(Status, String)>>,
    pub echo: bool,
}

impl LogSink {
    fn push(&self, status: Status, msg: String) {
        if let Ok(mut m) = self.messages.lock() {
            if m.len() >= 50 {
                m.remove(0);
            }
            m.push((status, msg));
        }
    }
    /// Takes the messages logged since the last call.
    pub fn take(&self) -> Vec<(Status, String)> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }
}

/// The importer's logger: stores the message for error reports (printed as
/// given, without printf expansion; see [`fmi2::PlainLoggerFn`]).
unsafe extern "C" fn logger(
    env: ComponentEnvironment,
    instance: FmiString,
    status: Status,
    category: FmiString,
    message: FmiString,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        let text = |p: FmiString| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU passes NUL-terminated strings valid for this call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: `env` is the LogSink we registered for this instance; it
        // outlives the instance (freed after fmi2FreeInstance).
        let sink = unsafe { &*(env as *const LogSink) };
        // Formats are not expanded (see fmi2::PlainLoggerFn); `%%` is a literal `%`.
        let msg = format!("[{}] {}", text(category), text(message).replace("%%", "%"));
        if sink.echo || status >= WARNING {
            eprintln!("{} {}: {msg}", text(instance), fmi2::status_name(status));
        }
        sink.push(status, msg);
    }));
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: libc's calloc, as the FMI standard suggests for this callback.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn release(p: *mut c_void) {
    // SAFETY: `p` came from `allocate` (calloc) or is null.
    unsafe { free(p) }
}

/// An FMU file unpacked for one instance.
pub struct Unpacked {
    pub dir: tempfile::TempDir,
    pub md: ModelDescription,
    pub binary: PathBuf,
}

/// Describes the platforms an FMU has binaries for.
fn platforms(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir.join("binaries"))
        .map(|r| {
            let mut v: Vec<String> = r
                .filter_map(|e| e.ok())
                .filter(|e| e.path().is_dir())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        })
        .unwrap_or_default()
}

/// The architecture an ELF file is built for, when it is not x86_64 Linux.
fn foreign_binary(path: &Path) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() < 20 || &bytes[0..4] != b"\x7fELF" {
        return Some("not an ELF shared library".into());
    }
    if bytes[4] != 2 {
        return Some("a 32-bit ELF library".into());
    }
    let machine = u16::from_le_bytes([bytes[18], bytes[19]]);
    match machine {
        62 => None,
        183 => Some("an aarch64 library".into()),
        40 => Some("an ARM library".into()),
        243 => Some("a RISC-V library".into()),
        m => Some(format!("a library for ELF machine {m}")),
    }
}

/// Unzips what an instance can use: everything but `sources/` and
/// `documentation/` (an OpenModelica FMU has hundreds of source files, whose
/// writing and removal cost seconds per run on a busy disk).
fn extract_for_instance<R: std::io::Read + std::io::Seek>(
    zip: &mut zip::ZipArchive<R>,
    dir: &Path,
) -> std::io::Result<()> {
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(std::io::Error::other)?;
        let Some(rel) = entry.enclosed_name() else {
            let name = entry.name().map(|n| n.to_string()).unwrap_or_default();
            return Err(std::io::Error::other(format!(
                "unsafe path `{name}` in the archive"
            )));
        };
        let top = rel.components().next().map(|c| c.as_os_str().to_owned());
        if top.is_some_and(|t| t == "sources" || t == "documentation") {
            continue;
        }
        let path = dir.join(&rel);
        let at =
            |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        if entry.is_dir() {
            std::fs::create_dir_all(&path).map_err(at)?;
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(at)?;
        }
        let mut out = std::fs::File::create(&path).map_err(at)?;
        std::io::copy(&mut entry, &mut out).map_err(at)?;
    }
    Ok(())
}

/// Unzips `fmu` into a fresh temporary folder and reads what an instance needs.
pub fn unpack(fmu: &Path, what: &str) -> Result<Unpacked, Error> {
    let file = std::fs::File::open(fmu)
        .map_err(|e| Error::new(format!("{what}: cannot open {}: {e}", fmu.display()), None))?;
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(|e| {
        Error::new(
            format!("{what}: {} is not an FMU (zip): {e}", fmu.display()),
            None,
        )
    })?;
    let dir = tempfile::Builder::new()
        .prefix("platoon-fmu-")
        .tempdir()
        .map_err(|e| Error::new(format!("cannot create a temporary folder: {e}"), None))?;
    extract_for_instance(&mut zip, dir.path()).map_err(|e| {
        Error::new(
            format!("{what}: cannot unpack {}: {e}", fmu.display()),
            None,
        )
    })?;
    let md_path = dir.path().join("modelDescription.xml");
    let text = std::fs::read_to_string(&md_path).map_err(|e| {
        Error::new(
            format!("{what}: {} has no modelDescription.xml: {e}", fmu.display()),
            None,
        )
    })?;
    let md = ModelDescription::parse(&text, what)?;
    let binary = dir
        .path()
        .join("binaries/linux64")
        .join(format!("{}.so", md.model_identifier));
    if !binary.is_file() {
        let have = platforms(dir.path());
        return Err(Error::new(
            format!(
                "{what}: {} has no Linux x86_64 binary (binaries/linux64/{}.so); it has {}",
                fmu.display(),
                md.model_identifier,
                if have.is_empty() {
                    "no binaries at all (source-only FMU?)".to_string()
                } else {
                    format!("binaries for {}", have.join(", "))
                }
            ),
            Some("use an FMU exported for linux64".to_string()),
        ));
    }
    if let Some(other) = foreign_binary(&binary) {
        return Err(Error::new(
            format!(
                "{what}: binaries/linux64/{}.so is {other}, not an x86_64 Linux library",
                md.model_identifier
            ),
            None,
        ));
    }
    Ok(Unpacked { dir, md, binary })
}

/// One instantiated FMU.
pub struct Instance {
    /// `{Key}.instance` as the multi-model names it.
    pub label: String,
    pub md: ModelDescription,
    api: Api,
    comp: fmi2::Component,
    sink: Box<LogSink>,
    _callbacks: Box<ImporterCallbacks>,
    // Dropped after the instance is freed (field order), then the folder.
    _lib: libloading::Library,
    _dir: tempfile::TempDir,
}

fn symbol<T: Copy>(lib: &libloading::Library, name: &str, what: &str) -> Result<T, Error> {
    let c = format!("{name}\0");
    // SAFETY: `T` is the function type the FMI 2.0 standard gives `name`;
    // the pointer is used only while `lib` stays loaded (it lives in Instance).
    unsafe { lib.get::<T>(c.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| Error::new(format!("{what}: the FMU binary has no {name}: {e}"), None))
}

impl Instance {
    /// Loads the unpacked binary and instantiates it for Co-Simulation.
    pub fn new(label: &str, name: &str, u: Unpacked, echo_log: bool) -> Result<Instance, Error> {
        // SAFETY: loading an FMU runs its initialisers; executing the FMU's
        // code is the point of importing it. Each instance loads its own copy.
        let lib = unsafe { libloading::Library::new(&u.binary) }.map_err(|e| {
            let help = u.md.generation_tool.contains("PythonFMU").then(|| {
                "PythonFMU binaries need libpython loaded globally: pass --preload with the path of libpython3.X.so (PythonFMU issue #202)".to_string()
            });
            Error::new(format!("{label}: cannot load {}: {e}", u.binary.display()), help)
        })?;
        let api = Api {
            instantiate: symbol(&lib, "fmi2Instantiate", label)?,
            free_instance: symbol(&lib, "fmi2FreeInstance", label)?,
            setup_experiment: symbol(&lib, "fmi2SetupExperiment", label)?,
            enter_initialization_mode: symbol(&lib, "fmi2EnterInitializationMode", label)?,
            exit_initialization_mode: symbol(&lib, "fmi2ExitInitializationMode", label)?,
            terminate: symbol(&lib, "fmi2Terminate", label)?,
            get_real: symbol(&lib, "fmi2GetReal", label)?,
            get_integer: symbol(&lib, "fmi2GetInteger", label)?,
            get_boolean: symbol(&lib, "fmi2GetBoolean", label)?,
            set_real: symbol(&lib, "fmi2SetReal", label)?,
            set_integer: symbol(&lib, "fmi2SetInteger", label)?,
            set_boolean: symbol(&lib, "fmi2SetBoolean", label)?,
            set_string: symbol(&lib, "fmi2SetString", label)?,
            do_step: symbol(&lib, "fmi2DoStep", label)?,
        };
        let sink = Box::new(LogSink {
            messages: Mutex::new(vec![]),
            echo: echo_log,
        });
        let callbacks = Box::new(ImporterCallbacks {
            logger: Some(logger),
            allocate_memory: Some(allocate),
            free_memory: Some(release),
            step_finished: None,
            component_environment: &*sink as *const LogSink as *mut c_void,
        });
        let resources = u.dir.path().join("resources");
        let uri = format!("file://{}", percent_encode(&resources.to_string_lossy()));
        let cname = CString::new(name).unwrap_or_default();
        let cguid = CString::new(u.md.guid.clone()).unwrap_or_default();
        let curi = CString::new(uri).unwrap_or_default();
        // SAFETY: all strings are NUL-terminated and live across the call; the
        // callbacks struct is boxed and outlives the instance.
        let comp = unsafe {
            (api.instantiate)(
                cname.as_ptr(),
                CO_SIMULATION,
                cguid.as_ptr(),
                curi.as_ptr(),
                &*callbacks,
                FALSE,
                FALSE,
            )
        };
        if comp.is_null() {
            let msgs: Vec<String> = sink.take().into_iter().map(|m| m.1).collect();
            return Err(Error::new(
                format!(
                    "{label}: fmi2Instantiate failed{}",
                    if msgs.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", msgs.join("; "))
                    }
                ),
                None,
            ));
        }
        Ok(Instance {
            label: label.to_string(),
            md: u.md,
            api,
            comp,
            sink,
            _callbacks: callbacks,
            _lib: lib,
            _dir: u.dir,
        })
    }

    fn check(&self, call: &str, status: Status) -> Result<(), Error> {
        if status == OK || status == WARNING {
            return Ok(());
        }
        let msgs: Vec<String> = self
            .sink
            .take()
            .into_iter()
            .filter(|m| m.0 != OK)
            .map(|m| m.1)
            .collect();
        Err(Error::new(
            format!(
                "{}: {call} returned {}{}",
                self.label,
                fmi2::status_name(status),
                if msgs.is_empty() {
                    String::new()
                } else {
                    format!(": {}", msgs.join("; "))
                }
            ),
            None,
        ))
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        // SAFETY: `comp` is a live instance of this library.
        let s = unsafe {
            (self.api.setup_experiment)(
                self.comp,
                FALSE,
                0.0,
                start,
                stop.is_some() as Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: `comp` is a live instance of this library.
        let s = unsafe { (self.api.enter_initialization_mode)(self.comp) };
        self.check("fmi2EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: `comp` is a live instance of this library.
        let s = unsafe { (self.api.exit_initialization_mode)(self.comp) };
        self.check("fmi2ExitInitializationMode", s)
    }

    pub fn terminate(&mut self) -> Result<(), Error> {
        // SAFETY: `comp` is a live instance of this library.
        let s = unsafe { (self.api.terminate)(self.comp) };
        self.check("fmi2Terminate", s)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        // SAFETY: `comp` is a live instance of this library.
        let s = unsafe { (self.api.do_step)(self.comp, t, h, TRUE) };
        self.check(&format!("fmi2DoStep(t = {t}, h = {h})"), s)
    }

    pub fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.api.get_real)(self.comp, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    pub fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s =
            unsafe { (self.api.get_integer)(self.comp, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        self.check("fmi2GetInteger", s)
    }

    pub fn get_boolean(&mut self, vr: &[u32], out: &mut [i32]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s =
            unsafe { (self.api.get_boolean)(self.comp, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        self.check("fmi2GetBoolean", s)
    }

    pub fn set_real(&mut self, vr: &[u32], v: &[f64]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.api.set_real)(self.comp, vr.as_ptr(), vr.len(), v.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    pub fn set_integer(&mut self, vr: &[u32], v: &[i32]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.api.set_integer)(self.comp, vr.as_ptr(), vr.len(), v.as_ptr()) };
        self.check("fmi2SetInteger", s)
    }

    pub fn set_boolean(&mut self, vr: &[u32], v: &[i32]) -> Result<(), Error> {
        if vr.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have vr.len() elements.
        let s = unsafe { (self.api.set_boolean)(self.comp, vr.as_ptr(), vr.len(), v.as_ptr()) };
        self.check("fmi2SetBoolean", s)
    }

    pub fn set_string(&mut self, vr: u32, v: &str) -> Result<(), Error> {
        let c = CString::new(v).map_err(|_| {
            Error::new(
                format!("{}: a string parameter holds a NUL byte", self.label),
                None,
            )
        })?;
        let p = c.as_ptr();
        // SAFETY: one value reference and one NUL-terminated string, alive across the call.
        let s = unsafe { (self.api.set_string)(self.comp, &vr, 1, &p) };
        self.check("fmi2SetString", s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `comp` is live and freed exactly once, before the library unloads.
        unsafe { (self.api.free_instance)(self.comp) };
    }
}

/// Percent-encodes what a file: URI path cannot hold as is.
fn percent_encode(path: &str) -> String {
    let mut out = String::new();
    for b in path.bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
