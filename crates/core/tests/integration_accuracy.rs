//! Accuracy of the time integration: convergence order by step halving (with and
//! without kink location), the von Schlippe memory against the exact time delay,
//! the default tolerance against a tight run, and behaviour down to standstill.

use shimmy_core::integrator::Method;
use shimmy_core::model::Inputs;
use shimmy_core::params::{Kinematics, Parameters, TyreKind};
use shimmy_core::simulation::SolverOptions;
use shimmy_core::Simulation;

const LOAD: f64 = 9000.0;

fn params(tyre: TyreKind) -> Parameters {
    Parameters {
        tyre,
        ..Parameters::default()
    }
}

fn final_state(p: &Parameters, speed: f64, t_end: f64, options: SolverOptions) -> [f64; 4] {
    let mut sim = Simulation::new(p.clone(), Inputs::constant(speed, LOAD), 0.0).unwrap();
    sim.set_solver_options(options);
    sim.advance_to(t_end).unwrap();
    sim.state()
}

fn reference(p: &Parameters, speed: f64, t_end: f64) -> [f64; 4] {
    let mut tight = p.clone();
    tight.tolerance = 1e-13;
    final_state(&tight, speed, t_end, SolverOptions::default())
}

fn fixed(h: f64, locate_kinks: bool, method: Method) -> SolverOptions {
    SolverOptions {
        fixed_step: Some(h),
        locate_kinks,
        step_on_breakpoints: true,
        method,
    }
}

fn error(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    // ψ and y₁ relative to their limit-cycle scale; ψ̇ to ω·ψ.
    ((a[0] - b[0]) / 0.1)
        .abs()
        .max(((a[1] - b[1]) / 30.0).abs())
        .max(((a[2] - b[2]) / 0.03).abs())
}

/// Observed order p from errors at h and h/2: e(h)/e(h/2) = 2^p.
fn observed_order(
    p: &Parameters,
    speed: f64,
    t_end: f64,
    h: f64,
    locate_kinks: bool,
    method: Method,
) -> f64 {
    let r = reference(p, speed, t_end);
    let e1 = error(
        &final_state(p, speed, t_end, fixed(h, locate_kinks, method)),
        &r,
    );
    let e2 = error(
        &final_state(p, speed, t_end, fixed(h / 2.0, locate_kinks, method)),
        &r,
    );
    eprintln!("{method:?} at h = {h}: errors {e1:.3e} and {e2:.3e}");
    (e1 / e2).log2()
}

// Fixed-step orders are measured at step sizes where each method's error is in its
// asymptotic range and far above the reference's (tolerance 1e-13).
const FIVE: Method = Method::DormandPrince5;
const EIGHT: Method = Method::DormandPrince853;

#[test]
fn smooth_somieski_run_converges_at_the_order_of_each_method() {
    // 15 m/s from 1°: the slip angle stays inside the linear region, no kinks.
    let p = params(TyreKind::SOMIESKI);
    for (method, h, least) in [(FIVE, 2e-3, 4.6), (EIGHT, 4e-3, 7.3)] {
        let order = observed_order(&p, 15.0, 0.5, h, true, method);
        assert!(order > least, "{method:?}: observed order {order}");
    }
}

#[test]
fn kinks_of_the_somieski_loads_keep_the_order_only_when_located() {
    // 30 m/s: the cycle crosses |α| = α_F about 190 times per second. The order is taken
    // over two halvings (h → h/4): over one, the 8(5,3) errors, which sum the small
    // errors made at each kink, are not yet in the asymptotic range (2 → 1 ms reads
    // 10.3, 1 → 0.5 ms 2.9), and below h/4 they reach the reference's own error.
    let p = params(TyreKind::SOMIESKI);
    let r = reference(&p, 30.0, 1.0);
    let e = |h: f64, located: bool, method: Method| {
        let e = error(&final_state(&p, 30.0, 1.0, fixed(h, located, method)), &r);
        eprintln!("{method:?} at h = {h}, kinks located {located}: error {e:.3e}");
        e
    };
    for (method, h, least) in [(FIVE, 5e-4, 4.3), (EIGHT, 2e-3, 6.0)] {
        let located = (e(h, true, method) / e(h / 4.0, true, method)).log2() / 2.0;
        let ignored = (e(h, false, method) / e(h / 4.0, false, method)).log2() / 2.0;
        assert!(
            located > least,
            "{method:?} with kink location: order {located}"
        );
        assert!(
            ignored < 3.8,
            "{method:?} without kink location the order should drop, got {ignored}"
        );
        let (e_located, e_ignored) = (e(h / 4.0, true, method), e(h / 4.0, false, method));
        assert!(
            e_located * 5.0 < e_ignored,
            "{method:?}: located {e_located} vs ignored {e_ignored}"
        );
    }
}

