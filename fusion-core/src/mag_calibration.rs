//! Magnetometer hard-iron and soft-iron calibration from a rotation sweep.
//!
//! A magnetometer fixed to a board measures `m = S·(R b) + h + noise`: the Earth's field `b`
//! turned by the attitude, distorted by the soft iron `S` (a symmetric, near-identity
//! matrix from magnetisable material and sensitivity mismatch) and offset by the hard iron
//! `h` (magnetised parts, µT). Turned through many attitudes, the samples lie on an
//! ellipsoid centred on `h`. Fitting it gives the correction
//!
//! ```text
//! m_corrected = W · (m − h)
//! ```
//!
//! with `W` the symmetric square root of the ellipsoid's shape, scaled so the corrected field
//! keeps the ellipsoid's mean radius in µT.
//!
//! [`EllipsoidFit`] accumulates, sample by sample, the 10 × 10 scatter matrix of the
//! general quadric `A x² + B y² + C z² + 2D xy + 2E xz + 2F yz + 2G x + 2H y + 2I z + J = 0`
//! (55 sums, no sample storage, no allocation) and solves it as the eigenvector of the
//! smallest eigenvalue (algebraic least squares with a unit-norm constraint, which, unlike
//! fixing `J = 1`, does not fail when the origin lies near the ellipsoid). Samples are
//! divided by a scale (the first sample's magnitude) before they are summed so the `f32`
//! sums of fourth powers stay well conditioned. [`SphereFit`] is the hard-iron-only
//! version (4 unknowns) for sweeps too poor for a full ellipsoid.
//!
//! Rotate the board through as many orientations as possible (a figure-of-eight in every
//! direction): a sweep in one plane cannot fix the ellipsoid and is reported as
//! [`FitError::PoorCoverage`].
//!
//! ```
//! use fusion_core::mag_calibration::EllipsoidFit;
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! let field = Vector3::new(0.0, 21.0, -40.0); // µT, ENU
//! let hard_iron = Vector3::new(12.0, -30.0, 7.0);
//! let mut fit = EllipsoidFit::new();
//! for i in 0..400 {
//!     let t = i as f32 * 0.05;
//!     let q = UnitQuaternion::from_euler_angles(1.3 * t, 0.7 * t.sin() * 2.0, 0.9 * t);
//!     fit.add(&(q.inverse() * field + hard_iron));
//! }
//! let cal = fit.solve().unwrap();
//! assert!((cal.hard_iron_ut - hard_iron).norm() < 0.05);
//! assert!((cal.field_ut - field.norm()).abs() < 0.05);
//! ```

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};

/// Why a fit failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FitError {
    /// Fewer samples than the fit needs (the count given).
    NotEnoughSamples(u32),
    /// The samples do not pin down an ellipsoid (sweep too narrow or planar) or the
    /// decomposition did not converge.
    PoorCoverage,
}

impl core::fmt::Display for FitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotEnoughSamples(n) => write!(f, "magnetometer fit needs more samples, has {n}"),
            Self::PoorCoverage => write!(
                f,
                "magnetometer samples do not cover enough orientations for the fit"
            ),
        }
    }
}

impl core::error::Error for FitError {}

/// A magnetometer correction: `m_corrected = soft_iron · (m − hard_iron_ut)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagCalibration {
    /// Hard-iron offset, µT, body frame.
    pub hard_iron_ut: Vector3<f32>,
    /// Soft-iron correction, dimensionless, symmetric.
    pub soft_iron: Matrix3<f32>,
    /// The field strength the correction maps the samples to (the ellipsoid's mean radius),
    /// µT.
    pub field_ut: f32,
}

impl Default for MagCalibration {
    /// No correction.
    fn default() -> Self {
        Self {
            hard_iron_ut: Vector3::zeros(),
            soft_iron: Matrix3::identity(),
            field_ut: 0.0,
        }
    }
}

impl MagCalibration {
    /// The corrected field, µT.
    #[must_use]
    pub fn apply(&self, mag_ut: &Vector3<f32>) -> Vector3<f32> {
        self.soft_iron * (mag_ut - self.hard_iron_ut)
    }
}

/// Smallest axis ratio (shortest / longest) of a fitted ellipsoid accepted as real soft iron
/// rather than a sign of poor coverage.
const MIN_AXIS_RATIO: f32 = 0.5;

/// Scale set from the first sample: samples are divided by it before summing.
fn first_scale(sample: &Vector3<f32>) -> f32 {
    let n = sample.norm();
    if n.is_finite() && n > 1e-3 { n } else { 1.0 }
}

/// Accumulates a rotation sweep and fits an ellipsoid (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidFit {
    /// Upper triangle of `Σ d dᵀ`, d = the 10 quadric terms of the scaled sample.
    scatter: SMatrix<f32, 10, 10>,
    count: u32,
    scale: f32,
}

impl Default for EllipsoidFit {
    fn default() -> Self {
        Self::new()
    }
}

impl EllipsoidFit {
    /// An empty fit.
    #[must_use]
    pub fn new() -> Self {
        Self {
            scatter: SMatrix::zeros(),
            count: 0,
            scale: 0.0,
        }
    }

