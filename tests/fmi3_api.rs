//! The FMI 3.0 Co-Simulation API of the gear, through its exported C functions:
//! bit-identical to the FMI 2.0 API of the same library (the independent reference) for
//! every tyre model of the registry, through speed and load ramps, across an FMU-state
//! round trip; the FMI 3.0 rules (DoStep's output arguments, the merged
//! EnterInitializationMode, `time` and `der(<input>)` variables, nValues); every bad
//! input refused as FMI 2.0 refuses it, with the instance unchanged; what is not
//! provided refused with a logged reason; each standard refusing the other's FMU
//! states and instances; and the dependency functions answering, in every state they
//! are allowed in, what the model description's `<ModelStructure>` declares (for the
//! gear and for the test-only oscillator), refusing bad arguments with one message.

#![allow(non_upper_case_globals)]

#[path = "support/fmi3_unit.rs"]
mod fmi3_unit;
mod reliability_support;

use fmi3_unit::{token, Unit3};
use nose_gear_shimmy::fmi::api::{self, *};
use nose_gear_shimmy::fmi::fmi3::types::*;
use nose_gear_shimmy::fmi::types::*;
use nose_gear_shimmy::params::TyreKind;
use reliability_support::{Unit, FZ, OUTPUTS, TYRE_MODEL, V};
use std::ffi::CString;
use std::ptr::{null, null_mut};

const TIME: u32 = 1000;
const DER_V: u32 = 1001;
const DER_FZ: u32 = 1002;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// An FMI 3.0 instance initialised like `Unit::initialised` (the FMI 2.0 reference).
fn initialised3(tyre: i32, speed: f64, load: f64) -> Unit3 {
    let u = Unit3::gear(true);
    assert_eq!(u.enter(None, 0.0, None), fmi3OK, "{}", u.log.last());
    assert_eq!(u.set_int(&[TYRE_MODEL], &[tyre]), fmi3OK);
    assert_eq!(u.set(&[V, FZ], &[speed, load]), fmi3OK);
    assert_eq!(u.exit(), fmi3OK, "{}", u.log.last());
    u
}

/// The communication grid: uneven steps (1 ms, 2.5 ms, 0.4 ms, …).
fn grid(n: usize) -> Vec<(f64, f64)> {
    let steps = [1e-3, 2.5e-3, 4e-4, 1e-3, 7e-3];
    let mut t = 0.0;
    (0..n)
        .map(|k| {
            let h = steps[k % steps.len()];
            let s = (t, h);
            t += h;
            s
        })
        .collect()
}

/// Inputs at step k: a speed ramp through the onset speeds and a varying load, each
/// with its slope.
fn inputs(k: usize) -> [f64; 4] {
    let x = k as f64;
    [
        10.0 + 0.02 * x,
        0.5 + 0.01 * (x * 0.37).sin(),
        9000.0 + 500.0 * (x * 0.05).sin(),
        200.0 * (x * 0.11).cos(),
    ]
}

/// Runs steps `from..to` on both, comparing every output and input to the bit after
/// every step; returns the FMI 3.0 outputs.
fn run_both(u2: &Unit, u3: &Unit3, from: usize, to: usize) -> Vec<Vec<u64>> {
    let g = grid(to);
    let mut seen = Vec::new();
    for (k, &(t, h)) in g.iter().enumerate().take(to).skip(from) {
        let [v, dv, fz, dfz] = inputs(k);
        u2.set_inputs(v, fz);
        u2.set_rates(dv, dfz);
        assert_eq!(u3.set(&[V, FZ, DER_V, DER_FZ], &[v, fz, dv, dfz]), fmi3OK);
        assert_eq!(u2.step(t, h), fmi2OK, "{}", u2.sink.last());
        let r = u3.step(t, h);
        assert_eq!(r.status, fmi3OK, "{}", u3.log.last());
        assert!(!r.event_handling_needed && !r.terminate && !r.early_return);
        assert_eq!(r.last_successful_time.to_bits(), (t + h).to_bits());
        let o2 = u2.outputs();
        let (s, o3) = u3.get(&OUTPUTS);
        assert_eq!(s, fmi3OK);
        assert_eq!(bits(&o2), bits(&o3), "outputs differ after step {k}");
        let mut i2 = [0.0; 2];
        unsafe { fmi2GetReal(u2.c, [V, FZ].as_ptr(), 2, i2.as_mut_ptr()) };
        let (_, i3) = u3.get(&[V, FZ, TIME, DER_V]);
        assert_eq!(bits(&i2), bits(&i3[..2]), "inputs differ after step {k}");
        assert_eq!(i3[2].to_bits(), (t + h).to_bits(), "time");
        assert_eq!(i3[3].to_bits(), dv.to_bits(), "der(V) kept");
        seen.push(bits(&o3));
    }
    seen
}

#[test]
fn fmi3_outputs_equal_fmi2_outputs_to_the_bit_for_every_tyre_model_and_after_a_state_round_trip() {
    let tyres: Vec<i32> = TyreKind::all().map(|t| t.code() as i32).collect();
    assert_eq!(tyres, vec![1, 2, 3]);
    for tyre in tyres {
        let u2 = Unit::initialised("u2", tyre, 10.0, 9000.0);
        let u3 = initialised3(tyre, 10.0, 9000.0);
        run_both(&u2, &u3, 0, 600);
        let (s2, s3) = (u2.serialized(), u3.serialize());
        // Same envelope, same payload; only the version tag differs.
        assert_eq!(s2.len(), s3.len());
        assert_eq!(
            &s3[4..8],
            &(0x0300_0000 + nose_gear_shimmy::fmi::gear::STATE_VERSION).to_le_bytes()
        );
        assert_eq!(&s2[8..], &s3[8..], "tyre {tyre}: payloads differ");
        let first = run_both(&u2, &u3, 600, 1500);
        // Back to step 600 (both), and the same steps again: the same bits.
        u2.restore(&s2);
        assert_eq!(u3.restore(&s3), fmi3OK, "{}", u3.log.last());
        let again = run_both(&u2, &u3, 600, 1500);
        assert_eq!(first, again, "tyre {tyre}: replay differs");
        // The output derivatives agree too.
        let mut d2 = [0.0; 9];
        let orders = [1i32; 9];
        let mut d3 = [0.0; 9];
        unsafe {
            assert_eq!(
                fmi2GetRealOutputDerivatives(
                    u2.c,
                    OUTPUTS.as_ptr(),
                    9,
                    orders.as_ptr(),
                    d2.as_mut_ptr()
                ),
                fmi2OK
            );
            assert_eq!(
                (u3.f.fmi3GetOutputDerivatives)(
                    u3.c,
                    OUTPUTS.as_ptr(),
                    9,
                    orders.as_ptr(),
                    d3.as_mut_ptr(),
                    9
                ),
                fmi3OK
            );
        }
        assert_eq!(bits(&d2), bits(&d3));
        // And the run is not trivial: shimmy has grown past onset on the ramp.
        let (_, psi) = u3.get(&[2]);
        assert!(psi[0].abs() > 1e-6, "tyre {tyre}: psi = {}", psi[0]);
    }
}

