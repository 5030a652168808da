//! The `shimmy` command line's crate. It also re-exports the workspace's crates under
//! one name, the one the integration tests and benchmarks use:
//!
//! - `shimmy-core` (`crates/core`): the physics, re-exported at the top level
//!   ([`params`], [`model`], [`tyre`], [`integrator`], [`simulation`], [`onset`], …);
//! - `shimmy-fmu` (`crates/fmu`): the FMI 2.0 layer and the FMU's `cdylib`, as [`fmi`];
//! - `shimmy-analysis` (`crates/analysis`): bifurcation analysis, as [`analysis`];
//! - [`packaging`] (here): writing and checking `NoseGearShimmy.fmu`;
//! - [`csv_output`] (here): the CSV rows of `shimmy simulate`.

pub use shimmy_analysis as analysis;
pub use shimmy_core::*;
pub use shimmy_fmu as fmi;

pub mod csv_output;
pub mod packaging;
