//! `reckon record` of a simulated scenario, then `reckon replay` of the trace: the files are
//! what they should be, and the replayed estimates reproduce the ground truth within the
//! dead-reckoning issue's limits.

use std::path::Path;

use fusion_core::seed::SeedQ;
use host_sim::trace::{Sidecar, Trace, read_truth, truth_path};
use reckon::commands::replay::{self, Model};
use reckon_tests::{arg, reckon};

#[test]
#[expect(clippy::too_many_lines, reason = "one scenario, checked step by step")]
fn runtime_record_then_replay_reproduces_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let name = dir.path().join("tab");
    let name_s = name.to_str().unwrap();
    reckon(&[
        "record",
        "--sim",
        "there-and-back",
        "--seed",
        "2",
        "--out",
        name_s,
        "--duration",
        "20s",
        "--note",
        "6 ft there and back along x",
    ])
    .unwrap();

    // Never overwritten unless told.
    let e = reckon(&[
        "record",
        "--sim",
        "stationary",
        "--out",
        name_s,
        "--duration",
        "1s",
    ])
    .unwrap_err();
    assert!(format!("{e:#}").contains("exists"), "{e:#}");

    let csv = dir.path().join("tab.csv");
    let trace = Trace::load(&csv).unwrap();
    let truth = read_truth(truth_path(&csv)).unwrap();
    let odr = trace.sidecar.as_ref().unwrap().rate_hz.unwrap();
    // The part's clock is off by up to ±9 %; the corrected rate is what timestamps use.
    assert!((odr - 225.0).abs() < 225.0 * 0.09, "corrected ODR {odr}");
    let period_ns = (trace.samples[1000].t_ns - trace.samples[0].t_ns) as f64 / 1000.0;
    assert!((period_ns - 1e9 / odr).abs() < 1.0, "{period_ns} ns");
    assert_eq!(trace.samples.len(), (20.0 * odr).ceil() as usize);
    assert_eq!(truth.len(), trace.samples.len());
    assert!(
        trace
            .samples
            .iter()
            .zip(&truth)
            .all(|(s, t)| s.t_ns == t.t_ns)
    );
    assert!(trace.columns.mag && trace.columns.temp);

    let side: &Sidecar = trace.sidecar.as_ref().unwrap();
    assert_eq!(side.scenario.as_deref(), Some("there-and-back"));
    assert_eq!(side.extra["status"], "complete");
    assert_eq!(side.extra["note"], "6 ft there and back along x");
    assert_eq!(side.extra["lost_samples"], 0);
    assert_eq!(side.extra["software"]["name"], "reckon");
    assert!(side.extra["output_data_rate_hz"]["timebase_correction_pll"].is_number());
    assert!(side.extra["temperature_c"]["mean"].as_f64().unwrap() > 0.0);
    assert!(side.extra["device"]["config"]["accel_range"].is_string());
    let gt = side.ground_truth.as_ref().unwrap();
    assert_eq!(gt.returns_to_start, Some(true));
    // The simulated part, as `reckon sim` states it: the one seed 2 draws.
    assert_eq!(side.extra["truth_csv"], "tab.truth.csv");
    assert_eq!(side.extra["seed"], 2);
    assert_eq!(side.extra["noise_profile"], "datasheet");
    let scenario =
        host_sim::scenario::build("there-and-back", &host_sim::scenario::Options::default())
            .unwrap();
    let errors = host_sim::errors::SensorErrors::datasheet();
    let hat = host_sim::device::SenseHat::new(scenario.trajectory, &errors, 2);
    assert_eq!(
        side.extra["simulated_part"],
        serde_json::to_value(hat.sensor().part()).unwrap()
    );

    // Replay: the default estimator, and the lab's seed preset for comparison.
    let r = replay::replay(
        &trace,
        Some(truth.clone()),
        &replay::options(3, Model::Default, false),
    )
    .unwrap();
    let s = &r.score;
    let t = s.truth.as_ref().unwrap();
    eprintln!(
        "default: final error {:.3} m, peak {:.3} m, rms {:.3} m",
        t.final_error_m, s.track.max_displacement_m, t.rms_error_m
    );
    // The dead-reckoning issue: there-and-back (slow) back-at-start error within 12 cm,
    // peak displacement within 3 % of 6 ft.
    assert!(t.final_error_m <= 0.12, "{t:?}");
    assert!(
        (s.track.max_displacement_m - 1.8288).abs() <= 0.03 * 1.8288,
        "{s:?}"
    );
    assert_eq!(s.track.samples, trace.samples.len());
    assert!(s.final_tilt_deg.abs() < 3.0);

    let seed =
        replay::replay(&trace, Some(truth), &replay::options(1, Model::Seed, false)).unwrap();
    assert_eq!(seed.score.track.samples, trace.samples.len());

    // The files and the one JSON object.
    let out = dir.path().join("replay");
    let written = replay::write_outputs(&r, &out, true).unwrap();
    assert!(written.iter().any(|p| p.ends_with("estimates.csv")));
    let rows = std::fs::read_to_string(out.join("estimates.csv")).unwrap();
    assert_eq!(rows.lines().count(), trace.samples.len() + 1);
    let j = replay::json(&r);
    for key in [
        "samples",
        "duration_s",
        "final_position_m",
        "final_distance_m",
        "max_displacement_m",
        "path_length_m",
        "final_roll_deg",
        "final_pitch_deg",
        "final_yaw_deg",
        "final_tilt_deg",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    assert_eq!(j["final_position_m"].as_array().unwrap().len(), 3);
    assert!(j["truth"]["final_error_m"].is_number());
    // The body-frame accelerometer bias the default estimator learned; the seed has none.
    let learned = r.metrics.body_accel_bias_mps2.unwrap();
    let b = j["body_accel_bias_mps2"].as_array().unwrap();
    assert_eq!(b.len(), 3);
    assert!((b[1].as_f64().unwrap() - learned[1]).abs() < 1e-12, "{b:?}");
    assert!(replay::json(&seed)["body_accel_bias_mps2"].is_null());
    // A 225 Hz recording with stops: nothing in it limits dead reckoning.
    assert_eq!(j["notes"], serde_json::json!([]));
    for f in ["position.png", "trajectory.png", "error_vs_distance.png"] {
        assert!(Path::new(&out.join(f)).exists(), "{f}");
    }

    // The command itself, end to end.
    reckon(&[
        "replay",
        csv.to_str().unwrap(),
        "--out",
        dir.path().join("r2").to_str().unwrap(),
        "--no-plots",
        "--json",
    ])
    .unwrap();
    assert!(dir.path().join("r2/estimates.csv").exists());
}

