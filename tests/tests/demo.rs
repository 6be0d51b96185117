//! `reckon demo` runs the whole pipeline on the simulator and reports numbers that hold.

use reckon::commands::demo::{DemoArgs, run};

/// The number after `label` in `line`, e.g. `back at start 2.3 cm` → 0.023 (metres).
fn metres_after(line: &str, label: &str) -> f64 {
    let rest = &line[line
        .find(label)
        .unwrap_or_else(|| panic!("{label:?} in {line:?}"))
        + label.len()..];
    let mut words = rest.split_whitespace();
    let value: f64 = words.next().unwrap().trim_end_matches(',').parse().unwrap();
    match words.next().unwrap().trim_end_matches(',') {
        "cm" => value / 100.0,
        "m" => value,
        unit => panic!("unit {unit:?} in {line:?}"),
    }
}

#[test]
fn demo_reports_every_scenario_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let args = DemoArgs {
        out: dir.path().to_path_buf(),
        seed: 2,
        stationary_s: 180.0,
    };
    let mut report = Vec::new();
    run(&args, &mut report).unwrap();
    let report = String::from_utf8(report).unwrap();
    println!("{report}");

    for scenario in [
        "tilt-steps",
        "there-and-back-fast",
        "there-and-back-slow",
        "rounds",
        "square",
    ] {
        let line = report
            .lines()
            .find(|l| l.starts_with(scenario))
            .unwrap_or_else(|| panic!("no line for {scenario}"));
        if scenario == "tilt-steps" {
            assert!(line.contains("tilt, AHRS"), "{line}");
            continue;
        }
        // The default estimator's first row: back within 12 cm (the slow leg's limit).
        let back = metres_after(line, "back at start");
        assert!(back < 0.12, "{scenario}: back at start {back} m");
        for file in [
            "estimates.csv",
            "position.png",
            "trajectory.png",
            "error_vs_distance.png",
        ] {
            assert!(
                dir.path().join(scenario).join(file).is_file(),
                "{scenario}/{file}"
            );
        }
        for ext in ["csv", "truth.csv", "json"] {
            assert!(
                dir.path()
                    .join("traces")
                    .join(format!("{scenario}.{ext}"))
                    .is_file()
            );
        }
    }
    assert!(dir.path().join("tilt-steps/tilt.png").is_file());
    for file in ["allan.json", "imu.yaml", "gyro.png", "accel.png"] {
        assert!(
            dir.path().join("allan").join(file).is_file(),
            "allan/{file}"
        );
    }
    // The Allan analysis finds the simulated gyro white noise (0.015 °/s/√Hz) within 15 %.
    let gyro = report
        .lines()
        .find(|l| l.contains("gyro white noise"))
        .unwrap();
    let values: Vec<f64> = gyro
        .split("N = ")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .take(3)
        .map(|v| v.parse().unwrap())
        .collect();
    for v in values {
        assert!((v / 0.015 - 1.0).abs() < 0.15, "{gyro}");
    }

    // A second run into the same folder replaces its own files instead of failing.
    run(&args, &mut Vec::new()).unwrap();
}

/// Each trace the demo ran has a replay hint, and running it gives the demo's estimates
/// (without `--dims`, replay runs the sim's traces in 3-D).
#[test]
fn demo_hints_replay_every_trace_as_it_ran_it() {
    let dir = tempfile::tempdir().unwrap();
    let args = DemoArgs {
        out: dir.path().join("demo"),
        seed: 3,
        stationary_s: 60.0,
    };
    let mut report = Vec::new();
    run(&args, &mut report).unwrap();
    let report = String::from_utf8(report).unwrap();
    let hints: Vec<Vec<&str>> = report
        .lines()
        .filter_map(|l| l.strip_prefix("  reckon replay "))
        .map(|l| l.split_whitespace().collect())
        .collect();
    let traces = args.out.join("traces");
    let labels = [
        "tilt-steps",
        "there-and-back-fast",
        "there-and-back-slow",
        "rounds",
        "square",
        "stationary",
    ];
    assert_eq!(hints.len(), labels.len(), "{report}");
    for (hint, label) in hints.iter().zip(labels) {
        let trace = traces.join(format!("{label}.csv"));
        assert_eq!(hint[0], trace.to_str().unwrap(), "{report}");
        let out = dir.path().join(label);
        let mut replay = vec!["replay"];
        replay.extend(&hint[..]);
        replay.extend(["--no-plots", "--out", out.to_str().unwrap()]);
        reckon_tests::reckon(&replay).unwrap();
        // The demo's folder holds its default estimator's estimates (not the stationary's).
        let demo = args.out.join(label).join("estimates.csv");
        if label == "stationary" {
            assert_eq!(hint[1..], ["--dims", "3"]);
            continue;
        }
        assert!(
            std::fs::read(out.join("estimates.csv")).unwrap() == std::fs::read(&demo).unwrap(),
            "{label}: {hint:?} does not replay the demo's estimates"
        );
    }
}
