//! The exported C API under bad input: every refusal returns fmi2Error (NULL for
//! Instantiate), logs a message naming the problem, and leaves the instance exactly as it
//! was — checked by continuing bit-identically with a control instance.

mod common;
use common::*;
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use std::ffi::CString;

fn cs(s: &str) -> CString {
    CString::new(s).unwrap()
}

#[test]
fn instantiate_refuses_bad_arguments_and_logs_why() {
    let guid = cs(nose_gear_shimmy::fmi::guid());
    let name = cs("x");
    unsafe {
        assert!(fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        let log = Log::new();
        let mut cb = callbacks(&log);
        let cases: Vec<(CString, fmi2Type, CString, &str)> = vec![
            (cs(""), fmi2CoSimulation, guid.clone(), "instanceName"),
            (
                cs("x"),
                fmi2CoSimulation,
                cs("{00000000-0000-0000-0000-000000000000}"),
                "GUID",
            ),
            (cs("x"), fmi2ModelExchange, guid.clone(), "fmuType"),
        ];
        for (n, t, g, word) in &cases {
            let c = fmi2Instantiate(n.as_ptr(), *t, g.as_ptr(), std::ptr::null(), &*cb, 0, 0);
            assert!(c.is_null(), "{word}");
            let msgs = log.take();
            assert_eq!(msgs.len(), 1, "{word}");
            assert!(msgs[0].3.contains(word), "{:?}", msgs[0]);
            assert_eq!(msgs[0].1, fmi2Error);
            assert_eq!(
                msgs[0].0, &*log as *const Log as usize,
                "componentEnvironment passed back"
            );
        }
        let c = fmi2Instantiate(
            std::ptr::null(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.text().contains("instanceName"));
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            std::ptr::null(),
            std::ptr::null(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.text().contains("fmuGUID is NULL"));
        cb.logger = None;
        assert!(fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            0
        )
        .is_null());
        // A percent-encoded resource URI is accepted; a non-file URI only warns.
        cb.logger = Some(logger());
        let uri = cs("file:///tmp/with%20space/resources");
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            &*cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert!(log.text().contains("/tmp/with space/resources"));
        fmi2FreeInstance(c);
        let uri = cs("http://example.com/r");
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            &*cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert!(log.text().contains("only file: URIs"));
        fmi2FreeInstance(c);
    }
}

/// Asserts the call returned fmi2Error and logged a message containing every word.
fn refused(f: &Fmu, status: fmi2Status, words: &[&str]) {
    assert_eq!(status, fmi2Error, "expected fmi2Error for {words:?}");
    let msgs = f.log.take();
    assert!(!msgs.is_empty(), "nothing logged for {words:?}");
    let text: String = msgs
        .iter()
        .map(|m| m.3.clone())
        .collect::<Vec<_>>()
        .join("\n");
    for w in words {
        assert!(text.contains(w), "'{w}' not in: {text}");
    }
    assert!(msgs
        .iter()
        .all(|m| m.1 == fmi2Error && m.2 == "logStatusError"));
}

#[test]
fn bad_calls_are_refused_and_change_nothing() {
    for tyre in [1, 2] {
        let a = Fmu::initialised(&[("V", 25.0)], &[("tyreModel", tyre)]);
        let b = Fmu::initialised(&[("V", 25.0)], &[("tyreModel", tyre)]);
        let (mut ta, mut tb) = (0.0, 0.0);
        assert_eq!(a.run(&mut ta, 1e-3, 100), b.run(&mut tb, 1e-3, 100));
        let before = a.outputs();
        let (vrv, vrfz) = (V, FZ);
        unsafe {
            let c = a.c;
            refused(
                &a,
                fmi2SetReal(c, std::ptr::null(), 1, &1.0),
                &["NULL", "nvr = 1"],
            );
            refused(
                &a,
                fmi2SetReal(c, &vrv, 1, std::ptr::null()),
                &["'value' is NULL"],
            );
            refused(&a, fmi2GetReal(c, &vrv, 2, std::ptr::null_mut()), &["NULL"]);
            refused(
                &a,
                fmi2SetReal(c, &999, 1, &1.0),
                &["unknown value reference 999"],
            );
            let mut x = 0.0;
            refused(
                &a,
                fmi2GetReal(c, &999, 1, &mut x),
                &["unknown value reference 999"],
            );
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0] {
                refused(&a, fmi2SetReal(c, &vrv, 1, &bad), &["'V'", "[0, inf) m/s"]);
                refused(
                    &a,
                    fmi2SetReal(c, &vrfz, 1, &bad),
                    &["'Fz'", "[0, 10000000] N"],
                );
            }
            // A valid value followed by an invalid one: nothing applied.
            refused(
                &a,
                fmi2SetReal(c, [V, FZ].as_ptr(), 2, [40.0, -5.0].as_ptr()),
                &["'Fz'"],
            );
            assert_eq!(a.real(V), 25.0);
            let e = vr_of("e");
            refused(
                &a,
                fmi2SetReal(c, [e, vr_of("kappa")].as_ptr(), 2, [0.2, f64::NAN].as_ptr()),
                &["'kappa'"],
            );
            assert_eq!(a.real(e), 0.1);
            refused(
                &a,
                fmi2SetReal(c, &vr_of("sigma"), 1, &0.5),
                &["'sigma'", "fixed parameter"],
            );
            refused(&a, fmi2SetReal(c, &PSI, 1, &0.0), &["'psi'", "output"]);
            refused(
                &a,
                fmi2SetReal(c, &vr_of("tyreModel"), 1, &1.0),
                &["'tyreModel'", "Integer"],
            );
            refused(
                &a,
                fmi2SetInteger(c, &vr_of("tyreModel"), 1, &3),
                &["'tyreModel'", "fixed"],
            );
            let mut i = 0;
            refused(&a, fmi2GetInteger(c, &V, 1, &mut i), &["'V'", "Real"]);
            refused(&a, fmi2SetBoolean(c, &V, 1, &1), &["no Boolean variables"]);
            refused(
                &a,
                fmi2SetRealInputDerivatives(c, &PSI, 1, &1, &1.0),
                &["'psi'", "not an input"],
            );
            refused(
                &a,
                fmi2SetRealInputDerivatives(c, &V, 1, &2, &1.0),
                &["order 2"],
            );
            refused(
                &a,
                fmi2SetRealInputDerivatives(c, &V, 1, &1, &f64::NAN),
                &["'V'", "finite"],
            );
            refused(
                &a,
                fmi2GetRealOutputDerivatives(c, &V, 1, &1, &mut x),
                &["'V'", "not an output"],
            );
            // Wrong state.
            refused(
                &a,
                fmi2ExitInitializationMode(c),
                &["illegal call sequence", "StepComplete"],
            );
            refused(
                &a,
                fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                &["illegal call sequence"],
            );
            refused(
                &a,
                fmi2EnterInitializationMode(c),
                &["illegal call sequence"],
            );
            refused(&a, fmi2CancelStep(c), &["illegal call sequence"]);
            // Communication points.
            refused(
                &a,
                fmi2DoStep(c, ta + 1e-3, 1e-3, 1),
                &["does not match the end of the previous step"],
            );
            refused(&a, fmi2DoStep(c, ta, 0.0, 1), &["must be > 0"]);
            refused(&a, fmi2DoStep(c, ta, -1e-3, 1), &["must be > 0"]);
            refused(&a, fmi2DoStep(c, ta, f64::NAN, 1), &["must be > 0"]);
            // Logging categories.
            let bad = cs("50%-category");
            refused(
                &a,
                fmi2SetDebugLogging(c, 1, 1, &bad.as_ptr()),
                &["unknown log category '50%%-category'"],
            );
            // Corrupted and truncated serialized states.
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
            let mut n = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), fmi2OK);
            let mut buf = vec![0 as fmi2Byte; n];
            assert_eq!(fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), n), fmi2OK);
            refused(
                &a,
                fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), n - 1),
                &["smaller"],
            );
            assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
            assert!(s.is_null());
            let mut out: fmi2FMUstate = std::ptr::null_mut();
            refused(
                &a,
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), n - 7, &mut out),
                &["truncated"],
            );
            assert!(out.is_null());
            let mut corrupt = buf.clone();
            corrupt[n / 2] ^= 0x5a;
            refused(
                &a,
                fmi2DeSerializeFMUstate(c, corrupt.as_ptr(), n, &mut out),
                &["checksum"],
            );
            corrupt = buf.clone();
            corrupt[0] = b'X' as fmi2Byte;
            refused(
                &a,
                fmi2DeSerializeFMUstate(c, corrupt.as_ptr(), n, &mut out),
                &["magic"],
            );
            refused(
                &a,
                fmi2DeSerializeFMUstate(c, std::ptr::null(), n, &mut out),
                &["NULL"],
            );
            assert!(out.is_null());
            refused(&a, fmi2SetFMUstate(c, std::ptr::null_mut()), &["NULL"]);
            // A valid serialized state into an existing FMU state that must keep its
            // content when a later deserialisation fails.
            assert_eq!(
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), n, &mut out),
                fmi2OK
            );
            assert!(!out.is_null());
            let kept = out;
            refused(
                &a,
                fmi2DeSerializeFMUstate(c, corrupt.as_ptr(), n, &mut out),
                &["magic"],
            );
            assert_eq!(out, kept);
            assert_eq!(fmi2FreeFMUstate(c, &mut out), fmi2OK);
        }
        assert_eq!(a.outputs(), before);
        assert_eq!(a.real(V), 25.0);
        assert_eq!(
            a.run(&mut ta, 1e-3, 300),
            b.run(&mut tb, 1e-3, 300),
            "tyre {tyre}: not bit-identical after refused calls"
        );
    }
}

