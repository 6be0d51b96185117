//! The canonical trace format, shared by the simulator, recording and replay.
//!
//! A trace is a EuRoC-style IMU CSV (the format Kalibr and VIO datasets read) plus a JSON
//! sidecar `<name>.json` beside it. The CSV header is
//!
//! ```text
//! #timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]
//! ```
//!
//! optionally followed by the magnetometer (`m_RS_S_x [uT]`, `m_RS_S_y [uT]`, `m_RS_S_z [uT]`)
//! and the die temperature (`temp_S [degC]`). Timestamps are integer nanoseconds; all vectors
//! are in the body frame of the ICM-20948 as printed on the Sense HAT (B) (the magnetometer
//! already mapped from the AK09916's own axes into that frame).
//!
//! Ground truth from the simulator goes in a second CSV, `<name>.truth.csv` (see
//! [`TruthSample`]), one row per IMU row.
//!
//! Every error names the file and, for a malformed row, the line.
//!
//! ```
//! use host_sim::trace::{ImuSample, TraceReader, TraceWriter, Columns};
//!
//! let mut buf = Vec::new();
//! let mut w = TraceWriter::new(&mut buf, Columns::default()).unwrap();
//! w.write(&ImuSample::new(0, [0.0; 3], [0.0, 0.0, 9.80665])).unwrap();
//! w.write(&ImuSample::new(10_000_000, [0.01, 0.0, 0.0], [0.0, 0.0, 9.8])).unwrap();
//! drop(w);
//!
//! let r = TraceReader::new(buf.as_slice(), "mem.csv").unwrap();
//! let rows: Vec<ImuSample> = r.collect::<Result<_, _>>().unwrap();
//! assert_eq!(rows.len(), 2);
//! assert_eq!(rows[1].gyro_rad_s[0], 0.01);
//! ```

use std::fmt;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};
use serde_json::{Map, Value};

/// Standard gravity, m/s², as the traces use it (its own copy: the simulator depends on
/// neither imu-driver nor fusion-core, so it checks the driver rather than sharing its facts).
pub const G_MPS2: f64 = 9.80665;

/// The seven columns every trace has, in order.
pub const BASE_COLUMNS: [&str; 7] = [
    "#timestamp [ns]",
    "w_RS_S_x [rad s^-1]",
    "w_RS_S_y [rad s^-1]",
    "w_RS_S_z [rad s^-1]",
    "a_RS_S_x [m s^-2]",
    "a_RS_S_y [m s^-2]",
    "a_RS_S_z [m s^-2]",
];
/// Optional magnetometer columns, µT, body frame.
pub const MAG_COLUMNS: [&str; 3] = ["m_RS_S_x [uT]", "m_RS_S_y [uT]", "m_RS_S_z [uT]"];
/// Optional die-temperature column, °C.
pub const TEMP_COLUMN: &str = "temp_S [degC]";

/// The largest accelerometer value a trace may hold, m/s²: twice the ICM-20948's largest
/// full scale (±16 g). No configuration of the chip outputs more, and the margin leaves room
/// for a calibration's scale and offset; anything beyond is corrupt data, not motion.
pub const ACCEL_LIMIT_MPS2: f64 = 2.0 * 16.0 * G_MPS2;
/// The largest angular rate a trace may hold, rad/s: twice the largest full scale (±2000 °/s).
pub const GYRO_LIMIT_RAD_S: f64 = 2.0 * 2000.0 * std::f64::consts::PI / 180.0;
/// The largest magnetic field a trace may hold, µT: twice the AK09916's range (±4912 µT).
pub const MAG_LIMIT_UT: f64 = 2.0 * 4912.0;

/// Which optional columns a trace carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Columns {
    /// Magnetometer, µT.
    pub mag: bool,
    /// Die temperature, °C.
    pub temp: bool,
}

impl Columns {
    /// Number of CSV columns.
    #[must_use]
    pub fn count(self) -> usize {
        7 + if self.mag { 3 } else { 0 } + usize::from(self.temp)
    }

    /// The header fields in order.
    #[must_use]
    pub fn header(self) -> Vec<&'static str> {
        let mut h = BASE_COLUMNS.to_vec();
        if self.mag {
            h.extend(MAG_COLUMNS);
        }
        if self.temp {
            h.push(TEMP_COLUMN);
        }
        h
    }
}

/// One IMU sample of a trace.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Time, ns (usually from the first sample).
    pub t_ns: i64,
    /// Angular rate, rad/s, body frame.
    pub gyro_rad_s: [f64; 3],
    /// Specific force, m/s², body frame (reads +9.81 on z when the board lies flat).
    pub accel_mps2: [f64; 3],
    /// Magnetic field, µT, body frame, when the trace has it.
    pub mag_ut: Option<[f64; 3]>,
    /// Die temperature, °C, when the trace has it.
    pub temp_c: Option<f64>,
}

impl ImuSample {
    /// A 6-axis sample.
    #[must_use]
    pub fn new(t_ns: i64, gyro_rad_s: [f64; 3], accel_mps2: [f64; 3]) -> Self {
        Self {
            t_ns,
            gyro_rad_s,
            accel_mps2,
            mag_ut: None,
            temp_c: None,
        }
    }

    /// Time in seconds.
    #[must_use]
    pub fn t_s(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }

    /// True when the six IMU values equal `other`'s exactly (a poller faster than the sensor
    /// read the same registers twice).
    #[must_use]
    pub fn same_imu_values(&self, other: &Self) -> bool {
        self.gyro_rad_s == other.gyro_rad_s && self.accel_mps2 == other.accel_mps2
    }
}

