//! The real imu-driver against host-sim's register model: bring-up, gravity on every full
//! scale, a FIFO capture with no lost samples, the magnetometer field, the timebase.

use host_sim::device::SenseHat;
use host_sim::errors::{ClockError, SensorErrors};
use host_sim::scenario::{self, Options};
use imu_driver::{
    AccelRange, Address, Config, FIFO_SIZE_BYTES, FifoContents, GyroRange, Icm20948, Sample,
};

fn hat(name: &str, errors: &SensorErrors, seconds: f64) -> SenseHat {
    let s = scenario::build(
        name,
        &Options {
            duration_s: Some(seconds),
            ..Options::default()
        },
    )
    .unwrap();
    SenseHat::new(s.trajectory, errors, 3)
}

#[test]
fn sim_driver_brings_up_and_reads_gravity_on_every_full_scale() {
    for (range, lsb_per_g) in [
        (AccelRange::G2, 16384),
        (AccelRange::G4, 8192),
        (AccelRange::G8, 4096),
        (AccelRange::G16, 2048),
    ] {
        let h = hat("stationary", &SensorErrors::ideal(), 60.0);
        let mut delay = h.delay();
        let clock = h.clock().clone();
        let mut imu = Icm20948::new(h, Address::Default);
        let config = Config {
            accel_range: range,
            gyro_range: GyroRange::Dps2000,
            ..Config::default()
        };
        imu.init(&mut delay, &config).unwrap();
        clock.advance_ns(20_000_000);
        let s = imu.read_sample().unwrap();
        assert_eq!(s.accel_raw, [0, 0, lsb_per_g], "{range:?}");
        assert!((s.accel_mps2[2] - 9.80665).abs() < 1e-4);
        assert_eq!(s.gyro_raw, [0; 3]);
        let mag = s.mag.expect("magnetometer read with the sample");
        let e = SensorErrors::ideal().earth_field.enu_ut;
        for i in 0..3 {
            assert!(
                (f64::from(mag.field_ut[i]) - e[i]).abs() < 0.08,
                "{:?} vs {e:?}",
                mag.field_ut
            );
        }
    }
}

#[test]
fn sim_driver_fifo_captures_every_sample_for_a_minute() {
    let errors = SensorErrors {
        clock: ClockError::Fixed(0.0123),
        ..SensorErrors::datasheet()
    };
    let h = hat("square", &errors, 70.0);
    let mut delay = h.delay();
    let clock = h.clock().clone();
    let mut imu = Icm20948::new(h, Address::Default);
    let config = Config {
        fifo: Some(FifoContents {
            temperature: true,
            magnetometer: true,
        }),
        ..Config::default()
    };
    imu.init(&mut delay, &config).unwrap();
    // TIMEBASE_CORRECTION_PLL = round(1.23 % / 0.079 %) = 16.
    assert_eq!(imu.timebase_correction(), 16);
    assert!((f64::from(imu.odr_hz()) - 225.0 * (1.0 + 16.0 * 0.00079)).abs() < 1e-3);
    imu.enable_fifo().unwrap();
    let mut buf = [0u8; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 64];
    let mut next = 0u64;
    let mut total = 0u64;
    for _ in 0..(60_000 / 50) {
        clock.advance_ns(50_000_000);
        let r = imu
            .read_fifo_samples(&mut buf, &mut out, Some(0.05))
            .unwrap();
        assert!(!r.overflow);
        assert_eq!(r.first_index, next);
        next += r.packets as u64;
        total += r.packets as u64;
        for s in &out[..r.packets] {
            assert!(s.temp_c.is_some() && s.mag.is_some());
        }
    }
    // 60 s at 225 Hz · 1.0123, within the packets still in the FIFO.
    let want = 60.0 * 225.0 * 1.0123;
    assert!((total as f64 - want).abs() <= 12.0, "{total} vs {want}");
    let hat = imu.destroy();
    let (samples, dropped) = hat.fifo_samples();
    assert_eq!(dropped, 0);
    assert!(samples >= total);
}

#[test]
#[ignore = "30 simulated minutes; run with -- --ignored long_"]
fn long_sim_driver_fifo_30_minutes_without_loss() {
    let h = hat("stationary", &SensorErrors::datasheet(), 1900.0);
    let mut delay = h.delay();
    let clock = h.clock().clone();
    let mut imu = Icm20948::new(h, Address::Default);
    imu.init(&mut delay, &Config::default()).unwrap();
    imu.enable_fifo().unwrap();
    let mut buf = [0u8; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 64];
    let mut total = 0u64;
    for _ in 0..(30 * 60 * 10) {
        clock.advance_ns(100_000_000);
        let r = imu
            .read_fifo_samples(&mut buf, &mut out, Some(0.1))
            .unwrap();
        assert!(!r.overflow);
        total += r.packets as u64;
    }
    let rate = f64::from(imu.odr_hz());
    assert!(
        (total as f64 - 1800.0 * rate).abs() < 0.001 * 1800.0 * rate + 30.0,
        "{total}"
    );
}
