//! Opening the sensor: the Pi's I2C bus through `linux-embedded-hal`, or the simulator.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use host_sim::clock::{SimClock, SimDelay};
use host_sim::device::SenseHat;
use host_sim::errors::SensorErrors;
use host_sim::faults::{Fault, FaultPlan, Trigger};
use host_sim::scenario::{Options, Scenario};
use host_sim::trace::{GroundTruth, TruthSample};

use super::source::{
    Clock, DeviceSettings, FifoSource, ImuSource, MonotonicClock, OpenError, ReadReport, Reading,
    SourceInfo,
};
use crate::config::{Config, Preset};

/// The real ICM-20948 on a Linux I2C bus.
#[cfg(target_os = "linux")]
pub type HardwareSource =
    FifoSource<linux_embedded_hal::I2cdev, linux_embedded_hal::Delay, MonotonicClock>;

/// Opens the ICM-20948 on the Linux I2C bus `bus` (e.g. `/dev/i2c-1`).
///
/// # Errors
/// The bus cannot be opened (missing, or no permission: the message says what to do), or no
/// ICM-20948 answers.
#[cfg(target_os = "linux")]
pub fn open_hardware(bus: &Path, settings: &DeviceSettings) -> Result<HardwareSource, OpenError> {
    let name = bus.display().to_string();
    let i2c = linux_embedded_hal::I2cdev::new(bus).map_err(|e| {
        let text = e.to_string();
        let hint = if text.contains("ermission") {
            " (add yourself to the `i2c` group: sudo usermod -aG i2c $USER, then log in again)"
        } else if text.contains("No such file") {
            " (enable I2C: dtparam=i2c_arm=on in /boot/firmware/config.txt, then reboot; or use --sim SCENARIO)"
        } else {
            ""
        };
        OpenError(format!("no ICM-20948 at 0x{:02x} on {name}: cannot open the bus: {text}{hint}", settings.address))
    })?;
    FifoSource::open(
        i2c,
        linux_embedded_hal::Delay,
        MonotonicClock::new(),
        settings,
        &name,
        false,
    )
}

/// How a simulated run is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Pace {
    /// Real time when someone is watching (no `--duration`, or the output is a terminal or
    /// serial port); as fast as possible otherwise (a file or pipe with `--duration`).
    #[default]
    Auto,
    /// One simulated second per second.
    Realtime,
    /// As fast as the host computes.
    Fast,
}

/// Where samples come from: flags shared by `run`, `tilt` and `record`.
#[derive(Debug, Clone, Default, clap::Args)]
#[expect(
    clippy::doc_markdown,
    reason = "the doc comments are the --help text, where backticks would show"
)]
pub struct DeviceArgs {
    /// I2C bus of the ICM-20948 [config: device.i2c; default /dev/i2c-1].
    #[arg(long, value_name = "PATH")]
    pub i2c: Option<PathBuf>,
    /// I2C address, e.g. 0x68 or 0x69 [config: device.address; default 0x68].
    #[arg(long, value_parser = parse_address)]
    pub address: Option<u8>,
    /// Use the simulated ICM-20948 moved through this scenario instead of hardware
    /// (`reckon sim --list` names them).
    #[arg(long, value_name = "SCENARIO")]
    pub sim: Option<String>,
    /// Seed of the simulated sensor's errors and noise.
    #[arg(long, default_value_t = 1, requires = "sim")]
    pub seed: u64,
    /// Pacing of a simulated run.
    #[arg(long, value_enum, default_value_t = Pace::Auto)]
    pub pace: Pace,
    /// Sensor settings [config: device.preset; default `default`].
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Output data rate asked of the IMU, Hz [config: device.odr_hz; default 225 (lab: 140.6)].
    #[arg(long, value_name = "HZ")]
    pub odr: Option<f64>,
    /// Inject a bus fault into the simulator at a simulated time (repeatable), to see what
    /// reckon does: reset@5s (a brown-out), nack:20@2s and bus-errors:5@2s (transactions),
    /// overflow@3s (the host stalls), stuck:1s@4s (frozen data registers), mag-gone:2s@3s
    /// (or mag-gone@3s for good), bit-flips:10@2s (read transfers).
    #[arg(long = "fault", value_name = "KIND@TIME", requires = "sim", value_parser = parse_fault)]
    pub faults: Vec<(Trigger, Fault)>,
}

