//! `reckon demo`: the whole pipeline on the simulated ICM-20948, no hardware needed.
//!
//! Each of the lab's scenarios is simulated by host-sim's register model and captured by the
//! real imu-driver through the FIFO (what `reckon sim` does), then run through the estimators
//! (what `reckon replay` and `reckon allan` do) and scored against the simulator's ground
//! truth. The report says per scenario what was estimated and how wrong it was, and where
//! the traces, estimates and plots went.
//!
//! ```text
//! cargo run --release --bin reckon -- demo
//! reckon demo --out /tmp/demo --seed 3
//! ```

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use fusion_core::complementary::Complementary;
use fusion_core::gyro_integration::{QuaternionIntegrator, StartBias};
use fusion_core::tilt::{tilt_from_level_rad, tilt_of_attitude_rad};
use host_sim::trace::{Trace, TruthSample, read_truth, truth_path};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::allan;
use crate::commands::replay::{self, Model};
use crate::commands::sim::{SimArgs, simulate};
use crate::plots::{self, AXIS_COLORS, Chart, Series, TRUTH_COLOR};

/// Arguments of `reckon demo`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon demo                      # everything into ./reckon-demo
  reckon demo --out /tmp/d --seed 3

The folder gets traces/ (canonical trace, truth and sidecar per scenario, as `reckon sim`
writes them) and one folder per scenario with estimates.csv and PNG plots; allan/ holds the
noise analysis of the stationary capture. Files the demo wrote before are replaced.")]
pub struct DemoArgs {
    /// Folder for traces, estimates and plots (created if missing).
    #[arg(long, short, default_value = "reckon-demo")]
    pub out: PathBuf,
    /// Seed of the simulated part (its biases, scale errors, clock) and of its noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the stationary capture for the Allan analysis, s.
    #[arg(long, default_value_t = 1200.0)]
    pub stationary_s: f64,
}

/// One scenario to simulate: the name `reckon sim` knows, options, and the trace's name.
struct Run<'a> {
    label: &'a str,
    scenario: &'a str,
    speed: &'a str,
    rounds: Option<u32>,
    duration_s: Option<f64>,
}

impl Run<'_> {
    /// Simulates it into `dir/traces` (replacing what an earlier demo wrote there) and loads it.
    fn simulate(&self, dir: &Path, seed: u64) -> anyhow::Result<(Trace, Vec<TruthSample>)> {
        let traces = dir.join("traces");
        for ext in ["csv", "truth.csv", "json"] {
            let old = traces.join(format!("{}.{ext}", self.label));
            if old.exists() {
                std::fs::remove_file(&old)
                    .with_context(|| format!("cannot replace {}", old.display()))?;
            }
        }
        let summary = simulate(&SimArgs {
            scenario: Some(self.scenario.to_owned()),
            list: false,
            out: traces,
            name: Some(self.label.to_owned()),
            duration: self.duration_s,
            seed,
            noise: "datasheet".into(),
            speed: self.speed.to_owned(),
            rounds: self.rounds,
            distance_m: None,
            preset: "default".into(),
            no_mag: false,
            no_temp: false,
        })?;
        if summary.lost > 0 {
            anyhow::bail!("{}: the driver lost {} samples", self.label, summary.lost);
        }
        let trace = Trace::load(&summary.csv)?;
        let truth = read_truth(truth_path(&summary.csv))?;
        Ok((trace, truth))
    }
}

/// Runs the demo and writes its report to `out`.
///
/// # Errors
/// A simulation, estimator or output file fails.
pub fn run(args: &DemoArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    writeln!(
        out,
        "reckon demo: simulated ICM-20948 (host-sim's register model, datasheet noise, part seed {}),\n\
         read by imu-driver through the FIFO at 225 Hz; no hardware.\n",
        args.seed
    )?;
    writeln!(
        out,
        "{:<22} {:<36} error against ground truth",
        "scenario", "estimate"
    )?;

    tilt_steps(dir, args.seed, out)?;
    // Each trace and the dimensions it was replayed in, for the hint at the end.
    let mut ran = vec![("tilt-steps", 3)];
    for (label, scenario, speed, rounds, dims) in [
        ("there-and-back-fast", "there-and-back", "fast", None, 1),
        ("there-and-back-slow", "there-and-back", "slow", None, 1),
        ("rounds", "rounds", "slow", Some(10), 1),
        ("square", "square", "slow", None, 2),
    ] {
        let run = Run {
            label,
            scenario,
            speed,
            rounds,
            duration_s: None,
        };
        dead_reckoning(&run, dims, dir, args.seed, out)?;
        ran.push((label, dims));
    }
    stationary(dir, args.seed, args.stationary_s, out)?;
    ran.push(("stationary", 3));

    writeln!(
        out,
        "\nwrote: traces (CSV + truth + sidecar) in {0}/traces/; estimates.csv and plots in \
         {0}/<scenario>/; Allan plots, JSON and imu.yaml in {0}/allan/",
        dir.display()
    )?;
    // `replay` would run the sim's traces in 3-D without `--dims`.
    writeln!(
        out,
        "replay a trace yourself, in the dimensions the demo ran it (--json for one JSON object):"
    )?;
    for (label, dims) in ran {
        writeln!(
            out,
            "  reckon replay {}/traces/{label}.csv --dims {dims}",
            dir.display()
        )?;
    }
    Ok(())
}

