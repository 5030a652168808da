//! Parameter studies: the onset (and optionally limit-cycle amplitudes) of many cases,
//! computed in parallel, with their statistics and figures (`shimmy study`).
//!
//! - Cases come from a table ([`cases_from_csv`]: one row per case, columns named by
//!   the FMU's parameter names, an optional `tyre` column) or from a sampling design
//!   ([`Sampling`]: a full-factorial grid, a Latin hypercube or an Owen-scrambled Sobol
//!   sequence over `NAME=LO:HI` ranges).
//! - [`run_study`] computes every case on all cores. Each case is independent and the
//!   design is drawn before any case runs, so the results do not depend on the number
//!   of threads; they are returned in case order.
//! - A case that cannot be computed is reported in its row ([`Status`]) and the study
//!   goes on; only a malformed table or specification stops it.
//! - [`exceedance`] (the fraction of cases with onset below a limit, with its Wilson
//!   score interval), [`sensitivity`] (standardised rank-regression coefficients) and
//!   [`plot_study`] (histogram and empirical CDF, scatter plots, a 2-D map for a
//!   two-parameter grid, the sensitivity ranking).

use super::branch::{cycle_at_speed, Options};
use super::plot::{self, format_tick as tick, LegendAt, LineStyle, Panel, PALETTE};
use super::{check_speed_range, AnalysisError, MAX_SPEED};
use nalgebra::{DMatrix, DVector};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use shimmy_core::onset::{hopf_points, unstable_roots, Criticality, HopfPoint, OnsetError};
use shimmy_core::params::{find_param, ParamError, ParamType, Parameters, TyreKind, PARAMETERS};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Most cases one study may hold.
pub const MAX_CASES: usize = 1_000_000;
/// Most samples of the Sobol sequence used here (`sobol_burley`'s limit, 2¹⁶).
pub const MAX_SOBOL_SAMPLES: usize = 1 << 16;
/// Most dimensions of the Sobol sequence (`sobol_burley::NUM_DIMENSIONS`).
pub const MAX_SOBOL_DIMENSIONS: usize = sobol_burley::NUM_DIMENSIONS as usize;
/// The standard normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

// ---------------------------------------------------------------------------------------
// Sampling designs

/// How the varied parameters are sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// Full factorial: every combination of equally spaced values (ends included).
    Grid,
    /// Latin hypercube: each of the N equal strata of each parameter holds one sample.
    Lhs,
    /// Owen-scrambled Sobol sequence (seeded).
    Sobol,
}

impl Design {
    pub fn as_str(self) -> &'static str {
        match self {
            Design::Grid => "grid",
            Design::Lhs => "lhs",
            Design::Sobol => "sobol",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "grid" => Some(Design::Grid),
            "lhs" => Some(Design::Lhs),
            "sobol" => Some(Design::Sobol),
            _ => None,
        }
    }
}

/// One varied parameter: `NAME=LO:HI`, or `NAME=LO:HI:N` (N grid points on this axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    /// Grid points on this axis (grid design only); `None`: the study's `samples`.
    pub points: Option<usize>,
}

fn unknown_parameter(name: &str) -> String {
    ParamError::Unknown(name.to_string()).to_string()
}

impl Axis {
    /// Parses `NAME=LO:HI[:N]`. The bounds need not lie in the parameter's range:
    /// cases outside it are reported as invalid, one by one.
    pub fn parse(spec: &str) -> Result<Axis, AnalysisError> {
        let bad = |why: String| AnalysisError::Invalid(format!("--vary '{spec}': {why}"));
        let (name, range) = spec
            .split_once('=')
            .ok_or_else(|| bad("not of the form NAME=LO:HI".into()))?;
        let name = name.trim();
        let param = find_param(name).ok_or_else(|| bad(unknown_parameter(name)))?;
        if param.value_type == ParamType::Integer {
            return Err(bad(format!(
                "parameter '{name}' is an integer code, not a continuous parameter: set it \
                 with --set, or give it a column of a --cases file"
            )));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad("not of the form NAME=LO:HI or NAME=LO:HI:N".into()));
        }
        let number = |text: &str| -> Result<f64, AnalysisError> {
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(bad(format!("'{text}' is not a finite number"))),
                Err(_) => Err(bad(format!("'{text}' is not a number"))),
            }
        };
        let lo = number(parts[0])?;
        let hi = number(parts[1])?;
        if lo >= hi {
            return Err(bad(format!(
                "the range must satisfy LO < HI, got {lo}:{hi}"
            )));
        }
        let points = match parts.get(2) {
            None => None,
            Some(text) => match text.parse::<usize>() {
                Ok(n) if n >= 2 => Some(n),
                _ => {
                    return Err(bad(format!(
                        "'{text}' is not a number of grid points (an integer >= 2)"
                    )))
                }
            },
        };
        Ok(Axis {
            name: name.to_string(),
            lo,
            hi,
            points,
        })
    }
}

/// A sampling specification: the varied parameters and how they are sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    pub axes: Vec<Axis>,
    pub design: Design,
    /// LHS and Sobol: the number of cases. Grid: points per axis (unless an axis says
    /// `:N`), so that a grid has `samples`^d cases.
    pub samples: Option<usize>,
    pub seed: u64,
}

/// A uniform integer in [0, n) (Lemire's multiply-and-reject, unbiased).
fn below(rng: &mut ChaCha8Rng, n: u64) -> u64 {
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = u128::from(rng.next_u64()) * u128::from(n);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

/// A uniform double in [0, 1) with 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// `n` points of a Latin hypercube in [0, 1)^`dims`, row by row: in each dimension
/// the point of row i lies in stratum π(i) of n equal strata, π a random permutation
/// (Fisher–Yates), at a uniform position inside it. One ChaCha8 stream seeded with
/// `seed` draws everything, dimension by dimension, before any case is computed.
pub fn latin_hypercube(n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![vec![0.0; dims]; n];
    let mut perm: Vec<usize> = Vec::with_capacity(n);
    for d in 0..dims {
        perm.clear();
        perm.extend(0..n);
        for i in (1..n).rev() {
            let j = below(&mut rng, i as u64 + 1) as usize;
            perm.swap(i, j);
        }
        for (i, row) in points.iter_mut().enumerate() {
            let u = (perm[i] as f64 + unit(&mut rng)) / n as f64;
            // (k + u)/n rounds up to 1 only for u within an ulp of 1: keep it in its stratum.
            row[d] = u.min(1.0 - f64::EPSILON / 2.0);
        }
    }
    points
}

/// `n` points of the Owen-scrambled Sobol sequence in [0, 1)^`dims`
/// (`sobol_burley`, Burley's hash-based scrambling; one scramble per seed).
pub fn sobol_points(n: usize, dims: usize, seed: u64) -> Result<Vec<Vec<f64>>, AnalysisError> {
    if n > MAX_SOBOL_SAMPLES {
        return Err(AnalysisError::Invalid(format!(
            "--design sobol supports at most {MAX_SOBOL_SAMPLES} samples, got {n} (use --design lhs)"
        )));
    }
    if dims > MAX_SOBOL_DIMENSIONS {
        return Err(AnalysisError::Invalid(format!(
            "--design sobol supports at most {MAX_SOBOL_DIMENSIONS} varied parameters, got {dims}"
        )));
    }
    let seed = (seed ^ (seed >> 32)) as u32;
    Ok((0..n)
        .map(|i| {
            (0..dims)
                .map(|d| f64::from(sobol_burley::sample(i as u32, d as u32, seed)))
                .collect()
        })
        .collect())
}

/// The values of a grid axis: `n` equally spaced from `lo` to `hi`, both ends exact.
pub fn grid_values(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                hi
            } else {
                lo + (hi - lo) * (k as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Cases

/// One case: values for the study's parameter columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// 1, 2, … in the order of the design or of the table's rows.
    pub index: usize,
    /// A `tyreModel` code (from the `tyre` column), applied before the other values.
    pub tyre_code: Option<f64>,
    /// One per column; `None` (an empty cell) keeps the base value.
    pub values: Vec<Option<f64>>,
}

/// Where the cases came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    Table(String),
    Design(Sampling),
}

/// The cases of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSet {
    /// Parameter columns (FMU names), in order.
    pub columns: Vec<String>,
    pub cases: Vec<Case>,
    pub source: Source,
}

