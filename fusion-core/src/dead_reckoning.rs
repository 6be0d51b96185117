//! The default dead-reckoning estimator: AHRS, gravity removal, Kalman filter and zero-velocity updates.
