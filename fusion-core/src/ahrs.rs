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
//!   more than [`AhrsSettings::mag_rejection_deg`] or the horizontal field strength leaves
//!   the reference by more than [`AhrsSettings::mag_field_tolerance`].
//! - **Recovery**: rejection that lasts [`AhrsSettings::rejection_timeout_s`] is treated as
//!   a wrong estimate rather than a disturbance: the sensor is used again until the estimate
//!   agrees with it ([`AhrsFlags::accel_recovery`], [`AhrsFlags::mag_recovery`]). A leaky
//!   counter (up by `dt` per rejected sample, down by 9 `dt` per accepted one) decides, so
//!   occasional accepted samples during a long move do not reset it.
//! - **Degenerate input**: an accelerometer shorter than [`AhrsSettings::min_accel_mps2`]
//!   (free fall), a zero magnetometer or one parallel to gravity is ignored and flagged.
//! - **Non-finite input** is never an error: a non-finite gyro or `dt_s` skips the sample
//!   (the state stays as it was), a non-finite accelerometer or magnetometer is treated as
//!   missing; [`AhrsFlags::non_finite_input`] says so. Finite input never fails (a
//!   rotation step too large for `f32`, |ω| dt beyond ~1e19 rad, leaves the attitude as it was).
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
//!
//! # Seed the gyro bias from a still start
//!
//! The bias estimate learns slowly (time constant `k_p / k_i` ≈ 25 s with the defaults), and
//! the ICM-20948's zero-rate offset reaches ±5 °/s. Until it has been learned, the
//! accelerometer holds roll and pitch about `bias / k_p` off (2.4 °/s of offset: about 4°),
//! and without a magnetometer nothing corrects the bias about the vertical, so yaw drifts at
//! its full rate. If the board starts still, measure the bias there and hand it over with
//! [`Ahrs::set_gyro_bias_rad_s`], as the `reckon` firmware does: the mean rate over the first
//! seconds ([`StartBias`](crate::gyro_integration::StartBias)), or the bias the zero-velocity
//! detector learns once it has seen the board still
//! ([`Zupt::gyro_bias_rad_s`](crate::zupt::Zupt::gyro_bias_rad_s) after
//! [`Zupt::learned`](crate::zupt::Zupt::learned)), which also tells a still start from a
//! moving one.
//!
//! ```
//! use fusion_core::ahrs::{Ahrs, AhrsSettings};
//! use fusion_core::gyro_integration::StartBias;
//! use nalgebra::Vector3;
//!
//! // A still, level board at 225 Hz; the gyro reads its offset (2.4 °/s on x, 1 °/s on z).
//! let offset_rad_s = Vector3::new(2.4_f32.to_radians(), 0.0, 1.0_f32.to_radians());
//! let accel = Vector3::new(0.0, 0.0, 9.80665);
//! let mut plain = Ahrs::new(AhrsSettings::default());
//! let mut seeded = Ahrs::new(AhrsSettings::default());
//! let mut start = StartBias::new(1.0); // the first second
//! for k in 0..5 * 225 {
//!     let t_ns = k * 1_000_000_000 / 225;
//!     let gyro = offset_rad_s;
//!     if !start.done() {
//!         seeded.set_gyro_bias_rad_s(start.update(t_ns, &gyro));
//!     }
//!     plain.update(gyro, accel, None, 1.0 / 225.0);
//!     seeded.update(gyro, accel, None, 1.0 / 225.0);
//! }
//! let [roll, _, yaw] = plain.euler().to_degrees();
//! assert!(roll.abs() > 3.0 && yaw.abs() > 4.0); // 5 s after the start
//! let [roll, _, yaw] = seeded.euler().to_degrees();
//! assert!(roll.abs() < 0.01 && yaw.abs() < 0.01);
//! ```

#![expect(
    clippy::inline_always,
    reason = "the update's hot path is kept in one function; its instruction count is measured against Fusion by bench/fusion-c"
)]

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
    /// Relative change of the horizontal field strength (the part of the field
    /// perpendicular to the estimated up), against the strength seen when the heading was
    /// set, beyond which the magnetometer is ignored as disturbed (dimensionless: 0.25 =
    /// ±25 %); 0 disables the check. Default 0.25.
    pub mag_field_tolerance: f32,
    /// How long a sensor may be rejected before it is trusted again (recovery), seconds; 0
    /// disables rejection altogether. Default 5.
    pub rejection_timeout_s: f32,
    /// Magnetic declination, degrees, positive when magnetic north is east of true north.
    /// With it the attitude's y axis is true north; at 0 the heading is magnetic. Default 0.
    /// host-sim's default field has 13° (`host_sim::errors::EarthField::DEFAULT_DECLINATION_DEG`):
    /// pass that to compare with its true-north truth.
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
    /// The horizontal field strength was outside [`AhrsSettings::mag_field_tolerance`].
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
    #[inline(always)]
    fn accept(&mut self, agrees: bool, dt_s: f32, timeout_s: f32) -> bool {
        if agrees {
            // The usual case, a compare and a branch: nothing to count down.
            if self.counter_s > 0.0 {
                self.count_down(dt_s);
            }
            true
        } else {
            self.count_up(dt_s, timeout_s)
        }
    }

    #[inline(never)]
    fn count_down(&mut self, dt_s: f32) {
        self.counter_s -= 9.0 * dt_s;
        if self.counter_s <= 0.0 {
            self.counter_s = 0.0;
            self.recovering = false;
        }
    }

    #[inline(never)]
    fn count_up(&mut self, dt_s: f32, timeout_s: f32) -> bool {
        self.counter_s += dt_s;
        if self.counter_s >= timeout_s {
            self.counter_s = timeout_s;
            self.recovering = true;
        }
        self.recovering
    }
}

