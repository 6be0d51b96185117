//! The default estimator's settings, each with its default and why.

use super::EstimatorError;
use crate::noise::ImuNoise;
use crate::zupt::ZuptSettings;

/// Which motion the estimator allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Dims {
    /// Along ENU x only (the horizontal direction of body x at start): the y and z
    /// velocities are held at zero by a pseudo-measurement every step.
    One,
    /// In the horizontal plane: the z velocity is held at zero.
    Two,
    /// Free in 3-D.
    #[default]
    Three,
}

/// Settings of the default estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DeadReckoningSettings {
    /// Sensor noise the filter is tuned from (SI units).
    pub noise: ImuNoise,
    /// Motion allowed: 1-D, 2-D (planar) or 3-D.
    pub dims: Dims,
    /// Standard deviation of the zero-velocity pseudo-measurement on the axes [`Dims`]
    /// excludes, m/s. Default 0.01 m/s.
    pub constraint_sigma_mps: f32,
    /// The zero-velocity detector.
    pub zupt: ZuptSettings,
    /// Standard deviation of the zero-velocity pseudo-measurement, m/s. Default 0.01 m/s.
    pub zupt_sigma_mps: f32,
    /// Start navigating after this long even if the board was never still, s. Default 3 s.
    pub startup_timeout_s: f32,
    /// A step between two samples longer than this is a gap in the data (a recorder paused,
    /// a laptop asleep, two captures joined), not a sample period, s: nothing is integrated
    /// across it, and navigation starts again as at start-up, from the position and heading
    /// reached ([`DeadReckoning::gaps`](super::DeadReckoning::gaps)). Default 1 s: the slowest
    /// recordings the lab made step by 0.45 s (a 2.2 Hz capture), and a board moving by
    /// hand is not followed across a second without samples.
    pub max_gap_s: f32,
    /// A specific force that, rotated into ENU with gravity and the estimated bias removed,
    /// exceeds this means the board accelerates whatever the detector's window says, m/s².
    /// Default 0.1 m/s² (5× the accelerometer's noise per sample; a 0.6° tilt error).
    pub moving_accel_mps2: f32,
    /// Gate on the normalised innovation squared of the zero-velocity measurement (3 degrees
    /// of freedom). Default 16.27, the 99.9% chi-square quantile.
    pub zupt_gate: f32,
    /// While unaccelerated but refused by the gate, the velocity variance grows by this
    /// random walk, m/s/√s. Default 0.02 m/s/√s: a 0.3 m/s glide is still refused after 10 s,
    /// a true stop after 0.1 m/s of drift is accepted within a second.
    pub coast_velocity_walk_mps: f32,
    /// Gyroscope scale-factor and cross-axis error, fraction. Rotations turn it into tilt
    /// error, which the filter's `Q` follows. Default 0.02 (the ICM-20948's ±1.5% sensitivity
    /// tolerance and ±2% cross-axis sensitivity).
    pub gyro_scale_error: f32,
    /// While unaccelerated, use the ENU acceleration as a measurement of the bias (with the
    /// accelerometer's white noise as its error). Default on: a glide or a stop then refines
    /// the bias, which is what bounds the vertical drift between stops.
    pub bias_from_unaccelerated: bool,
    /// Fraction of the change of rate between two samples that becomes tilt error: the rate
    /// is known only at the samples, so the angle turned in between is uncertain by up to a
    /// quarter of `|Δω|·dt`. Default `1/(4√3)` ≈ 0.144 (uniform over that range). This is
    /// what makes the filter distrust its tilt when a 10 Hz recording rocks.
    pub unresolved_rotation: f32,
    /// RMS linear acceleration of a board moved by hand, m/s². While it moves, the ENU
    /// acceleration is also a weak measurement of the bias with this error (correlated over
    /// [`DeadReckoningSettings::moving_accel_memory_s`]): it bounds the gravity leak where
    /// the tilt is known to be poor, and does nothing where the tilt is good. Default
    /// 0.3 m/s² (the lab's pushes); 0 turns it off.
    pub moving_accel_sigma_mps2: f32,
    /// Correlation time of that linear acceleration, s (how long a push lasts; a board turning
    /// after its specific force has matched gravity this long is turning on the spot).
    /// Default 0.5.
    pub moving_accel_memory_s: f32,
    /// Also try zero-velocity updates while the board turns: when the detector refuses only
    /// because of the rotation (its rate is over [`ZuptSettings::gyro_rad_s`]) and the
    /// specific force, rotated into ENU, has matched gravity plus the estimated bias at every
    /// sample since the last zero-velocity update, the board is turning on the spot. A turn
    /// that begins during a move gets none (the gate alone would let a glide be stopped
    /// once the move has made the velocity uncertain), unless the specific force has matched
    /// gravity within [`DeadReckoningSettings::moving_accel_mps2`] itself for
    /// [`DeadReckoningSettings::moving_accel_memory_s`], and it has turned by less than 4°
    /// since the last sign of a push or the filter knew it had stopped then: a hand that
    /// stops the board but keeps rocking it (a board tilted while it glides matches gravity
    /// too). Without it a turn is integrated blind, and the tilt error that the gyro's
    /// scale and cross-axis errors and the body-fixed accelerometer bias make during the turn
    /// leak gravity into the velocity: metres after a 360° turn. Default on.
    pub zupt_while_turning: bool,
    /// Up to this many exact repeats of a sample in a row are dropped as a poller reading the
    /// sensor faster than it updates (the lab's pollers repeat a sample at most twice); a
    /// longer run is a signal that really is constant (a saturated axis, a noise-free
    /// simulation) and is processed. Default 3.
    pub max_duplicates: u32,
    /// Standard deviation of the levelling error folded into the initial bias, m/s².
    /// Default 0.005 m/s² (the noise of a 0.2 s window mean, with margin).
    pub level_sigma_mps2: f32,
    /// When the detector has said still this long while the orientation, steadily, says the
    /// board accelerates, the orientation is wrong (a gyro bias change, a knock): the
    /// tilt is levelled again on the window, `v = 0` applied without the gate, and the ENU
    /// bias restarted, s. A push is never this steady, and a glide matches gravity.
    /// Default 2 s.
    pub relevel_after_s: f32,
    /// Prior standard deviation of the accelerometer's bias in the body frame, m/s²: the bias
    /// is learned from how gravity turns between rests ([`BodyBias`](super::BodyBias)) and removed from the
    /// specific force, so that it does not reappear at a new attitude. Default 0.49 m/s²
    /// (the datasheet's ±50 mg board-level offset); 0 turns it off.
    pub body_bias_sigma_mps2: f32,
}

