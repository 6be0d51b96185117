//! Quaternion AHRS: gyroscope integration corrected towards gravity (accelerometer) and
//! magnetic north (magnetometer), with gyro-bias estimation and rejection of linear
//! acceleration and magnetic disturbances.
//!
//! The filter is a nonlinear complementary filter on the rotation group (Mahony, Hamel and
//! Pflimlin 2008; the same family as x-io's Fusion): each update measures the angle between
//! what the sensors point at and what the current attitude predicts, as the cross product
//! `e = measured × predicted` of unit vectors (|e| = sin of the error angle), and feeds it
//! back into the body rate:
//!
//! ```text
//! ω = ω_gyro − b + k_p · e          (integrated into q_nb)
//! ḃ = −k_i · e                      (gyro bias, only from accepted sensors)
//! ```
//!
//! The accelerometer error is taken against ENU up; the magnetometer error against east,
//! where the measured east is `m × up` using the *predicted* up, so the magnetometer only
//! ever turns the heading and never the tilt (as in Fusion).
//!
//! - **Initialisation**: the first usable accelerometer sample sets roll and pitch directly
//!   (no slow convergence); the first usable magnetometer sample sets the heading.
//! - **Acceleration rejection**: while the measured gravity direction is more than
//!   [`AhrsSettings::accel_rejection_deg`] from the prediction (linear acceleration,
//!   such as the lab's ≤ 0.3 g hand motions), the accelerometer is ignored and the gyro
//!   carries the attitude.
//! - **Magnetic rejection**: the magnetometer is ignored while its heading disagrees by
//!   more than [`AhrsSettings::mag_rejection_deg`] or the field strength leaves the
//!   reference by more than [`AhrsSettings::mag_field_tolerance`].
//! - **Recovery**: rejection that lasts [`AhrsSettings::rejection_timeout_s`] is treated as
//!   a wrong estimate rather than a disturbance: the sensor is used again until the estimate
//!   agrees with it ([`AhrsFlags::accel_recovery`], [`AhrsFlags::mag_recovery`]). A leaky
//!   counter (up by `dt` per rejected sample, down by 9 `dt` per accepted one) decides, so
//!   occasional accepted samples during a long move do not reset it.
//! - **Degenerate input**: an accelerometer shorter than [`AhrsSettings::min_accel_mps2`]
//!   (free fall), a zero magnetometer or one parallel to gravity is ignored and flagged.
//! - **Non-finite input** is never an error: a non-finite gyro or `dt_s` skips the sample
//!   (the state stays as it was), a non-finite accelerometer or magnetometer is treated as
//!   missing; [`AhrsFlags::non_finite_input`] says so. Finite input never fails.
//!
//! Everything is `f32`; there is no allocation and no randomness, so the same input gives
//! bit-identical output. The attitude is `q_nb`, body → ENU (see [`crate::convention`]).
//!
//! ```
//! use fusion_core::ahrs::{Ahrs, AhrsSettings};
//! use nalgebra::Vector3;
//!
//! let mut ahrs = Ahrs::new(AhrsSettings::default());
//! // Level and still, 225 Hz, magnetometer pointing north and down (northern hemisphere).
//! let gyro = Vector3::zeros();
//! let accel = Vector3::new(0.0, 0.0, 9.80665);
//! let mag = Vector3::new(0.0, 20.0, -40.0);
//! for _ in 0..225 {
//!     ahrs.update(gyro, accel, Some(mag), 1.0 / 225.0);
//! }
//! let e = ahrs.euler();
//! assert!(e.roll_rad.abs() < 1e-4 && e.pitch_rad.abs() < 1e-4);
//! // Body y points north, so body x points east: yaw 0, heading 90°.
//! assert!(e.yaw_rad.abs() < 1e-4);
//! assert!(!ahrs.flags().accel_ignored && !ahrs.flags().mag_ignored);
//! assert!(ahrs.linear_accel_nav_mps2().norm() < 1e-3);
//! ```

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::convention::{Euler, G_MPS2, heading_from_yaw_rad};

