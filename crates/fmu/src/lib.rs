//! The NoseGearShimmy FMU: the FMI 2.0 Co-Simulation layer, built as the `cdylib`
//! importers load (`binaries/<platform>/NoseGearShimmy.*` in the `.fmu`).
//!
//! Organised like the FMI Reference FMUs: generic, table-driven glue and one small
//! model binding.
//!
//! - [`types`]: the C types of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`.
//! - [`variables`]: the one table of FMU variables (built from [`shimmy_core::params::PARAMETERS`]);
//!   get/set dispatch, `modelDescription.xml` and the HTML documentation all read it.
//! - [`model_description`]: `modelDescription.xml` generated from the table.
//! - [`state_machine`]: which call is allowed in which state.
//! - [`logging`]: messages through the importer's logger only.
//! - [`instance`]: one FMU instance in safe Rust (the model binding to [`shimmy_core::Simulation`]).
//! - [`fmu_state`]: FMU state snapshots and their versioned byte format.
//! - [`api`]: the 34 exported `extern "C"` functions, each guarded against panics.
//!
//! This crate holds no physics: it only calls the [`shimmy_core::Simulation`] and
//! [`shimmy_core::params`] API.

pub mod api;
pub mod fmu_state;
pub mod instance;
pub mod logging;
pub mod model_description;
pub mod state_machine;
pub mod types;
pub mod variables;

/// `modelIdentifier` and `modelName`.
pub const MODEL_IDENTIFIER: &str = "NoseGearShimmy";

/// The GUID of this build's variable table (stable as long as the table is unchanged).
pub fn guid() -> &'static str {
    // Kept in a fixed-size static rather than a heap `String`: Rust never frees statics,
    // so each dlopen/dlclose of the library by an importer (FMPy does one per FMU load)
    // leaked the String (valgrind: "48 bytes definitely lost").
    static GUID: std::sync::OnceLock<([u8; 64], usize)> = std::sync::OnceLock::new();
    let (bytes, len) = GUID.get_or_init(|| {
        let text = variables::table_guid();
        let mut bytes = [0u8; 64];
        let len = text.len().min(bytes.len());
        bytes[..len].copy_from_slice(&text.as_bytes()[..len]);
        (bytes, len)
    });
    std::str::from_utf8(&bytes[..*len]).unwrap_or("")
}
