//! Frame and angle conventions shared by every orientation module, and conversions to NED.
//!
//! All orientation code in this crate computes in `f32`.
//!
//! # Frames
//! - **Body frame**: the ICM-20948's accelerometer/gyroscope axes as printed on the Sense
//!   HAT (B). Lying flat, component side up, the accelerometer reads about +9.81 m/s² on z
//!   (it measures specific force, which points *up* at rest).
//! - **Navigation frame**: ENU (x east, y north, z up).
//! - **Attitude**: the unit quaternion `q_nb` rotates body vectors into ENU:
//!   `v_enu = q_nb * v_body`.
//!
//! # Euler angles
//! Roll φ, pitch θ and yaw ψ are the intrinsic z-y'-x'' (yaw, then pitch, then roll)
//! sequence: `q_nb = Rz(ψ) · Ry(θ) · Rx(φ)`, every rotation right-handed.
//! - **roll** φ ∈ (−180°, 180°]: about body x; positive lifts the body's +y side
//!   (the accelerometer then reads +y).
//! - **pitch** θ ∈ [−90°, 90°]: about body y; positive lowers the body's +x end
//!   ("nose down"; the accelerometer then reads −x). This is the right-hand rule in a
//!   z-up frame, as in ROS REP 103.
//! - **yaw** ψ ∈ (−180°, 180°]: about the navigation z (up) axis, counter-clockwise seen
//!   from above, zero when body x points east.
//!
//! A board at rest reads the specific force `g · (−sin θ, sin φ cos θ, cos φ cos θ)`, so
//! `φ = atan2(a_y, a_z)` and `θ = atan2(−a_x, √(a_y² + a_z²))` (see [`crate::tilt`]).
//!
//! **Heading** (compass bearing) is measured clockwise from north, in `[0°, 360°)`:
//! `heading = 90° − yaw`. See [`heading_from_yaw_rad`].
//!
//! # NED
//! Users of the NED convention (x north, y east, z down) get vectors with
//! [`enu_to_ned`] and attitudes with [`q_nb_enu_to_ned`]; the body frame is unchanged
//! (it stays the chip's frame, it is not turned into forward-right-down).

use core::f32::consts::{FRAC_1_SQRT_2, PI, TAU};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Standard gravity, m/s² (the same value as [`crate::noise::G_MPS2`]).
pub const G_MPS2: f32 = crate::noise::G_MPS2;

/// |sin pitch| above which [`Euler::from_quaternion`] treats the attitude as gimbal-locked.
const GIMBAL_LOCK_SIN: f32 = 0.999_999_5;

/// Roll, pitch and yaw of `q_nb` in the z-y'-x'' sequence described in the
/// [module docs](self), in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Euler {
    /// Roll φ about body x, rad, in (−π, π].
    pub roll_rad: f32,
    /// Pitch θ about body y, rad, in [−π/2, π/2]; positive is nose (+x) down.
    pub pitch_rad: f32,
    /// Yaw ψ about ENU up, rad, in (−π, π]; zero when body x points east.
    pub yaw_rad: f32,
}

