//! Numbers that never go bad: the estimators refuse non-finite input with an error and stay
//! as they were; over a long stationary-plus-motion run the quaternion stays unit, the
//! covariances symmetric positive semi-definite, every value finite, memory flat, and the
//! velocity converges again after every zero-velocity period.
//!
//! The simulated run is a chain of one-minute there-and-back captures from host-sim's quick
//! path (2 s still, 1.83 m out and back, still to the minute), fed to one estimator with a
//! running clock. Each minute is a fresh draw of the datasheet's noise, bias instability and
//! random walk; the turn-on biases and scale errors are left out, since a fresh draw of those
//! every minute would be a different part each minute.

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings, EstimatorError};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};
use nalgebra::{Matrix3, Vector3};

const MINUTE_NS: i64 = 60_000_000_000;

/// The one-minute chunk with seed `seed`.
fn minute(seed: u64) -> Vec<host_sim::trace::ImuSample> {
    let opts = Options {
        duration_s: Some(60.0),
        ..Options::default()
    };
    let scenario = scenario::build("there-and-back", &opts).unwrap();
    let mut spec = SimSpec::new(scenario, seed);
    spec.errors.gyro = spec.errors.gyro.noise_only();
    spec.errors.accel = spec.errors.accel.noise_only();
    spec.mag = false;
    spec.temperature = false;
    simulate(&spec).imu
}

/// Resident memory of this process, KiB (Linux).
fn rss_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

fn assert_psd(p: &Matrix3<f32>, what: &str) {
    let scale = p.abs().max().max(1e-12);
    assert!(
        (p - p.transpose()).abs().max() <= 1e-5 * scale,
        "{what}: not symmetric {p}"
    );
    let eig = p.cast::<f64>().symmetric_eigen().eigenvalues;
    assert!(
        eig.iter().all(|&l| l >= -1e-5 * f64::from(scale)),
        "{what}: eigenvalues {eig}"
    );
}

/// What a soak found.
#[derive(Debug, Default)]
struct Soak {
    samples: u64,
    still_periods: u64,
    /// Largest |v| at the end of a still period, m/s.
    worst_still_speed_mps: f32,
    /// Largest velocity standard deviation at the end of a still period, m/s.
    worst_still_sigma_mps: f32,
    max_position_m: f32,
    rss_growth_kib: i64,
}

/// `minutes` one-minute chunks through one estimator.
fn soak(minutes: u64) -> Soak {
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    let mut out = Soak::default();
    let mut was_still = false;
    let mut rss_after_first = 0;
    let mut last_t = i64::MIN;
    for m in 0..minutes {
        let offset = m as i64 * MINUTE_NS;
        for s in minute(1000 + m) {
            let t = s.t_ns + offset;
            // Chunks meet without overlap: the next starts a sample period later.
            let t = t.max(last_t + 1);
            last_t = t;
            let e = dr
                .update(
                    t,
                    s.gyro_rad_s.map(|v| v as f32),
                    s.accel_mps2.map(|v| v as f32),
                )
                .unwrap_or_else(|err| panic!("minute {m}, {t} ns: {err}"));
            out.samples += 1;
            let values = e
                .position_m
                .iter()
                .chain(&e.velocity_mps)
                .chain(&e.accel_bias_mps2);
            assert!(values.clone().all(|v| v.is_finite()), "{e:?}");
            let n = e.q_nb.iter().map(|v| v * v).sum::<f32>().sqrt();
            assert!((n - 1.0).abs() < 1e-4, "|q| = {n} at {t} ns");
            out.max_position_m = out
                .max_position_m
                .max(e.position_m.iter().map(|p| p * p).sum::<f32>().sqrt());
            // The end of a still period: converged again (velocity back near zero, and known
            // to be: its variance small).
            if was_still && !e.still {
                let p = dr.covariances();
                let speed = e.velocity_mps.iter().map(|v| v * v).sum::<f32>().sqrt();
                let sigma = p.iter().map(|c| c[(1, 1)]).sum::<f32>().sqrt();
                out.still_periods += 1;
                out.worst_still_speed_mps = out.worst_still_speed_mps.max(speed);
                out.worst_still_sigma_mps = out.worst_still_sigma_mps.max(sigma);
            }
            was_still = e.still;
            if out.samples % 225 == 0 {
                for (i, p) in dr.covariances().iter().enumerate() {
                    assert_psd(p, &format!("axis {i} at {t} ns"));
                }
            }
        }
        if m == 0 {
            rss_after_first = rss_kib();
        }
    }
    out.rss_growth_kib = rss_kib() as i64 - rss_after_first as i64;
    out
}

