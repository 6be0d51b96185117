//! The lab's own dead-reckoning models (`seed` presets), reproduced exactly.
//!
//! These are the filters the course's Python code (filterpy) ran, kept so that a student can
//! reproduce those results here and compare them with the default estimator
//! ([`crate::dead_reckoning`]). Per axis the state is `[p, v, a]` (m, m/s, m/s²) with
//!
//! ```text
//! F = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]]    H = [0, 0, 1]
//! P0 = 0.01·I    Q = I (the lab's text) or 0.1·I (the lab's code)    R = 100
//! ```
//!
//! and each sample goes through the lab's steps in their order:
//! 1. **calibration**: the first [`SeedSettings::calibration_s`] seconds are averaged (the
//!    board must be still); the mean accelerometer and gyroscope readings are the biases (the
//!    accelerometer mean includes gravity, so this also removes gravity). The estimate stays at
//!    zero meanwhile;
//! 2. **rotation** (2-D, 3-D): the gyroscope, less its bias, is integrated into the yaw (2-D)
//!    or a full orientation (3-D) relative to the board at the end of calibration, and the
//!    accelerometer reading is rotated by it into that start frame before the calibration mean
//!    is subtracted;
//! 3. **clamp**: each acceleration component with |a| < [`SeedSettings::clamp_mps2`]
//!    (0.1 m/s²) becomes 0;
//! 4. `predict`, then `update` with the accelerations as the measurement;
//! 5. **damping** (optional): a velocity with |v| < 0.05 m/s is multiplied by 0.9.
//!
//! `Q` is constant per step, so the filter's behaviour changes with the sample rate, and the
//! accelerometer is the only input, so nothing bounds the drift: the point of comparison.
//!
//! Position is reported in the start frame: for 1-D, along the chosen body axis; for 2-D and
//! 3-D, in the board's axes at the end of calibration (x, y level for a level board; the lab
//! had no heading reference).
//!
//! The scalar is generic: `f32` on a device, `f64` for the filterpy comparison in
//! `fusion-core/tests/kalman_filterpy.rs`, which runs the 1-D preset against the lab's own
//! filterpy loop.
//!
//! ```
//! use fusion_core::seed::{Seed, SeedSettings};
//!
//! let mut seed = Seed::new(SeedSettings::<f32>::one_d_x());
//! let mut t_ns = 0_i64;
//! for k in 0..400 {
//!     // Still for 1 s, then 1 s of +0.5 m/s² along x.
//!     let ax = if k >= 100 && k < 200 { 0.5 } else { 0.0 };
//!     let e = seed.update(t_ns, [0.0; 3], [ax, 0.0, 9.81]).unwrap();
//!     assert_eq!(e.calibrating, k < 100);
//!     t_ns += 10_000_000;
//! }
//! assert!(seed.estimate().velocity_mps[0] > 0.1);
//! ```

use nalgebra::{RealField, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::dead_reckoning::{EstimatorError, elapsed_ns};
use crate::kalman::KalmanFilter;

/// Which of the lab's process-noise values to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SeedQ {
    /// `Q = I`, as the lab's write-up states it.
    Text,
    /// `Q = 0.1·I`, as the lab's code ran it.
    #[default]
    Code,
}

/// A body axis, for the 1-D preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Axis {
    /// Body x.
    #[default]
    X,
    /// Body y.
    Y,
    /// Body z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Z => 2,
        }
    }
}

/// How many dimensions the preset estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SeedDims {
    /// 1-D along one body axis: 3 states.
    One(Axis),
    /// 2-D in the plane, accelerations rotated by the gyro-integrated yaw: 6 states.
    Two,
    /// 3-D, accelerations rotated by the gyro-integrated orientation: 9 states.
    Three,
}

