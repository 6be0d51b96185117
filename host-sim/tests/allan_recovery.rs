//! The Allan deviation of a simulated stationary capture recovers the configured noise:
//! white-noise density N within 10 % and random walk K within 25 %.
//!
//! The overlapping Allan deviation is computed here, independently of fusion-core, and the
//! model `σ²(τ) = N²/τ + K²τ/3 + C` (C: the flicker floor) is fitted by weighted least
//! squares over τ ≥ 0.1 s (well above the DLPF's time constant).

use host_sim::errors::SensorErrors;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};

/// Overlapping Allan variance at cluster sizes `ms` (samples), rate `fs` Hz.
fn oavar(y: &[f64], fs: f64, ms: &[usize]) -> Vec<(f64, f64, usize)> {
    let mut theta = Vec::with_capacity(y.len() + 1);
    theta.push(0.0);
    let mut acc = 0.0;
    for v in y {
        acc += v / fs;
        theta.push(acc);
    }
    let n = theta.len();
    ms.iter()
        .filter(|&&m| 2 * m < n)
        .map(|&m| {
            let tau = m as f64 / fs;
            let terms = n - 2 * m;
            let s: f64 = (0..terms)
                .map(|k| {
                    let d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
                    d * d
                })
                .sum();
            (tau, s / (2.0 * tau * tau * terms as f64), terms)
        })
        .collect()
}

/// Solves the 3×3 normal equations of `σ² = a/τ + b·τ + c`, weights 1/σ⁴ times the number
/// of independent clusters (the variance of an Allan variance estimate ∝ σ⁴/(N/m)).
fn fit(points: &[(f64, f64, usize)], total_s: f64) -> (f64, f64) {
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for &(tau, var, _) in points {
        let w = (total_s / tau) / (var * var);
        let row = [1.0 / tau, tau, 1.0];
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += w * row[i] * row[j];
            }
            atb[i] += w * row[i] * var;
        }
    }
    let det3 = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(&ata);
    let solve = |col: usize| {
        let mut m = ata;
        for (r, row) in m.iter_mut().enumerate() {
            row[col] = atb[r];
        }
        det3(&m) / d
    };
    let (a, b) = (solve(0), solve(1));
    (a.max(0.0).sqrt(), (3.0 * b).max(0.0).sqrt())
}

/// Simulates `seconds` of stationary capture and returns the fitted (N, K) per axis,
/// gyro then accel, with the configured values.
fn recover(seconds: f64, seed: u64) -> Vec<(String, f64, f64, f64, f64)> {
    let errors = SensorErrors::datasheet().at_constant_temperature(25.0);
    let s = scenario::build(
        "stationary",
        &Options {
            duration_s: Some(seconds),
            ..Options::default()
        },
    )
    .unwrap();
    let spec = SimSpec {
        errors: errors.clone(),
        mag: false,
        temperature: false,
        ..SimSpec::new(s, seed)
    };
    let out = simulate(&spec);
    let fs = out.odr_hz;
    let mut ms = vec![];
    let mut m = (0.1 * fs).ceil() as usize;
    while (m as f64) < out.imu.len() as f64 / 9.0 {
        ms.push(m);
        m = ((m as f64) * 1.25).ceil() as usize;
    }
    let mut rows = vec![];
    for axis in 0..6 {
        let y: Vec<f64> = out
            .imu
            .iter()
            .map(|s| {
                if axis < 3 {
                    s.gyro_rad_s[axis]
                } else {
                    s.accel_mps2[axis - 3]
                }
            })
            .collect();
        // Remove the mean: a constant bias does not change the Allan variance, but keeps
        // the cumulative sum well conditioned.
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let y: Vec<f64> = y.iter().map(|v| v - mean).collect();
        let pts = oavar(&y, fs, &ms);
        let (n, k) = fit(&pts, seconds);
        let (triad, i, name) = if axis < 3 {
            (&errors.gyro, axis, ["gyro_x", "gyro_y", "gyro_z"][axis])
        } else {
            (
                &errors.accel,
                axis - 3,
                ["accel_x", "accel_y", "accel_z"][axis - 3],
            )
        };
        rows.push((
            name.to_owned(),
            n,
            triad.noise_density[i],
            k,
            triad.random_walk[i],
        ));
    }
    rows
}

#[test]
fn white_noise_density_is_recovered_from_20_minutes() {
    for (name, n, n_true, _, _) in recover(1200.0, 5) {
        let rel = (n / n_true - 1.0).abs();
        assert!(
            rel < 0.10,
            "{name}: N = {n:.4e}, configured {n_true:.4e} ({:.1} %)",
            rel * 100.0
        );
    }
}

#[test]
#[ignore = "simulates 3 hours; run with -- --ignored long_"]
fn long_white_noise_and_random_walk_are_recovered_from_3_hours() {
    for (name, n, n_true, k, k_true) in recover(3.0 * 3600.0, 11) {
        let rel_n = (n / n_true - 1.0).abs();
        let rel_k = (k / k_true - 1.0).abs();
        println!(
            "{name}: N {n:.4e} ({:+.1} %), K {k:.4e} ({:+.1} %)",
            (n / n_true - 1.0) * 100.0,
            (k / k_true - 1.0) * 100.0
        );
        assert!(rel_n < 0.10, "{name}: N = {n:.4e}, configured {n_true:.4e}");
        assert!(rel_k < 0.25, "{name}: K = {k:.4e}, configured {k_true:.4e}");
    }
}
