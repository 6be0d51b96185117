//! The AK09916 through the auxiliary master: set-up, reads, frame mapping, flags, errors.

mod common;
use common::*;

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::i2c::Mock as I2cMock;
use imu_driver::{Address, Config, ConfigError, Error, FifoContents, Icm20948, MagMode, MagSample};

/// Bring-up up to the first slave-4 read of WIA1, whose status poll answers `status`.
fn until_first_status() -> Vec<embedded_hal_mock::eh1::i2c::Transaction> {
    let mut t = reset_and_wake();
    t.extend([
        wr(B0::USER_CTRL, &[0x20]),
        bank(3),
        wr(B3::I2C_MST_CTRL, &[0x07]),
        wr(B3::I2C_SLV4_ADDR, &[0x80 | Ak::ADDR, Ak::WIA1, 0x80]),
        bank(0),
    ]);
    t
}

fn init_error(seq: &[embedded_hal_mock::eh1::i2c::Transaction]) -> Error<ErrorKind> {
    let mut dev = Icm20948::new(I2cMock::new(seq), Address::Default);
    let err = dev
        .init(&mut NoopDelay::new(), &Config::default())
        .unwrap_err();
    destroy_i2c(dev);
    err
}

#[test]
fn every_continuous_mode_is_set_with_its_cntl2_code() {
    for (mode, code) in [
        (MagMode::Continuous10Hz, 0x02),
        (MagMode::Continuous20Hz, 0x04),
        (MagMode::Continuous50Hz, 0x06),
        (MagMode::Continuous100Hz, 0x08),
    ] {
        let mut seq = reset_and_wake();
        seq.extend(mag_setup(code));
        seq.extend(rates(true, 4, 0x1B, 4, 0x1B));
        seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
        seq.extend([bank(0), wr(B0::FIFO_MODE, &[0x01])]);
        let config = Config {
            magnetometer: mode,
            ..Config::default()
        };
        let (dev, _) = initialized(&config, &seq);
        assert_eq!(
            dev.config().magnetometer.odr_hz(),
            [10.0, 20.0, 50.0, 100.0][usize::from(code / 2 - 1)]
        );
        destroy_i2c(dev);
    }
}

#[test]
fn a_sample_read_carries_the_field_in_the_same_burst() {
    let (mut dev, mut i2c) = default_device();
    let mut bytes = be_words(&[0, 0, 8192, 0, 0, 0, 0]);
    // ST1 = DRDY; HX = 100, HY = -200, HZ = -32768 (AK09916 frame).
    bytes.extend(mag_bytes(0x01, [100, -200, -32768], 0x00));
    i2c.update_expectations(&[rd(B0::ACCEL_XOUT_H, &bytes)]);
    let s = dev.read_sample().unwrap();
    let mag = s.mag.unwrap();
    assert_eq!(mag.raw, [100, -200, -32768]);
    // Body frame: (mx, -my, -mz) · 0.15 µT.
    for (got, want) in mag.field_ut.iter().zip([15.0, 30.0, 4915.2]) {
        assert!((got - want).abs() < 1e-3, "{:?}", mag.field_ut);
    }
    assert!(mag.data_ready && !mag.data_overrun && !mag.overflow);
    destroy_i2c(dev);
}

#[test]
fn flags_and_little_endian_edges_decode() {
    for (raw, st1, st2) in [
        ([-32768_i16, -1, 0], 0x03_u8, 0x08_u8),
        ([1, 32767, -1], 0x00, 0x00),
    ] {
        let b: [u8; 9] = mag_bytes(st1, raw, st2).try_into().unwrap();
        let m = MagSample::from_bytes(&b);
        assert_eq!(m.raw, raw);
        assert_eq!(m.field_ut[0], f32::from(raw[0]) * 0.15);
        assert_eq!(m.field_ut[1], -f32::from(raw[1]) * 0.15);
        assert_eq!(m.field_ut[2], -f32::from(raw[2]) * 0.15);
        assert_eq!(m.data_ready, st1 & 1 != 0);
        assert_eq!(m.data_overrun, st1 & 2 != 0);
        assert_eq!(m.overflow, st2 & 8 != 0);
    }
}

#[test]
fn read_magnetometer_reads_the_copy_and_rejects_an_overflow() {
    let (mut dev, mut i2c) = default_device();
    i2c.update_expectations(&[
        rd(
            B0::EXT_SLV_SENS_DATA_00,
            &mag_bytes(0x01, [10, 20, 30], 0x00),
        ),
        rd(
            B0::EXT_SLV_SENS_DATA_00,
            &mag_bytes(0x01, [10, 20, 30], 0x08),
        ),
    ]);
    let m = dev.read_magnetometer().unwrap();
    for (got, want) in m.field_ut.iter().zip([1.5, -3.0, -4.5]) {
        assert!((got - want).abs() < 1e-5, "{:?}", m.field_ut);
    }
    assert_eq!(dev.read_magnetometer(), Err(Error::MagnetometerOverflow));
    destroy_i2c(dev);
}

#[test]
fn read_magnetometer_when_off_is_an_error_without_io() {
    let (mut dev, _i2c) = device_without_mag();
    assert!(matches!(
        dev.read_magnetometer(),
        Err(Error::InvalidConfig(_))
    ));
    destroy_i2c(dev);
}

#[test]
fn an_absent_magnetometer_nacks_on_the_aux_bus() {
    let mut seq = until_first_status();
    seq.push(rd(B0::I2C_MST_STATUS, &[SLV4_DONE | SLV4_NACK]));
    assert_eq!(init_error(&seq), Error::MagnetometerNotFound);
}

