//! `reckon tilt`: the lab's gravity level, live in the terminal: tilt by accelerometer, gyro and fusion.

use std::collections::VecDeque;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use fusion_core::calibration::AccelCalibration;
use fusion_core::gyro_integration::{QuaternionIntegrator, StartBias};
use fusion_core::tilt::{tilt_from_level_rad, tilt_of_attitude_rad};
use nalgebra::{UnitQuaternion, Vector3};
use ratatui::crossterm::event::{self, Event, KeyCode, KeyModifiers};
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph};

use crate::commands::calibrate::accel::accel_calibration;
use crate::config::Config;
use crate::io::StopFlag;
use crate::pipeline::device::DeviceArgs;
use crate::pipeline::fusion::{Fusion, FusionSettings};
use crate::pipeline::{Flow, Reading, drive};

/// Arguments of `reckon tilt`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon tilt                          # the HAT's IMU; q, Esc or Ctrl-C quits
  reckon tilt --sim tilt-steps             # the simulator tilting the board
  ssh -t pi@raspberrypi.local reckon tilt
  reckon tilt --sim tilt-steps --duration 10s | tee tilt.txt   # not a terminal: lines of numbers
  reckon tilt --accel-cal six.accelcal.json   # the accelerometer's bias and scale removed

The chart scrolls the angle from level (degrees) by the accelerometer alone (noisy, upset by
motion), the gyro integrated from the start less its mean rate over the first second (keep
the board still then; smooth, drifts), and the AHRS fusion of both.")]
#[expect(
    clippy::doc_markdown,
    reason = "the doc comments are the --help text, where backticks would show"
)]
pub struct TiltArgs {
    /// Where the samples come from.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Seconds of history on the chart.
    #[arg(long, default_value_t = 20.0)]
    pub window: f64,
    /// Screen refreshes per second (at least 10).
    #[arg(long, default_value_t = 20.0)]
    pub fps: f64,
    /// Stop after this much sensor time.
    #[arg(long, value_parser = crate::cli::parse_duration)]
    pub duration: Option<Duration>,
    /// Correct every accelerometer sample by this calibration from `reckon calibrate accel
    /// SIX.csv` (bias and scale per axis) before the tilts [config: run.accel_cal].
    #[arg(long, value_name = "FILE")]
    pub accel_cal: Option<PathBuf>,
}

/// One moment of the three tilts, degrees from level.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TiltPoint {
    /// Sensor time, s.
    pub t_s: f64,
    /// From the accelerometer alone.
    pub accel_deg: f64,
    /// From the gyro integrated from the start (levelled by the first accelerometer sample),
    /// less its mean rate over the first second, the lab's gyro calibration ([`StartBias`]).
    pub gyro_deg: f64,
    /// From the AHRS (levelled by the first still period, given the gyro bias every still
    /// sample measures), as `run`.
    pub fusion_deg: f64,
}

/// How long the gyro's start bias is averaged over, s (the lab's calibration second).
pub const GYRO_BIAS_WINDOW_S: f32 = 1.0;

/// The three tilt estimators.
pub struct TiltTracker {
    accel_cal: Option<AccelCalibration>,
    fusion: Fusion,
    gyro: Option<QuaternionIntegrator>,
    gyro_bias: StartBias,
    last_t_ns: Option<i64>,
}

impl Default for TiltTracker {
    fn default() -> Self {
        Self::new(None)
    }
}

impl TiltTracker {
    /// Fresh estimators, correcting the accelerometer with `accel_cal` when given.
    #[must_use]
    pub fn new(accel_cal: Option<AccelCalibration>) -> Self {
        Self {
            accel_cal,
            fusion: Fusion::new(FusionSettings {
                mag: None,
                accel: accel_cal,
                simulated: false,
                noise: fusion_core::noise::ImuNoise::DATASHEET,
            }),
            gyro: None,
            gyro_bias: StartBias::new(GYRO_BIAS_WINDOW_S),
            last_t_ns: None,
        }
    }

    /// Feeds one sample.
    pub fn update(&mut self, r: &Reading) -> TiltPoint {
        let s = &r.sample;
        let dt_s = self
            .last_t_ns
            .map_or(0.0, |t| (s.t_ns - t).max(0) as f32 * 1e-9);
        self.last_t_ns = Some(s.t_ns);
        let gyro = Vector3::from(s.gyro_rad_s.map(|v| v as f32));
        let raw = Vector3::from(s.accel_mps2.map(|v| v as f32));
        let accel = self.accel_cal.map_or(raw, |c| c.apply(&raw));
        let accel_tilt = tilt_from_level_rad(&accel).unwrap_or(f32::NAN);
        // The gyro starts from the first accelerometer attitude, as the lab's integration did.
        let integrator = self.gyro.get_or_insert_with(|| {
            let start = fusion_core::tilt::roll_pitch_from_accel(&accel)
                .map_or_else(UnitQuaternion::identity, |rp| rp.to_quaternion());
            QuaternionIntegrator::new(start)
        });
        let bias = self.gyro_bias.update(s.t_ns, &gyro);
        let q_gyro = integrator.update(&(gyro - bias), dt_s);
        self.fusion.update(r);
        TiltPoint {
            t_s: s.t_s(),
            accel_deg: f64::from(accel_tilt.to_degrees()),
            gyro_deg: f64::from(tilt_of_attitude_rad(&q_gyro).to_degrees()),
            fusion_deg: f64::from(self.fusion.current().tilt_deg),
        }
    }
}

