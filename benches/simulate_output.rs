//! What `shimmy simulate` adds to the simulation: its CSV rows. 10 s at 30 m/s, 1 ms
//! samples, each tyre model: the run with every row formatted (into a buffered sink, as
//! the command writes them) against the same run with the samples dropped, as the median
//! of 21 paired runs in this process. Target: at most 1.3.

use nose_gear_shimmy::csv_output::RowWriter;
use nose_gear_shimmy::time_history::{simulate_each, SpeedProfile};
use nose_gear_shimmy::{Parameters, TyreKind};
use std::hint::black_box;
use std::io::{BufWriter, Write};
use std::time::Instant;

fn run(p: &Parameters, write_rows: bool) -> f64 {
    let mut out = BufWriter::with_capacity(1 << 16, std::io::sink());
    let mut rows = RowWriter::new();
    let t0 = Instant::now();
    simulate_each(p, SpeedProfile::Constant(30.0), 9000.0, 10.0, 1e-3, |s| {
        if write_rows {
            rows.write(&mut out, s).map_err(|e| e.to_string())
        } else {
            black_box(s);
            Ok(())
        }
    })
    .expect("the run succeeds");
    out.flush().expect("sink");
    t0.elapsed().as_secs_f64()
}

fn main() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = Parameters {
            tyre,
            ..Parameters::default()
        };
        let mut pairs: Vec<(f64, f64)> = (0..21).map(|_| (run(&p, false), run(&p, true))).collect();
        pairs.sort_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)));
        let (bare, full) = pairs[10];
        println!(
            "shimmy simulate, {tyre}: 10 s with its CSV rows in {:.2} ms, without in {:.2} ms: ratio {:.2} (target 1.3)",
            full * 1e3,
            bare * 1e3,
            full / bare
        );
    }
}
