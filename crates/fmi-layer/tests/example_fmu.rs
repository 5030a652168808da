//! The README's example becomes an FMU on its own: `cargo test -p fmi-layer` builds
//! `examples/oscillator.rs` as a shared library; this test packages it with its model
//! descriptions as `Oscillator.fmu` (FMI 2.0) and `Oscillator-fmi3.fmu` (FMI 3.0) under
//! `<target>/fmi-layer-example/`, loads the packaged library, finds every function of
//! both standards and runs it against the oscillator's exact solution. The Python
//! suite (`tests/python/test_layer_example.py`) runs the same archives in FMPy.

#[path = "../examples/oscillator.rs"]
#[allow(dead_code, non_snake_case)]
mod oscillator;

use fmi_layer::ode::Ode;
use fmi_layer::package::{write_fmu, Standard};
use fmi_layer::types::*;
use oscillator::Oscillator;
use std::ffi::{c_void, CString};
use std::path::PathBuf;

/// `<target>/<profile>`: the test binary is `<target>/<profile>/deps/example_fmu-…`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors().nth(2).unwrap().to_path_buf()
}

fn built_library() -> PathBuf {
    let name = format!(
        "{}oscillator{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let path = profile_dir().join("examples").join(name);
    assert!(path.exists(), "{} not built", path.display());
    path
}

/// The exact displacement of `m x'' + c x' + k x = 0` from (x0, v0), underdamped.
fn exact(t: f64, [m, c, k, x0, v0]: [f64; 5]) -> f64 {
    let (wn, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let decay = (-zeta * wn * t).exp();
    decay * (x0 * (wd * t).cos() + (v0 + zeta * wn * x0) / wd * (wd * t).sin())
}

unsafe extern "C" fn quiet(
    _: *mut c_void,
    _: fmi2String,
    _: fmi2Status,
    _: fmi2String,
    _: fmi2String,
) {
}

#[test]
fn the_example_is_packaged_and_runs_from_its_archive() {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return;
    }
    let out = profile_dir().parent().unwrap().join("fmi-layer-example");
    std::fs::create_dir_all(&out).unwrap();
    let library = built_library();
    let xml2 = fmi_layer::model_description::model_description_xml_of::<Ode<Oscillator>>().unwrap();
    let bytes = std::fs::read(&library).unwrap();
    let libraries = [("linux64", bytes.as_slice())];
    for (standard, name) in [
        (Standard::Fmi2, "Oscillator.fmu"),
        (Standard::Fmi3, "Oscillator-fmi3.fmu"),
    ] {
        write_fmu::<Ode<Oscillator>>(&out.join(name), standard, &libraries, &[]).unwrap();
    }

    // The packaged library, as an importer extracts and loads it.
    let mut archive =
        zip::ZipArchive::new(std::fs::File::open(out.join("Oscillator.fmu")).unwrap()).unwrap();
    let mut entry = archive.by_name("binaries/linux64/Oscillator.so").unwrap();
    let extracted = out.join("extracted-Oscillator.so");
    std::io::copy(&mut entry, &mut std::fs::File::create(&extracted).unwrap()).unwrap();
    unsafe {
        let lib = libloading::Library::new(&extracted).unwrap();
        for name in fmi_layer::glue::FMI2_FUNCTIONS
            .iter()
            .chain(&fmi_layer::glue3::FMI3_FUNCTIONS)
        {
            assert!(
                lib.get::<*const c_void>(name.as_bytes()).is_ok(),
                "{name} not exported"
            );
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
        type Component = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
        type Setup = unsafe extern "C" fn(
            fmi2Component,
            fmi2Boolean,
            f64,
            f64,
            fmi2Boolean,
            f64,
        ) -> fmi2Status;
        type Step = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
        type GetReal =
            unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
        let instantiate = lib.get::<Instantiate>(b"fmi2Instantiate").unwrap();
        let setup = lib.get::<Setup>(b"fmi2SetupExperiment").unwrap();
        let enter = lib
            .get::<Component>(b"fmi2EnterInitializationMode")
            .unwrap();
        let exit = lib.get::<Component>(b"fmi2ExitInitializationMode").unwrap();
        let step = lib.get::<Step>(b"fmi2DoStep").unwrap();
        let get_real = lib.get::<GetReal>(b"fmi2GetReal").unwrap();
        let free = lib
            .get::<unsafe extern "C" fn(fmi2Component)>(b"fmi2FreeInstance")
            .unwrap();

        let guid = xml2
            .split("guid=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let (name, guid) = (CString::new("osc").unwrap(), CString::new(guid).unwrap());
        let callbacks = fmi2CallbackFunctions {
            logger: Some(fixed_args_logger(quiet)),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let c = instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(enter(c), fmi2OK);
        assert_eq!(exit(c), fmi2OK);
        let defaults = [1.0, 0.5, 100.0, 0.1, 0.0];
        let mut worst = 0.0f64;
        for i in 0..300 {
            assert_eq!(step(c, i as f64 * 0.01, 0.01, 1), fmi2OK);
            let mut x = [f64::NAN];
            assert_eq!(get_real(c, [1u32].as_ptr(), 1, x.as_mut_ptr()), fmi2OK);
            worst = worst.max((x[0] - exact((i + 1) as f64 * 0.01, defaults)).abs());
        }
        free(c);
        // RK4 at 0.1 ms with ω = 10 rad/s: a global error of order (ωh)⁴·ωt·x0 ≈ 1e-13 m.
        assert!(worst < 1e-10, "largest error {worst:e} m");
    }
}
