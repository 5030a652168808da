use super::{finite, CliError, CliResult, ModelArgs};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use nose_gear_shimmy::analysis::branch::Options;
use nose_gear_shimmy::analysis::study::{
    cases_from_csv, cases_from_design, column_names, exceedance, plot_study, read_results_prefix,
    result_row, results_header, run_case, run_study_in_order, sensitivity, status_counts, Axis,
    CaseResult, Design, Sampling, StudyOptions,
};
use nose_gear_shimmy::analysis::AnalysisError;
use nose_gear_shimmy::onset::DEFAULT_SCAN;
use nose_gear_shimmy::time_history::DEFAULT_LOAD;
use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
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
    /// Each row is written as its case finishes (in case order), so a study that is
    /// stopped leaves the header and the rows done so far.
    #[arg(long = "csv", visible_alias = "out", value_name = "FILE")]
    out: Option<PathBuf>,
    /// Continue the study in the --csv file that an interrupted run of the same command
    /// left: keep its complete rows, compute the remaining cases and append them (the
    /// file then is what an uninterrupted run writes). Refused, leaving the file as it
    /// is, unless the file is this study's table. A missing file starts the study anew.
    #[arg(long, requires = "out")]
    resume: bool,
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

    // A base outside its ranges is refused before anything is written.
    base.validate().map_err(|e| to_cli(e.into()))?;
    let header = format!("{}\n", results_header(&set, &options));
    // Open the outputs before the work, so that a wrong path fails at once.
    let (mut table, mut results) = match &args.out {
        Some(path) if args.resume => resume(path, &base, &set, &options, &header)?,
        Some(path) => {
            let file = File::create(path)
                .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
            let mut table = Table::file(file, path);
            table.write(&header)?;
            (table, Vec::new())
        }
        None => {
            let mut table = Table::Stdout;
            table.write(&header)?;
            (table, Vec::new())
        }
    };
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", dir.display())))?;
    }

    let n = set.cases.len();
    let kept = results.len();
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
        pb.set_position(kept as u64);
        pb
    } else {
        ProgressBar::hidden()
    };
    let started = Instant::now();
    let tick = || pb.inc(1);
    let mut write_error = None;
    let run = run_study_in_order(
        &base,
        &set,
        &options,
        Some(threads),
        kept,
        &tick,
        &mut |r: CaseResult| match table.write(&result_row(&r)) {
            Ok(()) => {
                results.push(r);
                true
            }
            Err(e) => {
                write_error = Some(e);
                false
            }
        },
    );
    pb.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    run.map_err(to_cli)?;
    let elapsed = started.elapsed().as_secs_f64();
    let computed = n - kept;

    let counts: Vec<String> = status_counts(&results)
        .into_iter()
        .filter(|(_, k)| *k > 0)
        .map(|(s, k)| format!("{k} {}", s.as_str()))
        .collect();
    let done = if kept > 0 {
        format!(
            "{kept} cases kept from {}, {computed} computed",
            args.out.as_deref().unwrap_or(Path::new("")).display()
        )
    } else {
        format!("{n} cases")
    };
    eprintln!(
        "{} ({} tyre base): {done} in {elapsed:.3} s on {threads} thread(s), {:.3} ms per case per thread; {}",
        set.describe(),
        base.tyre.cli_name(),
        1e3 * elapsed * threads as f64 / computed.max(1) as f64,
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

/// Where the table goes: each row is written whole, with one call, as soon as it is
/// known, so that the destination holds the header and complete rows whenever the
/// process stops. A file is written unbuffered (every row reaches the kernel at once);
/// standard output is flushed after every row.
enum Table {
    File {
        file: File,
        path: PathBuf,
        /// Bytes of the header and complete rows in the file.
        written: u64,
        /// Lines written (the header is one).
        lines: usize,
    },
    Stdout,
}

impl Table {
    fn file(file: File, path: &Path) -> Table {
        Table::File {
            file,
            path: path.to_path_buf(),
            written: 0,
            lines: 0,
        }
    }

    fn write(&mut self, text: &str) -> Result<(), CliError> {
        match self {
            Table::File {
                file,
                path,
                written,
                lines,
            } => match file.write_all(text.as_bytes()) {
                Ok(()) => {
                    *written += text.len() as u64;
                    *lines += 1;
                    Ok(())
                }
                Err(e) => {
                    // A short write (a full disk, a file-size limit) may have left part
                    // of the row: cut it off, so that the rows before stay a valid table.
                    let _ = file.set_len(*written);
                    let kept = match *lines {
                        0 => "nothing was written".to_string(),
                        1 => "the header written before is kept".to_string(),
                        k => format!("the header and the {} rows written before are kept", k - 1),
                    };
                    Err(CliError::Failed(format!(
                        "cannot write {}: {e}; the study is stopped and {kept} (continue it with --resume)",
                        path.display()
                    )))
                }
            },
            Table::Stdout => {
                let mut out = std::io::stdout().lock();
                out.write_all(text.as_bytes())
                    .and_then(|()| out.flush())
                    .map_err(|e| CliError::Failed(format!("cannot write output: {e}")))
            }
        }
    }
}

/// Opens the table an interrupted run left at `path` to continue it: checks that it
/// is this study's, reads back its complete rows, cuts off a trailing incomplete one
/// and positions at the end. Nothing is changed when the file is refused.
fn resume(
    path: &Path,
    base: &nose_gear_shimmy::params::Parameters,
    set: &nose_gear_shimmy::analysis::study::CaseSet,
    options: &StudyOptions,
    header: &str,
) -> Result<(Table, Vec<CaseResult>), CliError> {
    let data = match std::fs::read(path) {
        Ok(data) => data,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => {
            return Err(CliError::Failed(format!(
                "cannot read {}: {e}",
                path.display()
            )))
        }
    };
    let refuse = |why: String| {
        CliError::Usage(format!(
            "cannot resume {} (the file is left as it is): {why}",
            path.display()
        ))
    };
    let text = match std::str::from_utf8(&data) {
        Ok(text) => text,
        // A character cut by the end of the file lies in the incomplete last row.
        Err(e) if e.error_len().is_none() => {
            std::str::from_utf8(&data[..e.valid_up_to()]).map_err(|e| refuse(e.to_string()))?
        }
        Err(_) => return Err(refuse("it is not a text file".into())),
    };
    let prefix = read_results_prefix(set, options, text).map_err(|e| match e {
        AnalysisError::Invalid(m) => refuse(m),
        other => refuse(other.to_string()),
    })?;
    // The header and the inputs do not show every option (--set of a parameter not
    // varied, --from, --to, --load): the last kept case is computed again and must give
    // its row byte for byte. (A case that panicked is not checked.)
    if let Some(k) = prefix.results.len().checked_sub(1) {
        let again = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            result_row(&run_case(base, &set.columns, &set.cases[k], options))
        }));
        if let Ok(row) = again {
            let kept = &text[..prefix.kept];
            let same = kept.ends_with(&row) && kept[..kept.len() - row.len()].ends_with('\n');
            if !same {
                return Err(refuse(format!(
                    "its row {} is not what this study computes for case {} (another --set, \
                     --tyre, --from, --to or --load?)",
                    k + 1,
                    set.cases[k].index
                )));
            }
        }
    }
    let cannot =
        |e: std::io::Error| CliError::Failed(format!("cannot write {}: {e}", path.display()));
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(cannot)?;
    file.set_len(prefix.kept as u64).map_err(cannot)?;
    let mut table = Table::File {
        written: prefix.kept as u64,
        lines: if prefix.kept == 0 {
            0
        } else {
            1 + prefix.results.len()
        },
        path: path.to_path_buf(),
        file: {
            use std::io::{Seek, SeekFrom};
            file.seek(SeekFrom::End(0)).map_err(cannot)?;
            file
        },
    };
    if prefix.kept == 0 {
        table.write(header)?;
    }
    Ok((table, prefix.results))
}
