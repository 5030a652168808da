//! The per-call work ceiling `maxEvaluationsPerStep`: however long a DoStep is, it uses
//! at most that many right-hand-side evaluations, counted, not timed, so where a step
//! stops is the same on every run; in FMI 2.0 (and FMI 3.0 without
//! `earlyReturnAllowed`) the step is then not completed, and in FMI 3.0 with it the
//! step returns early and the next one goes on, to the bits of a run never interrupted.

#![allow(non_upper_case_globals)]

#[path = "support/fmi3_unit.rs"]
mod fmi3_unit;
mod reliability_support;

use fmi3_unit::{token, Unit3};
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::fmi3::types::*;
use nose_gear_shimmy::fmi::gear::{DEFAULT_WORK_CEILING, WORK_CEILING_VR};
use nose_gear_shimmy::fmi::types::*;
use reliability_support::{Unit, FZ, OUTPUTS, TYRE_MODEL, V};

/// About 15 500 evaluations per simulated second at 30 m/s: 10⁵ last about 6 s.
const SMALL_CEILING: f64 = 1e5;

fn last_successful_time(u: &Unit) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetRealStatus(u.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    t
}

fn fmi2_with_ceiling(ceiling: f64) -> Unit {
    let u = Unit::initialised("ceiling", 1, 30.0, 9000.0);
    assert_eq!(
        unsafe { fmi2SetReal(u.c, &WORK_CEILING_VR, 1, &ceiling) },
        fmi2OK
    );
    u
}

#[test]
fn a_long_fmi2_step_stops_at_the_ceiling_at_the_same_point_every_time() {
    let reached: Vec<f64> = [SMALL_CEILING, SMALL_CEILING, 2.0 * SMALL_CEILING]
        .iter()
        .map(|&ceiling| {
            let u = fmi2_with_ceiling(ceiling);
            assert_eq!(u.step(0.0, 100.0), fmi2Discard);
            let message = u.sink.last();
            assert!(message.contains("maxEvaluationsPerStep"), "{message}");
            last_successful_time(&u)
        })
        .collect();
    assert!(reached[0] > 0.0 && reached[0] < 100.0, "{reached:?}");
    assert_eq!(reached[0].to_bits(), reached[1].to_bits());
    // Twice the work goes about twice as far: the ceiling, not the step, bounds it.
    let ratio = reached[2] / reached[0];
    assert!((1.9..2.1).contains(&ratio), "{reached:?}");
}

#[test]
fn the_default_ceiling_leaves_ordinary_long_steps_alone() {
    // 100 s at 30 m/s needs about 1.6·10⁶ evaluations, the ceiling is 4·10⁷.
    let u = Unit::initialised("default", 1, 30.0, 9000.0);
    let mut ceiling = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetReal(u.c, &WORK_CEILING_VR, 1, &mut ceiling) },
        fmi2OK
    );
    assert_eq!(ceiling, DEFAULT_WORK_CEILING);
    assert_eq!(u.step(0.0, 100.0), fmi2OK);
}

fn fmi3_gear(early_return_allowed: bool, ceiling: f64) -> Unit3 {
    let u = Unit3::new_allowing(exported_functions3(), &token(), true, early_return_allowed)
        .expect("instantiated");
    assert_eq!(u.enter(None, 0.0, None), fmi3OK, "{}", u.log.last());
    assert_eq!(u.set_int(&[TYRE_MODEL], &[2]), fmi3OK);
    assert_eq!(
        u.set(&[V, FZ, WORK_CEILING_VR], &[30.0, 9000.0, ceiling]),
        fmi3OK
    );
    assert_eq!(u.exit(), fmi3OK, "{}", u.log.last());
    u
}

#[test]
fn an_fmi3_step_returns_early_and_goes_on_to_the_bits_of_an_uninterrupted_run() {
    let target = 20.0;
    // von Schlippe: its delay memory must carry over the early returns too.
    let u = fmi3_gear(true, SMALL_CEILING);
    let (mut t, mut early_returns) = (0.0, 0);
    let end = loop {
        let r = u.step(t, target - t);
        assert_eq!(r.status, fmi3OK, "{}", u.log.last());
        assert!(!r.terminate && !r.event_handling_needed);
        if !r.early_return {
            // t + (target − t): the target within a rounding unit.
            assert!((r.last_successful_time - target).abs() <= 1e-12 * target);
            break r.last_successful_time;
        }
        assert!(r.last_successful_time > t && r.last_successful_time < target);
        t = r.last_successful_time;
        early_returns += 1;
    };
    assert!(early_returns >= 2, "{early_returns}");
    // One uninterrupted step to the same end.
    let reference = fmi3_gear(false, DEFAULT_WORK_CEILING);
    let r = reference.step(0.0, end);
    assert_eq!(r.status, fmi3OK, "{}", reference.log.last());
    assert!(!r.early_return);
    let (_, a) = reference.get(&OUTPUTS);
    let (_, b) = u.get(&OUTPUTS);
    assert_eq!(
        a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );

    // Without earlyReturnAllowed the same step is not completed.
    let refused = fmi3_gear(false, SMALL_CEILING);
    let r = refused.step(0.0, end);
    assert_eq!(r.status, fmi3Error);
    assert!(r.terminate && !r.early_return);
    assert!(r.last_successful_time > 0.0 && r.last_successful_time < end);
}

#[test]
fn the_ceiling_is_checked_and_kept_in_the_fmu_state() {
    let u = fmi2_with_ceiling(3e5);
    // Out of its range [1e3, 1e15]: refused, the value kept.
    for bad in [10.0, f64::NAN, 1e16] {
        assert_eq!(
            unsafe { fmi2SetReal(u.c, &WORK_CEILING_VR, 1, &bad) },
            fmi2Error
        );
    }
    let bytes = u.serialized();
    let other = Unit::initialised("other", 1, 30.0, 9000.0);
    other.restore(&bytes);
    let mut ceiling = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetReal(other.c, &WORK_CEILING_VR, 1, &mut ceiling) },
        fmi2OK
    );
    assert_eq!(ceiling, 3e5);
}
