//! Process-noise matrices from physical noise densities and the sample period.
