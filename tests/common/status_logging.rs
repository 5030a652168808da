//! Shared by the test support modules: with `loggingOn = fmi2False` an instance logs
//! nothing, and the tests that read its status messages switch those categories on.

use nose_gear_shimmy::fmi::api::fmi2SetDebugLogging;
use nose_gear_shimmy::fmi::types::*;
use std::ffi::CString;

/// Switches on exactly the status categories (warning, discard, error, fatal).
pub fn enable_status_logging(c: fmi2Component) {
    let names: Vec<CString> = [
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusError",
        "logStatusFatal",
    ]
    .iter()
    .map(|n| CString::new(*n).unwrap())
    .collect();
    let ptrs: Vec<fmi2String> = names.iter().map(|n| n.as_ptr()).collect();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(c, 1, ptrs.len(), ptrs.as_ptr()) },
        fmi2OK
    );
}
