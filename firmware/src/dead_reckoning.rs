//! Offline dead reckoning over a recorded trace, and its score.
//!
//! [`run`] feeds every row of a [`Trace`] to one estimator — a lab `seed` preset
//! ([`fusion_core::seed`]) or the default estimator ([`fusion_core::dead_reckoning`]) in 1-D,
//! 2-D or 3-D, optionally followed by Rauch–Tung–Striebel smoothing (the filter records are
//! kept in `Vec`s here; the backward pass is `fusion_core`'s) — and returns one
//! [`Point`] per row plus the [`Metrics`] a lab report asks for: how far from the start the
//! estimate ends, how far it got, the path length, the error as a percentage of the
//! distance travelled, and, when a truth file is given, errors against it (all scored by
//! [`crate::score`]).
//!
//! `reckon replay` uses it; tests use it on the simulator's traces and on the lab's
//! recordings.
//!
//! ```
//! use host_sim::quick::{simulate, SimSpec};
//! use host_sim::trace::Trace;
//! use reckon::dead_reckoning::{run, Options};
//!
//! let out = simulate(&SimSpec::named("there-and-back", 3).unwrap());
//! let trace = Trace { samples: out.imu, ..Trace::default() };
//! let result = run(&trace, Some(&out.truth), &Options::default()).unwrap();
//! assert_eq!(result.points.len(), trace.samples.len());
//! // Back within a few centimetres of the start after 3.7 m of travel.
//! assert!(result.metrics.track.final_distance_m < 0.1, "{:?}", result.metrics);
//! ```

use std::fmt;

pub mod notes;

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::dead_reckoning::{
    Attitude, DeadReckoning, DeadReckoningSettings, Dims, EstimatorError, LevelledGyro, Planar,
    Status, smooth_axis,
};
use fusion_core::kalman::KalmanError;
use fusion_core::seed::{Seed, SeedDims, SeedSettings};
use fusion_core::smoother::StepRecord;
use host_sim::trace::{Trace, TruthSample, truth_path};
use nalgebra::UnitQuaternion;

use crate::score::{self, Heading, Track, TruthErrors};

/// Which estimator to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator {
    /// A lab preset.
    Seed(SeedSettings<f32>),
    /// The default estimator.
    Default(DeadReckoningSettings),
}

/// The orientation source of the default estimator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AttitudeSource {
    /// The project's AHRS (`fusion_core::ahrs`), fed the accelerometer only while the board
    /// is unaccelerated.
    #[default]
    Ahrs,
    /// Gyro integration levelled while unaccelerated (`fusion_core::dead_reckoning::LevelledGyro`).
    LevelledGyro,
    /// A board sliding on a table: tilt held, heading integrated
    /// (`fusion_core::dead_reckoning::Planar`).
    Planar,
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The estimator.
    pub estimator: Estimator,
    /// Smooth the default estimator's result (RTS). Ignored for seed presets, which the lab
    /// ran forward only.
    pub smooth: bool,
    /// The default estimator's orientation source.
    pub attitude: AttitudeSource,
}

impl Default for Options {
    /// The default estimator in 3-D with datasheet noise, forward only.
    fn default() -> Self {
        Self {
            estimator: Estimator::Default(DeadReckoningSettings::default()),
            smooth: false,
            attitude: AttitudeSource::Ahrs,
        }
    }
}

impl Options {
    /// A seed preset with the lab's values in `dims`.
    #[must_use]
    pub fn seed(dims: SeedDims) -> Self {
        Self {
            estimator: Estimator::Seed(SeedSettings::new(dims)),
            ..Self::default()
        }
    }

    /// The default estimator in `dims`, smoothed or not.
    #[must_use]
    pub fn default_in(dims: Dims, smooth: bool) -> Self {
        Self {
            estimator: Estimator::Default(DeadReckoningSettings {
                dims,
                ..DeadReckoningSettings::default()
            }),
            smooth,
            ..Self::default()
        }
    }

    /// A short name for tables: `seed 1-D x`, `default 3-D`, `default 2-D + RTS`.
    #[must_use]
    pub fn label(&self) -> String {
        match &self.estimator {
            Estimator::Seed(s) => match s.dims {
                SeedDims::One(axis) => format!("seed 1-D {}", ["x", "y", "z"][axis.index()]),
                SeedDims::Two => "seed 2-D".into(),
                SeedDims::Three => "seed 3-D".into(),
            },
            Estimator::Default(s) => {
                let d = match s.dims {
                    Dims::One => "1-D",
                    Dims::Two => "2-D",
                    Dims::Three => "3-D",
                };
                format!("default {d}{}", if self.smooth { " + RTS" } else { "" })
            }
        }
    }
}

