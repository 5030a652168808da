//! `--on-aircraft` for `simulate` (the taxi run as one system, the monolithic reference
//! of a co-simulation) and the aircraft's parameters by name, shared with `hopf`.

use super::{CliError, CliResult};
use clap::Args;
use nose_gear_shimmy::analysis::plot;
use nose_gear_shimmy::analysis::time_plot::TaxiFigure;
use nose_gear_shimmy::csv_output::write_row;
use nose_gear_shimmy::params::Parameters;
use shimmy_aircraft::on_aircraft::{hopf_points_on_aircraft, Controls};
use shimmy_aircraft::taxi::{TaxiRun, TAXI_STATES};
use shimmy_aircraft::AircraftParams;
use std::io::{BufWriter, Write};
use std::path::Path;

#[derive(Args, Clone, Default)]
pub struct AircraftArgs {
    /// With --on-aircraft: set a parameter of the example aircraft by its FMU name
    /// (repeatable), e.g. --aircraft noseGearPosition=3.5 (docs/aircraft.md lists them).
    #[arg(
        long = "aircraft",
        value_name = "NAME=VALUE",
        allow_hyphen_values = true
    )]
    pub set: Vec<String>,
}

impl AircraftArgs {
    /// The example aircraft's parameters: the defaults, then each `--aircraft` in order.
    pub fn parameters(&self) -> Result<AircraftParams, CliError> {
        let mut p = AircraftParams::default();
        for text in &self.set {
            let (name, value) = text.split_once('=').ok_or_else(|| {
                CliError::Usage(format!("--aircraft '{text}' must be NAME=VALUE"))
            })?;
            let value: f64 = value.trim().parse().map_err(|_| {
                CliError::Usage(format!("--aircraft '{text}': '{value}' is not a number"))
            })?;
            p.set(name.trim(), value)
                .map_err(|e| CliError::Usage(format!("--aircraft '{text}': {e}")))?;
        }
        Ok(p)
    }
}

/// What `simulate --on-aircraft` was asked for.
pub struct TaxiRequest<'a> {
    pub gear: Parameters,
    pub aircraft: AircraftParams,
    /// The forward speed at t = 0 and its rate (from --speed or --speed-ramp).
    pub speed: (f64, f64),
    pub steering: f64,
    pub duration: f64,
    pub interval: f64,
    pub csv: Option<&'a Path>,
    pub plot: Option<&'a Path>,
}

/// The taxi run as one system: CSV of every state and the airframe loads, and the
/// figure.
pub fn simulate(request: TaxiRequest) -> CliResult {
    let run = TaxiRun {
        gear: request.gear,
        aircraft: request.aircraft,
        taxi_speed0: request.speed.0,
        lateral_velocity0: 0.0,
        yaw_rate0: 0.0,
        controls: Controls {
            acceleration: request.speed.1,
            steering: request.steering,
        },
    };
    let history = run
        .simulate(request.duration, request.interval)
        .map_err(CliError::Usage)?;
    let mut names: Vec<&str> = vec!["time"];
    names.extend(TaxiRun::state_names());
    names.extend(["FyAirframe", "MzAirframe"]);
    let write = |out: &mut dyn Write| -> std::io::Result<()> {
        writeln!(out, "{}", names.join(","))?;
        let mut number = zmij::Buffer::new();
        let mut row = [0.0; 1 + TAXI_STATES + 2];
        for ((t, x), loads) in history
            .times
            .iter()
            .zip(&history.states)
            .zip(&history.loads)
        {
            row[0] = *t;
            row[1..=TAXI_STATES].copy_from_slice(x);
            row[TAXI_STATES + 1..].copy_from_slice(loads);
            write_row(out, &mut number, &row)?;
        }
        out.flush()
    };
    let failed = |e: std::io::Error| CliError::Failed(format!("cannot write output: {e}"));
    match request.csv {
        Some(path) => {
            // Written beside the target and renamed: a failed write leaves no half file.
            let partial = path.with_extension("csv.partial");
            let file = std::fs::File::create(&partial).map_err(|e| {
                CliError::Failed(format!("cannot write {}: {e}", partial.display()))
            })?;
            let written = write(&mut BufWriter::new(file));
            if let Err(e) = written {
                let _ = std::fs::remove_file(&partial);
                return Err(failed(e));
            }
            std::fs::rename(&partial, path)
                .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
        }
        None => write(&mut BufWriter::new(std::io::stdout().lock())).map_err(failed)?,
    }
    if let Some(path) = request.plot {
        let index = |name: &str| TaxiRun::state_names().iter().position(|n| *n == name);
        let (Some(psi), Some(r), Some(y)) = (index("psi"), index("yawRate"), index("y")) else {
            return Err(CliError::Failed(
                "the taxi run's states are misnamed".into(),
            ));
        };
        let mut figure = TaxiFigure::new(history.times.len());
        for (t, x) in history.times.iter().zip(&history.states) {
            figure.push(*t, x[psi], x[r], x[y]);
        }
        // When the speed passes the onset on this aircraft, if the run reaches it.
        let (v0, rate) = request.speed;
        let v_end = v0 + rate * request.duration;
        let range = (v0.min(v_end), v0.max(v_end));
        let onset = if range.1 > range.0 {
            hopf_points_on_aircraft(&run.gear, &run.aircraft, range)
                .ok()
                .and_then(|points| points.into_iter().find(|h| h.growth_rate_slope > 0.0))
                .map(|h| ((h.speed - v0) / rate, h.speed))
        } else {
            None
        };
        let label = onset.map(|(_, v)| format!("onset on the aircraft, V = {v:.2} m/s"));
        let mark = onset.zip(label.as_deref()).map(|((t, _), l)| (t, l));
        let title = format!(
            "{} tyre on the example aircraft, V = {} → {} m/s",
            run.gear.tyre, v0, v_end
        );
        plot::save(
            path,
            None,
            &figure.panels(&title, request.speed, mark),
            1100,
            300,
        )
        .map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("plot written to {}", path.display());
    }
    Ok(())
}
