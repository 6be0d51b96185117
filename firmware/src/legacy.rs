//! Readers for what the course's Python recorders wrote, for `reckon convert`.
//!
//! - [`LegacyFormat::LegacyText`]: blocks of `time: t` (s), `a: (x, y, z)` (g) and
//!   `g: (x, y, z)` (°/s), one block per sample (`time:` optional; then `--rate` is needed).
//! - [`LegacyFormat::VendorDemo`]: the vendor demo's printout, an `Accel: X = .. , Y = .. ,
//!   Z = ..` line (g) and a `Gyro: X = ..` line (°/s) per sample, no time; or the demo's own
//!   `Acceleration:` / `Gyroscope:` lines, which print raw counts. `Roll`, `Magnetic` and
//!   separator lines are skipped.
//! - [`LegacyFormat::RawCsv`]: pandas CSVs of raw counts with a header naming the columns,
//!   such as `,t,ax,ay,az,gx,gy,gz` (an unnamed or `r` index column first is ignored; `t`
//!   in seconds is optional).
//!
//! Every sample becomes one canonical row, in input order, with time from the first sample.
//! Errors name the file and the 1-based line.

use std::fmt;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use host_sim::trace::{ACCEL_LIMIT_MPS2, G_MPS2, GYRO_LIMIT_RAD_S, ImuSample};

/// The input formats `reckon convert` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LegacyFormat {
    /// `time:` / `a: (x, y, z)` / `g: (x, y, z)` blocks, accel in g, gyro in °/s.
    LegacyText,
    /// The vendor demo's `Accel: X = .. , Y = .. , Z = ..` / `Gyro: ..` lines.
    VendorDemo,
    /// Raw-count CSV with a header, e.g. `,t,ax,ay,az,gx,gy,gz`.
    RawCsv,
}

impl LegacyFormat {
    /// The name used on the command line and in sidecars.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::LegacyText => "legacy-text",
            Self::VendorDemo => "vendor-demo",
            Self::RawCsv => "raw-csv",
        }
    }

    /// Guesses the format from the first non-blank line.
    #[must_use]
    pub fn detect(first_line: &str) -> Option<Self> {
        let l = first_line.trim_start();
        if l.starts_with("time:") || l.starts_with("a:") || l.starts_with("a ") {
            Some(Self::LegacyText)
        } else if ["Accel", "Gyro", "Roll", "Magnetic", "/-"]
            .iter()
            .any(|p| l.starts_with(p))
        {
            Some(Self::VendorDemo)
        } else if l.contains(',') && l.split(',').any(|f| f.trim() == "ax") {
            Some(Self::RawCsv)
        } else {
            None
        }
    }
}

/// Unit of the accelerometer values in text formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum AccelUnit {
    /// Standard gravities (9.80665 m/s²).
    #[default]
    G,
    /// m/s².
    Mps2,
}

/// How to read the input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Sample rate, Hz, for inputs without a time column.
    pub rate_hz: Option<f64>,
    /// Accelerometer full scale, g, for raw counts (2, 4, 8 or 16).
    pub accel_fs_g: u32,
    /// Gyroscope full scale, °/s, for raw counts (250, 500, 1000 or 2000).
    pub gyro_fs_dps: u32,
    /// Unit of accelerometer values in the text formats.
    pub accel_unit: AccelUnit,
    /// Add +1 g on z: the recorder subtracted its start-up mean (gravity included).
    pub restore_gravity: bool,
}

impl Default for Options {
    /// The vendor driver's settings, which every course recorder kept: ±2 g, ±1000 °/s.
    fn default() -> Self {
        Self {
            rate_hz: None,
            accel_fs_g: 2,
            gyro_fs_dps: 1000,
            accel_unit: AccelUnit::G,
            restore_gravity: false,
        }
    }
}

