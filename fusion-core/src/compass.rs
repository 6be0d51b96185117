//! Tilt-compensated compass heading from one accelerometer and one magnetometer sample.
//!
//! At rest the accelerometer points up and the magnetometer along the local field, which
//! points north and (in the northern hemisphere) down. In the body frame,
//! `east = m × up` and `north = up × east`, both horizontal whatever the tilt, so the
//! heading of body x is `atan2(east_x, north_x)` — no Euler angles, no small-angle
//! assumption, valid at any tilt except with body x vertical.
//!
//! The magnetometer must be hard/soft-iron corrected first ([`crate::mag_calibration`]). The
//! declination `δ` (degrees east of true north, from a geomagnetic model such as the WMM for
//! your place) turns the magnetic heading into a true one: `true = magnetic + δ`.
//!
//! Headings are clockwise from north in `[0, 2π)` (see [`crate::convention`]); `f32`.
//!
//! ```
//! use fusion_core::compass::Compass;
//! use nalgebra::Vector3;
//!
//! // Level, body x pointing magnetic north, 3° east declination.
//! let compass = Compass::new(3.0);
//! let accel = Vector3::new(0.0, 0.0, 9.80665);
//! let mag = Vector3::new(20.0, 0.0, -40.0);
//! let heading = compass.heading_rad(&accel, &mag).unwrap();
//! assert!((heading.to_degrees() - 3.0).abs() < 1e-4);
//! ```

use nalgebra::Vector3;

use crate::convention::{wrap_two_pi, yaw_from_heading_rad};

/// Tilt-compensated magnetic heading of body x, rad in `[0, 2π)` clockwise from magnetic
/// north; accelerometer m/s² and magnetometer µT (any unit), body frame.
///
/// `None` when either vector is zero or not finite, when the field is parallel to gravity
/// (at a magnetic pole), or when body x is vertical (no heading to give).
#[must_use]
pub fn magnetic_heading_rad(accel_mps2: &Vector3<f32>, mag: &Vector3<f32>) -> Option<f32> {
    let a2 = accel_mps2.norm_squared();
    let m2 = mag.norm_squared();
    if !(a2.is_finite() && m2.is_finite()) || a2 == 0.0 || m2 == 0.0 {
        return None;
    }
    let up = accel_mps2 / libm::sqrtf(a2);
    let east = mag.cross(&up);
    let east2 = east.norm_squared();
    if east2 <= 1e-6 * m2 {
        return None;
    }
    let east = east / libm::sqrtf(east2);
    let north = up.cross(&east);
    if east.x * east.x + north.x * north.x < 1e-8 {
        return None;
    }
    Some(wrap_two_pi(libm::atan2f(east.x, north.x)))
}

/// A compass: tilt-compensated heading with a declination.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Compass {
    /// Magnetic declination, degrees, positive when magnetic north is east of true north.
    pub declination_deg: f32,
}

impl Compass {
    /// A compass with the given declination, degrees east.
    #[must_use]
    pub const fn new(declination_deg: f32) -> Self {
        Self { declination_deg }
    }

    /// True heading of body x, rad in `[0, 2π)` clockwise from true north. See
    /// [`magnetic_heading_rad`] for the inputs and when it is `None`.
    #[must_use]
    pub fn heading_rad(&self, accel_mps2: &Vector3<f32>, mag: &Vector3<f32>) -> Option<f32> {
        magnetic_heading_rad(accel_mps2, mag)
            .map(|h| wrap_two_pi(h + self.declination_deg.to_radians()))
    }

    /// True heading as an ENU yaw (counter-clockwise from east, `[−π, π)`), rad.
    #[must_use]
    pub fn yaw_rad(&self, accel_mps2: &Vector3<f32>, mag: &Vector3<f32>) -> Option<f32> {
        self.heading_rad(accel_mps2, mag).map(yaw_from_heading_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convention::{Euler, G_MPS2, heading_from_yaw_rad};

    /// Earth's field at a mid-northern latitude in ENU, µT: north and down (dip ~62°).
    const FIELD_ENU: [f32; 3] = [0.0, 21.0, -40.0];

    #[test]
    fn heading_is_right_at_any_tilt() {
        let field = Vector3::from(FIELD_ENU);
        for yaw in (-180..180).step_by(23) {
            for (roll, pitch) in [
                (0.0, 0.0),
                (30.0, 0.0),
                (0.0, -40.0),
                (-25.0, 35.0),
                (170.0, 10.0),
            ] {
                let q = Euler::from_degrees(roll, pitch, yaw as f32).to_quaternion();
                let accel = q.inverse() * Vector3::new(0.0, 0.0, G_MPS2);
                let mag = q.inverse() * field;
                let h = magnetic_heading_rad(&accel, &mag).unwrap();
                // Independent truth: where body x points, projected on the horizontal.
                let x = q * Vector3::x();
                let expected = wrap_two_pi(libm::atan2f(x.x, x.y));
                let err = crate::convention::wrap_pi(h - expected).abs();
                assert!(err < 1e-4, "{roll} {pitch} {yaw}: {h} vs {expected}");
                let from_yaw = heading_from_yaw_rad((yaw as f32).to_radians());
                if pitch == 0.0 && roll == 0.0 {
                    assert!(crate::convention::wrap_pi(h - from_yaw).abs() < 1e-4);
                }
            }
        }
    }

    #[test]
    fn declination_and_degenerate_cases() {
        let c = Compass::new(-10.0);
        let level = Vector3::new(0.0, 0.0, G_MPS2);
        // Body x magnetic north -> true heading 350°.
        let h = c
            .heading_rad(&level, &Vector3::new(21.0, 0.0, -40.0))
            .unwrap();
        assert!((h.to_degrees() - 350.0).abs() < 1e-3);
        let yaw = c.yaw_rad(&level, &Vector3::new(21.0, 0.0, -40.0)).unwrap();
        assert!((yaw.to_degrees() - 100.0).abs() < 1e-3);
        assert_eq!(c.heading_rad(&level, &Vector3::zeros()), None);
        assert_eq!(
            c.heading_rad(&Vector3::zeros(), &Vector3::new(1.0, 0.0, 0.0)),
            None
        );
        assert_eq!(c.heading_rad(&level, &Vector3::new(0.0, 0.0, -40.0)), None);
        assert_eq!(
            c.heading_rad(&level, &Vector3::new(f32::NAN, 0.0, -40.0)),
            None
        );
        // Body x vertical.
        assert_eq!(
            c.heading_rad(
                &Vector3::new(G_MPS2, 0.0, 0.0),
                &Vector3::new(-40.0, 21.0, 0.0)
            ),
            None
        );
    }
}
