//! `shimmy fmu`: package fmu/NoseGearShimmy.fmu (FMI 2.0) and
//! fmu/NoseGearShimmy-fmi3.fmu (FMI 3.0, the same binaries) and show them working.

use super::{CliError, CliResult};
use clap::Args;
use nose_gear_shimmy::fmi::api::{EXPORTED, EXPORTED3};
use nose_gear_shimmy::fmi::MODEL_IDENTIFIER;
use nose_gear_shimmy::packaging;
use nose_gear_shimmy::packaging::library::GlibcVersion;
use std::path::{Path, PathBuf};

/// The workspace package that builds the FMU's library, and that library's file stem.
const FMU_PACKAGE: &str = "shimmy-fmu";
const FMU_LIBRARY: &str = "shimmy_fmu";

#[derive(Args)]
pub struct FmuArgs {
    /// Where to write the FMI 2.0 FMU.
    #[arg(long, default_value = "fmu/NoseGearShimmy.fmu")]
    out: PathBuf,
    /// Where to write the FMI 3.0 FMU (default: next to --out, named
    /// STEM-fmi3.fmu for --out STEM.fmu).
    #[arg(long)]
    out3: Option<PathBuf>,
    /// An already-built library for a platform, e.g. --binary win64=NoseGearShimmy.dll
    /// (repeatable; linux64 defaults to the library built with this executable).
    #[arg(long = "binary", value_name = "PLATFORM=PATH")]
    binary: Vec<String>,
    /// Skip loading the packaged library and running it after packaging.
    #[arg(long)]
    no_check: bool,
    /// Do not run `cargo build --lib` first; package the library found next to this
    /// executable as it is.
    #[arg(long)]
    no_build: bool,
}

/// `cargo run` builds only what the executable needs (the FMU crate's rlib), not its
/// cdylib, so the library next to the executable may be missing or stale. When this
/// executable lives in a cargo target directory of this source tree, build the FMU crate
/// with the same profile and target directory first.
fn build_library(exe_dir: &Path) -> Result<(), CliError> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let profile = exe_dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let target_dir = exe_dir.parent();
    let (Some(target_dir), true) = (target_dir, manifest.is_file()) else {
        return Ok(()); // an installed binary: use the library next to it
    };
    let profile_flag = match profile {
        "release" => vec!["--release".to_string()],
        "debug" => vec![],
        other => vec!["--profile".to_string(), other.to_string()],
    };
    let cargo = std::env::var("CARGO")
        .ok()
        .or_else(|| option_env!("CARGO").map(String::from))
        .unwrap_or_else(|| "cargo".into());
    eprintln!(
        "building the FMU library: {cargo} build -p {FMU_PACKAGE} --lib {}",
        profile_flag.join(" ")
    );
    let status = std::process::Command::new(&cargo)
        .arg("build")
        .args(["-p", FMU_PACKAGE, "--lib"])
        .args(&profile_flag)
        .arg("--manifest-path")
        .arg(&manifest)
        .env("CARGO_TARGET_DIR", target_dir)
        .status()
        .map_err(|e| CliError::Failed(format!("cannot run {cargo}: {e}")))?;
    if status.success() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "{cargo} build -p {FMU_PACKAGE} --lib failed ({status})"
        )))
    }
}

/// The cdylib cargo builds next to this executable (`target/<profile>/`).
fn own_library(no_build: bool) -> Result<PathBuf, CliError> {
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Failed(format!("cannot locate the shimmy executable: {e}")))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    if !no_build {
        build_library(dir)?;
    }
    let name = format!(
        "{}{FMU_LIBRARY}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let path = dir.join(&name);
    if path.is_file() {
        Ok(path)
    } else {
        Err(CliError::Failed(format!(
            "{} not found next to {}: build it with `cargo build --release -p {FMU_PACKAGE}`, \
             or give --binary PLATFORM=PATH",
            name,
            exe.display()
        )))
    }
}

fn host_platform() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Some("linux64"),
        ("windows", "x86_64") => Some("win64"),
        ("macos", _) => Some("darwin64"),
        _ => None,
    }
}

/// The FMI 3.0 FMU's path: `--out3`, or `<stem>-fmi3.fmu` next to `--out`.
fn fmi3_path(args: &FmuArgs) -> PathBuf {
    args.out3.clone().unwrap_or_else(|| {
        let stem = args
            .out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| MODEL_IDENTIFIER.to_string());
        args.out.with_file_name(format!("{stem}-fmi3.fmu"))
    })
}

/// Prints the entries of a written archive, with what each binary needs.
fn list(
    path: &Path,
    standard: packaging::Standard,
    libraries: &[packaging::library::LibraryInfo],
) -> CliResult {
    println!("wrote {}", path.display());
    for name in packaging::entry_names(path).map_err(|e| CliError::Failed(e.to_string()))? {
        let library = libraries
            .iter()
            .find(|l| packaging::binary_entry_for(standard, l.platform).is_ok_and(|e| e == name));
        match library {
            Some(l) => println!("  {name}: {}", packaging::requirement(l)),
            None => println!("  {name}"),
        }
    }
    Ok(())
}

