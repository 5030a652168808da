//! The CSV that `shimmy simulate` writes: a header, then one row per sample, each number
//! in the shortest form that reads back to the same double. Formatted with `zmij` into
//! one buffer per row: with `format!` the text took 1.3–1.6 times as long as the
//! simulation itself. Even so, seven shortest-form numbers per sample cost about half
//! of what computing the sample does, so [`write_csv_while`] formats and writes them on
//! a second thread while the next samples are computed (`cargo bench --bench
//! simulate_output` prints both ratios).

use crate::outputs::OutputId;
use crate::time_history::{RunError, Sample, COLUMNS};
use std::io::{self, Write};
use std::sync::mpsc;

/// `time,psi,psiDot,y,alpha,Fy,Mz` and a newline: the outputs' names.
pub fn header() -> String {
    header_of(&COLUMNS)
}

/// `time` and the names of `columns`, and a newline.
pub fn header_of(columns: &[OutputId]) -> String {
    let names: Vec<&str> = columns.iter().map(|id| id.spec().name).collect();
    format!("time,{}\n", names.join(","))
}

/// Formats rows; keeps its buffers between rows.
pub struct RowWriter {
    number: zmij::Buffer,
    row: Vec<u8>,
    columns: &'static [OutputId],
}

impl Default for RowWriter {
    fn default() -> Self {
        RowWriter::new()
    }
}

impl RowWriter {
    /// Rows of [`COLUMNS`].
    pub fn new() -> Self {
        RowWriter::with_columns(&COLUMNS)
    }

    /// Rows of the time and `columns`.
    pub fn with_columns(columns: &'static [OutputId]) -> Self {
        RowWriter {
            number: zmij::Buffer::new(),
            row: Vec::with_capacity(256),
            columns,
        }
    }

    pub fn write<W: Write + ?Sized>(&mut self, out: &mut W, s: &Sample) -> io::Result<()> {
        let outputs = s.outputs.in_order();
        self.row.clear();
        let values = self.columns.iter().map(|&id| outputs[id as usize]);
        for (i, v) in std::iter::once(s.time).chain(values).enumerate() {
            if i > 0 {
                self.row.push(b',');
            }
            self.row.extend_from_slice(self.number.format(v).as_bytes());
        }
        self.row.push(b'\n');
        out.write_all(&self.row)
    }
}

/// Writes one row of `values`, each in the shortest form that reads back to it.
pub fn write_row<W: Write + ?Sized>(
    out: &mut W,
    number: &mut zmij::Buffer,
    values: &[f64],
) -> io::Result<()> {
    let mut row = Vec::with_capacity(24 * values.len());
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            row.push(b',');
        }
        row.extend_from_slice(number.format(*v).as_bytes());
    }
    row.push(b'\n');
    out.write_all(&row)
}

/// Samples handed to the writing thread at a time, and batches in flight: memory is a
/// few hundred kilobytes whatever the duration.
const BATCH: usize = 1024;
const BATCHES_IN_FLIGHT: usize = 4;

/// What a run hands each sample to.
pub type SampleSink<'a> = dyn FnMut(&Sample) -> Result<(), String> + 'a;

/// Why [`write_csv_while`] stopped.
#[derive(Debug)]
pub enum CsvError {
    /// The run failed; the rows of the samples it produced before are written.
    Run(RunError),
    /// Writing failed; the run was stopped.
    Write(io::Error),
}

/// Runs `run`, which hands each sample to the sink it is given, and writes the CSV of
/// those samples to `out`: the header with the first sample (a run refused before it
/// starts writes nothing), then one row per sample. The rows are formatted and written
/// on a second thread, so the text costs little time beside the computation; the bytes
/// are those of [`RowWriter`] row by row, whatever the threads. A write error stops the
/// run at its next batch.
pub fn write_csv_while<W, F>(out: &mut W, run: F) -> Result<(), CsvError>
where
    W: Write + Send + ?Sized,
    F: FnOnce(&mut SampleSink) -> Result<(), RunError>,
{
    write_columns_while(out, &COLUMNS, run)
}

