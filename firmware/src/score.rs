//! Scoring a run: where it ended, how far it went, and, with ground truth, how wrong it was.
//! [`crate::dead_reckoning::run`] scores its points with it ([`track`], [`truth_errors`]);
//! `reckon replay --json` prints the [`Score`].
//!
//! Without a magnetometer an estimate's heading is relative: x is the horizontal direction of
//! body x where the estimator started, not east. Ground truth is in ENU, so before comparing,
//! the truth is turned about z into the estimate's frame ([`TruthFrame`], [`Heading`]);
//! otherwise a board that starts facing north would be scored a metre off after a 1 m trip.

use host_sim::trace::{GroundTruth, TruthSample};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::dead_reckoning::Point;
use crate::estimate::{Estimate, Flags};

/// Distance between two points, m.
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|i| a[i] - b[i]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Distance travelled, m, over `(time ns, velocity m/s, at rest)` in time order: the
/// integral of the speed (trapezoidal), except between two samples at rest (zero-velocity
/// updates), where the board went nowhere. Summing the steps between positions would also
/// count every correction the filter makes to the position, and integrating the speed
/// through rests would add up its noise over a long still capture. A step longer than the
/// estimator's `max_gap_s` is a gap in the data, which the estimator does not move across,
/// and counts nothing either.
pub fn distance_travelled(samples: impl IntoIterator<Item = (i64, [f64; 3], bool)>) -> f64 {
    let max_gap_s = crate::dead_reckoning::max_gap_s();
    let mut total = 0.0;
    let mut prev: Option<(i64, f64, bool)> = None;
    for (t_ns, v, at_rest) in samples {
        let speed = dist(v, [0.0; 3]);
        if let Some((t0_ns, speed0, rest0)) = prev
            && !(rest0 && at_rest)
        {
            let dt_s = (t_ns - t0_ns).max(0) as f64 * 1e-9;
            if dt_s <= max_gap_s {
                total += 0.5 * (speed0 + speed) * dt_s;
            }
        }
        prev = Some((t_ns, speed, at_rest));
    }
    total
}

/// Where a run went, from its own positions (no truth needed).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Track {
    /// Points scored (one per row of the trace).
    pub samples: usize,
    /// From the first to the last point, s.
    pub duration_s: f64,
    /// Last position, m, in the estimator's frame (x: body x at the start, horizontal).
    pub final_position_m: [f64; 3],
    /// Distance of the last position from the first, m (the lab's back-at-start error).
    pub final_distance_m: f64,
    /// Largest distance from the first position, m (the lab's peak displacement).
    pub max_displacement_m: f64,
    /// Distance the estimate travelled, m ([`distance_travelled`]; summing the steps between
    /// positions gave 50 m for a simulated 4.9 m trip, forward).
    pub path_length_m: f64,
    /// Fraction of points with a zero-velocity update.
    pub stationary_fraction: f64,
}

/// Scores `points` (time order) on their own.
#[must_use]
pub fn track(points: &[Point]) -> Track {
    let first = points.first().copied().unwrap_or_default();
    let last = points.last().copied().unwrap_or_default();
    let still = points.iter().filter(|p| p.zero_velocity).count();
    Track {
        samples: points.len(),
        duration_s: (last.t_ns - first.t_ns) as f64 * 1e-9,
        final_position_m: last.position_m,
        final_distance_m: dist(last.position_m, first.position_m),
        max_displacement_m: points
            .iter()
            .map(|p| dist(p.position_m, first.position_m))
            .fold(0.0, f64::max),
        path_length_m: distance_travelled(
            points
                .iter()
                .map(|p| (p.t_ns, p.velocity_mps, p.zero_velocity)),
        ),
        stationary_fraction: still as f64 / points.len().max(1) as f64,
    }
}

/// What an estimate's yaw is measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Heading {
    /// From wherever the estimator started, which an IMU alone cannot know: its frame had
    /// this yaw, rad, at the start (0 when x is exactly body x then).
    Relative {
        /// The estimate's yaw at the start, rad ([`yaw_rad`]).
        start_yaw_rad: f64,
    },
    /// From east: a magnetometer heading is in use ([`Flags::MAG_IN_USE`]), the estimate is
    /// in ENU like the truth.
    East,
}

