//! The simulator's ground-truth CSV: [`TruthSample`], its writer and reader.

use std::fmt;
use std::fs::File;
use std::io::{self, BufReader, Write};
use std::path::Path;

use super::error::csv_error;
use super::fields::{number_field, time_field};
use super::{TraceError, TraceErrorKind};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::{G_MPS2, truth_path};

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
}