/// Settings of a seed preset. The defaults are the lab's values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SeedSettings<T> {
    /// Dimensions.
    pub dims: SeedDims,
    /// `Q = I` or `Q = 0.1·I`.
    pub q: SeedQ,
    /// Length of the start-up calibration window, s (default 1 s).
    pub calibration_s: T,
    /// Accelerations with a smaller magnitude are set to 0, m/s² (default 0.1).
    pub clamp_mps2: T,
    /// The lab's velocity damping (|v| < 0.05 m/s → v ← 0.9·v). Default off.
    pub damping: bool,
    /// Use this `dt` in `F` instead of the measured sample interval, s (the lab's scripts
    /// hard-coded 0.01 s whatever the rate). `None` (default) uses the measured interval.
    pub fixed_dt_s: Option<T>,
}

fn c<T: RealField + Copy>(v: f64) -> T {
    nalgebra::convert(v)
}

impl<T: RealField + Copy> SeedSettings<T> {
    /// The lab's preset with `dims`.
    #[must_use]
    pub fn new(dims: SeedDims) -> Self {
        Self {
            dims,
            q: SeedQ::Code,
            calibration_s: c(1.0),
            clamp_mps2: c(0.1),
            damping: false,
            fixed_dt_s: None,
        }
    }

    /// 1-D along body x (the lab's Part II).
    #[must_use]
    pub fn one_d_x() -> Self {
        Self::new(SeedDims::One(Axis::X))
    }

    /// The velocity damping threshold, m/s.
    pub const DAMPING_BELOW_MPS: f64 = 0.05;
    /// The velocity damping factor.
    pub const DAMPING_FACTOR: f64 = 0.9;
    /// Initial covariance `P0 = 0.01·I`.
    pub const P0: f64 = 0.01;
    /// Measurement noise `R = 100` (m/s²)².
    pub const R: f64 = 100.0;

    fn q_scale(&self) -> T {
        match self.q {
            SeedQ::Text => T::one(),
            SeedQ::Code => c(0.1),
        }
    }
}

/// One output of a seed preset, in the start frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedEstimate<T> {
    /// Position, m.
    pub position_m: [T; 3],
    /// Velocity, m/s.
    pub velocity_mps: [T; 3],
    /// Filtered acceleration, m/s².
    pub accel_mps2: [T; 3],
    /// Still in the calibration window (the estimate is zero).
    pub calibrating: bool,
}

/// The `[p, v, a]`-per-axis filter with `N = 3·M` states and `M` measured accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pva<T: RealField + Copy, const N: usize, const M: usize> {
    kf: KalmanFilter<T, N>,
}

impl<T: RealField + Copy> SeedEstimate<T> {
    fn zero(calibrating: bool) -> Self {
        Self {
            position_m: [T::zero(); 3],
            velocity_mps: [T::zero(); 3],
            accel_mps2: [T::zero(); 3],
            calibrating,
        }
    }
}

impl<T: RealField + Copy, const N: usize, const M: usize> Pva<T, N, M> {
    fn new() -> Self {
        let p0 = SMatrix::<T, N, N>::identity() * c::<T>(SeedSettings::<T>::P0);
        Self {
            kf: KalmanFilter::new(SVector::zeros(), p0).expect("finite constants"),
        }
    }

    fn f(dt: T) -> SMatrix<T, N, N> {
        let mut f = SMatrix::<T, N, N>::identity();
        for axis in 0..M {
            let i = 3 * axis;
            f[(i, i + 1)] = dt;
            f[(i, i + 2)] = dt * dt / c(2.0);
            f[(i + 1, i + 2)] = dt;
        }
        f
    }

    fn h() -> SMatrix<T, M, N> {
        let mut h = SMatrix::<T, M, N>::zeros();
        for axis in 0..M {
            h[(axis, 3 * axis + 2)] = T::one();
        }
        h
    }

