//! A fixed-size linear Kalman filter over const-generic dimensions.
//!
//! The filter holds the state `x` (`N` values) and its covariance `P` (`N × N`); models give
//! the matrices: a transition `F` and its process noise `Q` (optionally with an input matrix
//! `B` and input `u`), and an observation `H` with its noise `R`. The update uses the Joseph
//! form `P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ` and then re-symmetrises `P`, so the covariance
//! stays symmetric positive semi-definite in finite precision.
//!
//! Nothing here allocates. The scalar is generic (`f32` on the device, `f64` where a reference
//! comparison wants it): the same code is checked against filterpy in `f64` to 1e-6 relative
//! over 10 000 steps (`fusion-core/tests/kalman_filterpy.rs`).
//!
//! Failures are errors, never NaN: a non-finite input is rejected before it touches the
//! state, and an innovation covariance `S = H P Hᵀ + R` that is not positive definite (its
//! Cholesky factorisation fails) is [`KalmanError::NotPositiveDefinite`]. On any error the
//! filter is left exactly as it was.
//!
//! ```
//! use fusion_core::kalman::KalmanFilter;
//! use nalgebra::{Matrix1, Matrix1x2, Matrix2, Vector1, Vector2};
//!
//! // Constant velocity, position measured.
//! let dt = 0.1_f64;
//! let f = Matrix2::new(1.0, dt, 0.0, 1.0);
//! let q = Matrix2::identity() * 1e-4;
//! let h = Matrix1x2::new(1.0, 0.0);
//! let r = Matrix1::new(0.01);
//! let mut kf = KalmanFilter::new(Vector2::zeros(), Matrix2::identity()).unwrap();
//! for k in 1..=50 {
//!     kf.predict(&f, &q).unwrap();
//!     let z = Vector1::new(0.5 * f64::from(k) * dt); // moving at 0.5 m/s
//!     let innovation = kf.update(&z, &h, &r).unwrap();
//!     assert!(innovation.nis.is_finite());
//! }
//! assert!((kf.state()[1] - 0.5).abs() < 0.05);
//! ```

use nalgebra::{Cholesky, Const, RealField, SMatrix, SVector};

/// Why a filter step was refused. The filter is unchanged when one is returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum KalmanError {
    /// An input (state, covariance, matrix, measurement, input vector or time step) was NaN or
    /// infinite, or the result would have been.
    NonFinite,
    /// A covariance that must be positive definite (the innovation covariance `S`, or the
    /// predicted covariance in smoothing) has no Cholesky factorisation.
    NotPositiveDefinite,
}

impl core::fmt::Display for KalmanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite => f.write_str("non-finite value in a Kalman filter step"),
            Self::NotPositiveDefinite => {
                f.write_str("covariance is not positive definite (Cholesky factorisation failed)")
            }
        }
    }
}

impl core::error::Error for KalmanError {}

/// What one measurement update saw: the innovation, its covariance and the normalised
/// innovation squared (NIS), and whether the update was applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<T: RealField + Copy, const M: usize> {
    /// Innovation (residual) `y = z − H x⁻`, measurement units.
    pub residual: SVector<T, M>,
    /// Innovation covariance `S = H P⁻ Hᵀ + R`.
    pub covariance: SMatrix<T, M, M>,
    /// Normalised innovation squared `yᵀ S⁻¹ y`: chi-square distributed with `M` degrees of
    /// freedom when the filter is consistent.
    pub nis: T,
    /// False when a chi-square gate rejected the measurement (the state was not changed).
    pub accepted: bool,
}

/// Upper 99% quantiles of the chi-square distribution for 1 to 6 degrees of freedom: NIS
/// gates that reject one consistent measurement in a hundred.
pub const CHI_SQUARE_99: [f64; 6] = [6.635, 9.210, 11.345, 13.277, 15.086, 16.812];