/// Parses a `--fault`: `KIND[:AMOUNT]@TIME`, TIME and durations as `--duration` takes them.
///
/// # Errors
/// An unknown kind, a missing or malformed amount or time.
pub fn parse_fault(text: &str) -> Result<(Trigger, Fault), String> {
    let (what, at) = text
        .split_once('@')
        .ok_or_else(|| format!("{text:?}: expected KIND@TIME, e.g. reset@5s"))?;
    let at = crate::cli::parse_duration(at)?;
    let trigger = Trigger::AtTimeNs(u64::try_from(at.as_nanos()).unwrap_or(u64::MAX));
    let (kind, amount) = match what.split_once(':') {
        Some((k, a)) => (k, Some(a)),
        None => (what, None),
    };
    let count = |a: Option<&str>| -> Result<u32, String> {
        a.ok_or_else(|| format!("{text:?}: {kind} needs a count, e.g. {kind}:5@2s"))?
            .parse()
            .map_err(|_| format!("{text:?}: the count must be a whole number"))
    };
    let ns = |a: &str| -> Result<u64, String> {
        Ok(u64::try_from(crate::cli::parse_duration(a)?.as_nanos()).unwrap_or(u64::MAX))
    };
    let fault = match kind {
        "reset" => Fault::DeviceReset,
        "overflow" => Fault::FifoOverflow,
        "nack" => Fault::NackBurst {
            transactions: count(amount)?,
        },
        "bus-errors" => Fault::BusErrors {
            transactions: count(amount)?,
        },
        "bit-flips" => Fault::BitFlips {
            transactions: count(amount)?,
        },
        "stuck" => Fault::StuckData {
            duration_ns: ns(amount
                .ok_or_else(|| format!("{text:?}: stuck needs a duration, e.g. stuck:1s@4s"))?)?,
        },
        "mag-gone" => Fault::MagDisappears {
            duration_ns: amount.map(ns).transpose()?,
        },
        other => {
            return Err(format!(
                "{text:?}: unknown fault {other:?} (reset, nack:N, bus-errors:N, overflow, stuck:D, mag-gone[:D], bit-flips:N)"
            ));
        }
    };
    Ok((trigger, fault))
}

/// Parses `0x68`, `68h` or `104`.
///
/// # Errors
/// Not a 7-bit address.
pub fn parse_address(text: &str) -> Result<u8, String> {
    let t = text.trim().to_ascii_lowercase();
    let value = if let Some(hex) = t.strip_prefix("0x") {
        u8::from_str_radix(hex, 16)
    } else if let Some(hex) = t.strip_suffix('h') {
        u8::from_str_radix(hex, 16)
    } else {
        t.parse()
    };
    match value {
        Ok(a) if a < 0x80 => Ok(a),
        _ => Err(format!("{text:?} is not a 7-bit I2C address (e.g. 0x68)")),
    }
}

impl DeviceArgs {
    /// The settings from these flags over `config`.
    #[must_use]
    pub fn settings(&self, config: &Config) -> DeviceSettings {
        DeviceSettings {
            address: self.address.or(config.device.address).unwrap_or(0x68),
            preset: self.preset.or(config.device.preset).unwrap_or_default(),
            odr_hz: self.odr.or(config.device.odr_hz),
        }
    }

    /// The I2C bus from these flags over `config`.
    #[must_use]
    pub fn bus(&self, config: &Config) -> PathBuf {
        self.i2c
            .clone()
            .or_else(|| config.device.i2c.clone())
            .unwrap_or_else(|| PathBuf::from("/dev/i2c-1"))
    }

    /// Opens the source these flags name. `watched`: the output goes to a terminal or
    /// serial port (for [`Pace::Auto`]); `duration`: the run's length, if any. A scenario
    /// run longer than itself holds still at its end.
    ///
    /// # Errors
    /// The device or scenario cannot be opened.
    pub fn open(
        &self,
        config: &Config,
        watched: bool,
        duration: Option<std::time::Duration>,
    ) -> anyhow::Result<Box<dyn ImuSource>> {
        self.open_source(config, watched, duration, false)
    }