#[test]
fn the_importers_tolerance_is_used_as_in_fmi2() {
    for tol in [1e-9, 1e-3] {
        let u2 = Unit::new("u2");
        let u3 = Unit3::gear(true);
        unsafe {
            assert_eq!(fmi2SetupExperiment(u2.c, 1, tol, 0.0, 1, 1.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(u2.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(u2.c), fmi2OK);
        }
        assert_eq!(u3.enter(Some(tol), 0.0, Some(1.0)), fmi3OK);
        assert_eq!(u3.exit(), fmi3OK);
        for k in 0..100 {
            let t = k as f64 * 1e-2;
            assert_eq!(u2.step(t, 1e-2), fmi2OK);
            assert_eq!(u3.step(t, 1e-2).status, fmi3OK);
        }
        assert_eq!(bits(&u2.outputs()), bits(&u3.get(&OUTPUTS).1));
        let (_, t) = u3.get(&[121]);
        assert_eq!(t[0], tol);
        // Past the stop time: refused, naming it.
        let r = u3.step(1.0, 1e-2);
        assert_eq!(r.status, fmi3Error);
        assert!(u3
            .log
            .last()
            .contains("would pass the stop time 1 s set in fmi3EnterInitializationMode"));
    }
}

#[test]
fn the_library_exports_every_fmi3_function() {
    assert_eq!(EXPORTED3.len(), 75);
    let f = api::exported_functions3();
    unsafe {
        let v = std::ffi::CStr::from_ptr((f.fmi3GetVersion)());
        assert_eq!(v.to_str().unwrap(), "3.0");
    }
}

/// The instance's serialized state (what a refused call must leave alone).
fn snapshot(u: &Unit3) -> Vec<u8> {
    u.serialize()
}

#[test]
fn bad_inputs_are_refused_as_fmi2_refuses_them_and_change_nothing() {
    let u2 = Unit::initialised("u2", 2, 30.0, 9000.0);
    let u3 = initialised3(2, 30.0, 9000.0);
    for k in 0..20 {
        let t = k as f64 * 1e-3;
        assert_eq!(u2.step(t, 1e-3), fmi2OK);
        assert_eq!(u3.step(t, 1e-3).status, fmi3OK);
    }
    let before = snapshot(&u3);
    let cases: Vec<(Vec<u32>, Vec<f64>, &str)> = vec![
        (vec![V], vec![f64::NAN], "variable 'V' (vr 0): value NaN is invalid"),
        (vec![V], vec![-1.0], "variable 'V' (vr 0): value -1 is invalid"),
        (vec![FZ], vec![f64::INFINITY], "variable 'Fz' (vr 1): value inf is invalid"),
        (vec![V, 999], vec![20.0, 1.0], "unknown value reference 999 for type Float64"),
        (vec![2], vec![0.1], "variable 'psi' (vr 2) cannot be set: it is an output"),
        (vec![103], vec![0.5], "variable 'sigma' (vr 103) cannot be set: it is a fixed parameter: settable only before fmi3ExitInitializationMode (state is StepMode)"),
        (vec![TYRE_MODEL], vec![1.0], "variable 'tyreModel' (vr 100) is of type Int32, not Float64"),
        (vec![V, TIME], vec![20.0, 1.0], "variable 'time' (vr 1000) cannot be set: it is the independent variable"),
        (vec![V, DER_V], vec![20.0, f64::NAN], "variable 'der(V)' (vr 1001): value NaN is invalid"),
    ];
    for (vrs, values, expected) in cases {
        u3.log.take();
        assert_eq!(u3.set(&vrs, &values), fmi3Error, "{vrs:?}");
        let msg = u3.log.last();
        assert!(msg.contains(expected), "{vrs:?}: {msg}");
        assert_eq!(snapshot(&u3), before, "{vrs:?} changed the instance");
        // FMI 2.0 refuses the same (where it has the variable).
        if vrs.iter().all(|&vr| vr < TIME) {
            let s = unsafe { fmi2SetReal(u2.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
            assert_eq!(s, fmi2Error, "{vrs:?}");
            let m2 = u2.sink.last();
            assert_eq!(
                m2.replace("fmi2SetReal", "fmi3SetFloat64")
                    .replace("Real", "Float64")
                    .replace("Integer", "Int32")
                    .replace("fmi2ExitInitializationMode", "fmi3ExitInitializationMode")
                    .replace("StepComplete", "StepMode"),
                msg,
                "the two standards' messages differ only in names"
            );
        }
    }
    unsafe {
        // NULL arrays, nValues that does not match.
        let vr = [V];
        let x = [20.0];
        assert_eq!(
            (u3.f.fmi3SetFloat64)(u3.c, null(), 1, x.as_ptr(), 1),
            fmi3Error
        );
        assert!(u3.log.last().contains("argument 'vr' is NULL but nvr = 1"));
        assert_eq!(
            (u3.f.fmi3SetFloat64)(u3.c, vr.as_ptr(), 1, null(), 1),
            fmi3Error
        );
        assert_eq!(
            (u3.f.fmi3SetFloat64)(u3.c, vr.as_ptr(), 1, x.as_ptr(), 2),
            fmi3Error
        );
        assert!(u3
            .log
            .last()
            .contains("nValues = 2 but nValueReferences = 1"));
        let mut out = [0.0; 2];
        assert_eq!(
            (u3.f.fmi3GetFloat64)(u3.c, vr.as_ptr(), 1, out.as_mut_ptr(), 0),
            fmi3Error
        );
        // Types without variables.
        let b = [true];
        assert_eq!(
            (u3.f.fmi3SetBoolean)(u3.c, vr.as_ptr(), 1, b.as_ptr(), 1),
            fmi3Error
        );
        assert!(u3.log.last().contains("this FMU has no Boolean variables"));
        assert_eq!(
            (u3.f.fmi3GetBoolean)(u3.c, vr.as_ptr(), 0, null_mut(), 0),
            fmi3OK
        );
        // DoStep: wrong communication point, zero step, NULL output arguments.
        let r = u3.step(5.0, 1e-3);
        assert_eq!(r.status, fmi3Error);
        assert!(!r.terminate);
        assert!(u3
            .log
            .last()
            .contains("does not match the end of the previous step"));
        assert_eq!(u3.step(0.02, 0.0).status, fmi3Error);
        let (mut e, mut te, mut er, mut l) = (false, false, false, 0.0);
        assert_eq!(
            (u3.f.fmi3DoStep)(
                u3.c,
                0.02,
                1e-3,
                false,
                null_mut(),
                &mut te,
                &mut er,
                &mut l
            ),
            fmi3Error
        );
        assert!(u3
            .log
            .last()
            .contains("argument 'eventHandlingNeeded' is NULL"));
        assert_eq!(
            (u3.f.fmi3DoStep)(
                u3.c,
                0.02,
                1e-3,
                false,
                &mut e,
                &mut te,
                &mut er,
                null_mut()
            ),
            fmi3Error
        );
        // Call sequence.
        assert_eq!(u3.exit(), fmi3Error);
        assert!(u3.log.last().contains(
            "illegal call sequence: not allowed in state StepMode (allowed in: InitializationMode)"
        ));
        assert_eq!(u3.enter(None, 0.0, None), fmi3Error);
        // A corrupted state.
        let mut bad = before.clone();
        let n = bad.len();
        bad[n - 3] ^= 0x40;
        assert_eq!(u3.restore(&bad), fmi3Error);
        assert!(
            u3.log.last().contains("checksum mismatch"),
            "{}",
            u3.log.last()
        );
    }
    assert_eq!(snapshot(&u3), before, "a refused call changed the instance");
    // Both continue identically.
    assert_eq!(u2.step(0.02, 1e-3), fmi2OK);
    assert_eq!(u3.step(0.02, 1e-3).status, fmi3OK);
    assert_eq!(bits(&u2.outputs()), bits(&u3.get(&OUTPUTS).1));
}

#[test]
fn each_standard_refuses_the_other_standards_states_and_instances() {
    let u2 = Unit::initialised("u2", 1, 30.0, 9000.0);
    let u3 = initialised3(1, 30.0, 9000.0);
    let s2 = u2.serialized();
    let s3 = u3.serialize();
    assert_eq!(u3.restore(&s2), fmi3Error);
    assert!(
        u3.log.last().contains(
            "a state of an FMI 2.0 instance of this FMU; an FMI 3.0 instance cannot restore it"
        ),
        "{}",
        u3.log.last()
    );
    unsafe {
        let mut st: fmi2FMUstate = null_mut();
        let s = fmi2DeSerializeFMUstate(u2.c, s3.as_ptr() as *const fmi2Byte, s3.len(), &mut st);
        assert_eq!(s, fmi2Error);
        assert!(u2
            .sink
            .last()
            .contains("a state of an FMI 3.0 instance of this FMU; an FMI 2.0 instance cannot"));
        // In-memory states: an FMI 3.0 state handed to FMI 2.0, and the other way.
        let mut p3: fmi3FMUState = null_mut();
        assert_eq!((u3.f.fmi3GetFMUState)(u3.c, &mut p3), fmi3OK);
        assert_eq!(fmi2SetFMUstate(u2.c, p3), fmi2Error);
        assert!(u2
            .sink
            .last()
            .contains("is a state of an FMI 3.0 instance (this is an FMI 2.0 instance)"));
        let mut p2: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(u2.c, &mut p2), fmi2OK);
        assert_eq!((u3.f.fmi3SetFMUState)(u3.c, p2), fmi3Error);
        assert!(u3.log.last().contains("is a state of an FMI 2.0 instance"));
        assert_eq!((u3.f.fmi3FreeFMUState)(u3.c, &mut p3), fmi3OK);
        assert_eq!(fmi2FreeFMUstate(u2.c, &mut p2), fmi2OK);
        // An instance of one standard is not a component of the other.
        assert_eq!(fmi2DoStep(u3.c, 0.0, 1e-3, 0), fmi2Error);
        assert_eq!((u3.f.fmi3Terminate)(u2.c), fmi3Error);
        (u3.f.fmi3FreeInstance)(u2.c); // ignored: not an FMI 3.0 instance
        fmi2FreeInstance(u3.c); // ignored
    }
    assert_eq!(u2.step(0.0, 1e-3), fmi2OK);
    assert_eq!(u3.step(0.0, 1e-3).status, fmi3OK);
}

#[test]
fn instantiation_refuses_what_this_fmu_cannot_do_and_logs_why() {
    let f = api::exported_functions3();
    let log = Box::new(fmi3_unit::Log3::default());
    let env = &*log as *const fmi3_unit::Log3 as *mut std::ffi::c_void;
    let name = CString::new("x").unwrap();
    let t = token();
    let guid2 = CString::new(nose_gear_shimmy::fmi::guid()).unwrap();
    let blank = CString::new("  ").unwrap();
    let vr = [2u32];
    unsafe {
        let inst = |name: &CString, tok: &CString, event: bool, nreq: usize| {
            (f.fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                tok.as_ptr(),
                null(),
                false,
                true,
                event,
                false,
                vr.as_ptr(),
                nreq,
                env,
                Some(fmi3_unit::log3),
                None,
            )
        };
        for (n, tok, event, nreq, expected) in [
            (
                &blank,
                &t,
                false,
                0,
                "instanceName is NULL, empty or only white space",
            ),
            (
                &name,
                &guid2,
                false,
                0,
                "does not match this FMU's modelDescription.xml instantiationToken",
            ),
            (
                &name,
                &t,
                true,
                0,
                "eventModeUsed = fmi3True, but this FMU has no Event Mode",
            ),
            (&name, &t, false, 1, "providesIntermediateUpdate = false"),
        ] {
            let c = inst(n, tok, event, nreq);
            assert!(c.is_null(), "{expected}");
            let (status, category, msg) = log.take().pop().unwrap();
            assert_eq!((status, category.as_str()), (fmi3Error, "logStatusError"));
            assert!(msg.contains(expected), "{msg}");
        }
        let me = (f.fmi3InstantiateModelExchange)(
            name.as_ptr(),
            t.as_ptr(),
            null(),
            false,
            true,
            env,
            Some(fmi3_unit::log3),
        );
        assert!(me.is_null());
        assert!(log.last().contains("Co-Simulation only"));
        let se = (f.fmi3InstantiateScheduledExecution)(
            name.as_ptr(),
            t.as_ptr(),
            null(),
            false,
            true,
            env,
            Some(fmi3_unit::log3),
            None,
            None,
            None,
        );
        assert!(se.is_null());
        // FMI 3.0 allows a NULL logger: the instance works and logs nothing.
        let quiet = (f.fmi3InstantiateCoSimulation)(
            name.as_ptr(),
            t.as_ptr(),
            null(),
            false,
            true,
            false,
            true,
            null(),
            0,
            null_mut(),
            None,
            None,
        );
        assert!(!quiet.is_null());
        assert_eq!((f.fmi3EnterEventMode)(quiet), fmi3Error);
        (f.fmi3FreeInstance)(quiet);
        (f.fmi3FreeInstance)(null_mut());
    }
}

#[test]
fn functions_of_what_is_not_provided_return_fmi3error_with_a_logged_reason() {
    let u = initialised3(1, 30.0, 9000.0);
    let f = u.f;
    let c = u.c;
    let mut b = false;
    let mut x = 0.0;
    let mut n = 0usize;
    let vr = [2u32];
    unsafe {
        macro_rules! refused {
            ($call:expr, $expected:expr) => {{
                let status = $call;
                assert_eq!(status, fmi3Error, "{}", $expected);
                assert!(
                    u.log.last().contains($expected),
                    "{}: {}",
                    $expected,
                    u.log.last()
                );
            }};
        }
        refused!((f.fmi3EnterEventMode)(c), "no Event Mode");
        refused!((f.fmi3EnterStepMode)(c), "no Event Mode");
        refused!((f.fmi3EvaluateDiscreteStates)(c), "no Event Mode");
        refused!(
            (f.fmi3UpdateDiscreteStates)(c, &mut b, &mut b, &mut b, &mut b, &mut b, &mut x),
            "no Event Mode"
        );
        refused!(
            (f.fmi3EnterConfigurationMode)(c),
            "no structural parameters"
        );
        refused!((f.fmi3ExitConfigurationMode)(c), "no structural parameters");
        let seed = [1.0];
        refused!(
            (f.fmi3GetDirectionalDerivative)(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                seed.as_ptr(),
                1,
                &mut x,
                1
            ),
            "providesDirectionalDerivatives = false"
        );
        refused!(
            (f.fmi3GetAdjointDerivative)(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                seed.as_ptr(),
                1,
                &mut x,
                1
            ),
            "providesAdjointDerivatives = false"
        );
        refused!((f.fmi3EnterContinuousTimeMode)(c), "Model Exchange");
        refused!((f.fmi3SetTime)(c, 1.0), "Model Exchange");
        refused!(
            (f.fmi3GetNumberOfContinuousStates)(c, &mut n),
            "Model Exchange"
        );
        refused!((f.fmi3GetContinuousStates)(c, &mut x, 1), "Model Exchange");
        refused!(
            (f.fmi3CompletedIntegratorStep)(c, false, &mut b, &mut b),
            "Model Exchange"
        );
        refused!(
            (f.fmi3ActivateModelPartition)(c, 0, 0.0),
            "Scheduled Execution"
        );
        refused!(
            (f.fmi3GetClock)(c, vr.as_ptr(), 1, &mut b),
            "this FMU has no Clock variables"
        );
        let mut q = 0;
        refused!(
            (f.fmi3GetIntervalDecimal)(c, vr.as_ptr(), 1, &mut x, &mut q),
            "no Clock variables"
        );
    }
    // None of it changed the instance: it still steps.
    assert_eq!(u.step(0.0, 1e-3).status, fmi3OK);
}

#[test]
fn a_step_that_cannot_be_completed_returns_fmi3error_with_last_successful_time() {
    // b2 = -1e12: finite-time blow-up; the DoStep work budget ends the step.
    let u = Unit3::gear(true);
    assert_eq!(u.enter(None, 0.0, None), fmi3OK);
    assert_eq!(u.set(&[114], &[-1e12]), fmi3OK);
    assert_eq!(u.exit(), fmi3OK);
    let before = u.serialize();
    let r = u.step(0.0, 1e-3);
    assert_eq!(r.status, fmi3Error);
    assert!(r.terminate && !r.early_return && !r.event_handling_needed);
    assert!(r.last_successful_time >= 0.0 && r.last_successful_time < 1e-3);
    let msg = u.log.last();
    assert!(msg.contains("could not be completed"), "{msg}");
    assert!(msg.contains("lastSuccessfulTime ="), "{msg}");
    // After it: outputs readable, no further step, terminate allowed; a saved state
    // brings the instance back to step mode.
    assert_eq!(u.get(&OUTPUTS).0, fmi3OK);
    assert_eq!(u.step(r.last_successful_time, 1e-3).status, fmi3Error);
    assert_eq!(u.restore(&before), fmi3OK);
    assert_eq!(u.get(&[TIME]).1[0], 0.0);
    assert_eq!(unsafe { (u.f.fmi3Terminate)(u.c) }, fmi3OK);
}

#[test]
fn logging_follows_fmi3_rules() {
    let u = Unit3::gear(false);
    // loggingOn = false: nothing, not even errors.
    assert_eq!(u.set(&[V], &[-1.0]), fmi3Error);
    assert!(u.log.take().is_empty());
    let names = [CString::new("logStatusError").unwrap()];
    let ptrs: Vec<fmi3String> = names.iter().map(|n| n.as_ptr()).collect();
    unsafe {
        assert_eq!(
            (u.f.fmi3SetDebugLogging)(u.c, true, 1, ptrs.as_ptr()),
            fmi3OK
        );
    }
    assert_eq!(u.set(&[V], &[-1.0]), fmi3Error);
    let m = u.log.take();
    assert_eq!(m.len(), 1);
    assert_eq!((m[0].0, m[0].1.as_str()), (fmi3Error, "logStatusError"));
    // Events stay off (only the named category was switched on).
    assert_eq!(u.enter(None, 0.0, None), fmi3OK);
    assert!(u.log.take().is_empty());
    unsafe {
        let bad = [CString::new("logNothing").unwrap()];
        let p: Vec<fmi3String> = bad.iter().map(|n| n.as_ptr()).collect();
        assert_eq!(
            (u.f.fmi3SetDebugLogging)(u.c, true, 1, p.as_ptr()),
            fmi3Error
        );
        assert!(u.log.last().contains("unknown log category 'logNothing'"));
    }
}

// ---------------------------------------------------------------------------------------
// fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies, judged against the
// <ModelStructure> of the FMI 3.0 model description, read here with a scanner of its own
// (and cross-checked against the committed FMI 2.0 model description, which another
// code path writes and `tests/fmu_model_description.rs` keeps up to date).
// ---------------------------------------------------------------------------------------

/// The attribute text of every `<tag ...>` element of `xml`.
fn element_heads<'a>(xml: &'a str, tag: &str) -> Vec<&'a str> {
    xml.split(&format!("<{tag} "))
        .skip(1)
        .map(|rest| rest.split('>').next().unwrap_or(""))
        .collect()
}

/// Attribute `name` of an element head (None: absent).
fn attribute(head: &str, name: &str) -> Option<String> {
    // A space before every attribute, the first one too.
    format!(" {head}")
        .split(&format!(" {name}=\""))
        .nth(1)
        .and_then(|s| s.split('"').next())
        .map(str::to_string)
}

/// What `<ModelStructure>` declares for one dependent: its value reference and, for
/// each known it depends on, the known's value reference and kind, in document order.
#[derive(Debug, Clone, PartialEq)]
struct Declared {
    vr: u32,
    dependencies: Vec<(u32, fmi3DependencyKind)>,
}

fn kind_code(name: &str) -> fmi3DependencyKind {
    match name {
        "independent" => 0,
        "constant" => 1,
        "fixed" => 2,
        "tunable" => 3,
        "discrete" => 4,
        "dependent" => 5,
        other => panic!("dependenciesKind '{other}' is not an fmi3DependencyKind"),
    }
}

/// One `<Output>` or `<InitialUnknown>` (FMI 3.0) or `<Unknown>` (FMI 2.0) element:
/// `vr` maps what the element names (FMI 2.0: 1-based indices) to value references.
fn declared(head: &str, key: &str, vr: &dyn Fn(&str) -> u32) -> Declared {
    let dependent = vr(&attribute(head, key).expect("the element names its variable"));
    // An absent `dependencies` would mean "depends on every known": this FMU always
    // lists them (possibly none).
    let list = attribute(head, "dependencies")
        .unwrap_or_else(|| panic!("{head}: no dependencies attribute"));
    let knowns: Vec<u32> = list.split_whitespace().map(vr).collect();
    // No dependenciesKind: "no particular structure", that is fmi3Dependent.
    let kinds: Vec<fmi3DependencyKind> = match attribute(head, "dependenciesKind") {
        Some(k) => k.split_whitespace().map(kind_code).collect(),
        None => vec![fmi3Dependent; knowns.len()],
    };
    assert_eq!(kinds.len(), knowns.len(), "{head}");
    Declared {
        vr: dependent,
        dependencies: knowns.into_iter().zip(kinds).collect(),
    }
}

/// The FMI 3.0 model description's <ModelStructure>: (Outputs, InitialUnknowns).
fn model_structure3(xml: &str) -> (Vec<Declared>, Vec<Declared>) {
    let structure = xml
        .split("<ModelStructure>")
        .nth(1)
        .expect("a <ModelStructure>");
    let vr = |s: &str| s.parse::<u32>().unwrap_or_else(|_| panic!("vr '{s}'"));
    let list = |tag: &str| -> Vec<Declared> {
        element_heads(structure, tag)
            .into_iter()
            .map(|h| declared(h, "valueReference", &vr))
            .collect()
    };
    (list("Output"), list("InitialUnknown"))
}

/// The FMI 2.0 model description's <ModelStructure> with value references for indices.
fn model_structure2(xml: &str) -> (Vec<Declared>, Vec<Declared>) {
    let vrs: Vec<String> = element_heads(xml, "ScalarVariable")
        .into_iter()
        .map(|h| attribute(h, "valueReference").expect("valueReference"))
        .collect();
    let vr = |index: &str| {
        let i: usize = index.parse().unwrap_or_else(|_| panic!("index '{index}'"));
        vrs[i - 1].parse::<u32>().unwrap()
    };
    let structure = xml
        .split("<ModelStructure>")
        .nth(1)
        .expect("ModelStructure");
    let (outputs, initial) = structure
        .split_once("<InitialUnknowns>")
        .expect("<InitialUnknowns>");
    let list = |part: &str| -> Vec<Declared> {
        element_heads(part, "Unknown")
            .into_iter()
            .map(|h| declared(h, "index", &vr))
            .collect()
    };
    (list(outputs), list(initial))
}

/// Every value reference of the FMI 3.0 model description's variables.
fn variables3(xml: &str) -> Vec<u32> {
    let mut vrs: Vec<u32> = ["Float64", "Int32"]
        .iter()
        .flat_map(|tag| element_heads(xml, tag))
        .map(|h| attribute(h, "valueReference").unwrap().parse().unwrap())
        .collect();
    vrs.sort_unstable();
    vrs
}

/// `list` with each dependent's knowns sorted: for comparing two standards' lists.
fn sorted(list: &[Declared]) -> Vec<Declared> {
    list.iter()
        .map(|d| {
            let mut d = d.clone();
            d.dependencies.sort_unstable();
            d
        })
        .collect()
}

/// What the two functions answer for `vr`, the way an importer asks: the number, then
/// buffers of that size. Nothing may be logged; element indices are 0 (scalars).
fn answered(u: &Unit3, vr: u32) -> Vec<(u32, fmi3DependencyKind)> {
    u.log.take();
    let mut n = usize::MAX;
    let s = unsafe { (u.f.fmi3GetNumberOfVariableDependencies)(u.c, vr, &mut n) };
    assert_eq!(s, fmi3OK, "vr {vr}: {}", u.log.last());
    let mut of_dependent = vec![usize::MAX; n];
    let mut knowns = vec![u32::MAX; n];
    let mut of_knowns = vec![usize::MAX; n];
    let mut kinds = vec![-1; n];
    let s = unsafe {
        (u.f.fmi3GetVariableDependencies)(
            u.c,
            vr,
            of_dependent.as_mut_ptr(),
            knowns.as_mut_ptr(),
            of_knowns.as_mut_ptr(),
            kinds.as_mut_ptr(),
            n,
        )
    };
    assert_eq!(s, fmi3OK, "vr {vr}: {}", u.log.last());
    assert!(u.log.take().is_empty(), "vr {vr}: a successful call logged");
    assert!(
        of_dependent.iter().all(|&i| i == 0),
        "vr {vr}: {of_dependent:?}"
    );
    assert!(of_knowns.iter().all(|&i| i == 0), "vr {vr}: {of_knowns:?}");
    knowns.into_iter().zip(kinds).collect()
}

/// Calls `call`, which must be refused with fmi3Error and exactly one logged error
/// containing `expected`; returns that message.
fn refused_once(
    u: &Unit3,
    what: &str,
    expected: &str,
    call: impl FnOnce() -> fmi3Status,
) -> String {
    u.log.take();
    assert_eq!(call(), fmi3Error, "{what}");
    let log = u.log.take();
    assert_eq!(log.len(), 1, "{what}: {log:?}");
    let (status, category, message) = &log[0];
    assert_eq!(
        (*status, category.as_str()),
        (fmi3Error, "logStatusError"),
        "{what}"
    );
    assert!(message.contains(expected), "{what}: {message}");
    message.clone()
}

/// Both functions for `vr`, each refused with one message containing `expected`, and
/// nothing written; returns the messages.
fn both_refused(u: &Unit3, vr: u32, expected: &str) -> [String; 2] {
    let mut n = 7usize;
    let first = refused_once(u, &format!("number of vr {vr}"), expected, || unsafe {
        (u.f.fmi3GetNumberOfVariableDependencies)(u.c, vr, &mut n)
    });
    assert_eq!(n, 7, "vr {vr}: nDependencies written by a refused call");
    let (mut e, mut k, mut ek, mut kind) = ([9usize; 40], [9u32; 40], [9usize; 40], [9; 40]);
    let second = refused_once(
        u,
        &format!("dependencies of vr {vr}"),
        expected,
        || unsafe {
            (u.f.fmi3GetVariableDependencies)(
                u.c,
                vr,
                e.as_mut_ptr(),
                k.as_mut_ptr(),
                ek.as_mut_ptr(),
                kind.as_mut_ptr(),
                40,
            )
        },
    );
    assert!(e.iter().chain(&ek).all(|&x| x == 9) && k.iter().all(|&x| x == 9));
    assert!(kind.iter().all(|&x| x == 9), "a refused call wrote");
    [first, second]
}

/// In the instance's current state, every dependent of `list` is answered with what
/// `list` declares, in its order; every other variable is not a dependent, and an
/// unknown reference is unknown.
fn answers_are(u: &Unit3, list: &[Declared], all: &[u32], state: &str) {
    assert!(!list.is_empty());
    for d in list {
        assert_eq!(answered(u, d.vr), d.dependencies, "{state}: vr {}", d.vr);
    }
    for &vr in all.iter().filter(|&&vr| list.iter().all(|d| d.vr != vr)) {
        for m in both_refused(u, vr, &format!("(vr {vr}) ")) {
            assert!(
                m.contains(&format!("not a dependent: in state {state},")),
                "{state}: vr {vr}: {m}"
            );
        }
    }
    for vr in [18, 99, 4242, u32::MAX] {
        both_refused(u, vr, &format!("unknown value reference {vr}"));
    }
}

/// The gear's FMI 3.0 <ModelStructure> (checked against the committed FMI 2.0 one) and
/// every value reference of its variables.
fn gear_structure() -> (Vec<Declared>, Vec<Declared>, Vec<u32>) {
    let xml = nose_gear_shimmy::fmi::model_description_xml_fmi3().unwrap();
    let (outputs, initial) = model_structure3(&xml);
    let committed = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("modelDescription/modelDescription.xml"),
    )
    .expect("the committed FMI 2.0 model description");
    let (outputs2, initial2) = model_structure2(&committed);
    assert_eq!(
        sorted(&outputs),
        sorted(&outputs2),
        "Outputs: FMI 3.0 vs FMI 2.0"
    );
    assert_eq!(
        sorted(&initial),
        sorted(&initial2),
        "InitialUnknowns: FMI 3.0 vs FMI 2.0"
    );
    // Not trivial: some outputs depend on inputs directly, all on parameters at the start.
    assert!(outputs.iter().any(|d| d.dependencies.len() >= 2));
    assert!(outputs.iter().any(|d| d.dependencies.is_empty()));
    assert!(initial.iter().any(|d| d.dependencies.len() >= 10));
    (outputs, initial, variables3(&xml))
}

