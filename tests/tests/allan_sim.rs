//! The Allan analysis recovers the noise host-sim was configured with, through the chain
//! simulated ICM-20948 → samples → `reckon allan`'s analysis → Allan JSON → `ImuNoise` and
//! back into host-sim; and the streaming form gives the batch form's numbers.
//!
//! A 30-minute capture cannot show all three regions well apart, so the normal tests take
//! them two at a time (white noise with a strong random walk; white noise with a flicker
//! floor and no random walk); `long_allan_three_regions` has all three in three hours.

use std::path::Path;

use fusion_core::allan::{Statistic, StreamingAllan, phase::freq_to_phase_in_place};
use host_sim::errors::{SensorErrors, TriadErrors};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};
use host_sim::trace::ImuSample;
use reckon::allan::{AllanJson, Input, LiveNoise, Options as AllanOptions, Report, analyze};

/// Configured (N, B, K) per axis for gyro and accelerometer.
#[derive(Clone, Copy)]
struct Noise {
    gyro: [[f64; 3]; 3],
    accel: [[f64; 3]; 3],
}

fn errors(noise: Noise) -> SensorErrors {
    let mut e = SensorErrors::datasheet().at_constant_temperature(25.0);
    let triad = |[n, b, k]: [[f64; 3]; 3], base: TriadErrors| TriadErrors {
        noise_density: n,
        bias_instability: b,
        random_walk: k,
        ..base.noise_only()
    };
    e.gyro = triad(noise.gyro, TriadErrors::GYRO_DATASHEET);
    e.accel = triad(noise.accel, TriadErrors::ACCEL_DATASHEET);
    e
}

fn capture(errors: SensorErrors, seconds: f64, seed: u64) -> Vec<ImuSample> {
    let opts = Options {
        duration_s: Some(seconds),
        ..Options::default()
    };
    let spec = SimSpec {
        errors,
        mag: false,
        temperature: false,
        ..SimSpec::new(scenario::build("stationary", &opts).unwrap(), seed)
    };
    simulate(&spec).imu
}

fn analyze_samples(samples: &[ImuSample]) -> Report {
    let input = Input::from_samples(Path::new("simulated"), samples, None).unwrap();
    analyze(input, &AllanOptions::default())
}

fn within(got: f64, want: f64, rel: f64) -> bool {
    (got / want - 1.0).abs() <= rel
}

/// Checks every axis against the configured noise: N within `tol[0]`; B within `tol[1]`
/// (when given; where the fit says `no_minimum`, B is an upper bound and only has to be
/// below 1 + tol); K, where found, within `tol[2]` (`None`: K must not be found). Every
/// quality must name the reasons in `required` and none in `forbidden`. Returns how many
/// axes found K.
fn check(
    json: &AllanJson,
    noise: Noise,
    tol: [Option<f64>; 3],
    required: &[&str],
    forbidden: &[&str],
) -> usize {
    let mut found = 0;
    for (sensor, set) in [("gyro", noise.gyro), ("accel", noise.accel)] {
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            let name = format!("{sensor}_{axis}");
            let e = &json.noise[&name];
            eprintln!(
                "{name}: N {:.3e} (set {:.3e})  B {:.3e} (set {:.3e})  K {:?} (set {:.3e})  {}",
                e.white_noise,
                set[0][i],
                e.bias_instability,
                set[1][i],
                e.random_walk,
                set[2][i],
                e.quality
            );
            for r in required {
                assert!(
                    e.quality.contains(r),
                    "{name}: quality {} lacks {r}",
                    e.quality
                );
            }
            for r in forbidden {
                assert!(
                    !e.quality.contains(r),
                    "{name}: quality {} has {r}",
                    e.quality
                );
            }
            assert!(
                within(e.white_noise, set[0][i], tol[0].unwrap()),
                "{name} N"
            );
            if let Some(t) = tol[1] {
                if e.quality.contains("no_minimum") {
                    assert!(e.bias_instability / set[1][i] < 1.0 + t, "{name} B bound");
                } else {
                    assert!(within(e.bias_instability, set[1][i], t), "{name} B");
                }
            }
            match (tol[2], e.random_walk) {
                (Some(t), Some(k)) => {
                    assert!(within(k, set[2][i], t), "{name} K");
                    found += 1;
                }
                (None, Some(_)) => panic!("{name}: K found in a capture without"),
                (_, None) => {}
            }
        }
    }
    found
}