#[test]
fn a_silent_aux_bus_times_out_after_a_bounded_number_of_polls() {
    let mut seq = until_first_status();
    // At the reset rate (1125 Hz) the budget is (5 ms + 3 periods) / 1 ms = 8 polls.
    for _ in 0..8 {
        seq.push(rd(B0::I2C_MST_STATUS, &[0x00]));
    }
    assert_eq!(init_error(&seq), Error::MagnetometerTimeout);
}

/// A mode change on `dev` whose aux bus never answers: the CNTL2 write's status is polled
/// exactly `polls` times, then it times out.
fn mode_change_times_out_after(mut dev: Icm20948<I2cMock>, mut i2c: I2cMock, polls: usize) {
    let mut seq = vec![bank(3)];
    seq.extend(mag_write(Ak::CNTL2, 0x00));
    seq.pop();
    seq.extend((0..polls).map(|_| rd(B0::I2C_MST_STATUS, &[0x00])));
    i2c.update_expectations(&seq);
    assert_eq!(
        dev.set_magnetometer_mode(&mut NoopDelay::new(), MagMode::Continuous10Hz),
        Err(Error::MagnetometerTimeout)
    );
    destroy_i2c(dev);
}

#[test]
fn at_225_hz_the_poll_budget_covers_three_sample_periods() {
    let (dev, i2c) = default_device();
    // Divider 4: a period of 4445 µs, so (5 ms + 3 × 4445 µs) / 1 ms = 19 polls.
    mode_change_times_out_after(dev, i2c, 19);
}

#[test]
fn with_the_gyro_filter_bypassed_the_poll_budget_is_for_9_khz() {
    let config = Config {
        gyro_dlpf: imu_driver::GyroDlpf::Bypass,
        fifo: None,
        ..Config::default()
    };
    let mut seq = reset_and_wake();
    seq.extend(mag_setup(0x08));
    // GYRO_CONFIG_1: FS_SEL 1 << 1, FCHOICE 0.
    seq.extend(rates(true, 4, 0x02, 4, 0x1B));
    seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
    let (dev, i2c) = initialized(&config, &seq);
    // (5 ms + 3 × 112 µs) / 1 ms = 6 polls (the divider of 4 would give 19).
    mode_change_times_out_after(dev, i2c, 6);
}

#[test]
fn another_device_at_the_magnetometer_address_is_named() {
    let mut seq = reset_and_wake();
    seq.extend([
        wr(B0::USER_CTRL, &[0x20]),
        bank(3),
        wr(B3::I2C_MST_CTRL, &[0x07]),
    ]);
    seq.extend(mag_read(Ak::WIA1, 0x48));
    seq.extend(mag_read(Ak::WIA2, 0x0C)); // an AK09918
    let err = init_error(&seq);
    assert_eq!(
        err,
        Error::UnexpectedMagnetometerId {
            wia1: 0x48,
            wia2: 0x0C
        }
    );
    assert!(err.to_string().contains("0x0C"));
}

#[test]
fn a_bus_error_during_polling_is_reported() {
    let mut seq = until_first_status();
    seq.push(rd(B0::I2C_MST_STATUS, &[0]).with_error(ErrorKind::Other));
    assert_eq!(init_error(&seq), Error::I2c(ErrorKind::Other));
}

#[test]
fn changing_the_mode_powers_down_first() {
    let (mut dev, mut i2c) = default_device();
    let mut seq = vec![bank(3)];
    seq.extend(mag_write(Ak::CNTL2, 0x00));
    seq.push(bank(3));
    seq.extend(mag_write(Ak::CNTL2, 0x02));
    i2c.update_expectations(&seq);
    dev.set_magnetometer_mode(&mut NoopDelay::new(), MagMode::Continuous10Hz)
        .unwrap();
    assert_eq!(dev.config().magnetometer, MagMode::Continuous10Hz);
    destroy_i2c(dev);
}

#[test]
fn switching_off_stops_slave_0_and_the_master_and_shortens_the_sample_read() {
    let (mut dev, mut i2c) = default_device();
    let mut seq = vec![bank(3)];
    seq.extend(mag_write(Ak::CNTL2, 0x00));
    seq.extend([
        bank(3),
        wr(B3::I2C_SLV0_CTRL, &[0x00]),
        bank(0),
        wr(B0::USER_CTRL, &[0x00]),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
    ]);
    i2c.update_expectations(&seq);
    dev.set_magnetometer_mode(&mut NoopDelay::new(), MagMode::Off)
        .unwrap();
    assert_eq!(dev.read_sample().unwrap().mag, None);
    destroy_i2c(dev);
}

#[test]
fn switching_off_while_the_fifo_carries_the_field_is_refused_without_io() {
    let config = Config {
        fifo: Some(FifoContents {
            temperature: false,
            magnetometer: true,
        }),
        ..Config::default()
    };
    let (mut dev, _i2c) = initialized(&config, &default_init(0));
    assert_eq!(
        dev.set_magnetometer_mode(&mut NoopDelay::new(), MagMode::Off),
        Err(Error::InvalidConfig(ConfigError::FifoMagnetometerWhileOff))
    );
    assert_eq!(dev.config().magnetometer, MagMode::Continuous100Hz);
    destroy_i2c(dev);
}

#[test]
fn switching_on_later_probes_the_magnetometer() {
    let (mut dev, mut i2c) = device_without_mag();
    let mut seq = mag_setup(0x06);
    seq.extend([bank(0), rd(B0::ACCEL_XOUT_H, &[0; 23])]);
    i2c.update_expectations(&seq);
    dev.set_magnetometer_mode(&mut NoopDelay::new(), MagMode::Continuous50Hz)
        .unwrap();
    assert!(dev.read_sample().unwrap().mag.is_some());
    destroy_i2c(dev);
}