/// What a poller reading every `period_ns` from `first_ns` on gets from `samples` (in time
/// order): at each read the newest sample not after it, as (its index, the read's time), ns,
/// until the read that sees the last sample. A poller slower than the sensor skips samples
/// (a 10 Hz recording of a simulated 225 Hz one); one faster reads a sample again. Reads
/// before the first sample get nothing.
///
/// # Panics
/// If `period_ns` is not positive.
#[must_use]
pub fn newest_at_each_read(
    samples: &[ImuSample],
    first_ns: i64,
    period_ns: i64,
) -> Vec<(usize, i64)> {
    assert!(period_ns > 0, "a poller's period must be positive");
    let mut reads = Vec::new();
    let mut seen = 0;
    let mut read_ns = first_ns;
    while seen < samples.len() {
        seen += samples[seen..].partition_point(|s| s.t_ns <= read_ns);
        if seen > 0 {
            reads.push((seen - 1, read_ns));
        }
        read_ns += period_ns;
    }
    reads
}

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
    fn new(path: &Path, line: Option<u64>, kind: TraceErrorKind) -> Self {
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

fn column_name(columns: Columns, index: usize) -> &'static str {
    match index {
        0..7 => BASE_COLUMNS[index],
        7..10 if columns.mag => MAG_COLUMNS[index - 7],
        _ => TEMP_COLUMN,
    }
}

/// Parses the header line into the optional columns it announces.
fn parse_header(fields: &[&str]) -> Result<Columns, TraceErrorKind> {
    let first = fields.first().copied().unwrap_or("");
    if !first.trim().starts_with("#timestamp") {
        return Err(TraceErrorKind::MissingHeader(fields.join(",")));
    }
    if fields.len() < 7 {
        return Err(TraceErrorKind::BadHeader(format!(
            "expected at least the 7 IMU columns, found {}",
            fields.len()
        )));
    }
    let names: Vec<&str> = fields.iter().map(|f| f.trim()).collect();
    for (i, (got, want)) in names.iter().zip(BASE_COLUMNS).enumerate().skip(1) {
        if *got != want {
            return Err(TraceErrorKind::BadHeader(format!(
                "column {} is `{got}`, expected `{want}`",
                i + 1
            )));
        }
    }
    let rest = &names[7..];
    let columns = match rest {
        [] => Columns::default(),
        [t] if *t == TEMP_COLUMN => Columns {
            mag: false,
            temp: true,
        },
        [x, y, z] if [*x, *y, *z] == MAG_COLUMNS => Columns {
            mag: true,
            temp: false,
        },
        [x, y, z, t] if [*x, *y, *z] == MAG_COLUMNS && *t == TEMP_COLUMN => Columns {
            mag: true,
            temp: true,
        },
        _ => {
            return Err(TraceErrorKind::BadHeader(format!(
                "unknown optional columns {rest:?}; expected {MAG_COLUMNS:?} and/or `{TEMP_COLUMN}`"
            )));
        }
    };
    Ok(columns)
}

/// Streams the rows of a trace CSV, checking each one.
///
/// Yields `Err` for a malformed row and carries on with the next one, so a caller can choose
/// to stop at the first error ([`Iterator::collect`] into a `Result`) or to skip bad rows.
pub struct TraceReader<R: Read> {
    path: PathBuf,
    columns: Columns,
    records: csv::StringRecordsIntoIter<R>,
    previous_ns: Option<i64>,
}

impl TraceReader<BufReader<File>> {
    /// Opens a trace CSV and reads its header.
    ///
    /// # Errors
    /// The file cannot be opened, or its first line is not a trace header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, TraceError> {
        let path = path.as_ref();
        let file =
            File::open(path).map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))?;
        Self::new(BufReader::with_capacity(1 << 16, file), path)
    }
}

impl<R: Read> TraceReader<R> {
    /// Reads the header from `reader`; `path` is used in error messages.
    ///
    /// # Errors
    /// The input is empty or its first line is not a trace header.
    pub fn new(reader: R, path: impl AsRef<Path>) -> Result<Self, TraceError> {
        let path = path.as_ref().to_path_buf();
        let mut records = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(None)
            .from_reader(reader)
            .into_records();
        let header = match records.next() {
            None => {
                return Err(TraceError::new(
                    &path,
                    Some(1),
                    TraceErrorKind::MissingHeader(String::new()),
                ));
            }
            Some(Err(e)) => return Err(csv_error(&path, &e)),
            Some(Ok(h)) => h,
        };
        let fields: Vec<&str> = header.iter().collect();
        let columns = parse_header(&fields).map_err(|k| TraceError::new(&path, Some(1), k))?;
        Ok(Self {
            path,
            columns,
            records,
            previous_ns: None,
        })
    }

    /// The optional columns this trace has.
    #[must_use]
    pub fn columns(&self) -> Columns {
        self.columns
    }

    /// The file name used in errors.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn parse_row(&mut self, record: &csv::StringRecord) -> Result<ImuSample, TraceError> {
        let line = record.position().map(csv::Position::line);
        let err = |kind| TraceError::new(&self.path, line, kind);
        let expected = self.columns.count();
        if record.len() != expected {
            return Err(err(TraceErrorKind::ColumnCount {
                expected,
                found: record.len(),
            }));
        }
        let t_ns = time_field(&record[0], BASE_COLUMNS[0]).map_err(err)?;
        let mut values = [0.0_f64; 11];
        for (i, text) in record.iter().enumerate().skip(1) {
            let column = column_name(self.columns, i);
            let v = number_field(text, column).map_err(err)?;
            let limit = match i {
                1..4 => GYRO_LIMIT_RAD_S,
                4..7 => ACCEL_LIMIT_MPS2,
                7..10 if self.columns.mag => MAG_LIMIT_UT,
                _ => f64::INFINITY,
            };
            if v.abs() > limit {
                return Err(err(TraceErrorKind::OutOfRange {
                    column,
                    value: v,
                    limit,
                }));
            }
            values[i] = v;
        }
        if let Some(previous_ns) = self.previous_ns
            && t_ns < previous_ns
        {
            return Err(err(TraceErrorKind::TimeBackwards { previous_ns, t_ns }));
        }
        self.previous_ns = Some(t_ns);
        let mag_ut = self.columns.mag.then(|| [values[7], values[8], values[9]]);
        let temp_c = self.columns.temp.then(|| values[expected - 1]);
        Ok(ImuSample {
            t_ns,
            gyro_rad_s: [values[1], values[2], values[3]],
            accel_mps2: [values[4], values[5], values[6]],
            mag_ut,
            temp_c,
        })
    }
}

fn csv_error(path: &Path, e: &csv::Error) -> TraceError {
    let line = e.position().map(csv::Position::line);
    let kind = match e.kind() {
        csv::ErrorKind::Io(io) => TraceErrorKind::Io(io::Error::new(io.kind(), io.to_string())),
        _ => TraceErrorKind::Csv(e.to_string()),
    };
    TraceError::new(path, line, kind)
}

