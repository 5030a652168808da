//! Bifurcation analysis: limit-cycle branches born at the shimmy-onset (Hopf) points,
//! their stability, parameter studies of the onset, and the paper's brute-force sweep.
//!
//! - [`continuation`]: pseudo-arclength continuation of a curve F(z) = 0.
//! - [`shooting`]: periodic orbits of the Somieski gear (no delay) by single shooting on
//!   the project's own integrator; Floquet multipliers from the monodromy matrix.
//! - [`harmonic`]: periodic orbits of the von Schlippe gear (delay 2a/V) by harmonic
//!   balance with the exact delay factor; Floquet multipliers from a discretised
//!   monodromy operator of the delay equation.
//! - [`branch`]: the branch driver ([`branch::bifurcation_diagram`]).
//! - [`sweep`]: quasi-static up- and down-sweeps of long simulations (the paper's way).
//! - [`onset_curve`]: continuation of the Hopf condition in (parameter, V, ω).
//! - [`study`]: parameter studies of the onset over sampled or listed cases, in parallel.
//! - [`plot`], [`report`]: figures (SVG/PNG) and the paper reproduced.
//! - [`time_plot`]: the figure of one simulated run (`shimmy simulate --plot`).

#![warn(unreachable_pub)]

pub mod branch;
pub mod continuation;
pub mod harmonic;
pub mod onset_curve;
pub mod output;
pub mod plot;
pub mod report;
pub mod shooting;
pub mod study;
pub mod sweep;
pub mod time_plot;

use shimmy_core::onset::OnsetError;
use shimmy_core::params::ParamError;
use shimmy_core::simulation::StepFailure;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// The request itself is wrong (a bad range, an unknown parameter...).
    Invalid(String),
    /// Nothing to continue: no Hopf point in the range, or a degenerate one.
    NoOnset(String),
    /// A numerical method failed.
    NoConvergence(String),
    /// Writing a file failed.
    Io(String),
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::Invalid(m)
            | AnalysisError::NoOnset(m)
            | AnalysisError::NoConvergence(m)
            | AnalysisError::Io(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for AnalysisError {}

impl From<OnsetError> for AnalysisError {
    fn from(e: OnsetError) -> Self {
        match e {
            OnsetError::Params(p) => AnalysisError::Invalid(p.to_string()),
            OnsetError::InvalidRange(m) => AnalysisError::Invalid(m),
            OnsetError::NoEquilibrium(m) | OnsetError::NoConvergence(m) => {
                AnalysisError::NoConvergence(m)
            }
        }
    }
}

impl From<ParamError> for AnalysisError {
    fn from(e: ParamError) -> Self {
        AnalysisError::Invalid(e.to_string())
    }
}

impl From<StepFailure> for AnalysisError {
    fn from(e: StepFailure) -> Self {
        AnalysisError::NoConvergence(format!("integration failed: {e}"))
    }
}

/// Highest speed analysed (m/s).
pub const MAX_SPEED: f64 = 500.0;

/// Checks a speed range 0 < from < to ≤ [`MAX_SPEED`].
pub fn check_speed_range(from: f64, to: f64) -> Result<(), AnalysisError> {
    if !(from.is_finite() && to.is_finite()) {
        return Err(AnalysisError::Invalid(format!(
            "speed range must be finite, got {from}..{to} m/s"
        )));
    }
    if from <= 0.0 || to <= 0.0 {
        return Err(AnalysisError::Invalid(format!(
            "speeds must be > 0 m/s, got --from {from} --to {to}"
        )));
    }
    if to <= from {
        return Err(AnalysisError::Invalid(format!(
            "speed range is reversed or empty: --from {from} must be below --to {to}"
        )));
    }
    if to > MAX_SPEED {
        return Err(AnalysisError::Invalid(format!(
            "speeds above {MAX_SPEED} m/s are outside any taxiing or landing run, got --to {to}"
        )));
    }
    Ok(())
}
