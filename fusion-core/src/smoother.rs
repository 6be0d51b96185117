//! Rauch–Tung–Striebel smoothing over caller-provided storage.
//!
//! A forward Kalman pass records, for every step `k`, the predicted state and covariance
//! (`x⁻ₖ`, `P⁻ₖ`, before that step's measurements) and the filtered ones (`xₖ`, `Pₖ`, after
//! them) in a [`StepRecord`]. [`rts_smooth`] then runs the backward pass in place:
//!
//! ```text
//! Cₖ = Pₖ Fₖ₊₁ᵀ (P⁻ₖ₊₁)⁻¹
//! xˢₖ = xₖ + Cₖ (xˢₖ₊₁ − x⁻ₖ₊₁)
//! Pˢₖ = Pₖ + Cₖ (Pˢₖ₊₁ − P⁻ₖ₊₁) Cₖᵀ
//! ```
//!
//! `Fₖ₊₁` (the transition from step `k` to `k + 1`) comes from a closure, so callers store
//! only what they need to rebuild it (typically the step's `dt`). The storage is a slice the
//! caller owns (a `Vec` on the host, a fixed buffer for a window on a device), so nothing here
//! allocates. A zero-velocity stop seen at the end of a move thus corrects the whole move
//! behind it: that is what closes a there-and-back trace at its start.
//!
//! ```
//! use fusion_core::kalman::KalmanFilter;
//! use fusion_core::smoother::{rts_smooth, StepRecord};
//! use nalgebra::{Matrix1, Matrix1x2, Matrix2, Vector1, Vector2};
//!
//! let f = Matrix2::new(1.0, 0.1, 0.0, 1.0);
//! let q = Matrix2::identity() * 1e-4;
//! let (h, r) = (Matrix1x2::new(1.0, 0.0), Matrix1::new(0.01));
//! let mut kf = KalmanFilter::new(Vector2::zeros(), Matrix2::identity()).unwrap();
//! let mut steps = Vec::new();
//! for k in 0..20 {
//!     kf.predict(&f, &q).unwrap();
//!     let (x_pred, p_pred) = (*kf.state(), *kf.covariance());
//!     kf.update(&Vector1::new(0.05 * f64::from(k)), &h, &r).unwrap();
//!     steps.push(StepRecord::new(x_pred, p_pred, *kf.state(), *kf.covariance()));
//! }
//! rts_smooth(&mut steps, |_| f).unwrap();
//! // The smoothed speed at the start already knows the whole track: about 0.5 m/s.
//! assert!((steps[0].x[1] - 0.5).abs() < 0.05);
//! ```

use nalgebra::{RealField, SMatrix, SVector};

use crate::kalman::{KalmanError, symmetrize};

/// One forward step as the smoother needs it. After [`rts_smooth`], `x` and `p` hold the
/// smoothed estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord<T: RealField + Copy, const N: usize> {
    /// Predicted state `x⁻ₖ` (before this step's measurements).
    pub x_pred: SVector<T, N>,
    /// Predicted covariance `P⁻ₖ`.
    pub p_pred: SMatrix<T, N, N>,
    /// Filtered state `xₖ`; smoothed after [`rts_smooth`].
    pub x: SVector<T, N>,
    /// Filtered covariance `Pₖ`; smoothed after [`rts_smooth`].
    pub p: SMatrix<T, N, N>,
}

impl<T: RealField + Copy, const N: usize> StepRecord<T, N> {
    /// A record from the predicted and the filtered estimate of one step.
    #[must_use]
    pub fn new(
        x_pred: SVector<T, N>,
        p_pred: SMatrix<T, N, N>,
        x: SVector<T, N>,
        p: SMatrix<T, N, N>,
    ) -> Self {
        Self {
            x_pred,
            p_pred,
            x,
            p,
        }
    }
}

