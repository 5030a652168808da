//! Packaging `NoseGearShimmy.fmu` (FMI 2.0) and `NoseGearShimmy-fmi3.fmu` (FMI 3.0):
//! `modelDescription.xml`, the shared libraries under `binaries/<platform>/` (each
//! checked by [`library`] first; the two archives carry the very same library, which
//! exports both standards' functions), and `documentation/index.html`, zipped with the
//! `zip` crate; and a loader that opens a packaged Linux library with `dlopen` and runs
//! it through the C API (used by `shimmy fmu` to show the FMU working).

pub mod library;

use library::LibraryInfo;

use shimmy_core::params::TyreKind;
use shimmy_fmu::api::{EXPORTED, EXPORTED3};
use shimmy_fmu::model_description_xml;
use shimmy_fmu::variables::{Causality, VarType};
use shimmy_fmu::MODEL_IDENTIFIER;
use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Why an FMU could not be written or read.
#[derive(Debug)]
pub enum PackagingError {
    /// What was asked is wrong: an unknown or repeated platform, no binary, a bad
    /// entry name.
    Request(String),
    /// A file could not be read, created or written.
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// The zip archive (`entry` when one entry is concerned).
    Zip {
        entry: Option<String>,
        source: zip::result::ZipError,
    },
    /// A binary that is not a shared library of its platform exporting the FMI API.
    Library(library::LibraryError),
    /// The model description could not be generated.
    ModelDescription(String),
    /// The packaged library did not load or run in the self-check.
    SelfCheck(String),
}

