//! `reckon calibrate mag`: the magnetometer's hard- and soft-iron correction from a trace of a
//! rotation sweep, written as a JSON file that `reckon run --mag-cal` reads. `reckon
//! calibrate accel` ([`accel`]) does the accelerometer's bias and scale.
//!
//! The AK09916 on the HAT sees the Earth's field offset by tens of µT of hard iron (magnetised
//! parts of the Pi and the HAT) and distorted by soft iron; uncorrected, the heading is off by
//! tens of degrees. Turned through many attitudes, the samples lie on an ellipsoid; the fit
//! ([`fusion_core::mag_calibration`]) finds the correction that maps it back to a sphere.
//!
//! ```text
//! reckon record --out sweep --duration 60s     # turn the board about every axis meanwhile
//! reckon calibrate mag sweep.csv               # writes sweep.magcal.json
//! reckon run --mag-cal sweep.magcal.json
//! ```

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use fusion_core::mag_calibration::{EllipsoidFit, FitError, MagCalibration, SphereFit};
use host_sim::trace::TraceReader;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

pub mod accel;

/// Distinct magnetometer samples below which a sweep is refused: one second at the AK09916's
/// 100 Hz cannot have turned the board through enough attitudes.
pub const MIN_SAMPLES: usize = 100;

/// Smallest spread of the samples across their thinnest direction, as a fraction of the
/// field: below it they lie near one plane (a turn about one axis), where even the sphere
/// is not determined and a fit returns an arbitrary centre along the plane's normal. A sweep
/// covering the sphere gives about 0.58 (1/√3).
const MIN_THICKNESS: f32 = 0.1;

/// What the calibration file says it is (its `kind`).
const FILE_KIND: &str = "reckon magnetometer calibration";

/// The AK09916's measurement range per axis, µT (datasheet: ±4912 µT): a hard iron beyond it
/// would hold every reading at the rail, so no real part has one, and a field that strong
/// cannot be measured.
pub const AK09916_RANGE_UT: f32 = 4912.0;

/// Singular values a soft-iron correction may have: how much it stretches or shrinks the
/// field along its principal directions. A real board's are within about 10 % of 1 (steel
/// near the sensor distorts by tens of percent at most); a factor of 5 either way is no
/// distortion of the Earth's field but a damaged file or a unit mistake.
pub const SOFT_IRON_SINGULAR_VALUES: std::ops::RangeInclusive<f32> = 0.2..=5.0;

/// Arguments of `reckon calibrate`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon calibrate mag sweep.csv         # writes sweep.magcal.json; run --mag-cal uses it
  reckon calibrate accel six.csv         # writes six.accelcal.json; run --accel-cal uses it
  reckon calibrate accel --live --trace six.csv   # guided pose by pose on the device now

`reckon calibrate mag --help` and `reckon calibrate accel --help` say how to record each.")]
pub struct CalibrateArgs {
    /// What to calibrate.
    #[command(subcommand)]
    pub what: Calibrate,
}

/// The sensors `reckon calibrate` knows.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum Calibrate {
    /// Fit the magnetometer's hard and soft iron from a trace of a rotation sweep.
    Mag(MagArgs),
    /// Solve the accelerometer's bias and scale per axis from a trace of the six still poses
    /// (or, with --live, guide the six poses on the device now).
    Accel(accel::AccelArgs),
}

/// Arguments of `reckon calibrate mag`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon record --out sweep --duration 60s     # meanwhile turn the board about every axis
  reckon calibrate mag sweep.csv               # writes sweep.magcal.json beside the trace
  reckon run --mag-cal sweep.magcal.json
  reckon calibrate mag turns.csv --sphere --out hard-iron.json   # hard iron only
  reckon sim mag-sweep --out /tmp && reckon calibrate mag /tmp/mag-sweep.csv   # no hardware

Record the sweep where the board will be used, mounted as it will be (the Pi and the HAT are
part of the hard iron): turn it slowly through full turns about x, y and z and in between
(a figure-of-eight in every direction), away from steel and magnets. `reckon sim mag-sweep`
simulates such a sweep.