    /// [`DeviceArgs::open`], but without a `duration` a scenario ends at its end
    /// ([`ImuSource::ended`]), as `reckon sim` does, instead of holding still for ever
    /// (`run` and `record`).
    ///
    /// # Errors
    /// As [`DeviceArgs::open`].
    pub fn open_to_end(
        &self,
        config: &Config,
        watched: bool,
        duration: Option<std::time::Duration>,
    ) -> anyhow::Result<Box<dyn ImuSource>> {
        self.open_source(config, watched, duration, duration.is_none())
    }

    fn open_source(
        &self,
        config: &Config,
        watched: bool,
        duration: Option<std::time::Duration>,
        to_end: bool,
    ) -> anyhow::Result<Box<dyn ImuSource>> {
        let settings = self.settings(config);
        if let Some(scenario) = &self.sim {
            let realtime = match self.pace {
                Pace::Realtime => true,
                Pace::Fast => false,
                Pace::Auto => watched || duration.is_none(),
            };
            let mut faults = FaultPlan::new();
            for (trigger, fault) in &self.faults {
                faults.push(*trigger, *fault);
            }
            let mut source =
                open_sim_with_faults(scenario, self.seed, &settings, realtime, duration, faults)?;
            if to_end {
                source.end_at_scenario_end();
            }
            return Ok(Box::new(source));
        }
        #[cfg(target_os = "linux")]
        {
            Ok(Box::new(open_hardware(&self.bus(config), &settings)?))
        }
        #[cfg(not(target_os = "linux"))]
        {
            anyhow::bail!("real hardware needs Linux (/dev/i2c-*); use --sim SCENARIO")
        }
    }
}

/// A simulated Sense HAT shared between the driver (through [`SharedHat`]'s `I2c`) and
/// the source, which asks it for the ground truth of each sample.
pub type HatHandle = Arc<Mutex<SenseHat>>;

/// The bus of a shared simulated HAT: each transaction locks it.
pub struct SharedHat(pub HatHandle);

impl embedded_hal::i2c::ErrorType for SharedHat {
    type Error = embedded_hal::i2c::ErrorKind;
}

impl embedded_hal::i2c::I2c for SharedHat {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [embedded_hal::i2c::Operation<'_>],
    ) -> Result<(), Self::Error> {
        let mut hat = self
            .0
            .lock()
            .map_err(|_| embedded_hal::i2c::ErrorKind::Other)?;
        hat.transaction(address, operations)
    }
}

impl Clock for SimClock {
    fn now_ns(&self) -> u64 {
        SimClock::now_ns(self)
    }
}

/// The simulator through the real driver: [`FifoSource`] over the register model.
pub struct SimSource {
    inner: FifoSource<SharedHat, SimDelay, SimClock>,
    hat: HatHandle,
    scenario: Scenario,
    seed: u64,
    /// (index, true time s) of the newest samples read.
    true_times: std::collections::VecDeque<(u64, f64)>,
    /// No sample taken after this true time is delivered, s.
    end_s: Option<f64>,
    /// A sample past `end_s` was read.
    ended: bool,
}

/// How many of the newest samples [`SimSource`] knows the true time of (the loop hands them
/// on within a read or two).
const TRUE_TIMES_KEPT: usize = 1024;

impl SimSource {
    /// The scenario being simulated (its name and the sidecar's ground-truth summary).
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Delivers no sample taken after the scenario's end, and then [`ImuSource::ended`]:
    /// the scenario ends there, as in `reckon sim`.
    pub fn end_at_scenario_end(&mut self) {
        self.end_s = Some(self.scenario.trajectory.duration_s());
    }
}

impl ImuSource for SimSource {
    fn info(&self) -> &SourceInfo {
        self.inner.info()
    }

