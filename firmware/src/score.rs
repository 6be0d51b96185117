//! Scoring a run of estimates: where it ended, how far it went, and, with ground truth, how
//! wrong it was. What `reckon replay --json` prints.

use host_sim::trace::{GroundTruth, TruthSample};
use serde::Serialize;

use crate::estimate::Estimate;

/// Distance between two points, m.
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|i| a[i] - b[i]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

fn f64s(v: [f32; 3]) -> [f64; 3] {
    v.map(f64::from)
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

/// The numbers `reckon replay --json` prints (one JSON object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// Estimates scored (one per IMU sample).
    pub samples: usize,
    /// From the first to the last estimate, s.
    pub duration_s: f64,
    /// Last position, m, ENU.
    pub final_position_m: [f64; 3],
    /// Distance of the last position from the first, m.
    pub final_distance_m: f64,
    /// Largest distance from the first position, m.
    pub max_displacement_m: f64,
    /// Distance the estimate travelled, m ([`distance_travelled`]; summing the steps between
    /// positions gave 50 m for a simulated 4.9 m trip, forward).
    pub path_length_m: f64,
    /// Last roll, degrees.
    pub final_roll_deg: f64,
    /// Last pitch, degrees.
    pub final_pitch_deg: f64,
    /// Last yaw, degrees.
    pub final_yaw_deg: f64,
    /// Last angle from level, degrees.
    pub final_tilt_deg: f64,
    /// Fraction of estimates with the zero-velocity detector saying still.
    pub stationary_fraction: f64,
    /// Errors against the per-sample truth, when the trace has `<name>.truth.csv`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthErrors>,
    /// Checks against the sidecar's stated ground truth (real recordings), when it has any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stated_truth: Option<StatedTruthErrors>,
}

/// Errors against per-sample ground truth (simulated traces).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthErrors {
    /// Estimates matched to a truth row with the same timestamp.
    pub matched: usize,
    /// True final position, m, ENU (from the true start).
    pub true_final_position_m: [f64; 3],
    /// True path length, m.
    pub true_path_length_m: f64,
    /// Distance between estimated and true final positions, m.
    pub final_error_m: f64,
    /// Root-mean-square position error over the run, m.
    pub rms_error_m: f64,
    /// Largest position error, m.
    pub max_error_m: f64,
    /// Final error as a percentage of the true distance travelled.
    pub final_error_percent_of_distance: Option<f64>,
    /// Angle of the rotation between estimated and true final attitude, degrees.
    pub final_attitude_error_deg: f64,
    /// Final angle-from-level error, degrees.
    pub final_tilt_error_deg: f64,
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

/// Scores `estimates` (time order), against `truth` (same timestamps) and the sidecar's
/// `stated` ground truth when given.
#[must_use]
pub fn score(
    estimates: &[Estimate],
    truth: Option<&[TruthSample]>,
    stated: Option<&GroundTruth>,
) -> Score {
    let first = estimates.first().copied().unwrap_or_default();
    let last = estimates.last().copied().unwrap_or_default();
    let p0 = f64s(first.position_m);
    let mut max_displacement_m = 0.0_f64;
    let mut still = 0usize;
    for e in estimates {
        max_displacement_m = max_displacement_m.max(dist(f64s(e.position_m), p0));
        still += usize::from(e.stationary());
    }
    let path_length_m = distance_travelled(estimates.iter().map(|e| {
        let t_ns = i64::try_from(e.t_ns).unwrap_or(i64::MAX);
        (t_ns, f64s(e.velocity_mps), e.stationary())
    }));
    let final_position_m = f64s(last.position_m);
    let mut s = Score {
        samples: estimates.len(),
        duration_s: (last.t_ns.saturating_sub(first.t_ns)) as f64 * 1e-9,
        final_position_m,
        final_distance_m: dist(final_position_m, p0),
        max_displacement_m,
        path_length_m,
        final_roll_deg: f64::from(last.roll_deg),
        final_pitch_deg: f64::from(last.pitch_deg),
        final_yaw_deg: f64::from(last.yaw_deg),
        final_tilt_deg: f64::from(last.tilt_deg),
        stationary_fraction: still as f64 / estimates.len().max(1) as f64,
        truth: None,
        stated_truth: None,
    };
    s.truth = truth.and_then(|t| truth_errors(estimates, t));
    s.stated_truth = stated.map(|g| stated_errors(&s, g));
    s
}

