//! The CSV that `shimmy simulate` writes: a header, then one row per sample, each number
//! in the shortest form that reads back to the same double. Formatted with `zmij` into
//! one buffer per row: with `format!` the text took 1.3–1.6 times as long as the
//! simulation itself (`cargo bench --bench simulate_output` prints the ratio).

use crate::outputs::OutputId;
use crate::time_history::Sample;
use std::io::{self, Write};

/// The outputs in the CSV, after the time (the command line's published columns).
const COLUMNS: [OutputId; 6] = [
    OutputId::Psi,
    OutputId::PsiDot,
    OutputId::Y,
    OutputId::Alpha,
    OutputId::Fy,
    OutputId::Mz,
];

/// `time,psi,psiDot,y,alpha,Fy,Mz` and a newline: the outputs' names.
pub fn header() -> String {
    let names: Vec<&str> = COLUMNS.iter().map(|id| id.spec().name).collect();
    format!("time,{}\n", names.join(","))
}

/// Formats rows; keeps its buffers between rows.
#[derive(Default)]
pub struct RowWriter {
    number: zmij::Buffer,
    row: Vec<u8>,
}

impl RowWriter {
    pub fn new() -> Self {
        RowWriter {
            number: zmij::Buffer::new(),
            row: Vec::with_capacity(256),
        }
    }

    pub fn write(&mut self, out: &mut dyn Write, s: &Sample) -> io::Result<()> {
        let outputs = s.outputs.in_order();
        self.row.clear();
        let values = COLUMNS.map(|id| outputs[id as usize]);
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
