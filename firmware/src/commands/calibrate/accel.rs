//! `reckon calibrate accel`: the accelerometer's bias and scale per axis from a trace of the
//! six-position calibration, written as a JSON file that `reckon run --accel-cal` and
//! `reckon replay --accel-cal` read.
//!
//! The ICM-20948 on the HAT reads up to ±50 mg (0.5 m/s²) off at board level, enough to tilt
//! the attitude by a few degrees and to run a dead-reckoned position away quadratically. Held
//! still with each body axis up and then down, the axis reads `scale · g + bias` and
//! `−scale · g + bias`: six still poses give both per axis
//! ([`fusion_core::calibration::SixPosition`]). Cross-axis terms are not modelled.
//!
//! ```text
//! reckon record --out six --duration 60s   # meanwhile the six poses, 4 s each
//! reckon calibrate accel six.csv           # writes six.accelcal.json
//! reckon run --accel-cal six.accelcal.json
//! ```
//!
//! [`live`] does the same live, guiding the user pose by pose, with this module's detector
//! ([`StillRuns`]), pose book ([`PoseBook`]) and [`solve`].

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::bail;
use fusion_core::calibration::{AccelCalibration, Pose, SixPosition, StillAverager};
use fusion_core::stillness::{StillnessDetector, StillnessSettings};
use host_sim::trace::{G_MPS2, ImuSample, TraceReader};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{check_out, read_calibration, write_json};
use crate::config::Config;
use crate::pipeline::device::DeviceArgs;

pub mod live;

/// What the calibration file says it is (its `kind`).
pub const FILE_KIND: &str = "reckon accelerometer calibration";

/// Largest angle, degrees, between a still period's gravity and the nearest body axis for it
/// to count as a pose. The correction below takes the tilt out, but a board this far off
/// square was not set down against anything.
pub const MAX_TILT_DEG: f64 = 10.0;

/// Shortest still period used, s (after the detector's window is trimmed off its end).
pub const MIN_STILL_S: f64 = 1.0;

/// Plausible scale factors: the datasheet's ±0.5 % is far inside; beyond this the poses were
/// not what they seemed (moved, or not one axis up).
pub const SCALE_RANGE: Range<f64> = 0.9..1.1;

/// Largest plausible bias per axis, as a fraction of g (twice the datasheet's ±50 mg).
pub const MAX_BIAS_G: f64 = 0.1;

/// Largest distance of a calibration file's `gravity_mps2` from standard gravity, as a
/// fraction: the Earth's surface gravity is within 0.3 % of it everywhere, so beyond 10 % the
/// file is damaged or not of this planet (a sign error, a unit in g).
pub const MAX_GRAVITY_ERROR: f64 = 0.1;

/// Length of the stillness detector's window, s.
const WINDOW_S: f64 = 0.25;

/// The still detector's thresholds for a part not yet calibrated: |a| within 0.2 g of
/// gravity (the poses' own check, `SixPosition::add_pose`), and a gyro threshold above the
/// ICM-20948's turn-on bias (±5 °/s), since the gyro bias is not known here. The
/// accelerometer's own spread (0.08 m/s² over the window) is what sees the board move.
fn still_settings(gravity_mps2: f64) -> StillnessSettings {
    StillnessSettings {
        accel_magnitude_tolerance_mps2: 0.2 * gravity_mps2 as f32,
        gyro_rms_max_rad_s: 0.15,
        gravity_mps2: gravity_mps2 as f32,
        ..StillnessSettings::default()
    }
}

/// Arguments of `reckon calibrate accel`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon record --out six --duration 60s     # meanwhile hold the six poses, 4 s each
  reckon calibrate accel six.csv             # writes six.accelcal.json beside the trace
  reckon calibrate accel --live --trace six.csv   # guided pose by pose, live; keeps the trace
  reckon run --accel-cal six.accelcal.json
  reckon replay walk.csv --accel-cal six.accelcal.json
  reckon sim six-position --out /tmp && reckon calibrate accel /tmp/six-position.csv   # no hardware

Hold the board still for 3-4 s in each of six poses: lying flat component side up (+z up),
then each of its edges down in turn so that +x, -z, -x, +y and -y point up (any order). Rest
it against something square (a box, a wall) rather than holding it in the air: every degree
off square costs a little, and a hand shakes. `reckon sim six-position` simulates the poses.

