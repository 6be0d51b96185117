//! The estimators `reckon run` streams: the quaternion AHRS for attitude and the
//! dead-reckoning estimator for position, velocity and the stationary flag, fed sample by
//! sample; and the decimation of their output to the chosen rate.

use fusion_core::ahrs::{Ahrs, AhrsFlags, AhrsSettings};
use fusion_core::calibration::AccelCalibration;
use fusion_core::convention::Euler;
use fusion_core::dead_reckoning::{
    Attitude, DeadReckoning, DeadReckoningSettings, Estimate as NavEstimate, EstimatorError, Status,
};
use fusion_core::mag_calibration::MagCalibration;
use fusion_core::noise::ImuNoise;
use nalgebra::{UnitQuaternion, Vector3};

use super::{GapCause, Reading};
use crate::estimate::{BRIDGE_MAX_S, Estimate, Flags};

/// Fusion settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionSettings {
    /// Use the magnetometer for heading, and how; `None`: heading from the gyro alone.
    pub mag: Option<MagSettings>,
    /// Bias and scale correction applied to every accelerometer sample before the estimators
    /// (`reckon calibrate accel`); `None` uses the accelerometer as read.
    pub accel: Option<AccelCalibration>,
    /// The samples come from the simulator.
    pub simulated: bool,
    /// Sensor noise the dead-reckoning filter is tuned from: the datasheet's, or a
    /// `reckon allan --json` result ([`crate::allan::AllanJson::imu_noise`]).
    pub noise: ImuNoise,
}

impl FusionSettings {
    /// The dead-reckoning settings these give: tuned from `noise`, and told that the
    /// accelerometer's body-frame bias is known when it is calibrated.
    #[must_use]
    pub fn dead_reckoning(&self) -> DeadReckoningSettings {
        let s = DeadReckoningSettings::with_noise(self.noise);
        if self.accel.is_some() {
            s.with_calibrated_accel()
        } else {
            s
        }
    }
}

/// How the magnetometer is used for heading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MagSettings {
    /// Hard- and soft-iron correction applied to every magnetometer sample before the AHRS
    /// (`reckon calibrate mag`). `None` uses the field as read, which on a real board is
    /// offset by tens of µT and turns the heading by tens of degrees.
    pub calibration: Option<MagCalibration>,
    /// Magnetic declination, degrees, positive when magnetic north is east of true north:
    /// with it, yaw is measured from true east (ENU) rather than magnetic east.
    pub declination_deg: f32,
}

impl MagSettings {
    /// The AHRS settings for this use of the magnetometer (or for none).
    fn ahrs_settings(mag: Option<&Self>) -> AhrsSettings {
        AhrsSettings {
            declination_deg: mag.map_or(0.0, |m| m.declination_deg),
            ..AhrsSettings::default()
        }
    }

    /// The field the AHRS is given, µT, body frame: corrected if there is a calibration.
    fn corrected_ut(&self, mag_ut: [f64; 3]) -> Vector3<f32> {
        let m = Vector3::from(mag_ut.map(|v| v as f32));
        self.calibration.map_or(m, |c| c.apply(&m))
    }
}

/// The estimators over one stream of samples.
///
/// Attitude comes from the AHRS (accelerometer corrections with rejection, optionally the
/// magnetometer); position, velocity and the stationary flag from the dead-reckoning
/// estimator, which keeps its own gyro-integrated attitude levelled only while the board is
/// still (so accelerations while moving do not tilt the navigation frame).
pub struct Fusion {
    settings: FusionSettings,
    ahrs: Ahrs,
    dr: DeadReckoning,
    /// Samples the dead-reckoning estimator refused (non-finite, time backwards).
    refused: u64,
    /// The AHRS was given the zero-velocity detector's gyro bias and levelled.
    seeded: bool,
    /// The detector's count of gyro bias changes seen so far.
    bias_relearned: u32,
    /// Dead reckoning's count of relevels seen so far.
    relevels: u32,
    /// Time of the newest sample the estimators were given.
    last_t_ns: Option<i64>,
    /// Samples were lost or left out since the estimators last saw one.
    interrupted: bool,
    /// Times the estimators started again after a long gap.
    restarts: u64,
    /// Where the output frame has the current estimators' origin, and how it is turned about
    /// ENU z against theirs (both zero until a restart).
    origin_m: [f32; 3],
    nav_yaw_rad: f32,
    attitude_yaw_rad: f32,
    /// Event flags (lost, repeated, saturated, faults) since the last estimate was taken;
    /// the state flags of the newest sample are in `latest.flags`.
    events: Flags,
    latest: Estimate,
}

