//! Regression tests for the defects the reliability campaign found (see
//! docs/reliability.md). Each reproduces the original failure through the C API.

mod reliability_support;

use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::gear;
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
    nose_gear_shimmy::fmi::gear::by_name(name).unwrap().vr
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
        ground_drift: 0.0,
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

/// Defect 10 (docs/reliability.md, the slowest fuzz calls): with extreme but admissible
/// stiffness coefficients the adaptive step collapses, limited only by 5·10⁷ attempted
/// steps per DoStep. Measured for one 1 ms fmi2DoStep without a budget: b2 = -1e12
/// (finite-time blow-up) 1.5–2 s, then fmi2OK with ψ ≈ 10⁶ rad; b2 = -1e12 with the
/// smallest Iz, 35 s, then fmi2Discard; b1 = -1e12 with the smallest Iz (ψ ≈ 3000 rad
/// oscillating at ≈ 10⁹ rad/s) 0.16 s, and 11 s for a 0.1 s step. (b1 = -1e12 with the
/// default Iz is cheap and returns fmi2OK.) Each DoStep now has a budget of
/// right-hand-side evaluations and ends in fmi2Discard when it runs out, with the
/// instance at its last accepted point. The evaluation count, not wall time, is what
/// is checked: deterministic, no timing flakiness.
#[test]
fn a_hopeless_dostep_ends_in_discard_at_its_work_budget() {
    use nose_gear_shimmy::fmi::gear::dostep_evaluation_budget;
    let h = 0.001;
    for (what, extreme) in [
        ("b1", &[("b1", -1e12), ("Iz", 1e-6)][..]),
        ("b2", &[("b2", -1e12)][..]),
    ] {
        for tyre in [1, 2] {
            for during in [false, true] {
                let case = format!("{what} tyre {tyre} during {during}");
                let u = Unit::new("budget");
                let set = |u: &Unit| {
                    for &(name, value) in extreme {
                        let s = unsafe { fmi2SetReal(u.c, &vr(name), 1, &value) };
                        assert_eq!(s, fmi2OK, "{case}: {name}: {}", u.sink.last());
                    }
                };
                unsafe {
                    assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                    assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
                    assert_eq!(fmi2SetInteger(u.c, &TYRE_MODEL, 1, &tyre), fmi2OK);
                    if !during {
                        set(&u);
                    }
                    assert_eq!(fmi2ExitInitializationMode(u.c), fmi2OK);
                }
                // Set before the run, or (tunable) between steps of a normal run.
                let mut t = 0.0;
                if during {
                    for _ in 0..10 {
                        assert_eq!(u.step(t, h), fmi2OK, "{case}");
                        t += h;
                    }
                    set(&u);
                }
                let before = u.serialized();
                let evaluations = |u: &Unit| {
                    let inst = unsafe {
                        &*(u.c as *const nose_gear_shimmy::fmi::instance::Instance<gear::Gear>)
                    };
                    inst.core()
                        .model()
                        .simulation()
                        .unwrap()
                        .stats()
                        .rhs_evaluations
                };
                let used_before = evaluations(&u);

                assert_eq!(u.step(t, h), fmi2Discard, "{case}: {}", u.sink.last());
                let msg = u.sink.last();
                for word in [
                    "work budget",
                    "2000000 right-hand-side evaluations",
                    "0.001 s step",
                    "stiff or extreme parameters",
                    "fmi2LastSuccessfulTime",
                ] {
                    assert!(msg.contains(word), "{case}: no '{word}' in {msg}");
                }
                // It stopped because of the budget, not the attempt limit, and within
                // one attempted step of it (16 evaluations: k1, 12 stages, 3 dense).
                let used = evaluations(&u) - used_before;
                let budget =
                    dostep_evaluation_budget(h, nose_gear_shimmy::fmi::gear::DEFAULT_WORK_CEILING);
                assert_eq!(budget, 2_000_000);
                assert!(
                    (budget..budget + 16).contains(&used),
                    "{case}: {used} evaluations for a budget of {budget}"
                );

                // A consistent state at the last accepted point.
                let o = u.outputs();
                assert!(o.iter().all(|x| x.is_finite()), "{case}: {o:?}");
                let mut last = f64::NAN;
                let mut terminated = fmi2False;
                unsafe {
                    assert_eq!(
                        fmi2GetRealStatus(u.c, fmi2LastSuccessfulTime, &mut last),
                        fmi2OK
                    );
                    assert_eq!(
                        fmi2GetBooleanStatus(u.c, fmi2Terminated, &mut terminated),
                        fmi2OK
                    );
                }
                assert!(t < last && last < t + h, "{case}: last successful {last}");
                assert!(msg.contains(&format!("= {last} s")), "{case}: {msg}");
                assert_eq!(terminated, fmi2True);
                assert_eq!(u.step(t, h), fmi2Error, "{case}: DoStep after Discard");
                assert!(u.sink.last().contains("illegal call sequence"));

                // FMU states may be taken and set after a Discard (every state but
                // Fatal): the failed state round-trips, and the state from before the
                // step lets the importer carry on with sane parameters.
                let failed = u.serialized();
                u.restore(&before);
                for &(name, _) in extreme {
                    let spec = nose_gear_shimmy::params::find_param(name).unwrap();
                    let value = spec.default_value();
                    let s = unsafe { fmi2SetReal(u.c, &vr(name), 1, &value) };
                    assert_eq!(s, fmi2OK, "{case}: {}", u.sink.last());
                }
                assert_eq!(u.step(t, h), fmi2OK, "{case}: {}", u.sink.last());
                assert!(u.outputs().iter().all(|x| x.is_finite()));
                u.restore(&failed);
                let mut again = f64::NAN;
                unsafe {
                    assert_eq!(
                        fmi2GetRealStatus(u.c, fmi2LastSuccessfulTime, &mut again),
                        fmi2OK
                    );
                }
                assert_eq!(again, last, "{case}");
                assert_eq!(u.serialized(), failed, "{case}");

                // Reset works from the failed state, and the instance runs again.
                unsafe {
                    assert_eq!(fmi2Reset(u.c), fmi2OK, "{case}");
                    assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                    assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
                    assert_eq!(fmi2ExitInitializationMode(u.c), fmi2OK);
                }
                assert_eq!(u.step(0.0, h), fmi2OK, "{case}: {}", u.sink.last());
                // (FreeInstance when `u` drops, also from a failed state below.)
                if tyre == 2 {
                    let v = Unit::new("free-failed");
                    v.restore(&failed);
                    drop(v);
                }
            }
        }
    }
}