impl CaseSet {
    /// Points per axis when the cases are a grid design.
    pub fn grid_shape(&self) -> Option<Vec<usize>> {
        match &self.source {
            Source::Design(s) if s.design == Design::Grid => Some(
                s.axes
                    .iter()
                    .map(|a| a.points.or(s.samples).unwrap_or(0))
                    .collect(),
            ),
            _ => None,
        }
    }

    /// A few words on the design, for titles and messages.
    pub fn describe(&self) -> String {
        match &self.source {
            Source::Table(name) => format!("{} cases from {name}", self.cases.len()),
            Source::Design(s) => match s.design {
                Design::Grid => {
                    let shape: Vec<String> = self
                        .grid_shape()
                        .unwrap_or_default()
                        .iter()
                        .map(usize::to_string)
                        .collect();
                    format!("{} grid, {} cases", shape.join(" x "), self.cases.len())
                }
                d => format!(
                    "{}, {} cases, seed {}",
                    d.as_str(),
                    self.cases.len(),
                    s.seed
                ),
            },
        }
    }
}

/// The cases of a sampling design.
pub fn cases_from_design(s: &Sampling) -> Result<CaseSet, AnalysisError> {
    if s.axes.is_empty() {
        return Err(AnalysisError::Invalid(
            "a sampling design needs at least one --vary NAME=LO:HI".into(),
        ));
    }
    for (i, a) in s.axes.iter().enumerate() {
        if s.axes[..i].iter().any(|b| b.name == a.name) {
            return Err(AnalysisError::Invalid(format!(
                "--vary {} is given twice",
                a.name
            )));
        }
        if a.points.is_some() && s.design != Design::Grid {
            return Err(AnalysisError::Invalid(format!(
                "--vary {}=…:{}: a number of points per axis is for --design grid only",
                a.name,
                a.points.unwrap_or(0)
            )));
        }
    }
    let dims = s.axes.len();
    let need_samples = || {
        s.samples.ok_or_else(|| {
            AnalysisError::Invalid(format!(
                "--design {} needs --samples N (the number of cases{})",
                s.design.as_str(),
                if s.design == Design::Grid {
                    " per axis, or NAME=LO:HI:N"
                } else {
                    ""
                }
            ))
        })
    };
    let rows: Vec<Vec<f64>> = match s.design {
        Design::Grid => {
            let mut shape = Vec::with_capacity(dims);
            for a in &s.axes {
                let n = match a.points {
                    Some(n) => n,
                    None => need_samples()?,
                };
                if n < 2 {
                    return Err(AnalysisError::Invalid(format!(
                        "a grid needs at least 2 points per axis, got {n} for {}",
                        a.name
                    )));
                }
                shape.push(n);
            }
            let total = shape
                .iter()
                .try_fold(1usize, |acc, &n| acc.checked_mul(n))
                .filter(|&t| t <= MAX_CASES)
                .ok_or_else(|| {
                    AnalysisError::Invalid(format!(
                        "the grid has more than {MAX_CASES} cases: fewer points per axis"
                    ))
                })?;
            let values: Vec<Vec<f64>> = s
                .axes
                .iter()
                .zip(&shape)
                .map(|(a, &n)| grid_values(a.lo, a.hi, n))
                .collect();
            // The first axis varies slowest.
            (0..total)
                .map(|mut k| {
                    let mut row = vec![0.0; dims];
                    for d in (0..dims).rev() {
                        row[d] = values[d][k % shape[d]];
                        k /= shape[d];
                    }
                    row
                })
                .collect()
        }
        Design::Lhs | Design::Sobol => {
            let n = need_samples()?;
            if !(1..=MAX_CASES).contains(&n) {
                return Err(AnalysisError::Invalid(format!(
                    "--samples must be between 1 and {MAX_CASES}, got {n}"
                )));
            }
            let unit_rows = if s.design == Design::Lhs {
                latin_hypercube(n, dims, s.seed)
            } else {
                sobol_points(n, dims, s.seed)?
            };
            unit_rows
                .into_iter()
                .map(|u| {
                    u.iter()
                        .zip(&s.axes)
                        .map(|(u, a)| a.lo + (a.hi - a.lo) * u)
                        .collect()
                })
                .collect()
        }
    };
    Ok(CaseSet {
        columns: s.axes.iter().map(|a| a.name.clone()).collect(),
        cases: rows
            .into_iter()
            .enumerate()
            .map(|(i, row)| Case {
                index: i + 1,
                tyre_code: None,
                values: row.into_iter().map(Some).collect(),
            })
            .collect(),
        source: Source::Design(s.clone()),
    })
}

/// The name of the optional tyre column of a case table.
pub const TYRE_COLUMN: &str = "tyre";

/// The cases of a table: a header of parameter names (and optionally `tyre`), then one
/// row per case. Rows are numbered as the lines of the file (the header is row 1);
/// lines starting with `#` are comments. An empty cell keeps the base value. A value
/// that is not a number, or a tyre that is neither a model name nor a number, stops
/// with the row and column named; a number outside a parameter's range does not (that
/// case is reported as invalid).
pub fn cases_from_csv(data: &[u8], source: &str) -> Result<CaseSet, AnalysisError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(data);
    let csv_error = |e: csv::Error| -> AnalysisError {
        let row = e.position().map(|p| p.line());
        let at = match row {
            Some(r) => format!("{source} row {r}"),
            None => source.to_string(),
        };
        let what = match e.kind() {
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("{len} fields where the header has {expected_len}"),
            csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".to_string(),
            csv::ErrorKind::Io(io) => io.to_string(),
            _ => e.to_string(),
        };
        AnalysisError::Invalid(format!("{at}: {what}"))
    };
    let headers = reader.headers().map_err(csv_error)?.clone();
    let header_row = headers.position().map_or(1, |p| p.line());
    if headers.is_empty() || headers.iter().all(str::is_empty) {
        return Err(AnalysisError::Invalid(format!(
            "{source} is empty: it needs a header of parameter names and one row per case"
        )));
    }
    let mut tyre_at = None;
    let mut columns: Vec<(usize, String)> = Vec::new();
    for (i, name) in headers.iter().enumerate() {
        let at = format!("{source} row {header_row}, column {}", i + 1);
        if name.is_empty() {
            return Err(AnalysisError::Invalid(format!("{at}: empty column name")));
        }
        if headers.iter().take(i).any(|n| n == name) {
            return Err(AnalysisError::Invalid(format!(
                "{at}: column '{name}' appears twice"
            )));
        }
        if name == TYRE_COLUMN {
            tyre_at = Some(i);
        } else if find_param(name).is_some() {
            columns.push((i, name.to_string()));
        } else {
            return Err(AnalysisError::Invalid(format!(
                "{at}: '{name}' is neither '{TYRE_COLUMN}' nor a parameter: {}",
                unknown_parameter(name)
            )));
        }
    }
    let mut cases = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_error)?;
        let row = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        let cell_error = |column: &str, why: String| {
            AnalysisError::Invalid(format!("{source} row {row}, column '{column}': {why}"))
        };
        let tyre_code = match tyre_at.and_then(|i| record.get(i)) {
            None | Some("") => None,
            Some(text) => match TyreKind::from_cli_name(text) {
                Some(kind) => Some(kind.code() as f64),
                None => Some(text.parse::<f64>().map_err(|_| {
                    cell_error(
                        TYRE_COLUMN,
                        format!(
                            "'{text}' is not a tyre model ({}) nor a tyreModel code",
                            TyreKind::cli_names_text()
                        ),
                    )
                })?),
            },
        };
        let mut values = Vec::with_capacity(columns.len());
        for (i, name) in &columns {
            let text = record.get(*i).unwrap_or("");
            if text.is_empty() {
                values.push(None);
                continue;
            }
            let v = text
                .parse::<f64>()
                .map_err(|_| cell_error(name, format!("'{text}' is not a number")))?;
            values.push(Some(v));
        }
        if cases.len() >= MAX_CASES {
            return Err(AnalysisError::Invalid(format!(
                "{source} has more than {MAX_CASES} cases"
            )));
        }
        cases.push(Case {
            index: cases.len() + 1,
            tyre_code,
            values,
        });
    }
    if cases.is_empty() {
        return Err(AnalysisError::Invalid(format!(
            "{source} has a header but no cases"
        )));
    }
    Ok(CaseSet {
        columns: columns.into_iter().map(|(_, n)| n).collect(),
        cases,
        source: Source::Table(source.to_string()),
    })
}

// ---------------------------------------------------------------------------------------
// Computing the cases