impl Fusion {
    /// Fresh estimators.
    #[must_use]
    pub fn new(settings: FusionSettings) -> Self {
        Self {
            ahrs: Ahrs::new(MagSettings::ahrs_settings(settings.mag.as_ref())),
            settings,
            dr: DeadReckoning::new(settings.dead_reckoning()),
            refused: 0,
            seeded: false,
            bias_relearned: 0,
            relevels: 0,
            last_t_ns: None,
            interrupted: false,
            restarts: 0,
            origin_m: [0.0; 3],
            nav_yaw_rad: 0.0,
            attitude_yaw_rad: 0.0,
            events: Flags::NONE,
            latest: Estimate {
                q_nb: [1.0, 0.0, 0.0, 0.0],
                ..Estimate::default()
            },
        }
    }

    /// Feeds one sample.
    ///
    /// A sample marked stuck or implausible is left out. After lost or left-out samples the
    /// next one bridges the gap (it is integrated over the whole of it) unless the gap is
    /// longer than [`BRIDGE_MAX_S`]; then the estimators start again from this sample, and
    /// the output carries on from the last position and heading
    /// ([`Flags::ESTIMATOR_RESTARTED`]).
    pub fn update(&mut self, r: &Reading) {
        if !self.note_reading(r) {
            return;
        }
        let s = &r.sample;
        let dt_s = self.time_step_s(s.t_ns);
        let gyro = Vector3::from(s.gyro_rad_s.map(|v| v as f32));
        let accel = Vector3::from(s.accel_mps2.map(|v| v as f32));
        let accel = self.settings.accel.map_or(accel, |c| c.apply(&accel));
        let mag = self
            .settings
            .mag
            .and_then(|m| s.mag_ut.map(|v| m.corrected_ut(v)));
        let flags = self.ahrs.update(self.ahrs_rate(gyro), accel, mag, dt_s);
        let nav = self.dr.update(s.t_ns, gyro.into(), accel.into());
        self.follow_relevel(s.t_ns);
        self.hand_over_gyro_bias(s.t_ns);
        self.set_latest(s.t_ns, flags, nav, mag.is_some());
    }

    /// Notes what `r` is marked with: samples lost before it, the magnetometer lost, a
    /// saturated axis. `false` when `r` is left out (stuck or implausible).
    fn note_reading(&mut self, r: &Reading) -> bool {
        if r.gap_before > 0 {
            self.events |= Flags::SAMPLES_LOST;
            self.interrupted = true;
            if r.gap_cause == Some(GapCause::DeviceReset) {
                self.events |= Flags::DEVICE_RESET;
            }
        }
        self.latest.flags.set(Flags::MAG_LOST, r.mag_lost);
        if r.stuck || r.implausible {
            self.events |= if r.stuck {
                Flags::STUCK_DATA
            } else {
                Flags::IMPLAUSIBLE_SAMPLE
            };
            self.interrupted = true;
            return false;
        }
        if r.accel_saturated {
            self.events |= Flags::ACCEL_SATURATED;
        }
        if r.gyro_saturated {
            self.events |= Flags::GYRO_SATURATED;
        }
        true
    }

    /// The time from the previous sample to the one at `t_ns`, s (0 for the first), after
    /// starting the estimators again if the samples were interrupted for longer than
    /// [`BRIDGE_MAX_S`].
    fn time_step_s(&mut self, t_ns: i64) -> f32 {
        if std::mem::take(&mut self.interrupted)
            && self
                .last_t_ns
                .is_some_and(|t| (t_ns - t) as f64 * 1e-9 > BRIDGE_MAX_S)
        {
            self.restart();
        }
        let dt_s = self
            .last_t_ns
            .map_or(0.0, |t| (t_ns - t).max(0) as f32 * 1e-9);
        self.last_t_ns = Some(t_ns);
        dt_s
    }

