//! What `reckon allan` reads: a trace in the canonical format (every IMU axis, the
//! magnetometer when present) or a plain text file with one number per line.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use host_sim::trace::{ImuSample, TraceReader, UTF8_BOM};

use super::table::sig3;

/// Which sensor a series comes from; it decides units and how the noise is presented.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// Gyroscope, rad/s.
    Gyro,
    /// Accelerometer, m/s².
    Accel,
    /// Magnetometer, µT.
    Mag,
    /// A one-column file: unknown units.
    Value,
}

impl Sensor {
    /// Unit of the samples (and of the Allan deviation).
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            Self::Gyro => "rad/s",
            Self::Accel => "m/s^2",
            Self::Mag => "uT",
            Self::Value => "value",
        }
    }

    /// Name of the plot and of its files (`gyro.png`, ...).
    #[must_use]
    pub fn file_stem(self) -> &'static str {
        match self {
            Self::Gyro => "gyro",
            Self::Accel => "accel",
            Self::Mag => "mag",
            Self::Value => "value",
        }
    }
}

/// One series to analyse.
#[derive(Debug, Clone)]
pub struct Series {
    /// `gyro_x` … `accel_z`, `mag_x` … `mag_z`, or `value`.
    pub name: String,
    /// The sensor.
    pub sensor: Sensor,
    /// The samples (rate-type unless [`Input::is_phase`]), with one spare slot of capacity
    /// so they can be integrated to phase in place.
    pub values: Vec<f64>,
}

/// The series of one input file and how they were sampled.
#[derive(Debug, Clone)]
pub struct Input {
    /// The file.
    pub path: PathBuf,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Whether the rate came from `--rate` (else from the timestamps).
    pub rate_given: bool,
    /// Samples per series.
    pub samples: usize,
    /// The values are phase (`--phase`), not rates.
    pub is_phase: bool,
    /// The series.
    pub series: Vec<Series>,
    /// Things the user should know (gaps, duplicated rows).
    pub warnings: Vec<String>,
}

/// Fewest samples analysed.
pub const MIN_SAMPLES: usize = 4;

impl Input {
    /// Reads `path`: a canonical trace (first line starting `#timestamp`) or one number per
    /// line. `rate_hz` overrides the rate from a trace's timestamps and is required for a
    /// one-column file; `phase` says a one-column file holds phase, not rates.
    ///
    /// # Errors
    /// The file cannot be read, a row or line is malformed (the error names file and line),
    /// the rate is missing or not positive, or there are fewer than [`MIN_SAMPLES`].
    pub fn read(path: &Path, rate_hz: Option<f64>, phase: bool) -> anyhow::Result<Self> {
        if let Some(r) = rate_hz
            && !(r.is_finite() && r > 0.0)
        {
            bail!("--rate must be a positive number of Hz, got {r}");
        }
        let first = first_line(path)?;
        let text = first.trim();
        let input = if text.starts_with("#timestamp") {
            if phase {
                bail!(
                    "{}: --phase applies to one-column files; a trace's columns are rates",
                    path.display()
                );
            }
            read_trace(path, rate_hz)?
        } else {
            if text.is_empty() {
                bail!(
                    "{}: the file is empty: expected a trace (header `{}`) or one number per line",
                    path.display(),
                    trace_header()
                );
            }
            let fields: Vec<&str> = text
                .split([',', ';', '\t', ' '])
                .filter(|f| !f.is_empty())
                .collect();
            if fields.len() > 1 && !text.starts_with('#') {
                let line_no = first.line_no;
                if fields[0].parse::<f64>().is_ok() {
                    bail!(
                        "{}:{line_no}: {} fields but no header: a trace starts with the header `{}`; a one-column file has one number per line",
                        path.display(),
                        fields.len(),
                        trace_header()
                    );
                }
                bail!(
                    "{}:{line_no}: the header names unknown columns ({}): a trace's header is `{}`",
                    path.display(),
                    fields.join(", "),
                    trace_header()
                );
            }
            let Some(rate_hz) = rate_hz else {
                bail!(
                    "{}: a one-column file has no timestamps; give the sample rate with --rate HZ",
                    path.display()
                );
            };
            read_column(path, rate_hz, phase)?
        };
        if input.samples < MIN_SAMPLES {
            bail!(
                "{}: {} samples; the Allan deviation needs at least {MIN_SAMPLES}",
                path.display(),
                input.samples
            );
        }
        Ok(input)
    }

    /// Duration covered, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.samples as f64 / self.rate_hz
    }
}

