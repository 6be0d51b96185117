//! The accelerometer calibration on the command line, on the simulator: `reckon sim
//! six-position`, `reckon calibrate accel` recovers the simulated part's bias and scale per
//! axis, and `reckon replay`/`reckon run --accel-cal` on the same part dead-reckon far closer
//! to the truth. Errors name the file (and the missing poses).
//!
//! The same seed is the same part in every scenario (`reckon sim` draws the part's errors
//! from the seed alone; `true_part` checks it), so a calibration from one trace carries over
//! to another as it does on one real board.
//!
//! Tolerances. The simulated part measures `M·f + b(T)` (datasheet profile: bias σ 8.3 mg,
//! scale σ 0.17 %, cross-axis σ 0.67 %, 230 µg/√Hz noise, bias drifting with a die that warms
//! by 2 °C over τ = 300 s). With an axis exactly up or down, the cross-axis entries of `M`
//! move only the other two axes, so the six-position solution sees `M`'s diagonal and `b`
//! exactly; what is left is noise and drift: 4 s of 230 µg/√Hz averages to 1.1 mm/s² per pose
//! (0.8 mm/s² on a bias, the mean of two), bias instability and random walk add about 1 mm/s²
//! between poses 13 s apart, and the warming (σ 0.26 mg/°C, 0.25 °C over the 41 s) up to
//! 2 mm/s² at 3σ, taken out here by comparing with the bias at mid-run. So the bias must come
//! within 0.01 m/s² (1 mg; the parts' biases are tens of mg), the scale within 5e-4: noise
//! gives ≈ 1e-4 on (r⁺ − r⁻)/2g, and the tilt refinement reads the cross-axis entries (up to
//! 2 % at 3σ) as a pose off square, `(M_yx² + M_zx²)/2` ≈ 1e-4 more; parts' scales are 1e-3 to
//! 5e-3 off 1. Measured: bias within 0.0009–0.0017 m/s², scale within 0.9–2.9e-4.

use std::path::{Path, PathBuf};

use host_sim::errors::SensorErrors;
use host_sim::trace::read_truth;
use nalgebra::Vector3;
use reckon::commands::calibrate::accel::load_accel_calibration;
use reckon_tests::{arg, reckon, true_part, vec3};
use serde_json::Value;

/// Three parts; each six-position trace (41 s) takes well under a second in release mode.
const SEEDS: [u64; 3] = [1, 2, 3];

/// `reckon sim SCENARIO --seed SEED` into `dir` as `name`; the trace's path.
fn sim(dir: &Path, scenario: &str, seed: u64, name: &str) -> PathBuf {
    let seed = seed.to_string();
    reckon(&[
        "sim",
        scenario,
        "--seed",
        &seed,
        "--out",
        arg(dir),
        "--name",
        name,
    ])
    .unwrap();
    dir.join(format!("{name}.csv"))
}

/// Simulates part `seed`'s six poses and calibrates it; returns the calibration's path.
fn calibrate(dir: &Path, seed: u64) -> PathBuf {
    let csv = sim(dir, "six-position", seed, &format!("six{seed}"));
    reckon(&["calibrate", "accel", arg(&csv)]).unwrap();
    let cal = dir.join(format!("six{seed}.accelcal.json"));
    assert!(cal.exists(), "written beside the trace");
    cal
}

#[test]
fn runtime_calibrate_accel_recovers_the_simulated_bias_and_scale() {
    let dir = tempfile::tempdir().unwrap();
    let errors = SensorErrors::datasheet();
    // The six-position scenario is 41 s long; the bias at mid-run.
    let warm_c = errors.temperature.at(20.5) - 25.0;
    for seed in SEEDS {
        let part = true_part("six-position", seed);
        assert_eq!(
            part,
            true_part("tilt-steps", seed),
            "the part is the seed's"
        );
        let path = calibrate(dir.path(), seed);
        let file: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(file["kind"], "reckon accelerometer calibration");
        assert_eq!(file["gravity_mps2"], 9.80665);

        let b_true =
            Vector3::from(part.accel_bias_mps2) + Vector3::from(part.accel_temp_coeff) * warm_c;
        let s_true = Vector3::from_fn(|i, _| part.accel_matrix[i][i]);
        let b_err = (vec3(&file["bias_mps2"]) - b_true).abs().max();
        let s_err = (vec3(&file["scale"]) - s_true).abs().max();
        let before = file["magnitude_before"]["max_error_mps2"].as_f64().unwrap();
        let check = file["unused_after"]["max_error_mps2"].as_f64().unwrap();
        eprintln!(
            "seed {seed}: bias {b_true:.4?} m/s², error {b_err:.4} m/s²; scale {s_true:.5?}, \
             error {s_err:.1e}; |a| at rest up to {before:.4} m/s² from g before, \
             {check:.4} after (in the final hold, not used)"
        );
        assert!(b_err < 0.01, "seed {seed}: bias off by {b_err} m/s²");
        assert!(s_err < 5e-4, "seed {seed}: scale off by {s_err}");
        // Better than doing nothing by far: the parts are 0.05-0.2 m/s² off.
        assert!(b_true.abs().max() > 5.0 * b_err, "seed {seed}");

        let poses = file["poses"].as_array().unwrap();
        let names: Vec<&str> = poses.iter().map(|p| p["pose"].as_str().unwrap()).collect();
        assert_eq!(
            names,
            ["+x up", "-x up", "+y up", "-y up", "+z up", "-z up"]
        );
        for p in poses {
            // 4 s holds at 225 Hz (±3 % clock), less the detector's window at each end.
            let (n, secs) = (
                p["samples"].as_u64().unwrap(),
                p["seconds"].as_f64().unwrap(),
            );
            assert!(
                (700..=920).contains(&n) && (3.2..4.0).contains(&secs),
                "{p}"
            );
        }
        // The level hold at the end was still but not needed: the independent check.
        assert!(
            check < 0.01 && before > 3.0 * check,
            "seed {seed}: {before} -> {check}"
        );

        // What --accel-cal reads is what the file says (f32, written and read back exactly).
        let cal = load_accel_calibration(&path).unwrap();
        let f32_at = |key: &str, i: usize| file[key][i].as_f64().unwrap() as f32;
        for i in 0..3 {
            assert_eq!(cal.bias_mps2[i], f32_at("bias_mps2", i));
            assert_eq!(cal.scale[i], f32_at("scale", i));
        }
    }
}