/// A process model: the state transition `F` and process-noise covariance `Q` of one step.
pub trait TransitionModel<T: RealField + Copy, const N: usize> {
    /// State transition matrix `F`.
    fn f(&self) -> SMatrix<T, N, N>;
    /// Process-noise covariance `Q` added by the step.
    fn q(&self) -> SMatrix<T, N, N>;
}

/// A linear observation model: `z = H x + v`, `v ~ N(0, R)`.
pub trait ObservationModel<T: RealField + Copy, const N: usize, const M: usize> {
    /// Observation matrix `H`.
    fn h(&self) -> SMatrix<T, M, N>;
    /// Measurement-noise covariance `R`.
    fn r(&self) -> SMatrix<T, M, M>;
}

/// A linear Kalman filter with `N` states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFilter<T: RealField + Copy, const N: usize> {
    x: SVector<T, N>,
    p: SMatrix<T, N, N>,
}

/// True when every entry is finite. The sum is finite exactly then, unless finite entries
/// are large enough to overflow it, which only the slow path has to sort out.
#[inline]
fn all_finite<T: RealField + Copy, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> bool {
    let mut sum = T::zero();
    for v in m.iter() {
        sum += *v;
    }
    sum.is_finite() || all_finite_slow(m)
}

#[cold]
fn all_finite_slow<T: RealField + Copy, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
) -> bool {
    m.iter().all(|v| T::is_finite(v))
}

/// `(A + Aᵀ) / 2`.
pub(crate) fn symmetrize<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
) -> SMatrix<T, N, N> {
    let half: T = nalgebra::convert(0.5);
    (a + a.transpose()) * half
}

impl<T: RealField + Copy, const N: usize> KalmanFilter<T, N> {
    /// A filter starting at state `x0` with covariance `p0` (symmetrised).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if any value is NaN or infinite.
    pub fn new(x0: SVector<T, N>, p0: SMatrix<T, N, N>) -> Result<Self, KalmanError> {
        if !all_finite(&x0) || !all_finite(&p0) {
            return Err(KalmanError::NonFinite);
        }
        Ok(Self {
            x: x0,
            p: symmetrize(&p0),
        })
    }

    /// The state estimate `x`.
    #[must_use]
    pub fn state(&self) -> &SVector<T, N> {
        &self.x
    }

    /// The state covariance `P` (symmetric).
    #[must_use]
    pub fn covariance(&self) -> &SMatrix<T, N, N> {
        &self.p
    }

    /// Replaces the state, keeping the covariance (e.g. the lab's velocity damping, which acts
    /// on the state alone).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if any value is NaN or infinite.
    pub fn set_state(&mut self, x: SVector<T, N>) -> Result<(), KalmanError> {
        if !all_finite(&x) {
            return Err(KalmanError::NonFinite);
        }
        self.x = x;
        Ok(())
    }

    /// Replaces the state and covariance (covariance symmetrised).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if any value is NaN or infinite.
    pub fn reset(&mut self, x: SVector<T, N>, p: SMatrix<T, N, N>) -> Result<(), KalmanError> {
        *self = Self::new(x, p)?;
        Ok(())
    }

    /// Predict: `x ← F x`, `P ← F P Fᵀ + Q`.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if `F`, `Q` or the result is not finite.
    pub fn predict(
        &mut self,
        f: &SMatrix<T, N, N>,
        q: &SMatrix<T, N, N>,
    ) -> Result<(), KalmanError> {
        let x = f * self.x;
        self.commit_prediction(f, q, x)
    }

    /// Predict with a known input: `x ← F x + B u`, `P ← F P Fᵀ + Q`.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if an input or the result is not finite.
    pub fn predict_with_input<const U: usize>(
        &mut self,
        f: &SMatrix<T, N, N>,
        b: &SMatrix<T, N, U>,
        u: &SVector<T, U>,
        q: &SMatrix<T, N, N>,
    ) -> Result<(), KalmanError> {
        if !all_finite(u) || !all_finite(b) {
            return Err(KalmanError::NonFinite);
        }
        let x = f * self.x + b * u;
        self.commit_prediction(f, q, x)
    }

