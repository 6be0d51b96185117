//! The error every trace, truth and sidecar operation returns.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use super::BASE_COLUMNS;
#[cfg(doc)]
use super::{ACCEL_LIMIT_MPS2, GYRO_LIMIT_RAD_S, MAG_LIMIT_UT};

/// What went wrong in a trace file.
#[derive(Debug)]
#[non_exhaustive]
pub enum TraceErrorKind {
    /// Reading or writing failed.
    Io(io::Error),
    /// The file is empty or its first line is not a trace header.
    MissingHeader(String),
    /// A header column is not one of the known ones, or is out of order.
    BadHeader(String),
    /// A row has the wrong number of fields.
    ColumnCount {
        /// Fields the header promises.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a number.
    NotANumber {
        /// Column name.
        column: &'static str,
        /// The text found.
        value: String,
    },
    /// A field is NaN or infinite.
    NotFinite {
        /// Column name.
        column: &'static str,
    },
    /// A value beyond what any configuration of the chip can output ([`ACCEL_LIMIT_MPS2`],
    /// [`GYRO_LIMIT_RAD_S`], [`MAG_LIMIT_UT`]).
    OutOfRange {
        /// Column name.
        column: &'static str,
        /// The value found.
        value: f64,
        /// The largest magnitude allowed, in the column's unit.
        limit: f64,
    },
    /// A timestamp is negative: timestamps count ns from the recording's start or the epoch.
    NegativeTime(i64),
    /// A timestamp is earlier than the row before it.
    TimeBackwards {
        /// Previous timestamp, ns.
        previous_ns: i64,
        /// This row's timestamp, ns.
        t_ns: i64,
    },
    /// The sidecar is not valid JSON or has a field of the wrong type.
    Sidecar(serde_json::Error),
    /// The CSV layer failed (e.g. invalid UTF-8).
    Csv(String),
}

impl fmt::Display for TraceErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "{e}"),
            Self::MissingHeader(found) => write!(
                f,
                "expected a header starting with `#timestamp [ns]`, found {found:?}"
            ),
            Self::BadHeader(msg) => write!(f, "bad header: {msg}"),
            Self::ColumnCount { expected, found } => {
                write!(f, "expected {expected} columns, found {found}")
            }
            Self::NotANumber { column, value } => {
                write!(f, "column `{column}`: {value:?} is not a number")
            }
            Self::NotFinite { column } => write!(f, "column `{column}`: value is not finite"),
            Self::OutOfRange {
                column,
                value,
                limit,
            } => write!(
                f,
                "column `{column}`: {value:e} is beyond ±{limit:.1}, twice the largest full scale \
                 of the ICM-20948 (±16 g, ±2000 °/s, ±4912 µT): not a sensor reading"
            ),
            Self::NegativeTime(t_ns) => write!(
                f,
                "column `{}`: {t_ns} is negative; timestamps count ns from the recording's \
                 start or the epoch",
                BASE_COLUMNS[0]
            ),
            Self::TimeBackwards { previous_ns, t_ns } => write!(
                f,
                "time goes backwards: {t_ns} ns after {previous_ns} ns on the previous row"
            ),
            Self::Sidecar(e) => write!(f, "sidecar: {e}"),
            Self::Csv(e) => write!(f, "{e}"),
        }
    }
}

/// An error in a trace file, naming the file and (for a row) the 1-based line.
#[derive(Debug)]
pub struct TraceError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line, when the error is in a row.
    pub line: Option<u64>,
    /// What went wrong.
    pub kind: TraceErrorKind,
}

impl TraceError {
    pub(super) fn new(path: &Path, line: Option<u64>, kind: TraceErrorKind) -> Self {
        Self {
            path: path.to_path_buf(),
            line,
            kind,
        }
    }
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.path.display(), self.kind),
            None => write!(f, "{}: {}", self.path.display(), self.kind),
        }
    }
}

/// The message already carries the I/O or JSON error's text, so there is no separate
/// `source()`: `{:#}` chains (anyhow) would print it twice. The cause stays in `kind`.
impl std::error::Error for TraceError {}

pub(super) fn csv_error(path: &Path, e: &csv::Error) -> TraceError {
    let line = e.position().map(csv::Position::line);
    let kind = match e.kind() {
        csv::ErrorKind::Io(io) => TraceErrorKind::Io(io::Error::new(io.kind(), io.to_string())),
        _ => TraceErrorKind::Csv(e.to_string()),
    };
    TraceError::new(path, line, kind)
}