#[test]
fn von_schlippe_with_distance_memory_converges_at_high_order() {
    for kin in [Kinematics::AsPublished, Kinematics::Consistent] {
        let p = Parameters {
            kinematics: kin,
            ..params(TyreKind::VON_SCHLIPPE)
        };
        for speed in [15.0, 30.0] {
            for (method, h, least) in [(FIVE, 1e-3, 4.0), (EIGHT, 6e-3, 6.5)] {
                let order = observed_order(&p, speed, 0.3, h, true, method);
                assert!(
                    order > least,
                    "{method:?}, {kin:?} at {speed} m/s: order {order}"
                );
            }
        }
    }
}

#[test]
fn delay_kinks_keep_the_order_only_when_stepped_onto() {
    // At 21 m/s the start-up kink comes back every 2a/V = 9.52 ms, off the 1 ms grid.
    let p = params(TyreKind::VON_SCHLIPPE);
    let (speed, t_end) = (21.0, 0.05);
    let r = reference(&p, speed, t_end);
    for (method, h, least) in [(FIVE, 1e-3, 4.5), (EIGHT, 2e-3, 6.5)] {
        let order = |on: bool| {
            let opts = |h: f64| SolverOptions {
                fixed_step: Some(h),
                locate_kinks: true,
                step_on_breakpoints: on,
                method,
            };
            let e1 = error(&final_state(&p, speed, t_end, opts(h)), &r);
            let e2 = error(&final_state(&p, speed, t_end, opts(h / 2.0)), &r);
            eprintln!("{method:?} stepping on kinks {on}: errors {e1:.3e} and {e2:.3e}");
            (e1 / e2).log2()
        };
        let (with, without) = (order(true), order(false));
        eprintln!("{method:?} delay kinks: order {with} stepped onto, {without} ignored");
        assert!(
            with > least,
            "{method:?} stepping onto the kinks: order {with}"
        );
        assert!(
            without < with - 0.6,
            "{method:?} ignoring them: order {without} vs {with}"
        );
    }
}

#[test]
fn von_schlippe_rear_point_is_the_front_point_2a_of_travel_earlier() {
    // At constant V the distance delay 2a is the time delay 2a/V; with V = 25 m/s and
    // samples every 0.1 ms that is exactly 80 samples.
    for kin in [Kinematics::AsPublished, Kinematics::Consistent] {
        let p = Parameters {
            kinematics: kin,
            ..params(TyreKind::VON_SCHLIPPE)
        };
        let speed = 25.0;
        let dt = 1e-4;
        let lag = 80;
        let q = kin.sign();
        let gain_f = p.cvs * (p.a + p.sigma);
        let mut sim = Simulation::new(p.clone(), Inputs::constant(speed, LOAD), 0.0).unwrap();
        let mut front = Vec::new();
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            if k > 0 {
                sim.advance_to(k as f64 * dt).unwrap();
            }
            let o = sim.outputs();
            front.push(o.y + q * (p.e - p.a) * o.psi);
            let rear_deflection = o.fy / gain_f - o.y;
            let delayed_front = if k >= lag { front[k - lag] } else { front[0] };
            let expected = delayed_front - q * (p.e + p.a) * o.psi;
            worst = worst.max((rear_deflection - expected).abs());
        }
        let scale = front.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(
            worst < 1e-7 * scale,
            "{kin:?}: worst mismatch {worst} (scale {scale})"
        );
    }
}