impl fmt::Display for PackagingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PackagingError::Request(m)
            | PackagingError::ModelDescription(m)
            | PackagingError::SelfCheck(m) => f.write_str(m),
            PackagingError::Io {
                action,
                path,
                source,
            } => write!(f, "cannot {action} {}: {source}", path.display()),
            PackagingError::Zip {
                entry: Some(name),
                source,
            } => write!(f, "{name}: {source}"),
            PackagingError::Zip {
                entry: None,
                source,
            } => write!(f, "zip: {source}"),
            PackagingError::Library(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for PackagingError {}

fn io_error(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> PackagingError {
    let path = path.to_path_buf();
    move |source| PackagingError::Io {
        action,
        path,
        source,
    }
}

fn zip_error(entry: Option<&str>) -> impl FnOnce(zip::result::ZipError) -> PackagingError {
    let entry = entry.map(String::from);
    move |source| PackagingError::Zip { entry, source }
}

/// Platforms of FMI 2.0 (`binaries/<platform>/`) and their library suffixes.
pub const PLATFORMS: &[(&str, &str)] = &[
    ("linux64", "so"),
    ("linux32", "so"),
    ("win64", "dll"),
    ("win32", "dll"),
    ("darwin64", "dylib"),
];

/// The zip entry name of the library for `platform`.
pub fn binary_entry(platform: &str) -> Result<String, PackagingError> {
    let (_, ext) = PLATFORMS
        .iter()
        .find(|(p, _)| *p == platform)
        .ok_or_else(|| {
            let known: Vec<&str> = PLATFORMS.iter().map(|(p, _)| *p).collect();
            PackagingError::Request(format!(
                "unknown platform '{platform}' (known: {})",
                known.join(", ")
            ))
        })?;
    Ok(format!("binaries/{platform}/{MODEL_IDENTIFIER}.{ext}"))
}

/// The standard of an archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// FMI 3.0's platform names (`binaries/<architecture>-<system>/`, FMI 3.0 section 2.5.1.1)
/// for FMI 2.0's, which `--binary PLATFORM=PATH` takes for both archives.
pub const FMI3_PLATFORMS: &[(&str, &str)] = &[
    ("linux64", "x86_64-linux"),
    ("linux32", "x86-linux"),
    ("win64", "x86_64-windows"),
    ("win32", "x86-windows"),
    ("darwin64", "x86_64-darwin"),
];

/// The zip entry name of the library for `platform` (an FMI 2.0 platform name) in an
/// archive of `standard`.
pub fn binary_entry_for(standard: Standard, platform: &str) -> Result<String, PackagingError> {
    let entry = binary_entry(platform)?;
    match standard {
        Standard::Fmi2 => Ok(entry),
        Standard::Fmi3 => {
            let fmi3 = FMI3_PLATFORMS
                .iter()
                .find(|(p, _)| *p == platform)
                .map(|(_, p3)| *p3)
                .ok_or_else(|| {
                    PackagingError::Request(format!("platform '{platform}' has no FMI 3.0 name"))
                })?;
            Ok(entry.replacen(platform, fmi3, 1))
        }
    }
}

/// The FMI functions a library must export to be packaged in an archive of `standard`.
pub fn required_exports(standard: Standard) -> &'static [&'static str] {
    match standard {
        Standard::Fmi2 => &EXPORTED,
        Standard::Fmi3 => &EXPORTED3,
    }
}

/// Zip entry names must be relative, forward-slashed and not hidden.
pub fn check_entry_name(name: &str) -> Result<(), PackagingError> {
    if name.starts_with('/') || name.starts_with('.') || name.contains('\\') || name.is_empty() {
        return Err(PackagingError::Request(format!(
            "invalid zip entry name '{name}'"
        )));
    }
    Ok(())
}

/// Writes the FMU to `out` with the given (platform, library path) binaries, each
/// checked to be a shared library for its platform that exports every FMI function.
/// Nothing is written unless every binary passes. Returns what each binary needs.
pub fn write_fmu(
    out: &Path,
    binaries: &[(String, PathBuf)],
) -> Result<Vec<LibraryInfo>, PackagingError> {
    write_archive(Standard::Fmi2, out, binaries)
}

/// Writes the FMI 3.0 FMU to `out`, as [`write_fmu`] the FMI 2.0 one: the same
/// binaries (given with FMI 2.0 platform names, stored under FMI 3.0's), each checked
/// to export every FMI 3.0 function.
pub fn write_fmu3(
    out: &Path,
    binaries: &[(String, PathBuf)],
) -> Result<Vec<LibraryInfo>, PackagingError> {
    write_archive(Standard::Fmi3, out, binaries)
}

/// The figure of the signs (docs/figures/gear_from_above.svg), in each archive's
/// documentation beside the page that shows it.
pub const SIGN_FIGURE: (&str, &[u8]) = (
    "documentation/gear_from_above.svg",
    include_bytes!("../../docs/figures/gear_from_above.svg"),
);

fn write_archive(
    standard: Standard,
    out: &Path,
    binaries: &[(String, PathBuf)],
) -> Result<Vec<LibraryInfo>, PackagingError> {
    if binaries.is_empty() {
        return Err(PackagingError::Request("no binary to package".into()));
    }
    let mut libraries: Vec<(String, Vec<u8>)> = Vec::new();
    let mut infos = Vec::new();
    for (platform, path) in binaries {
        let name = binary_entry_for(standard, platform)?;
        if libraries.iter().any(|(n, _)| *n == name) {
            return Err(PackagingError::Request(format!(
                "platform '{platform}' given twice"
            )));
        }
        let bytes = std::fs::read(path).map_err(io_error("read", path))?;
        let info = library::inspect(path, &bytes, platform, required_exports(standard))
            .map_err(PackagingError::Library)?;
        infos.push(info);
        libraries.push((name, bytes));
    }
    let xml = match standard {
        Standard::Fmi2 => model_description_xml(),
        Standard::Fmi3 => shimmy_fmu::model_description_xml_fmi3(),
    }
    .map_err(PackagingError::ModelDescription)?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes()),
        (
            "documentation/index.html".into(),
            documentation_html_for(standard, &infos).into_bytes(),
        ),
        (SIGN_FIGURE.0.into(), SIGN_FIGURE.1.to_vec()),
    ];
    if standard == Standard::Fmi3 {
        let terminals = shimmy_fmu::gear::terminals_and_icons_xml()
            .map_err(PackagingError::ModelDescription)?;
        if let Some(xml) = terminals {
            entries.push((
                "terminalsAndIcons/terminalsAndIcons.xml".into(),
                xml.into_bytes(),
            ));
        }
    }
    entries.extend(libraries);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_error("create", dir))?;
    }
    let tmp = out.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp).map_err(io_error("create", &tmp))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for (name, bytes) in &entries {
        check_entry_name(name)?;
        zip.start_file(name.as_str(), options)
            .map_err(zip_error(None))?;
        zip.write_all(bytes).map_err(io_error("write", &tmp))?;
    }
    zip.finish().map_err(zip_error(None))?;
    std::fs::rename(&tmp, out).map_err(io_error("write", out))?;
    Ok(infos)
}

/// Reads one entry of a zip file.
pub fn read_entry(fmu: &Path, name: &str) -> Result<Vec<u8>, PackagingError> {
    let file = std::fs::File::open(fmu).map_err(io_error("open", fmu))?;
    let mut zip = zip::ZipArchive::new(file).map_err(zip_error(None))?;
    let mut entry = zip.by_name(name).map_err(zip_error(Some(name)))?;
    let mut bytes = Vec::new();
    entry
        .read_to_end(&mut bytes)
        .map_err(|e| zip_error(Some(name))(e.into()))?;
    Ok(bytes)
}