/// AHRS settings. Every field has a unit; [`Default`] documents the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AhrsSettings {
    /// Proportional gain `k_p`, 1/s: how fast accelerometer and magnetometer pull the
    /// attitude (a small error decays with time constant `1 / k_p` s). 0 gives pure gyro
    /// integration. Default 0.5 (2 s, as Fusion).
    pub gain_per_s: f32,
    /// Integral gain `k_i`, 1/s², of the gyro-bias estimate. 0 disables bias estimation.
    /// Default 0.02: with the default `k_p` the bias settles with a time constant of about
    /// `k_p / k_i` = 25 s and the loop stays overdamped (damping `k_p / (2√k_i)` ≈ 1.8).
    pub bias_gain_per_s2: f32,
    /// Largest gyro bias the estimate may reach, rad/s per axis. Default 0.1 (5.7 °/s, a
    /// little above the ICM-20948's ±5 °/s zero-rate offset).
    pub gyro_bias_limit_rad_s: f32,
    /// Angle between measured and predicted gravity beyond which the accelerometer is
    /// ignored, degrees; 0 or ≥ 180 disables rejection. Default 10.
    pub accel_rejection_deg: f32,
    /// Accelerometer magnitude below which it is ignored as free fall, m/s². Default 2.0.
    pub min_accel_mps2: f32,
    /// Heading disagreement beyond which the magnetometer is ignored, degrees; 0 or ≥ 180
    /// disables rejection. Default 10.
    pub mag_rejection_deg: f32,
    /// Relative change of the field strength, against the strength seen when the heading was
    /// initialised, beyond which the magnetometer is ignored as disturbed (dimensionless:
    /// 0.25 = ±25 %); 0 disables the check. Default 0.25.
    pub mag_field_tolerance: f32,
    /// How long a sensor may be rejected before it is trusted again (recovery), seconds; 0
    /// disables rejection altogether. Default 5.
    pub rejection_timeout_s: f32,
    /// Magnetic declination, degrees, positive when magnetic north is east of true north.
    /// With it the attitude's y axis is true north. Default 0.
    pub declination_deg: f32,
    /// Gravity used to remove it from the accelerometer, m/s². Default 9.80665.
    pub gravity_mps2: f32,
}

impl Default for AhrsSettings {
    /// `gain_per_s` 0.5, `bias_gain_per_s2` 0.02, `gyro_bias_limit_rad_s` 0.1,
    /// `accel_rejection_deg` 10, `min_accel_mps2` 2.0, `mag_rejection_deg` 10,
    /// `mag_field_tolerance` 0.25, `rejection_timeout_s` 5, `declination_deg` 0,
    /// `gravity_mps2` 9.80665.
    fn default() -> Self {
        Self {
            gain_per_s: 0.5,
            bias_gain_per_s2: 0.02,
            gyro_bias_limit_rad_s: 0.1,
            accel_rejection_deg: 10.0,
            min_accel_mps2: 2.0,
            mag_rejection_deg: 10.0,
            mag_field_tolerance: 0.25,
            rejection_timeout_s: 5.0,
            declination_deg: 0.0,
            gravity_mps2: G_MPS2,
        }
    }
}

/// What the last update did with its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent flags, as Fusion's FusionAhrsFlags"
)]
pub struct AhrsFlags {
    /// No usable accelerometer sample yet: the attitude is the identity and means nothing.
    pub initialising: bool,
    /// No usable magnetometer sample yet: yaw is relative to the start, not to north.
    pub heading_unknown: bool,
    /// The accelerometer did not correct the attitude in this update (missing, free fall,
    /// rejected or non-finite).
    pub accel_ignored: bool,
    /// The accelerometer was below [`AhrsSettings::min_accel_mps2`] (free fall or zero).
    pub accel_degenerate: bool,
    /// The accelerometer was used although it disagreed, after a rejection timeout.
    pub accel_recovery: bool,
    /// The magnetometer did not correct the heading in this update (none given, degenerate,
    /// disturbed, rejected or non-finite).
    pub mag_ignored: bool,
    /// The magnetometer was zero or parallel to gravity.
    pub mag_degenerate: bool,
    /// The field strength was outside [`AhrsSettings::mag_field_tolerance`].
    pub mag_disturbed: bool,
    /// The magnetometer was used although it disagreed, after a rejection timeout.
    pub mag_recovery: bool,
    /// Some input was NaN or infinite (or `dt_s` negative). If the gyro or `dt_s` was, the
    /// sample was skipped entirely.
    pub non_finite_input: bool,
}

