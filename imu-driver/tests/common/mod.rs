//! Register facts re-declared from the datasheet (not imported from the driver, so a wrong
//! constant there fails here), and builders for the expected bus transactions.
// `allow`, not `expect`: each test binary compiles this module and uses a different part of
// it, so whether `dead_code` fires depends on the binary (`expect` fails in one using all).
#![allow(
    dead_code,
    reason = "each test binary uses only part of the shared helpers"
)]

use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cTrans};
use imu_driver::{Address, Config, Icm20948};

pub const DEV_ADDR: u8 = 0x68;
pub const REG_BANK_SEL: u8 = 0x7F;

/// User bank 0.
pub struct B0;
impl B0 {
    pub const WHO_AM_I: u8 = 0x00;
    pub const USER_CTRL: u8 = 0x03;
    pub const LP_CONFIG: u8 = 0x05;
    pub const PWR_MGMT_1: u8 = 0x06;
    pub const INT_PIN_CFG: u8 = 0x0F;
    pub const INT_ENABLE_1: u8 = 0x11;
    pub const INT_ENABLE_2: u8 = 0x12;
    pub const I2C_MST_STATUS: u8 = 0x17;
    pub const INT_STATUS_1: u8 = 0x1A;
    pub const INT_STATUS_2: u8 = 0x1B;
    pub const ACCEL_XOUT_H: u8 = 0x2D;
    pub const EXT_SLV_SENS_DATA_00: u8 = 0x3B;
    pub const FIFO_EN_1: u8 = 0x66;
    pub const FIFO_EN_2: u8 = 0x67;
    pub const FIFO_RST: u8 = 0x68;
    pub const FIFO_MODE: u8 = 0x69;
    pub const FIFO_COUNTH: u8 = 0x70;
    pub const FIFO_R_W: u8 = 0x72;
}

/// User bank 1.
pub struct B1;
impl B1 {
    pub const XA_OFFS_H: u8 = 0x14;
    pub const YA_OFFS_H: u8 = 0x17;
    pub const ZA_OFFS_H: u8 = 0x1A;
    pub const TIMEBASE_CORRECTION_PLL: u8 = 0x28;
}

/// User bank 2.
pub struct B2;
impl B2 {
    pub const GYRO_SMPLRT_DIV: u8 = 0x00;
    pub const GYRO_CONFIG_1: u8 = 0x01;
    pub const XG_OFFS_USRH: u8 = 0x03;
    pub const ODR_ALIGN_EN: u8 = 0x09;
    pub const ACCEL_SMPLRT_DIV_1: u8 = 0x10;
    pub const ACCEL_CONFIG: u8 = 0x14;
}

/// User bank 3.
pub struct B3;
impl B3 {
    pub const I2C_MST_CTRL: u8 = 0x01;
    pub const I2C_SLV0_ADDR: u8 = 0x03;
    pub const I2C_SLV0_CTRL: u8 = 0x05;
    pub const I2C_SLV4_ADDR: u8 = 0x13;
    pub const I2C_SLV4_DO: u8 = 0x16;
    pub const I2C_SLV4_DI: u8 = 0x17;
}

/// AK09916.
pub struct Ak;
impl Ak {
    pub const ADDR: u8 = 0x0C;
    pub const WIA1: u8 = 0x00;
    pub const WIA2: u8 = 0x01;
    pub const ST1: u8 = 0x10;
    pub const CNTL2: u8 = 0x31;
}

pub const SLV4_DONE: u8 = 1 << 6;
pub const SLV4_NACK: u8 = 1 << 4;

pub fn bank(n: u8) -> I2cTrans {
    I2cTrans::write(DEV_ADDR, vec![REG_BANK_SEL, n << 4])
}

pub fn wr(reg: u8, values: &[u8]) -> I2cTrans {
    let mut v = vec![reg];
    v.extend_from_slice(values);
    I2cTrans::write(DEV_ADDR, v)
}

pub fn rd(reg: u8, response: &[u8]) -> I2cTrans {
    I2cTrans::write_read(DEV_ADDR, vec![reg], response.to_vec())
}

/// Check `WHO_AM_I`, soft reset, wake (bank 0 left selected).
pub fn reset_and_wake() -> Vec<I2cTrans> {
    vec![
        bank(0),
        rd(B0::WHO_AM_I, &[0xEA]),
        wr(B0::PWR_MGMT_1, &[0x80]),
        wr(B0::PWR_MGMT_1, &[0x01]),
        wr(B0::LP_CONFIG, &[0x00]),
    ]
}

/// One slave-4 read of an AK09916 register, starting in bank 3, ending in bank 3.
pub fn mag_read(reg: u8, value: u8) -> Vec<I2cTrans> {
    vec![
        wr(B3::I2C_SLV4_ADDR, &[0x80 | Ak::ADDR, reg, 0x80]),
        bank(0),
        rd(B0::I2C_MST_STATUS, &[SLV4_DONE]),
        bank(3),
        rd(B3::I2C_SLV4_DI, &[value]),
    ]
}

