//! A running white-noise estimate of all six IMU axes, for `reckon record`'s progress line
//! during a stationary capture.
//!
//! Each axis feeds a [`StreamingAllan`] (octave taus up to [`LIVE_HISTORY`]/2 samples, 32 KiB
//! per axis); [`LiveNoise::estimate`] fits the current curves with the same method as the
//! full analysis (`N` read at τ = 1 s on the −1/2 line).
//!
//! ```
//! use reckon::allan::LiveNoise;
//!
//! let mut live = LiveNoise::new(100.0);
//! let mut seed = 1_u64;
//! for _ in 0..5000 {
//!     let mut noise = || {
//!         seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!         ((seed >> 11) as f64 / (1_u64 << 53) as f64 - 0.5) * 12f64.sqrt()
//!     };
//!     // 1e-3 rad/s/√Hz and 2e-3 m/s²/√Hz white noise at 100 Hz (σ = N·√rate).
//!     live.push([1e-2 * noise(), 1e-2 * noise(), 1e-2 * noise()],
//!               [2e-2 * noise(), 2e-2 * noise(), 9.81 + 2e-2 * noise()]);
//! }
//! let est = live.estimate();
//! let gx = est.gyro_rad_s_sqrt_hz[0].unwrap();
//! assert!((gx / 1e-3 - 1.0).abs() < 0.15, "{gx}");
//! println!("{}", est.summary());
//! ```

use fusion_core::allan::identify::{FitPoint, fit};
use fusion_core::allan::{NoiseType, Statistic, StreamingAllan};
use host_sim::trace::{G_MPS2, ImuSample};

/// Samples of history per axis (octave taus up to half of it).
pub const LIVE_HISTORY: usize = 4096;

/// Streaming Allan deviation of the six IMU axes.
#[derive(Debug, Clone)]
pub struct LiveNoise {
    axes: Vec<StreamingAllan<LIVE_HISTORY>>,
}

/// The white noise of each axis, `None` while its curve has no −1/2 region yet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveEstimate {
    /// Samples so far.
    pub samples: u64,
    /// Gyro white noise (angle random walk), rad/s/√Hz, x y z.
    pub gyro_rad_s_sqrt_hz: [Option<f64>; 3],
    /// Accelerometer white noise (velocity random walk), m/s²/√Hz, x y z.
    pub accel_mps2_sqrt_hz: [Option<f64>; 3],
}

impl LiveNoise {
    /// Empty, for samples at `rate_hz`.
    #[must_use]
    pub fn new(rate_hz: f64) -> Self {
        Self {
            axes: (0..6).map(|_| StreamingAllan::new(rate_hz)).collect(),
        }
    }

    /// Adds one sample: gyro rad/s and accelerometer m/s², body frame.
    pub fn push(&mut self, gyro_rad_s: [f64; 3], accel_mps2: [f64; 3]) {
        for (axis, v) in self
            .axes
            .iter_mut()
            .zip(gyro_rad_s.iter().chain(&accel_mps2))
        {
            axis.push(*v);
        }
    }

    /// Adds one trace sample.
    pub fn push_sample(&mut self, s: &ImuSample) {
        self.push(s.gyro_rad_s, s.accel_mps2);
    }

    /// Samples so far.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.axes[0].len()
    }

    /// The current estimate.
    #[must_use]
    pub fn estimate(&self) -> LiveEstimate {
        let white = |axis: &StreamingAllan<LIVE_HISTORY>| {
            let points: Vec<FitPoint> = axis
                .points()
                .map(|p| FitPoint {
                    tau_s: p.tau_s,
                    dev: p.dev,
                    edf: Statistic::Oadev
                        .edf(NoiseType::WhiteFrequency, p.m, axis.phase_len())
                        .unwrap_or(p.n_terms as f64),
                })
                .collect();
            let f = fit(&points)?;
            f.white_noise_tau_s.map(|_| f.white_noise)
        };
        let mut e = LiveEstimate {
            samples: self.samples(),
            gyro_rad_s_sqrt_hz: [None; 3],
            accel_mps2_sqrt_hz: [None; 3],
        };
        for i in 0..3 {
            e.gyro_rad_s_sqrt_hz[i] = white(&self.axes[i]);
            e.accel_mps2_sqrt_hz[i] = white(&self.axes[3 + i]);
        }
        e
    }
}

impl LiveEstimate {
    /// Gyro white noise in °/√h.
    #[must_use]
    pub fn gyro_deg_sqrt_h(&self) -> [Option<f64>; 3] {
        self.gyro_rad_s_sqrt_hz
            .map(|v| v.map(|n| n.to_degrees() * 60.0))
    }

    /// Accelerometer white noise in µg/√Hz.
    #[must_use]
    pub fn accel_ug_sqrt_hz(&self) -> [Option<f64>; 3] {
        self.accel_mps2_sqrt_hz.map(|v| v.map(|n| n / G_MPS2 * 1e6))
    }

    /// One line for a progress bar: `ARW 0.21 0.19 0.25 °/√h  VRW 230 228 241 µg/√Hz`.
    #[must_use]
    pub fn summary(&self) -> String {
        let fmt = |v: [Option<f64>; 3]| {
            v.map(|x| x.map_or_else(|| "…".to_owned(), super::table::sig3))
                .join(" ")
        };
        format!(
            "ARW {} °/√h  VRW {} µg/√Hz",
            fmt(self.gyro_deg_sqrt_h()),
            fmt(self.accel_ug_sqrt_hz())
        )
    }
}
