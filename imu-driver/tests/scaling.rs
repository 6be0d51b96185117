//! Decoding and scaling: two's complement at the edges, every full scale, saturation,
//! temperature.

mod common;
use common::*;

use embedded_hal_mock::eh1::delay::NoopDelay;
use imu_driver::{AccelRange, Decoder, FifoLayout, GyroRange, Sample};

const G: f32 = 9.80665;
const EDGES: [i16; 5] = [-32768, -1, 0, 1, 32767];

fn read_with(
    dev: &mut imu_driver::Icm20948<embedded_hal_mock::eh1::i2c::Mock>,
    i2c: &mut embedded_hal_mock::eh1::i2c::Mock,
    words: &[i16; 7],
) -> Sample {
    i2c.update_expectations(&[rd(B0::ACCEL_XOUT_H, &be_words(words))]);
    dev.read_sample().unwrap()
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1.0)
}

#[test]
fn twos_complement_is_right_at_every_edge() {
    let (mut dev, mut i2c) = device_without_mag();
    for &v in &EDGES {
        let s = read_with(&mut dev, &mut i2c, &[v, v, v, v, v, v, v]);
        assert_eq!(s.accel_raw, [v; 3]);
        assert_eq!(s.gyro_raw, [v; 3]);
        assert_eq!(s.temp_raw, Some(v));
        // ±4 g: 8192 LSB/g; ±500 dps: 65.5 LSB/dps.
        assert!(
            close(s.accel_mps2[0], f32::from(v) / 8192.0 * G),
            "{v}: {:?}",
            s.accel_mps2
        );
        assert!(
            close(s.gyro_rad_s[2], (f32::from(v) / 65.5).to_radians()),
            "{v}"
        );
        assert!(
            close(s.temp_c.unwrap(), f32::from(v) / 333.87 + 21.0),
            "{v}"
        );
    }
    destroy_i2c(dev);
}

#[test]
fn the_vendor_off_by_one_cases_decode_correctly() {
    // The vendor driver maps -1 to 0 and +32767 to negative full scale.
    let (mut dev, mut i2c) = device_without_mag();
    let s = read_with(&mut dev, &mut i2c, &[-1, 32767, -32768, 1, 0, -1, 0]);
    assert_eq!(s.accel_raw, [-1, 32767, -32768]);
    assert!(s.accel_mps2[0] < 0.0 && s.accel_mps2[1] > 3.99 * G && s.accel_mps2[2] == -4.0 * G);
    assert_eq!(s.gyro_raw, [1, 0, -1]);
    destroy_i2c(dev);
}

#[test]
fn saturation_is_flagged_per_axis() {
    let (mut dev, mut i2c) = device_without_mag();
    let s = read_with(
        &mut dev,
        &mut i2c,
        &[32767, 100, -32768, -32768, 32766, -32767, 0],
    );
    assert_eq!(s.accel_saturated, [true, false, true]);
    assert_eq!(s.gyro_saturated, [true, false, false]);
    assert!(s.is_saturated());
    let s = read_with(&mut dev, &mut i2c, &[32766, -32767, 0, 1, -1, 0, 0]);
    assert!(!s.is_saturated());
    destroy_i2c(dev);
}

