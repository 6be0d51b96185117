//! A `no_std` driver for the TDK ICM-20948 and its AK09916 magnetometer over embedded-hal 1.0.

#![no_std]
#![deny(unsafe_code, missing_docs)]
