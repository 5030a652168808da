//! Packaging: entry layout, extra platforms, refusal of bad platforms and names.

use nose_gear_shimmy::packaging::{
    binary_entry, check_entry_name, entry_names, read_entry, write_fmu,
};

#[test]
fn multi_platform_fmu_has_the_standard_layout() {
    let dir = std::env::temp_dir().join(format!("ngs-pack-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let so = dir.join("a.so");
    let dll = dir.join("b.dll");
    std::fs::write(&so, b"linux library bytes").unwrap();
    std::fs::write(&dll, b"windows library bytes").unwrap();
    let out = dir.join("out/NoseGearShimmy.fmu");
    write_fmu(
        &out,
        &[
            ("linux64".into(), so.clone()),
            ("win64".into(), dll.clone()),
        ],
    )
    .unwrap();
    let mut names = entry_names(&out).unwrap();
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/linux64/NoseGearShimmy.so",
            "binaries/win64/NoseGearShimmy.dll",
            "documentation/index.html",
            "modelDescription.xml"
        ]
    );
    assert_eq!(
        read_entry(&out, "binaries/win64/NoseGearShimmy.dll").unwrap(),
        b"windows library bytes"
    );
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
    assert!(write_fmu(&out, &[("amiga".into(), so.clone())]).is_err());
    assert!(write_fmu(&out, &[("linux64".into(), dir.join("missing.so"))]).is_err());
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
    use nose_gear_shimmy::fmi::instance::{
        dostep_evaluation_budget, DOSTEP_EVALUATIONS_PER_SECOND, DOSTEP_MIN_EVALUATIONS,
    };
    let html = nose_gear_shimmy::packaging::documentation_html();
    let formula =
        format!("max({DOSTEP_MIN_EVALUATIONS}, {DOSTEP_EVALUATIONS_PER_SECOND:e} &times;");
    assert!(
        html.contains(&formula),
        "no '{formula}' in the documentation"
    );
    assert!(html.contains("fmi2LastSuccessfulTime"));
    // The formula the page states is the one DoStep uses.
    for step in [1e-5, 1e-3, 0.02, 0.1, 1.0, 1000.0] {
        let stated = (DOSTEP_EVALUATIONS_PER_SECOND * step).max(DOSTEP_MIN_EVALUATIONS as f64);
        assert_eq!(dostep_evaluation_budget(step), stated as u64, "{step}");
    }
}
