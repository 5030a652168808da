//! The committed `modelDescription/modelDescription.xml` must equal what the variable
//! table generates. Regenerate with `UPDATE_MODEL_DESCRIPTION=1 cargo test`.

use nose_gear_shimmy::fmi::gear;
use nose_gear_shimmy::fmi::gear::UNITS;
use nose_gear_shimmy::fmi::model_description_xml;
use nose_gear_shimmy::fmi::variables::Causality;
use std::path::Path;

#[test]
fn committed_model_description_is_up_to_date() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription/modelDescription.xml");
    let xml = model_description_xml().expect("generation");
    // Checked before an update too, so that regenerating cannot bless a renumbering.
    published_value_references_still_hold(&std::fs::read_to_string(&path).unwrap_or_default());
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
        std::fs::write(&path, &xml).expect("write");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == xml,
        "{} is out of date: run UPDATE_MODEL_DESCRIPTION=1 cargo test --test fmu_model_description",
        path.display()
    );
}

/// Every variable published in `committed` (the committed model description) still
/// exists under the same name with the same value reference and type: a new variable
/// gets a new value reference, and none is ever renumbered or reused.
fn published_value_references_still_hold(committed: &str) {
    let names = attributes(committed, "ScalarVariable", "name");
    let vrs = attributes(committed, "ScalarVariable", "valueReference");
    assert!(
        names.len() >= 33,
        "the committed model description lists {} variables",
        names.len()
    );
    for (name, vr) in names.iter().zip(&vrs) {
        let vr: u32 = vr
            .parse()
            .unwrap_or_else(|_| panic!("{name}: valueReference {vr}"));
        let now = gear::by_name(name)
            .unwrap_or_else(|| panic!("published variable '{name}' (vr {vr}) was removed"));
        assert_eq!(now.vr, vr, "published variable '{name}' was renumbered");
    }
    for v in gear::all() {
        if let Some(i) = vrs.iter().position(|r| r == &v.vr.to_string()) {
            assert_eq!(names[i], v.name, "value reference {} was reused", v.vr);
        }
    }
}

#[test]
fn a_renumbered_or_reused_value_reference_is_caught() {
    let xml = model_description_xml().unwrap();
    let renumbered = xml.replacen(
        "name=\"sigma\" valueReference=\"103\"",
        "name=\"sigma\" valueReference=\"150\"",
        1,
    );
    assert_ne!(renumbered, xml, "sigma is published as vr 103");
    let caught = std::panic::catch_unwind(|| published_value_references_still_hold(&renumbered));
    assert!(caught.is_err());
    published_value_references_still_hold(&xml);
}

/// Reads the attribute `name` of every `<tag ...>` element (a tiny scanner, independent of
/// the serde structs that wrote the file).
fn attributes(xml: &str, tag: &str, name: &str) -> Vec<String> {
    let open = format!("<{tag} ");
    xml.split(&open)
        .skip(1)
        .map(|rest| {
            let head = rest.split('>').next().unwrap_or("");
            head.split(&format!("{name}=\""))
                .nth(1)
                .and_then(|s| s.split('"').next())
                .unwrap_or("")
                .to_string()
        })
        .collect()
}

#[test]
fn model_structure_lists_exactly_the_outputs_in_order() {
    let xml = model_description_xml().unwrap();
    let causalities = attributes(&xml, "ScalarVariable", "causality");
    let expected: Vec<String> = causalities
        .iter()
        .enumerate()
        .filter(|(_, c)| *c == "output")
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    let unknown_indices = attributes(&xml, "Unknown", "index");
    let n = expected.len();
    assert_eq!(unknown_indices.len(), 2 * n, "Outputs and InitialUnknowns");
    assert_eq!(&unknown_indices[..n], &expected[..]);
    assert_eq!(&unknown_indices[n..], &expected[..]);
    // Output dependencies may only name inputs (direct feedthrough).
    let deps = attributes(&xml, "Unknown", "dependencies");
    for d in &deps[..n] {
        for i in d.split_whitespace() {
            let i: usize = i.parse().unwrap();
            assert_eq!(causalities[i - 1], "input");
        }
    }
    // psi has no direct feedthrough; Md = -(kappa/V) a^2 cFalpha Fz (psiDot + r) depends
    // on V, Fz and the yaw rate, and, since a jump of the yaw rate or the steering angle
    // makes psiDot jump (I_z (dpsiDot + dr) = c ddelta), psiDot and Md on both.
    let names = attributes(&xml, "ScalarVariable", "name");
    let idx = |name: &str| names.iter().position(|n| n == name).unwrap() + 1;
    let dep_of = |name: &str| {
        deps[expected
            .iter()
            .position(|e| *e == idx(name).to_string())
            .unwrap()]
        .clone()
    };
    assert_eq!(dep_of("psi"), "");
    let list = |names: &[&str]| {
        let mut i: Vec<usize> = names.iter().map(|n| idx(n)).collect();
        i.sort_unstable();
        i.iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert_eq!(dep_of("Md"), list(&["V", "Fz", "yawRate", "steeringAngle"]));
    assert_eq!(dep_of("psiDot"), list(&["yawRate", "steeringAngle"]));
}

#[test]
fn every_unit_is_declared_and_every_input_has_a_start() {
    let xml = model_description_xml().unwrap();
    for v in gear::all() {
        if let Some(u) = v.unit {
            assert!(UNITS.iter().any(|(n, _)| *n == u), "{u}");
            assert!(xml.contains(&format!("<Unit name=\"{u}\">")), "{u}");
        }
        if v.causality == Causality::Input {
            assert!(v.start.is_some());
        }
        if v.causality == Causality::Output {
            assert!(v.start.is_none());
        }
    }
    // XSD element order.
    let order = [
        "<CoSimulation",
        "<UnitDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<ModelVariables",
        "<ModelStructure",
    ];
    let pos: Vec<usize> = order.iter().map(|t| xml.find(t).unwrap()).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]));
}
