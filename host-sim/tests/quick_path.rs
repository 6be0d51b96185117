//! The quick path: what a driver would read, at the chip's rate, deterministic per seed.

use host_sim::config::ChipConfig;
use host_sim::errors::{ClockError, SensorErrors, TemperatureProfile};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};
use host_sim::trace::{G_MPS2, Trace, read_truth};

fn stationary(seconds: f64) -> scenario::Scenario {
    scenario::build(
        "stationary",
        &Options {
            duration_s: Some(seconds),
            ..Options::default()
        },
    )
    .unwrap()
}

#[test]
fn same_seed_gives_byte_identical_traces_and_another_seed_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let spec = SimSpec::named("square", 42).unwrap();
    let a = simulate(&spec);
    let b = simulate(&spec);
    assert_eq!(a, b);
    a.write(dir.path(), "a", &spec).unwrap();
    b.write(dir.path(), "b", &spec).unwrap();
    for ext in ["csv", "truth.csv"] {
        let fa = std::fs::read(dir.path().join(format!("a.{ext}"))).unwrap();
        let fb = std::fs::read(dir.path().join(format!("b.{ext}"))).unwrap();
        assert!(fa == fb, "{ext} differs");
    }
    let other = simulate(&SimSpec {
        seed: 43,
        ..spec.clone()
    });
    assert_ne!(other.imu[10].gyro_rad_s, a.imu[10].gyro_rad_s);
    assert_ne!(other.part.gyro_bias_rad_s, a.part.gyro_bias_rad_s);

    // The written trace reads back with its sidecar and truth.
    let t = Trace::load(dir.path().join("a.csv")).unwrap();
    assert_eq!(t.samples, a.imu);
    assert_eq!(read_truth(dir.path().join("a.truth.csv")).unwrap(), a.truth);
    let side = t.sidecar.unwrap();
    assert_eq!(side.scenario.as_deref(), Some("square"));
    assert_eq!(side.extra["seed"], 42);
    assert_eq!(side.extra["noise_profile"], "datasheet");
    assert_eq!(side.ground_truth.unwrap().returns_to_start, Some(true));
    // Never overwrites.
    assert!(a.write(dir.path(), "a", &spec).is_err());
}

#[test]
fn ideal_sensor_reads_exact_counts() {
    let spec = SimSpec {
        errors: SensorErrors::ideal(),
        ..SimSpec::new(stationary(2.0), 1)
    };
    let out = simulate(&spec);
    assert_eq!(out.imu.len(), 2 * 225 + 1);
    for s in &out.imu {
        assert_eq!(s.gyro_rad_s, [0.0; 3]);
        assert_eq!(s.accel_mps2, [0.0, 0.0, G_MPS2]);
        assert_eq!(
            s.temp_c,
            Some(f64::from(((25.0f64 - 21.0) * 333.87).round() as i16) / 333.87 + 21.0)
        );
        // Flat and still: the body frame is ENU, so the field is the Earth field (0.15 µT LSB).
        let m = s.mag_ut.unwrap();
        let e = spec.errors.earth_field.enu_ut;
        for i in 0..3 {
            assert!((m[i] - e[i]).abs() <= 0.075 + 1e-9, "{m:?} vs {e:?}");
        }
    }
    // Spacing is exactly the nominal period when the clock is perfect.
    assert_eq!(out.imu[1].t_ns - out.imu[0].t_ns, 4_444_444);
    assert_eq!(out.odr_hz, 225.0);
}

#[test]
fn clock_error_shows_in_timestamps_and_corrected_rate() {
    let spec = SimSpec {
        errors: SensorErrors {
            clock: ClockError::Fixed(0.025),
            ..SensorErrors::ideal()
        },
        ..SimSpec::new(stationary(10.0), 1)
    };
    let out = simulate(&spec);
    assert_eq!(out.odr_hz, 225.0 * 1.025);
    assert_eq!(out.imu.len(), (10.0 * 225.0 * 1.025) as usize + 1);
    let dt = out.imu[1].t_ns - out.imu[0].t_ns;
    assert_eq!(dt, (1e9f64 / (225.0 * 1.025)).round() as i64);
    // TIMEBASE_CORRECTION_PLL = round(2.5 % / 0.079 %) = 32 → 1.02528 × 225 Hz.
    assert_eq!(out.part.timebase_correction, 32);
    assert!((out.corrected_odr_hz - 225.0 * (1.0 + 32.0 * 0.00079)).abs() < 1e-9);
}