#[test]
fn default_tolerance_keeps_psi_within_a_microradian_at_30_m_s() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = params(tyre);
        let mut tight_p = p.clone();
        tight_p.tolerance = 1e-12;
        let mut normal = Simulation::new(p, Inputs::constant(30.0, LOAD), 0.0).unwrap();
        // The reference is the other Runge–Kutta pair at a tight tolerance, so that an
        // error of the default method cannot hide in its own reference.
        let mut tight = Simulation::new(tight_p, Inputs::constant(30.0, LOAD), 0.0).unwrap();
        assert_eq!(normal.solver_options().method, EIGHT);
        tight.set_solver_options(SolverOptions {
            method: FIVE,
            ..SolverOptions::default()
        });
        let mut worst: f64 = 0.0;
        for k in 1..=2000 {
            let t = k as f64 * 1e-3;
            normal.advance_to(t).unwrap();
            tight.advance_to(t).unwrap();
            worst = worst.max((normal.outputs().psi - tight.outputs().psi).abs());
        }
        eprintln!("{tyre:?}: max |Δψ| = {worst:.2e} rad over 2 s");
        assert!(worst < 1e-6, "{tyre:?}: max |Δψ| = {worst}");
    }
}

fn peak_psi(p: &Parameters, speed: f64, from: f64, to: f64) -> f64 {
    let mut sim = Simulation::new(p.clone(), Inputs::constant(speed, LOAD), 0.0).unwrap();
    let mut peak: f64 = 0.0;
    let dt = 1e-3;
    for k in 1..=((to / dt).round() as usize) {
        let t = k as f64 * dt;
        sim.advance_to(t).unwrap();
        if t >= from {
            peak = peak.max(sim.outputs().psi.abs());
        }
    }
    peak
}

#[test]
fn both_models_damp_at_15_m_s_and_settle_on_a_limit_cycle_at_30_m_s() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = params(tyre);
        assert!(
            peak_psi(&p, 15.0, 2.0, 3.0) < 1e-3 * p.psi0,
            "{tyre:?} not damped at 15 m/s"
        );
        let late = peak_psi(&p, 30.0, 8.0, 10.0);
        let earlier = peak_psi(&p, 30.0, 6.0, 8.0);
        assert!(
            late > 10.0 * p.psi0,
            "{tyre:?}: no limit cycle at 30 m/s ({late} rad)"
        );
        assert!(
            (late - earlier).abs() < 1e-3 * late,
            "{tyre:?}: amplitude still changing"
        );
    }
}

#[test]
fn at_standstill_the_yaw_mode_decays_with_the_regularised_tyre_damping() {
    // With V = 0 the deflection is frozen (ẏ₁ = (e − a)ψ̇ = 0 for e = a) and ψ is a
    // damped oscillator whose decay rate is (c + κa²c_FαF_z/V_min)/(2I_z).
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        for v_min in [2.0, 5.0] {
            let mut p = params(tyre);
            p.v_min = v_min;
            p.psi0 = 1e-3;
            let mut sim = Simulation::new(p.clone(), Inputs::constant(0.0, LOAD), 0.0).unwrap();
            let dt = 1e-5;
            let mut peaks = Vec::new();
            let (mut prev, mut prev2) = (0.0, 0.0);
            for k in 1..=6000 {
                let t = k as f64 * dt;
                sim.advance_to(t).unwrap();
                let rate = sim.outputs().psi_dot.abs();
                if prev > prev2 && prev >= rate {
                    peaks.push((t - dt, prev));
                }
                prev2 = prev;
                prev = rate;
            }
            assert_eq!(sim.outputs().y, 0.0, "{tyre:?}: deflection moved at rest");
            let expected = (p.c + p.kappa * p.a * p.a * p.c_f_alpha * LOAD / v_min) / (2.0 * p.iz);
            let (t0, a0) = peaks[1];
            let (t1, a1) = peaks[peaks.len() - 2];
            let measured = -(a1 / a0).ln() / (t1 - t0);
            assert!(
                (measured - expected).abs() < 0.01 * expected,
                "{tyre:?} vMin {v_min}: decay {measured} vs {expected}"
            );
        }
    }
}

