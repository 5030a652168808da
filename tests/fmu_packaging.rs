//! Packaging: entry layout, extra platforms, refusal of bad platforms and names.

use nose_gear_shimmy::fmi::api::EXPORTED;
use nose_gear_shimmy::packaging::library::GlibcVersion;
use nose_gear_shimmy::packaging::{
    binary_entry, check_entry_name, entry_names, read_entry, write_fmu, PackagingError,
};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A shared library (or, with `shared = false`, an executable) built now by a C compiler,
/// exporting one empty function for each name: real headers and export tables, made
/// independently of the project's own build.
fn stub_library(dir: &Path, cc: &str, file: &str, exports: &[&str], shared: bool) -> PathBuf {
    let src = dir.join(format!("{file}.c"));
    let mut text = String::new();
    for name in exports {
        text.push_str(&format!(
            "__attribute__((visibility(\"default\"))) void {name}(void) {{}}\n"
        ));
    }
    if !shared {
        text.push_str("int main(void) { return 0; }\n");
    }
    std::fs::write(&src, text).unwrap();
    let out = dir.join(file);
    let mut cmd = Command::new(cc);
    if shared {
        cmd.args(["-shared", "-fPIC"]);
    }
    let status = cmd.arg(&src).arg("-o").arg(&out).status().unwrap();
    assert!(status.success(), "{cc} failed on {}", src.display());
    out
}