impl<R: Read> Iterator for TraceReader<R> {
    type Item = Result<ImuSample, TraceError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let record = match self.records.next()? {
                Ok(r) => r,
                Err(e) => return Some(Err(csv_error(&self.path, &e))),
            };
            // Blank lines carry no sample.
            if record.len() == 1 && record[0].is_empty() {
                continue;
            }
            return Some(self.parse_row(&record));
        }
    }
}

/// Writes trace rows in the canonical format.
///
/// Floats are written in Rust's shortest round-trip form, so a written trace reads back
/// bit-identical and the same input always gives byte-identical files.
pub struct TraceWriter<W: Write> {
    out: W,
    columns: Columns,
    line: String,
}

impl TraceWriter<BufWriter<File>> {
    /// Creates `path` (failing if it exists, so a recording is never overwritten by accident)
    /// and writes the header.
    ///
    /// # Errors
    /// The file exists or cannot be created.
    pub fn create_new(path: impl AsRef<Path>, columns: Columns) -> Result<Self, TraceError> {
        let path = path.as_ref();
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))?;
        Self::new(BufWriter::new(file), columns)
            .map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))
    }
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header for `columns` to `out`.
    ///
    /// # Errors
    /// Writing fails.
    pub fn new(mut out: W, columns: Columns) -> io::Result<Self> {
        writeln!(out, "{}", columns.header().join(","))?;
        Ok(Self {
            out,
            columns,
            line: String::with_capacity(256),
        })
    }

    /// The optional columns written.
    #[must_use]
    pub fn columns(&self) -> Columns {
        self.columns
    }

    /// Writes one row. Optional values the sample lacks are written as `nan` only if the
    /// trace was created with that column; prefer creating the writer with the right columns.
    ///
    /// # Errors
    /// Writing fails.
    pub fn write(&mut self, s: &ImuSample) -> io::Result<()> {
        use fmt::Write as _;
        let line = &mut self.line;
        line.clear();
        let _ = write!(line, "{}", s.t_ns);
        for v in s.gyro_rad_s.iter().chain(&s.accel_mps2) {
            let _ = write!(line, ",{v}");
        }
        if self.columns.mag {
            for v in s.mag_ut.unwrap_or([f64::NAN; 3]) {
                let _ = write!(line, ",{v}");
            }
        }
        if self.columns.temp {
            let _ = write!(line, ",{}", s.temp_c.unwrap_or(f64::NAN));
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())
    }

    /// Flushes buffered rows to the underlying writer (and, for a file, to the OS).
    ///
    /// # Errors
    /// Writing fails.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and returns the underlying writer.
    ///
    /// # Errors
    /// Flushing fails.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Ground truth for one sample, as the simulator knows it.
///
/// The navigation frame is ENU (x east, y north, z up); `q_nb` rotates body-frame vectors
/// into it. Written to `<name>.truth.csv` with the header [`TRUTH_COLUMNS`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthSample {
    /// Time, ns, matching the IMU row.
    pub t_ns: i64,
    /// Position, m, navigation frame (ENU).
    pub position_m: [f64; 3],
    /// Velocity, m/s, navigation frame (ENU).
    pub velocity_mps: [f64; 3],
    /// Orientation, unit quaternion `[w, x, y, z]`, body → navigation.
    pub q_nb: [f64; 4],
    /// True angular rate, rad/s, body frame.
    pub gyro_rad_s: [f64; 3],
    /// True specific force, m/s², body frame.
    pub accel_mps2: [f64; 3],
}

/// Header of a ground-truth CSV.
pub const TRUTH_COLUMNS: [&str; 17] = [
    "#timestamp [ns]",
    "p_x [m]",
    "p_y [m]",
    "p_z [m]",
    "v_x [m s^-1]",
    "v_y [m s^-1]",
    "v_z [m s^-1]",
    "q_w []",
    "q_x []",
    "q_y []",
    "q_z []",
    "w_x [rad s^-1]",
    "w_y [rad s^-1]",
    "w_z [rad s^-1]",
    "f_x [m s^-2]",
    "f_y [m s^-2]",
    "f_z [m s^-2]",
];

/// The UTF-8 byte order mark some (Windows) editors put at the start of a text file, which
/// no parser here expects.
pub const UTF8_BOM: &str = "\u{feff}";

/// Reads a text file (JSON, a segment file, a recorder's output) without a leading
/// [`UTF8_BOM`].
///
/// # Errors
/// The file cannot be read or is not UTF-8.
pub fn read_text(path: impl AsRef<Path>) -> io::Result<String> {
    let mut text = std::fs::read_to_string(path)?;
    if text.starts_with(UTF8_BOM) {
        text.drain(..UTF8_BOM.len());
    }
    Ok(text)
}

/// `bytes` without a leading UTF-8 byte order mark (see [`read_text`]).
#[must_use]
pub fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(UTF8_BOM.as_bytes()).unwrap_or(bytes)
}

/// The truth file that belongs to a trace: `a/b.csv` → `a/b.truth.csv`.
#[must_use]
pub fn truth_path(trace_csv: &Path) -> PathBuf {
    trace_csv.with_extension("truth.csv")
}

/// The sidecar that belongs to a trace: `a/b.csv` → `a/b.json`.
#[must_use]
pub fn sidecar_path(trace_csv: &Path) -> PathBuf {
    trace_csv.with_extension("json")
}

/// Writes ground-truth rows.
pub struct TruthWriter<W: Write> {
    out: W,
    line: String,
}

impl<W: Write> TruthWriter<W> {
    /// Writes the header.
    ///
    /// # Errors
    /// Writing fails.
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{}", TRUTH_COLUMNS.join(","))?;
        Ok(Self {
            out,
            line: String::with_capacity(384),
        })
    }

    /// Writes one row.
    ///
    /// # Errors
    /// Writing fails.
    pub fn write(&mut self, s: &TruthSample) -> io::Result<()> {
        use fmt::Write as _;
        let line = &mut self.line;
        line.clear();
        let _ = write!(line, "{}", s.t_ns);
        let values = s
            .position_m
            .iter()
            .chain(&s.velocity_mps)
            .chain(&s.q_nb)
            .chain(&s.gyro_rad_s)
            .chain(&s.accel_mps2);
        for v in values {
            let _ = write!(line, ",{v}");
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())
    }

    /// Flushes buffered rows to the underlying writer.
    ///
    /// # Errors
    /// Writing fails.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and returns the underlying writer.
    ///
    /// # Errors
    /// Flushing fails.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Reads a whole ground-truth CSV.