/// The quaternion AHRS. See the [module docs](self).
///
/// It learns the gyro bias itself, but slowly (about 25 s with the defaults): with a real
/// part's offset, seed it from a still start with [`set_gyro_bias_rad_s`](Self::set_gyro_bias_rad_s)
/// (see [Seed the gyro bias](self#seed-the-gyro-bias-from-a-still-start)), or roll and pitch
/// are degrees off for the first tens of seconds and 6-axis yaw drifts at the offset's rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Ahrs {
    settings: AhrsSettings,
    /// Derived from the settings, once.
    cos_accel_rejection: f32,
    cos_mag_rejection: f32,
    min_accel2: f32,
    /// Magnetic ENU → true ENU, `Rz(−δ)`; `None` without declination.
    q_true_mag: Option<UnitQuaternion<f32>>,

    /// The filter state: body → *magnetic* ENU (x magnetic east). `q_nb = q_true_mag · q_nm`.
    q_nm: UnitQuaternion<f32>,
    gyro_bias_rad_s: Vector3<f32>,
    accel_mps2: Vector3<f32>,
    accel_rejection: Rejection,
    mag_rejection: Rejection,
    /// Squared bounds of the accepted horizontal field strength, µT², from the sample that
    /// set the heading.
    mag_h2_range_ut2: [f32; 2],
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

/// The rows of the rotation matrix of `q` that the filter needs, in the body frame:
/// ENU east (`Rᵀ x̂`, the first row) and ENU up (`Rᵀ ẑ`, the third row).
#[inline(always)]
fn east_and_up(q: &Quaternion<f32>) -> (Vector3<f32>, Vector3<f32>) {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let east = Vector3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
    );
    let up = Vector3::new(
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    );
    (east, up)
}

