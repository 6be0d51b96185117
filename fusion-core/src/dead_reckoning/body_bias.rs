//! The accelerometer's bias in the body frame, learned from how gravity turns between rests.
//!
//! At one attitude a still accelerometer cannot tell its bias from tilt: levelling folds the
//! horizontal bias into the tilt, and the board reads zero horizontal acceleration. Once the
//! board turns, that no longer holds: gravity turns with the rotation the gyroscope measured,
//! the bias stays put in the body. For two still readings `f_j`, `f_k` with the gyro
//! rotation `Φ` between them (vectors fixed in ENU, from body `j` to body `k`),
//!
//! ```text
//! f_k − Φ·f_j = (I − Φ)·b  + noise
//! ```
//!
//! a linear measurement of the bias `b` that sees the components perpendicular to the rotation
//! axis, in proportion to the angle. Its noise is the two readings' white noise and the
//! gravity the gyro's errors misplace: angle random walk, scale and cross-axis error along
//! the rotation's path, and the rotation the samples do not resolve; and the linear
//! acceleration a still reading may hold. A 3-state Kalman filter accumulates these, starting
//! from the datasheet's board-level offset as its prior.
//!
//! Readings are the means of [`BATCH_S`] of consecutive still samples (a batch), and each is
//! compared with the previous one: inside a rest `Φ ≈ I`, the pair is skipped (a turn must
//! be well beyond the gyro's error over it, [`MIN_TURN_TO_ERROR`]); across a move or a turn on
//! the spot it says what the turn revealed. The last batch before a move is dropped (the
//! detector sees the start of a move late). A reading the estimate cannot explain (its
//! normalised innovation squared beyond the 99.9% quantile) is refused and counted
//! ([`BodyBias::refused`]): gravity turned otherwise than the gyro says, so the gyro missed
//! rotation (a knock faster than its full scale) and the orientation is wrong, not the bias.
//!
//! ```
//! use fusion_core::dead_reckoning::{BodyBias, BodyBiasNoise};
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! let noise = BodyBiasNoise {
//!     accel_density: 2.3e-3,
//!     gyro_density: 2.6e-4,
//!     gyro_scale_error: 0.0,
//!     unresolved_rotation: 0.0,
//!     residual_accel_mps2: 0.005,
//! };
//! let b = Vector3::new(0.3, -0.2, 0.0); // m/s², body frame
//! let g = Vector3::new(0.0, 0.0, 9.80665);
//! let mut est = BodyBias::new(0.49).unwrap();
//! let mut q = UnitQuaternion::identity(); // ENU from body
//! let dt = 0.01;
//! for turn_deg in [0.0_f32, 40.0, -30.0] {
//!     // 1 s turning about the vertical, then 1 s still.
//!     let w = [0.0, 0.0, turn_deg.to_radians()];
//!     for _ in 0..100 {
//!         q *= UnitQuaternion::from_scaled_axis(Vector3::from(w) * dt);
//!         est.update(w, 0.0, (q.inverse() * g + b).into(), dt, false, &noise).unwrap();
//!     }
//!     for _ in 0..100 {
//!         est.update([0.0; 3], 0.0, (q.inverse() * g + b).into(), dt, true, &noise).unwrap();
//!     }
//! }
//! let e = est.bias_mps2();
//! assert!((e.x - b.x).abs() < 0.02 && (e.y - b.y).abs() < 0.02, "{e:?}");
//! ```

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::kalman::{KalmanError, KalmanFilter};

/// Longest stretch of still samples averaged into one reading, s.
pub const BATCH_S: f32 = 0.1;

/// A turn is measured only when its angle is at least this many times the standard deviation
/// (per axis) of the gyro's error over it. The error in `Φ` that builds `I − Φ` also makes the
/// residual `(Φ_true − Φ)·g`: the two are correlated (errors in the variables), which pulls
/// the estimate towards gravity by about `(σ/θ)²·g` per reading. A rest's noise-only turns
/// never pass; a real turn of a few degrees does by far.
const MIN_TURN_TO_ERROR: f32 = 10.0;

/// A reading whose normalised innovation squared exceeds this (the 99.9% chi-square quantile,
/// 3 degrees of freedom) is refused: gravity turned otherwise than the gyro says by more than
/// any bias in doubt explains, so the gyro missed rotation (it saturates in a knock). The
/// lab's recordings and the simulator's scenarios stay under 2.2.
const GATE_NIS: f32 = 16.27;

/// The body-frame accelerometer bias estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyBias {
    kf: KalmanFilter<f32, 3>,
    /// The latest committed reading, m/s² (body frame then).
    anchor: Option<Vector3<f32>>,
    /// The gyro's turn since the anchor.
    turn: Turn,
    /// Sum of the pending batch's readings, m/s², its span, s, and count.
    sum: Vector3<f32>,
    span_s: f32,
    count: u32,
    /// The latest closed batch, committed once the next one closes still too: the
    /// detector's window sees the start of a move late, so the last batch before a move may
    /// hold some of it, and is dropped.
    tentative: Option<Reading>,
    /// Readings refused by the gate.
    refused: u32,
}

