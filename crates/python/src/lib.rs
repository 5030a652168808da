//! `nose_gear_shimmy._native`: the Python extension module behind the `nose_gear_shimmy`
//! package (`crates/python/python/nose_gear_shimmy/__init__.py` holds the documented,
//! typed functions users call; this module is their engine).
//!
//! Each function builds a parameter set as `shimmy --tyre … --set …` does, computes with
//! the GIL released ([`Python::detach`]) by calling the same crate functions as the
//! command line (`shimmy-core`'s time history and onset, `shimmy-analysis`'s branch,
//! sweep, onset curve and study), and returns plain Python objects. The tables are the
//! crate's own CSV writers' text (the CLI's bytes), split into columns here, so that every
//! number reads back to the double the CLI printed.
//!
//! Errors: a wrong request (a parameter out of its range, a bad option) is a
//! `ValueError` with the command line's one-line message, the option named by its
//! Python keyword; a computation that fails is a `ComputationError` (a `RuntimeError`).
//! Nothing here unwraps or panics on input; a panic inside a computation (a bug) is
//! caught and reported as a `ComputationError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PyList, PyString};
use shimmy_aircraft::on_aircraft::Controls;
use shimmy_aircraft::taxi::TaxiRun;
use shimmy_aircraft::AircraftParams;
use shimmy_analysis::branch::{bifurcation_diagram, Options};
use shimmy_analysis::onset_curve::onset_curve as continue_onset;
use shimmy_analysis::output::{diagram_csv, onset_csv, sweep_csv};
use shimmy_analysis::study::{
    cases_from_csv, cases_from_design, exceedance_of_ranks, rank_of_row, results_csv, run_study,
    sensitivity_of_ranks, Axis, Case, CaseSet, Design, Sampling, Source, StudyOptions, MAX_CASES,
    TYRE_COLUMN,
};
use shimmy_analysis::sweep::{speed_grid, sweep, SweepSettings};
use shimmy_analysis::{check_speed_range, AnalysisError};
use shimmy_core::model::{Coupling, Ramp, COUPLING_NAMES};
use shimmy_core::onset::{hopf_points, unstable_roots};
use shimmy_core::outputs::OutputId;
use shimmy_core::params::{find_param, ParamError, Parameters, TyreKind};
use shimmy_core::time_history::{
    sample_count, simulate_coupled_each, RunError, SpeedProfile, COLUMNS, COUPLED_COLUMNS,
};

create_exception!(
    _native,
    ComputationError,
    PyRuntimeError,
    "A computation did not succeed (the command line's exit code 1): a step that failed, a continuation that did not converge."
);

/// Most threads one `study` call starts.
const MAX_THREADS: i64 = 1024;

/// Most samples one `simulate` call returns (7 columns of doubles: 1.1 GB).
const MAX_SAMPLES: usize = 20_000_000;

// ---------------------------------------------------------------------------------------
// Errors

/// A request the command line refuses (exit code 2), with its options renamed to the
/// Python keywords in `aliases` (`--from` → `speed_from`, …).
fn usage(message: impl Into<String>, aliases: &[(&str, &str)]) -> PyErr {
    PyValueError::new_err(pythonic(&message.into(), aliases))
}

/// A computation that failed (exit code 1).
fn failed(message: impl Into<String>, aliases: &[(&str, &str)]) -> PyErr {
    ComputationError::new_err(pythonic(&message.into(), aliases))
}

fn analysis_error(e: AnalysisError, aliases: &[(&str, &str)]) -> PyErr {
    match e {
        AnalysisError::Invalid(m) => usage(m, aliases),
        other => failed(other.to_string(), aliases),
    }
}

/// Replaces each `--option` of the messages by its Python keyword. An option is replaced
/// only as a whole word (`--speed` does not touch `--speed-ramp`).
fn pythonic(message: &str, aliases: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    'outer: while let Some(at) = rest.find("--") {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        for (option, keyword) in aliases {
            if let Some(after) = tail.strip_prefix(option) {
                let whole = !after.starts_with(|c: char| c.is_ascii_alphanumeric() || c == '-');
                if whole {
                    out.push_str(keyword);
                    rest = after;
                    continue 'outer;
                }
            }
        }
        out.push_str("--");
        rest = &tail[2..];
    }
    out.push_str(rest);
    out
}

/// Runs `f` with the GIL released; a panic (a bug) becomes a `ComputationError`.
fn compute<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|_| failed("internal error (panic) during the computation", &[]))
}

/// `value` must be a finite number (the command line's `finite`).
fn finite(name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a finite number, got {value}"
        )))
    }
}

// ---------------------------------------------------------------------------------------
// Parameters

