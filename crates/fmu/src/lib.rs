//! The NoseGearShimmy FMU: the FMI 2.0 and FMI 3.0 Co-Simulation layers, built as the
//! one `cdylib` importers of either standard load (`binaries/<platform>/NoseGearShimmy.*`
//! in each `.fmu`): it exports the `fmi2*` and the `fmi3*` functions side by side.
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
//! - [`fmi3`]: FMI 3.0 Co-Simulation over the same layer: only what FMI 3.0 does
//!   differently (its C types, its 75 functions and [`export_fmi3!`], the independent
//!   variable and input derivatives as variables, its model description).
//!
//! The gear:
//! - [`gear`]: the binding of [`shimmy_core::Simulation`] to the layer: its variable table
//!   (from [`shimmy_core::params::PARAMETERS`] and [`shimmy_core::outputs::OUTPUTS`]),
//!   inputs, tolerance rule, DoStep work budget and FMU state payload.
//! - [`api`]: the gear's exports, the functions importers call.
//!
//! This crate holds no physics: it only calls the [`shimmy_core::Simulation`] and
//! [`shimmy_core::params`] API.

#![warn(unreachable_pub)]

pub mod api;
pub mod fmi3;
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

pub use fmi3::glue as glue3;
pub use gear::{guid, MODEL_IDENTIFIER};