    fn step(
        &mut self,
        dt: T,
        z: SVector<T, M>,
        settings: &SeedSettings<T>,
    ) -> Result<(), EstimatorError> {
        let q = SMatrix::<T, N, N>::identity() * settings.q_scale();
        let r = SMatrix::<T, M, M>::identity() * c::<T>(SeedSettings::<T>::R);
        let mut z = z;
        for a in z.iter_mut() {
            if a.abs() < settings.clamp_mps2 {
                *a = T::zero();
            }
        }
        self.kf.predict(&Self::f(dt), &q)?;
        self.kf.update(&z, &Self::h(), &r)?;
        if settings.damping {
            let mut x = *self.kf.state();
            for axis in 0..M {
                let v = &mut x[3 * axis + 1];
                if v.abs() < c(SeedSettings::<T>::DAMPING_BELOW_MPS) {
                    *v *= c(SeedSettings::<T>::DAMPING_FACTOR);
                }
            }
            self.kf.set_state(x)?;
        }
        Ok(())
    }

    fn variances(&self, axis: usize) -> [T; 3] {
        let p = self.kf.covariance();
        [0, 1, 2].map(|j| p[(3 * axis + j, 3 * axis + j)])
    }

    fn axis(&self, axis: usize) -> [T; 3] {
        let x = self.kf.state();
        [x[3 * axis], x[3 * axis + 1], x[3 * axis + 2]]
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Filter<T: RealField + Copy> {
    One(Axis, Pva<T, 3, 1>),
    Two(Pva<T, 6, 2>),
    Three(Pva<T, 9, 3>),
}

/// A seed preset running over samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seed<T: RealField + Copy> {
    settings: SeedSettings<T>,
    filter: Filter<T>,
    /// Start of the calibration window, ns.
    t0_ns: Option<i64>,
    last_ns: Option<i64>,
    calibrated: bool,
    sum_accel: Vector3<T>,
    sum_gyro: Vector3<T>,
    count: u32,
    accel_mean: Vector3<T>,
    gyro_bias: Vector3<T>,
    /// Gyro-integrated orientation, start frame ← body (yaw only for 2-D).
    q_sb: UnitQuaternion<T>,
    estimate: SeedEstimate<T>,
}

impl<T: RealField + Copy> Seed<T> {
    /// A preset that starts calibrating at its first sample.
    #[must_use]
    pub fn new(settings: SeedSettings<T>) -> Self {
        let filter = match settings.dims {
            SeedDims::One(axis) => Filter::One(axis, Pva::new()),
            SeedDims::Two => Filter::Two(Pva::new()),
            SeedDims::Three => Filter::Three(Pva::new()),
        };
        Self {
            settings,
            filter,
            t0_ns: None,
            last_ns: None,
            calibrated: false,
            sum_accel: Vector3::zeros(),
            sum_gyro: Vector3::zeros(),
            count: 0,
            accel_mean: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            q_sb: UnitQuaternion::identity(),
            estimate: SeedEstimate::zero(true),
        }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &SeedSettings<T> {
        &self.settings
    }

    /// The latest estimate.
    #[must_use]
    pub fn estimate(&self) -> SeedEstimate<T> {
        self.estimate
    }

    /// The calibration means (accelerometer m/s², gyroscope rad/s), once calibrated.
    #[must_use]
    pub fn calibration(&self) -> Option<([T; 3], [T; 3])> {
        self.calibrated
            .then(|| (self.accel_mean.into(), self.gyro_bias.into()))
    }

    /// The filter's variances of position (m²), velocity ((m/s)²) and acceleration
    /// ((m/s²)²) per start-frame axis (0 for axes the preset does not estimate).
    #[must_use]
    pub fn variances(&self) -> ([T; 3], [T; 3], [T; 3]) {
        let mut out = ([T::zero(); 3], [T::zero(); 3], [T::zero(); 3]);
        let mut put = |i: usize, v: [T; 3]| {
            out.0[i] = v[0];
            out.1[i] = v[1];
            out.2[i] = v[2];
        };
        match &self.filter {
            Filter::One(axis, kf) => put(axis.index(), kf.variances(0)),
            Filter::Two(kf) => (0..2).for_each(|i| put(i, kf.variances(i))),
            Filter::Three(kf) => (0..3).for_each(|i| put(i, kf.variances(i))),
        }
        out
    }

    /// Feeds one sample: time (ns), body-frame angular rate (rad/s) and specific force (m/s²).
    ///
    /// # Errors
    /// [`EstimatorError::NonFinite`] for a NaN or infinite value,
    /// [`EstimatorError::TimeBackwards`] for a timestamp before the previous one, and a filter
    /// error if the filter refuses a step. The preset is unchanged after an error.
    pub fn update(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [T; 3],
        accel_mps2: [T; 3],
    ) -> Result<SeedEstimate<T>, EstimatorError> {
        if !gyro_rad_s
            .iter()
            .chain(&accel_mps2)
            .all(|v| T::is_finite(v))
        {
            return Err(EstimatorError::NonFinite);
        }
        let since_last_ns = self.last_ns.map(|l| elapsed_ns(l, t_ns)).transpose()?;
        let accel = Vector3::from(accel_mps2);
        let gyro = Vector3::from(gyro_rad_s);
        let t0 = *self.t0_ns.get_or_insert(t_ns);
        let window_ns = (self.settings.calibration_s * c(1e9))
            .to_subset()
            .unwrap_or(0.0);
        if !self.calibrated {
            if (elapsed_ns(t0, t_ns).unwrap_or(0) as f64) < window_ns {
                self.sum_accel += accel;
                self.sum_gyro += gyro;
                self.count += 1;
                self.last_ns = Some(t_ns);
                return Ok(self.estimate);
            }
            if self.count > 0 {
                let n: T = c(f64::from(self.count));
                self.accel_mean = self.sum_accel / n;
                self.gyro_bias = self.sum_gyro / n;
            }
            self.calibrated = true;
        }
        let dt = match (self.settings.fixed_dt_s, since_last_ns) {
            (Some(dt), _) => dt,
            (None, Some(ns)) => c::<T>(ns as f64 / 1e9),
            (None, None) => T::zero(),
        };
        let mut next = *self;
        next.step(dt, gyro, accel)?;
        next.last_ns = Some(t_ns);
        *self = next;
        Ok(self.estimate)
    }

    fn step(&mut self, dt: T, gyro: Vector3<T>, accel: Vector3<T>) -> Result<(), EstimatorError> {
        let w = gyro - self.gyro_bias;
        let s = &self.settings;
        let mut out = SeedEstimate::zero(false);
        match &mut self.filter {
            Filter::One(axis, kf) => {
                let i = axis.index();
                kf.step(dt, SVector::<T, 1>::new(accel[i] - self.accel_mean[i]), s)?;
                let [p, v, a] = kf.axis(0);
                out.position_m[i] = p;
                out.velocity_mps[i] = v;
                out.accel_mps2[i] = a;
            }
            Filter::Two(kf) => {
                let yaw =
                    UnitQuaternion::from_scaled_axis(Vector3::new(T::zero(), T::zero(), w.z * dt));
                self.q_sb *= yaw;
                let a = self.q_sb * Vector3::new(accel.x, accel.y, T::zero()) - self.accel_mean;
                kf.step(dt, SVector::<T, 2>::new(a.x, a.y), s)?;
                for i in 0..2 {
                    [out.position_m[i], out.velocity_mps[i], out.accel_mps2[i]] = kf.axis(i);
                }
            }
            Filter::Three(kf) => {
                self.q_sb *= UnitQuaternion::from_scaled_axis(w * dt);
                let a = self.q_sb * accel - self.accel_mean;
                kf.step(dt, a, s)?;
                for i in 0..3 {
                    [out.position_m[i], out.velocity_mps[i], out.accel_mps2[i]] = kf.axis(i);
                }
            }
        }
        self.estimate = out;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use std::{format, vec::Vec};

    use super::*;

    const MS10: i64 = 10_000_000;

    fn run(seed: &mut Seed<f64>, n: usize, f: impl Fn(usize) -> ([f64; 3], [f64; 3])) {
        for k in 0..n {
            let (g, a) = f(k);
            seed.update(k as i64 * MS10, g, a).unwrap();
        }
    }

    #[test]
    fn calibration_removes_gravity_and_bias() {
        let mut seed = Seed::new(SeedSettings::<f64>::new(SeedDims::Three));
        let bias = [0.05, -0.03, 9.9];
        run(&mut seed, 300, |_| ([0.001, 0.0, -0.002], bias));
        let (a, g) = seed.calibration().unwrap();
        for i in 0..3 {
            assert!((a[i] - bias[i]).abs() < 1e-12);
        }
        assert!((g[2] + 0.002).abs() < 1e-12);
        // Still board after calibration: nothing moves.
        let e = seed.estimate();
        assert!(!e.calibrating);
        assert!(e.position_m.iter().all(|p| p.abs() < 1e-12), "{e:?}");
    }

    #[test]
    fn clamp_hides_small_accelerations() {
        let mut seed = Seed::new(SeedSettings::<f64>::one_d_x());
        run(&mut seed, 500, |k| {
            ([0.0; 3], [if k > 100 { 0.09 } else { 0.0 }, 0.0, 9.8])
        });
        assert_eq!(seed.estimate().position_m[0], 0.0);
        let mut seed = Seed::new(SeedSettings::<f64>::one_d_x());
        run(&mut seed, 500, |k| {
            ([0.0; 3], [if k > 100 { 0.2 } else { 0.0 }, 0.0, 9.8])
        });
        assert!(seed.estimate().position_m[0] > 0.0);
    }

    #[test]
    fn q_variant_and_rate_change_the_result() {
        // Constant Q per step: the same motion sampled at another rate gives another answer.
        let go = |q: SeedQ, step_ns: i64, n: usize| {
            let mut s = SeedSettings::<f64>::one_d_x();
            s.q = q;
            let mut seed = Seed::new(s);
            for k in 0..n {
                let t = k as i64 * step_ns;
                let ax = if (1_000_000_000..2_000_000_000).contains(&t) {
                    1.0
                } else {
                    0.0
                };
                seed.update(t, [0.0; 3], [ax, 0.0, 9.8]).unwrap();
            }
            seed.estimate().position_m[0]
        };
        let code = go(SeedQ::Code, MS10, 300);
        let text = go(SeedQ::Text, MS10, 300);
        let fast = go(SeedQ::Code, MS10 / 10, 3000);
        assert!((code - text).abs() > 1e-3, "{code} {text}");
        assert!((code - fast).abs() > 1e-3, "{code} {fast}");
    }

    #[test]
    fn damping_pulls_small_velocities_to_zero() {
        let mut s = SeedSettings::<f64>::one_d_x();
        s.damping = true;
        let mut seed = Seed::new(s);
        // A short push leaves a small velocity that damping removes.
        run(&mut seed, 1000, |k| {
            (
                [0.0; 3],
                [if (100..105).contains(&k) { 0.5 } else { 0.0 }, 0.0, 9.8],
            )
        });
        assert!(seed.estimate().velocity_mps[0].abs() < 1e-6);
        let mut plain = Seed::new(SeedSettings::<f64>::one_d_x());
        run(&mut plain, 1000, |k| {
            (
                [0.0; 3],
                [if (100..105).contains(&k) { 0.5 } else { 0.0 }, 0.0, 9.8],
            )
        });
        assert!(plain.estimate().velocity_mps[0] > 1e-3);
    }

    #[test]
    fn two_d_rotates_by_integrated_yaw() {
        // Turned by 90° (gyro z) during calibration's aftermath, then pushed along body x:
        // the start frame sees the motion along +y.
        let mut seed = Seed::new(SeedSettings::<f64>::new(SeedDims::Two));
        let rate = core::f64::consts::FRAC_PI_2; // 90°/s for 1 s
        run(&mut seed, 400, |k| match k {
            100..200 => ([0.0, 0.0, rate], [0.0, 0.0, 9.8]),
            200..300 => ([0.0; 3], [1.0, 0.0, 9.8]),
            _ => ([0.0; 3], [0.0, 0.0, 9.8]),
        });
        let p = seed.estimate().position_m;
        assert!(p[1] > 10.0 * p[0].abs(), "{p:?}");
    }

    /// The lab's filterpy loop for one axis, written out from its equations (no code shared
    /// with the preset): the mean of the first `cal` readings is the bias, `|z| < clamp` → 0,
    /// `x = F x`, `P = F P Fᵀ + q·I`, Joseph-form update with `H = [0, 0, 1]`, `R = 100`,
    /// then `|v| < 0.05` → `v ← 0.9·v`. One `[p, v, a, P_pp, P_vv, P_aa]` per reading after
    /// the calibration.
    fn lab_axis(z: &[f64], cal: usize, dt: f64, q: f64, damping: bool) -> Vec<[f64; 6]> {
        use nalgebra::{Matrix3, RowVector3, Vector3 as V3};
        let bias = z[..cal].iter().sum::<f64>() / cal.max(1) as f64;
        let f = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let h = RowVector3::new(0.0, 0.0, 1.0);
        let (mut x, mut p) = (V3::<f64>::zeros(), Matrix3::<f64>::identity() * 0.01);
        let mut out = Vec::new();
        for &raw in &z[cal..] {
            let mut zk = raw - bias;
            if zk.abs() < 0.1 {
                zk = 0.0;
            }
            x = f * x;
            p = f * p * f.transpose() + Matrix3::identity() * q;
            let s = p[(2, 2)] + 100.0;
            let k = p.column(2) / s;
            x += k * (zk - x[2]);
            let i_kh = Matrix3::identity() - k * h;
            p = i_kh * p * i_kh.transpose() + k * 100.0 * k.transpose();
            if damping && x[1].abs() < 0.05 {
                x[1] *= 0.9;
            }
            out.push([x[0], x[1], x[2], p[(0, 0)], p[(1, 1)], p[(2, 2)]]);
        }
        out
    }

    /// Asserts the preset's estimate and variances on start-frame `axis` against a lab row.
    fn assert_axis(seed: &Seed<f64>, axis: usize, want: &[f64; 6], what: &str) {
        let e = seed.estimate();
        let (pp, pv, pa) = seed.variances();
        let got = [
            e.position_m[axis],
            e.velocity_mps[axis],
            e.accel_mps2[axis],
            pp[axis],
            pv[axis],
            pa[axis],
        ];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{what}: {got:?} vs lab {want:?}"
            );
        }
    }

