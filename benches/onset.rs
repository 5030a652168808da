//! The cost of one exact onset (`onset::onset` over the default scan, 1 to 150 m/s):
//! Somieski's (Routh–Hurwitz counts along the scan) against von Schlippe's, whose root
//! counts come from the crossing frequencies of its one delayed channel
//! (`shimmy_core::switches`), in both sign conventions; and, for the scale of what that
//! replaced, one von Schlippe root count by the argument principle against one from the
//! crossing frequencies, at the same speeds.
//!
//! `cargo bench --bench onset` prints the best of several runs of each (the run least
//! disturbed by other work on the machine) and the ratios, measured in this one process.
//! Target: a von Schlippe onset within 3× a Somieski onset.

use nose_gear_shimmy::onset::{count_by_switches, count_unstable, linearise, onset, DEFAULT_SCAN};
use nose_gear_shimmy::params::{Kinematics, Parameters, TyreKind};
use std::hint::black_box;
use std::time::Instant;

const LOAD: f64 = 9000.0;

/// Seconds per call of `f`, the best of `runs` runs of `calls` calls each.
fn best(runs: usize, calls: usize, mut f: impl FnMut(usize)) -> f64 {
    (0..runs)
        .map(|_| {
            let started = Instant::now();
            for k in 0..calls {
                f(k);
            }
            started.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Parameters varied a little from call to call (σ over ±5 %), as a study's cases are.
fn case(tyre: TyreKind, kinematics: Kinematics, k: usize) -> Parameters {
    Parameters {
        tyre,
        kinematics,
        sigma: 0.3 * (0.95 + 0.1 * (k % 97) as f64 / 97.0),
        ..Parameters::default()
    }
}

fn onset_time(tyre: TyreKind, kinematics: Kinematics, calls: usize) -> f64 {
    best(7, calls, |k| {
        let p = case(tyre, kinematics, k);
        black_box(onset(&p, LOAD, DEFAULT_SCAN).expect("onset"));
    })
}

fn main() {
    let somieski = onset_time(TyreKind::SOMIESKI, Kinematics::AsPublished, 2000);
    let published = onset_time(TyreKind::VON_SCHLIPPE, Kinematics::AsPublished, 500);
    let consistent = onset_time(TyreKind::VON_SCHLIPPE, Kinematics::Consistent, 500);
    println!("one onset over {:?} m/s (best of 7 runs):", DEFAULT_SCAN);
    println!(
        "  Somieski                        {:8.2} µs",
        somieski * 1e6
    );
    for (name, t) in [
        ("published signs", published),
        ("consistent signs", consistent),
    ] {
        println!(
            "  von Schlippe, {name:17} {:8.2} µs   {:.2}× Somieski (target ≤ 3×)",
            t * 1e6,
            t / somieski
        );
    }

    // One root count at the speeds of a scan, each way.
    let p = case(TyreKind::VON_SCHLIPPE, Kinematics::AsPublished, 0);
    let speeds: Vec<f64> = (0..60)
        .map(|i| 1.0 * 150f64.powf(i as f64 / 59.0))
        .collect();
    let lins: Vec<_> = speeds
        .iter()
        .map(|&v| linearise(&p, v, LOAD).expect("linearise"))
        .collect();
    for lin in &lins {
        assert_eq!(
            count_by_switches(lin)
                .expect("one delayed channel")
                .unstable,
            count_unstable(lin).unstable,
            "the two counts differ at V = {}",
            lin.speed
        );
    }
    let by_argument = best(5, lins.len(), |k| {
        black_box(count_unstable(&lins[k]));
    });
    let by_switches = best(5, lins.len(), |k| {
        black_box(count_by_switches(&lins[k]));
    });
    println!("one von Schlippe root count, 1 to 150 m/s (the same counts both ways):");
    println!(
        "  argument principle              {:8.2} µs",
        by_argument * 1e6
    );
    println!(
        "  crossing frequencies            {:8.2} µs   {:.0}× faster",
        by_switches * 1e6,
        by_argument / by_switches
    );
}
