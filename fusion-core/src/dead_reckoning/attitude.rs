//! Orientation sources for dead reckoning.
//!
//! The estimator hands its source the angular rate with the detector's gyro bias removed and
//! says whether the board is unaccelerated; a source trusts the accelerometer only then
//! (during a move, linear acceleration would tilt it, and every 0.1° of tilt error leaks
//! 0.017 m/s² of gravity into the horizontal).

use nalgebra::{UnitQuaternion, Vector3};

/// An orientation source for dead reckoning.
pub trait Attitude {
    /// Sets the orientation from a still accelerometer reading (m/s², body frame): roll and
    /// pitch from gravity, heading as the source defines it.
    fn level(&mut self, accel_mps2: [f32; 3]);
    /// Advances by `dt_s` with the bias-corrected angular rate (rad/s) and the specific force
    /// (m/s²), both body frame. `unaccelerated`: the estimator judges that the specific force
    /// is gravity alone, so it may correct the tilt.
    fn update(
        &mut self,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        dt_s: f32,
        unaccelerated: bool,
    );
    /// The orientation `q_nb`, rotating body vectors into ENU.
    fn q_nb(&self) -> UnitQuaternion<f32>;
    /// Corrects roll and pitch at once so that the still accelerometer reading (m/s², body
    /// frame) points up, keeping the heading: for when the estimator finds the tilt wrong.
    fn relevel(&mut self, accel_mps2: [f32; 3]);
    /// Takes back a rotation (body frame, rad) integrated from a gyro bias found wrong.
    fn unturn(&mut self, body_angle_rad: [f32; 3]);
}

/// Minimal rotation taking the measured up (the specific force at rest) to ENU +z.
fn levelling(accel_mps2: [f32; 3]) -> Option<UnitQuaternion<f32>> {
    UnitQuaternion::rotation_between(&Vector3::from(accel_mps2), &Vector3::z())
}

/// `q_nb` turned about a horizontal ENU axis (the smallest turn) so that the measured up
/// points to +z exactly.
fn relevelled(q_nb: UnitQuaternion<f32>, accel_mps2: [f32; 3]) -> UnitQuaternion<f32> {
    let up = q_nb * Vector3::from(accel_mps2);
    UnitQuaternion::rotation_between(&up, &Vector3::z()).map_or(q_nb, |r| r * q_nb)
}

/// The body rotation that undoes one by `body_angle_rad`.
fn unturned(body_angle_rad: [f32; 3]) -> UnitQuaternion<f32> {
    UnitQuaternion::from_scaled_axis(-Vector3::from(body_angle_rad))
}

/// Rotates `q_nb` about a horizontal ENU axis so that the measured up moves toward +z by
/// the fraction `k` of the error.
fn pull_tilt(q_nb: UnitQuaternion<f32>, accel_mps2: [f32; 3], k: f32) -> UnitQuaternion<f32> {
    let up = q_nb * Vector3::from(accel_mps2);
    let norm = up.norm();
    if norm > 0.0 {
        let err = (up / norm).cross(&Vector3::z());
        UnitQuaternion::from_scaled_axis(err * k) * q_nb
    } else {
        q_nb
    }
}

/// The project's AHRS ([`crate::ahrs`]) as the orientation source (the default): it sees the
/// accelerometer only while the board is unaccelerated (otherwise a zero vector, which it
/// ignores as free fall, and it integrates the gyro alone); its own bias estimate refines
/// what is left after the detector's bias.
impl Attitude for crate::ahrs::Ahrs {
    fn level(&mut self, accel_mps2: [f32; 3]) {
        if let Some(q) = levelling(accel_mps2) {
            self.set_quaternion(q);
        }
        self.set_gyro_bias_rad_s(Vector3::zeros());
    }

    fn update(
        &mut self,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        dt_s: f32,
        unaccelerated: bool,
    ) {
        let accel = if unaccelerated {
            Vector3::from(accel_mps2)
        } else {
            Vector3::zeros()
        };
        crate::ahrs::Ahrs::update(self, Vector3::from(gyro_rad_s), accel, None, dt_s);
    }

    fn q_nb(&self) -> UnitQuaternion<f32> {
        self.quaternion()
    }

    fn relevel(&mut self, accel_mps2: [f32; 3]) {
        self.set_quaternion(relevelled(self.quaternion(), accel_mps2));
    }

    fn unturn(&mut self, body_angle_rad: [f32; 3]) {
        self.set_quaternion(self.quaternion() * unturned(body_angle_rad));
    }
}

/// The gyroscope integrated, levelled by the accelerometer while unaccelerated (roll and
/// pitch only; the heading is the integrated one, starting at 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelledGyro {
    q_nb: UnitQuaternion<f32>,
    /// Rate at which an unaccelerated accelerometer pulls the tilt, 1/s.
    pub gain_per_s: f32,
}

impl Default for LevelledGyro {
    /// Level, heading 0, tilt time constant 2 s while unaccelerated.
    fn default() -> Self {
        Self {
            q_nb: UnitQuaternion::identity(),
            gain_per_s: 0.5,
        }
    }
}

impl Attitude for LevelledGyro {
    fn level(&mut self, accel_mps2: [f32; 3]) {
        if let Some(q) = levelling(accel_mps2) {
            self.q_nb = q;
        }
    }

