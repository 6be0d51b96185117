//! Register constants re-declared from the datasheet (independently of the model's own) and
//! small bus helpers.

#![allow(dead_code, reason = "each test file uses a subset")]

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use host_sim::device::SenseHat;
use host_sim::errors::SensorErrors;
use host_sim::scenario::{self, Options};

pub const ICM: u8 = 0x68;
pub const AK: u8 = 0x0C;
pub const BANK_SEL: u8 = 0x7F;
// Bank 0.
pub const WHO_AM_I: u8 = 0x00;
pub const USER_CTRL: u8 = 0x03;
pub const LP_CONFIG: u8 = 0x05;
pub const PWR_MGMT_1: u8 = 0x06;
pub const PWR_MGMT_2: u8 = 0x07;
pub const INT_PIN_CFG: u8 = 0x0F;
pub const I2C_MST_STATUS: u8 = 0x17;
pub const INT_STATUS: u8 = 0x19;
pub const INT_STATUS_1: u8 = 0x1A;
pub const INT_STATUS_2: u8 = 0x1B;
pub const ACCEL_XOUT_H: u8 = 0x2D;
pub const GYRO_XOUT_H: u8 = 0x33;
pub const TEMP_OUT_H: u8 = 0x39;
pub const EXT_SLV_SENS_DATA_00: u8 = 0x3B;
pub const FIFO_EN_1: u8 = 0x66;
pub const FIFO_EN_2: u8 = 0x67;
pub const FIFO_RST: u8 = 0x68;
pub const FIFO_MODE: u8 = 0x69;
pub const FIFO_COUNTH: u8 = 0x70;
pub const FIFO_R_W: u8 = 0x72;
pub const DATA_RDY_STATUS: u8 = 0x74;
// Bank 1.
pub const XA_OFFS_H: u8 = 0x14;
pub const TIMEBASE_CORRECTION_PLL: u8 = 0x28;
// Bank 2.
pub const GYRO_SMPLRT_DIV: u8 = 0x00;
pub const GYRO_CONFIG_1: u8 = 0x01;
pub const XG_OFFS_USRH: u8 = 0x03;
pub const ACCEL_SMPLRT_DIV_1: u8 = 0x10;
pub const ACCEL_CONFIG: u8 = 0x14;
pub const MOD_CTRL_USR: u8 = 0x54;
// Bank 3.
pub const I2C_MST_CTRL: u8 = 0x01;
pub const I2C_SLV0_ADDR: u8 = 0x03;
pub const I2C_SLV4_ADDR: u8 = 0x13;
pub const I2C_SLV4_DI: u8 = 0x17;
// AK09916.
pub const AK_WIA1: u8 = 0x00;
pub const AK_ST1: u8 = 0x10;
pub const AK_ST2: u8 = 0x18;
pub const AK_CNTL2: u8 = 0x31;

/// A HAT on a named scenario with the given errors, seed 1.
pub fn hat(name: &str, errors: &SensorErrors) -> SenseHat {
    let s = scenario::build(
        name,
        &Options {
            duration_s: Some(600.0),
            ..Options::default()
        },
    )
    .unwrap();
    SenseHat::new(s.trajectory, errors, 1)
}

pub fn ideal() -> SenseHat {
    hat("stationary", &SensorErrors::ideal())
}

pub fn bank(h: &mut SenseHat, b: u8) {
    h.write(ICM, &[BANK_SEL, b << 4]).unwrap();
}

pub fn wr(h: &mut SenseHat, reg: u8, v: u8) {
    h.write(ICM, &[reg, v]).unwrap();
}

pub fn rd(h: &mut SenseHat, reg: u8, n: usize) -> Vec<u8> {
    let mut b = vec![0; n];
    h.write_read(ICM, &[reg], &mut b).unwrap();
    b
}

pub fn rd1(h: &mut SenseHat, reg: u8) -> u8 {
    rd(h, reg, 1)[0]
}

pub fn sleep_ms(h: &SenseHat, ms: u32) {
    h.delay().delay_ms(ms);
}

pub fn i16s(b: &[u8]) -> Vec<i16> {
    b.chunks(2)
        .map(|c| i16::from_be_bytes([c[0], c[1]]))
        .collect()
}

/// Wakes the chip (auto clock) and waits for the gyro to start.
pub fn wake(h: &mut SenseHat) {
    bank(h, 0);
    wr(h, PWR_MGMT_1, 0x01);
    sleep_ms(h, 40);
}

/// Accel + gyro into the FIFO, reset it, enable it.
pub fn start_fifo(h: &mut SenseHat, en2: u8) {
    bank(h, 0);
    wr(h, FIFO_EN_2, en2);
    wr(h, FIFO_RST, 0x1F);
    wr(h, FIFO_RST, 0x00);
    wr(h, USER_CTRL, 0x40);
}

pub fn fifo_count(h: &mut SenseHat) -> usize {
    let b = rd(h, FIFO_COUNTH, 2);
    usize::from(u16::from_be_bytes([b[0] & 0x1F, b[1]]))
}

/// AK09916 continuous mode 4 via SLV4, then SLV0 reading ST1..ST2 (9 bytes) every sample.
pub fn start_mag(h: &mut SenseHat) {
    bank(h, 0);
    wr(h, USER_CTRL, 0x20);
    bank(h, 3);
    wr(h, I2C_MST_CTRL, 0x07);
    h.write(ICM, &[I2C_SLV4_ADDR, AK, AK_CNTL2, 0x80, 0x08])
        .unwrap();
    bank(h, 0);
    sleep_ms(h, 5);
    assert_ne!(rd1(h, I2C_MST_STATUS) & 0x40, 0, "SLV4 done");
    bank(h, 3);
    h.write(ICM, &[I2C_SLV0_ADDR, 0x80 | AK, AK_ST1, 0x80 | 9])
        .unwrap();
    bank(h, 0);
}