#[test]
fn calls_before_initialisation_and_stop_time() {
    let f = Fmu::instantiate("early");
    unsafe {
        let c = f.c;
        refused(
            &f,
            fmi2DoStep(c, 0.0, 1e-3, 1),
            &["illegal call sequence", "Instantiated"],
        );
        let mut x = 0.0;
        refused(
            &f,
            fmi2GetReal(c, &PSI, 1, &mut x),
            &["illegal call sequence"],
        );
        refused(
            &f,
            fmi2ExitInitializationMode(c),
            &["illegal call sequence"],
        );
        refused(&f, fmi2Terminate(c), &["illegal call sequence"]);
        refused(
            &f,
            fmi2SetupExperiment(c, 0, 0.0, 1.0, 1, 0.5),
            &["stopTime"],
        );
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.01), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        // Fixed parameters are settable during initialisation and visible at once.
        assert_eq!(fmi2SetReal(c, &vr_of("psi0"), 1, &0.02), fmi2OK);
        assert_eq!(f.real(PSI), 0.02);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let mut t = 0.0;
        f.run(&mut t, 0.005, 2);
        refused(&f, fmi2DoStep(c, t, 0.005, 1), &["stop time"]);
        assert_eq!(fmi2Terminate(c), fmi2OK);
        refused(
            &f,
            fmi2DoStep(c, t, 0.005, 1),
            &["illegal call sequence", "Terminated"],
        );
        assert!(f.real(PSI).is_finite());
        assert_eq!(fmi2Reset(c), fmi2OK);
        refused(
            &f,
            fmi2GetReal(c, &PSI, 1, &mut x),
            &["illegal call sequence"],
        );
    }
}

