//! Packages the aircraft as `TaxiingAircraft.fmu` (FMI 2.0) and/or
//! `TaxiingAircraft-fmi3.fmu` (FMI 3.0) with libraries already built for each platform,
//! as `shimmy fmu --binary PLATFORM=PATH` does for the gear (`fmu/build.sh` runs both).
//!
//! ```text
//! cargo run --release -p shimmy-aircraft-fmu --example package -- \
//!     --out fmu/TaxiingAircraft.fmu [--standard 2.0|3.0] \
//!     --binary linux64=libshimmy_aircraft_fmu.so --binary win64=shimmy_aircraft_fmu.dll
//! ```
//!
//! Without `--standard` it writes both archives: the FMI 2.0 one to `--out` and the FMI
//! 3.0 one beside it as `STEM-fmi3.fmu`, with the same libraries (each exports both
//! standards' functions). With `--standard`, only that standard's archive, to `--out`.
//!
//! It checks what is asked (known platforms, none twice, readable non-empty files) but not
//! what the files are: the reading of a binary's headers (format, machine, FMI exports,
//! glibc versions, imported DLLs) is the root crate's (`src/packaging/library.rs`, behind
//! `shimmy fmu`), which the FMI layer cannot reach. `tests/python/test_aircraft_platforms.py`
//! checks the packaged binaries with binutils and runs them.

use fmi_layer::ode::Ode;
use fmi_layer::package::{platform_folder, write_fmu, Standard};
use shimmy_aircraft_fmu::{Aircraft, MODEL_IDENTIFIER};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const USAGE: &str = "usage: package --out PATH [--standard 2.0|3.0] --binary PLATFORM=PATH [--binary PLATFORM=PATH ...]";

/// The figure of the signs, in each archive's documentation (as the gear's archives).
const FIGURE: (&str, &[u8]) = (
    "gear_from_above.svg",
    include_bytes!("../../../docs/figures/gear_from_above.svg"),
);

struct Request {
    out: PathBuf,
    standards: Vec<Standard>,
    binaries: Vec<(String, PathBuf)>,
}

fn parse(args: &[String]) -> Result<Request, String> {
    let mut out = None;
    let mut standard = None;
    let mut binaries: Vec<(String, PathBuf)> = Vec::new();
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        let mut value = || {
            rest.next()
                .cloned()
                .ok_or_else(|| format!("{arg} needs a value"))
        };
        match arg.as_str() {
            "--out" => out = Some(PathBuf::from(value()?)),
            "--standard" => {
                standard = Some(match value()?.as_str() {
                    "2.0" | "fmi2" => Standard::Fmi2,
                    "3.0" | "fmi3" => Standard::Fmi3,
                    other => return Err(format!("unknown standard '{other}' (2.0, 3.0)")),
                })
            }
            "--binary" => {
                let v = value()?;
                let (platform, path) = v
                    .split_once('=')
                    .filter(|(p, f)| !p.is_empty() && !f.is_empty())
                    .ok_or_else(|| format!("--binary {v}: expected PLATFORM=PATH"))?;
                // The platform names of FMI 2.0; FMI 3.0's folders follow from them.
                platform_folder(Standard::Fmi2, platform)?;
                if binaries.iter().any(|(p, _)| p == platform) {
                    return Err(format!("platform '{platform}' given twice"));
                }
                binaries.push((platform.to_string(), PathBuf::from(path)));
            }
            other => return Err(format!("unknown argument '{other}'")),
        }
    }
    let out = out.ok_or("--out is required")?;
    if binaries.is_empty() {
        return Err("no binary to package (--binary PLATFORM=PATH)".into());
    }
    let standards = match standard {
        Some(s) => vec![s],
        None => vec![Standard::Fmi2, Standard::Fmi3],
    };
    Ok(Request {
        out,
        standards,
        binaries,
    })
}

/// Where the archive of `standard` goes: `--out` itself, except the FMI 3.0 archive when
/// both are written, which is `STEM-fmi3.fmu` beside it.
fn archive_path(request: &Request, standard: Standard) -> PathBuf {
    if request.standards.len() == 1 || standard == Standard::Fmi2 {
        return request.out.clone();
    }
    let stem = request
        .out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| MODEL_IDENTIFIER.into());
    request.out.with_file_name(format!("{stem}-fmi3.fmu"))
}

fn run(request: &Request) -> Result<Vec<PathBuf>, String> {
    let mut libraries: Vec<(&str, Vec<u8>)> = Vec::new();
    for (platform, path) in &request.binaries {
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if bytes.is_empty() {
            return Err(format!("{}: empty file", path.display()));
        }
        libraries.push((platform, bytes));
    }
    let libraries: Vec<(&str, &[u8])> = libraries.iter().map(|(p, b)| (*p, &b[..])).collect();
    if let Some(dir) = request.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut written = Vec::new();
    for &standard in &request.standards {
        let path = archive_path(request, standard);
        write_fmu::<Ode<Aircraft>>(&path, standard, &libraries, &[FIGURE])?;
        written.push(path);
    }
    Ok(written)
}

fn describe(path: &Path, binaries: &[(String, PathBuf)]) -> String {
    let platforms: Vec<&str> = binaries.iter().map(|(p, _)| p.as_str()).collect();
    format!("wrote {} ({})", path.display(), platforms.join(", "))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let request = match parse(&args) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("package: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&request) {
        Ok(written) => {
            for path in written {
                println!("{}", describe(&path, &request.binaries));
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("package: {e}");
            ExitCode::FAILURE
        }
    }
}