/// What is computed for each case.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Vertical load F_z (N).
    pub load: f64,
    /// Speeds searched for Hopf points (m/s).
    pub speed_range: (f64, f64),
    /// Speeds at which the limit-cycle amplitude is computed (empty: none).
    pub amplitude_at: Vec<f64>,
    /// Options of the limit-cycle continuation.
    pub branch: Options,
}

impl StudyOptions {
    pub fn check(&self) -> Result<(), AnalysisError> {
        check_speed_range(self.speed_range.0, self.speed_range.1)?;
        if !(self.load.is_finite() && self.load >= 0.0) {
            return Err(AnalysisError::Invalid(format!(
                "--load must be a finite load >= 0 N, got {}",
                self.load
            )));
        }
        for &v in &self.amplitude_at {
            if !(v.is_finite() && v > 0.0 && v <= MAX_SPEED) {
                return Err(AnalysisError::Invalid(format!(
                    "--amplitude-at speeds must be in (0, {MAX_SPEED}] m/s, got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Stable at the lowest speed of the range, and loses stability in it.
    Ok,
    /// Stable at every speed of the range.
    NoOnset,
    /// Already unstable at the lowest speed of the range (onset at or below it).
    Unstable,
    /// A parameter outside its range (named in the reason).
    Invalid,
    /// A computation did not converge (the onset may still be known).
    Failed,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoOnset => "no_onset",
            Status::Unstable => "unstable",
            Status::Invalid => "invalid",
            Status::Failed => "failed",
        }
    }

    pub const ALL: [Status; 5] = [
        Status::Ok,
        Status::NoOnset,
        Status::Unstable,
        Status::Invalid,
        Status::Failed,
    ];
}

/// Where the onset of a case lies relative to the speed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Onset {
    /// Stable at the low end, first loss of stability here.
    At(HopfPoint),
    /// Stable throughout the range: onset above it.
    AboveRange,
    /// Unstable at the low end: onset at or below it.
    BelowRange,
    /// Not computed (invalid case or failed computation).
    Unknown,
}

impl Onset {
    /// The onset speed for ordering: −∞ below the range, +∞ above it.
    pub fn rank_value(&self) -> Option<f64> {
        match self {
            Onset::At(h) => Some(h.speed),
            Onset::AboveRange => Some(f64::INFINITY),
            Onset::BelowRange => Some(f64::NEG_INFINITY),
            Onset::Unknown => None,
        }
    }
}

/// [`Onset::rank_value`] of a row of the results table ([`results_csv`]): its
/// `onset_speed` when the cell has one, −∞ for `unstable`, +∞ for `no_onset`, None
/// otherwise (invalid, or failed before the onset was known).
pub fn rank_of_row(onset_speed: Option<f64>, status: &str) -> Option<f64> {
    match (onset_speed, status) {
        (Some(v), _) => Some(v),
        (None, "unstable") => Some(f64::NEG_INFINITY),
        (None, "no_onset") => Some(f64::INFINITY),
        _ => None,
    }
}

/// The result of one case.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub index: usize,
    /// The tyre model's CLI name (or the code given, when it selects none).
    pub tyre: String,
    /// The values used, one per column (the base value for an empty cell).
    pub inputs: Vec<f64>,
    pub status: Status,
    /// Why the status is not `ok`, or a remark; empty otherwise.
    pub reason: String,
    pub onset: Onset,
    /// Every crossing of the imaginary axis in the range.
    pub hopf: Vec<HopfPoint>,
    /// Half peak-to-peak ψ (rad) at each `amplitude_at` speed.
    pub amplitudes: Vec<Option<f64>>,
}

fn invalid(mut r: CaseResult, e: impl std::fmt::Display) -> CaseResult {
    r.status = Status::Invalid;
    r.reason = e.to_string();
    r
}

/// The limit-cycle amplitude at `speed` of a case whose onset is `h`.
fn amplitude(
    p: &Parameters,
    o: &StudyOptions,
    h: &HopfPoint,
    speed: f64,
) -> Result<f64, AnalysisError> {
    if speed < h.speed && h.branch_side > 0 {
        // Below a supercritical onset the straight running is stable and the branch
        // of small cycles lies above the onset: no oscillation.
        return Ok(0.0);
    }
    if h.criticality == Criticality::Degenerate || h.branch_side == 0 {
        return Err(AnalysisError::NoOnset(
            "degenerate Hopf point (a linear model): no limit cycle of finite amplitude".into(),
        ));
    }
    Ok(cycle_at_speed(p, o.load, speed, &o.branch)?.amplitude_psi)
}

/// Computes one case. Never fails: what went wrong is in the status and reason.
pub fn run_case(
    base: &Parameters,
    columns: &[String],
    case: &Case,
    o: &StudyOptions,
) -> CaseResult {
    let mut p = base.clone();
    let inputs: Vec<f64> = columns
        .iter()
        .zip(&case.values)
        .map(|(name, v)| v.unwrap_or_else(|| base.get(name).unwrap_or(f64::NAN)))
        .collect();
    let mut r = CaseResult {
        index: case.index,
        tyre: p.tyre.cli_name().to_string(),
        inputs,
        status: Status::Ok,
        reason: String::new(),
        onset: Onset::Unknown,
        hopf: Vec::new(),
        amplitudes: vec![None; o.amplitude_at.len()],
    };
    if let Some(code) = case.tyre_code {
        if let Err(e) = p.set("tyreModel", code) {
            r.tyre = format!("{code}");
            return invalid(r, e);
        }
        r.tyre = p.tyre.cli_name().to_string();
    }
    for (name, v) in columns.iter().zip(&case.values) {
        if let Some(v) = v {
            if let Err(e) = p.set(name, *v) {
                return invalid(r, e);
            }
        }
    }
    let (lo, hi) = o.speed_range;
    let points = match hopf_points(&p, o.load, o.speed_range) {
        Ok(points) => points,
        Err(OnsetError::Params(e)) => return invalid(r, e),
        Err(e) => {
            r.status = Status::Failed;
            r.reason = format!("onset: {e}");
            return r;
        }
    };
    r.hopf = points;
    let unstable_at_low = match r.hopf.first() {
        Some(h) => h.unstable_below,
        None => match unstable_roots(&p, o.load, lo) {
            Ok(n) => n,
            Err(e) => {
                r.status = Status::Failed;
                r.reason = format!("onset: {e}");
                return r;
            }
        },
    };
    if unstable_at_low > 0 {
        r.status = Status::Unstable;
        r.onset = Onset::BelowRange;
        r.reason = format!(
            "already unstable at {lo} m/s ({unstable_at_low} root(s) in the right half-plane): the onset lies at or below the speed range"
        );
        return r;
    }
    let Some(h) = r.hopf.first().copied() else {
        r.status = Status::NoOnset;
        r.onset = Onset::AboveRange;
        r.reason = format!("stable at every speed from {lo} to {hi} m/s");
        for (a, &v) in r.amplitudes.iter_mut().zip(&o.amplitude_at) {
            if v <= hi {
                *a = Some(0.0);
            }
        }
        return r;
    };
    r.onset = Onset::At(h);
    let mut problems = Vec::new();
    for (a, &v) in r.amplitudes.iter_mut().zip(&o.amplitude_at) {
        match amplitude(&p, o, &h, v) {
            Ok(x) => *a = Some(x),
            Err(e) => {
                if !matches!(e, AnalysisError::NoOnset(_)) {
                    r.status = Status::Failed;
                }
                problems.push(format!("amplitude at {v} m/s: {e}"));
            }
        }
    }
    r.reason = problems.join("; ");
    r
}

/// The threads of rayon's global pool: all cores, or `RAYON_NUM_THREADS`.
pub fn default_threads() -> usize {
    rayon::current_num_threads()
}

/// Computes one case, reporting a panic (a bug) in its row so that the study goes on.
fn run_case_guarded(base: &Parameters, set: &CaseSet, case: &Case, o: &StudyOptions) -> CaseResult {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_case(base, &set.columns, case, o)
    }))
    .unwrap_or_else(|_| CaseResult {
        index: case.index,
        tyre: base.tyre.cli_name().to_string(),
        inputs: case.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect(),
        status: Status::Failed,
        reason: "internal error (panic) while computing this case".into(),
        onset: Onset::Unknown,
        hopf: Vec::new(),
        amplitudes: vec![None; o.amplitude_at.len()],
    })
}

