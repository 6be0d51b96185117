//! Allan deviation: overlapping, non-overlapping and modified Allan deviation and time
//! deviation, confidence intervals from equivalent degrees of freedom, power-law noise
//! identification, and the IMU noise parameters read off the curve.
//!
//! Everything here is allocation-free and computes in `f64`:
//! - [`deviation`]: the deviations of a phase series held in a slice (the batch form; a
//!   program with a heap keeps the series in a `Vec` and calls these), with
//!   [`phase::freq_to_phase_in_place`] to integrate rate samples into phase first;
//! - [`streaming::StreamingAllan`]: the overlapping Allan deviation at octave taus, updated
//!   one sample at a time in fixed memory, for a device computing it during a long capture;
//! - [`taus`]: the `octave`, `decade` and `all` tau sets;
//! - [`edf`] and [`ci`]: Greenhall's equivalent degrees of freedom and the χ² confidence
//!   interval they give;
//! - [`noise_id`]: the noise type at each tau from the lag-1 autocorrelation;
//! - [`identify`]: white noise `N`, bias instability `B` and random walk `K` from a curve.
//!
//! # Conventions
//! The numbers are those of `allantools` (`oadev(data, rate, data_type='freq')`) and of
//! NIST SP 1065: rate-type ("fractional frequency") samples `y` at `rate_hz` become phase
//! `x = [0, cumsum(y − mean y) / rate_hz]` (N + 1 points for N samples); the deviation at
//! averaging factor `m` (τ = m / `rate_hz`) is in the units of `y` (rad/s for a gyro, m/s² for
//! an accelerometer), and the number of terms is `N_phase − 2m` for the overlapping Allan
//! deviation. The [`Point`] type carries both.
//!
//! ```
//! use fusion_core::allan::{Statistic, phase, taus::TauSet};
//!
//! // White rate noise of 0.01 rad/s/√Hz sampled at 100 Hz has σ(τ) = 0.01/√τ.
//! let rate_hz = 100.0;
//! let mut seed = 1_u64;
//! let mut samples: Vec<f64> = (0..20_000)
//!     .map(|_| {
//!         // Uniform noise from a small LCG, scaled to 0.01·√100 rad/s rms.
//!         seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!         ((seed >> 11) as f64 / (1_u64 << 53) as f64 - 0.5) * 12f64.sqrt() * 0.1
//!     })
//!     .collect();
//! samples.push(0.0); // room for the extra phase point
//! phase::freq_to_phase_in_place(&mut samples, rate_hz);
//! let curve: Vec<_> = TauSet::Octave
//!     .factors(samples.len())
//!     .filter_map(|m| Statistic::Oadev.point(&samples, rate_hz, m))
//!     .collect();
//! let at_1s = curve.iter().find(|p| p.tau_s == 1.28).unwrap();
//! assert!((at_1s.dev * at_1s.tau_s.sqrt() - 0.01).abs() < 0.001);
//! ```

pub mod ci;
pub mod deviation;
pub mod edf;
pub mod identify;
pub mod noise_id;
pub mod phase;
pub mod streaming;
pub mod taus;

pub use deviation::Statistic;
pub use identify::{NoiseFit, Quality};
pub use noise_id::NoiseType;
pub use streaming::StreamingAllan;

/// One point of a deviation curve.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Point {
    /// Averaging factor `m`: τ = m / rate.
    pub m: usize,
    /// Averaging time τ, s.
    pub tau_s: f64,
    /// The deviation at τ, in the units of the rate samples (rad/s, m/s², ...), or of the
    /// phase for the time deviation.
    pub dev: f64,
    /// Number of terms in the sum.
    pub n_terms: usize,
}