/// The default estimator's `max_gap_s`, s: a step between rows longer than this is a gap
/// in the data, which it does not integrate across (nor does the path length count it).
#[must_use]
pub fn max_gap_s() -> f64 {
    f64::from(DeadReckoningSettings::default().max_gap_s)
}

/// The dimensions a recording runs in unless told: the lab's `_1d` scenarios
/// (`there_and_back_1d`, the sidecar's `scenario`) moved along the board's x axis only and
/// run in 1-D, everything else in 3-D. (No recording names a 2-D scenario.)
#[must_use]
pub fn scenario_dims(scenario: Option<&str>) -> Dims {
    if scenario.is_some_and(|s| s.ends_with("_1d")) {
        Dims::One
    } else {
        Dims::Three
    }
}

/// The estimate at one row of the trace.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    /// Time, ns (the row's).
    pub t_ns: i64,
    /// Position, m, in the estimator's frame, from the start: z up, x the horizontal
    /// direction of body x at the start (no magnetometer), y left of it; the seed presets'
    /// frame is the board's own at the start.
    pub position_m: [f64; 3],
    /// Velocity, m/s, same frame.
    pub velocity_mps: [f64; 3],
    /// A zero-velocity update was applied at this row.
    pub zero_velocity: bool,
    /// The estimator judged the board unaccelerated (or was not navigating yet).
    pub unaccelerated: bool,
}

/// The score of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// Where the estimate went: `final_distance_m` is the lab's back-at-start error,
    /// `max_displacement_m` its peak displacement.
    pub track: Track,
    /// Distance really travelled, m: the truth file's path length, else the sidecar's
    /// `ground_truth.distance_travelled_m`, else unknown.
    pub distance_travelled_m: Option<f64>,
    /// `track.final_distance_m` as a percentage of `distance_travelled_m`.
    pub error_pct_of_distance: Option<f64>,
    /// Errors against the truth file, when one was given (positions only: a [`Point`] has
    /// no attitude).
    pub truth: Option<TruthErrors>,
    /// Rows dropped as exact duplicates.
    pub duplicates_dropped: u64,
    /// Times the detector found the gyro's zero-rate output moved and learned it again
    /// (default estimator only).
    pub gyro_bias_relearned: u32,
    /// Times the tilt was levelled again because the detector and the orientation disagreed
    /// (default estimator only).
    pub relevels: u32,
    /// The accelerometer bias the default estimator learned in the body frame from how
    /// gravity turned between rests, m/s² (`None` for the seed preset).
    pub body_accel_bias_mps2: Option<[f64; 3]>,
}

/// The result of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// What ran ([`Options::label`]).
    pub label: String,
    /// One point per row of the trace.
    pub points: Vec<Point>,
    /// What the points' yaw is measured from (the truth is turned into their frame).
    pub heading: Heading,
    /// The score.
    pub metrics: Metrics,
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// An estimator refused a row.
    Sample {
        /// The trace file.
        path: String,
        /// 1-based line of the row in the CSV (the header is line 1).
        line: usize,
        /// Why.
        error: EstimatorError,
    },
    /// The smoother failed.
    Smoother(KalmanError),
    /// The truth file does not have one row per trace row.
    TruthLength {
        /// The truth file (`NAME.truth.csv` beside the trace).
        path: String,
        /// Rows in the trace.
        trace: usize,
        /// Rows in the truth.
        truth: usize,
    },
    /// A truth row's time since the first row is not its trace row's: the two files are not
    /// of one recording, and scoring the rows that happen to match would hide it.
    TruthTimestamp {
        /// The truth file.
        path: String,
        /// 1-based line of the row in the truth CSV (the header is line 1).
        line: usize,
        /// The truth row's time since its first row, ns.
        truth_ns: i64,
        /// The trace row's, ns.
        trace_ns: i64,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Sample { path, line, error } => write!(f, "{path}:{line}: {error}"),
            Self::Smoother(e) => write!(f, "smoothing failed: {e}"),
            Self::TruthLength { path, trace, truth } => write!(
                f,
                "{path}: the truth file has {truth} rows but the trace has {trace}"
            ),
            Self::TruthTimestamp {
                path,
                line,
                truth_ns,
                trace_ns,
            } => write!(
                f,
                "{path}:{line}: the truth row is at {truth_ns} ns from the first row but the \
                 trace row at {trace_ns} ns"
            ),
        }
    }
}

