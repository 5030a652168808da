//! Work against accuracy of the integration methods at 30 m/s: for each tyre model,
//! method and tolerance, the largest |Δψ| against a tight reference over the first 2 s
//! (1 ms communication points), and the cost of 10 s.
//! `cargo run --release --example work_precision`
use nose_gear_shimmy::integrator::Method;
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::params::{Parameters, TyreKind};
use nose_gear_shimmy::simulation::SolverOptions;
use nose_gear_shimmy::Simulation;
use std::time::Instant;

fn simulation(tyre: TyreKind, method: Method, tolerance: f64) -> Simulation {
    let p = Parameters {
        tyre,
        tolerance,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(p, Inputs::constant(30.0, 9000.0), 0.0).expect("parameters");
    sim.set_solver_options(SolverOptions {
        method,
        ..SolverOptions::default()
    });
    sim
}

fn psi_record(mut sim: Simulation, steps: usize) -> Vec<f64> {
    (1..=steps)
        .map(|k| {
            sim.advance_to(k as f64 * 1e-3).expect("integrates");
            sim.outputs().psi
        })
        .collect()
}

fn main() {
    let tolerances: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let tolerances = if tolerances.is_empty() {
        vec![1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11]
    } else {
        tolerances
    };
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let reference = psi_record(simulation(tyre, Method::DormandPrince853, 1e-13), 2000);
        let other = psi_record(simulation(tyre, Method::DormandPrince5, 1e-13), 2000);
        let spread = reference
            .iter()
            .zip(&other)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("{tyre}: the two references differ by {spread:.1e} rad");
        for method in [Method::DormandPrince5, Method::DormandPrince853] {
            for &tol in &tolerances {
                let psi = psi_record(simulation(tyre, method, tol), 2000);
                let worst = psi
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let reps = 5;
                let start = Instant::now();
                let mut stats = None;
                for _ in 0..reps {
                    let mut sim = simulation(tyre, method, tol);
                    for k in 1..=10_000 {
                        sim.advance_to(k as f64 * 1e-3).expect("integrates");
                    }
                    stats = Some(sim.stats());
                }
                let wall = start.elapsed().as_secs_f64() / reps as f64;
                let s = stats.unwrap_or_default();
                println!(
                    "  {method:?} tol {tol:.0e}: max|dpsi| {worst:.2e}  10 s: {:.2} ms = {:.0}x, {} evals, {} steps, {} rejected, {} kinks, {:.1} ns/eval",
                    wall * 1e3,
                    10.0 / wall,
                    s.rhs_evaluations,
                    s.accepted_steps,
                    s.rejected_steps,
                    s.kinks_located,
                    wall * 1e9 / s.rhs_evaluations as f64
                );
            }
        }
    }
}
