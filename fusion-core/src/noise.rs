//! Sensor noise parameters in SI units: what the Allan analysis measures, what the simulator
//! injects and what the Kalman filters are tuned from.
//!
//! The three numbers per axis are the usual Allan-deviation parameters (IEEE Std 952):
//! - **white noise density** `N`: the value of the −1/2-slope line at τ = 1 s
//!   (angle random walk for a gyro, velocity random walk for an accelerometer);
//! - **bias instability** `B`: the flat minimum of the curve divided by 0.664
//!   (√(2·ln 2 / π)), i.e. the flicker-noise coefficient, not the raw minimum;
//! - **random walk** `K`: the value of the +1/2-slope line at τ = 3 s
//!   (rate random walk for a gyro, acceleration random walk for an accelerometer).

/// Noise of one sensor triad, per body axis `[x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorNoise {
    /// White noise density `N`: rad/s/√Hz for a gyro, m/s²/√Hz for an accelerometer.
    pub noise_density: [f32; 3],
    /// Bias instability `B` (Allan floor / 0.664): rad/s or m/s².
    pub bias_instability: [f32; 3],
    /// Random walk `K`: rad/s²/√Hz (= rad/s/√s) or m/s³/√Hz (= m/s²/√s).
    pub random_walk: [f32; 3],
}

impl SensorNoise {
    /// The same parameters on every axis.
    #[must_use]
    pub const fn isotropic(noise_density: f32, bias_instability: f32, random_walk: f32) -> Self {
        Self {
            noise_density: [noise_density; 3],
            bias_instability: [bias_instability; 3],
            random_walk: [random_walk; 3],
        }
    }

    /// No noise at all.
    pub const ZERO: Self = Self::isotropic(0.0, 0.0, 0.0);
}

/// Noise of the accelerometer and gyroscope of one IMU.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ImuNoise {
    /// Gyroscope, rad/s units.
    pub gyro: SensorNoise,
    /// Accelerometer, m/s² units.
    pub accel: SensorNoise,
}

/// Degrees to radians, as `f32`.
const DEG: f32 = core::f32::consts::PI / 180.0;
/// Standard gravity, m/s².
pub const G_MPS2: f32 = 9.80665;

impl ImuNoise {
    /// ICM-20948 figures.
    ///
    /// The noise densities are the datasheet's (DS-000189 §3.1/§3.2: gyro 0.015 °/s/√Hz,
    /// accel 230 µg/√Hz). The datasheet gives no bias instability or random walk; the values
    /// here (gyro 10 °/h and 3e-5 rad/s²/√Hz, accel 40 µg and 1e-4 m/s³/√Hz) are typical of
    /// consumer MEMS IMUs of this class and are meant to be replaced by a measured
    /// `reckon allan --json` result.
    pub const DATASHEET: Self = Self {
        gyro: SensorNoise::isotropic(0.015 * DEG, 10.0 * DEG / 3600.0, 3.0e-5),
        accel: SensorNoise::isotropic(230e-6 * G_MPS2, 40e-6 * G_MPS2, 1.0e-4),
    };

    /// No noise (ideal sensor).
    pub const IDEAL: Self = Self {
        gyro: SensorNoise::ZERO,
        accel: SensorNoise::ZERO,
    };
}

impl Default for ImuNoise {
    /// [`ImuNoise::DATASHEET`].
    fn default() -> Self {
        Self::DATASHEET
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datasheet_densities_in_si() {
        let n = ImuNoise::DATASHEET;
        // 0.015 °/s/√Hz = 2.618e-4 rad/s/√Hz; 230 µg/√Hz = 2.2555e-3 m/s²/√Hz.
        assert!((n.gyro.noise_density[0] - 2.618e-4).abs() < 1e-7);
        assert!((n.accel.noise_density[2] - 2.2555e-3).abs() < 1e-7);
        assert_eq!(ImuNoise::default(), n);
    }
}