fn have(cmd: &str) -> bool {
    Command::new(cmd).arg("--version").output().is_ok()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ngs-pack-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn multi_platform_fmu_has_the_standard_layout() {
    let dir = scratch("layout");
    let so = stub_library(&dir, "cc", "a.so", &EXPORTED, true);
    let mut binaries = vec![("linux64".to_string(), so.clone())];
    let mingw = "x86_64-w64-mingw32-gcc";
    let dll = if have(mingw) {
        let dll = stub_library(&dir, mingw, "b.dll", &EXPORTED, true);
        binaries.push(("win64".to_string(), dll.clone()));
        Some(dll)
    } else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have {mingw} (bash fmu/build.sh installs it)"
        );
        eprintln!("{mingw} not found: the win64 half of this test is skipped");
        None
    };
    let out = dir.join("out/NoseGearShimmy.fmu");
    let infos = write_fmu(&out, &binaries).unwrap();
    assert_eq!(infos.len(), binaries.len());
    let mut names = entry_names(&out).unwrap();
    names.sort();
    let mut expected = vec![
        "binaries/linux64/NoseGearShimmy.so",
        "documentation/gear_from_above.svg",
        "documentation/index.html",
        "modelDescription.xml",
    ];
    if let Some(dll) = &dll {
        expected.insert(1, "binaries/win64/NoseGearShimmy.dll");
        assert_eq!(
            read_entry(&out, "binaries/win64/NoseGearShimmy.dll").unwrap(),
            std::fs::read(dll).unwrap()
        );
        let html =
            String::from_utf8(read_entry(&out, "documentation/index.html").unwrap()).unwrap();
        assert!(
            html.contains("Windows 7 or later"),
            "the platforms table names Windows"
        );
    }
    assert_eq!(names, expected);
    let xml = String::from_utf8(read_entry(&out, "modelDescription.xml").unwrap()).unwrap();
    assert!(xml.contains(nose_gear_shimmy::fmi::guid()));
    assert!(write_fmu(
        &out,
        &[
            ("linux64".into(), so.clone()),
            ("linux64".into(), so.clone())
        ]
    )
    .is_err());
    assert!(matches!(
        write_fmu(&out, &[("amiga".into(), so.clone())]),
        Err(PackagingError::Request(_))
    ));
    assert!(matches!(
        write_fmu(&out, &[("linux64".into(), dir.join("missing.so"))]),
        Err(PackagingError::Io { action: "read", .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each refusal is one line that names the file and what is wrong with it, and writes
/// nothing, not even a partial archive.
fn assert_refused(binaries: &[(String, PathBuf)], expected: &str) {
    let dir = scratch("refused-out");
    let out = dir.join("NoseGearShimmy.fmu");
    let err = write_fmu(&out, binaries).unwrap_err();
    assert!(
        matches!(err, PackagingError::Library(_)),
        "a library refusal: {err:?}"
    );
    let err = err.to_string();
    let named = binaries
        .iter()
        .any(|(_, p)| err.contains(&p.display().to_string()));
    assert!(named, "the message names the file: {err}");
    assert!(err.contains(expected), "'{expected}' not in: {err}");
    assert!(!err.contains('\n'), "one line: {err}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn files_that_are_not_the_platforms_shared_library_are_refused() {
    let dir = scratch("refused");
    let text = dir.join("notes.txt");
    std::fs::write(&text, "not a library").unwrap();
    let good = stub_library(&dir, "cc", "good.so", &EXPORTED, true);
    let partial = stub_library(&dir, "cc", "partial.so", &EXPORTED[..30], true);
    let executable = stub_library(&dir, "cc", "program", &EXPORTED, false);
    let p = |platform: &str, path: &Path| (platform.to_string(), path.to_path_buf());
    assert_refused(&[p("linux64", &text)], "unrecognised file format");
    assert_refused(
        &[p("win64", &good)],
        "not a win64 library: it is an ELF shared object",
    );
    assert_refused(&[p("darwin64", &good)], "not a darwin64 library");
    assert_refused(&[p("linux32", &good)], "not a linux32 library");
    assert_refused(
        &[p("linux64", &partial)],
        "exports 30 of the 34 FMI functions (missing fmi2GetRealStatus",
    );
    // A good binary does not carry a bad one through.
    assert_refused(
        &[p("linux64", &good), p("win64", &text)],
        "not a shared library for win64",
    );
    let exe = write_fmu(&scratch("exe").join("x.fmu"), &[p("linux64", &executable)])
        .unwrap_err()
        .to_string();
    assert!(exe.contains("program"), "{exe}");
    let mingw = "x86_64-w64-mingw32-gcc";
    if have(mingw) {
        let dll = stub_library(&dir, mingw, "good.dll", &EXPORTED, true);
        let exe = stub_library(&dir, mingw, "program.exe", &EXPORTED, false);
        assert_refused(
            &[p("linux64", &dll)],
            "not a linux64 library: it is a PE DLL for x86-64",
        );
        assert_refused(&[p("win32", &dll)], "not a win32 library");
        assert_refused(
            &[p("win64", &exe)],
            "not a shared library: it is a PE executable for x86-64",
        );
        let info = nose_gear_shimmy::packaging::library::inspect(
            &dll,
            &std::fs::read(&dll).unwrap(),
            "win64",
            &EXPORTED,
        )
        .unwrap();
        assert!(info
            .imported_dlls
            .iter()
            .any(|d| d.eq_ignore_ascii_case("KERNEL32.dll")));
    } else {
        assert!(std::env::var_os("CI").is_none(), "CI must have {mingw}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_newest_glibc_symbol_version_is_read_from_the_library() {
    // The C library of this machine: a stub that calls a function versioned at a known
    // glibc release must report at least that release.
    let dir = scratch("glibc");
    let src = dir.join("uses_glibc.c");
    let mut text = String::from("#include <stdlib.h>\n#include <string.h>\n");
    for name in EXPORTED {
        text.push_str(&format!("void {name}(void) {{}}\n"));
    }
    // memcpy is versioned GLIBC_2.14 on x86-64 (the 2.2.5 one is the old memmove alias).
    text.push_str("void copy(char *d, const char *s, size_t n) { memcpy(d, s, n); }\n");
    std::fs::write(&src, text).unwrap();
    let so = dir.join("uses_glibc.so");
    let ok = Command::new("cc")
        .args(["-shared", "-fPIC", "-fno-builtin"])
        .arg(&src)
        .arg("-o")
        .arg(&so)
        .status()
        .unwrap();
    assert!(ok.success());
    let info = nose_gear_shimmy::packaging::library::inspect(
        &so,
        &std::fs::read(&so).unwrap(),
        "linux64",
        &EXPORTED,
    )
    .unwrap();
    let v = info.newest_glibc.expect("a versioned glibc symbol");
    assert!(
        v >= GlibcVersion(vec![2, 14]),
        "memcpy@GLIBC_2.14 seen as {v}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn entry_names_are_checked() {
    assert_eq!(
        binary_entry("darwin64").unwrap(),
        "binaries/darwin64/NoseGearShimmy.dylib"
    );
    assert!(binary_entry("linux65").is_err());
    for bad in ["/abs", ".hidden", "a\\b", ""] {
        assert!(check_entry_name(bad).is_err(), "{bad}");
    }
    assert!(check_entry_name("documentation/index.html").is_ok());
}

#[test]
fn the_documentation_states_the_dostep_work_budget_the_fmu_applies() {
    use nose_gear_shimmy::fmi::gear::{
        dostep_evaluation_budget, DEFAULT_WORK_CEILING, DOSTEP_EVALUATIONS_PER_SECOND,
        DOSTEP_MIN_EVALUATIONS, WORK_CEILING_NAME,
    };
    let html = nose_gear_shimmy::packaging::documentation_html(&[]);
    let formula =
        format!("max({DOSTEP_MIN_EVALUATIONS}, {DOSTEP_EVALUATIONS_PER_SECOND:e} &times;");
    assert!(
        html.contains(&formula),
        "no '{formula}' in the documentation"
    );
    assert!(html.contains("fmi2LastSuccessfulTime"));
    let ceiling = format!("<code>{WORK_CEILING_NAME}</code> (default {DEFAULT_WORK_CEILING:e}");
    assert!(
        html.contains(&ceiling),
        "no '{ceiling}' in the documentation"
    );
    // The formula the page states is the one DoStep uses, up to the ceiling.
    for step in [1e-5, 1e-3, 0.02, 0.1, 1.0, 1000.0, 1e5, 1e300] {
        let stated = (DOSTEP_EVALUATIONS_PER_SECOND * step)
            .max(DOSTEP_MIN_EVALUATIONS as f64)
            .min(DEFAULT_WORK_CEILING);
        assert_eq!(
            dostep_evaluation_budget(step, DEFAULT_WORK_CEILING),
            stated as u64,
            "{step}"
        );
    }
}
