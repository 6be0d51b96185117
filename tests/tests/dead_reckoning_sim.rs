//! Dead-reckoning accuracy on the simulator: the issue's table, asserted.
//!
//! Every scenario runs on 10 seeds of host-sim's quick path with datasheet sensor errors (per
//! part: turn-on biases, scale and cross-axis errors, clock error; noise, flicker and random
//! walk; thermal drift), and each row reports the mean over the seeds for the lab's `seed`
//! preset, the default estimator, and the default estimator smoothed offline (RTS). Print the
//! table with
//!
//! ```text
//! cargo test -p reckon-tests --release --test dead_reckoning_sim -- --nocapture --test-threads 1
//! ```

use fusion_core::dead_reckoning::Dims;
use fusion_core::seed::{Axis, SeedDims};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options as ScenarioOptions, Speed};
use host_sim::trace::Trace;
use reckon::dead_reckoning::{Options, run};

const SEEDS: u64 = 10;

/// Means over the seeds, m (errors) or fractions.
#[derive(Debug, Default, Clone, Copy)]
struct Mean {
    back_m: f64,
    peak_error: f64,
    max_z_m: f64,
    rms_m: f64,
    max_m: f64,
}

fn evaluate(name: &str, opts: &ScenarioOptions, options: &Options) -> Mean {
    let mut sum = Mean::default();
    for seed in 0..SEEDS {
        let sc = scenario::build(name, opts).unwrap();
        let out = simulate(&SimSpec::new(sc, seed));
        let trace = Trace {
            samples: out.imu,
            ..Trace::default()
        };
        let m = run(&trace, Some(&out.truth), options).unwrap().metrics;
        let t = m.truth.unwrap();
        sum.back_m += m.track.final_distance_m;
        sum.peak_error += t.peak_displacement_error.abs();
        sum.max_z_m += t.max_z_error_m;
        sum.rms_m += t.rms_error_m;
        sum.max_m += t.max_error_m;
    }
    let n = SEEDS as f64;
    Mean {
        back_m: sum.back_m / n,
        peak_error: sum.peak_error / n,
        max_z_m: sum.max_z_m / n,
        rms_m: sum.rms_m / n,
        max_m: sum.max_m / n,
    }
}

/// The three rows of one scenario: seed preset, default, default + RTS.
fn rows(label: &str, name: &str, opts: &ScenarioOptions, seed: Options, dims: Dims) -> [Mean; 3] {
    let all = [
        seed,
        Options::default_in(dims, false),
        Options::default_in(dims, true),
    ]
    .map(|o| (o.label(), evaluate(name, opts, &o)));
    for (estimator, m) in &all {
        println!(
            "| {label} | {estimator} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            m.back_m * 100.0,
            m.peak_error * 100.0,
            m.max_z_m * 100.0,
            m.rms_m * 100.0,
            m.max_m * 100.0
        );
    }
    all.map(|(_, m)| m)
}

fn speed(speed: Speed) -> ScenarioOptions {
    ScenarioOptions {
        speed,
        ..ScenarioOptions::default()
    }
}

const ONE_D: SeedDims = SeedDims::One(Axis::X);

/// The smoothed trajectory's worst point is closer to the truth than the forward one's.
fn assert_smoother_helps(label: &str, m: &[Mean; 3]) {
    assert!(
        m[2].max_m < m[1].max_m,
        "{label}: RTS worst error {} vs forward {}",
        m[2].max_m,
        m[1].max_m
    );
}

#[test]
fn there_and_back_fast() {
    let m = rows(
        "there-and-back --speed fast",
        "there-and-back",
        &speed(Speed::Fast),
        Options::seed(ONE_D),
        Dims::Three,
    );
    assert!(m[1].back_m <= 0.03, "{:?}", m[1]);
    assert!(m[1].peak_error <= 0.03, "{:?}", m[1]);
    assert_smoother_helps("fast", &m);
}

#[test]
fn there_and_back_slow() {
    let m = rows(
        "there-and-back --speed slow",
        "there-and-back",
        &speed(Speed::Slow),
        Options::seed(ONE_D),
        Dims::Three,
    );
    assert!(m[1].back_m <= 0.12, "{:?}", m[1]);
    assert_smoother_helps("slow", &m);
    // Smoothing halves the error of the turning point, the far end of the trip.
    assert!(m[2].peak_error * 2.0 <= m[1].peak_error, "{m:?}");
}

#[test]
fn rounds() {
    let opts = ScenarioOptions {
        rounds: Some(10),
        ..ScenarioOptions::default()
    };
    let m = rows(
        "rounds (1 ft x 10)",
        "rounds",
        &opts,
        Options::seed(ONE_D),
        Dims::Three,
    );
    assert!(m[1].back_m <= 0.05, "{:?}", m[1]);
    assert_smoother_helps("rounds", &m);
}

#[test]
fn square_2d() {
    let m = rows(
        "square, 2-D",
        "square",
        &ScenarioOptions::default(),
        Options::seed(SeedDims::Two),
        Dims::Two,
    );
    assert!(m[1].back_m <= 0.10, "{:?}", m[1]);
    assert_smoother_helps("square 2-D", &m);
}

#[test]
fn square_3d() {
    let m = rows(
        "square, 3-D",
        "square",
        &ScenarioOptions::default(),
        Options::seed(SeedDims::Three),
        Dims::Three,
    );
    assert!(m[1].max_z_m <= 0.05, "{:?}", m[1]);
    assert!(m[1].back_m <= 0.10, "{:?}", m[1]);
    assert_smoother_helps("square 3-D", &m);
}

/// `Q` from a `reckon allan --json` result instead of the datasheet: ten minutes of this
/// simulated part lying still, analysed, written and read back as the Allan JSON, then the
/// there-and-back trips with the measured noise.
#[test]
fn tuned_from_an_allan_json() {
    use fusion_core::dead_reckoning::DeadReckoningSettings;
    use reckon::allan::{AllanJson, Input, Options as AllanOptions, analyze};
    use reckon::dead_reckoning::Estimator;

    let still = scenario::build(
        "stationary",
        &ScenarioOptions {
            duration_s: Some(600.0),
            ..ScenarioOptions::default()
        },
    )
    .unwrap();
    let out = simulate(&SimSpec::new(still, 0));
    let input = Input::from_samples(std::path::Path::new("still.csv"), &out.imu, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("allan.json");
    let json = analyze(input, &AllanOptions::default()).to_json();
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    let noise = AllanJson::read(&path).unwrap().imu_noise().unwrap();
    let datasheet = fusion_core::noise::ImuNoise::DATASHEET;
    println!("measured: {noise:?}");
    // The simulated part has the datasheet's white noise: the analysis finds it again.
    let n = noise.accel.noise_density[0] / datasheet.accel.noise_density[0];
    assert!(
        (0.7..1.4).contains(&n),
        "accel white noise {n}× the datasheet's"
    );
    let options = Options {
        estimator: Estimator::Default(DeadReckoningSettings::with_noise(noise)),
        ..Options::default()
    };
    for (speed, bound_m) in [(Speed::Fast, 0.03), (Speed::Slow, 0.12)] {
        let m = evaluate("there-and-back", &self::speed(speed), &options);
        println!(
            "there-and-back {speed:?}, Allan-tuned: {:.2} cm",
            m.back_m * 100.0
        );
        assert!(m.back_m <= bound_m, "{speed:?}: {m:?}");
    }
}