The file holds the correction a_corrected = (a - bias_mps2) / scale per axis (body frame,
m/s²), the mean reading of each pose, the samples and seconds used, the gravity, and |a| at
rest in the six poses before and after: a good calibration leaves it within a few mm/s² of
g. Cross-axis terms (a misaligned chip, about 1 % on this part) are not modelled.")]
pub struct AccelArgs {
    /// A trace (reckon record, reckon sim) of the board held still in the six poses.
    #[arg(
        value_name = "TRACE.csv",
        required_unless_present = "live",
        conflicts_with = "live"
    )]
    pub trace: Option<PathBuf>,
    /// Read the IMU (or --sim SCENARIO) now and guide the six poses one by one, instead of
    /// solving a recorded trace.
    #[arg(long)]
    pub live: bool,
    /// Where to write the calibration [default: NAME.accelcal.json beside the trace; with
    /// --live, beside --trace, else accel.accelcal.json here].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Local gravity, m/s² (9.78 at the equator to 9.83 at the poles; the scale factors are
    /// relative to it) [default: standard gravity 9.80665].
    #[arg(long, value_name = "MPS2")]
    pub gravity: Option<f64>,
    /// Overwrite --out (and with --live, --trace) if it exists.
    #[arg(long)]
    pub force: bool,
    /// With --live: where the samples come from.
    #[command(flatten, next_help_heading = "Live capture (--live)")]
    pub device: DeviceArgs,
    /// With --live: give up after this much sensor time (e.g. 2m) [default: until the six
    /// poses are in, or Ctrl-C].
    #[arg(long, value_parser = crate::cli::parse_duration, requires = "live")]
    pub duration: Option<std::time::Duration>,
    /// With --live: also write the samples read as a trace (FILE.csv and its sidecar), to
    /// solve again offline with `reckon calibrate accel FILE.csv`.
    #[arg(long = "trace", value_name = "FILE.csv", requires = "live")]
    pub record_trace: Option<PathBuf>,
}

/// The correction as stored. `kind` is optional so a hand-written
/// `{"bias_mps2": [..], "scale": [..]}` works; when present it must be [`FILE_KIND`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredAccelCalibration {
    /// `"reckon accelerometer calibration"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Bias, m/s², body frame.
    pub bias_mps2: [f32; 3],
    /// Scale factor per axis, dimensionless (1 = ideal).
    pub scale: [f32; 3],
    /// The gravity the scale factors are relative to, m/s², when the file has it (read to
    /// check it; [`AccelCalibrationFile`] writes it).
    #[serde(default, skip_serializing)]
    pub gravity_mps2: Option<f64>,
}

impl StoredAccelCalibration {
    /// The stored form of `cal`.
    #[must_use]
    pub fn new(cal: &AccelCalibration) -> Self {
        Self {
            kind: Some(FILE_KIND.into()),
            bias_mps2: cal.bias_mps2.into(),
            scale: cal.scale.into(),
            gravity_mps2: None,
        }
    }

    /// The correction, if it is one: the right kind, and finite, plausible numbers
    /// ([`SCALE_RANGE`], [`MAX_BIAS_G`], and a gravity, if given, within
    /// [`MAX_GRAVITY_ERROR`] of standard gravity).
    ///
    /// # Errors
    /// Says which value is wrong.
    pub fn to_calibration(&self) -> Result<AccelCalibration, String> {
        if let Some(kind) = self.kind.as_deref()
            && kind != FILE_KIND
        {
            return Err(format!("it is a {kind:?}, not a {FILE_KIND:?}"));
        }
        if let Some(g) = self.gravity_mps2
            && !(g.is_finite() && (g - G_MPS2).abs() <= MAX_GRAVITY_ERROR * G_MPS2)
        {
            return Err(format!(
                "gravity_mps2 {g} is not the Earth's (within {:.0} % of {G_MPS2})",
                100.0 * MAX_GRAVITY_ERROR
            ));
        }
        check_plausible(&self.bias_mps2.map(f64::from), &self.scale.map(f64::from))?;
        Ok(AccelCalibration {
            bias_mps2: Vector3::from(self.bias_mps2),
            scale: Vector3::from(self.scale),
        })
    }
}

/// Refuses a correction no ICM-20948 needs.
fn check_plausible(bias_mps2: &[f64; 3], scale: &[f64; 3]) -> Result<(), String> {
    let max_bias = MAX_BIAS_G * G_MPS2;
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        let (b, s) = (bias_mps2[i], scale[i]);
        if !(b.is_finite() && s.is_finite()) {
            return Err(format!(
                "bias_mps2 and scale of {axis} must be finite numbers"
            ));
        }
        if !SCALE_RANGE.contains(&s) {
            return Err(format!(
                "the scale of {axis}, {s:.4}, is implausible (expected {}–{})",
                SCALE_RANGE.start, SCALE_RANGE.end
            ));
        }
        if b.abs() > max_bias {
            return Err(format!(
                "the bias of {axis}, {b:.3} m/s², is implausible (more than {MAX_BIAS_G} g)"
            ));
        }
    }
    Ok(())
}