#[test]
fn solver_failure_is_a_discard_with_last_successful_time() {
    // k(psi) = -1e12 psi^3 (a softening spring, allowed by the parameter ranges):
    // psi'' ~ 1e12 psi^3 blows up in finite time, about 0.1 ms from psi0 = 1 deg, so
    // the adaptive step collapses and the step cannot be completed.
    let f = Fmu::initialised(&[("b1", 0.0), ("b3", -1e12)], &[]);
    unsafe {
        let c = f.c;
        let st = fmi2DoStep(c, 0.0, 0.5, 1);
        assert_eq!(st, fmi2Discard);
        // The outputs at the last accepted time stay readable.
        assert!(f.real(PSI).is_finite());
        assert!(f.log.text().contains("could not be completed"));
        let mut t = -1.0;
        assert_eq!(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t), fmi2OK);
        assert!((0.0..0.5).contains(&t), "{t}");
        let mut term = 0;
        assert_eq!(fmi2GetBooleanStatus(c, fmi2Terminated, &mut term), fmi2OK);
        assert_eq!(term, fmi2True);
        let mut s = fmi2OK;
        assert_eq!(fmi2GetStatus(c, fmi2DoStepStatus, &mut s), fmi2Discard);
        assert!(f.log.text().contains("asynchronous"));
        refused(
            &f,
            fmi2DoStep(c, 0.0, 0.5, 1),
            &["illegal call sequence", "StepFailed"],
        );
        assert_eq!(fmi2Terminate(c), fmi2OK);
    }
}

#[test]
fn fmu_state_restores_bit_identically_both_tyres() {
    for tyre in [1, 2] {
        let a = Fmu::initialised(&[("V", 30.0)], &[("tyreModel", tyre)]);
        let mut t = 0.0;
        a.run(&mut t, 1e-3, 250);
        let t_mid = t;
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        unsafe { assert_eq!(fmi2GetFMUstate(a.c, &mut s), fmi2OK) };
        let reference = a.run(&mut t, 1e-3, 400);
        // Restore into the same instance.
        unsafe { assert_eq!(fmi2SetFMUstate(a.c, s), fmi2OK) };
        let mut t2 = t_mid;
        assert_eq!(
            a.run(&mut t2, 1e-3, 400),
            reference,
            "tyre {tyre}: set state"
        );
        // Serialize, restore into a fresh instance.
        let b = Fmu::instantiate("other");
        unsafe {
            let mut n = 0;
            assert_eq!(fmi2SerializedFMUstateSize(a.c, s, &mut n), fmi2OK);
            let mut buf = vec![0 as fmi2Byte; n];
            assert_eq!(fmi2SerializeFMUstate(a.c, s, buf.as_mut_ptr(), n), fmi2OK);
            let mut s2: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                fmi2DeSerializeFMUstate(b.c, buf.as_ptr(), n, &mut s2),
                fmi2OK
            );
            assert_eq!(fmi2SetFMUstate(b.c, s2), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(b.c, &mut s2), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(a.c, &mut s), fmi2OK);
        }
        let mut t3 = t_mid;
        assert_eq!(
            b.run(&mut t3, 1e-3, 400),
            reference,
            "tyre {tyre}: serialized state"
        );
    }
}

