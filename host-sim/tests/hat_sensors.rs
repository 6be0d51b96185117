//! The HAT's other sensors on the same bus: LPS22HB (0x5C) and SHTC3 (0x70).

mod common;

use common::*;
use embedded_hal::i2c::{ErrorKind, I2c, NoAcknowledgeSource};
use host_sim::device::SenseHat;
use host_sim::device::lps22hb::pressure_hpa;
use host_sim::device::shtc3::crc8;
use host_sim::errors::SensorErrors;
use host_sim::scenario::{self, Options};

const LPS: u8 = 0x5C;
const SHT: u8 = 0x70;

fn lps_read(h: &mut SenseHat, reg: u8, n: usize) -> Vec<u8> {
    let mut b = vec![0; n];
    h.write_read(LPS, &[reg], &mut b).unwrap();
    b
}

#[test]
fn lps22hb_pressure_follows_height() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("lift.txt");
    std::fs::write(&f, "hold 1\nmove 0 0 10 in 4\nhold 2\n").unwrap();
    let s = scenario::build(f.to_str().unwrap(), &Options::default()).unwrap();
    let mut h = SenseHat::new(s.trajectory, &SensorErrors::ideal(), 1);
    assert_eq!(lps_read(&mut h, 0x0F, 1), [0xB1]);
    assert_eq!(
        lps_read(&mut h, 0x11, 1),
        [0x10],
        "CTRL_REG2 reset, IF_ADD_INC"
    );
    h.write(LPS, &[0x10, 0x20]).unwrap(); // 10 Hz
    sleep_ms(&h, 150);
    assert_eq!(lps_read(&mut h, 0x27, 1)[0] & 0x03, 0x03, "P_DA | T_DA");
    let b = lps_read(&mut h, 0x28, 5);
    let p = i32::from_le_bytes([b[0], b[1], b[2], 0]);
    assert_eq!(p, (1013.25f64 * 4096.0).round() as i32);
    assert_eq!(i16::from_le_bytes([b[3], b[4]]), 2500, "25 °C");
    assert_eq!(
        lps_read(&mut h, 0x27, 1)[0] & 0x03,
        0,
        "cleared by reading the outputs"
    );
    sleep_ms(&h, 6000);
    let b = lps_read(&mut h, 0x28, 3);
    let p = f64::from(i32::from_le_bytes([b[0], b[1], b[2], 0])) / 4096.0;
    assert!((p - pressure_hpa(10.0)).abs() < 1.0 / 4096.0, "{p}");
    assert!(
        (1013.25 - p - 1.2).abs() < 0.05,
        "about 0.12 hPa per metre: {p}"
    );
}

#[test]
fn lps22hb_one_shot() {
    let mut h = ideal();
    h.write(LPS, &[0x11, 0x11]).unwrap(); // ONE_SHOT
    assert_eq!(lps_read(&mut h, 0x27, 1)[0] & 0x01, 0);
    sleep_ms(&h, 20);
    assert_eq!(lps_read(&mut h, 0x27, 1)[0] & 0x01, 1);
    assert_eq!(
        lps_read(&mut h, 0x11, 1)[0] & 0x01,
        0,
        "ONE_SHOT self-clears"
    );
}

#[test]
fn shtc3_id_measurement_crc_and_sleep() {
    let mut h = ideal();
    let mut id = [0; 3];
    h.write(SHT, &[0xEF, 0xC8]).unwrap();
    h.read(SHT, &mut id).unwrap();
    assert_eq!(id, [0x08, 0x87, crc8(&[0x08, 0x87])]);
    assert_eq!(u16::from_be_bytes([id[0], id[1]]) & 0x083F, 0x0807);
    // Normal mode, temperature first, no clock stretching: not ready for 12.1 ms.
    h.write(SHT, &[0x78, 0x66]).unwrap();
    let mut r = [0; 6];
    let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    assert_eq!(h.read(SHT, &mut r), Err(nack));
    sleep_ms(&h, 13);
    h.read(SHT, &mut r).unwrap();
    assert_eq!(r[2], crc8(&r[..2]));
    assert_eq!(r[5], crc8(&r[3..5]));
    let t = -45.0 + 175.0 * f64::from(u16::from_be_bytes([r[0], r[1]])) / 65536.0;
    let rh = 100.0 * f64::from(u16::from_be_bytes([r[3], r[4]])) / 65536.0;
    assert!(
        (t - 25.0).abs() < 0.01 && (rh - 45.0).abs() < 0.01,
        "{t} {rh}"
    );
    // Humidity first with clock stretching: the read waits for the result.
    let t0 = h.clock().now_ns();
    h.write(SHT, &[0x5C, 0x24]).unwrap();
    h.read(SHT, &mut r).unwrap();
    assert!(h.clock().now_ns() - t0 >= 12_100_000);
    assert!((100.0 * f64::from(u16::from_be_bytes([r[0], r[1]])) / 65536.0 - 45.0).abs() < 0.01);
    // Asleep it only obeys wake-up.
    h.write(SHT, &[0xB0, 0x98]).unwrap();
    h.write(SHT, &[0xEF, 0xC8]).unwrap();
    assert_eq!(h.read(SHT, &mut id), Err(nack));
    h.write(SHT, &[0x35, 0x17]).unwrap();
    h.write(SHT, &[0xEF, 0xC8]).unwrap();
    h.read(SHT, &mut id).unwrap();
    assert_eq!(id[..2], [0x08, 0x87]);
}