/// One pose as used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseUse {
    /// `"+x up"`, ..., `"-z up"`.
    pub pose: String,
    /// Mean accelerometer over the still period, m/s², body frame.
    pub mean_mps2: [f64; 3],
    /// Samples averaged.
    pub samples: u32,
    /// Length of the still period used, s.
    pub seconds: f64,
    /// Where it starts in the trace, s from the first sample.
    pub start_s: f64,
    /// Angle between the mean and the pose's axis, degrees (0 for a board set down square).
    pub tilt_deg: f64,
}

/// A still period that was not used as a pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unused {
    /// Where it starts, s from the first sample.
    pub start_s: f64,
    /// Its length, s.
    pub seconds: f64,
    /// Mean accelerometer over it, m/s², body frame.
    pub mean_mps2: [f64; 3],
    /// Why: too far off an axis, or a longer period of the same pose was used.
    pub reason: String,
}

/// |a| at rest over the six poses: what the correction should bring to g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RestMagnitude {
    /// Mean of the six |a|, m/s².
    pub mean_mps2: f64,
    /// Their standard deviation, m/s².
    pub std_mps2: f64,
    /// Largest distance of one from g, m/s².
    pub max_error_mps2: f64,
}

impl RestMagnitude {
    /// The spread of the magnitudes of `accel_mps2` (not empty) about `gravity_mps2`.
    #[must_use]
    pub fn of(accel_mps2: impl Iterator<Item = Vector3<f64>>, gravity_mps2: f64) -> Self {
        let norms: Vec<f64> = accel_mps2.map(|a| a.norm()).collect();
        let n = norms.len().max(1) as f64;
        let mean_mps2 = norms.iter().sum::<f64>() / n;
        let var = norms.iter().map(|v| (v - mean_mps2).powi(2)).sum::<f64>() / n;
        Self {
            mean_mps2,
            std_mps2: var.sqrt(),
            max_error_mps2: norms
                .iter()
                .map(|v| (v - gravity_mps2).abs())
                .fold(0.0, f64::max),
        }
    }
}

/// The calibration file `reckon calibrate accel` writes: the correction and what a user needs
/// to judge it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelCalibrationFile {
    /// How the correction is applied, in words.
    pub correction: String,
    /// The correction (and `kind`).
    #[serde(flatten)]
    pub calibration: StoredAccelCalibration,
    /// The gravity the scale factors are relative to, m/s².
    pub gravity_mps2: f64,
    /// The trace it was solved from (for `--live`, the one written with `--trace`, if any).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace: Option<PathBuf>,
    /// For `--live`, the device read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<String>,
    /// The six poses, in the order +x, −x, +y, −y, +z, −z up.
    pub poses: Vec<PoseUse>,
    /// Still periods found but not used.
    pub unused: Vec<Unused>,
    /// |a| at rest in the six poses as read.
    pub magnitude_before: RestMagnitude,
    /// |a| at rest after the correction. Six poses determine the six numbers exactly, so
    /// this is g up to rounding: the check is [`Self::unused_after`].
    pub magnitude_after: RestMagnitude,
    /// |a| after the correction over the still periods not used (`null` if none): an
    /// independent check, g up to noise and the cross-axis terms.
    pub unused_after: Option<RestMagnitude>,
}

/// Reads a calibration file for `--accel-cal`.
///
/// # Errors
/// The file cannot be read, is not JSON with `bias_mps2` and `scale`, is of another kind, or
/// holds no plausible correction; the message names the file.
pub fn load_accel_calibration(path: &Path) -> anyhow::Result<AccelCalibration> {
    read_calibration(
        path,
        "an accelerometer",
        "accel",
        StoredAccelCalibration::to_calibration,
    )
}

/// The calibration `--accel-cal` names, or else the config file's `run.accel_cal`; `None`
/// when neither does (`run` and `tilt` take it so).
///
/// # Errors
/// As [`load_accel_calibration`].
pub fn accel_calibration(
    flag: Option<&PathBuf>,
    config: &Config,
) -> anyhow::Result<Option<AccelCalibration>> {
    config.read_path(
        flag.map(PathBuf::as_path),
        config.run.accel_cal.as_deref(),
        "run.accel_cal",
        load_accel_calibration,
    )
}

/// `"+x up"`, ..., `"-z up"`.
#[must_use]
pub fn pose_name(p: Pose) -> String {
    let sign = if p.positive { "+" } else { "-" };
    format!("{sign}{} up", ["x", "y", "z"][p.axis.min(2)])
}

