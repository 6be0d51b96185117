//! `reckon allan` end to end on simulated traces and small files: the JSON on stdout, the
//! files it writes, the table, and its errors.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fusion_core::allan::{Statistic, phase::freq_to_phase_in_place, taus::TauSet};
use host_sim::errors::SensorErrors;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};
use host_sim::trace::Trace;
use reckon::allan::AllanJson;
use reckon_tests::reckon_allan;
use serde_json::Value;

/// A stationary simulated trace of `seconds` (datasheet noise, constant temperature).
fn still_trace(dir: &Path, name: &str, seconds: f64) -> PathBuf {
    let opts = Options {
        duration_s: Some(seconds),
        ..Options::default()
    };
    let spec = SimSpec {
        errors: SensorErrors::datasheet().at_constant_temperature(25.0),
        ..SimSpec::new(scenario::build("stationary", &opts).unwrap(), 5)
    };
    simulate(&spec).write(dir, name, &spec).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// PNG width and height from its IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// `reckon allan TRACE --json --out DIR` on a 4-minute simulated trace: (stdout, stderr,
/// trace, output folder).
fn run_json(dir: &Path) -> (String, String, PathBuf, PathBuf) {
    let csv = still_trace(dir, "still", 240.0);
    let out_dir = dir.join("out");
    let (stdout, stderr) = reckon_allan(&[
        "allan",
        csv.to_str().unwrap(),
        "--json",
        "--out",
        out_dir.to_str().unwrap(),
    ])
    .unwrap();
    (stdout, stderr, csv, out_dir)
}

#[test]
fn json_on_stdout_is_one_object_with_every_series_and_its_noise() {
    let dir = tempfile::tempdir().unwrap();
    let (stdout, stderr, csv, _) = run_json(dir.path());

    // Exactly one JSON object, with the two top-level keys of the contract.
    let values: Vec<Value> = serde_json::Deserializer::from_str(&stdout)
        .into_iter()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(values.len(), 1, "{stdout}");
    let json = &values[0];
    let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["noise", "series"]);
    assert!(stderr.contains("wrote allan.json"), "{stderr}");

    let names: Vec<&str> = json["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "mag_x", "mag_y",
            "mag_z"
        ]
    );

    // The curve's values are checked against allantools in
    // `oadev_of_a_trace_matches_allantools`; here, what each series carries.
    let trace = Trace::load(&csv).unwrap();
    let rate = (trace.samples.len() - 1) as f64 / trace.duration_s();
    for (index, name) in [(1, "gyro_y"), (5, "accel_z")] {
        let series = &json["series"][index];
        assert_eq!(series["name"], name);
        assert_eq!(series["unit"], if index < 3 { "rad/s" } else { "m/s^2" });
        assert!((series["rate_hz"].as_f64().unwrap() - rate).abs() < 1e-9 * rate);
        let (tau, adev, lo, hi) = (
            floats(&series["tau_s"]),
            floats(&series["adev"]),
            floats(&series["adev_lo"]),
            floats(&series["adev_hi"]),
        );
        assert!(tau.len() > 10, "{name}: {tau:?}");
        for i in 0..tau.len() {
            assert!(lo[i] < adev[i] && adev[i] < hi[i], "{name} {i}");
        }
        assert_eq!(series["n_terms"].as_array().unwrap().len(), tau.len());
        let entry = &json["noise"][name];
        for key in [
            "white_noise",
            "bias_instability",
            "random_walk",
            "units",
            "quality",
        ] {
            assert!(entry.get(key).is_some(), "{name} lacks {key}");
        }
    }
    assert_eq!(
        json["noise"]["gyro_x"]["units"]["white_noise"],
        "rad/s/sqrt(Hz)"
    );
    assert_eq!(
        json["noise"]["accel_x"]["units"]["random_walk"],
        "m/s^3/sqrt(Hz)"
    );
    assert!(json["noise"]["gyro_x"]["white_noise_deg_sqrt_h"].is_f64());
    assert!(json["noise"]["accel_x"]["bias_instability_ug"].is_f64());
}

