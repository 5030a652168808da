//! The CSV that `shimmy simulate` writes: a header, then one row per sample, each number
//! in the shortest form that reads back to the same double. Formatted with `zmij` into
//! one buffer per row: with `format!` the text took 1.3–1.6 times as long as the
//! simulation itself (`cargo bench --bench simulate_output` prints the ratio).

use crate::time_history::Sample;
use std::io::{self, Write};

pub const HEADER: &[u8] = b"time,psi,psiDot,y,alpha,Fy,Mz\n";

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
        let o = &s.outputs;
        self.row.clear();
        for (i, v) in [s.time, o.psi, o.psi_dot, o.y, o.alpha, o.fy, o.mz]
            .into_iter()
            .enumerate()
        {
            if i > 0 {
                self.row.push(b',');
            }
            self.row.extend_from_slice(self.number.format(v).as_bytes());
        }
        self.row.push(b'\n');
        out.write_all(&self.row)
    }
}
