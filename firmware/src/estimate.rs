//! What `reckon run` emits: one state estimate, in the units and frames of the stream.

use serde::{Deserialize, Serialize};

/// Gaps in the samples up to this long are bridged (the next sample is integrated over the
/// whole gap); longer ones restart the estimators ([`Flags::ESTIMATOR_RESTARTED`]), s.
pub const BRIDGE_MAX_S: f64 = 0.5;

/// Status bits of an [`Estimate`] (the `flags` field of every stream format).
///
/// Bit values are part of the stream format (README, "The stream"); never renumber them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Flags(pub u16);

impl Flags {
    /// The board is at rest (zero-velocity detector).
    pub const STATIONARY: Self = Self(1 << 0);
    /// The samples come from the simulated ICM-20948, not hardware.
    pub const SIMULATED: Self = Self(1 << 1);
    /// Samples were lost (FIFO overflow, a failed read, a device reset) since the previous
    /// estimate.
    pub const SAMPLES_LOST: Self = Self(1 << 2);
    /// Repeated samples were dropped since the previous estimate.
    pub const SAMPLES_DUPLICATED: Self = Self(1 << 3);
    /// The orientation filter is still converging after start-up.
    pub const INITIALISING: Self = Self(1 << 4);
    /// The accelerometer reached its full scale since the previous estimate.
    pub const ACCEL_SATURATED: Self = Self(1 << 5);
    /// The gyroscope reached its full scale since the previous estimate.
    pub const GYRO_SATURATED: Self = Self(1 << 6);
    /// The magnetometer is used for heading.
    pub const MAG_IN_USE: Self = Self(1 << 7);
    /// The IMU reset itself (a brown-out, say) and was set up again since the previous
    /// estimate; the samples missed are in `lost` (and [`Self::SAMPLES_LOST`] is set).
    pub const DEVICE_RESET: Self = Self(1 << 8);
    /// Samples were missing for longer than [`BRIDGE_MAX_S`]: the estimators started again
    /// (attitude from the accelerometer, position and heading carried on from before).
    /// Shorter gaps are bridged: the next sample is integrated over the whole gap.
    pub const ESTIMATOR_RESTARTED: Self = Self(1 << 9);
    /// The IMU's data registers were frozen (stuck data) since the previous estimate; those
    /// samples were not used.
    pub const STUCK_DATA: Self = Self(1 << 10);
    /// A corrupted sample (a value jumping away and back, e.g. a flipped bit on the bus) was
    /// seen since the previous estimate and not used.
    pub const IMPLAUSIBLE_SAMPLE: Self = Self(1 << 11);
    /// The magnetometer does not answer: no heading from it until it does.
    pub const MAG_LOST: Self = Self(1 << 12);
    /// Bus transactions failed and were retried since the previous estimate.
    pub const BUS_RETRIES: Self = Self(1 << 13);
    /// The gyroscope's zero-rate output moved while the board sat still (a reset, a supply
    /// glitch) and was learned again since the previous estimate: dead reckoning took back
    /// the turn the old value integrated and levelled its tilt again.
    pub const GYRO_BIAS_RELEARNED: Self = Self(1 << 14);
    /// Dead reckoning found its tilt wrong while the board sat still and levelled it again
    /// since the previous estimate (gravity turned otherwise than the gyro said: a knock
    /// faster than the gyro's full scale); the output orientation was levelled with it.
    pub const RELEVELLED: Self = Self(1 << 15);

    /// No flag set.
    pub const NONE: Self = Self(0);