/// The parameter set of `tyre=` and `set=`, as `--tyre` and `--set` build it: defaults,
/// then the tyre (a name or a `tyreModel` code), then each assignment in order. A value
/// is a number or a text that reads as one.
fn parameters(tyre: &Bound<'_, PyAny>, set: &[(String, Bound<'_, PyAny>)]) -> PyResult<Parameters> {
    let model = |e: ParamError| PyValueError::new_err(e.to_string());
    let mut p = if let Ok(name) = tyre.cast::<PyString>() {
        let name = name.to_cow()?;
        let kind = TyreKind::from_cli_name(&name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown tyre model '{name}' (use {}, or a tyreModel code)",
                TyreKind::cli_names_text()
            ))
        })?;
        Parameters {
            tyre: kind,
            ..Parameters::default()
        }
    } else {
        let code: f64 = tyre.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "tyre must be a tyre model name ({}) or a tyreModel code",
                TyreKind::cli_names_text()
            ))
        })?;
        let mut p = Parameters::default();
        p.set("tyreModel", code).map_err(model)?;
        p
    };
    for (name, value) in set {
        if let Ok(text) = value.cast::<PyString>() {
            p.set_assignment(&format!("{name}={}", text.to_cow()?))
                .map_err(model)?;
        } else {
            let v: f64 = value.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "set['{name}'] must be a number, got {}",
                    value
                        .get_type()
                        .name()
                        .map_or_else(|_| "?".to_string(), |n| n.to_string())
                ))
            })?;
            p.set(name, v).map_err(model)?;
        }
    }
    Ok(p)
}

/// A non-negative count from Python (an `int`), with the command line's range message.
fn count(name: &str, value: i64, lo: i64, hi: i64) -> PyResult<usize> {
    if (lo..=hi).contains(&value) {
        usize::try_from(value).map_err(|_| PyValueError::new_err(format!("{name} is too large")))
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be between {lo} and {hi}, got {value}"
        )))
    }
}

// ---------------------------------------------------------------------------------------
// Tables: the crates' CSV text, as columns

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Float,
    Int,
    Bool,
    Text,
}

/// Splits a CSV text into `{column: list}`: floats (an empty cell is NaN), integers,
/// booleans or texts, as `kind` says of each column name.
fn columns<'py>(
    py: Python<'py>,
    text: &str,
    kind: impl Fn(&str) -> Kind,
) -> PyResult<Bound<'py, PyDict>> {
    let bad = |what: String| failed(format!("internal error: unreadable table: {what}"), &[]);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let kinds: Vec<Kind> = header.iter().map(|h| kind(h)).collect();
    let mut floats: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    let mut ints: Vec<Vec<i64>> = vec![Vec::new(); header.len()];
    let mut bools: Vec<Vec<bool>> = vec![Vec::new(); header.len()];
    let mut texts: Vec<Vec<String>> = vec![Vec::new(); header.len()];
    for record in reader.records() {
        let record = record.map_err(|e| bad(e.to_string()))?;
        for (i, k) in kinds.iter().enumerate() {
            let cell = record.get(i).unwrap_or("");
            match k {
                Kind::Float => floats[i].push(if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse()
                        .map_err(|_| bad(format!("'{cell}' in column {}", header[i])))?
                }),
                Kind::Int => ints[i].push(
                    cell.parse()
                        .map_err(|_| bad(format!("'{cell}' in column {}", header[i])))?,
                ),
                Kind::Bool => bools[i].push(cell == "true"),
                Kind::Text => texts[i].push(cell.to_string()),
            }
        }
    }
    let out = PyDict::new(py);
    for (i, name) in header.iter().enumerate() {
        match kinds[i] {
            Kind::Float => out.set_item(name, PyList::new(py, &floats[i])?)?,
            Kind::Int => out.set_item(name, PyList::new(py, &ints[i])?)?,
            Kind::Bool => out.set_item(name, PyList::new(py, &bools[i])?)?,
            Kind::Text => out.set_item(name, PyList::new(py, &texts[i])?)?,
        }
    }
    Ok(out)
}

/// The table as the CSV text itself (`as_csv`) or as columns.
fn table<'py>(
    py: Python<'py>,
    text: String,
    as_csv: bool,
    kind: impl Fn(&str) -> Kind,
) -> PyResult<Bound<'py, PyAny>> {
    if as_csv {
        Ok(PyString::new(py, &text).into_any())
    } else {
        Ok(columns(py, &text, kind)?.into_any())
    }
}

// ---------------------------------------------------------------------------------------
// simulate

const SIMULATE_ALIASES: [(&str, &str); 5] = [
    ("--speed-ramp", "speed_ramp"),
    ("--speed", "speed"),
    ("--psi0-deg", "psi0_deg"),
    ("--set", "set="),
    ("--tyre", "tyre"),
];

