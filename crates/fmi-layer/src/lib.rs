//! FMI 2.0 and FMI 3.0 Co-Simulation for a model written in safe Rust.
//!
//! A model implements [`model::FmuModel`] (its variable table, its values, a step, its
//! saved state) and declares its fixed facts in [`model::ModelInfo`] (identifier,
//! version, generator, units, log categories, capabilities, the version of its saved
//! state). [`export_fmi2!`] and [`export_fmi3!`] then export every function of the
//! standards under their C names from the model's `cdylib`, and
//! [`model_description::model_description_xml_of`] /
//! [`fmi3::model_description::model_description_xml_of`] write its
//! `modelDescription.xml`. The crate's README walks through a complete example (the
//! damped oscillator of `examples/oscillator.rs`).
//!
//! Organised like the FMI Reference FMUs: the glue is written once and table-driven,
//! and a model is one small file.
//!
//! - [`types`]: the C types of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`, and the
//!   one [`types::Status`] both standards return.
//! - [`model`]: the trait a model implements, and what it declares.
//! - `package` (feature `package`): a model's `.fmu` archive.
//! - [`ode`]: an explicit ODE model's equations as such a model (RK4 steps, values and
//!   saved state kept by the layer).
//! - [`variables`]: the variable table's rows; lookup, range text and GUID of any table.
//! - [`state_machine`]: which call is allowed in which state, per standard.
//! - [`logging`]: messages through the importer's logger only.
//! - [`instance`]: one FMU instance in safe Rust (argument checks, communication points).
//! - [`fmu_state`]: FMU state snapshots and their versioned byte format.
//! - [`glue`]: the 34 `extern "C"` functions of FMI 2.0, each guarded against panics,
//!   and [`export_fmi2!`].
//! - [`model_description`]: FMI 2.0's `modelDescription.xml` from a model's table.
//! - [`fmi3`]: FMI 3.0 over the same layer: only what FMI 3.0 does differently (its C
//!   types, its 75 functions and [`export_fmi3!`], the independent variable and input
//!   derivatives as variables, its model description).
//!
//! The features `fmi2` and `fmi3` (both on by default) choose the standards whose
//! functions and model descriptions are built.
//!
//! Ranges, integer codes and the byte codec of saved states come from `model-values`,
//! the crate the model's own code uses for them too; they are re-exported here.

#![warn(unreachable_pub)]

pub mod fmi3;
pub mod fmu_state;
pub mod glue;
pub mod instance;
pub mod logging;
pub mod model;
pub mod model_description;
pub mod ode;
#[cfg(all(feature = "package", feature = "fmi2", feature = "fmi3"))]
pub mod package;
pub mod state_machine;
pub mod types;
pub mod variables;

pub use fmi3::glue as glue3;

// The README's example model, for the layer's own unit tests (it names the crate as
// its users do).
#[cfg(test)]
extern crate self as fmi_layer;
#[cfg(test)]
#[path = "../examples/oscillator.rs"]
#[allow(non_snake_case, dead_code, unreachable_pub)]
mod example;
pub use model_values::{codec, describe_codes, CodeName, Range};