pub fn run(args: &FmuArgs) -> CliResult {
    let mut binaries: Vec<(String, PathBuf)> = Vec::new();
    for b in &args.binary {
        let (platform, path) = b.split_once('=').ok_or_else(|| {
            CliError::Usage(format!(
                "--binary '{b}' must be PLATFORM=PATH, e.g. win64=NoseGearShimmy.dll"
            ))
        })?;
        packaging::binary_entry(platform).map_err(|e| CliError::Usage(e.to_string()))?;
        // Refused before anything is built or written.
        let bytes = std::fs::read(path)
            .map_err(|e| CliError::Failed(format!("cannot read {path}: {e}")))?;
        let both: Vec<&str> = EXPORTED.iter().chain(EXPORTED3.iter()).copied().collect();
        packaging::library::inspect(Path::new(path), &bytes, platform, &both)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        binaries.push((platform.to_string(), PathBuf::from(path)));
    }
    let host = host_platform();
    if let Some(h) = host {
        if !binaries.iter().any(|(p, _)| p == h) {
            binaries.push((h.to_string(), own_library(args.no_build)?));
        }
    }
    let libraries =
        packaging::write_fmu(&args.out, &binaries).map_err(|e| CliError::Failed(e.to_string()))?;
    list(&args.out, packaging::Standard::Fmi2, &libraries)?;
    let out3 = fmi3_path(args);
    let libraries3 =
        packaging::write_fmu3(&out3, &binaries).map_err(|e| CliError::Failed(e.to_string()))?;
    list(&out3, packaging::Standard::Fmi3, &libraries3)?;
    let portable = GlibcVersion(vec![2, 17]);
    for l in &libraries {
        if let Some(v) = l.newest_glibc.as_ref().filter(|v| **v > portable) {
            eprintln!(
                "note: binaries/{}/{MODEL_IDENTIFIER}.so needs glibc {v}, so it does not load on \
                 older Linux (RHEL 8 has 2.28, Ubuntu 20.04 2.31); `bash fmu/build.sh` builds \
                 the FMU with a linux64 binary for glibc {portable} and a win64 one",
                l.platform
            );
        }
    }
    if args.no_check || host != Some("linux64") {
        return Ok(());
    }
    show_working(&args.out, packaging::Standard::Fmi2)?;
    show_working(&out3, packaging::Standard::Fmi3)
}

/// Loads the archive's Linux library as an importer would (extracted, dlopen), resolves
/// every function of its standard and runs it for a second.
#[cfg(unix)]
fn show_working(fmu: &Path, standard: packaging::Standard) -> CliResult {
    use packaging::Standard;
    let fail =
        |m: &dyn std::fmt::Display| CliError::Failed(format!("packaged FMU check failed: {m}"));
    let (token_attribute, platform) = match standard {
        Standard::Fmi2 => ("guid", "linux64"),
        Standard::Fmi3 => ("instantiationToken", "x86_64-linux"),
    };
    let xml = packaging::read_entry(fmu, "modelDescription.xml").map_err(|e| fail(&e))?;
    let xml = String::from_utf8_lossy(&xml);
    let token = xml
        .split(&format!(" {token_attribute}=\""))
        .nth(1)
        .and_then(|s| s.split('"').next())
        .ok_or_else(|| fail(&format!("no {token_attribute} in modelDescription.xml")))?
        .to_string();
    let entry = format!("binaries/{platform}/{MODEL_IDENTIFIER}.so");
    let lib = packaging::read_entry(fmu, &entry).map_err(|e| fail(&e))?;
    let dir = std::env::temp_dir().join(format!("shimmy-fmu-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| fail(&e))?;
    let so = dir.join(format!("{MODEL_IDENTIFIER}.so"));
    std::fs::write(&so, lib).map_err(|e| fail(&e))?;
    let started = std::time::Instant::now();
    let report = packaging::loader::smoke_run(standard, &so, &token, 30.0, 1.0, 1e-3);
    let _ = std::fs::remove_dir_all(&dir);
    let r = report.map_err(|e| fail(&e))?;
    let platform_text = if r.types_platform.is_empty() {
        String::new()
    } else {
        format!(", platform \"{}\"", r.types_platform)
    };
    println!(
        "checked {} {entry} (extracted, dlopen): {}/{} FMI {} symbols{platform_text}, version \"{}\"",
        fmu.file_name().map_or_else(|| fmu.display().to_string(), |n| n.to_string_lossy().into_owned()),
        r.symbols,
        r.symbols,
        r.version,
        r.version
    );
    println!(
        "  V = 30 m/s, {} steps of 1 ms to t = {} s in {:.0} ms: psi amplitude over the last 0.5 s = {:.4} deg; FMU state {} bytes",
        r.steps,
        r.final_time,
        started.elapsed().as_secs_f64() * 1e3,
        r.psi_amplitude.to_degrees(),
        r.serialized_bytes
    );
    Ok(())
}

#[cfg(not(unix))]
fn show_working(_fmu: &Path, _standard: packaging::Standard) -> CliResult {
    Ok(())
}
