//! A simulated Sense HAT (B): a register-level ICM-20948 + AK09916 on an embedded-hal I2C bus,
//! moved through the lab's motions with a sensor error model, ground truth and faults; and the
//! canonical trace format every part of reckon reads and writes.
//!
//! - [`scenario`]: the lab's motions by name ([`scenario::list`]) or from a segment file;
//!   [`motion`]: the smooth trajectories they are made of, with exact ground truth.
//! - [`errors`]: the seeded sensor error model with datasheet defaults; [`config`]: the
//!   chip settings and datasheet figures; [`sensor`]: the sensing element both paths share.
//! - [`quick`]: scenario → samples + truth at the chip's ODR, fast, for accuracy tests.
//! - [`device`]: the register-level ICM-20948 + AK09916 on an `embedded_hal::i2c::I2c` bus
//!   ([`device::SenseHat`]), with [`faults`] on demand, simulated time ([`clock`]) and a
//!   wire-time model ([`bus_timing`]).
//! - [`trace`]: the canonical trace CSV, truth CSV and JSON sidecar.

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
