//! Allocation-free IMU estimation for the ICM-20948 on the Sense HAT (B): tilt, gyro
//! integration, complementary filter, a quaternion AHRS, Kalman dead reckoning with
//! zero-velocity updates, and streaming Allan deviation.
//!
//! The crate is `#![no_std]` with no `alloc`, uses fixed-size `nalgebra` types, and knows
//! nothing about buses or files. Filters compute in `f32` unless a module says otherwise.
//!
//! # Frames
//! - **Body frame**: the ICM-20948's accelerometer/gyroscope axes as printed on the Sense
//!   HAT (B). A board lying flat, component side up, reads about +9.81 m/s² on z.
//! - **Navigation frame**: ENU (x east, y north, z up). Helpers convert to NED where needed.

#![no_std]
#![deny(unsafe_code, missing_docs)]

pub mod ahrs;
pub mod allan;
pub mod calibration;
pub mod compass;
pub mod complementary;
pub mod convention;
pub mod dead_reckoning;
pub mod gyro_integration;
pub mod kalman;
pub mod mag_calibration;
pub mod noise;
pub mod process_noise;
pub mod seed;
pub mod smoother;
pub mod stillness;
pub mod tilt;
pub mod zupt;