#[test]
fn runtime_replay_names_file_and_line_of_a_bad_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(
        &csv,
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n0,0,0,0,0,0,9.8\n1,0,0,0,0,0\n",
    )
    .unwrap();
    let e = reckon(&["replay", csv.to_str().unwrap(), "--no-plots"]).unwrap_err();
    assert!(
        format!("{e:#}").contains("bad.csv:3: expected 7 columns, found 6"),
        "{e:#}"
    );
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_replay_scores_every_lab_trace() {
    let Some(dir) = reckon_tests::shared_dir() else {
        panic!("RECKON_SHARED_DIR is not set and ../shared is missing");
    };
    let mut n = 0;
    for entry in std::fs::read_dir(dir.join("traces")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "csv") {
            continue;
        }
        let trace = Trace::load(&path).unwrap();
        let r = replay::replay(&trace, None, &replay::options(3, Model::Default, false))
            .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let j = replay::json(&r);
        assert_eq!(j["samples"], trace.samples.len(), "{}", path.display());
        assert!(
            j["final_distance_m"].as_f64().unwrap().is_finite(),
            "{}",
            path.display()
        );
        // The sidecars state their ground truth; it is compared.
        assert!(j.get("stated_truth").is_some(), "{}", path.display());
        n += 1;
    }
    assert!(n >= 10, "{n} traces");
}

