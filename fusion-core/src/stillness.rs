//! Stationarity detection from a sliding window of accelerometer and gyroscope samples.
//!
//! The board is called still when, over the last `N` samples,
//! - the accelerometer magnitude stays near gravity (mean within
//!   [`StillnessSettings::accel_magnitude_tolerance_mps2`] of `g`) and the accelerometer
//!   vector barely varies (its standard deviation, the root of the summed per-axis
//!   variances, below [`StillnessSettings::accel_std_max_mps2`]: unlike the magnitude's, it
//!   also sees horizontal accelerations), and
//! - the gyro energy is small: the RMS of `|ω − b|`, with `b` the gyro bias given by
//!   [`StillnessDetector::set_gyro_bias_rad_s`], is below
//!   [`StillnessSettings::gyro_rms_max_rad_s`].
//!
//! What no window of accelerometer samples can see is a *steady* acceleration (or gliding
//! at constant velocity): it looks like a tilted board at rest. Only a change within the
//! window shows; a zero-velocity detector that must tell them apart needs the attitude or a
//! velocity estimate as well. The gyro threshold assumes a gyro whose bias is known
//! ([`StillnessDetector::set_gyro_bias_rad_s`]); for a raw ICM-20948 (turn-on bias up to
//! ±5 °/s) raise [`StillnessSettings::gyro_rms_max_rad_s`] to about 0.15 rad/s.
//!
//! The statistics themselves ([`WindowStats`]) are public so other detectors (zero-velocity
//! updates, calibration) can reuse them with their own thresholds.
//!
//! The window keeps running sums, recomputed exactly from the stored samples once per window
//! length so `f32` rounding never accumulates; memory is `24 · N` bytes, no allocation.
//!
//! ```
//! use fusion_core::stillness::{StillnessDetector, StillnessSettings};
//! use nalgebra::Vector3;
//!
//! let mut still = StillnessDetector::<50>::new(StillnessSettings::default());
//! for _ in 0..50 {
//!     still.update(&Vector3::new(0.001, 0.0, 0.0), &Vector3::new(0.0, 0.0, 9.80665));
//! }
//! assert!(still.is_still());
//! // A 20 °/s turn is not.
//! for _ in 0..50 {
//!     still.update(&Vector3::new(0.0, 0.0, 0.35), &Vector3::new(0.0, 0.0, 9.80665));
//! }
//! assert!(!still.is_still());
//! ```

use nalgebra::Vector3;

use crate::convention::G_MPS2;

/// Thresholds of the detector, in physical units. See [`Default`] for the values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StillnessSettings {
    /// Largest distance of the window's mean accelerometer magnitude from gravity, m/s².
    /// Default 0.5 (≈ 0.05 g, room for an uncalibrated accelerometer's scale and bias).
    pub accel_magnitude_tolerance_mps2: f32,
    /// Largest standard deviation of the accelerometer vector over the window (root of the
    /// summed per-axis variances), m/s². Default 0.08 (the ICM-20948's noise at 225 Hz with
    /// the 50 Hz filter gives ≈ 0.045).
    pub accel_std_max_mps2: f32,
    /// Largest RMS of the bias-corrected gyro over the window, rad/s. Default 0.02
    /// (≈ 1.1 °/s; the ICM-20948's noise is ≈ 0.1 °/s RMS at 50 Hz bandwidth).
    pub gyro_rms_max_rad_s: f32,
    /// Gravity, m/s². Default 9.80665.
    pub gravity_mps2: f32,
}

impl Default for StillnessSettings {
    /// `accel_magnitude_tolerance_mps2` 0.5, `accel_std_max_mps2` 0.08, `gyro_rms_max_rad_s`
    /// 0.02, `gravity_mps2` 9.80665.
    fn default() -> Self {
        Self {
            accel_magnitude_tolerance_mps2: 0.5,
            accel_std_max_mps2: 0.08,
            gyro_rms_max_rad_s: 0.02,
            gravity_mps2: G_MPS2,
        }
    }
}

/// Statistics of the current window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WindowStats {
    /// Samples in the window (≤ N).
    pub count: usize,
    /// Mean accelerometer vector, m/s², body frame.
    pub accel_mean_mps2: Vector3<f32>,
    /// Mean accelerometer magnitude, m/s².
    pub accel_magnitude_mean_mps2: f32,
    /// Standard deviation of the accelerometer vector (root of the summed per-axis
    /// variances), m/s².
    pub accel_std_mps2: f32,
    /// Mean gyro vector, rad/s, body frame (raw, bias not removed).
    pub gyro_mean_rad_s: Vector3<f32>,
    /// RMS of `|ω − b|` with the detector's gyro bias `b`, rad/s.
    pub gyro_rms_rad_s: f32,
}

