use super::on_aircraft::{self, AircraftArgs, TaxiRequest};
use super::{finite, CliError, CliResult, ModelArgs};
use clap::Args;
use nose_gear_shimmy::analysis::plot;
use nose_gear_shimmy::analysis::time_plot::RunFigure;
use nose_gear_shimmy::csv_output::{write_columns_while, CsvError};
use nose_gear_shimmy::model::{Coupling, Ramp, COUPLING_NAMES};
use nose_gear_shimmy::params::Parameters;
use nose_gear_shimmy::time_history::{
    sample_count, simulate_coupled_each, RunError, SpeedProfile, COLUMNS, COUPLED_COLUMNS,
    DEFAULT_LOAD,
};
use std::io::{BufWriter, Write};

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Constant forward speed (m/s).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<f64>,
    /// Speed ramp V0:V1 (m/s), linear over the duration.
    #[arg(long = "speed-ramp", value_name = "V0:V1")]
    speed_ramp: Option<String>,
    /// Simulated time (s).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    duration: f64,
    /// Vertical load F_z (N).
    #[arg(long, default_value_t = DEFAULT_LOAD, allow_hyphen_values = true)]
    load: f64,
    /// Initial yaw angle in degrees (overrides psi0).
    #[arg(long = "psi0-deg", allow_hyphen_values = true)]
    psi0_deg: Option<f64>,
    /// Output sample spacing (s).
    #[arg(
        long = "output-interval",
        default_value_t = 1e-3,
        allow_hyphen_values = true
    )]
    output_interval: f64,
    /// Write the CSV here instead of standard output.
    #[arg(long)]
    csv: Option<std::path::PathBuf>,
    /// Also draw ψ(t), F_y(t) and M_z(t) (with the speed on a second axis when it
    /// ramps) to this .png or .svg file.
    #[arg(long)]
    plot: Option<std::path::PathBuf>,
    /// A coupling input to the airframe, constant (NAME=VALUE) or linear over the
    /// duration (NAME=START:END): vLat (m/s), yawRate (rad/s), steeringAngle (rad),
    /// steeringTorque (N.m); repeatable. With any, the CSV also has the loads on the
    /// airframe (FxAirframe, FyAirframe, MzAirframe).
    #[arg(long = "input", value_name = "NAME=VALUE|NAME=START:END")]
    inputs: Vec<String>,
    /// The gear under the example aircraft (docs/aircraft.md), gear and aircraft
    /// integrated as one system: the speed (or ramp) is the aircraft's, the nose-wheel
    /// load its static one, `--input steeringAngle=VALUE` its steering command. The CSV
    /// has every state of both and the loads on the airframe.
    #[arg(long = "on-aircraft", conflicts_with = "load")]
    on_aircraft: bool,
    #[command(flatten)]
    aircraft: AircraftArgs,
}

/// `--on-aircraft`: the steering command, the one coupling input the pilot sets (the
/// others are the aircraft's motion).
fn steering_command(coupling: &Coupling) -> Result<f64, CliError> {
    let mut steering = 0.0;
    for (name, ramp) in COUPLING_NAMES.iter().zip(coupling.ramps()) {
        let set = ramp.value != 0.0 || ramp.rate != 0.0;
        match (*name, set) {
            (_, false) => {}
            ("steeringAngle", true) if ramp.rate == 0.0 => steering = ramp.value,
            ("steeringAngle", true) => {
                return Err(CliError::Usage(
                    "--on-aircraft takes a constant steering command (--input steeringAngle=VALUE)".into(),
                ))
            }
            (other, true) => {
                return Err(CliError::Usage(format!(
                    "--on-aircraft: {other} is the aircraft's, not an input (only --input steeringAngle=VALUE is)"
                )))
            }
        }
    }
    Ok(steering)
}

/// The coupling inputs of `--input`, each a ramp from t = 0 over `duration`.
fn parse_coupling(texts: &[String], duration: f64) -> Result<Coupling, CliError> {
    let mut coupling = Coupling::default();
    for text in texts {
        let bad = |why: &str| {
            CliError::Usage(format!(
                "--input '{text}': {why} (NAME=VALUE or NAME=START:END, NAME one of {})",
                COUPLING_NAMES.join(", ")
            ))
        };
        let (name, values) = text.split_once('=').ok_or_else(|| bad("no '='"))?;
        let index = COUPLING_NAMES
            .iter()
            .position(|n| *n == name.trim())
            .ok_or_else(|| bad("unknown input"))?;
        let number = |t: &str| -> Result<f64, CliError> {
            match t.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad("not a finite number")),
            }
        };
        let (start, end) = match values.split_once(':') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => (number(values)?, number(values)?),
        };
        let rate = if end == start {
            0.0
        } else {
            (end - start) / duration
        };
        if !rate.is_finite() {
            return Err(bad("a ramp needs a duration > 0"));
        }
        if let Some(ramp) = coupling.ramp_mut(index) {
            *ramp = Ramp { value: start, rate };
        }
    }
    Ok(coupling)
}

