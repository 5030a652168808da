//! The NoseGearShimmy FMU: the FMI 2.0 Co-Simulation layer, built as the `cdylib`
//! importers load (`binaries/<platform>/NoseGearShimmy.*` in the `.fmu`).
//!
//! Organised like the FMI Reference FMUs: generic, table-driven glue and one small
//! model binding.
//!
//! The generic FMI 2.0 layer, written once for any [`model::FmuModel`]:
//! - [`types`]: the C types of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`.
//! - [`model`]: the trait a model implements.
//! - [`variables`]: the variable table's rows; lookup, range text and GUID of any table.
//! - [`state_machine`]: which call is allowed in which state.
//! - [`logging`]: messages through the importer's logger only.
//! - [`instance`]: one FMU instance in safe Rust (argument checks, communication points).
//! - [`fmu_state`]: FMU state snapshots and their versioned byte format.
//! - [`glue`]: the 34 `extern "C"` functions, each guarded against panics, and the
//!   [`export_fmi2!`] macro that exports them for one model.
//! - [`model_description`]: `modelDescription.xml` generated from a model's table.
//!
//! The gear:
//! - [`gear`]: the binding of [`shimmy_core::Simulation`] to the layer: its variable table
//!   (from [`shimmy_core::params::PARAMETERS`] and [`shimmy_core::outputs::OUTPUTS`]),
//!   inputs, tolerance rule, DoStep work budget and FMU state payload.
//! - [`api`]: the gear's exports, the functions importers call.
//!
//! This crate holds no physics: it only calls the [`shimmy_core::Simulation`] and
//! [`shimmy_core::params`] API.

pub mod api;
pub mod fmu_state;
pub mod gear;
pub mod glue;
pub mod instance;
pub mod logging;
pub mod model;
pub mod model_description;
pub mod state_machine;
pub mod types;
pub mod variables;

pub use gear::{guid, MODEL_IDENTIFIER};
