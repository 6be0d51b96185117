//! Sensor calibration from still periods: gyro bias, accelerometer bias at a known attitude,
//! and the six-position accelerometer calibration (bias and scale per axis).
//!
//! - [`StillAverager`] averages gyro and accelerometer over a still period (feed it the
//!   samples that [`crate::stillness::StillnessDetector`] calls still). Its gyro mean is the
//!   gyro bias; its accelerometer mean minus the gravity expected at a known attitude is the
//!   accelerometer bias.
//! - [`SixPosition`] takes the mean accelerometer of six still poses, each with one body axis
//!   pointing up or down, and solves per axis `reading = scale · true + bias`:
//!   `bias = (r⁺ + r⁻) / 2`, `scale = (r⁺ − r⁻) / (2 g)`. Cross-axis terms are not modelled.
//!
//! Means are kept incrementally (`mean += (x − mean) / n`), which stays accurate in `f32`
//! over long still periods.
//!
//! ```
//! use fusion_core::calibration::{SixPosition, StillAverager};
//! use nalgebra::Vector3;
//!
//! let g = 9.80665_f32;
//! let bias = Vector3::new(0.1, -0.05, 0.2);
//! let scale = Vector3::new(1.01, 0.99, 1.02);
//! let mut six = SixPosition::new(g);
//! for (axis, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)] {
//!     let mut truth = Vector3::zeros();
//!     truth[axis] = sign * g;
//!     let mut still = StillAverager::new();
//!     for _ in 0..100 {
//!         still.add(&Vector3::zeros(), &(truth.component_mul(&scale) + bias));
//!     }
//!     six.add_pose(&still.accel_mean_mps2()).unwrap();
//! }
//! let cal = six.solve().unwrap();
//! assert!((cal.bias_mps2 - bias).norm() < 1e-4);
//! assert!((cal.scale - scale).norm() < 1e-5);
//! ```

use nalgebra::{UnitQuaternion, Vector3};

use crate::convention::G_MPS2;

/// Averages gyro and accelerometer samples over a still period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StillAverager {
    count: u32,
    gyro_mean_rad_s: Vector3<f32>,
    accel_mean_mps2: Vector3<f32>,
}

impl StillAverager {
    /// An empty average.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a still sample: gyro rad/s, accelerometer m/s², body frame. Non-finite samples
    /// are ignored (returns `false`).
    pub fn add(&mut self, gyro_rad_s: &Vector3<f32>, accel_mps2: &Vector3<f32>) -> bool {
        if !gyro_rad_s
            .iter()
            .chain(accel_mps2.iter())
            .all(|c| c.is_finite())
        {
            return false;
        }
        self.count += 1;
        let k = 1.0 / self.count as f32;
        self.gyro_mean_rad_s += (gyro_rad_s - self.gyro_mean_rad_s) * k;
        self.accel_mean_mps2 += (accel_mps2 - self.accel_mean_mps2) * k;
        true
    }

    /// Samples averaged.
    #[must_use]
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Mean gyro, rad/s: the gyro bias when the period was still.
    #[must_use]
    pub fn gyro_bias_rad_s(&self) -> Vector3<f32> {
        self.gyro_mean_rad_s
    }

    /// Mean accelerometer, m/s².
    #[must_use]
    pub fn accel_mean_mps2(&self) -> Vector3<f32> {
        self.accel_mean_mps2
    }

    /// Accelerometer bias, m/s², for a still period at the known attitude `q_nb` (e.g. on a
    /// levelled table: the identity): the mean minus the gravity reading expected there.
    #[must_use]
    pub fn accel_bias_mps2(&self, q_nb: &UnitQuaternion<f32>, gravity_mps2: f32) -> Vector3<f32> {
        self.accel_mean_mps2 - q_nb.inverse_transform_vector(&Vector3::new(0.0, 0.0, gravity_mps2))
    }

    /// Accelerometer bias, m/s², for a still period lying level (component side up).
    #[must_use]
    pub fn accel_bias_level_mps2(&self) -> Vector3<f32> {
        self.accel_bias_mps2(&UnitQuaternion::identity(), G_MPS2)
    }
}

/// Accelerometer correction per axis: `a_corrected = (a − bias) ./ scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelCalibration {
    /// Bias, m/s², body frame.
    pub bias_mps2: Vector3<f32>,
    /// Scale factor per axis, dimensionless (1 = ideal).
    pub scale: Vector3<f32>,
}

impl Default for AccelCalibration {
    /// No correction.
    fn default() -> Self {
        Self {
            bias_mps2: Vector3::zeros(),
            scale: Vector3::repeat(1.0),
        }
    }
}

impl AccelCalibration {
    /// The corrected accelerometer, m/s².
    #[must_use]
    pub fn apply(&self, accel_mps2: &Vector3<f32>) -> Vector3<f32> {
        (accel_mps2 - self.bias_mps2).component_div(&self.scale)
    }
}

/// One of the six poses: a body axis pointing up (`positive`) or down.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Pose {
    /// Body axis, 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Whether the axis points up (reads +g).
    pub positive: bool,
}