/// Heading of body x projected on the horizontal, rad, from +x towards +y, of `q_nb`.
#[must_use]
pub fn yaw_rad(q_nb: &UnitQuaternion<f64>) -> f64 {
    let x = q_nb * Vector3::x();
    x.y.atan2(x.x)
}

fn unit(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// Ground truth in an estimate's frame: positions from the truth's first row, and, for a
/// [`Heading::Relative`] estimate, turned about z so that the truth's heading at its first
/// row is the estimate's at the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthFrame {
    origin_m: Vector3<f64>,
    turn: UnitQuaternion<f64>,
}

impl TruthFrame {
    /// The frame of an estimate with `heading`, whose first row is truth row `first`.
    #[must_use]
    pub fn new(first: &TruthSample, heading: Heading) -> Self {
        let turn = match heading {
            Heading::Relative { start_yaw_rad } => UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                start_yaw_rad - yaw_rad(&unit(first.q_nb)),
            ),
            Heading::East => UnitQuaternion::identity(),
        };
        Self {
            origin_m: Vector3::from(first.position_m),
            turn,
        }
    }

    /// The true position at `t`, m, in the estimate's frame, from the start.
    #[must_use]
    pub fn position_m(&self, t: &TruthSample) -> [f64; 3] {
        (self.turn * (Vector3::from(t.position_m) - self.origin_m)).into()
    }

    /// The true attitude at `t` (body → the estimate's frame).
    #[must_use]
    pub fn attitude(&self, t: &TruthSample) -> UnitQuaternion<f64> {
        self.turn * unit(t.q_nb)
    }
}

/// One row's position error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowError {
    /// True position, m, in the estimate's frame ([`TruthFrame::position_m`]).
    pub true_position_m: [f64; 3],
    /// Estimated position from its first, m.
    pub position_m: [f64; 3],
    /// Distance the truth travelled so far, m.
    pub true_travelled_m: f64,
    /// Estimated minus true position, m.
    pub error_m: [f64; 3],
}

/// The position error of each of `positions` (m, the estimate's, from its first taken as the
/// start) against the truth row beside it (`truth`, one row per position), in `frame`.
pub fn row_errors<'a>(
    positions: impl IntoIterator<Item = [f64; 3]> + 'a,
    truth: &'a [TruthSample],
    frame: TruthFrame,
) -> impl Iterator<Item = RowError> + 'a {
    let mut e0 = None;
    let mut travelled = 0.0;
    let mut prev: Option<[f64; 3]> = None;
    positions.into_iter().zip(truth).map(move |(p, t)| {
        let e0 = *e0.get_or_insert(p);
        if let Some(q) = prev {
            travelled += dist(t.position_m, q);
        }
        prev = Some(t.position_m);
        let true_position_m = frame.position_m(t);
        let position_m: [f64; 3] = std::array::from_fn(|i| p[i] - e0[i]);
        RowError {
            true_position_m,
            position_m,
            true_travelled_m: travelled,
            error_m: std::array::from_fn(|i| position_m[i] - true_position_m[i]),
        }
    })
}

/// Errors against per-sample ground truth (simulated traces), in the estimate's frame
/// ([`TruthFrame`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TruthErrors {
    /// Rows scored (every row: the truth has one per trace row).
    pub matched: usize,
    /// True final position, m, from the true start, in the estimate's frame.
    pub true_final_position_m: [f64; 3],
    /// True path length, m.
    pub true_path_length_m: f64,
    /// Distance between estimated and true final positions, m.
    pub final_error_m: f64,
    /// Root-mean-square position error over the run, m.
    pub rms_error_m: f64,
    /// Largest position error, m.
    pub max_error_m: f64,
    /// Largest vertical position error, m.
    pub max_z_error_m: f64,
    /// Largest distance from the start in the truth, m.
    pub true_peak_displacement_m: f64,
    /// Error of the estimated largest distance from the start against the true one, as a
    /// fraction of the true one (0.01 = 1 %; 0 when the truth stays put).
    pub peak_displacement_error: f64,
    /// Final error as a percentage of the true distance travelled.
    pub final_error_percent_of_distance: Option<f64>,
    /// Angle of the rotation between estimated and true final attitude, degrees (the truth
    /// turned as its heading says: [`attitude_errors`]); `None` where the points scored carry
    /// no attitude ([`crate::dead_reckoning::run`]).
    pub final_attitude_error_deg: Option<f64>,
    /// Final angle-from-level error, degrees; `None` as the attitude error.
    pub final_tilt_error_deg: Option<f64>,
}