/// One step of a [`StillnessDetector`] of any window length, so [`StillRuns`] can pick the
/// window from the sample rate at run time.
trait Detect {
    fn update(&mut self, gyro_rad_s: &Vector3<f32>, accel_mps2: &Vector3<f32>) -> bool;
}

impl<const N: usize> Detect for StillnessDetector<N> {
    fn update(&mut self, gyro_rad_s: &Vector3<f32>, accel_mps2: &Vector3<f32>) -> bool {
        StillnessDetector::update(self, gyro_rad_s, accel_mps2)
    }
}

/// The still periods of a stream of samples, found sample by sample: the same periods for a
/// whole trace (`reckon calibrate accel`) and for samples as they arrive (`--live`).
///
/// A sample belongs to one when the detector's window (about 0.25 s) ending at it is
/// still. The detector sees the board start to move only once the motion has filled enough
/// of its window, so the last window's worth of samples of each period is dropped.
pub struct StillRuns {
    detector: Box<dyn Detect>,
    window: usize,
    start: Option<usize>,
    next: usize,
}

impl StillRuns {
    /// A detector for samples at `rate_hz` (its window, a power of two, nearest
    /// 0.25 s) with thresholds for a part not yet calibrated.
    #[must_use]
    pub fn new(rate_hz: f64, gravity_mps2: f64) -> Self {
        let s = still_settings(gravity_mps2);
        let (detector, window): (Box<dyn Detect>, usize) =
            match (WINDOW_S * rate_hz).round() as usize {
                ..=5 => (Box::new(StillnessDetector::<4>::new(s)), 4),
                6..=11 => (Box::new(StillnessDetector::<8>::new(s)), 8),
                12..=23 => (Box::new(StillnessDetector::<16>::new(s)), 16),
                24..=47 => (Box::new(StillnessDetector::<32>::new(s)), 32),
                48..=95 => (Box::new(StillnessDetector::<64>::new(s)), 64),
                _ => (Box::new(StillnessDetector::<128>::new(s)), 128),
            };
        Self {
            detector,
            window,
            start: None,
            next: 0,
        }
    }

    /// Feeds the next sample (index: the samples fed so far); the still period that ended
    /// with it, if one did and is not empty once its end is trimmed.
    pub fn push(&mut self, s: &ImuSample) -> Option<Range<usize>> {
        let i = self.next;
        self.next += 1;
        let gyro = Vector3::from(s.gyro_rad_s.map(|v| v as f32));
        let accel = Vector3::from(s.accel_mps2.map(|v| v as f32));
        match (self.detector.update(&gyro, &accel), self.start) {
            (true, None) => self.start = Some(i),
            (false, Some(s0)) => {
                self.start = None;
                let run = s0..i.saturating_sub(self.window).max(s0);
                return (!run.is_empty()).then_some(run);
            }
            _ => {}
        }
        None
    }

    /// Where the still period in progress starts, if the board is still now.
    #[must_use]
    pub fn ongoing(&self) -> Option<usize> {
        self.start
    }

    /// The still period in progress, as it stands if no sample follows (not trimmed: the
    /// board has not been seen to move).
    #[must_use]
    pub fn finish(&self) -> Option<Range<usize>> {
        self.start.map(|s0| s0..self.next)
    }
}