#[test]
fn variable_dependencies_are_the_model_structures_in_every_state() {
    let (outputs, initial, all) = gear_structure();
    assert!(all.contains(&TIME) && all.contains(&DER_V) && all.contains(&DER_FZ));
    let u = Unit3::gear(true);
    // Before fmi3ExitInitializationMode: the initial dependencies.
    answers_are(&u, &initial, &all, "Instantiated");
    assert_eq!(u.enter(None, 0.0, None), fmi3OK);
    answers_are(&u, &initial, &all, "InitializationMode");
    let at_initialization = u.serialize();
    // The declared dependencies hold whatever the tyre model (they are the union).
    for tyre in [1, 3] {
        assert_eq!(u.set_int(&[TYRE_MODEL], &[tyre]), fmi3OK);
        answers_are(&u, &initial, &all, "InitializationMode");
    }
    assert_eq!(u.set(&[V, FZ], &[30.0, 9000.0]), fmi3OK);
    assert_eq!(u.exit(), fmi3OK, "{}", u.log.last());
    // After it: the runtime dependencies (ModelStructure/Output).
    answers_are(&u, &outputs, &all, "StepMode");
    for k in 0..10 {
        assert_eq!(u.step(k as f64 * 1e-3, 1e-3).status, fmi3OK);
    }
    answers_are(&u, &outputs, &all, "StepMode");
    // A state saved in Initialization Mode answers as Initialization Mode does.
    let in_step_mode = u.serialize();
    assert_eq!(u.restore(&at_initialization), fmi3OK);
    answers_are(&u, &initial, &all, "InitializationMode");
    assert_eq!(u.restore(&in_step_mode), fmi3OK);
    answers_are(&u, &outputs, &all, "StepMode");
    assert_eq!(unsafe { (u.f.fmi3Terminate)(u.c) }, fmi3OK);
    answers_are(&u, &outputs, &all, "Terminated");
    assert_eq!(unsafe { (u.f.fmi3Reset)(u.c) }, fmi3OK);
    answers_are(&u, &initial, &all, "Instantiated");
    // After a step that could not be completed (b2 = -1e12: finite-time blow-up).
    assert_eq!(u.enter(None, 0.0, None), fmi3OK);
    assert_eq!(u.set(&[114], &[-1e12]), fmi3OK);
    assert_eq!(u.exit(), fmi3OK);
    assert_eq!(u.step(0.0, 1e-3).status, fmi3Error);
    answers_are(&u, &outputs, &all, "StepFailed");
}