The file holds the correction m_corrected = soft_iron · (m − hard_iron_ut) (body frame, µT),
the field strength, the samples used and the spread of |m| before and after the correction:
a good sweep leaves about 1 % (the sensor's noise).")]
pub struct MagArgs {
    /// A trace with the magnetometer columns (reckon record, reckon sim) of a rotation sweep.
    #[arg(value_name = "TRACE.csv")]
    pub trace: PathBuf,
    /// Where to write the calibration [default: NAME.magcal.json beside the trace].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Fit a sphere: hard iron only, for sweeps that cover too few orientations for the
    /// full (hard and soft iron) ellipsoid fit.
    #[arg(long)]
    pub sphere: bool,
    /// Overwrite --out if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The correction as stored: rows of the soft-iron matrix, so the file reads as it is written
/// on paper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StoredCalibration {
    /// Hard-iron offset, µT, body frame.
    pub hard_iron_ut: [f32; 3],
    /// Soft-iron correction, rows, dimensionless.
    pub soft_iron: [[f32; 3]; 3],
    /// Field strength the correction maps the samples to, µT.
    pub field_ut: f32,
}

impl From<&MagCalibration> for StoredCalibration {
    fn from(c: &MagCalibration) -> Self {
        let s = &c.soft_iron;
        Self {
            hard_iron_ut: c.hard_iron_ut.into(),
            soft_iron: [0, 1, 2].map(|i| [s[(i, 0)], s[(i, 1)], s[(i, 2)]]),
            field_ut: c.field_ut,
        }
    }
}

impl StoredCalibration {
    /// The correction, if it is one: finite numbers, a hard iron and a field within the
    /// AK09916's range ([`AK09916_RANGE_UT`]), and an orientation-keeping soft-iron matrix
    /// that stretches no direction beyond [`SOFT_IRON_SINGULAR_VALUES`] (a mirror, a collapse
    /// or a thousandfold gain is a damaged file).
    ///
    /// # Errors
    /// Says which value is wrong.
    pub fn to_calibration(&self) -> Result<MagCalibration, String> {
        let r = &self.soft_iron;
        let soft_iron = Matrix3::from_fn(|i, j| r[i][j]);
        let finite = self.hard_iron_ut.iter().all(|v| v.is_finite())
            && soft_iron.iter().all(|v| v.is_finite());
        if !finite {
            return Err("hard_iron_ut and soft_iron must be finite numbers".into());
        }
        for (h, axis) in self.hard_iron_ut.iter().zip(["x", "y", "z"]) {
            if h.abs() > AK09916_RANGE_UT {
                return Err(format!(
                    "hard_iron_ut {axis} = {h} µT is beyond the AK09916's ±{AK09916_RANGE_UT} µT \
                     range (a real part's is tens of µT)"
                ));
            }
        }
        if !(self.field_ut.is_finite() && self.field_ut > 0.0 && self.field_ut <= AK09916_RANGE_UT)
        {
            return Err(format!(
                "field_ut must be a positive number of µT up to the AK09916's \
                 {AK09916_RANGE_UT}, not {}",
                self.field_ut
            ));
        }
        let det = soft_iron.determinant();
        if !det.is_finite() || det <= 1e-3 {
            return Err(format!(
                "soft_iron is not a correction (determinant {det}; expected near 1)"
            ));
        }
        let sv = soft_iron.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        if !(SOFT_IRON_SINGULAR_VALUES.contains(&lo) && SOFT_IRON_SINGULAR_VALUES.contains(&hi)) {
            return Err(format!(
                "soft_iron scales the field by {lo:.3} to {hi:.3} (its singular values), \
                 beyond {}–{} (a real board's are within about 10 % of 1)",
                SOFT_IRON_SINGULAR_VALUES.start(),
                SOFT_IRON_SINGULAR_VALUES.end()
            ));
        }
        Ok(MagCalibration {
            hard_iron_ut: Vector3::from(self.hard_iron_ut),
            soft_iron,
            field_ut: self.field_ut,
        })
    }
}

/// Spread of the field magnitude |m| over the sweep: what a correction should make constant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MagnitudeSpread {
    /// Mean |m|, µT.
    pub mean_ut: f64,
    /// Standard deviation of |m|, µT.
    pub std_ut: f64,
    /// Standard deviation as a percentage of the mean.
    pub std_percent: f64,
    /// Smallest |m|, µT.
    pub min_ut: f64,
    /// Largest |m|, µT.
    pub max_ut: f64,
}