///
/// # Errors
/// The file cannot be read, or a row is malformed (the error names the line).
pub fn read_truth(path: impl AsRef<Path>) -> Result<Vec<TruthSample>, TraceError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))?;
    let mut records = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(BufReader::new(file))
        .into_records();
    match records.next() {
        Some(Ok(h)) if h.iter().eq(TRUTH_COLUMNS.iter().copied()) => {}
        Some(Ok(h)) => {
            return Err(TraceError::new(
                path,
                Some(1),
                TraceErrorKind::BadHeader(format!(
                    "expected the truth header {TRUTH_COLUMNS:?}, found {:?}",
                    h.iter().collect::<Vec<_>>()
                )),
            ));
        }
        Some(Err(e)) => return Err(csv_error(path, &e)),
        None => {
            return Err(TraceError::new(
                path,
                Some(1),
                TraceErrorKind::MissingHeader(String::new()),
            ));
        }
    }
    let mut out = Vec::new();
    let mut previous_ns = None;
    for record in records {
        let record = record.map_err(|e| csv_error(path, &e))?;
        let line = record.position().map(csv::Position::line);
        let err = |kind| TraceError::new(path, line, kind);
        if record.len() != TRUTH_COLUMNS.len() {
            return Err(err(TraceErrorKind::ColumnCount {
                expected: TRUTH_COLUMNS.len(),
                found: record.len(),
            }));
        }
        let t_ns = time_field(&record[0], TRUTH_COLUMNS[0]).map_err(err)?;
        let mut v = [0.0_f64; 16];
        for (i, slot) in v.iter_mut().enumerate() {
            *slot = number_field(&record[i + 1], TRUTH_COLUMNS[i + 1]).map_err(err)?;
        }
        if let Some(previous_ns) = previous_ns
            && t_ns < previous_ns
        {
            return Err(err(TraceErrorKind::TimeBackwards { previous_ns, t_ns }));
        }
        previous_ns = Some(t_ns);
        out.push(TruthSample {
            t_ns,
            position_m: [v[0], v[1], v[2]],
            velocity_mps: [v[3], v[4], v[5]],
            q_nb: [v[6], v[7], v[8], v[9]],
            gyro_rad_s: [v[10], v[11], v[12]],
            accel_mps2: [v[13], v[14], v[15]],
        });
    }
    Ok(out)
}

/// A row's timestamp field (`column`), ns: an integer, never negative.
fn time_field(text: &str, column: &'static str) -> Result<i64, TraceErrorKind> {
    let t_ns: i64 = text.parse().map_err(|_| TraceErrorKind::NotANumber {
        column,
        value: text.to_owned(),
    })?;
    if t_ns < 0 {
        return Err(TraceErrorKind::NegativeTime(t_ns));
    }
    Ok(t_ns)
}

/// A row's value field (`column`): a finite number.
fn number_field(text: &str, column: &'static str) -> Result<f64, TraceErrorKind> {
    let v: f64 = text.parse().map_err(|_| TraceErrorKind::NotANumber {
        column,
        value: text.to_owned(),
    })?;
    if !v.is_finite() {
        return Err(TraceErrorKind::NotFinite { column });
    }
    Ok(v)
}

/// A sidecar value as the file states it: the typed value, or anything else (words such as
/// `"unknown (half a table length)"`, `null`), kept as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
enum Stated<T> {
    Value(T),
    Words(Value),
}

/// Deserializes a present field (even `null`) as `Some`, so that words round-trip.
fn stated<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Stated<T>>, D::Error> {
    Stated::deserialize(d).map(Some)
}

/// Splits a stated value into the typed field; words go to `extra` under `key`.
fn split<T>(stated: Option<Stated<T>>, key: &str, extra: &mut Map<String, Value>) -> Option<T> {
    match stated? {
        Stated::Value(v) => Some(v),
        Stated::Words(w) => {
            extra.insert(key.to_owned(), w);
            None
        }
    }
}

/// The inverse of [`split`]: a typed value wins over words kept in `extra`.
fn join<T>(value: Option<T>, key: &str, extra: &mut Map<String, Value>) -> Option<Stated<T>> {
    let words = extra.remove(key);
    value.map(Stated::Value).or(words.map(Stated::Words))
}

/// [`GroundTruth`] as the file has it.
#[derive(Serialize, Deserialize)]
struct RawGroundTruth {
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    path: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    distance_m: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    returns_to_start: Option<Stated<bool>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    distance_travelled_m: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    tilt_deg: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    confidence: Option<Stated<String>>,
    #[serde(flatten)]
    extra: Map<String, Value>,
}

/// What is known of where the board went during a trace.
///
/// Real recordings state their ground truth in words as often as in numbers. A typed field
/// stated in words or as another type (e.g. `"distance_m": "unknown (half a table
/// length)"`) reads as `None` and its value stays in `extra` under the field's own name, so
/// it is written back unchanged and a reader can tell "not stated" from "stated otherwise";
/// [`Sidecar::warnings`] names it unless it is `null` or words starting with `unknown`.
/// Everything else is kept in `extra` too.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawGroundTruth", into = "RawGroundTruth")]
pub struct GroundTruth {
    /// Path shape: `there_and_back`, `repeated_there_and_back`, `one_way`, `square`,
    /// `tilt`, `stationary`, ...
    pub path: Option<String>,
    /// The leg or side length, m.
    pub distance_m: Option<f64>,
    /// Whether the board ends where it started.
    pub returns_to_start: Option<bool>,
    /// Total path length, m.
    pub distance_travelled_m: Option<f64>,
    /// Final tilt, degrees, for tilt recordings.
    pub tilt_deg: Option<f64>,
    /// How sure the source is (`documented`, `file_name`, `simulated`, ...).
    pub confidence: Option<String>,
    /// Everything else the sidecar says about the truth, and typed fields stated otherwise.
    pub extra: Map<String, Value>,
}

