//! Roll, pitch and tilt-from-level from the accelerometer alone (the "gravity level").
//!
//! At rest the accelerometer measures the specific force `g · (−sin θ, sin φ cos θ,
//! cos φ cos θ)` in the body frame (conventions in [`crate::convention`]), so
//!
//! - roll `φ = atan2(a_y, a_z)`, defined over the whole circle;
//! - pitch `θ = atan2(−a_x, √(a_y² + a_z²))`, which stays well defined through ±90°
//!   (unlike `asin(−a_x / g)`, it needs no magnitude and never leaves [−90°, 90°]);
//! - tilt from level `atan2(√(a_x² + a_y²), a_z)`: the angle between measured gravity and
//!   the body z axis, in [0°, 180°]. It equals `acos(cos φ cos θ)`.
//!
//! The lab computed the tilt as `√(θ² + φ²)` ([`lab_tilt_rad`]); that is only a small-angle
//! approximation (it overestimates: 30° roll and 30° pitch give 42.4° instead of 41.4°) and
//! is kept for comparison, not as the default.
//!
//! At pitch ±90° the gravity vector lies along body x and roll is undefined; `atan2(0, 0)`
//! then returns 0, so the result is finite but roll carries no information. Yaw cannot be
//! observed from gravity at all.

use nalgebra::{UnitQuaternion, Vector3};

use crate::convention::Euler;

/// Below this magnitude, m/s², the accelerometer gives no direction (a zero vector or
/// deep free fall) and the functions here return `None`.
pub const MIN_ACCEL_MPS2: f32 = 0.1;

/// Roll and pitch from the accelerometer, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RollPitch {
    /// Roll φ, rad, in (−π, π].
    pub roll_rad: f32,
    /// Pitch θ, rad, in [−π/2, π/2]; positive is nose (+x) down.
    pub pitch_rad: f32,
}

impl RollPitch {
    /// These angles with the given yaw, rad.
    #[must_use]
    pub fn with_yaw(&self, yaw_rad: f32) -> Euler {
        Euler::new(self.roll_rad, self.pitch_rad, yaw_rad)
    }

    /// The attitude `q_nb` with these angles and zero yaw.
    #[must_use]
    pub fn to_quaternion(&self) -> UnitQuaternion<f32> {
        self.with_yaw(0.0).to_quaternion()
    }
}

fn usable(accel_mps2: &Vector3<f32>) -> bool {
    let n2 = accel_mps2.norm_squared();
    n2.is_finite() && n2 >= MIN_ACCEL_MPS2 * MIN_ACCEL_MPS2
}

/// Roll and pitch from one accelerometer sample, m/s² in the body frame.
///
/// `None` for a vector shorter than [`MIN_ACCEL_MPS2`] or with a non-finite component.
///
/// ```
/// use fusion_core::tilt::roll_pitch_from_accel;
/// use nalgebra::Vector3;
///
/// // Right side (+y) lifted by 30°: gravity appears on +y and +z.
/// let g = 9.80665_f32;
/// let rp = roll_pitch_from_accel(&Vector3::new(0.0, g * 0.5, g * 0.866_025)).unwrap();
/// assert!((rp.roll_rad.to_degrees() - 30.0).abs() < 1e-3);
/// assert!(rp.pitch_rad.abs() < 1e-6);
/// ```
#[must_use]
pub fn roll_pitch_from_accel(accel_mps2: &Vector3<f32>) -> Option<RollPitch> {
    if !usable(accel_mps2) {
        return None;
    }
    let (ax, ay, az) = (accel_mps2.x, accel_mps2.y, accel_mps2.z);
    Some(RollPitch {
        roll_rad: libm::atan2f(ay, az),
        pitch_rad: libm::atan2f(-ax, libm::sqrtf(ay * ay + az * az)),
    })
}

/// Tilt from level, rad in [0, π]: the angle between measured gravity and the body z axis.
///
/// `None` for a vector shorter than [`MIN_ACCEL_MPS2`] or with a non-finite component.
#[must_use]
pub fn tilt_from_level_rad(accel_mps2: &Vector3<f32>) -> Option<f32> {
    if !usable(accel_mps2) {
        return None;
    }
    let (ax, ay, az) = (accel_mps2.x, accel_mps2.y, accel_mps2.z);
    Some(libm::atan2f(libm::sqrtf(ax * ax + ay * ay), az))
}