/// The coupling inputs `(name, start, end)`, each linear from t = 0 to `duration`.
fn coupling_of(inputs: &[(String, f64, f64)], duration: f64) -> PyResult<Coupling> {
    let aliases = &SIMULATE_ALIASES;
    let mut coupling = Coupling::default();
    for (name, start, end) in inputs {
        let Some(index) = COUPLING_NAMES.iter().position(|n| n == name) else {
            return Err(usage(
                format!(
                    "inputs: unknown input '{name}' (known: {})",
                    COUPLING_NAMES.join(", ")
                ),
                aliases,
            ));
        };
        let rate = if end == start {
            0.0
        } else {
            (end - start) / duration
        };
        if !(start.is_finite() && end.is_finite() && rate.is_finite()) {
            return Err(usage(
                format!("inputs: '{name}' must be finite, and a ramp needs a duration > 0"),
                aliases,
            ));
        }
        if let Some(ramp) = coupling.ramp_mut(index) {
            *ramp = Ramp {
                value: *start,
                rate,
            };
        }
    }
    Ok(coupling)
}

/// Time history: `{name: bytearray of native-endian doubles}` for time and the outputs.
#[pyfunction]
#[pyo3(signature = (tyre, set, speed, speed_ramp, duration, load, psi0_deg, output_interval, inputs=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    speed: Option<f64>,
    speed_ramp: Option<(f64, f64)>,
    duration: f64,
    load: f64,
    psi0_deg: Option<f64>,
    output_interval: f64,
    inputs: Vec<(String, f64, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let aliases = &SIMULATE_ALIASES;
    let coupling = coupling_of(&inputs, duration)?;
    let columns: &'static [OutputId] = match inputs.is_empty() {
        true => &COLUMNS,
        false => &COUPLED_COLUMNS,
    };
    let mut p = parameters(tyre, &set)?;
    if let Some(deg) = psi0_deg {
        p.set("psi0", finite("psi0_deg", deg)?.to_radians())
            .map_err(|e| usage(e.to_string(), aliases))?;
    }
    let profile = match (speed, speed_ramp) {
        (Some(_), Some(_)) => {
            return Err(usage("give either speed or speed_ramp, not both", aliases))
        }
        (Some(v), None) => SpeedProfile::Constant(v),
        (None, Some((from, to))) => SpeedProfile::Ramp { from, to },
        (None, None) => return Err(usage("speed=V or speed_ramp=(V0, V1) is required", aliases)),
    };
    let checks = match profile {
        SpeedProfile::Constant(v) => vec![("speed", v)],
        SpeedProfile::Ramp { from, to } => vec![("speed_ramp start", from), ("speed_ramp end", to)],
    };
    for (name, v) in checks {
        if !(v.is_finite() && v >= 0.0) {
            return Err(usage(
                format!("{name} must be a finite speed >= 0 m/s, got {v}"),
                aliases,
            ));
        }
    }
    if duration.is_finite()
        && duration >= 0.0
        && output_interval.is_finite()
        && output_interval > 0.0
    {
        let n = sample_count(duration, output_interval);
        if n > MAX_SAMPLES {
            return Err(usage(
                format!(
                    "duration {duration} s at output_interval {output_interval} s gives {n} samples, more than {MAX_SAMPLES}: use a longer output_interval"
                ),
                aliases,
            ));
        }
    }
    let run = compute(py, || {
        let n = if duration.is_finite() && output_interval > 0.0 {
            sample_count(duration, output_interval).min(MAX_SAMPLES)
        } else {
            0
        };
        let mut cols: Vec<Vec<f64>> = (0..=columns.len()).map(|_| Vec::with_capacity(n)).collect();
        simulate_coupled_each(
            &p,
            profile,
            load,
            &coupling,
            duration,
            output_interval,
            |s| {
                cols[0].push(s.time);
                for (c, id) in cols[1..].iter_mut().zip(columns) {
                    c.push(id.pick(&s.outputs));
                }
                Ok(())
            },
        )
        .map(|()| cols)
    })?;
    let cols = run.map_err(|e| match e {
        RunError::Step(s) => failed(s.to_string(), aliases),
        RunError::Sink(m) => failed(m, aliases),
        other => usage(other.to_string(), aliases),
    })?;
    let out = PyDict::new(py);
    let names = std::iter::once("time").chain(columns.iter().map(|id| id.spec().name));
    for (name, c) in names.zip(cols) {
        // Written straight into the bytearray that NumPy then views without a copy.
        let array = PyByteArray::new_with(py, c.len() * 8, |buf| {
            for (chunk, v) in buf.chunks_exact_mut(8).zip(&c) {
                chunk.copy_from_slice(&v.to_ne_bytes());
            }
            Ok(())
        })?;
        drop(c);
        out.set_item(name, array)?;
    }
    Ok(out)
}

