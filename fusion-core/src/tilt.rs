//! Roll, pitch and tilt-from-level from the accelerometer.