    fn update(
        &mut self,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        dt_s: f32,
        unaccelerated: bool,
    ) {
        self.q_nb *= UnitQuaternion::from_scaled_axis(Vector3::from(gyro_rad_s) * dt_s);
        if unaccelerated {
            self.q_nb = pull_tilt(self.q_nb, accel_mps2, (self.gain_per_s * dt_s).min(1.0));
        }
        self.q_nb.renormalize();
    }

    fn q_nb(&self) -> UnitQuaternion<f32> {
        self.q_nb
    }

    fn relevel(&mut self, accel_mps2: [f32; 3]) {
        self.q_nb = relevelled(self.q_nb, accel_mps2);
    }

    fn unturn(&mut self, body_angle_rad: [f32; 3]) {
        self.q_nb *= unturned(body_angle_rad);
    }
}

/// For a board that slides on a plane (a table): the tilt is the plane's, taken from the
/// accelerometer while unaccelerated and held while it moves; the heading integrates the
/// rate about the vertical. Rocking then leaks gravity back and forth instead of leaving a
/// tilt error behind. On the lab's recordings the full integration does better (the boards
/// do tilt while pushed); this is here for rigs that really stay flat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar {
    tilt: UnitQuaternion<f32>,
    yaw_rad: f32,
    /// Rate at which an unaccelerated accelerometer pulls the tilt, 1/s.
    pub gain_per_s: f32,
}

impl Default for Planar {
    /// Level, heading 0, tilt time constant 2 s while unaccelerated.
    fn default() -> Self {
        Self {
            tilt: UnitQuaternion::identity(),
            yaw_rad: 0.0,
            gain_per_s: 0.5,
        }
    }
}

impl Attitude for Planar {
    fn level(&mut self, accel_mps2: [f32; 3]) {
        if let Some(q) = levelling(accel_mps2) {
            self.tilt = q;
        }
    }

    fn update(
        &mut self,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        dt_s: f32,
        unaccelerated: bool,
    ) {
        self.yaw_rad += (self.tilt * Vector3::from(gyro_rad_s)).z * dt_s;
        if unaccelerated {
            self.tilt = pull_tilt(self.tilt, accel_mps2, (self.gain_per_s * dt_s).min(1.0));
        }
    }

    fn q_nb(&self) -> UnitQuaternion<f32> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw_rad) * self.tilt
    }

    fn relevel(&mut self, accel_mps2: [f32; 3]) {
        self.tilt = relevelled(self.tilt, accel_mps2);
    }

    fn unturn(&mut self, body_angle_rad: [f32; 3]) {
        // Only the heading integrates the rate here.
        self.yaw_rad -= (self.tilt * Vector3::from(body_angle_rad)).z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::{Ahrs, AhrsSettings};

    fn tilted() -> [f32; 3] {
        // 10° about x: gravity seen on y and z.
        let a = 10f32.to_radians();
        [0.0, 9.80665 * a.sin(), 9.80665 * a.cos()]
    }

    fn check_source(mut s: impl Attitude) {
        s.level(tilted());
        let up = s.q_nb() * Vector3::from(tilted());
        assert!((up.normalize() - Vector3::z()).norm() < 1e-5, "{up}");
        // A turn about body z of 90° over 1 s while moving: the heading follows.
        for _ in 0..100 {
            s.update(
                [0.0, 0.0, core::f32::consts::FRAC_PI_2],
                tilted(),
                0.01,
                false,
            );
        }
        let x = s.q_nb() * Vector3::x();
        assert!(x.y > 0.95, "{x}");
        // Tilted a further 5° about body x by a wrong rate (on top of what the turn about
        // the tilted body z did): relevelling fixes the tilt and keeps the heading, up to
        // the tilt error squared over two that the smallest correcting turn moves it by.
        for _ in 0..10 {
            s.update([0.087_27, 0.0, 0.0], tilted(), 0.01, false);
        }
        let heading = s.q_nb() * Vector3::x();
        s.relevel(tilted());
        let up = s.q_nb() * Vector3::from(tilted());
        assert!((up.normalize() - Vector3::z()).norm() < 1e-5, "{up}");
        let x = s.q_nb() * Vector3::x();
        let h = |v: Vector3<f32>| v.y.atan2(v.x);
        assert!((h(x) - h(heading)).abs() < 0.03, "{x} {heading}");
    }

    #[test]
    fn every_source_levels_and_turns() {
        check_source(LevelledGyro::default());
        check_source(Planar::default());
        check_source(Ahrs::new(AhrsSettings::default()));
    }

    #[test]
    fn only_unaccelerated_samples_tilt_the_attitude() {
        let pushed = [0.5, 0.0, 9.80665];
        for unaccelerated in [false, true] {
            let mut g = LevelledGyro::default();
            let mut a = Ahrs::new(AhrsSettings::default());
            a.level([0.0, 0.0, 9.8]);
            for _ in 0..200 {
                g.update([0.0; 3], pushed, 0.01, unaccelerated);
                Attitude::update(&mut a, [0.0; 3], pushed, 0.01, unaccelerated);
            }
            for q in [g.q_nb(), a.q_nb()] {
                let tilt = q.angle();
                if unaccelerated {
                    assert!(tilt > 0.02, "{tilt}");
                } else {
                    assert!(tilt < 1e-6, "{tilt}");
                }
            }
        }
    }
}