fn thread_pool(n: usize) -> Result<rayon::ThreadPool, AnalysisError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n.max(1))
        .build()
        .map_err(|e| AnalysisError::Invalid(format!("cannot start {n} threads: {e}")))
}

/// Computes every case on a pool of `threads` threads (`None`: rayon's global pool,
/// all cores or `RAYON_NUM_THREADS`), calling `progress` after each. The results are
/// in case order and do not depend on the number of threads.
pub fn run_study(
    base: &Parameters,
    set: &CaseSet,
    o: &StudyOptions,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<CaseResult>, AnalysisError> {
    o.check()?;
    base.validate()?;
    let work = || -> Vec<CaseResult> {
        set.cases
            .par_iter()
            .map(|case| {
                let r = run_case_guarded(base, set, case, o);
                progress();
                r
            })
            .collect()
    };
    match threads {
        None => Ok(work()),
        Some(n) => Ok(thread_pool(n)?.install(work)),
    }
}

/// What the threads of [`run_study_in_order`] share.
#[derive(Clone, Copy)]
struct InOrder<'a> {
    base: &'a Parameters,
    set: &'a CaseSet,
    o: &'a StudyOptions,
    cases: &'a [Case],
    /// The next case to start, in `cases`.
    next: &'a AtomicUsize,
    stop: &'a AtomicBool,
    progress: &'a (dyn Fn() + Sync),
}