    /// Start-frame accelerations (excluding gravity) of a test trip: still for 1.5 s, then
    /// a push and a brake per axis, each axis on its own schedule and size.
    fn trip(k: usize) -> [f64; 3] {
        let pulse = |start: usize, len: usize, a: f64| {
            if (start..start + len).contains(&k) {
                a
            } else if (start + len..start + 2 * len).contains(&k) {
                -a
            } else {
                0.0
            }
        };
        [
            pulse(150, 60, 0.6),
            pulse(180, 40, -0.45),
            pulse(220, 30, 0.3),
        ]
    }

    #[test]
    fn every_preset_axis_is_the_labs_filter() {
        // Without rotation each axis of the 2-D and 3-D presets, and the 1-D preset on any
        // axis, is the lab's 1-D filter on that axis's readings (P0, Q, R are diagonal and F, H
        // block-diagonal, so the axes never mix). Biases differ per axis; damping on.
        let bias = [0.05, -0.03, 9.8];
        let reading = |k: usize| -> [f64; 3] { core::array::from_fn(|i| bias[i] + trip(k)[i]) };
        let n = 500;
        for (q, q_value) in [(SeedQ::Code, 0.1), (SeedQ::Text, 1.0)] {
            let lab: Vec<Vec<[f64; 6]>> = (0..3)
                .map(|i| {
                    let z: Vec<f64> = (0..n).map(|k| reading(k)[i]).collect();
                    lab_axis(&z, 100, 0.01, q_value, true)
                })
                .collect();
            let presets: [(SeedDims, &[usize]); 5] = [
                (SeedDims::One(Axis::X), &[0]),
                (SeedDims::One(Axis::Y), &[1]),
                (SeedDims::One(Axis::Z), &[2]),
                (SeedDims::Two, &[0, 1]),
                (SeedDims::Three, &[0, 1, 2]),
            ];
            for (dims, axes) in presets {
                let mut s = SeedSettings::<f64>::new(dims);
                s.q = q;
                s.damping = true;
                let mut seed = Seed::new(s);
                for k in 0..n {
                    seed.update(k as i64 * MS10, [0.0; 3], reading(k)).unwrap();
                    if k < 100 {
                        continue;
                    }
                    for (axis, lab) in lab.iter().enumerate() {
                        let what = format!("{dims:?} {q:?} axis {axis} reading {k}");
                        // Axes the preset does not estimate stay at zero.
                        let want = if axes.contains(&axis) {
                            lab[k - 100]
                        } else {
                            [0.0; 6]
                        };
                        assert_axis(&seed, axis, &want, &what);
                    }
                }
            }
        }
    }

