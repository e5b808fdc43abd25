//! The FMI 2.0 C types (fmi2TypesPlatform.h, fmi2FunctionTypes.h), written
//! out by hand: both the exported FMU and the importer use these.

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = c_uint;
pub type Real = f64;
pub type Integer = c_int;
pub type Boolean = c_int;
pub type FmiString = *const c_char;
pub type Byte = c_char;

pub const TRUE: Boolean = 1;
pub const FALSE: Boolean = 0;

/// `fmi2Status`.
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

/// `fmi2Type`.
pub type FmiType = c_int;
pub const MODEL_EXCHANGE: FmiType = 0;
pub const CO_SIMULATION: FmiType = 1;

/// `fmi2StatusKind`.
pub type StatusKind = c_int;
pub const DO_STEP_STATUS: StatusKind = 0;
pub const PENDING_STATUS: StatusKind = 1;
pub const LAST_SUCCESSFUL_TIME: StatusKind = 2;
pub const TERMINATED: StatusKind = 3;

pub fn status_name(s: Status) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "an unknown fmi2Status",
    }
}

/// `fmi2CallbackLogger` as an FMU sees it: C-variadic (the message is a printf format).
pub type LoggerFn =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString, ...);
pub type AllocateMemoryFn = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type FreeMemoryFn = unsafe extern "C" fn(*mut c_void);
pub type StepFinishedFn = unsafe extern "C" fn(ComponentEnvironment, Status);

/// `fmi2CallbackFunctions`, the struct an importer passes to `fmi2Instantiate`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<AllocateMemoryFn>,
    pub free_memory: Option<FreeMemoryFn>,
    pub step_finished: Option<StepFinishedFn>,
    pub component_environment: ComponentEnvironment,
}

/// The fixed-argument form of the logger that an importer written in Rust can
/// define (stable Rust cannot define C-variadic functions). On x86_64 System V
/// the fixed arguments of a variadic call are passed exactly like these, so an
/// FMU calling it through [`LoggerFn`] reaches the right arguments; the
/// message is then printed as given, without printf expansion (FMPy does the same).
pub type PlainLoggerFn =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString);

/// [`CallbackFunctions`] with the importer's logger type: same layout.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct ImporterCallbacks {
    pub logger: Option<PlainLoggerFn>,
    pub allocate_memory: Option<AllocateMemoryFn>,
    pub free_memory: Option<FreeMemoryFn>,
    pub step_finished: Option<StepFinishedFn>,
    pub component_environment: ComponentEnvironment,
}
