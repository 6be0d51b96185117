//! `reckon sim`: simulate a scenario through the real driver and the simulated ICM-20948; write a trace.
//!
//! The scenario moves host-sim's register model ([`host_sim::device::SenseHat`]); imu-driver
//! brings it up and captures every sample through the FIFO, exactly as on the Pi, reading
//! every 50 ms of simulated time. The trace therefore has the chip's quantization, filter
//! delay and clock: rows are stamped `index / ODR` with the ODR the driver computes from
//! `TIMEBASE_CORRECTION_PLL`, as `reckon record` does. The truth row for each sample is the
//! true state when the chip took it, with the same timestamp.
//!
//! ```text
//! reckon sim --list
//! reckon sim there-and-back --speed fast --seed 7 --out traces/
//! reckon sim stationary --duration 30m --noise ideal --out traces/ --name still
//! reckon sim my-walk.txt --noise allan.json --out traces/
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use host_sim::config::ChipConfig;
use host_sim::device::SenseHat;
use host_sim::errors::SensorErrors;
use host_sim::quick::{Provenance, mag_to_body_ut, sidecar, temp_to_c, to_si, write_trace};
use host_sim::scenario::{self, Options, ScenarioError, Speed};
use host_sim::trace::{Columns, ImuSample, TruthSample};
use imu_driver::{Address, Config, FIFO_SIZE_BYTES, FifoContents, Icm20948, Sample};
use serde_json::json;

/// How often the simulated host drains the FIFO, ms of simulated time.
const READ_INTERVAL_MS: u64 = 50;

/// Arguments of `reckon sim`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon sim --list                                  # the scenarios
  reckon sim there-and-back --speed fast --seed 7 --out traces/
  reckon sim square --distance-m 1 --out traces/     # a 1 m square instead of 6 ft
  reckon sim stationary --duration 30m --noise ideal --out traces/ --name still
  reckon sim my-walk.txt --noise allan.json --out traces/   # a segment file
  reckon replay traces/there-and-back.csv            # then score the estimators on it

Writes NAME.csv (the trace, as `reckon record` writes it), NAME.truth.csv (the true state at
every sample) and NAME.json (the sidecar: scenario, seed, noise profile, the part's drawn
errors).")]
pub struct SimArgs {
    /// Scenario name (see `--list`) or a segment file.
    #[arg(required_unless_present = "list")]
    pub scenario: Option<String>,
    /// List the scenarios and exit.
    #[arg(long)]
    pub list: bool,
    /// Folder to write `<name>.csv`, `<name>.truth.csv` and `<name>.json` into (created if
    /// missing). Existing traces are never overwritten.
    #[arg(long, short, default_value = ".")]
    pub out: PathBuf,
    /// Trace name (default: the scenario's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Duration: seconds, or with a unit (`90s`, `30m`, `2h`). Pads the scenario with a
    /// final hold; for `stationary` the length of the run.
    #[arg(long, value_parser = parse_duration)]
    pub duration: Option<f64>,
    /// Seed of every random draw (per-part errors and noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Noise profile: `datasheet`, `ideal`, or a `reckon allan --json` file.
    #[arg(long, default_value = "datasheet")]
    pub noise: String,
    /// How fast the board is moved.
    #[arg(long, default_value = "slow", value_parser = ["slow", "fast"])]
    pub speed: String,
    /// Repetitions (back-and-forths, laps, turns) for the scenarios that repeat.
    #[arg(long)]
    pub rounds: Option<u32>,
    /// Leg or side length, m.
    #[arg(long)]
    pub distance_m: Option<f64>,
    /// Sensor settings: `default` (±4 g, ±500 °/s, 225 Hz) or `lab` (the vendor Python
    /// driver's ±2 g, ±1000 °/s, 140.6 Hz).
    #[arg(long, default_value = "default", value_parser = ["default", "lab"])]
    pub preset: String,
    /// Leave the magnetometer out of the FIFO and the trace.
    #[arg(long)]
    pub no_mag: bool,
    /// Leave the die temperature out of the FIFO and the trace.
    #[arg(long)]
    pub no_temp: bool,
}

/// Parses `120`, `120s`, `30m`, `2h`, `1.5h` into seconds.
///
/// # Errors
/// Not a non-negative number with an optional `s`, `m` or `h`.
pub fn parse_duration(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (num, scale) = match t.chars().last() {
        Some('s') => (&t[..t.len() - 1], 1.0),
        Some('m') => (&t[..t.len() - 1], 60.0),
        Some('h') => (&t[..t.len() - 1], 3600.0),
        _ => (t, 1.0),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v * scale),
        _ => Err(format!(
            "{text:?} is not a duration (seconds, or a number with s, m or h)"
        )),
    }
}

/// The scenario list as `reckon sim --list` prints it.
#[must_use]
pub fn list_text() -> String {
    let mut s = String::new();
    let width = scenario::list()
        .iter()
        .map(|i| i.name.len())
        .max()
        .unwrap_or(0);
    for info in scenario::list() {
        let _ = writeln!(s, "{:width$}  {}", info.name, info.description);
    }
    s
}