    #[test]
    fn fixed_dt_replaces_the_measured_interval() {
        // The lab's scripts used dt = 0.01 s in F whatever the rate: at 200 Hz the preset
        // with `fixed_dt_s` is the lab's filter with dt = 0.01 over 200 calibration readings.
        let mut s = SeedSettings::<f64>::one_d_x();
        s.fixed_dt_s = Some(0.01);
        let mut seed = Seed::new(s);
        let z: Vec<f64> = (0..700).map(|k| 0.05 + trip(k / 2)[0]).collect();
        let lab = lab_axis(&z, 200, 0.01, 0.1, false);
        for (k, &ax) in z.iter().enumerate() {
            seed.update(k as i64 * MS10 / 2, [0.0; 3], [ax, 0.0, 9.8])
                .unwrap();
            if k >= 200 {
                assert_axis(&seed, 0, &lab[k - 200], &format!("reading {k}"));
            }
        }
    }

    #[test]
    fn two_d_and_three_d_undo_the_rotation_since_calibration() {
        // A gyro bias during calibration, then a turn at a constant rate about a fixed axis
        // (yaw for 2-D, a skew axis for 3-D), then the trip's accelerations: the body readings
        // are the start-frame specific force rotated by the true attitude, so once rotated
        // back the preset must be the lab's filter on the start-frame accelerations.
        let gyro_bias = Vector3::new(0.02, -0.01, 0.03);
        let g = Vector3::new(0.0, 0.0, 9.8);
        let lab: Vec<Vec<[f64; 6]>> = (0..3)
            .map(|i| {
                let z: Vec<f64> = (0..600_usize)
                    .map(|k| trip(k.saturating_sub(100))[i])
                    .collect();
                lab_axis(&z, 100, 0.01, 0.1, false)
            })
            .collect();
        let cases = [
            (SeedDims::Two, Vector3::z(), core::f64::consts::FRAC_PI_2, 2),
            (SeedDims::Three, Vector3::new(1.0, 2.0, 2.0) / 3.0, 1.2, 3),
        ];
        for (dims, axis, rate_rad_s, n_axes) in cases {
            let mut seed = Seed::new(SeedSettings::<f64>::new(dims));
            for k in 0..600_usize {
                // Turning for readings 120..220 (1 s); the trip's pushes start at reading 250.
                let turning = (120..220).contains(&k);
                let turned_s = (k.clamp(119, 219) - 119) as f64 * 0.01;
                let q_true = UnitQuaternion::from_scaled_axis(axis * rate_rad_s * turned_s);
                let f_start = g + Vector3::from(trip(k.saturating_sub(100)));
                let accel = q_true.inverse() * f_start;
                let gyro = gyro_bias
                    + if turning {
                        axis * rate_rad_s
                    } else {
                        Vector3::zeros()
                    };
                seed.update(k as i64 * MS10, gyro.into(), accel.into())
                    .unwrap();
                if k >= 100 {
                    for (i, lab) in lab.iter().enumerate().take(n_axes) {
                        let what = format!("{dims:?} axis {i} reading {k}");
                        assert_axis(&seed, i, &lab[k - 100], &what);
                    }
                }
            }
            assert!(seed.estimate().position_m[0].abs() > 0.05, "the trip moved");
        }
    }