/// The tilt of an attitude `q_nb`, rad in [0, π]: the angle between body z and ENU up.
#[must_use]
pub fn tilt_of_attitude_rad(q_nb: &UnitQuaternion<f32>) -> f32 {
    let z_nav = q_nb * Vector3::z();
    libm::atan2f(libm::sqrtf(z_nav.x * z_nav.x + z_nav.y * z_nav.y), z_nav.z)
}

/// The lab's tilt, `√(pitch² + roll²)`, rad: a small-angle approximation of
/// [`tilt_from_level_rad`], kept for comparison.
#[must_use]
pub fn lab_tilt_rad(roll_pitch: &RollPitch) -> f32 {
    libm::sqrtf(
        roll_pitch.roll_rad * roll_pitch.roll_rad + roll_pitch.pitch_rad * roll_pitch.pitch_rad,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convention::G_MPS2;

    /// The specific force at rest for an attitude, computed by rotating ENU up into the
    /// body frame (independent of the atan2 formulas under test).
    fn reading(e: Euler) -> Vector3<f32> {
        e.to_quaternion().inverse() * Vector3::new(0.0, 0.0, G_MPS2)
    }

    #[test]
    fn roll_and_pitch_recovered_for_a_grid_of_attitudes() {
        for r in (-170..=170).step_by(17) {
            for p in (-85..=85).step_by(17) {
                let e = Euler::from_degrees(r as f32, p as f32, 55.0);
                let rp = roll_pitch_from_accel(&reading(e)).unwrap();
                assert!((rp.roll_rad - e.roll_rad).abs() < 1e-4, "{r} {p}: {rp:?}");
                assert!((rp.pitch_rad - e.pitch_rad).abs() < 1e-4, "{r} {p}: {rp:?}");
                let tilt = tilt_from_level_rad(&reading(e)).unwrap();
                let expected = tilt_of_attitude_rad(&e.to_quaternion());
                assert!((tilt - expected).abs() < 1e-4);
                // acos(cos φ cos θ), an independent formula.
                let acos_form = libm::acosf(e.roll_rad.cos() * e.pitch_rad.cos());
                assert!((tilt - acos_form).abs() < 2e-3, "{r} {p}");
            }
        }
    }

    #[test]
    fn through_ninety_degrees_pitch() {
        for i in 0..=200 {
            let p = -100.0 + i as f32;
            let e = Euler::from_degrees(0.0, p, 0.0);
            let rp = roll_pitch_from_accel(&reading(e)).unwrap();
            assert!(rp.roll_rad.is_finite() && rp.pitch_rad.is_finite());
            // Pitch beyond 90° folds back (with roll flipping to 180°): the same gravity.
            let back = reading(rp.with_yaw(0.0));
            assert!((back - reading(e)).norm() < 1e-4 * G_MPS2, "{p}: {rp:?}");
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(roll_pitch_from_accel(&Vector3::zeros()), None);
        assert_eq!(tilt_from_level_rad(&Vector3::new(0.0, 0.01, 0.0)), None);
        assert_eq!(
            roll_pitch_from_accel(&Vector3::new(f32::NAN, 0.0, 9.8)),
            None
        );
        assert_eq!(
            tilt_from_level_rad(&Vector3::new(0.0, f32::INFINITY, 9.8)),
            None
        );
    }

    #[test]
    fn lab_tilt_is_the_small_angle_approximation() {
        let e = Euler::from_degrees(30.0, 30.0, 0.0);
        let rp = roll_pitch_from_accel(&reading(e)).unwrap();
        assert!((lab_tilt_rad(&rp).to_degrees() - 42.426).abs() < 1e-2);
        let tilt = tilt_from_level_rad(&reading(e)).unwrap().to_degrees();
        assert!((tilt - 41.41).abs() < 1e-2, "{tilt}");
        // Single-axis tilts agree exactly.
        let e = Euler::from_degrees(0.0, 18.0, 0.0);
        let rp = roll_pitch_from_accel(&reading(e)).unwrap();
        let tilt = tilt_from_level_rad(&reading(e)).unwrap();
        assert!((lab_tilt_rad(&rp) - tilt).abs() < 1e-5);
    }
}