/// What a `reckon sim` run wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSummary {
    /// The trace CSV.
    pub csv: PathBuf,
    /// Rows written.
    pub samples: usize,
    /// Samples the FIFO lost (0 in a normal run).
    pub lost: u64,
    /// The driver's corrected ODR, Hz.
    pub odr_hz: f64,
}

fn driver_config(preset: &str, mag: bool, temp: bool) -> Config {
    let base = if preset == "lab" {
        Config::LAB_VENDOR
    } else {
        Config::default()
    };
    Config {
        fifo: Some(FifoContents {
            temperature: temp,
            magnetometer: mag,
        }),
        ..base
    }
}

/// Converts a driver sample from its raw counts with the datasheet's scale factors (in
/// `f64`, so the trace keeps every bit the chip produced).
fn to_row(s: &Sample, cfg: &ChipConfig, t_ns: i64, columns: Columns) -> anyhow::Result<ImuSample> {
    let (accel, gyro) = to_si(cfg, s.accel_raw, s.gyro_raw);
    let mag_ut = match (columns.mag, s.mag) {
        (true, Some(m)) => Some(mag_to_body_ut(m.raw)),
        (true, None) => bail!("FIFO sample {} has no magnetometer bytes", s.index),
        (false, _) => None,
    };
    let temp_c = match (columns.temp, s.temp_raw) {
        (true, Some(t)) => Some(temp_to_c(t)),
        (true, None) => bail!("FIFO sample {} has no temperature bytes", s.index),
        (false, _) => None,
    };
    Ok(ImuSample {
        t_ns,
        gyro_rad_s: gyro,
        accel_mps2: accel,
        mag_ut,
        temp_c,
    })
}

/// What the driver captured from the model.
struct Capture {
    hat: SenseHat,
    samples: Vec<Sample>,
    lost: u64,
    timebase_correction: i8,
}

/// Brings the simulated chip up with the real driver and drains its FIFO every
/// [`READ_INTERVAL_MS`] until the scenario ends at `end_s` (simulation time).
fn capture(mut hat: SenseHat, config: &Config, end_s: f64) -> anyhow::Result<Capture> {
    hat.set_logging(false);
    let clock = hat.clock().clone();
    let mut delay = hat.delay();
    let mut imu = Icm20948::new(hat, Address::Default);
    imu.init(&mut delay, config)
        .map_err(|e| anyhow::anyhow!("driver init on the simulated ICM-20948: {e}"))?;
    // Let the magnetometer take its first measurement (10 ms at 100 Hz) so no row carries
    // the zeros EXT_SLV_SENS_DATA holds before it.
    clock.advance_ns(20_000_000);
    imu.enable_fifo()
        .map_err(|e| anyhow::anyhow!("enable FIFO: {e}"))?;
    let tbc = imu.timebase_correction();
    // The scenario runs on the simulation clock from 0; bring-up takes the first ~0.2 s of
    // its opening hold, and the trace starts with the first FIFO sample after it.
    let end_ns = (end_s * 1e9) as u64;

    let mut buf = [0u8; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); FIFO_SIZE_BYTES / 12];
    let mut captured: Vec<Sample> = Vec::new();
    let mut lost = 0u64;
    let interval_s = READ_INTERVAL_MS as f32 * 1e-3;
    while clock.now_ns() < end_ns {
        clock.advance_ns(READ_INTERVAL_MS * 1_000_000);
        loop {
            let r = imu
                .read_fifo_samples(&mut buf, &mut out, Some(interval_s))
                .map_err(|e| anyhow::anyhow!("FIFO read: {e}"))?;
            captured.extend_from_slice(&out[..r.packets]);
            lost += u64::from(r.lost_samples);
            if r.pending_packets == 0 {
                break;
            }
        }
    }
    Ok(Capture {
        hat: imu.destroy(),
        samples: captured,
        lost,
        timebase_correction: tbc,
    })
}