/// Rejection bookkeeping for one sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Rejection {
    /// Leaky time counter, s, in `[0, timeout]`.
    counter_s: f32,
    recovering: bool,
}

impl Rejection {
    /// Decides whether a sample with this agreement is used, and updates the counter.
    #[inline]
    fn accept(&mut self, agrees: bool, dt_s: f32, timeout_s: f32) -> bool {
        if agrees {
            self.counter_s -= 9.0 * dt_s;
            if self.counter_s <= 0.0 {
                self.counter_s = 0.0;
                self.recovering = false;
            }
        } else {
            self.counter_s += dt_s;
            if self.counter_s >= timeout_s {
                self.counter_s = timeout_s;
                self.recovering = true;
            }
        }
        agrees || self.recovering
    }
}

/// The quaternion AHRS. See the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct Ahrs {
    settings: AhrsSettings,
    /// Derived from the settings, once.
    cos_accel_rejection: f32,
    cos_mag_rejection: f32,
    min_accel2: f32,
    /// Magnetic east in ENU: (cos δ, −sin δ).
    mag_east_enu: [f32; 2],
    rejection_enabled: bool,

    q_nb: UnitQuaternion<f32>,
    gyro_bias_rad_s: Vector3<f32>,
    accel_mps2: Vector3<f32>,
    accel_rejection: Rejection,
    mag_rejection: Rejection,
    /// Squared bounds of the accepted field strength, µT², from the first usable sample.
    mag_field2_range_ut2: [f32; 2],
    flags: AhrsFlags,
}

/// Cosine of a rejection angle; a disabled rejection accepts everything (cos = −2).
fn rejection_cos(angle_deg: f32, enabled: bool) -> f32 {
    if !enabled || angle_deg <= 0.0 || angle_deg >= 180.0 {
        -2.0
    } else {
        libm::cosf(angle_deg.to_radians())
    }
}

impl Ahrs {
    /// A filter waiting for its first accelerometer sample.
    #[must_use]
    pub fn new(settings: AhrsSettings) -> Self {
        let rejection_enabled = settings.rejection_timeout_s > 0.0 && settings.gain_per_s > 0.0;
        let (sin_d, cos_d) = libm::sincosf(settings.declination_deg.to_radians());
        Self {
            settings,
            cos_accel_rejection: rejection_cos(settings.accel_rejection_deg, rejection_enabled),
            cos_mag_rejection: rejection_cos(settings.mag_rejection_deg, rejection_enabled),
            min_accel2: settings.min_accel_mps2 * settings.min_accel_mps2,
            mag_east_enu: [cos_d, -sin_d],
            rejection_enabled,
            q_nb: UnitQuaternion::identity(),
            gyro_bias_rad_s: Vector3::zeros(),
            accel_mps2: Vector3::zeros(),
            accel_rejection: Rejection::default(),
            mag_rejection: Rejection::default(),
            mag_field2_range_ut2: [0.0, f32::MAX],
            flags: AhrsFlags {
                initialising: true,
                heading_unknown: true,
                accel_ignored: true,
                mag_ignored: true,
                ..AhrsFlags::default()
            },
        }
    }

    /// The settings in use.
    #[must_use]
    pub fn settings(&self) -> &AhrsSettings {
        &self.settings
    }

    /// Starts again from scratch (as [`Ahrs::new`] with the same settings).
    pub fn reset(&mut self) {
        *self = Self::new(self.settings);
    }

