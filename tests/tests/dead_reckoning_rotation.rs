//! Dead reckoning while the board only turns: `rotate-in-place` (a 360° yaw turn) and
//! `tilt-steps` (0 → 45 → 90 → 0° about x, then about y) on host-sim's quick path with
//! datasheet sensor errors, 10 seeds. The board never moves, so the estimate must stay where
//! it started. Print the numbers with
//!
//! ```text
//! cargo test -p reckon-tests --release --test dead_reckoning_rotation -- --nocapture
//! ```

use fusion_core::dead_reckoning::DeadReckoningSettings;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options as ScenarioOptions};
use host_sim::trace::Trace;
use reckon::dead_reckoning::{Estimator, Options, run};

const SEEDS: u64 = 10;

/// Final and worst position error against the truth per seed, m.
fn errors(name: &str, settings: DeadReckoningSettings) -> Vec<(f64, f64)> {
    let options = Options {
        estimator: Estimator::Default(settings),
        ..Options::default()
    };
    (0..SEEDS)
        .map(|seed| {
            let sc = scenario::build(name, &ScenarioOptions::default()).unwrap();
            let out = simulate(&SimSpec::new(sc, seed));
            let trace = Trace {
                samples: out.imu,
                ..Trace::default()
            };
            let m = run(&trace, Some(&out.truth), &options).unwrap().metrics;
            let t = m.truth.unwrap();
            (t.final_error_m, t.max_error_m)
        })
        .collect()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x, n + 1.0));
    sum / n
}

fn report(label: &str, e: &[(f64, f64)]) -> (f64, f64) {
    let final_m = mean(e.iter().map(|x| x.0));
    let worst_m = e.iter().map(|x| x.1).fold(0.0, f64::max);
    println!("{label}: mean final error {final_m:.3} m, worst point {worst_m:.3} m");
    (final_m, worst_m)
}

/// A turn is not a move: with zero-velocity updates while turning the estimate stays put;
/// integrated blind (the estimator before them), the tilt error the turn makes from the
/// gyro's scale and cross-axis errors and the body-fixed accelerometer bias leaks gravity
/// into the velocity.
#[test]
fn rotating_in_place_stays_in_place() {
    let on = errors("rotate-in-place", DeadReckoningSettings::default());
    let (final_m, worst_m) = report("rotate-in-place, default", &on);
    assert!(final_m < 0.01 && worst_m < 0.03, "{on:?}");

    let off = errors(
        "rotate-in-place",
        DeadReckoningSettings {
            zupt_while_turning: false,
            ..DeadReckoningSettings::default()
        },
    );
    let (blind_m, _) = report("rotate-in-place, no zero velocity while turning", &off);
    assert!(blind_m > 0.2, "{off:?}");
}

/// Held at 45° and 90°, the part's offsets and scale errors make |a| at rest differ from
/// the |g| learned flat by more than the detector's threshold; it learns |g| again at each
/// hold (before, the holds did not look still: 0.041 m mean, worst 0.127 m). Without
/// turning updates the turns are integrated blind, and the holds stop what they leaked.
#[test]
fn tilting_in_place_stays_in_place() {
    let on = errors("tilt-steps", DeadReckoningSettings::default());
    let (final_m, worst_m) = report("tilt-steps, default", &on);
    assert!(final_m < 0.01 && worst_m < 0.02, "{on:?}");

    let off = errors(
        "tilt-steps",
        DeadReckoningSettings {
            zupt_while_turning: false,
            ..DeadReckoningSettings::default()
        },
    );
    let (blind_m, blind_worst_m) = report("tilt-steps, no zero velocity while turning", &off);
    assert!(blind_m > 5.0 * final_m && blind_worst_m > 0.1, "{off:?}");
}
