//! The health check: what it reads, and what it makes of a chip that was reset, one that is
//! fine, and a magnetometer that stopped answering.

mod common;
use common::*;

use embedded_hal_mock::eh1::delay::NoopDelay;
use imu_driver::Health;

/// Bank 0 from `WHO_AM_I` to `PWR_MGMT_1`, as the chip returns them.
fn regs(who: u8, user_ctrl: u8, lp_config: u8, pwr_mgmt_1: u8) -> [u8; 7] {
    [who, 0, 0, user_ctrl, 0, lp_config, pwr_mgmt_1]
}

#[test]
fn a_running_chip_is_healthy_in_two_transactions() {
    let (mut dev, mut i2c) = default_device();
    i2c.update_expectations(&[
        // USER_CTRL.I2C_MST_EN as init left it; DEVICE_RESET clears itself.
        rd(B0::WHO_AM_I, &regs(0xEA, 0x20, 0x00, 0x01)),
        rd(B0::I2C_MST_STATUS, &[0x00]),
    ]);
    let h = dev.health().unwrap();
    assert_eq!(
        h,
        Health {
            who_am_i: 0xEA,
            configured: true,
            mag_nack: false
        }
    );
    assert!(h.is_ok());
    destroy_i2c(dev);
}

#[test]
fn a_reset_chip_is_seen_asleep_with_its_fifo_off() {
    let (mut dev, mut i2c) = default_device();
    i2c.update_expectations(&[
        wr(B0::FIFO_EN_2, &[0x1E]),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]),
        rd(B0::WHO_AM_I, &regs(0xEA, 0x60, 0x00, 0x01)),
        rd(B0::I2C_MST_STATUS, &[0x00]),
        // Power-on values: asleep (0x41), aux master duty-cycled (0x40), FIFO off.
        rd(B0::WHO_AM_I, &regs(0xEA, 0x00, 0x40, 0x41)),
        rd(B0::I2C_MST_STATUS, &[0x00]),
        // Only the FIFO enable lost.
        rd(B0::WHO_AM_I, &regs(0xEA, 0x20, 0x00, 0x01)),
        rd(B0::I2C_MST_STATUS, &[0x00]),
    ]);
    dev.enable_fifo().unwrap();
    assert!(dev.health().unwrap().is_ok());
    let h = dev.health().unwrap();
    assert!(!h.configured && !h.is_ok(), "{h:?}");
    assert!(!dev.health().unwrap().configured);
    destroy_i2c(dev);
}

#[test]
fn another_chip_is_not_healthy() {
    let (mut dev, mut i2c) = device_without_mag();
    // No magnetometer: one transaction.
    i2c.update_expectations(&[rd(B0::WHO_AM_I, &regs(0x05, 0x00, 0x00, 0x01))]);
    let h = dev.health().unwrap();
    assert_eq!((h.who_am_i, h.configured, h.is_ok()), (0x05, true, false));
    destroy_i2c(dev);
}

#[test]
fn a_magnetometer_that_stopped_answering_is_reported_and_restarted() {
    let (mut dev, mut i2c) = default_device();
    let mut expect = vec![
        rd(B0::WHO_AM_I, &regs(0xEA, 0x20, 0x00, 0x01)),
        rd(B0::I2C_MST_STATUS, &[0x01]), // I2C_SLV0_NACK
    ];
    // The restart is init's magnetometer set-up (from bank 0).
    expect.extend(mag_setup(0x08));
    i2c.update_expectations(&expect);
    let h = dev.health().unwrap();
    assert!(h.is_ok() && h.mag_nack, "{h:?}");
    dev.restart_magnetometer(&mut NoopDelay::new()).unwrap();
    destroy_i2c(dev);
}
