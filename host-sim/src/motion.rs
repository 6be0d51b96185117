//! Smooth, physically consistent trajectories: a sequence of segments (hold, move, rotate,
//! figure-eight) evaluated in closed form, so position, velocity, acceleration, attitude and
//! angular rate agree with each other exactly.
//!
//! Every move and rotation follows the same profile: a raised-cosine acceleration ramp
//! (`a = A·sin²(π t / T_r)`), a cruise at constant speed, and the mirrored deceleration.
//! Acceleration is continuous (it starts and ends at zero), so the specific force a real
//! accelerometer would see has no steps. Rotations are about a fixed body axis, so the body
//! angular rate is that axis times the profile's rate. A move may also [`Wobble`], as a hand
//! shakes what it pushes: a second rotation about another fixed axis, also in closed form.
//!
//! Frames: navigation frame ENU (x east, y north, z up); `q_nb` rotates body vectors into ENU.
//!
//! ```
//! use host_sim::motion::{Segment, Trajectory};
//! use nalgebra::Vector3;
//!
//! let t = Trajectory::builder()
//!     .hold(1.0)
//!     .move_to(Vector3::new(1.0, 0.0, 0.0), 4.0, 1.0)
//!     .hold(1.0)
//!     .build();
//! assert_eq!(t.duration_s(), 6.0);
//! let s = t.state(3.0); // halfway through the move, cruising
//! assert!((s.position_m.x - 0.5).abs() < 1e-12);
//! assert!((s.velocity_mps.x - 1.0 / 3.0).abs() < 1e-12);
//! ```

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use crate::trace::{G_MPS2, TruthSample};

/// The kinematic state of the board at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Position, m, ENU.
    pub position_m: Vector3<f64>,
    /// Velocity, m/s, ENU.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration, m/s², ENU (kinematic, without gravity).
    pub accel_mps2: Vector3<f64>,
    /// Attitude, body → ENU.
    pub q_nb: UnitQuaternion<f64>,
    /// Angular rate, rad/s, body frame.
    pub gyro_rad_s: Vector3<f64>,
}

impl State {
    /// Specific force in the body frame, m/s²: what an ideal accelerometer reads
    /// (`q_nb⁻¹ (a − g)` with `g = (0, 0, −9.80665)` in ENU), +9.81 on z when lying flat.
    #[must_use]
    pub fn specific_force_b(&self) -> Vector3<f64> {
        self.q_nb
            .inverse_transform_vector(&(self.accel_mps2 + Vector3::new(0.0, 0.0, G_MPS2)))
    }

    /// The ground-truth row for this state at time `t_ns`.
    #[must_use]
    pub fn truth(&self, t_ns: i64) -> TruthSample {
        let q = self.q_nb.quaternion();
        TruthSample {
            t_ns,
            position_m: self.position_m.into(),
            velocity_mps: self.velocity_mps.into(),
            q_nb: [q.w, q.i, q.j, q.k],
            gyro_rad_s: self.gyro_rad_s.into(),
            accel_mps2: self.specific_force_b().into(),
        }
    }
}

/// A smooth 0 → `distance` profile over `duration_s`: raised-cosine acceleration ramps of
/// `ramp_s` each, and a cruise between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// Total distance (m, or rad for a rotation).
    pub distance: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Length of each of the two ramps, s (at most half the duration).
    pub ramp_s: f64,
}

impl Profile {
    /// A profile reaching `distance` in `duration_s` with ramps of `ramp_s` (clamped to
    /// `[0, duration_s / 2]`; a zero ramp becomes half the duration).
    #[must_use]
    pub fn new(distance: f64, duration_s: f64, ramp_s: f64) -> Self {
        let half = duration_s / 2.0;
        let ramp_s = if ramp_s > 0.0 { ramp_s.min(half) } else { half };
        Self {
            distance,
            duration_s,
            ramp_s,
        }
    }

