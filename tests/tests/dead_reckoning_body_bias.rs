//! The accelerometer's body-frame bias, learned from how gravity turns between rests
//! (`fusion_core::dead_reckoning::BodyBias`): a cart that drives a 1.2 m square the way a
//! robot does (move, stop, turn 90° on the spot, stop, move) on host-sim's quick path with
//! datasheet sensor errors, seeds 0–4. At every new heading the body-fixed bias shows up in
//! a new ENU direction; learned, it no longer does. Print the numbers with
//!
//! ```text
//! cargo test -p reckon-tests --release --test dead_reckoning_body_bias -- --nocapture
//! ```

use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings, Dims};
use fusion_core::seed::SeedDims;
use host_sim::quick::{SimOutput, SimSpec, simulate};
use host_sim::scenario::{self, Options as ScenarioOptions};
use host_sim::trace::Trace;
use reckon::dead_reckoning::Options;

const SEEDS: u64 = 5;

const CART: &str = "\
hold 2
move 1.2 0 0 in 4
hold 2
rotate 0 0 90 in 3
hold 2
move 1.2 1.2 0 in 4
hold 2
rotate 0 0 180 in 3
hold 2
move 0 1.2 0 in 4
hold 2
rotate 0 0 -90 in 3
hold 2
move 0 0 0 in 4
hold 2
";

/// Per seed: final position error (m), and the learned horizontal bias's error against the
/// part's own at rest flat (its bias plus the cross-axis coupling of gravity) plus `extra`
/// (m/s²).
fn run(extra_mps2: [f64; 3], body_bias_sigma_mps2: f32) -> Vec<(f64, f64)> {
    (0..SEEDS)
        .map(|seed| {
            let out = cart(seed);
            let part = &out.part;
            let flat = [0, 1].map(|i| {
                extra_mps2[i]
                    + part.accel_bias_mps2[i]
                    + part.accel_matrix[i][2] * fusion_core::noise::G_MPS2 as f64
            });
            let mut dr = DeadReckoning::new(DeadReckoningSettings {
                body_bias_sigma_mps2,
                ..DeadReckoningSettings::default()
            });
            for s in &out.imu {
                let a = [0, 1, 2].map(|i| (s.accel_mps2[i] + extra_mps2[i]) as f32);
                dr.update(s.t_ns, s.gyro_rad_s.map(|v| v as f32), a)
                    .unwrap();
            }
            let p = dr.estimate().position_m;
            let truth = out.truth.last().unwrap().position_m;
            let final_m = (0..3)
                .map(|i| (f64::from(p[i]) - truth[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let b = dr.body_accel_bias_mps2();
            let bias_error = (0..2)
                .map(|i| (f64::from(b[i]) - flat[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            (final_m, bias_error)
        })
        .collect()
}

/// The cart on host-sim, seed `seed`.
fn cart(seed: u64) -> SimOutput {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cart.txt");
    std::fs::write(&path, CART).unwrap();
    let sc = scenario::build(path.to_str().unwrap(), &ScenarioOptions::default()).unwrap();
    simulate(&SimSpec::new(sc, seed))
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x, n + 1.0));
    sum / n
}

/// A board with a 0.5 m/s² horizontal bias (the datasheet's ±50 mg board-level offset; also
/// what the course's recorder leaves when it subtracts the start-up mean of a board that sat
/// 3° off level): the bias is found to under a tenth of a m/s² and the final error halves.
#[test]
fn a_large_bias_is_learned_from_the_turns() {
    let extra = [0.4, -0.3, 0.0];
    let on = run(extra, 0.49);
    let off = run(extra, 0.0);
    let (final_on, final_off) = (mean(on.iter().map(|x| x.0)), mean(off.iter().map(|x| x.0)));
    let bias_error = mean(on.iter().map(|x| x.1));
    println!(
        "0.5 m/s² bias: final error {final_on:.3} m learned, {final_off:.3} m not; \
         learned bias off by {bias_error:.3} m/s² (mean over seeds)"
    );
    assert!(final_on < 0.6 * final_off, "{on:?} vs {off:?}");
    assert!(bias_error < 0.1, "{on:?}");
}

/// A datasheet part (biases of a few tenths of a m/s² at most): no worse than without.
#[test]
fn a_datasheet_part_is_no_worse() {
    let on = run([0.0; 3], 0.49);
    let off = run([0.0; 3], 0.0);
    let (final_on, final_off) = (mean(on.iter().map(|x| x.0)), mean(off.iter().map(|x| x.0)));
    println!("datasheet part: final error {final_on:.3} m learned, {final_off:.3} m not");
    assert!(final_on <= 1.05 * final_off, "{on:?} vs {off:?}");
}

/// `reckon replay` reports what the estimator learned (its runner's metrics), and nothing for
/// the seed preset, which has no such state.
#[test]
fn the_runner_reports_the_learned_bias() {
    let out = cart(0);
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    for s in &out.imu {
        dr.update(
            s.t_ns,
            s.gyro_rad_s.map(|v| v as f32),
            s.accel_mps2.map(|v| v as f32),
        )
        .unwrap();
    }
    let trace = Trace {
        samples: out.imu,
        ..Trace::default()
    };
    let m = reckon::dead_reckoning::run(&trace, None, &Options::default_in(Dims::Three, false))
        .unwrap()
        .metrics;
    assert_eq!(
        m.body_accel_bias_mps2,
        Some(dr.body_accel_bias_mps2().map(f64::from))
    );
    assert!(dr.body_accel_bias_mps2().iter().any(|v| v.abs() > 0.01));
    let seed = reckon::dead_reckoning::run(&trace, None, &Options::seed(SeedDims::Two))
        .unwrap()
        .metrics;
    assert_eq!(seed.body_accel_bias_mps2, None);
}