impl MagnitudeSpread {
    /// The spread of the magnitudes of `fields_ut` (not empty).
    #[must_use]
    pub fn of(fields_ut: impl Iterator<Item = Vector3<f32>>) -> Self {
        let norms: Vec<f64> = fields_ut.map(|m| f64::from(m.norm())).collect();
        let n = norms.len().max(1) as f64;
        let mean_ut = norms.iter().sum::<f64>() / n;
        let var = norms.iter().map(|v| (v - mean_ut).powi(2)).sum::<f64>() / n;
        let std_ut = var.sqrt();
        Self {
            mean_ut,
            std_ut,
            std_percent: 100.0 * std_ut / mean_ut,
            min_ut: norms.iter().copied().fold(f64::INFINITY, f64::min),
            max_ut: norms.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// How the correction was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Hard and soft iron: an ellipsoid.
    Ellipsoid,
    /// Hard iron only: a sphere.
    Sphere,
}

impl Method {
    /// In words, for the summary and errors.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::Ellipsoid => "ellipsoid (hard and soft iron)",
            Self::Sphere => "sphere (hard iron only)",
        }
    }
}

/// The calibration file `reckon calibrate mag` writes: the correction and what a user needs
/// to judge it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationFile {
    /// `"reckon magnetometer calibration"`.
    pub kind: String,
    /// How the correction is applied, in words.
    pub correction: String,
    /// The correction.
    #[serde(flatten)]
    pub calibration: StoredCalibration,
    /// How it was fitted.
    pub method: Method,
    /// The trace it was fitted from.
    pub trace: PathBuf,
    /// Distinct magnetometer samples used (each new AK09916 measurement once).
    pub samples_used: usize,
    /// |m| as read.
    pub magnitude_before: MagnitudeSpread,
    /// |m| after the correction.
    pub magnitude_after: MagnitudeSpread,
}

/// Reads a calibration file for `reckon run --mag-cal`. Only the correction's fields are
/// needed, so a hand-written `{"hard_iron_ut": .., "soft_iron": .., "field_ut": ..}` works.
///
/// # Errors
/// The file cannot be read, is not JSON with those fields, or holds no usable correction;
/// the message names the file.
pub fn load_calibration(path: &Path) -> anyhow::Result<MagCalibration> {
    read_calibration(
        path,
        "a magnetometer",
        "mag",
        StoredCalibration::to_calibration,
    )
}

/// Reads a calibration file that `reckon calibrate COMMAND` writes, of `a_what` ("a
/// magnetometer"), and checks it with `check`; every error names the file.
pub(crate) fn read_calibration<S: serde::de::DeserializeOwned, C>(
    path: &Path,
    a_what: &str,
    command: &str,
    check: impl FnOnce(&S) -> Result<C, String>,
) -> anyhow::Result<C> {
    let what = a_what.split_once(' ').map_or(a_what, |(_, w)| w);
    let text = host_sim::trace::read_text(path)
        .with_context(|| format!("cannot read the {what} calibration {}", path.display()))?;
    let stored: S = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}:{}:{}: not {a_what} calibration (reckon calibrate {command} writes one): {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    check(&stored)
        .map_err(|e| anyhow::anyhow!("{}: not a usable {what} calibration: {e}", path.display()))
}

/// Refuses to overwrite `out` unless `force`.
///
/// # Errors
/// `out` exists and `force` is not set.
pub fn check_out(out: &Path, force: bool) -> anyhow::Result<()> {
    if out.exists() && !force {
        bail!("{} exists; add --force to overwrite it", out.display());
    }
    Ok(())
}

/// Writes `file` to `out` as JSON and prints `summary`.
pub(crate) fn write_json(file: &impl Serialize, out: &Path, summary: &str) -> anyhow::Result<()> {
    let mut json = serde_json::to_string_pretty(file).context("encoding the calibration")?;
    json.push('\n');
    std::fs::write(out, json).with_context(|| format!("cannot write {}", out.display()))?;
    print!("{summary}");
    Ok(())
}