/// Errors of `points` against `truth` (one row per point, as `NAME.truth.csv` holds), both
/// from their first row, in the frame of an estimate with `heading`. `None` without rows.
#[must_use]
pub fn truth_errors(
    points: &[Point],
    truth: &[TruthSample],
    heading: Heading,
) -> Option<TruthErrors> {
    let frame = TruthFrame::new(truth.first()?, heading);
    let mut n = 0usize;
    let (mut sum_sq, mut max, mut max_z) = (0.0, 0.0_f64, 0.0_f64);
    let (mut true_peak, mut est_peak) = (0.0_f64, 0.0_f64);
    let mut last = None;
    for r in row_errors(points.iter().map(|p| p.position_m), truth, frame) {
        let err = dist(r.error_m, [0.0; 3]);
        sum_sq += err * err;
        max = max.max(err);
        max_z = max_z.max(r.error_m[2].abs());
        true_peak = true_peak.max(dist(r.true_position_m, [0.0; 3]));
        est_peak = est_peak.max(dist(r.position_m, [0.0; 3]));
        n += 1;
        last = Some((r, err));
    }
    let (r, final_error_m) = last?;
    let true_path = r.true_travelled_m;
    Some(TruthErrors {
        matched: n,
        true_final_position_m: r.true_position_m,
        true_path_length_m: true_path,
        final_error_m,
        rms_error_m: (sum_sq / n as f64).sqrt(),
        max_error_m: max,
        max_z_error_m: max_z,
        true_peak_displacement_m: true_peak,
        peak_displacement_error: if true_peak > 0.0 {
            (est_peak - true_peak) / true_peak
        } else {
            0.0
        },
        final_error_percent_of_distance: (true_path > 1e-6)
            .then(|| 100.0 * final_error_m / true_path),
        final_attitude_error_deg: None,
        final_tilt_error_deg: None,
    })
}

/// The final attitude and tilt errors, degrees, of `estimates` against `truth` (one row
/// each): the truth turned into the estimates' frame, whose heading is relative to the
/// first estimate's unless the magnetometer gave it ([`Flags::MAG_IN_USE`]). `None` without
/// rows.
#[must_use]
pub fn attitude_errors(estimates: &[Estimate], truth: &[TruthSample]) -> Option<(f64, f64)> {
    let (e0, e) = (estimates.first()?, estimates.last()?);
    let (t0, t) = (truth.first()?, truth.get(estimates.len() - 1)?);
    let heading = if e.flags.contains(Flags::MAG_IN_USE) {
        Heading::East
    } else {
        Heading::Relative {
            start_yaw_rad: yaw_rad(&unit(e0.q_nb.map(f64::from))),
        }
    };
    let q_true = TruthFrame::new(t0, heading).attitude(t);
    let q_est = e.q_nb.map(f64::from);
    let q = [q_true.w, q_true.i, q_true.j, q_true.k];
    let dot = (0..4).map(|i| q_est[i] * q[i]).sum::<f64>().abs().min(1.0);
    let true_tilt = f64::from(crate::estimate::tilt_deg(t.q_nb.map(|v| v as f32)));
    Some((
        (2.0 * dot.acos()).to_degrees(),
        f64::from(e.tilt_deg) - true_tilt,
    ))
}

/// The numbers `reckon replay --json` prints (one JSON object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// Where the run went.
    #[serde(flatten)]
    pub track: Track,
    /// Last roll, degrees.
    pub final_roll_deg: f64,
    /// Last pitch, degrees.
    pub final_pitch_deg: f64,
    /// Last yaw, degrees.
    pub final_yaw_deg: f64,
    /// Last angle from level, degrees.
    pub final_tilt_deg: f64,
    /// Errors against the per-sample truth, when the trace has `<name>.truth.csv`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthErrors>,
    /// Checks against the sidecar's stated ground truth (real recordings), when it has any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stated_truth: Option<StatedTruthErrors>,
}

/// Checks against the ground truth a real recording's sidecar states in words and numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatedTruthErrors {
    /// The path shape stated.
    pub path: Option<String>,
    /// For a recording that returns to its start: the final distance from it, m (the error).
    pub return_error_m: Option<f64>,
    /// For a stated distance: estimated largest displacement minus the one the path implies
    /// ([`stated_peak_m`]), m.
    pub displacement_error_m: Option<f64>,
    /// For a stated path length: estimated path length minus it, m.
    pub path_length_error_m: Option<f64>,
    /// For a stated tilt: final estimated tilt minus it, degrees.
    pub tilt_error_deg: Option<f64>,
    /// How sure the source of the truth is.
    pub confidence: Option<String>,
}

