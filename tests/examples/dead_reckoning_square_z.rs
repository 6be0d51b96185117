//! Where the square's 3-D vertical error comes from: the default estimator on host-sim's
//! `square` (seeds 0–9, the mean of the largest z error against the truth, as in
//! `tests/dead_reckoning_sim.rs`), with one of the simulated sensor's error terms switched off
//! at a time, and with the "a hand-moved board barely accelerates" measurement off.
//!
//! ```text
//! cargo run --release -p reckon-tests --example dead_reckoning_square_z
//! ```

use fusion_core::dead_reckoning::Dims;
use host_sim::errors::SensorErrors;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options as ScenarioOptions};
use host_sim::trace::Trace;
use reckon::dead_reckoning::{Estimator, Options, run};

const SEEDS: u64 = 10;

/// A table row: its label, what it switches off, and the measurement's σ.
type Row = (&'static str, fn(&mut SensorErrors), f32);

/// Mean largest z error over the seeds, m.
fn max_z_m(
    errors: impl Fn(&mut SensorErrors),
    moving_accel_sigma_mps2: f32,
) -> anyhow::Result<f64> {
    let mut options = Options::default_in(Dims::Three, false);
    if let Estimator::Default(s) = &mut options.estimator {
        s.moving_accel_sigma_mps2 = moving_accel_sigma_mps2;
    }
    let mut sum = 0.0;
    for seed in 0..SEEDS {
        let square = scenario::build("square", &ScenarioOptions::default())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut spec = SimSpec::new(square, seed);
        errors(&mut spec.errors);
        let out = simulate(&spec);
        let trace = Trace {
            samples: out.imu,
            ..Trace::default()
        };
        let m = run(&trace, Some(&out.truth), &options)?.metrics;
        sum += m.truth.map_or(f64::NAN, |t| t.max_z_error_m);
    }
    Ok(sum / SEEDS as f64)
}

fn main() -> anyhow::Result<()> {
    let sigma =
        fusion_core::dead_reckoning::DeadReckoningSettings::default().moving_accel_sigma_mps2;
    let rows: [Row; 6] = [
        ("datasheet errors", |_| {}, sigma),
        (
            "no accelerometer white noise",
            |e| e.accel.noise_density = [0.0; 3],
            sigma,
        ),
        (
            "no accelerometer cross-axis",
            |e| e.accel.cross_axis_sigma = 0.0,
            sigma,
        ),
        (
            "no accelerometer turn-on bias",
            |e| e.accel.turn_on_bias_sigma = 0.0,
            sigma,
        ),
        (
            "no gyro white noise",
            |e| e.gyro.noise_density = [0.0; 3],
            sigma,
        ),
        ("\"barely accelerates\" off (σ = 0)", |_| {}, 0.0),
    ];
    println!("| square, 3-D, default estimator | max z error cm |");
    println!("|---|---:|");
    for (label, errors, sigma) in rows {
        println!("| {label} | {:.2} |", 100.0 * max_z_m(errors, sigma)?);
    }
    Ok(())
}
