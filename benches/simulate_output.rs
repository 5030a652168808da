//! What `shimmy simulate` adds to the simulation: its CSV rows. 10 s at 30 m/s, 1 ms
//! samples, each tyre model, into a buffered sink as the command writes them: the run
//! as the command makes it (rows formatted and written on a second thread,
//! `csv_output::write_csv_while`) and with every row formatted on the simulating thread
//! (the work the text costs), each against the same run with the samples dropped, as
//! medians of 21 paired runs in this process. Target: at most 1.3.

use nose_gear_shimmy::csv_output::{write_csv_while, RowWriter, SampleSink};
use nose_gear_shimmy::time_history::{simulate_each, SpeedProfile};
use nose_gear_shimmy::{Parameters, TyreKind};
use std::hint::black_box;
use std::io::{BufWriter, Write};
use std::time::Instant;

#[derive(Clone, Copy)]
enum Rows {
    Dropped,
    OnThisThread,
    AsTheCommandWrites,
}

fn run(p: &Parameters, rows: Rows) -> f64 {
    let mut out = BufWriter::with_capacity(1 << 16, std::io::sink());
    let simulate = |sink: &mut SampleSink| {
        simulate_each(p, SpeedProfile::Constant(30.0), 9000.0, 10.0, 1e-3, sink)
    };
    let t0 = Instant::now();
    match rows {
        Rows::Dropped => simulate(&mut |s| {
            black_box(s);
            Ok(())
        })
        .expect("the run succeeds"),
        Rows::OnThisThread => {
            let mut writer = RowWriter::new();
            simulate(&mut |s| writer.write(&mut out, s).map_err(|e| e.to_string()))
                .expect("the run succeeds")
        }
        Rows::AsTheCommandWrites => write_csv_while(&mut out, simulate).expect("written"),
    }
    out.flush().expect("sink");
    t0.elapsed().as_secs_f64()
}

/// Median over 21 pairs of (with rows / without), and the pair's times.
fn paired(p: &Parameters, rows: Rows) -> (f64, f64, f64) {
    let mut pairs: Vec<(f64, f64)> = (0..21)
        .map(|_| (run(p, Rows::Dropped), run(p, rows)))
        .collect();
    pairs.sort_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)));
    let (bare, full) = pairs[10];
    (full / bare, full, bare)
}

fn main() {
    for tyre in [TyreKind::SOMIESKI, TyreKind::VON_SCHLIPPE] {
        let p = Parameters {
            tyre,
            ..Parameters::default()
        };
        let (ratio, full, bare) = paired(&p, Rows::AsTheCommandWrites);
        let (inline_ratio, inline, inline_bare) = paired(&p, Rows::OnThisThread);
        println!(
            "shimmy simulate, {tyre}: 10 s with its CSV rows in {:.2} ms, without in {:.2} ms: ratio {ratio:.2} (target 1.3); rows formatted on the simulating thread instead: {:.2} ms against {:.2} ms, ratio {inline_ratio:.2}",
            full * 1e3,
            bare * 1e3,
            inline * 1e3,
            inline_bare * 1e3,
        );
    }
}