#[test]
fn recovers_white_noise_and_random_walk() {
    let noise = Noise {
        gyro: [[2.6e-4, 3.0e-4, 2.2e-4], [0.0; 3], [1.0e-4, 1.5e-4, 0.8e-4]],
        accel: [[2.3e-3, 2.5e-3, 2.1e-3], [0.0; 3], [1.0e-3, 1.5e-3, 0.8e-3]],
    };
    let report = analyze_samples(&capture(errors(noise), 1800.0, 21));
    let json = report.to_json();
    // No flicker configured: the minimum is where the two lines cross, and says so.
    let found = check(
        &json,
        noise,
        [Some(0.1), None, Some(0.3)],
        &["no_flat_region"],
        &["no_white_noise_region", "no_random_walk_region"],
    );
    assert_eq!(found, 6);

    // Into the simulator through the JSON (the contract host-sim reads), and measured again.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("allan.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    let measured = SensorErrors::with_allan_json(&path)
        .unwrap()
        .at_constant_temperature(25.0);
    let again = analyze_samples(&capture(measured, 1800.0, 22)).to_json();
    for name in ["gyro_x", "gyro_z", "accel_y"] {
        let (a, b) = (&json.noise[name], &again.noise[name]);
        assert!(within(b.white_noise, a.white_noise, 0.1), "{name}");
        assert!(
            within(b.random_walk.unwrap(), a.random_walk.unwrap(), 0.4),
            "{name}"
        );
    }

    // The filters' parameters.
    let noise_for_filters = AllanJson::read(&path).unwrap().imu_noise().unwrap();
    assert_eq!(report.imu_noise(), Some(noise_for_filters));
    assert!(within(
        f64::from(noise_for_filters.gyro.noise_density[1]),
        3.0e-4,
        0.1
    ));
    assert!(within(
        f64::from(noise_for_filters.accel.random_walk[0]),
        1.0e-3,
        0.3
    ));
}

#[test]
fn recovers_bias_instability_and_finds_no_random_walk() {
    // Floors from about 1 s on.
    let noise = Noise {
        gyro: [[2.6e-4, 3.0e-4, 2.2e-4], [4.0e-4, 4.5e-4, 3.5e-4], [0.0; 3]],
        accel: [[2.3e-3, 2.5e-3, 2.1e-3], [3.0e-3, 3.5e-3, 2.5e-3], [0.0; 3]],
    };
    let json = analyze_samples(&capture(errors(noise), 1800.0, 31)).to_json();
    check(
        &json,
        noise,
        [Some(0.1), Some(0.35), None],
        &["no_random_walk_region"],
        &["no_white_noise_region", "no_flat_region"],
    );
    // With no random walk, the filters get the bound instead: the strongest the curve allows.
    let n = json.imu_noise().unwrap();
    assert!(n.gyro.random_walk.iter().all(|k| *k > 0.0));
}

#[test]
#[ignore = "three hours of simulated capture; run by .ci/run"]
fn long_allan_three_regions() {
    // White noise to ~6 s, the floor to ~300 s, then the random walk.
    let noise = Noise {
        gyro: [
            [2.6e-4, 3.0e-4, 2.2e-4],
            [1.5e-4, 1.7e-4, 1.4e-4],
            [1.0e-5, 1.2e-5, 0.9e-5],
        ],
        accel: [
            [2.3e-3, 2.5e-3, 2.1e-3],
            [1.5e-3, 1.7e-3, 1.4e-3],
            [1.0e-4, 1.2e-4, 0.9e-4],
        ],
    };
    let json = analyze_samples(&capture(errors(noise), 3.0 * 3600.0, 41)).to_json();
    // K comes from the last, least certain taus: ±60 %, and a random walk this weak may
    // hide in one axis or two.
    let found = check(
        &json,
        noise,
        [Some(0.1), Some(0.35), Some(0.6)],
        &[],
        &["no_white_noise_region", "no_flat_region"],
    );
    assert!(found >= 4, "K found on {found} axes");
}

#[test]
fn streaming_equals_batch_and_the_live_estimate_converges() {
    let noise = Noise {
        gyro: [[2.6e-4, 3.0e-4, 2.2e-4], [1.0e-4; 3], [1.0e-5; 3]],
        accel: [[2.3e-3, 2.5e-3, 2.1e-3], [1.0e-3; 3], [1.0e-4; 3]],
    };
    let samples = capture(errors(noise), 600.0, 3);
    let rate = (samples.len() - 1) as f64
        / ((samples.last().unwrap().t_ns - samples[0].t_ns) as f64 * 1e-9);
    let mut streaming = Box::new(StreamingAllan::<16_384>::new(rate));
    let mut live = LiveNoise::new(rate);
    for s in &samples {
        streaming.push(s.gyro_rad_s[2]);
        live.push_sample(s);
    }
    let mut phase: Vec<f64> = samples.iter().map(|s| s.gyro_rad_s[2]).collect();
    phase.push(0.0);
    freq_to_phase_in_place(&mut phase, rate);
    let mut compared = 0;
    for p in streaming.points() {
        let b = Statistic::Oadev.point(&phase, rate, p.m).unwrap();
        assert_eq!((p.m, p.n_terms, p.tau_s), (b.m, b.n_terms, b.tau_s));
        assert!(
            (p.dev - b.dev).abs() <= 1e-10 * b.dev,
            "m={}: {} vs {}",
            p.m,
            p.dev,
            b.dev
        );
        compared += 1;
    }
    assert_eq!(compared, 14);

    let est = live.estimate();
    assert_eq!(est.samples, samples.len() as u64);
    for (got, want) in est.gyro_rad_s_sqrt_hz.iter().zip(noise.gyro[0]) {
        assert!(within(got.unwrap(), want, 0.1), "{got:?} vs {want}");
    }
    for (got, want) in est.accel_mps2_sqrt_hz.iter().zip(noise.accel[0]) {
        assert!(within(got.unwrap(), want, 0.1), "{got:?} vs {want}");
    }
    assert!(est.summary().starts_with("ARW "), "{}", est.summary());
}