    #[test]
    fn calibration_window_follows_calibration_s() {
        // 0.5 s at 100 Hz: readings 0..50 calibrate (the lab's `k < calibration`), and their
        // mean, not more, is the bias.
        let mut s = SeedSettings::<f64>::one_d_x();
        s.calibration_s = 0.5;
        let mut seed = Seed::new(s);
        for k in 0..60 {
            let e = seed
                .update(
                    k * MS10,
                    [0.0, 0.0, 0.001 * k as f64],
                    [0.01 * k as f64, 0.0, 9.8],
                )
                .unwrap();
            assert_eq!(e.calibrating, k < 50, "reading {k}");
            assert_eq!(seed.calibration().is_some(), k >= 50, "reading {k}");
        }
        let (a, g) = seed.calibration().unwrap();
        assert!((a[0] - 0.01 * 24.5).abs() < 1e-12, "{a:?}");
        assert!((g[2] - 0.001 * 24.5).abs() < 1e-12, "{g:?}");
        // No calibration window: nothing to average, the biases are zero and the first
        // reading already runs the filter.
        let mut s = SeedSettings::<f64>::one_d_x();
        s.calibration_s = 0.0;
        let mut seed = Seed::new(s);
        let e = seed.update(0, [0.0; 3], [0.5, 0.0, 9.8]).unwrap();
        assert!(!e.calibrating);
        assert_eq!(seed.calibration(), Some(([0.0; 3], [0.0; 3])));
        assert!(
            e.accel_mps2[0] > 0.0 && e.accel_mps2[0].is_finite(),
            "{e:?}"
        );
    }