impl From<RawGroundTruth> for GroundTruth {
    fn from(r: RawGroundTruth) -> Self {
        let mut extra = r.extra;
        Self {
            path: split(r.path, "path", &mut extra),
            distance_m: split(r.distance_m, "distance_m", &mut extra),
            returns_to_start: split(r.returns_to_start, "returns_to_start", &mut extra),
            distance_travelled_m: split(r.distance_travelled_m, "distance_travelled_m", &mut extra),
            tilt_deg: split(r.tilt_deg, "tilt_deg", &mut extra),
            confidence: split(r.confidence, "confidence", &mut extra),
            extra,
        }
    }
}

impl From<GroundTruth> for RawGroundTruth {
    fn from(g: GroundTruth) -> Self {
        let mut extra = g.extra;
        Self {
            path: join(g.path, "path", &mut extra),
            distance_m: join(g.distance_m, "distance_m", &mut extra),
            returns_to_start: join(g.returns_to_start, "returns_to_start", &mut extra),
            distance_travelled_m: join(g.distance_travelled_m, "distance_travelled_m", &mut extra),
            tilt_deg: join(g.tilt_deg, "tilt_deg", &mut extra),
            confidence: join(g.confidence, "confidence", &mut extra),
            extra,
        }
    }
}

/// [`Sidecar`] as the file has it.
#[derive(Serialize, Deserialize)]
struct RawSidecar {
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    name: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    scenario: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    rate_hz: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    gravity_restored: Option<Stated<bool>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    ground_truth: Option<Stated<GroundTruth>>,
    #[serde(flatten)]
    extra: Map<String, Value>,
}

/// The JSON sidecar `<name>.json` beside a trace.
///
/// Only the fields the tools act on are typed; every other field (provenance, statistics,
/// notes) is kept in `extra` and written back unchanged. A typed field stated in words or as
/// another type (`"rate_hz": "fast"`, `"name": 5`) reads as `None`, keeps its value in
/// `extra`, and is named by [`warnings`](Self::warnings), as in [`GroundTruth`]: the file
/// still loads.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawSidecar", into = "RawSidecar")]
pub struct Sidecar {
    /// Trace name (the CSV's stem).
    pub name: Option<String>,
    /// Scenario, e.g. `there_and_back_1d` or the simulator's scenario name.
    pub scenario: Option<String>,
    /// Sample rate of the rows, Hz.
    pub rate_hz: Option<f64>,
    /// The course's recorder subtracted its start-up mean and nominal gravity was added back
    /// on z: the accelerometer bias and start-up tilt are gone from this trace.
    pub gravity_restored: Option<bool>,
    /// Where the board went.
    pub ground_truth: Option<GroundTruth>,
    /// Everything else, and typed fields stated otherwise.
    pub extra: Map<String, Value>,
}

impl From<RawSidecar> for Sidecar {
    fn from(r: RawSidecar) -> Self {
        let mut extra = r.extra;
        Self {
            name: split(r.name, "name", &mut extra),
            scenario: split(r.scenario, "scenario", &mut extra),
            rate_hz: split(r.rate_hz, "rate_hz", &mut extra),
            gravity_restored: split(r.gravity_restored, "gravity_restored", &mut extra),
            ground_truth: split(r.ground_truth, "ground_truth", &mut extra),
            extra,
        }
    }
}

impl From<Sidecar> for RawSidecar {
    fn from(s: Sidecar) -> Self {
        let mut extra = s.extra;
        Self {
            name: join(s.name, "name", &mut extra),
            scenario: join(s.scenario, "scenario", &mut extra),
            rate_hz: join(s.rate_hz, "rate_hz", &mut extra),
            gravity_restored: join(s.gravity_restored, "gravity_restored", &mut extra),
            ground_truth: join(s.ground_truth, "ground_truth", &mut extra),
            extra,
        }
    }
}

/// A warning for a typed field stated otherwise (`words`, kept in `extra`), unless that is
/// `null` or the `unknown ...` real sidecars use for a truth nobody recorded.
fn stated_otherwise(
    label: &str,
    expected: &str,
    typed: bool,
    words: Option<&Value>,
) -> Option<String> {
    let words = words.filter(|_| !typed)?;
    let unknown = words.is_null() || words.as_str().is_some_and(|w| w.starts_with("unknown"));
    (!unknown).then(|| format!("`{label}` is {words}, not {expected}; read as unknown"))
}

impl Sidecar {
    /// What a command should warn about: a typed field stated as something else than its
    /// type (words, a number for a name, ...) other than `null` or `unknown ...`, which the
    /// tools read as unknown. One line per field, naming it.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        let (number, yes_no, string) = ("a number", "true or false", "a string");
        let mut out: Vec<String> = [
            ("name", string, self.name.is_some()),
            ("scenario", string, self.scenario.is_some()),
            ("rate_hz", number, self.rate_hz.is_some()),
            ("gravity_restored", yes_no, self.gravity_restored.is_some()),
            ("ground_truth", "an object", self.ground_truth.is_some()),
        ]
        .into_iter()
        .filter_map(|(key, expected, typed)| {
            stated_otherwise(key, expected, typed, self.extra.get(key))
        })
        .collect();
        if let Some(g) = &self.ground_truth {
            out.extend(
                [
                    ("path", string, g.path.is_some()),
                    ("distance_m", number, g.distance_m.is_some()),
                    ("returns_to_start", yes_no, g.returns_to_start.is_some()),
                    (
                        "distance_travelled_m",
                        number,
                        g.distance_travelled_m.is_some(),
                    ),
                    ("tilt_deg", number, g.tilt_deg.is_some()),
                    ("confidence", string, g.confidence.is_some()),
                ]
                .into_iter()
                .filter_map(|(key, expected, typed)| {
                    let label = format!("ground_truth.{key}");
                    stated_otherwise(&label, expected, typed, g.extra.get(key))
                }),
            );
        }
        out
    }

    /// Reads a sidecar file.
    ///
    /// # Errors
    /// The file cannot be read or is not a JSON object of the right shape.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, TraceError> {
        let path = path.as_ref();
        let text =
            read_text(path).map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))?;
        serde_json::from_str(&text).map_err(|e| {
            let line = Some(e.line() as u64);
            TraceError::new(path, line, TraceErrorKind::Sidecar(e))
        })
    }

    /// Writes the sidecar atomically: to a temporary file beside it, then renamed into place,
    /// so a reader never sees half a sidecar.
    ///
    /// # Errors
    /// Writing or renaming fails.
    pub fn write_atomic(&self, path: impl AsRef<Path>) -> Result<(), TraceError> {
        let path = path.as_ref();
        let io_err = |e| TraceError::new(path, None, TraceErrorKind::Io(e));
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| TraceError::new(path, None, TraceErrorKind::Sidecar(e)))?;
        let mut f = File::create(&tmp).map_err(io_err)?;
        f.write_all(text.as_bytes()).map_err(io_err)?;
        f.write_all(b"\n").map_err(io_err)?;
        f.sync_all().map_err(io_err)?;
        std::fs::rename(&tmp, path).map_err(io_err)
    }
}

