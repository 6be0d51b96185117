//! `reckon calibrate accel --live`, on the simulator: the guided capture solves the six poses
//! exactly as the offline command does.
//!
//! Exactness. `--live --sim six-position --seed N` and `reckon record --sim six-position
//! --seed N` read the same simulated chip through the same loop, so they see the identical
//! sample stream; the live capture runs the offline path's detector and pose book on it and
//! stops when the sixth pose's still period ends (the turn back to level), before the final
//! level hold, which offline is shorter than the first and not used. So the bias and scale
//! are bit-identical to the offline command's on the recording, and on the live capture's
//! own `--trace` (the whole file too, but for where the samples came from).
//!
//! `reckon sim six-position` captures the FIFO on its own schedule (its stream differs
//! sample by sample: 9260 rows against 9298 for seed 1), so there the two need only agree
//! within noise: 4 s of 230 µg/√Hz averages to 1.1 mm/s² per pose, 0.8 mm/s² on a bias (the
//! mean of two poses) and 8e-5 on a scale ((r⁺ − r⁻)/2g); were the two estimates independent,
//! σ of their difference would be 1.1 mm/s² and 1.1e-4, so the bounds are 0.005 m/s² and 5e-4
//! (over 4σ). Measured far inside (same part, same trajectory): bias within 3e-5 m/s², scale
//! within 3.1e-6 over seeds 1-3.

use std::path::Path;

use reckon_tests::{arg, reckon};
use serde_json::Value;

const SEEDS: [u64; 3] = [1, 2, 3];

fn json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn numbers(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The file without the fields that say where the samples came from.
fn solution(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    o.remove("trace");
    o.remove("live");
    v
}

#[test]
fn runtime_live_capture_solves_as_the_offline_command_does() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    let (mut worst_b, mut worst_s) = (0.0_f64, 0.0_f64);
    for seed in SEEDS {
        let seed_s = seed.to_string();
        let sim_args = [
            "--sim",
            "six-position",
            "--seed",
            &seed_s,
            "--duration",
            "41s",
        ];
        let (trace, live) = (
            d(&format!("live{seed}.csv")),
            d(&format!("live{seed}.accelcal.json")),
        );
        let mut args = vec!["calibrate", "accel", "--live"];
        args.extend(sim_args);
        args.extend(["--trace", arg(&trace)]);
        reckon(&args).unwrap();
        assert!(live.exists(), "written beside --trace by default");
        let live = json(&live);
        assert_eq!(live["kind"], "reckon accelerometer calibration");
        assert_eq!(live["trace"], arg(&trace));
        assert!(
            live["live"].as_str().unwrap().contains("six-position"),
            "{}",
            live["live"]
        );
        let names: Vec<&str> = live["poses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["pose"].as_str().unwrap())
            .collect();
        assert_eq!(
            names,
            ["+x up", "-x up", "+y up", "-y up", "+z up", "-z up"]
        );
        let sidecar = json(&trace.with_extension("json"));
        assert_eq!(sidecar["status"], "complete");

        // The trace it wrote, solved offline: the same file.
        let again = d(&format!("again{seed}.json"));
        reckon(&["calibrate", "accel", arg(&trace), "--out", arg(&again)]).unwrap();
        assert_eq!(
            solution(json(&again)),
            solution(live.clone()),
            "seed {seed}"
        );

        // `reckon record` of the same simulated chip, solved offline: the same numbers.
        let rec = d(&format!("rec{seed}"));
        let mut args = vec!["record", "--out", arg(&rec)];
        args.extend(sim_args);
        reckon(&args).unwrap();
        let rec_csv = rec.with_extension("csv");
        reckon(&["calibrate", "accel", arg(&rec_csv)]).unwrap();
        let offline = json(&rec.with_extension("accelcal.json"));
        for key in ["bias_mps2", "scale"] {
            assert_eq!(
                numbers(&offline, key),
                numbers(&live, key),
                "seed {seed} {key}"
            );
        }
        assert_eq!(offline["poses"], live["poses"], "seed {seed}");

        // `reckon sim six-position`: another capture of the same part, within noise.
        reckon(&[
            "sim",
            "six-position",
            "--seed",
            &seed_s,
            "--out",
            arg(dir.path()),
            "--name",
            &format!("sim{seed}"),
        ])
        .unwrap();
        reckon(&["calibrate", "accel", arg(&d(&format!("sim{seed}.csv")))]).unwrap();
        let sim = json(&d(&format!("sim{seed}.accelcal.json")));
        let diff = |key: &str| {
            numbers(&sim, key)
                .iter()
                .zip(numbers(&live, key))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (b, sc) = (diff("bias_mps2"), diff("scale"));
        eprintln!("seed {seed}: live against reckon sim: bias {b:.5} m/s², scale {sc:.1e}");
        assert!(b < 0.005 && sc < 5e-4, "seed {seed}: {b} m/s², {sc}");
        (worst_b, worst_s) = (worst_b.max(b), worst_s.max(sc));
    }
    eprintln!(
        "live against reckon sim, worst of seeds 1-3: bias {worst_b:.5} m/s², scale {worst_s:.1e}"
    );
}

#[test]
fn runtime_live_capture_stopped_early_names_the_missing_poses_and_writes_no_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("still.csv");
    let out = dir.path().join("still.accelcal.json");
    let e = reckon(&[
        "calibrate",
        "accel",
        "--live",
        "--sim",
        "stationary",
        "--duration",
        "5s",
        "--trace",
        arg(&trace),
    ])
    .unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("--duration reached")
            && e.contains("+x up, -x up, +y up, -y up, -z up missing")
            && e.contains("found +z up")
            && e.contains(&format!("nothing written but the trace {}", arg(&trace))),
        "{e}"
    );
    assert!(!out.exists(), "no calibration written");
    // The partial trace is kept, complete to the last sample read, and says what it is.
    let rows = std::fs::read_to_string(&trace).unwrap().lines().count() - 1;
    assert!(
        (1100..=1170).contains(&rows),
        "5 s at 225 Hz (±3 %): {rows} rows"
    );
    assert_eq!(json(&trace.with_extension("json"))["status"], "incomplete");
    // Offline, that trace is missing the same poses.
    let e = format!(
        "{:#}",
        reckon(&["calibrate", "accel", arg(&trace)]).unwrap_err()
    );
    assert!(
        e.contains("+x up, -x up, +y up, -y up, -z up missing"),
        "{e}"
    );

    // The overwrite rule: an existing calibration or trace is refused before any reading.
    std::fs::write(&out, "{}").unwrap();
    let e = format!(
        "{:#}",
        reckon(&[
            "calibrate",
            "accel",
            "--live",
            "--sim",
            "six-position",
            "--duration",
            "41s",
            "--out",
            arg(&out),
        ])
        .unwrap_err()
    );
    assert!(e.contains(arg(&out)) && e.contains("exists"), "{e}");
    let e = format!(
        "{:#}",
        reckon(&[
            "calibrate",
            "accel",
            "--live",
            "--sim",
            "six-position",
            "--duration",
            "41s",
            "--trace",
            arg(&trace),
            "--out",
            arg(&dir.path().join("x.json")),
        ])
        .unwrap_err()
    );
    assert!(e.contains("still.csv") && e.contains("exists"), "{e}");
    // Device flags without --live are a mistake, not ignored.
    let e = format!(
        "{:#}",
        reckon(&["calibrate", "accel", arg(&trace), "--sim", "stationary"]).unwrap_err()
    );
    assert!(e.contains("--live"), "{e}");
}