/// The taxi run of the gear on the example aircraft as one system, as `shimmy simulate
/// --on-aircraft`: `{name: bytearray of native-endian doubles}` for time, every state
/// of gear and aircraft, and the loads on the airframe.
#[pyfunction]
#[pyo3(signature = (tyre, set, aircraft, speed, rate, steering, duration, output_interval))]
#[allow(clippy::too_many_arguments)]
fn simulate_on_aircraft<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    aircraft: Vec<(String, f64)>,
    speed: f64,
    rate: f64,
    steering: f64,
    duration: f64,
    output_interval: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let aliases = &SIMULATE_ALIASES;
    let gear = parameters(tyre, &set)?;
    let mut airframe = AircraftParams::default();
    for (name, value) in &aircraft {
        airframe
            .set(name, *value)
            .map_err(|e| usage(format!("aircraft: {e}"), aliases))?;
    }
    if duration.is_finite() && output_interval.is_finite() && output_interval > 0.0 {
        let n = sample_count(duration, output_interval);
        if n > MAX_SAMPLES {
            return Err(usage(
                format!("duration {duration} s at output_interval {output_interval} s gives {n} samples, more than {MAX_SAMPLES}: use a longer output_interval"),
                aliases,
            ));
        }
    }
    let run = TaxiRun {
        gear,
        aircraft: airframe,
        taxi_speed0: speed,
        lateral_velocity0: 0.0,
        yaw_rate0: 0.0,
        controls: Controls {
            acceleration: rate,
            steering,
        },
    };
    let history =
        compute(py, || run.simulate(duration, output_interval))?.map_err(|e| usage(e, aliases))?;
    let out = PyDict::new(py);
    let column = |values: Vec<f64>| {
        PyByteArray::new_with(py, values.len() * 8, |buf| {
            for (chunk, v) in buf.chunks_exact_mut(8).zip(&values) {
                chunk.copy_from_slice(&v.to_ne_bytes());
            }
            Ok(())
        })
    };
    out.set_item("time", column(history.times.clone())?)?;
    for (i, name) in TaxiRun::state_names().iter().enumerate() {
        out.set_item(*name, column(history.column(i))?)?;
    }
    for (i, name) in ["FyAirframe", "MzAirframe"].iter().enumerate() {
        out.set_item(*name, column(history.loads.iter().map(|l| l[i]).collect())?)?;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// hopf

const SPEED_ALIASES: [(&str, &str); 5] = [
    ("--from", "speed_from"),
    ("--to", "speed_to"),
    ("--load", "load"),
    ("--set", "set="),
    ("--tyre", "tyre"),
];

/// A double as `serde_json` writes it: a non-finite number is `null`.
fn json_number(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The object `shimmy hopf --json` prints, as a dict.
#[pyfunction]
#[pyo3(signature = (tyre, set, speed_from, speed_to, load))]
fn hopf<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    speed_from: f64,
    speed_to: f64,
    load: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let aliases = &SPEED_ALIASES;
    let p = parameters(tyre, &set)?;
    let result = compute(py, || {
        let points =
            hopf_points(&p, load, (speed_from, speed_to)).map_err(|e| usage_text(e.to_string()))?;
        let count = |v: f64| unstable_roots(&p, load, v).map_err(|e| failed_text(e.to_string()));
        let ends = (count(speed_from)?, count(speed_to)?);
        Ok::<_, Refusal>((points, ends))
    })?;
    let (points, (unstable_from, unstable_to)) = result.map_err(|r| r.into_err(aliases))?;
    let two_pi = 2.0 * std::f64::consts::PI;
    let onset = points.iter().find(|h| h.destabilising());
    let out = PyDict::new(py);
    out.set_item("tyre", p.tyre.cli_name())?;
    out.set_item("hopf_speed", onset.and_then(|h| json_number(h.speed)))?;
    out.set_item("omega", onset.and_then(|h| json_number(h.omega)))?;
    out.set_item(
        "frequency_hz",
        onset.and_then(|h| json_number(h.omega / two_pi)),
    )?;
    out.set_item("criticality", onset.map(|h| h.criticality.as_str()))?;
    out.set_item(
        "first_lyapunov",
        onset.and_then(|h| json_number(h.first_lyapunov)),
    )?;
    out.set_item(
        "scan",
        PyList::new(py, [json_number(speed_from), json_number(speed_to)])?,
    )?;
    out.set_item(
        "unstable_roots_at_scan_ends",
        PyList::new(py, [unstable_from, unstable_to])?,
    )?;
    let crossings = PyList::empty(py);
    for h in &points {
        let c = PyDict::new(py);
        c.set_item("speed", json_number(h.speed))?;
        c.set_item("omega", json_number(h.omega))?;
        c.set_item("criticality", h.criticality.as_str())?;
        c.set_item("first_lyapunov", json_number(h.first_lyapunov))?;
        c.set_item("destabilising", h.destabilising())?;
        crossings.append(c)?;
    }
    out.set_item("crossings", crossings)?;
    Ok(out)
}

/// An error computed without the GIL, turned into a Python exception after.
enum Refusal {
    Usage(String),
    Failed(String),
}

fn usage_text(m: String) -> Refusal {
    Refusal::Usage(m)
}

fn failed_text(m: String) -> Refusal {
    Refusal::Failed(m)
}

impl Refusal {
    fn into_err(self, aliases: &[(&str, &str)]) -> PyErr {
        match self {
            Refusal::Usage(m) => usage(m, aliases),
            Refusal::Failed(m) => failed(m, aliases),
        }
    }
}

impl From<AnalysisError> for Refusal {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::Invalid(m) => Refusal::Usage(m),
            other => Refusal::Failed(other.to_string()),
        }
    }
}

