//! `reckon record --allan`: a simulated stationary capture is analysed when it ends, and the
//! Allan JSON, Kalibr yaml and plots land next to the trace with the simulator's noise in them.

use host_sim::errors::TriadErrors;
use host_sim::trace::Sidecar;
use reckon::allan::AllanJson;
use reckon_tests::reckon;

#[test]
fn record_allan_writes_the_analysis_next_to_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let name = dir.path().join("still");
    reckon(&[
        "record",
        "--sim",
        "stationary",
        "--seed",
        "3",
        "--pace",
        "fast",
        "--duration",
        "60s",
        "--out",
        name.to_str().unwrap(),
        "--allan",
    ])
    .unwrap();

    let out = dir.path().join("still_allan");
    for f in [
        "allan.json",
        "imu.yaml",
        "gyro.png",
        "gyro.svg",
        "accel.png",
        "accel.svg",
        "mag.png",
        "mag.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    let j = AllanJson::read(&out.join("allan.json")).unwrap();
    let names: Vec<&str> = j.series.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "mag_x", "mag_y",
            "mag_z"
        ]
    );
    let sidecar = Sidecar::read(dir.path().join("still.json")).unwrap();
    let rate_hz = sidecar.rate_hz.unwrap();
    let samples = sidecar.extra["sample_count"].as_u64().unwrap();
    for s in &j.series {
        // The rate of the trace from its timestamps: the sidecar's corrected ODR.
        assert!(
            (s.rate_hz / rate_hz - 1.0).abs() < 1e-3,
            "{} {}",
            s.name,
            s.rate_hz
        );
        // Octave taus up to half the capture, the first with all N − 1 terms.
        assert_eq!(s.n_terms[0] as u64, samples - 1, "{}", s.name);
        assert!(*s.tau_s.last().unwrap() > 10.0, "{}", s.name);
    }
    // The simulator's datasheet white noise (its default stationary capture): one minute is
    // short (the floor is not reached yet, the fit says so), but N holds within 10 % (the
    // scatter of a minute of data and the few percent the DLPF aliases in).
    let configured = [
        ("gyro", TriadErrors::GYRO_DATASHEET.noise_density),
        ("accel", TriadErrors::ACCEL_DATASHEET.noise_density),
    ];
    for (sensor, density) in configured {
        assert!(
            j.noise[&format!("{sensor}_x")]
                .quality
                .contains("no_minimum")
        );
        for (axis, want) in ["x", "y", "z"].into_iter().zip(density) {
            let key = format!("{sensor}_{axis}");
            let got = j.noise[&key].white_noise;
            assert!(
                (got / want - 1.0).abs() < 0.10,
                "{key}: N {got:e}, configured {want:e}"
            );
        }
    }

    let yaml = std::fs::read_to_string(out.join("imu.yaml")).unwrap();
    for key in [
        "accelerometer_noise_density:",
        "accelerometer_random_walk:",
        "gyroscope_noise_density:",
        "gyroscope_random_walk:",
        "update_rate:",
    ] {
        assert!(yaml.contains(key), "imu.yaml lacks {key}:\n{yaml}");
    }
}
