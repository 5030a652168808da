//! Cost of `shimmy study`: 10⁴ Somieski and 10³ von Schlippe onset cases (a Latin
//! hypercube over sigma and cvs), each on a pool of 1 and of 2 threads built in this
//! process, with the time per case and the speed-up.
//!
//! `cargo bench --bench study` prints its own figures: the best and the median of a
//! few runs, 1- and 2-thread runs alternating (no criterion statistics: one run is
//! already 10³–10⁴ independent computations; the best run is the one least disturbed
//! by other work on the machine).
//! Targets on the 2-core machine: 10⁴ Somieski onsets in under 1 s; 10⁵ von Schlippe
//! cases in under 10 s on two threads (0.1 ms per case per core).

use nose_gear_shimmy::analysis::branch::Options;
use nose_gear_shimmy::analysis::study::{
    cases_from_design, results_csv, run_study, Axis, Design, Sampling, Status, StudyOptions,
};
use nose_gear_shimmy::onset::DEFAULT_SCAN;
use nose_gear_shimmy::time_history::DEFAULT_LOAD;
use nose_gear_shimmy::{Parameters, TyreKind};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn measure(tyre: TyreKind, cases: usize, runs: usize) {
    let base = Parameters {
        tyre,
        ..Parameters::default()
    };
    let axes = ["sigma=0.25:0.35", "cvs=1.0e6:1.5e6"]
        .iter()
        .map(|s| Axis::parse(s))
        .collect::<Result<Vec<_>, _>>()
        .expect("axes");
    let set = cases_from_design(&Sampling {
        axes,
        design: Design::Lhs,
        samples: Some(cases),
        seed: 1,
    })
    .expect("design");
    let options = StudyOptions {
        load: DEFAULT_LOAD,
        speed_range: DEFAULT_SCAN,
        amplitude_at: Vec::new(),
        branch: Options::default(),
    };
    // 1- and 2-thread runs alternate, so that other load on the machine falls on both.
    let mut csv = Vec::new();
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..runs {
        for (k, threads) in [1, 2].into_iter().enumerate() {
            let started = Instant::now();
            let results = run_study(&base, &set, &options, Some(threads), &|| {}).expect("study");
            times[k].push(started.elapsed().as_secs_f64());
            let ok = results.iter().filter(|r| r.status == Status::Ok).count();
            assert!(ok > 0, "no case has an onset");
            csv.push(results_csv(&set, &options, &results));
        }
    }
    let mut best = [0.0; 2];
    let mut med = [0.0; 2];
    for (k, threads) in [1usize, 2].into_iter().enumerate() {
        let t = &times[k];
        best[k] = t.iter().copied().fold(f64::INFINITY, f64::min);
        med[k] = median(t.clone());
        println!(
            "{tyre}: {cases} onset cases on {threads} thread(s): best {:.3} s, median {:.3} s of {runs} runs ({}); best {:.3} ms per case, {:.3} ms per case per thread",
            best[k],
            med[k],
            t.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            1e3 * best[k] / cases as f64,
            1e3 * best[k] * threads as f64 / cases as f64,
        );
    }
    let identical = csv.windows(2).all(|w| w[0] == w[1]);
    println!(
        "{tyre}: speed-up from 1 to 2 threads {:.2}x (best runs), {:.2}x (medians); results byte-identical across runs and pools: {identical}",
        best[0] / best[1],
        med[0] / med[1]
    );
    assert!(identical, "the results depend on the thread count");
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` runs this too: keep that short.
    let quick = !std::env::args().any(|a| a == "--bench");
    if quick {
        measure(TyreKind::SOMIESKI, 200, 1);
        measure(TyreKind::VON_SCHLIPPE, 20, 1);
        return;
    }
    measure(TyreKind::SOMIESKI, 10_000, 7);
    measure(TyreKind::VON_SCHLIPPE, 1_000, 3);
}