/// Angle between `a` and its nearest body axis, degrees.
fn tilt_deg(a: &Vector3<f64>) -> f64 {
    let axis = a.iamax();
    (a[axis].abs() / a.norm())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Bias and scale from the six pose means, `[axis][up, down]`, allowing for poses a little
/// off square: [`SixPosition`]'s solution takes each up pose's axis to read exactly `+g`;
/// a pose tilted by θ reads `g·cos θ`. Refined from there, each pose's true gravity along
/// its axis is `√(g² − |c⊥|²)`, with `c⊥` the other two axes corrected by the current
/// solution; a few rounds converge (the other axes move it by `θ²`).
fn refine(means: &[[Vector3<f64>; 2]; 3], first: &AccelCalibration, g: f64) -> AccelCalibration {
    let mut bias: Vector3<f64> = first.bias_mps2.cast();
    let mut scale: Vector3<f64> = first.scale.cast();
    for _ in 0..5 {
        let (b0, s0) = (bias, scale);
        for axis in 0..3 {
            let along = |r: &Vector3<f64>| {
                let c = (r - b0).component_div(&s0);
                (g * g - (c.norm_squared() - c[axis] * c[axis]))
                    .max(0.0)
                    .sqrt()
            };
            let [up, down] = &means[axis];
            let (t_up, t_down) = (along(up), along(down));
            scale[axis] = (up[axis] - down[axis]) / (t_up + t_down);
            bias[axis] = up[axis] - scale[axis] * t_up;
        }
    }
    AccelCalibration {
        bias_mps2: bias.cast(),
        scale: scale.cast(),
    }
}

/// What [`PoseBook::offer`] made of a still period.
#[derive(Debug, Clone, PartialEq)]
pub enum Offered {
    /// Shorter than [`MIN_STILL_S`] (its length, s): ignored.
    TooShort(f64),
    /// Too far off every axis: kept in the unused list.
    OffAxis(Unused),
    /// The first still period of its pose.
    Captured(PoseUse),
    /// A longer still period of a pose already captured: used instead.
    Longer(PoseUse),
    /// A still period of a pose already captured by a longer one: not used.
    Shorter(PoseUse),
}

/// The poses found so far: the longest still period of each, and the still periods not used
/// (off every axis, or a shorter one of a pose). The offline and the live capture both
/// build one, period by period.
#[derive(Debug, Clone)]
pub struct PoseBook {
    gravity_mps2: f64,
    t0_ns: i64,
    /// `[axis][up, down]`.
    best: [[Option<PoseUse>; 2]; 3],
    unused: Vec<Unused>,
}

impl PoseBook {
    /// An empty book; times are from `t0_ns`, the capture's first sample.
    #[must_use]
    pub fn new(gravity_mps2: f64, t0_ns: i64) -> Self {
        Self {
            gravity_mps2,
            t0_ns,
            best: Default::default(),
            unused: Vec::new(),
        }
    }

    /// Averages the still period `run` (its samples), names its pose, and keeps it if it is
    /// the longest of that pose so far.
    pub fn offer(&mut self, run: &[ImuSample]) -> Offered {
        let (Some(first), Some(last)) = (run.first(), run.last()) else {
            return Offered::TooShort(0.0);
        };
        let at_s = |s: &ImuSample| (s.t_ns - self.t0_ns) as f64 * 1e-9;
        let (start_s, seconds) = (at_s(first), at_s(last) - at_s(first));
        if seconds < MIN_STILL_S {
            return Offered::TooShort(seconds);
        }
        let mut avg = StillAverager::new();
        for s in run {
            avg.add(
                &Vector3::from(s.gyro_rad_s.map(|v| v as f32)),
                &Vector3::from(s.accel_mps2.map(|v| v as f32)),
            );
        }
        let mean: Vector3<f64> = avg.accel_mean_mps2().cast();
        let tilt = tilt_deg(&mean);
        let mut probe = SixPosition::new(self.gravity_mps2 as f32);
        let pose = match probe.add_pose(&avg.accel_mean_mps2()) {
            Ok(p) if tilt <= MAX_TILT_DEG => p,
            _ => {
                let u = Unused {
                    start_s,
                    seconds,
                    mean_mps2: mean.into(),
                    reason: format!(
                        "gravity {tilt:.1}° off the nearest axis, |a| {:.2} m/s² (a pose is within {MAX_TILT_DEG}°)",
                        mean.norm()
                    ),
                };
                self.unused.push(u.clone());
                return Offered::OffAxis(u);
            }
        };
        let candidate = PoseUse {
            pose: pose_name(pose),
            mean_mps2: mean.into(),
            samples: avg.count(),
            seconds,
            start_s,
            tilt_deg: tilt,
        };
        let slot = &mut self.best[pose.axis][usize::from(!pose.positive)];
        let (keep, drop, offered) = match slot.take() {
            Some(old) if old.samples >= candidate.samples => {
                (old, candidate.clone(), Offered::Shorter(candidate))
            }
            Some(old) => (candidate.clone(), old, Offered::Longer(candidate)),
            None => {
                *slot = Some(candidate.clone());
                return Offered::Captured(candidate);
            }
        };
        self.unused.push(Unused {
            start_s: drop.start_s,
            seconds: drop.seconds,
            mean_mps2: drop.mean_mps2,
            reason: format!("{}, but a longer still period was used", drop.pose),
        });
        *slot = Some(keep);
        offered
    }

    /// The poses not captured yet, in the order +x, −x, +y, −y, +z, −z up.
    #[must_use]
    pub fn missing(&self) -> Vec<Pose> {
        let mut missing = Vec::new();
        for (axis, sides) in self.best.iter().enumerate() {
            for (side, p) in sides.iter().enumerate() {
                if p.is_none() {
                    missing.push(Pose {
                        axis,
                        positive: side == 0,
                    });
                }
            }
        }
        missing
    }

    /// Whether all six poses are captured.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.best.iter().flatten().all(Option::is_some)
    }
}

/// The poses of a whole trace.
fn poses_of(samples: &[ImuSample], rate_hz: f64, gravity_mps2: f64) -> PoseBook {
    let mut book = PoseBook::new(gravity_mps2, samples.first().map_or(0, |s| s.t_ns));
    let mut runs = StillRuns::new(rate_hz, gravity_mps2);
    for s in samples {
        if let Some(run) = runs.push(s) {
            book.offer(&samples[run]);
        }
    }
    if let Some(run) = runs.finish() {
        book.offer(&samples[run]);
    }
    book
}

