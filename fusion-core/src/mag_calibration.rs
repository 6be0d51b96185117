//! Magnetometer hard- and soft-iron calibration.
