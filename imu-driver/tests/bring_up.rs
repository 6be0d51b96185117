//! Bring-up: the exact sequence, the waits, the id check, and every error path of `init`.

mod common;
use common::*;

use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
use embedded_hal_mock::eh1::delay::{CheckedDelay, NoopDelay, Transaction as DelayTrans};
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cTrans};
use imu_driver::{Address, Config, ConfigError, Error, Icm20948, MagMode};

#[test]
fn new_does_no_io_and_destroy_gives_the_bus_back() {
    let dev = Icm20948::new(I2cMock::new(&[]), Address::Default);
    assert_eq!(dev.address(), 0x68);
    destroy_i2c(dev);
    for (address, expected) in [(Address::Alternative, 0x69), (Address::Custom(0x42), 0x42)] {
        let dev = Icm20948::new(I2cMock::new(&[]), address);
        assert_eq!(dev.address(), expected);
        destroy_i2c(dev);
    }
}

#[test]
fn default_bring_up_is_the_exact_sequence_with_the_documented_waits() {
    let mut i2c = I2cMock::new(&default_init(0));
    let mut delay = CheckedDelay::new(&[
        DelayTrans::delay_ms(100),  // after DEVICE_RESET
        DelayTrans::delay_ms(35),   // after waking: gyro start-up
        DelayTrans::delay_us(100),  // AK09916 power-down before a new mode
        DelayTrans::delay_us(8890), // two 225 Hz periods: the next read is at the new settings
    ]);
    let mut dev = Icm20948::new(i2c.clone(), Address::Default);
    dev.init(&mut delay, &Config::default()).unwrap();
    delay.done();
    assert_eq!(dev.config(), &Config::PROJECT_DEFAULT);
    assert_eq!(dev.nominal_odr_hz(), 225.0);
    drop(dev);
    i2c.done();
}

#[test]
fn bring_up_talks_to_the_alternative_address() {
    let seq = [
        I2cTrans::write(0x69, vec![REG_BANK_SEL, 0x00]),
        I2cTrans::write_read(0x69, vec![B0::WHO_AM_I], vec![0xEA]),
        I2cTrans::write(0x69, vec![B0::PWR_MGMT_1, 0x80]).with_error(ErrorKind::Other),
    ];
    let mut dev = Icm20948::new(I2cMock::new(&seq), Address::Alternative);
    assert_eq!(
        dev.init(&mut NoopDelay::new(), &Config::default()),
        Err(Error::I2c(ErrorKind::Other))
    );
    destroy_i2c(dev);
}

#[test]
fn lab_vendor_preset_writes_its_ranges_filters_and_dividers() {
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::LAB_VENDOR
    };
    let mut seq = reset_and_wake();
    // Gyro: DLPFCFG 6, ±1000 dps (FS_SEL 2), FCHOICE 1 = 0x35; accel: DLPFCFG 6, ±2 g = 0x31.
    seq.extend(rates(true, 7, 0x35, 7, 0x31));
    seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
    seq.extend([bank(0), wr(B0::FIFO_MODE, &[0x01])]);
    let (dev, _) = initialized(&config, &seq);
    assert_eq!(dev.nominal_odr_hz(), 140.625);
    destroy_i2c(dev);
}

#[test]
fn no_fifo_no_odr_align_and_a_12_bit_accel_divider() {
    let config = Config {
        magnetometer: MagMode::Off,
        fifo: None,
        odr_align: false,
        accel_divider: 0x0FFF, // the largest
        ..Config::default()
    };
    let mut seq = reset_and_wake();
    seq.extend(rates(false, 4, 0x1B, 0x0FFF, 0x1B));
    seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
    let (dev, _) = initialized(&config, &seq);
    assert!((dev.config().accel_odr_hz() - 1125.0 / 4096.0).abs() < 1e-6);
    destroy_i2c(dev);
}

#[test]
fn wrong_device_id_is_named_and_nothing_is_reset() {
    let mut dev = Icm20948::new(
        I2cMock::new(&[bank(0), rd(B0::WHO_AM_I, &[0x71])]),
        Address::Default,
    );
    let err = dev
        .init(&mut NoopDelay::new(), &Config::default())
        .unwrap_err();
    assert_eq!(err, Error::UnexpectedDeviceId(0x71));
    let msg = err.to_string();
    assert!(msg.contains("0x71") && msg.contains("0xEA"), "{msg}");
    destroy_i2c(dev);
}

