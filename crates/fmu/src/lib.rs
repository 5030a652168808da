//! The NoseGearShimmy FMU: the gear of [`shimmy_core`] as a model of the FMI layer
//! ([`fmi_layer`]), built as the one `cdylib` importers of either standard load
//! (`binaries/<platform>/NoseGearShimmy.*` in each `.fmu`): it exports the `fmi2*` and
//! the `fmi3*` functions side by side.
//!
//! - [`gear`]: the binding of [`shimmy_core::Simulation`] to the layer: its variable table
//!   (from [`shimmy_core::params::PARAMETERS`] and [`shimmy_core::outputs::OUTPUTS`]),
//!   what it declares (units, log categories, capabilities, the version of its FMU
//!   state), inputs, tolerance rule, DoStep work budget and FMU state payload.
//! - [`api`]: the gear's exports, the functions importers call.
//!
//! This crate holds no physics and no FFI of its own: it calls the
//! [`shimmy_core::Simulation`] and [`shimmy_core::params`] API, and the layer does the
//! rest. The layer's modules are re-exported under their names.

#![warn(unreachable_pub)]

pub mod api;
pub mod gear;

pub use fmi_layer::{
    fmi3, fmu_state, glue, glue3, instance, logging, model, model_description, state_machine,
    types, variables,
};
pub use gear::{guid, model_description_xml, model_description_xml_fmi3, MODEL_IDENTIFIER};
