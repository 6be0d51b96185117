//! `TIMEBASE_CORRECTION_PLL` and the corrected output data rate.

mod common;
use common::*;

#[test]
fn the_correction_read_at_init_scales_the_output_data_rate() {
    // 0x0C = +12 LSB: the clock runs 12 × 0.079 % = 0.948 % fast.
    let (dev, _) = imu_driver_init(0x0C);
    assert_eq!(dev.timebase_correction(), 12);
    assert_eq!(dev.nominal_odr_hz(), 225.0);
    assert!(
        (dev.odr_hz() - 225.0 * 1.00948).abs() < 1e-3,
        "{}",
        dev.odr_hz()
    );
    assert!((dev.sample_period_s() - 1.0 / (225.0 * 1.00948)).abs() < 1e-9);
    destroy_i2c(dev);

    // 0xF6 = -10 LSB: 0.79 % slow.
    let (dev, _) = imu_driver_init(0xF6);
    assert_eq!(dev.timebase_correction(), -10);
    assert!((dev.odr_hz() - 225.0 * (1.0 - 0.0079)).abs() < 1e-3);
    destroy_i2c(dev);
}

fn imu_driver_init(
    tbc: u8,
) -> (
    imu_driver::Icm20948<embedded_hal_mock::eh1::i2c::Mock>,
    embedded_hal_mock::eh1::i2c::Mock,
) {
    let config = imu_driver::Config {
        magnetometer: imu_driver::MagMode::Off,
        ..imu_driver::Config::default()
    };
    initialized(&config, &init_without_mag(tbc))
}