impl std::error::Error for RunError {}

/// Runs `options` over `trace` and scores it (against `truth` when given: one row per trace
/// row, as `<name>.truth.csv` holds).
///
/// Truth rows are paired with trace rows by position, not time: a trace stamped when the host
/// read the chip keeps the truth of the sample it read ([`check_truth_times`] is for a truth
/// file that must share the trace's clock).
///
/// # Errors
/// A row the estimator refuses (the error names the file and line), a smoother failure, or a
/// truth file of another length.
pub fn run(
    trace: &Trace,
    truth: Option<&[TruthSample]>,
    options: &Options,
) -> Result<Run, RunError> {
    if let Some(t) = truth
        && t.len() != trace.samples.len()
    {
        return Err(RunError::TruthLength {
            path: truth_name(trace),
            trace: trace.samples.len(),
            truth: t.len(),
        });
    }
    let outcome = match options.estimator {
        Estimator::Seed(s) => run_seed(trace, s)?,
        Estimator::Default(s) => match options.attitude {
            AttitudeSource::Ahrs => run_default(
                trace,
                DeadReckoning::with_attitude(s, Ahrs::new(AhrsSettings::default())),
                options.smooth,
            )?,
            AttitudeSource::LevelledGyro => run_default(
                trace,
                DeadReckoning::with_attitude(s, LevelledGyro::default()),
                options.smooth,
            )?,
            AttitudeSource::Planar => run_default(
                trace,
                DeadReckoning::with_attitude(s, Planar::default()),
                options.smooth,
            )?,
        },
    };
    // No magnetometer here: the heading is the estimator's own, from its start.
    let heading = Heading::Relative {
        start_yaw_rad: outcome.start_yaw_rad,
    };
    let track = score::track(&outcome.points);
    let truth_errors = truth.and_then(|t| score::truth_errors(&outcome.points, t, heading));
    let distance_travelled_m = truth_errors.map(|t| t.true_path_length_m).or_else(|| {
        let g = trace.sidecar.as_ref()?.ground_truth.as_ref()?;
        g.distance_travelled_m
    });
    let metrics = Metrics {
        track,
        distance_travelled_m,
        error_pct_of_distance: distance_travelled_m
            .filter(|d| *d > 0.0)
            .map(|d| 100.0 * track.final_distance_m / d),
        truth: truth_errors,
        duplicates_dropped: outcome.duplicates,
        gyro_bias_relearned: outcome.gyro_bias_relearned,
        relevels: outcome.relevels,
        body_accel_bias_mps2: outcome.body_accel_bias_mps2,
    };
    Ok(Run {
        label: options.label(),
        points: outcome.points,
        heading,
        metrics,
    })
}

/// The truth file beside `trace` (`NAME.truth.csv`), for errors.
fn truth_name(trace: &Trace) -> String {
    if trace.path.as_os_str().is_empty() {
        "the truth file".to_owned()
    } else {
        truth_path(&trace.path).display().to_string()
    }
}

/// Checks that each truth row is at its trace row's time (both from their first row), as in
/// the `NAME.truth.csv` that `reckon record --sim` writes: `reckon replay` scores rows of the
/// same time, and a row at another time would silently drop out of its score.
///
/// # Errors
/// The first truth row at another time, naming the truth file and its line.
pub fn check_truth_times(trace: &Trace, truth: &[TruthSample]) -> Result<(), RunError> {
    let (Some(t0), Some(s0)) = (truth.first(), trace.samples.first()) else {
        return Ok(());
    };
    for (row, (t, s)) in truth.iter().zip(&trace.samples).enumerate() {
        let (truth_ns, trace_ns) = (t.t_ns - t0.t_ns, s.t_ns - s0.t_ns);
        if truth_ns != trace_ns {
            return Err(RunError::TruthTimestamp {
                path: truth_name(trace),
                line: row + 2,
                truth_ns,
                trace_ns,
            });
        }
    }
    Ok(())
}

