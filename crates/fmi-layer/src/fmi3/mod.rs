//! FMI 3.0 Co-Simulation over the same core as FMI 2.0: the same model binding
//! ([`crate::model::FmuModel`]), variable table, argument checks, state machine engine,
//! logging and FMU-state envelope ([`crate::instance`], [`crate::glue`],
//! [`crate::fmu_state`]). What is here is only what FMI 3.0 does differently:
//!
//! - [`types`]: the C types of `fmi3PlatformTypes.h` / `fmi3FunctionTypes.h`.
//! - [`instance`]: the variables FMI 3.0 has and FMI 2.0 has not — the independent
//!   variable `time`, and `der(<input>)` for each Real input, through which FMI 3.0
//!   Co-Simulation sets input derivatives (FMI 2.0: `fmi2SetRealInputDerivatives`).
//! - [`glue`]: every function an FMI 3.0 binary exports (`fmi3Functions.h`), the
//!   [`crate::export_fmi3!`] macro and [`glue::Fmi3Functions`]. Those of interface types
//!   this FMU does not provide (Model Exchange, Scheduled Execution, Event Mode, clocks,
//!   Configuration Mode, directional derivatives) exist, log why and return fmi3Error
//!   (NULL from the other `fmi3Instantiate*`).
//! - [`dependencies`]: the `<ModelStructure>` dependencies, from the variable table:
//!   what the model description declares and what `fmi3GetVariableDependencies`
//!   answers.
//! - [`model_description`]: the FMI 3.0 `modelDescription.xml`.
//! - [`terminals`]: `terminalsAndIcons/terminalsAndIcons.xml`, the model's terminals.
//!
//! The differences kept per standard elsewhere: the state-machine table
//! ([`crate::state_machine::Api`]), the FMU-state tag ([`crate::fmu_state::FMI3_TAG`]),
//! the logger's signature and `fmi3SetDebugLogging`'s rule for named categories
//! ([`crate::logging`]), and a DoStep that cannot be completed (fmi3Error with
//! `lastSuccessfulTime`, see [`crate::instance::Instance::do_step`]).

pub mod dependencies;
pub mod glue;
pub mod instance;
pub mod model_description;
pub mod terminals;
pub mod types;