/// Accelerometer sensitivity, LSB/g, for a full scale in g (datasheet Table 2).
///
/// # Errors
/// Not one of the ICM-20948's full scales.
pub fn accel_lsb_per_g(fs_g: u32) -> Result<f64, String> {
    match fs_g {
        2 => Ok(16384.0),
        4 => Ok(8192.0),
        8 => Ok(4096.0),
        16 => Ok(2048.0),
        _ => Err(format!(
            "accelerometer full scale must be 2, 4, 8 or 16 g, not {fs_g}"
        )),
    }
}

/// Gyroscope sensitivity, LSB/(°/s), for a full scale in °/s (datasheet Table 1).
///
/// # Errors
/// Not one of the ICM-20948's full scales.
pub fn gyro_lsb_per_dps(fs_dps: u32) -> Result<f64, String> {
    match fs_dps {
        250 => Ok(131.0),
        500 => Ok(65.5),
        1000 => Ok(32.8),
        2000 => Ok(16.4),
        _ => Err(format!(
            "gyroscope full scale must be 250, 500, 1000 or 2000 °/s, not {fs_dps}"
        )),
    }
}

/// Where the timestamps came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Timestamps {
    /// A time column in the input (its first value, s, is subtracted from all).
    Recorded {
        /// The first time value in the input, s.
        first_raw_s: f64,
    },
    /// No time column: sample `i` is at `i / rate_hz`.
    Synthesized {
        /// The rate given with `--rate`, Hz.
        rate_hz: f64,
    },
}