    /// A profile that covers `distance` cruising at `peak` with ramps of `ramp_s`; when the
    /// distance is too short to reach `peak`, it keeps the same peak acceleration and skips
    /// the cruise.
    #[must_use]
    pub fn with_peak(distance: f64, peak: f64, ramp_s: f64) -> Self {
        let d = distance.abs();
        if d == 0.0 {
            return Self::new(0.0, 0.0, 0.0);
        }
        if d >= peak * ramp_s {
            Self::new(distance, d / peak + ramp_s, ramp_s)
        } else {
            // Same peak acceleration A = 2·peak/T_r, no cruise: d = A·T_r'²/2.
            let a = 2.0 * peak / ramp_s;
            let ramp = (2.0 * d / a).sqrt();
            Self::new(distance, 2.0 * ramp, ramp)
        }
    }

    /// Cruise speed (distance per second).
    #[must_use]
    pub fn peak_rate(&self) -> f64 {
        if self.duration_s <= 0.0 {
            0.0
        } else {
            self.distance / (self.duration_s - self.ramp_s)
        }
    }

    /// Peak acceleration (distance per second²).
    #[must_use]
    pub fn peak_accel(&self) -> f64 {
        if self.ramp_s <= 0.0 {
            0.0
        } else {
            2.0 * self.peak_rate() / self.ramp_s
        }
    }

    /// `(s, ṡ, s̈)` at time `t` s from the start (clamped to the profile).
    #[must_use]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        if self.duration_s <= 0.0 {
            return (self.distance, 0.0, 0.0);
        }
        let t = t.clamp(0.0, self.duration_s);
        let tr = self.ramp_s;
        let v = self.peak_rate();
        let a = self.peak_accel();
        let ramp = |t: f64| {
            let w = 2.0 * PI / tr;
            let x = a * (t * t / 4.0 + (tr * tr / (8.0 * PI * PI)) * ((w * t).cos() - 1.0));
            let xd = a * (t / 2.0 - (tr / (4.0 * PI)) * (w * t).sin());
            let s = (PI * t / tr).sin();
            (x, xd, a * s * s)
        };
        if t <= tr {
            ramp(t)
        } else if t < self.duration_s - tr {
            (v * tr / 2.0 + v * (t - tr), v, 0.0)
        } else {
            let (x, xd, xdd) = ramp(self.duration_s - t);
            (self.distance - x, xd, -xdd)
        }
    }
}

/// What one segment of a trajectory does. Translation and rotation can happen together.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// Stay still.
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
    /// Move in a straight line and/or rotate about a fixed body axis, both finishing together.
    Move {
        /// Displacement, m, ENU.
        displacement_m: Vector3<f64>,
        /// Translation profile (distance = |displacement|).
        translation: Profile,
        /// Rotation axis, body frame (unit), and profile (distance = angle, rad).
        rotation: Option<(Vector3<f64>, Profile)>,
        /// A shake on top of the rotation, back to nothing at the end.
        wobble: Option<Wobble>,
    },
    /// A figure-eight (lemniscate of Gerono) in the x-y plane, starting and ending at the
    /// current point: `x = A sin φ`, `y = (B/2) sin 2φ`, φ from 0 to 2π·laps.
    FigureEight {
        /// Half-length along x, m.
        half_length_m: f64,
        /// Width along y, m.
        width_m: f64,
        /// Phase profile (distance = 2π·laps).
        phase: Profile,
    },
}

/// A hand's shake during a move of duration `T`: a rotation about the fixed body axis
/// `axis_b` by `δ(t) = A·sin²(π t / T)·sin(2π f t)`.
///
/// The envelope starts and ends with zero angle and zero rate, so the move ends where it
/// would without it; `f` puts rotation at the frequencies a 10 Hz poll cannot follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wobble {
    /// Axis, body frame (unit).
    pub axis_b: Vector3<f64>,
    /// Amplitude `A`, rad.
    pub amplitude_rad: f64,
    /// Frequency `f`, Hz.
    pub freq_hz: f64,
}