// ---------------------------------------------------------------------------------------
// bifurcation

const BIFURCATION_ALIASES: [(&str, &str); 8] = [
    ("--from", "speed_from"),
    ("--to", "speed_to"),
    ("--load", "load"),
    ("--harmonics", "harmonics"),
    ("--settle", "settle"),
    ("--step", "step"),
    ("--set", "set="),
    ("--tyre", "tyre"),
];

fn bifurcation_kind(name: &str) -> Kind {
    match name {
        "stable" => Kind::Bool,
        "branch" | "event" => Kind::Text,
        _ => Kind::Float,
    }
}

/// `shimmy bifurcation --csv`: the table, or its CSV text.
#[pyfunction]
#[pyo3(signature = (tyre, set, speed_from, speed_to, method, load, step, settle, harmonics, as_csv))]
#[allow(clippy::too_many_arguments)]
fn bifurcation<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    speed_from: f64,
    speed_to: f64,
    method: &str,
    load: f64,
    step: f64,
    settle: f64,
    harmonics: i64,
    as_csv: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let aliases = &BIFURCATION_ALIASES;
    let p = parameters(tyre, &set)?;
    let from = finite("speed_from", speed_from)?;
    let to = finite("speed_to", speed_to)?;
    check_speed_range(from, to).map_err(|e| analysis_error(e, aliases))?;
    let load = finite("load", load)?;
    if load < 0.0 {
        return Err(usage(format!("load must be >= 0 N, got {load}"), aliases));
    }
    let csv = match method {
        "continuation" => {
            if !(1..=64).contains(&harmonics) {
                return Err(usage(
                    format!("harmonics must be between 1 and 64, got {harmonics}"),
                    aliases,
                ));
            }
            let options = Options {
                harmonics: harmonics as usize,
                ..Options::default()
            };
            compute(py, || {
                let d = bifurcation_diagram(&p, load, (from, to), &options)?;
                d.require_branches()?;
                Ok::<_, AnalysisError>(diagram_csv(&d))
            })?
        }
        "sweep" => {
            let settle = finite("settle", settle)?;
            if !(settle > 0.0 && settle <= 1000.0) {
                return Err(usage(
                    format!("settle must be in (0, 1000] s, got {settle}"),
                    aliases,
                ));
            }
            let speeds = speed_grid(from, to, step).map_err(|e| analysis_error(e, aliases))?;
            let settings = SweepSettings {
                settle,
                ..SweepSettings::default()
            };
            compute(py, || {
                let (up, down) = sweep(&p, load, &speeds, &settings, &|| {})?;
                Ok::<_, AnalysisError>(sweep_csv(&up, &down))
            })?
        }
        other => {
            return Err(usage(
                format!("unknown method '{other}' (use continuation or sweep)"),
                aliases,
            ))
        }
    }
    .map_err(|e| analysis_error(e, aliases))?;
    table(py, csv, as_csv, bifurcation_kind)
}

// ---------------------------------------------------------------------------------------
// onset_curve

const ONSET_CURVE_ALIASES: [(&str, &str); 7] = [
    ("--speed-from", "speed_from"),
    ("--speed-to", "speed_to"),
    ("--from", "param_from"),
    ("--to", "param_to"),
    ("--load", "load"),
    ("--set", "set="),
    ("--tyre", "tyre"),
];

fn onset_curve_kind(name: &str) -> Kind {
    if name == "curve" {
        Kind::Text
    } else {
        Kind::Float
    }
}

/// `shimmy onset-curve --csv`: the table (`PARAM,speed,omega,curve`), or its CSV text.
#[pyfunction]
#[pyo3(signature = (tyre, set, param, param_from, param_to, speed_from, speed_to, points, load, as_csv))]
#[allow(clippy::too_many_arguments)]
fn onset_curve<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    param: &str,
    param_from: f64,
    param_to: f64,
    speed_from: f64,
    speed_to: f64,
    points: i64,
    load: f64,
    as_csv: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let aliases = &ONSET_CURVE_ALIASES;
    let p = parameters(tyre, &set)?;
    let from = finite("param_from", param_from)?;
    let to = finite("param_to", param_to)?;
    let load = finite("load", load)?;
    let points = count("points", points, 2, 10_000)?;
    let param = param.to_string();
    let csv = compute(py, || {
        continue_onset(&p, load, &param, (from, to), (speed_from, speed_to), points)
            .map(|c| onset_csv(&c))
    })?
    .map_err(|e| analysis_error(e, aliases))?;
    table(py, csv, as_csv, onset_curve_kind)
}

// ---------------------------------------------------------------------------------------
// study

const STUDY_ALIASES: [(&str, &str); 11] = [
    ("--amplitude-at", "amplitude_at"),
    ("--samples", "samples"),
    ("--design", "design"),
    ("--vary", "vary"),
    ("--from", "speed_from"),
    ("--to", "speed_to"),
    ("--load", "load"),
    ("--limit", "limit"),
    ("--cases", "cases"),
    ("--set", "set="),
    ("--tyre", "tyre"),
];