#[test]
fn nack_on_the_first_access_names_the_address_and_the_other_one() {
    let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    let mut dev = Icm20948::new(
        I2cMock::new(&[I2cTrans::write(DEV_ADDR, vec![REG_BANK_SEL, 0]).with_error(nack)]),
        Address::Default,
    );
    let err = dev
        .init(&mut NoopDelay::new(), &Config::default())
        .unwrap_err();
    assert_eq!(
        err,
        Error::NotFound {
            address: 0x68,
            error: nack
        }
    );
    let msg = err.to_string();
    assert!(
        msg.starts_with("nothing acknowledged I2C address 0x68 (NoAcknowledge(Address))")
            && msg.contains("AD0 pin is high, it is at 0x69 (Address::Alternative)"),
        "{msg}"
    );
    destroy_i2c(dev);
    // At the alternative address, the hint is the other way round.
    let mut dev = Icm20948::new(
        I2cMock::new(&[I2cTrans::write(0x69, vec![REG_BANK_SEL, 0]).with_error(nack)]),
        Address::Alternative,
    );
    let msg = dev
        .init(&mut NoopDelay::new(), &Config::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("nothing acknowledged I2C address 0x69")
            && msg.contains("at 0x68 (Address::Default) if its AD0 pin is low"),
        "{msg}"
    );
    destroy_i2c(dev);
}

#[test]
fn another_bus_error_on_the_first_access_is_reported_as_it_is() {
    let mut dev = Icm20948::new(
        I2cMock::new(&[
            bank(0),
            rd(B0::WHO_AM_I, &[0xEA]).with_error(ErrorKind::Other),
        ]),
        Address::Default,
    );
    assert_eq!(
        dev.init(&mut NoopDelay::new(), &Config::default()),
        Err(Error::I2c(ErrorKind::Other))
    );
    destroy_i2c(dev);
}

#[test]
fn nack_during_reset_then_a_retry_reselects_the_bank() {
    let mut seq = vec![
        bank(0),
        rd(B0::WHO_AM_I, &[0xEA]),
        wr(B0::PWR_MGMT_1, &[0x80]).with_error(ErrorKind::Other),
    ];
    // The bank is unknown after the failed reset, so the retry selects it again.
    seq.extend(init_without_mag(0));
    let mut i2c = I2cMock::new(&seq);
    let mut dev = Icm20948::new(i2c.clone(), Address::Default);
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    assert_eq!(
        dev.init(&mut NoopDelay::new(), &config),
        Err(Error::I2c(ErrorKind::Other))
    );
    dev.init(&mut NoopDelay::new(), &config).unwrap();
    drop(dev);
    i2c.done();
}

#[test]
fn nack_while_configuring_rates_is_reported() {
    let mut seq = reset_and_wake();
    seq.extend([
        bank(2),
        wr(B2::ODR_ALIGN_EN, &[0x01]),
        wr(B2::GYRO_SMPLRT_DIV, &[4]).with_error(ErrorKind::Other),
    ]);
    let mut dev = Icm20948::new(I2cMock::new(&seq), Address::Default);
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    assert_eq!(
        dev.init(&mut NoopDelay::new(), &config),
        Err(Error::I2c(ErrorKind::Other))
    );
    destroy_i2c(dev);
}

#[test]
fn invalid_config_is_rejected_before_any_io() {
    let mut dev = Icm20948::new(I2cMock::new(&[]), Address::Default);
    let config = Config {
        accel_divider: 5000,
        ..Config::default()
    };
    let err = dev.init(&mut NoopDelay::new(), &config).unwrap_err();
    assert_eq!(
        err,
        Error::InvalidConfig(ConfigError::AccelDividerOutOfRange(5000))
    );
    assert_eq!(
        err.to_string(),
        "invalid ICM-20948 configuration: accel_divider 5000 does not fit ACCEL_SMPLRT_DIV (0..=4095)"
    );
    destroy_i2c(dev);
}

#[test]
fn works_on_a_shared_bus() {
    use core::cell::RefCell;
    use embedded_hal_bus::i2c::RefCellDevice;

    let mut seq = init_without_mag(0);
    // Another driver on the same bus talks to the LPS22HB at 0x5C in between.
    seq.push(I2cTrans::write_read(0x5C, vec![0x0F], vec![0xB1]));
    seq.push(rd(B0::ACCEL_XOUT_H, &[0; 14]));
    let bus = RefCell::new(I2cMock::new(&seq));
    {
        let mut imu = Icm20948::new(RefCellDevice::new(&bus), Address::Default);
        let mut other = RefCellDevice::new(&bus);
        let config = Config {
            magnetometer: MagMode::Off,
            ..Config::default()
        };
        imu.init(&mut NoopDelay::new(), &config).unwrap();
        let mut id = [0];
        embedded_hal::i2c::I2c::write_read(&mut other, 0x5C, &[0x0F], &mut id).unwrap();
        assert_eq!(id, [0xB1]);
        imu.read_sample().unwrap();
    }
    bus.into_inner().done();
}

