//! Cost of driving the model through the FMI C API against the bare core loop, for the
//! same 1 ms communication steps (1 s at 30 m/s, both tyre models), reading the six
//! main outputs after every step in both cases.
//!
//! `cargo bench --bench fmu_overhead` prints criterion's timings and the overhead ratio.

use criterion::{black_box, Criterion};
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::{Parameters, Simulation, TyreKind};
use std::ffi::CString;
use std::time::{Duration, Instant};

const H: f64 = 1e-3;
const STEPS: usize = 1000;
const SPEED: f64 = 30.0;

fn bare(tyre: TyreKind) -> f64 {
    let p = Parameters {
        tyre,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(p, Inputs::constant(SPEED, 9000.0), 0.0).expect("params");
    let mut acc = 0.0;
    for k in 1..=STEPS {
        sim.advance_to(k as f64 * H).expect("step");
        let o = sim.outputs();
        acc += o.psi + o.psi_dot + o.y + o.alpha + o.fy + o.mz;
    }
    acc
}

fn through_c_api(tyre: TyreKind) -> f64 {
    let name = CString::new("bench").expect("name");
    let guid = CString::new(nose_gear_shimmy::fmi::guid()).expect("guid");
    let cb = fmi2CallbackFunctions {
        logger: Some(nose_gear_shimmy::packaging::loader::stderr_logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let vrs: [u32; 6] = [2, 3, 4, 5, 6, 7];
    let mut out = [0.0; 6];
    let mut acc = 0.0;
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2SetReal(c, &0, 1, &SPEED), fmi2OK);
        assert_eq!(fmi2SetReal(c, &1, 1, &9000.0), fmi2OK);
        assert_eq!(fmi2SetInteger(c, &100, 1, &(tyre.code() as i32)), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let mut t = 0.0;
        for k in 1..=STEPS {
            // Step to exactly k·H, as FMPy and `shimmy simulate` do.
            let next = k as f64 * H;
            assert_eq!(fmi2DoStep(c, t, next - t, 1), fmi2OK);
            t = next;
            assert_eq!(fmi2GetReal(c, vrs.as_ptr(), 6, out.as_mut_ptr()), fmi2OK);
            acc += out.iter().sum::<f64>();
        }
        fmi2FreeInstance(c);
    }
    acc
}

/// Wall time of one call of `f`.
fn timed(f: impl Fn() -> f64) -> f64 {
    let s = Instant::now();
    black_box(f());
    s.elapsed().as_secs_f64()
}

/// Median and quartiles of the ratio C API / bare over `pairs` back-to-back pairs of
/// runs (alternating which goes first), so that a change of machine speed during the
/// measurement, which on a shared machine is larger than the effect measured, affects
/// both members of a pair alike.
fn paired_ratio(tyre: TyreKind, pairs: usize) -> (f64, f64, f64, f64, f64) {
    let mut ratios = Vec::with_capacity(pairs);
    let (mut bare_total, mut api_total) = (0.0, 0.0);
    for i in 0..pairs {
        let (b, f) = if i % 2 == 0 {
            let b = timed(|| bare(tyre));
            (b, timed(|| through_c_api(tyre)))
        } else {
            let f = timed(|| through_c_api(tyre));
            (timed(|| bare(tyre)), f)
        };
        bare_total += b;
        api_total += f;
        ratios.push(f / b);
    }
    ratios.sort_by(f64::total_cmp);
    let q = |x: f64| ratios[((pairs - 1) as f64 * x).round() as usize];
    (
        q(0.5),
        q(0.25),
        q(0.75),
        bare_total / pairs as f64,
        api_total / pairs as f64,
    )
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    for tyre in TyreKind::all() {
        let name = tyre.cli_name();
        c.bench_function(&format!("bare_loop_{name}"), |b| b.iter(|| bare(tyre)));
        c.bench_function(&format!("fmi_c_api_{name}"), |b| {
            b.iter(|| through_c_api(tyre))
        });
    }
    c.final_summary();
    for tyre in TyreKind::all() {
        // The two paths compute the same numbers.
        assert_eq!(bare(tyre).to_bits(), through_c_api(tyre).to_bits());
        let (ratio, low, high, b, f) = paired_ratio(tyre, 201);
        println!(
            "fmu_overhead {}: bare {:.3} ms, C API {:.3} ms per 1000 x 1 ms steps -> ratio {:.4} (overhead {:+.2} %; quartiles of 201 paired runs {:.4}..{:.4})",
            tyre.cli_name(),
            b * 1e3,
            f * 1e3,
            ratio,
            (ratio - 1.0) * 100.0,
            low,
            high
        );
    }
}