fn study_kind(name: &str) -> Kind {
    match name {
        "case" => Kind::Int,
        "tyre" | "onset_criticality" | "hopf_points" | "status" | "reason" => Kind::Text,
        _ => Kind::Float,
    }
}

/// The sampling design of `vary` (each `NAME=LO:HI[:N]`, parsed by [`Axis::parse`]).
fn sampling(vary: &[String], samples: Option<i64>, design: &str, seed: u64) -> PyResult<Sampling> {
    let aliases = &STUDY_ALIASES;
    let axes = vary
        .iter()
        .map(|v| Axis::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| analysis_error(e, aliases))?;
    let design = Design::from_name(design).ok_or_else(|| {
        usage(
            format!("unknown design '{design}' (use grid, lhs or sobol)"),
            aliases,
        )
    })?;
    let samples = match samples {
        None => None,
        Some(n) if n < 0 => {
            return Err(usage(
                format!("samples must be between 1 and {MAX_CASES}, got {n}"),
                aliases,
            ))
        }
        Some(n) => Some(usize::try_from(n).unwrap_or(usize::MAX)),
    };
    Ok(Sampling {
        axes,
        design,
        samples,
        seed,
    })
}

/// The cases of an in-memory table: `columns` (parameter names, and optionally `tyre`)
/// and one row of cells per case (a number, a text that reads as one, or `None` for the
/// base value; in the tyre column a model name or a `tyreModel` code). The same rules as
/// a `--cases` file ([`cases_from_csv`]): a cell that is not a number stops the study
/// with the case and the column named; a number out of its range makes that case invalid.
fn cases_from_rows(columns: &[String], rows: &[Vec<Bound<'_, PyAny>>]) -> PyResult<CaseSet> {
    let mut tyre_at = None;
    let mut names = Vec::new();
    for (i, name) in columns.iter().enumerate() {
        if columns[..i].contains(name) {
            return Err(PyValueError::new_err(format!(
                "cases: column '{name}' appears twice"
            )));
        }
        if name == TYRE_COLUMN {
            tyre_at = Some(i);
        } else if find_param(name).is_some() {
            names.push((i, name.clone()));
        } else {
            return Err(PyValueError::new_err(format!(
                "cases: column '{name}' is neither '{TYRE_COLUMN}' nor a parameter: {}",
                ParamError::Unknown(name.clone())
            )));
        }
    }
    if rows.is_empty() {
        return Err(PyValueError::new_err("cases: the table has no cases"));
    }
    if rows.len() > MAX_CASES {
        return Err(PyValueError::new_err(format!(
            "cases: more than {MAX_CASES} cases"
        )));
    }
    let mut cases = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let at = |column: &str, why: String| {
            PyValueError::new_err(format!("cases: case {}, column '{column}': {why}", k + 1))
        };
        if row.len() != columns.len() {
            return Err(PyValueError::new_err(format!(
                "cases: case {} has {} cells where there are {} columns",
                k + 1,
                row.len(),
                columns.len()
            )));
        }
        let number = |cell: &Bound<'_, PyAny>, column: &str| -> PyResult<Option<f64>> {
            if cell.is_none() {
                return Ok(None);
            }
            if let Ok(text) = cell.cast::<PyString>() {
                let owned = text.to_cow()?;
                let text = owned.trim();
                if text.is_empty() {
                    return Ok(None);
                }
                return text
                    .parse::<f64>()
                    .map(Some)
                    .map_err(|_| at(column, format!("'{text}' is not a number")));
            }
            let v: f64 = cell.extract().map_err(|_| {
                at(
                    column,
                    format!(
                        "{} is not a number",
                        cell.repr()
                            .map_or_else(|_| "?".to_string(), |r| r.to_string())
                    ),
                )
            })?;
            // NaN is a missing value (pandas' empty cell): the base value.
            Ok((!v.is_nan()).then_some(v))
        };
        let tyre_code = match tyre_at.map(|i| &row[i]) {
            None => None,
            Some(cell) => match cell.cast::<PyString>() {
                Ok(text) => {
                    let owned = text.to_cow()?;
                    let text = owned.trim();
                    if text.is_empty() {
                        None
                    } else if let Some(kind) = TyreKind::from_cli_name(text) {
                        Some(kind.code() as f64)
                    } else {
                        Some(text.parse::<f64>().map_err(|_| {
                            at(
                                TYRE_COLUMN,
                                format!(
                                    "'{text}' is not a tyre model ({}) nor a tyreModel code",
                                    TyreKind::cli_names_text()
                                ),
                            )
                        })?)
                    }
                }
                Err(_) => number(cell, TYRE_COLUMN)?,
            },
        };
        let values = names
            .iter()
            .map(|(i, name)| number(&row[*i], name))
            .collect::<PyResult<Vec<_>>>()?;
        cases.push(Case {
            index: k + 1,
            tyre_code,
            values,
        });
    }
    Ok(CaseSet {
        columns: names.into_iter().map(|(_, n)| n).collect(),
        cases,
        source: Source::Table("cases".into()),
    })
}

