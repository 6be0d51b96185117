//! What the estimator gives back: the estimate after a sample, the filter records of a step
//! (for smoothing), and why a sample was refused.

use nalgebra::{Matrix3, Vector3};

use crate::kalman::KalmanError;
use crate::smoother::StepRecord;

/// Why an estimator refused a sample. The estimator is unchanged when one is returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum EstimatorError {
    /// A value of the sample is NaN or infinite.
    NonFinite,
    /// The sample's time is before the previous sample's.
    TimeBackwards {
        /// Previous sample's time, ns.
        previous_ns: i64,
        /// This sample's time, ns.
        t_ns: i64,
    },
    /// The Kalman filter refused a step.
    Filter(KalmanError),
    /// A standard deviation in the settings that the filters start from is not finite, or
    /// its square overflows `f32` ([`DeadReckoningSettings::check`]): the field's name.
    ///
    /// [`DeadReckoningSettings::check`]: super::DeadReckoningSettings::check
    Setting(&'static str),
}

impl From<KalmanError> for EstimatorError {
    fn from(e: KalmanError) -> Self {
        Self::Filter(e)
    }
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite => f.write_str("sample has a NaN or infinite value"),
            Self::TimeBackwards { previous_ns, t_ns } => write!(
                f,
                "time goes backwards: {:.6} s after {:.6} s",
                *t_ns as f64 * 1e-9,
                *previous_ns as f64 * 1e-9
            ),
            Self::Filter(e) => write!(f, "{e}"),
            Self::Setting(name) => write!(
                f,
                "setting `{name}` is not finite (or too large to square): the filters cannot \
                 start from it"
            ),
        }
    }
}

impl core::error::Error for EstimatorError {}

/// Time from `previous_ns` to `t_ns`, ns. Unlike `t_ns - previous_ns` it cannot overflow: two
/// `i64` stamps can be up to 2⁶⁴ − 1 ns apart.
///
/// # Errors
/// [`EstimatorError::TimeBackwards`] if `t_ns` is before `previous_ns`.
pub(crate) fn elapsed_ns(previous_ns: i64, t_ns: i64) -> Result<u64, EstimatorError> {
    if t_ns < previous_ns {
        Err(EstimatorError::TimeBackwards { previous_ns, t_ns })
    } else {
        Ok(t_ns.abs_diff(previous_ns))
    }
}

/// What the estimator did with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Status {
    /// Waiting for a still start (the estimate stays at the origin).
    #[default]
    Startup,
    /// Navigating.
    Navigating,
    /// An exact duplicate of the previous sample: dropped.
    Duplicate,
}

/// The estimate after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// Time of the sample, ns.
    pub t_ns: i64,
    /// Position, m, navigation frame (z up, x the horizontal direction of body x at the
    /// start, y left of it: the heading is relative, there is no magnetometer), from where
    /// navigation started.
    pub position_m: [f32; 3],
    /// Velocity, m/s, navigation frame.
    pub velocity_mps: [f32; 3],
    /// Estimated acceleration bias in the navigation frame, m/s².
    pub accel_bias_mps2: [f32; 3],
    /// Orientation `q_nb` as `[w, x, y, z]`: rotates body vectors into the navigation frame.
    pub q_nb: [f32; 4],
    /// A zero-velocity update was applied.
    pub still: bool,
    /// Neither accelerating nor rotating (the detector's window and the orientation agree);
    /// the attitude was levelled. Still, or gliding at constant velocity.
    pub unaccelerated: bool,
    /// What happened to this sample.
    pub status: Status,
}

/// The filter records of one navigation step, for smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Time from the previous step, s.
    pub dt_s: f32,
    /// One record per ENU axis.
    pub axes: [StepRecord<f32, 3>; 3],
}

impl Step {
    /// A step of `dt_s` whose records are still to be filled in.
    pub(super) fn empty(dt_s: f32) -> Self {
        let zero = StepRecord::new(
            Vector3::zeros(),
            Matrix3::zeros(),
            Vector3::zeros(),
            Matrix3::zeros(),
        );
        Self {
            dt_s,
            axes: [zero; 3],
        }
    }
}