/// The first line with text (BOM stripped) and its 1-based number; empty text if none.
struct FirstLine {
    text: String,
    line_no: usize,
}

impl std::ops::Deref for FirstLine {
    type Target = str;
    fn deref(&self) -> &str {
        &self.text
    }
}

fn first_line(path: &Path) -> anyhow::Result<FirstLine> {
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut line_no = 0;
    loop {
        line.clear();
        line_no += 1;
        let n = reader
            .read_line(&mut line)
            .with_context(|| format!("{}:{line_no}: cannot read", path.display()))?;
        let text = line.strip_prefix(UTF8_BOM).unwrap_or(&line);
        if n == 0 || !text.trim().is_empty() {
            return Ok(FirstLine {
                text: text.to_owned(),
                line_no,
            });
        }
    }
}

/// The full canonical header (magnetometer and temperature columns are optional).
fn trace_header() -> String {
    host_sim::trace::Columns {
        mag: true,
        temp: true,
    }
    .header()
    .join(",")
}

/// Opens `path` with a leading BOM skipped.
fn open_without_bom(path: &Path) -> anyhow::Result<BufReader<File>> {
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let start = reader
        .fill_buf()
        .with_context(|| format!("{}: cannot read", path.display()))?;
    if start.starts_with(UTF8_BOM.as_bytes()) {
        reader.consume(UTF8_BOM.len());
    }
    Ok(reader)
}

/// The 1-based line of data row `row` (0-based) of `path`: rows are the lines with text
/// after the header of a trace, or the lines with a number of a one-column file. Reads the
/// file again; for error messages only.
#[must_use]
pub fn line_of_row(path: &Path, row: usize, trace: bool) -> Option<usize> {
    let reader = open_without_bom(path).ok()?;
    let mut rows = 0;
    for (i, line) in reader.lines().enumerate() {
        let line = line.ok()?;
        let text = line.trim();
        let is_row = if trace {
            i > 0 && !text.is_empty()
        } else {
            !text.is_empty() && !text.starts_with('#')
        };
        if is_row {
            if rows == row {
                return Some(i + 1);
            }
            rows += 1;
        }
    }
    None
}

/// `path:line` for data row `row`, or `path: row N` when the line cannot be found.
#[must_use]
pub fn row_location(path: &Path, row: usize, trace: bool) -> String {
    line_of_row(path, row, trace).map_or_else(
        || format!("{}: row {}", path.display(), row + 1),
        |l| format!("{}:{l}", path.display()),
    )
}

/// Rows a file of this size probably holds, from the length of its first rows, so the
/// columns are allocated once.
fn estimate_rows(path: &Path, bytes_per_row: usize) -> usize {
    let size = std::fs::metadata(path).map_or(0, |m| m.len() as usize);
    size / bytes_per_row.max(1) + 64
}

fn read_trace(path: &Path, rate_hz: Option<f64>) -> anyhow::Result<Input> {
    let reader = TraceReader::new(open_without_bom(path)?, path)?;
    let columns = reader.columns();
    let n_columns = if columns.mag { 9 } else { 6 };
    // About 12 bytes per value in the canonical CSV.
    let capacity = estimate_rows(path, 12 * columns.count());
    let mut values: Vec<Vec<f64>> = (0..n_columns)
        .map(|_| Vec::with_capacity(capacity))
        .collect();
    let mut times = TimeStats::default();
    let mut duplicates = 0_usize;
    let mut previous: Option<ImuSample> = None;
    for row in reader {
        let s = row?;
        times.push(s.t_ns);
        if previous.is_some_and(|p| p.same_imu_values(&s)) {
            duplicates += 1;
        }
        push_sample(&mut values, &s);
        previous = Some(s);
    }
    times.finish();
    let samples = values[0].len();
    if samples < MIN_SAMPLES {
        bail!(
            "{}: {samples} samples; the Allan deviation needs at least {MIN_SAMPLES}",
            path.display()
        );
    }
    if rate_hz.is_none()
        && let Some((dt, row, usual)) = times.long_gap()
    {
        bail!(gap_error(&row_location(path, row, true), "row", dt, usual));
    }
    let rate = match rate_hz {
        Some(r) => r,
        None => times.rate_hz().with_context(|| {
            format!(
                "{}: cannot find the rate, the timestamps do not advance; give --rate HZ",
                path.display()
            )
        })?,
    };
    let mut warnings = times.warnings(|row| row_location(path, row, true));
    if samples > 0 && duplicates * 100 > samples {
        warnings.push(format!(
            "{:.1}% of rows repeat the previous row (a reader faster than the sensor?); they are kept",
            100.0 * duplicates as f64 / samples as f64
        ));
    }
    Ok(Input {
        path: path.to_path_buf(),
        rate_hz: rate,
        rate_given: rate_hz.is_some(),
        samples,
        is_phase: false,
        series: trace_series(values),
        warnings,
    })
}