/// `shimmy study`: one row per case, as columns or as the CSV text. The cases are a table
/// (`columns` and `rows`), a CSV file (`cases_file`) or a design (`vary`, …); case numbers
/// start at `first_case` (a chunk of a larger study keeps its cases' numbers).
#[pyfunction]
#[pyo3(signature = (tyre, set, columns, rows, cases_file, vary, samples, design, seed, amplitude_at, speed_from, speed_to, load, threads, first_case, as_csv))]
#[allow(clippy::too_many_arguments)]
fn study<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    set: Vec<(String, Bound<'py, PyAny>)>,
    columns: Option<Vec<String>>,
    rows: Option<Vec<Vec<Bound<'py, PyAny>>>>,
    cases_file: Option<std::path::PathBuf>,
    vary: Vec<String>,
    samples: Option<i64>,
    design: &str,
    seed: u64,
    amplitude_at: Vec<f64>,
    speed_from: f64,
    speed_to: f64,
    load: f64,
    threads: Option<i64>,
    first_case: i64,
    as_csv: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let aliases = &STUDY_ALIASES;
    let base = parameters(tyre, &set)?;
    let options = StudyOptions {
        load: finite("load", load)?,
        speed_range: (
            finite("speed_from", speed_from)?,
            finite("speed_to", speed_to)?,
        ),
        amplitude_at,
        branch: Options::default(),
    };
    options.check().map_err(|e| analysis_error(e, aliases))?;
    let threads = match threads {
        None => None,
        Some(n) => Some(count("threads", n, 1, MAX_THREADS)?),
    };
    if first_case < 1 {
        return Err(usage(
            format!("first_case must be at least 1, got {first_case}"),
            aliases,
        ));
    }
    let offset = usize::try_from(first_case - 1).unwrap_or(usize::MAX);
    let mut set = match (columns, rows, cases_file) {
        (Some(columns), Some(rows), None) => cases_from_rows(&columns, &rows)?,
        (None, None, Some(path)) => {
            let data = std::fs::read(&path)
                .map_err(|e| usage(format!("cannot read {}: {e}", path.display()), aliases))?;
            cases_from_csv(&data, &path.display().to_string())
                .map_err(|e| analysis_error(e, aliases))?
        }
        _ => {
            if vary.is_empty() {
                return Err(usage(
                    "give the cases: cases=TABLE or FILE, or at least one vary range",
                    aliases,
                ));
            }
            let s = sampling(&vary, samples, design, seed)?;
            cases_from_design(&s).map_err(|e| analysis_error(e, aliases))?
        }
    };
    for c in &mut set.cases {
        c.index = c.index.saturating_add(offset);
    }
    let csv = compute(py, || {
        run_study(&base, &set, &options, threads, &|| {}).map(|r| results_csv(&set, &options, &r))
    })?
    .map_err(|e| analysis_error(e, aliases))?;
    table(py, csv, as_csv, study_kind)
}

/// The cases of a sampling design, drawn as `shimmy study --vary … --design … --seed …`
/// draws them: `{parameter: list of values}`, in case order.
#[pyfunction]
#[pyo3(signature = (vary, samples, design, seed))]
fn design_cases<'py>(
    py: Python<'py>,
    vary: Vec<String>,
    samples: Option<i64>,
    design: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = sampling(&vary, samples, design, seed)?;
    let set =
        compute(py, || cases_from_design(&s))?.map_err(|e| analysis_error(e, &STUDY_ALIASES))?;
    let out = PyDict::new(py);
    for (i, name) in set.columns.iter().enumerate() {
        let values: Vec<f64> = set
            .cases
            .iter()
            .map(|c| c.values.get(i).copied().flatten().unwrap_or(f64::NAN))
            .collect();
        out.set_item(name, PyList::new(py, values)?)?;
    }
    Ok(out)
}

/// A table that a function of this module wrote as CSV (`what`: study, bifurcation or
/// onset_curve), as columns: the Dask route gathers its chunks as text and splits them
/// here, as a local run does.
#[pyfunction]
fn parse_table<'py>(py: Python<'py>, what: &str, text: &str) -> PyResult<Bound<'py, PyDict>> {
    match what {
        "study" => columns(py, text, study_kind),
        "bifurcation" => columns(py, text, bifurcation_kind),
        "onset_curve" => columns(py, text, onset_curve_kind),
        other => Err(PyValueError::new_err(format!(
            "unknown table '{other}' (use study, bifurcation or onset_curve)"
        ))),
    }
}

/// Column names, and one row of cells (`None`: empty) per case.
type CaseRows = (Vec<String>, Vec<Vec<Option<String>>>);