/// The last row's position of a replay's `estimates.csv`, m.
fn final_position(estimates_csv: &Path) -> [f64; 3] {
    let text = std::fs::read_to_string(estimates_csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    ["p_x_m", "p_y_m", "p_z_m"].map(|c| last[col(c)].parse().unwrap())
}

#[test]
fn runtime_replay_tuned_from_an_allan_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |name: &str| d.join(name).to_str().unwrap().to_owned();
    let (out, still, trip) = (p(""), p("still.csv"), p("trip.csv"));
    // Two minutes of the part at rest, analysed; then a trip of the same part.
    for (scenario, name, extra) in [
        ("stationary", "still", ["--duration", "120"]),
        ("there-and-back", "trip", ["--speed", "fast"]),
    ] {
        let mut args = vec![
            "sim", scenario, "--seed", "4", "--out", &out, "--name", name,
        ];
        args.extend(extra);
        reckon(&args).unwrap();
    }
    reckon(&["allan", &still, "--out", &p("still_allan")]).unwrap();
    let allan_json = p("still_allan/allan.json");
    reckon(&[
        "replay",
        &trip,
        "--noise",
        &allan_json,
        "--out",
        &p("tuned"),
        "--no-plots",
    ])
    .unwrap();
    reckon(&["replay", &trip, "--out", &p("datasheet"), "--no-plots"]).unwrap();
    let tuned = final_position(&d.join("tuned/estimates.csv"));
    let datasheet = final_position(&d.join("datasheet/estimates.csv"));

    // What the flag did is what the library does with the same file's noise.
    let noise = reckon::allan::AllanJson::read_imu_noise(Path::new(&allan_json)).unwrap();
    assert_ne!(noise, fusion_core::noise::ImuNoise::DATASHEET);
    let mut options = replay::options(3, Model::Default, false);
    if let reckon::dead_reckoning::Estimator::Default(s) = &mut options.estimator {
        s.noise = noise;
    }
    let trace = Trace::load(&trip).unwrap();
    let library = replay::replay(&trace, None, &options).unwrap();
    let last = library.estimates.last().unwrap().position_m;
    for i in 0..3 {
        assert!(
            (tuned[i] - f64::from(last[i])).abs() < 1e-6,
            "{tuned:?} {last:?}"
        );
    }
    assert!(
        (0..3).any(|i| (tuned[i] - datasheet[i]).abs() > 1e-6),
        "the noise changed nothing: {tuned:?} {datasheet:?}"
    );

    // A file that is not there, or a seed preset asked to take it, are errors.
    let e = reckon(&["replay", &trip, "--noise", &p("nope.json"), "--no-plots"]).unwrap_err();
    assert!(format!("{e:#}").contains("nope.json"), "{e:#}");
    let e = reckon(&[
        "replay",
        &trip,
        "--model",
        "seed",
        "--noise",
        &allan_json,
        "--no-plots",
    ])
    .unwrap_err();
    assert!(format!("{e:#}").contains("seed preset"), "{e:#}");

    // Noise no still IMU has is refused, naming the file and the entry, before the filter
    // fails on it as if the trace were bad.
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&allan_json).unwrap()).unwrap();
    for v in [0.0, -1.0, 1e300_f64] {
        let mut bad = good.clone();
        bad["noise"]["accel_x"]["white_noise"] = v.into();
        let path = p("bad_noise.json");
        std::fs::write(&path, bad.to_string()).unwrap();
        let e = reckon(&["replay", &trip, "--noise", &path, "--no-plots"]).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains(&format!(
                "bad_noise.json: `noise.accel_x.white_noise` is {v:e}"
            )),
            "{msg}"
        );
    }
}

/// `reckon sim there-and-back` into `dir` as `name`; returns the trace's path.
fn sim_trip(dir: &Path, name: &str) -> String {
    let out = dir.to_str().unwrap();
    reckon(&[
        "sim",
        "there-and-back",
        "--seed",
        "5",
        "--out",
        out,
        "--name",
        name,
    ])
    .unwrap();
    dir.join(format!("{name}.csv")).to_str().unwrap().to_owned()
}

#[test]
fn runtime_replay_runs_a_1d_scenario_in_1d_unless_told() {
    let dir = tempfile::tempdir().unwrap();
    let trip = sim_trip(dir.path(), "lab");
    let side = dir.path().join("lab.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
    v["scenario"] = "there_and_back_1d".into();
    std::fs::write(&side, v.to_string()).unwrap();
    let estimates = |name: &str, flags: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "replay",
            &trip,
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(flags);
        reckon(&args).unwrap();
        std::fs::read_to_string(out.join("estimates.csv")).unwrap()
    };
    let unflagged = estimates("none", &[]);
    assert!(unflagged == estimates("one", &["--dims", "1"]));
    assert!(unflagged != estimates("three", &["--dims", "3"]));
}

#[test]
fn runtime_replay_refuses_smoothing_the_seed_preset() {
    let dir = tempfile::tempdir().unwrap();
    let trip = sim_trip(dir.path(), "trip");
    let e = reckon(&["replay", &trip, "--model", "seed", "--smooth", "--no-plots"]).unwrap_err();
    assert_eq!(
        format!("{e:#}"),
        "--smooth smooths the default estimator; the seed preset has no smoother"
    );
    assert!(!dir.path().join("trip-replay").exists());
}