/// Appends one sample's axes to the columns (6, or 9 with the magnetometer).
fn push_sample(columns: &mut [Vec<f64>], s: &ImuSample) {
    for (k, v) in s.gyro_rad_s.iter().chain(&s.accel_mps2).enumerate() {
        columns[k].push(*v);
    }
    if columns.len() == 9 {
        for (k, v) in s.mag_ut.unwrap_or([f64::NAN; 3]).iter().enumerate() {
            columns[6 + k].push(*v);
        }
    }
}

/// The trace's columns as named series, each with room for the extra phase point.
fn trace_series(columns: Vec<Vec<f64>>) -> Vec<Series> {
    const NAMES: [&str; 9] = [
        "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "mag_x", "mag_y", "mag_z",
    ];
    NAMES
        .iter()
        .zip(columns)
        .map(|(name, mut values)| {
            values.reserve_exact(1);
            Series {
                name: (*name).to_owned(),
                sensor: match &name[..3] {
                    "gyr" => Sensor::Gyro,
                    "acc" => Sensor::Accel,
                    _ => Sensor::Mag,
                },
                values,
            }
        })
        .collect()
}

impl Input {
    /// The series of samples already in memory (e.g. what `reckon record` just captured),
    /// named `label` in titles and messages. The rate is `rate_hz`, or the mean rate of the
    /// timestamps when `None`. The magnetometer is included when the first sample has it.
    ///
    /// # Errors
    /// Fewer than [`MIN_SAMPLES`] samples, no rate (timestamps that do not advance), or,
    /// without `rate_hz`, a gap longer than [`MAX_GAP_INTERVALS`] usual intervals (as
    /// [`Input::read`]).
    pub fn from_samples(
        label: &Path,
        samples: &[ImuSample],
        rate_hz: Option<f64>,
    ) -> anyhow::Result<Self> {
        if samples.len() < MIN_SAMPLES {
            bail!(
                "{}: {} samples; the Allan deviation needs at least {MIN_SAMPLES}",
                label.display(),
                samples.len()
            );
        }
        let n_columns = if samples[0].mag_ut.is_some() { 9 } else { 6 };
        let mut columns: Vec<Vec<f64>> = (0..n_columns)
            .map(|_| Vec::with_capacity(samples.len() + 1))
            .collect();
        let mut times = TimeStats::default();
        for s in samples {
            times.push(s.t_ns);
            push_sample(&mut columns, s);
        }
        times.finish();
        if rate_hz.is_none()
            && let Some((dt, i, usual)) = times.long_gap()
        {
            let at = format!("{}: sample {}", label.display(), i + 1);
            bail!(gap_error(&at, "sample", dt, usual));
        }
        let rate = match rate_hz {
            Some(r) => r,
            None => times
                .rate_hz()
                .with_context(|| format!("{}: the timestamps do not advance", label.display()))?,
        };
        Ok(Self {
            path: label.to_path_buf(),
            rate_hz: rate,
            rate_given: rate_hz.is_some(),
            samples: samples.len(),
            is_phase: false,
            series: trace_series(columns),
            warnings: times.warnings(|i| format!("{}: sample {}", label.display(), i + 1)),
        })
    }
}

/// The error for a gap of `dt_ns` before the `what` (row or sample) at `at`: a mean rate
/// across it would mislabel every τ.
fn gap_error(at: &str, what: &str, dt_ns: i64, usual_ns: i64) -> String {
    format!(
        "{at}: a gap of {} s before this {what} ({:.0} times the usual {} s interval): the Allan deviation needs evenly spaced samples; analyse the parts before and after it separately, or give --rate HZ to treat the samples as evenly spaced",
        sig3(dt_ns as f64 * 1e-9),
        dt_ns as f64 / usual_ns as f64,
        sig3(usual_ns as f64 * 1e-9)
    )
}

/// First and last timestamps and gaps, without keeping every interval.
#[derive(Debug, Default)]
struct TimeStats {
    first: Option<i64>,
    last: i64,
    count: usize,
    /// The typical interval, from the first intervals, ns.
    reference_ns: Option<i64>,
    early: Vec<i64>,
    gaps: usize,
    /// The (0-based) sample after the first gap.
    first_gap: Option<usize>,
    /// The longest interval, ns, and the (0-based) sample after it.
    longest: (i64, usize),
}

