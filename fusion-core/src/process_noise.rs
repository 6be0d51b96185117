//! Process-noise matrices from physical noise densities and the sample period.
//!
//! A filter tuned with a density (e.g. an accelerometer's white noise `N` in m/s²/√Hz, the
//! value an Allan deviation reads at τ = 1 s) keeps the same behaviour at any sample rate,
//! because the discrete `Q` of each step is the integral of the continuous noise over that
//! step's `dt`. A constant `Q` per step (as in the lab's models) means more noise per second
//! at a higher rate.
//!
//! Conventions: a white noise of density `N` has power spectral density `N²` and variance
//! `N²·dt` once integrated over `dt`; a random walk of density `K` (units/s/√Hz) grows by
//! variance `K²·dt`. Every function takes the step `dt_s` first, then the noise (so a swap
//! reads wrong at the call), and is exact for a constant `dt` (Van Loan's integral, checked
//! against `scipy.linalg.expm` in `fusion-core/tests/kalman_filterpy.rs`).
//!
//! ```
//! use fusion_core::process_noise::position_velocity_bias;
//!
//! // 230 µg/√Hz of white acceleration noise, 1e-4 m/s³/√Hz of bias random walk, 100 Hz.
//! let q = position_velocity_bias(0.01_f64, 2.2555e-3, 1.0e-4);
//! assert!((q[(1, 1)] - 2.2555e-3_f64.powi(2) * 0.01).abs() < 1e-12);
//! assert_eq!(q, q.transpose());
//! ```

use nalgebra::{Matrix2, Matrix3, RealField};

fn c<T: RealField + Copy>(v: f64) -> T {
    nalgebra::convert(v)
}

/// Variance added in `dt_s` by a random walk of density `density` (units/s/√Hz): `K²·dt`.
#[must_use]
pub fn random_walk<T: RealField + Copy>(dt_s: T, density: T) -> T {
    density * density * dt_s
}

/// Continuous white-noise acceleration on a `[p, v]` state (Bar-Shalom's CWNA model), for an
/// acceleration noise of density `accel_density` (m/s²/√Hz):
/// `N²·[[dt³/3, dt²/2], [dt²/2, dt]]`.
#[must_use]
pub fn white_noise_acceleration<T: RealField + Copy>(dt_s: T, accel_density: T) -> Matrix2<T> {
    let q = accel_density * accel_density;
    let dt = dt_s;
    let dt2 = dt * dt;
    Matrix2::new(dt2 * dt / c(3.0), dt2 / c(2.0), dt2 / c(2.0), dt) * q
}

/// Discrete (piecewise-constant) white-noise acceleration on `[p, v]` with acceleration
/// variance `variance` (m²/s⁴) held over each step: `σ²·G Gᵀ`, `G = [dt²/2, dt]ᵀ`.
/// filterpy's `Q_discrete_white_noise(dim=2, dt, var)`.
#[must_use]
pub fn discrete_white_noise_2<T: RealField + Copy>(dt_s: T, variance: T) -> Matrix2<T> {
    let g0 = dt_s * dt_s / c(2.0);
    let g1 = dt_s;
    Matrix2::new(g0 * g0, g0 * g1, g1 * g0, g1 * g1) * variance
}

/// Discrete white-noise model on `[p, v, a]` with variance `variance` per step:
/// `σ²·G Gᵀ`, `G = [dt²/2, dt, 1]ᵀ`. filterpy's `Q_discrete_white_noise(dim=3, dt, var)`.
#[must_use]
pub fn discrete_white_noise_3<T: RealField + Copy>(dt_s: T, variance: T) -> Matrix3<T> {
    let g = nalgebra::Vector3::new(dt_s * dt_s / c(2.0), dt_s, T::one());
    g * g.transpose() * variance
}

/// Continuous white jerk on `[p, v, a]` with spectral density `jerk_psd` ((m/s³)²/Hz):
/// filterpy's `Q_continuous_white_noise(dim=3, dt, spectral_density)`.
#[must_use]
pub fn white_noise_jerk<T: RealField + Copy>(dt_s: T, jerk_psd: T) -> Matrix3<T> {
    let dt = dt_s;
    let dt2 = dt * dt;
    let dt3 = dt2 * dt;
    Matrix3::new(
        dt3 * dt2 / c(20.0),
        dt2 * dt2 / c(8.0),
        dt3 / c(6.0),
        dt2 * dt2 / c(8.0),
        dt3 / c(3.0),
        dt2 / c(2.0),
        dt3 / c(6.0),
        dt2 / c(2.0),
        dt,
    ) * jerk_psd
}

/// Process noise of one step of the `[p, v, b]` model driven by a measured acceleration:
/// `ṗ = v`, `v̇ = a_meas − b − w_a`, `ḃ = w_b`, with white acceleration noise of density
/// `accel_density` (m/s²/√Hz) and a bias random walk of density `bias_random_walk`
/// (m/s³/√Hz). Exact for constant `dt` (Van Loan):
///
/// ```text
/// N²·[[dt³/3, dt²/2, 0], [dt²/2, dt, 0], [0, 0, 0]]
///   + K²·[[dt⁵/20, dt⁴/8, −dt³/6], [dt⁴/8, dt³/3, −dt²/2], [−dt³/6, −dt²/2, dt]]
/// ```
#[must_use]
pub fn position_velocity_bias<T: RealField + Copy>(
    dt_s: T,
    accel_density: T,
    bias_random_walk: T,
) -> Matrix3<T> {
    let a = white_noise_acceleration(dt_s, accel_density);
    let mut q = white_noise_jerk(dt_s, bias_random_walk * bias_random_walk);
    // The bias enters the velocity with a minus sign: flip the (p|v, b) cross terms.
    for i in 0..2 {
        q[(i, 2)] = -q[(i, 2)];
        q[(2, i)] = -q[(2, i)];
    }
    for i in 0..2 {
        for j in 0..2 {
            q[(i, j)] += a[(i, j)];
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_scale_with_dt_so_rate_does_not_change_the_tuning() {
        // Ten steps of 1 ms add the same velocity variance as one step of 10 ms.
        let n = 2.0e-3_f64;
        let small = white_noise_acceleration(0.001, n)[(1, 1)] * 10.0;
        let large = white_noise_acceleration(0.01, n)[(1, 1)];
        assert!((small - large).abs() < 1e-18);
        assert!((random_walk(0.01_f64, 3.0) - 0.09).abs() < 1e-15);
    }

    #[test]
    fn discrete_forms_are_rank_one() {
        let q = discrete_white_noise_3(0.1_f64, 2.0);
        assert!(q.determinant().abs() < 1e-20);
        assert!((q[(0, 0)] - 2.0 * 0.1_f64.powi(4) / 4.0).abs() < 1e-18);
        assert!((q[(2, 2)] - 2.0).abs() < 1e-15);
        let q2 = discrete_white_noise_2(0.1_f64, 2.0);
        assert!((q2[(0, 1)] - 2.0 * 0.1_f64.powi(3) / 2.0).abs() < 1e-18);
    }

    #[test]
    fn pvb_is_positive_definite_with_bias_noise() {
        let q = position_velocity_bias(0.005_f64, 2.3e-3, 1e-4);
        assert_eq!(q, q.transpose());
        assert!(q.cholesky().is_some());
        assert!(q[(1, 2)] < 0.0 && q[(0, 2)] < 0.0);
    }
}
