use super::on_aircraft::{self, AircraftArgs, OnsetCurveRequest};
use super::{finite, CliError, CliResult, ModelArgs};
use clap::Args;
use nose_gear_shimmy::analysis::onset_curve::onset_curve;
use nose_gear_shimmy::analysis::output::{onset_csv, onset_panel};
use nose_gear_shimmy::analysis::{plot, AnalysisError};
use nose_gear_shimmy::onset::DEFAULT_SCAN;
use nose_gear_shimmy::time_history::DEFAULT_LOAD;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct OnsetCurveArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Parameter to vary, by its FMU name (e.g. sigma, cvs, c, e).
    #[arg(long)]
    param: String,
    /// Lowest parameter value (SI units).
    #[arg(long, allow_hyphen_values = true)]
    from: f64,
    /// Highest parameter value (SI units).
    #[arg(long, allow_hyphen_values = true)]
    to: f64,
    /// Lowest speed searched for the onset (m/s).
    #[arg(long = "speed-from", default_value_t = DEFAULT_SCAN.0, allow_hyphen_values = true)]
    speed_from: f64,
    /// Highest speed searched for the onset (m/s).
    #[arg(long = "speed-to", default_value_t = DEFAULT_SCAN.1, allow_hyphen_values = true)]
    speed_to: f64,
    /// About this many points along the curve.
    #[arg(long, default_value_t = 100)]
    points: usize,
    /// Vertical load F_z (N).
    #[arg(long, default_value_t = DEFAULT_LOAD, allow_hyphen_values = true)]
    load: f64,
    /// Write the CSV here instead of standard output.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write a plot (.svg or .png).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The onset of the gear under the example aircraft (docs/aircraft.md) against one
    /// of the aircraft's parameters (--param noseGearPosition, yawInertia, …), beside the
    /// onset on a rigid mount at the same nose-wheel load; --points values, evenly
    /// spaced.
    #[arg(long = "on-aircraft", conflicts_with = "load")]
    on_aircraft: bool,
    #[command(flatten)]
    aircraft: AircraftArgs,
}

fn to_cli(e: AnalysisError) -> CliError {
    match e {
        AnalysisError::Invalid(m) => CliError::Usage(m),
        other => CliError::Failed(other.to_string()),
    }
}

pub fn run(args: &OnsetCurveArgs) -> CliResult {
    let p = args.model.parameters()?;
    let from = finite("--from", args.from)?;
    let to = finite("--to", args.to)?;
    let load = finite("--load", args.load)?;
    if !(2..=10_000).contains(&args.points) {
        return Err(CliError::Usage(format!(
            "--points must be between 2 and 10000, got {}",
            args.points
        )));
    }
    if let Some(path) = &args.plot {
        super::check_plot_path(path)?;
    }
    if args.on_aircraft {
        return on_aircraft::onset_curve(OnsetCurveRequest {
            gear: p,
            aircraft: args.aircraft.parameters()?,
            param: &args.param,
            values: (from, to),
            points: args.points,
            speeds: (args.speed_from, args.speed_to),
            csv: args.csv.as_deref(),
            plot: args.plot.as_deref(),
        });
    }
    if !args.aircraft.assignments.is_empty() {
        return Err(CliError::Usage("--aircraft needs --on-aircraft".into()));
    }
    let started = Instant::now();
    let spinner = indicatif::ProgressBar::new_spinner();
    spinner.set_message(format!(
        "continuation of the Hopf condition in {}",
        args.param
    ));
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let c = onset_curve(
        &p,
        load,
        &args.param,
        (from, to),
        (args.speed_from, args.speed_to),
        args.points,
    );
    spinner.finish_and_clear();
    let c = c.map_err(to_cli)?;
    eprintln!(
        "{} points on {} curve(s) in {:.3} s",
        c.point_count(),
        c.curves.len(),
        started.elapsed().as_secs_f64()
    );
    for n in &c.notes {
        eprintln!("note: {n}");
    }
    if let Some(path) = &args.plot {
        let title = format!("Shimmy onset speed against {} ({} tyre)", c.param, p.tyre);
        plot::save(path, None, &[onset_panel(&[("", &c)], &title)], 1100, 560).map_err(to_cli)?;
        eprintln!("plot written to {}", path.display());
    }
    let csv = onset_csv(&c);
    match &args.csv {
        Some(path) => std::fs::write(path, csv)
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display()))),
        None => std::io::stdout()
            .write_all(csv.as_bytes())
            .map_err(|e| CliError::Failed(format!("cannot write output: {e}"))),
    }
}
