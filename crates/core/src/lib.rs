//! The nose-gear shimmy physics, free of FFI: what the FMU, the analysis and the command
//! line all compute with.
//!
//! - [`params`], [`model`], [`tyre`]: the gear, its tyre models and their parameters.
//! - [`integrator`], [`simulation`]: adaptive time integration with the tyre memory.
//! - [`outputs`]: what the gear reports, declared once (names, units, value references).
//! - [`hopf`]: Hopf points of any system written over the scalars, any number of states.
//! - [`switches`]: exact root counts of a delay equation with one delayed channel.
//! - [`periodic`]: periodic orbits of any system without delay: shooting, Floquet multipliers.
//! - [`onset`]: the exact shimmy-onset (Hopf) speed from the linearised equations.
//! - [`time_history`]: sampled runs, as `shimmy simulate` writes them.
//! - [`scalar`]: the number types the equations are written over (f64, dual numbers).
//! - [`codec`]: the little-endian byte format the simulation state serializes to.

// Matrix and tableau code reads best with explicit indices.
#![warn(unreachable_pub)]
#![allow(clippy::needless_range_loop)]

pub use model_values::codec;
pub mod hopf;
pub mod integrator;
pub mod model;
pub mod onset;
pub mod outputs;
pub mod params;
pub mod periodic;
pub mod scalar;
pub mod simulation;
pub mod switches;
pub mod time_history;
pub mod tyre;

pub use params::{Kinematics, Parameters, TyreKind};
pub use simulation::{Outputs, Simulation, StepFailure};