#[test]
fn runtime_replay_never_overwrites_its_input_and_replaces_an_old_replay() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let trip = sim_trip(d, "trip");
    let rows = std::fs::read_to_string(&trip).unwrap().lines().count();

    // A trace called estimates.csv replayed into its own folder.
    std::fs::create_dir(d.join("x")).unwrap();
    let input = d.join("x/estimates.csv");
    std::fs::copy(&trip, &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let x = d.join("x");
    let e = reckon(&[
        "replay",
        input.to_str().unwrap(),
        "--out",
        x.to_str().unwrap(),
    ])
    .unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.ends_with("x/estimates.csv: replay writes its estimates.csv there, over this input; choose another --out"),
        "{msg}"
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);
    assert!(!x.join("position.png").exists());

    // A trace with truth, then one without into the same folder: the old error plot goes.
    let out = d.join("r");
    let out_s = out.to_str().unwrap();
    reckon(&["replay", &trip, "--out", out_s]).unwrap();
    assert!(out.join("error_vs_distance.png").exists());
    std::fs::create_dir(d.join("bare")).unwrap();
    let bare = d.join("bare/other.csv");
    std::fs::copy(&trip, &bare).unwrap();
    reckon(&["replay", bare.to_str().unwrap(), "--out", out_s]).unwrap();
    assert!(!out.join("error_vs_distance.png").exists());
    assert!(out.join("position.png").exists());
    let estimates = std::fs::read_to_string(out.join("estimates.csv")).unwrap();
    assert_eq!(estimates.lines().count(), rows);
    // Again without plots: none of the old ones is left.
    reckon(&[
        "replay",
        bare.to_str().unwrap(),
        "--out",
        out_s,
        "--no-plots",
    ])
    .unwrap();
    for f in ["position.png", "trajectory.png"] {
        assert!(!out.join(f).exists(), "{f}");
    }
    assert!(out.join("estimates.csv").exists());
}

#[test]
fn runtime_replay_counts_a_gyro_offset_that_moved() {
    use host_sim::quick::{SimSpec, simulate};
    use host_sim::scenario::{self, Options as ScenarioOptions};
    let sc = scenario::build(
        "there-and-back",
        &ScenarioOptions {
            hold_s: Some(6.0),
            ..ScenarioOptions::default()
        },
    )
    .unwrap();
    let clean = Trace {
        samples: simulate(&SimSpec::new(sc, 3)).imu,
        ..Trace::default()
    };
    let mut jumped = clean.clone();
    for s in jumped
        .samples
        .iter_mut()
        .filter(|s| s.t_ns >= 2_000_000_000)
    {
        s.gyro_rad_s[0] += 0.04;
        s.gyro_rad_s[2] -= 0.03;
    }
    let options = replay::options(3, Model::Default, false);
    let counts = |t: &Trace| {
        let m = replay::replay(t, None, &options).unwrap().metrics;
        (m.gyro_bias_relearned, m.relevels, m.track.final_distance_m)
    };
    let (relearned, relevels, clean_m) = counts(&clean);
    assert_eq!((relearned, relevels), (0, 0));
    let (relearned, relevels, back_m) = counts(&jumped);
    println!("back at start: {back_m:.3} m after the jump, {clean_m:.3} m without");
    assert_eq!((relearned, relevels), (1, 1));
    // (Measured: 6.9 cm against 3.8 cm on the slow trip; without learning it again the trip
    // is lost by tens of metres.)
    assert!(
        back_m < clean_m + 0.1,
        "{back_m} m, {clean_m} m without the jump"
    );
}

#[test]
fn runtime_replay_refuses_a_truth_row_at_another_time() {
    let dir = tempfile::tempdir().unwrap();
    let trip = sim_trip(dir.path(), "trip");
    let truth = dir.path().join("trip.truth.csv");
    let text = std::fs::read_to_string(&truth).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let (stamp, rest) = lines[99].split_once(',').unwrap();
    lines[99] = format!("{},{rest}", stamp.parse::<i64>().unwrap() + 7);
    std::fs::write(&truth, lines.join("\n") + "\n").unwrap();
    let e = reckon(&["replay", &trip, "--no-plots"]).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("trip.truth.csv:100: the truth row is at "),
        "{msg}"
    );
    assert!(!dir.path().join("trip-replay").exists());
}