    /// One update.
    ///
    /// - `gyro_rad_s`: angular rate, rad/s, body frame;
    /// - `accel_mps2`: specific force, m/s², body frame (+g up at rest);
    /// - `mag_ut`: magnetic field, µT, body frame, hard/soft-iron corrected
    ///   ([`crate::mag_calibration`]); `None` for a 6-axis update or when no new sample came;
    /// - `dt_s`: time since the previous update, s.
    ///
    /// Returns the flags (also kept, [`Ahrs::flags`]).
    pub fn update(
        &mut self,
        gyro_rad_s: Vector3<f32>,
        accel_mps2: Vector3<f32>,
        mag_ut: Option<Vector3<f32>>,
        dt_s: f32,
    ) -> AhrsFlags {
        // One sum catches any NaN or infinity (finite inputs above ~1e37 would overflow it
        // and take the careful path, which accepts them).
        let sum = gyro_rad_s.x
            + gyro_rad_s.y
            + gyro_rad_s.z
            + accel_mps2.x
            + accel_mps2.y
            + accel_mps2.z
            + dt_s;
        let mag_ok = match &mag_ut {
            Some(m) => (m.x + m.y + m.z).is_finite(),
            None => true,
        };
        if !sum.is_finite() || !mag_ok || dt_s < 0.0 {
            return self.update_checked(gyro_rad_s, accel_mps2, mag_ut, dt_s);
        }
        self.step(gyro_rad_s, Some(accel_mps2), mag_ut, dt_s);
        self.flags
    }

    /// The slow path of [`Ahrs::update`]: sorts out which input is not finite.
    #[cold]
    fn update_checked(
        &mut self,
        gyro_rad_s: Vector3<f32>,
        accel_mps2: Vector3<f32>,
        mag_ut: Option<Vector3<f32>>,
        dt_s: f32,
    ) -> AhrsFlags {
        let finite = |v: &Vector3<f32>| v.iter().all(|c| c.is_finite());
        if !finite(&gyro_rad_s) || !dt_s.is_finite() || dt_s < 0.0 {
            self.flags.non_finite_input = true;
            return self.flags;
        }
        let accel = finite(&accel_mps2).then_some(accel_mps2);
        let mag = mag_ut.filter(finite);
        let bad = accel.is_none() || mag_ut.is_some() && mag.is_none();
        self.step(gyro_rad_s, accel, mag, dt_s);
        self.flags.non_finite_input = bad;
        if accel.is_none() {
            self.flags.accel_ignored = true;
        }
        self.flags
    }

    /// The filter proper; inputs are finite, `dt_s ≥ 0`.
    #[inline]
    fn step(
        &mut self,
        gyro_rad_s: Vector3<f32>,
        accel_mps2: Option<Vector3<f32>>,
        mag_ut: Option<Vector3<f32>>,
        dt_s: f32,
    ) {
        let mut flags = AhrsFlags {
            initialising: self.flags.initialising,
            heading_unknown: self.flags.heading_unknown,
            accel_ignored: true,
            mag_ignored: true,
            ..AhrsFlags::default()
        };
        let q = self.q_nb.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        // ENU up in the body frame: the third row of the rotation matrix of q_nb.
        let up = Vector3::new(
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        );
        let mut error = Vector3::zeros();

        if let Some(a) = accel_mps2 {
            self.accel_mps2 = a;
            let a2 = a.norm_squared();
            if a2 < self.min_accel2 {
                flags.accel_degenerate = true;
            } else if flags.initialising {
                self.initialise_tilt(&a);
                flags.initialising = false;
                flags.accel_ignored = false;
                if let Some(m) = mag_ut {
                    self.mag_step(&m, None, &mut flags, dt_s);
                }
                self.flags = flags;
                return;
            } else {
                let a_hat = a * (1.0 / libm::sqrtf(a2));
                let cos_err = a_hat.dot(&up);
                let agrees = cos_err >= self.cos_accel_rejection;
                let accepted = !self.rejection_enabled
                    || self
                        .accel_rejection
                        .accept(agrees, dt_s, self.settings.rejection_timeout_s);
                if accepted {
                    flags.accel_ignored = false;
                    flags.accel_recovery = !agrees;
                    let e = a_hat.cross(&up);
                    error = if cos_err < 0.0 {
                        normalise_or_zero(e)
                    } else {
                        e
                    };
                }
            }
        }

        if flags.initialising {
            // Nothing to anchor to yet; keep the identity and wait for gravity.
            self.flags = flags;
            return;
        }

        if let Some(m) = mag_ut
            && let Some(e) = self.mag_step(&m, Some(&up), &mut flags, dt_s)
        {
            error += e;
        }

        if self.settings.bias_gain_per_s2 > 0.0 && !(flags.accel_ignored && flags.mag_ignored) {
            let limit = self.settings.gyro_bias_limit_rad_s;
            let b = self.gyro_bias_rad_s - error * (self.settings.bias_gain_per_s2 * dt_s);
            self.gyro_bias_rad_s = b.map(|c| c.clamp(-limit, limit));
        }

        let rate = gyro_rad_s - self.gyro_bias_rad_s + error * self.settings.gain_per_s;
        self.integrate(&rate, dt_s);
        self.flags = flags;
    }