/// Pairs each estimate with the truth row of the same timestamp (both in time order).
/// `reckon replay` has refused a truth file with a row at another time
/// ([`crate::dead_reckoning::check_truth_times`]), so there every estimate has its row.
pub fn matched<'a>(
    estimates: &'a [Estimate],
    truth: &'a [TruthSample],
) -> impl Iterator<Item = (&'a Estimate, &'a TruthSample)> + 'a {
    let t0 = truth.first().map_or(0, |t| t.t_ns);
    let mut j = 0;
    estimates.iter().filter_map(move |e| {
        let want = t0 + e.t_ns as i64;
        while j < truth.len() && truth[j].t_ns < want {
            j += 1;
        }
        (j < truth.len() && truth[j].t_ns == want).then(|| (e, &truth[j]))
    })
}

fn truth_errors(estimates: &[Estimate], truth: &[TruthSample]) -> Option<TruthErrors> {
    let t_first = truth.first()?;
    let origin = t_first.position_m;
    let mut n = 0usize;
    let mut sum_sq = 0.0;
    let mut max_error_m = 0.0_f64;
    let mut last_pair = None;
    let mut true_path = 0.0;
    let mut prev_true = [0.0; 3];
    for (e, t) in matched(estimates, truth) {
        let p_true: [f64; 3] = std::array::from_fn(|i| t.position_m[i] - origin[i]);
        let err = dist(f64s(e.position_m), p_true);
        sum_sq += err * err;
        max_error_m = max_error_m.max(err);
        true_path += dist(p_true, prev_true);
        prev_true = p_true;
        n += 1;
        last_pair = Some((*e, *t, p_true, err));
    }
    let (e, t, p_true, final_error_m) = last_pair?;
    let q_est = e.q_nb.map(f64::from);
    let dot = (0..4)
        .map(|i| q_est[i] * t.q_nb[i])
        .sum::<f64>()
        .abs()
        .min(1.0);
    let true_tilt = f64::from(crate::estimate::tilt_deg(t.q_nb.map(|v| v as f32)));
    Some(TruthErrors {
        matched: n,
        true_final_position_m: p_true,
        true_path_length_m: true_path,
        final_error_m,
        rms_error_m: (sum_sq / n as f64).sqrt(),
        max_error_m,
        final_error_percent_of_distance: (true_path > 1e-6)
            .then(|| 100.0 * final_error_m / true_path),
        final_attitude_error_deg: (2.0 * dot.acos()).to_degrees(),
        final_tilt_error_deg: f64::from(e.tilt_deg) - true_tilt,
    })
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
    StatedTruthErrors {
        path: g.path.clone(),
        return_error_m: (g.returns_to_start == Some(true)).then_some(s.final_distance_m),
        displacement_error_m: stated_peak_m(g).map(|d| s.max_displacement_m - d),
        path_length_error_m: g.distance_travelled_m.map(|d| s.path_length_m - d),
        tilt_error_deg: g.tilt_deg.map(|d| s.final_tilt_deg - d),
        confidence: g.confidence.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Flags;

    fn est(t_s: f64, x: f32) -> Estimate {
        est_v(t_s, x, 0.0)
    }

    fn est_v(t_s: f64, x: f32, v: f32) -> Estimate {
        Estimate {
            t_ns: (t_s * 1e9) as u64,
            q_nb: [1.0, 0.0, 0.0, 0.0],
            position_m: [x, 0.0, 0.0],
            velocity_mps: [v, 0.0, 0.0],
            ..Estimate::default()
        }
    }

    fn truth(t_s: f64, x: f64) -> TruthSample {
        TruthSample {
            t_ns: 5_000_000_000 + (t_s * 1e9) as i64,
            position_m: [10.0 + x, 2.0, 0.0],
            q_nb: [1.0, 0.0, 0.0, 0.0],
            ..TruthSample::default()
        }
    }

    #[test]
    fn there_and_back() {
        // Out 1 m and back to 0.1 m short, at 1 m/s slowing to 0.8 m/s on the way back.
        let e = [
            est_v(0.0, 0.0, 1.0),
            est_v(1.0, 1.0, -1.0),
            est_v(2.0, 0.1, -0.8),
        ];
        let s = score(&e, None, None);
        assert_eq!(s.samples, 3);
        assert_eq!(s.duration_s, 2.0);
        assert!((s.final_distance_m - 0.1).abs() < 1e-6);
        assert!((s.max_displacement_m - 1.0).abs() < 1e-6);
        assert!((s.path_length_m - 1.9).abs() < 1e-6, "{}", s.path_length_m);
        assert!(s.truth.is_none());

        let t = [truth(0.0, 0.0), truth(1.0, 1.2), truth(2.0, 0.0)];
        let s = score(&e, Some(&t), None);
        let te = s.truth.unwrap();
        assert_eq!(te.matched, 3);
        assert!((te.final_error_m - 0.1).abs() < 1e-6);
        assert!((te.max_error_m - 0.2).abs() < 1e-6);
        assert!((te.true_path_length_m - 2.4).abs() < 1e-9);
        assert!((te.rms_error_m - ((0.04 + 0.01) / 3.0_f64).sqrt()).abs() < 1e-6);
        assert!(te.final_attitude_error_deg.abs() < 1e-6);
    }

    #[test]
    fn a_board_at_rest_travels_nowhere() {
        // Positions that jitter by a millimetre and a speed that is noise, as the filter's
        // are at rest: no distance travelled while at rest, and the second the board moves
        // at 0.5 m/s counts.
        let mut e: Vec<Estimate> = (0..100)
            .map(|k| {
                let mut e = est_v(0.01 * f64::from(k), 0.001 * (k % 2) as f32, 0.002);
                e.flags.set(Flags::STATIONARY, true);
                e
            })
            .collect();
        let s = score(&e, None, None);
        assert_eq!(s.path_length_m, 0.0);
        assert!((s.max_displacement_m - 0.001).abs() < 1e-6);
        e.extend((100..201).map(|k| est_v(0.01 * f64::from(k), 0.0, 0.5)));
        let s = score(&e, None, None);
        assert!((s.path_length_m - 0.5).abs() < 5e-3, "{}", s.path_length_m);
    }

    #[test]
    fn a_gap_in_the_data_travels_nowhere() {
        // 0.5 m/s for a second, an hour without samples, 0.5 m/s for another second: 1 m.
        let mut e: Vec<Estimate> = (0..=100)
            .map(|k| est_v(0.01 * f64::from(k), 0.0, 0.5))
            .collect();
        e.extend((0..=100).map(|k| est_v(3601.0 + 0.01 * f64::from(k), 0.5, 0.5)));
        let s = score(&e, None, None);
        assert!((s.path_length_m - 1.0).abs() < 1e-6, "{}", s.path_length_m);
    }

    #[test]
    fn stated_truth() {
        let e = [est(0.0, 0.0), est(1.0, 1.8), est(2.0, 0.3)];
        let g = GroundTruth {
            path: Some("there_and_back".into()),
            distance_m: Some(1.8288),
            returns_to_start: Some(true),
            ..GroundTruth::default()
        };
        let st = score(&e, None, Some(&g)).stated_truth.unwrap();
        assert!((st.return_error_m.unwrap() - 0.3).abs() < 1e-6);
        assert!((st.displacement_error_m.unwrap() + 0.0288).abs() < 1e-6);
        assert_eq!(st.tilt_error_deg, None);
    }

    /// A square's farthest point from its start is the opposite corner, not the side.
    #[test]
    fn a_square_is_scored_against_its_diagonal() {
        let side_m = 1.8288_f32;
        let e = [
            est(0.0, 0.0),
            est(1.0, side_m * std::f32::consts::SQRT_2 + 0.1),
            est(2.0, 0.0),
        ];
        let g = GroundTruth {
            path: Some("square".into()),
            distance_m: Some(f64::from(side_m)),
            ..GroundTruth::default()
        };
        let st = score(&e, None, Some(&g)).stated_truth.unwrap();
        let err = st.displacement_error_m.unwrap();
        assert!((err - 0.1).abs() < 1e-5, "{err}");
    }
}
