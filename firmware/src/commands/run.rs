//! `reckon run`: read the IMU (or a simulated one) through the FIFO, fuse, dead-reckon and stream estimates.

use std::io::{self, IsTerminal, Write};
use std::os::unix::fs::FileTypeExt;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use fusion_core::calibration::AccelCalibration;
use fusion_core::noise::ImuNoise;

use crate::commands::calibrate::accel::accel_calibration;
use crate::commands::calibrate::load_calibration;
use crate::config::Config;
use crate::io::{StopFlag, open_output};
use crate::pipeline::device::DeviceArgs;
use crate::pipeline::fusion::{Decimator, Fusion, FusionSettings, MagSettings};
use crate::pipeline::{Flow, LoopSummary, drive};
use crate::stream::{EstimateWriter, Format};

/// Arguments of `reckon run`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon run                                       # the HAT's IMU, text to stdout
  reckon run --sim there-and-back --format csv     # no hardware: the simulator
  reckon run --out /dev/serial0 --baud 115200 --format binary --rate 100
  reckon run --sim square --duration 10s --format jsonl > square.jsonl   # as fast as possible
  reckon run --mag-cal sweep.magcal.json --declination 13   # heading from true north
  reckon --config /etc/reckon/reckon.toml run      # settings from a file (flags override)

Heading is from the gyro alone unless the magnetometer is used. Calibrate it first: record a
sweep turning the board slowly through full turns about every axis, fit it, then run with it:
  reckon record --out sweep --duration 60s
  reckon calibrate mag sweep.csv               # writes sweep.magcal.json
  reckon run --mag-cal sweep.magcal.json
The accelerometer likewise, from six still poses (each body axis up, then down):
  reckon calibrate accel six.csv               # writes six.accelcal.json
  reckon run --accel-cal six.accelcal.json

Ctrl-C or SIGTERM stops cleanly and prints a summary (samples, lost, duplicated) on stderr;
a simulated run without --duration stops so at the end of its scenario. A simulated run is
paced in real time unless --duration is given and the output is a file or pipe (or --pace
fast).")]
#[expect(
    clippy::doc_markdown,
    reason = "the doc comments are the --help text, where backticks would show"
)]
pub struct RunArgs {
    /// Where the samples come from.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// `-` for stdout, a serial port (e.g. /dev/serial0), or a new file [config: run.out].
    #[arg(long, value_name = "PATH")]
    pub out: Option<String>,
    /// Baud rate of a serial --out [config: run.baud; default 115200].
    #[arg(long)]
    pub baud: Option<u32>,
    /// Stream format [config: run.format; default text].
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Estimates per second, Hz [config: run.rate_hz; default 100].
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Stop after this much sensor time (e.g. 30s, 5m); a scenario shorter than that holds
    /// still at its end. Default: until Ctrl-C, or with --sim the scenario's end.
    #[arg(long, value_parser = crate::cli::parse_duration)]
    pub duration: Option<Duration>,
    /// Use the magnetometer for heading, as read. Calibrate it first (--mag-cal): the
    /// uncorrected field of a real board is offset by tens of µT, which turns the heading by
    /// tens of degrees.
    #[arg(long)]
    pub mag: bool,
    /// Use the magnetometer for heading, corrected by this calibration from
    /// `reckon calibrate mag SWEEP.csv` (implies --mag) [config: run.mag_cal].
    #[arg(long, value_name = "FILE")]
    pub mag_cal: Option<PathBuf>,
    /// Magnetic declination, degrees east of true north, so yaw is from true north, with
    /// --mag or --mag-cal [config: run.declination_deg; default 0: magnetic north].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub declination: Option<f32>,
    /// Correct every accelerometer sample by this calibration from `reckon calibrate accel
    /// SIX.csv` (bias and scale per axis) before the estimators [config: run.accel_cal].
    #[arg(long, value_name = "FILE")]
    pub accel_cal: Option<PathBuf>,
    /// Tune dead reckoning's Q and R from this sensor's noise, a `reckon allan --json` result
    /// of a still capture [config: run.noise; default: the datasheet's figures].
    #[arg(long, value_name = "ALLAN_JSON")]
    pub noise: Option<PathBuf>,
    /// Overwrite --out if it is an existing file.
    #[arg(long)]
    pub force: bool,
}

/// The settings of one run, after the config file and the flags.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Output.
    pub out: String,
    /// Serial baud rate.
    pub baud: u32,
    /// Stream format.
    pub format: Format,
    /// Estimates per second.
    pub rate_hz: f64,
    /// The magnetometer for heading, if used.
    pub mag: Option<MagSettings>,
    /// The accelerometer's correction, if given.
    pub accel: Option<AccelCalibration>,
    /// Sensor noise dead reckoning is tuned from.
    pub noise: ImuNoise,
}