    /// Magnetometer part of an update. With `up` (the predicted ENU up in the body frame)
    /// returns the heading error to feed back; without, or while the heading is unknown, it
    /// sets the heading directly and returns `None`.
    #[inline]
    fn mag_step(
        &mut self,
        m: &Vector3<f32>,
        up: Option<&Vector3<f32>>,
        flags: &mut AhrsFlags,
        dt_s: f32,
    ) -> Option<Vector3<f32>> {
        let m2 = m.norm_squared();
        let q = self.q_nb.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let up = match up {
            Some(u) => *u,
            None => Vector3::new(
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ),
        };
        // Measured east: the horizontal part of the field turned a quarter turn.
        let east = m.cross(&up);
        let east2 = east.norm_squared();
        // Zero, or within ~0.6° of vertical: no heading in it.
        if east2 <= 1e-4 * m2 || m2 == 0.0 {
            flags.mag_degenerate = true;
            return None;
        }
        let east_hat = east * (1.0 / libm::sqrtf(east2));
        if flags.heading_unknown {
            self.initialise_heading(&east_hat);
            self.set_mag_reference(m2);
            flags.heading_unknown = false;
            flags.mag_ignored = false;
            return None;
        }
        let strength_ok = m2 >= self.mag_field2_range_ut2[0] && m2 <= self.mag_field2_range_ut2[1];
        flags.mag_disturbed = !strength_ok;
        // Predicted magnetic east in the body frame: Rᵀ (cos δ, −sin δ, 0), from the first
        // two rows of the rotation matrix of q_nb.
        let [ce, se] = self.mag_east_enu;
        let predicted = Vector3::new(
            ce * (1.0 - 2.0 * (y * y + z * z)) + se * 2.0 * (x * y + w * z),
            ce * 2.0 * (x * y - w * z) + se * (1.0 - 2.0 * (x * x + z * z)),
            ce * 2.0 * (x * z + w * y) + se * 2.0 * (y * z - w * x),
        );
        let cos_err = east_hat.dot(&predicted);
        let agrees = strength_ok && cos_err >= self.cos_mag_rejection;
        let accepted = !self.rejection_enabled
            || self
                .mag_rejection
                .accept(agrees, dt_s, self.settings.rejection_timeout_s);
        if !accepted {
            return None;
        }
        if !strength_ok {
            // Trusted again after the timeout: this is the local field now.
            self.set_mag_reference(m2);
        }
        flags.mag_ignored = false;
        flags.mag_recovery = !agrees;
        let e = east_hat.cross(&predicted);
        Some(if cos_err < 0.0 {
            normalise_or_zero(e)
        } else {
            e
        })
    }

    /// Takes a field strength, µT², as the reference for the disturbance check.
    fn set_mag_reference(&mut self, m2_ut2: f32) {
        let tol = self.settings.mag_field_tolerance;
        if tol > 0.0 {
            let lo = (1.0 - tol).max(0.0);
            self.mag_field2_range_ut2 = [lo * lo * m2_ut2, (1.0 + tol) * (1.0 + tol) * m2_ut2];
        }
    }