/// A 2 000-sample trace at 200 Hz from a fixed formula: the NBS14 generator (nᵢ₊₁ =
/// 16807·nᵢ mod 2³¹−1) from two seeds, `u` and `v` in [0, 1); `gyro_y` is white noise plus
/// a rate ramp, `accel_z` white noise plus a random walk (the running sum of `v`'s steps).
fn formula_trace(path: &Path) {
    let next = |n: &mut u64| {
        *n = *n * 16_807 % 2_147_483_647;
        *n as f64 / 2_147_483_647.0
    };
    let (mut nu, mut nv) = (1_234_567_890_u64, 987_654_321_u64);
    let mut walk = 0.0;
    let mut text = String::from(
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
    );
    for i in 0..2000_u64 {
        let (u, v) = (next(&mut nu), next(&mut nv));
        walk += 1e-4 * (v - 0.5);
        let gyro_y = 1e-3 * (u - 0.5) + 1e-6 * i as f64;
        let accel_z = 9.8 + 1e-2 * (u - 0.5) + walk;
        writeln!(
            text,
            "{},{:.12},{gyro_y:.12},{:.12},{:.12},{:.12},{accel_z:.12}",
            i * 5_000_000,
            1e-3 * (v - 0.5),
            -1e-3 * (u - 0.5),
            1e-2 * (v - 0.5),
            -1e-2 * (v - 0.5),
        )
        .unwrap();
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn oadev_of_a_trace_matches_allantools() {
    // Golden values made once with allantools 2024.6 (numpy 2.4) on the file `formula_trace`
    // writes: `allantools.oadev(column, rate=200.0, data_type="freq", taus="octave")`, each
    // column read back from that CSV with Python's float() (so the same digits as reckon reads).
    // Tau (s), n_terms, OADEV for gyro_y (rad/s) and accel_z (m/s²).
    const GOLDEN: [(f64, usize, f64, f64); 10] = [
        (0.005, 1999, 0.0002897189879894024, 0.0028965938698229856),
        (0.01, 1997, 0.00020621459198452447, 0.0020614945172553905),
        (0.02, 1993, 0.00014494404270366633, 0.0014479393002160286),
        (0.04, 1985, 0.00010058264004592927, 0.001001838922451921),
        (0.08, 1969, 6.878578785413753e-05, 0.0006787902843825079),
        (0.16, 1937, 5.5668975633950036e-05, 0.0005183540670223184),
        (0.32, 1873, 6.342583419055513e-05, 0.0004758674396740901),
        (0.64, 1745, 9.566457641540675e-05, 0.00033148661034694066),
        (1.28, 1489, 0.000184061266044301, 0.0003087711906421177),
        (2.56, 977, 0.0003661287185180311, 0.0003169377039620934),
    ];
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("formula.csv");
    formula_trace(&csv);
    let (stdout, _) = reckon_allan(&[
        "allan",
        csv.to_str().unwrap(),
        "--json",
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ])
    .unwrap();
    let json: Value = serde_json::from_str(&stdout).unwrap();
    let series = |name: &str| {
        json["series"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .clone()
    };
    let (gyro_y, accel_z) = (series("gyro_y"), series("accel_z"));
    // The rate from the timestamps, (n − 1)/(t_last − t_first), is 200 Hz to rounding.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
    assert!(close(gyro_y["rate_hz"].as_f64().unwrap(), 200.0));
    for s in [&gyro_y, &accel_z] {
        let tau = floats(&s["tau_s"]);
        assert_eq!(tau.len(), GOLDEN.len(), "{}: {tau:?}", s["name"]);
        assert!(
            tau.iter().zip(GOLDEN).all(|(t, g)| close(*t, g.0)),
            "{}: {tau:?}",
            s["name"]
        );
        let n: Vec<usize> = s["n_terms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(n, GOLDEN.map(|g| g.1), "{}", s["name"]);
    }
    // allantools sums in numpy's order, reckon in its own: 1e-9 relative covers the rounding.
    for (series, want) in [
        (&gyro_y, GOLDEN.map(|g| g.2)),
        (&accel_z, GOLDEN.map(|g| g.3)),
    ] {
        for (i, (got, want)) in floats(&series["adev"]).iter().zip(want).enumerate() {
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "{} tau {}: {got} vs allantools {want}",
                series["name"],
                GOLDEN[i].0
            );
        }
    }
}

#[test]
fn writes_the_json_kalibr_yaml_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let (stdout, _, csv, out_dir) = run_json(dir.path());
    let json: Value = serde_json::from_str(&stdout).unwrap();
    let trace = Trace::load(&csv).unwrap();
    let rate = (trace.samples.len() - 1) as f64 / trace.duration_s();

    // The same JSON, Kalibr's yaml, and readable plots.
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("allan.json")).unwrap())
            .unwrap();
    assert_eq!(file, json);
    let parsed = AllanJson::read(&out_dir.join("allan.json")).unwrap();
    let noise = parsed.imu_noise().unwrap();
    let gx = &parsed.noise["gyro_x"];
    assert_eq!(noise.gyro.noise_density[0], gx.white_noise as f32);
    assert_eq!(noise.gyro.random_walk[0], gx.random_walk_or_bound() as f32);

    let yaml = std::fs::read_to_string(out_dir.join("imu.yaml")).unwrap();
    let field = |key: &str| -> f64 {
        let line = yaml
            .lines()
            .find(|l| l.starts_with(&format!("{key}:")))
            .unwrap_or_else(|| panic!("imu.yaml lacks {key}:\n{yaml}"));
        line[key.len() + 1..]
            .split('#')
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let worst = |sensor: &str, f: &dyn Fn(&reckon::allan::NoiseJson) -> f64| {
        ["x", "y", "z"]
            .iter()
            .map(|a| f(&parsed.noise[&format!("{sensor}_{a}")]))
            .fold(0.0, f64::max)
    };
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b;
    assert!(rel(
        field("gyroscope_noise_density"),
        worst("gyro", &|e| e.white_noise)
    ));
    assert!(rel(
        field("accelerometer_noise_density"),
        worst("accel", &|e| e.white_noise)
    ));
    assert!(rel(
        field("gyroscope_random_walk"),
        worst("gyro", &reckon::allan::NoiseJson::random_walk_or_bound)
    ));
    assert!(rel(
        field("accelerometer_random_walk"),
        worst("accel", &reckon::allan::NoiseJson::random_walk_or_bound)
    ));
    assert!((field("update_rate") - rate).abs() < 1e-3);

    for sensor in ["gyro", "accel", "mag"] {
        assert_eq!(
            png_size(&out_dir.join(format!("{sensor}.png"))),
            (1280, 820)
        );
        let svg = std::fs::read_to_string(out_dir.join(format!("{sensor}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{sensor}.svg");
        assert!(
            svg.contains("white noise (slope −½)"),
            "{sensor}.svg has no region label"
        );
        assert!(
            svg.contains(&format!("{sensor}_x:")),
            "{sensor}.svg has no legend"
        );
    }
}

#[test]
fn table_names_every_axis_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let csv = still_trace(dir.path(), "short", 30.0);
    let (stdout, _) = reckon_allan(&[
        "allan",
        csv.to_str().unwrap(),
        "--taus",
        "decade",
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ])
    .unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("reckon allan: short.csv:"), "{stdout}");
    assert!(lines[0].contains("decade taus"), "{stdout}");
    assert!(lines[1].starts_with("axis"), "{stdout}");
    for (i, axis) in [
        "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
    ]
    .iter()
    .enumerate()
    {
        assert!(lines[2 + i].starts_with(axis), "{stdout}");
    }
    assert!(
        lines[2].contains("°/√h") && lines[2].contains("rad/s/√Hz"),
        "{stdout}"
    );
    assert!(
        lines[5].contains("m/s/√h") && lines[5].contains("µg"),
        "{stdout}"
    );
    // 30 s is far too short to see the bias random walk.
    assert!(lines[2].contains("no_random_walk_region"), "{stdout}");
    // Where the fit found no minimum (or no flat region), B is marked as a bound.
    let mut bounds = 0;
    for line in &lines[2..8] {
        let cells: Vec<&str> = line.split("  ").filter(|c| !c.is_empty()).collect();
        let flagged = line.contains("no_minimum") || line.contains("no_flat_region");
        assert_eq!(cells[2].trim().starts_with("≤ "), flagged, "{line}");
        bounds += usize::from(flagged);
    }
    assert!(bounds > 0, "30 s shows no minimum on some axis: {stdout}");
}

#[test]
fn one_column_files_need_a_rate_and_accept_phase() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("values.txt");
    // The NBS14 1000-point set (NIST SP 1065): n₀ = 1234567890, nᵢ₊₁ = 16807·nᵢ mod 2³¹−1.
    let mut n: u64 = 1_234_567_890;
    let mut freq = Vec::new();
    for _ in 0..1000 {
        freq.push(n as f64 / 2_147_483_647.0);
        n = n * 16_807 % 2_147_483_647;
    }
    let text: String = freq.iter().map(|v| v.to_string() + "\n").collect();
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();

    let e = reckon_allan(&["allan", p, "--out", o]).unwrap_err();
    assert!(e.contains("--rate"), "{e}");

    let (stdout, _) = reckon_allan(&[
        "allan", p, "--rate", "1", "--taus", "1,10,100", "--json", "--out", o,
    ])
    .unwrap();
    let json: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["series"][0]["name"], "value");
    assert_eq!(floats(&json["series"][0]["tau_s"]), [1.0, 10.0, 100.0]);
    // NIST SP 1065 Table 32: OADEV 0.2922319, 0.09159953, 0.03241343.
    for (got, want) in floats(&json["series"][0]["adev"])
        .iter()
        .zip([0.2922319, 0.09159953, 0.03241343])
    {
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }
    assert_eq!(
        json["noise"]["value"]["units"]["white_noise"],
        "value/sqrt(Hz)"
    );
    assert!(
        !out.join("imu.yaml").exists(),
        "no Kalibr file for a non-IMU series"
    );
    assert!(out.join("value.png").exists() && out.join("value.svg").exists());

    // The same data as phase, [0, cumsum(y − ȳ)], gives the same deviations with --phase.
    let mean = freq.iter().sum::<f64>() / 1000.0;
    let mut x = 0.0;
    let mut phase_text = String::from("0\n");
    for y in &freq {
        x += y - mean;
        phase_text += &(x.to_string() + "\n");
    }
    let phase_path = dir.path().join("phase.txt");
    std::fs::write(&phase_path, phase_text).unwrap();
    let (stdout, _) = reckon_allan(&[
        "allan",
        phase_path.to_str().unwrap(),
        "--rate",
        "1",
        "--phase",
        "--taus",
        "1,10,100",
        "--json",
        "--out",
        o,
    ])
    .unwrap();
    let json: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["series"][0]["unit"], "value/s");
    for (got, want) in floats(&json["series"][0]["adev"])
        .iter()
        .zip([0.2922319, 0.09159953, 0.03241343])
    {
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }
}

