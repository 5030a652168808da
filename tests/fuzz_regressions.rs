//! Regression tests for the defects the reliability campaign found (see
//! docs/reliability.md). Each reproduces the original failure through the C API.

mod reliability_support;

use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use reliability_support::*;

/// Defect 1 (fuzz seed 1000475): the load input had no upper bound, and with the
/// Somieski tyre `cFalpha·Fz` overflowed to inf for Fz ≳ 1e307, giving NaN side force,
/// aligning moment and swivel moment (inf·0) from a call that returned fmi2OK.
#[test]
fn a_huge_load_is_refused_instead_of_giving_nan_outputs() {
    for tyre in [1, 2] {
        let u = Unit::initialised("load", tyre, 30.0, 9000.0);
        for fz in [f64::MAX, 1e308, 1e307, 1.0000001e7] {
            let s = unsafe { fmi2SetReal(u.c, &FZ, 1, &fz) };
            assert_eq!(s, fmi2Error, "Fz = {fz:e} accepted (tyre {tyre})");
            assert!(u.sink.last().contains("Fz"), "{}", u.sink.last());
        }
        let mut kept = 0.0;
        unsafe { fmi2GetReal(u.c, &FZ, 1, &mut kept) };
        assert_eq!(kept, 9000.0);
        u.set_inputs(30.0, 1e7);
        assert!(u.outputs().iter().all(|x| x.is_finite()));
        assert_eq!(u.step(0.0, 0.01), fmi2OK);
        assert!(u.outputs().iter().all(|x| x.is_finite()));
    }
}

fn vr(name: &str) -> u32 {
    nose_gear_shimmy::fmi::variables::by_name(name).unwrap().vr
}

/// A Somieski run whose slip angle is inside ±alphaM (default 10°) after a few steps.
fn somieski_inside_alpha_m() -> (Unit, f64) {
    let u = Unit::initialised("alphaM", 1, 3.0, 9000.0);
    let mut t = 0.0;
    for _ in 0..3 {
        assert_eq!(u.step(t, 0.001), fmi2OK);
        t += 0.001;
    }
    let alpha = u.outputs()[3];
    assert!(alpha != 0.0 && alpha.abs() < 0.01, "alpha = {alpha}");
    (u, t)
}

/// Defect 3 (fuzz seed 2000634): changing the tunable threshold alphaM (or alphaF)
/// between steps did not move the Somieski tyre to the branch the state is on. With
/// alphaM below the current slip angle the aligning moment kept the "inside" law
/// sin(π·α/alphaM) — the wrong law (and NaN for a denormal alphaM, which defect 9 now
/// also excludes); every following step could be discarded.
#[test]
fn a_tunable_threshold_change_moves_the_tyre_to_the_right_branch() {
    let (u, t) = somieski_inside_alpha_m();
    let alpha_m = 1e-4; // the smallest admissible value, below the slip angle
    assert!(u.outputs()[3].abs() > alpha_m);
    assert_eq!(
        unsafe { fmi2SetReal(u.c, &vr("alphaM"), 1, &alpha_m) },
        fmi2OK
    );
    let o = u.outputs();
    assert!(o.iter().all(|x| x.is_finite()), "{o:?}");
    assert_eq!(o[5], 0.0, "Mz outside ±alphaM is 0: {o:?}");
    assert_eq!(u.step(t, 0.001), fmi2OK, "{}", u.sink.last());
    assert!(u.outputs().iter().all(|x| x.is_finite()));
}

/// Defect 3b (same seed): a serialized state whose values are each valid but together
/// give non-finite outputs was accepted once its checksum was repaired (there: a tiny
/// alphaM with the tyre on the "inside" branch). The decoder now refuses any state whose
/// outputs are not finite; here a finite but huge yaw rate (1e308 rad/s, no per-value
/// bound) makes the damping moment overflow.
#[test]
fn a_consistent_checksum_does_not_make_an_inconsistent_state_acceptable() {
    let (u, _) = somieski_inside_alpha_m();
    let mut bytes = u.serialized();
    let psi_dot = u.outputs()[1];
    assert!(psi_dot != 0.0);
    let needle = psi_dot.to_le_bytes();
    let hits: Vec<usize> = (24..bytes.len() - 8)
        .filter(|&i| bytes[i..i + 8] == needle)
        .collect();
    assert!(!hits.is_empty());
    for &at in &hits {
        bytes[at..at + 8].copy_from_slice(&1e308f64.to_le_bytes());
    }
    let sum = nose_gear_shimmy::fmi::variables::fnv1a64(0xcbf2_9ce4_8422_2325, &bytes[24..]);
    bytes[16..24].copy_from_slice(&sum.to_le_bytes());
    let before = u.serialized();
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let s = unsafe {
        fmi2DeSerializeFMUstate(u.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut st)
    };
    assert_eq!(s, fmi2Error, "inconsistent state accepted");
    assert!(st.is_null());
    assert!(u.sink.last().contains("not finite"), "{}", u.sink.last());
    assert_eq!(u.serialized(), before);
}

