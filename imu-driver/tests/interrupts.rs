//! INT1 pin configuration and data-ready status.

mod common;
use common::*;

use embedded_hal::i2c::ErrorKind;
use imu_driver::{Config, InterruptConfig, MagMode};

#[test]
fn init_writes_the_pin_and_its_sources() {
    let config = Config {
        magnetometer: MagMode::Off,
        interrupt: InterruptConfig {
            active_low: true,
            open_drain: true,
            latch: true,
            clear_on_any_read: true,
            data_ready: true,
            fifo_overflow: true,
        },
        ..Config::default()
    };
    let mut seq = reset_and_wake();
    seq.extend(rates(true, 4, 0x1B, 4, 0x1B));
    seq.extend([
        bank(1),
        rd(B1::TIMEBASE_CORRECTION_PLL, &[0]),
        bank(0),
        wr(B0::INT_PIN_CFG, &[0xF0]), // ACTL | OPEN | LATCH_EN | ANYRD_2CLEAR
        wr(B0::INT_ENABLE_1, &[0x01]), // RAW_DATA_0_RDY_EN
        wr(B0::INT_ENABLE_2, &[0x1F]), // FIFO_OVERFLOW_EN
        wr(B0::FIFO_MODE, &[0x01]),
    ]);
    let (dev, _) = initialized(&config, &seq);
    destroy_i2c(dev);
}

#[test]
fn only_changed_registers_are_written() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        wr(B0::INT_PIN_CFG, &[0x20]),
        wr(B0::INT_ENABLE_1, &[0x01]),
        // Same again: nothing to write. Then only the level changes.
        wr(B0::INT_PIN_CFG, &[0xA0]),
    ]);
    let latched = InterruptConfig {
        latch: true,
        data_ready: true,
        ..InterruptConfig::default()
    };
    dev.set_interrupt(&latched).unwrap();
    dev.set_interrupt(&latched).unwrap();
    dev.set_interrupt(&InterruptConfig {
        active_low: true,
        ..latched
    })
    .unwrap();
    assert!(dev.config().interrupt.active_low);
    destroy_i2c(dev);
}

#[test]
fn a_failed_write_is_written_again_next_time() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        wr(B0::INT_PIN_CFG, &[0x20]).with_error(ErrorKind::Other),
        wr(B0::INT_PIN_CFG, &[0x20]),
    ]);
    let latched = InterruptConfig {
        latch: true,
        ..InterruptConfig::default()
    };
    assert!(dev.set_interrupt(&latched).is_err());
    dev.set_interrupt(&latched).unwrap();
    destroy_i2c(dev);
}

#[test]
fn data_ready_reads_int_status_1() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[rd(B0::INT_STATUS_1, &[0x01]), rd(B0::INT_STATUS_1, &[0xFE])]);
    assert!(dev.data_ready().unwrap());
    assert!(!dev.data_ready().unwrap());
    destroy_i2c(dev);
}
