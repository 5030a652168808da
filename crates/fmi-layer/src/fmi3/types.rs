//! C types of the FMI 3.0 headers (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`).
//!
//! `fmi3Status` is the layer's [`Status`], as `fmi2Status` is.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

pub use crate::types::Status;
use std::os::raw::{c_char, c_int, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C99 `bool`.
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
/// C99 `bool`.
pub type fmi3Clock = bool;

/// `fmi3Status`: the layer's one status type ([`Status`]).
pub type fmi3Status = Status;
pub const fmi3OK: fmi3Status = Status::OK;
pub const fmi3Warning: fmi3Status = Status::WARNING;
pub const fmi3Discard: fmi3Status = Status::DISCARD;
pub const fmi3Error: fmi3Status = Status::ERROR;
pub const fmi3Fatal: fmi3Status = Status::FATAL;

/// `fmi3DependencyKind` (a C enum).
pub type fmi3DependencyKind = c_int;
pub const fmi3Independent: fmi3DependencyKind = 0;
pub const fmi3Constant: fmi3DependencyKind = 1;
pub const fmi3Fixed: fmi3DependencyKind = 2;
pub const fmi3Tunable: fmi3DependencyKind = 3;
pub const fmi3Discrete: fmi3DependencyKind = 4;
pub const fmi3Dependent: fmi3DependencyKind = 5;
/// `fmi3IntervalQualifier` (a C enum).
pub type fmi3IntervalQualifier = c_int;

/// `fmi3LogMessageCallback`: not variadic (unlike FMI 2.0's logger).
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(fmi3InstanceEnvironment);
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);
pub type fmi3LockPreemptionCallback = unsafe extern "C" fn();
pub type fmi3UnlockPreemptionCallback = unsafe extern "C" fn();

/// Nullable callbacks as the instantiate functions receive them.
pub type LogMessage = Option<fmi3LogMessageCallback>;
pub type IntermediateUpdate = Option<fmi3IntermediateUpdateCallback>;
pub type ClockUpdate = Option<fmi3ClockUpdateCallback>;
pub type LockPreemption = Option<fmi3LockPreemptionCallback>;
pub type UnlockPreemption = Option<fmi3UnlockPreemptionCallback>;

/// An opaque pointer (for arguments this FMU never reads).
pub type Opaque = *mut c_void;
