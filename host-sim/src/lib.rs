//! A simulated Sense HAT (B): a register-level ICM-20948 + AK09916 on an embedded-hal I2C bus,
//! moved through the lab's motions with a sensor error model, ground truth and faults; and the
//! canonical trace format every part of reckon reads and writes.

#![deny(unsafe_code, missing_docs)]

pub mod trace;