impl RunArgs {
    /// Flags over the config file over the defaults.
    ///
    /// # Errors
    /// The rate is not positive.
    pub fn settings(&self, config: &Config) -> anyhow::Result<RunSettings> {
        let s = RunSettings {
            out: self
                .out
                .clone()
                .or_else(|| config.run.out.clone())
                .unwrap_or_else(|| "-".into()),
            baud: self.baud.or(config.run.baud).unwrap_or(115_200),
            format: self.format.or(config.run.format).unwrap_or_default(),
            rate_hz: self.rate.or(config.run.rate_hz).unwrap_or(100.0),
            mag: self.mag_settings(config)?,
            accel: accel_calibration(self.accel_cal.as_ref(), config)?,
            noise: config
                .read_path(
                    self.noise.as_deref(),
                    config.run.noise.as_deref(),
                    "run.noise",
                    crate::allan::AllanJson::read_imu_noise,
                )?
                .unwrap_or(ImuNoise::DATASHEET),
        };
        if !(s.rate_hz.is_finite() && s.rate_hz > 0.0) {
            anyhow::bail!("--rate must be a positive number of Hz, not {}", s.rate_hz);
        }
        Ok(s)
    }

    /// `--mag`, `--mag-cal` (over `run.mag_cal`) and `--declination`; reads the calibration.
    fn mag_settings(&self, config: &Config) -> anyhow::Result<Option<MagSettings>> {
        let cal_path = self.mag_cal.as_deref().or(config.run.mag_cal.as_deref());
        let declination_deg = self.declination.or(config.run.declination_deg);
        if !(self.mag || cal_path.is_some()) {
            if self.declination.is_some() {
                anyhow::bail!(
                    "--declination needs the magnetometer: add --mag-cal FILE (or --mag)"
                );
            }
            return Ok(None);
        }
        let declination_deg = declination_deg.unwrap_or(0.0);
        if !(declination_deg.is_finite() && declination_deg.abs() <= 180.0) {
            anyhow::bail!("--declination must be within ±180°, not {declination_deg}");
        }
        let calibration = config.read_path(
            self.mag_cal.as_deref(),
            config.run.mag_cal.as_deref(),
            "run.mag_cal",
            load_calibration,
        )?;
        Ok(Some(MagSettings {
            calibration,
            declination_deg,
        }))
    }
}

/// Highest estimate rate a serial line carries in `format`, Hz (8N1: 10 bits a byte).
#[must_use]
pub fn max_rate_hz(format: Format, baud: u32) -> f64 {
    f64::from(baud) / 10.0 / format.typical_bytes_per_estimate() as f64
}

/// The warning for a serial line too slow for the rate asked, if it is.
#[must_use]
pub fn rate_warning(format: Format, baud: u32, rate_hz: f64) -> Option<String> {
    let max = max_rate_hz(format, baud);
    (rate_hz > max).then(|| {
        format!(
            "{} at {baud} baud carries at most {max:.0} estimates/s; asked for {rate_hz} \
             (estimates will queue up)",
            format.name()
        )
    })
}

/// What `run` did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// The loop's totals.
    pub loop_summary: LoopSummary,
    /// Estimates written.
    pub estimates: u64,
    /// Times the estimators started again after a gap longer than
    /// [`BRIDGE_MAX_S`](crate::estimate::BRIDGE_MAX_S).
    pub restarts: u64,
}