/// Defect 4 (memcheck of the fuzz harness): an FMU-state or component pointer that is
/// not one of this FMU's was validated by reading a magic number that Rust's struct
/// layout had placed at byte 600 (state) or 688 (instance): for a smaller foreign object
/// that check itself read out of bounds (valgrind: "Invalid read of size 8"). With the
/// magic at offset 0 only the first 8 bytes are read. This test is meaningful under
/// valgrind (tests/memcheck.sh runs it there); natively it checks the refusals.
#[test]
fn foreign_pointers_are_refused_reading_only_their_first_word() {
    let u = Unit::initialised("foreign", 2, 30.0, 9000.0);
    let foreign: Box<u64> = Box::new(0x0123_4567_89ab_cdef);
    let p = &*foreign as *const u64 as *mut std::os::raw::c_void;
    unsafe {
        assert_eq!(fmi2SetFMUstate(u.c, p), fmi2Error);
        let mut n = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(u.c, p, &mut n), fmi2Error);
        let mut slot = p;
        assert_eq!(fmi2GetFMUstate(u.c, &mut slot), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(u.c, &mut slot), fmi2Error);
        assert_eq!(slot, p);
        // A foreign component: refused without touching more than its first word.
        assert_eq!(fmi2Terminate(p), fmi2Error);
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(p, &FZ, 1, &mut v), fmi2Error);
        fmi2FreeInstance(p);
    }
    assert_eq!(*foreign, 0x0123_4567_89ab_cdef);
}

/// Defect 5 (fuzz seed 3000171): with a denormal yaw inertia (Iz = 2.8e-309, then
/// admissible) fmi2GetRealOutputDerivatives returned fmi2OK with d(psiDot)/dt and the
/// damping-moment derivative = inf. Non-finite derivatives are now refused with
/// fmi2Error (nothing written), and since defect 9 such an Iz is refused at fmi2SetReal.
/// At the extreme admissible corner the derivatives are finite.
#[test]
fn output_derivatives_are_finite_or_refused() {
    let u = Unit::new("iz");
    let denormal = 2.781342323134e-309;
    unsafe {
        assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
        assert_eq!(fmi2SetReal(u.c, &vr("Iz"), 1, &denormal), fmi2Error);
        for (name, value) in [
            ("Iz", 1e-6),
            ("b3", 1e12),
            ("psi0", std::f64::consts::FRAC_PI_2),
            ("psiDot0", 1e4),
            ("kappa", 100.0),
            ("vMin", 1e-3),
            ("cFalpha", 1e6),
        ] {
            assert_eq!(fmi2SetReal(u.c, &vr(name), 1, &value), fmi2OK, "{name}");
        }
        assert_eq!(fmi2ExitInitializationMode(u.c), fmi2OK);
        let vrs = OUTPUTS;
        let order = [1; 9];
        let mut d = [7.0; 9];
        let s = fmi2GetRealOutputDerivatives(u.c, vrs.as_ptr(), 9, order.as_ptr(), d.as_mut_ptr());
        match s {
            s if s == fmi2OK => assert!(d.iter().all(|x| x.is_finite()), "{d:?}"),
            _ => {
                assert_eq!(s, fmi2Error);
                assert_eq!(d, [7.0; 9], "nothing written");
                assert!(u.sink.last().contains("(overflow)"), "{}", u.sink.last());
            }
        }
    }
    assert!(u.outputs().iter().all(|x| x.is_finite()));
}

/// Defect 6 (fuzz seed 5001313): after a step that failed on a non-finite derivative
/// (there a then-admissible denormal sigma), the cached derivative k1 = f(t, x) held
/// NaN and was serialized as such; the FMU then refused its own serialized state
/// ("non-finite or inconsistent values"), so an importer could not restore a state it
/// had just saved. The cache is now written only when finite (it is recomputed when
/// absent). Tested on the core (a speed of f64::MAX overflows the derivative there), and through
/// the C API on the failed-step path.
#[test]
fn every_state_the_fmu_serializes_can_be_read_back() {
    use nose_gear_shimmy::codec::{Reader, Writer};
    use nose_gear_shimmy::model::Inputs;
    use nose_gear_shimmy::{Parameters, Simulation};
    let mut sim =
        Simulation::new(Parameters::default(), Inputs::constant(30.0, 9000.0), 0.0).unwrap();
    sim.set_inputs(f64::MAX, 0.0, 9000.0, 0.0);
    assert!(sim.advance_to(0.01).is_err());
    let mut w = Writer::new();
    sim.write_state(&mut w);
    let mut r = Reader::new(&w.bytes);
    assert!(Simulation::read_state(&mut r).is_ok(), "own state refused");

    // Through the C API: a discarded step (speed f64::MAX, admissible), then a round trip.
    let u = Unit::initialised("discard", 1, 30.0, 9000.0);
    u.set_inputs(f64::MAX, 9000.0);
    assert_eq!(u.step(0.0, 0.01), fmi2Discard);
    let bytes = u.serialized();
    let v = Unit::new("copy");
    v.restore(&bytes); // asserts fmi2OK for DeSerialize and SetFMUstate
    assert_eq!(v.serialized(), bytes);
    let mut last = f64::NAN;
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(v.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
    }
    assert!(last.is_finite());
}

