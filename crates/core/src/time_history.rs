//! Time histories sampled on a fixed output grid, as `shimmy simulate` writes them.

use crate::model::{Coupling, Inputs};
use crate::outputs::OutputId;
use crate::params::{ParamError, Parameters};
use crate::simulation::{Outputs, Simulation, StepFailure};

/// The outputs a time history's table has after the time: the published columns of
/// `shimmy simulate`'s CSV and of the Python package's `simulate`.
pub const COLUMNS: [OutputId; 6] = [
    OutputId::Psi,
    OutputId::PsiDot,
    OutputId::Y,
    OutputId::Alpha,
    OutputId::Fy,
    OutputId::Mz,
];

/// The columns after [`COLUMNS`] when the gear is coupled to an airframe: its loads on
/// the airframe.
pub const AIRFRAME_COLUMNS: [OutputId; 3] = [
    OutputId::FxAirframe,
    OutputId::FyAirframe,
    OutputId::MzAirframe,
];

/// [`COLUMNS`] and then [`AIRFRAME_COLUMNS`].
pub const COUPLED_COLUMNS: [OutputId; 9] = {
    let mut all = [OutputId::Psi; 9];
    let mut i = 0;
    while i < 9 {
        all[i] = if i < 6 {
            COLUMNS[i]
        } else {
            AIRFRAME_COLUMNS[i - 6]
        };
        i += 1;
    }
    all
};

/// Forward speed over the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedProfile {
    Constant(f64),
    /// Linear from `from` at t = 0 to `to` at the end of the run.
    Ramp {
        from: f64,
        to: f64,
    },
}

impl SpeedProfile {
    /// The speed at t = 0 and its rate of change over a run of `duration` seconds.
    pub fn start_and_rate(self, duration: f64) -> (f64, f64) {
        match self {
            SpeedProfile::Constant(v) => (v, 0.0),
            SpeedProfile::Ramp { from, to } => {
                let rate = if duration > 0.0 {
                    (to - from) / duration
                } else {
                    0.0
                };
                (from, rate)
            }
        }
    }
}

/// How many samples a run of `duration` seconds has at t = k·interval, t = 0 included.
pub fn sample_count(duration: f64, interval: f64) -> usize {
    (duration / interval + 1e-9).floor() as usize + 1
}

/// Default vertical load on the wheel (N).
pub const DEFAULT_LOAD: f64 = 9000.0;

#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    Params(ParamError),
    Step(StepFailure),
    Invalid(String),
    /// The consumer of the samples failed (a write error, say).
    Sink(String),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Params(e) => e.fmt(f),
            RunError::Step(e) => e.fmt(f),
            RunError::Invalid(m) | RunError::Sink(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for RunError {}

/// One output sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time: f64,
    pub outputs: Outputs,
}

/// Simulates `duration` seconds and samples the outputs at t = k·interval.
///
/// The simulation is advanced from one sample time to the next exactly as an FMU is
/// driven with communication step `interval`, so both give identical numbers.
pub fn simulate(
    params: &Parameters,
    speed: SpeedProfile,
    load: f64,
    duration: f64,
    interval: f64,
) -> Result<Vec<Sample>, RunError> {
    let mut samples = Vec::new();
    simulate_each(params, speed, load, duration, interval, |s| {
        samples.push(*s);
        Ok(())
    })?;
    Ok(samples)
}

/// As [`simulate`], handing each sample to `sink` as soon as it is computed instead of
/// keeping them: memory does not grow with the duration. A sink's error stops the run
/// and is returned as [`RunError::Sink`].
pub fn simulate_each(
    params: &Parameters,
    speed: SpeedProfile,
    load: f64,
    duration: f64,
    interval: f64,
    sink: impl FnMut(&Sample) -> Result<(), String>,
) -> Result<(), RunError> {
    let on_fixed_ground = Coupling::default();
    simulate_coupled_each(
        params,
        speed,
        load,
        &on_fixed_ground,
        duration,
        interval,
        sink,
    )
}

/// As [`simulate_each`], with the gear on a moving airframe: the coupling inputs start
/// from their values at t = 0 and change at their rates.
pub fn simulate_coupled_each(
    params: &Parameters,
    speed: SpeedProfile,
    load: f64,
    coupling: &Coupling,
    duration: f64,
    interval: f64,
    mut sink: impl FnMut(&Sample) -> Result<(), String>,
) -> Result<(), RunError> {
    for (name, ramp) in crate::model::COUPLING_NAMES.iter().zip(coupling.ramps()) {
        if !(ramp.value.is_finite() && ramp.rate.is_finite()) {
            return Err(RunError::Invalid(format!("{name} must be finite")));
        }
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(RunError::Invalid(format!(
            "duration must be >= 0 s, got {duration}"
        )));
    }
    if !(interval.is_finite() && interval > 0.0) {
        return Err(RunError::Invalid(format!(
            "output interval must be > 0 s, got {interval}"
        )));
    }
    if !(load.is_finite() && load >= 0.0) {
        return Err(RunError::Invalid(format!(
            "vertical load must be >= 0 N, got {load}"
        )));
    }
    let (v0, rate) = speed.start_and_rate(duration);
    for v in [v0, v0 + rate * duration] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(RunError::Invalid(format!(
                "speed must be >= 0 m/s, got {v}"
            )));
        }
    }
    let inputs = Inputs {
        t_ref: 0.0,
        speed: v0,
        speed_rate: rate,
        load,
        load_rate: 0.0,
        coupling: *coupling,
    };
    let mut sim = Simulation::new(params.clone(), inputs, 0.0).map_err(RunError::Params)?;
    let n = sample_count(duration, interval) - 1;
    sink(&Sample {
        time: 0.0,
        outputs: sim.outputs(),
    })
    .map_err(RunError::Sink)?;
    for k in 1..=n {
        let t = k as f64 * interval;
        sim.advance_to(t).map_err(RunError::Step)?;
        sink(&Sample {
            time: t,
            outputs: sim.outputs(),
        })
        .map_err(RunError::Sink)?;
    }
    Ok(())
}
