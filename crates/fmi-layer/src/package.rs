//! A model's `.fmu` archive (feature `package`): its model description for the
//! standard, FMI 3.0's terminals when it declares any, its libraries under the standard's
//! platform folders, and any documentation files.

use crate::model::FmuModel;
use std::io::Write;
use std::path::Path;

/// Which standard's archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// The binary folder of `platform` ("linux64", "win64") in the archive of `standard`.
pub fn platform_folder(standard: Standard, platform: &str) -> Result<&'static str, String> {
    match (standard, platform) {
        (Standard::Fmi2, "linux64") => Ok("linux64"),
        (Standard::Fmi2, "win64") => Ok("win64"),
        (Standard::Fmi3, "linux64") => Ok("x86_64-linux"),
        (Standard::Fmi3, "win64") => Ok("x86_64-windows"),
        _ => Err(format!("unknown platform '{platform}' (linux64, win64)")),
    }
}

/// Writes the archive of `standard` for model `M` to `out`: `libraries` are (platform,
/// the shared library's bytes), `documentation` (file name, bytes) go to
/// `documentation/`. Written to `out.partial` first, so that a failure leaves no
/// half-written archive.
pub fn write_fmu<M: FmuModel>(
    out: &Path,
    standard: Standard,
    libraries: &[(&str, &[u8])],
    documentation: &[(&str, &[u8])],
) -> Result<(), String> {
    let identifier = M::info().identifier;
    let mut entries: Vec<(String, Vec<u8>)> = Vec::new();
    let xml = match standard {
        Standard::Fmi2 => crate::model_description::model_description_xml_of::<M>()?,
        Standard::Fmi3 => crate::fmi3::model_description::model_description_xml_of::<M>()?,
    };
    entries.push(("modelDescription.xml".into(), xml.into_bytes()));
    if standard == Standard::Fmi3 {
        if let Some(t) = crate::fmi3::terminals::terminals_and_icons_xml_of::<M>()? {
            entries.push((
                "terminalsAndIcons/terminalsAndIcons.xml".into(),
                t.into_bytes(),
            ));
        }
    }
    for (name, bytes) in documentation {
        entries.push((format!("documentation/{name}"), bytes.to_vec()));
    }
    for (platform, bytes) in libraries {
        let suffix = if platform.starts_with("win") {
            "dll"
        } else {
            "so"
        };
        let folder = platform_folder(standard, platform)?;
        entries.push((
            format!("binaries/{folder}/{identifier}.{suffix}"),
            bytes.to_vec(),
        ));
    }
    let partial = out.with_extension("fmu.partial");
    let fail = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", partial.display());
    let file = std::fs::File::create(&partial).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for (name, bytes) in &entries {
        zip.start_file(name.as_str(), options)
            .map_err(|e| fail(&e))?;
        zip.write_all(bytes).map_err(|e| fail(&e))?;
    }
    zip.finish().map_err(|e| fail(&e))?;
    std::fs::rename(&partial, out).map_err(|e| format!("cannot write {}: {e}", out.display()))
}
