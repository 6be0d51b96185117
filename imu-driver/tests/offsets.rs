//! Gyro and accel offset registers: write, read back, cancel a measured bias.

mod common;
use common::*;

use imu_driver::offsets::{ACCEL_OFFSET_MPS2_PER_LSB, GYRO_OFFSET_RAD_S_PER_LSB};
use imu_driver::{ConfigError, Error};

#[test]
fn gyro_offsets_are_one_big_endian_burst() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        bank(2),
        wr(B2::XG_OFFS_USRH, &[0x80, 0x00, 0xFF, 0xFF, 0x7F, 0xFF]),
        rd(B2::XG_OFFS_USRH, &[0x80, 0x00, 0xFF, 0xFF, 0x7F, 0xFF]),
    ]);
    dev.set_gyro_offsets([-32768, -1, 32767]).unwrap();
    assert_eq!(dev.gyro_offsets().unwrap(), [-32768, -1, 32767]);
    destroy_i2c(dev);
}

#[test]
fn accel_offsets_are_15_bit_and_keep_the_reserved_bit() {
    let (mut dev, mut i2c) = device_without_mag();
    // Current trim: X = 0x1234 >> 1 with reserved bit 1, Y = -1, Z = 0.
    i2c.update_expectations(&[
        bank(1),
        rd(B1::XA_OFFS_H, &[0x12, 0x35]),
        wr(B1::XA_OFFS_H, &[0x80, 0x01]), // -16384: H = 0x80, L = 0, reserved bit 1 kept
        rd(B1::YA_OFFS_H, &[0xFF, 0xFE]),
        wr(B1::YA_OFFS_H, &[0x7F, 0xFE]), // 16383, reserved bit 0 kept
        rd(B1::ZA_OFFS_H, &[0x00, 0x00]),
        wr(B1::ZA_OFFS_H, &[0xFF, 0xFE]), // -1
        rd(B1::XA_OFFS_H, &[0x80, 0x01]),
        rd(B1::YA_OFFS_H, &[0x7F, 0xFE]),
        rd(B1::ZA_OFFS_H, &[0xFF, 0xFE]),
    ]);
    dev.set_accel_offsets([-16384, 16383, -1]).unwrap();
    assert_eq!(dev.accel_offsets().unwrap(), [-16384, 16383, -1]);
    destroy_i2c(dev);
}

#[test]
fn out_of_range_accel_offsets_are_rejected_before_any_write() {
    let (mut dev, _i2c) = device_without_mag();
    assert_eq!(
        dev.set_accel_offsets([0, 16384, 0]),
        Err(Error::InvalidConfig(ConfigError::OffsetOutOfRange))
    );
    destroy_i2c(dev);
}

#[test]
fn cancelling_a_gyro_bias_subtracts_it_from_the_current_offsets() {
    let (mut dev, mut i2c) = device_without_mag();
    // Bias of +10, -3.4 and 0 LSB of the offset register.
    let bias = [
        10.0 * GYRO_OFFSET_RAD_S_PER_LSB,
        -3.4 * GYRO_OFFSET_RAD_S_PER_LSB,
        0.0,
    ];
    i2c.update_expectations(&[
        bank(2),
        rd(B2::XG_OFFS_USRH, &[0x00, 0x64, 0xFF, 0x9C, 0x00, 0x00]), // 100, -100, 0
        wr(B2::XG_OFFS_USRH, &[0x00, 0x5A, 0xFF, 0x9F, 0x00, 0x00]), // 90, -97, 0
    ]);
    assert_eq!(dev.cancel_gyro_bias(bias).unwrap(), [90, -97, 0]);
    destroy_i2c(dev);
}

#[test]
fn cancelling_an_accel_bias_that_does_not_fit_writes_nothing() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        bank(1),
        rd(B1::XA_OFFS_H, &[0x7F, 0xFE]), // 16383: already at the top
        rd(B1::YA_OFFS_H, &[0x00, 0x00]),
        rd(B1::ZA_OFFS_H, &[0x00, 0x00]),
    ]);
    let bias = [-2.0 * ACCEL_OFFSET_MPS2_PER_LSB, 0.0, 0.0];
    assert_eq!(
        dev.cancel_accel_bias(bias),
        Err(Error::InvalidConfig(ConfigError::OffsetOutOfRange))
    );
    destroy_i2c(dev);
}

#[test]
fn a_non_finite_bias_is_rejected() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[bank(2), rd(B2::XG_OFFS_USRH, &[0; 6])]);
    assert!(dev.cancel_gyro_bias([f32::NAN, 0.0, 0.0]).is_err());
    destroy_i2c(dev);
}
