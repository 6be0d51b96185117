//! A fixed-size linear Kalman filter over const-generic dimensions.