    /// Sets roll and pitch from gravity, keeping yaw zero.
    fn initialise_tilt(&mut self, accel_mps2: &Vector3<f32>) {
        if let Some(rp) = crate::tilt::roll_pitch_from_accel(accel_mps2) {
            self.q_nb = rp.to_quaternion();
        }
    }

    /// Turns the attitude about ENU up so the measured magnetic east (unit, body frame) lies
    /// at the declination-corrected east.
    fn initialise_heading(&mut self, east_hat_body: &Vector3<f32>) {
        let east_nav = self.q_nb * east_hat_body;
        let measured = libm::atan2f(east_nav.y, east_nav.x);
        let wanted = libm::atan2f(self.mag_east_enu[1], self.mag_east_enu[0]);
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), wanted - measured);
        self.q_nb = turn * self.q_nb;
    }

    /// `q ← q + ½ q ⊗ (0, ω dt)`, normalised (first order, as Fusion).
    #[inline]
    fn integrate(&mut self, rate_rad_s: &Vector3<f32>, dt_s: f32) {
        let h = rate_rad_s * (0.5 * dt_s);
        let q = self.q_nb.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let nw = w - x * h.x - y * h.y - z * h.z;
        let nx = x + w * h.x + y * h.z - z * h.y;
        let ny = y + w * h.y - x * h.z + z * h.x;
        let nz = z + w * h.z + x * h.y - y * h.x;
        let inv = 1.0 / libm::sqrtf(nw * nw + nx * nx + ny * ny + nz * nz);
        self.q_nb =
            UnitQuaternion::new_unchecked(Quaternion::new(nw * inv, nx * inv, ny * inv, nz * inv));
    }

    /// The attitude `q_nb`, body → ENU.
    #[must_use]
    pub fn quaternion(&self) -> UnitQuaternion<f32> {
        self.q_nb
    }

    /// The attitude body → NED ([`crate::convention::q_nb_enu_to_ned`]).
    #[must_use]
    pub fn quaternion_ned(&self) -> UnitQuaternion<f32> {
        crate::convention::q_nb_enu_to_ned(&self.q_nb)
    }

    /// Replaces the attitude (e.g. from a known start); the bias estimate is kept.
    pub fn set_quaternion(&mut self, q_nb: UnitQuaternion<f32>) {
        self.q_nb = q_nb;
        self.flags.initialising = false;
    }

    /// Roll, pitch and yaw, rad ([`crate::convention`]).
    #[must_use]
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.q_nb)
    }

    /// Compass heading of body x, rad, clockwise from (true, if the declination is set)
    /// north, in `[0, 2π)`.
    #[must_use]
    pub fn heading_rad(&self) -> f32 {
        heading_from_yaw_rad(self.euler().yaw_rad)
    }

    /// The estimated gyro bias, rad/s, body frame (subtracted from the gyro).
    #[must_use]
    pub fn gyro_bias_rad_s(&self) -> Vector3<f32> {
        self.gyro_bias_rad_s
    }

    /// Sets the gyro bias, rad/s (e.g. from [`crate::calibration`]), clamped to the limit.
    pub fn set_gyro_bias_rad_s(&mut self, bias_rad_s: Vector3<f32>) {
        let limit = self.settings.gyro_bias_limit_rad_s;
        self.gyro_bias_rad_s = bias_rad_s.map(|c| c.clamp(-limit, limit));
    }

    /// The flags of the last update.
    #[must_use]
    pub fn flags(&self) -> AhrsFlags {
        self.flags
    }

    /// The accelerometer reading gravity alone would give, m/s², body frame: ENU up scaled by
    /// [`AhrsSettings::gravity_mps2`], rotated into the body.
    #[must_use]
    pub fn gravity_body_mps2(&self) -> Vector3<f32> {
        self.q_nb
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, self.settings.gravity_mps2))
    }

    /// The last accelerometer sample used, m/s², body frame.
    #[must_use]
    pub fn accel_mps2(&self) -> Vector3<f32> {
        self.accel_mps2
    }

    /// Linear acceleration, m/s², body frame: the last accelerometer sample minus gravity.
    #[must_use]
    pub fn linear_accel_body_mps2(&self) -> Vector3<f32> {
        self.accel_mps2 - self.gravity_body_mps2()
    }

    /// Linear acceleration, m/s², ENU: the last accelerometer sample rotated into ENU, minus
    /// gravity on up.
    #[must_use]
    pub fn linear_accel_nav_mps2(&self) -> Vector3<f32> {
        let mut a = self.q_nb * self.accel_mps2;
        a.z -= self.settings.gravity_mps2;
        a
    }
}

