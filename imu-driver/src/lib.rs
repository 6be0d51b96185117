//! A `no_std`, allocation-free driver for the TDK ICM-20948 (accelerometer,
//! gyroscope, temperature) and the AK09916 magnetometer behind its auxiliary I2C master,
//! over the [`embedded-hal`](embedded_hal) 1.0 [`I2c`](embedded_hal::i2c::I2c) trait.
//!
//! This crate allows you to:
//! - Bring the chip up with one typed [`Config`]: soft reset, wake, `WHO_AM_I` check,
//!   full scales, low-pass filters, sample-rate dividers, magnetometer, FIFO, INT1; a chip
//!   that does not answer is [`Error::NotFound`], naming the address to try instead.
//!   See [`Icm20948::init`].
//! - Read a sample (accel, gyro, temperature, magnetometer) in one bus transaction, in raw
//!   counts and in m/s², rad/s, °C and µT, with saturation flags. See
//!   [`Icm20948::read_sample`].
//! - Capture every sample through the FIFO, read in bursts of whole packets, decoded
//!   without allocation, with overflow detection, resynchronisation and lost-sample
//!   counts, or an error if you want one ([`FifoRead::check`]). See
//!   [`Icm20948::enable_fifo`], [`Icm20948::read_fifo`] and [`Decoder`].
//! - Timestamp samples from the sensor's own clock, corrected by the part's
//!   `TIMEBASE_CORRECTION_PLL`, counted from the first sample after
//!   [`enable_fifo`](Icm20948::enable_fifo). See [`Icm20948::sample_period_s`] and
//!   [`Sample::index`].
//! - Read the magnetometer, with its data-ready and overflow flags, mapped into the body
//!   frame. See [`MagSample`] and [`Icm20948::set_magnetometer_mode`].
//! - Wait on the INT1 pin or poll data-ready. See [`Icm20948::set_interrupt`] and
//!   [`Icm20948::data_ready`].
//! - Write measured biases into the offset registers and read them back. See
//!   [`Icm20948::cancel_gyro_bias`] and [`Icm20948::accel_offsets`].
//! - Check that the chip still runs as configured (a brown-out resets it to sleep) and that
//!   the magnetometer still answers. See [`Icm20948::health`].
//! - Give the bus back. See [`Icm20948::destroy`].
//!
//! ## The device
//!
//! The ICM-20948 is a 9-axis MEMS motion tracker: a 3-axis gyroscope (±250…±2000 °/s), a
//! 3-axis accelerometer (±2…±16 g), a temperature sensor, a 512-byte FIFO and a digital
//! motion processor on one die, and an AKM AK09916 3-axis magnetometer (±4900 µT) on a
//! second die, reached through the chip's auxiliary I2C master. Its registers are split
//! into four banks selected with `REG_BANK_SEL`. On the Waveshare Sense HAT (B) it sits at
//! I2C address `0x68` next to the HAT's other sensors.
//!
//! Datasheet: TDK, *ICM-20948 World's Lowest Power 9-Axis MEMS Motion Tracking Device*,
//! document DS-000189, revision 1.3 (2017).
//!
//! ## Frames, units, and what the datasheet leaves open
//!
//! - Accel and gyro are in the body frame, the ICM-20948's axes as printed on the HAT. The
//!   AK09916's axes differ: X is the same, Y and Z are reversed, so the body-frame field is
//!   `(mx, −my, −mz)` ([`MagSample::field_ut`]; [`MagSample::raw`] keeps the AK09916 frame).
//! - FIFO packets are assumed to hold the sensors in register-address order (accel, gyro,
//!   temperature, then the magnetometer's bytes): see [`FifoLayout`].
//! - The offset registers' weights are not in the datasheet: see [`offsets`].
//!
//! ## Bus ownership and bank tracking
//!
//! [`Icm20948::new`] takes the bus by value and does no I/O; share the bus with the HAT's
//! other sensors by passing an `embedded-hal-bus` device. The driver remembers the selected
//! register bank and only writes `REG_BANK_SEL` when it changes. The data and FIFO
//! registers are in bank 0, where [`init`](Icm20948::init) ends, so
//! [`read_sample`](Icm20948::read_sample) and [`read_fifo`](Icm20948::read_fifo) cost no
//! bank switch (after a call that used another bank, the first of them costs one).
//!
//! ## Features
//!
//! `defmt` (off by default) derives `defmt::Format` on the public types.
//!
//! ## Usage
//!
//! Bring-up, a polled read and a FIFO capture, here on host-sim's simulated Sense HAT (B)
//! (on a Raspberry Pi, pass `linux_embedded_hal::I2cdev::new("/dev/i2c-1")?` and
//! `linux_embedded_hal::Delay` instead, and let real time pass):
//!
//! ```
//! use host_sim::{device::SenseHat, errors::SensorErrors, scenario};
//! use imu_driver::{Address, Config, FIFO_SIZE_BYTES, Icm20948, Sample};
//!
//! let board = scenario::build("stationary", &Default::default())?;
//! let hat = SenseHat::new(board.trajectory, &SensorErrors::datasheet(), 1);
//! let (mut delay, clock) = (hat.delay(), hat.clock().clone());
//!
//! let mut imu = Icm20948::new(hat, Address::Default);
//! imu.init(&mut delay, &Config::default())?;
//! let s = imu.read_sample()?;
//! assert!((s.accel_mps2[2] - 9.81).abs() < 0.5); // lying flat
//! assert!(s.mag.is_some());
//!
//! imu.enable_fifo()?;
//! let mut buf = [0; FIFO_SIZE_BYTES];
//! let mut samples = [Sample::default(); 42];
//! clock.advance_ns(100_000_000); // 100 ms: about 22 samples at 225 Hz
//! let read = imu.read_fifo_samples(&mut buf, &mut samples, Some(0.1))?;
//! read.check()?; // an error if samples were lost (the packets read are still there)
//! assert!(read.packets >= 21 && read.lost_samples == 0);
//! for s in &samples[..read.packets] {
//!     // On the sensor's own clock, from sample 0: the first after `enable_fifo` returned.
//!     let t_s = s.index as f64 * imu.sample_period_s();
//!     assert!(t_s < 0.1);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![no_std]
#![deny(unsafe_code, missing_docs)]