/// A rotation the gyro measured, with what its errors make of gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Turn {
    /// Body now in body then.
    q: UnitQuaternion<f32>,
    /// Variance of the gravity direction error from angle random walk and unresolved
    /// rotation, (m/s²)² per axis.
    var: f32,
    /// Rotation path (the scale error grows with it, not the net angle), rad.
    path_rad: f32,
}

impl Turn {
    const NONE: Self = Self {
        q: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        var: 0.0,
        path_rad: 0.0,
    };

    /// What is left of `self` after `earlier`, which it began with.
    fn since(&self, earlier: &Self) -> Self {
        let mut q = earlier.q.inverse() * self.q;
        q.renormalize_fast();
        Self {
            q,
            var: (self.var - earlier.var).max(0.0),
            path_rad: (self.path_rad - earlier.path_rad).max(0.0),
        }
    }
}

/// A batch's mean reading and the turn from the anchor to its end.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reading {
    mean: Vector3<f32>,
    span_s: f32,
    turn: Turn,
}

/// Noise terms of the measurement, from the estimator's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyBiasNoise {
    /// White acceleration noise density, m/s²/√Hz.
    pub accel_density: f32,
    /// Gyro angle random walk, rad/s/√Hz.
    pub gyro_density: f32,
    /// Gyro scale and cross-axis error, fraction.
    pub gyro_scale_error: f32,
    /// Fraction of the rate change between samples that becomes angle error.
    pub unresolved_rotation: f32,
    /// Linear acceleration a still reading may still hold (a slow push the detector does not
    /// see), 1σ, m/s².
    pub residual_accel_mps2: f32,
}

impl BodyBias {
    /// An estimator with prior `b ~ N(0, sigma_mps2²·I)`.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a non-finite `sigma_mps2`.
    pub fn new(sigma_mps2: f32) -> Result<Self, KalmanError> {
        Ok(Self {
            kf: KalmanFilter::new(
                Vector3::zeros(),
                Matrix3::identity() * (sigma_mps2 * sigma_mps2),
            )?,
            anchor: None,
            turn: Turn::NONE,
            sum: Vector3::zeros(),
            span_s: 0.0,
            count: 0,
            tentative: None,
            refused: 0,
        })
    }

    /// The bias estimate, m/s², body frame.
    #[must_use]
    pub fn bias_mps2(&self) -> Vector3<f32> {
        *self.kf.state()
    }

    /// The bias estimate's covariance, (m/s²)².
    #[must_use]
    pub fn covariance(&self) -> &Matrix3<f32> {
        self.kf.covariance()
    }

    /// Readings refused so far: gravity turned otherwise than the gyro said, beyond what the
    /// bias's doubt explains (normalised innovation squared over 16.27, the 99.9% quantile).
    #[must_use]
    pub fn refused(&self) -> u32 {
        self.refused
    }

    /// Forgets the readings so far (the rotation since is not to be trusted: the gyro bias
    /// was found wrong); the bias estimate is kept.
    pub fn forget_anchor(&mut self) {
        self.anchor = None;
        self.turn = Turn::NONE;
        self.drop_pending();
    }

    /// Drops the pending batch and the tentative reading (a move began).
    fn drop_pending(&mut self) {
        self.clear_batch();
        self.tentative = None;
    }

    fn clear_batch(&mut self) {
        self.sum = Vector3::zeros();
        self.span_s = 0.0;
        self.count = 0;
    }