/// A converted input.
#[derive(Debug, Clone, PartialEq)]
pub struct Converted {
    /// One canonical sample per input sample, in input order.
    pub samples: Vec<ImuSample>,
    /// Where the timestamps came from.
    pub timestamps: Timestamps,
    /// What the input's units were, for the sidecar.
    pub original_units: [(&'static str, String); 3],
    /// Things the user should know (printed as warnings by `reckon convert`).
    pub warnings: Vec<String>,
}

/// An error in an input file, naming the file and (when it is about a line) the line.
#[derive(Debug)]
pub struct ConvertError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ConvertError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for ConvertError {}

/// One raw sample before timestamps are settled: time (s) if the input has it, accel in
/// m/s², gyro in rad/s.
struct RawRow {
    /// The sample's first line (its `time:` line, if it has one): where time errors point.
    line: usize,
    /// The lines holding the accelerometer and the gyro values: where range errors point.
    accel_line: usize,
    gyro_line: usize,
    t_s: Option<f64>,
    accel_mps2: [f64; 3],
    gyro_rad_s: [f64; 3],
}

impl RawRow {
    /// Refuses an accelerometer (`accel_mps2`, after any gravity restored) or gyro value no
    /// chip outputs, with the line that holds it.
    fn check_ranges(&self, accel_mps2: &[f64; 3]) -> Result<(), (usize, String)> {
        check_range("accel", accel_mps2, ACCEL_LIMIT_MPS2, "g", G_MPS2)
            .map_err(|e| (self.accel_line, e))?;
        let deg = 1f64.to_radians();
        check_range("gyro", &self.gyro_rad_s, GYRO_LIMIT_RAD_S, "deg/s", deg)
            .map_err(|e| (self.gyro_line, e))
    }
}

/// Reads `input` (named `path` in errors) in `format`.
///
/// # Errors
/// A line is malformed (the error names file and line), the input has no samples, or it has
/// no time column and no rate was given.
pub fn convert(
    input: impl BufRead,
    path: &Path,
    format: LegacyFormat,
    opts: &Options,
) -> Result<Converted, ConvertError> {
    let err = |line: Option<usize>, message: String| ConvertError {
        path: path.to_path_buf(),
        line,
        message,
    };
    let scales = Scales {
        accel_lsb_per_g: accel_lsb_per_g(opts.accel_fs_g).map_err(|e| err(None, e))?,
        gyro_lsb_per_dps: gyro_lsb_per_dps(opts.gyro_fs_dps).map_err(|e| err(None, e))?,
    };
    let lines = read_lines(input).map_err(|(line, e)| err(line, e))?;
    let accel_scale = match opts.accel_unit {
        AccelUnit::G => G_MPS2,
        AccelUnit::Mps2 => 1.0,
    };
    let mut warnings = Vec::new();
    let (rows, units) = match format {
        LegacyFormat::LegacyText => (
            parse_legacy_text(&lines, accel_scale, &mut warnings),
            [
                ("time", "s".to_owned()),
                ("accel", unit_name(opts.accel_unit).to_owned()),
                ("gyro", "deg/s".to_owned()),
            ],
        ),
        LegacyFormat::VendorDemo => parse_vendor_demo(&lines, accel_scale, scales, opts),
        LegacyFormat::RawCsv => parse_raw_csv(&lines, scales, opts),
    };
    let rows = rows.map_err(|(line, e)| err(Some(line), e))?;
    if rows.is_empty() {
        return Err(err(
            None,
            format!("no samples found (is it really {}?)", format.name()),
        ));
    }
    let has_time = rows[0].t_s.is_some();
    let timestamps = if has_time {
        if opts.rate_hz.is_some() {
            warnings.push("the input has a time column; --rate is ignored".to_owned());
        }
        Timestamps::Recorded {
            first_raw_s: rows[0].t_s.unwrap_or(0.0),
        }
    } else {
        match opts.rate_hz {
            Some(r) if r.is_finite() && r > 0.0 => Timestamps::Synthesized { rate_hz: r },
            Some(r) => return Err(err(None, format!("--rate must be positive, not {r}"))),
            None => {
                return Err(err(
                    None,
                    format!(
                        "{} has no time column: give the sample rate with --rate HZ",
                        format.name()
                    ),
                ));
            }
        }
    };
    let mut samples = Vec::with_capacity(rows.len());
    let mut previous_ns = i64::MIN;
    for (i, row) in rows.iter().enumerate() {
        let t_ns = match (&timestamps, row.t_s) {
            (Timestamps::Recorded { first_raw_s }, Some(t)) => {
                ((t - first_raw_s) * 1e9).round() as i64
            }
            (Timestamps::Recorded { .. }, None) => {
                return Err(err(
                    Some(row.line),
                    "this sample has no time although the first one had".to_owned(),
                ));
            }
            (Timestamps::Synthesized { rate_hz }, _) => (i as f64 * 1e9 / rate_hz).round() as i64,
        };
        if t_ns < previous_ns {
            return Err(err(
                Some(row.line),
                format!(
                    "time goes backwards: {:.6} s after {:.6} s",
                    t_ns as f64 * 1e-9,
                    previous_ns as f64 * 1e-9
                ),
            ));
        }
        previous_ns = t_ns;
        let mut accel = row.accel_mps2;
        if opts.restore_gravity {
            accel[2] += G_MPS2;
        }
        row.check_ranges(&accel)
            .map_err(|(line, e)| err(Some(line), e))?;
        samples.push(ImuSample::new(t_ns, row.gyro_rad_s, accel));
    }
    warnings.extend(gravity_warning(&samples, opts));
    Ok(Converted {
        samples,
        timestamps,
        original_units: units,
        warnings,
    })
}

/// Refuses a value the trace reader would refuse: beyond twice the chip's largest full scale
/// (or not finite after the unit conversion, e.g. `1e308` g).
fn check_range(
    what: &str,
    values: &[f64; 3],
    limit: f64,
    unit: &str,
    per: f64,
) -> Result<(), String> {
    for (v, axis) in values.iter().zip(["x", "y", "z"]) {
        if v.is_nan() || v.abs() > limit {
            let value = if v.is_finite() {
                format!("{} {unit}", v / per)
            } else {
                "the value (too large to convert)".to_owned()
            };
            return Err(format!(
                "{what} {axis}: {value} is beyond ±{} {unit}, twice the ICM-20948's \
                 largest full scale: not a sensor reading",
                (limit / per).round()
            ));
        }
    }
    Ok(())
}

/// A raw count: an int16, as the chip's registers hold.
fn count(v: f64, what: &str) -> Result<f64, String> {
    if (f64::from(i16::MIN)..=f64::from(i16::MAX)).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{what}: {v} is not a raw count (an int16, -32768..=32767)"
        ))
    }
}