#[test]
fn variable_dependency_calls_with_bad_arguments_are_refused_with_one_message() {
    let (outputs, initial, _) = gear_structure();
    let u = initialised3(2, 30.0, 9000.0);
    for k in 0..5 {
        assert_eq!(u.step(k as f64 * 1e-3, 1e-3).status, fmi3OK);
    }
    let before = snapshot(&u);
    let d = outputs.iter().max_by_key(|d| d.dependencies.len()).unwrap();
    let (vr, n) = (d.vr, d.dependencies.len());
    assert!(n >= 2);
    let f = u.f;
    let c = u.c;
    let (mut e, mut k, mut ek, mut kind) = ([7usize; 8], [7u32; 8], [7usize; 8], [7; 8]);
    let untouched = |e: &[usize], k: &[u32], ek: &[usize], kind: &[i32]| {
        e.iter().chain(ek).all(|&x| x == 7)
            && k.iter().all(|&x| x == 7)
            && kind.iter().all(|&x| x == 7)
    };
    unsafe {
        refused_once(
            &u,
            "NULL nDependencies",
            "argument 'nDependencies' is NULL",
            || (f.fmi3GetNumberOfVariableDependencies)(c, vr, null_mut()),
        );
        // Each buffer NULL in turn, with nDependencies > 0.
        for (i, name) in [
            "elementIndicesOfDependent",
            "independents",
            "elementIndicesOfIndependents",
            "dependencyKinds",
        ]
        .into_iter()
        .enumerate()
        {
            let p = |j: usize, q: *mut usize| if i == j { null_mut() } else { q };
            let ki = if i == 1 { null_mut() } else { k.as_mut_ptr() };
            let kk = if i == 3 {
                null_mut()
            } else {
                kind.as_mut_ptr()
            };
            refused_once(
                &u,
                name,
                &format!("argument '{name}' is NULL but nDependencies = {n}"),
                || {
                    (f.fmi3GetVariableDependencies)(
                        c,
                        vr,
                        p(0, e.as_mut_ptr()),
                        ki,
                        p(2, ek.as_mut_ptr()),
                        kk,
                        n,
                    )
                },
            );
            assert!(
                untouched(&e, &k, &ek, &kind),
                "{name}: a refused call wrote"
            );
        }
        // nDependencies too small: refused, nothing written.
        for small in [n - 1, 0] {
            refused_once(
                &u,
                "too small",
                &format!("nDependencies = {small} is too small: variable"),
                || {
                    (f.fmi3GetVariableDependencies)(
                        c,
                        vr,
                        e.as_mut_ptr(),
                        k.as_mut_ptr(),
                        ek.as_mut_ptr(),
                        kind.as_mut_ptr(),
                        small,
                    )
                },
            );
            assert!(untouched(&e, &k, &ek, &kind), "a refused call wrote");
        }
        // With no buffers at all and nDependencies = 0 the call is refused the same way.
        refused_once(&u, "0, NULL", "nDependencies = 0 is too small", || {
            (f.fmi3GetVariableDependencies)(
                c,
                vr,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            )
        });
        // A larger buffer: the n entries are written, the rest left alone.
        assert_eq!(
            (f.fmi3GetVariableDependencies)(
                c,
                vr,
                e.as_mut_ptr(),
                k.as_mut_ptr(),
                ek.as_mut_ptr(),
                kind.as_mut_ptr(),
                8
            ),
            fmi3OK
        );
        let written: Vec<(u32, i32)> = k[..n]
            .iter()
            .copied()
            .zip(kind[..n].iter().copied())
            .collect();
        assert_eq!(written, d.dependencies);
        assert!(e[..n].iter().chain(&ek[..n]).all(|&x| x == 0));
        assert!(untouched(&e[n..], &k[n..], &ek[n..], &kind[n..]));
        // A dependent without dependencies: nDependencies = 0 and NULL buffers are fine.
        let none = outputs.iter().find(|d| d.dependencies.is_empty()).unwrap();
        assert_eq!(
            (f.fmi3GetVariableDependencies)(
                c,
                none.vr,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0
            ),
            fmi3OK
        );
        // Unknown references and variables that are not dependents.
        both_refused(&u, 4242, "unknown value reference 4242");
        both_refused(
            &u,
            V,
            "variable 'V' (vr 0) is an input, not a dependent: in state StepMode",
        );
        both_refused(
            &u,
            TYRE_MODEL,
            "variable 'tyreModel' (vr 100) is a parameter, not a dependent",
        );
        both_refused(
            &u,
            TIME,
            "variable 'time' (vr 1000) is the independent variable, not a dependent",
        );
        both_refused(
            &u,
            DER_FZ,
            "variable 'der(Fz)' (vr 1002) is an input, not a dependent",
        );
        // Not an instance, or an FMI 2.0 one: refused (nothing to log to).
        let u2 = Unit::initialised("u2", 2, 30.0, 9000.0);
        let mut m = 5usize;
        assert_eq!(
            (f.fmi3GetNumberOfVariableDependencies)(null_mut(), vr, &mut m),
            fmi3Error
        );
        assert_eq!(
            (f.fmi3GetNumberOfVariableDependencies)(u2.c, vr, &mut m),
            fmi3Error
        );
        assert_eq!(m, 5);
    }
    assert_eq!(
        snapshot(&u),
        before,
        "a dependency call changed the instance"
    );
    // The same checks in Initialization Mode, against the initial unknowns.
    let v = Unit3::gear(true);
    assert_eq!(v.enter(None, 0.0, None), fmi3OK);
    let d = initial.iter().max_by_key(|d| d.dependencies.len()).unwrap();
    let m = d.dependencies.len();
    refused_once(
        &v,
        "too small in Initialization Mode",
        &format!(
            "nDependencies = {} is too small: variable '{}' (vr {}) has {m} dependencies now (ModelStructure/InitialUnknown",
            m - 1,
            nose_gear_shimmy::fmi::gear::lookup(d.vr).unwrap().name,
            d.vr
        ),
        || unsafe {
            (v.f.fmi3GetVariableDependencies)(
                v.c,
                d.vr,
                e.as_mut_ptr(),
                k.as_mut_ptr(),
                ek.as_mut_ptr(),
                kind.as_mut_ptr(),
                m - 1,
            )
        },
    );
    both_refused(&v, FZ, "variable 'Fz' (vr 1) is an input, not a dependent: in state InitializationMode, before fmi3ExitInitializationMode");
    // The instance and the importer carry on.
    assert_eq!(answered(&u, vr), d_of(&outputs, vr));
    assert_eq!(u.step(5e-3, 1e-3).status, fmi3OK);
}

