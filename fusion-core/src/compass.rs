//! Tilt-compensated compass heading.