/// `X = .. , Y = .. , Z = ..` raw counts, each an int16.
fn counts3(v: [f64; 3], label: &str) -> Result<[f64; 3], String> {
    for (c, axis) in v.iter().zip(["X", "Y", "Z"]) {
        count(*c, &format!("{label} {axis}"))?;
    }
    Ok(v)
}

fn unit_name(u: AccelUnit) -> &'static str {
    match u {
        AccelUnit::G => "g",
        AccelUnit::Mps2 => "m/s^2",
    }
}

/// Warns when the accelerometer does not look like it holds gravity, or holds it twice.
fn gravity_warning(samples: &[ImuSample], opts: &Options) -> Option<String> {
    let mut norms: Vec<f64> = samples
        .iter()
        .map(|s| s.accel_mps2.iter().map(|a| a * a).sum::<f64>().sqrt())
        .collect();
    norms.sort_by(f64::total_cmp);
    let median = norms[norms.len() / 2];
    if median < 0.3 * G_MPS2 && !opts.restore_gravity {
        Some(format!(
            "the accelerometer reads {median:.2} m/s² (median magnitude): gravity looks \
             subtracted. If the recorder removed its start-up mean, convert again with \
             --restore-gravity"
        ))
    } else if median > 1.7 * G_MPS2 {
        Some(format!(
            "the accelerometer reads {median:.2} m/s² (median magnitude), far above 1 g: \
             check --accel-unit / --accel-fs{}",
            if opts.restore_gravity {
                " and whether --restore-gravity was needed"
            } else {
                ""
            }
        ))
    } else {
        None
    }
}

/// Lines without their terminators, or the line number and error of the first unreadable one.
fn read_lines(input: impl BufRead) -> Result<Vec<String>, (Option<usize>, String)> {
    input
        .lines()
        .enumerate()
        .map(|(i, l)| l.map_err(|e| (Some(i + 1), e.to_string())))
        .collect()
}

fn number(text: &str, what: &str) -> Result<f64, String> {
    let t = text.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{what}: {t:?} is not finite")),
        Err(_) => Err(format!("{what}: {t:?} is not a number")),
    }
}

/// `(x, y, z)` → three numbers.
fn triple(text: &str, what: &str) -> Result<[f64; 3], String> {
    let t = text.trim();
    let inner = t
        .strip_prefix('(')
        .and_then(|r| r.strip_suffix(')'))
        .ok_or_else(|| format!("{what}: expected `(x, y, z)`, found {t:?}"))?;
    let parts: Vec<&str> = inner.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "{what}: expected 3 values in parentheses, found {}",
            parts.len()
        ));
    }
    Ok([
        number(parts[0], what)?,
        number(parts[1], what)?,
        number(parts[2], what)?,
    ])
}

fn dps_to_rad_s(v: [f64; 3]) -> [f64; 3] {
    v.map(f64::to_radians)
}

type Parsed = Result<Vec<RawRow>, (usize, String)>;

/// Sensitivities for raw counts.
#[derive(Clone, Copy)]
struct Scales {
    accel_lsb_per_g: f64,
    gyro_lsb_per_dps: f64,
}