/// Why a six-position calibration step failed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum CalibrationError {
    /// The pose's mean accelerometer is not within 25° of a body axis, or its magnitude is
    /// not within 20 % of gravity (the magnitude given, m/s²).
    NotAxisAligned(f32),
    /// A pose is missing.
    MissingPose(Pose),
}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotAxisAligned(m) => write!(
                f,
                "pose is not one axis up or down (|a| = {m:.3} m/s^2, or tilted more than 25 degrees)"
            ),
            Self::MissingPose(p) => {
                let sign = if p.positive { "+" } else { "-" };
                let axis = ["x", "y", "z"][p.axis.min(2)];
                write!(f, "six-position calibration lacks the {sign}{axis}-up pose")
            }
        }
    }
}

impl core::error::Error for CalibrationError {}

/// Six-position accelerometer calibration (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SixPosition {
    gravity_mps2: f32,
    /// Reading of axis i with axis i up (`[i][0]`) and down (`[i][1]`), m/s².
    readings: [[Option<f32>; 2]; 3],
}

impl Default for SixPosition {
    /// With standard gravity.
    fn default() -> Self {
        Self::new(G_MPS2)
    }
}

impl SixPosition {
    /// An empty calibration for the local gravity, m/s².
    #[must_use]
    pub fn new(gravity_mps2: f32) -> Self {
        Self {
            gravity_mps2,
            readings: [[None; 2]; 3],
        }
    }

    /// Adds the mean accelerometer (m/s², body frame) of one still pose and says which pose
    /// it was. A pose given twice replaces the earlier one.
    ///
    /// # Errors
    /// [`CalibrationError::NotAxisAligned`] if it is not one axis up or down.
    pub fn add_pose(&mut self, accel_mean_mps2: &Vector3<f32>) -> Result<Pose, CalibrationError> {
        let norm = accel_mean_mps2.norm();
        let axis = accel_mean_mps2.iamax();
        let component = accel_mean_mps2[axis];
        // cos 25° ≈ 0.906.
        let aligned = norm.is_finite()
            && (norm - self.gravity_mps2).abs() <= 0.2 * self.gravity_mps2
            && component.abs() >= 0.906 * norm;
        if !aligned {
            return Err(CalibrationError::NotAxisAligned(norm));
        }
        let positive = component > 0.0;
        self.readings[axis][usize::from(!positive)] = Some(component);
        Ok(Pose { axis, positive })
    }

    /// The poses still missing, in the order +x, −x, +y, −y, +z, −z (`None` for a given one).
    #[must_use]
    pub fn missing(&self) -> [Option<Pose>; 6] {
        core::array::from_fn(|k| {
            let (axis, side) = (k / 2, k % 2);
            self.readings[axis][side].is_none().then_some(Pose {
                axis,
                positive: side == 0,
            })
        })
    }

    /// Solves for bias and scale.
    ///
    /// # Errors
    /// [`CalibrationError::MissingPose`] for the first missing pose.
    pub fn solve(&self) -> Result<AccelCalibration, CalibrationError> {
        let mut cal = AccelCalibration::default();
        for axis in 0..3 {
            let get = |side: usize| {
                self.readings[axis][side].ok_or(CalibrationError::MissingPose(Pose {
                    axis,
                    positive: side == 0,
                }))
            };
            let (up, down) = (get(0)?, get(1)?);
            // `add_pose` files readings by sign, so up > 0 > down and the scale is positive.
            cal.bias_mps2[axis] = 0.5 * (up + down);
            cal.scale[axis] = (up - down) / (2.0 * self.gravity_mps2);
        }
        Ok(cal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn still_averager_gives_gyro_and_accel_bias() {
        let mut s = StillAverager::new();
        let gyro_bias = Vector3::new(0.01, -0.02, 0.005);
        let accel_bias = Vector3::new(0.05, 0.1, -0.15);
        for i in 0..100_000 {
            // Zero-mean deterministic ripple.
            let r = if i % 2 == 0 { 0.01 } else { -0.01 };
            s.add(
                &(gyro_bias + Vector3::repeat(r)),
                &(Vector3::new(0.0, 0.0, G_MPS2) + accel_bias + Vector3::repeat(r)),
            );
        }
        assert!(!s.add(&Vector3::new(f32::NAN, 0.0, 0.0), &Vector3::zeros()));
        assert_eq!(s.count(), 100_000);
        assert!((s.gyro_bias_rad_s() - gyro_bias).norm() < 1e-5);
        assert!((s.accel_bias_level_mps2() - accel_bias).norm() < 1e-4);
        // At a known tilt.
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let mut t = StillAverager::new();
        t.add(
            &Vector3::zeros(),
            &(q.inverse() * Vector3::new(0.0, 0.0, G_MPS2) + accel_bias),
        );
        assert!((t.accel_bias_mps2(&q, G_MPS2) - accel_bias).norm() < 1e-5);
    }

    #[test]
    fn six_position_errors() {
        let mut six = SixPosition::default();
        assert!(matches!(
            six.add_pose(&Vector3::new(6.0, 0.0, 6.0)),
            Err(CalibrationError::NotAxisAligned(_))
        ));
        assert!(matches!(
            six.add_pose(&Vector3::new(0.0, 0.0, 5.0)),
            Err(CalibrationError::NotAxisAligned(_))
        ));
        assert_eq!(
            six.add_pose(&Vector3::new(0.1, 0.2, -9.8)),
            Ok(Pose {
                axis: 2,
                positive: false
            })
        );
        assert_eq!(
            six.solve(),
            Err(CalibrationError::MissingPose(Pose {
                axis: 0,
                positive: true
            }))
        );
        assert_eq!(six.missing().iter().flatten().count(), 5);
    }
}