/// Each new magnetometer value of a trace once, µT, body frame.
///
/// The AK09916 measures at 100 Hz and each IMU row repeats the newest measurement, so equal
/// consecutive values are one measurement; counting them again would weight the fit towards
/// the slow parts of the sweep.
///
/// # Errors
/// The trace cannot be read, has a malformed row, or has no magnetometer columns (each
/// names the file).
pub fn distinct_mag_samples(trace: &Path) -> anyhow::Result<Vec<Vector3<f32>>> {
    let reader = TraceReader::open(trace)?;
    if !reader.columns().mag {
        bail!(
            "{}: the trace has no magnetometer columns (m_RS_S_x [uT], ...): record the sweep \
             with the magnetometer (reckon record, or reckon sim without --no-mag)",
            trace.display()
        );
    }
    let mut samples: Vec<Vector3<f32>> = Vec::new();
    for row in reader {
        let Some(m) = row?.mag_ut else { continue };
        let m = Vector3::from(m.map(|v| v as f32));
        if samples.last() != Some(&m) {
            samples.push(m);
        }
    }
    Ok(samples)
}

/// Standard deviation of `samples` across their thinnest direction, µT: the square root of
/// the smallest eigenvalue of their covariance.
#[must_use]
pub fn thickness_ut(samples: &[Vector3<f32>]) -> f32 {
    let n = samples.len().max(1) as f32;
    let mean = samples.iter().sum::<Vector3<f32>>() / n;
    let cov = samples
        .iter()
        .map(|m| (m - mean) * (m - mean).transpose())
        .sum::<Matrix3<f32>>()
        / n;
    cov.symmetric_eigenvalues().min().max(0.0).sqrt()
}

/// Fits the correction to `samples`.
///
/// # Errors
/// Too few samples for the fit, or too few orientations to determine it (the library's
/// checks, and samples near one plane: see [`thickness_ut`]).
pub fn fit(samples: &[Vector3<f32>], method: Method) -> Result<MagCalibration, FitError> {
    let cal = fit_unchecked(samples, method)?;
    if thickness_ut(samples) < MIN_THICKNESS * cal.field_ut {
        return Err(FitError::PoorCoverage);
    }
    Ok(cal)
}

fn fit_unchecked(samples: &[Vector3<f32>], method: Method) -> Result<MagCalibration, FitError> {
    match method {
        Method::Ellipsoid => {
            let mut fit = EllipsoidFit::new();
            for m in samples {
                fit.add(m);
            }
            fit.solve()
        }
        Method::Sphere => {
            let mut fit = SphereFit::new();
            for m in samples {
                fit.add(m);
            }
            fit.solve()
        }
    }
}

/// Reads the sweep, fits it and describes the result.
///
/// # Errors
/// As [`distinct_mag_samples`]; too few distinct samples; a fit that fails for poor
/// coverage. Each message names the trace and says what to do.
pub fn calibrate_mag(trace: &Path, method: Method) -> anyhow::Result<CalibrationFile> {
    let samples = distinct_mag_samples(trace)?;
    if samples.len() < MIN_SAMPLES {
        bail!(
            "{}: only {} distinct magnetometer samples; a calibration needs at least {MIN_SAMPLES} \
             (a sweep of 10 s or more, turning the board about every axis)",
            trace.display(),
            samples.len()
        );
    }
    let cal = fit(&samples, method).map_err(|e| match e {
        FitError::PoorCoverage => anyhow::anyhow!(
            "{}: the magnetometer samples do not cover enough orientations for the {} fit: \
             record the sweep again turning the board through full turns about all three axes \
             and in between{}",
            trace.display(),
            method.describe(),
            if method == Method::Sphere {
                ""
            } else {
                " (or use --sphere for hard iron only)"
            }
        ),
        other => anyhow::anyhow!("{}: {other}", trace.display()),
    })?;
    Ok(CalibrationFile {
        kind: FILE_KIND.into(),
        correction:
            "m_corrected = soft_iron · (m − hard_iron_ut); body frame, µT; soft_iron by rows".into(),
        calibration: StoredCalibration::from(&cal),
        method,
        trace: trace.to_path_buf(),
        samples_used: samples.len(),
        magnitude_before: MagnitudeSpread::of(samples.iter().copied()),
        magnitude_after: MagnitudeSpread::of(samples.iter().map(|m| cal.apply(m))),
    })
}

