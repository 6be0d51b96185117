//! Complementary filters: the lab's preset, reproduced exactly, and a proper filter set by a
//! time constant.
//!
//! **The lab's preset** ([`LabComplementary`]) is what the lab's script computed: the gyro is
//! integrated on its own, per axis ([`LabEulerIntegrator`]), and the output is a fixed blend
//! `0.98 · accelerometer + 0.02 · gyro` for roll and pitch, and the gyro alone for yaw. The
//! gyro angles are never corrected, so this is a weighted average rather than a filter: the
//! output carries 98 % of the accelerometer's noise and linear acceleration and 2 % of the
//! gyro's growing drift, and the blend depends on nothing but the sample count. (The lab's
//! script computed its accelerometer roll as `atan2(−a_y, √(a_x² + a_z²))`; here the
//! accelerometer angles are [`crate::tilt`]'s, in the crate's sign convention, so the gyro
//! and accelerometer roll agree in sign.)
//!
//! **The filter** ([`Complementary`]) integrates the gyro as a quaternion and pulls roll and
//! pitch towards the accelerometer's with a first-order low-pass of time constant `τ`:
//! `angle ← angle_gyro + (1 − α) · (angle_accel − angle_gyro)` with `α = τ / (τ + dt)`, so
//! the accelerometer dominates at periods longer than τ and the gyro at shorter ones, at any
//! sample rate. Yaw is the gyro's alone. The lab's "0.98" at a sample period `dt`
//! corresponds to `τ = 49 dt` ([`time_constant_for_gyro_weight`]).
//!
//! `f32` throughout.
//!
//! ```
//! use fusion_core::complementary::{Complementary, LabComplementary};
//! use nalgebra::Vector3;
//!
//! let accel = Vector3::new(0.0, 0.0, 9.80665); // level, still
//! let gyro = Vector3::new(0.001, 0.0, 0.0); // a small bias on x
//! let mut lab = LabComplementary::default();
//! let mut filter = Complementary::new(0.5);
//! for _ in 0..1000 {
//!     lab.update(&gyro, &accel, 0.01);
//!     filter.update(&gyro, &accel, 0.01);
//! }
//! // The lab's blend keeps 2 % of the integrated bias (0.01 rad); the filter about τ·bias.
//! assert!((lab.angles().roll_rad - 0.02 * 0.01).abs() < 1e-5);
//! assert!(filter.euler().roll_rad.abs() < 1e-3);
//! ```

use nalgebra::{UnitQuaternion, Vector3};

use crate::convention::{Euler, wrap_pi};
use crate::gyro_integration::{LabEulerIntegrator, integrate_body_rate};
use crate::tilt::roll_pitch_from_accel;

/// The lab's accelerometer weight for roll and pitch.
pub const LAB_ACCEL_WEIGHT: f32 = 0.98;

/// The lab's complementary blend (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LabComplementary {
    accel_weight: f32,
    gyro: LabEulerIntegrator,
    output: Euler,
}

impl Default for LabComplementary {
    /// The lab's preset: accelerometer weight 0.98, starting at zero angles.
    fn default() -> Self {
        Self::new(LAB_ACCEL_WEIGHT)
    }
}

impl LabComplementary {
    /// A blend with the given accelerometer weight for roll and pitch (dimensionless, 0..1).
    #[must_use]
    pub fn new(accel_weight: f32) -> Self {
        Self {
            accel_weight,
            gyro: LabEulerIntegrator::default(),
            output: Euler::default(),
        }
    }

    /// One step: gyro rad/s, accelerometer m/s² (body frame), period s. Returns the blended
    /// angles. Without a usable accelerometer sample ([`crate::tilt::MIN_ACCEL_MPS2`]) the
    /// gyro's angles are returned.
    pub fn update(
        &mut self,
        gyro_rad_s: &Vector3<f32>,
        accel_mps2: &Vector3<f32>,
        dt_s: f32,
    ) -> Euler {
        let g = self.gyro.update(gyro_rad_s, dt_s);
        let w = self.accel_weight;
        self.output = match roll_pitch_from_accel(accel_mps2) {
            Some(a) => Euler::new(
                w * a.roll_rad + (1.0 - w) * g.roll_rad,
                w * a.pitch_rad + (1.0 - w) * g.pitch_rad,
                g.yaw_rad,
            ),
            None => g,
        };
        self.output
    }

    /// The last output, rad.
    #[must_use]
    pub fn angles(&self) -> Euler {
        self.output
    }

    /// The gyro-only angles inside the blend, rad.
    #[must_use]
    pub fn gyro_angles(&self) -> Euler {
        self.gyro.angles()
    }
}

/// The time constant, s, of a first-order complementary filter whose gyro weight per sample
/// is `gyro_weight` at sample period `dt_s`: `τ = dt · w / (1 − w)`.
#[must_use]
pub fn time_constant_for_gyro_weight(gyro_weight: f32, dt_s: f32) -> f32 {
    dt_s * gyro_weight / (1.0 - gyro_weight)
}

/// Complementary filter with a time constant (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complementary {
    time_constant_s: f32,
    q_nb: UnitQuaternion<f32>,
    initialised: bool,
}