    /// Dead reckoning levelled its tilt again while still, for another reason than a gyro
    /// bias change (which [`Fusion::hand_over_gyro_bias`], called after this, follows): the
    /// output's tilt is as wrong, and the AHRS would take seconds to pull it right. Level it
    /// too, and say so.
    fn follow_relevel(&mut self, t_ns: i64) {
        let relevels = self.dr.relevels();
        if relevels == self.relevels {
            return;
        }
        self.relevels = relevels;
        if self.dr.zupt().bias_relearned() != self.bias_relearned {
            return;
        }
        self.events |= Flags::RELEVELLED;
        Attitude::relevel(&mut self.ahrs, self.dr.zupt().mean_accel_mps2());
        tracing::warn!(
            "the tilt disagreed with the still accelerometer (t = {:.3} s; a knock faster than the gyro's full scale?): levelled again",
            t_ns as f64 * 1e-9
        );
    }

    /// The first still period measures the gyro bias (up to ±5 °/s on this part) far better
    /// than the AHRS learns it: hands it over with the levelled attitude, again whenever the
    /// detector learns it anew, and keeps handing it over while still (`t_ns`: the sample's
    /// time).
    fn hand_over_gyro_bias(&mut self, t_ns: i64) {
        let zupt = self.dr.zupt();
        if zupt.bias_relearned() != self.bias_relearned {
            // The gyro offset moved while still; the AHRS learns its own bias too slowly to
            // follow a step: hand it the new one, and take back what the old one turned.
            self.bias_relearned = zupt.bias_relearned();
            self.events |= Flags::GYRO_BIAS_RELEARNED;
            self.ahrs
                .set_gyro_bias_rad_s(Vector3::from(zupt.gyro_bias_rad_s()));
            Attitude::unturn(&mut self.ahrs, zupt.relearn_angle_rad());
            tracing::warn!(
                "the gyro's zero-rate output moved while still (t = {:.3} s): learned again",
                t_ns as f64 * 1e-9
            );
        }
        if !self.seeded && zupt.learned() {
            self.seeded = true;
            self.ahrs
                .set_gyro_bias_rad_s(Vector3::from(zupt.gyro_bias_rad_s()));
            if let Some(rp) =
                fusion_core::tilt::roll_pitch_from_accel(&Vector3::from(zupt.mean_accel_mps2()))
            {
                let yaw = self.ahrs.euler().yaw_rad;
                self.ahrs.set_quaternion(rp.with_yaw(yaw).to_quaternion());
            }
        } else if self.seeded && zupt.state().still {
            // While still, the detector's running mean of the rate stays the better bias:
            // nothing corrects the AHRS's own about the vertical (without a magnetometer),
            // and the zero-rate output wanders with temperature. Handed over only once, a
            // still simulated board's heading crept by 37° in 10 minutes.
            self.ahrs
                .set_gyro_bias_rad_s(Vector3::from(zupt.gyro_bias_rad_s()));
        }
    }

    /// The newest estimate, in the output frame: the attitude from the AHRS (`flags`: its
    /// update's), position, velocity and the stationary flag from the dead reckoning's `nav`
    /// for the sample at `t_ns`; `mag_given`: the AHRS was given a field.
    fn set_latest(
        &mut self,
        t_ns: i64,
        flags: AhrsFlags,
        nav: Result<NavEstimate, EstimatorError>,
        mag_given: bool,
    ) {
        let q = Self::turned(self.attitude_yaw_rad) * self.ahrs.quaternion();
        let euler = Euler::from_quaternion(&q).to_degrees();
        let turn = Self::turned(self.nav_yaw_rad);
        let origin = Vector3::from(self.origin_m);
        let e = &mut self.latest;
        e.t_ns = u64::try_from(t_ns).unwrap_or(0);
        e.q_nb = [q.w, q.i, q.j, q.k];
        [e.roll_deg, e.pitch_deg, e.yaw_deg] = euler;
        e.tilt_deg = fusion_core::tilt::tilt_of_attitude_rad(&q).to_degrees();
        match nav {
            Ok(nav) => {
                e.position_m = (origin + turn * Vector3::from(nav.position_m)).into();
                e.velocity_mps = (turn * Vector3::from(nav.velocity_mps)).into();
                e.flags.set(Flags::STATIONARY, nav.still);
                e.flags.set(
                    Flags::INITIALISING,
                    flags.initialising || nav.status == Status::Startup,
                );
            }
            Err(err) => {
                self.refused += 1;
                tracing::debug!("dead reckoning refused the sample at {t_ns} ns: {err}");
                e.flags.set(Flags::INITIALISING, flags.initialising);
            }
        }
        e.flags.set(Flags::SIMULATED, self.settings.simulated);
        e.flags
            .set(Flags::MAG_IN_USE, mag_given && !flags.heading_unknown);
    }