    /// Predict with a [`TransitionModel`].
    ///
    /// # Errors
    /// As [`KalmanFilter::predict`].
    pub fn predict_model(&mut self, model: &impl TransitionModel<T, N>) -> Result<(), KalmanError> {
        self.predict(&model.f(), &model.q())
    }

    fn commit_prediction(
        &mut self,
        f: &SMatrix<T, N, N>,
        q: &SMatrix<T, N, N>,
        x: SVector<T, N>,
    ) -> Result<(), KalmanError> {
        let p = symmetrize(&(f * self.p * f.transpose() + q));
        if !all_finite(&x) || !all_finite(&p) {
            return Err(KalmanError::NonFinite);
        }
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// The innovation of measurement `z` against the current state, without updating.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a non-finite input, [`KalmanError::NotPositiveDefinite`]
    /// if `S` has no Cholesky factorisation.
    pub fn innovation<const M: usize>(
        &self,
        z: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
    ) -> Result<Innovation<T, M>, KalmanError> {
        self.innovation_and_factor(z, h, r).map(|(i, _)| i)
    }

    fn innovation_and_factor<const M: usize>(
        &self,
        z: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
    ) -> Result<(Innovation<T, M>, Cholesky<T, Const<M>>), KalmanError> {
        if !all_finite(z) || !all_finite(h) || !all_finite(r) {
            return Err(KalmanError::NonFinite);
        }
        let residual = z - h * self.x;
        let s = symmetrize(&(h * self.p * h.transpose() + r));
        let chol = Cholesky::new(s).ok_or(KalmanError::NotPositiveDefinite)?;
        let nis = residual.dot(&chol.solve(&residual));
        if !nis.is_finite() {
            return Err(KalmanError::NonFinite);
        }
        let innovation = Innovation {
            residual,
            covariance: s,
            nis,
            accepted: true,
        };
        Ok((innovation, chol))
    }

    /// Update with measurement `z = H x + v`, `v ~ N(0, R)`, in Joseph form.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a non-finite input or result,
    /// [`KalmanError::NotPositiveDefinite`] if `S = H P Hᵀ + R` has no Cholesky factorisation.
    pub fn update<const M: usize>(
        &mut self,
        z: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
    ) -> Result<Innovation<T, M>, KalmanError> {
        self.update_gated(z, h, r, None)
    }

    /// Update with an [`ObservationModel`].
    ///
    /// # Errors
    /// As [`KalmanFilter::update`].
    pub fn update_model<const M: usize>(
        &mut self,
        model: &impl ObservationModel<T, N, M>,
        z: &SVector<T, M>,
    ) -> Result<Innovation<T, M>, KalmanError> {
        self.update(z, &model.h(), &model.r())
    }

    /// As [`KalmanFilter::update`], but a measurement whose NIS exceeds `gate` (e.g.
    /// [`CHI_SQUARE_99`]`[M - 1]`) is rejected: the state is left unchanged and the returned
    /// innovation has `accepted == false`. `None` accepts everything.
    ///
    /// # Errors
    /// As [`KalmanFilter::update`].
    pub fn update_gated<const M: usize>(
        &mut self,
        z: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
        gate: Option<T>,
    ) -> Result<Innovation<T, M>, KalmanError> {
        if M == 1 {
            // One measurement: S is a number, and the same Joseph form needs no factorisation.
            let i =
                self.update_scalar(z[0], &h.fixed_rows::<1>(0).into_owned(), r[(0, 0)], gate)?;
            return Ok(Innovation {
                residual: SVector::repeat(i.residual[0]),
                covariance: SMatrix::repeat(i.covariance[(0, 0)]),
                nis: i.nis,
                accepted: i.accepted,
            });
        }
        let (mut innovation, chol) = self.innovation_and_factor(z, h, r)?;
        if gate.is_some_and(|g| innovation.nis > g) {
            innovation.accepted = false;
            return Ok(innovation);
        }
        // K = P Hᵀ S⁻¹, computed as (S⁻¹ H P)ᵀ since S and P are symmetric.
        let hp = h * self.p;
        let k: SMatrix<T, N, M> = chol.solve(&hp).transpose();
        let x = self.x + k * innovation.residual;
        // Joseph form (I − KH) P (I − KH)ᵀ + K R Kᵀ, each product by I − KH taken as a rank-M
        // correction: A = (I − KH) P = P − K (H P), then A (I − KH)ᵀ = A − (A Hᵀ) Kᵀ.
        let a = self.p - k * hp;
        let p = symmetrize(&(a - (a * h.transpose()) * k.transpose() + k * r * k.transpose()));
        if !all_finite(&x) || !all_finite(&p) {
            return Err(KalmanError::NonFinite);
        }
        self.x = x;
        self.p = p;
        Ok(innovation)
    }

    /// Update with one scalar measurement `z = h x + v`, `v ~ N(0, r)`, in Joseph form, with an
    /// optional NIS gate (as [`KalmanFilter::update_gated`], which calls this for `M = 1`).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a non-finite input or result,
    /// [`KalmanError::NotPositiveDefinite`] if `S = h P hᵀ + r` is not positive.
    pub fn update_scalar(
        &mut self,
        z: T,
        h: &SMatrix<T, 1, N>,
        r: T,
        gate: Option<T>,
    ) -> Result<Innovation<T, 1>, KalmanError> {
        // Each checked alone: `z + r` could overflow for finite values.
        if !z.is_finite() || !r.is_finite() || !all_finite(h) {
            return Err(KalmanError::NonFinite);
        }
        let hp = h * self.p;
        let s = hp.dot(h) + r;
        if !s.is_finite() {
            return Err(KalmanError::NonFinite);
        }
        if s <= T::zero() {
            return Err(KalmanError::NotPositiveDefinite);
        }
        let y = z - h.dot(&self.x.transpose());
        let nis = y * y / s;
        let mut innovation = Innovation {
            residual: SVector::<T, 1>::new(y),
            covariance: SMatrix::<T, 1, 1>::new(s),
            nis,
            accepted: true,
        };
        if !nis.is_finite() {
            return Err(KalmanError::NonFinite);
        }
        if gate.is_some_and(|g| nis > g) {
            innovation.accepted = false;
            return Ok(innovation);
        }
        let k: SVector<T, N> = hp.transpose() / s;
        let x = self.x + k * y;
        // Joseph form as in `update_gated`: A = (I − k h) P, then A (I − k h)ᵀ + k r kᵀ.
        let a = self.p - k * hp;
        let ah = a * h.transpose();
        let p = symmetrize(&(a - ah * k.transpose() + k * k.transpose() * r));
        if !all_finite(&x) || !all_finite(&p) {
            return Err(KalmanError::NonFinite);
        }
        self.x = x;
        self.p = p;
        Ok(innovation)
    }

    /// Adds `q` to the covariance (extra process noise without a transition, e.g. a velocity
    /// uncertainty that grows while a measurement is refused).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] if `q` or the result is not finite.
    pub fn add_process_noise(&mut self, q: &SMatrix<T, N, N>) -> Result<(), KalmanError> {
        let p = symmetrize(&(self.p + q));
        if !all_finite(&p) {
            return Err(KalmanError::NonFinite);
        }
        self.p = p;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Matrix1x2, Matrix2, Matrix3, Vector1, Vector2, Vector3};

    fn cv(dt: f64) -> (Matrix2<f64>, Matrix2<f64>) {
        (Matrix2::new(1.0, dt, 0.0, 1.0), Matrix2::identity() * 1e-3)
    }

    #[test]
    fn scalar_update_matches_closed_form() {
        // One state, prior N(1, 4), measurement 3 with variance 1: posterior mean
        // 1 + 4/5·2 = 2.6, variance 4·1/5 = 0.8.
        let mut kf = KalmanFilter::new(Vector1::new(1.0_f64), Matrix1::new(4.0)).unwrap();
        let inn = kf
            .update(&Vector1::new(3.0), &Matrix1::new(1.0), &Matrix1::new(1.0))
            .unwrap();
        assert!((kf.state()[0] - 2.6).abs() < 1e-12);
        assert!((kf.covariance()[(0, 0)] - 0.8).abs() < 1e-12);
        assert!((inn.residual[0] - 2.0).abs() < 1e-12);
        assert!((inn.covariance[(0, 0)] - 5.0).abs() < 1e-12);
        assert!((inn.nis - 0.8).abs() < 1e-12);
    }

    #[test]
    fn predict_with_input_adds_bu() {
        let mut kf = KalmanFilter::new(Vector2::new(1.0_f64, 2.0), Matrix2::zeros()).unwrap();
        let (f, q) = cv(0.5);
        let b = Vector2::new(0.125, 0.5);
        kf.predict_with_input(&f, &b, &Vector1::new(2.0), &q)
            .unwrap();
        assert_eq!(*kf.state(), Vector2::new(1.0 + 1.0 + 0.25, 2.0 + 1.0));
        assert_eq!(*kf.covariance(), q);
    }

    #[test]
    fn non_finite_inputs_are_rejected_and_leave_the_filter_unchanged() {
        let mut kf = KalmanFilter::new(Vector2::new(0.0_f64, 1.0), Matrix2::identity()).unwrap();
        let before = kf;
        let (f, q) = cv(0.1);
        let h = Matrix1x2::new(1.0, 0.0);
        let r = Matrix1::new(0.1);
        assert_eq!(
            kf.update(&Vector1::new(f64::NAN), &h, &r),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(
            kf.predict(&(f * f64::INFINITY), &q),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(
            kf.predict_with_input(&f, &Vector2::new(0.0, 0.1), &Vector1::new(f64::NAN), &q),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(kf, before);
        assert!(KalmanFilter::new(Vector2::new(f64::NAN, 0.0), Matrix2::identity()).is_err());
        // Overflow of a finite computation is caught too.
        let mut big = KalmanFilter::new(Vector1::new(1e300_f64), Matrix1::new(1e300)).unwrap();
        assert_eq!(
            big.predict(&Matrix1::new(1e10), &Matrix1::new(0.0)),
            Err(KalmanError::NonFinite)
        );
    }

    #[test]
    fn cholesky_failure_is_an_error() {
        // Zero prior covariance and zero measurement noise: S = 0, not positive definite.
        let mut kf = KalmanFilter::new(Vector2::new(0.0_f64, 0.0), Matrix2::zeros()).unwrap();
        let r = kf.update(
            &Vector1::new(1.0),
            &Matrix1x2::new(1.0, 0.0),
            &Matrix1::new(0.0),
        );
        assert_eq!(r, Err(KalmanError::NotPositiveDefinite));
        let neg = kf.update(
            &Vector1::new(1.0),
            &Matrix1x2::new(1.0, 0.0),
            &Matrix1::new(-1.0),
        );
        assert_eq!(neg, Err(KalmanError::NotPositiveDefinite));
        assert_eq!(*kf.state(), Vector2::zeros());
    }

    #[test]
    fn gate_rejects_outliers_and_keeps_state() {
        let mut kf = KalmanFilter::new(Vector1::new(0.0_f64), Matrix1::new(1.0)).unwrap();
        let gate = Some(CHI_SQUARE_99[0]);
        let h = Matrix1::new(1.0);
        let r = Matrix1::new(1.0);
        // NIS = 10²/2 = 50 > 6.6: rejected.
        let inn = kf.update_gated(&Vector1::new(10.0), &h, &r, gate).unwrap();
        assert!(!inn.accepted);
        assert!((inn.nis - 50.0).abs() < 1e-12);
        assert_eq!(kf.state()[0], 0.0);
        // NIS = 1/2: accepted.
        let inn = kf.update_gated(&Vector1::new(1.0), &h, &r, gate).unwrap();
        assert!(inn.accepted);
        assert!((kf.state()[0] - 0.5).abs() < 1e-12);
        // P = 3, r = 1: S = 4 and y = 2 give NIS = 1 exactly, which a gate of 1 lets through
        // (only a NIS above the gate is rejected). K = 3/4.
        let mut kf = KalmanFilter::new(Vector1::new(0.0_f64), Matrix1::new(3.0)).unwrap();
        let inn = kf
            .update_gated(&Vector1::new(2.0), &h, &r, Some(1.0))
            .unwrap();
        assert_eq!(inn.nis, 1.0);
        assert!(inn.accepted);
        assert_eq!(kf.state()[0], 1.5);
    }

    #[test]
    fn joint_gate_rejects_outliers_and_accepts_up_to_the_threshold() {
        // P = 3 I, H = I, R = I: S = 4 I and NIS = |y|² / 4; K = 3/4 I.
        let h = Matrix2::identity();
        let r = Matrix2::identity();
        let mut kf = KalmanFilter::new(Vector2::zeros(), Matrix2::identity() * 3.0).unwrap();
        let before = kf;
        let gate = Some(CHI_SQUARE_99[1]);
        // NIS = 36/4 = 9 + 16/4 = 13 > 9.21: rejected, state and covariance kept.
        let inn = kf
            .update_gated(&Vector2::new(6.0, 4.0), &h, &r, gate)
            .unwrap();
        assert!(!inn.accepted);
        assert!((inn.nis - 13.0).abs() < 1e-12);
        assert_eq!(kf, before);
        // NIS = 1/4 < 9.21: accepted.
        let inn = kf
            .update_gated(&Vector2::new(1.0, 0.0), &h, &r, gate)
            .unwrap();
        assert!(inn.accepted);
        assert!((kf.state() - Vector2::new(0.75, 0.0)).norm() < 1e-12);
        // NIS exactly at the gate (4/4 = 1) is accepted too.
        let mut kf = before;
        let inn = kf
            .update_gated(&Vector2::new(0.0, 2.0), &h, &r, Some(1.0))
            .unwrap();
        assert_eq!(inn.nis, 1.0);
        assert!(inn.accepted);
        assert!((kf.state() - Vector2::new(0.0, 1.5)).norm() < 1e-12);
    }

    #[test]
    fn innovation_reports_the_residual_without_updating() {
        // P = [[2, 1], [1, 2]], H = I, R = I: S = [[3, 1], [1, 3]], S⁻¹ = [[3, −1], [−1, 3]]/8;
        // y = (3, −2): NIS = (3·11 + 2·9)/8 = 51/8.
        let kf = KalmanFilter::new(Vector2::new(1.0_f64, 2.0), Matrix2::new(2.0, 1.0, 1.0, 2.0))
            .unwrap();
        let before = kf;
        let inn = kf
            .innovation(
                &Vector2::new(4.0, 0.0),
                &Matrix2::identity(),
                &Matrix2::identity(),
            )
            .unwrap();
        assert_eq!(inn.residual, Vector2::new(3.0, -2.0));
        assert_eq!(inn.covariance, Matrix2::new(3.0, 1.0, 1.0, 3.0));
        assert!((inn.nis - 51.0 / 8.0).abs() < 1e-12);
        assert!(inn.accepted);
        assert_eq!(kf, before);
    }

    #[test]
    fn a_non_finite_joint_measurement_is_non_finite_not_a_failed_factorisation() {
        // A NaN in H or R would otherwise reach the Cholesky factorisation and be reported as
        // a covariance that is not positive definite.
        let mut kf = KalmanFilter::new(Vector2::new(0.0_f64, 1.0), Matrix2::identity()).unwrap();
        let before = kf;
        let (z, h, r) = (
            Vector2::new(0.1, 0.2),
            Matrix2::identity(),
            Matrix2::identity(),
        );
        let nan_h = Matrix2::new(f64::NAN, 0.0, 0.0, 1.0);
        let nan_r = Matrix2::new(f64::NAN, 0.0, 0.0, 1.0);
        let nan_z = Vector2::new(0.0, f64::NAN);
        for (z, h, r) in [(z, nan_h, r), (z, h, nan_r), (nan_z, h, r)] {
            assert_eq!(kf.innovation(&z, &h, &r), Err(KalmanError::NonFinite));
            assert_eq!(kf.update(&z, &h, &r), Err(KalmanError::NonFinite));
        }
        assert_eq!(kf, before);
    }

    #[test]
    fn a_state_that_overflows_while_the_covariance_stays_finite_is_rejected() {
        // Predict: x = 1e300·1e10 overflows, P = 1e20 does not.
        let mut kf = KalmanFilter::new(Vector1::new(1e300_f64), Matrix1::new(1.0)).unwrap();
        assert_eq!(
            kf.predict(&Matrix1::new(1e10), &Matrix1::new(0.0)),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(*kf.state(), Vector1::new(1e300));
        // Update: measuring x₀ (y = 1e150, S = 2, NIS = 5e299) moves the correlated x₁ at
        // f64::MAX by K₁·y = 1e150·1e150, past the range, while P stays finite.
        let x0 = Vector2::new(0.0, f64::MAX);
        let p0 = Matrix2::new(1.0, 2e150, 2e150, 1e301);
        let mut kf = KalmanFilter::new(x0, p0).unwrap();
        let before = kf;
        let h = Matrix1x2::new(1.0, 0.0);
        assert_eq!(
            kf.update(&Vector1::new(1e150), &h, &Matrix1::new(1.0)),
            Err(KalmanError::NonFinite)
        );
        // The same through the factorised path, with a second row that measures nothing.
        let h2 = Matrix2::new(1.0, 0.0, 0.0, 0.0);
        assert_eq!(
            kf.update(&Vector2::new(1e150, 0.0), &h2, &Matrix2::identity()),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(kf, before);
    }

    #[test]
    fn finite_values_whose_sum_overflows_are_finite() {
        // 1e308 + 1e308 overflows, yet both entries are finite.
        let big = Vector2::new(1e308_f64, 1e308);
        let mut kf = KalmanFilter::new(big, Matrix2::identity()).unwrap();
        assert_eq!(kf.set_state(big), Ok(()));
    }

    #[test]
    fn a_scalar_measurement_near_the_range_limit_is_finite() {
        // z = r = 1e308 are finite, and so is everything the update computes from them; the
        // scalar path must accept what the general path does.
        let mut kf = KalmanFilter::new(Vector1::new(1e308_f64), Matrix1::new(1.0)).unwrap();
        let (z, h, r) = (Vector1::new(1e308), Matrix1::new(1.0), Matrix1::new(1e308));
        assert_eq!(kf.innovation(&z, &h, &r).map(|i| i.nis), Ok(0.0));
        assert_eq!(kf.update(&z, &h, &r).map(|i| i.nis), Ok(0.0));
        assert_eq!(*kf.state(), Vector1::new(1e308));
    }

    #[test]
    fn reset_replaces_state_and_symmetrised_covariance() {
        let mut kf = KalmanFilter::new(Vector2::zeros(), Matrix2::identity()).unwrap();
        kf.reset(Vector2::new(1.0_f64, 2.0), Matrix2::new(2.0, 0.4, 0.0, 1.0))
            .unwrap();
        assert_eq!(*kf.state(), Vector2::new(1.0, 2.0));
        assert_eq!(*kf.covariance(), Matrix2::new(2.0, 0.2, 0.2, 1.0));
        let before = kf;
        assert_eq!(
            kf.reset(Vector2::new(f64::NAN, 0.0), Matrix2::identity()),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(
            kf.set_state(Vector2::new(0.0, f64::INFINITY)),
            Err(KalmanError::NonFinite)
        );
        assert_eq!(kf, before);
    }

    #[test]
    fn errors_say_what_failed() {
        extern crate std;
        use std::string::ToString;
        assert!(KalmanError::NonFinite.to_string().contains("non-finite"));
        let pd = KalmanError::NotPositiveDefinite.to_string();
        assert!(
            pd.contains("not positive definite") && pd.contains("Cholesky"),
            "{pd}"
        );
    }

    #[test]
    fn covariance_stays_symmetric_positive_definite_in_f32() {
        // A stiff problem in f32: a tiny measurement noise on one state of three.
        let dt = 0.004_f32;
        let f = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let q = Matrix3::from_diagonal(&Vector3::new(1e-12, 1e-9, 1e-4));
        let h = nalgebra::Matrix1x3::new(0.0, 1.0, 0.0);
        let r = Matrix1::new(1e-8_f32);
        let mut kf = KalmanFilter::new(Vector3::zeros(), Matrix3::identity()).unwrap();
        for k in 0..100_000 {
            kf.predict(&f, &q).unwrap();
            let z = Vector1::new(if k % 7 == 0 { 1e-3 } else { -1e-3 });
            kf.update(&z, &h, &r).unwrap();
            let p = kf.covariance();
            assert_eq!(*p, p.transpose());
        }
        let eig = kf.covariance().symmetric_eigenvalues();
        assert!(eig.iter().all(|&l| l >= 0.0), "{eig}");
    }

    #[test]
    fn sequential_scalar_updates_equal_one_joint_update() {
        // Independent measurements (diagonal R) can be applied one at a time: the scalar
        // path twice must give what the factorised two-row path gives at once.
        let p0 = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, 0.2, 0.1, 0.2, 0.5);
        let x0 = Vector3::new(0.1_f64, -0.2, 0.3);
        let h = nalgebra::Matrix2x3::new(1.0, 0.0, 0.5, 0.0, 1.0, -1.0);
        let z = Vector2::new(0.4, -0.1);
        let r = Matrix2::new(0.3, 0.0, 0.0, 0.2);
        let mut joint = KalmanFilter::new(x0, p0).unwrap();
        joint.update(&z, &h, &r).unwrap();
        let mut seq = KalmanFilter::new(x0, p0).unwrap();
        for i in 0..2 {
            seq.update_scalar(z[i], &h.fixed_rows::<1>(i).into_owned(), r[(i, i)], None)
                .unwrap();
        }
        assert!((joint.state() - seq.state()).norm() < 1e-12);
        assert!((joint.covariance() - seq.covariance()).norm() < 1e-12);
        // Extra process noise adds to the covariance only.
        let before = seq;
        seq.add_process_noise(&Matrix3::identity()).unwrap();
        assert_eq!(*seq.state(), *before.state());
        assert_eq!(*seq.covariance(), before.covariance() + Matrix3::identity());
        assert!(
            seq.add_process_noise(&(Matrix3::identity() * f64::NAN))
                .is_err()
        );
    }

    struct Cv(f64);
    impl TransitionModel<f64, 2> for Cv {
        fn f(&self) -> Matrix2<f64> {
            cv(self.0).0
        }
        fn q(&self) -> Matrix2<f64> {
            cv(self.0).1
        }
    }
    struct Pos;
    impl ObservationModel<f64, 2, 1> for Pos {
        fn h(&self) -> Matrix1x2<f64> {
            Matrix1x2::new(1.0, 0.0)
        }
        fn r(&self) -> Matrix1<f64> {
            Matrix1::new(0.01)
        }
    }

    #[test]
    fn models_give_the_same_result_as_matrices() {
        let mut a = KalmanFilter::new(Vector2::new(0.0, 1.0), Matrix2::identity()).unwrap();
        let mut b = a;
        a.predict_model(&Cv(0.1)).unwrap();
        a.update_model(&Pos, &Vector1::new(0.2)).unwrap();
        let (f, q) = cv(0.1);
        b.predict(&f, &q).unwrap();
        b.update(&Vector1::new(0.2), &Pos.h(), &Pos.r()).unwrap();
        assert_eq!(a, b);
    }
}