#[test]
fn braking_to_a_stop_and_standing_stays_finite_with_bounded_memory() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = params(tyre);
        let mut sim = Simulation::new(p, Inputs::constant(40.0, LOAD), 0.0).unwrap();
        sim.advance_to(1.0).unwrap();
        // Brake from 40 m/s to rest in 2 s, overshooting zero: the speed is clipped at 0.
        sim.set_inputs(40.0, -25.0, LOAD, 0.0);
        let mut most = 0;
        for k in 1..=400 {
            sim.advance_to(1.0 + k as f64 * 0.01).unwrap();
            most = most.max(sim.memory_len());
            assert!(sim.outputs().psi.is_finite());
        }
        assert_eq!(sim.outputs().speed, 0.0);
        let standing = sim.memory_len();
        sim.advance_to(60.0).unwrap();
        assert!(
            sim.memory_len() <= standing + 2,
            "{tyre:?}: memory grew at rest"
        );
        assert!(most < 5000, "{tyre:?}: memory held {most} segments");
        let o = sim.outputs();
        assert!(o.psi.is_finite() && o.fy.is_finite() && o.mz.is_finite());
    }
}

#[test]
fn any_communication_step_from_1e_5_to_1_s_gives_the_same_answer() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = params(tyre);
        let exact = reference(&p, 30.0, 1.0);
        for step in [1e-5_f64, 1e-3, 0.1, 1.0] {
            let mut sim = Simulation::new(p.clone(), Inputs::constant(30.0, LOAD), 0.0).unwrap();
            let n = (1.0 / step).round() as usize;
            for k in 1..=n {
                sim.advance_to(k as f64 * step).unwrap();
            }
            assert_eq!(sim.time(), 1.0);
            let psi_error = (sim.state()[0] - exact[0]).abs();
            assert!(
                psi_error < 1e-6,
                "{tyre:?}, step {step}: |Δψ| = {psi_error}"
            );
        }
    }
}

#[test]
fn a_ramp_given_as_a_rate_matches_many_small_held_steps() {
    // The same speed ramp 10 → 40 m/s over 1 s, once as an input derivative and once as
    // values held over 0.1 ms steps: the held version converges on the ramp.
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = params(tyre);
        let mut ramp = Simulation::new(p.clone(), Inputs::constant(10.0, LOAD), 0.0).unwrap();
        ramp.set_inputs(10.0, 30.0, LOAD, 0.0);
        ramp.advance_to(1.0).unwrap();
        let mut held = Simulation::new(p.clone(), Inputs::constant(10.0, LOAD), 0.0).unwrap();
        let dt = 1e-4;
        for k in 0..10_000 {
            let t = k as f64 * dt;
            held.set_inputs(10.0 + 30.0 * (t + 0.5 * dt), 0.0, LOAD, 0.0);
            held.advance_to((k + 1) as f64 * dt).unwrap();
        }
        let d = (ramp.state()[0] - held.state()[0]).abs();
        let scale = ramp.state()[0].abs().max(1e-3);
        assert!(d < 1e-3 * scale, "{tyre:?}: {d} vs scale {scale}");
        assert!(
            (ramp.state()[3] - 25.0).abs() < 1e-9,
            "distance {}",
            ramp.state()[3]
        );
    }
}

/// Two load-law thresholds at the same slip angle (alphaM = alphaF is admissible): the
/// kink search finds one of the two switching functions, but the state crosses both, so
/// both branches must change there. The run must match one whose thresholds lie 1e-8
/// apart, where the two kinks are found one after the other.
#[test]
fn coincident_load_thresholds_are_crossed_together() {
    let angle = 6f64.to_radians();
    let equal = Parameters {
        alpha_f: angle,
        alpha_m: angle,
        ..params(TyreKind::SOMIESKI)
    };
    let apart = Parameters {
        alpha_m: angle * (1.0 + 1e-8),
        ..equal.clone()
    };
    let record = |p: &Parameters| {
        let mut sim = Simulation::new(p.clone(), Inputs::constant(30.0, LOAD), 0.0).unwrap();
        (1..=3000)
            .map(|k| {
                sim.advance_to(k as f64 * 1e-3).unwrap();
                sim.outputs().psi
            })
            .collect::<Vec<f64>>()
    };
    let (a, b) = (record(&equal), record(&apart));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let peak = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    eprintln!("coincident thresholds: max |Δψ| = {worst:.2e} rad over 3 s, peak {peak:.4} rad");
    assert!(
        peak > 0.3,
        "the run should reach the limit cycle, peak {peak}"
    );
    assert!(worst < 1e-6, "max |Δψ| = {worst} rad");
}