/// Names of the entries of a zip file.
pub fn entry_names(fmu: &Path) -> Result<Vec<String>, PackagingError> {
    let file = std::fs::File::open(fmu).map_err(io_error("open", fmu))?;
    let zip = zip::ZipArchive::new(file).map_err(zip_error(None))?;
    Ok(zip.file_names().map(String::from).collect())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Where a packaged binary loads, in one phrase, from what its headers say it needs.
pub fn requirement(info: &LibraryInfo) -> String {
    match info.platform {
        "linux64" | "linux32" => match &info.newest_glibc {
            Some(v) => format!("{} Linux with glibc {v} or later", info.machine),
            None => format!("{} Linux (no versioned glibc symbol)", info.machine),
        },
        "win64" | "win32" => {
            // The standard library of Rust's *-pc-windows-gnu targets draws random numbers
            // from ProcessPrng (bcryptprimitives.dll, Windows 10) and waits on addresses
            // (api-ms-win-core-synch, Windows 8); the *-win7-windows-gnu targets use neither.
            let newer = info.imported_dlls.iter().any(|d| {
                let d = d.to_ascii_lowercase();
                d == "bcryptprimitives.dll" || d.starts_with("api-ms-win-")
            });
            format!(
                "{} Windows {} or later; imports only {}",
                info.machine,
                if newer { "10" } else { "7" },
                info.imported_dlls.join(", ")
            )
        }
        _ => format!("{} macOS", info.machine),
    }
}

fn platforms_html(standard: Standard, platforms: &[LibraryInfo]) -> String {
    let mut rows = String::new();
    for info in platforms {
        let entry = binary_entry_for(standard, info.platform).unwrap_or_default();
        let tested = match info.platform {
            "linux64" => "run by the project's tests: FMPy, a C master, valgrind memcheck",
            "win64" => "run by the project's tests under Wine 8.0 (a C master through LoadLibrary), not on a Windows machine",
            _ => "built, not run by the project's tests",
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n",
            html_escape(&entry),
            html_escape(&requirement(info)),
            tested
        ));
    }
    format!(
        "<table><tr><th>binary</th><th>loads on</th><th>how it was tested</th></tr>\n{rows}</table>\n\
         <p>ψ and every other output are the same to the last bit on each platform for the same inputs and \
         communication steps (compared by the project's tests).</p>"
    )
}

/// One paragraph per tyre model of the registry, with its load laws.
fn tyres_html() -> String {
    let paragraphs: Vec<String> = TyreKind::all()
        .map(|t| {
            format!(
                "<p><b>tyreModel = {}, {}</b>: {}</p>",
                t.code(),
                html_escape(&t.to_string()),
                html_escape(t.entry().equations)
            )
        })
        .collect();
    paragraphs.join("\n")
}

/// `documentation/index.html` of the FMI 2.0 FMU, generated from the same variable
/// table; `platforms` are the binaries the FMU carries, as [`library::inspect`] read them.
pub fn documentation_html(platforms: &[LibraryInfo]) -> String {
    documentation_html_for(Standard::Fmi2, platforms)
}

