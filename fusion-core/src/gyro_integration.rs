//! Gyro-only attitude: the lab's per-axis Euler-rate integration, for comparison, and proper
//! quaternion integration of body rates.
//!
//! The gyro measures body rates `ω = (p, q, r)`. Integrating each one into "its" Euler angle
//! ([`LabEulerIntegrator`], `roll += p dt`, `pitch += q dt`, `yaw += r dt`) is what the lab
//! did; it is exact only for rotations about a single axis starting level, and wrong as soon
//! as the board is tilted and turned (a turn about body z while pitched is not a change of
//! yaw alone). [`QuaternionIntegrator`] integrates the rotation itself,
//! `q ← q ⊗ exp(ω dt / 2)`, which is exact for a rate that is constant over each step and has
//! no singularity at ±90° pitch.
//!
//! Both drift with the gyro bias; neither can tell where level is. `f32` throughout.
//!
//! ```
//! use fusion_core::gyro_integration::{LabEulerIntegrator, QuaternionIntegrator};
//! use nalgebra::Vector3;
//!
//! // A quarter turn about body z in one second, at 100 Hz.
//! let rate = Vector3::new(0.0, 0.0, core::f32::consts::FRAC_PI_2);
//! let mut lab = LabEulerIntegrator::default();
//! let mut quat = QuaternionIntegrator::default();
//! for _ in 0..100 {
//!     lab.update(&rate, 0.01);
//!     quat.update(&rate, 0.01);
//! }
//! assert!((lab.angles().yaw_rad.to_degrees() - 90.0).abs() < 1e-3);
//! assert!((quat.euler().yaw_rad.to_degrees() - 90.0).abs() < 1e-3);
//! ```

use nalgebra::{UnitQuaternion, Vector3};

use crate::convention::{Euler, wrap_pi};
use crate::dead_reckoning::elapsed_ns;

/// The lab's integrator: each body rate added to one Euler angle, each angle wrapped to
/// `[−180°, 180°)` (rad here).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LabEulerIntegrator {
    angles: Euler,
}

impl LabEulerIntegrator {
    /// Starts from the given angles.
    #[must_use]
    pub fn new(start: Euler) -> Self {
        Self { angles: start }
    }

    /// `angle_i ← wrap(angle_i + ω_i dt)` for roll (x), pitch (y) and yaw (z).
    pub fn update(&mut self, gyro_rad_s: &Vector3<f32>, dt_s: f32) -> Euler {
        let a = &mut self.angles;
        a.roll_rad = wrap_pi(a.roll_rad + gyro_rad_s.x * dt_s);
        a.pitch_rad = wrap_pi(a.pitch_rad + gyro_rad_s.y * dt_s);
        a.yaw_rad = wrap_pi(a.yaw_rad + gyro_rad_s.z * dt_s);
        self.angles
    }

    /// The current angles, rad. Note that "pitch" here is just the integral of the y rate
    /// and may leave [−90°, 90°].
    #[must_use]
    pub fn angles(&self) -> Euler {
        self.angles
    }
}

/// `q ⊗ exp(ω dt / 2)`: one exact step for a rate constant over `dt_s`, rad/s and s.
#[must_use]
pub fn integrate_body_rate(
    q_nb: &UnitQuaternion<f32>,
    gyro_rad_s: &Vector3<f32>,
    dt_s: f32,
) -> UnitQuaternion<f32> {
    let step = UnitQuaternion::from_scaled_axis(gyro_rad_s * dt_s);
    // Renormalising each step keeps rounding from growing the norm over long runs.
    UnitQuaternion::new_normalize(*(q_nb * step).quaternion())
}

/// Gyro-only attitude by quaternion integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuaternionIntegrator {
    q_nb: UnitQuaternion<f32>,
}

impl Default for QuaternionIntegrator {
    /// Starts level, facing east (identity).
    fn default() -> Self {
        Self::new(UnitQuaternion::identity())
    }
}

impl QuaternionIntegrator {
    /// Starts from the attitude `q_nb`.
    #[must_use]
    pub fn new(q_nb: UnitQuaternion<f32>) -> Self {
        Self { q_nb }
    }

    /// One step with body rates, rad/s, over `dt_s` seconds. Non-finite input is ignored.
    pub fn update(&mut self, gyro_rad_s: &Vector3<f32>, dt_s: f32) -> UnitQuaternion<f32> {
        if gyro_rad_s.iter().all(|c| c.is_finite()) && dt_s.is_finite() {
            self.q_nb = integrate_body_rate(&self.q_nb, gyro_rad_s, dt_s);
        }
        self.q_nb
    }

    /// The attitude `q_nb`.
    #[must_use]
    pub fn quaternion(&self) -> UnitQuaternion<f32> {
        self.q_nb
    }

    /// The attitude as Euler angles, rad.
    #[must_use]
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.q_nb)
    }
}