#[test]
fn bad_input_is_an_error_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("broken.csv");
    let header = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
    std::fs::write(
        &csv,
        format!("{header}\n0,0,0,0,0,0,9.8\n5000000,0,0,0,0,0,9.8\n10000000,0,0,oops,0,0,9.8\n"),
    )
    .unwrap();
    let out = dir.path().join("o");
    let e = reckon_allan(&[
        "allan",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(e.contains("broken.csv:4"), "{e}");
    assert!(e.contains("\"oops\""), "{e}");
    assert!(!out.exists(), "nothing written for a bad input");

    let e = reckon_allan(&["allan", "x.csv", "--taus", "weekly"]).unwrap_err();
    assert!(e.contains("weekly"), "{e}");
}

#[test]
fn other_deviations_match_fusion_core_and_fit_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = still_trace(dir.path(), "still", 60.0);
    let trace = Trace::load(&csv).unwrap();
    let n = trace.samples.len();
    let rate = (n - 1) as f64 / trace.duration_s();
    let mut phase: Vec<f64> = trace.samples.iter().map(|s| s.gyro_rad_s[0]).collect();
    phase.push(0.0);
    freq_to_phase_in_place(&mut phase, rate);
    for (flag, statistic) in [("mdev", Statistic::Mdev), ("adev", Statistic::Adev)] {
        let out_dir = dir.path().join(flag);
        let (stdout, _) = reckon_allan(&[
            "allan",
            csv.to_str().unwrap(),
            "--statistic",
            flag,
            "--json",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .unwrap();
        let json: Value = serde_json::from_str(&stdout).unwrap();
        let gyro_x = &json["series"][0];
        assert_eq!(gyro_x["statistic"], flag);
        let expected: Vec<_> = TauSet::Octave
            .factors(phase.len())
            .filter_map(|m| statistic.point(&phase, rate, m))
            .collect();
        let dev = floats(&gyro_x["adev"]);
        assert_eq!(dev.len(), expected.len(), "{flag}");
        for (d, p) in dev.iter().zip(&expected) {
            assert!((d - p.dev).abs() <= 1e-12 * p.dev, "{flag}: {d} {}", p.dev);
        }
        // N, B and K are the Allan variance's: fitted on adev, not on mdev (and then no
        // imu.yaml either).
        let fitted = json["noise"].as_object().unwrap().len();
        assert_eq!(fitted, if flag == "adev" { 9 } else { 0 }, "{flag}");
        assert_eq!(out_dir.join("imu.yaml").exists(), flag == "adev", "{flag}");
    }
    // Without --json, mdev prints its curve: a row per tau.
    let (table, _) = reckon_allan(&[
        "allan",
        csv.to_str().unwrap(),
        "--statistic",
        "mdev",
        "--out",
        dir.path().join("t").to_str().unwrap(),
    ])
    .unwrap();
    assert!(
        table.contains("modified Allan deviation at octave taus"),
        "{table}"
    );
    assert!(
        table.lines().any(|l| l.trim_start().starts_with("tau s")),
        "{table}"
    );
    // The time deviation is not offered (its phase units would be mislabelled).
    let e = reckon_allan(&["allan", csv.to_str().unwrap(), "--statistic", "tdev"]).unwrap_err();
    assert!(e.contains("oadev") && e.contains("mdev"), "{e}");
}