/// What the FMI 3.0 FMU's page adds: how its functions and variables differ.
fn fmi3_html() -> String {
    use shimmy_fmu::fmi3::instance::{derivative_name, derivatives, time_vr};
    use shimmy_fmu::gear::Gear;
    let derivative_rows: Vec<String> = derivatives::<Gear>()
        .map(|(v, vr)| {
            format!(
                "<code>{}</code> (vr {vr}, the derivative of <code>{}</code>, vr {})",
                html_escape(&derivative_name(v)),
                html_escape(v.name),
                v.vr
            )
        })
        .collect();
    format!(
        r#"<h2>FMI 3.0</h2>
<p>This is the FMI 3.0 Co-Simulation FMU of the same model, built from the same library as the FMI 2.0 FMU
(<code>NoseGearShimmy.fmu</code>), which exports the <code>fmi2*</code> and the <code>fmi3*</code> functions side by side:
for the same communication grid, inputs and parameters its outputs equal the FMI 2.0 FMU's to the last bit. Every variable
below has the same name, value reference, unit, display unit, range, causality and variability as in FMI 2.0; FMI 3.0
adds the independent variable <code>time</code> (vr {time}) and, because FMI 3.0 Co-Simulation has no
<code>fmi3SetInputDerivatives</code>, an input for the first derivative of each input: {derivatives}. Setting one with
<code>fmi3SetFloat64</code> does what <code>fmi2SetRealInputDerivatives</code> (order 1) does in FMI 2.0. Below, the FMI 2.0
names stand for their FMI 3.0 counterparts: <code>fmi2SetupExperiment</code> and <code>fmi2EnterInitializationMode</code> are
<code>fmi3EnterInitializationMode</code>; <code>fmi2GetReal</code>/<code>fmi2SetReal</code> are
<code>fmi3GetFloat64</code>/<code>fmi3SetFloat64</code>, <code>fmi2GetInteger</code>/<code>fmi2SetInteger</code>
<code>fmi3GetInt32</code>/<code>fmi3SetInt32</code>; <code>fmi2GetRealOutputDerivatives</code> is
<code>fmi3GetOutputDerivatives</code>.</p>
<ul>
<li><code>fmi3DoStep</code> never asks for event handling and never returns early (<code>eventHandlingNeeded</code> and
<code>earlyReturn</code> are always false); it returns <code>lastSuccessfulTime</code>. A step the integrator cannot complete
(the work budget) returns <code>fmi3Error</code> (FMI 3.0's <code>fmi3Discard</code> would promise the state before the call;
the instance is at its last accepted point instead) with <code>terminateSimulation = true</code> and
<code>lastSuccessfulTime</code> at that point: restore an FMU state saved before the step to retry with shorter steps.</li>
<li>Not provided, each function present and answering <code>fmi3Error</code> with a logged reason (NULL from
<code>fmi3InstantiateModelExchange</code> and <code>fmi3InstantiateScheduledExecution</code>): Model Exchange, Scheduled
Execution, Event Mode (<code>hasEventMode = false</code>: instantiate with <code>eventModeUsed = false</code>), clocks,
Configuration Mode (there are no structural parameters), intermediate update, directional and adjoint derivatives,
run-time variable dependencies (they are in ModelStructure).</li>
<li>FMU states of FMI 3.0 instances carry their own version tag: an FMI 2.0 instance refuses them and an FMI 3.0 instance
refuses FMI 2.0 states, each with a message saying so.</li>
<li>Logging: the same categories; <code>fmi3SetDebugLogging(true, n, names)</code> switches the named categories on and
leaves the others (FMI 3.0's rule); messages escape <code>#</code> as <code>##</code>.</li>
</ul>
"#,
        time = time_vr::<Gear>(),
        derivatives = derivative_rows.join(", "),
    )
}

/// `documentation/index.html` of the archive of `standard`.
pub fn documentation_html_for(standard: Standard, platforms: &[LibraryInfo]) -> String {
    let mut rows = String::new();
    for v in shimmy_fmu::gear::all() {
        let start = match (v.start, v.var_type) {
            (Some(s), VarType::Integer) => format!("{}", s as i64),
            (Some(s), VarType::Real) => number(s),
            (None, _) => "calculated".into(),
        };
        let range = match v.range {
            Some(r) => html_escape(&format!("{r}")),
            None => "–".into(),
        };
        let unit = match (v.unit, v.display_unit) {
            (Some(u), Some(d)) => format!("{u} (shown in {d})"),
            (Some(u), None) => u.into(),
            (None, _) => "–".into(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html_escape(v.name),
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            match v.var_type { VarType::Real => "Real", VarType::Integer => "Integer" },
            html_escape(&unit),
            start,
            range,
            html_escape(&v.full_description())
        ));
    }
    let outputs: Vec<&str> = shimmy_fmu::gear::all()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name)
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{id} FMU</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #999;padding:2px 6px;font-size:90%}} pre{{background:#f4f4f4;padding:8px}}</style>
</head><body>
<h1>{id}: aircraft nose-landing-gear shimmy ({standard} Co-Simulation)</h1>
<p>{guid_name} <code>{guid}</code>. Inputs: forward speed <code>V</code> and vertical load <code>Fz</code>. Outputs: {outs}.</p>
{fmi3}
<h2>Platforms</h2>
{platforms}

<h2>Model</h2>
<pre>
I_z (psi'' + r') + c (psi' - delta') + k(psi - delta) = M_s + M_d + T_s,    k(x) = b3 x^3 + b2 x^2 + b1 x + b0
M_d = -(kappa / max(V, vMin)) a^2 cFalpha Fz (psi' + r)
y1' = V psi - vLat + (e - a)(psi' + r) - (V / sigma) y1,    alpha = y1 / sigma,    s' = V
M_s = M_z - e F_y
FxAirframe = -Fy sin(psi),  FyAirframe = Fy cos(psi),  MzAirframe = c (psi' - delta') + k(psi - delta) - T_s
</pre>
<p><b>On a moving airframe.</b> psi is the gear's yaw relative to the airframe; <code>vLat</code> (v_P), <code>yawRate</code>
(r), <code>steeringAngle</code> (delta) and <code>steeringTorque</code> (T_s) are 0 by default, and then the equations
are those of a gear on fixed ground, to the bit. r' and delta' are the inputs' derivatives (held inputs: 0). The gear's
translational mass is neglected: its lateral inertia belongs to the airframe model, which receives
<code>FxAirframe</code>, <code>FyAirframe</code> and <code>MzAirframe</code> at the swivel point, in airframe axes.
Every sign, seen from above:</p>
<p><img src="{figure}" alt="The gear seen from above with the positive sense of psi, y1, V, vLat, yawRate, steeringAngle, steeringTorque and the airframe loads" width="820"/></p>
{tyres}
<p>The integrator is an adaptive Dormand&ndash;Prince 8(5,3) with relative tolerance <code>tolerance</code>, relative
to the size of the state however small it is (a disturbance decaying below onset keeps its relative accuracy, so the
cycle that grows from it past onset does not depend on how the steps fell); every communication point and every kink
of the Somieski load laws is hit exactly, so results do not depend on the communication step beyond that tolerance:
through a speed ramp across onset, 1, 10 and 50 ms steps agree within 10<sup>&minus;6</sup> rad at the default
tolerance.</p>
<p><b>Work budget per step.</b> Each <code>fmi2DoStep</code> may use at most max({budget_min}, {budget_rate:e} &times;
communicationStepSize/s) right-hand-side evaluations, and never more than the parameter
<code>{ceiling_name}</code> (default {ceiling:e}: about 2 s of work on the reference machine, so no call blocks its
importer for longer, however long the step). The default model needs about 15&nbsp;500 per simulated second, so no
sensible step comes near it (a 1000 s step uses 0.02&nbsp;% of its budget and 39&nbsp;% of the ceiling). With extreme
parameters (for example <code>b2</code> = &minus;1e12, a finite-time blow-up) the adaptive step collapses; the step
then ends in <code>fmi2Discard</code> when the budget runs out (within about 0.1 s of wall time for steps up to 20 ms)
instead of blocking the importer, with a logStatusDiscard message naming the budget. The instance stays at its last
accepted integration point: <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> says where, outputs and the FMU
state can still be read, and a state saved before the step can be restored to retry with shorter steps. In FMI 3.0 an
importer that instantiated with <code>earlyReturnAllowed</code> gets an early return instead: <code>fmi3OK</code>,
<code>earlyReturn</code> = true and <code>lastSuccessfulTime</code> where the step stopped, from which the next step goes
on, to the bits of one uninterrupted step to the same end. Evaluations, not wall time, so where a step stops does not
depend on the machine.</p>

<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>valid range</th><th>description</th></tr>
{rows}</table>
<p>Ranges: <code>[ ]</code> closed, <code>( )</code> open. A value outside its range, NaN or &plusmn;Inf is refused with
<code>fmi2Error</code> and a message naming the variable; the previous value is kept. Fixed parameters can be set
only before <code>fmi2ExitInitializationMode</code>; tunable parameters and the inputs also between steps.</p>

<h2>Validity limits</h2>
<ul>
<li>V &ge; 0 and Fz &ge; 0 (a ramp given with <code>fmi2SetRealInputDerivatives</code> is clipped at 0).
At V &lt; vMin the tyre damping moment uses vMin instead of V (it is singular at V = 0 otherwise).</li>
<li>Slip angle in small-angle form (alpha = y1/sigma): meaningful for |alpha| well below 1 rad.</li>
<li>The von Schlippe model is linear in the tyre deflections; only the structure (k(psi)) is nonlinear.</li>
<li>Inputs and their first derivatives refer to the start of a communication step (FMI 2.0); after a step the input
value is advanced along its ramp and the derivative is kept until set again.</li>
</ul>

<h2>Tolerance</h2>
<p>A tolerance given to <code>fmi2SetupExperiment</code> (<code>toleranceDefined = fmi2True</code>) is the
integrator's relative tolerance, unless the parameter <code>tolerance</code> was set explicitly (before or after
that call), which then stays in force; a logEvents message says which one is used, and <code>fmi2GetReal</code> of
<code>tolerance</code> returns it. A tolerance outside [1e-14, 1e-2] is brought to the nearest bound with
<code>fmi2Warning</code>; a tolerance that is not a positive finite number is refused with <code>fmi2Error</code>.</p>

<h2>Capabilities</h2>
<p>Variable communication step size; input interpolation (order 1); output derivatives (order 1,
<code>fmi2GetRealOutputDerivatives</code>); get/set and serialize FMU state (including the von Schlippe delay history);
several independent instances per process and thread. No directional derivatives, no asynchronous steps.
Log categories: logEvents, logStatusWarning, logStatusDiscard, logStatusError, logStatusFatal, logAll.</p>

<h2>Logging</h2>
<p>As FMI 2.0 defines it, the logger is called only for the categories that are switched on.
<code>loggingOn</code> at <code>fmi2Instantiate</code> switches all of them, the status categories included: with
<code>fmi2False</code> nothing is logged, not even errors, until <code>fmi2SetDebugLogging</code> switches categories
on. <code>fmi2SetDebugLogging(fmi2True, n, names)</code> logs only the named categories;
<code>fmi2SetDebugLogging(fmi2False, n, names)</code> switches the named ones off and leaves the others;
<code>n = 0</code> or <code>logAll</code> applies to every category. An unknown name is refused with <code>fmi2Error</code>
and changes nothing. A refused <code>fmi2Instantiate</code> is always logged (there is no instance whose logging could be
switched on). With FMPy, <code>simulate_fmu(..., debug_logging=True)</code> shows the messages.</p>

<h2>Use with FMPy</h2>
<pre>
from fmpy import simulate_fmu
import numpy as np
r = simulate_fmu("NoseGearShimmy.fmu", stop_time=2.0, output_interval=1e-3,
                 start_values={{"V": 30.0, "tyreModel": 2}}, output=["psi", "Fy"])
# a speed ramp as an input signal:
t = np.array([0.0, 10.0])
u = np.array(list(zip(t, [10.0, 40.0], [9000.0, 9000.0])), dtype=[("time", float), ("V", float), ("Fz", float)])
r = simulate_fmu("NoseGearShimmy.fmu", stop_time=10.0, output_interval=1e-3, input=u, output=["psi"])
</pre>
</body></html>
"#,
        id = MODEL_IDENTIFIER,
        standard = match standard {
            Standard::Fmi2 => "FMI 2.0",
            Standard::Fmi3 => "FMI 3.0",
        },
        guid_name = match standard {
            Standard::Fmi2 => "GUID",
            Standard::Fmi3 => "instantiationToken",
        },
        guid = match standard {
            Standard::Fmi2 => shimmy_fmu::guid().to_string(),
            Standard::Fmi3 => shimmy_fmu::glue3::instantiation_token::<shimmy_fmu::gear::Gear>(),
        },
        fmi3 = match standard {
            Standard::Fmi2 => String::new(),
            Standard::Fmi3 => fmi3_html(),
        },
        figure = SIGN_FIGURE.0.trim_start_matches("documentation/"),
        budget_min = shimmy_fmu::gear::DOSTEP_MIN_EVALUATIONS,
        budget_rate = shimmy_fmu::gear::DOSTEP_EVALUATIONS_PER_SECOND,
        ceiling_name = shimmy_fmu::gear::WORK_CEILING_NAME,
        ceiling = shimmy_fmu::gear::DEFAULT_WORK_CEILING,
        outs = outputs
            .iter()
            .map(|o| format!("<code>{o}</code>"))
            .collect::<Vec<_>>()
            .join(", "),
        rows = rows,
        platforms = platforms_html(standard, platforms),
        tyres = tyres_html(),
    )
}