/// A whole trace in memory: its rows and, when present, its sidecar.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// The CSV file it came from.
    pub path: PathBuf,
    /// Optional columns present.
    pub columns: Columns,
    /// The rows, in file order.
    pub samples: Vec<ImuSample>,
    /// `<name>.json`, if it exists beside the CSV.
    pub sidecar: Option<Sidecar>,
}

impl Trace {
    /// Reads a trace CSV and, if present, its sidecar. Stops at the first malformed row.
    ///
    /// # Errors
    /// The CSV cannot be read or has a malformed row (the error names file and line), or the
    /// sidecar exists but is not valid.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, TraceError> {
        let path = path.as_ref();
        let reader = TraceReader::open(path)?;
        let columns = reader.columns();
        let samples = reader.collect::<Result<Vec<_>, _>>()?;
        let side = sidecar_path(path);
        let sidecar = if side.exists() {
            Some(Sidecar::read(&side)?)
        } else {
            None
        };
        Ok(Self {
            path: path.to_path_buf(),
            columns,
            samples,
            sidecar,
        })
    }

    /// Median interval between consecutive rows, s (0 for fewer than two rows).
    #[must_use]
    pub fn median_period_s(&self) -> f64 {
        median_period_s(&self.samples)
    }

    /// Duration from the first to the last row, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.t_ns.saturating_sub(a.t_ns) as f64 * 1e-9,
            _ => 0.0,
        }
    }
}

/// Median interval between consecutive samples, s (0 for fewer than two): what
/// [`Trace::median_period_s`] gives, for samples not in a [`Trace`].
#[must_use]
pub fn median_period_s(samples: &[ImuSample]) -> f64 {
    let mut dt: Vec<i64> = samples
        .windows(2)
        .map(|w| w[1].t_ns.saturating_sub(w[0].t_ns))
        .collect();
    median_ns(&mut dt).map_or(0.0, |m| m as f64 * 1e-9)
}