impl<'a> InOrder<'a> {
    fn drive(
        self,
        scope: &rayon::Scope<'a>,
        workers: usize,
        sink: &mut dyn FnMut(CaseResult) -> bool,
    ) {
        let (tx, rx) = mpsc::channel::<(usize, CaseResult)>();
        for _ in 0..workers.clamp(1, self.cases.len()) {
            let tx = tx.clone();
            scope.spawn(move |_| {
                while !self.stop.load(Ordering::Relaxed) {
                    let k = self.next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = self.cases.get(k) else { break };
                    let r = run_case_guarded(self.base, self.set, case, self.o);
                    (self.progress)();
                    if tx.send((k, r)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // Results finished ahead of the next one to hand over wait here.
        let mut pending = BTreeMap::new();
        let mut due = 0;
        for (k, r) in rx {
            pending.insert(k, r);
            while let Some(r) = pending.remove(&due) {
                due += 1;
                if !sink(r) {
                    self.stop.store(true, Ordering::Relaxed);
                    // Dropping the receiver stops the threads after their current case.
                    return;
                }
            }
        }
    }
}

/// Computes the cases `set.cases[first..]` on a pool of `threads` threads (`None`:
/// rayon's global pool) and hands each result to `sink`, on the calling thread, in
/// case order, as soon as it and every case before it are done. The threads take the
/// cases in order, so a result finished early waits only for the few cases still
/// running before it. When `sink` returns false no further case is started and the
/// results still to come are dropped. `progress` is called after each case. Not to
/// be called from a thread of the pool it runs on.
pub fn run_study_in_order(
    base: &Parameters,
    set: &CaseSet,
    o: &StudyOptions,
    threads: Option<usize>,
    first: usize,
    progress: &(dyn Fn() + Sync),
    sink: &mut dyn FnMut(CaseResult) -> bool,
) -> Result<(), AnalysisError> {
    o.check()?;
    base.validate()?;
    let cases = set.cases.get(first..).unwrap_or(&[]);
    if cases.is_empty() {
        return Ok(());
    }
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let shared = InOrder {
        base,
        set,
        o,
        cases,
        next: &next,
        stop: &stop,
        progress,
    };
    match threads {
        None => rayon::in_place_scope(|s| shared.drive(s, rayon::current_num_threads(), sink)),
        Some(n) => {
            let pool = thread_pool(n)?;
            let workers = pool.current_num_threads();
            pool.in_place_scope(|s| shared.drive(s, workers, sink));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Output

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn hopf_text(points: &[HopfPoint]) -> String {
    points
        .iter()
        .map(|h| {
            format!(
                "{:.6}:{:.4}:{}:{}",
                h.speed,
                h.omega / (2.0 * std::f64::consts::PI),
                h.criticality.as_str(),
                if h.destabilising() { "loss" } else { "gain" }
            )
        })
        .collect::<Vec<_>>()
        .join(";")
}

/// The header of the results table.
pub fn results_header(set: &CaseSet, o: &StudyOptions) -> String {
    let mut cols = vec!["case".to_string(), "tyre".to_string()];
    cols.extend(set.columns.iter().cloned());
    cols.extend(
        [
            "onset_speed",
            "onset_frequency_hz",
            "onset_criticality",
            "onset_first_lyapunov",
            "hopf_count",
            "hopf_points",
        ]
        .map(String::from),
    );
    cols.extend(
        o.amplitude_at
            .iter()
            .map(|v| format!("amplitude_psi_at_{v}")),
    );
    cols.push("status".into());
    cols.push("reason".into());
    cols.join(",")
}

/// One row of the results table for each case, in case order. Numbers are written in
/// the shortest form that reads back to the same double; empty cells mean "none".
pub fn results_csv(set: &CaseSet, o: &StudyOptions, results: &[CaseResult]) -> String {
    let mut out = results_header(set, o);
    out.push('\n');
    for r in results {
        out.push_str(&result_row(r));
    }
    out
}

/// The row of one case in the results table ([`results_csv`]), its newline included.
pub fn result_row(r: &CaseResult) -> String {
    let mut out = String::new();
    let _ = write!(out, "{},{}", r.index, csv_field(&r.tyre));
    for v in &r.inputs {
        let _ = write!(out, ",{v}");
    }
    match r.onset {
        Onset::At(h) => {
            let _ = write!(
                out,
                ",{},{},{},{:e}",
                h.speed,
                h.omega / (2.0 * std::f64::consts::PI),
                h.criticality.as_str(),
                h.first_lyapunov
            );
        }
        _ => out.push_str(",,,,"),
    }
    if matches!(r.status, Status::Invalid) || (r.hopf.is_empty() && r.onset == Onset::Unknown) {
        out.push_str(",,");
    } else {
        let _ = write!(out, ",{},{}", r.hopf.len(), hopf_text(&r.hopf));
    }
    for a in &r.amplitudes {
        match a {
            Some(a) => {
                let _ = write!(out, ",{a}");
            }
            None => out.push(','),
        }
    }
    let _ = writeln!(out, ",{},{}", r.status.as_str(), csv_field(&r.reason));
    out
}

/// Splits `text` into CSV records (RFC 4180 quoting, line breaks allowed inside quoted
/// fields). Returns the fields of each complete record (one ended by a line break
/// outside quotes) with the byte offset just past it; a trailing incomplete record is
/// left out.
fn csv_records(text: &str) -> Vec<(Vec<String>, usize)> {
    let mut records = Vec::new();
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek().map(|&(_, c)| c) == Some('"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            ('\n', false) => {
                fields.push(std::mem::take(&mut field));
                records.push((std::mem::take(&mut fields), i + 1));
            }
            (c, _) => field.push(c),
        }
    }
    records
}

/// The start of a results table that a study was writing when it stopped: the
/// results of its complete rows, and the length in bytes of the header and those rows.
#[derive(Debug, Clone)]
pub struct ResultsPrefix {
    /// One per complete row, in case order. Read back from the table: the onset,
    /// status, inputs, amplitudes and reason as written (numbers exactly, being written
    /// in shortest round-trip form); the Hopf points of `hopf_points` with the rounding
    /// of that column, and their derivatives and normal-form coefficients as NaN.
    pub results: Vec<CaseResult>,
    /// Bytes of the header and the complete rows: what a resumed study keeps.
    pub kept: usize,
}

fn hopf_of_text(text: &str) -> Option<HopfPoint> {
    let mut parts = text.split(':');
    let speed: f64 = parts.next()?.parse().ok()?;
    let hz: f64 = parts.next()?.parse().ok()?;
    let criticality = criticality_of(parts.next()?)?;
    let (unstable_below, unstable_above) = match parts.next()? {
        "loss" => (0, 2),
        "gain" => (2, 0),
        _ => return None,
    };
    if parts.next().is_some() {
        return None;
    }
    Some(HopfPoint {
        speed,
        omega: hz * 2.0 * std::f64::consts::PI,
        growth_rate_slope: f64::NAN,
        c1: (f64::NAN, f64::NAN),
        first_lyapunov: f64::NAN,
        criticality,
        amplitude_coefficient: (f64::NAN, f64::NAN),
        branch_side: 0,
        unstable_below,
        unstable_above,
    })
}

fn criticality_of(text: &str) -> Option<Criticality> {
    [
        Criticality::Supercritical,
        Criticality::Subcritical,
        Criticality::Degenerate,
    ]
    .into_iter()
    .find(|c| c.as_str() == text)
}

fn same_value(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// Reads back the start of a results table of this study (`set`, `o`): `text` must
/// begin with the header [`results_header`] would write, and each complete row must be
/// that of the next case (its number, and the values the case sets). A trailing
/// incomplete row (a run stopped while writing it) is left out, as is a header
/// without its line break; an empty text has no rows.
pub fn read_results_prefix(
    set: &CaseSet,
    o: &StudyOptions,
    text: &str,
) -> Result<ResultsPrefix, AnalysisError> {
    let header = results_header(set, o);
    let Some(first_line) = text.find('\n') else {
        if header.starts_with(text) {
            return Ok(ResultsPrefix {
                results: Vec::new(),
                kept: 0,
            });
        }
        return Err(AnalysisError::Invalid(
            "its header is not that of this study".into(),
        ));
    };
    let found = &text[..first_line];
    if found != header {
        return Err(AnalysisError::Invalid(format!(
            "its header is not that of this study:\n  found:    {found}\n  expected: {header}"
        )));
    }
    let body = &text[first_line + 1..];
    let records = csv_records(body);
    let columns = set.columns.len();
    let amplitudes = o.amplitude_at.len();
    let width = 2 + columns + 6 + amplitudes + 2;
    let mut results = Vec::with_capacity(records.len());
    let mut kept = first_line + 1;
    for (k, (f, end)) in records.into_iter().enumerate() {
        let row = k + 1;
        let bad = |what: String| AnalysisError::Invalid(format!("row {row}: {what}"));
        let Some(case) = set.cases.get(k) else {
            return Err(bad(format!("the study has only {} cases", set.cases.len())));
        };
        if f.len() != width {
            return Err(bad(format!("{} fields, expected {width}", f.len())));
        }
        if f[0] != case.index.to_string() {
            return Err(bad(format!(
                "case '{}' where case {} was expected",
                f[0], case.index
            )));
        }
        let number = |j: usize| -> Result<Option<f64>, AnalysisError> {
            if f[j].is_empty() {
                return Ok(None);
            }
            f[j].parse::<f64>().map(Some).map_err(|_| {
                AnalysisError::Invalid(format!("row {row}: '{}' is not a number", f[j]))
            })
        };
        let mut inputs = Vec::with_capacity(columns);
        for (j, given) in case.values.iter().enumerate() {
            let v = number(2 + j)?.unwrap_or(f64::NAN);
            if let Some(given) = given {
                if !same_value(v, *given) {
                    return Err(bad(format!(
                        "{} = {v} where this study's case {} has {given}",
                        set.columns[j], case.index
                    )));
                }
            }
            inputs.push(v);
        }
        let at = 2 + columns;
        let status_text = &f[width - 2];
        let status = Status::ALL
            .into_iter()
            .find(|s| s.as_str() == status_text)
            .ok_or_else(|| bad(format!("unknown status '{status_text}'")))?;
        let onset = match number(at)? {
            Some(speed) => {
                let hz = number(at + 1)?.unwrap_or(f64::NAN);
                let criticality = criticality_of(&f[at + 2])
                    .ok_or_else(|| bad(format!("unknown criticality '{}'", f[at + 2])))?;
                Onset::At(HopfPoint {
                    speed,
                    omega: hz * 2.0 * std::f64::consts::PI,
                    growth_rate_slope: f64::NAN,
                    c1: (f64::NAN, f64::NAN),
                    first_lyapunov: number(at + 3)?.unwrap_or(f64::NAN),
                    criticality,
                    amplitude_coefficient: (f64::NAN, f64::NAN),
                    branch_side: 0,
                    unstable_below: 0,
                    unstable_above: 2,
                })
            }
            None => match status {
                Status::Unstable => Onset::BelowRange,
                Status::NoOnset => Onset::AboveRange,
                _ => Onset::Unknown,
            },
        };
        let hopf = if f[at + 5].is_empty() {
            Vec::new()
        } else {
            f[at + 5]
                .split(';')
                .map(|p| hopf_of_text(p).ok_or_else(|| bad(format!("bad Hopf point '{p}'"))))
                .collect::<Result<Vec<_>, _>>()?
        };
        let amplitudes = (0..amplitudes)
            .map(|j| number(at + 6 + j))
            .collect::<Result<Vec<_>, _>>()?;
        results.push(CaseResult {
            index: case.index,
            tyre: f[1].clone(),
            inputs,
            status,
            reason: f[width - 1].clone(),
            onset,
            hopf,
            amplitudes,
        });
        kept = first_line + 1 + end;
    }
    Ok(ResultsPrefix { results, kept })
}

/// Number of cases of each status, in [`Status::ALL`] order.
pub fn status_counts(results: &[CaseResult]) -> Vec<(Status, usize)> {
    Status::ALL
        .iter()
        .map(|&s| (s, results.iter().filter(|r| r.status == s).count()))
        .collect()
}

// ---------------------------------------------------------------------------------------
// Statistics

/// The Wilson score interval of a binomial proportion k/n at normal quantile z.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n = n as f64;
    let p = k as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The fraction of cases whose onset lies below a limit speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exceedance {
    pub limit: f64,
    /// Cases whose onset is placed against the limit (an onset in the range, stable
    /// throughout, or unstable at its low end); invalid and failed ones without an
    /// onset are left out.
    pub cases: usize,
    /// Of those, cases with onset below the limit (unstable ones included).
    pub below: usize,
    pub fraction: f64,
    /// 95 % Wilson score interval.
    pub interval: (f64, f64),
}

/// The fraction of cases with onset below `limit` (which must lie in the speed range).
pub fn exceedance(results: &[CaseResult], limit: f64) -> Exceedance {
    let ranks: Vec<Option<f64>> = results.iter().map(|r| r.onset.rank_value()).collect();
    exceedance_of_ranks(&ranks, limit)
}

/// [`exceedance`] from each case's [`Onset::rank_value`] (None: not placed).
pub fn exceedance_of_ranks(ranks: &[Option<f64>], limit: f64) -> Exceedance {
    let values: Vec<f64> = ranks.iter().flatten().copied().collect();
    let below = values.iter().filter(|&&v| v < limit).count();
    let n = values.len();
    Exceedance {
        limit,
        cases: n,
        below,
        fraction: if n > 0 {
            below as f64 / n as f64
        } else {
            f64::NAN
        },
        interval: wilson_interval(below, n, Z95),
    }
}

/// Ranks 1..n of the values, ties given their average rank.
pub fn average_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        i = j + 1;
    }
    ranks
}

fn standardise(v: &[f64]) -> Option<Vec<f64>> {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    (sd > 0.0).then(|| v.iter().map(|x| (x - mean) / sd).collect())
}

/// Standardised rank-regression coefficients of `y` on the columns `x` (each as long as
/// `y`): the least-squares coefficients of the standardised ranks of `y` on the
/// standardised ranks of the columns, and the R² of that fit. A column whose values
/// are all equal gets a coefficient of NaN and is left out of the fit.
pub fn srrc(x: &[Vec<f64>], y: &[f64]) -> Result<(Vec<f64>, f64), AnalysisError> {
    let n = y.len();
    let zy = standardise(&average_ranks(y)).ok_or_else(|| {
        AnalysisError::Invalid("the onset speed is the same in every case".into())
    })?;
    let zx: Vec<Option<Vec<f64>>> = x
        .iter()
        .map(|c| {
            if c.len() == n {
                standardise(&average_ranks(c))
            } else {
                None
            }
        })
        .collect();
    let used: Vec<usize> = (0..x.len()).filter(|&j| zx[j].is_some()).collect();
    if used.is_empty() {
        return Err(AnalysisError::Invalid(
            "no varied parameter takes more than one value".into(),
        ));
    }
    if n < used.len() + 2 {
        return Err(AnalysisError::Invalid(format!(
            "{n} cases are too few for a regression on {} parameters",
            used.len()
        )));
    }
    let a = DMatrix::from_fn(n, used.len(), |i, j| {
        zx[used[j]].as_ref().map_or(0.0, |c| c[i])
    });
    let b = DVector::from_vec(zy);
    let beta = a
        .clone()
        .svd(true, true)
        .solve(&b, 1e-12)
        .map_err(|e| AnalysisError::NoConvergence(format!("rank regression: {e}")))?;
    let residual = &b - &a * &beta;
    let r2 = 1.0 - residual.norm_squared() / b.norm_squared();
    let mut out = vec![f64::NAN; x.len()];
    for (k, &j) in used.iter().enumerate() {
        out[j] = beta[k];
    }
    Ok((out, r2))
}

/// The sensitivity ranking of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// (parameter, SRRC), largest |SRRC| first.
    pub ranking: Vec<(String, f64)>,
    pub r2: f64,
    /// Cases in the regression.
    pub cases: usize,
}

/// The varied parameters: a design's axes, or a table's columns that take more than
/// one value.
pub fn varied_columns(set: &CaseSet, results: &[CaseResult]) -> Vec<usize> {
    let inputs: Vec<&[f64]> = results.iter().map(|r| r.inputs.as_slice()).collect();
    varied_of(set.columns.len(), &inputs)
}

fn varied_of(columns: usize, inputs: &[&[f64]]) -> Vec<usize> {
    (0..columns)
        .filter(|&j| {
            let mut values = inputs.iter().map(|row| row[j]);
            match values.next() {
                Some(first) => values.any(|v| v != first),
                None => false,
            }
        })
        .collect()
}

/// SRRC of the onset speed on the varied parameters, over the cases whose onset is
/// placed (an onset in the range, or stable or unstable throughout it: these enter
/// with the highest or lowest rank).
pub fn sensitivity(set: &CaseSet, results: &[CaseResult]) -> Result<Sensitivity, AnalysisError> {
    let inputs: Vec<&[f64]> = results.iter().map(|r| r.inputs.as_slice()).collect();
    let ranks: Vec<Option<f64>> = results.iter().map(|r| r.onset.rank_value()).collect();
    sensitivity_of_ranks(&set.columns, &inputs, &ranks)
}

/// [`sensitivity`] from the parameter columns, each case's values of them, and each
/// case's [`Onset::rank_value`].
pub fn sensitivity_of_ranks(
    columns: &[String],
    inputs: &[&[f64]],
    ranks: &[Option<f64>],
) -> Result<Sensitivity, AnalysisError> {
    if inputs.len() != ranks.len() || inputs.iter().any(|row| row.len() != columns.len()) {
        return Err(AnalysisError::Invalid(
            "every case needs a value of each column and a rank".into(),
        ));
    }
    let placed: Vec<usize> = (0..ranks.len()).filter(|&i| ranks[i].is_some()).collect();
    let varied = varied_of(columns.len(), inputs);
    if varied.is_empty() {
        return Err(AnalysisError::Invalid("no parameter is varied".into()));
    }
    let y: Vec<f64> = placed.iter().filter_map(|&i| ranks[i]).collect();
    let x: Vec<Vec<f64>> = varied
        .iter()
        .map(|&j| placed.iter().map(|&i| inputs[i][j]).collect())
        .collect();
    let (beta, r2) = srrc(&x, &y)?;
    let mut ranking: Vec<(String, f64)> = varied
        .iter()
        .zip(beta)
        .filter(|(_, b)| b.is_finite())
        .map(|(&j, b)| (columns[j].clone(), b))
        .collect();
    ranking.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    Ok(Sensitivity {
        ranking,
        r2,
        cases: placed.len(),
    })
}

// ---------------------------------------------------------------------------------------
// Figures

const FONT: &str = "sans-serif";
const GRID_LINE: RGBColor = RGBColor(205, 205, 205);

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

fn draw_err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

fn axis_label(name: &str) -> String {
    match find_param(name) {
        Some(p) if !p.unit.is_empty() && p.unit != "1" => format!("{name} ({})", p.unit),
        _ => name.to_string(),
    }
}

/// Viridis (matplotlib's perceptually uniform map), by its 11 tabulated steps.
fn viridis(t: f64) -> RGBColor {
    const STEPS: [(u8, u8, u8); 11] = [
        (68, 1, 84),
        (72, 36, 117),
        (65, 68, 135),
        (53, 95, 141),
        (42, 120, 142),
        (33, 145, 140),
        (34, 168, 132),
        (68, 191, 112),
        (122, 209, 81),
        (189, 223, 38),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 10.0;
    let i = (x.floor() as usize).min(9);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STEPS[i], STEPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn save_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Root) -> Result<(), String>,
) -> Result<(), AnalysisError> {
    register_font();
    let result = {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(draw_err)
            .and_then(|_| draw(&root))
            .and_then(|_| root.present().map_err(draw_err))
    };
    result.map_err(|e| AnalysisError::Io(format!("cannot draw {}: {e}", path.display())))
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Tick labels, axis titles and a light grid, as the distribution panels draw them.
fn draw_gridded_axes(chart: &mut Chart, x_desc: &str, y_desc: &str) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(WHITE)
        .bold_line_style(GRID_LINE)
        .draw()
        .map_err(draw_err)
}

/// The limit speed as a dashed vertical line from y0 to y1, with its legend entry.
fn draw_limit_line<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    limit: f64,
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    chart
        .draw_series(DashedLineSeries::new(
            vec![(limit, y0), (limit, y1)],
            10,
            7,
            PALETTE[1].stroke_width(3),
        ))
        .map_err(draw_err)?
        .label(format!("limit {} m/s", tick(limit)))
        .legend(|(x, y)| {
            let style = PALETTE[1].stroke_width(3);
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (11, 0)], style)
                + PathElement::new(vec![(17, 0), (28, 0)], style)
        });
    Ok(())
}

/// The legend of the series drawn so far, in a boxed panel at `position`.
fn draw_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 16))
        .draw()
        .map_err(draw_err)
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    (lo - frac * span, hi + frac * span)
}

