//! The magnetometer calibration on the command line, on the simulator: `reckon record --sim
//! mag-sweep`, `reckon calibrate mag` recovers the simulated part's hard and soft iron, and
//! `reckon run --mag-cal` on the same part turns the heading error from tens of degrees into
//! about one. Errors name the file.
//!
//! The same seed is the same part in `record` and `run`: both open the simulator through
//! `reckon::pipeline::device::open_sim`, which draws the part's errors from the seed alone
//! (not from the scenario). The tests see it: the calibration from `record`'s sweep matches
//! the part host-sim draws for that seed (see `true_part`) to a fraction of a µT, where two
//! parts differ by tens, and `run`'s sample stamps equal `record`'s (the sample clock's error
//! is a per-part draw too).

use std::path::{Path, PathBuf};

use host_sim::errors::SensorErrors;
use host_sim::trace::read_truth;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use reckon_tests::{arg, reckon, true_part, vec3};
use serde_json::Value;

/// Three parts; each takes about 0.3 s in release mode.
const SEEDS: [u64; 3] = [1, 2, 3];

/// Length of `mag-sweep` (2 s holds, six 4.5 s turns with 1 s between), s.
const SWEEP_S: &str = "36s";

/// Records the sweep of part `seed` and calibrates it; returns the calibration JSON's path.
fn record_and_calibrate(dir: &Path, seed: u64) -> PathBuf {
    let name = dir.join(format!("sweep{seed}"));
    let seed_s = seed.to_string();
    reckon(&[
        "record",
        "--sim",
        "mag-sweep",
        "--seed",
        &seed_s,
        "--duration",
        SWEEP_S,
        "--pace",
        "fast",
        "--out",
        arg(&name),
    ])
    .unwrap();
    let csv = name.with_extension("csv");
    reckon(&["calibrate", "mag", arg(&csv)]).unwrap();
    let cal = dir.join(format!("sweep{seed}.magcal.json"));
    assert!(cal.exists(), "written beside the trace");
    cal
}

fn rows(v: &Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap())
}

#[test]
fn runtime_calibrate_mag_recovers_the_simulated_hard_and_soft_iron() {
    let dir = tempfile::tempdir().unwrap();
    for seed in SEEDS {
        let part = true_part("mag-sweep", seed);
        assert_eq!(
            part,
            true_part("rotate-in-place", seed),
            "the part is the seed's"
        );
        let file: Value = serde_json::from_str(
            &std::fs::read_to_string(record_and_calibrate(dir.path(), seed)).unwrap(),
        )
        .unwrap();
        assert_eq!(file["method"], "ellipsoid");

        // Hard iron: the ellipsoid's centre, µT, body frame.
        let h_true = Vector3::from(part.hard_iron_ut);
        let h_err_ut = (vec3(&file["hard_iron_ut"]) - h_true).norm();
        // Soft iron: the sim measures S·b + h, so the fit's W (the shape's square root scaled
        // to the mean radius) is S⁻¹ up to a scale: W·S is a multiple of the identity.
        let s_true = Matrix3::from_fn(|i, j| part.soft_iron[i][j]);
        let w_s = rows(&file["soft_iron"]) * s_true;
        let s_err = (w_s / w_s.determinant().cbrt() - Matrix3::identity())
            .abs()
            .max();
        let after = file["magnitude_after"]["std_percent"].as_f64().unwrap();
        let before = file["magnitude_before"]["std_percent"].as_f64().unwrap();
        let used = file["samples_used"].as_u64().unwrap();
        eprintln!(
            "seed {seed}: hard iron {h_true:.2?} µT, error {h_err_ut:.3} µT; soft iron error \
             {s_err:.4}; |m| spread {before:.1} % -> {after:.2} %; {used} samples"
        );
        assert!(
            h_err_ut < 0.15,
            "seed {seed}: hard iron off by {h_err_ut} µT"
        );
        assert!(s_err < 0.005, "seed {seed}: soft iron off by {s_err}");
        // The field's 0.5 µT of noise on 48 µT is 1 %: that is what is left.
        assert!(after < 1.2, "seed {seed}: {after} % left");
        assert!(before > 5.0 * after, "seed {seed}: {before} % before");
        // Each AK09916 measurement (100 Hz) once, not each 225 Hz row.
        assert!((3400..=3700).contains(&used), "seed {seed}: {used} samples");
    }
}