fn draw(
    frame: &mut ratatui::Frame<'_>,
    history: &VecDeque<TiltPoint>,
    window_s: f64,
    status: &str,
) {
    let [chart_area, text_area] =
        Layout::vertical([Constraint::Min(8), Constraint::Length(4)]).areas(frame.area());
    let t1 = history.back().map_or(window_s, |p| p.t_s.max(window_s));
    let t0 = t1 - window_s;
    let series = |f: fn(&TiltPoint) -> f64| -> Vec<(f64, f64)> {
        history
            .iter()
            .map(|p| (p.t_s, f(p)))
            .filter(|(_, v)| v.is_finite())
            .collect()
    };
    let accel = series(|p| p.accel_deg);
    let gyro = series(|p| p.gyro_deg);
    let fusion = series(|p| p.fusion_deg);
    let y_max = history
        .iter()
        .flat_map(|p| [p.accel_deg, p.gyro_deg, p.fusion_deg])
        .filter(|v| v.is_finite())
        .fold(5.0_f64, f64::max)
        .min(180.0)
        * 1.1;
    let datasets = vec![
        Dataset::default()
            .name("accelerometer")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Red))
            .data(&accel),
        Dataset::default()
            .name("gyro")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Yellow))
            .data(&gyro),
        Dataset::default()
            .name("fusion (AHRS)")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Cyan))
            .data(&fusion),
    ];
    let chart = Chart::new(datasets)
        .block(Block::bordered().title(" reckon tilt: angle from level, degrees "))
        .x_axis(
            Axis::default()
                .title("t [s]")
                .bounds([t0, t1])
                .labels([format!("{t0:.0}"), format!("{t1:.0}")]),
        )
        .y_axis(
            Axis::default()
                .title("tilt [°]")
                .bounds([0.0, y_max])
                .labels([
                    "0".to_owned(),
                    format!("{:.0}", y_max / 2.0),
                    format!("{y_max:.0}"),
                ]),
        );
    frame.render_widget(chart, chart_area);
    let now = history.back().copied().unwrap_or_default();
    let text = vec![
        Line::from(format!(
            "t {:8.2} s   accelerometer {:7.2}°   gyro {:7.2}°   fusion {:7.2}°",
            now.t_s, now.accel_deg, now.gyro_deg, now.fusion_deg
        )),
        Line::from(format!("{status}   q / Esc / Ctrl-C quits")),
    ];
    frame.render_widget(Paragraph::new(text).block(Block::bordered()), text_area);
}