/// Histogram and empirical CDF of the onset speed.
fn draw_distribution(
    root: &Root,
    results: &[CaseResult],
    limit: Option<&Exceedance>,
    title: &str,
) -> Result<(), String> {
    let mut onsets: Vec<f64> = results
        .iter()
        .filter_map(|r| match r.onset {
            Onset::At(h) => Some(h.speed),
            _ => None,
        })
        .collect();
    onsets.sort_by(f64::total_cmp);
    let below = results
        .iter()
        .filter(|r| r.onset == Onset::BelowRange)
        .count();
    let above = results
        .iter()
        .filter(|r| r.onset == Onset::AboveRange)
        .count();
    let placed = onsets.len() + below + above;
    let (mut lo, mut hi) = match (onsets.first(), onsets.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return Err("no case has an onset in the speed range".into()),
    };
    if let Some(l) = limit {
        lo = lo.min(l.limit);
        hi = hi.max(l.limit);
    }
    let (x0, x1) = padded(lo, hi, 0.04);
    let body = root
        .titled(title, (FONT, 24).into_font())
        .map_err(draw_err)?;
    let areas = body.split_evenly((2, 1));

    // Histogram (Rice rule for the number of bins, rounded bin width).
    let (a, b) = (onsets[0], onsets[onsets.len() - 1]);
    let bins_wanted = (2.0 * (onsets.len() as f64).cbrt()).ceil().clamp(5.0, 80.0);
    let width = {
        let raw = if b > a {
            (b - a) / bins_wanted
        } else {
            a.abs().max(1.0) * 1e-3
        };
        let mag = 10f64.powf(raw.log10().floor());
        [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * mag)
    };
    let start = (a / width).floor() * width;
    let nbins = (((b - start) / width).floor() as usize + 1).max(1);
    let mut counts = vec![0usize; nbins];
    for &v in &onsets {
        let k = (((v - start) / width).floor() as usize).min(nbins - 1);
        counts[k] += 1;
    }
    let ymax = counts.iter().copied().max().unwrap_or(1) as f64 * 1.15;
    let (hx0, hx1) = (x0.min(start), x1.max(start + nbins as f64 * width));
    let mut chart = ChartBuilder::on(&areas[0])
        .caption(
            format!(
                "Histogram: {} cases with an onset in the range (bins of {} m/s)",
                onsets.len(),
                tick(width)
            ),
            (FONT, 20),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(hx0..hx1, 0.0..ymax)
        .map_err(draw_err)?;
    draw_gridded_axes(&mut chart, "onset speed V (m/s)", "cases")?;
    let fill = PALETTE[0].mix(0.75);
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x = start + k as f64 * width;
            Rectangle::new([(x, 0.0), (x + width, c as f64)], fill.filled())
        }))
        .map_err(draw_err)?
        .label("cases per bin")
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], fill.filled()));
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x = start + k as f64 * width;
            Rectangle::new(
                [(x, 0.0), (x + width, c as f64)],
                PALETTE[0].stroke_width(1),
            )
        }))
        .map_err(draw_err)?;
    if let Some(l) = limit {
        draw_limit_line(&mut chart, l.limit, (0.0, ymax))?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;

    // Empirical CDF over every placed case: the unstable ones (onset below the range)
    // from the start, the stable ones (above it) never.
    let mut chart = ChartBuilder::on(&areas[1])
        .caption(
            format!(
                "Empirical CDF of the onset speed over {placed} cases ({below} unstable at the low end of the range, {above} stable throughout)"
            ),
            (FONT, 20),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(hx0..hx1, 0.0..1.0)
        .map_err(draw_err)?;
    draw_gridded_axes(
        &mut chart,
        "onset speed V (m/s)",
        "fraction with onset <= V",
    )?;
    let n = placed.max(1) as f64;
    let mut steps = vec![(hx0, below as f64 / n)];
    for (i, &v) in onsets.iter().enumerate() {
        steps.push((v, (below + i) as f64 / n));
        steps.push((v, (below + i + 1) as f64 / n));
    }
    steps.push((hx1, (below + onsets.len()) as f64 / n));
    chart
        .draw_series(LineSeries::new(steps, PALETTE[0].stroke_width(3)))
        .map_err(draw_err)?
        .label("empirical CDF")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], PALETTE[0].stroke_width(3)));
    if let Some(l) = limit {
        draw_limit_line(&mut chart, l.limit, (0.0, 1.0))?;
        let (ci_lo, ci_hi) = l.interval;
        let cap = (hx1 - hx0) * 0.008;
        let bar = PALETTE[2].stroke_width(3);
        chart
            .draw_series([
                PathElement::new(vec![(l.limit, ci_lo), (l.limit, ci_hi)], bar),
                PathElement::new(vec![(l.limit - cap, ci_lo), (l.limit + cap, ci_lo)], bar),
                PathElement::new(vec![(l.limit - cap, ci_hi), (l.limit + cap, ci_hi)], bar),
            ])
            .map_err(draw_err)?
            .label(format!(
                "P(onset < {} m/s) = {:.4}, 95 % Wilson interval [{:.4}, {:.4}]",
                tick(l.limit),
                l.fraction,
                ci_lo,
                ci_hi
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x + 14, y - 7), (x + 14, y + 7)], bar));
        chart
            .draw_series(std::iter::once(Circle::new(
                (l.limit, l.fraction),
                6,
                PALETTE[2].filled(),
            )))
            .map_err(draw_err)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(())
}