/// As [`write_csv_while`], with the time and `columns`.
pub fn write_columns_while<W, F>(
    out: &mut W,
    columns: &'static [OutputId],
    run: F,
) -> Result<(), CsvError>
where
    W: Write + Send + ?Sized,
    F: FnOnce(&mut SampleSink) -> Result<(), RunError>,
{
    std::thread::scope(|scope| {
        let (batches, received) = mpsc::sync_channel::<Vec<Sample>>(BATCHES_IN_FLIGHT);
        let writer = scope.spawn(move || -> io::Result<()> {
            let mut rows = RowWriter::with_columns(columns);
            let mut first = true;
            for batch in received {
                if std::mem::take(&mut first) {
                    out.write_all(header_of(columns).as_bytes())?;
                }
                for s in &batch {
                    rows.write(out, s)?;
                }
            }
            Ok(())
        });
        let mut batch = Vec::with_capacity(BATCH);
        let ran = run(&mut |s: &Sample| {
            batch.push(*s);
            if batch.len() == BATCH {
                let full = std::mem::replace(&mut batch, Vec::with_capacity(BATCH));
                // Refused only when the writer has stopped: its error is reported below.
                batches
                    .send(full)
                    .map_err(|_| "the CSV writer stopped".to_string())?;
            }
            Ok(())
        });
        if !batch.is_empty() {
            let _ = batches.send(batch);
        }
        drop(batches);
        let written = match writer.join() {
            Ok(result) => result,
            Err(_) => Err(io::Error::other("the CSV writer failed")),
        };
        match (written, ran) {
            (Err(e), _) => Err(CsvError::Write(e)),
            (Ok(()), Err(e)) => Err(CsvError::Run(e)),
            (Ok(()), Ok(())) => Ok(()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Parameters;
    use crate::time_history::{simulate, simulate_each, SpeedProfile};

    fn run_for(duration: f64) -> impl FnOnce(&mut SampleSink) -> Result<(), RunError> {
        move |sink| {
            simulate_each(
                &Parameters::default(),
                SpeedProfile::Constant(30.0),
                9000.0,
                duration,
                1e-3,
                sink,
            )
        }
    }

    /// The CSV written row by row on this thread, as the reference.
    fn inline_csv(duration: f64) -> Vec<u8> {
        let samples = simulate(
            &Parameters::default(),
            SpeedProfile::Constant(30.0),
            9000.0,
            duration,
            1e-3,
        )
        .expect("run");
        let mut text = header().into_bytes();
        let mut rows = RowWriter::new();
        for s in &samples {
            rows.write(&mut text, s).expect("memory");
        }
        text
    }

    #[test]
    fn the_threaded_csv_is_the_row_by_row_csv() {
        // Whole batches, a partial last one, and a run shorter than one batch.
        for duration in [2.047, 2.048, 0.3, 0.0] {
            let mut text = Vec::new();
            write_csv_while(&mut text, run_for(duration)).expect("written");
            assert!(text == inline_csv(duration), "duration {duration}");
        }
    }

    #[test]
    fn a_refused_run_writes_nothing_and_a_failed_write_stops_the_run() {
        let mut text = Vec::new();
        let refused = write_csv_while(&mut text, run_for(-1.0));
        assert!(matches!(refused, Err(CsvError::Run(RunError::Invalid(_)))));
        assert!(text.is_empty());

        // A sink that takes 10 000 bytes, then fails: the error is the writer's, and the
        // run stops within the batches in flight instead of running its 100 s.
        struct Full(usize);
        impl Write for Full {
            fn write(&mut self, b: &[u8]) -> io::Result<usize> {
                if self.0 + b.len() > 10_000 {
                    return Err(io::Error::other("disk full"));
                }
                self.0 += b.len();
                Ok(b.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut produced = 0usize;
        let run = run_for(100.0);
        let failed = write_csv_while(&mut Full(0), |sink| {
            run(&mut |s| {
                produced += 1;
                sink(s)
            })
        });
        match failed {
            Err(CsvError::Write(e)) => assert_eq!(e.to_string(), "disk full"),
            other => panic!("{other:?}"),
        }
        assert!(
            produced <= (BATCHES_IN_FLIGHT + 3) * BATCH,
            "{produced} samples computed after the writer failed"
        );
    }
}