fn d_of(list: &[Declared], vr: u32) -> Vec<(u32, fmi3DependencyKind)> {
    list.iter()
        .find(|d| d.vr == vr)
        .unwrap()
        .dependencies
        .clone()
}

/// FMU state `bytes` with its state-machine state replaced by `code` (checksum redone).
fn with_state_code(mut bytes: Vec<u8>, code: u8) -> Vec<u8> {
    let header = nose_gear_shimmy::fmi::fmu_state::HEADER_LEN;
    bytes[header] = code;
    // FNV-1a 64 with its standard offset basis, as the envelope's checksum is.
    let sum = nose_gear_shimmy::fmi::variables::fnv1a64(0xcbf2_9ce4_8422_2325, &bytes[header..]);
    bytes[16..24].copy_from_slice(&sum.to_le_bytes());
    bytes
}

#[test]
fn variable_dependencies_are_refused_in_a_state_that_does_not_allow_them() {
    let (outputs, _, _) = gear_structure();
    let u = initialised3(2, 30.0, 9000.0);
    let good = u.serialize();
    // An FMU state holding the state-machine state Error (6): the FMU restores it, and
    // the dependency functions are not allowed there.
    assert_eq!(
        u.restore(&with_state_code(good.clone(), 6)),
        fmi3OK,
        "{}",
        u.log.last()
    );
    both_refused(
        &u,
        outputs[0].vr,
        "illegal call sequence: not allowed in state Error (allowed in: Instantiated, InitializationMode, StepMode, StepFailed, Terminated)",
    );
    // Restoring a good state brings the answers back.
    assert_eq!(u.restore(&good), fmi3OK);
    assert_eq!(answered(&u, outputs[0].vr), outputs[0].dependencies);
}