/// Defect 7 (fuzz seed 6003063): with a (then admissible) denormal alphaM = 5e-324 the
/// Somieski "inside ±alphaM" band is narrower than any step, so the integrator crosses
/// it with the branch still "inside" at a slip angle just outside; the phase
/// π·α/alphaM overflowed to inf, sin(inf) = NaN, and the aligning moment, the swivel
/// moment and the step went NaN. The law is bounded by c_Malpha·Fz·alphaM/π ≈ 0 there
/// and now evaluates to 0 (tested on the tyre law directly, since defect 9's bounds now
/// refuse such an alphaM at fmi2SetReal); at the smallest admissible alphaM a run
/// through the kink is finite.
#[test]
fn a_tiny_alpha_m_gives_finite_loads_through_the_kink() {
    use nose_gear_shimmy::tyre::{ContactState, Somieski, TyreModel};
    let p = nose_gear_shimmy::Parameters {
        alpha_m: 5e-324,
        ..Default::default()
    };
    let x = ContactState {
        psi: 0.0,
        psi_dot: 0.0,
        y1: 1e-12,
        s: 0.0,
        fz: 9000.0,
    };
    let inside = 0b1010; // above -alphaF and above -alphaM, below +alphaF and +alphaM
    let loads = Somieski::new(&p).loads(&p, &x, inside);
    assert_eq!(loads.mz, 0.0, "{loads:?}");

    let u = Unit::new("alphaM-min");
    let alpha_m = 5e-324;
    let smallest = 1e-4;
    unsafe {
        assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
        assert_eq!(fmi2SetReal(u.c, &vr("alphaM"), 1, &alpha_m), fmi2Error);
        assert_eq!(fmi2SetReal(u.c, &vr("alphaM"), 1, &smallest), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(u.c), fmi2OK);
    }
    let mut t = 0.0;
    for _ in 0..100 {
        let s = u.step(t, 0.01);
        assert_eq!(s, fmi2OK, "t = {t}: {}", u.sink.last());
        t += 0.01;
        let o = u.outputs();
        assert!(o.iter().all(|x| x.is_finite()), "t = {t}: {o:?}");
    }
}

/// Defect 8 (fuzz, state-byte mutation with a repaired checksum): a serialized state
/// claiming the Fatal state was accepted, and fmi2SetFMUstate then put a healthy
/// instance into Fatal (everything but fmi2FreeInstance refused). This FMU never
/// produces such a state (fmi2GetFMUstate is refused in Fatal), so the decoder now
/// refuses it.
#[test]
fn a_serialized_state_cannot_claim_the_fatal_state() {
    let u = Unit::new("fatal");
    let mut bytes = u.serialized(); // Instantiated: no simulation
    bytes[24] = 7; // FmuState::Fatal
    let sum = nose_gear_shimmy::fmi::variables::fnv1a64(0xcbf2_9ce4_8422_2325, &bytes[24..]);
    bytes[16..24].copy_from_slice(&sum.to_le_bytes());
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let s = unsafe {
        fmi2DeSerializeFMUstate(u.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut st)
    };
    assert_eq!(s, fmi2Error, "a Fatal state was accepted");
    assert!(st.is_null());
    // The instance is still usable.
    unsafe {
        assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
    }
}

/// Defect 9 (fuzz seed 7010081): parameters the model divides by had an open lower
/// bound at 0, so denormals were admissible: sigma = 9.9e-317 with y0 = -10 gave the
/// output alpha = y1/sigma = -inf (and Fy = -15708 N, M_s finite) from calls that
/// returned fmi2OK. a, sigma, Iz, alphaF, alphaM and vMin now have lower bounds far below
/// any physical value (1e-4 m, 1e-4 m, 1e-6 kg·m², 1e-4 rad, 1e-4 rad, 1e-3 m/s); the
/// smallest admissible values with the extreme initial state give finite outputs.
#[test]
fn divisor_parameters_have_a_positive_minimum() {
    for (name, tiny, smallest) in [
        ("a", 5e-324, 1e-4),
        ("sigma", 9.946855e-317, 1e-4),
        ("Iz", 1e-300, 1e-6),
        ("alphaF", 5e-324, 1e-4),
        ("alphaM", 5e-324, 1e-4),
        ("vMin", 1e-310, 1e-3),
    ] {
        for tyre in [1, 2] {
            let u = Unit::new("min");
            unsafe {
                assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
                assert_eq!(fmi2SetInteger(u.c, &TYRE_MODEL, 1, &tyre), fmi2OK);
                assert_eq!(fmi2SetReal(u.c, &vr(name), 1, &tiny), fmi2Error, "{name}");
                assert!(u.sink.last().contains(name), "{}", u.sink.last());
                assert_eq!(fmi2SetReal(u.c, &vr(name), 1, &smallest), fmi2OK, "{name}");
                let y0 = -10.0;
                assert_eq!(fmi2SetReal(u.c, &vr("y0"), 1, &y0), fmi2OK);
            }
            let o = u.outputs();
            assert!(o.iter().all(|x| x.is_finite()), "{name} tyre {tyre}: {o:?}");
        }
    }
}
