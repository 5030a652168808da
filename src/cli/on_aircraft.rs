//! `--on-aircraft` for `simulate` (the taxi run as one system, the monolithic reference
//! of a co-simulation) and the aircraft's parameters by name, shared with `hopf`.

use super::{CliError, CliResult};
use clap::Args;
use nose_gear_shimmy::analysis::plot;
use nose_gear_shimmy::analysis::time_plot::TaxiFigure;
use nose_gear_shimmy::csv_output::write_row;
use nose_gear_shimmy::params::Parameters;
use shimmy_aircraft::on_aircraft::{onset_on_aircraft, Controls};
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
    pub assignments: Vec<String>,
}

impl AircraftArgs {
    /// The example aircraft's parameters: the defaults, then each `--aircraft` in order.
    pub fn parameters(&self) -> Result<AircraftParams, CliError> {
        let mut p = AircraftParams::default();
        for text in &self.assignments {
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

/// Writes the table (a header line, then the rows in the shortest form that reads back
/// to each number) to `csv`, or to standard output. A file is written beside its target
/// and renamed: a failed write leaves no half table.
fn write_table<R: AsRef<[f64]>>(
    csv: Option<&Path>,
    header: &str,
    rows: impl IntoIterator<Item = R>,
) -> CliResult {
    let write = |out: &mut dyn Write| -> std::io::Result<()> {
        writeln!(out, "{header}")?;
        let mut number = zmij::Buffer::new();
        for row in rows {
            write_row(out, &mut number, row.as_ref())?;
        }
        out.flush()
    };
    let failed = |e: std::io::Error| CliError::Failed(format!("cannot write output: {e}"));
    let Some(path) = csv else {
        return write(&mut BufWriter::new(std::io::stdout().lock())).map_err(failed);
    };
    let partial = path.with_extension("csv.partial");
    let file = std::fs::File::create(&partial)
        .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", partial.display())))?;
    if let Err(e) = write(&mut BufWriter::new(file)) {
        let _ = std::fs::remove_file(&partial);
        return Err(failed(e));
    }
    std::fs::rename(&partial, path)
        .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))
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
    let rows = history
        .times
        .iter()
        .zip(&history.states)
        .zip(&history.loads)
        .map(|((t, x), loads)| {
            let mut row = [0.0; 1 + TAXI_STATES + 2];
            row[0] = *t;
            row[1..=TAXI_STATES].copy_from_slice(x);
            row[TAXI_STATES + 1..].copy_from_slice(loads);
            row
        });
    write_table(request.csv, &names.join(","), rows)?;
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
            onset_on_aircraft(&run.gear, &run.aircraft, range)
                .ok()
                .flatten()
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

/// What `onset-curve --on-aircraft` was asked for.
pub struct OnsetCurveRequest<'a> {
    pub gear: Parameters,
    pub aircraft: AircraftParams,
    /// The aircraft parameter varied, by its FMU name.
    pub param: &'a str,
    pub values: (f64, f64),
    pub points: usize,
    pub speeds: (f64, f64),
    pub csv: Option<&'a Path>,
    pub plot: Option<&'a Path>,
}

/// The onset on the aircraft against one of its parameters, beside the onset on a rigid
/// mount at the same nose-wheel load (which the parameter may move): an exact Hopf
/// point at each value.
pub fn onset_curve(request: OnsetCurveRequest) -> CliResult {
    use nose_gear_shimmy::analysis::plot::{LegendAt, LineStyle, Panel};
    use nose_gear_shimmy::onset::hopf_points;
    let (from, to) = request.values;
    let mut rows: Vec<[f64; 6]> = Vec::with_capacity(request.points);
    for k in 0..request.points {
        let value = from + (to - from) * k as f64 / (request.points - 1) as f64;
        let mut aircraft = request.aircraft;
        aircraft
            .set(request.param, value)
            .map_err(|e| CliError::Usage(format!("--param {}: {e}", request.param)))?;
        let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
        let on = onset_on_aircraft(&request.gear, &aircraft, request.speeds)
            .map_err(|e| CliError::Usage(e.to_string()))?;
        let rigid = hopf_points(&request.gear, aircraft.nose_load(), request.speeds)
            .map_err(|e| CliError::Usage(e.to_string()))?;
        let off = rigid.iter().find(|h| h.destabilising());
        rows.push([
            value,
            on.as_ref().map_or(f64::NAN, |h| h.speed),
            on.as_ref().map_or(f64::NAN, |h| hz(h.omega)),
            aircraft.nose_load(),
            off.map_or(f64::NAN, |h| h.speed),
            off.map_or(f64::NAN, |h| hz(h.omega)),
        ]);
    }
    let header = format!(
        "{},onset_on_aircraft,frequency_on_aircraft_hz,nose_load,onset_rigid_mount,frequency_rigid_mount_hz",
        request.param
    );
    write_table(request.csv, &header, &rows)?;
    if let Some(path) = request.plot {
        let series = |column: usize| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| r[column].is_finite())
                .map(|r| (r[0], r[column]))
                .collect()
        };
        let label = format!("aircraft parameter {} (SI units)", request.param);
        // Each panel's axis spans its data: the airframe moves the onset by per cent.
        let span = |columns: [usize; 2]| {
            let values = rows
                .iter()
                .flat_map(|r| columns.map(|c| r[c]))
                .filter(|v| v.is_finite());
            let (low, high) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
            let pad = 0.1 * (high - low).max(1e-3 * high.abs());
            (low < high).then_some((low - pad, high + 3.0 * pad))
        };
        let mut speed = Panel::new(
            &format!(
                "Shimmy onset on the example aircraft against {} ({} tyre)",
                request.param, request.gear.tyre
            ),
            &label,
            "shimmy onset speed V (m/s)",
        );
        speed.legend = LegendAt::LowerRight;
        speed.y_range = span([1, 4]);
        speed.add("on the aircraft", series(1), LineStyle::Solid, 0);
        speed.add(
            "on a rigid mount, at the same nose-wheel load",
            series(4),
            LineStyle::Dashed,
            1,
        );
        // The aircraft as given, when the range holds it.
        if let (Some(value), Ok(Some(h))) = (
            request.aircraft.get(request.param),
            onset_on_aircraft(&request.gear, &request.aircraft, request.speeds),
        ) {
            if (from.min(to)..=from.max(to)).contains(&value) {
                speed.add(
                    &format!("this aircraft, {} = {value}", request.param),
                    vec![(value, h.speed)],
                    LineStyle::Markers,
                    6,
                );
            }
        }
        let mut frequency = Panel::new("Shimmy frequency at the onset", &label, "frequency (Hz)");
        frequency.legend = LegendAt::UpperRight;
        frequency.y_range = span([2, 5]);
        frequency.add("on the aircraft", series(2), LineStyle::Solid, 0);
        frequency.add("on a rigid mount", series(5), LineStyle::Dashed, 1);
        plot::save(path, None, &[speed, frequency], 1100, 420)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("plot written to {}", path.display());
    }
    Ok(())
}