    /// Advances by one step: the bias-corrected rate over the interval `w_mid` (rad/s), the
    /// rate change between the samples `dw_rad_s`, the raw specific force `accel_mps2`, and
    /// whether the board is still (specific force = gravity + bias). Returns the bias change,
    /// m/s² (zero unless a reading was committed and moved the estimate).
    ///
    /// # Errors
    /// [`KalmanError`] if the update would not be finite (the estimate is unchanged then).
    pub fn update(
        &mut self,
        w_mid: [f32; 3],
        dw_rad_s: f32,
        accel_mps2: [f32; 3],
        dt_s: f32,
        still: bool,
        noise: &BodyBiasNoise,
    ) -> Result<Vector3<f32>, KalmanError> {
        let angle = Vector3::from(w_mid) * dt_s;
        let g = crate::noise::G_MPS2;
        let alias = g * noise.unresolved_rotation * dw_rad_s * dt_s;
        // First order in the step's angle (its error, θ³/48, is 1e-6 rad for 0.04 rad, a
        // 10 Hz sample rocking at 0.4 rad/s), then back to unit length.
        let half = angle * 0.5;
        let step = nalgebra::Quaternion::new(1.0, half.x, half.y, half.z);
        self.turn.q = UnitQuaternion::new_normalize(*self.turn.q.quaternion() * step);
        self.turn.var += g * g * noise.gyro_density * noise.gyro_density * dt_s + alias * alias;
        self.turn.path_rad += angle.norm();
        if !still {
            self.drop_pending();
            return Ok(Vector3::zeros());
        }
        self.sum += Vector3::from(accel_mps2);
        self.span_s += dt_s;
        self.count += 1;
        if self.span_s < BATCH_S {
            return Ok(Vector3::zeros());
        }
        let (mean, span_s) = (self.sum / self.count as f32, self.span_s);
        self.clear_batch();
        let change = match self.tentative.take() {
            Some(reading) => self.commit(&reading, noise)?,
            None => Vector3::zeros(),
        };
        // Its turn counts from the anchor, which the commit may just have moved.
        self.tentative = Some(Reading {
            mean,
            span_s,
            turn: self.turn,
        });
        Ok(change)
    }

    /// Compares `reading` with the anchor (a measurement of the bias) and makes it the
    /// anchor; the turn and the tentative reading then count from it.
    fn commit(
        &mut self,
        reading: &Reading,
        noise: &BodyBiasNoise,
    ) -> Result<Vector3<f32>, KalmanError> {
        let mut change = Vector3::zeros();
        let g = crate::noise::G_MPS2;
        let scale = g * noise.gyro_scale_error * reading.turn.path_rad;
        let turn_var = reading.turn.var + scale * scale;
        // Only a turn well beyond the gyro's own error over it (a rest's noise-only turns
        // pulled a simulated still board's estimate 0.045 m/s² towards gravity in 10 minutes).
        let angle_g = reading.turn.q.angle() * g;
        let turned = angle_g * angle_g > MIN_TURN_TO_ERROR * MIN_TURN_TO_ERROR * turn_var;
        if let (Some(anchor), true) = (self.anchor, turned) {
            let phi = reading.turn.q.inverse().to_rotation_matrix().into_inner();
            let h = Matrix3::identity() - phi;
            let z = reading.mean - phi * anchor;
            // Both readings' white noise (the anchor's span taken as this one's), what
            // linear acceleration they may hold, and the gyro's errors over the turn.
            let white = 2.0 * noise.accel_density * noise.accel_density / reading.span_s.max(1e-3);
            let linear = 2.0 * noise.residual_accel_mps2 * noise.residual_accel_mps2;
            let r = white + linear + turn_var;
            let (kf, nis) = update_rows(&self.kf, &h, &z, r)?;
            if nis > GATE_NIS {
                self.refused += 1;
            } else {
                change = kf.state() - self.kf.state();
                self.kf = kf;
            }
        }
        self.anchor = Some(reading.mean);
        self.turn = self.turn.since(&reading.turn);
        Ok(change)
    }
}