#[test]
fn datasheet_errors_shift_the_means_by_the_drawn_part_errors() {
    let errors = SensorErrors::datasheet().at_constant_temperature(25.0);
    let spec = SimSpec {
        errors,
        ..SimSpec::new(stationary(60.0), 9)
    };
    let out = simulate(&spec);
    let n = out.imu.len() as f64;
    let p = &out.part;
    for axis in 0..3 {
        let mean_g: f64 = out.imu.iter().map(|s| s.gyro_rad_s[axis]).sum::<f64>() / n;
        let mean_a: f64 = out.imu.iter().map(|s| s.accel_mps2[axis]).sum::<f64>() / n;
        let want_a = p.accel_matrix[axis][2] * G_MPS2 + p.accel_bias_mps2[axis];
        // Noise and slow drift over a minute stay within a few mrad/s and a few mm/s².
        assert!(
            (mean_g - p.gyro_bias_rad_s[axis]).abs() < 3e-3,
            "gyro {axis}: {mean_g} vs {}",
            p.gyro_bias_rad_s[axis]
        );
        assert!(
            (mean_a - want_a).abs() < 5e-3,
            "accel {axis}: {mean_a} vs {want_a}"
        );
    }
    // The per-part errors are not zero.
    assert!(p.gyro_bias_rad_s.iter().any(|b| b.abs() > 1e-3));
    assert!(p.clock_error.abs() <= 0.03 && p.clock_error != 0.0);
}

#[test]
fn temperature_follows_the_profile_and_moves_the_bias() {
    let mut errors = SensorErrors::ideal();
    errors.temperature = TemperatureProfile::WarmUp {
        start_c: 20.0,
        rise_c: 10.0,
        tau_s: 5.0,
    };
    errors.gyro.temp_coeff_sigma = 0.01;
    let out = simulate(&SimSpec {
        errors,
        ..SimSpec::new(stationary(30.0), 3)
    });
    let first = out.imu[0].temp_c.unwrap();
    let last = out.imu.last().unwrap().temp_c.unwrap();
    assert!(
        (first - 20.0).abs() < 0.01 && (last - 29.975).abs() < 0.01,
        "{first} {last}"
    );
    let c = out.part.gyro_temp_coeff[0];
    let drift = out.imu.last().unwrap().gyro_rad_s[0] - out.imu[0].gyro_rad_s[0];
    let lsb = 1.0 / ChipConfig::default().gyro_lsb_per_rad_s();
    assert!((drift - c * 9.975).abs() <= lsb, "{drift} vs {}", c * 9.975);
}

#[test]
fn saturation_and_lab_settings() {
    // 360° in 1.6 s peaks far beyond ±250 °/s.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("spin.txt");
    std::fs::write(
        &file,
        "hold 0.5\nrotate 0 0 180 in 0.8\nrotate 0 0 0 in 0.8\nhold 0.5\n",
    )
    .unwrap();
    let s = scenario::build(file.to_str().unwrap(), &Options::default()).unwrap();
    let cfg = ChipConfig {
        gyro_fs_sel: 0,
        ..ChipConfig::lab()
    };
    let out = simulate(&SimSpec {
        errors: SensorErrors::ideal(),
        config: cfg,
        ..SimSpec::new(s, 1)
    });
    let max = out
        .imu
        .iter()
        .map(|s| s.gyro_rad_s[2])
        .fold(f64::MIN, f64::max);
    let min = out
        .imu
        .iter()
        .map(|s| s.gyro_rad_s[2])
        .fold(f64::MAX, f64::min);
    assert_eq!(max, 32767.0 / 131.0 * std::f64::consts::PI / 180.0);
    assert_eq!(min, -32768.0 / 131.0 * std::f64::consts::PI / 180.0);
    assert!((out.nominal_odr_hz - 140.625).abs() < 1e-12);
    // ±2 g: 1 g is 16384 counts.
    assert_eq!(out.imu[0].accel_mps2[2], G_MPS2);
}

#[test]
fn gyro_integrates_to_the_turn() {
    let s = scenario::build("rotate-in-place", &Options::default()).unwrap();
    let out = simulate(&SimSpec {
        errors: SensorErrors::ideal(),
        ..SimSpec::new(s, 1)
    });
    let dt = 1.0 / out.odr_hz;
    let yaw: f64 = out.imu.iter().map(|s| s.gyro_rad_s[2] * dt).sum();
    assert!(
        (yaw - 2.0 * std::f64::consts::PI).abs() < 0.3f64.to_radians(),
        "{}",
        yaw.to_degrees()
    );
}

#[test]
fn dlpf_sets_the_per_sample_noise() {
    // White noise only. N is the Allan (Kalibr) density: σ = N·√fs per sample at rate fs,
    // i.e. a one-sided PSD of 2N², so each filtered sample has variance 2·N²·NBW.
    let mut errors = SensorErrors::ideal();
    errors.gyro.noise_density = [1e-3; 3];
    for (dlpf, nbw_hz) in [(3u8, 73.3f64), (6, 8.9)] {
        let out = simulate(&SimSpec {
            errors: errors.clone(),
            config: ChipConfig {
                gyro_fs_sel: 0,
                gyro_dlpf: Some(dlpf),
                ..ChipConfig::default()
            },
            mag: false,
            temperature: false,
            ..SimSpec::new(stationary(120.0), 2)
        });
        let n = out.imu.len() as f64;
        let var = out.imu.iter().map(|s| s.gyro_rad_s[0].powi(2)).sum::<f64>() / n;
        let want = 1e-3 * (2.0 * nbw_hz).sqrt();
        assert!(
            (var.sqrt() / want - 1.0).abs() < 0.05,
            "DLPFCFG {dlpf}: {} vs {want}",
            var.sqrt()
        );
    }
}