/// The lab's gyro calibration: the mean rate over the first `window_s` of a run, while the
/// board sits still, to be subtracted from every rate after (a part's turn-on bias is up to
/// ±5 °/s, which integrated alone is degrees within a second).
///
/// Until the window has passed, [`StartBias::update`] returns the mean so far, so an
/// integration can start at once; the deviations of the first rates from a running mean
/// stay at the noise's level.
///
/// ```
/// use fusion_core::gyro_integration::StartBias;
/// use nalgebra::Vector3;
///
/// let mut bias = StartBias::new(1.0);
/// for k in 0..300 {
///     // 2 °/s of bias on z; the board turns about x after the first second.
///     let turn = if k >= 100 { 0.5 } else { 0.0 };
///     bias.update(k * 10_000_000, &Vector3::new(turn, 0.0, 0.035)); // 100 Hz
/// }
/// assert!((bias.bias_rad_s() - Vector3::new(0.0, 0.0, 0.035)).norm() < 1e-6);
/// assert!(bias.done());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartBias {
    window_s: f32,
    start_ns: Option<i64>,
    sum: Vector3<f32>,
    n: u32,
    done: bool,
}

impl StartBias {
    /// Averages the rates over the first `window_s` seconds.
    #[must_use]
    pub fn new(window_s: f32) -> Self {
        Self {
            window_s,
            start_ns: None,
            sum: Vector3::zeros(),
            n: 0,
            done: false,
        }
    }

    /// Feeds the rate (rad/s) measured at `t_ns` and returns the bias to subtract from it.
    /// A time before the first sample's counts as the first's.
    pub fn update(&mut self, t_ns: i64, gyro_rad_s: &Vector3<f32>) -> Vector3<f32> {
        let start = *self.start_ns.get_or_insert(t_ns);
        let elapsed_s = elapsed_ns(start, t_ns).unwrap_or(0) as f32 * 1e-9;
        if !self.done && elapsed_s < self.window_s {
            self.sum += gyro_rad_s;
            self.n += 1;
        } else {
            self.done = true;
        }
        self.bias_rad_s()
    }

    /// The mean rate so far (zero before the first sample), rad/s.
    #[must_use]
    pub fn bias_rad_s(&self) -> Vector3<f32> {
        if self.n == 0 {
            Vector3::zeros()
        } else {
            self.sum / self.n as f32
        }
    }

    /// Whether the window has passed (the bias is fixed from here on).
    #[must_use]
    pub fn done(&self) -> bool {
        self.done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lab_integrator_wraps_to_plus_minus_180() {
        let mut lab = LabEulerIntegrator::default();
        let rate = Vector3::new(1.0_f32.to_radians() * 100.0, 0.0, -200.0_f32.to_radians());
        // 2 s: roll 200° -> -160°, yaw -400° -> -40°.
        for _ in 0..200 {
            lab.update(&rate, 0.01);
        }
        let [r, _, y] = lab.angles().to_degrees();
        assert!((r + 160.0).abs() < 0.01, "{r}");
        assert!((y + 40.0).abs() < 0.01, "{y}");
    }

    /// A quarter turn about body y, then one about body z: the quaternion matches the
    /// composed rotation, the lab's per-axis angles do not.
    #[test]
    fn quaternion_integration_matches_composed_rotations_lab_does_not() {
        let mut quat = QuaternionIntegrator::default();
        let mut lab = LabEulerIntegrator::default();
        let quarter = core::f32::consts::FRAC_PI_2;
        for _ in 0..1000 {
            quat.update(&Vector3::new(0.0, quarter, 0.0), 0.001);
            lab.update(&Vector3::new(0.0, quarter, 0.0), 0.001);
        }
        for _ in 0..1000 {
            quat.update(&Vector3::new(0.0, 0.0, quarter), 0.001);
            lab.update(&Vector3::new(0.0, 0.0, quarter), 0.001);
        }
        let expected = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), quarter)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), quarter);
        assert!(quat.quaternion().angle_to(&expected) < 1e-4);
        let lab_q = lab.angles().to_quaternion();
        assert!(
            lab_q.angle_to(&expected) > 1.0,
            "the lab's angles are far off"
        );
        assert!((quat.quaternion().norm() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_constant_rate_about_a_tilted_axis_is_exact() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let rate = axis * 0.7;
        let mut quat = QuaternionIntegrator::default();
        for _ in 0..500 {
            quat.update(&rate, 0.02);
        }
        let expected = UnitQuaternion::from_scaled_axis(axis * 0.7 * 10.0);
        assert!(quat.quaternion().angle_to(&expected) < 1e-4);
        quat.update(&Vector3::new(f32::NAN, 0.0, 0.0), 0.02);
        assert!(quat.quaternion().angle_to(&expected) < 1e-4);
    }
}