/// Replay has no magnetometer: its x is where body x pointed at the start. The same 1 m trip
/// along body x, started facing east, north or 200° round, is scored the same against the
/// ENU truth (before, facing north was scored 1.4 m and 91° off).
#[test]
fn runtime_replay_scores_a_trip_the_same_whichever_way_it_starts() {
    use host_sim::quick::{SimSpec, simulate};
    use host_sim::scenario::{Scenario, parse_segments};
    let errors = |yaw_deg: f64| {
        let (c, s) = (yaw_deg.to_radians().cos(), yaw_deg.to_radians().sin());
        let text =
            format!("start 0 0 0 attitude 0 0 {yaw_deg}\nhold 3\nmove {c} {s} 0 in 4\nhold 3\n");
        let sc = Scenario {
            name: "turned".into(),
            trajectory: parse_segments(&text).unwrap().build(),
            truth: host_sim::trace::GroundTruth::default(),
        };
        let out = simulate(&SimSpec::new(sc, 1));
        let trace = Trace {
            samples: out.imu,
            ..Trace::default()
        };
        let options = replay::options(3, Model::Default, false);
        let r = replay::replay(&trace, Some(out.truth), &options).unwrap();
        let t = r.score.truth.unwrap();
        let m = r.metrics.truth.unwrap();
        assert_eq!(m.rms_error_m, t.rms_error_m, "one computation");
        (
            t.final_error_m,
            t.rms_error_m,
            t.final_attitude_error_deg.unwrap(),
            t.true_final_position_m,
        )
    };
    let east = errors(0.0);
    println!("facing east: {east:?}");
    assert!(east.0 < 0.05 && east.2 < 2.0, "{east:?}");
    for yaw_deg in [90.0, 200.0] {
        let e = errors(yaw_deg);
        println!("facing {yaw_deg}°: {e:?}");
        assert!(
            (e.0 - east.0).abs() < 2e-3,
            "{yaw_deg}°: {e:?} against {east:?}"
        );
        assert!(
            (e.1 - east.1).abs() < 2e-3,
            "{yaw_deg}°: {e:?} against {east:?}"
        );
        assert!(
            (e.2 - east.2).abs() < 0.05,
            "{yaw_deg}°: {e:?} against {east:?}"
        );
        // The truth is given in the estimate's frame: 1 m along x.
        assert!((e.3[0] - 1.0).abs() < 1e-6 && e.3[1].abs() < 1e-6, "{e:?}");
    }
}

#[test]
fn runtime_replay_runs_the_seed_preset_with_either_lab_q() {
    let dir = tempfile::tempdir().unwrap();
    let trip = sim_trip(dir.path(), "trip");
    let estimates = |name: &str, flags: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["replay", &trip, "--no-plots", "--out", arg(&out)];
        args.extend(flags);
        reckon(&args).unwrap();
        final_position(&out.join("estimates.csv"))
    };
    let seed_1d = ["--model", "seed", "--dims", "1"];
    let unflagged = estimates("none", &seed_1d);
    let code = estimates("code", &[&seed_1d[..], &["--seed-q", "code"]].concat());
    let text = estimates("text", &[&seed_1d[..], &["--seed-q", "text"]].concat());
    assert_eq!(unflagged, code);
    // What the flags ran is the README lab table's columns (`reckon_tests::lab::seed`).
    let trace = Trace::load(&trip).unwrap();
    for (q, got) in [(SeedQ::Code, code), (SeedQ::Text, text)] {
        let r = replay::replay(&trace, None, &reckon_tests::lab::seed(q)).unwrap();
        let last = r.estimates.last().unwrap().position_m;
        for i in 0..3 {
            assert!(
                (got[i] - f64::from(last[i])).abs() < 1e-6,
                "{q:?}: {got:?} {last:?}"
            );
        }
    }
    assert_ne!(code, text);

    // The default estimator has no seed Q; nothing is written.
    let out = dir.path().join("refused");
    let e = reckon(&["replay", &trip, "--seed-q", "text", "--out", arg(&out)]).unwrap_err();
    assert_eq!(
        format!("{e:#}"),
        "--seed-q sets the seed preset's Q (with --model seed); the default estimator's comes \
         from the sensor's noise (--noise)"
    );
    assert!(!out.exists());
}

/// `path` replayed as a trace: the error.
fn replay_error(path: &Path) -> String {
    let out = path.with_extension("out");
    let e = reckon(&["replay", arg(path), "--no-plots", "--out", arg(&out)]).unwrap_err();
    format!("{e:#}")
}