/// Heading of body x, rad, counter-clockwise from east.
fn yaw_rad(q: &UnitQuaternion<f64>) -> f64 {
    let x = q * Vector3::x();
    x.y.atan2(x.x)
}

fn wrapped_deg(rad: f64) -> f64 {
    (rad.to_degrees() + 540.0).rem_euclid(360.0) - 180.0
}

/// RMS heading error, degrees, of `reckon run --format jsonl` output against the truth
/// (the `record` of the same part and scenario: same samples, same stamps).
fn rms_heading_error_deg(jsonl: &Path, truth_csv: &Path) -> f64 {
    let truth = read_truth(truth_csv).unwrap();
    let text = std::fs::read_to_string(jsonl).unwrap();
    let mut sum = 0.0;
    let mut n = 0;
    for line in text.lines() {
        let e: Value = serde_json::from_str(line).unwrap();
        let t_ns = e["t_ns"].as_i64().unwrap();
        let i = truth
            .binary_search_by_key(&t_ns, |t| t.t_ns)
            .unwrap_or_else(|_| panic!("run stamped {t_ns} ns, which record did not"));
        let [w, x, y, z] = [0, 1, 2, 3].map(|k| e["q_nb"][k].as_f64().unwrap());
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let [w, x, y, z] = truth[i].q_nb;
        let q_true = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        sum += wrapped_deg(yaw_rad(&q) - yaw_rad(&q_true)).powi(2);
        n += 1;
    }
    assert!(n > 1000, "{n} estimates");
    (sum / f64::from(n)).sqrt()
}

#[test]
fn runtime_run_with_mag_cal_beats_the_uncalibrated_field() {
    let dir = tempfile::tempdir().unwrap();
    // The simulated Earth field's declination, so heading is compared with true north.
    let e = SensorErrors::datasheet().earth_field.enu_ut;
    let declination = format!("{:.3}", e[0].atan2(e[1]).to_degrees());
    let (mut calibrated, mut raw) = (vec![], vec![]);
    for seed in SEEDS {
        let cal = record_and_calibrate(dir.path(), seed);
        let seed_s = seed.to_string();
        let truth = dir.path().join(format!("turn{seed}"));
        let sim = [
            "--sim",
            "rotate-in-place",
            "--seed",
            &seed_s,
            "--duration",
            "20s",
        ];
        let mut args = vec!["record", "--pace", "fast", "--out", arg(&truth)];
        args.extend(sim);
        reckon(&args).unwrap();
        let truth_csv = truth.with_extension("truth.csv");
        let ways = [
            ("cal", vec!["--mag-cal", arg(&cal)], &mut calibrated),
            ("raw", vec!["--mag"], &mut raw),
        ];
        for (label, mag, out) in ways {
            let jsonl = dir.path().join(format!("run{seed}-{label}.jsonl"));
            let mut args = vec!["run", "--format", "jsonl", "--out", arg(&jsonl)];
            args.extend(sim);
            args.extend(["--declination", &declination]);
            args.extend(mag);
            reckon(&args).unwrap();
            out.push(rms_heading_error_deg(&jsonl, &truth_csv));
        }
    }
    eprintln!("rotate-in-place RMS heading error, deg: calibrated {calibrated:.2?}, raw {raw:.2?}");
    for (c, r) in calibrated.iter().zip(&raw) {
        assert!(*c < 1.5, "calibrated {c}°");
        assert!(*r > 5.0 * c, "raw {r}° against calibrated {c}°");
    }
}