fn check(s: &Soak, minutes: u64) {
    // Two still periods a minute (the start hold and the end hold), the first one at the
    // very start is where navigation begins.
    assert!(s.still_periods + 2 >= 2 * minutes, "{s:?}");
    assert!(s.worst_still_speed_mps < 0.02, "{s:?}");
    assert!(s.worst_still_sigma_mps < 0.02, "{s:?}");
    // Memory: the estimator is fixed-size; the chunk buffers are reused by the allocator.
    assert!(s.rss_growth_kib < 16 * 1024, "{s:?}");
}

#[test]
fn non_finite_input_is_refused_and_changes_nothing() {
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    let gravity = [0.0, 0.0, 9.80665];
    for i in 0..600 {
        dr.update(i * 4_444_444, [0.0; 3], gravity).unwrap();
    }
    let before = dr.estimate();
    let covariances = dr.covariances();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for axis in 0..6 {
            let mut g = [0.0; 3];
            let mut a = gravity;
            if axis < 3 {
                g[axis] = bad;
            } else {
                a[axis - 3] = bad;
            }
            let err = dr.update(600 * 4_444_444, g, a).unwrap_err();
            assert!(matches!(err, EstimatorError::NonFinite), "{err:?}");
            assert_eq!(dr.estimate(), before);
            assert_eq!(dr.covariances(), covariances);
        }
    }
    // Time going backwards is refused too; the next good sample goes on.
    assert!(dr.update(0, [0.0; 3], gravity).is_err());
    let e = dr.update(600 * 4_444_444, [0.0; 3], gravity).unwrap();
    assert!(e.position_m.iter().all(|p| p.is_finite()));

    // The AHRS: flagged, the sample skipped, the orientation unchanged.
    let mut ahrs = Ahrs::new(AhrsSettings::default());
    let g = Vector3::new(0.0, 0.0, 9.80665);
    for _ in 0..500 {
        ahrs.update(Vector3::zeros(), g, None, 1.0 / 225.0);
    }
    let q = ahrs.quaternion();
    for bad in [f32::NAN, f32::INFINITY] {
        let f = ahrs.update(Vector3::new(bad, 0.0, 0.0), g, None, 1.0 / 225.0);
        assert!(f.non_finite_input);
        assert_eq!(ahrs.quaternion(), q);
        let f = ahrs.update(Vector3::zeros(), g, None, bad);
        assert!(f.non_finite_input);
        assert_eq!(ahrs.quaternion(), q);
    }
    let f = ahrs.update(Vector3::zeros(), g, None, 1.0 / 225.0);
    assert!(!f.non_finite_input);
}

#[test]
fn a_few_simulated_minutes_stay_finite_unit_psd_and_converge_after_every_still_period() {
    let s = soak(4);
    println!("4 simulated minutes: {s:?}");
    check(&s, 4);
}

#[test]
#[ignore = "24 simulated hours: about 40 s in release"]
fn long_24_hours_of_stationary_plus_motion() {
    let minutes = std::env::var("RECKON_SOAK_MINUTES")
        .ok()
        .and_then(|m| m.parse().ok())
        .unwrap_or(24 * 60);
    let start = std::time::Instant::now();
    let s = soak(minutes);
    println!(
        "{minutes} simulated minutes in {:.1} s: {s:?}",
        start.elapsed().as_secs_f64()
    );
    check(&s, minutes);
}
