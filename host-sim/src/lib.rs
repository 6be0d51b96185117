//! A simulated Waveshare Sense HAT (B) for testing without the hardware: a register-level
//! ICM-20948 + AK09916 on an embedded-hal I2C bus, moved through the lab's motions with a
//! sensor error model, ground truth and faults; and the canonical trace format every part of
//! reckon reads and writes.
//!
//! This crate allows you to:
//! - Move the board through the lab's motions by name ([`scenario::list`]) or from a segment
//!   file, made of smooth trajectories with exact ground truth ([`motion`]).
//! - Choose what the sensor gets wrong: a seeded error model with datasheet defaults
//!   ([`errors`]), the chip settings and datasheet figures ([`config`]), and the sensing
//!   element both paths share ([`sensor`]).
//! - Get samples and truth at the chip's ODR fast, without the register model, for accuracy
//!   tests ([`quick`]).
//! - Run a driver against the register-level ICM-20948 + AK09916 on an
//!   `embedded_hal::i2c::I2c` bus ([`device::SenseHat`]), with [`faults`] on demand,
//!   simulated time ([`clock`]) and a wire-time model ([`bus_timing`]).
//! - Read and write the canonical trace CSV, truth CSV and JSON sidecar ([`trace`]).
//!
//! # Defaults to know
//! - The Earth's field has a declination of 13° east
//!   ([`EarthField::DEFAULT_DECLINATION_DEG`](errors::EarthField::DEFAULT_DECLINATION_DEG)),
//!   and the truth is against true north: pass it to a filter that takes a declination
//!   (`fusion_core::ahrs::AhrsSettings::declination_deg`, default 0), or a magnetic heading is
//!   13° off.
//! - [`SenseHat`](device::SenseHat)'s detailed bus log is off (it keeps every transaction);
//!   turn it on with [`set_logging`](device::SenseHat::set_logging). Its counters
//!   ([`stats`](device::SenseHat::stats)) are always kept.
//!
//! # Usage
//!
//! The simulated HAT is an I2C bus: hand it to a driver (`imu_driver::Icm20948::new(hat,
//! ..)`; see its crate docs), or talk to the registers yourself. Time passes only when
//! the clock is advanced (a driver's waits on [`SenseHat::delay`](device::SenseHat::delay)
//! advance it).
//!
//! ```
//! use embedded_hal::i2c::I2c;
//! use host_sim::{device::{SenseHat, ICM_ADDRESS}, errors::SensorErrors, scenario};
//!
//! let board = scenario::build("there-and-back", &Default::default())?;
//! let mut hat = SenseHat::new(board.trajectory, &SensorErrors::datasheet(), 7);
//! let mut who_am_i = [0];
//! // Bank 0, WHO_AM_I; the bus's errors are embedded-hal `ErrorKind`s.
//! hat.write_read(ICM_ADDRESS, &[0x00], &mut who_am_i).expect("the chip answers at 0x68");
//! assert_eq!(who_am_i, [0xEA]);
//!
//! hat.clock().advance_ns(2_000_000_000);
//! let truth = hat.truth(hat.clock().now_s()); // where the board really is, ENU
//! assert!(truth.position_m.norm() < 1.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(unsafe_code, missing_docs)]
#![allow(
    clippy::doc_markdown,
    reason = "register and field names are written as the datasheet spells them"
)]

pub mod bus_timing;
pub mod clock;
pub mod config;
pub mod device;
pub mod errors;
pub mod faults;
pub mod motion;
pub mod quick;
pub mod scenario;
pub mod sensor;
pub mod trace;