/// Running sums over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sums {
    accel: Vector3<f32>,
    accel_norm: f32,
    accel_norm2: f32,
    gyro: Vector3<f32>,
    gyro2: Vector3<f32>,
}

impl Sums {
    fn add(&mut self, gyro: &Vector3<f32>, accel: &Vector3<f32>, sign: f32) {
        let n2 = accel.norm_squared();
        self.accel += accel * sign;
        self.accel_norm += libm::sqrtf(n2) * sign;
        self.accel_norm2 += n2 * sign;
        self.gyro += gyro * sign;
        self.gyro2 += gyro.component_mul(gyro) * sign;
    }
}

/// Sliding-window stillness detector over `N` samples (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct StillnessDetector<const N: usize> {
    settings: StillnessSettings,
    gyro_bias_rad_s: Vector3<f32>,
    gyro: [Vector3<f32>; N],
    accel: [Vector3<f32>; N],
    next: usize,
    count: usize,
    sums: Sums,
}

impl<const N: usize> StillnessDetector<N> {
    /// An empty detector. `N` (> 0, checked at compile time) is the window length in
    /// samples, e.g. 0.25 s worth.
    #[must_use]
    pub fn new(settings: StillnessSettings) -> Self {
        const { assert!(N > 0, "the stillness window needs at least one sample") };
        Self {
            settings,
            gyro_bias_rad_s: Vector3::zeros(),
            gyro: [Vector3::zeros(); N],
            accel: [Vector3::zeros(); N],
            next: 0,
            count: 0,
            sums: Sums::default(),
        }
    }

    /// The gyro bias, rad/s, subtracted before the gyro energy is measured (e.g. from
    /// [`crate::calibration::StillAverager`] or [`crate::ahrs::Ahrs::gyro_bias_rad_s`]).
    pub fn set_gyro_bias_rad_s(&mut self, bias_rad_s: Vector3<f32>) {
        self.gyro_bias_rad_s = bias_rad_s;
    }

    /// Adds a sample (gyro rad/s, accelerometer m/s², body frame) and returns whether the
    /// board is still. Non-finite samples are not added and make the answer `false` for
    /// this call.
    pub fn update(&mut self, gyro_rad_s: &Vector3<f32>, accel_mps2: &Vector3<f32>) -> bool {
        let finite = gyro_rad_s
            .iter()
            .chain(accel_mps2.iter())
            .all(|c| c.is_finite());
        if !finite {
            return false;
        }
        if self.count == N {
            let (g, a) = (self.gyro[self.next], self.accel[self.next]);
            self.sums.add(&g, &a, -1.0);
        } else {
            self.count += 1;
        }
        self.gyro[self.next] = *gyro_rad_s;
        self.accel[self.next] = *accel_mps2;
        self.sums.add(gyro_rad_s, accel_mps2, 1.0);
        self.next += 1;
        if self.next == N {
            self.next = 0;
            // Once per window: exact sums again, so rounding cannot build up.
            let mut exact = Sums::default();
            for (g, a) in self.gyro.iter().zip(&self.accel) {
                exact.add(g, a, 1.0);
            }
            self.sums = exact;
        }
        self.is_still()
    }

    /// Whether the window is full and passes every threshold.
    #[must_use]
    pub fn is_still(&self) -> bool {
        if self.count < N {
            return false;
        }
        let s = self.stats();
        let st = &self.settings;
        (s.accel_magnitude_mean_mps2 - st.gravity_mps2).abs() <= st.accel_magnitude_tolerance_mps2
            && s.accel_std_mps2 <= st.accel_std_max_mps2
            && s.gyro_rms_rad_s <= st.gyro_rms_max_rad_s
    }

    /// The statistics of the samples in the window (zeros when empty).
    #[must_use]
    pub fn stats(&self) -> WindowStats {
        if self.count == 0 {
            return WindowStats::default();
        }
        let n = self.count as f32;
        let s = &self.sums;
        let mean_norm = s.accel_norm / n;
        let accel_mean = s.accel / n;
        // trace(cov a) = E|a|² − |E a|².
        let var = (s.accel_norm2 / n - accel_mean.norm_squared()).max(0.0);
        let gyro_mean = s.gyro / n;
        // E|ω − b|² = Σ_i (E ω_i² − 2 b_i E ω_i + b_i²).
        let b = &self.gyro_bias_rad_s;
        let energy = (s.gyro2 / n - gyro_mean.component_mul(b) * 2.0 + b.component_mul(b)).sum();
        WindowStats {
            count: self.count,
            accel_mean_mps2: accel_mean,
            accel_magnitude_mean_mps2: mean_norm,
            accel_std_mps2: libm::sqrtf(var),
            gyro_mean_rad_s: gyro_mean,
            gyro_rms_rad_s: libm::sqrtf(energy.max(0.0)),
        }
    }

