//! The IMU trace CSV: its columns and limits, [`ImuSample`], and the reader and writer.

use std::fmt;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use super::error::csv_error;
use super::fields::{number_field, time_field};
use super::{TraceError, TraceErrorKind};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::tests::HEADER;

    fn read(text: &str) -> Result<Vec<ImuSample>, TraceError> {
        TraceReader::new(text.as_bytes(), "t.csv")?.collect()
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
