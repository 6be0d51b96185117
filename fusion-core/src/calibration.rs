//! Gyro and accelerometer bias from still periods; six-position accelerometer calibration.