    /// Empties the window (the settings and gyro bias are kept).
    pub fn clear(&mut self) {
        self.next = 0;
        self.count = 0;
        self.sums = Sums::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Vector3<f32> = Vector3::new(0.0, 0.0, G_MPS2);

    #[test]
    fn stats_match_a_direct_computation() {
        let mut d = StillnessDetector::<8>::new(StillnessSettings::default());
        let samples: [(Vector3<f32>, Vector3<f32>); 11] = core::array::from_fn(|i| {
            let f = i as f32;
            (
                Vector3::new(0.01 * f, -0.02, 0.003 * f * f),
                Vector3::new(0.1 * f, 0.2, 9.7 + 0.01 * f),
            )
        });
        for (g, a) in &samples {
            d.update(g, a);
        }
        let last = &samples[3..];
        let n = last.len() as f32;
        let mean_norm = last.iter().map(|(_, a)| a.norm()).sum::<f32>() / n;
        let mean_a = last.iter().map(|(_, a)| *a).sum::<Vector3<f32>>() / n;
        let std_vec = (last
            .iter()
            .map(|(_, a)| (a - mean_a).norm_squared())
            .sum::<f32>()
            / n)
            .sqrt();
        let rms = (last.iter().map(|(g, _)| g.norm_squared()).sum::<f32>() / n).sqrt();
        let mean_g = last.iter().map(|(g, _)| *g).sum::<Vector3<f32>>() / n;
        let s = d.stats();
        assert_eq!(s.count, 8);
        assert!((s.accel_mean_mps2 - mean_a).norm() < 1e-5, "{s:?}");
        assert!((s.gyro_mean_rad_s - mean_g).norm() < 1e-6, "{s:?}");
        assert!((s.accel_magnitude_mean_mps2 - mean_norm).abs() < 1e-4);
        assert!((s.accel_std_mps2 - std_vec).abs() < 1e-3);
        assert!((s.gyro_rms_rad_s - rms).abs() < 1e-5);
        d.set_gyro_bias_rad_s(Vector3::new(0.0, -0.02, 0.0));
        let rms_b = (last
            .iter()
            .map(|(g, _)| (g - Vector3::new(0.0, -0.02, 0.0)).norm_squared())
            .sum::<f32>()
            / n)
            .sqrt();
        assert!((d.stats().gyro_rms_rad_s - rms_b).abs() < 1e-5);
    }

    #[test]
    fn thresholds_in_physical_units() {
        let mut d = StillnessDetector::<20>::new(StillnessSettings::default());
        for _ in 0..19 {
            assert!(!d.update(&Vector3::zeros(), &G), "window not full yet");
        }
        assert!(d.update(&Vector3::zeros(), &G));
        // A constant 0.03 rad/s rotation (above 0.02) is motion, unless it is the bias.
        for _ in 0..20 {
            d.update(&Vector3::new(0.0, 0.0, 0.03), &G);
        }
        assert!(!d.is_still());
        d.set_gyro_bias_rad_s(Vector3::new(0.0, 0.0, 0.03));
        assert!(d.is_still());
        // Vibration: ±0.3 m/s² alternating on z.
        for i in 0..20 {
            let s = if i % 2 == 0 { 0.3 } else { -0.3 };
            d.update(
                &Vector3::new(0.0, 0.0, 0.03),
                &(G + Vector3::new(0.0, 0.0, s)),
            );
        }
        assert!(!d.is_still());
        // A horizontal shake (±0.1 m/s² on x) barely changes |a| but is not still.
        for i in 0..20 {
            let s = if i % 2 == 0 { 0.1 } else { -0.1 };
            d.update(
                &Vector3::new(0.0, 0.0, 0.03),
                &(G + Vector3::new(s, 0.0, 0.0)),
            );
        }
        assert!(d.stats().accel_magnitude_mean_mps2 - G_MPS2 < 1e-3);
        assert!(!d.is_still());
        // Upside down is still, too: only the magnitude counts.
        for _ in 0..20 {
            d.update(&Vector3::new(0.0, 0.0, 0.03), &(-G));
        }
        assert!(d.is_still());
        assert!(!d.update(&Vector3::new(f32::NAN, 0.0, 0.0), &G));
        assert!(d.is_still(), "a NaN sample is not added");
        d.clear();
        assert!(!d.is_still());
    }

    #[test]
    fn long_runs_do_not_drift() {
        let mut d = StillnessDetector::<16>::new(StillnessSettings::default());
        for i in 0..100_000 {
            let f = (i % 7) as f32 * 0.001;
            d.update(&Vector3::new(f, -f, 0.0), &(G + Vector3::new(f, 0.0, -f)));
        }
        let s = d.stats();
        assert!(s.accel_std_mps2 < 0.01);
        assert!(s.gyro_rms_rad_s < 0.01);
    }
}