#[cfg(unix)]
pub mod loader {
    //! Loads a shared library with `dlopen` and drives it through its C symbols only.
    #![allow(non_snake_case)]

    use shimmy_fmu::types::*;
    use std::ffi::{c_void, CStr, CString};
    use std::path::Path;

    /// An open shared library.
    pub struct Library {
        handle: *mut c_void,
    }

    impl Library {
        pub fn open(path: &Path) -> Result<Self, String> {
            let c = CString::new(path.as_os_str().as_encoded_bytes())
                .map_err(|_| "path contains NUL".to_string())?;
            // SAFETY: valid C string; RTLD_NOW resolves everything at load.
            let handle = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
            if handle.is_null() {
                // SAFETY: dlerror returns NULL or a C string.
                let err = unsafe { libc::dlerror() };
                let msg = if err.is_null() {
                    "unknown error".into()
                } else {
                    unsafe { CStr::from_ptr(err) }
                        .to_string_lossy()
                        .into_owned()
                };
                return Err(format!("dlopen {}: {msg}", path.display()));
            }
            Ok(Library { handle })
        }

        pub fn symbol(&self, name: &str) -> Option<*mut c_void> {
            let c = CString::new(name).ok()?;
            // SAFETY: handle is open, name a valid C string.
            let p = unsafe { libc::dlsym(self.handle, c.as_ptr()) };
            (!p.is_null()).then_some(p)
        }
    }