/// The budget in the simulation core: `advance_to_within` stops once `max_evaluations`
/// right-hand-side evaluations are used (at most one attempted step more), at its last
/// accepted step, reproducibly, and can carry on from there; a budget that suffices
/// gives exactly the run without a budget.
#[test]
fn advance_to_within_stops_at_the_budget_within_one_attempt() {
    use nose_gear_shimmy::integrator::{evaluations_per_step, Method};
    use nose_gear_shimmy::model::Inputs;
    use nose_gear_shimmy::simulation::StepFailure;
    use nose_gear_shimmy::{Parameters, Simulation};
    for method in [Method::DormandPrince853, Method::DormandPrince5] {
        // k1 when it is not cached, the stages, and the 8(5,3) pair's dense output.
        let dense = if method == Method::DormandPrince853 {
            3
        } else {
            0
        };
        let per_attempt = 1 + evaluations_per_step(method) + dense;
        let new = |p: Parameters| {
            let mut sim = Simulation::new(p, Inputs::constant(30.0, 9000.0), 0.0).unwrap();
            sim.set_solver_options(nose_gear_shimmy::simulation::SolverOptions {
                method,
                ..Default::default()
            });
            sim
        };
        let hopeless = Parameters {
            b2: -1e12,
            ..Parameters::default()
        };
        for budget in [0, 1, 1000, 12_345, 200_000] {
            let mut sim = new(hopeless.clone());
            let result = sim.advance_to_within(0.001, budget);
            let Err(StepFailure::EvaluationBudget {
                t,
                t_end,
                evaluations,
                budget: b,
            }) = result
            else {
                panic!("{method:?} budget {budget}: {result:?}");
            };
            let used = sim.stats().rhs_evaluations;
            assert_eq!((b, t_end, evaluations), (budget, 0.001, used));
            assert!(
                budget <= used && used < budget + per_attempt,
                "{method:?}: {used} evaluations for a budget of {budget}"
            );
            assert_eq!(t, sim.time());
            assert!((0.0..0.001).contains(&t));
            assert!(sim.state().iter().all(|v| v.is_finite()));
            let message = result.unwrap_err().to_string();
            assert!(message.contains(&format!("more than {budget} right-hand-side")));
            // Deterministic: the same budget stops at the same point.
            let mut twin = new(hopeless.clone());
            assert!(twin.advance_to_within(0.001, budget).is_err());
            assert_eq!(twin.time().to_bits(), t.to_bits());
            assert_eq!(
                twin.state().map(f64::to_bits),
                sim.state().map(f64::to_bits)
            );
            // The budget counts from each call: a second call gets a fresh one and
            // moves on from where the first stopped.
            if budget >= 1000 {
                assert!(sim.advance_to_within(0.001, budget).is_err());
                assert!(sim.time() > t, "{method:?} budget {budget}");
            }
        }

        // Without a budget, and with exactly the evaluations it needs, the default
        // model gives the same bits.
        let mut free = new(Parameters::default());
        free.advance_to(0.5).unwrap();
        let needed = free.stats().rhs_evaluations;
        let mut tight = new(Parameters::default());
        tight.advance_to_within(0.5, needed).unwrap();
        assert_eq!(tight.stats(), free.stats());
        assert_eq!(
            tight.state().map(f64::to_bits),
            free.state().map(f64::to_bits)
        );
        assert!(new(Parameters::default())
            .advance_to_within(0.5, needed - per_attempt)
            .is_err());
        // Nothing to do needs no budget.
        assert!(tight.advance_to_within(0.5, 0).is_ok());
    }
}