/// `time:` (optional) / `a:` / `g:` blocks. A last block without its `g:` line (a recorder
/// stopped mid-sample) is dropped with a warning; the samples before it are complete.
fn parse_legacy_text(lines: &[String], accel_scale: f64, warnings: &mut Vec<String>) -> Parsed {
    let mut rows = Vec::new();
    let mut time: Option<(usize, f64)> = None;
    let mut accel: Option<(usize, [f64; 3])> = None;
    for (i, raw) in lines.iter().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| (n, format!("expected `time:`, `a:` or `g:`, found {line:?}")))?;
        match key.trim() {
            "time" => {
                if let Some((an, _)) = accel {
                    return Err((
                        n,
                        format!("`time:` before the `g:` line of the sample started on line {an}"),
                    ));
                }
                if let Some((tn, _)) = time {
                    return Err((n, format!("a second `time:` line after line {tn}")));
                }
                time = Some((n, number(value, "time").map_err(|e| (n, e))?));
            }
            "a" => {
                if let Some((an, _)) = accel {
                    return Err((n, format!("a second `a:` line after line {an}, no `g:`")));
                }
                accel = Some((
                    n,
                    triple(value, "a")
                        .map_err(|e| (n, e))?
                        .map(|v| v * accel_scale),
                ));
            }
            "g" => {
                let Some((an, a)) = accel.take() else {
                    return Err((n, "`g:` line without an `a:` line before it".to_owned()));
                };
                let g = dps_to_rad_s(triple(value, "g").map_err(|e| (n, e))?);
                let t = time.take();
                if !rows.is_empty()
                    && t.is_some() != rows.first().is_some_and(|r: &RawRow| r.t_s.is_some())
                {
                    return Err((
                        t.map_or(an, |(tn, _)| tn),
                        "some samples have `time:` and some do not".to_owned(),
                    ));
                }
                rows.push(RawRow {
                    line: t.map_or(an, |(tn, _)| tn),
                    accel_line: an,
                    gyro_line: n,
                    t_s: t.map(|(_, v)| v),
                    accel_mps2: a,
                    gyro_rad_s: g,
                });
            }
            other => {
                return Err((
                    n,
                    format!("expected `time:`, `a:` or `g:`, found `{other}:`"),
                ));
            }
        }
    }
    let start = time.map(|(n, _)| n).or(accel.map(|(n, _)| n));
    if let Some(start) = start {
        let dropped = lines[start - 1..]
            .iter()
            .filter(|l| !l.trim().is_empty())
            .count();
        let has = if accel.is_some() {
            "`a:` but no `g:`"
        } else {
            "no `a:` or `g:`"
        };
        warnings.push(format!(
            "line {start}: the last sample is incomplete ({has} line; the recording stopped \
             mid-sample): dropped its {dropped} line{}",
            if dropped == 1 { "" } else { "s" }
        ));
    }
    Ok(rows)
}

/// `X = 1.0 , Y = 2.0 , Z = 3.0` → three numbers.
fn xyz_assignments(text: &str, what: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "{what}: expected `X = .. , Y = .. , Z = ..`, found {:?}",
            text.trim()
        ));
    }
    let mut out = [0.0; 3];
    for ((slot, part), axis) in out.iter_mut().zip(&parts).zip(["X", "Y", "Z"]) {
        let (name, value) = part
            .split_once('=')
            .ok_or_else(|| format!("{what}: expected `{axis} = value`, found {:?}", part.trim()))?;
        if name.trim() != axis {
            return Err(format!(
                "{what}: expected axis {axis}, found {:?}",
                name.trim()
            ));
        }
        *slot = number(value, &format!("{what} {axis}"))?;
    }
    Ok(out)
}