    /// The rate the AHRS is given, rad/s. Until the first still period hands it the gyro
    /// bias (`hand_over_gyro_bias`) it would integrate all of it (2.4 °/s on the simulated part: 1.3°
    /// of tilt by the hand-over at 0.5 s). While the detector's window is steady, its mean
    /// rate is what the bias will be learned as: the AHRS is given the rate less that.
    fn ahrs_rate(&self, gyro_rad_s: Vector3<f32>) -> Vector3<f32> {
        let provisional = if self.seeded {
            None
        } else {
            self.dr.zupt().provisional_gyro_bias_rad_s()
        };
        provisional.map_or(gyro_rad_s, |b| gyro_rad_s - Vector3::from(b))
    }

    /// A rotation about ENU z by `yaw_rad`.
    fn turned(yaw_rad: f32) -> UnitQuaternion<f32> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad)
    }

    /// New estimators; the output goes on from the current position and heading.
    fn restart(&mut self) {
        self.restarts += 1;
        self.events |= Flags::ESTIMATOR_RESTARTED;
        tracing::warn!(
            "no usable samples for more than {BRIDGE_MAX_S} s before t = {:.3} s: the estimators start again",
            self.latest.t_s()
        );
        // The dead-reckoning frame is where its own attitude had body x at its start.
        let [w, x, y, z] = self.dr.estimate().q_nb;
        let dr_q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        self.nav_yaw_rad += Euler::from_quaternion(&dr_q).yaw_rad;
        self.origin_m = self.latest.position_m;
        // With the magnetometer the new AHRS finds north itself.
        self.attitude_yaw_rad = if self.settings.mag.is_some() {
            0.0
        } else {
            self.latest.yaw_deg.to_radians()
        };
        self.ahrs = Ahrs::new(*self.ahrs.settings());
        self.dr = DeadReckoning::new(self.settings.dead_reckoning());
        self.seeded = false;
        self.bias_relearned = 0;
        self.relevels = 0;
        self.last_t_ns = None;
    }

    /// Times the estimators started again after a gap longer than [`BRIDGE_MAX_S`].
    #[must_use]
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// The estimate after the newest sample (without clearing the event flags).
    #[must_use]
    pub fn current(&self) -> &Estimate {
        &self.latest
    }

    /// Samples the dead-reckoning estimator refused (non-finite values, time backwards).
    #[must_use]
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// Marks that samples were lost or repeated, or bus transactions retried, since the
    /// previous estimate.
    pub fn note(&mut self, lost: bool, duplicated: bool, retried: bool) {
        if lost {
            self.events |= Flags::SAMPLES_LOST;
        }
        if duplicated {
            self.events |= Flags::SAMPLES_DUPLICATED;
        }
        if retried {
            self.events |= Flags::BUS_RETRIES;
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
    use host_sim::trace::ImuSample;

    /// The pipeline as `reckon run --sim` sets it up: no magnetometer, datasheet noise.
    fn fusion() -> Fusion {
        Fusion::new(FusionSettings {
            mag: None,
            accel: None,
            simulated: true,
            noise: ImuNoise::DATASHEET,
        })
    }

    /// `reckon run --accel-cal` tells the dead reckoning that the body-frame bias is known.
    #[test]
    fn a_calibrated_accelerometer_is_told_to_the_dead_reckoning() {
        let plain = fusion().settings;
        let calibrated = FusionSettings {
            accel: Some(AccelCalibration::default()),
            ..plain
        };
        assert_eq!(
            plain.dead_reckoning().body_bias_sigma_mps2,
            DeadReckoningSettings::default().body_bias_sigma_mps2
        );
        assert_eq!(
            calibrated.dead_reckoning().body_bias_sigma_mps2,
            fusion_core::dead_reckoning::CALIBRATED_BODY_BIAS_SIGMA_MPS2
        );
    }

    /// Sample `i` at 225 Hz of `gyro_rad_s` and `accel_mps2`, with a little deterministic
    /// noise so no two samples repeat.
    fn reading(i: i32, gyro_rad_s: [f64; 3], accel_mps2: [f64; 3]) -> Reading {
        let wobble = 1e-4 * (f64::from(i) * 1.7).sin();
        let [gx, gy, gz] = gyro_rad_s;
        let [ax, ay, az] = accel_mps2;
        Reading {
            sample: ImuSample::new(
                (f64::from(i) * 1e9 / 225.0) as i64,
                [gx + wobble, gy - wobble, gz + wobble],
                [ax + wobble, ay + wobble, az - wobble],
            ),
            index: u64::from(i.unsigned_abs()),
            ..Reading::default()
        }
    }

    /// A board lying flat.
    const FLAT: [f64; 3] = [0.0, 0.0, 9.80665];

    #[test]
    fn still_then_pushed_along_x() {
        // 3 s still, then 1 s at +0.5 m/s² along x.
        let mut f = fusion();
        let n_still = 3 * 225;
        let mut last = Estimate::default();
        for i in 0..(4 * 225_i32) {
            let ax = if i < n_still { 0.0 } else { 0.5 };
            f.update(&reading(i, [0.0; 3], [ax, 0.0, FLAT[2]]));
            let e = f.take();
            if i == n_still - 1 {
                assert!(e.stationary(), "still at the end of the still part: {e:?}");
                assert!(e.position_m.iter().all(|p| p.abs() < 1e-3), "{e:?}");
                assert!(e.tilt_deg < 0.1, "{e:?}");
            }
            last = e;
        }
        assert!(!last.stationary());
        assert!((last.position_m[0] - 0.25).abs() < 0.05, "{last:?}");
        assert!((last.velocity_mps[0] - 0.5).abs() < 0.05, "{last:?}");
        assert!(
            last.position_m[1].abs() < 0.02 && last.position_m[2].abs() < 0.02,
            "{last:?}"
        );
        assert!(last.flags.contains(Flags::SIMULATED));
        assert_eq!(f.refused(), 0);
    }

    #[test]
    fn a_biased_gyro_does_not_tilt_the_output_before_the_bias_is_handed_over() {
        // Still and flat from the start with 2.4 °/s of gyro offset about x and 1.7 about y.
        // The bias is handed over after 0.5 s still; before the provisional bias, the AHRS
        // integrated all of it meanwhile and tilted by 1.3° by then.
        let mut f = fusion();
        let mut worst_deg = 0.0_f32;
        for i in 0..225 {
            f.update(&reading(i, [0.042, -0.03, 0.0], FLAT));
            worst_deg = worst_deg.max(f.take().tilt_deg);
        }
        assert!(worst_deg < 0.1, "tilt up to {worst_deg}°");
    }

    #[test]
    fn a_gyro_offset_that_moves_while_still_is_flagged_and_followed() {
        // 2 s still, then the gyro's zero-rate output moves by 2–3 °/s per axis for the
        // remaining 4 s of rest.
        let mut f = fusion();
        let mut flagged = 0;
        let mut last = Estimate::default();
        for i in 0..(6 * 225_i32) {
            let jump = if i < 2 * 225 {
                [0.0; 3]
            } else {
                [0.04, -0.03, 0.05]
            };
            f.update(&reading(i, jump, FLAT));
            last = f.take();
            flagged += usize::from(last.flags.contains(Flags::GYRO_BIAS_RELEARNED));
        }
        assert_eq!(flagged, 1);
        assert!(last.stationary(), "{last:?}");
        assert!(last.position_m.iter().all(|p| p.abs() < 0.1), "{last:?}");
        // The output's orientation was handed the new bias and turned back: its tilt and
        // heading are where they were.
        // (Without taking the turn back the heading is 3.4° off.)
        assert!(last.tilt_deg < 0.2 && last.yaw_deg.abs() < 1.0, "{last:?}");
    }

    #[test]
    fn a_knock_past_the_gyro_full_scale_levels_the_output_too() {
        // 2 s still and flat, then tipped by 20° about x in 31 ms, the gyro clipped at
        // ±500 °/s (so it sees 15.6°), then still. Dead reckoning refuses the body-bias
        // reading and levels its tilt, and the output's with it: the AHRS alone was still
        // 2.7° off a second after the knock, and 0.6° after four.
        let (g, knock_rad, fs_rad_s) = (9.80665, 20_f64.to_radians(), 500_f64.to_radians());
        let knock_samples = 7;
        let rate_rad_s = knock_rad * 225.0 / f64::from(knock_samples);
        let mut f = fusion();
        let (mut flagged, mut flagged_at) = (0, 0);
        let (mut last, mut second_after) = (Estimate::default(), Estimate::default());
        for i in 0..(6 * 225_i32) {
            let k = (i - 2 * 225).clamp(0, knock_samples);
            let roll = knock_rad * f64::from(k) / f64::from(knock_samples);
            let w = if (1..=knock_samples).contains(&(i - 2 * 225)) {
                rate_rad_s.min(fs_rad_s)
            } else {
                0.0
            };
            f.update(&reading(
                i,
                [w, 0.0, 0.0],
                [0.0, g * roll.sin(), g * roll.cos()],
            ));
            last = f.take();
            if i == 3 * 225 {
                second_after = last;
            }
            if last.flags.contains(Flags::RELEVELLED) {
                flagged += 1;
                flagged_at = i;
            }
        }
        assert_eq!(flagged, 1);
        // At once: within half a second of the knock.
        assert!(flagged_at < 2 * 225 + 112, "{flagged_at}");
        assert!(!last.flags.contains(Flags::GYRO_BIAS_RELEARNED), "{last:?}");
        assert!(
            (second_after.roll_deg - 20.0).abs() < 0.2,
            "{second_after:?}"
        );
        assert!((last.roll_deg - 20.0).abs() < 0.2, "{last:?}");
        assert!(last.position_m.iter().all(|p| p.abs() < 0.1), "{last:?}");
    }

    #[test]
    fn a_still_boards_heading_follows_a_wandering_gyro_offset() {
        // A minute still while the gyro's zero-rate output drifts by 0.11 °/s about z (as
        // with temperature). Its integral, with the offset of the first still second
        // kept, is 3.4°; the detector's mean over the last 10 s lags the drift by 0.02 °/s,
        // which leaves 0.9°.
        let mut f = fusion();
        let n = 60 * 225_i32;
        let mut last = Estimate::default();
        for i in 0..n {
            let drift_rad_s = 2e-3 * f64::from(i) / f64::from(n);
            f.update(&reading(i, [0.0, 0.0, drift_rad_s], FLAT));
            last = f.take();
        }
        assert!(last.stationary(), "{last:?}");
        assert!(last.yaw_deg.abs() < 1.5, "{last:?}");
        assert!(!last.flags.contains(Flags::GYRO_BIAS_RELEARNED), "{last:?}");
    }

    #[test]
    fn a_turn_slower_than_the_detector_sees_is_taken_for_bias() {
        // The price of following the bias while still (README, `reckon run`): 0.5 °/s about
        // the vertical for a minute, after 2 s still, is below the detector's threshold and
        // looks like a wandering zero-rate output. The heading shows a few degrees of 30°.
        let mut f = fusion();
        let mut last = Estimate::default();
        for i in 0..(62 * 225_i32) {
            let w = if i < 2 * 225 {
                0.0
            } else {
                0.5_f64.to_radians()
            };
            f.update(&reading(i, [0.0, 0.0, w], FLAT));
            last = f.take();
        }
        eprintln!("0.5 °/s for 60 s: heading {:.2}° of 30°", last.yaw_deg);
        assert!(last.stationary(), "{last:?}");
        assert!(last.yaw_deg > 1.0 && last.yaw_deg < 5.0, "{last:?}");
    }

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