/// A gap longer than this many usual intervals is an error unless `--rate` is given: the
/// mean rate over it is not the sampling rate, and the Allan deviation assumes even
/// sampling. (Real captures jitter, and may lose a sample or two, well below this.)
pub const MAX_GAP_INTERVALS: i64 = 10;

impl TimeStats {
    fn push(&mut self, t_ns: i64) {
        if self.first.is_none() {
            self.first = Some(t_ns);
        } else {
            let dt = t_ns - self.last;
            if dt > self.longest.0 {
                self.longest = (dt, self.count);
            }
            if let Some(r) = self.reference_ns {
                if dt > r.saturating_mul(2) {
                    self.gaps += 1;
                    self.first_gap.get_or_insert(self.count);
                }
            } else {
                self.early.push(dt);
                if self.early.len() == 101 {
                    self.finish();
                }
            }
        }
        self.last = t_ns;
        self.count += 1;
    }

    /// Settles the typical interval when the trace had fewer than 101 intervals.
    fn finish(&mut self) {
        if self.reference_ns.is_none() {
            // `median_ns` reorders; the first gap is found in the order the intervals came.
            let early = self.early.clone();
            if let Some(r) = host_sim::trace::median_ns(&mut self.early) {
                let gap = |d: &i64| *d > r.saturating_mul(2);
                self.gaps += early.iter().filter(|d| gap(d)).count();
                // Interval k is the step before sample k + 1.
                self.first_gap = early.iter().position(gap).map(|k| k + 1);
                self.reference_ns = Some(r);
            }
        }
    }

    /// The longest interval, ns, and the sample after it, when it is longer than
    /// [`MAX_GAP_INTERVALS`] usual intervals (also returned: the usual interval, ns).
    fn long_gap(&self) -> Option<(i64, usize, i64)> {
        let r = self.reference_ns.filter(|&r| r > 0)?;
        let (dt, row) = self.longest;
        (dt > r.saturating_mul(MAX_GAP_INTERVALS)).then_some((dt, row, r))
    }

    /// What the user should know about the timing; `at` names where a (0-based) sample is
    /// (its file and line).
    fn warnings(&self, at: impl Fn(usize) -> String) -> Vec<String> {
        let Some(first) = self.first_gap.filter(|_| self.gaps > 0) else {
            return Vec::new();
        };
        vec![format!(
            "{} gaps longer than twice the usual sample interval (the first before {}): the Allan deviation assumes evenly spaced samples",
            self.gaps,
            at(first)
        )]
    }

    /// Mean rate over the trace, (n − 1)/(last − first timestamp).
    fn rate_hz(&self) -> Option<f64> {
        let span_ns = self.last - self.first?;
        (span_ns > 0).then(|| (self.count - 1) as f64 / (span_ns as f64 * 1e-9))
    }
}