/// `NAME.magcal.json` beside `NAME.csv`.
#[must_use]
pub fn default_out(trace: &Path) -> PathBuf {
    crate::provenance::beside(trace, ".magcal.json")
}

/// The short human summary `reckon calibrate mag` prints.
#[must_use]
pub fn summary(file: &CalibrationFile, out: &Path) -> String {
    let c = &file.calibration;
    let (b, a) = (&file.magnitude_before, &file.magnitude_after);
    let [h0, h1, h2] = c.hard_iron_ut;
    let rows = c
        .soft_iron
        .map(|r| format!("{:.4} {:.4} {:.4}", r[0], r[1], r[2]))
        .join("; ");
    format!(
        "reckon calibrate mag: {}: {} fit of {} magnetometer samples\n\
         \x20 hard iron   {h0:.2} {h1:.2} {h2:.2} µT\n\
         \x20 soft iron   [{rows}]\n\
         \x20 field       {:.2} µT\n\
         \x20 |m| spread  before {:.2} µT ({:.1} %), after {:.2} µT ({:.2} %)\n\
         wrote {}; use it: reckon run --mag-cal {}\n",
        file.trace.display(),
        file.method.describe(),
        file.samples_used,
        c.field_ut,
        b.std_ut,
        b.std_percent,
        a.std_ut,
        a.std_percent,
        out.display(),
        out.display(),
    )
}

/// Runs `reckon calibrate`.
///
/// # Errors
/// As [`calibrate_mag`] or [`accel::run`] (`config` is used only by `accel --live`); the
/// output exists (without `--force`) or cannot be written.
pub fn run(args: &CalibrateArgs, config: &crate::config::Config) -> anyhow::Result<()> {
    match &args.what {
        Calibrate::Mag(args) => run_mag(args),
        Calibrate::Accel(args) => accel::run(args, config),
    }
}

