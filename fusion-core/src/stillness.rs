//! Stationarity detection from accelerometer and gyroscope windows.