/// Runs the RTS backward pass over `steps` in place. `transition(k)` must return the `F`
/// that predicted step `k` from step `k − 1` (it is called for `k` = `len − 1` down to 1).
///
/// # Errors
/// [`KalmanError::NotPositiveDefinite`] if a predicted covariance cannot be factorised,
/// [`KalmanError::NonFinite`] if a result is not finite. On error the records from the
/// failing step down to the start keep their filtered values.
pub fn rts_smooth<T: RealField + Copy, const N: usize>(
    steps: &mut [StepRecord<T, N>],
    mut transition: impl FnMut(usize) -> SMatrix<T, N, N>,
) -> Result<(), KalmanError> {
    for k in (0..steps.len().saturating_sub(1)).rev() {
        let (head, tail) = steps.split_at_mut(k + 1);
        let cur = &mut head[k];
        let next = &tail[0];
        let f = transition(k + 1);
        let chol = nalgebra::Cholesky::new(next.p_pred).ok_or(KalmanError::NotPositiveDefinite)?;
        // C = P Fᵀ (P⁻)⁻¹ = ((P⁻)⁻¹ F P)ᵀ, all covariances symmetric.
        let gain: SMatrix<T, N, N> = chol.solve(&(f * cur.p)).transpose();
        let x = cur.x + gain * (next.x - next.x_pred);
        let p = symmetrize(&(cur.p + gain * (next.p - next.p_pred) * gain.transpose()));
        if !x.iter().chain(p.iter()).all(|v| T::is_finite(v)) {
            return Err(KalmanError::NonFinite);
        }
        cur.x = x;
        cur.p = p;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kalman::KalmanFilter;
    use nalgebra::{Matrix1, Vector1};

    #[test]
    fn random_walk_smoothing_matches_the_two_sided_estimate() {
        // A scalar random walk observed at both ends only: the smoothed middle is the
        // variance-weighted mean of the two observations.
        let q = Matrix1::new(1.0_f64);
        let f = Matrix1::new(1.0);
        let r = Matrix1::new(1e-9);
        let mut kf = KalmanFilter::new(Vector1::new(0.0), Matrix1::new(1e-9)).unwrap();
        let mut steps =
            [StepRecord::new(*kf.state(), *kf.covariance(), *kf.state(), *kf.covariance()); 5];
        for (k, step) in steps.iter_mut().enumerate().skip(1) {
            kf.predict(&f, &q).unwrap();
            let (xp, pp) = (*kf.state(), *kf.covariance());
            if k == 4 {
                kf.update(&Vector1::new(4.0), &Matrix1::new(1.0), &r)
                    .unwrap();
            }
            *step = StepRecord::new(xp, pp, *kf.state(), *kf.covariance());
        }
        rts_smooth(&mut steps, |_| f).unwrap();
        // Brownian bridge from 0 to 4 over 4 steps: mean k, variance k(4 − k)/4.
        for (k, s) in steps.iter().enumerate() {
            let kf = k as f64;
            assert!((s.x[0] - kf).abs() < 1e-6, "{k}: {}", s.x[0]);
            assert!((s.p[(0, 0)] - kf * (4.0 - kf) / 4.0).abs() < 1e-6);
        }
    }

    #[test]
    fn each_step_is_smoothed_with_the_transition_into_the_next() {
        // Scalar model x_k = F_k x_(k−1) + w (Q = 1) with F_1 = 2 and F_2 = 0.5, measured at
        // steps 1 (z = 4, r = 5) and 2 (z = 3.5, r = 1.625) from x_0 = 1, P_0 = 1. Worked by
        // hand and by filterpy's `rts_smoother`: filtered x = 1, 3, 2.5 (predicted 2, 1.5);
        // smoothed x = 22.2/13, 49/13, 2.5 and P = 88.4/169, 341.25/169, 0.8125.
        let transitions = [1.0_f64, 2.0, 0.5];
        let step = |xp: f64, pp: f64, x: f64, p: f64| {
            StepRecord::new(
                Vector1::new(xp),
                Matrix1::new(pp),
                Vector1::new(x),
                Matrix1::new(p),
            )
        };
        let mut steps = [
            step(1.0, 1.0, 1.0, 1.0),
            step(2.0, 5.0, 3.0, 2.5),
            step(1.5, 1.625, 2.5, 0.8125),
        ];
        rts_smooth(&mut steps, |k| Matrix1::new(transitions[k])).unwrap();
        let want = [
            (22.2 / 13.0, 88.4 / 169.0),
            (49.0 / 13.0, 341.25 / 169.0),
            (2.5, 0.8125),
        ];
        for (k, (s, (x, p))) in steps.iter().zip(want).enumerate() {
            assert!((s.x[0] - x).abs() < 1e-12, "{k}: x {} vs {x}", s.x[0]);
            assert!(
                (s.p[(0, 0)] - p).abs() < 1e-12,
                "{k}: P {} vs {p}",
                s.p[(0, 0)]
            );
        }
    }

    #[test]
    fn singular_prediction_is_an_error() {
        let z = StepRecord::new(
            Vector1::new(0.0_f64),
            Matrix1::new(0.0),
            Vector1::new(0.0),
            Matrix1::new(0.0),
        );
        let mut steps = [z, z];
        assert_eq!(
            rts_smooth(&mut steps, |_| Matrix1::new(1.0)),
            Err(KalmanError::NotPositiveDefinite)
        );
        // Nothing to smooth in zero or one step.
        assert_eq!(rts_smooth(&mut steps[..1], |_| Matrix1::new(1.0)), Ok(()));
        assert_eq!(rts_smooth(&mut [], |_| Matrix1::new(1.0)), Ok(()));
    }
}