#[test]
fn input_derivatives_ramp_the_speed_within_a_step() {
    // One 1 s step with V = 10 m/s and dV/dt = 20 m/s^2 must end at V = 30 m/s, with
    // the distance rolled = 10 + 20/2 = 20 m (exact for a linear ramp).
    let f = Fmu::initialised(&[("V", 10.0)], &[]);
    unsafe {
        assert_eq!(fmi2SetRealInputDerivatives(f.c, &V, 1, &1, &20.0), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 0.0, 1.0, 1), fmi2OK);
    }
    assert!(
        (f.real(vr_of("s")) - 20.0).abs() < 1e-9,
        "{}",
        f.real(vr_of("s"))
    );
    assert!((f.real(V) - 30.0).abs() < 1e-12);
    // Output derivative of s is the speed.
    let mut d = 0.0;
    unsafe {
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, &vr_of("s"), 1, &1, &mut d),
            fmi2OK
        )
    };
    assert!((d - 30.0).abs() < 1e-6, "{d}");
}

#[test]
fn outputs_read_alone_or_with_a_parameter_are_the_same_bits() {
    // Outputs alone take the direct path; with a parameter among them, the general one.
    let f = Fmu::initialised(&[("V", 30.0)], &[]);
    let mut t = 0.0;
    f.run(&mut t, 1e-3, 250);
    let outputs: Vec<u32> = ["psi", "psiDot", "y", "alpha", "Fy", "Mz", "Ms", "Md", "s"]
        .iter()
        .map(|n| vr_of(n))
        .collect();
    let mut alone = vec![0.0; outputs.len()];
    let mut mixed_vrs = outputs.clone();
    mixed_vrs.push(vr_of("sigma"));
    let mut mixed = vec![0.0; mixed_vrs.len()];
    unsafe {
        assert_eq!(
            fmi2GetReal(f.c, outputs.as_ptr(), outputs.len(), alone.as_mut_ptr()),
            fmi2OK
        );
        assert_eq!(
            fmi2GetReal(f.c, mixed_vrs.as_ptr(), mixed_vrs.len(), mixed.as_mut_ptr()),
            fmi2OK
        );
    }
    for (a, m) in alone.iter().zip(&mixed) {
        assert_eq!(a.to_bits(), m.to_bits());
    }
    assert_eq!(mixed[outputs.len()], f.real(vr_of("sigma")));
    // One at a time, too; and an unknown reference among outputs is still refused.
    for (vr, a) in outputs.iter().zip(&alone) {
        assert_eq!(f.real(*vr).to_bits(), a.to_bits());
    }
    let with_unknown = [vr_of("psi"), 4242];
    let mut two = [0.0; 2];
    assert_eq!(
        unsafe { fmi2GetReal(f.c, with_unknown.as_ptr(), 2, two.as_mut_ptr()) },
        fmi2Error
    );
}

/// NaN or infinite coupling inputs and derivatives are refused with fmi2Error and a
/// message naming the input, and the instance continues exactly as one that never saw
/// them (MODEL.md's coupling inputs; the layer checks the range, the gear the rates).
#[test]
fn bad_coupling_inputs_and_derivatives_are_refused_and_change_nothing() {
    for tyre in [1, 2, 3] {
        let a = Fmu::initialised(&[("V", 25.0)], &[("tyreModel", tyre)]);
        let b = Fmu::initialised(&[("V", 25.0)], &[("tyreModel", tyre)]);
        let (mut ta, mut tb) = (0.0, 0.0);
        assert_eq!(a.run(&mut ta, 1e-3, 50), b.run(&mut tb, 1e-3, 50));
        let before = a.outputs();
        for name in ["vLat", "yawRate", "steeringAngle", "steeringTorque"] {
            let vr = vr_of(name);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e30] {
                refused(&a, unsafe { fmi2SetReal(a.c, &vr, 1, &bad) }, &[name]);
                let order = 1;
                refused(
                    &a,
                    unsafe { fmi2SetRealInputDerivatives(a.c, &vr, 1, &order, &bad) },
                    &[name],
                );
            }
            assert_eq!(a.real(vr), 0.0, "{name} kept");
        }
        assert_eq!(a.outputs(), before);
        assert_eq!(
            a.run(&mut ta, 1e-3, 50),
            b.run(&mut tb, 1e-3, 50),
            "tyre {tyre}"
        );
    }
}
