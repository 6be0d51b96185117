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

mod error;
mod fields;
mod imu;
mod period;
mod sidecar;
mod text;
mod truth;

use std::path::{Path, PathBuf};

pub use error::{TraceError, TraceErrorKind};
pub use imu::{
    ACCEL_LIMIT_MPS2, BASE_COLUMNS, Columns, G_MPS2, GYRO_LIMIT_RAD_S, ImuSample, MAG_COLUMNS,
    MAG_LIMIT_UT, TEMP_COLUMN, TraceReader, TraceWriter,
};
pub use period::{median_ns, median_period_s, newest_at_each_read};
pub use sidecar::{GroundTruth, Sidecar};
pub use text::{UTF8_BOM, read_text, sidecar_path, strip_bom, truth_path};
pub use truth::{TRUTH_COLUMNS, TruthSample, TruthWriter, read_truth};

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

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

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
}
