//! The result must not depend on the communication step an importer chooses.
//!
//! The hard case is a speed ramp through onset: below the Hopf speed a disturbance decays
//! to 1e-8 rad and far below (1e-20 rad for von Schlippe), and the limit cycle that grows
//! above it inherits whatever relative error the small oscillation was integrated with.

mod common;

use common::{vr_of, Fmu};
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use nose_gear_shimmy::integrator::Method;
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::simulation::SolverOptions;
use nose_gear_shimmy::{Parameters, Simulation, TyreKind};

const LOAD: f64 = 9000.0;
const V0: f64 = 10.0;
const RAMP: f64 = 3.0;
const DURATION: f64 = 10.0;
/// The common grid every run is compared on.
const GRID: f64 = 0.05;

fn psi0() -> f64 {
    1f64.to_radians()
}

/// ψ on the common grid, through the C API as an importer drives it: at every
/// communication point tₙ = n·h the importer sets V(tₙ) = 10 + 3tₙ, computed by
/// itself, and the slope 3 m/s² with fmi2SetRealInputDerivatives.
fn fmu_ramp(tyre: i32, h: f64) -> Vec<f64> {
    let f = Fmu::initialised(
        &[("V", V0), ("Fz", LOAD), ("psi0", psi0())],
        &[("tyreModel", tyre)],
    );
    let (v, psi) = (vr_of("V"), vr_of("psi"));
    let order = 1;
    let n = (DURATION / h).round() as usize;
    let every = (GRID / h).round() as usize;
    let mut out = vec![f.real(psi)];
    for k in 0..n {
        let t = k as f64 * h;
        let speed = V0 + RAMP * t;
        unsafe {
            assert_eq!(fmi2SetReal(f.c, &v, 1, &speed), fmi2OK);
            assert_eq!(
                fmi2SetRealInputDerivatives(f.c, &v, 1, &order, &RAMP),
                fmi2OK
            );
            assert_eq!(fmi2DoStep(f.c, t, (k + 1) as f64 * h - t, 1), fmi2OK);
        }
        if (k + 1) % every == 0 {
            out.push(f.real(psi));
        }
    }
    out
}

/// The core on the ramp V = 10 + 3t from ψ0 = 1°, at the given tolerance.
fn ramp_simulation(tyre: TyreKind, tolerance: f64) -> Simulation {
    let p = Parameters {
        tyre,
        psi0: psi0(),
        tolerance,
        ..Parameters::default()
    };
    let inputs = Inputs {
        t_ref: 0.0,
        speed: V0,
        speed_rate: RAMP,
        load: LOAD,
        load_rate: 0.0,
        coupling: Default::default(),
    };
    Simulation::new(p, inputs, 0.0).unwrap()
}

/// The same ramp in one advance per grid point with the separately coded 5(4) pair at a
/// tolerance 3000 times tighter: an independent reference.
fn reference(tyre: TyreKind) -> Vec<f64> {
    let mut sim = ramp_simulation(tyre, 1e-12);
    sim.set_solver_options(SolverOptions {
        method: Method::DormandPrince5,
        ..SolverOptions::default()
    });
    let mut out = vec![sim.state()[0]];
    let n = (DURATION / GRID).round() as usize;
    for k in 1..=n {
        sim.advance_to(k as f64 * GRID).unwrap();
        out.push(sim.state()[0]);
    }
    out
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_speed_ramp_through_onset_gives_the_same_psi_with_1_10_and_50_ms_steps() {
    for (code, tyre) in [(1, TyreKind::SOMIESKI), (2, TyreKind::VON_SCHLIPPE)] {
        let exact = reference(tyre);
        let peak = exact.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            peak > 0.3,
            "{tyre:?}: the ramp must pass onset and grow a cycle"
        );
        let runs: Vec<(f64, Vec<f64>)> = [1e-3, 1e-2, 5e-2]
            .into_iter()
            .map(|h| (h, fmu_ramp(code, h)))
            .collect();
        for (h, psi) in &runs {
            let d = max_difference(psi, &exact);
            eprintln!(
                "{tyre:?}: {:.0} ms steps vs reference, max |dpsi| = {d:.2e} rad",
                h * 1e3
            );
            assert!(
                d < 1e-5,
                "{tyre:?}, {h} s steps: {d:e} rad from the reference"
            );
        }
        for pair in runs.windows(2) {
            let d = max_difference(&pair[0].1, &pair[1].1);
            eprintln!(
                "{tyre:?}: {:.0} vs {:.0} ms steps, max |dpsi| = {d:.2e} rad",
                pair[0].0 * 1e3,
                pair[1].0 * 1e3
            );
            assert!(
                d < 1e-5,
                "{tyre:?}: {} vs {} s steps differ by {d:e} rad",
                pair[0].0,
                pair[1].0
            );
        }
    }
}

/// ψ over 7 s of the ramp (past onset) in 0.1 ms steps, and the work it took; with `own_value` the
/// speed is set at every step as an importer computes it (10 + 3tₙ), which differs from
/// the value the simulation advanced to by a rounding unit at about one step in ten.
fn core_ramp(tyre: TyreKind, own_value: bool) -> (Vec<f64>, u64) {
    let mut sim = ramp_simulation(tyre, 1e-13);
    let h = 1e-4;
    let mut psi = Vec::new();
    let mut differed = 0;
    for k in 0..70_000 {
        let t = k as f64 * h;
        if own_value {
            let speed = V0 + RAMP * t;
            if speed.to_bits() != sim.inputs().speed_at(t).to_bits() {
                differed += 1;
            }
            sim.set_inputs(speed, RAMP, LOAD, 0.0);
        }
        sim.advance_to((k + 1) as f64 * h).unwrap();
        psi.push(sim.state()[0]);
    }
    if own_value {
        assert!(
            differed > 1000,
            "the case needs values that differ by rounding ({differed})"
        );
    }
    (psi, sim.stats().rhs_evaluations)
}

#[test]
fn an_input_one_rounding_unit_off_its_ramp_is_no_jump() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let (advanced, work_advanced) = core_ramp(tyre, false);
        let (set, work_set) = core_ramp(tyre, true);
        let d = max_difference(&advanced, &set);
        eprintln!("{tyre:?}: max |dpsi| {d:.2e} rad, evaluations {work_advanced} and {work_set}");
        // A jump would lay delay breakpoints (von Schlippe) and restart the first stage:
        // more work, and short steps merged in the memory.
        assert_eq!(
            work_set, work_advanced,
            "{tyre:?}: rounding treated as a jump"
        );
        assert!(d < 1e-10, "{tyre:?}: {d:e} rad");
    }
}
