//! What a file offered as `binaries/<platform>/NoseGearShimmy.*` is, read from its headers
//! with the `object` crate: its format, machine, kind and exports, and what it needs from
//! the system (the newest glibc symbol version of an ELF library, the DLLs a PE library
//! imports). `shimmy fmu` refuses a file that the platform's importers could not load,
//! and the FMU's documentation states each binary's requirements from the same reading.

use object::read::elf::{ElfFile64, Sym};
use object::{Architecture, BinaryFormat, Object, ObjectKind, SymbolIndex};
use std::fmt;
use std::path::{Path, PathBuf};

/// What the FMI 2.0 platform names mean: file format and machine.
struct PlatformSpec {
    name: &'static str,
    format: BinaryFormat,
    machines: &'static [Architecture],
    bits64: bool,
    describe: &'static str,
}

const SPECS: &[PlatformSpec] = &[
    PlatformSpec {
        name: "linux64",
        format: BinaryFormat::Elf,
        machines: &[Architecture::X86_64],
        bits64: true,
        describe: "a 64-bit ELF shared object for x86-64",
    },
    PlatformSpec {
        name: "linux32",
        format: BinaryFormat::Elf,
        machines: &[Architecture::I386],
        bits64: false,
        describe: "a 32-bit ELF shared object for x86",
    },
    PlatformSpec {
        name: "win64",
        format: BinaryFormat::Pe,
        machines: &[Architecture::X86_64],
        bits64: true,
        describe: "a PE32+ DLL for x86-64",
    },
    PlatformSpec {
        name: "win32",
        format: BinaryFormat::Pe,
        machines: &[Architecture::I386],
        bits64: false,
        describe: "a PE32 DLL for x86",
    },
    PlatformSpec {
        name: "darwin64",
        format: BinaryFormat::MachO,
        machines: &[Architecture::X86_64, Architecture::Aarch64],
        bits64: true,
        describe: "a 64-bit Mach-O dylib for x86-64 or arm64",
    },
];

/// A glibc symbol version such as 2.17, compared numerically.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct GlibcVersion(pub Vec<u32>);

impl fmt::Display for GlibcVersion {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(u32::to_string).collect();
        f.write_str(&parts.join("."))
    }
}

impl GlibcVersion {
    /// `GLIBC_2.17` → 2.17; other version names (`GLIBC_PRIVATE`, `GCC_3.0`) → None.
    pub fn from_symbol_version(name: &str) -> Option<Self> {
        let digits = name.strip_prefix("GLIBC_")?;
        let parts: Option<Vec<u32>> = digits.split('.').map(|p| p.parse().ok()).collect();
        parts.filter(|p| !p.is_empty()).map(GlibcVersion)
    }
}

/// A library accepted for a platform, and what it needs from the system.
#[derive(Debug, Clone)]
pub struct LibraryInfo {
    pub platform: &'static str,
    pub machine: &'static str,
    /// ELF: the newest glibc symbol version any imported symbol asks for.
    pub newest_glibc: Option<GlibcVersion>,
    /// ELF: the `DT_NEEDED` libraries would also do, but the symbol versions are what
    /// decides where it loads. PE: the imported DLLs, as named in the import table.
    pub imported_dlls: Vec<String>,
}

/// Why a file cannot be packaged for a platform. Displayed as one line naming the file.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryError {
    pub path: PathBuf,
    pub problem: String,
}

impl fmt::Display for LibraryError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.problem)
    }
}

impl std::error::Error for LibraryError {}

fn machine_name(a: Architecture) -> &'static str {
    match a {
        Architecture::X86_64 => "x86-64",
        Architecture::I386 => "x86",
        Architecture::Aarch64 => "arm64",
        Architecture::Arm => "arm",
        _ => "another machine",
    }
}

fn format_name(f: BinaryFormat) -> &'static str {
    match f {
        BinaryFormat::Elf => "ELF",
        BinaryFormat::Pe => "PE",
        BinaryFormat::MachO => "Mach-O",
        BinaryFormat::Coff => "COFF object",
        BinaryFormat::Wasm => "WebAssembly",
        BinaryFormat::Xcoff => "XCOFF",
        _ => "unknown-format",
    }
}

fn kind_name(f: BinaryFormat, k: ObjectKind) -> &'static str {
    match (f, k) {
        (BinaryFormat::Pe, ObjectKind::Dynamic) => "DLL",
        (BinaryFormat::MachO, ObjectKind::Dynamic) => "dylib",
        (_, ObjectKind::Dynamic) => "shared object",
        (_, ObjectKind::Relocatable) => "relocatable object file",
        (_, ObjectKind::Executable) => "executable",
        (_, ObjectKind::Core) => "core dump",
        _ => "file of unknown kind",
    }
}