/// Runs the estimators over `source` and writes estimates to `out` until `stop`, the end of
/// `duration` or of the source (a scenario opened to end), or a closed output. The library
/// entry point of `reckon run`.
///
/// # Errors
/// The device fails repeatedly, or writing fails (other than the reader going away).
#[expect(
    clippy::too_many_arguments,
    reason = "one argument per setting of `reckon run`, as tests call it"
)]
pub fn stream(
    source: &mut dyn crate::pipeline::ImuSource,
    out: &mut EstimateWriter<Box<dyn Write + Send>>,
    rate_hz: f64,
    mag: Option<MagSettings>,
    accel: Option<AccelCalibration>,
    noise: ImuNoise,
    duration: Option<Duration>,
    stop: &StopFlag,
) -> anyhow::Result<RunSummary> {
    let mut fusion = Fusion::new(FusionSettings {
        mag,
        accel,
        simulated: source.info().simulated,
        noise,
    });
    let mut decimator = Decimator::new(rate_hz);
    let mut seq = 0u32;
    let mut seen = crate::pipeline::Counters::default();
    let loop_summary = drive(source, stop, duration, |batch, _| {
        let counters = batch.counters;
        fusion.note(
            counters.lost > seen.lost,
            counters.duplicated > seen.duplicated,
            counters.retries > seen.retries,
        );
        seen = *counters;
        for r in batch.readings {
            fusion.update(r);
            if decimator.due(r.sample.t_ns) {
                let mut e = fusion.take();
                e.seq = seq;
                e.samples = counters.samples as u32;
                e.lost = counters.lost as u32;
                e.duplicated = counters.duplicated as u32;
                seq = seq.wrapping_add(1);
                match out.write(&e).and_then(|()| out.flush()) {
                    Ok(()) => {}
                    // The reader went away (`reckon run | head`): stop quietly.
                    Err(e) if e.kind() == io::ErrorKind::BrokenPipe => return Ok(Flow::Stop),
                    Err(e) => return Err(e).context("writing an estimate"),
                }
            }
        }
        Ok(Flow::Continue)
    })?;
    Ok(RunSummary {
        loop_summary,
        estimates: u64::from(seq),
        restarts: fusion.restarts(),
    })
}

/// Runs `reckon run`.
///
/// # Errors
/// The device is missing, the output cannot be opened, or the run fails.
pub fn run(args: &RunArgs, config: &Config) -> anyhow::Result<()> {
    let s = args.settings(config)?;
    if s.mag.is_some_and(|m| m.calibration.is_none()) {
        eprintln!(
            "reckon: warning: --mag without --mag-cal uses the magnetometer uncalibrated; \
             record a rotation sweep and run `reckon calibrate mag SWEEP.csv` first"
        );
    }
    let watched = if s.out == "-" {
        io::stdout().is_terminal()
    } else {
        std::fs::metadata(&s.out).is_ok_and(|m| m.file_type().is_char_device())
    };
    let serial = s.out != "-" && watched;
    if serial && let Some(w) = rate_warning(s.format, s.baud, s.rate_hz) {
        eprintln!("reckon: warning: {w}");
    }
    let stop = StopFlag::from_signals()?;
    let mut source = args.device.open_to_end(config, watched, args.duration)?;
    let info = source.info().clone();
    let writer = open_output(&s.out, s.baud, args.force)?;
    tracing::info!(
        "{}: {:.3} Hz (nominal {:.3} Hz, TIMEBASE_CORRECTION_PLL {}), {} estimates at {} Hz to {}",
        info.description,
        info.odr_hz,
        info.nominal_odr_hz,
        info.timebase_correction,
        s.format.name(),
        s.rate_hz,
        s.out
    );
    let mut out = EstimateWriter::new(writer, s.format);
    let summary = stream(
        source.as_mut(),
        &mut out,
        s.rate_hz,
        s.mag,
        s.accel,
        s.noise,
        args.duration,
        &stop,
    )?;
    if let Some(line) = ended_line("run", &summary.loop_summary, source.as_ref()) {
        eprintln!("{line}");
    }
    let restarts = match summary.restarts {
        0 => String::new(),
        n => format!(" ({n} estimator restarts after long gaps)"),
    };
    eprintln!(
        "reckon run: {}: {} estimates{restarts}; {}",
        info.description, summary.estimates, summary.loop_summary
    );
    Ok(())
}