impl Wobble {
    /// `(δ, δ̇)` at `t` s into a move of `duration_s`, rad and rad/s.
    fn eval(&self, t: f64, duration_s: f64) -> (f64, f64) {
        if duration_s <= 0.0 {
            return (0.0, 0.0);
        }
        let t = t.clamp(0.0, duration_s);
        let (se, ce) = (PI * t / duration_s).sin_cos();
        let w = 2.0 * PI * self.freq_hz;
        let (sw, cw) = (w * t).sin_cos();
        let a = self.amplitude_rad;
        (
            a * se * se * sw,
            a * (2.0 * se * ce * (PI / duration_s) * sw + se * se * w * cw),
        )
    }
}

impl Segment {
    /// Duration, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::Hold { duration_s } => *duration_s,
            Self::Move {
                translation,
                rotation,
                ..
            } => rotation.map_or(translation.duration_s, |(_, r)| {
                r.duration_s.max(translation.duration_s)
            }),
            Self::FigureEight { phase, .. } => phase.duration_s,
        }
    }
}

/// A segment placed in time, with the state it starts from.
#[derive(Debug, Clone, PartialEq)]
struct Placed {
    start_s: f64,
    p0: Vector3<f64>,
    q0: UnitQuaternion<f64>,
    segment: Segment,
}

/// A whole trajectory: segments one after another from a start position and attitude.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    placed: Vec<Placed>,
    end: State,
    duration_s: f64,
}

impl Trajectory {
    /// Starts building a trajectory at the origin, lying flat (identity attitude).
    #[must_use]
    pub fn builder() -> TrajectoryBuilder {
        TrajectoryBuilder::new(Vector3::zeros(), UnitQuaternion::identity())
    }

    /// Total duration, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The segments in order.
    pub fn segments(&self) -> impl Iterator<Item = &Segment> {
        self.placed.iter().map(|p| &p.segment)
    }

    /// State at `t_s` seconds from the start; before 0 it is the start, after the end the end.
    #[must_use]
    pub fn state(&self, t_s: f64) -> State {
        if t_s >= self.duration_s || self.placed.is_empty() {
            return self.end;
        }
        let i = self
            .placed
            .partition_point(|p| p.start_s <= t_s)
            .saturating_sub(1);
        let p = &self.placed[i];
        eval_segment(p, (t_s - p.start_s).max(0.0))
    }

    /// Total path length, m (sampled at 1 ms, exact for straight moves).
    #[must_use]
    pub fn path_length_m(&self) -> f64 {
        let mut total = 0.0;
        for p in &self.placed {
            match &p.segment {
                Segment::Hold { .. } => {}
                Segment::Move { translation, .. } => total += translation.distance.abs(),
                Segment::FigureEight { .. } => {
                    let d = p.segment.duration_s();
                    let n = (d * 1000.0).ceil().max(1.0) as usize;
                    let mut prev = eval_segment(p, 0.0).position_m;
                    for k in 1..=n {
                        let now = eval_segment(p, d * k as f64 / n as f64).position_m;
                        total += (now - prev).norm();
                        prev = now;
                    }
                }
            }
        }
        total
    }

    /// The largest distance from the start position reached, m.
    #[must_use]
    pub fn max_excursion_m(&self) -> f64 {
        let p0 = self.state(0.0).position_m;
        let n = (self.duration_s * 100.0).ceil() as usize;
        (0..=n)
            .map(|k| (self.state(k as f64 / 100.0).position_m - p0).norm())
            .fold(0.0, f64::max)
    }
}

