//! The stream `reckon run` writes and `reckon monitor` reads: estimates as text, CSV,
//! JSON lines, or compact binary frames (see [`binary`] and the README, "The stream").

pub mod binary;
pub mod text;

use std::io::{self, Write};

use crate::estimate::Estimate;

/// The output formats of `reckon run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `label:value` pairs, one line per estimate (serial plotters read it).
    #[default]
    Text,
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON object per line.
    Jsonl,
    /// COBS-framed fixed-layout binary frames with a CRC-32 (see the README).
    Binary,
}

impl Format {
    /// The name as `--format` takes it (`jsonl`), for messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Text => "text",
            Self::Csv => "csv",
            Self::Jsonl => "jsonl",
            Self::Binary => "binary",
        }
    }

    /// Bytes one estimate takes on the wire (the longest line for text formats, measured on
    /// typical values; exact for binary).
    #[must_use]
    pub fn typical_bytes_per_estimate(self) -> usize {
        if self == Self::Binary {
            return binary::WIRE_LEN;
        }
        let mut w = EstimateWriter::new(Vec::new(), self);
        let e = text::typical_estimate();
        // Skip the CSV header: it is written once.
        let _ = w.write(&e);
        let first = w.out.len();
        let _ = w.write(&e);
        w.out.len() - first
    }
}

/// Writes estimates in one [`Format`].
///
/// Each estimate is handed to the underlying writer in a single `write_all`, so on a
/// terminal or serial port nothing else written between two estimates can land inside one.
pub struct EstimateWriter<W: Write> {
    out: W,
    format: Format,
    header_done: bool,
    buf: Vec<u8>,
}

impl<W: Write> EstimateWriter<W> {
    /// A writer for `format`; the CSV header is written before the first row.
    pub fn new(out: W, format: Format) -> Self {
        Self {
            out,
            format,
            header_done: false,
            buf: Vec::with_capacity(512),
        }
    }

    /// The format written.
    pub fn format(&self) -> Format {
        self.format
    }

    /// Writes one estimate.
    ///
    /// # Errors
    /// Writing fails.
    pub fn write(&mut self, e: &Estimate) -> io::Result<()> {
        self.buf.clear();
        match self.format {
            Format::Text => text::write_text(&mut self.buf, e),
            Format::Csv => {
                if !self.header_done {
                    self.buf.extend_from_slice(text::CSV_HEADER.as_bytes());
                    self.buf.push(b'\n');
                }
                text::write_csv_row(&mut self.buf, e);
            }
            Format::Jsonl => text::write_jsonl(&mut self.buf, e),
            Format::Binary => {
                self.buf.extend_from_slice(&binary::encode(e));
            }
        }
        self.header_done = true;
        self.out.write_all(&self.buf)
    }

    /// Flushes the underlying writer.
    ///
    /// # Errors
    /// Flushing fails.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_flag_values() {
        use clap::ValueEnum as _;
        for f in Format::value_variants() {
            assert_eq!(f.to_possible_value().unwrap().get_name(), f.name());
        }
    }

    #[test]
    fn binary_carries_100_hz_at_115200_baud() {
        assert_eq!(Format::Binary.typical_bytes_per_estimate(), 91);
        // 8N1: 10 bits a byte.
        let per_s: f64 = 115_200.0 / 10.0 / 91.0;
        assert!(per_s >= 100.0 && (per_s - 126.59).abs() < 0.01, "{per_s}");
        let mut w = EstimateWriter::new(Vec::new(), Format::Binary);
        w.write(&text::typical_estimate()).unwrap();
        assert_eq!(w.into_inner().len(), 91);
        for f in [Format::Text, Format::Csv, Format::Jsonl] {
            let n = f.typical_bytes_per_estimate();
            eprintln!("{f:?}: {n} bytes");
            assert!(n > 91, "{f:?} {n}");
        }
    }
}