/// Refuses a gravity that is not the Earth's.
///
/// # Errors
/// Says so, naming `--gravity`.
pub fn check_gravity(gravity_mps2: f64) -> anyhow::Result<()> {
    if !(gravity_mps2.is_finite() && (9.7..9.9).contains(&gravity_mps2)) {
        bail!("--gravity {gravity_mps2} is not the Earth's (9.78–9.83 m/s²)");
    }
    Ok(())
}

/// Reads the trace, finds and classifies its still periods, and solves.
///
/// # Errors
/// The trace cannot be read or has no rows; a pose is missing (the message lists which);
/// the solution is implausible. Each message names the trace.
pub fn calibrate_accel(trace: &Path, gravity_mps2: f64) -> anyhow::Result<AccelCalibrationFile> {
    check_gravity(gravity_mps2)?;
    let samples = TraceReader::open(trace)?.collect::<Result<Vec<_>, _>>()?;
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        bail!("{}: the trace has no accelerometer rows", trace.display());
    };
    let span_s = (last.t_ns - first.t_ns) as f64 * 1e-9;
    let rate_hz = (samples.len() - 1) as f64 / span_s.max(1e-9);
    let book = poses_of(&samples, rate_hz, gravity_mps2);
    solve(
        book,
        &trace.display().to_string(),
        Source::Trace(trace.to_path_buf()),
    )
}

/// Where the samples of a calibration came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A trace file.
    Trace(PathBuf),
    /// Read live (`--live`) from the device this names, and written to the trace, if any.
    Live(String, Option<PathBuf>),
}

/// Why the six-position calibration is not there yet: `missing` (not empty) and what was
/// found, for an error message after `what: `.
#[must_use]
pub fn missing_message(book: &PoseBook) -> String {
    let missing: Vec<String> = book.missing().into_iter().map(pose_name).collect();
    let found: Vec<&str> = book
        .best
        .iter()
        .flatten()
        .flatten()
        .map(|p| p.pose.as_str())
        .collect();
    let tilted = book
        .unused
        .iter()
        .filter(|u| u.reason.contains("off the nearest"))
        .count();
    format!(
        "{} missing: the six-position calibration needs the board still for {MIN_STILL_S} s \
         or more (3-4 s is better) with each body axis pointing up and then down{}{}",
        missing.join(", "),
        if found.is_empty() {
            String::new()
        } else {
            format!("; found {}", found.join(", "))
        },
        if tilted == 0 {
            String::new()
        } else {
            format!("; {tilted} still period(s) were more than {MAX_TILT_DEG}° off any axis")
        }
    )
}

/// Solves the six poses of `book` (the offline and the live capture alike); `label` starts
/// each error message.
///
/// # Errors
/// A pose is missing (the message lists which); the solution is implausible.
pub fn solve(
    mut book: PoseBook,
    label: &str,
    source: Source,
) -> anyhow::Result<AccelCalibrationFile> {
    let gravity_mps2 = book.gravity_mps2;
    if !book.is_complete() {
        bail!("{label}: {}", missing_message(&book));
    }
    book.unused.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    let (best, unused) = (book.best, book.unused);
    let mut six = SixPosition::new(gravity_mps2 as f32);
    let mut poses = Vec::new();
    for p in best.iter().flatten().flatten() {
        six.add_pose(&Vector3::from(p.mean_mps2).cast())
            .map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
        poses.push(p.clone());
    }
    let first_pass = six.solve().map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
    let means: [[Vector3<f64>; 2]; 3] = std::array::from_fn(|axis| {
        std::array::from_fn(|side| {
            best[axis][side]
                .as_ref()
                .map_or_else(Vector3::zeros, |p| Vector3::from(p.mean_mps2))
        })
    });
    let cal = refine(&means, &first_pass, gravity_mps2);
    let stored = StoredAccelCalibration::new(&cal);
    check_plausible(
        &stored.bias_mps2.map(f64::from),
        &stored.scale.map(f64::from),
    )
    .map_err(|e| {
        anyhow::anyhow!("{label}: {e}: were the poses held still, one axis up at a time?")
    })?;
    let (bias, scale): (Vector3<f64>, Vector3<f64>) = (cal.bias_mps2.cast(), cal.scale.cast());
    let (trace, live) = match source {
        Source::Trace(t) => (Some(t), None),
        Source::Live(device, t) => (t, Some(device)),
    };
    let correct = |a: Vector3<f64>| (a - bias).component_div(&scale);
    let raw = || poses.iter().map(|p| Vector3::from(p.mean_mps2));
    Ok(AccelCalibrationFile {
        correction: "a_corrected = (a − bias_mps2) / scale, per axis; body frame, m/s²; \
                     cross-axis terms not modelled"
            .into(),
        calibration: stored,
        gravity_mps2,
        trace,
        live,
        magnitude_before: RestMagnitude::of(raw(), gravity_mps2),
        magnitude_after: RestMagnitude::of(raw().map(correct), gravity_mps2),
        unused_after: (!unused.is_empty()).then(|| {
            RestMagnitude::of(
                unused.iter().map(|u| correct(Vector3::from(u.mean_mps2))),
                gravity_mps2,
            )
        }),
        poses,
        unused,
    })
}