    fn read(&mut self, out: &mut Vec<Reading>) -> anyhow::Result<ReadReport> {
        let first = out.len();
        let report = self.inner.read(out);
        // The true time of each new sample, while its capture is the chip's current one (a
        // re-initialised chip numbers its samples from 0 again).
        if let Ok(hat) = self.hat.lock() {
            let base = self.inner.index_base();
            let mut past_end = None;
            for (i, r) in out.iter().enumerate().skip(first) {
                if let Some(t_s) = hat.fifo_sample_time_s(r.index - base) {
                    if self.end_s.is_some_and(|end| t_s > end) {
                        past_end = Some(i);
                        break;
                    }
                    if self.true_times.len() == TRUE_TIMES_KEPT {
                        self.true_times.pop_front();
                    }
                    self.true_times.push_back((r.index, t_s));
                }
            }
            if let Some(i) = past_end {
                out.truncate(i);
                self.ended = true;
            }
        }
        report
    }

    fn true_time_s(&self, r: &Reading) -> Option<f64> {
        self.true_times
            .iter()
            .rev()
            .find(|(i, _)| *i == r.index)
            .map(|&(_, t)| t)
    }

    fn truth(&self, r: &Reading) -> Option<TruthSample> {
        let t_s = self.true_time_s(r)?;
        let hat = self.hat.lock().ok()?;
        Some(hat.truth(t_s).truth(r.sample.t_ns))
    }

    fn scenario(&self) -> Option<(&str, &GroundTruth)> {
        Some((&self.scenario.name, &self.scenario.truth))
    }

    fn ended(&self) -> bool {
        self.ended
    }

    fn simulation(&self) -> Option<serde_json::Map<String, serde_json::Value>> {
        let hat = self.hat.lock().ok()?;
        Some(host_sim::quick::part_fields(
            self.seed,
            &SensorErrors::datasheet(),
            hat.sensor().part(),
        ))
    }
}

/// The simulated ICM-20948 (datasheet sensor errors, `seed`) moved through `scenario`,
/// read through the real driver. `realtime` paces it to the wall clock.
///
/// # Errors
/// The scenario is unknown, or the driver cannot bring the simulated chip up.
pub fn open_sim(
    scenario: &str,
    seed: u64,
    settings: &DeviceSettings,
    realtime: bool,
    duration: Option<std::time::Duration>,
) -> Result<SimSource, OpenError> {
    open_sim_with_faults(
        scenario,
        seed,
        settings,
        realtime,
        duration,
        FaultPlan::new(),
    )
}

/// [`open_sim`] with faults scheduled on the simulated bus (`host_sim::faults`), for the
/// reliability tests and `--fault`. Times are on the simulator's clock, which starts
/// about 0.2 s (the bring-up) before the first sample.
///
/// # Errors
/// As [`open_sim`].
pub fn open_sim_with_faults(
    scenario: &str,
    seed: u64,
    settings: &DeviceSettings,
    realtime: bool,
    duration: Option<std::time::Duration>,
    faults: FaultPlan,
) -> Result<SimSource, OpenError> {
    // A run longer than the scenario holds still at its end.
    let padded = Options {
        duration_s: duration.map(|d| d.as_secs_f64()),
        ..Options::default()
    };
    let built = host_sim::scenario::build(scenario, &padded)
        .or_else(|_| host_sim::scenario::build(scenario, &Options::default()))
        .map_err(|e| OpenError(format!("--sim {scenario}: {e}")))?;
    let clock = if realtime {
        SimClock::real_time(1.0)
    } else {
        SimClock::simulated()
    };
    let mut hat = SenseHat::with_clock(
        built.trajectory.clone(),
        &SensorErrors::datasheet(),
        seed,
        clock.clone(),
    );
    if settings.address != 0x68 {
        hat = hat.at_address(settings.address);
    }
    // The transaction log would grow without bound over a long run.
    hat.set_logging(false);
    hat.set_faults(faults);
    let delay = hat.delay();
    let hat = Arc::new(Mutex::new(hat));
    let bus = format!("the simulator (scenario {}, seed {seed})", built.name);
    let inner = FifoSource::open(
        SharedHat(Arc::clone(&hat)),
        delay,
        clock,
        settings,
        &bus,
        true,
    )?;
    Ok(SimSource {
        inner,
        hat,
        scenario: built,
        seed,
        true_times: std::collections::VecDeque::with_capacity(TRUE_TIMES_KEPT),
        end_s: None,
        ended: false,
    })
}