impl Euler {
    /// Angles in radians.
    #[must_use]
    pub const fn new(roll_rad: f32, pitch_rad: f32, yaw_rad: f32) -> Self {
        Self {
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// Angles in degrees.
    #[must_use]
    pub fn from_degrees(roll_deg: f32, pitch_deg: f32, yaw_deg: f32) -> Self {
        Self::new(
            roll_deg.to_radians(),
            pitch_deg.to_radians(),
            yaw_deg.to_radians(),
        )
    }

    /// The angles of an attitude `q_nb`.
    ///
    /// Defined everywhere and never NaN: within about 0.06° of pitch ±90° (gimbal lock)
    /// roll and yaw are not separable, so roll is set to zero and yaw carries their
    /// combination; the angles still reproduce `q_nb`.
    #[must_use]
    pub fn from_quaternion(q_nb: &UnitQuaternion<f32>) -> Self {
        let (w, x, y, z) = (q_nb.w, q_nb.i, q_nb.j, q_nb.k);
        let sin_pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
        let pitch_rad = libm::asinf(sin_pitch);
        if sin_pitch.abs() > GIMBAL_LOCK_SIN {
            // Within ~0.06° of ±90°: the roll and yaw terms are rounding noise. Only their
            // combination is defined; put it all in yaw (q = Rz(ψ)·Ry(±90°) gives ψ/2 =
            // atan2(z, w)).
            return Self {
                roll_rad: 0.0,
                pitch_rad,
                yaw_rad: wrap_pi(2.0 * libm::atan2f(z, w)),
            };
        }
        let roll_rad = libm::atan2f(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
        let yaw_rad = libm::atan2f(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
        Self {
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// The attitude `q_nb = Rz(yaw) · Ry(pitch) · Rx(roll)`.
    #[must_use]
    pub fn to_quaternion(&self) -> UnitQuaternion<f32> {
        let (sr, cr) = libm::sincosf(0.5 * self.roll_rad);
        let (sp, cp) = libm::sincosf(0.5 * self.pitch_rad);
        let (sy, cy) = libm::sincosf(0.5 * self.yaw_rad);
        UnitQuaternion::new_normalize(Quaternion::new(
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ))
    }

    /// `[roll, pitch, yaw]` in degrees.
    #[must_use]
    pub fn to_degrees(&self) -> [f32; 3] {
        [
            self.roll_rad.to_degrees(),
            self.pitch_rad.to_degrees(),
            self.yaw_rad.to_degrees(),
        ]
    }

    /// Compass heading of body x, rad, clockwise from north, in `[0, 2π)`.
    #[must_use]
    pub fn heading_rad(&self) -> f32 {
        heading_from_yaw_rad(self.yaw_rad)
    }
}

/// Wraps an angle into `[−π, π)`, rad.
#[must_use]
pub fn wrap_pi(angle_rad: f32) -> f32 {
    let wrapped = angle_rad - TAU * libm::floorf((angle_rad + PI) / TAU);
    // Rounding can land exactly on +π; keep the half-open range.
    if wrapped >= PI {
        wrapped - TAU
    } else {
        wrapped
    }
}

/// Wraps an angle into `[0, 2π)`, rad.
#[must_use]
pub fn wrap_two_pi(angle_rad: f32) -> f32 {
    let wrapped = angle_rad - TAU * libm::floorf(angle_rad / TAU);
    if wrapped >= TAU {
        wrapped - TAU
    } else {
        wrapped
    }
}

/// Compass heading (clockwise from north, `[0, 2π)`) from an ENU yaw (counter-clockwise
/// from east), rad.
#[must_use]
pub fn heading_from_yaw_rad(yaw_rad: f32) -> f32 {
    wrap_two_pi(core::f32::consts::FRAC_PI_2 - yaw_rad)
}

/// ENU yaw (counter-clockwise from east, `[−π, π)`) from a compass heading (clockwise
/// from north), rad.
#[must_use]
pub fn yaw_from_heading_rad(heading_rad: f32) -> f32 {
    wrap_pi(core::f32::consts::FRAC_PI_2 - heading_rad)
}

/// An ENU vector (east, north, up) as NED (north, east, down).
#[must_use]
pub fn enu_to_ned(v_enu: &Vector3<f32>) -> Vector3<f32> {
    Vector3::new(v_enu.y, v_enu.x, -v_enu.z)
}

/// A NED vector (north, east, down) as ENU (east, north, up).
#[must_use]
pub fn ned_to_enu(v_ned: &Vector3<f32>) -> Vector3<f32> {
    // The ENU↔NED swap is its own inverse.
    enu_to_ned(v_ned)
}

/// The rotation taking ENU vectors to NED: half a turn about (east + north)/√2.
#[must_use]
pub fn q_ned_enu() -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0))
}

/// An attitude body → ENU (`q_nb`) as body → NED. The body frame is not changed.
#[must_use]
pub fn q_nb_enu_to_ned(q_nb_enu: &UnitQuaternion<f32>) -> UnitQuaternion<f32> {
    q_ned_enu() * q_nb_enu
}

/// An attitude body → NED as body → ENU (`q_nb`). The body frame is not changed.
#[must_use]
pub fn q_nb_ned_to_enu(q_nb_ned: &UnitQuaternion<f32>) -> UnitQuaternion<f32> {
    // The ENU↔NED rotation is a half turn, so it is its own inverse.
    q_ned_enu() * q_nb_ned
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn rx(a: f32) -> Matrix3<f32> {
        let (s, c) = (a.sin(), a.cos());
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(a: f32) -> Matrix3<f32> {
        let (s, c) = (a.sin(), a.cos());
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }
    fn rz(a: f32) -> Matrix3<f32> {
        let (s, c) = (a.sin(), a.cos());
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    /// The quaternion agrees with the product of elementary rotation matrices written out
    /// independently, and the angles come back.
    #[test]
    fn euler_matches_rotation_matrices_and_round_trips() {
        for &(r, p, y) in &[
            (10.0_f32, 20.0_f32, 30.0_f32),
            (-170.0, 45.0, -100.0),
            (90.0, -80.0, 179.0),
            (0.0, 0.0, -45.0),
        ] {
            let e = Euler::from_degrees(r, p, y);
            let m = rz(e.yaw_rad) * ry(e.pitch_rad) * rx(e.roll_rad);
            let q = e.to_quaternion();
            let mq = q.to_rotation_matrix().into_inner();
            assert!((m - mq).abs().max() < 1e-5, "{r} {p} {y}: {m} vs {mq}");
            let back = Euler::from_quaternion(&q).to_degrees();
            for (a, b) in back.iter().zip([r, p, y]) {
                assert!((a - b).abs() < 2e-3, "{back:?} vs {r} {p} {y}");
            }
        }
    }

    #[test]
    fn signs_match_the_documented_accelerometer_readings() {
        // Specific force at rest is +g up in ENU; in body it is q⁻¹ · up.
        let up = Vector3::new(0.0, 0.0, G_MPS2);
        let roll = Euler::from_degrees(30.0, 0.0, 0.0).to_quaternion();
        assert!((roll.inverse() * up).y > 4.0, "positive roll reads +y");
        let pitch = Euler::from_degrees(0.0, 30.0, 0.0).to_quaternion();
        assert!((pitch.inverse() * up).x < -4.0, "positive pitch reads -x");
        // Yaw 0: body x east; yaw 90°: body x north.
        let yaw = Euler::from_degrees(0.0, 0.0, 90.0).to_quaternion();
        assert!(((yaw * Vector3::x()) - Vector3::y()).norm() < 1e-6);
    }

    #[test]
    fn through_gimbal_lock_is_finite() {
        for i in 0..=100 {
            let p = 85.0 + 0.1 * i as f32;
            let q = Euler::from_degrees(12.0, p, 34.0).to_quaternion();
            let e = Euler::from_quaternion(&q);
            assert!(e.roll_rad.is_finite() && e.pitch_rad.is_finite() && e.yaw_rad.is_finite());
            // Whatever the split of roll/yaw, the angles reproduce the rotation.
            assert!(e.to_quaternion().angle_to(&q) < 2e-3, "{p}: {e:?}");
        }
    }

    #[test]
    fn heading_and_yaw() {
        let d = |x: f32| x.to_radians();
        assert!((heading_from_yaw_rad(d(90.0)) - 0.0).abs() < 1e-6);
        assert!((heading_from_yaw_rad(0.0) - d(90.0)).abs() < 1e-6);
        assert!((heading_from_yaw_rad(d(180.0)) - d(270.0)).abs() < 1e-5);
        assert!((yaw_from_heading_rad(d(270.0)) - d(-180.0)).abs() < 1e-5);
        assert!((wrap_pi(d(190.0)) - d(-170.0)).abs() < 1e-5);
        assert!((wrap_pi(d(-190.0)) - d(170.0)).abs() < 1e-5);
        assert!(wrap_pi(PI) < PI);
        assert!((wrap_two_pi(d(-10.0)) - d(350.0)).abs() < 1e-5);
    }

    #[test]
    fn ned_conversion_agrees_with_a_matrix_written_out() {
        let m_ned_enu = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let q = q_ned_enu();
        assert!(
            (q.to_rotation_matrix().into_inner() - m_ned_enu)
                .abs()
                .max()
                < 1e-6
        );
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(enu_to_ned(&v), Vector3::new(2.0, 1.0, -3.0));
        assert_eq!(ned_to_enu(&enu_to_ned(&v)), v);
        let q_nb = Euler::from_degrees(5.0, -7.0, 40.0).to_quaternion();
        let q_ned = q_nb_enu_to_ned(&q_nb);
        let b = Vector3::new(0.3, -0.2, 0.9);
        assert!((q_ned * b - enu_to_ned(&(q_nb * b))).norm() < 1e-6);
        assert!(q_nb_ned_to_enu(&q_ned).angle_to(&q_nb) < 1e-3);
    }
}