fn eval_segment(p: &Placed, t: f64) -> State {
    match &p.segment {
        Segment::Hold { .. } => State {
            position_m: p.p0,
            velocity_mps: Vector3::zeros(),
            accel_mps2: Vector3::zeros(),
            q_nb: p.q0,
            gyro_rad_s: Vector3::zeros(),
        },
        Segment::Move {
            displacement_m,
            translation,
            rotation,
            wobble,
        } => {
            let norm = displacement_m.norm();
            let dir = if norm > 0.0 {
                displacement_m / norm
            } else {
                Vector3::zeros()
            };
            let (s, sd, sdd) = translation.eval(t);
            let (q, w) = match rotation {
                Some((axis, prof)) => {
                    let (th, thd, _) = prof.eval(t);
                    let q = p.q0 * UnitQuaternion::from_scaled_axis(axis * th);
                    (q, axis * thd)
                }
                None => (p.q0, Vector3::zeros()),
            };
            // q = q_move·exp(u·δ): the body rate is the move's, seen from the shaken body,
            // plus u·δ̇.
            let (q, w) = match wobble {
                Some(wb) => {
                    let (d, dd) = wb.eval(t, p.segment.duration_s());
                    let shake = UnitQuaternion::from_scaled_axis(wb.axis_b * d);
                    (
                        q * shake,
                        shake.inverse_transform_vector(&w) + wb.axis_b * dd,
                    )
                }
                None => (q, w),
            };
            State {
                position_m: p.p0 + dir * s,
                velocity_mps: dir * sd,
                accel_mps2: dir * sdd,
                q_nb: q,
                gyro_rad_s: w,
            }
        }
        Segment::FigureEight {
            half_length_m: a,
            width_m: b,
            phase,
        } => {
            let (ph, phd, phdd) = phase.eval(t);
            let (sn, cs) = ph.sin_cos();
            let (s2, c2) = (2.0 * ph).sin_cos();
            let b2 = b / 2.0;
            let pos = Vector3::new(a * sn, b2 * s2, 0.0);
            let d1 = Vector3::new(a * cs, b * c2, 0.0);
            let d2 = Vector3::new(-a * sn, -2.0 * b * s2, 0.0);
            State {
                position_m: p.p0 + pos,
                velocity_mps: d1 * phd,
                accel_mps2: d2 * phd * phd + d1 * phdd,
                q_nb: p.q0,
                gyro_rad_s: Vector3::zeros(),
            }
        }
    }
}

/// Builds a [`Trajectory`] segment by segment, tracking where each one ends.
#[derive(Debug, Clone)]
pub struct TrajectoryBuilder {
    placed: Vec<Placed>,
    p: Vector3<f64>,
    q: UnitQuaternion<f64>,
    t: f64,
}

impl TrajectoryBuilder {
    /// Starts at position `p0_m` (ENU) and attitude `q0`.
    #[must_use]
    pub fn new(p0_m: Vector3<f64>, q0: UnitQuaternion<f64>) -> Self {
        Self {
            placed: Vec::new(),
            p: p0_m,
            q: q0,
            t: 0.0,
        }
    }

    /// Current end position, m.
    #[must_use]
    pub fn position_m(&self) -> Vector3<f64> {
        self.p
    }

