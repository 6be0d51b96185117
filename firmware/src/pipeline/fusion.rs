//! The estimators `reckon run` streams: the quaternion AHRS for attitude and the
//! dead-reckoning estimator for position, velocity and the stationary flag, fed sample by
//! sample; and the decimation of their output to the chosen rate.

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::convention::Euler;
use nalgebra::Vector3;

use super::Reading;
use crate::estimate::{Estimate, Flags};

/// Fusion settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionSettings {
    /// Use the magnetometer for heading (it must be calibrated for that to help).
    pub use_mag: bool,
    /// The samples come from the simulator.
    pub simulated: bool,
}

/// The estimators over one stream of samples.
pub struct Fusion {
    settings: FusionSettings,
    ahrs: Ahrs,
    last_t_ns: Option<i64>,
    /// Event flags (lost, repeated, saturated) since the last estimate was taken; the state
    /// flags of the newest sample are in `latest.flags`.
    events: Flags,
    latest: Estimate,
}

impl Fusion {
    /// Fresh estimators.
    #[must_use]
    pub fn new(settings: FusionSettings) -> Self {
        Self {
            settings,
            ahrs: Ahrs::new(AhrsSettings::default()),
            last_t_ns: None,
            events: Flags::NONE,
            latest: Estimate {
                q_nb: [1.0, 0.0, 0.0, 0.0],
                ..Estimate::default()
            },
        }
    }

    /// Feeds one sample.
    pub fn update(&mut self, r: &Reading) {
        let s = &r.sample;
        let dt_s = self
            .last_t_ns
            .map_or(0.0, |t| (s.t_ns - t).max(0) as f32 * 1e-9);
        self.last_t_ns = Some(s.t_ns);
        let gyro = Vector3::from(s.gyro_rad_s.map(|v| v as f32));
        let accel = Vector3::from(s.accel_mps2.map(|v| v as f32));
        let mag = if self.settings.use_mag {
            s.mag_ut.map(|m| Vector3::from(m.map(|v| v as f32)))
        } else {
            None
        };
        let flags = self.ahrs.update(gyro, accel, mag, dt_s);
        let q = self.ahrs.quaternion();
        let euler = Euler::from_quaternion(&q).to_degrees();
        let e = &mut self.latest;
        e.t_ns = u64::try_from(s.t_ns).unwrap_or(0);
        e.q_nb = [q.w, q.i, q.j, q.k];
        [e.roll_deg, e.pitch_deg, e.yaw_deg] = euler;
        e.tilt_deg = fusion_core::tilt::tilt_of_attitude_rad(&q).to_degrees();
        e.flags.set(Flags::SIMULATED, self.settings.simulated);
        e.flags.set(Flags::INITIALISING, flags.initialising);
        e.flags.set(
            Flags::MAG_IN_USE,
            self.settings.use_mag && !flags.heading_unknown,
        );
        if r.accel_saturated {
            self.events |= Flags::ACCEL_SATURATED;
        }
        if r.gyro_saturated {
            self.events |= Flags::GYRO_SATURATED;
        }
    }

    /// Marks that samples were lost or repeated since the previous estimate.
    pub fn note(&mut self, lost: bool, duplicated: bool) {
        if lost {
            self.events |= Flags::SAMPLES_LOST;
        }
        if duplicated {
            self.events |= Flags::SAMPLES_DUPLICATED;
        }
    }

    /// The current estimate, with the event flags gathered since the previous call (which
    /// are then cleared). `seq` and the counters are the caller's.
    pub fn take(&mut self) -> Estimate {
        let mut e = self.latest;
        e.flags |= self.events;
        self.events = Flags::NONE;
        e
    }
}

/// Picks which samples get an estimate, at `rate_hz` on the sensor's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decimator {
    period_ns: i64,
    next_ns: Option<i64>,
}

impl Decimator {
    /// Estimates every `1 / rate_hz` seconds of sensor time (every sample if the rate is at
    /// or above the sensor's).
    #[must_use]
    pub fn new(rate_hz: f64) -> Self {
        Self {
            period_ns: (1e9 / rate_hz).round().max(1.0) as i64,
            next_ns: None,
        }
    }

    /// True when the sample at `t_ns` should produce an estimate.
    pub fn due(&mut self, t_ns: i64) -> bool {
        match self.next_ns {
            Some(next) if t_ns < next => false,
            Some(next) => {
                // Keep the grid, unless far behind (after lost samples): then restart it.
                let n = next + self.period_ns;
                self.next_ns = Some(if n <= t_ns { t_ns + self.period_ns } else { n });
                true
            }
            None => {
                self.next_ns = Some(t_ns + self.period_ns);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimates_on_the_sensor_clock() {
        // 225 Hz samples, 100 Hz estimates: 100 in a second.
        let mut d = Decimator::new(100.0);
        let period = 1e9 / 225.0;
        let n = (0..225)
            .filter(|&i| d.due((f64::from(i) * period) as i64))
            .count();
        assert_eq!(n, 100);
        // At or above the sample rate: every sample.
        let mut d = Decimator::new(1000.0);
        assert_eq!(
            (0..225)
                .filter(|&i| d.due((f64::from(i) * period) as i64))
                .count(),
            225
        );
    }
}