/// Onset speed as colour over a two-parameter grid, with the contour onset = limit.
fn draw_map(
    root: &Root,
    set: &CaseSet,
    results: &[CaseResult],
    shape: (usize, usize),
    speed_range: (f64, f64),
    limit: Option<f64>,
    title: &str,
) -> Result<(), String> {
    let (nx, ny) = shape;
    let xs: Vec<f64> = (0..nx).map(|i| results[i * ny].inputs[0]).collect();
    let ys: Vec<f64> = (0..ny).map(|j| results[j].inputs[1]).collect();
    let value = |i: usize, j: usize| results[i * ny + j].onset;
    let onsets: Vec<f64> = results
        .iter()
        .filter_map(|r| match r.onset {
            Onset::At(h) => Some(h.speed),
            _ => None,
        })
        .collect();
    let (mut vmin, mut vmax) = onsets
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(vmin.is_finite() && vmax.is_finite()) {
        (vmin, vmax) = speed_range;
    }
    if vmax <= vmin {
        vmin -= 0.5;
        vmax += 0.5;
    }
    let half = |v: &[f64], k: usize| -> (f64, f64) {
        let left = if k > 0 {
            (v[k] - v[k - 1]) / 2.0
        } else {
            (v[1] - v[0]) / 2.0
        };
        let right = if k + 1 < v.len() {
            (v[k + 1] - v[k]) / 2.0
        } else {
            (v[k] - v[k - 1]) / 2.0
        };
        (v[k] - left, v[k] + right)
    };
    let body = root
        .titled(title, (FONT, 24).into_font())
        .map_err(draw_err)?;
    let (w, _) = body.dim_in_pixel();
    let (main, bar_area) = body.split_horizontally(w.saturating_sub(150));
    let (x0, x1) = (half(&xs, 0).0, half(&xs, nx - 1).1);
    let (y0, y1) = (half(&ys, 0).0, half(&ys, ny - 1).1);
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(axis_label(&set.columns[0]))
        .y_desc(axis_label(&set.columns[1]))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .disable_mesh()
        .draw()
        .map_err(draw_err)?;
    const STABLE: RGBColor = RGBColor(225, 225, 225);
    const UNSTABLE: RGBColor = RGBColor(110, 110, 110);
    let mut cells = Vec::with_capacity(nx * ny);
    for i in 0..nx {
        for j in 0..ny {
            let (cx0, cx1) = half(&xs, i);
            let (cy0, cy1) = half(&ys, j);
            let colour = match value(i, j) {
                Onset::At(h) => viridis((h.speed - vmin) / (vmax - vmin)),
                Onset::AboveRange => STABLE,
                Onset::BelowRange => UNSTABLE,
                Onset::Unknown => WHITE,
            };
            cells.push(Rectangle::new([(cx0, cy0), (cx1, cy1)], colour.filled()));
        }
    }
    chart.draw_series(cells).map_err(draw_err)?;
    let legend_patch = |c: RGBColor| {
        move |(x, y): (i32, i32)| {
            EmptyElement::at((x, y))
                + Rectangle::new([(0, -7), (22, 7)], c.filled())
                + Rectangle::new([(0, -7), (22, 7)], BLACK.stroke_width(1))
        }
    };
    let count = |o: Onset| results.iter().filter(|r| r.onset == o).count();
    if count(Onset::AboveRange) > 0 {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw_err)?
            .label(format!(
                "stable from {} to {} m/s",
                tick(speed_range.0),
                tick(speed_range.1)
            ))
            .legend(legend_patch(STABLE));
    }
    if count(Onset::BelowRange) > 0 {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw_err)?
            .label(format!("unstable already at {} m/s", tick(speed_range.0)))
            .legend(legend_patch(UNSTABLE));
    }
    if count(Onset::Unknown) > 0 {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw_err)?
            .label("invalid or failed")
            .legend(legend_patch(WHITE));
    }
    if let Some(limit) = limit {
        // Marching squares on the effective onset (the range ends for the cases
        // stable or unstable throughout it), linear along each cell edge.
        let f = |i: usize, j: usize| match value(i, j) {
            Onset::At(h) => h.speed - limit,
            Onset::AboveRange => speed_range.1 - limit,
            Onset::BelowRange => speed_range.0 - limit,
            Onset::Unknown => f64::NAN,
        };
        let mut segments = Vec::new();
        for i in 0..nx - 1 {
            for j in 0..ny - 1 {
                let corners = [
                    ((xs[i], ys[j]), f(i, j)),
                    ((xs[i + 1], ys[j]), f(i + 1, j)),
                    ((xs[i + 1], ys[j + 1]), f(i + 1, j + 1)),
                    ((xs[i], ys[j + 1]), f(i, j + 1)),
                ];
                if corners.iter().any(|c| !c.1.is_finite()) {
                    continue;
                }
                let mut cuts = Vec::new();
                for k in 0..4 {
                    let (p, a) = corners[k];
                    let (q, b) = corners[(k + 1) % 4];
                    if (a < 0.0) != (b < 0.0) {
                        let t = a / (a - b);
                        cuts.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
                    }
                }
                match cuts.len() {
                    2 => segments.push(vec![cuts[0], cuts[1]]),
                    4 => {
                        // A saddle: join by the sign of the centre.
                        let centre = corners.iter().map(|c| c.1).sum::<f64>() / 4.0;
                        if (centre < 0.0) == (corners[0].1 < 0.0) {
                            segments.push(vec![cuts[0], cuts[3]]);
                            segments.push(vec![cuts[1], cuts[2]]);
                        } else {
                            segments.push(vec![cuts[0], cuts[1]]);
                            segments.push(vec![cuts[2], cuts[3]]);
                        }
                    }
                    _ => {}
                }
            }
        }
        let style = BLACK.stroke_width(3);
        let drawn = chart
            .draw_series(segments.into_iter().map(|s| PathElement::new(s, style)))
            .map_err(draw_err)?;
        drawn
            .label(format!("stability boundary: onset = {} m/s", tick(limit)))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;

    // Colour bar.
    let mut bar = ChartBuilder::on(&bar_area)
        .margin(12)
        .margin_left(4)
        .x_label_area_size(50)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(draw_err)?
        .set_secondary_coord(0.0..1.0, vmin..vmax);
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .draw()
        .map_err(draw_err)?;
    bar.configure_secondary_axes()
        .y_desc("onset speed (m/s)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .y_label_formatter(&|v| tick(*v))
        .x_labels(0)
        .draw()
        .map_err(draw_err)?;
    let steps = 120;
    bar.draw_series((0..steps).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(draw_err)?;
    if let Some(limit) = limit.filter(|l| *l > vmin && *l < vmax) {
        bar.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, limit), (1.0, limit)],
            BLACK.stroke_width(3),
        )))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Horizontal bars of the SRRC, largest |SRRC| on top.