/// Checks that `name` is a plain file name (not empty, no path separator, not `..`) and that
/// no trace of that name exists in `out` (created if missing).
fn claim_name(out: &Path, name: &str) -> anyhow::Result<()> {
    if name.is_empty() || name.contains(['/', '\\']) || name.contains("..") {
        bail!(
            "--name {name:?} is not a trace name: give a plain file name such as `walk` \
             (the folder goes in --out)"
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let csv = out.join(format!("{name}.csv"));
    if csv.exists() {
        bail!(
            "{} exists; reckon never overwrites a trace: choose another --name, or another \
             --out folder",
            csv.display()
        );
    }
    Ok(())
}

/// `scenario::build`'s error, naming `--duration` when the duration is what is wrong (the
/// library names no flag).
fn name_the_duration_flag(e: ScenarioError) -> anyhow::Error {
    match e {
        ScenarioError::InvalidDuration(d) => anyhow::anyhow!("--duration {d} must be >= 0 s"),
        ScenarioError::DurationTooLong(d) => anyhow::anyhow!(
            "--duration {d:e} s is longer than a simulation may last ({} s = 24 h)",
            scenario::MAX_DURATION_S
        ),
        ScenarioError::LongerThanDuration {
            name,
            lasts_s,
            duration_s,
        } => anyhow::anyhow!(
            "scenario {name} lasts {lasts_s:.1} s, longer than --duration {duration_s} s"
        ),
        e => e.into(),
    }
}

/// Simulates and writes the trace; returns what was written.
///
/// # Errors
/// A bad scenario, noise file or option; the driver failing against the model; a trace
/// that already exists or cannot be written.
pub fn simulate(args: &SimArgs) -> anyhow::Result<SimSummary> {
    let Some(name) = args.scenario.as_deref() else {
        bail!("no scenario given (see `reckon sim --list`)");
    };
    let speed: Speed = args.speed.parse().map_err(anyhow::Error::msg)?;
    let opts = Options {
        duration_s: args.duration,
        speed,
        rounds: args.rounds,
        distance_m: args.distance_m,
        hold_s: None,
    };
    let scenario = scenario::build(name, &opts).map_err(name_the_duration_flag)?;
    let errors = SensorErrors::from_profile(&args.noise)
        .with_context(|| format!("--noise {}", args.noise))?;
    let columns = Columns {
        mag: !args.no_mag,
        temp: !args.no_temp,
    };
    let trace_name = args.name.clone().unwrap_or_else(|| scenario.name.clone());
    claim_name(&args.out, &trace_name)?;

    let hat = SenseHat::new(scenario.trajectory.clone(), &errors, args.seed);
    let end_s = scenario.trajectory.duration_s();
    let config = driver_config(&args.preset, columns.mag, columns.temp);
    let Capture {
        hat,
        samples: captured,
        lost,
        timebase_correction: tbc,
    } = capture(hat, &config, end_s)?;
    // The settings the driver left in the model's registers, and the driver's rate rule
    // (ODR · (1 + 0.079 % · TIMEBASE_CORRECTION_PLL)) in f64.
    let chip = hat.sensor().config();
    let odr_hz = chip.sample_rate_hz() * (1.0 + f64::from(tbc) * host_sim::config::TBC_PER_LSB);
    let mut imu_rows = Vec::with_capacity(captured.len());
    let mut truth_rows: Vec<TruthSample> = Vec::with_capacity(captured.len());
    for s in &captured {
        let Some(t_true) = hat.fifo_sample_time_s(s.index) else {
            bail!("the simulated FIFO has no start time (was it enabled?)");
        };
        if t_true > end_s {
            break;
        }
        let t_ns = (s.index as f64 / odr_hz * 1e9).round() as i64;
        imu_rows.push(to_row(s, &chip, t_ns, columns)?);
        truth_rows.push(hat.truth(t_true).truth(t_ns));
    }

    let part = hat.sensor().part().clone();
    let nominal = chip.sample_rate_hz();
    let mut side = sidecar(
        &trace_name,
        &Provenance {
            scenario: &scenario,
            errors: &errors,
            seed: args.seed,
            config: &chip,
            part: &part,
            rates_hz: (nominal, part.actual_rate_hz(nominal), odr_hz),
            producer: "reckon sim (imu-driver FIFO capture of host-sim's register model)",
        },
    );
    side.rate_hz = Some(odr_hz);
    side.extra.insert(
        "timestamps".into(),
        json!({
            "kind": "sensor_clock",
            "rule": "sample index / ODR corrected by TIMEBASE_CORRECTION_PLL",
            "truth": "state when the chip took each sample, stamped like its IMU row",
        }),
    );
    side.extra.insert(
        "capture".into(),
        json!({
            "driver": "imu-driver",
            "path": "FIFO",
            "read_interval_ms": READ_INTERVAL_MS,
            "lost_samples": lost,
            "preset": args.preset,
        }),
    );
    let path = write_trace(
        &args.out,
        &trace_name,
        columns,
        &imu_rows,
        &truth_rows,
        &side,
    )?;
    Ok(SimSummary {
        csv: path,
        samples: imu_rows.len(),
        lost,
        odr_hz,
    })
}

/// Runs `reckon sim`.
///
/// # Errors
/// As [`simulate`].
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    if args.list {
        print!("{}", list_text());
        return Ok(());
    }
    let s = simulate(args)?;
    println!(
        "wrote {} ({} samples at {:.3} Hz{}) with {} and {}",
        s.csv.display(),
        s.samples,
        s.odr_hz,
        if s.lost > 0 {
            format!(", {} lost", s.lost)
        } else {
            String::new()
        },
        host_sim::trace::truth_path(&s.csv).display(),
        host_sim::trace::sidecar_path(&s.csv).display()
    );
    Ok(())
}