/// RMS distance from the start, m, over `reckon run --format jsonl` output (tilt-steps
/// never leaves it).
fn rms_position_m(jsonl: &Path) -> f64 {
    let text = std::fs::read_to_string(jsonl).unwrap();
    let (mut sum, mut n) = (0.0, 0.0);
    for line in text.lines() {
        let e: Value = serde_json::from_str(line).unwrap();
        sum += vec3(&e["position_m"]).norm_squared();
        n += 1.0;
    }
    assert!(n > 1000.0, "{n} estimates");
    (sum / n).sqrt()
}

#[test]
fn runtime_replay_and_run_with_accel_cal_stay_closer_to_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (mut replayed, mut ran) = (vec![], vec![]);
    for seed in SEEDS {
        let cal = calibrate(dir.path(), seed);
        let tilt = sim(dir.path(), "tilt-steps", seed, &format!("tilt{seed}"));
        assert!(read_truth(tilt.with_extension("truth.csv")).unwrap().len() > 1000);
        // Replay scores the position against the truth file beside the trace.
        let rms = |extra: &[&str], label: &str| {
            let out = dir.path().join(format!("replay{seed}{label}"));
            let mut args = vec!["replay", arg(&tilt), "--no-plots", "--out", arg(&out)];
            args.extend_from_slice(extra);
            reckon(&args).unwrap();
            let text = std::fs::read_to_string(out.join("estimates.csv")).unwrap();
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
            let (x, y, z) = (col("p_x_m"), col("p_y_m"), col("p_z_m"));
            let (mut sum, mut n) = (0.0, 0.0);
            for l in lines {
                let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap_or(0.0)).collect();
                sum += v[x] * v[x] + v[y] * v[y] + v[z] * v[z];
                n += 1.0;
            }
            (sum / n).sqrt()
        };
        replayed.push((rms(&["--accel-cal", arg(&cal)], "cal"), rms(&[], "raw")));

        let seed_s = seed.to_string();
        let mut runs = vec![];
        for (label, extra) in [("cal", vec!["--accel-cal", arg(&cal)]), ("raw", vec![])] {
            let jsonl = dir.path().join(format!("run{seed}-{label}.jsonl"));
            let mut args = vec![
                "run",
                "--sim",
                "tilt-steps",
                "--seed",
                &seed_s,
                "--duration",
                "30s",
                "--format",
                "jsonl",
                "--out",
                arg(&jsonl),
            ];
            args.extend(extra);
            reckon(&args).unwrap();
            runs.push(rms_position_m(&jsonl));
        }
        ran.push((runs[0], runs[1]));
    }
    eprintln!(
        "tilt-steps RMS position error, m (calibrated, raw): replay {replayed:.4?}, run {ran:.4?}"
    );
    // Raw, the detector learns |g| again at each tilted hold (before, the holds did not look
    // still and raw was 6.5–71 mm off); what calibration still removes is the bias and scale
    // error the tilt and the hold's learned |g| fold in.
    for (c, r) in replayed.iter().chain(&ran) {
        assert!(
            *r > 1.5 * c && *r < 0.003,
            "calibrated {c} m against raw {r} m"
        );
    }
}