impl Ahrs {
    /// A filter waiting for its first accelerometer sample.
    #[must_use]
    pub fn new(settings: AhrsSettings) -> Self {
        let rejection_enabled = settings.rejection_timeout_s > 0.0 && settings.gain_per_s > 0.0;
        let q_true_mag = (settings.declination_deg != 0.0).then(|| {
            UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                -settings.declination_deg.to_radians(),
            )
        });
        Self {
            settings,
            cos_accel_rejection: rejection_cos(settings.accel_rejection_deg, rejection_enabled),
            cos_mag_rejection: rejection_cos(settings.mag_rejection_deg, rejection_enabled),
            min_accel2: settings.min_accel_mps2 * settings.min_accel_mps2,
            q_true_mag,
            q_nm: UnitQuaternion::identity(),
            gyro_bias_rad_s: Vector3::zeros(),
            accel_mps2: Vector3::zeros(),
            accel_rejection: Rejection::default(),
            mag_rejection: Rejection::default(),
            mag_h2_range_ut2: [f32::MIN_POSITIVE, f32::MAX],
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
    #[inline]
    pub fn update(
        &mut self,
        gyro_rad_s: Vector3<f32>,
        accel_mps2: Vector3<f32>,
        mag_ut: Option<Vector3<f32>>,
        dt_s: f32,
    ) -> AhrsFlags {
        // One sum catches a NaN or infinite gyro or period (finite rates above ~1e37 would
        // overflow it and take the careful path, which hands them back to the step here).
        // The accelerometer and magnetometer are checked where their norms are computed anyway.
        let sum = gyro_rad_s.x + gyro_rad_s.y + gyro_rad_s.z + dt_s;
        if (!sum.is_finite()
            || dt_s < 0.0
            || self.flags.initialising
            || self.flags.heading_unknown && mag_ut.is_some())
            && let Some(flags) = self.update_rare(gyro_rad_s, accel_mps2, mag_ut, dt_s)
        {
            return flags;
        }
        self.step(&gyro_rad_s, &accel_mps2, mag_ut.as_ref(), dt_s);
        self.flags
    }

    /// The rare cases of [`Ahrs::update`]: a non-finite gyro or period, initialisation,
    /// and the first magnetometer sample. `None` hands the sample back to the ordinary
    /// step (finite rates whose sum overflowed).
    #[cold]
    #[inline(never)]
    fn update_rare(
        &mut self,
        gyro_rad_s: Vector3<f32>,
        accel_mps2: Vector3<f32>,
        mag_ut: Option<Vector3<f32>>,
        dt_s: f32,
    ) -> Option<AhrsFlags> {
        let finite = |v: &Vector3<f32>| v.iter().all(|c| c.is_finite());
        if !finite(&gyro_rad_s) || !dt_s.is_finite() || dt_s < 0.0 {
            self.flags.non_finite_input = true;
            return Some(self.flags);
        }
        let mag = mag_ut.filter(finite);
        if self.flags.initialising {
            // Nothing to integrate from yet: wait for gravity, then take it as it is.
            let accel_ok = finite(&accel_mps2);
            let usable = accel_ok && accel_mps2.norm_squared() >= self.min_accel2;
            self.flags = AhrsFlags {
                initialising: !usable,
                heading_unknown: true,
                accel_ignored: !usable,
                accel_degenerate: accel_ok && !usable,
                mag_ignored: true,
                non_finite_input: !accel_ok,
                ..AhrsFlags::default()
            };
            if usable {
                self.accel_mps2 = accel_mps2;
                if let Some(rp) = crate::tilt::roll_pitch_from_accel(&accel_mps2) {
                    self.q_nm = rp.to_quaternion();
                }
            }
        } else if self.flags.heading_unknown {
            // Initialised, first magnetometer sample: an ordinary 6-axis step first.
            self.step(&gyro_rad_s, &accel_mps2, None, dt_s);
        } else {
            // Only a finite gyro whose sum overflowed gets here: the ordinary step.
            return None;
        }
        if !self.flags.initialising
            && let Some(m) = mag
        {
            self.initialise_heading(&m);
        }
        if mag_ut.is_some() && mag.is_none() {
            self.flags.non_finite_input = true;
        }
        Some(self.flags)
    }

    /// The filter proper; inputs are finite, `dt_s ≥ 0`, the filter is initialised and the
    /// heading known if `mag_ut` is given.
    ///
    /// Written out in scalars: this is the hot path, and plain `f32` arithmetic compiles to
    /// fewer instructions than the vector types' shuffles (see `bench/fusion-c`).
    #[inline(always)]
    fn step(
        &mut self,
        gyro_rad_s: &Vector3<f32>,
        accel_mps2: &Vector3<f32>,
        mag_ut: Option<&Vector3<f32>>,
        dt_s: f32,
    ) {
        let mut flags = AhrsFlags {
            heading_unknown: self.flags.heading_unknown,
            accel_ignored: true,
            mag_ignored: true,
            ..AhrsFlags::default()
        };
        let q = *self.q_nm.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        // Predicted ENU up in the body frame: the third row of the rotation matrix.
        let up = [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ];
        let mut error = [0.0_f32; 3];

        let a = [accel_mps2.x, accel_mps2.y, accel_mps2.z];
        let a2 = dot(&a, &a);
        // Also false for a NaN or infinite norm.
        let usable = a2 >= self.min_accel2 && a2 < f32::INFINITY;
        if usable {
            self.accel_mps2 = *accel_mps2;
            let a_hat = scale(&a, 1.0 / libm::sqrtf(a2));
            let cos_err = dot(&a_hat, &up);
            let agrees = cos_err >= self.cos_accel_rejection;
            if self
                .accel_rejection
                .accept(agrees, dt_s, self.settings.rejection_timeout_s)
            {
                flags.accel_ignored = false;
                flags.accel_recovery = !agrees;
                error = residual(&a_hat, &up, cos_err);
            }
        } else {
            self.accel_unusable(accel_mps2, &mut flags);
        }

        if let Some(m) = mag_ut {
            // Predicted magnetic east in the body frame: the first row.
            let east = [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ];
            if let Some(e) = self.mag_error(&[m.x, m.y, m.z], &east, &up, &mut flags, dt_s) {
                error = [error[0] + e[0], error[1] + e[1], error[2] + e[2]];
            }
        }

        // ḃ = −k_i e (e is zero when no sensor was used, leaving b as it was).
        let k_i = self.settings.bias_gain_per_s2 * dt_s;
        let limit = self.settings.gyro_bias_limit_rad_s;
        let clamp = |c: f32| {
            if c > limit {
                limit
            } else if c < -limit {
                -limit
            } else {
                c
            }
        };
        let b = &mut self.gyro_bias_rad_s;
        b.x = clamp(b.x - k_i * error[0]);
        b.y = clamp(b.y - k_i * error[1]);
        b.z = clamp(b.z - k_i * error[2]);

        let k_p = self.settings.gain_per_s;
        let rate = [
            gyro_rad_s.x - b.x + k_p * error[0],
            gyro_rad_s.y - b.y + k_p * error[1],
            gyro_rad_s.z - b.z + k_p * error[2],
        ];
        self.integrate(&rate, dt_s);
        self.flags = flags;
    }

    /// The heading error from a magnetometer sample, or `None` if it is not used; `east`
    /// and `up` are the predicted magnetic east and up in the body frame.
    #[inline(always)]
    fn mag_error(
        &mut self,
        m: &[f32; 3],
        east: &[f32; 3],
        up: &[f32; 3],
        flags: &mut AhrsFlags,
        dt_s: f32,
    ) -> Option<[f32; 3]> {
        // Measured east: the horizontal part of the field turned a quarter turn about up;
        // its length is the horizontal field strength.
        let measured = cross(m, up);
        let h2 = dot(&measured, &measured);
        let [lo, hi] = self.mag_h2_range_ut2;
        // Also false for NaN: non-finite, zero and vertical fields all go the slow way.
        if !(h2 >= lo && h2 <= hi) {
            return self.mag_out_of_range(m, &measured, h2, east, flags, dt_s);
        }
        let measured = scale(&measured, 1.0 / libm::sqrtf(h2));
        let cos_err = dot(&measured, east);
        let agrees = cos_err >= self.cos_mag_rejection;
        if !self
            .mag_rejection
            .accept(agrees, dt_s, self.settings.rejection_timeout_s)
        {
            return None;
        }
        flags.mag_ignored = false;
        flags.mag_recovery = !agrees;
        Some(residual(&measured, east, cos_err))
    }

    /// An accelerometer sample too short (free fall), too long or not finite: not used.
    #[cold]
    #[inline(never)]
    fn accel_unusable(&mut self, accel_mps2: &Vector3<f32>, flags: &mut AhrsFlags) {
        if accel_mps2.iter().all(|c| c.is_finite()) {
            self.accel_mps2 = *accel_mps2;
            flags.accel_degenerate = true;
        } else {
            flags.non_finite_input = true;
        }
    }

    /// A magnetometer sample whose horizontal strength `h2` (µT²) is outside the accepted
    /// range: not finite, degenerate (zero or vertical), or disturbed — and then used anyway
    /// if the rejection has timed out, with its strength as the new reference.
    #[cold]
    #[inline(never)]
    fn mag_out_of_range(
        &mut self,
        m: &[f32; 3],
        measured: &[f32; 3],
        h2: f32,
        east: &[f32; 3],
        flags: &mut AhrsFlags,
        dt_s: f32,
    ) -> Option<[f32; 3]> {
        if !m.iter().all(|c| c.is_finite()) {
            flags.non_finite_input = true;
            return None;
        }
        let m2 = dot(m, m);
        // Zero, or within ~0.6° of vertical: no heading in it.
        if h2 <= 1e-4 * m2 || !h2.is_finite() {
            flags.mag_degenerate = true;
            return None;
        }
        flags.mag_disturbed = true;
        if !self
            .mag_rejection
            .accept(false, dt_s, self.settings.rejection_timeout_s)
        {
            return None;
        }
        // Trusted again after the timeout: this is the local field now.
        self.set_mag_reference(h2);
        let measured = scale(measured, 1.0 / libm::sqrtf(h2));
        flags.mag_ignored = false;
        flags.mag_recovery = true;
        Some(residual(&measured, east, dot(&measured, east)))
    }

    /// Takes a horizontal field strength squared, µT², as the reference for the disturbance
    /// check.
    fn set_mag_reference(&mut self, h2_ut2: f32) {
        let tol = self.settings.mag_field_tolerance;
        self.mag_h2_range_ut2 = if tol > 0.0 {
            let lo = (1.0 - tol).max(0.0);
            [
                (lo * lo * h2_ut2).max(f32::MIN_POSITIVE),
                (1.0 + tol) * (1.0 + tol) * h2_ut2,
            ]
        } else {
            [f32::MIN_POSITIVE, f32::MAX]
        };
    }

    /// Turns the attitude about up so the field's horizontal part points magnetic north,
    /// and takes its strength as the reference. Degenerate fields are flagged and skipped.
    fn initialise_heading(&mut self, m: &Vector3<f32>) {
        let (_, up) = east_and_up(self.q_nm.quaternion());
        let measured = m.cross(&up);
        let m2 = m.norm_squared();
        let h2 = measured.norm_squared();
        if h2 <= 1e-4 * m2 || m2 == 0.0 {
            self.flags.mag_degenerate = true;
            self.flags.mag_ignored = true;
            return;
        }
        let east_nav = self.q_nm * measured;
        let turn = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            -libm::atan2f(east_nav.y, east_nav.x),
        );
        self.q_nm = turn * self.q_nm;
        self.set_mag_reference(h2);
        self.flags.heading_unknown = false;
        self.flags.mag_ignored = false;
        self.flags.mag_degenerate = false;
    }