fn parse_ramp(text: &str) -> Result<SpeedProfile, CliError> {
    let bad = || {
        CliError::Usage(format!(
            "--speed-ramp '{text}' must be V0:V1 with speeds in m/s"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let from: f64 = a.trim().parse().map_err(|_| bad())?;
    let to: f64 = b.trim().parse().map_err(|_| bad())?;
    Ok(SpeedProfile::Ramp { from, to })
}

pub fn run(args: &SimulateArgs) -> CliResult {
    let mut params = args.model.parameters()?;
    if let Some(deg) = args.psi0_deg {
        params
            .set("psi0", finite("--psi0-deg", deg)?.to_radians())
            .map_err(|e| CliError::Usage(e.to_string()))?;
    }
    let profile = match (args.speed, &args.speed_ramp) {
        (Some(_), Some(_)) => {
            return Err(CliError::Usage(
                "give either --speed or --speed-ramp, not both".into(),
            ))
        }
        (Some(v), None) => SpeedProfile::Constant(v),
        (None, Some(r)) => parse_ramp(r)?,
        (None, None) => {
            return Err(CliError::Usage(
                "--speed V or --speed-ramp V0:V1 is required".into(),
            ))
        }
    };
    for (name, v) in match profile {
        SpeedProfile::Constant(v) => vec![("--speed", v)],
        SpeedProfile::Ramp { from, to } => {
            vec![("--speed-ramp start", from), ("--speed-ramp end", to)]
        }
    } {
        if !(v.is_finite() && v >= 0.0) {
            return Err(CliError::Usage(format!(
                "{name} must be a finite speed >= 0 m/s, got {v}"
            )));
        }
    }
    let coupling = parse_coupling(&args.inputs, args.duration)?;
    if !args.on_aircraft && !args.aircraft.assignments.is_empty() {
        return Err(CliError::Usage("--aircraft needs --on-aircraft".into()));
    }
    if let Some(path) = &args.plot {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "svg")) {
            return Err(CliError::Usage(format!(
                "--plot '{}' must end in .png or .svg",
                path.display()
            )));
        }
    }
    if args.on_aircraft {
        return on_aircraft::simulate(TaxiRequest {
            gear: params,
            aircraft: args.aircraft.parameters()?,
            speed: profile.start_and_rate(args.duration),
            steering: steering_command(&coupling)?,
            duration: args.duration,
            interval: args.output_interval,
            csv: args.csv.as_deref(),
            plot: args.plot.as_deref(),
        });
    }
    // Each sample is written as it is computed, through a buffer: memory stays the same
    // whatever the duration. Written to a temporary file first, so that a failed run
    // leaves no half-written CSV behind.
    let (mut out, partial): (Box<dyn Write + Send>, Option<std::path::PathBuf>) = match &args.csv {
        Some(path) => {
            let partial = path.with_extension("csv.partial");
            let file = std::fs::File::create(&partial)
                .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
            (
                Box::new(BufWriter::with_capacity(1 << 16, file)),
                Some(partial),
            )
        }
        None => (
            Box::new(BufWriter::with_capacity(1 << 16, std::io::stdout())),
            None,
        ),
    };
    let mut figure = args
        .plot
        .as_ref()
        .map(|_| RunFigure::new(sample_count(args.duration, args.output_interval)));
    let written = write_csv(
        &mut *out,
        &params,
        profile,
        &coupling,
        args,
        figure.as_mut(),
    )
    .and_then(|()| {
        out.flush()
            .map_err(|e| CliError::Failed(format!("cannot write output: {e}")))
    });
    drop(out);
    match (written, partial, &args.csv) {
        (Ok(()), Some(partial), Some(path)) => std::fs::rename(&partial, path)
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?,
        (Err(e), Some(partial), _) => {
            let _ = std::fs::remove_file(partial);
            return Err(e);
        }
        (result, _, _) => result?,
    }
    if let (Some(path), Some(figure)) = (&args.plot, figure) {
        let speed = match profile {
            SpeedProfile::Constant(v) => format!("V = {v} m/s"),
            SpeedProfile::Ramp { from, to } => format!("V = {from} → {to} m/s"),
        };
        let title = format!("{} tyre, {speed}, F_z = {} N", params.tyre, args.load);
        let speed_axis = Some(profile.start_and_rate(args.duration));
        plot::save(path, None, &figure.panels(&title, speed_axis), 1100, 330)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("plot written to {}", path.display());
    }
    Ok(())
}

fn write_csv(
    out: &mut (dyn Write + Send),
    params: &Parameters,
    profile: SpeedProfile,
    coupling: &Coupling,
    args: &SimulateArgs,
    mut figure: Option<&mut RunFigure>,
) -> CliResult {
    let columns: &'static [_] = match args.inputs.is_empty() {
        true => &COLUMNS,
        false => &COUPLED_COLUMNS,
    };
    write_columns_while(out, columns, |rows| {
        simulate_coupled_each(
            params,
            profile,
            args.load,
            coupling,
            args.duration,
            args.output_interval,
            |s| {
                if let Some(f) = figure.as_deref_mut() {
                    f.push(s);
                }
                rows(s)
            },
        )
    })
    .map_err(|e| match e {
        CsvError::Write(e) => CliError::Failed(format!("cannot write output: {e}")),
        CsvError::Run(RunError::Step(s)) => CliError::Failed(s.to_string()),
        CsvError::Run(RunError::Sink(m)) => CliError::Failed(m),
        CsvError::Run(other) => CliError::Usage(other.to_string()),
    })
}
