use super::{finite, CliError, CliResult, ModelArgs};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use nose_gear_shimmy::analysis::branch::Options;
use nose_gear_shimmy::analysis::study::{
    cases_from_csv, cases_from_design, column_names, exceedance, plot_study, results_csv,
    run_study, sensitivity, status_counts, Axis, Design, Sampling, StudyOptions,
};
use nose_gear_shimmy::analysis::AnalysisError;
use nose_gear_shimmy::onset::DEFAULT_SCAN;
use nose_gear_shimmy::time_history::DEFAULT_LOAD;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Compute {
    /// Every Hopf point in the speed range, with frequency and criticality.
    Onset,
    /// The onset, and the limit-cycle amplitude at each --amplitude-at speed.
    Amplitude,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum DesignArg {
    /// Full factorial: --samples equally spaced values per axis (ends included), or
    /// NAME=LO:HI:N for N on that axis.
    Grid,
    /// Latin hypercube of --samples cases (seeded).
    Lhs,
    /// Owen-scrambled Sobol sequence of --samples cases (seeded; at most 65536).
    Sobol,
}

#[derive(Args)]
#[command(after_help = after_help())]
pub struct StudyArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Cases from a CSV file: a header of parameter names (and optionally 'tyre'), one
    /// row per case; an empty cell keeps the base value.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["vary", "samples", "design", "seed"])]
    cases: Option<PathBuf>,
    /// Vary a parameter over [LO, HI] (repeatable), e.g. --vary sigma=0.25:0.35.
    #[arg(long, value_name = "NAME=LO:HI[:N]", allow_hyphen_values = true)]
    vary: Vec<String>,
    /// Number of cases (lhs, sobol) or of points per axis (grid).
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Sampling design of the --vary ranges.
    #[arg(long, value_enum, default_value_t = DesignArg::Lhs)]
    design: DesignArg,
    /// Seed of the lhs and sobol designs.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// What to compute for each case.
    #[arg(long, value_enum, default_value_t = Compute::Onset)]
    compute: Compute,
    /// Speeds (m/s) at which to compute the limit-cycle amplitude (half peak-to-peak psi,
    /// rad), e.g. 25,30,40; implies --compute amplitude (whose default is 25,30,40).
    #[arg(
        long,
        value_name = "V,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    amplitude_at: Vec<f64>,
    /// Lowest speed searched for Hopf points (m/s).
    #[arg(long, default_value_t = DEFAULT_SCAN.0, allow_hyphen_values = true)]
    from: f64,
    /// Highest speed searched for Hopf points (m/s).
    #[arg(long, default_value_t = DEFAULT_SCAN.1, allow_hyphen_values = true)]
    to: f64,
    /// Vertical load F_z (N).
    #[arg(long, default_value_t = DEFAULT_LOAD, allow_hyphen_values = true)]
    load: f64,
    /// Write the results (CSV, one row per case) here instead of standard output
    /// (`--csv`, as every subcommand that writes a table; `--out` also works).
    #[arg(long = "csv", visible_alias = "out", value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write the figures (PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// A limit speed (m/s): print the fraction of cases with onset below it (95 % Wilson
    /// interval) and mark it on the figures.
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    limit: Option<f64>,
    /// Threads (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

fn after_help() -> String {
    format!(
        "Output columns: case, tyre, the input parameters, onset_speed (first loss of stability, \
         m/s), onset_frequency_hz, onset_criticality, onset_first_lyapunov, hopf_count, \
         hopf_points (SPEED:FREQUENCY_HZ:CRITICALITY:loss|gain;...), amplitude_psi_at_V (rad) \
         for each --amplitude-at speed, status (ok, no_onset, unstable, invalid, failed) and \
         reason.\n\nColumns of a --cases file: {}.",
        column_names()
    )
}

fn to_cli(e: AnalysisError) -> CliError {
    match e {
        AnalysisError::Invalid(m) => CliError::Usage(m),
        other => CliError::Failed(other.to_string()),
    }
}

pub fn run(args: &StudyArgs) -> CliResult {
    let base = args.model.parameters()?;
    let from = finite("--from", args.from)?;
    let to = finite("--to", args.to)?;
    let load = finite("--load", args.load)?;
    let mut amplitude_at = args.amplitude_at.clone();
    if args.compute == Compute::Amplitude && amplitude_at.is_empty() {
        amplitude_at = vec![25.0, 30.0, 40.0];
    }
    let options = StudyOptions {
        load,
        speed_range: (from, to),
        amplitude_at,
        branch: Options::default(),
    };
    options.check().map_err(to_cli)?;
    if let Some(limit) = args.limit {
        let limit = finite("--limit", limit)?;
        if !(limit > from && limit <= to) {
            return Err(CliError::Usage(format!(
                "--limit must lie in the speed range ({from}, {to}] m/s, got {limit}"
            )));
        }
    }
    if args.threads == Some(0) {
        return Err(CliError::Usage("--threads must be at least 1".into()));
    }

    let set = match &args.cases {
        Some(path) => {
            let data = std::fs::read(path)
                .map_err(|e| CliError::Usage(format!("cannot read {}: {e}", path.display())))?;
            cases_from_csv(&data, &path.display().to_string()).map_err(to_cli)?
        }
        None => {
            if args.vary.is_empty() {
                return Err(CliError::Usage(
                    "give the cases: --cases FILE, or at least one --vary NAME=LO:HI".into(),
                ));
            }
            let axes = args
                .vary
                .iter()
                .map(|v| Axis::parse(v))
                .collect::<Result<Vec<_>, _>>()
                .map_err(to_cli)?;
            let design = match args.design {
                DesignArg::Grid => Design::Grid,
                DesignArg::Lhs => Design::Lhs,
                DesignArg::Sobol => Design::Sobol,
            };
            cases_from_design(&Sampling {
                axes,
                design,
                samples: args.samples,
                seed: args.seed,
            })
            .map_err(to_cli)?
        }
    };

    // Open the outputs before the work, so that a wrong path fails at once.
    let mut out_file = match &args.out {
        Some(path) => Some(
            std::fs::File::create(path)
                .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?,
        ),
        None => None,
    };
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", dir.display())))?;
    }

    let n = set.cases.len();
    let threads = args
        .threads
        .unwrap_or_else(nose_gear_shimmy::analysis::study::default_threads);
    let pb = if std::io::stderr().is_terminal() {
        let pb = ProgressBar::new(n as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "study [{bar:30}] {pos}/{len} cases {elapsed_precise} (eta {eta})",
        ) {
            pb.set_style(style.progress_chars("=> "));
        }
        pb
    } else {
        ProgressBar::hidden()
    };
    let started = Instant::now();
    let tick = || pb.inc(1);
    let results = run_study(&base, &set, &options, Some(threads), &tick);
    pb.finish_and_clear();
    let results = results.map_err(to_cli)?;
    let elapsed = started.elapsed().as_secs_f64();

    let csv = results_csv(&set, &options, &results);
    match &mut out_file {
        Some(f) => f.write_all(csv.as_bytes()).map_err(|e| {
            CliError::Failed(format!(
                "cannot write {}: {e}",
                args.out
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string())
            ))
        })?,
        None => std::io::stdout()
            .write_all(csv.as_bytes())
            .map_err(|e| CliError::Failed(format!("cannot write output: {e}")))?,
    }

    let counts: Vec<String> = status_counts(&results)
        .into_iter()
        .filter(|(_, k)| *k > 0)
        .map(|(s, k)| format!("{k} {}", s.as_str()))
        .collect();
    eprintln!(
        "{} ({} tyre base): {n} cases in {elapsed:.3} s on {threads} thread(s), {:.3} ms per case per thread; {}",
        set.describe(),
        base.tyre.cli_name(),
        1e3 * elapsed * threads as f64 / n.max(1) as f64,
        counts.join(", ")
    );
    let limit = args.limit.map(|l| exceedance(&results, l));
    if let Some(l) = &limit {
        if l.cases == 0 {
            eprintln!(
                "no case has an onset placed against {} m/s: no fraction",
                l.limit
            );
        } else {
            eprintln!(
                "onset below {} m/s: {} of {} cases, fraction {:.4}, 95 % Wilson interval [{:.4}, {:.4}]",
                l.limit, l.below, l.cases, l.fraction, l.interval.0, l.interval.1
            );
        }
    }
    match sensitivity(&set, &results) {
        Ok(s) => {
            let terms: Vec<String> = s
                .ranking
                .iter()
                .map(|(name, b)| format!("{name} {b:+.4}"))
                .collect();
            eprintln!(
                "sensitivity (SRRC of onset on the varied parameters, {} cases, R² = {:.4}): {}",
                s.cases,
                s.r2,
                terms.join(", ")
            );
        }
        Err(e) if set.cases.len() > 1 => eprintln!("no sensitivity ranking: {e}"),
        Err(_) => {}
    }
    if let Some(dir) = &args.plot {
        match plot_study(dir, &set, &results, &options, limit.as_ref(), base.tyre) {
            Ok(paths) => {
                for p in paths {
                    eprintln!("figure written to {}", p.display());
                }
            }
            Err(AnalysisError::NoOnset(m)) => eprintln!("no figures: {m}"),
            Err(e) => return Err(to_cli(e)),
        }
    }
    Ok(())
}
