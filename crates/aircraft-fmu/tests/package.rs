//! Packages the aircraft's library as `TaxiingAircraft.fmu` (FMI 2.0) and
//! `TaxiingAircraft-fmi3.fmu` under `<target>/aircraft-fmu/`, for the Python suite
//! (`tests/python/test_aircraft.py`), which validates and runs them, alone and coupled
//! to the gear. The library is the workspace build's (`cargo build --release
//! --workspace`, which the test command runs first).

use fmi_layer::ode::Ode;
use fmi_layer::package::{write_fmu, Standard};
use shimmy_aircraft_fmu::{Aircraft, MODEL_IDENTIFIER};
use std::path::PathBuf;

fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors().nth(2).unwrap().to_path_buf()
}

#[test]
fn the_aircraft_is_packaged_for_both_standards() {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return;
    }
    let library = profile_dir().join("libshimmy_aircraft_fmu.so");
    if !library.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} not built: the test command builds the workspace first",
            library.display()
        );
        eprintln!(
            "{} not built (cargo build --release --workspace): skipped",
            library.display()
        );
        return;
    }
    let out = profile_dir().parent().unwrap().join("aircraft-fmu");
    std::fs::create_dir_all(&out).unwrap();
    let bytes = std::fs::read(&library).unwrap();
    let figure = include_bytes!("../../../docs/figures/gear_from_above.svg");
    for (standard, suffix) in [(Standard::Fmi2, ""), (Standard::Fmi3, "-fmi3")] {
        let path = out.join(format!("{MODEL_IDENTIFIER}{suffix}.fmu"));
        write_fmu::<Ode<Aircraft>>(
            &path,
            standard,
            &[("linux64", &bytes)],
            &[("gear_from_above.svg", figure)],
        )
        .unwrap();
        let archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let names: Vec<&str> = archive.file_names().collect();
        assert!(names.contains(&"modelDescription.xml"), "{names:?}");
        assert_eq!(
            names.contains(&"terminalsAndIcons/terminalsAndIcons.xml"),
            standard == Standard::Fmi3
        );
    }
}