/// The budget never refuses the default model: for communication steps from 1e-5 s to
/// 100 s (the budget's minimum and its per-second part both in play), both tyre models,
/// every DoStep returns fmi2OK, bit-identical to the core without a budget.
#[test]
fn the_work_budget_never_refuses_the_default_model() {
    use nose_gear_shimmy::model::Inputs;
    use nose_gear_shimmy::{Parameters, Simulation, TyreKind};
    for (tyre, kind) in [(1, TyreKind::SOMIESKI), (2, TyreKind::VON_SCHLIPPE)] {
        for (h, steps) in [
            (1e-5, 1000),
            (1e-3, 200),
            (0.02, 50),
            (0.1, 20),
            (1.0, 5),
            (10.0, 2),
            (100.0, 1),
        ] {
            let u = Unit::initialised("default", tyre, 30.0, 9000.0);
            let p = Parameters {
                tyre: kind,
                ..Parameters::default()
            };
            let mut sim = Simulation::new(p, Inputs::constant(30.0, 9000.0), 0.0).unwrap();
            let mut t = 0.0;
            for k in 1..=steps {
                let s = u.step(t, h);
                assert_eq!(s, fmi2OK, "tyre {tyre} h {h} step {k}: {}", u.sink.last());
                t += h;
                sim.advance_to(t).unwrap();
            }
            let psi = u.outputs()[0];
            assert_eq!(
                psi.to_bits(),
                sim.outputs().psi.to_bits(),
                "tyre {tyre} h {h}"
            );
        }
    }
}