#[test]
fn runtime_calibrate_mag_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let err = |args: &[&str]| format!("{:#}", reckon(args).unwrap_err());

    // No magnetometer columns.
    let out = arg(dir.path());
    reckon(&[
        "sim",
        "stationary",
        "--duration",
        "2",
        "--no-mag",
        "--out",
        out,
        "--name",
        "nomag",
    ])
    .unwrap();
    let nomag = dir.path().join("nomag.csv");
    let e = err(&["calibrate", "mag", arg(&nomag)]);
    assert!(
        e.contains(arg(&nomag)) && e.contains("no magnetometer columns"),
        "{e}"
    );

    // Too short to be a sweep.
    reckon(&[
        "sim",
        "stationary",
        "--duration",
        "0.5",
        "--out",
        out,
        "--name",
        "short",
    ])
    .unwrap();
    let short = dir.path().join("short.csv");
    let e = err(&["calibrate", "mag", arg(&short)]);
    assert!(
        e.contains(arg(&short)) && e.contains("distinct magnetometer samples"),
        "{e}"
    );

    // A turn about one axis only: the ellipsoid is not determined.
    reckon(&["sim", "rotate-in-place", "--out", out, "--name", "flat"]).unwrap();
    let flat = dir.path().join("flat.csv");
    let e = err(&["calibrate", "mag", arg(&flat)]);
    assert!(
        e.contains(arg(&flat)) && e.contains("all three axes"),
        "{e}"
    );
    let e = err(&["calibrate", "mag", arg(&flat), "--sphere"]);
    assert!(
        e.contains(arg(&flat)) && e.contains("all three axes"),
        "{e}"
    );
    assert!(
        !dir.path().join("flat.magcal.json").exists(),
        "nothing written"
    );

    // Never overwrites without --force.
    reckon(&["sim", "mag-sweep", "--out", out, "--name", "sweep"]).unwrap();
    let sweep = dir.path().join("sweep.csv");
    let cal = dir.path().join("sweep.magcal.json");
    reckon(&["calibrate", "mag", arg(&sweep), "--sphere"]).unwrap();
    let e = err(&["calibrate", "mag", arg(&sweep)]);
    assert!(e.contains("exists"), "{e}");
    reckon(&[
        "calibrate",
        "mag",
        arg(&sweep),
        "--force",
        "--out",
        arg(&cal),
    ])
    .unwrap();
}

#[test]
fn runtime_run_refuses_a_bad_calibration_file() {
    let dir = tempfile::tempdir().unwrap();
    let run_with = |cal: &Path| {
        let out = dir.path().join("out.txt");
        let _ = std::fs::remove_file(&out);
        let e = reckon(&[
            "run",
            "--sim",
            "stationary",
            "--duration",
            "1s",
            "--out",
            arg(&out),
            "--mag-cal",
            arg(cal),
        ])
        .unwrap_err();
        format!("{e:#}")
    };
    let missing = dir.path().join("missing.magcal.json");
    let e = run_with(&missing);
    assert!(e.contains(arg(&missing)), "{e}");

    let broken = dir.path().join("broken.magcal.json");
    std::fs::write(
        &broken,
        "{\"hard_iron_ut\": [1, 2, 3], \"soft_iron\": [[1, 0, 0],\n",
    )
    .unwrap();
    let e = run_with(&broken);
    assert!(
        e.contains(&format!("{}:2:", arg(&broken))) && e.contains("not a magnetometer calibration"),
        "{e}"
    );

    let wrong = dir.path().join("allan.json");
    std::fs::write(&wrong, "{\"series\": [], \"noise\": {}}").unwrap();
    let e = run_with(&wrong);
    assert!(e.contains(arg(&wrong)) && e.contains("hard_iron_ut"), "{e}");

    let e = format!(
        "{:#}",
        reckon(&[
            "run",
            "--sim",
            "stationary",
            "--duration",
            "1s",
            "--declination",
            "13"
        ])
        .unwrap_err()
    );
    assert!(e.contains("needs the magnetometer"), "{e}");

    let mirror = dir.path().join("mirror.magcal.json");
    std::fs::write(
        &mirror,
        "{\"hard_iron_ut\": [1, 2, 3], \"soft_iron\": [[1, 0, 0], [0, 1, 0], [0, 0, -1]], \"field_ut\": 48}",
    )
    .unwrap();
    let e = run_with(&mirror);
    assert!(e.contains(arg(&mirror)) && e.contains("determinant"), "{e}");
}