/// The cases of a `--cases` CSV file, read by the command line's reader
/// ([`cases_from_csv`]): `(columns, rows)`, the tyre column (if any) first as
/// `tyreModel` codes. Each cell is `None` (an empty cell) or the number as text in the
/// shortest form that reads back to the same double (`NaN` and `inf` included), so that
/// a table of these rows gives the same cases as the file.
#[pyfunction]
fn read_cases(path: std::path::PathBuf) -> PyResult<CaseRows> {
    let aliases = &STUDY_ALIASES;
    let data = std::fs::read(&path)
        .map_err(|e| usage(format!("cannot read {}: {e}", path.display()), aliases))?;
    let set = cases_from_csv(&data, &path.display().to_string())
        .map_err(|e| analysis_error(e, aliases))?;
    let with_tyre = set.cases.iter().any(|c| c.tyre_code.is_some());
    let mut columns = Vec::with_capacity(set.columns.len() + 1);
    if with_tyre {
        columns.push(TYRE_COLUMN.to_string());
    }
    columns.extend(set.columns.iter().cloned());
    let text = |v: Option<f64>| v.map(|v| v.to_string());
    let rows = set
        .cases
        .iter()
        .map(|c| {
            let mut row = Vec::with_capacity(columns.len());
            if with_tyre {
                row.push(text(c.tyre_code));
            }
            row.extend(c.values.iter().map(|v| text(*v)));
            row
        })
        .collect();
    Ok((columns, rows))
}

/// What `shimmy study` prints under its table, from the table's columns: the parameter
/// columns (`inputs`, one row per case), `onset_speed` (NaN: an empty cell) and `status`.
/// `limit`: the fraction of cases with onset below it and its 95 % Wilson interval
/// (`--limit`); always the SRRC sensitivity ranking, or why there is none. The same
/// functions as the command line, on the numbers of its CSV.
#[pyfunction]
#[pyo3(signature = (columns, inputs, onset_speed, status, limit))]
fn study_statistics<'py>(
    py: Python<'py>,
    columns: Vec<String>,
    inputs: Vec<Vec<f64>>,
    onset_speed: Vec<f64>,
    status: Vec<String>,
    limit: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    if onset_speed.len() != inputs.len() || status.len() != inputs.len() {
        return Err(PyValueError::new_err(format!(
            "results: {} rows of inputs, {} onset speeds and {} statuses",
            inputs.len(),
            onset_speed.len(),
            status.len()
        )));
    }
    let ranks: Vec<Option<f64>> = onset_speed
        .iter()
        .zip(&status)
        .map(|(&v, s)| rank_of_row((!v.is_nan()).then_some(v), s))
        .collect();
    let out = PyDict::new(py);
    if let Some(limit) = limit {
        let limit = finite("limit", limit)?;
        let e = exceedance_of_ranks(&ranks, limit);
        let margin = PyDict::new(py);
        margin.set_item("limit", e.limit)?;
        margin.set_item("cases", e.cases)?;
        margin.set_item("below", e.below)?;
        margin.set_item("fraction", e.fraction)?;
        margin.set_item("wilson_95", e.interval)?;
        out.set_item("margin", margin)?;
    }
    let rows: Vec<&[f64]> = inputs.iter().map(Vec::as_slice).collect();
    match sensitivity_of_ranks(&columns, &rows, &ranks) {
        Ok(s) => {
            let sensitivity = PyDict::new(py);
            sensitivity.set_item("srrc", s.ranking)?;
            sensitivity.set_item("r2", s.r2)?;
            sensitivity.set_item("cases", s.cases)?;
            out.set_item("sensitivity", sensitivity)?;
        }
        Err(e) => out.set_item("no_sensitivity", e.to_string())?,
    }
    Ok(out)
}

/// The tyre models' names (`--tyre`) and their `tyreModel` codes.
#[pyfunction]
fn tyre_models(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for t in TyreKind::all() {
        out.set_item(t.cli_name(), t.code())?;
    }
    Ok(out)
}

/// Every parameter by its FMU name: `(default, unit, description)`.
#[pyfunction]
fn parameter_table(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    let p = Parameters::default();
    for spec in shimmy_core::params::PARAMETERS {
        out.set_item(
            spec.name,
            ((spec.get)(&p), spec.unit, spec.full_description()),
        )?;
    }
    Ok(out)
}

#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ComputationError", m.py().get_type::<ComputationError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_on_aircraft, m)?)?;
    m.add_function(wrap_pyfunction!(hopf, m)?)?;
    m.add_function(wrap_pyfunction!(bifurcation, m)?)?;
    m.add_function(wrap_pyfunction!(onset_curve, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(design_cases, m)?)?;
    m.add_function(wrap_pyfunction!(parse_table, m)?)?;
    m.add_function(wrap_pyfunction!(read_cases, m)?)?;
    m.add_function(wrap_pyfunction!(study_statistics, m)?)?;
    m.add_function(wrap_pyfunction!(tyre_models, m)?)?;
    m.add_function(wrap_pyfunction!(parameter_table, m)?)?;
    Ok(())
}