#[test]
fn runtime_replay_says_what_a_file_that_is_no_trace_is() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let trip = sim_trip(d, "trip");
    reckon(&["replay", &trip, "--no-plots", "--out", arg(&d.join("r"))]).unwrap();

    let msg = replay_error(&d.join("r/estimates.csv"));
    assert!(
        msg.ends_with(
            "r/estimates.csv: an estimates file (the `seq,t_s,q_w,…` columns `reckon replay` and \
             `reckon monitor --record` write), not a trace: replay the trace the estimates came \
             from (its header starts `#timestamp [ns],w_RS_S_x [rad s^-1],…`)"
        ),
        "{msg}"
    );
    let trip_stem = d.join("trip");
    let stem = trip_stem.display();
    let hint = format!(
        "; pass the trace CSV, {stem}.csv (replay reads {stem}.json and {stem}.truth.csv beside it)"
    );
    let msg = replay_error(&d.join("trip.json"));
    assert!(
        msg.contains("trip.json:1: expected a header starting with `#timestamp [ns]`, found \"{\""),
        "{msg}"
    );
    assert!(msg.ends_with(&hint), "{msg}");
    let msg = replay_error(&d.join("trip.truth.csv"));
    assert!(msg.contains("trip.truth.csv:1: bad header"), "{msg}");
    assert!(msg.ends_with(&hint), "{msg}");

    for (name, text) in [("empty.csv", ""), ("blank.csv", "\n \n")] {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        assert_eq!(
            replay_error(&p),
            format!(
                "{}: the file is empty; a trace CSV starts with the header \
                 `#timestamp [ns],w_RS_S_x [rad s^-1],…`",
                p.display()
            )
        );
    }
    // Another first line keeps the plain message.
    let p = d.join("other.csv");
    std::fs::write(&p, "time,gx\n0,1\n").unwrap();
    let msg = replay_error(&p);
    assert!(
        msg.ends_with(":1: expected a header starting with `#timestamp [ns]`, found \"time,gx\""),
        "{msg}"
    );
}

#[test]
fn runtime_replay_of_an_unfinished_recording_ignores_its_stated_truth() {
    let dir = tempfile::tempdir().unwrap();
    let trip = sim_trip(dir.path(), "trip");
    let mut trace = Trace::load(&trip).unwrap();
    let truth = read_truth(truth_path(Path::new(&trip))).unwrap();
    // Cut off mid-move, as a killed recorder leaves it: on the way out.
    let n = trace.samples.len() / 4;
    trace.samples.truncate(n);
    let truth = truth[..n].to_vec();
    let options = replay::options(1, Model::Default, false);
    let run = |trace: &Trace| {
        let r = replay::replay(trace, Some(truth.clone()), &options).unwrap();
        replay::json(&r)
    };
    let status = |trace: &mut Trace, s: &str| {
        let side = trace.sidecar.as_mut().unwrap();
        side.extra.insert("status".into(), s.into());
    };

    // Finished (or no status at all): the stated truth is compared, and the cut end has no
    // stop after the move.
    status(&mut trace, "complete");
    let complete = run(&trace);
    assert!(complete["stated_truth"].is_object(), "{complete}");
    let no_stop = "no zero-velocity update after the board began to move";
    let notes = |j: &serde_json::Value| -> Vec<String> {
        j["notes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_owned())
            .collect()
    };
    assert!(
        notes(&complete).iter().any(|n| n.starts_with(no_stop)),
        "{complete}"
    );

    status(&mut trace, "recording");
    let killed = run(&trace);
    assert!(killed["stated_truth"].is_null(), "{killed}");
    // The per-sample truth still is.
    assert_eq!(killed["truth"], complete["truth"]);
    let notes = notes(&killed);
    let side = host_sim::trace::sidecar_path(Path::new(&trip));
    assert_eq!(
        notes[0],
        format!(
            "{}: status \"recording\": the recording did not finish (the recorder was stopped \
             or killed) and may end mid-move, so the ground truth it states (distances, return \
             to the start) is not compared; the truth file, if any, still is",
            side.display()
        )
    );
    assert!(!notes.iter().any(|n| n.starts_with(no_stop)), "{notes:?}");
    // The text summary has no stated-truth lines either.
    let r = replay::replay(&trace, None, &options).unwrap();
    let lines = replay::summary(&r, Path::new(&trip));
    assert!(
        !lines.iter().any(|l| l.contains("stated truth")),
        "{lines:#?}"
    );
}
