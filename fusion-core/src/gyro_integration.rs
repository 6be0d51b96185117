//! Angles from integrating the gyroscope: per-axis Euler rates (the lab's) and quaternion integration.