#[test]
fn runtime_calibrate_accel_errors_name_the_file_and_the_missing_poses() {
    let dir = tempfile::tempdir().unwrap();
    let err = |args: &[&str]| format!("{:#}", reckon(args).unwrap_err());

    // Level, +x up, then 45° about y: two poses and a still period off every axis.
    let segments = dir.path().join("three.txt");
    std::fs::write(
        &segments,
        "hold 4\nrotate 0 -90 0 in 2.5\nhold 4\nrotate 0 -45 0 in 2\nhold 4\nrotate 0 0 0 in 2\nhold 2\n",
    )
    .unwrap();
    let three = sim(dir.path(), arg(&segments), 1, "three");
    let e = err(&["calibrate", "accel", arg(&three)]);
    assert!(
        e.contains(arg(&three))
            && e.contains("-x up, +y up, -y up, -z up missing")
            && e.contains("found +x up, +z up")
            && e.contains("1 still period(s) were more than 10° off any axis"),
        "{e}"
    );
    assert!(
        !dir.path().join("three.accelcal.json").exists(),
        "nothing written"
    );

    // No rows at all.
    let empty = dir.path().join("empty.csv");
    let header = std::fs::read_to_string(&three).unwrap();
    std::fs::write(&empty, format!("{}\n", header.lines().next().unwrap())).unwrap();
    let e = err(&["calibrate", "accel", arg(&empty)]);
    assert!(
        e.contains(arg(&empty)) && e.contains("no accelerometer rows"),
        "{e}"
    );

    // Never overwrites without --force; --out and --force do.
    let cal = calibrate(dir.path(), 2);
    let first = std::fs::read_to_string(&cal).unwrap();
    let six = dir.path().join("six2.csv");
    let e = err(&["calibrate", "accel", arg(&six)]);
    assert!(e.contains(arg(&cal)) && e.contains("exists"), "{e}");
    reckon(&[
        "calibrate",
        "accel",
        arg(&six),
        "--gravity",
        "9.79",
        "--force",
    ])
    .unwrap();
    let again: Value = serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert_eq!(again["gravity_mps2"], 9.79, "overwritten");
    assert_ne!(first, again.to_string());
    // Scale is relative to the gravity given: 9.80665 / 9.79 ≈ 1.0017 larger.
    let before: Value = serde_json::from_str(&first).unwrap();
    let ratio = again["scale"][2].as_f64().unwrap() / before["scale"][2].as_f64().unwrap();
    assert!((ratio - 9.80665 / 9.79).abs() < 1e-4, "{ratio}");
    let e = err(&["calibrate", "accel", arg(&six), "--gravity", "1", "--force"]);
    assert!(e.contains("--gravity"), "{e}");
}

#[test]
fn runtime_accel_cal_refuses_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let with = |cal: &Path, replay: bool| {
        let e = if replay {
            let tilt = dir.path().join("t.csv");
            if !tilt.exists() {
                sim(dir.path(), "stationary", 1, "t");
            }
            reckon(&["replay", arg(&tilt), "--no-plots", "--accel-cal", arg(cal)]).unwrap_err()
        } else {
            reckon(&[
                "run",
                "--sim",
                "stationary",
                "--duration",
                "1s",
                "--out",
                arg(&dir.path().join("o.txt")),
                "--accel-cal",
                arg(cal),
            ])
            .unwrap_err()
        };
        format!("{e:#}")
    };
    for replay in [false, true] {
        let missing = dir.path().join("missing.accelcal.json");
        let e = with(&missing, replay);
        assert!(e.contains(arg(&missing)), "{e}");

        let broken = dir.path().join("broken.accelcal.json");
        std::fs::write(&broken, "{\"bias_mps2\": [0, 0, 0],\n\"scale\": [1, 1\n").unwrap();
        let e = with(&broken, replay);
        assert!(
            e.contains(&format!("{}:3:", arg(&broken)))
                && e.contains("not an accelerometer calibration"),
            "{e}"
        );

        // A magnetometer calibration given by mistake.
        let mag = dir.path().join("sweep.magcal.json");
        std::fs::write(
            &mag,
            "{\"kind\": \"reckon magnetometer calibration\", \"hard_iron_ut\": [1, 2, 3], \
             \"soft_iron\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"field_ut\": 48}",
        )
        .unwrap();
        let e = with(&mag, replay);
        assert!(e.contains(arg(&mag)) && e.contains("bias_mps2"), "{e}");
        let kind = dir.path().join("kind.json");
        std::fs::write(
            &kind,
            "{\"kind\": \"reckon magnetometer calibration\", \"bias_mps2\": [0, 0, 0], \"scale\": [1, 1, 1]}",
        )
        .unwrap();
        let e = with(&kind, replay);
        assert!(
            e.contains(arg(&kind)) && e.contains("not a \"reckon accelerometer"),
            "{e}"
        );

        let wild = dir.path().join("wild.json");
        std::fs::write(&wild, "{\"bias_mps2\": [0, 0, 0], \"scale\": [1, 1.5, 1]}").unwrap();
        let e = with(&wild, replay);
        assert!(e.contains(arg(&wild)) && e.contains("scale of y"), "{e}");
    }
}