/// `NAME.accelcal.json` beside `NAME.csv`.
#[must_use]
pub fn default_out(trace: &Path) -> PathBuf {
    crate::provenance::beside(trace, ".accelcal.json")
}

/// The short human summary `reckon calibrate accel` prints.
#[must_use]
pub fn summary(file: &AccelCalibrationFile, out: &Path) -> String {
    use std::fmt::Write as _;
    let c = &file.calibration;
    let from = match (&file.live, &file.trace) {
        (Some(device), _) => format!("live from {device}"),
        (None, Some(t)) => t.display().to_string(),
        (None, None) => "?".into(),
    };
    let mut s = format!(
        "reckon calibrate accel: {from}: six poses (g = {} m/s²)\n",
        file.gravity_mps2
    );
    for p in &file.poses {
        let [x, y, z] = p.mean_mps2;
        let _ = writeln!(
            s,
            "  {:<6} {:5} samples {:5.2} s at {:6.1} s   mean {x:8.4} {y:8.4} {z:8.4} m/s²   tilt {:.1}°",
            p.pose, p.samples, p.seconds, p.start_s, p.tilt_deg
        );
    }
    if !file.unused.is_empty() {
        let _ = writeln!(s, "  {} still period(s) not used:", file.unused.len());
        for u in &file.unused {
            let _ = writeln!(
                s,
                "    at {:.1} s ({:.1} s): {}",
                u.start_s, u.seconds, u.reason
            );
        }
    }
    let [b0, b1, b2] = c.bias_mps2;
    let [s0, s1, s2] = c.scale;
    let (b, a) = (&file.magnitude_before, &file.magnitude_after);
    let _ = write!(
        s,
        "  bias        {b0:.4} {b1:.4} {b2:.4} m/s²\n\
         \x20 scale       {s0:.5} {s1:.5} {s2:.5}\n\
         \x20 |a| at rest before: mean {:.4} m/s², std {:.4}, up to {:.4} from g; \
         after: mean {:.4}, std {:.4}, up to {:.4} from g\n",
        b.mean_mps2, b.std_mps2, b.max_error_mps2, a.mean_mps2, a.std_mps2, a.max_error_mps2,
    );
    if let Some(u) = &file.unused_after {
        let _ = writeln!(
            s,
            "  |a| corrected in the still periods not used: mean {:.4} m/s², up to {:.4} from g",
            u.mean_mps2, u.max_error_mps2
        );
    }
    let _ = writeln!(
        s,
        "wrote {}; use it: reckon run --accel-cal {}",
        out.display(),
        out.display()
    );
    s
}

/// Writes `file` to `out` and prints the summary.
///
/// # Errors
/// `out` cannot be written.
pub fn write(file: &AccelCalibrationFile, out: &Path) -> anyhow::Result<()> {
    write_json(file, out, &summary(file, out))
}

