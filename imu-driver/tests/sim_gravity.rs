//! Gravity at rest on every full scale, and the tilt it shows, against host-sim.

mod sim_common;
use sim_common::*;

use host_sim::errors::SensorErrors;
use imu_driver::{AccelRange, Config, FIFO_SIZE_BYTES, GyroRange, Sample};

/// Mean accel (m/s²) and gyro (rad/s) over `n` FIFO samples.
fn fifo_means(rig: &Rig, config: &Config, n: usize) -> ([f64; 3], [f64; 3]) {
    let mut dev = rig.device(config);
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let (mut a, mut w, mut k) = ([0.0; 3], [0.0; 3], 0);
    while k < n {
        rig.advance_ms(40);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.04))
            .unwrap();
        assert!(!read.overflow);
        for s in &out[..read.packets] {
            assert!(!s.is_saturated());
            for i in 0..3 {
                a[i] += f64::from(s.accel_mps2[i]);
                w[i] += f64::from(s.gyro_rad_s[i]);
            }
            k += 1;
        }
    }
    (a.map(|v| v / k as f64), w.map(|v| v / k as f64))
}

#[test]
fn sim_gravity_at_rest_exact_counts_on_every_accel_full_scale() {
    for range in AccelRange::ALL {
        let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 2));
        let mut dev = rig.device(&Config {
            accel_range: range,
            ..Config::default()
        });
        rig.advance_ms(50);
        let s = dev.read_sample().unwrap();
        assert_eq!(s.accel_raw, [0, 0, range.lsb_per_g() as i16], "{range:?}");
        assert_close(f64::from(s.accel_mps2[2]), G, 1e-4, "a_z");
        assert_eq!(s.gyro_raw, [0; 3]);
        assert_close(f64::from(s.temp_c.unwrap()), 25.0, 0.01, "temperature");
    }
}

#[test]
fn sim_gravity_at_rest_with_sensor_noise_on_every_full_scale() {
    for (accel_range, gyro_range) in AccelRange::ALL.into_iter().zip(GyroRange::ALL) {
        let rig = Rig::new(hat("stationary", &noise_only(), 10.0, 3));
        let config = Config {
            accel_range,
            gyro_range,
            ..Config::default()
        };
        let (a, w) = fifo_means(&rig, &config, 450);
        // Noise only: 230 µg/√Hz over a 69 Hz noise bandwidth is ~2 mg per sample, so
        // 450 samples average to well under 1 mg; ±16 g counts are 0.5 mg.
        for (i, want) in [0.0, 0.0, G].into_iter().enumerate() {
            assert_close(a[i], want, 0.01, &format!("{accel_range:?} a[{i}]"));
        }
        // 0.015 °/s/√Hz over 73 Hz: ~0.13 °/s per sample; ±2000 °/s counts are 0.06 °/s.
        for (i, wi) in w.into_iter().enumerate() {
            assert_close(
                wi.to_degrees(),
                0.0,
                0.05,
                &format!("{gyro_range:?} w[{i}]"),
            );
        }
    }
}

#[test]
fn sim_gravity_with_per_part_errors_is_within_the_datasheet_tolerances() {
    let rig = Rig::new(hat("stationary", &SensorErrors::datasheet(), 10.0, 4));
    let (a, w) = fifo_means(&rig, &Config::default(), 450);
    // Board-level zero-g offset ±50 mg, sensitivity ±0.5 %, cross-axis ±2 %.
    let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    assert_close(norm, G, 0.06 * G, "|a|");
    // Zero-rate offset ±5 °/s.
    for (i, wi) in w.into_iter().enumerate() {
        assert_close(wi.to_degrees(), 0.0, 5.0, &format!("w[{i}]"));
    }
}

#[test]
fn sim_tilt_shows_gravity_where_the_truth_says() {
    // tilt-steps: 0 → 45 → 90 → 0° about x, holding 3 s between steps.
    let rig = Rig::new(hat("tilt-steps", &SensorErrors::ideal(), 60.0, 5));
    let mut dev = rig.device(&Config::default());
    let mut tilted = [false; 2]; // seen at about 45° and about 90° from level
    for _ in 0..300 {
        rig.advance_ms(100);
        let t_s = rig.clock.now_s();
        let s = dev.read_sample().unwrap();
        let want = rig.bus.borrow().truth(t_s).specific_force_b();
        let moving = rig.bus.borrow().truth(t_s).gyro_rad_s.norm() > 1e-6
            || rig.bus.borrow().truth(t_s - 0.1).gyro_rad_s.norm() > 1e-6;
        if !moving {
            let elevation_deg = f64::from(s.accel_mps2[2])
                .atan2(f64::from(s.accel_mps2[1]).hypot(f64::from(s.accel_mps2[0])))
                .to_degrees();
            tilted[0] |= (elevation_deg - 45.0).abs() < 1.0;
            tilted[1] |= elevation_deg.abs() < 1.0;
            for i in 0..3 {
                assert_close(
                    f64::from(s.accel_mps2[i]),
                    want[i],
                    0.005,
                    &format!("t = {t_s} a[{i}]"),
                );
            }
        }
    }
    assert_eq!(
        tilted,
        [true, true],
        "the holds at 45° and 90° were checked"
    );
}

#[test]
fn sim_range_changes_at_run_time_are_read_at_the_new_scale_at_once() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 20.0, 24));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    for range in [AccelRange::G16, AccelRange::G2, AccelRange::G8] {
        rig.advance_ms(60); // packets at the old scale wait in the FIFO
        dev.set_accel_range(&mut rig.delay(), range).unwrap();
        let s = dev.read_sample().unwrap();
        assert_eq!(s.accel_raw[2], range.lsb_per_g() as i16, "{range:?} polled");
        rig.advance_ms(60);
        let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
        assert_eq!(read.first_index, 0, "a new capture");
        assert!(read.packets >= 13);
        for s in &out[..read.packets] {
            assert_eq!(
                s.accel_raw[2],
                range.lsb_per_g() as i16,
                "{range:?} FIFO #{}",
                s.index
            );
        }
    }
}