/// Bring-up without magnetometer or FIFO, with these filter register values and the
/// waits; returns the accel and gyro output rates, Hz.
fn init_with_filters(
    accel: imu_driver::AccelDlpf,
    gyro: imu_driver::GyroDlpf,
    gyro_cfg1: u8,
    accel_cfg: u8,
) -> (f32, f32) {
    let config = Config {
        accel_dlpf: accel,
        gyro_dlpf: gyro,
        magnetometer: MagMode::Off,
        fifo: None,
        ..Config::default()
    };
    let mut seq = reset_and_wake();
    seq.extend(rates(true, 4, gyro_cfg1, 4, accel_cfg));
    seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
    // Two sample periods after the set-up: 112 µs at 9 kHz, 4445 µs at 225 Hz.
    let wait_us = if gyro == imu_driver::GyroDlpf::Bypass {
        224
    } else {
        8890
    };
    let mut delay = CheckedDelay::new(&[
        DelayTrans::delay_ms(100),
        DelayTrans::delay_ms(35),
        DelayTrans::delay_us(wait_us),
    ]);
    let mut dev = Icm20948::new(I2cMock::new(&seq), Address::Default);
    dev.init(&mut delay, &config).unwrap();
    delay.done();
    let odr_hz = (dev.config().accel_odr_hz(), dev.config().gyro_odr_hz());
    destroy_i2c(dev);
    odr_hz
}

#[test]
fn every_filter_setting_writes_its_dlpfcfg_and_states_the_datasheet_bandwidths() {
    use imu_driver::{AccelDlpf as A, GyroDlpf as G};
    // DS-000189 Table 18: (FCHOICE, DLPFCFG, 3 dB bandwidth, noise bandwidth).
    for (dlpf, fchoice, cfg, bw, nbw) in [
        (A::Bypass, 0, 0, 1209.0, 1248.0),
        (A::Hz246, 1, 1, 246.0, 265.0),
        (A::Hz111, 1, 2, 111.4, 136.0),
        (A::Hz50, 1, 3, 50.4, 68.8),
        (A::Hz24, 1, 4, 23.9, 34.4),
        (A::Hz11_5, 1, 5, 11.5, 17.0),
        (A::Hz5_7, 1, 6, 5.7, 8.3),
        (A::Hz473, 1, 7, 473.0, 499.0),
    ] {
        assert_eq!(
            (dlpf.bandwidth_hz(), dlpf.noise_bandwidth_hz()),
            (bw, nbw),
            "{dlpf:?}"
        );
        // ACCEL_CONFIG: DLPFCFG << 3 | FS_SEL 1 (±4 g) << 1 | FCHOICE.
        let odr_hz = init_with_filters(dlpf, G::Hz51, 0x1B, (cfg << 3) | 0x02 | fchoice);
        // Bypassed, the accelerometer runs at 4.5 kHz whatever the divider.
        let accel_odr_hz = if fchoice == 0 { 4500.0 } else { 225.0 };
        assert_eq!(odr_hz, (accel_odr_hz, 225.0), "{dlpf:?}");
    }
    // Table 16.
    for (dlpf, fchoice, cfg, bw, nbw) in [
        (G::Bypass, 0, 0, 12106.0, 12316.0),
        (G::Hz197, 1, 0, 196.6, 229.8),
        (G::Hz152, 1, 1, 151.8, 187.6),
        (G::Hz120, 1, 2, 119.5, 154.3),
        (G::Hz51, 1, 3, 51.2, 73.3),
        (G::Hz24, 1, 4, 23.9, 35.9),
        (G::Hz11_6, 1, 5, 11.6, 17.8),
        (G::Hz5_7, 1, 6, 5.7, 8.9),
        (G::Hz361, 1, 7, 361.4, 376.5),
    ] {
        assert_eq!(
            (dlpf.bandwidth_hz(), dlpf.noise_bandwidth_hz()),
            (bw, nbw),
            "{dlpf:?}"
        );
        // GYRO_CONFIG_1: DLPFCFG << 3 | FS_SEL 1 (±500 dps) << 1 | FCHOICE.
        let odr_hz = init_with_filters(A::Hz50, dlpf, (cfg << 3) | 0x02 | fchoice, 0x1B);
        // Bypassed, the gyroscope runs at 9 kHz.
        let gyro_odr_hz = if fchoice == 0 { 9000.0 } else { 225.0 };
        assert_eq!(odr_hz, (225.0, gyro_odr_hz), "{dlpf:?}");
    }
}