/// The tilt error, degrees: the difference of two tilts from level (the lab's Part I
/// compares angles from level; the angle between the two "up" directions is larger when the
/// estimate leans the other way).
fn tilt_error_deg(estimated_rad: f32, true_rad: f32) -> f64 {
    f64::from((estimated_rad - true_rad).abs()).to_degrees()
}

fn q_from(t: &TruthSample) -> UnitQuaternion<f32> {
    let [w, x, y, z] = t.q_nb.map(|v| v as f32);
    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
}

/// RMS and maximum of a series of errors.
#[derive(Default)]
struct Stats {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl Stats {
    fn push(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e);
        self.n += 1;
    }

    fn rms(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

/// The lab's Part I: tilt from the accelerometer, the gyro, a complementary filter and the
/// AHRS against the true tilt over the `tilt-steps` scenario.
fn tilt_steps(dir: &Path, seed: u64, out: &mut dyn Write) -> anyhow::Result<()> {
    let run = Run {
        label: "tilt-steps",
        scenario: "tilt-steps",
        speed: "slow",
        rounds: None,
        duration_s: None,
    };
    let (trace, truth) = run.simulate(dir, seed)?;
    // The AHRS as `reckon run` and `reckon replay` run it (level from the first still
    // period, gyro bias from every still sample).
    let r = replay::replay(
        &trace,
        Some(truth.clone()),
        &replay::options(3, Model::Default, false),
    )?;

    // The lab's gyro calibration: the mean rate over the first second, when the board is still.
    let mut start_bias = StartBias::new(crate::commands::tilt::GYRO_BIAS_WINDOW_S);
    for s in &trace.samples {
        start_bias.update(s.t_ns, &Vector3::from(s.gyro_rad_s.map(|v| v as f32)));
        if start_bias.done() {
            break;
        }
    }
    let bias = start_bias.bias_rad_s();

    let mut gyro_only = QuaternionIntegrator::new(q_from(&truth[0]));
    let mut complementary = Complementary::new(1.0);
    let names = [
        "AHRS (reckon run)",
        "accelerometer only",
        "complementary, tau 1 s",
        "gyro only, start bias removed",
    ];
    let mut stats: [Stats; 4] = Default::default();
    let mut curves: [Vec<(f64, f64)>; 5] = Default::default();
    let mut last_t = trace.samples[0].t_ns;
    for ((s, t), e) in trace.samples.iter().zip(&truth).zip(&r.estimates) {
        let dt_s = (s.t_ns - last_t) as f32 * 1e-9;
        last_t = s.t_ns;
        let gyro = Vector3::from(s.gyro_rad_s.map(|v| v as f32)) - bias;
        let accel = Vector3::from(s.accel_mps2.map(|v| v as f32));
        let true_tilt = tilt_of_attitude_rad(&q_from(t));
        let tilts = [
            e.tilt_deg.to_radians(),
            tilt_from_level_rad(&accel).unwrap_or(f32::NAN),
            {
                complementary.update(&gyro, &accel, dt_s);
                tilt_of_attitude_rad(&complementary.quaternion())
            },
            tilt_of_attitude_rad(&gyro_only.update(&gyro, dt_s)),
        ];
        let time_s = s.t_s();
        curves[0].push((time_s, f64::from(true_tilt).to_degrees()));
        for (i, tilt) in tilts.iter().enumerate() {
            stats[i].push(tilt_error_deg(*tilt, true_tilt));
            curves[i + 1].push((time_s, f64::from(*tilt).to_degrees()));
        }
    }
    for (i, (name, s)) in names.iter().zip(&stats).enumerate() {
        let scenario = if i == 0 { "tilt-steps" } else { "" };
        writeln!(
            out,
            "{scenario:<22} {:<36} RMS {:.2}°, max {:.2}° (tilt from level)",
            format!("tilt, {name}"),
            s.rms(),
            s.max
        )?;
    }
    let plot_dir = dir.join("tilt-steps");
    std::fs::create_dir_all(&plot_dir)?;
    let colors = [
        TRUTH_COLOR,
        AXIS_COLORS[0],
        AXIS_COLORS[1],
        AXIS_COLORS[2],
        plotters::style::RGBColor(148, 103, 189),
    ];
    let labels = ["truth", names[0], names[1], names[2], names[3]];
    let chart = Chart {
        title: "tilt from level, tilt-steps".into(),
        x_label: "t [s]",
        y_label: "tilt [deg]",
        series: curves
            .into_iter()
            .zip(labels)
            .zip(colors)
            .enumerate()
            .map(|(i, ((points, label), color))| Series {
                label,
                points,
                color,
                dashed: i == 0,
            })
            .collect(),
        equal_axes: false,
    };
    plots::draw(&chart, &plot_dir.join("tilt.png"))?;
    replay::write_outputs(&r, &plot_dir, true)?;
    Ok(())
}

/// Parts II–III: the default estimator, with and without smoothing, and the lab's seed
/// preset, on one scenario.
fn dead_reckoning(
    run: &Run<'_>,
    dims: u8,
    dir: &Path,
    seed: u64,
    out: &mut dyn Write,
) -> anyhow::Result<()> {
    let (trace, truth) = run.simulate(dir, seed)?;
    let rows = [
        (format!("position, default {dims}-D"), Model::Default, false),
        (
            format!("position, default {dims}-D + RTS"),
            Model::Default,
            true,
        ),
        (format!("position, lab seed {dims}-D"), Model::Seed, false),
    ];
    for (i, (name, model, smooth)) in rows.into_iter().enumerate() {
        let r = replay::replay(
            &trace,
            Some(truth.clone()),
            &replay::options(dims, model, smooth),
        )?;
        let m = &r.metrics;
        let mut line = format!("back at start {}", metres(m.track.final_distance_m));
        if let Some(t) = &m.truth {
            let _ = write!(
                line,
                ", peak {:.3} m of {:.3} m ({:+.1} %), RMS {}",
                m.track.max_displacement_m,
                t.true_peak_displacement_m,
                100.0 * t.peak_displacement_error,
                metres(t.rms_error_m)
            );
        }
        let scenario = if i == 0 { run.label } else { "" };
        writeln!(out, "{scenario:<22} {name:<36} {line}")?;
        if i == 0 {
            replay::write_outputs(&r, &dir.join(run.label), true)?;
        }
    }
    Ok(())
}

/// A stationary capture: attitude drift, and the Allan analysis recovering the simulated
/// sensor's noise.
fn stationary(dir: &Path, seed: u64, duration_s: f64, out: &mut dyn Write) -> anyhow::Result<()> {
    let run = Run {
        label: "stationary",
        scenario: "stationary",
        speed: "slow",
        rounds: None,
        duration_s: Some(duration_s),
    };
    let (trace, truth) = run.simulate(dir, seed)?;
    let r = replay::replay(
        &trace,
        Some(truth),
        &replay::options(3, Model::Default, false),
    )?;
    let settle_ns = trace.samples[0].t_ns + 10_000_000_000;
    let drift = trace
        .samples
        .iter()
        .zip(&r.estimates)
        .filter(|(s, _)| s.t_ns >= settle_ns)
        .map(|(_, e)| f64::from(e.tilt_deg))
        .fold(0.0, f64::max);
    let label = format!("stationary {:.0} min", duration_s / 60.0);
    writeln!(
        out,
        "{label:<22} {:<36} max {drift:.2}° after 10 s; position {} from the start",
        "tilt, AHRS",
        metres(r.metrics.track.final_distance_m)
    )?;

    let input = allan::Input::from_samples(&trace.path, &trace.samples, None)?;
    let report = allan::analyze(input, &allan::Options::default());
    let allan_dir = dir.join("allan");
    report.write_outputs(&allan_dir)?;
    let configured = fusion_core::noise::ImuNoise::DATASHEET;
    let noise = report
        .imu_noise()
        .context("the Allan analysis found no white-noise level")?;
    let gyro = |n: &[f32; 3]| n.map(|v| f64::from(v).to_degrees());
    let accel = |n: &[f32; 3]| n.map(|v| f64::from(v) / host_sim::trace::G_MPS2 * 1e6);
    writeln!(
        out,
        "{:<22} {:<36} N = {} °/s/√Hz (simulated {:.4})",
        "",
        "gyro white noise, Allan x/y/z",
        triple(gyro(&noise.gyro.noise_density), 4),
        gyro(&configured.gyro.noise_density)[0]
    )?;
    writeln!(
        out,
        "{:<22} {:<36} N = {} µg/√Hz (simulated {:.0})",
        "",
        "accel white noise, Allan x/y/z",
        triple(accel(&noise.accel.noise_density), 0),
        accel(&configured.accel.noise_density)[0]
    )?;
    Ok(())
}

fn triple(v: [f64; 3], decimals: usize) -> String {
    format!("{:.d$} {:.d$} {:.d$}", v[0], v[1], v[2], d = decimals)
}

fn metres(v: f64) -> String {
    if v < 1.0 {
        format!("{:.1} cm", v * 100.0)
    } else {
        format!("{v:.2} m")
    }
}
