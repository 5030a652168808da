//! Concurrency: 8 threads, each with its own instances (created and freed while the
//! other threads step theirs), give results bit-identical to a serial run; FMU states
//! move between threads. `CONCURRENCY_CASES` (default 16) and `CONCURRENCY_SECONDS`
//! (simulated seconds per case, default 8) scale it.

mod reliability_support;

use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use reliability_support::*;
use std::sync::{Arc, Barrier};
use std::thread;

const THREADS: usize = 8;

#[test]
fn eight_threads_give_bit_identical_results_to_serial_runs() {
    let cases: u64 = env_or("CONCURRENCY_CASES", 16);
    let seconds: f64 = env_or("CONCURRENCY_SECONDS", 8.0);
    let serial: Vec<(u64, usize)> = (0..cases).map(|c| workload(1000 + c, seconds)).collect();

    let barrier = Arc::new(Barrier::new(THREADS));
    let handles: Vec<_> = (0..THREADS)
        .map(|k| {
            let barrier = barrier.clone();
            thread::spawn(move || {
                barrier.wait();
                let mut out = Vec::new();
                let mut c = k as u64;
                while c < cases {
                    // Churn: instances created, initialised, stepped and freed while
                    // the other threads run their cases.
                    for j in 0..3 {
                        let u = Unit::initialised("churn", tyre_code(j), 30.0, 9000.0);
                        assert_eq!(u.step(0.0, 0.01), fmi2OK);
                        drop(u);
                    }
                    out.push((c, workload(1000 + c, seconds)));
                    c += THREADS as u64;
                }
                out
            })
        })
        .collect();
    let mut parallel = vec![None; cases as usize];
    for h in handles {
        for (c, r) in h.join().expect("thread panicked") {
            parallel[c as usize] = Some(r);
        }
    }
    for c in 0..cases as usize {
        assert_eq!(
            parallel[c],
            Some(serial[c]),
            "case {c}: parallel result differs from serial"
        );
    }
    let steps: usize = serial.iter().map(|r| r.1).sum();
    eprintln!(
        "concurrency: {THREADS} threads, {cases} cases, {steps} steps each way: bit-identical"
    );
}

#[test]
fn fmu_states_and_instances_move_between_threads() {
    // A state taken in one thread continues identically in an instance of another.
    let u = Unit::initialised("a", 2, 40.0, 9000.0);
    let mut t = 0.0;
    for _ in 0..50 {
        assert_eq!(u.step(t, 0.01), fmi2OK);
        t += 0.01;
    }
    let bytes = u.serialized();
    let reference: Vec<[f64; 9]> = (0..50)
        .map(|i| {
            assert_eq!(u.step(t + i as f64 * 0.01, 0.01), fmi2OK);
            u.outputs()
        })
        .collect();
    let results: Vec<Vec<[f64; 9]>> = (0..THREADS)
        .map(|_| {
            let bytes = bytes.clone();
            thread::spawn(move || {
                let v = Unit::new("b");
                v.restore(&bytes);
                (0..50)
                    .map(|i| {
                        assert_eq!(v.step(t + i as f64 * 0.01, 0.01), fmi2OK);
                        v.outputs()
                    })
                    .collect::<Vec<_>>()
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .map(|h| h.join().unwrap())
        .collect();
    for r in results {
        let a: Vec<Vec<u64>> = r.iter().map(|o| o.map(f64::to_bits).to_vec()).collect();
        let b: Vec<Vec<u64>> = reference
            .iter()
            .map(|o| o.map(f64::to_bits).to_vec())
            .collect();
        assert_eq!(a, b);
    }
    // An instance created in one thread, used and freed in another.
    let w = Unit::initialised("moved", 1, 20.0, 9000.0);
    thread::spawn(move || {
        assert_eq!(w.step(0.0, 0.1), fmi2OK);
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            assert_eq!(fmi2GetFMUstate(w.c, &mut st), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(w.c, &mut st), fmi2OK);
        }
        drop(w);
    })
    .join()
    .unwrap();
}