impl Complementary {
    /// A filter with time constant `time_constant_s` (s, > 0); it starts from the first usable
    /// accelerometer sample.
    #[must_use]
    pub fn new(time_constant_s: f32) -> Self {
        Self {
            time_constant_s,
            q_nb: UnitQuaternion::identity(),
            initialised: false,
        }
    }

    /// The time constant, s.
    #[must_use]
    pub fn time_constant_s(&self) -> f32 {
        self.time_constant_s
    }

    /// One step: gyro rad/s, accelerometer m/s² (body frame), period s. Non-finite gyro or
    /// period skips the gyro step; an unusable accelerometer skips the correction.
    pub fn update(
        &mut self,
        gyro_rad_s: &Vector3<f32>,
        accel_mps2: &Vector3<f32>,
        dt_s: f32,
    ) -> Euler {
        let accel = roll_pitch_from_accel(accel_mps2);
        if !self.initialised {
            if let Some(a) = accel {
                self.q_nb = a.to_quaternion();
                self.initialised = true;
            }
            return self.euler();
        }
        if gyro_rad_s.iter().all(|c| c.is_finite()) && dt_s.is_finite() && dt_s >= 0.0 {
            self.q_nb = integrate_body_rate(&self.q_nb, gyro_rad_s, dt_s);
        }
        if let Some(a) = accel {
            let dt = dt_s.max(0.0);
            let k = if self.time_constant_s > 0.0 {
                dt / (self.time_constant_s + dt)
            } else {
                1.0
            };
            let e = Euler::from_quaternion(&self.q_nb);
            let roll = e.roll_rad + k * wrap_pi(a.roll_rad - e.roll_rad);
            let pitch = e.pitch_rad + k * (a.pitch_rad - e.pitch_rad);
            self.q_nb = Euler::new(roll, pitch, e.yaw_rad).to_quaternion();
        }
        self.euler()
    }

    /// The attitude `q_nb`.
    #[must_use]
    pub fn quaternion(&self) -> UnitQuaternion<f32> {
        self.q_nb
    }

    /// The attitude as Euler angles, rad.
    #[must_use]
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.q_nb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convention::G_MPS2;

    fn reading(e: Euler) -> Vector3<f32> {
        e.to_quaternion().inverse() * Vector3::new(0.0, 0.0, G_MPS2)
    }

    /// The lab's arithmetic, written out for one step in degrees as their script does.
    #[test]
    fn lab_preset_reproduces_the_script_arithmetic() {
        let mut lab = LabComplementary::default();
        let accel = reading(Euler::from_degrees(10.0, -20.0, 0.0));
        let gyro = Vector3::new(
            5.0_f32.to_radians(),
            3.0_f32.to_radians(),
            90.0_f32.to_radians(),
        );
        let mut gyro_deg = [0.0_f32; 3];
        for _ in 0..10 {
            let out = lab.update(&gyro, &accel, 0.1).to_degrees();
            for (angle, rate) in gyro_deg.iter_mut().zip([5.0, 3.0, 90.0]) {
                *angle += rate * 0.1;
            }
            let roll = 0.98 * 10.0 + 0.02 * gyro_deg[0];
            let pitch = 0.98 * -20.0 + 0.02 * gyro_deg[1];
            assert!((out[0] - roll).abs() < 1e-3, "{out:?} vs {roll}");
            assert!((out[1] - pitch).abs() < 1e-3);
            assert!((out[2] - gyro_deg[2]).abs() < 1e-3);
        }
    }

    #[test]
    fn time_constant_sets_the_step_response_at_any_rate() {
        // Start level, then the accelerometer says 10° roll with a still gyro: the estimate
        // approaches it as 1 − exp(−t/τ), whatever the sample rate.
        for rate_hz in [10.0_f32, 100.0, 1000.0] {
            let dt = 1.0 / rate_hz;
            let mut f = Complementary::new(0.5);
            f.update(&Vector3::zeros(), &reading(Euler::default()), dt);
            let target = reading(Euler::from_degrees(10.0, 0.0, 0.0));
            for _ in 0..(0.5 * rate_hz) as usize {
                f.update(&Vector3::zeros(), &target, dt);
            }
            let roll = f.euler().roll_rad.to_degrees();
            let expected = 10.0 * (1.0 - (-1.0_f32).exp());
            // The discrete filter matches exp(-t/τ) to first order in dt/τ.
            assert!(
                (roll - expected).abs() < 0.15 + 10.0 * dt,
                "{rate_hz} Hz: {roll}"
            );
        }
        assert!((time_constant_for_gyro_weight(0.98, 0.01) - 0.49).abs() < 1e-5);
    }

    #[test]
    fn follows_a_gyro_rotation_and_keeps_yaw_from_the_gyro() {
        let mut f = Complementary::new(1.0);
        f.update(&Vector3::zeros(), &reading(Euler::default()), 0.01);
        // Yaw 90° in 1 s while level: the accelerometer agrees all the way.
        for _ in 0..100 {
            f.update(
                &Vector3::new(0.0, 0.0, core::f32::consts::FRAC_PI_2),
                &reading(Euler::default()),
                0.01,
            );
        }
        let e = f.euler().to_degrees();
        assert!((e[2] - 90.0).abs() < 1e-2 && e[0].abs() < 1e-3, "{e:?}");
    }
}
