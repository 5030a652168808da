//! C types of the FMI 2.0 headers (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::os::raw::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

/// What every function of both standards returns. `fmi2Status` and `fmi3Status` are C
/// enums of int size with the same values (OK 0 … Fatal 4; only FMI 2.0 has Pending), so
/// one type serves both, and the layer answers either standard with the same codes.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Status(pub c_int);

impl Status {
    pub const OK: Status = Status(0);
    pub const WARNING: Status = Status(1);
    pub const DISCARD: Status = Status(2);
    pub const ERROR: Status = Status(3);
    pub const FATAL: Status = Status(4);
    /// FMI 2.0 only (asynchronous steps, which this layer does not offer).
    pub const PENDING: Status = Status(5);
}

/// The C value, as a C caller sees it.
impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// `fmi2Status`.
pub type fmi2Status = Status;
pub const fmi2OK: fmi2Status = Status::OK;
pub const fmi2Warning: fmi2Status = Status::WARNING;
pub const fmi2Discard: fmi2Status = Status::DISCARD;
pub const fmi2Error: fmi2Status = Status::ERROR;
pub const fmi2Fatal: fmi2Status = Status::FATAL;
pub const fmi2Pending: fmi2Status = Status::PENDING;

/// `fmi2Type`.
pub type fmi2Type = c_int;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind`.
pub type fmi2StatusKind = c_int;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2CallbackLogger`: printf-like, variadic. This FMU always formats the message
/// itself and passes no variadic arguments.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`; NULL function pointers are `None`.
#[repr(C)]
pub struct fmi2CallbackFunctions {
    // Spelled out (not via the aliases above) so that cbindgen emits nullable function
    // pointers for the C header.
    pub logger: Option<
        unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            fmi2Status,
            fmi2String,
            fmi2String,
            ...
        ),
    >,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// A logger with only the five fixed parameters of `fmi2CallbackLogger`.
pub type FixedArgsLogger =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);

/// Uses a fixed-argument logger as an `fmi2CallbackLogger`. Sound because this FMU
/// never passes variadic arguments (messages are formatted in Rust, see
/// `fmi::logging`), and on the supported ABIs the fixed arguments of a variadic call
/// are passed exactly as for the non-variadic function.
pub fn fixed_args_logger(f: FixedArgsLogger) -> fmi2CallbackLogger {
    // SAFETY: see above.
    unsafe { std::mem::transmute::<FixedArgsLogger, fmi2CallbackLogger>(f) }
}

/// Human-readable status name.
pub fn status_name(s: fmi2Status) -> &'static str {
    match s {
        fmi2OK => "fmi2OK",
        fmi2Warning => "fmi2Warning",
        fmi2Discard => "fmi2Discard",
        fmi2Error => "fmi2Error",
        fmi2Fatal => "fmi2Fatal",
        fmi2Pending => "fmi2Pending",
        _ => "unknown status",
    }
}