#[path = "support/oscillator.rs"]
mod oscillator;

#[test]
fn variable_dependencies_are_the_layers_for_any_model() {
    use nose_gear_shimmy::fmi::glue3::{instantiation_token, Fmi3Functions};
    use oscillator::Oscillator;
    let xml =
        nose_gear_shimmy::fmi::fmi3::model_description::model_description_xml_of::<Oscillator>()
            .unwrap();
    let (outputs, initial) = model_structure3(&xml);
    let all = variables3(&xml);
    // a depends directly on F; at the start on F and the parameters it is computed from.
    let a = |list: &[Declared]| d_of(list, oscillator::A).len();
    assert_eq!((a(&outputs), a(&initial)), (1, 6));
    let token = CString::new(instantiation_token::<Oscillator>()).unwrap();
    let u = Unit3::new(Fmi3Functions::of::<Oscillator>(), &token, true).expect("instantiated");
    answers_are(&u, &initial, &all, "Instantiated");
    assert_eq!(u.enter(None, 0.0, None), fmi3OK);
    answers_are(&u, &initial, &all, "InitializationMode");
    assert_eq!(u.exit(), fmi3OK, "{}", u.log.last());
    answers_are(&u, &outputs, &all, "StepMode");
    assert_eq!(u.step(0.0, 1e-2).status, fmi3OK);
    answers_are(&u, &outputs, &all, "StepMode");
}