    /// Current end attitude.
    #[must_use]
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.q
    }

    /// Appends any segment.
    #[must_use]
    pub fn push(mut self, segment: Segment) -> Self {
        let d = segment.duration_s();
        if d <= 0.0 {
            return self;
        }
        let placed = Placed {
            start_s: self.t,
            p0: self.p,
            q0: self.q,
            segment,
        };
        let end = eval_segment(&placed, d);
        self.p = end.position_m;
        self.q = end.q_nb;
        self.t += d;
        self.placed.push(placed);
        self
    }

    /// Stays still for `duration_s`.
    #[must_use]
    pub fn hold(self, duration_s: f64) -> Self {
        self.push(Segment::Hold { duration_s })
    }

    /// Moves in a straight line to `target_m` (ENU) in `duration_s`, ramps of `ramp_s`.
    #[must_use]
    pub fn move_to(self, target_m: Vector3<f64>, duration_s: f64, ramp_s: f64) -> Self {
        let d = target_m - self.p;
        self.push(Segment::Move {
            displacement_m: d,
            translation: Profile::new(d.norm(), duration_s, ramp_s),
            rotation: None,
            wobble: None,
        })
    }

    /// Moves by `displacement_m` cruising at `peak_mps` with ramps of `ramp_s`.
    #[must_use]
    pub fn move_by_at(self, displacement_m: Vector3<f64>, peak_mps: f64, ramp_s: f64) -> Self {
        self.push(Segment::Move {
            displacement_m,
            translation: Profile::with_peak(displacement_m.norm(), peak_mps, ramp_s),
            rotation: None,
            wobble: None,
        })
    }

    /// Rotates about the body axis `axis_b` by `angle_rad`, cruising at `peak_rad_s`.
    #[must_use]
    pub fn rotate_at(
        self,
        axis_b: Vector3<f64>,
        angle_rad: f64,
        peak_rad_s: f64,
        ramp_s: f64,
    ) -> Self {
        let prof = Profile::with_peak(angle_rad.abs(), peak_rad_s, ramp_s);
        let axis = axis_b.normalize() * angle_rad.signum();
        self.push(Segment::Move {
            displacement_m: Vector3::zeros(),
            translation: Profile::new(0.0, prof.duration_s, 0.0),
            rotation: Some((axis, prof)),
            wobble: None,
        })
    }

    /// Moves to `target_m` and turns to attitude `target_q` together in `duration_s`
    /// (the shortest rotation, about a fixed body axis).
    #[must_use]
    pub fn move_and_rotate_to(
        self,
        target_m: Vector3<f64>,
        target_q: UnitQuaternion<f64>,
        duration_s: f64,
        ramp_s: f64,
    ) -> Self {
        let d = target_m - self.p;
        let rel = self.q.inverse() * target_q;
        let rotation = rel
            .axis_angle()
            .map(|(axis, angle)| (axis.into_inner(), Profile::new(angle, duration_s, ramp_s)));
        self.push(Segment::Move {
            displacement_m: d,
            translation: Profile::new(d.norm(), duration_s, ramp_s),
            rotation,
            wobble: None,
        })
    }

    /// Shakes the last segment, if it is a move, by `wobble` (its end is unchanged).
    #[must_use]
    pub fn wobble(mut self, wobble: Wobble) -> Self {
        if let Some(Placed {
            segment: Segment::Move { wobble: w, .. },
            ..
        }) = self.placed.last_mut()
        {
            *w = Some(Wobble {
                axis_b: wobble.axis_b.normalize(),
                ..wobble
            });
        }
        self
    }

    /// Runs `laps` figure-eights from the current point.
    #[must_use]
    pub fn figure_eight(
        self,
        half_length_m: f64,
        width_m: f64,
        laps: u32,
        duration_s: f64,
        ramp_s: f64,
    ) -> Self {
        self.push(Segment::FigureEight {
            half_length_m,
            width_m,
            phase: Profile::new(2.0 * PI * f64::from(laps), duration_s, ramp_s),
        })
    }

    /// Duration so far, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.t
    }

    /// Finishes the trajectory.
    #[must_use]
    pub fn build(self) -> Trajectory {
        let end = State {
            position_m: self.p,
            velocity_mps: Vector3::zeros(),
            accel_mps2: Vector3::zeros(),
            q_nb: self.q,
            gyro_rad_s: Vector3::zeros(),
        };
        Trajectory {
            placed: self.placed,
            end,
            duration_s: self.t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_is_continuous_and_reaches_distance() {
        let p = Profile::new(2.0, 5.0, 1.0);
        assert_eq!(p.eval(5.0).0, 2.0);
        assert_eq!(p.eval(0.0), (0.0, 0.0, 0.0));
        for &t in &[1.0, 4.0] {
            let (a, b) = (p.eval(t - 1e-9), p.eval(t + 1e-9));
            assert!((a.0 - b.0).abs() < 1e-8 && (a.1 - b.1).abs() < 1e-8);
            assert!((a.2 - b.2).abs() < 1e-6, "accel jumps at {t}: {a:?} {b:?}");
        }
        // Peak speed D / (T − T_r) and peak accel 2·v/T_r.
        assert!((p.eval(2.5).1 - 0.5).abs() < 1e-12);
        assert!((p.eval(0.5).2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn short_moves_keep_peak_acceleration() {
        let p = Profile::with_peak(0.3048, 1.0, 0.8);
        assert!((p.peak_accel() - 2.5).abs() < 1e-12);
        assert!(p.peak_rate() < 1.0);
        assert!((p.eval(p.duration_s).0 - 0.3048).abs() < 1e-15);
    }
}