/// `kf` after the measurement `z = H·b + v`, `v ~ N(0, r·I)`, taken one row at a time (with
/// `R = r·I` that is the joint update exactly): per row `k = P·hᵀ/s`, `P ← P − s·k·kᵀ`; and
/// the measurement's normalised innovation squared, the sum of the rows' `y²/s` (the joint
/// `yᵀ·S⁻¹·y` decomposes so).
/// Written out on the entries because nalgebra's temporaries cost the microcontroller build
/// (opt-level "s") half a KiB of stack (`bench/footprint.sh`); `rows_match_the_joint_update`
/// checks it against [`KalmanFilter::update`].
fn update_rows(
    kf: &KalmanFilter<f32, 3>,
    h: &Matrix3<f32>,
    z: &Vector3<f32>,
    r: f32,
) -> Result<(KalmanFilter<f32, 3>, f32), KalmanError> {
    let mut nis = 0.0;
    let mut x = *kf.state();
    let mut p = *kf.covariance();
    for row in 0..3 {
        let mut ph = [0.0f32; 3];
        for (i, v) in ph.iter_mut().enumerate() {
            *v = (0..3).map(|j| p[(i, j)] * h[(row, j)]).sum();
        }
        let s: f32 = (0..3).map(|j| h[(row, j)] * ph[j]).sum::<f32>() + r;
        if !s.is_finite() {
            return Err(KalmanError::NonFinite);
        }
        if s <= 0.0 {
            return Err(KalmanError::NotPositiveDefinite);
        }
        let y = z[row] - (0..3).map(|j| h[(row, j)] * x[j]).sum::<f32>();
        nis += y * y / s;
        for i in 0..3 {
            x[i] += ph[i] / s * y;
            for j in 0..3 {
                p[(i, j)] -= ph[i] * ph[j] / s;
            }
        }
    }
    Ok((KalmanFilter::new(x, p)?, nis))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The datasheet's white noise; the synthetic gyro below is exact, so a small scale error.
    const NOISE: BodyBiasNoise = BodyBiasNoise {
        accel_density: 2.3e-3,
        gyro_density: 2.6e-4,
        gyro_scale_error: 0.002,
        unresolved_rotation: 0.144,
        residual_accel_mps2: 0.005,
    };

    /// Rests at `attitudes` (ENU-from-body rotations) joined by turns at a constant rate,
    /// with a body bias `b`; returns the estimate.
    fn run(b: Vector3<f32>, attitudes: &[UnitQuaternion<f32>]) -> BodyBias {
        let dt = 0.005;
        let mut est = BodyBias::new(0.5).unwrap();
        let reading = |q: UnitQuaternion<f32>| q.inverse() * Vector3::new(0.0, 0.0, 9.80665) + b;
        let mut q = attitudes[0];
        for next in attitudes {
            // The turn: body rate = the rotation from q to next, spread over 1 s.
            let delta = (q.inverse() * next).scaled_axis();
            for _ in 0..200 {
                let w = delta / 1.0;
                q *= UnitQuaternion::from_scaled_axis(w * dt);
                est.update(w.into(), 0.0, reading(q).into(), dt, false, &NOISE)
                    .unwrap();
            }
            for _ in 0..200 {
                est.update([0.0; 3], 0.0, reading(q).into(), dt, true, &NOISE)
                    .unwrap();
            }
        }
        est
    }

    #[test]
    fn rows_match_the_joint_update() {
        let p0 = Matrix3::new(0.2, 0.01, -0.02, 0.01, 0.15, 0.03, -0.02, 0.03, 0.1);
        let kf = KalmanFilter::new(Vector3::new(0.1, -0.2, 0.05), p0).unwrap();
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
        let h = Matrix3::identity() - q.to_rotation_matrix().into_inner();
        let z = Vector3::new(0.05, -0.03, 0.02);
        let r = 0.004;
        let (rows, nis) = update_rows(&kf, &h, &z, r).unwrap();
        let mut joint = kf;
        let innovation = joint.update(&z, &h, &(Matrix3::identity() * r)).unwrap();
        assert!(
            (nis - innovation.nis).abs() < 1e-4 * innovation.nis,
            "{nis} {innovation:?}"
        );
        assert!(
            (rows.state() - joint.state()).norm() < 1e-6,
            "{rows:?} {joint:?}"
        );
        assert!(
            (rows.covariance() - joint.covariance()).norm() < 1e-6,
            "{rows:?} {joint:?}"
        );
    }

    #[test]
    fn one_attitude_leaves_the_bias_at_its_prior() {
        let b = Vector3::new(0.3, -0.2, 0.1);
        let est = run(b, &[UnitQuaternion::identity(); 3]);
        assert!(est.bias_mps2().norm() < 1e-4, "{:?}", est.bias_mps2());
    }

    #[test]
    fn a_turn_about_the_vertical_finds_the_horizontal_bias() {
        let b = Vector3::new(0.3, -0.2, 0.1);
        let yaw = |deg: f32| UnitQuaternion::from_euler_angles(0.0, 0.0, deg.to_radians());
        let est = run(b, &[yaw(0.0), yaw(30.0), yaw(-20.0), yaw(10.0)]);
        let e = est.bias_mps2();
        // Horizontal components within 2% of the bias; the vertical stays at the prior.
        assert!(
            (e.x - b.x).abs() < 0.01 && (e.y - b.y).abs() < 0.01,
            "{e:?}"
        );
        assert!(e.z.abs() < 1e-3, "{e:?}");
    }

    #[test]
    fn tilts_about_two_axes_find_all_three() {
        let b = Vector3::new(0.15, -0.1, 0.2);
        let rx = |deg: f32| UnitQuaternion::from_euler_angles(deg.to_radians(), 0.0, 0.0);
        let ry = |deg: f32| UnitQuaternion::from_euler_angles(0.0, deg.to_radians(), 0.0);
        let est = run(
            b,
            &[
                rx(0.0),
                rx(45.0),
                rx(90.0),
                rx(0.0),
                ry(45.0),
                ry(90.0),
                ry(0.0),
            ],
        );
        let e = est.bias_mps2();
        assert!((e - b).norm() < 0.01, "{e:?}");
    }

    #[test]
    fn a_long_rest_with_a_noisy_gyro_learns_nothing() {
        // Ten minutes still, the gyro showing only its white noise (the datasheet's density,
        // from a xorshift generator): the noise's tiny turns are no measurement. Taken as
        // one, their `I − Φ` is their own error, and the estimate crept towards gravity.
        let b = Vector3::new(0.1, -0.1, 0.2);
        let f = Vector3::new(0.0, 0.0, 9.80665) + b;
        let dt = 0.005_f32;
        let sigma = NOISE.gyro_density / dt.sqrt();
        let mut state = 0x2545_f491_u32;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32 - 0.5
        };
        let mut est = BodyBias::new(0.5).unwrap();
        for _ in 0..(600.0 / dt) as usize {
            // Uniform on ±σ√3 has standard deviation σ.
            let w = [0; 3].map(|_| uniform() * 2.0 * 3f32.sqrt() * sigma);
            est.update(w, 0.0, f.into(), dt, true, &NOISE).unwrap();
        }
        assert!(est.bias_mps2().norm() < 1e-3, "{:?}", est.bias_mps2());
    }

    #[test]
    fn forgetting_the_anchor_skips_the_turn() {
        let b = Vector3::new(0.3, -0.2, 0.0);
        let g = Vector3::new(0.0, 0.0, 9.80665);
        let turn_then_rest = |forget: bool| {
            let mut est = BodyBias::new(0.5).unwrap();
            for _ in 0..40 {
                est.update([0.0; 3], 0.0, (g + b).into(), 0.005, true, &NOISE)
                    .unwrap();
            }
            // 30° about z in 1 s.
            let w = [0.0, 0.0, 30f32.to_radians()];
            let mut q = UnitQuaternion::identity();
            for _ in 0..200 {
                q *= UnitQuaternion::from_scaled_axis(Vector3::from(w) * 0.005);
                est.update(w, 0.0, (q.inverse() * g + b).into(), 0.005, false, &NOISE)
                    .unwrap();
            }
            if forget {
                est.forget_anchor();
            }
            for _ in 0..40 {
                est.update(
                    [0.0; 3],
                    0.0,
                    (q.inverse() * g + b).into(),
                    0.005,
                    true,
                    &NOISE,
                )
                .unwrap();
            }
            est.bias_mps2()
        };
        assert!(turn_then_rest(false).norm() > 0.1);
        assert_eq!(turn_then_rest(true), Vector3::zeros());
    }
}