fn sample_error(trace: &Trace, row: usize, error: EstimatorError) -> RunError {
    RunError::Sample {
        path: trace.path.display().to_string(),
        line: row + 2,
        error,
    }
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

fn f64x3(v: [f32; 3]) -> [f64; 3] {
    v.map(f64::from)
}

/// One pass over the trace.
struct Outcome {
    points: Vec<Point>,
    /// Yaw of the estimator's frame at the start, rad.
    start_yaw_rad: f64,
    duplicates: u64,
    gyro_bias_relearned: u32,
    relevels: u32,
    body_accel_bias_mps2: Option<[f64; 3]>,
}

fn run_seed(trace: &Trace, settings: SeedSettings<f32>) -> Result<Outcome, RunError> {
    let mut seed = Seed::new(settings);
    let mut points = Vec::with_capacity(trace.samples.len());
    for (row, s) in trace.samples.iter().enumerate() {
        let e = seed
            .update(s.t_ns, f32x3(s.gyro_rad_s), f32x3(s.accel_mps2))
            .map_err(|e| sample_error(trace, row, e))?;
        points.push(Point {
            t_ns: s.t_ns,
            position_m: f64x3(e.position_m),
            velocity_mps: f64x3(e.velocity_mps),
            zero_velocity: false,
            unaccelerated: false,
        });
    }
    // The seed's frame is the board's own at the start: yaw 0 by definition.
    Ok(Outcome {
        points,
        start_yaw_rad: 0.0,
        duplicates: 0,
        gyro_bias_relearned: 0,
        relevels: 0,
        body_accel_bias_mps2: None,
    })
}

fn run_default<A: Attitude + Clone>(
    trace: &Trace,
    dr: DeadReckoning<A>,
    smooth: bool,
) -> Result<Outcome, RunError> {
    if !smooth {
        return pass(trace, dr, None, false);
    }
    // Offline: a first pass finds where the detector saw motion; the second treats the
    // detector's window (which reacts late) before each of those samples as moving too, and
    // keeps the records for the backward pass.
    let lead_ns = (f64::from(dr.settings().zupt.window_s) * 0.5e9) as i64;
    let first = pass(trace, dr.clone(), None, false)?.points;
    let mut moving = vec![false; first.len()];
    let mut next_moving_ns: Option<i64> = None;
    for (k, p) in first.iter().enumerate().rev() {
        if !p.unaccelerated && !p.zero_velocity {
            next_moving_ns = Some(p.t_ns);
        }
        moving[k] = next_moving_ns.is_some_and(|t| t - p.t_ns <= lead_ns);
    }
    pass(trace, dr, Some(&moving), true)
}

/// One pass of the default estimator over the trace, with optional moving hints per row,
/// smoothing the result when `smooth`.
fn pass<A: Attitude>(
    trace: &Trace,
    mut dr: DeadReckoning<A>,
    hints: Option<&[bool]>,
    smooth: bool,
) -> Result<Outcome, RunError> {
    let n = trace.samples.len();
    let mut points = Vec::with_capacity(n);
    // For smoothing: per axis the records of every navigation step, the steps' dt, and for
    // each row the index of the step that holds its estimate.
    let mut records: [Vec<StepRecord<f32, 3>>; 3] = Default::default();
    let mut dts = Vec::new();
    let mut row_step: Vec<Option<usize>> = Vec::with_capacity(n);
    let mut start_yaw = None;
    for (row, s) in trace.samples.iter().enumerate() {
        let hint = hints.is_some_and(|h| h[row]);
        let mut step = None;
        let e = dr
            .update_recording(
                s.t_ns,
                f32x3(s.gyro_rad_s),
                f32x3(s.accel_mps2),
                hint,
                &mut step,
            )
            .map_err(|e| sample_error(trace, row, e))?;
        if e.status == Status::Navigating && start_yaw.is_none() {
            let [w, x, y, z] = e.q_nb.map(f64::from);
            start_yaw = Some(score::yaw_rad(&UnitQuaternion::from_quaternion(
                nalgebra::Quaternion::new(w, x, y, z),
            )));
        }
        if smooth {
            if let Some(step) = step {
                for (axis, rec) in records.iter_mut().zip(step.axes) {
                    axis.push(rec);
                }
                dts.push(step.dt_s);
            }
            row_step.push(dts.len().checked_sub(1));
        }
        points.push(Point {
            t_ns: s.t_ns,
            position_m: f64x3(e.position_m),
            velocity_mps: f64x3(e.velocity_mps),
            zero_velocity: e.still && e.status == Status::Navigating,
            unaccelerated: e.unaccelerated || e.status != Status::Navigating,
        });
    }
    if smooth {
        for axis in &mut records {
            smooth_axis(axis, &dts).map_err(RunError::Smoother)?;
        }
        for (point, step) in points.iter_mut().zip(&row_step) {
            if let Some(k) = *step {
                for (i, axis) in records.iter().enumerate() {
                    point.position_m[i] = f64::from(axis[k].x[0]);
                    point.velocity_mps[i] = f64::from(axis[k].x[1]);
                }
            }
        }
    }
    Ok(Outcome {
        points,
        start_yaw_rad: start_yaw.unwrap_or(0.0),
        duplicates: dr.duplicates_dropped(),
        gyro_bias_relearned: dr.zupt().bias_relearned(),
        relevels: dr.relevels(),
        body_accel_bias_mps2: Some(f64x3(dr.body_accel_bias_mps2())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use host_sim::trace::ImuSample;

    fn still_trace(n: usize) -> Trace {
        let samples = (0..n)
            .map(|k| {
                let wobble = if k % 2 == 0 { 1e-3 } else { -1e-3 };
                ImuSample::new(
                    k as i64 * 5_000_000,
                    [wobble * 0.1, 0.0, 0.0],
                    [wobble, 0.0, 9.80665],
                )
            })
            .collect();
        Trace {
            samples,
            ..Trace::default()
        }
    }

    #[test]
    fn a_still_trace_stays_at_the_start() {
        let trace = still_trace(2000);
        for options in [
            Options::default(),
            Options::default_in(Dims::Three, true),
            Options::seed(SeedDims::Three),
        ] {
            let run = run(&trace, None, &options).unwrap();
            assert!(
                run.metrics.track.final_distance_m < 1e-3,
                "{}: {:?}",
                run.label,
                run.metrics
            );
            assert_eq!(run.points.len(), 2000);
        }
    }

    #[test]
    fn truth_of_another_length_is_an_error() {
        let mut trace = still_trace(10);
        trace.path = "runs/tab.csv".into();
        let truth = vec![TruthSample::default(); 9];
        let e = run(&trace, Some(&truth), &Options::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "runs/tab.truth.csv: the truth file has 9 rows but the trace has 10"
        );
    }

    /// `run` pairs truth rows with trace rows by position: a host-stamped trip, whose rows'
    /// times are jittered against the truth's, is still scored (replay checks the times).
    #[test]
    fn run_pairs_truth_rows_by_position() {
        let trace = still_trace(10);
        let mut truth: Vec<TruthSample> = trace
            .samples
            .iter()
            .map(|s| TruthSample {
                t_ns: s.t_ns,
                ..TruthSample::default()
            })
            .collect();
        truth[4].t_ns += 7;
        let r = run(&trace, Some(&truth), &Options::default()).unwrap();
        assert!(r.metrics.truth.is_some());
    }

    /// A truth row off its trace row's time is named, not left out of the score.
    #[test]
    fn truth_at_another_time_is_an_error() {
        let mut trace = still_trace(10);
        trace.path = "runs/tab.csv".into();
        let mut truth: Vec<TruthSample> = trace
            .samples
            .iter()
            .map(|s| TruthSample {
                t_ns: s.t_ns + 1_000,
                ..TruthSample::default()
            })
            .collect();
        check_truth_times(&trace, &truth).unwrap();
        truth[4].t_ns += 7;
        let e = check_truth_times(&trace, &truth).unwrap_err();
        assert_eq!(
            e.to_string(),
            "runs/tab.truth.csv:6: the truth row is at 20000007 ns from the first row but the \
             trace row at 20000000 ns"
        );
    }

    #[test]
    fn labels_name_the_estimator() {
        assert_eq!(Options::default().label(), "default 3-D");
        assert_eq!(
            Options::default_in(Dims::Two, true).label(),
            "default 2-D + RTS"
        );
        assert_eq!(
            Options::seed(SeedDims::One(fusion_core::seed::Axis::X)).label(),
            "seed 1-D x"
        );
    }
}