/// One slave-4 write of an AK09916 register, starting in bank 3, ending in bank 0.
pub fn mag_write(reg: u8, value: u8) -> Vec<I2cTrans> {
    vec![
        wr(B3::I2C_SLV4_DO, &[value]),
        wr(B3::I2C_SLV4_ADDR, &[Ak::ADDR, reg, 0x80]),
        bank(0),
        rd(B0::I2C_MST_STATUS, &[SLV4_DONE]),
    ]
}

/// Magnetometer set-up in `mode` (CNTL2 code), from bank 0; ends in bank 3.
pub fn mag_setup(cntl2: u8) -> Vec<I2cTrans> {
    let mut t = vec![
        wr(B0::USER_CTRL, &[0x20]),
        bank(3),
        wr(B3::I2C_MST_CTRL, &[0x07]),
    ];
    t.extend(mag_read(Ak::WIA1, 0x48));
    t.extend(mag_read(Ak::WIA2, 0x09));
    t.extend(mag_write(Ak::CNTL2, 0x00));
    t.push(bank(3));
    t.extend(mag_write(Ak::CNTL2, cntl2));
    t.push(bank(3));
    t.push(wr(B3::I2C_SLV0_ADDR, &[0x80 | Ak::ADDR, Ak::ST1, 0x80 | 9]));
    t
}

/// Rates, ranges, filters (bank 2 selected first).
pub fn rates(
    odr_align: bool,
    gyro_div: u8,
    gyro_cfg1: u8,
    accel_div: u16,
    accel_cfg: u8,
) -> Vec<I2cTrans> {
    let mut t = vec![bank(2)];
    if odr_align {
        t.push(wr(B2::ODR_ALIGN_EN, &[0x01]));
    }
    let [hi, lo] = accel_div.to_be_bytes();
    t.extend([
        wr(B2::GYRO_SMPLRT_DIV, &[gyro_div]),
        wr(B2::GYRO_CONFIG_1, &[gyro_cfg1]),
        wr(B2::ACCEL_SMPLRT_DIV_1, &[hi, lo]),
        wr(B2::ACCEL_CONFIG, &[accel_cfg]),
    ]);
    t
}

/// The whole bring-up with `Config::default()` and `TIMEBASE_CORRECTION_PLL = tbc`.
pub fn default_init(tbc: u8) -> Vec<I2cTrans> {
    let mut t = reset_and_wake();
    t.extend(mag_setup(0x08));
    // DLPFCFG 3 << 3 | FS_SEL 1 << 1 | FCHOICE 1 = 0x1B for both.
    t.extend(rates(true, 4, 0x1B, 4, 0x1B));
    t.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[tbc])]);
    t.extend([bank(0), wr(B0::FIFO_MODE, &[0x01])]);
    t
}

/// The default bring-up without the magnetometer.
pub fn init_without_mag(tbc: u8) -> Vec<I2cTrans> {
    let mut t = reset_and_wake();
    t.extend(rates(true, 4, 0x1B, 4, 0x1B));
    t.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[tbc])]);
    t.extend([bank(0), wr(B0::FIFO_MODE, &[0x01])]);
    t
}

/// A device initialised through `init` (the transactions checked), and a handle on the
/// mock to set further expectations.
pub fn initialized(config: &Config, init: &[I2cTrans]) -> (Icm20948<I2cMock>, I2cMock) {
    let mock = I2cMock::new(init);
    let mut handle = mock.clone();
    let mut dev = Icm20948::new(mock, Address::Default);
    dev.init(&mut NoopDelay::new(), config).unwrap();
    // Checks every expectation was consumed, without ending the mock.
    handle.update_expectations(&[]);
    (dev, handle)
}

pub fn default_device() -> (Icm20948<I2cMock>, I2cMock) {
    initialized(&Config::default(), &default_init(0))
}

pub fn device_without_mag() -> (Icm20948<I2cMock>, I2cMock) {
    let config = Config {
        magnetometer: imu_driver::MagMode::Off,
        ..Config::default()
    };
    initialized(&config, &init_without_mag(0))
}

pub fn destroy_i2c(dev: Icm20948<I2cMock>) {
    dev.destroy().done();
}

/// Accel, gyro (and temperature) words, big-endian as the data registers hold them.
pub fn be_words(words: &[i16]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_be_bytes()).collect()
}

/// The 9 bytes ST1..ST2 with little-endian field words.
pub fn mag_bytes(st1: u8, raw: [i16; 3], st2: u8) -> Vec<u8> {
    let mut v = vec![st1];
    for r in raw {
        v.extend(r.to_le_bytes());
    }
    v.push(0); // reserved (TMPS)
    v.push(st2);
    v
}