impl Default for DeadReckoningSettings {
    fn default() -> Self {
        Self {
            noise: ImuNoise::DATASHEET,
            dims: Dims::Three,
            constraint_sigma_mps: 0.01,
            zupt: ZuptSettings::default(),
            zupt_sigma_mps: 0.01,
            startup_timeout_s: 3.0,
            max_gap_s: 1.0,
            moving_accel_mps2: 0.1,
            zupt_gate: 16.27,
            coast_velocity_walk_mps: 0.02,
            bias_from_unaccelerated: true,
            moving_accel_sigma_mps2: 0.3,
            unresolved_rotation: 0.144_337_57,
            moving_accel_memory_s: 0.5,
            zupt_while_turning: true,
            gyro_scale_error: 0.02,
            max_duplicates: 3,
            level_sigma_mps2: 0.005,
            relevel_after_s: 2.0,
            body_bias_sigma_mps2: 0.49,
        }
    }
}

/// What a six-position calibration leaves of the accelerometer's body-frame bias, m/s²: its
/// own error (under 2 mm/s² on host-sim), the cross-axis coupling it does not model (±2% of
/// g, 0.07 m/s² typical) and the offset's drift of 0.8 mg/°C over a few degrees.
pub const CALIBRATED_BODY_BIAS_SIGMA_MPS2: f32 = 0.1;

impl DeadReckoningSettings {
    /// The default settings with noise parameters `noise` (e.g. from `reckon allan --json`).
    #[must_use]
    pub fn with_noise(noise: ImuNoise) -> Self {
        Self {
            noise,
            ..Self::default()
        }
    }

    /// These settings for an accelerometer corrected by a six-position calibration
    /// (`reckon calibrate accel`): the body-frame bias left is
    /// [`CALIBRATED_BODY_BIAS_SIGMA_MPS2`], not the datasheet's board-level offset.
    #[must_use]
    pub fn with_calibrated_accel(self) -> Self {
        Self {
            body_bias_sigma_mps2: CALIBRATED_BODY_BIAS_SIGMA_MPS2,
            ..self
        }
    }

    /// White acceleration noise density used in `Q`, m/s²/√Hz.
    #[must_use]
    pub fn accel_density(&self) -> f32 {
        max3(self.noise.accel.noise_density)
    }

    /// Bias random-walk density per ENU axis, m/s³/√Hz: tilt random walk leaks gravity into
    /// the horizontal axes.
    #[must_use]
    pub fn bias_random_walk(&self) -> [f32; 3] {
        let k_a = max3(self.noise.accel.random_walk);
        let tilt = crate::noise::G_MPS2 * max3(self.noise.gyro.noise_density);
        let h = libm::sqrtf(k_a * k_a + tilt * tilt);
        [h, h, k_a]
    }

    /// Checks the standard deviations the filters start from: `zupt_sigma_mps`,
    /// `body_bias_sigma_mps2`, `level_sigma_mps2` and the accelerometer's
    /// `noise.accel.bias_instability` must be finite, and so must their squares. Settings
    /// read from a file can hold anything; [`DeadReckoning::new`](super::DeadReckoning::new)
    /// panics on a bad `body_bias_sigma_mps2`, and with any other the estimator refuses every
    /// sample once it would start navigating.
    ///
    /// # Errors
    /// [`EstimatorError::Setting`] naming the first bad field.
    pub fn check(&self) -> Result<(), EstimatorError> {
        let sigmas = [
            ("zupt_sigma_mps", self.zupt_sigma_mps),
            ("body_bias_sigma_mps2", self.body_bias_sigma_mps2),
            ("level_sigma_mps2", self.level_sigma_mps2),
            (
                "noise.accel.bias_instability",
                max3(self.noise.accel.bias_instability),
            ),
        ];
        match sigmas.iter().find(|(_, s)| !(s * s).is_finite()) {
            Some(&(name, _)) => Err(EstimatorError::Setting(name)),
            None => Ok(()),
        }
    }

    /// Initial bias variance, (m/s²)².
    #[must_use]
    pub fn initial_bias_variance(&self) -> f32 {
        let b = max3(self.noise.accel.bias_instability);
        b * b + self.level_sigma_mps2 * self.level_sigma_mps2
    }
}

/// The largest of three per-axis figures: the filters use one density for all axes.
pub(super) fn max3(v: [f32; 3]) -> f32 {
    v[0].max(v[1]).max(v[2])
}
