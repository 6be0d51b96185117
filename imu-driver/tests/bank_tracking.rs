//! The selected bank is remembered: no redundant `REG_BANK_SEL` writes.

mod common;
use common::*;

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::delay::NoopDelay;
use imu_driver::GyroRange;

#[test]
fn consecutive_sample_reads_cost_one_transaction_each() {
    let (mut dev, mut i2c) = device_without_mag();
    // init ended in bank 0: three reads, three transactions, no bank write.
    i2c.update_expectations(&[
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
    ]);
    for _ in 0..3 {
        dev.read_sample().unwrap();
    }
    destroy_i2c(dev);
}

#[test]
fn a_bank_is_selected_once_for_a_run_of_accesses_and_again_on_return() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        bank(2),
        wr(B2::GYRO_CONFIG_1, &[0x1D]), // ±1000 dps, DLPFCFG 3, FCHOICE 1
        rd(B2::XG_OFFS_USRH, &[0; 6]),  // still bank 2: no bank write
        bank(0),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
    ]);
    dev.set_gyro_range(&mut NoopDelay::new(), GyroRange::Dps1000)
        .unwrap();
    dev.gyro_offsets().unwrap();
    dev.read_sample().unwrap();
    destroy_i2c(dev);
}

#[test]
fn a_failed_bank_write_leaves_the_bank_unknown_and_it_is_written_again() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        bank(2).with_error(ErrorKind::Other),
        bank(2),
        rd(B2::XG_OFFS_USRH, &[0; 6]),
        bank(0),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
    ]);
    assert!(dev.gyro_offsets().is_err());
    dev.gyro_offsets().unwrap();
    dev.read_sample().unwrap();
    destroy_i2c(dev);
}

#[test]
fn a_failed_register_access_keeps_the_known_bank() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        rd(B0::ACCEL_XOUT_H, &[0; 14]).with_error(ErrorKind::Other),
        rd(B0::ACCEL_XOUT_H, &[0; 14]),
    ]);
    assert!(dev.read_sample().is_err());
    dev.read_sample().unwrap();
    destroy_i2c(dev);
}

#[test]
fn before_init_the_bank_is_unknown_so_it_is_selected() {
    let mut dev = imu_driver::Icm20948::new(
        embedded_hal_mock::eh1::i2c::Mock::new(&[bank(0), rd(B0::ACCEL_XOUT_H, &[0; 23])]),
        imu_driver::Address::Default,
    );
    dev.read_sample().unwrap();
    destroy_i2c(dev);
}