/// "a" or "an" before a format name.
fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('E' | 'X' | 'a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

/// Checks `bytes` (read from `path`) as the FMU's library for `platform`: the platform's
/// file format and machine, a shared library, and every one of `required_exports`.
pub fn inspect(
    path: &Path,
    bytes: &[u8],
    platform: &str,
    required_exports: &[&str],
) -> Result<LibraryInfo, LibraryError> {
    let refuse = |problem: String| LibraryError {
        path: path.to_path_buf(),
        problem,
    };
    let spec = SPECS
        .iter()
        .find(|s| s.name == platform)
        .ok_or_else(|| refuse(format!("unknown platform '{platform}'")))?;
    let expected = spec.describe;
    let file = object::File::parse(bytes).map_err(|_| {
        refuse(format!(
            "not a shared library for {platform} (unrecognised file format; expected {expected})"
        ))
    })?;
    let (format, machine, kind) = (file.format(), file.architecture(), file.kind());
    let found = format!(
        "{} {} {} for {}",
        article(format_name(format)),
        format_name(format),
        kind_name(format, kind),
        machine_name(machine)
    );
    if format != spec.format || !spec.machines.contains(&machine) || file.is_64() != spec.bits64 {
        return Err(refuse(format!(
            "not a {platform} library: it is {found}, expected {expected}"
        )));
    }
    if kind != ObjectKind::Dynamic {
        return Err(refuse(format!(
            "not a shared library: it is {found}, expected {expected}"
        )));
    }
    let exports = file
        .exports()
        .map_err(|e| refuse(format!("cannot read its export table: {e}")))?;
    let exported: Vec<&[u8]> = exports.iter().map(|e| e.name()).collect();
    // Mach-O prefixes C symbols with an underscore.
    let has = |name: &str| {
        exported.iter().any(|e| {
            *e == name.as_bytes()
                || (format == BinaryFormat::MachO && e.strip_prefix(b"_") == Some(name.as_bytes()))
        })
    };
    let missing: Vec<&str> = required_exports
        .iter()
        .copied()
        .filter(|n| !has(n))
        .collect();
    if !missing.is_empty() {
        let shown: Vec<&str> = missing.iter().take(4).copied().collect();
        let more = if missing.len() > shown.len() {
            ", …"
        } else {
            ""
        };
        return Err(refuse(format!(
            "exports {} of the {} FMI functions (missing {}{more})",
            required_exports.len() - missing.len(),
            required_exports.len(),
            shown.join(", ")
        )));
    }
    let newest_glibc = if format == BinaryFormat::Elf {
        newest_glibc(bytes)
    } else {
        None
    };
    let mut imported_dlls = Vec::new();
    if format == BinaryFormat::Pe {
        for import in file
            .imports()
            .map_err(|e| refuse(format!("cannot read its import table: {e}")))?
        {
            let dll = String::from_utf8_lossy(import.library()).into_owned();
            if !imported_dlls
                .iter()
                .any(|d: &String| d.eq_ignore_ascii_case(&dll))
            {
                imported_dlls.push(dll);
            }
        }
        imported_dlls.sort_by_key(|d| d.to_ascii_lowercase());
    }
    Ok(LibraryInfo {
        platform: spec.name,
        machine: machine_name(machine),
        newest_glibc,
        imported_dlls,
    })
}

/// The newest `GLIBC_x.y` version among the ELF library's undefined dynamic symbols:
/// the oldest glibc the library loads with.
fn newest_glibc(bytes: &[u8]) -> Option<GlibcVersion> {
    let file = ElfFile64::<object::Endianness>::parse(bytes).ok()?;
    let endian = file.endian();
    let versions = file
        .elf_section_table()
        .versions(endian, bytes)
        .ok()
        .flatten()?;
    let mut newest: Option<GlibcVersion> = None;
    for (index, symbol) in file.elf_dynamic_symbol_table().symbols().iter().enumerate() {
        if !symbol.is_undefined(endian) {
            continue;
        }
        let version_index = versions.version_index(endian, SymbolIndex(index));
        let Ok(Some(version)) = versions.version(version_index) else {
            continue;
        };
        let name = String::from_utf8_lossy(version.name());
        if let Some(v) = GlibcVersion::from_symbol_version(&name) {
            if newest.as_ref().is_none_or(|n| v > *n) {
                newest = Some(v);
            }
        }
    }
    newest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_versions_compare_numerically() {
        let v = |s: &str| GlibcVersion::from_symbol_version(s).unwrap();
        assert!(v("GLIBC_2.17") > v("GLIBC_2.2.5"));
        assert!(v("GLIBC_2.34") > v("GLIBC_2.17"));
        assert_eq!(v("GLIBC_2.14").to_string(), "2.14");
        assert_eq!(GlibcVersion::from_symbol_version("GLIBC_PRIVATE"), None);
        assert_eq!(GlibcVersion::from_symbol_version("GCC_3.0"), None);
    }

    #[test]
    fn a_text_file_is_refused_in_one_line_naming_it() {
        let e = inspect(Path::new("notes.txt"), b"hello", "win64", &["fmi2DoStep"]).unwrap_err();
        let line = e.to_string();
        assert!(
            line.starts_with("notes.txt: not a shared library for win64"),
            "{line}"
        );
        assert!(!line.contains('\n'));
    }
}
