//! `reckon sim`: a trace produced by the real driver reading the simulated chip's FIFO,
//! with ground truth per row and a sidecar, byte-identical for the same seed.

use std::path::Path;

use host_sim::trace::{G_MPS2, Trace, read_truth};
use reckon::commands::sim::{SimArgs, list_text, parse_duration, simulate};

fn args(scenario: &str, out: &Path) -> SimArgs {
    SimArgs {
        scenario: Some(scenario.into()),
        list: false,
        out: out.to_path_buf(),
        name: None,
        duration: None,
        seed: 5,
        noise: "datasheet".into(),
        speed: "fast".into(),
        rounds: None,
        distance_m: None,
        preset: "default".into(),
        no_mag: false,
        no_temp: false,
    }
}

#[test]
fn sim_command_writes_trace_truth_and_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let s = simulate(&args("there-and-back", dir.path())).unwrap();
    assert_eq!(s.lost, 0);
    let t = Trace::load(&s.csv).unwrap();
    assert!(t.columns.mag && t.columns.temp);
    assert_eq!(t.samples.len(), s.samples);
    // 225 Hz nominal, within the ±3 % clock error; rows stamped index / corrected ODR.
    let rate = 1.0 / t.median_period_s();
    assert!((rate - 225.0).abs() < 0.03 * 225.0 + 0.1, "{rate}");
    assert!((rate - s.odr_hz).abs() < 0.01, "{rate} vs {}", s.odr_hz);
    let truth = read_truth(host_sim::trace::truth_path(&s.csv)).unwrap();
    assert_eq!(truth.len(), t.samples.len());
    for (a, b) in t.samples.iter().zip(&truth) {
        assert_eq!(a.t_ns, b.t_ns);
    }
    // The truth goes 1.8288 m along x and back.
    let max_x = truth
        .iter()
        .map(|r| r.position_m[0])
        .fold(f64::MIN, f64::max);
    assert!((max_x - 1.8288).abs() < 1e-9);
    assert!(truth.last().unwrap().position_m[0].abs() < 1e-9);
    // At rest at the start the accelerometer reads about 1 g, quantized to ±4 g counts.
    let a = t.samples[0].accel_mps2;
    assert!((a[2] - G_MPS2).abs() < 0.5, "{a:?}");
    let counts = a[2] * 8192.0 / G_MPS2;
    assert!((counts - counts.round()).abs() < 1e-6);
    // The sidecar.
    let side = t.sidecar.unwrap();
    assert_eq!(side.scenario.as_deref(), Some("there-and-back"));
    assert_eq!(side.extra["seed"], 5);
    assert_eq!(side.extra["noise_profile"], "datasheet");
    assert_eq!(side.extra["device"]["config"]["gyro_div"], 4);
    assert_eq!(side.extra["device"]["accel_range_g"], 4);
    assert_eq!(side.extra["odr_nominal_hz"], 225.0);
    assert!(side.extra["odr_corrected_hz"].as_f64().is_some());
    assert_eq!(side.extra["capture"]["driver"], "imu-driver");
    let gt = side.ground_truth.unwrap();
    assert_eq!(gt.path.as_deref(), Some("there_and_back"));
    assert_eq!(gt.distance_m, Some(1.8288));
    assert_eq!(gt.returns_to_start, Some(true));
    // Never overwrites.
    let e = simulate(&args("there-and-back", dir.path())).unwrap_err();
    assert!(e.to_string().contains("never overwrites"), "{e}");
    assert!(e.to_string().contains("another --name"), "{e}");
}

#[test]
fn sim_command_refuses_names_that_are_not_file_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for name in ["", "../../x", "a/b", ".."] {
        let mut a = args("stationary", &out);
        a.duration = Some(1.0);
        a.name = Some(name.into());
        let e = simulate(&a).unwrap_err();
        assert!(
            e.to_string().contains("is not a trace name"),
            "{name:?}: {e}"
        );
    }
    // Nothing written anywhere.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// The simulator library names no flag; the command names `--duration`.
#[test]
fn sim_command_names_the_duration_flag() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = args("square", dir.path());
    a.duration = Some(3.0);
    let e = simulate(&a).unwrap_err();
    assert_eq!(
        e.to_string(),
        "scenario square lasts 20.5 s, longer than --duration 3 s"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn sim_command_refuses_a_simulation_longer_than_a_day() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = args("stationary", dir.path());
    a.duration = Some(1e308);
    let e = simulate(&a).unwrap_err();
    assert!(
        e.to_string()
            .contains("--duration 1e308 s is longer than a simulation may last"),
        "{e}"
    );
    let seg = dir.path().join("huge.txt");
    std::fs::write(&seg, "hold 1\nhold 1e308\n").unwrap();
    let e = simulate(&args(seg.to_str().unwrap(), dir.path())).unwrap_err();
    assert!(
        e.to_string().contains("huge.txt:2: the segments last"),
        "{e}"
    );
    assert!(!dir.path().join("huge.csv").exists());
}

#[test]
fn sim_command_same_seed_same_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut x = args("square", a.path());
    x.duration = Some(40.0);
    let mut y = x.clone();
    y.out = b.path().to_path_buf();
    simulate(&x).unwrap();
    simulate(&y).unwrap();
    for f in ["square.csv", "square.truth.csv", "square.json"] {
        let (fa, fb) = (
            std::fs::read(a.path().join(f)).unwrap(),
            std::fs::read(b.path().join(f)).unwrap(),
        );
        assert!(fa == fb, "{f} differs");
    }
    let mut z = x.clone();
    z.seed = 6;
    z.name = Some("other".into());
    simulate(&z).unwrap();
    assert_ne!(
        std::fs::read(a.path().join("square.csv")).unwrap(),
        std::fs::read(a.path().join("other.csv")).unwrap()
    );
}

#[test]
fn sim_command_ideal_lab_preset_and_options() {
    let dir = tempfile::tempdir().unwrap();
    let mut x = args("stationary", dir.path());
    x.noise = "ideal".into();
    x.preset = "lab".into();
    x.duration = Some(5.0);
    x.no_mag = true;
    let s = simulate(&x).unwrap();
    let t = Trace::load(&s.csv).unwrap();
    assert!(!t.columns.mag && t.columns.temp);
    // ±2 g, no errors: exactly 1 g and no rotation, at 1125/8 Hz.
    for r in &t.samples {
        assert_eq!(r.accel_mps2, [0.0, 0.0, G_MPS2]);
        assert_eq!(r.gyro_rad_s, [0.0; 3]);
    }
    assert!((s.odr_hz - 140.625).abs() < 1e-9);
    assert!(
        ((t.samples.len() as f64) - 140.625 * 4.8).abs() < 30.0,
        "{}",
        t.samples.len()
    );
    let e = simulate(&args("no-such-thing", dir.path())).unwrap_err();
    assert!(e.to_string().contains("not a named scenario"), "{e}");
}

#[test]
fn sim_command_list_and_durations() {
    let l = list_text();
    for name in [
        "stationary",
        "tilt-steps",
        "there-and-back",
        "rounds",
        "square",
        "figure-eight",
        "rotate-in-place",
    ] {
        assert!(
            l.lines().any(|line| line.starts_with(name)),
            "{name} missing:\n{l}"
        );
    }
    assert_eq!(parse_duration("90"), Ok(90.0));
    assert_eq!(parse_duration("30m"), Ok(1800.0));
    assert_eq!(parse_duration("1.5h"), Ok(5400.0));
    assert!(parse_duration("-1").is_err());
}