fn run_mag(args: &MagArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| default_out(&args.trace));
    check_out(&out, args.force)?;
    let method = if args.sphere {
        Method::Sphere
    } else {
        Method::Ellipsoid
    };
    let file = calibrate_mag(&args.trace, method)?;
    write_json(&file, &out, &summary(&file, &out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// A deterministic sweep of a distorted field through many orientations.
    fn sweep(hard_iron_ut: Vector3<f32>, soft: Matrix3<f32>) -> Vec<Vector3<f32>> {
        let field = Vector3::new(0.0, 21.0, -40.0);
        (0..600)
            .map(|i| {
                let t = i as f32 / 600.0 * std::f32::consts::TAU;
                let q = UnitQuaternion::from_euler_angles(3.0 * t, 1.4 * (2.0 * t).sin(), 5.0 * t);
                soft * (q.inverse() * field) + hard_iron_ut
            })
            .collect()
    }

    #[test]
    fn the_stored_form_round_trips_and_reads_by_rows() {
        let soft = Matrix3::new(1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.0);
        let cal = MagCalibration {
            hard_iron_ut: Vector3::new(10.0, -20.0, 30.0),
            soft_iron: soft,
            field_ut: 48.0,
        };
        let stored = StoredCalibration::from(&cal);
        assert_eq!(stored.soft_iron[0], [1.05, 0.02, -0.01]);
        assert_eq!(stored.to_calibration().unwrap(), cal);
        // Not symmetric: rows stay rows.
        let mut rows = stored;
        rows.soft_iron[0][1] = 0.5;
        assert_eq!(rows.to_calibration().unwrap().soft_iron[(0, 1)], 0.5);
    }

    #[test]
    fn damaged_corrections_are_refused() {
        let good = StoredCalibration::from(&MagCalibration {
            field_ut: 48.0,
            ..MagCalibration::default()
        });
        let mut nan = good;
        nan.hard_iron_ut[1] = f32::NAN;
        assert!(nan.to_calibration().unwrap_err().contains("finite"));
        let mut zero = good;
        zero.field_ut = 0.0;
        assert!(zero.to_calibration().unwrap_err().contains("field_ut"));
        let mut mirror = good;
        mirror.soft_iron[2][2] = -1.0;
        assert!(mirror.to_calibration().unwrap_err().contains("determinant"));
        // Values no real part has: a hard iron beyond the sensor's range, a huge gain (even
        // one with a determinant near 1), a field beyond the range.
        let mut far = good;
        far.hard_iron_ut[0] = 1e5;
        let e = far.to_calibration().unwrap_err();
        assert!(e.starts_with("hard_iron_ut x = 100000 µT is beyond"), "{e}");
        far.hard_iron_ut[0] = -4912.0;
        assert!(far.to_calibration().is_ok(), "the end of the range");
        let mut gain = good;
        gain.soft_iron = [[1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0], [0.0, 0.0, 1000.0]];
        let e = gain.to_calibration().unwrap_err();
        assert!(
            e.starts_with("soft_iron scales the field by 1000.000 to 1000.000"),
            "{e}"
        );
        gain.soft_iron = [[10.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 1.0]];
        assert!(
            gain.to_calibration()
                .unwrap_err()
                .contains("0.100 to 10.000")
        );
        let mut strong = good;
        strong.field_ut = 5000.0;
        assert!(strong.to_calibration().unwrap_err().contains("field_ut"));
        // Loaded, the error names the file and the field.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("far.magcal.json");
        let text = "{\"hard_iron_ut\": [0, 0, 1e5], \"field_ut\": 48, \
                    \"soft_iron\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}";
        std::fs::write(&path, text).unwrap();
        let e = load_calibration(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: not a usable", path.display()))
                && e.contains("hard_iron_ut z = 100000 µT"),
            "{e}"
        );
    }

    #[test]
    fn fits_and_spreads() {
        let h = Vector3::new(12.0, -30.0, 7.0);
        let soft = Matrix3::new(1.06, 0.03, 0.0, 0.03, 0.95, -0.02, 0.0, -0.02, 1.01);
        let samples = sweep(h, soft);
        let cal = fit(&samples, Method::Ellipsoid).unwrap();
        assert!((cal.hard_iron_ut - h).norm() < 0.05, "{}", cal.hard_iron_ut);
        let before = MagnitudeSpread::of(samples.iter().copied());
        let after = MagnitudeSpread::of(samples.iter().map(|m| cal.apply(m)));
        assert!(before.std_percent > 20.0, "{before:?}");
        assert!(after.std_percent < 0.1, "{after:?}");
        assert!((after.mean_ut - f64::from(cal.field_ut)).abs() < 0.05);
        // Hard iron only leaves the soft iron's few percent.
        let sphere = fit(&samples, Method::Sphere).unwrap();
        assert_eq!(sphere.soft_iron, Matrix3::identity());
        let left = MagnitudeSpread::of(samples.iter().map(|m| sphere.apply(m)));
        assert!(
            left.std_percent > 1.0 && left.std_percent < 10.0,
            "{left:?}"
        );
    }

    #[test]
    fn a_turn_about_one_axis_is_poor_coverage() {
        let field = Vector3::new(0.0, 21.0, -40.0);
        let flat: Vec<_> = (0..500)
            .map(|i| {
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), i as f32 * 0.05);
                q * field + Vector3::new(5.0, 5.0, 5.0)
            })
            .collect();
        assert_eq!(fit(&flat, Method::Ellipsoid), Err(FitError::PoorCoverage));
        // With noise a sphere "fits" a circle, anywhere along its axis: refused too.
        let noisy: Vec<_> = flat
            .iter()
            .enumerate()
            .map(|(i, m)| m + Vector3::new(0.0, 0.0, 0.3 * (i as f32 * 1.7).sin()))
            .collect();
        assert!(fit_unchecked(&noisy, Method::Sphere).is_ok());
        assert_eq!(fit(&noisy, Method::Sphere), Err(FitError::PoorCoverage));
        let h = Vector3::new(12.0, -30.0, 7.0);
        let full = sweep(h, Matrix3::identity());
        let thick = thickness_ut(&full) / fit(&full, Method::Sphere).unwrap().field_ut;
        assert!(thick > 4.0 * MIN_THICKNESS, "{thick}");
    }

    #[test]
    fn default_out_is_beside_the_trace() {
        assert_eq!(
            default_out(Path::new("/data/sweep.csv")),
            Path::new("/data/sweep.magcal.json")
        );
    }
}