/// Scores a run: `track` and `truth_errors` as [`crate::dead_reckoning::run`] scored its
/// points, the attitude of `estimates` (one per point; against `truth` when given, the rows
/// `truth_errors` came from), and the sidecar's `stated` ground truth when given.
#[must_use]
pub fn score(
    track: Track,
    truth_errors: Option<TruthErrors>,
    estimates: &[Estimate],
    truth: Option<&[TruthSample]>,
    stated: Option<&GroundTruth>,
) -> Score {
    let last = estimates.last().copied().unwrap_or_default();
    let truth = truth_errors.map(|mut te| {
        if let Some((att, tilt)) = truth.and_then(|t| attitude_errors(estimates, t)) {
            te.final_attitude_error_deg = Some(att);
            te.final_tilt_error_deg = Some(tilt);
        }
        te
    });
    let mut s = Score {
        track,
        final_roll_deg: f64::from(last.roll_deg),
        final_pitch_deg: f64::from(last.pitch_deg),
        final_yaw_deg: f64::from(last.yaw_deg),
        final_tilt_deg: f64::from(last.tilt_deg),
        truth,
        stated_truth: None,
    };
    s.stated_truth = stated.map(|g| stated_errors(&s, g));
    s
}

/// The farthest a path of the stated shape gets from its start, m, from the sidecar's
/// `distance_m` (the leg or side): the leg itself for there-and-back, repeated and one-way
/// trips (and any other shape); the diagonal, √2 × the side, for a square; half of it for
/// the simulator's figure eight, which starts at the crossing and states its full length.
/// `None` without a stated distance.
#[must_use]
pub fn stated_peak_m(g: &GroundTruth) -> Option<f64> {
    let d = g.distance_m?;
    Some(match g.path.as_deref() {
        Some("square") => std::f64::consts::SQRT_2 * d,
        Some("figure_eight") => 0.5 * d,
        _ => d,
    })
}