    impl Drop for Library {
        fn drop(&mut self) {
            // SAFETY: handle came from dlopen.
            unsafe { libc::dlclose(self.handle) };
        }
    }

    /// A logger with the fixed arguments of `fmi2CallbackLogger`, printing to stderr.
    ///
    /// Rust cannot define C-variadic functions on stable; the FMU never passes variadic
    /// arguments, and on the supported ABIs the fixed arguments of a variadic call are
    /// passed exactly as for this non-variadic function.
    unsafe extern "C" fn print_logger(
        _env: fmi2ComponentEnvironment,
        name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
    ) {
        let s = |p: fmi2String| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        eprintln!(
            "[{}] {} {}: {}",
            s(name),
            status_name(status),
            s(category),
            s(message)
        );
    }

    /// `print_logger` as an `fmi2CallbackLogger`.
    pub fn stderr_logger() -> fmi2CallbackLogger {
        fixed_args_logger(print_logger)
    }

    /// What the smoke run found.
    pub struct SmokeReport {
        /// Every function of the standard, each resolved.
        pub symbols: usize,
        pub types_platform: String,
        pub version: String,
        pub steps: usize,
        pub final_time: f64,
        pub psi_amplitude: f64,
        pub serialized_bytes: usize,
    }

    type Instantiate = unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component;
    type Setup = unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status;
    type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
    type SetReal = unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
    ) -> fmi2Status;
    type GetReal = unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Real,
    ) -> fmi2Status;
    type DoStep =
        unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    type Free = unsafe extern "C" fn(fmi2Component);
    type Str = unsafe extern "C" fn() -> fmi2String;
    type GetState = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    type StateSize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;

    /// The value references the smoke runs use (the same in both standards).
    const SPEED_VR: u32 = 0;
    const PSI_VR: u32 = 2;

    /// Steps from 0 to `duration` in steps of `step` with `advance` (which takes the step
    /// from t and returns ψ after it): the steps taken, the end time, and ψ's amplitude,
    /// half its peak-to-peak over the second half.
    fn run_steps(
        duration: f64,
        step: f64,
        mut advance: impl FnMut(f64) -> Result<f64, String>,
    ) -> Result<(usize, f64, f64), String> {
        let n = (duration / step).round() as usize;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut t = 0.0;
        for k in 0..n {
            let psi = advance(t)?;
            t = (k + 1) as f64 * step;
            if t > duration / 2.0 {
                lo = lo.min(psi);
                hi = hi.max(psi);
            }
        }
        Ok((n, t, 0.5 * (hi - lo)))
    }

    /// Opens the library and resolves every function of `standard` (34 of FMI 2.0, 75 of
    /// FMI 3.0), then runs `duration` s at `speed` m/s with `step` s communication steps
    /// through that standard's API (`token`: the GUID or the instantiation token); the ψ
    /// amplitude is half the peak-to-peak over the last half.
    pub fn smoke_run(
        standard: super::Standard,
        lib_path: &Path,
        token: &str,
        speed: f64,
        duration: f64,
        step: f64,
    ) -> Result<SmokeReport, super::PackagingError> {
        let names = super::required_exports(standard);
        let run = || {
            let lib = Library::open(lib_path)?;
            let missing: Vec<&str> = names
                .iter()
                .copied()
                .filter(|name| lib.symbol(name).is_none())
                .collect();
            if !missing.is_empty() {
                return Err(format!("missing symbols: {}", missing.join(", ")));
            }
            match standard {
                super::Standard::Fmi2 => fmi2_run(&lib, token, speed, duration, step),
                super::Standard::Fmi3 => fmi3_run(&lib, token, speed, duration, step),
            }
        };
        run().map_err(super::PackagingError::SelfCheck)
    }

    /// A function of the open library `$lib` as the C type `$t`.
    macro_rules! sym {
        ($lib:expr, $name:literal, $t:ty) => {{
            let p = $lib.symbol($name).ok_or(concat!("missing ", $name))?;
            // SAFETY: the symbol is the FMI function of that name and type.
            unsafe { std::mem::transmute::<*mut c_void, $t>(p) }
        }};
    }

    fn fmi2_run(
        lib: &Library,
        guid: &str,
        speed: f64,
        duration: f64,
        step: f64,
    ) -> Result<SmokeReport, String> {
        let instantiate = sym!(lib, "fmi2Instantiate", Instantiate);
        let setup = sym!(lib, "fmi2SetupExperiment", Setup);
        let enter = sym!(lib, "fmi2EnterInitializationMode", Simple);
        let exit = sym!(lib, "fmi2ExitInitializationMode", Simple);
        let terminate = sym!(lib, "fmi2Terminate", Simple);
        let set_real = sym!(lib, "fmi2SetReal", SetReal);
        let get_real = sym!(lib, "fmi2GetReal", GetReal);
        let do_step = sym!(lib, "fmi2DoStep", DoStep);
        let free = sym!(lib, "fmi2FreeInstance", Free);
        let platform = sym!(lib, "fmi2GetTypesPlatform", Str);
        let version = sym!(lib, "fmi2GetVersion", Str);
        let get_state = sym!(lib, "fmi2GetFMUstate", GetState);
        let state_size = sym!(lib, "fmi2SerializedFMUstateSize", StateSize);
        let free_state = sym!(lib, "fmi2FreeFMUstate", GetState);

        let callbacks = fmi2CallbackFunctions {
            logger: Some(stderr_logger()),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let name = CString::new("smoke").map_err(|e| e.to_string())?;
        let guid = CString::new(guid).map_err(|e| e.to_string())?;
        // SAFETY: every call passes valid pointers of the documented lengths.
        unsafe {
            let s = |p: fmi2String| CStr::from_ptr(p).to_string_lossy().into_owned();
            let types_platform = s(platform());
            let version = s(version());
            let c = instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            if c.is_null() {
                return Err("fmi2Instantiate returned NULL".into());
            }
            let check = |st: fmi2Status, what: &str| {
                if st == fmi2OK {
                    Ok(())
                } else {
                    Err(format!("{what} returned {}", status_name(st)))
                }
            };
            let result = (|| {
                check(setup(c, 0, 0.0, 0.0, 1, duration), "fmi2SetupExperiment")?;
                check(enter(c), "fmi2EnterInitializationMode")?;
                check(
                    set_real(c, [SPEED_VR].as_ptr(), 1, [speed].as_ptr()),
                    "fmi2SetReal",
                )?;
                check(exit(c), "fmi2ExitInitializationMode")?;
                let (n, t, amplitude) = run_steps(duration, step, |t| {
                    check(do_step(c, t, step, 1), "fmi2DoStep")?;
                    let mut psi = [0.0];
                    check(
                        get_real(c, [PSI_VR].as_ptr(), 1, psi.as_mut_ptr()),
                        "fmi2GetReal",
                    )?;
                    Ok(psi[0])
                })?;
                let mut state: fmi2FMUstate = std::ptr::null_mut();
                check(get_state(c, &mut state), "fmi2GetFMUstate")?;
                let mut size = 0usize;
                check(
                    state_size(c, state, &mut size),
                    "fmi2SerializedFMUstateSize",
                )?;
                check(free_state(c, &mut state), "fmi2FreeFMUstate")?;
                check(terminate(c), "fmi2Terminate")?;
                Ok::<_, String>((n, t, amplitude, size))
            })();
            free(c);
            let (steps, final_time, psi_amplitude, serialized_bytes) = result?;
            Ok(SmokeReport {
                symbols: super::required_exports(super::Standard::Fmi2).len(),
                types_platform,
                version,
                steps,
                final_time,
                psi_amplitude,
                serialized_bytes,
            })
        }
    }

    unsafe extern "C" fn print_logger3(
        _env: fmi3::fmi3InstanceEnvironment,
        status: fmi3::fmi3Status,
        category: fmi3::fmi3String,
        message: fmi3::fmi3String,
    ) {
        let s = |p: fmi2String| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        // FMI 3.0's status codes are FMI 2.0's first five.
        let name = status_name(status).replace("fmi2", "fmi3");
        eprintln!("[smoke3] {name} {}: {}", s(category), s(message));
    }

    use fmi3::{fmi3FMUState, fmi3Instance, fmi3Status, fmi3String};
    use shimmy_fmu::fmi3::types as fmi3;
    type Instantiate3 = unsafe extern "C" fn(
        fmi3String,
        fmi3String,
        fmi3String,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        fmi3::fmi3InstanceEnvironment,
        Option<fmi3::fmi3LogMessageCallback>,
        fmi3::IntermediateUpdate,
    ) -> fmi3Instance;
    type EnterInitialization3 =
        unsafe extern "C" fn(fmi3Instance, bool, f64, f64, bool, f64) -> fmi3Status;
    type Simple3 = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
    type SetFloat64 =
        unsafe extern "C" fn(fmi3Instance, *const u32, usize, *const f64, usize) -> fmi3Status;
    type GetFloat64 =
        unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut f64, usize) -> fmi3Status;
    type DoStep3 = unsafe extern "C" fn(
        fmi3Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> fmi3Status;
    type Free3 = unsafe extern "C" fn(fmi3Instance);
    type GetState3 = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    type StateSize3 = unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;

    /// [`smoke_run`]'s run through fmi3InstantiateCoSimulation, fmi3SetFloat64,
    /// fmi3DoStep and fmi3GetFloat64.
    fn fmi3_run(
        lib: &Library,
        token: &str,
        speed: f64,
        duration: f64,
        step: f64,
    ) -> Result<SmokeReport, String> {
        let version = sym!(lib, "fmi3GetVersion", Str);
        let instantiate = sym!(lib, "fmi3InstantiateCoSimulation", Instantiate3);
        let enter = sym!(lib, "fmi3EnterInitializationMode", EnterInitialization3);
        let exit = sym!(lib, "fmi3ExitInitializationMode", Simple3);
        let set_float = sym!(lib, "fmi3SetFloat64", SetFloat64);
        let get_float = sym!(lib, "fmi3GetFloat64", GetFloat64);
        let do_step = sym!(lib, "fmi3DoStep", DoStep3);
        let get_state = sym!(lib, "fmi3GetFMUState", GetState3);
        let state_size = sym!(lib, "fmi3SerializedFMUStateSize", StateSize3);
        let free_state = sym!(lib, "fmi3FreeFMUState", GetState3);
        let terminate = sym!(lib, "fmi3Terminate", Simple3);
        let free = sym!(lib, "fmi3FreeInstance", Free3);
        let name = CString::new("smoke3").map_err(|e| e.to_string())?;
        let token = CString::new(token).map_err(|e| e.to_string())?;
        // SAFETY: every call passes valid pointers of the documented lengths.
        unsafe {
            let version = CStr::from_ptr(version()).to_string_lossy().into_owned();
            let c = instantiate(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(print_logger3),
                None,
            );
            if c.is_null() {
                return Err("fmi3InstantiateCoSimulation returned NULL".into());
            }
            let check = |st: fmi3Status, what: &str| {
                if st == fmi3::fmi3OK {
                    Ok(())
                } else {
                    Err(format!(
                        "{what} returned {}",
                        status_name(st).replace("fmi2", "fmi3")
                    ))
                }
            };
            let result = (|| {
                check(
                    enter(c, false, 0.0, 0.0, true, duration),
                    "fmi3EnterInitializationMode",
                )?;
                check(
                    set_float(c, [SPEED_VR].as_ptr(), 1, [speed].as_ptr(), 1),
                    "fmi3SetFloat64",
                )?;
                check(exit(c), "fmi3ExitInitializationMode")?;
                let (n, t, amplitude) = run_steps(duration, step, |t| {
                    let (mut event, mut terminate, mut early) = (false, false, false);
                    let mut reached = 0.0;
                    check(
                        do_step(
                            c,
                            t,
                            step,
                            true,
                            &mut event,
                            &mut terminate,
                            &mut early,
                            &mut reached,
                        ),
                        "fmi3DoStep",
                    )?;
                    let mut psi = [0.0];
                    check(
                        get_float(c, [PSI_VR].as_ptr(), 1, psi.as_mut_ptr(), 1),
                        "fmi3GetFloat64",
                    )?;
                    Ok(psi[0])
                })?;
                let mut state = std::ptr::null_mut();
                check(get_state(c, &mut state), "fmi3GetFMUState")?;
                let mut size = 0usize;
                check(
                    state_size(c, state, &mut size),
                    "fmi3SerializedFMUStateSize",
                )?;
                check(free_state(c, &mut state), "fmi3FreeFMUState")?;
                check(terminate(c), "fmi3Terminate")?;
                Ok::<_, String>((n, t, amplitude, size))
            })();
            free(c);
            let (steps, final_time, psi_amplitude, serialized_bytes) = result?;
            Ok(SmokeReport {
                symbols: super::required_exports(super::Standard::Fmi3).len(),
                types_platform: String::new(),
                version,
                steps,
                final_time,
                psi_amplitude,
                serialized_bytes,
            })
        }
    }
}