fn draw_sensitivity(root: &Root, s: &Sensitivity, title: &str) -> Result<(), String> {
    let d = s.ranking.len();
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 21))
        .margin(12)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(130)
        .build_cartesian_2d(-1.1..1.1, 0.0..d as f64)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "standardised rank-regression coefficient (+: onset rises with the parameter; R² = {:.3}, {} cases)",
            s.r2, s.cases
        ))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|_| String::new())
        .y_labels(0)
        .disable_y_mesh()
        .light_line_style(WHITE)
        .bold_line_style(GRID_LINE)
        .draw()
        .map_err(draw_err)?;
    let label_font = (FONT, 18).into_font().color(&BLACK);
    for (k, (name, beta)) in s.ranking.iter().enumerate() {
        let y = (d - 1 - k) as f64;
        let colour = if *beta >= 0.0 { PALETTE[0] } else { PALETTE[1] };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, y + 0.2), (*beta, y + 0.8)],
                colour.filled(),
            )))
            .map_err(draw_err)?;
        let (px, py) = chart.backend_coord(&(-1.1, y + 0.5));
        root.draw(&Text::new(
            name.clone(),
            (px - 10, py),
            label_font.pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(draw_err)?;
        let (bx, by) = chart.backend_coord(&(*beta, y + 0.5));
        let (anchor, dx) = if *beta >= 0.0 {
            (HPos::Left, 8)
        } else {
            (HPos::Right, -8)
        };
        root.draw(&Text::new(
            format!("{beta:+.3}"),
            (bx + dx, by),
            (FONT, 16)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(anchor, VPos::Center)),
        ))
        .map_err(draw_err)?;
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (0.0, d as f64)],
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?;
    Ok(())
}

/// Writes the study's figures into `dir` (PNG) and returns their paths:
/// `onset_distribution.png` (histogram and empirical CDF), `onset_scatter.png` (onset
/// against each varied parameter), `onset_map.png` (two-parameter grids only) and
/// `sensitivity.png` (when the SRRC can be computed).
pub fn plot_study(
    dir: &Path,
    set: &CaseSet,
    results: &[CaseResult],
    o: &StudyOptions,
    limit: Option<&Exceedance>,
    tyre: TyreKind,
) -> Result<Vec<PathBuf>, AnalysisError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| AnalysisError::Io(format!("cannot create {}: {e}", dir.display())))?;
    let mut written = Vec::new();
    let what = set.describe();
    let tyres: std::collections::BTreeSet<&str> = results.iter().map(|r| r.tyre.as_str()).collect();
    let tyre_text = if tyres.len() == 1 {
        format!(
            "{} tyre",
            tyres.iter().next().copied().unwrap_or(tyre.cli_name())
        )
    } else {
        format!("tyres {}", tyres.into_iter().collect::<Vec<_>>().join(", "))
    };
    let has_onset = results.iter().any(|r| matches!(r.onset, Onset::At(_)));
    if !has_onset {
        return Err(AnalysisError::NoOnset(
            "no case has an onset in the speed range: nothing to plot".into(),
        ));
    }
    let path = dir.join("onset_distribution.png");
    save_png(&path, (1200, 1000), |root| {
        draw_distribution(
            root,
            results,
            limit,
            &format!("Shimmy onset speed: {what} ({tyre_text})"),
        )
    })?;
    written.push(path);

    let varied = varied_columns(set, results);
    if !varied.is_empty() {
        let mut panels = Vec::new();
        for &j in &varied {
            let name = &set.columns[j];
            let mut panel = Panel::new(
                &format!("Onset speed against {name}"),
                &axis_label(name),
                "onset speed V (m/s)",
            );
            let pts: Vec<(f64, f64)> = results
                .iter()
                .filter_map(|r| match r.onset {
                    Onset::At(h) => Some((r.inputs[j], h.speed)),
                    _ => None,
                })
                .collect();
            let n = pts.len();
            panel.add(
                &format!("cases with an onset ({n})"),
                pts,
                LineStyle::Dots,
                0,
            );
            if let Some(l) = limit {
                let xs = results
                    .iter()
                    .map(|r| r.inputs[j])
                    .filter(|v| v.is_finite());
                let (a, b) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
                if a.is_finite() && b.is_finite() {
                    panel.add(
                        &format!("limit {} m/s", tick(l.limit)),
                        vec![(a, l.limit), (b, l.limit)],
                        LineStyle::Dashed,
                        1,
                    );
                }
            }
            // The onsets' own span (and the limit), with room above for the legend.
            let (lo, hi) = panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            if lo.is_finite() && hi.is_finite() {
                let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
                panel.y_range = Some((lo - 0.06 * span, hi + 0.3 * span));
            }
            panel.legend = LegendAt::UpperRight;
            panels.push(panel);
        }
        let path = dir.join("onset_scatter.png");
        plot::save(
            &path,
            Some(&format!(
                "Onset speed against the varied parameters: {what}"
            )),
            &panels,
            1100,
            420,
        )?;
        written.push(path);
    }

    if let Some(shape) = set.grid_shape() {
        if shape.len() == 2 && results.len() == shape[0] * shape[1] {
            let path = dir.join("onset_map.png");
            save_png(&path, (1200, 900), |root| {
                draw_map(
                    root,
                    set,
                    results,
                    (shape[0], shape[1]),
                    o.speed_range,
                    limit.map(|l| l.limit),
                    &format!(
                        "Onset speed over {} and {} ({what}, {tyre_text})",
                        set.columns[0], set.columns[1]
                    ),
                )
            })?;
            written.push(path);
        }
    }

    if let Ok(s) = sensitivity(set, results) {
        if !s.ranking.is_empty() {
            let path = dir.join("sensitivity.png");
            let height = 220 + 70 * s.ranking.len() as u32;
            save_png(&path, (1000, height), |root| {
                draw_sensitivity(
                    root,
                    &s,
                    &format!("Sensitivity of the onset speed: SRRC ({what})"),
                )
            })?;
            written.push(path);
        }
    }
    Ok(written)
}

/// The parameter names a case table may use as columns, for help texts.
pub fn column_names() -> String {
    let mut names = vec![TYRE_COLUMN];
    names.extend(PARAMETERS.iter().map(|p| p.name));
    names.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_average_ties() {
        assert_eq!(
            average_ranks(&[3.0, 1.0, 3.0, f64::INFINITY, f64::NEG_INFINITY]),
            vec![3.5, 2.0, 3.5, 5.0, 1.0]
        );
    }

    #[test]
    fn grid_is_row_major_with_exact_ends() {
        let s = Sampling {
            axes: vec![
                Axis::parse("sigma=0.25:0.35:3").unwrap(),
                Axis::parse("cvs=1e6:2e6").unwrap(),
            ],
            design: Design::Grid,
            samples: Some(2),
            seed: 0,
        };
        let set = cases_from_design(&s).unwrap();
        let rows: Vec<Vec<f64>> = set
            .cases
            .iter()
            .map(|c| c.values.iter().map(|v| v.unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 6);
        assert_eq!(rows[0], vec![0.25, 1e6]);
        assert_eq!(rows[1], vec![0.25, 2e6]);
        assert_eq!(rows[5], vec![0.35, 2e6]);
    }
}