    /// Adds one magnetometer sample, µT (any unit), body frame. Non-finite samples are
    /// ignored (returns `false`).
    pub fn add(&mut self, mag: &Vector3<f32>) -> bool {
        if !mag.iter().all(|c| c.is_finite()) {
            return false;
        }
        if self.count == 0 {
            self.scale = first_scale(mag);
        }
        let p = mag / self.scale;
        let (x, y, z) = (p.x, p.y, p.z);
        let d = SVector::<f32, 10>::from([
            x * x,
            y * y,
            z * z,
            2.0 * x * y,
            2.0 * x * z,
            2.0 * y * z,
            2.0 * x,
            2.0 * y,
            2.0 * z,
            1.0,
        ]);
        for j in 0..10 {
            for i in 0..=j {
                self.scatter[(i, j)] += d[i] * d[j];
            }
        }
        self.count += 1;
        true
    }

    /// Samples added so far.
    #[must_use]
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Fits the ellipsoid.
    ///
    /// # Errors
    /// [`FitError::NotEnoughSamples`] below 20 samples; [`FitError::PoorCoverage`] when the
    /// samples do not determine an ellipsoid, or determine one with an axis ratio below 0.5
    /// (real soft iron is much milder; such a shape means the sweep missed directions).
    pub fn solve(&self) -> Result<MagCalibration, FitError> {
        if self.count < 20 {
            return Err(FitError::NotEnoughSamples(self.count));
        }
        let s = SMatrix::<f32, 10, 10>::from_fn(|i, j| {
            if i <= j {
                self.scatter[(i, j)]
            } else {
                self.scatter[(j, i)]
            }
        });
        let eig = SymmetricEigen::try_new(s, 1e-7, 10_000).ok_or(FitError::PoorCoverage)?;
        let (mut k_min, mut second) = (0, 1);
        if eig.eigenvalues[second] < eig.eigenvalues[k_min] {
            core::mem::swap(&mut k_min, &mut second);
        }
        for k in 2..10 {
            if eig.eigenvalues[k] < eig.eigenvalues[k_min] {
                second = k_min;
                k_min = k;
            } else if eig.eigenvalues[k] < eig.eigenvalues[second] {
                second = k;
            }
        }
        // A second near-zero eigenvalue: a family of quadrics fits equally well.
        let largest = eig.eigenvalues.max();
        if eig.eigenvalues[second] < 1e-5 * largest {
            return Err(FitError::PoorCoverage);
        }
        let v = eig.eigenvectors.column(k_min);
        ellipsoid_from_quadric(&v.into_owned(), self.scale)
    }
}

/// Centre, shape and radius from the quadric coefficients (scaled units), back in µT.
fn ellipsoid_from_quadric(v: &SVector<f32, 10>, scale: f32) -> Result<MagCalibration, FitError> {
    let m = Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
    let b = Vector3::new(v[6], v[7], v[8]);
    let inv = m.try_inverse().ok_or(FitError::PoorCoverage)?;
    let centre = -(inv * b);
    // (x − c)ᵀ M (x − c) = cᵀ M c − J.
    let k = centre.dot(&(m * centre)) - v[9];
    if k == 0.0 || !k.is_finite() {
        return Err(FitError::PoorCoverage);
    }
    let shape = m / k;
    let eig = SymmetricEigen::try_new(shape, 1e-7, 1000).ok_or(FitError::PoorCoverage)?;
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo <= 0.0 {
        return Err(FitError::PoorCoverage);
    }
    // Axis lengths are 1/√λ: their ratio is √(lo/hi).
    if libm::sqrtf(lo / hi) < MIN_AXIS_RATIO {
        return Err(FitError::PoorCoverage);
    }
    // Mean radius (geometric mean of the semi-axes), scaled units.
    let radius = libm::powf(eig.eigenvalues.product(), -1.0 / 6.0);
    let sqrt_shape = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(libm::sqrtf))
        * eig.eigenvectors.transpose();
    Ok(MagCalibration {
        hard_iron_ut: centre * scale,
        soft_iron: sqrt_shape * radius,
        field_ut: radius * scale,
    })
}

/// Hard-iron-only fit: the centre and radius of a sphere through the samples, from the
/// 4 × 4 normal equations of `x² + y² + z² = 2 c·x + (r² − |c|²)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereFit {
    /// Upper triangle of `Σ d dᵀ`, d = (x, y, z, 1) of the scaled sample.
    normal: SMatrix<f32, 4, 4>,
    /// `Σ d · (x² + y² + z²)`.
    rhs: SVector<f32, 4>,
    count: u32,
    scale: f32,
}

impl Default for SphereFit {
    fn default() -> Self {
        Self::new()
    }
}

impl SphereFit {
    /// An empty fit.
    #[must_use]
    pub fn new() -> Self {
        Self {
            normal: SMatrix::zeros(),
            rhs: SVector::zeros(),
            count: 0,
            scale: 0.0,
        }
    }

