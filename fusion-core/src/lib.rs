//! Allocation-free orientation, dead reckoning and noise analysis for the ICM-20948 IMU on
//! the Waveshare Sense HAT (B), from accelerometer, gyroscope and magnetometer samples in SI
//! units.
//!
//! This crate allows you to:
//! - Track orientation with a quaternion AHRS (gyro integration corrected by gravity and
//!   magnetic north, gyro-bias learning, disturbance rejection). See [`ahrs::Ahrs`].
//! - Get roll and pitch from the accelerometer alone or through a complementary filter. See
//!   [`tilt::roll_pitch_from_accel`] and [`complementary::Complementary`] (and the lab's
//!   preset, [`complementary::LabComplementary`]).
//! - Dead-reckon position and velocity with a Kalman filter per axis and zero-velocity
//!   updates. See [`dead_reckoning::DeadReckoning`].
//! - Run the lab's own dead-reckoning models, reproduced exactly. See [`seed::Seed`] and
//!   [`seed::SeedSettings`].
//! - Describe sensor noise in SI units, with the ICM-20948's datasheet figures. See
//!   [`noise::ImuNoise`].
//! - Measure noise with streaming Allan deviation and read the noise parameters off the
//!   curve. See [`allan`] and [`allan::StreamingAllan`].
//! - Detect when the board is still and learn the gyro bias there. See [`zupt::Zupt`].
//! - Build your own filters on a fixed-size Kalman filter (Joseph-form update). See
//!   [`kalman::KalmanFilter`].
//! - Calibrate the gyro, accelerometer ([`calibration`]) and magnetometer
//!   ([`mag_calibration`]), and turn a tilt-compensated compass heading ([`compass`]).
//!
//! The crate is `#![no_std]` with no `alloc`, uses fixed-size [`nalgebra`] types (re-exported,
//! so you need not depend on the same version), and knows nothing about buses or files:
//! feed it samples from `imu-driver`, a recording or the simulator. Filters compute in `f32`
//! unless a module says otherwise.
//!
//! # Frames
//! - **Body frame**: the ICM-20948's accelerometer/gyroscope axes as printed on the Sense
//!   HAT (B). A board lying flat, component side up, reads about +9.81 m/s² on z.
//! - **Navigation frame**: ENU (x east, y north, z up). Helpers convert to NED where needed
//!   ([`convention`]).
//!
//! # Features
//! None is on by default.
//! - `defmt`: derives `defmt::Format` on the public types.
//! - `serde`: derives `Serialize`/`Deserialize` on settings and parameter types.
//!
//! # Quick start
//!
//! Orientation and position from a board lying still, at 225 Hz. Seed the AHRS's gyro bias
//! from a still start with a real part ([`ahrs`](ahrs#seed-the-gyro-bias-from-a-still-start)).
//!
//! ```
//! use fusion_core::ahrs::{Ahrs, AhrsSettings};
//! use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
//! use fusion_core::nalgebra::Vector3;
//!
//! let mut ahrs = Ahrs::new(AhrsSettings::default());
//! let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
//! let (gyro_rad_s, accel_mps2) = ([0.0, 0.0, 0.0], [0.0, 0.0, 9.80665]);
//! for k in 0..450 {
//!     let t_ns = k * 1_000_000_000 / 225;
//!     ahrs.update(Vector3::from(gyro_rad_s), Vector3::from(accel_mps2), None, 1.0 / 225.0);
//!     dr.update(t_ns, gyro_rad_s, accel_mps2)?;
//! }
//! assert!(ahrs.euler().roll_rad.abs() < 1e-4);
//! let p = dr.estimate().position_m;
//! assert!(p.iter().all(|x| x.abs() < 0.01), "{p:?}");
//! # Ok::<(), fusion_core::dead_reckoning::EstimatorError>(())
//! ```

#![no_std]
#![deny(unsafe_code, missing_docs)]

/// The `nalgebra` version this crate's API uses (`Vector3`, `UnitQuaternion`, `SMatrix`):
/// use it, rather than a direct dependency of another version, to pass and take its types.
pub use nalgebra;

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