mod config;
mod device_impl;
mod fifo;
mod health;
mod magnetometer;
pub mod offsets;
mod register_address;
mod sample;
mod types;

pub use crate::config::{
    AccelDlpf, AccelRange, BASE_ODR_HZ, Config, FifoContents, GyroDlpf, GyroRange, InterruptConfig,
    MAG_UT_PER_LSB, MagMode, STANDARD_GRAVITY_MPS2, TEMP_LSB_PER_C, TEMP_OFFSET_C,
};
pub use crate::device_impl::{RESET_DELAY_MS, TIMEBASE_FRACTION_PER_LSB, WAKE_DELAY_MS};
pub use crate::fifo::{FIFO_SIZE_BYTES, FifoRead};
pub use crate::health::Health;
pub use crate::magnetometer::AUX_POLL_INTERVAL_US;
pub use crate::sample::{Decoder, FifoLayout, MagSample, Sample};
pub use crate::types::{Address, ConfigError, Error, SamplesLost};

use crate::register_address::Bank;

/// ICM-20948 driver.
#[derive(Debug)]
pub struct Icm20948<I2C> {
    i2c: I2C,
    address: u8,
    /// The selected bank, `None` when unknown (at start, after a failed bank write).
    bank: Option<Bank>,
    /// Cached configuration registers, updated only after a successful write.
    regs: Registers,
    config: Config,
    timebase_correction: i8,
    fifo: FifoState,
    polled_reads: u64,
    max_burst_len: usize,
}

/// The configuration registers the driver read-modify-writes, as last written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Registers {
    pwr_mgmt_1: u8,
    lp_config: u8,
    user_ctrl: u8,
    gyro_divider: u8,
    gyro_config_1: u8,
    accel_config: u8,
    int_pin_cfg: u8,
    int_enable_1: u8,
    int_enable_2: u8,
    fifo_en_1: u8,
    fifo_en_2: u8,
}

impl Registers {
    /// Reset values (DS-000189 §7–§10).
    const RESET: Self = Self {
        pwr_mgmt_1: 0x41,
        lp_config: 0x40,
        user_ctrl: 0x00,
        gyro_divider: 0x00,
        gyro_config_1: 0x01,
        accel_config: 0x01,
        int_pin_cfg: 0x00,
        int_enable_1: 0x00,
        int_enable_2: 0x00,
        fifo_en_1: 0x00,
        fifo_en_2: 0x00,
    };
}

/// Where the FIFO capture stands.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FifoState {
    enabled: bool,
    /// Index of the next packet to be read.
    next_index: u64,
    /// Whole packets left in the FIFO by the last read (buffer full).
    pending_packets: usize,
    /// A FIFO burst failed part-way: bytes may have been popped, so the FIFO must be reset
    /// before it is read again.
    resync: bool,
    /// Time covered by reads that failed since the last one that succeeded, s.
    unread_s: f32,
}

impl FifoState {
    const OFF: Self = Self {
        enabled: false,
        next_index: 0,
        pending_packets: 0,
        resync: false,
        unread_s: 0.0,
    };
}

/// Rounds half away from zero (`core` has no `f64::round`); saturates outside `i64`, NaN is 0.
fn round_i64(x: f64) -> i64 {
    if x >= 0.0 {
        (x + 0.5) as i64
    } else {
        (x - 0.5) as i64
    }
}