/// `v / |v|`, or zero for a zero vector.
fn normalise_or_zero(v: Vector3<f32>) -> Vector3<f32> {
    let n2 = v.norm_squared();
    if n2 > 0.0 {
        v * (1.0 / libm::sqrtf(n2))
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f32 = G_MPS2;

    fn still_reading(
        q_nb: &UnitQuaternion<f32>,
        mag_enu: &Vector3<f32>,
    ) -> (Vector3<f32>, Vector3<f32>) {
        (
            q_nb.inverse() * Vector3::new(0.0, 0.0, G),
            q_nb.inverse() * mag_enu,
        )
    }

    #[test]
    fn initialises_from_first_samples() {
        let truth = Euler::from_degrees(20.0, -35.0, 120.0).to_quaternion();
        let mag_enu = Vector3::new(0.0, 22.0, -42.0);
        let (a, m) = still_reading(&truth, &mag_enu);
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        assert!(ahrs.flags().initialising);
        let f = ahrs.update(Vector3::zeros(), a, Some(m), 0.01);
        assert!(!f.initialising && !f.heading_unknown, "{f:?}");
        assert!(ahrs.quaternion().angle_to(&truth) < 1e-4);
    }

    #[test]
    fn heading_set_when_the_magnetometer_arrives_later() {
        let truth = Euler::from_degrees(5.0, 10.0, -60.0).to_quaternion();
        let mag_enu = Vector3::new(0.0, 22.0, -42.0);
        let (a, m) = still_reading(&truth, &mag_enu);
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        for _ in 0..10 {
            let f = ahrs.update(Vector3::zeros(), a, None, 0.01);
            assert!(f.heading_unknown && f.mag_ignored);
        }
        ahrs.update(Vector3::zeros(), a, Some(m), 0.01);
        assert!(!ahrs.flags().heading_unknown);
        assert!(ahrs.quaternion().angle_to(&truth) < 1e-3);
    }

    #[test]
    fn declination_turns_the_heading() {
        let settings = AhrsSettings {
            declination_deg: 12.0,
            ..AhrsSettings::default()
        };
        // Body x along magnetic north: with 12° east declination, true heading 12°.
        let mag_body = Vector3::new(20.0, 0.0, -40.0);
        let mut ahrs = Ahrs::new(settings);
        for _ in 0..500 {
            ahrs.update(
                Vector3::zeros(),
                Vector3::new(0.0, 0.0, G),
                Some(mag_body),
                0.01,
            );
        }
        assert!((ahrs.heading_rad().to_degrees() - 12.0).abs() < 0.01);
        assert!(!ahrs.flags().mag_ignored);
    }

    #[test]
    fn degenerate_and_non_finite_inputs_are_flagged_never_fatal() {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let g = Vector3::new(0.0, 0.0, G);
        ahrs.update(Vector3::zeros(), g, None, 0.01);
        let before = ahrs.quaternion();
        let f = ahrs.update(
            Vector3::zeros(),
            Vector3::zeros(),
            Some(Vector3::zeros()),
            0.01,
        );
        assert!(f.accel_degenerate && f.accel_ignored && f.mag_degenerate && f.mag_ignored);
        assert!(!f.non_finite_input);
        let f = ahrs.update(Vector3::new(f32::NAN, 0.0, 0.0), g, None, 0.01);
        assert!(f.non_finite_input);
        assert_eq!(ahrs.quaternion(), before, "a NaN gyro skips the sample");
        let f = ahrs.update(Vector3::zeros(), g, None, f32::INFINITY);
        assert!(f.non_finite_input);
        let f = ahrs.update(Vector3::zeros(), g, None, -0.01);
        assert!(f.non_finite_input);
        let f = ahrs.update(
            Vector3::zeros(),
            Vector3::new(0.0, f32::NAN, 0.0),
            None,
            0.01,
        );
        assert!(f.non_finite_input && f.accel_ignored);
        let f = ahrs.update(
            Vector3::zeros(),
            g,
            Some(Vector3::new(f32::INFINITY, 0.0, 0.0)),
            0.01,
        );
        assert!(f.non_finite_input && f.mag_ignored && !f.accel_ignored);
        // Mag along gravity has no heading.
        let f = ahrs.update(
            Vector3::zeros(),
            g,
            Some(Vector3::new(0.0, 0.0, -40.0)),
            0.01,
        );
        assert!(f.mag_degenerate && !f.non_finite_input);
        assert!(ahrs.quaternion().quaternion().norm() - 1.0 < 1e-6);
        assert!(ahrs.quaternion().angle_to(&before) < 1e-6);
    }

    #[test]
    fn acceleration_is_rejected_then_recovered() {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let g = Vector3::new(0.0, 0.0, G);
        for _ in 0..100 {
            ahrs.update(Vector3::zeros(), g, None, 0.01);
        }
        // 0.3 g sideways while level: apparent gravity 16.7° off.
        let pushed = Vector3::new(0.3 * G, 0.0, G);
        for _ in 0..100 {
            let f = ahrs.update(Vector3::zeros(), pushed, None, 0.01);
            assert!(f.accel_ignored && !f.accel_recovery);
        }
        assert!(
            ahrs.euler().pitch_rad.abs() < 1e-6,
            "the gyro held the attitude"
        );
        // It goes on past the 5 s timeout: the filter starts trusting it again.
        let mut recovered = false;
        for _ in 0..1000 {
            recovered |= ahrs
                .update(Vector3::zeros(), pushed, None, 0.01)
                .accel_recovery;
        }
        assert!(recovered);
        let expected = libm::atan2f(-0.3, 1.0);
        assert!((ahrs.euler().pitch_rad - expected).abs() < 0.02);
    }

    #[test]
    fn magnetic_disturbance_is_rejected() {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let g = Vector3::new(0.0, 0.0, G);
        let m = Vector3::new(0.0, 20.0, -40.0);
        for _ in 0..100 {
            ahrs.update(Vector3::zeros(), g, Some(m), 0.01);
        }
        // A magnet doubles the field: strength check.
        let f = ahrs.update(Vector3::zeros(), g, Some(m * 2.0), 0.01);
        assert!(f.mag_disturbed && f.mag_ignored);
        // Same strength, turned 40°: heading check.
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 40f32.to_radians()) * m;
        let f = ahrs.update(Vector3::zeros(), g, Some(turned), 0.01);
        assert!(f.mag_ignored && !f.mag_disturbed);
        assert!(ahrs.euler().yaw_rad.abs() < 1e-4);
    }

    #[test]
    fn estimates_a_constant_gyro_bias() {
        let bias = Vector3::new(0.02, -0.03, 0.01);
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let q = Euler::from_degrees(10.0, 20.0, 30.0).to_quaternion();
        let (a, m) = still_reading(&q, &Vector3::new(0.0, 20.0, -40.0));
        for _ in 0..(300 * 100) {
            ahrs.update(bias, a, Some(m), 0.01);
        }
        assert!(
            (ahrs.gyro_bias_rad_s() - bias).norm() < 1e-4,
            "{}",
            ahrs.gyro_bias_rad_s()
        );
        assert!(ahrs.quaternion().angle_to(&q) < 1e-3);
    }
}