    /// `q ← q + ½ q ⊗ (0, ω dt)`, normalised (first order, as Fusion); rad/s and s.
    #[inline(always)]
    fn integrate(&mut self, rate_rad_s: &[f32; 3], dt_s: f32) {
        let h = scale(rate_rad_s, 0.5 * dt_s);
        let q = self.q_nm.quaternion();
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let nw = w - x * h[0] - y * h[1] - z * h[2];
        let nx = x + w * h[0] + y * h[2] - z * h[1];
        let ny = y + w * h[1] - x * h[2] + z * h[0];
        let nz = z + w * h[2] + x * h[1] - y * h[0];
        let n2 = nw * nw + nx * nx + ny * ny + nz * nz;
        // A step beyond ~1e19 rad (an absurd but finite rate or period) overflows `n2`, and
        // normalising would zero the quaternion: keep the attitude instead.
        if n2 < f32::INFINITY {
            let inv = 1.0 / libm::sqrtf(n2);
            self.q_nm = UnitQuaternion::new_unchecked(Quaternion::new(
                nw * inv,
                nx * inv,
                ny * inv,
                nz * inv,
            ));
        }
    }

    /// The attitude `q_nb`, body → ENU (true north if the declination is set).
    #[must_use]
    pub fn quaternion(&self) -> UnitQuaternion<f32> {
        match &self.q_true_mag {
            Some(d) => d * self.q_nm,
            None => self.q_nm,
        }
    }

    /// The attitude body → NED ([`crate::convention::q_nb_enu_to_ned`]).
    #[must_use]
    pub fn quaternion_ned(&self) -> UnitQuaternion<f32> {
        crate::convention::q_nb_enu_to_ned(&self.quaternion())
    }

    /// Replaces the attitude `q_nb` (e.g. from a known start); the bias estimate is kept
    /// and the heading counts as known.
    pub fn set_quaternion(&mut self, q_nb: UnitQuaternion<f32>) {
        self.q_nm = match &self.q_true_mag {
            Some(d) => d.inverse() * q_nb,
            None => q_nb,
        };
        self.flags.initialising = false;
        self.flags.heading_unknown = false;
    }

    /// Roll, pitch and yaw of `q_nb`, rad ([`crate::convention`]).
    #[must_use]
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.quaternion())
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
        let (_, up) = east_and_up(self.q_nm.quaternion());
        up * self.settings.gravity_mps2
    }

    /// The last accelerometer sample given, m/s², body frame.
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
        let mut a = self.quaternion() * self.accel_mps2;
        a.z -= self.settings.gravity_mps2;
        a
    }
}