/// The line that says a simulated run stopped because its scenario ended (`None` if it
/// stopped otherwise), for `command` (`run`, `record`).
#[must_use]
pub fn ended_line(
    command: &str,
    summary: &LoopSummary,
    source: &dyn crate::pipeline::ImuSource,
) -> Option<String> {
    (summary.reason == crate::pipeline::StopReason::SourceEnded).then(|| {
        let name = source.scenario().map_or("?", |(name, _)| name);
        format!(
            "reckon {command}: the scenario {name} ended after {:.2} s of sensor time \
             (--duration runs longer, holding still at the end)",
            summary.sensor_time_s
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        run: RunArgs,
    }

    fn args(flags: &[&str]) -> RunArgs {
        Wrap::parse_from(std::iter::once("run").chain(flags.iter().copied())).run
    }

    #[test]
    fn a_serial_line_too_slow_for_the_rate_is_warned_about_by_the_format_s_flag_name() {
        let w = rate_warning(Format::Jsonl, 115_200, 100.0).unwrap();
        assert!(
            w.starts_with("jsonl at 115200 baud carries at most "),
            "{w}"
        );
        assert_eq!(rate_warning(Format::Binary, 115_200, 100.0), None);
    }

    #[test]
    fn the_magnetometer_calibration_comes_from_the_flag_or_the_config() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, hard_iron_x_ut: f32| {
            let path = dir.path().join(name);
            let text = format!(
                "{{\"hard_iron_ut\": [{hard_iron_x_ut}, 0, 0], \
                 \"soft_iron\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"field_ut\": 48}}"
            );
            std::fs::write(&path, text).unwrap();
            path
        };
        let (from_config, from_flag) = (write("c.json", 1.0), write("f.json", 2.0));
        let mut config = Config::default();
        assert_eq!(args(&[]).settings(&config).unwrap().mag, None);
        config.run.mag_cal = Some(from_config);
        config.run.declination_deg = Some(13.0);
        let mag = args(&[]).settings(&config).unwrap().mag.unwrap();
        assert_eq!(mag.calibration.unwrap().hard_iron_ut.x, 1.0);
        assert!((mag.declination_deg - 13.0).abs() < 1e-6);
        let flag = from_flag.to_str().unwrap();
        let mag = args(&["--mag-cal", flag, "--declination", "-2.5"])
            .settings(&config)
            .unwrap()
            .mag
            .unwrap();
        assert_eq!(mag.calibration.unwrap().hard_iron_ut.x, 2.0);
        assert!((mag.declination_deg + 2.5).abs() < 1e-6);
        // --mag alone: the field as read.
        let raw = args(&["--mag"]).settings(&Config::default()).unwrap().mag;
        assert_eq!(raw, Some(MagSettings::default()));
    }

    #[test]
    fn the_accelerometer_calibration_comes_from_the_flag_or_the_config() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bias_x_mps2: f32| {
            let path = dir.path().join(name);
            let text = format!("{{\"bias_mps2\": [{bias_x_mps2}, 0, 0], \"scale\": [1, 1, 1]}}");
            std::fs::write(&path, text).unwrap();
            path
        };
        let (from_config, from_flag) = (write("c.json", 0.1), write("f.json", 0.2));
        let mut config = Config::default();
        assert_eq!(args(&[]).settings(&config).unwrap().accel, None);
        config.run.accel_cal = Some(from_config);
        let cal = args(&[]).settings(&config).unwrap().accel.unwrap();
        assert!((cal.bias_mps2.x - 0.1).abs() < 1e-7);
        let flag = from_flag.to_str().unwrap();
        let cal = args(&["--accel-cal", flag])
            .settings(&config)
            .unwrap()
            .accel;
        assert!((cal.unwrap().bias_mps2.x - 0.2).abs() < 1e-7);
    }

    #[test]
    fn the_noise_comes_from_the_flag_or_the_config() {
        use host_sim::quick::{SimSpec, simulate};
        // An Allan JSON of a simulated minute at rest, and a copy with twice the gyro x
        // white noise.
        let still = host_sim::scenario::build(
            "stationary",
            &host_sim::scenario::Options {
                duration_s: Some(60.0),
                ..Default::default()
            },
        )
        .unwrap();
        let imu = simulate(&SimSpec::new(still, 1)).imu;
        let input =
            crate::allan::Input::from_samples(std::path::Path::new("still.csv"), &imu, None)
                .unwrap();
        let mut json = serde_json::to_value(
            crate::allan::analyze(input, &crate::allan::Options::default()).to_json(),
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (config_file, flag_file, bad_file) = (
            dir.path().join("c.json"),
            dir.path().join("f.json"),
            dir.path().join("bad.json"),
        );
        std::fs::write(&config_file, json.to_string()).unwrap();
        let n = &mut json["noise"]["gyro_x"]["white_noise"];
        *n = (2.0 * n.as_f64().unwrap()).into();
        std::fs::write(&flag_file, json.to_string()).unwrap();
        std::fs::write(&bad_file, "{\"series\": 3}").unwrap();

        let mut config = Config::default();
        assert_eq!(
            args(&[]).settings(&config).unwrap().noise,
            ImuNoise::DATASHEET
        );
        config.run.noise = Some(config_file.clone());
        let from_config = args(&[]).settings(&config).unwrap().noise;
        assert_eq!(
            from_config,
            crate::allan::AllanJson::read_imu_noise(&config_file).unwrap()
        );
        let flag = flag_file.to_str().unwrap();
        let from_flag = args(&["--noise", flag]).settings(&config).unwrap().noise;
        assert!(
            (from_flag.gyro.noise_density[0] - 2.0 * from_config.gyro.noise_density[0]).abs()
                < 1e-9
        );
        let e = args(&["--noise", bad_file.to_str().unwrap()])
            .settings(&config)
            .unwrap_err();
        assert!(format!("{e:#}").contains("bad.json"), "{e:#}");
    }
}