#[test]
fn every_accel_full_scale_scales_by_its_sensitivity() {
    let (mut dev, mut i2c) = device_without_mag();
    // ACCEL_CONFIG = DLPFCFG 3 << 3 | FS_SEL << 1 | FCHOICE.
    for (range, fs_sel, lsb_per_g) in [
        (AccelRange::G2, 0, 16384.0),
        (AccelRange::G4, 1, 8192.0),
        (AccelRange::G8, 2, 4096.0),
        (AccelRange::G16, 3, 2048.0),
    ] {
        i2c.update_expectations(&[
            bank(2),
            wr(B2::ACCEL_CONFIG, &[0x19 | (fs_sel << 1)]),
            bank(0),
            rd(
                B0::ACCEL_XOUT_H,
                &be_words(&[4096, -4096, 32767, 0, 0, 0, 0]),
            ),
        ]);
        dev.set_accel_range(&mut NoopDelay::new(), range).unwrap();
        let s = dev.read_sample().unwrap();
        assert!(close(s.accel_mps2[0], 4096.0 / lsb_per_g * G), "{range:?}");
        assert!(close(s.accel_mps2[1], -4096.0 / lsb_per_g * G), "{range:?}");
        assert!(close(s.accel_mps2[2], 32767.0 / lsb_per_g * G), "{range:?}");
        assert!((s.accel_mps2[2] / G - range.full_scale_g()).abs() < 1e-3);
        assert_eq!(dev.config().accel_range, range);
    }
    destroy_i2c(dev);
}

#[test]
fn every_gyro_full_scale_scales_by_its_sensitivity() {
    let (mut dev, mut i2c) = device_without_mag();
    for (range, fs_sel, lsb_per_dps, full_scale_dps) in [
        (GyroRange::Dps250, 0, 131.0_f32, 250.0),
        (GyroRange::Dps500, 1, 65.5, 500.0),
        (GyroRange::Dps1000, 2, 32.8, 1000.0),
        (GyroRange::Dps2000, 3, 16.4, 2000.0),
    ] {
        assert_eq!(range.full_scale_dps(), full_scale_dps);
        i2c.update_expectations(&[
            bank(2),
            wr(B2::GYRO_CONFIG_1, &[0x19 | (fs_sel << 1)]),
            bank(0),
            rd(
                B0::ACCEL_XOUT_H,
                &be_words(&[0, 0, 0, 1000, -1000, -32768, 0]),
            ),
        ]);
        dev.set_gyro_range(&mut NoopDelay::new(), range).unwrap();
        let s = dev.read_sample().unwrap();
        assert!(
            close(s.gyro_rad_s[0], (1000.0 / lsb_per_dps).to_radians()),
            "{range:?}"
        );
        assert!(
            close(s.gyro_rad_s[1], (-1000.0 / lsb_per_dps).to_radians()),
            "{range:?}"
        );
        assert!(
            close(s.gyro_rad_s[2], (-32768.0 / lsb_per_dps).to_radians()),
            "{range:?}"
        );
        assert_eq!(dev.config().gyro_range, range);
    }
    destroy_i2c(dev);
}

#[test]
fn a_failed_range_write_keeps_the_cached_configuration() {
    let (mut dev, mut i2c) = device_without_mag();
    i2c.update_expectations(&[
        bank(2),
        wr(B2::ACCEL_CONFIG, &[0x1F]).with_error(embedded_hal::i2c::ErrorKind::Other),
        bank(0),
        rd(B0::ACCEL_XOUT_H, &be_words(&[8192, 0, 0, 0, 0, 0, 0])),
    ]);
    assert!(
        dev.set_accel_range(&mut NoopDelay::new(), AccelRange::G16)
            .is_err()
    );
    assert_eq!(dev.config().accel_range, AccelRange::G4);
    // Still decoded at ±4 g.
    let s = dev.read_sample().unwrap();
    assert!(close(s.accel_mps2[0], G));
    destroy_i2c(dev);
}

#[test]
fn decoder_handles_short_and_long_buffers_without_panicking() {
    let decoder = Decoder::new(&imu_driver::Config::default(), FifoLayout::default());
    assert_eq!(decoder.decode(&[0; 11], 0), None);
    assert_eq!(decoder.decode(&[0; 13], 0), None);
    let mut out = [Sample::default(); 2];
    // 2.5 packets: two decoded, the partial one ignored.
    assert_eq!(decoder.decode_into(&[0xFF; 30], 7, &mut out), 2);
    assert_eq!(out[1].index, 8);
    assert_eq!(out[1].accel_raw, [-1; 3]);
    // More packets than slots.
    assert_eq!(decoder.decode_into(&[0; 60], 0, &mut out), 2);
}