#[inline(always)]
fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross(a: &[f32; 3], b: &[f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn scale(a: &[f32; 3], k: f32) -> [f32; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// The feedback `measured × predicted` of two unit vectors (|e| = sin of the angle between
/// them); beyond 90° (`cos_err < 0`) stretched to unit length so a large error is
/// corrected at full rate, as in Fusion.
#[inline(always)]
fn residual(measured: &[f32; 3], predicted: &[f32; 3], cos_err: f32) -> [f32; 3] {
    let e = cross(measured, predicted);
    if cos_err >= 0.0 {
        return e;
    }
    let n2 = dot(&e, &e);
    if n2 > 0.0 {
        scale(&e, 1.0 / libm::sqrtf(n2))
    } else {
        e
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
    fn a_lasting_magnetic_change_is_trusted_after_the_timeout() {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let g = Vector3::new(0.0, 0.0, G);
        let m = Vector3::new(0.0, 20.0, -40.0);
        for _ in 0..100 {
            ahrs.update(Vector3::zeros(), g, Some(m), 0.01);
        }
        // Moved next to a steel desk: 40 % stronger and turned 30°, for good.
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 30f32.to_radians());
        let new_field = turn * m * 1.4;
        let (mut rejected, mut recovered) = (0, false);
        // 60 s: the bias estimate took up some of the turn and gives it back slowly (the
        // loop's slow pole, k_i / k_p, is 25 s).
        for _ in 0..6000 {
            let f = ahrs.update(Vector3::zeros(), g, Some(new_field), 0.01);
            if f.mag_ignored {
                rejected += 1;
            }
            recovered |= f.mag_recovery;
        }
        assert!(recovered);
        assert!(
            (490..=510).contains(&rejected),
            "ignored for the 5 s timeout: {rejected}"
        );
        // It follows the new field: the board now reads 30° clockwise of it (yaw −30°).
        assert!(
            (ahrs.euler().yaw_rad.to_degrees() + 30.0).abs() < 0.5,
            "{}",
            ahrs.euler().yaw_rad.to_degrees()
        );
        let f = ahrs.update(Vector3::zeros(), g, Some(new_field), 0.01);
        assert!(
            !f.mag_ignored && !f.mag_disturbed && !f.mag_recovery,
            "{f:?}"
        );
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

    /// Settings with rejection off, so every finite sample is used: for checks of single
    /// steps against the update equations.
    fn accept_all(gain_per_s: f32, bias_gain_per_s2: f32) -> AhrsSettings {
        AhrsSettings {
            gain_per_s,
            bias_gain_per_s2,
            rejection_timeout_s: 0.0,
            ..AhrsSettings::default()
        }
    }

    /// A filter already at `q_nb`, heading known (and, with no magnetometer sample yet, any
    /// field strength accepted).
    fn started_at(settings: AhrsSettings, q_nb: &UnitQuaternion<f32>) -> Ahrs {
        let mut ahrs = Ahrs::new(settings);
        ahrs.set_quaternion(*q_nb);
        ahrs
    }

    /// The first-order step `q ⊗ (1, ½ ω dt)`, normalised, with nalgebra's Hamilton product
    /// (Mahony et al. 2008, Fusion).
    fn first_order_step(
        q: &UnitQuaternion<f32>,
        rate_rad_s: &Vector3<f32>,
        dt_s: f32,
    ) -> UnitQuaternion<f32> {
        let h = rate_rad_s * (0.5 * dt_s);
        UnitQuaternion::new_normalize(q.quaternion() * Quaternion::new(1.0, h.x, h.y, h.z))
    }

    fn assert_same_q(got: &UnitQuaternion<f32>, want: &UnitQuaternion<f32>, tol: f32) {
        let d = (got.quaternion().coords - want.quaternion().coords).amax();
        assert!(d < tol, "{got:?} against {want:?}: {d}");
    }

    #[test]
    fn gyro_integration_is_the_first_order_quaternion_step() {
        let q0 = Euler::from_degrees(20.0, -35.0, 120.0).to_quaternion();
        let g = Vector3::new(0.0, 0.0, G);
        let gyro = Vector3::new(0.3, -0.7, 1.1);
        let mut ahrs = started_at(accept_all(0.0, 0.0), &q0);
        ahrs.update(gyro, g, None, 0.02);
        assert_same_q(
            &ahrs.quaternion(),
            &first_order_step(&q0, &gyro, 0.02),
            1e-6,
        );
        // A known rotation: 1 rad/s about body z for 1 s turns the yaw by 1 rad (each
        // normalised first-order step falls short by (ω dt)² / 12 of its angle: 1e-5 here).
        let mut ahrs = started_at(accept_all(0.0, 0.0), &UnitQuaternion::identity());
        for _ in 0..100 {
            ahrs.update(Vector3::new(0.0, 0.0, 1.0), g, None, 0.01);
        }
        assert!(
            (ahrs.euler().yaw_rad - 1.0).abs() < 1e-4,
            "{:?}",
            ahrs.euler()
        );
    }

    #[test]
    fn one_step_follows_the_update_equations() {
        // ω = ω_gyro − b + k_p e and ḃ = −k_i e, e the sum of measured × predicted for
        // gravity (against up) and the field's horizontal part (against east), worked with
        // nalgebra's rotations instead of the filter's rotation-matrix rows.
        let (k_p, k_i, dt) = (2.0, 0.5, 0.05);
        let settings = AhrsSettings {
            gain_per_s: k_p,
            bias_gain_per_s2: k_i,
            ..AhrsSettings::default()
        };
        let q0 = Euler::from_degrees(20.0, -35.0, 120.0).to_quaternion();
        // The sensors see 5° more tilt and 4° less heading than the estimate: both within
        // the 10° rejection angles.
        let tilted = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 5f32.to_radians()) * q0;
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 4f32.to_radians()) * q0;
        let accel = tilted.inverse() * Vector3::new(0.0, 0.0, G);
        let mag = turned.inverse() * Vector3::new(0.0, 22.0, -42.0);
        let gyro = Vector3::new(0.3, -0.2, 0.1);
        let bias0 = Vector3::new(0.01, -0.02, 0.03);

        let up = q0.inverse() * Vector3::z();
        let east = q0.inverse() * Vector3::x();
        let e = accel.normalize().cross(&up) + mag.cross(&up).normalize().cross(&east);
        let bias = bias0 - e * (k_i * dt);
        let want = first_order_step(&q0, &(gyro - bias + e * k_p), dt);

        let mut ahrs = started_at(settings, &q0);
        ahrs.set_gyro_bias_rad_s(bias0);
        let f = ahrs.update(gyro, accel, Some(mag), dt);
        assert!(
            !f.accel_ignored && !f.mag_ignored && !f.accel_recovery && !f.mag_recovery,
            "{f:?}"
        );
        assert!(
            (ahrs.gyro_bias_rad_s() - bias).amax() < 1e-6,
            "{} against {bias}",
            ahrs.gyro_bias_rad_s()
        );
        assert_same_q(&ahrs.quaternion(), &want, 1e-6);
        assert_eq!(ahrs.accel_mps2(), accel);
    }

    #[test]
    fn an_error_beyond_ninety_degrees_is_corrected_at_full_rate() {
        let (k_p, dt) = (1.0, 0.01);
        let level = UnitQuaternion::identity();
        // Gravity measured 120° from up, about x: measured × predicted is sin 120° along x,
        // stretched to unit length.
        let a = Vector3::new(0.0, 120f32.to_radians().sin(), 120f32.to_radians().cos()) * G;
        let mut ahrs = started_at(accept_all(k_p, 0.0), &level);
        ahrs.update(Vector3::zeros(), a, None, dt);
        let want = first_order_step(&level, &Vector3::new(k_p, 0.0, 0.0), dt);
        assert_same_q(&ahrs.quaternion(), &want, 1e-7);
        // Exactly upside down the error has no direction: nothing to correct, and no NaN.
        let mut ahrs = started_at(accept_all(k_p, 0.0), &level);
        ahrs.update(Vector3::zeros(), Vector3::new(0.0, 0.0, -G), None, dt);
        assert_eq!(ahrs.quaternion(), level);
        assert_eq!(ahrs.gyro_bias_rad_s(), Vector3::zeros());
    }

    #[test]
    fn the_gyro_bias_is_clamped_to_its_limit() {
        let settings = AhrsSettings {
            gyro_bias_limit_rad_s: 0.01,
            bias_gain_per_s2: 100.0,
            ..AhrsSettings::default()
        };
        let mut ahrs = Ahrs::new(settings);
        ahrs.set_gyro_bias_rad_s(Vector3::new(-0.2, 0.005, 0.2));
        assert_eq!(ahrs.gyro_bias_rad_s(), Vector3::new(-0.01, 0.005, 0.01));
        // A large error drives the estimate past the limit on both signs: roll 5° and pitch
        // −5° give e = (+, −, 0), and k_i dt = 1 makes the step −e.
        let mut ahrs = started_at(settings, &UnitQuaternion::identity());
        let tilt = Euler::from_degrees(5.0, -5.0, 0.0).to_quaternion();
        let a = tilt.inverse() * Vector3::new(0.0, 0.0, G);
        let e = a.normalize().cross(&Vector3::z());
        assert!(e.x > 0.05 && e.y < -0.05 && e.z == 0.0, "{e}");
        ahrs.update(Vector3::zeros(), a, None, 0.01);
        assert_eq!(ahrs.gyro_bias_rad_s(), Vector3::new(-0.01, 0.01, 0.0));
    }

    #[test]
    fn the_rejection_counter_drains_nine_times_faster_than_it_fills() {
        // dt = 1/64 s against a 1 s timeout: every sum is exact in binary.
        let (dt, timeout) = (1.0 / 64.0, 1.0);
        let mut r = Rejection::default();
        for _ in 0..32 {
            assert!(!r.accept(false, dt, timeout));
        }
        assert_eq!(r.counter_s, 0.5);
        assert!(r.accept(true, dt, timeout));
        assert_eq!(r.counter_s, 0.5 - 9.0 / 64.0);
        // 41/64 s of rejection reach the timeout again: recovery, the sample is used.
        for _ in 0..40 {
            assert!(!r.accept(false, dt, timeout));
        }
        assert!(r.accept(false, dt, timeout));
        assert_eq!(r.counter_s, timeout);
        // Recovery lasts until the counter has drained (8 accepted samples of 9/64 s), and
        // meanwhile a disagreeing sample is still used.
        for _ in 0..7 {
            assert!(r.accept(true, dt, timeout) && r.recovering);
        }
        assert_eq!(r.counter_s, 1.0 / 64.0);
        assert!(r.accept(false, dt, timeout), "still recovering");
        assert!(r.accept(true, dt, timeout) && !r.recovering);
        assert_eq!(r.counter_s, 0.0);
        assert!(!r.accept(false, dt, timeout), "recovered: rejecting again");
    }

    #[test]
    fn rejection_angles_and_their_disabled_values() {
        assert!((rejection_cos(60.0, true) - 0.5).abs() < 1e-6);
        // Disabled, every cosine (even −1, the opposite direction) agrees.
        for (deg, enabled) in [
            (0.0, true),
            (-5.0, true),
            (180.0, true),
            (200.0, true),
            (60.0, false),
        ] {
            assert!(rejection_cos(deg, enabled) < -1.0, "{deg} {enabled}");
        }
    }

    #[test]
    fn rejection_is_off_without_a_timeout_or_a_gain() {
        let g = Vector3::new(0.0, 0.0, G);
        // 0.3 g sideways while level: apparent gravity 16.7° off.
        let pushed = Vector3::new(0.3 * G, 0.0, G);
        for settings in [
            AhrsSettings {
                rejection_timeout_s: 0.0,
                ..AhrsSettings::default()
            },
            AhrsSettings {
                gain_per_s: 0.0,
                ..AhrsSettings::default()
            },
            AhrsSettings {
                accel_rejection_deg: 0.0,
                ..AhrsSettings::default()
            },
        ] {
            let mut ahrs = Ahrs::new(settings);
            ahrs.update(Vector3::zeros(), g, None, 0.01);
            let f = ahrs.update(Vector3::zeros(), pushed, None, 0.01);
            assert!(!f.accel_ignored && !f.accel_recovery, "{settings:?}: {f:?}");
        }
    }

    #[test]
    fn field_strength_tolerance_bounds() {
        let g = Vector3::new(0.0, 0.0, G);
        let m = Vector3::new(0.0, 20.0, -40.0);
        // ±25 % of the strength that set the heading.
        for (factor, disturbed) in [(1.2, false), (1.3, true), (0.8, false), (0.7, true)] {
            let mut ahrs = Ahrs::new(AhrsSettings::default());
            ahrs.update(Vector3::zeros(), g, Some(m), 0.01);
            let f = ahrs.update(Vector3::zeros(), g, Some(m * factor), 0.01);
            assert_eq!(
                (f.mag_disturbed, f.mag_ignored),
                (disturbed, disturbed),
                "{factor}"
            );
        }
        // 0 turns the check off.
        let settings = AhrsSettings {
            mag_field_tolerance: 0.0,
            ..AhrsSettings::default()
        };
        for factor in [0.1, 3.0] {
            let mut ahrs = Ahrs::new(settings);
            ahrs.update(Vector3::zeros(), g, Some(m), 0.01);
            let f = ahrs.update(Vector3::zeros(), g, Some(m * factor), 0.01);
            assert!(!f.mag_disturbed && !f.mag_ignored, "{factor}: {f:?}");
        }
    }

    #[test]
    fn initialisation_waits_for_a_usable_accelerometer() {
        let settings = AhrsSettings {
            min_accel_mps2: 3.0,
            ..AhrsSettings::default()
        };
        let mut ahrs = Ahrs::new(settings);
        let f = ahrs.flags();
        assert!(f.initialising && f.heading_unknown && f.accel_ignored && f.mag_ignored);
        assert!(!f.accel_degenerate && !f.non_finite_input);
        // Free fall (just below the minimum), with a non-finite magnetometer.
        let nan_mag = Some(Vector3::new(f32::NAN, 0.0, 0.0));
        let f = ahrs.update(Vector3::zeros(), Vector3::new(0.0, 0.0, 2.9), nan_mag, 0.01);
        assert!(
            f.initialising && f.accel_ignored && f.accel_degenerate,
            "{f:?}"
        );
        assert!(
            f.non_finite_input && f.mag_ignored && f.heading_unknown,
            "{f:?}"
        );
        let inf_accel = Vector3::new(0.0, f32::INFINITY, 0.0);
        let f = ahrs.update(Vector3::zeros(), inf_accel, None, 0.01);
        assert!(f.initialising && f.accel_ignored, "{f:?}");
        assert!(!f.accel_degenerate && f.non_finite_input, "{f:?}");
        assert_eq!(ahrs.quaternion(), UnitQuaternion::identity());
        // The first usable sample, just above the minimum, sets roll and pitch as they are
        // (roll 30° reads gravity as (0, sin 30°, cos 30°)), even with no period yet.
        let (s, c) = libm::sincosf(30f32.to_radians());
        let a = Vector3::new(0.0, s, c) * 3.1;
        let f = ahrs.update(Vector3::zeros(), a, None, 0.0);
        assert!(
            !f.initialising && !f.accel_ignored && !f.accel_degenerate,
            "{f:?}"
        );
        assert!(f.heading_unknown && !f.non_finite_input, "{f:?}");
        assert_eq!(ahrs.accel_mps2(), a);
        let want = Euler::from_degrees(30.0, 0.0, 0.0).to_quaternion();
        assert!(ahrs.quaternion().angle_to(&want) < 1e-6);
    }

    #[test]
    fn an_accelerometer_too_long_to_square_is_unusable() {
        let mut ahrs = started_at(AhrsSettings::default(), &UnitQuaternion::identity());
        let a = Vector3::new(0.0, 0.0, 1e20);
        let f = ahrs.update(Vector3::zeros(), a, None, 0.01);
        assert!(
            f.accel_ignored && f.accel_degenerate && !f.non_finite_input,
            "{f:?}"
        );
        assert_eq!(ahrs.accel_mps2(), a);
    }

    #[test]
    fn gravity_and_linear_acceleration_in_both_frames() {
        // With a declination, so the magnetic state is turned back into true north.
        let settings = AhrsSettings {
            declination_deg: 13.0,
            ..accept_all(0.0, 0.0)
        };
        let q = Euler::from_degrees(10.0, -20.0, 30.0).to_quaternion();
        let linear_nav = Vector3::new(1.0, 2.0, -0.5);
        let a = q.inverse() * (linear_nav + Vector3::new(0.0, 0.0, G));
        let mut ahrs = started_at(settings, &q);
        ahrs.update(Vector3::zeros(), a, None, 0.01);
        assert!(
            ahrs.quaternion().angle_to(&q) < 1e-6,
            "set_quaternion round trip"
        );
        let e = ahrs.euler().to_degrees();
        assert!(
            (e[0] - 10.0).abs() < 1e-3 && (e[1] + 20.0).abs() < 1e-3,
            "{e:?}"
        );
        assert!((e[2] - 30.0).abs() < 1e-3, "{e:?}");
        // Yaw 30° counterclockwise from east is heading 60° clockwise from north.
        assert!((ahrs.heading_rad().to_degrees() - 60.0).abs() < 1e-3);
        let gravity_body = q.inverse() * Vector3::new(0.0, 0.0, G);
        assert!((ahrs.gravity_body_mps2() - gravity_body).amax() < 1e-5);
        assert!((ahrs.linear_accel_body_mps2() - q.inverse() * linear_nav).amax() < 1e-5);
        assert!((ahrs.linear_accel_nav_mps2() - linear_nav).amax() < 1e-5);
        // NED of an ENU vector (e, n, u) is (n, e, −u).
        for v in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let enu = q * v;
            let ned = Vector3::new(enu.y, enu.x, -enu.z);
            assert!((ahrs.quaternion_ned() * v - ned).amax() < 1e-6, "{v}");
        }
    }

    #[test]
    fn a_zero_period_changes_nothing() {
        let q = Euler::from_degrees(10.0, -20.0, 30.0).to_quaternion();
        // The sensors see 5° more heading: a real period would correct towards it.
        let seen = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 5f32.to_radians()) * q;
        let (a, m) = still_reading(&seen, &Vector3::new(0.0, 22.0, -42.0));
        let mut ahrs = started_at(AhrsSettings::default(), &q);
        let f = ahrs.update(Vector3::new(0.1, 0.2, 0.3), a, Some(m), 0.0);
        assert!(
            !f.mag_ignored && !f.accel_ignored && !f.non_finite_input,
            "{f:?}"
        );
        assert!(ahrs.quaternion().angle_to(&q) < 1e-6);
        assert_eq!(ahrs.gyro_bias_rad_s(), Vector3::zeros());
    }

    #[test]
    fn a_field_within_about_half_a_degree_of_vertical_has_no_heading() {
        let g = Vector3::new(0.0, 0.0, G);
        let off_vertical = |deg: f32| {
            let (s, c) = libm::sincosf(deg.to_radians());
            Vector3::new(0.0, s, -c) * 45.0
        };
        // The first sample: no heading from it.
        for (deg, degenerate) in [(0.3, true), (1.0, false)] {
            let mut ahrs = Ahrs::new(AhrsSettings::default());
            let f = ahrs.update(Vector3::zeros(), g, Some(off_vertical(deg)), 0.01);
            assert_eq!(
                (f.mag_degenerate, f.mag_ignored, f.heading_unknown),
                (degenerate, degenerate, degenerate),
                "{deg}°"
            );
        }
        // Later samples: degenerate, or (at 1°) too weak horizontally against the reference.
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        ahrs.update(
            Vector3::zeros(),
            g,
            Some(Vector3::new(0.0, 20.0, -40.0)),
            0.01,
        );
        for (deg, degenerate) in [(0.3, true), (1.0, false)] {
            let f = ahrs.update(Vector3::zeros(), g, Some(off_vertical(deg)), 0.01);
            assert!(f.mag_ignored, "{deg}°");
            assert_eq!(
                (f.mag_degenerate, f.mag_disturbed),
                (degenerate, !degenerate)
            );
        }
        let f = ahrs.update(
            Vector3::zeros(),
            g,
            Some(Vector3::new(1e20, 0.0, 0.0)),
            0.01,
        );
        assert!(
            f.mag_ignored && f.mag_degenerate && !f.non_finite_input,
            "{f:?}"
        );
    }

    #[test]
    fn reset_starts_again_with_the_same_settings() {
        let settings = AhrsSettings {
            declination_deg: 13.0,
            ..AhrsSettings::default()
        };
        let mut ahrs = Ahrs::new(settings);
        let (a, m) = still_reading(
            &Euler::from_degrees(10.0, 20.0, 30.0).to_quaternion(),
            &Vector3::new(0.0, 22.0, -42.0),
        );
        ahrs.update(Vector3::zeros(), a, Some(m), 0.01);
        ahrs.set_gyro_bias_rad_s(Vector3::new(0.01, 0.0, 0.0));
        ahrs.reset();
        assert_eq!(ahrs, Ahrs::new(settings));
        assert_eq!(ahrs.settings(), &settings);
    }

    #[test]
    fn an_absurd_but_finite_step_keeps_a_unit_attitude() {
        // |ω| dt beyond ~1e19 rad overflows the first-order step's norm; before the guard the
        // quaternion became zero and then NaN for good.
        let g = Vector3::new(0.0, 0.0, G);
        for (rate_rad_s, dt_s) in [(1e30, 0.01), (1.0, 1e30), (3e38, 3e38)] {
            let mut ahrs = started_at(AhrsSettings::default(), &UnitQuaternion::identity());
            ahrs.update(Vector3::new(rate_rad_s, 0.0, 0.0), g, None, dt_s);
            ahrs.update(Vector3::zeros(), g, None, 0.01);
            let q = ahrs.quaternion();
            assert!(
                q.angle_to(&UnitQuaternion::identity()) < 1e-6,
                "{rate_rad_s} {dt_s}: {q:?}"
            );
            assert!((q.quaternion().norm() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_rate_too_large_to_sum_still_rejects_a_disagreeing_magnetometer() {
        // The components' sum overflows, so the sample takes the careful path; it used to
        // take the magnetometer as a first sample there and turn the heading onto it.
        let g = Vector3::new(0.0, 0.0, G);
        let m = Vector3::new(0.0, 20.0, -40.0);
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        ahrs.update(Vector3::zeros(), g, Some(m), 0.01);
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 40f32.to_radians()) * m;
        let f = ahrs.update(Vector3::new(3e38, 3e38, 0.0), g, Some(turned), 0.01);
        assert!(f.mag_ignored && !f.heading_unknown, "{f:?}");
        assert!(ahrs.euler().yaw_rad.abs() < 1e-6, "{:?}", ahrs.euler());
    }

    #[test]
    fn the_first_recovered_magnetometer_sample_corrects_by_its_direction_alone() {
        // dt = 1/64 s against a 4/64 s timeout: the 4th disturbed sample is used again, with
        // its horizontal part normalised like any other (a 40 % stronger field corrects no
        // faster), and becomes the new strength reference.
        let (k_p, dt) = (0.5, 1.0 / 64.0);
        let settings = AhrsSettings {
            gain_per_s: k_p,
            bias_gain_per_s2: 0.0,
            rejection_timeout_s: 4.0 / 64.0,
            ..AhrsSettings::default()
        };
        let g = Vector3::new(0.0, 0.0, G);
        let m = Vector3::new(0.0, 20.0, -40.0);
        let mut ahrs = Ahrs::new(settings);
        ahrs.update(Vector3::zeros(), g, Some(m), dt);
        let level = UnitQuaternion::identity();
        assert_eq!(ahrs.quaternion(), level);
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 8f32.to_radians());
        let moved = turn * m * 1.4;
        for _ in 0..3 {
            let f = ahrs.update(Vector3::zeros(), g, Some(moved), dt);
            assert!(f.mag_disturbed && f.mag_ignored && !f.mag_recovery, "{f:?}");
        }
        assert_eq!(ahrs.quaternion(), level);
        let f = ahrs.update(Vector3::zeros(), g, Some(moved), dt);
        assert!(f.mag_disturbed && !f.mag_ignored && f.mag_recovery, "{f:?}");
        let e = moved.cross(&Vector3::z()).normalize().cross(&Vector3::x());
        assert_same_q(
            &ahrs.quaternion(),
            &first_order_step(&level, &(e * k_p), dt),
            1e-7,
        );
        let f = ahrs.update(Vector3::zeros(), g, Some(moved), dt);
        assert!(!f.mag_disturbed && !f.mag_ignored, "{f:?}");
    }
}