fn read_column(path: &Path, rate_hz: f64, phase: bool) -> anyhow::Result<Input> {
    let mut values = Vec::with_capacity(estimate_rows(path, 10));
    for (i, line) in open_without_bom(path)?.lines().enumerate() {
        let line_no = i + 1;
        let line = line.with_context(|| format!("{}:{line_no}: cannot read", path.display()))?;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let fields = text.split_whitespace().count();
        if fields != 1 {
            bail!(
                "{}:{line_no}: expected one number per line, found {fields} fields",
                path.display()
            );
        }
        let v: f64 = text.parse().map_err(|_| {
            anyhow::anyhow!("{}:{line_no}: {text:?} is not a number", path.display())
        })?;
        if !v.is_finite() {
            bail!("{}:{line_no}: value is not finite", path.display());
        }
        values.push(v);
    }
    values.reserve_exact(1);
    Ok(Input {
        path: path.to_path_buf(),
        rate_hz,
        rate_given: true,
        samples: values.len(),
        is_phase: phase,
        series: vec![Series {
            name: "value".to_owned(),
            sensor: Sensor::Value,
            values,
        }],
        warnings: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write as _;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

    #[test]
    fn reads_a_trace_with_rate_from_timestamps() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = format!("{HEADER}\n");
        for i in 0..10 {
            writeln!(text, "{},0.{i},0,0,0,0,9.8", i * 10_000_000).unwrap();
        }
        let p = write(dir.path(), "t.csv", &text);
        let input = Input::read(&p, None, false).unwrap();
        assert_eq!(input.samples, 10);
        assert_eq!(input.series.len(), 6);
        assert!((input.rate_hz - 100.0).abs() < 1e-9);
        assert!(!input.rate_given);
        assert_eq!(input.series[0].values[3], 0.3);
        assert!(input.series[0].values.capacity() > 10);
        assert_eq!(input.series[5].sensor, Sensor::Accel);
        let given = Input::read(&p, Some(50.0), false).unwrap();
        assert_eq!(given.rate_hz, 50.0);
        let e = Input::read(&p, None, true).unwrap_err().to_string();
        assert!(e.contains("--phase"), "{e}");
    }

    #[test]
    fn trace_errors_name_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "bad.csv",
            &format!("{HEADER}\n0,0,0,0,0,0,9.8\n1,0,0,0,0,x,9.8\n"),
        );
        let e = format!("{:#}", Input::read(&p, None, false).unwrap_err());
        assert!(e.contains("bad.csv:3"), "{e}");
    }

    #[test]
    fn reads_one_column_files_and_rejects_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), "v.txt", "# comment\n1.5\n\n2\n-3e-2\n4\n");
        let input = Input::read(&p, Some(2.0), false).unwrap();
        assert_eq!(input.series[0].values, [1.5, 2.0, -0.03, 4.0]);
        assert_eq!(input.series[0].name, "value");
        let e = Input::read(&p, None, false).unwrap_err().to_string();
        assert!(e.contains("--rate"), "{e}");
        let e = Input::read(&p, Some(0.0), false).unwrap_err().to_string();
        assert!(e.contains("positive"), "{e}");

        let bad = write(dir.path(), "bad.txt", "1\n2\nthree\n");
        let e = Input::read(&bad, Some(1.0), false).unwrap_err().to_string();
        assert!(e.ends_with("bad.txt:3: \"three\" is not a number"), "{e}");
        let two = write(dir.path(), "two.txt", "1\n2 3\n");
        let e = Input::read(&two, Some(1.0), false).unwrap_err().to_string();
        assert!(e.contains("two.txt:2: expected one number per line"), "{e}");
        let short = write(dir.path(), "short.txt", "1\n2\n");
        let e = Input::read(&short, Some(1.0), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 4"), "{e}");
        let e = Input::read(&dir.path().join("missing.txt"), Some(1.0), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.txt"), "{e}");
    }

    #[test]
    fn intervals_near_the_i64_limit_do_not_overflow() {
        // A usual interval of 1.4e18 ns: ten of them are beyond i64 (the limit wrapped to a
        // negative number, and the longer interval became a "gap").
        let samples: Vec<ImuSample> = [0, 1, 1_400_000_000_000_000_001, 2_900_000_000_000_000_001]
            .map(|t| ImuSample::new(t, [0.0; 3], [0.0, 0.0, 9.8]))
            .into();
        let input = Input::from_samples(Path::new("live"), &samples, None).unwrap();
        assert!(
            (input.rate_hz * 2.9e9 - 3.0).abs() < 1e-9,
            "{}",
            input.rate_hz
        );
        assert!(input.warnings.is_empty(), "{:?}", input.warnings);
        // Twice an interval of i64::MAX - 1 ns, in a trace too short to analyse.
        let dir = tempfile::tempdir().unwrap();
        let text = format!(
            "{HEADER}\n0,0,0,0,0,0,9.8\n1,0,0,0,0,0,9.8\n{},0,0,0,0,0,9.8\n",
            i64::MAX
        );
        let p = write(dir.path(), "t.csv", &text);
        let e = Input::read(&p, None, false).unwrap_err().to_string();
        assert!(
            e.ends_with("3 samples; the Allan deviation needs at least 4"),
            "{e}"
        );
    }

    #[test]
    fn samples_with_a_long_gap_are_refused_unless_the_rate_is_given() {
        // 100 Hz, with 1 s missing before the 51st sample.
        let samples: Vec<ImuSample> = (0..100_i64)
            .map(|i| {
                let t_ns = i * 10_000_000 + if i >= 50 { 1_000_000_000 } else { 0 };
                ImuSample::new(t_ns, [0.0; 3], [0.0, 0.0, 9.8])
            })
            .collect();
        let label = Path::new("live");
        let e = Input::from_samples(label, &samples, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("live: sample 51: a gap of 1.01 s before this sample (101 times"),
            "{e}"
        );
        let given = Input::from_samples(label, &samples, Some(100.0)).unwrap();
        assert_eq!((given.samples, given.rate_hz), (100, 100.0));
        assert_eq!(
            given.warnings,
            [
                "1 gaps longer than twice the usual sample interval (the first before live: sample \
              51): the Allan deviation assumes evenly spaced samples"
            ]
        );
    }
}