/// Runs `reckon calibrate accel` (`config` is read only for `--live`).
///
/// # Errors
/// As [`calibrate_accel`] or [`live::run`]; the output exists (without `--force`) or cannot be
/// written.
pub fn run(args: &AccelArgs, config: &Config) -> anyhow::Result<()> {
    let gravity_mps2 = args.gravity.unwrap_or(G_MPS2);
    let Some(trace) = args.trace.as_deref().filter(|_| !args.live) else {
        return live::run(args, config, gravity_mps2);
    };
    if args.device.sim.is_some() || args.device.i2c.is_some() {
        bail!("--sim and --i2c read a device: add --live (or give only the trace)");
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(trace));
    check_out(&out, args.force)?;
    let file = calibrate_accel(trace, gravity_mps2)?;
    write(&file, &out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    const G: f64 = 9.80665;

    /// The mean reading of the six poses, each tilted by `tilt_rad` about a different
    /// direction, of a part with `bias` and `scale`.
    fn means(bias: Vector3<f64>, scale: Vector3<f64>, tilt_rad: f64) -> [[Vector3<f64>; 2]; 3] {
        std::array::from_fn(|axis| {
            std::array::from_fn(|side| {
                let sign = if side == 0 { 1.0 } else { -1.0 };
                let tip = Vector3::new(1.0, 2.0 * side as f64 - 0.5, axis as f64 + 0.3);
                let q = UnitQuaternion::from_scaled_axis(tip.normalize() * tilt_rad);
                let t = q * (Vector3::ith(axis, sign * G));
                t.component_mul(&scale) + bias
            })
        })
    }

    fn six_position(m: &[[Vector3<f64>; 2]; 3]) -> AccelCalibration {
        let mut six = SixPosition::new(G as f32);
        for p in m.iter().flatten() {
            six.add_pose(&p.cast()).unwrap();
        }
        six.solve().unwrap()
    }

    #[test]
    fn refining_takes_out_poses_a_little_off_square() {
        let bias = Vector3::new(0.3, -0.2, 0.45);
        let scale = Vector3::new(1.004, 0.997, 1.002);
        for tilt_deg in [0.0_f64, 3.0, 8.0] {
            let m = means(bias, scale, tilt_deg.to_radians());
            let first = six_position(&m);
            let cal = refine(&m, &first, G);
            let b_err = (cal.bias_mps2.cast::<f64>() - bias).abs().max();
            let s_err = (cal.scale.cast::<f64>() - scale).abs().max();
            let first_s_err = (first.scale.cast::<f64>() - scale).abs().max();
            eprintln!(
                "{tilt_deg}°: bias {b_err:.2e} m/s², scale {s_err:.2e} (six-position alone {first_s_err:.2e})"
            );
            assert!(b_err < 1e-4, "{tilt_deg}°: {b_err}");
            assert!(s_err < 2e-5, "{tilt_deg}°: {s_err}");
            if tilt_deg > 5.0 {
                // cos 8° = 0.990: the plain solution is a percent off.
                assert!(first_s_err > 100.0 * s_err, "{first_s_err}");
            }
        }
    }

    #[test]
    fn implausible_corrections_and_other_kinds_are_refused() {
        let good = StoredAccelCalibration::new(&AccelCalibration {
            bias_mps2: Vector3::new(0.1, -0.2, 0.3),
            scale: Vector3::new(1.01, 0.99, 1.0),
        });
        assert!(good.to_calibration().is_ok());
        let mut s = good.clone();
        s.scale[1] = 1.2;
        assert!(s.to_calibration().unwrap_err().contains("scale of y"));
        let mut b = good.clone();
        b.bias_mps2[2] = -1.5;
        assert!(b.to_calibration().unwrap_err().contains("bias of z"));
        let mut n = good.clone();
        n.bias_mps2[0] = f32::NAN;
        assert!(n.to_calibration().unwrap_err().contains("finite"));
        let mut k = good.clone();
        k.kind = Some("reckon magnetometer calibration".into());
        assert!(k.to_calibration().unwrap_err().contains("magnetometer"));
        let mut g = good.clone();
        for bad in [-9.8, 1.0, 10.9, f64::NAN] {
            g.gravity_mps2 = Some(bad);
            assert!(
                g.to_calibration().unwrap_err().starts_with("gravity_mps2"),
                "{bad}"
            );
        }
        g.gravity_mps2 = Some(9.78);
        assert!(g.to_calibration().is_ok());
        // Loaded, the error names the file and the field.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gneg.accelcal.json");
        let text = "{\"bias_mps2\": [0, 0, 0], \"scale\": [1, 1, 1], \"gravity_mps2\": -9.8}";
        std::fs::write(&path, text).unwrap();
        let e = load_accel_calibration(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: not a usable", path.display()))
                && e.contains("gravity_mps2 -9.8 is not the Earth's"),
            "{e}"
        );
        let mut none = good;
        none.kind = None;
        assert!(none.to_calibration().is_ok(), "hand-written, no kind");
    }

    #[test]
    fn rest_magnitude_and_names() {
        let m = RestMagnitude::of(
            [Vector3::new(0.0, 0.0, 9.9), Vector3::new(0.0, -9.7, 0.0)].into_iter(),
            G,
        );
        assert!((m.mean_mps2 - 9.8).abs() < 1e-12);
        assert!((m.std_mps2 - 0.1).abs() < 1e-12);
        assert!((m.max_error_mps2 - (G - 9.7)).abs() < 1e-12);
        assert_eq!(
            pose_name(Pose {
                axis: 1,
                positive: false
            }),
            "-y up"
        );
        assert_eq!(
            default_out(Path::new("/data/six.csv")),
            Path::new("/data/six.accelcal.json")
        );
    }
}
