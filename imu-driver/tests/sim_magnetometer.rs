//! The AK09916 through the driver against host-sim: the field in the body frame, its
//! measurement rate, mode changes, and a magnetometer that does not answer.

mod sim_common;
use sim_common::*;

use host_sim::errors::SensorErrors;
use host_sim::faults::{Fault, FaultPlan, Trigger};
use imu_driver::{Address, Config, Error, Icm20948, MagMode};

#[test]
fn sim_the_field_read_with_each_sample_is_the_earth_field_in_the_body_frame() {
    // Tilting about x swings the field between the body's y and z axes: the AK09916's
    // reversed y and z must be undone for this to match.
    let rig = Rig::new(hat("tilt-steps", &SensorErrors::ideal(), 60.0, 12));
    let mut dev = rig.device(&Config::default());
    let earth = SensorErrors::ideal().earth_field.enu_ut;
    let mut checked = 0;
    for _ in 0..550 {
        rig.advance_ms(100);
        let t_s = rig.clock.now_s();
        let m = dev.read_sample().unwrap().mag.unwrap();
        assert!(!m.overflow && !m.data_overrun);
        let h = rig.bus.borrow();
        if h.truth(t_s).gyro_rad_s.norm() > 0.0 || h.truth(t_s - 0.02).gyro_rad_s.norm() > 0.0 {
            continue; // turning: the last 100 Hz measurement lags
        }
        let want = h.truth(t_s).q_nb.inverse_transform_vector(&earth.into());
        for i in 0..3 {
            assert_close(
                f64::from(m.field_ut[i]),
                want[i],
                0.15,
                &format!("t = {t_s:.1} s m[{i}]"),
            );
        }
        let norm = m
            .field_ut
            .iter()
            .map(|v| f64::from(*v).powi(2))
            .sum::<f64>()
            .sqrt();
        assert_close(norm, 48.0, 0.2, "|B|");
        checked += 1;
    }
    assert!(checked > 300, "{checked}");
}

#[test]
fn sim_read_magnetometer_alone() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 5.0, 13));
    let mut dev = rig.device(&Config::default());
    rig.advance_ms(50);
    let m = dev.read_magnetometer().unwrap();
    let want = SensorErrors::ideal().earth_field.enu_ut; // flat, x east: body = ENU
    for (i, (got, want)) in m.field_ut.iter().zip(want).enumerate() {
        assert_close(f64::from(*got), want, 0.15, &format!("m[{i}]"));
    }
}

/// AK09916 measurements counted by the model over `seconds` of FIFO capture with the
/// magnetometer bytes, and how many of them the driver saw flagged fresh.
fn fresh_per_run(dev_mode: MagMode, seconds: u64) -> (u64, usize) {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 30.0, 14));
    let config = Config {
        magnetometer: dev_mode,
        fifo: Some(imu_driver::FifoContents {
            temperature: false,
            magnetometer: true,
        }),
        ..Config::default()
    };
    let mut dev = rig.device(&config);
    dev.enable_fifo().unwrap();
    let m0 = rig.bus.borrow().mag_measurements();
    let mut buf = [0; 512];
    let mut out = [imu_driver::Sample::default(); 24];
    let mut fresh = 0;
    for _ in 0..seconds * 20 {
        rig.advance_ms(50);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.05))
            .unwrap();
        assert!(!read.overflow);
        fresh += out[..read.packets]
            .iter()
            .filter(|s| s.mag.unwrap().data_ready)
            .count();
    }
    (rig.bus.borrow().mag_measurements() - m0, fresh)
}

#[test]
fn sim_every_measurement_is_seen_once_in_each_continuous_mode() {
    for (mode, hz) in [
        (MagMode::Continuous10Hz, 10),
        (MagMode::Continuous20Hz, 20),
        (MagMode::Continuous50Hz, 50),
        (MagMode::Continuous100Hz, 100),
    ] {
        let (measured, fresh) = fresh_per_run(mode, 5);
        assert!(measured.abs_diff(5 * hz) <= 1, "{mode:?}: {measured}");
        assert!(
            (fresh as u64).abs_diff(measured) <= 1,
            "{mode:?}: {fresh} of {measured}"
        );
    }
}

#[test]
fn sim_mode_changes_at_run_time() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 15));
    let mut dev = rig.device(&Config::default());
    dev.set_magnetometer_mode(&mut rig.delay(), MagMode::Continuous10Hz)
        .unwrap();
    let m0 = rig.bus.borrow().mag_measurements();
    rig.advance_ms(1000);
    dev.read_sample().unwrap();
    assert!(rig.bus.borrow().mag_measurements().abs_diff(m0 + 10) <= 1);

    dev.set_magnetometer_mode(&mut rig.delay(), MagMode::Off)
        .unwrap();
    let m0 = rig.bus.borrow().mag_measurements();
    rig.advance_ms(1000);
    assert_eq!(dev.read_sample().unwrap().mag, None);
    assert_eq!(rig.bus.borrow().mag_measurements(), m0, "powered down");

    dev.set_magnetometer_mode(&mut rig.delay(), MagMode::Continuous100Hz)
        .unwrap();
    rig.advance_ms(100);
    assert!(dev.read_sample().unwrap().mag.is_some());
}

#[test]
fn sim_a_magnetometer_that_does_not_answer_is_an_error_not_a_hang() {
    let mut h = hat("stationary", &SensorErrors::ideal(), 5.0, 16);
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(0),
        Fault::MagDisappears { duration_ns: None },
    ));
    let mut delay = h.delay();
    let clock = h.clock().clone();
    let mut dev = Icm20948::new(h, Address::Default);
    assert_eq!(
        dev.init(&mut delay, &Config::default()),
        Err(Error::MagnetometerNotFound)
    );
    assert!(clock.now_s() < 0.2, "gave up after {} s", clock.now_s());
    // Without the magnetometer the rest works.
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    dev.init(&mut delay, &config).unwrap();
    assert!(dev.read_sample().unwrap().accel_mps2[2] > 9.7);
}

#[test]
fn sim_a_magnetometer_that_goes_away_shows_no_fresh_data() {
    let mut h = hat("stationary", &SensorErrors::ideal(), 10.0, 17);
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTimeNs(1_000_000_000),
        Fault::MagDisappears {
            duration_ns: Some(1_000_000_000),
        },
    ));
    let rig = Rig::new(h);
    let mut dev = rig.device(&Config::default());
    let mut fresh_by_second = [0; 3];
    for k in 0..3000 {
        rig.advance_ms(1); // 1 kHz polling of a 100 Hz magnetometer
        let t_s = rig.clock.now_s();
        if dev.read_sample().unwrap().mag.unwrap().data_ready && k > 0 {
            fresh_by_second[(t_s as usize).min(2)] += 1;
        }
    }
    // Fresh flags come at the sample rate's copies of each measurement.
    assert!(fresh_by_second[0] > 80, "{fresh_by_second:?}");
    assert!(fresh_by_second[1] <= 2, "{fresh_by_second:?}");
    assert!(fresh_by_second[2] > 80, "{fresh_by_second:?}");
}