fn stated_errors(s: &Score, g: &GroundTruth) -> StatedTruthErrors {
    let t = &s.track;
    StatedTruthErrors {
        path: g.path.clone(),
        return_error_m: (g.returns_to_start == Some(true)).then_some(t.final_distance_m),
        displacement_error_m: stated_peak_m(g).map(|d| t.max_displacement_m - d),
        path_length_error_m: g.distance_travelled_m.map(|d| t.path_length_m - d),
        tilt_error_deg: g.tilt_deg.map(|d| s.final_tilt_deg - d),
        confidence: g.confidence.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t_s: f64, x: f64, v: f64) -> Point {
        Point {
            t_ns: (t_s * 1e9) as i64,
            position_m: [x, 0.0, 0.0],
            velocity_mps: [v, 0.0, 0.0],
            ..Point::default()
        }
    }

    /// Truth 5 s into its clock, from (10, 2, 0), body x turned `yaw_deg` from east, moved
    /// `x` m along body x.
    fn truth(t_s: f64, x: f64, yaw_deg: f64) -> TruthSample {
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
        let p = turn * Vector3::new(x, 0.0, 0.0);
        TruthSample {
            t_ns: 5_000_000_000 + (t_s * 1e9) as i64,
            position_m: [10.0 + p.x, 2.0 + p.y, p.z],
            q_nb: [turn.w, turn.i, turn.j, turn.k],
            ..TruthSample::default()
        }
    }

    fn estimate(t_s: f64, yaw_deg: f64) -> Estimate {
        let h = yaw_deg.to_radians() / 2.0;
        Estimate {
            t_ns: (t_s * 1e9) as u64,
            q_nb: [h.cos() as f32, 0.0, 0.0, h.sin() as f32],
            yaw_deg: yaw_deg as f32,
            ..Estimate::default()
        }
    }

    /// Out 1 m and back to 0.1 m short, at 1 m/s slowing to 0.8 m/s on the way back.
    fn there_and_back() -> [Point; 3] {
        [
            point(0.0, 0.0, 1.0),
            point(1.0, 1.0, -1.0),
            point(2.0, 0.1, -0.8),
        ]
    }

    #[test]
    fn there_and_back_on_its_own() {
        let t = track(&there_and_back());
        assert_eq!(t.samples, 3);
        assert_eq!(t.duration_s, 2.0);
        assert!((t.final_distance_m - 0.1).abs() < 1e-12);
        assert!((t.max_displacement_m - 1.0).abs() < 1e-12);
        assert!((t.path_length_m - 1.9).abs() < 1e-12, "{}", t.path_length_m);
    }

    /// The truth went 1.2 m out and all the way back, facing `yaw_deg`; the estimate, whose
    /// heading is relative (0 at the start), is scored the same whichever way that was.
    #[test]
    fn truth_errors_do_not_depend_on_the_start_heading() {
        for yaw_deg in [0.0, 90.0, 200.0] {
            let t = [
                truth(0.0, 0.0, yaw_deg),
                truth(1.0, 1.2, yaw_deg),
                truth(2.0, 0.0, yaw_deg),
            ];
            let te = truth_errors(
                &there_and_back(),
                &t,
                Heading::Relative { start_yaw_rad: 0.0 },
            )
            .unwrap();
            assert_eq!(te.matched, 3);
            assert!((te.final_error_m - 0.1).abs() < 1e-9, "{yaw_deg}: {te:?}");
            assert!((te.max_error_m - 0.2).abs() < 1e-9, "{yaw_deg}: {te:?}");
            let rms = ((0.04 + 0.01) / 3.0_f64).sqrt();
            assert!((te.rms_error_m - rms).abs() < 1e-9, "{yaw_deg}: {te:?}");
            assert!((te.true_path_length_m - 2.4).abs() < 1e-9);
            assert!(te.true_final_position_m.iter().all(|v| v.abs() < 1e-9));
            assert!((te.true_peak_displacement_m - 1.2).abs() < 1e-9);
            assert!((te.peak_displacement_error + 1.0 / 6.0).abs() < 1e-9);
            assert!(te.max_z_error_m.abs() < 1e-12);

            // The estimates keep facing their start (yaw 0); so did the truth.
            let e = [estimate(0.0, 0.0), estimate(1.0, 0.0), estimate(2.0, 0.0)];
            let (att, tilt) = attitude_errors(&e, &t).unwrap();
            assert!(
                att.abs() < 1e-4 && tilt.abs() < 1e-4,
                "{yaw_deg}: {att} {tilt}"
            );
        }
    }

    /// An estimator whose frame started at yaw 30° (it turned before it navigated) is
    /// compared with the truth turned to that heading.
    #[test]
    fn the_truth_is_turned_to_the_estimators_start_heading() {
        let t = [truth(0.0, 0.0, 90.0), truth(1.0, 1.0, 90.0)];
        let p = [point(0.0, 0.0, 0.0), {
            let a = 30_f64.to_radians();
            Point {
                position_m: [a.cos(), a.sin(), 0.0],
                ..point(1.0, 0.0, 0.0)
            }
        }];
        let heading = Heading::Relative {
            start_yaw_rad: 30_f64.to_radians(),
        };
        let te = truth_errors(&p, &t, heading).unwrap();
        assert!(te.final_error_m < 1e-9, "{te:?}");
    }

    /// With a magnetometer heading the estimate is in ENU: a heading 10° off at the start is
    /// an error, not a frame to turn the truth into.
    #[test]
    fn a_magnetometer_heading_is_scored_against_east() {
        let t = [truth(0.0, 0.0, 0.0), truth(1.0, 0.0, 0.0)];
        let mut e = [estimate(0.0, 10.0), estimate(1.0, 10.0)];
        let (relative, _) = attitude_errors(&e, &t).unwrap();
        assert!(relative.abs() < 1e-4, "{relative}");
        for e in &mut e {
            e.flags.set(Flags::MAG_IN_USE, true);
        }
        let (absolute, _) = attitude_errors(&e, &t).unwrap();
        assert!((absolute - 10.0).abs() < 1e-3, "{absolute}");
    }

    #[test]
    fn the_score_takes_the_attitude_errors_from_the_estimates() {
        let p = there_and_back();
        let t = [
            truth(0.0, 0.0, 90.0),
            truth(1.0, 1.2, 90.0),
            truth(2.0, 0.0, 90.0),
        ];
        let te = truth_errors(&p, &t, Heading::Relative { start_yaw_rad: 0.0 });
        assert_eq!(te.unwrap().final_attitude_error_deg, None);
        let e = [estimate(0.0, 0.0), estimate(1.0, 0.0), estimate(2.0, 5.0)];
        let s = score(track(&p), te, &e, Some(&t), None);
        let te = s.truth.unwrap();
        assert!(
            (te.final_attitude_error_deg.unwrap() - 5.0).abs() < 1e-3,
            "{te:?}"
        );
        assert!(te.final_tilt_error_deg.unwrap().abs() < 1e-4);
        assert_eq!(s.final_yaw_deg, 5.0);
        assert!(s.stated_truth.is_none());
    }

    #[test]
    fn a_board_at_rest_travels_nowhere() {
        // Positions that jitter by a millimetre and a speed that is noise, as the filter's
        // are at rest: no distance travelled while at rest, and the second the board moves
        // at 0.5 m/s counts.
        let mut p: Vec<Point> = (0..100)
            .map(|k| Point {
                zero_velocity: true,
                ..point(0.01 * f64::from(k), 0.001 * f64::from(k % 2), 0.002)
            })
            .collect();
        let t = track(&p);
        assert_eq!(t.path_length_m, 0.0);
        assert_eq!(t.stationary_fraction, 1.0);
        assert!((t.max_displacement_m - 0.001).abs() < 1e-9);
        p.extend((100..201).map(|k| point(0.01 * f64::from(k), 0.0, 0.5)));
        let t = track(&p);
        assert!((t.path_length_m - 0.5).abs() < 5e-3, "{}", t.path_length_m);
    }

    #[test]
    fn a_gap_in_the_data_travels_nowhere() {
        // 0.5 m/s for a second, an hour without samples, 0.5 m/s for another second: 1 m.
        let mut p: Vec<Point> = (0..=100)
            .map(|k| point(0.01 * f64::from(k), 0.0, 0.5))
            .collect();
        p.extend((0..=100).map(|k| point(3601.0 + 0.01 * f64::from(k), 0.5, 0.5)));
        let t = track(&p);
        assert!((t.path_length_m - 1.0).abs() < 1e-6, "{}", t.path_length_m);
    }

    fn stated(points: &[Point], g: &GroundTruth) -> StatedTruthErrors {
        score(track(points), None, &[], None, Some(g))
            .stated_truth
            .unwrap()
    }

    #[test]
    fn stated_truth() {
        let p = [
            point(0.0, 0.0, 0.0),
            point(1.0, 1.8, 0.0),
            point(2.0, 0.3, 0.0),
        ];
        let g = GroundTruth {
            path: Some("there_and_back".into()),
            distance_m: Some(1.8288),
            returns_to_start: Some(true),
            ..GroundTruth::default()
        };
        let st = stated(&p, &g);
        assert!((st.return_error_m.unwrap() - 0.3).abs() < 1e-9);
        assert!((st.displacement_error_m.unwrap() + 0.0288).abs() < 1e-9);
        assert_eq!(st.tilt_error_deg, None);
    }

    /// A square's farthest point from its start is the opposite corner, not the side.
    #[test]
    fn a_square_is_scored_against_its_diagonal() {
        let side_m = 1.8288;
        let p = [
            point(0.0, 0.0, 0.0),
            point(1.0, side_m * std::f64::consts::SQRT_2 + 0.1, 0.0),
            point(2.0, 0.0, 0.0),
        ];
        let g = GroundTruth {
            path: Some("square".into()),
            distance_m: Some(side_m),
            ..GroundTruth::default()
        };
        let err = stated(&p, &g).displacement_error_m.unwrap();
        assert!((err - 0.1).abs() < 1e-9, "{err}");
    }

    /// The farthest a stated shape takes the board from its start: a square's diagonal, a
    /// figure-eight's half length, a there-and-back's distance.
    #[test]
    fn stated_peak_per_shape() {
        let g = |path: &str| GroundTruth {
            path: Some(path.into()),
            distance_m: Some(2.0),
            ..GroundTruth::default()
        };
        assert_eq!(stated_peak_m(&g("figure_eight")), Some(1.0));
        assert_eq!(stated_peak_m(&g("there_and_back")), Some(2.0));
        assert_eq!(
            stated_peak_m(&g("square")),
            Some(2.0 * std::f64::consts::SQRT_2)
        );
    }
}
