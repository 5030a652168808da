//! Continuation against brute force.
//!
//! - the full Somieski branch from onset to 80 m/s (target < 1 s),
//! - the full von Schlippe branch to 80 m/s (target < 5 s),
//! - an onset curve of 100 points (target < 2 s),
//! - the brute-force sweep over the same speeds at equal amplitude accuracy: each
//!   speed starts from the previous one's state and is simulated until the transient
//!   has decayed to the continuation's accuracy (the settle time follows from the
//!   cycle's own Floquet multiplier), then two periods are sampled finely.
//!
//! Prints the time ratio (target: continuation ≥ 100× faster).

use criterion::Criterion;
use nose_gear_shimmy::analysis::branch::{bifurcation_diagram, Diagram, Options};
use nose_gear_shimmy::analysis::onset_curve::onset_curve;
use nose_gear_shimmy::analysis::sweep::{settle_and_measure, Direction, SweepSettings};
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::onset::DEFAULT_SCAN;
use nose_gear_shimmy::params::{Parameters, TyreKind};
use nose_gear_shimmy::simulation::Simulation;
use std::hint::black_box;
use std::time::{Duration, Instant};

const LOAD: f64 = 9000.0;
/// Relative amplitude accuracy asked of the sweep (continuation reaches ~1e-8).
const ACCURACY: f64 = 1e-6;

fn params(tyre: TyreKind) -> Parameters {
    Parameters {
        tyre,
        ..Parameters::default()
    }
}

fn branch(tyre: TyreKind) -> Diagram {
    bifurcation_diagram(&params(tyre), LOAD, (5.0, 80.0), &Options::default()).unwrap()
}

/// The sweep over the branch's speeds at least `margin` above onset; returns the largest
/// relative amplitude difference from the continuation.
fn brute_force(tyre: TyreKind, d: &Diagram, margin: f64, uniform: bool) -> f64 {
    let p = params(tyre);
    let b = &d.branches[0];
    let pts: Vec<_> = b
        .points
        .iter()
        .filter(|pt| pt.amplitude_psi > 0.0 && pt.speed >= b.hopf.speed + margin)
        .collect();
    let mut q = p.clone();
    q.psi0 = pts[0].amplitude_psi;
    let mut sim = Simulation::new(q, Inputs::constant(pts[0].speed, LOAD), 0.0).unwrap();
    let mut worst: f64 = 0.0;
    let needed = |mu: f64| (ACCURACY.ln() / mu.clamp(1e-3, 0.99999).ln()).clamp(2.0, 50_000.0);
    // A user of the brute force does not know the multipliers: one simulation length
    // for every speed, long enough for the slowest one (what the paper's sweep does).
    let longest = pts
        .iter()
        .map(|pt| needed(pt.max_multiplier()) * pt.period)
        .fold(0.0, f64::max);
    for pt in pts {
        // The transient shrinks by |μ| per period; from a start O(1) away (the first
        // speed) or a few per cent away (the previous speed's cycle) it takes
        // ln(accuracy)/ln|μ| periods to reach the accuracy (taken for all, conservatively).
        let settle = if uniform {
            longest
        } else {
            needed(pt.max_multiplier()) * pt.period
        };
        let settings = SweepSettings {
            settle,
            record: 2.0 * pt.period,
            sample: pt.period / 200.0,
            ..SweepSettings::default()
        };
        let s = settle_and_measure(&mut sim, pt.speed, LOAD, &settings, Direction::Up).unwrap();
        worst = worst.max((s.amplitude_psi / pt.amplitude_psi - 1.0).abs());
    }
    worst
}

fn time_once<T>(f: impl Fn() -> T) -> (f64, T) {
    let t = Instant::now();
    let out = f();
    (t.elapsed().as_secs_f64(), out)
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    c.bench_function("somieski branch onset to 80 m/s", |b| {
        b.iter(|| black_box(branch(TyreKind::SOMIESKI)))
    });
    c.bench_function("von Schlippe branch onset to 80 m/s", |b| {
        b.iter(|| black_box(branch(TyreKind::VON_SCHLIPPE)))
    });
    c.bench_function("onset curve, 100 points (von Schlippe, sigma)", |b| {
        b.iter(|| {
            black_box(
                onset_curve(
                    &params(TyreKind::VON_SCHLIPPE),
                    LOAD,
                    "sigma",
                    (0.15, 0.45),
                    DEFAULT_SCAN,
                    100,
                )
                .unwrap(),
            )
        })
    });
    c.final_summary();
    // `cargo test --benches` runs this binary without `--bench` as a smoke test: skip
    // the (slow, ~35 s) brute force there.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }

    // One timed run of each, and the brute force at equal accuracy.
    for tyre in TyreKind::all() {
        // The continuation takes tens of milliseconds: the median of several runs, so
        // that one run slowed by the shared machine does not set the ratio.
        let mut runs: Vec<f64> = (0..7).map(|_| time_once(|| branch(tyre)).0).collect();
        runs.sort_by(f64::total_cmp);
        let t_cont = runs[runs.len() / 2];
        let d = branch(tyre);
        let b = &d.branches[0];
        println!(
            "{tyre}: continuation {t_cont:.3} s for the whole branch (median of 7 runs; {} cycles, onset to 80 m/s, with Floquet multipliers)",
            b.points.len()
        );
        for (margin, uniform, what) in [
            (
                0.0,
                true,
                "every branch speed, one simulation length for all (as the paper)",
            ),
            (
                0.0,
                false,
                "every branch speed, settle time per speed from its Floquet multiplier",
            ),
            (1.0, false, "speeds >= onset + 1 m/s, settle time per speed"),
        ] {
            let n = b
                .points
                .iter()
                .filter(|pt| pt.amplitude_psi > 0.0 && pt.speed >= b.hopf.speed + margin)
                .count();
            let (t_sweep, worst) = time_once(|| brute_force(tyre, &d, margin, uniform));
            println!(
                "  brute-force sweep, {what} ({n}), {ACCURACY:.0e} amplitude accuracy: {t_sweep:.2} s (worst difference from continuation {worst:.1e}); sweep / continuation = {:.0}x",
                t_sweep / t_cont
            );
        }
    }
}