    /// Every flag with its name, in bit order (for text output and docs).
    pub const NAMES: [(Self, &'static str); 16] = [
        (Self::STATIONARY, "stationary"),
        (Self::SIMULATED, "simulated"),
        (Self::SAMPLES_LOST, "samples_lost"),
        (Self::SAMPLES_DUPLICATED, "samples_duplicated"),
        (Self::INITIALISING, "initialising"),
        (Self::ACCEL_SATURATED, "accel_saturated"),
        (Self::GYRO_SATURATED, "gyro_saturated"),
        (Self::MAG_IN_USE, "mag_in_use"),
        (Self::DEVICE_RESET, "device_reset"),
        (Self::ESTIMATOR_RESTARTED, "estimator_restarted"),
        (Self::STUCK_DATA, "stuck_data"),
        (Self::IMPLAUSIBLE_SAMPLE, "implausible_sample"),
        (Self::MAG_LOST, "mag_lost"),
        (Self::BUS_RETRIES, "bus_retries"),
        (Self::GYRO_BIAS_RELEARNED, "gyro_bias_relearned"),
        (Self::RELEVELLED, "relevelled"),
    ];

    /// True when every bit of `other` is set.
    #[must_use]
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// Sets or clears the bits of `other`.
    pub fn set(&mut self, other: Self, on: bool) {
        if on {
            self.0 |= other.0;
        } else {
            self.0 &= !other.0;
        }
    }

    /// The names of the set flags, `|`-separated (`"stationary|simulated"`), or `""`.
    #[must_use]
    pub fn names(self) -> String {
        Self::NAMES
            .iter()
            .filter(|(f, _)| self.contains(*f))
            .map(|(_, n)| *n)
            .collect::<Vec<_>>()
            .join("|")
    }
}

impl std::ops::BitOr for Flags {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for Flags {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// One state estimate.
///
/// Frames: body = ICM-20948 axes as printed on the Sense HAT (B); navigation = z up, x the
/// horizontal direction of body x at the first sample, y left of it (the heading is
/// relative: dead reckoning uses no magnetometer). `q_nb` rotates body vectors into that
/// frame, or, with [`Flags::MAG_IN_USE`], into ENU (x east, y north, z up); positions and
/// velocities stay in the relative frame. Angles are Z-Y-X (yaw, pitch, roll) Euler angles
/// of `q_nb`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Estimate {
    /// Frame counter, +1 per estimate, wrapping at 2³².
    pub seq: u32,
    /// Time of the newest IMU sample used, ns since the first sample.
    pub t_ns: u64,
    /// Orientation, unit quaternion `[w, x, y, z]`, body → navigation (ENU with
    /// [`Flags::MAG_IN_USE`]).
    pub q_nb: [f32; 4],
    /// Roll, degrees (rotation about body x).
    pub roll_deg: f32,
    /// Pitch, degrees (rotation about body y).
    pub pitch_deg: f32,
    /// Yaw, degrees (rotation about z, counter-clockwise from navigation x: from east with
    /// [`Flags::MAG_IN_USE`]).
    pub yaw_deg: f32,
    /// Angle between body z and up, degrees (the lab's "angle from level").
    pub tilt_deg: f32,
    /// Position, m, navigation frame (heading relative), from the start.
    pub position_m: [f32; 3],
    /// Velocity, m/s, navigation frame (heading relative).
    pub velocity_mps: [f32; 3],
    /// Status bits.
    pub flags: Flags,
    /// IMU samples processed so far.
    pub samples: u32,
    /// IMU samples lost so far (FIFO overflow, read errors).
    pub lost: u32,
    /// Repeated IMU samples dropped so far.
    pub duplicated: u32,
}

impl Estimate {
    /// Time in seconds.
    #[must_use]
    pub fn t_s(&self) -> f64 {
        self.t_ns as f64 / 1e9
    }

    /// True when the zero-velocity detector says the board is at rest.
    #[must_use]
    pub fn stationary(&self) -> bool {
        self.flags.contains(Flags::STATIONARY)
    }
}

/// Angle between body z and up, degrees, of a unit quaternion `q_nb` `[w, x, y, z]`
/// ([`fusion_core::tilt::tilt_of_attitude_rad`], as every estimate's `tilt_deg`).
#[must_use]
pub fn tilt_deg(q: [f32; 4]) -> f32 {
    let [w, x, y, z] = q;
    let q = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z));
    fusion_core::tilt::tilt_of_attitude_rad(&q).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q_axis_angle(axis: [f64; 3], angle_deg: f64) -> [f32; 4] {
        let h = angle_deg.to_radians() / 2.0;
        let s = h.sin();
        [h.cos(), axis[0] * s, axis[1] * s, axis[2] * s].map(|v| v as f32)
    }

    #[test]
    fn tilt_ignores_yaw() {
        assert!(tilt_deg([1.0, 0.0, 0.0, 0.0]).abs() < 1e-4);
        assert!((tilt_deg(q_axis_angle([0.0, 0.0, 1.0], 80.0))).abs() < 1e-3);
        let t = tilt_deg(q_axis_angle([0.6, 0.8, 0.0], 18.0));
        assert!((t - 18.0).abs() < 1e-3, "{t}");
    }

    #[test]
    fn flags_names_and_bits() {
        let f = Flags::STATIONARY | Flags::SIMULATED;
        assert_eq!(f.0, 0b11);
        assert_eq!(f.names(), "stationary|simulated");
        let mut g = f;
        g.set(Flags::STATIONARY, false);
        assert_eq!(g, Flags::SIMULATED);
        assert!(!g.contains(Flags::STATIONARY));
    }
}
