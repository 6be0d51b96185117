//! The issue's real-trace targets on recordings beyond the lab's: 30 hand-pushed trips drawn at
//! random on host-sim (`reckon_tests::trips`: random length, pace, pause (still or held), start
//! tilt, half of them pushed in rocking, shaking strokes), each recorded the ways the lab recorded
//! and once with the accelerometer calibrated. The default estimator must beat the seed preset by
//! geometry error on at least 80% of them and bring the median back-at-start error under 10% of the
//! distance travelled. Print the table with
//!
//! ```text
//! cargo run --release -p reckon-tests --example dead_reckoning_trips
//! ```

use fusion_core::seed::SeedQ;
use reckon_tests::lab::{median, seed};
use reckon_tests::trips::{Recording, trip};

const TRIPS: u64 = 30;

fn targets(recording: Recording, worst_forward_below_m: f64) {
    let (mut wins, mut back_pct) = (0, Vec::new());
    let (mut worst_fwd, mut worst_rts) = (Vec::new(), Vec::new());
    for index in 0..TRIPS {
        let trip = trip(index, recording);
        let s = trip.score(&seed(SeedQ::Code)).unwrap();
        let d = trip.score(&trip.default_options(false)).unwrap();
        wins += usize::from(trip.geometry_error(&d) < trip.geometry_error(&s));
        back_pct.push(100.0 * d.track.final_distance_m / trip.plan.travelled_m);
        if trip.plan.strokes {
            let r = trip.score(&trip.default_options(true)).unwrap();
            worst_fwd.push(d.truth.unwrap().max_error_m);
            worst_rts.push(r.truth.unwrap().max_error_m);
        }
    }
    let median_pct = median(back_pct);
    let (worst_fwd, worst_rts) = (median(worst_fwd), median(worst_rts));
    println!(
        "{}: default beats seed on {wins}/{TRIPS}, median back-at-start {median_pct:.1}% of the \
         distance travelled; pushed in strokes, median worst error {:.1} cm forward, {:.1} cm \
         smoothed",
        recording.label(),
        100.0 * worst_fwd,
        100.0 * worst_rts
    );
    assert!(
        5 * wins >= 4 * TRIPS as usize,
        "beats seed on {wins}/{TRIPS}"
    );
    assert!(median_pct < 10.0, "median {median_pct:.1}%");
    // Forward, a trip pushed in rocking strokes strays along the way (a median of 1.4 m at
    // 225 Hz when the bias uncertainty grew with every swing; see the README); the smoother
    // repairs it.
    assert!(
        worst_fwd < worst_forward_below_m,
        "{worst_fwd} m ≥ {worst_forward_below_m} m"
    );
    assert!(worst_rts < 0.5 * worst_fwd, "{worst_rts} vs {worst_fwd}");
}

#[test]
fn trips_recorded_through_the_fifo_at_225_hz() {
    targets(Recording::Fifo225, 1.0);
}

/// At 10 Hz the strokes' 2–7 Hz shake is aliased, the attitude is off by up to a few
/// degrees between stops, and forward a stroked trip strays a little further than at
/// 225 Hz (twice as far before the "barely accelerates" measurement's Huber weight).
#[test]
fn trips_polled_at_10_hz() {
    targets(Recording::Poll10, 1.3);
}

#[test]
fn trips_recorded_as_the_lab_did_at_10_hz() {
    targets(Recording::LabPoll10, 1.3);
}

#[test]
fn trips_with_gravity_restored() {
    targets(Recording::GravityRestored, 1.0);
}

/// Calibrated, the estimator knows the body-frame bias to 0.1 m/s², not the datasheet's
/// 0.49, and a rocked trip strays a third as far.
#[test]
fn trips_with_a_calibrated_accelerometer() {
    targets(Recording::Calibrated, 0.4);
}

/// The generator's trips are what the table says: each goes its stated distance and comes
/// back (by the truth), half are pushed in strokes and only those shake, a quarter pause at
/// the far end held by the hand (rocking at the lab's rates) and the other pauses are still,
/// the poll reads every 0.1 s, the lab's recorder stamps to 10 ms in steps of 0.10 and
/// 0.11 s, and the restored recordings read `+g` on z, on average, over their first second.
#[test]
fn the_trips_are_what_they_claim() {
    let (mut strokes, mut held) = (0, 0);
    for index in 0..TRIPS {
        let t = trip(index, Recording::Fifo225);
        let peak = t
            .truth
            .iter()
            .map(|s| s.position_m[0].hypot(s.position_m[1]))
            .fold(0.0, f64::max);
        let end = t.truth.last().unwrap().position_m;
        assert!((peak - t.lab.stated_m).abs() < 1e-6, "trip {index}: {peak}");
        assert!(end.iter().all(|p| p.abs() < 1e-9), "trip {index}: {end:?}");
        strokes += usize::from(t.plan.strokes);
        held += usize::from(t.plan.held_pause);
        assert_eq!(
            t.plan.segments.contains("wobble"),
            t.plan.strokes || t.plan.held_pause,
            "trip {index}"
        );
        // At the far end and not moving: a held pause rocks as the lab's stops did, a still
        // one does not turn.
        let at_far_end: Vec<_> = t
            .truth
            .iter()
            .filter(|s| {
                (s.position_m[0] - t.lab.stated_m).abs() < 1e-9
                    && s.velocity_mps.iter().all(|v| v.abs() < 1e-12)
            })
            .collect();
        let rate_rms = (at_far_end
            .iter()
            .map(|s| s.gyro_rad_s.iter().map(|w| w * w).sum::<f64>())
            .sum::<f64>()
            / at_far_end.len().max(1) as f64)
            .sqrt();
        if t.plan.held_pause {
            assert!(
                (0.005..0.15).contains(&rate_rms) && at_far_end.len() > 100,
                "trip {index}: {rate_rms} rad/s over {} samples",
                at_far_end.len()
            );
        } else {
            assert!(rate_rms < 1e-9, "trip {index}: {rate_rms} rad/s");
        }
        let polled = trip(index, Recording::Poll10).lab.trace.samples;
        let dt_s = (polled[1].t_ns - polled[0].t_ns) as f64 * 1e-9;
        assert!((dt_s - 0.1).abs() < 0.005, "trip {index}: {dt_s} s");
        let lab = trip(index, Recording::LabPoll10).lab.trace.samples;
        let steps_ms: Vec<i64> = lab
            .windows(2)
            .map(|w| (w[1].t_ns - w[0].t_ns) / 1_000_000)
            .collect();
        assert!(
            lab.iter().all(|s| s.t_ns % 10_000_000 == 0)
                && steps_ms.iter().all(|&d| d == 100 || d == 110)
                && steps_ms.contains(&110),
            "trip {index}: {steps_ms:?}"
        );
        for restored in [
            trip(index, Recording::GravityRestored).lab.trace.samples,
            lab,
        ] {
            let first: Vec<_> = restored.iter().filter(|s| s.t_ns < 1_000_000_000).collect();
            let z = first.iter().map(|s| s.accel_mps2[2]).sum::<f64>() / first.len() as f64;
            assert!(
                (z - f64::from(fusion_core::noise::G_MPS2)).abs() < 1e-9,
                "trip {index}: {z}"
            );
        }
    }
    assert!(
        (10..=20).contains(&strokes),
        "{strokes} of {TRIPS} in strokes"
    );
    assert!(
        (3..=12).contains(&held),
        "{held} of {TRIPS} held at the far end"
    );
}