/// The vendor demo's printout.
fn parse_vendor_demo(
    lines: &[String],
    accel_scale: f64,
    scales: Scales,
    opts: &Options,
) -> (Parsed, [(&'static str, String); 3]) {
    let mut counts_seen = false;
    let parsed = vendor_demo_rows(lines, accel_scale, scales, &mut counts_seen);
    let units = if counts_seen {
        [
            ("time", "none recorded".to_owned()),
            ("accel", format!("raw counts, +-{} g", opts.accel_fs_g)),
            ("gyro", format!("raw counts, +-{} deg/s", opts.gyro_fs_dps)),
        ]
    } else {
        [
            ("time", "none recorded".to_owned()),
            ("accel", unit_name(opts.accel_unit).to_owned()),
            ("gyro", "deg/s".to_owned()),
        ]
    };
    (parsed, units)
}

fn vendor_demo_rows(
    lines: &[String],
    accel_scale: f64,
    scales: Scales,
    counts_seen: &mut bool,
) -> Parsed {
    let mut rows = Vec::new();
    let mut accel: Option<(usize, [f64; 3])> = None;
    for (i, raw) in lines.iter().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        let Some((label, rest)) = line.split_once(':') else {
            // Blank, separator (`/-----/`) and `Roll = ..` lines carry no sample.
            if line.is_empty()
                || line.chars().all(|c| c == '/' || c == '-' || c == ' ')
                || line.starts_with("Roll")
            {
                continue;
            }
            return Err((
                n,
                format!("expected an `Accel:` or `Gyro:` line, found {line:?}"),
            ));
        };
        let label = label.trim();
        match label {
            "Accel" | "Acceleration" => {
                if let Some((an, _)) = accel {
                    return Err((
                        n,
                        format!("a second accelerometer line after line {an}, no gyro line"),
                    ));
                }
                let counts = label == "Acceleration";
                *counts_seen |= counts;
                let mut v = xyz_assignments(rest, label).map_err(|e| (n, e))?;
                if counts {
                    v = counts3(v, label).map_err(|e| (n, e))?;
                }
                let mps2 = if counts {
                    v.map(|c| c / scales.accel_lsb_per_g * G_MPS2)
                } else {
                    v.map(|a| a * accel_scale)
                };
                accel = Some((n, mps2));
            }
            "Gyro" | "Gyroscope" => {
                let Some((an, a)) = accel.take() else {
                    return Err((
                        n,
                        "gyro line without an accelerometer line before it".to_owned(),
                    ));
                };
                let v = xyz_assignments(rest, label).map_err(|e| (n, e))?;
                let dps = if label == "Gyroscope" {
                    counts3(v, label)
                        .map_err(|e| (n, e))?
                        .map(|c| c / scales.gyro_lsb_per_dps)
                } else {
                    v
                };
                rows.push(RawRow {
                    line: an,
                    accel_line: an,
                    gyro_line: n,
                    t_s: None,
                    accel_mps2: a,
                    gyro_rad_s: dps_to_rad_s(dps),
                });
            }
            "Magnetic" | "Mag" => {}
            l if l.starts_with("Roll") => {}
            other => {
                return Err((
                    n,
                    format!("expected an `Accel:` or `Gyro:` line, found `{other}:`"),
                ));
            }
        }
    }
    if let Some((an, _)) = accel {
        return Err((
            an,
            "accelerometer line without a gyro line after it".to_owned(),
        ));
    }
    Ok(rows)
}

/// Raw-count CSV with a header naming the columns.
fn parse_raw_csv(
    lines: &[String],
    scales: Scales,
    opts: &Options,
) -> (Parsed, [(&'static str, String); 3]) {
    let mut has_time = false;
    let parsed = raw_csv_rows(lines, scales, &mut has_time);
    let units = [
        (
            "time",
            if has_time { "s" } else { "none recorded" }.to_owned(),
        ),
        (
            "accel",
            format!(
                "raw counts, +-{} g ({} LSB/g)",
                opts.accel_fs_g, scales.accel_lsb_per_g
            ),
        ),
        (
            "gyro",
            format!(
                "raw counts, +-{} deg/s ({} LSB/(deg/s))",
                opts.gyro_fs_dps, scales.gyro_lsb_per_dps
            ),
        ),
    ];
    (parsed, units)
}

fn raw_csv_rows(lines: &[String], scales: Scales, has_time: &mut bool) -> Parsed {
    let Some((header_index, header)) = lines.iter().enumerate().find(|(_, l)| !l.trim().is_empty())
    else {
        return Ok(Vec::new());
    };
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let find = |want: &[&str]| names.iter().position(|n| want.contains(&n.as_str()));
    let mut cols = [0usize; 6];
    for (slot, name) in cols.iter_mut().zip(["ax", "ay", "az", "gx", "gy", "gz"]) {
        *slot = find(&[name]).ok_or_else(|| {
            (
                header_index + 1,
                format!("header has no `{name}` column (found {names:?})"),
            )
        })?;
    }
    let t_col = find(&["t", "time", "timestamp"]);
    *has_time = t_col.is_some();
    let mut rows = Vec::new();
    for (i, line) in lines.iter().enumerate().skip(header_index + 1) {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != names.len() {
            return Err((
                n,
                format!("expected {} columns, found {}", names.len(), fields.len()),
            ));
        }
        let value =
            |c: usize| number(fields[c], &format!("column `{}`", names[c])).map_err(|e| (n, e));
        let t_s = t_col.map(value).transpose()?;
        let mut v = [0.0; 6];
        for (slot, &c) in v.iter_mut().zip(&cols) {
            let what = format!("column `{}`", names[c]);
            *slot = number(fields[c], &what)
                .and_then(|v| count(v, &what))
                .map_err(|e| (n, e))?;
        }
        rows.push(RawRow {
            line: n,
            accel_line: n,
            gyro_line: n,
            t_s,
            accel_mps2: [v[0], v[1], v[2]].map(|c| c / scales.accel_lsb_per_g * G_MPS2),
            gyro_rad_s: dps_to_rad_s([v[3], v[4], v[5]].map(|c| c / scales.gyro_lsb_per_dps)),
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(text: &str, format: LegacyFormat, opts: &Options) -> Result<Converted, ConvertError> {
        convert(text.as_bytes(), Path::new("in.txt"), format, opts)
    }

    /// The error converting `text` in `format` (at `rate_hz`, for inputs without time).
    fn convert_error(text: &str, format: LegacyFormat, rate_hz: Option<f64>) -> ConvertError {
        let opts = Options {
            rate_hz,
            ..Options::default()
        };
        run(text, format, &opts).err().unwrap()
    }

    #[test]
    fn rejects_values_no_chip_can_output() {
        let e = convert_error(
            "time: 0\na: (0, 0, 1)\ng: (0, 0, 0)\ntime: 1\na: (1e308, 0, 1)\ng: (0, 0, 0)\n",
            LegacyFormat::LegacyText,
            None,
        );
        assert_eq!(
            e.line,
            Some(5),
            "the `a:` line, not the sample's `time:` line"
        );
        assert!(
            e.message
                .starts_with("accel x: the value (too large to convert) is beyond ±32 g"),
            "{e}"
        );
        let e = convert_error(
            "a: (0, 0, 1)\ng: (0, 0, 4001)\n",
            LegacyFormat::LegacyText,
            Some(10.0),
        );
        let msg = e.to_string();
        assert!(msg.starts_with("in.txt:2: gyro z: 40"), "{msg}");
        assert!(msg.contains("beyond ±4000 deg/s"), "{msg}");

        let e = convert_error(
            "Accel: X = 0 , Y = 0 , Z = 1\nGyro: X = 0 , Y = 5000 , Z = 0\n",
            LegacyFormat::VendorDemo,
            Some(10.0),
        );
        assert!(e.to_string().starts_with("in.txt:2: gyro y: 5000"), "{e}");

        let e = convert_error(
            ",t,ax,ay,az,gx,gy,gz\n0,0.0,1,2,16384,4,5,6\n1,0.01,99999999999999999999,2,3,4,5,6\n",
            LegacyFormat::RawCsv,
            None,
        );
        assert_eq!(
            e.to_string(),
            "in.txt:3: column `ax`: 100000000000000000000 is not a raw count (an int16, -32768..=32767)"
        );
        let e = convert_error(
            "Acceleration: X = 1 , Y = 2 , Z = 16384\nGyroscope: X = 1 , Y = -32769 , Z = 0\n",
            LegacyFormat::VendorDemo,
            Some(10.0),
        );
        assert!(
            e.to_string()
                .starts_with("in.txt:2: Gyroscope Y: -32769 is not a raw count"),
            "{e}"
        );
        // Accelerometer counts are int16 too.
        let e = convert_error(
            "Acceleration: X = 40000 , Y = 2 , Z = 16384\nGyroscope: X = 1 , Y = 2 , Z = 0\n",
            LegacyFormat::VendorDemo,
            Some(10.0),
        );
        assert!(
            e.to_string()
                .starts_with("in.txt:1: Acceleration X: 40000 is not a raw count"),
            "{e}"
        );
        // Full-scale counts are fine.
        let ok = ",t,ax,ay,az,gx,gy,gz\n0,0.0,-32768,32767,16384,-32768,32767,0\n";
        assert!(run(ok, LegacyFormat::RawCsv, &Options::default()).is_ok());
    }

    #[test]
    fn detects_formats() {
        assert_eq!(
            LegacyFormat::detect("time: 0.00772"),
            Some(LegacyFormat::LegacyText)
        );
        assert_eq!(
            LegacyFormat::detect("a: (0.1, 0.2, 0.3)"),
            Some(LegacyFormat::LegacyText)
        );
        assert_eq!(
            LegacyFormat::detect("Accel:  X = 0.050720 , Y = 0.036255 , Z = 1.010681"),
            Some(LegacyFormat::VendorDemo)
        );
        assert_eq!(
            LegacyFormat::detect(",t,ax,ay,az,gx,gy,gz"),
            Some(LegacyFormat::RawCsv)
        );
        assert_eq!(LegacyFormat::detect("hello"), None);
    }

    #[test]
    fn legacy_text_units_and_time() {
        let c = run(
            "time: 0.5\na: (0.0, 0.5, 1.0)\ng: (90.0, 0.0, -180.0)\ntime: 0.6\na: (0, 0, 1)\ng: (0, 0, 0)\n",
            LegacyFormat::LegacyText,
            &Options::default(),
        )
        .unwrap();
        assert_eq!(c.samples.len(), 2);
        assert_eq!(c.samples[0].t_ns, 0);
        assert_eq!(c.samples[1].t_ns, 100_000_000);
        assert_eq!(c.samples[0].accel_mps2, [0.0, 0.5 * G_MPS2, G_MPS2]);
        assert_eq!(
            c.samples[0].gyro_rad_s,
            [std::f64::consts::FRAC_PI_2, 0.0, -std::f64::consts::PI]
        );
        assert_eq!(c.timestamps, Timestamps::Recorded { first_raw_s: 0.5 });
        assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    }

    #[test]
    fn malformed_legacy_text_names_the_line() {
        let e = run(
            "time: 0\na: (0, 0, 1)\ng: (0, 0)\n",
            LegacyFormat::LegacyText,
            &Options::default(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "in.txt:3: g: expected 3 values in parentheses, found 2"
        );
        let e = run(
            "time: 0\na: (0, x, 1)\n",
            LegacyFormat::LegacyText,
            &Options::default(),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "in.txt:2: a: \"x\" is not a number");
        let e = run(
            "time: 1\na: (0,0,1)\ng: (0,0,0)\ntime: 0.5\na: (0,0,1)\ng: (0,0,0)\n",
            LegacyFormat::LegacyText,
            &Options::default(),
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("in.txt:4: time goes backwards"),
            "{e}"
        );
    }

    #[test]
    fn no_time_needs_rate() {
        let text = "Accel: X = 0 , Y = 0 , Z = 1\nGyro: X = 0 , Y = 0 , Z = 0\n";
        let e = run(text, LegacyFormat::VendorDemo, &Options::default()).unwrap_err();
        assert!(e.to_string().contains("--rate"), "{e}");
        assert_eq!(e.line, None);
    }
}
