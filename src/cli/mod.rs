//! Command-line front end: argument parsing and output formatting only; the work is
//! done by the library.

mod bifurcation;
mod fmu;
mod hopf;
mod on_aircraft;
mod onset_curve;
mod report;
mod simulate;
mod study;

use clap::{Args, Parser, Subcommand};
use nose_gear_shimmy::params::{Parameters, TyreKind};

pub enum CliError {
    /// The command line was wrong (exit code 2).
    Usage(String),
    /// The work itself failed (exit code 1).
    Failed(String),
}

pub type CliResult = Result<(), CliError>;

#[derive(Parser)]
#[command(
    name = "shimmy",
    version,
    about = "Nose-landing-gear shimmy: simulation, onset speed, bifurcation analysis, FMU"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Time history of the gear (CSV: time,psi,psiDot,y,alpha,Fy,Mz).
    Simulate(simulate::SimulateArgs),
    /// Exact shimmy-onset speed(s) from the linearised equations.
    Hopf(hopf::HopfArgs),
    /// Limit-cycle amplitude against speed (continuation or sweep).
    Bifurcation(bifurcation::BifurcationArgs),
    /// Onset speed as a continuous curve against one parameter.
    OnsetCurve(onset_curve::OnsetCurveArgs),
    /// Onset speeds of many cases (a CSV of cases or a sampling design), in parallel.
    Study(study::StudyArgs),
    /// Reproduce every figure and claim of the paper.
    Report(report::ReportArgs),
    /// Build fmu/NoseGearShimmy.fmu.
    Fmu(fmu::FmuArgs),
}

/// `--tyre`'s help, from the tyre registry.
fn tyre_help() -> String {
    format!("Tyre model: {}", TyreKind::cli_names_text())
}

/// `--tyre`'s long help (`--help`): every model with its one-line description.
fn tyre_long_help() -> String {
    let models: Vec<String> = TyreKind::all()
        .map(|t| format!("  {}: {}", t.cli_name(), t.entry().description))
        .collect();
    format!("Tyre model, one of\n{}", models.join("\n"))
}

/// Options every subcommand takes.
#[derive(Args, Clone, Debug)]
pub struct ModelArgs {
    /// Tyre model (see the list below).
    #[arg(long, default_value = "somieski", help = tyre_help(), long_help = tyre_long_help())]
    pub tyre: String,
    /// Set a parameter by its FMU name, in SI units (repeatable), e.g. --set sigma=0.25.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

impl ModelArgs {
    /// The parameter set: defaults, then the tyre, then each `--set` in order.
    pub fn parameters(&self) -> Result<Parameters, CliError> {
        let tyre = TyreKind::from_cli_name(&self.tyre).ok_or_else(|| {
            CliError::Usage(format!(
                "unknown tyre model '{}' (use {})",
                self.tyre,
                TyreKind::cli_names_text()
            ))
        })?;
        let mut p = Parameters {
            tyre,
            ..Parameters::default()
        };
        for assignment in &self.set {
            p.set_assignment(assignment)
                .map_err(|e| CliError::Usage(e.to_string()))?;
        }
        Ok(p)
    }
}

pub fn run() -> CliResult {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return Ok(());
            }
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            return Err(CliError::Usage(
                first.trim_start_matches("error: ").to_string(),
            ));
        }
    };
    match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Hopf(args) => hopf::run(&args),
        Command::Bifurcation(args) => bifurcation::run(&args),
        Command::OnsetCurve(args) => onset_curve::run(&args),
        Command::Study(args) => study::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Fmu(args) => fmu::run(&args),
    }
}

/// Parses a finite number, naming the option on failure.
pub fn finite(option: &str, value: f64) -> Result<f64, CliError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CliError::Usage(format!(
            "{option} must be a finite number, got {value}"
        )))
    }
}

/// A plot file must be .svg or .png (the two formats the plots are written in).
pub fn check_plot_path(path: &std::path::Path) -> Result<(), CliError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if matches!(ext.to_ascii_lowercase().as_str(), "svg" | "png") {
        Ok(())
    } else {
        Err(CliError::Usage(format!(
            "--plot '{}' must end in .svg or .png",
            path.display()
        )))
    }
}