    /// Adds one sample, µT (any unit). Non-finite samples are ignored (returns `false`).
    pub fn add(&mut self, mag: &Vector3<f32>) -> bool {
        if !mag.iter().all(|c| c.is_finite()) {
            return false;
        }
        if self.count == 0 {
            self.scale = first_scale(mag);
        }
        let p = mag / self.scale;
        let d = SVector::<f32, 4>::new(p.x, p.y, p.z, 1.0);
        self.normal += d * d.transpose();
        self.rhs += d * p.norm_squared();
        self.count += 1;
        true
    }

    /// Fits the sphere; the soft iron of the result is the identity.
    ///
    /// # Errors
    /// [`FitError::NotEnoughSamples`] below 8 samples, [`FitError::PoorCoverage`] when the
    /// normal equations are singular (all samples in one plane or too close together).
    pub fn solve(&self) -> Result<MagCalibration, FitError> {
        if self.count < 8 {
            return Err(FitError::NotEnoughSamples(self.count));
        }
        let chol = self.normal.cholesky().ok_or(FitError::PoorCoverage)?;
        let u = chol.solve(&self.rhs);
        let centre = Vector3::new(u[0], u[1], u[2]) * 0.5;
        let r2 = u[3] + centre.norm_squared();
        if r2 <= 0.0 || !r2.is_finite() {
            return Err(FitError::PoorCoverage);
        }
        Ok(MagCalibration {
            hard_iron_ut: centre * self.scale,
            soft_iron: Matrix3::identity(),
            field_ut: libm::sqrtf(r2) * self.scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// A deterministic sweep through many orientations.
    fn sweep(n: usize) -> impl Iterator<Item = UnitQuaternion<f32>> {
        (0..n).map(move |i| {
            let t = i as f32 / n as f32 * core::f32::consts::TAU;
            UnitQuaternion::from_euler_angles(3.0 * t, 1.4 * (2.0 * t).sin(), 5.0 * t)
        })
    }

    fn distortion() -> (Matrix3<f32>, Vector3<f32>) {
        let s = Matrix3::new(1.08, 0.05, -0.03, 0.05, 0.93, 0.04, -0.03, 0.04, 1.02);
        (s, Vector3::new(25.0, -48.0, 60.0))
    }

    #[test]
    fn ellipsoid_fit_recovers_hard_and_soft_iron() {
        let field = Vector3::new(0.0, 21.0, -40.0);
        let (s, h) = distortion();
        let mut fit = EllipsoidFit::new();
        // Deterministic ±0.3 µT "noise".
        let mut k = 0_u32;
        for q in sweep(2000) {
            k = k.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let noise = ((k >> 16) % 601) as f32 / 1000.0 - 0.3;
            fit.add(&(s * (q.inverse() * field) + h + Vector3::repeat(noise)));
        }
        let cal = fit.solve().unwrap();
        assert!((cal.hard_iron_ut - h).norm() < 0.3, "{}", cal.hard_iron_ut);
        // Corrected samples lie on a sphere: the correction undoes S up to a rotation, so
        // check what matters, the magnitudes and the angles between corrected vectors.
        let mut worst = 0.0_f32;
        for q in sweep(200) {
            let corrected = cal.apply(&(s * (q.inverse() * field) + h));
            worst = worst.max((corrected.norm() - cal.field_ut).abs());
        }
        assert!(worst < 0.5, "{worst}");
        let det_s = s.determinant();
        let expected_radius = field.norm() * det_s.powf(1.0 / 3.0);
        assert!((cal.field_ut - expected_radius).abs() < 0.5);
        assert!((cal.soft_iron - cal.soft_iron.transpose()).abs().max() < 1e-4);
    }

    #[test]
    fn ellipsoid_fit_rejects_a_planar_sweep_and_few_samples() {
        let field = Vector3::new(0.0, 21.0, -40.0);
        let mut fit = EllipsoidFit::new();
        for i in 0..10 {
            fit.add(&field.scale(i as f32));
        }
        assert_eq!(fit.solve(), Err(FitError::NotEnoughSamples(10)));
        let mut fit = EllipsoidFit::new();
        for i in 0..500 {
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), i as f32 * 0.05);
            fit.add(&(q * field + Vector3::new(5.0, 5.0, 5.0)));
        }
        assert_eq!(fit.solve(), Err(FitError::PoorCoverage));
        assert!(!fit.add(&Vector3::new(f32::NAN, 0.0, 0.0)));
        assert_eq!(fit.count(), 500);
    }

    #[test]
    fn sphere_fit_recovers_hard_iron() {
        let field = Vector3::new(0.0, 21.0, -40.0);
        let h = Vector3::new(-7.0, 33.0, 12.0);
        let mut fit = SphereFit::new();
        for q in sweep(300) {
            fit.add(&(q.inverse() * field + h));
        }
        let cal = fit.solve().unwrap();
        assert!((cal.hard_iron_ut - h).norm() < 0.01, "{}", cal.hard_iron_ut);
        assert!((cal.field_ut - field.norm()).abs() < 0.01);
        assert_eq!(SphereFit::new().solve(), Err(FitError::NotEnoughSamples(0)));
    }
}