/// The median of `values_ns` (of an even count, the upper of the two middle ones), which it
/// reorders; `None` when empty.
pub fn median_ns(values_ns: &mut [i64]) -> Option<i64> {
    if values_ns.is_empty() {
        return None;
    }
    let mid = values_ns.len() / 2;
    Some(*values_ns.select_nth_unstable(mid).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

    fn read(text: &str) -> Result<Vec<ImuSample>, TraceError> {
        TraceReader::new(text.as_bytes(), "t.csv")?.collect()
    }

    #[test]
    fn a_poller_gets_the_newest_sample_at_each_read() {
        let at = |ts: &[i64]| -> Vec<ImuSample> {
            ts.iter()
                .map(|&t| ImuSample::new(t, [0.0; 3], [0.0; 3]))
                .collect()
        };
        // Slower than the sensor: samples skipped.
        let fast = at(&[0, 10, 20, 30, 40, 50]);
        assert_eq!(
            newest_at_each_read(&fast, 5, 25),
            [(0, 5), (3, 30), (5, 55)]
        );
        // Faster than the sensor (or a gap): a sample read again.
        let gap = at(&[0, 10, 100]);
        assert_eq!(
            newest_at_each_read(&gap, 0, 25),
            [(0, 0), (1, 25), (1, 50), (1, 75), (2, 100)]
        );
        // Reads before the first sample get nothing.
        assert_eq!(
            newest_at_each_read(&at(&[50, 60]), 0, 25),
            [(0, 50), (1, 75)]
        );
        assert_eq!(newest_at_each_read(&[], 0, 25), []);
    }

    #[test]
    fn reads_rows_and_optional_columns() {
        let text = format!(
            "{HEADER},m_RS_S_x [uT],m_RS_S_y [uT],m_RS_S_z [uT],temp_S [degC]\n\
             0,0.1,0.2,0.3,1,2,3,10,20,30,25.5\r\n\
             \n\
             5,-0.1,-0.2,-0.3,-1,-2,-3,-10,-20,-30,26\n"
        );
        let rows = read(&text).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].gyro_rad_s, [0.1, 0.2, 0.3]);
        assert_eq!(rows[0].accel_mps2, [1.0, 2.0, 3.0]);
        assert_eq!(rows[0].mag_ut, Some([10.0, 20.0, 30.0]));
        assert_eq!(rows[0].temp_c, Some(25.5));
        assert_eq!(rows[1].t_ns, 5);
        assert_eq!(rows[1].mag_ut, Some([-10.0, -20.0, -30.0]));
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = read(&format!("{HEADER}\n0,0,0,0,0,0,9.8\n1,0,0,0,0,0\n")).unwrap_err();
        assert_eq!(e.to_string(), "t.csv:3: expected 7 columns, found 6");

        let e = read(&format!("{HEADER}\n0,0,0,0,0,abc,9.8\n")).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().contains("a_RS_S_y [m s^-2]"), "{e}");
        assert!(e.to_string().contains("\"abc\""), "{e}");

        let e = read(&format!("{HEADER}\n10,0,0,0,0,0,9.8\n9,0,0,0,0,0,9.8\n")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv:3: time goes backwards: 9 ns after 10 ns on the previous row"
        );

        let e = read(&format!("{HEADER}\n0.5,0,0,0,0,0,9.8\n")).unwrap_err();
        assert!(e.to_string().contains("#timestamp [ns]"), "{e}");

        let e = read(&format!("{HEADER}\n0,0,0,0,0,inf,9.8\n")).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }

    #[test]
    fn rejects_bad_headers() {
        let e = read("").unwrap_err();
        assert!(matches!(e.kind, TraceErrorKind::MissingHeader(_)));
        let e = read("time,ax,ay\n").unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = read(&format!("{HEADER},extra\n")).unwrap_err();
        assert!(e.to_string().contains("unknown optional columns"), "{e}");
        let swapped = HEADER.replace("w_RS_S_x", "w_RS_S_q");
        assert!(read(&swapped).is_err());
    }

    #[test]
    fn equal_timestamps_are_allowed() {
        let rows = read(&format!("{HEADER}\n1,0,0,0,0,0,9.8\n1,0,0,0,0,0,9.8\n")).unwrap();
        assert!(rows[0].same_imu_values(&rows[1]));
    }

    #[test]
    fn writer_round_trips_bit_exactly() {
        let samples = [
            ImuSample {
                t_ns: 0,
                gyro_rad_s: [0.1, -1e-9, 3.0],
                accel_mps2: [0.0, -0.0, 9.80665],
                mag_ut: Some([12.5, -3.25, 40.0]),
                temp_c: Some(24.123_456_789),
            },
            ImuSample {
                t_ns: 9_999_999_999,
                gyro_rad_s: [f64::MIN_POSITIVE, 1.0 / 3.0, -2.0 / 7.0],
                accel_mps2: [-156.906_4, -1e-300, 0.1 + 0.2],
                mag_ut: Some([0.0; 3]),
                temp_c: Some(-40.0),
            },
        ];
        let mut w = TraceWriter::new(
            Vec::new(),
            Columns {
                mag: true,
                temp: true,
            },
        )
        .unwrap();
        for s in &samples {
            w.write(s).unwrap();
        }
        let bytes = w.into_inner().unwrap();
        let back = read(std::str::from_utf8(&bytes).unwrap()).unwrap();
        assert_eq!(back, samples);
    }

    #[test]
    fn truth_round_trips_and_checks_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.truth.csv");
        let s = TruthSample {
            t_ns: 7,
            position_m: [1.0, 2.0, 3.0],
            velocity_mps: [0.1, 0.2, 0.3],
            q_nb: [1.0, 0.0, 0.0, 0.0],
            gyro_rad_s: [0.0, 0.0, 0.5],
            accel_mps2: [0.0, 0.0, G_MPS2],
        };
        let mut w = TruthWriter::new(File::create(&path).unwrap()).unwrap();
        w.write(&s).unwrap();
        w.into_inner().unwrap();
        assert_eq!(read_truth(&path).unwrap(), vec![s]);
        assert_eq!(truth_path(Path::new("a/b.csv")), Path::new("a/b.truth.csv"));

        std::fs::write(&path, "#timestamp [ns],p_x [m]\n").unwrap();
        let e = read_truth(&path).unwrap_err();
        assert_eq!(e.line, Some(1));
    }

    #[test]
    fn sidecar_keeps_unknown_fields_and_reads_words_as_none() {
        let json = r#"{"name":"x","rate_hz":99.3,"gravity_restored":true,
            "ground_truth":{"path":"there_and_back","distance_m":"unknown","returns_to_start":true,"source":"file name"},
            "team":"abc"}"#;
        let s: Sidecar = serde_json::from_str(json).unwrap();
        let gt = s.ground_truth.as_ref().unwrap();
        assert_eq!(gt.distance_m, None);
        assert_eq!(gt.returns_to_start, Some(true));
        assert_eq!(gt.extra["source"], "file name");
        assert_eq!(s.extra["team"], "abc");

        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        s.write_atomic(&p).unwrap();
        assert_eq!(Sidecar::read(&p).unwrap().extra["team"], "abc");
        assert!(!dir.path().join("x.json.tmp").exists());

        std::fs::write(&p, "{\n\"rate_hz\": 1,\n oops").unwrap();
        let e = Sidecar::read(&p).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
    }

    #[test]
    fn sidecar_words_round_trip_unchanged() {
        // A lab sidecar's shape: numbers and yes/no answers stated in words.
        let text = r#"{
  "name": "pstrutz__oct23_halftable_oneway_medium_staight",
  "rate_hz": 99.30486593842856,
  "gravity_restored": true,
  "ground_truth": {
    "path": "one_way",
    "distance_m": "unknown (half a table length; table size undocumented)",
    "returns_to_start": false,
    "distance_travelled_m": "unknown",
    "tilt_deg": null,
    "confidence": "file_name",
    "source": "file name 'halftable_oneway_medium_staight'"
  },
  "notes": [
    "data: after the move x keeps a +0.01 g offset"
  ],
  "scenario_source": "file name"
}
"#;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, text).unwrap();
        let s = Sidecar::read(&p).unwrap();
        let gt = s.ground_truth.as_ref().unwrap();
        assert_eq!(gt.distance_m, None);
        assert_eq!(
            gt.extra["distance_m"],
            "unknown (half a table length; table size undocumented)"
        );
        assert!(!gt.extra.contains_key("path"));
        assert_eq!(gt.returns_to_start, Some(false));
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());

        let back = dir.path().join("y.json");
        s.write_atomic(&back).unwrap();
        assert_eq!(std::fs::read_to_string(&back).unwrap(), text);

        // A typed value set later replaces the words instead of writing the key twice.
        let mut s = s;
        s.ground_truth.as_mut().unwrap().distance_m = Some(0.6);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["ground_truth"]["distance_m"], 0.6);
    }

    #[test]
    fn words_for_a_yes_no_field_are_kept_and_warned_about() {
        let json = r#"{"gravity_restored": "yes",
            "ground_truth": {"returns_to_start": "maybe", "distance_m": "unknown"}}"#;
        let s: Sidecar = serde_json::from_str(json).unwrap();
        assert_eq!(s.gravity_restored, None);
        assert_eq!(
            s.warnings(),
            [
                "`gravity_restored` is \"yes\", not true or false; read as unknown",
                "`ground_truth.returns_to_start` is \"maybe\", not true or false; read as unknown",
            ]
        );
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v, serde_json::from_str::<Value>(json).unwrap());
        let unknown: Sidecar = serde_json::from_str(r#"{"gravity_restored": "unknown"}"#).unwrap();
        assert!(unknown.warnings().is_empty());
    }

    /// Every typed field follows the same rule: a value of another type is kept verbatim and
    /// named in a warning, and the file still loads (a `"name": 5` was a hard error, a
    /// `"rate_hz": "fast"` went unreported).
    #[test]
    fn any_typed_field_of_another_type_is_kept_and_warned_about() {
        let json = r#"{"name": 5, "rate_hz": "fast", "scenario": null,
            "ground_truth": {"path": ["a"], "tilt_deg": "unknown", "confidence": 2}}"#;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, json).unwrap();
        let s = Sidecar::read(&p).unwrap();
        assert_eq!((s.name.as_deref(), s.rate_hz), (None, None));
        assert_eq!(s.extra["rate_hz"], "fast");
        assert_eq!(
            s.warnings(),
            [
                "`name` is 5, not a string; read as unknown",
                "`rate_hz` is \"fast\", not a number; read as unknown",
                "`ground_truth.path` is [\"a\"], not a string; read as unknown",
                "`ground_truth.confidence` is 2, not a string; read as unknown",
            ]
        );
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v, serde_json::from_str::<Value>(json).unwrap());

        let s: Sidecar = serde_json::from_str(r#"{"ground_truth": "not recorded"}"#).unwrap();
        assert_eq!(
            s.warnings(),
            ["`ground_truth` is \"not recorded\", not an object; read as unknown"]
        );
    }

    #[test]
    fn a_byte_order_mark_is_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, "\u{feff}{\"rate_hz\": 100}").unwrap();
        assert_eq!(Sidecar::read(&p).unwrap().rate_hz, Some(100.0));
        assert_eq!(read_text(&p).unwrap(), "{\"rate_hz\": 100}");
    }

    #[test]
    fn negative_times_are_refused_and_a_huge_span_is_not_an_overflow() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        let row = |t: i64| format!("{t},0,0,0,0,0,9.8\n");
        std::fs::write(
            &path,
            format!("{HEADER}\n{}{}", row(i64::MIN), row(i64::MAX)),
        )
        .unwrap();
        let e = Trace::load(&path).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}:2: column `#timestamp [ns]`: -9223372036854775808 is negative; timestamps \
                 count ns from the recording's start or the epoch",
                path.display()
            )
        );
        std::fs::write(&path, format!("{HEADER}\n{}{}", row(0), row(-1))).unwrap();
        assert_eq!(Trace::load(&path).unwrap_err().line, Some(3));
        // The largest span there can be: 292 years.
        std::fs::write(&path, format!("{HEADER}\n{}{}", row(0), row(i64::MAX))).unwrap();
        let t = Trace::load(&path).unwrap();
        assert_eq!(t.duration_s(), 9_223_372_036.854_776);
        assert_eq!(t.median_period_s(), 9_223_372_036.854_776);
        // The upper of the two middle values, as the estimators' tables expect.
        assert_eq!(median_ns(&mut [40, 10, 30, 20]), Some(30));
        assert_eq!(median_ns(&mut []), None);
        assert_eq!(median_period_s(&t.samples[..1]), 0.0);

        let truth = dir.path().join("x.truth.csv");
        let header = TRUTH_COLUMNS.join(",") + "\n";
        std::fs::write(&truth, header + "-5,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,9.8\n").unwrap();
        let e = read_truth(&truth).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(
            e.to_string().contains("`#timestamp [ns]`: -5 is negative"),
            "{e}"
        );
    }

    #[test]
    fn truth_rejects_nan_and_time_going_backwards() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.truth.csv");
        let row = |t: i64, p_y: &str| format!("{t},0,{p_y},0,0,0,0,1,0,0,0,0,0,0,0,0,9.8\n");
        let header = TRUTH_COLUMNS.join(",") + "\n";
        std::fs::write(&path, header.clone() + &row(0, "0") + &row(1, "NaN")).unwrap();
        let e = read_truth(&path).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}:3: column `p_y [m]`: value is not finite",
                path.display()
            )
        );
        std::fs::write(&path, header + &row(10, "0") + &row(9, "0")).unwrap();
        let e = read_truth(&path).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}:3: time goes backwards: 9 ns after 10 ns on the previous row",
                path.display()
            )
        );
    }

    #[test]
    fn rejects_values_no_chip_can_output() {
        let e = read(&format!("{HEADER}\n0,0,0,0,0,0,9.8\n1,0,0,0,1e20,0,9.8\n")).unwrap_err();
        assert_eq!(e.line, Some(3));
        let msg = e.to_string();
        assert!(
            msg.starts_with("t.csv:3: column `a_RS_S_x [m s^-2]`: 1e20 is beyond ±313.8"),
            "{msg}"
        );
        let e = read(&format!("{HEADER}\n0,0,0,1e308,0,0,9.8\n")).unwrap_err();
        assert!(
            e.to_string().contains("column `w_RS_S_z [rad s^-1]`"),
            "{e}"
        );
        assert!(e.to_string().contains("±69.8"), "{e}");
        let mag = format!(
            "{HEADER},m_RS_S_x [uT],m_RS_S_y [uT],m_RS_S_z [uT]\n0,0,0,0,0,0,9.8,0,0,-9825\n"
        );
        assert!(
            read(&mag)
                .unwrap_err()
                .to_string()
                .contains("m_RS_S_z [uT]")
        );
        // Saturated readings at the largest full scales are fine.
        let edge = format!(
            "{HEADER},m_RS_S_x [uT],m_RS_S_y [uT],m_RS_S_z [uT]\n0,34.9,0,-34.9,156.9,-156.9,9.8,4912,0,-4912\n"
        );
        assert_eq!(read(&edge).unwrap().len(), 1);
    }

    #[test]
    fn create_new_never_overwrites() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        TraceWriter::create_new(&p, Columns::default())
            .unwrap()
            .into_inner()
            .unwrap();
        let e = TraceWriter::create_new(&p, Columns::default())
            .err()
            .unwrap();
        assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
    }
}