    #[test]
    fn thresholds_are_strict_as_in_the_lab() {
        // The lab clamps `abs(z) < 0.1` and damps `abs(v) < 0.05`: a reading or a velocity
        // exactly at the threshold is kept.
        let mut seed = Seed::new(SeedSettings::<f64>::one_d_x());
        run(&mut seed, 101, |k| {
            ([0.0; 3], [if k == 100 { 0.1 } else { 0.0 }, 0.0, 9.8])
        });
        assert!(seed.estimate().accel_mps2[0] > 0.0);
        // With dt = 0 the update cannot change v (P starts diagonal), so damping alone acts.
        let mut s = SeedSettings::<f64>::one_d_x();
        s.damping = true;
        for (v0, v1) in [(0.05, 0.05), (0.04, 0.036), (-0.04, -0.036)] {
            let mut pva = Pva::<f64, 3, 1>::new();
            pva.kf
                .set_state(SVector::<f64, 3>::new(0.0, v0, 0.0))
                .unwrap();
            pva.step(0.0, SVector::<f64, 1>::new(0.0), &s).unwrap();
            assert!(
                (pva.axis(0)[1] - v1).abs() < 1e-15,
                "{v0} → {:?}",
                pva.axis(0)
            );
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let mut seed = Seed::new(SeedSettings::<f32>::one_d_x());
        seed.update(10, [0.0; 3], [0.0, 0.0, 9.8]).unwrap();
        assert_eq!(
            seed.update(11, [f32::NAN, 0.0, 0.0], [0.0; 3]),
            Err(EstimatorError::NonFinite)
        );
        assert_eq!(
            seed.update(5, [0.0; 3], [0.0; 3]),
            Err(EstimatorError::TimeBackwards {
                previous_ns: 10,
                t_ns: 5
            })
        );
    }
}
