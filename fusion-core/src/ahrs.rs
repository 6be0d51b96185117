//! Quaternion AHRS with gyro-bias estimation, acceleration and magnetic rejection.
