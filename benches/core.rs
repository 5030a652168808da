//! Speed of the physics core: 10 s of simulated time at 30 m/s (each tyre model, the
//! default tolerance, 1 ms output steps as `shimmy simulate` takes them) and the exact
//! onset computation. Real-time factors are printed against the 10 s simulated, with the
//! Dormand–Prince 5(4) pair at the same tolerance as the baseline run in this process,
//! and each method's largest |Δψ| over the first 2 s against a tight reference (the
//! accuracy the default must keep within 1e-6 rad).

use criterion::{criterion_group, criterion_main, Criterion};
use nose_gear_shimmy::integrator::Method;
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::onset::{hopf_points, DEFAULT_SCAN};
use nose_gear_shimmy::params::{Parameters, TyreKind};
use nose_gear_shimmy::simulation::SolverOptions;
use nose_gear_shimmy::Simulation;
use std::hint::black_box;
use std::time::{Duration, Instant};

const SIMULATED: f64 = 10.0;

fn simulation(p: &Parameters, method: Method) -> Simulation {
    let mut sim =
        Simulation::new(p.clone(), Inputs::constant(30.0, 9000.0), 0.0).expect("valid parameters");
    sim.set_solver_options(SolverOptions {
        method,
        ..SolverOptions::default()
    });
    sim
}

fn run(p: &Parameters, method: Method) -> Simulation {
    let mut sim = simulation(p, method);
    for k in 1..=10_000 {
        sim.advance_to(k as f64 * 1e-3)
            .expect("integration succeeds");
    }
    sim
}

fn psi_first_2_s(p: &Parameters, method: Method) -> Vec<f64> {
    let mut sim = simulation(p, method);
    (1..=2000)
        .map(|k| {
            sim.advance_to(k as f64 * 1e-3)
                .expect("integration succeeds");
            sim.outputs().psi
        })
        .collect()
}

/// Mean wall time of `reps` runs, interleaving the methods so that a change of machine
/// load affects both alike.
fn wall_times(p: &Parameters, reps: usize) -> (f64, f64) {
    let (mut default, mut baseline) = (0.0, 0.0);
    for _ in 0..reps {
        let t0 = Instant::now();
        black_box(run(p, Method::DormandPrince853));
        default += t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        black_box(run(p, Method::DormandPrince5));
        baseline += t0.elapsed().as_secs_f64();
    }
    (default / reps as f64, baseline / reps as f64)
}

/// Median over `reps` paired runs of (von Schlippe time / Somieski time) for the same
/// 10 s, with the cost of a 1 ms step of each: the two tyre models alternate, so machine
/// load affects both alike.
fn tyre_cost_ratio(reps: usize) -> (f64, f64, f64) {
    let somieski = Parameters::default();
    let von_schlippe = Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        ..Parameters::default()
    };
    let time = |p: &Parameters| {
        let t0 = Instant::now();
        black_box(run(p, Method::DormandPrince853));
        t0.elapsed().as_secs_f64()
    };
    let mut pairs: Vec<(f64, f64)> = (0..reps)
        .map(|_| {
            let s = time(&somieski);
            (s, time(&von_schlippe))
        })
        .collect();
    pairs.sort_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)));
    let (s, v) = pairs[reps / 2];
    (v / s, s / 10_000.0, v / 10_000.0)
}

fn benches(c: &mut Criterion) {
    let (ratio, step_s, step_v) = tyre_cost_ratio(21);
    println!(
        "von Schlippe / Somieski, 1 ms step at 30 m/s (median of 21 paired runs): {ratio:.3} ({:.0} ns against {:.0} ns)",
        step_v * 1e9,
        step_s * 1e9
    );
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = Parameters {
            tyre,
            ..Parameters::default()
        };
        let mut tight = p.clone();
        tight.tolerance = 1e-13;
        let reference = psi_first_2_s(&tight, Method::DormandPrince853);
        let (wall, wall_baseline) = wall_times(&p, 10);
        for (method, wall) in [
            (Method::DormandPrince853, wall),
            (Method::DormandPrince5, wall_baseline),
        ] {
            let s = run(&p, method).stats();
            let worst = psi_first_2_s(&p, method)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!(
                "{tyre}, {method:?}: 10 s at 30 m/s in {:.2} ms = {:.0}x real time; {} rhs evaluations ({:.0} per simulated second), {} steps ({} rejected), {} kinks located; max |dpsi| over 2 s {worst:.1e} rad",
                wall * 1e3,
                SIMULATED / wall,
                s.rhs_evaluations,
                s.rhs_evaluations as f64 / SIMULATED,
                s.accepted_steps,
                s.rejected_steps,
                s.kinks_located
            );
        }
        println!(
            "{tyre}: the default method takes {:.2}x the time of the 5(4) baseline",
            wall / wall_baseline
        );
        c.bench_function(
            &format!("simulate 10 s at 30 m/s, {}", tyre.cli_name()),
            |b| b.iter(|| black_box(run(&p, Method::DormandPrince853))),
        );
        c.bench_function(&format!("hopf, {}", tyre.cli_name()), |b| {
            b.iter(|| black_box(hopf_points(&p, 9000.0, DEFAULT_SCAN).expect("onset")))
        });
    }
}

criterion_group! {
    name = core;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_millis(500));
    targets = benches
}
criterion_main!(core);