/// Runs `reckon tilt`.
///
/// # Errors
/// The device is missing or the terminal fails.
pub fn run(args: &TiltArgs, config: &Config) -> anyhow::Result<()> {
    let interactive = std::io::stdout().is_terminal();
    let stop = StopFlag::from_signals()?;
    let mut source = args.device.open(config, interactive, args.duration)?;
    let description = source.info().description.clone();
    let frame_every = Duration::from_secs_f64(1.0 / args.fps.max(10.0));
    let mut tracker = TiltTracker::new(accel_calibration(args.accel_cal.as_ref(), config)?);
    let mut history: VecDeque<TiltPoint> = VecDeque::new();
    let mut last_frame: Option<Instant> = None;
    let mut next_line_s = 0.0;
    let mut terminal = interactive.then(ratatui::init);
    let mut out = std::io::stdout().lock();
    let result = drive(source.as_mut(), &stop, args.duration, |batch, _| {
        let counters = batch.counters;
        for r in batch.readings {
            let p = tracker.update(r);
            if terminal.is_none() && p.t_s >= next_line_s {
                // Not a terminal: ten lines a second of sensor time.
                next_line_s = p.t_s + 0.1;
                writeln!(
                    out,
                    "t_s:{:.2} accel_deg:{:.2} gyro_deg:{:.2} fusion_deg:{:.2}",
                    p.t_s, p.accel_deg, p.gyro_deg, p.fusion_deg
                )?;
            }
            history.push_back(p);
        }
        while history
            .front()
            .zip(history.back())
            .is_some_and(|(a, b)| b.t_s - a.t_s > args.window)
        {
            history.pop_front();
        }
        if let Some(term) = terminal.as_mut()
            && last_frame.is_none_or(|t| t.elapsed() >= frame_every)
        {
            last_frame = Some(Instant::now());
            let status = format!(
                "{description}: {} samples, {} lost, {} duplicated",
                counters.samples, counters.lost, counters.duplicated
            );
            term.draw(|f| draw(f, &history, args.window, &status))
                .context("drawing the terminal")?;
            while event::poll(Duration::ZERO).context("reading the keyboard")? {
                if let Event::Key(k) = event::read().context("reading the keyboard")? {
                    let ctrl_c =
                        k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
                    if ctrl_c || matches!(k.code, KeyCode::Char('q') | KeyCode::Esc) {
                        return Ok(Flow::Stop);
                    }
                }
            }
        }
        Ok(Flow::Continue)
    });
    if terminal.is_some() {
        ratatui::restore();
    }
    let summary = result?;
    eprintln!("reckon tilt: {description}: {summary}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use host_sim::trace::ImuSample;

    #[test]
    fn three_tilts_of_a_tilted_board() {
        // Held at 30° about x, still: every estimate says 30° (the AHRS after converging).
        let a = 30.0_f64.to_radians();
        let accel = [0.0, 9.80665 * a.sin(), 9.80665 * a.cos()];
        let mut t = TiltTracker::new(None);
        let mut p = TiltPoint::default();
        for i in 0..2250 {
            let r = Reading {
                sample: ImuSample::new(i * 4_444_444, [0.0; 3], accel),
                index: i as u64,
                ..Reading::default()
            };
            p = t.update(&r);
        }
        assert!((p.accel_deg - 30.0).abs() < 1e-3, "{p:?}");
        assert!((p.gyro_deg - 30.0).abs() < 1e-3, "{p:?}");
        assert!((p.fusion_deg - 30.0).abs() < 0.1, "{p:?}");
    }

    #[test]
    fn the_gyro_tilt_removes_the_start_bias() {
        // A part with 2.4 °/s of turn-on bias about x, still and level for 2 s, then turned
        // by 30° about x in one second: the gyro's tilt follows the turn, not the bias.
        let bias = 2.4_f64.to_radians();
        let mut t = TiltTracker::new(None);
        let mut p = TiltPoint::default();
        let mut angle = 0.0_f64;
        let dt = 0.004_444_444;
        for i in 0..2250_i64 {
            let t_s = i as f64 * dt;
            let rate = if (2.0..3.0).contains(&t_s) {
                30.0_f64.to_radians()
            } else {
                0.0
            };
            angle += rate * dt;
            let accel = [0.0, 9.80665 * angle.sin(), 9.80665 * angle.cos()];
            let r = Reading {
                sample: ImuSample::new(i * 4_444_444, [rate + bias, 0.0, 0.0], accel),
                index: i as u64,
                ..Reading::default()
            };
            p = t.update(&r);
        }
        // 10 s in: the bias alone would have turned it by 24°.
        assert!((p.gyro_deg - 30.0).abs() < 0.1, "{p:?}");
    }

    #[test]
    fn an_accelerometer_calibration_corrects_all_three_tilts() {
        // The same 30° hold read by a part with a bias and scale error: uncorrected, every
        // tilt is off by more than a degree; with the part's calibration, none.
        let a = 30.0_f64.to_radians();
        let cal = AccelCalibration {
            bias_mps2: Vector3::new(0.3, -0.25, 0.2),
            scale: Vector3::new(1.01, 0.99, 1.0),
        };
        let truth = Vector3::new(0.0, 9.80665 * a.sin(), 9.80665 * a.cos()).cast::<f32>();
        let read = truth.component_mul(&cal.scale) + cal.bias_mps2;
        let hold = |cal: Option<AccelCalibration>| {
            let mut t = TiltTracker::new(cal);
            let mut p = TiltPoint::default();
            for i in 0..2250 {
                let r = Reading {
                    sample: ImuSample::new(i * 4_444_444, [0.0; 3], read.cast::<f64>().into()),
                    index: i as u64,
                    ..Reading::default()
                };
                p = t.update(&r);
            }
            p
        };
        let raw = hold(None);
        for v in [raw.accel_deg, raw.gyro_deg, raw.fusion_deg] {
            assert!((v - 30.0).abs() > 1.0, "{raw:?}");
        }
        let p = hold(Some(cal));
        assert!((p.accel_deg - 30.0).abs() < 1e-3, "{p:?}");
        assert!((p.gyro_deg - 30.0).abs() < 1e-3, "{p:?}");
        assert!((p.fusion_deg - 30.0).abs() < 0.1, "{p:?}");
    }
}
