//! Samples from the ICM-20948 through its FIFO, generic over the bus, the delay and the
//! clock, so the same code reads the Pi's `/dev/i2c-1` and the simulated chip.

use std::fmt;

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use host_sim::trace::ImuSample;
use imu_driver::{Address, Config, Error, Icm20948, STANDARD_GRAVITY_MPS2, Sample};
use serde_json::{Value, json};

use crate::config::Preset;

/// A monotonic clock, ns from an arbitrary origin.
pub trait Clock {
    /// Now, ns.
    fn now_ns(&self) -> u64;
}

/// The host's monotonic clock.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock(std::time::Instant);

impl MonotonicClock {
    /// A clock starting now.
    #[must_use]
    pub fn new() -> Self {
        Self(std::time::Instant::now())
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now_ns(&self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now_ns(&self) -> u64 {
        (**self).now_ns()
    }
}

/// One sample as the processing loop uses it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent marks, as the stream's flags"
)]
pub struct Reading {
    /// The canonical trace row: time on the sensor's clock from the first sample (sample
    /// index × corrected period), SI units, body frame; the latest magnetometer and die
    /// temperature readings when there are any.
    pub sample: ImuSample,
    /// The sensor's sample number since the FIFO started (lost samples included).
    pub index: u64,
    /// An accelerometer axis was at full scale.
    pub accel_saturated: bool,
    /// A gyroscope axis was at full scale.
    pub gyro_saturated: bool,
    /// Samples lost just before this one (its index minus the previous sample's, less one),
    /// and why; set by the processing loop.
    pub gap_before: u64,
    /// Why samples were lost before this one, when `gap_before > 0`.
    pub gap_cause: Option<GapCause>,
    /// The magnetometer does not answer: `sample.mag_ut` is `None`, not a stale field.
    pub mag_lost: bool,
    /// Part of a run of identical raw samples longer than real noise allows: the data
    /// registers are frozen (set by the processing loop).
    pub stuck: bool,
    /// A value jumped away from both neighbours and back further than the low-pass filter
    /// lets a real signal do in one sample: a corrupted transfer (set by the loop).
    pub implausible: bool,
}

/// Why samples were lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GapCause {
    /// The FIFO filled up (the host did not read in time); it was reset.
    FifoOverflow,
    /// A FIFO read failed part-way; the FIFO was reset so no packet is misaligned.
    BusFault,
    /// The chip reset itself (e.g. a brown-out) and was set up again.
    DeviceReset,
}

impl GapCause {
    /// Name in summaries and sidecars.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::FifoOverflow => "fifo_overflow",
            Self::BusFault => "bus_fault",
            Self::DeviceReset => "device_reset",
        }
    }
}

/// What a source reports about itself (for sidecars and summaries).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceInfo {
    /// `/dev/i2c-1 at address 0x68` or `the simulator (scenario walk, seed 1) at address 0x68`.
    pub description: String,
    /// True for the simulator.
    pub simulated: bool,
    /// The rate the settings ask for, Hz.
    pub nominal_odr_hz: f64,
    /// The rate corrected by `TIMEBASE_CORRECTION_PLL`, Hz: what timestamps use.
    pub odr_hz: f64,
    /// `TIMEBASE_CORRECTION_PLL`, signed, 0.079 % per LSB.
    pub timebase_correction: i8,
    /// The device configuration, for the sidecar.
    pub device_config: Value,
    /// Accelerometer full scale, m/s², when known (for the plausibility checks).
    pub accel_full_scale_mps2: Option<f64>,
    /// Gyroscope full scale, rad/s, when known.
    pub gyro_full_scale_rad_s: Option<f64>,
}

/// Counters of one read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadReport {
    /// Samples appended.
    pub samples: usize,
    /// Samples lost (FIFO overflow, a reset after a failed read, a device reset); the next
    /// sample's index accounts for them.
    pub lost: u64,
    /// Why, when `lost > 0` (the most serious cause if several).
    pub gap: Option<GapCause>,
    /// Bus transactions that failed and were retried.
    pub retries: u64,
    /// The magnetometer stopped answering (`Some(false)`) or answers again (`Some(true)`).
    pub mag_present: Option<bool>,
}

impl ReadReport {
    fn lose(&mut self, samples: u64, cause: GapCause) {
        self.lost += samples;
        self.gap = self.gap.max(Some(cause));
    }
}

/// The processing loop's view of a sensor.
pub trait ImuSource {
    /// What the source is.
    fn info(&self) -> &SourceInfo;
    /// Waits up to about one poll period and appends the samples that arrived to `out`.
    ///
    /// # Errors
    /// The bus failed (the samples already appended are good).
    fn read(&mut self, out: &mut Vec<Reading>) -> anyhow::Result<ReadReport>;

    /// The true time a recent sample was taken at, s, when the source knows it (the
    /// simulator, whose clock starts about 0.2 s before the first sample).
    fn true_time_s(&self, _reading: &Reading) -> Option<f64> {
        None
    }

    /// The ground truth at a sample, when the source knows it (the simulator), stamped with
    /// the sample's `t_ns`.
    fn truth(&self, _reading: &Reading) -> Option<host_sim::trace::TruthSample> {
        None
    }

    /// The simulated scenario's name and ground-truth summary, for a simulator.
    fn scenario(&self) -> Option<(&str, &host_sim::trace::GroundTruth)> {
        None
    }

    /// For a simulator, what `reckon sim`'s sidecar states about the simulated part: its
    /// `seed`, `noise_profile` and the errors drawn for it (`simulated_part`), so a
    /// recording's estimates can be checked against them.
    fn simulation(&self) -> Option<serde_json::Map<String, Value>> {
        None
    }

    /// No more samples will come: a simulated scenario opened to end at its end has
    /// delivered its last sample (a sensor never ends).
    fn ended(&self) -> bool {
        false
    }
}

/// The device could not be opened.
#[derive(Debug)]
pub struct OpenError(pub String);

impl fmt::Display for OpenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for OpenError {}

/// Device settings: a preset and an optional output data rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceSettings {
    /// 7-bit address.
    pub address: u8,
    /// Sensor settings.
    pub preset: Preset,
    /// Output data rate, Hz (rounded to the nearest 1125 / (1 + divider)).
    pub odr_hz: Option<f64>,
}

impl Default for DeviceSettings {
    fn default() -> Self {
        Self {
            address: 0x68,
            preset: Preset::Default,
            odr_hz: None,
        }
    }
}

impl DeviceSettings {
    /// The driver configuration these settings give.
    ///
    /// # Errors
    /// The rate is not within 4.4–1125 Hz.
    pub fn driver_config(&self) -> Result<Config, OpenError> {
        let mut c = match self.preset {
            Preset::Default => Config::PROJECT_DEFAULT,
            Preset::Lab => Config::LAB_VENDOR,
        };
        if let Some(odr) = self.odr_hz {
            if !(odr.is_finite() && crate::config::ODR_RANGE_HZ.contains(&odr)) {
                return Err(OpenError(format!(
                    "--odr {odr} Hz is out of range: the ICM-20948 samples at 1125 Hz / (1 + divider), \
                     divider 0..=255, so 4.4..=1125 Hz"
                )));
            }
            let divider = (1125.0 / odr - 1.0).round().clamp(0.0, 255.0) as u8;
            if let Some(note) = odr_note(odr, divider) {
                eprintln!("reckon: note: {note}");
            }
            c.gyro_divider = divider;
            c.accel_divider = u16::from(divider);
        }
        Ok(c)
    }
}

/// What `--odr` gives when it is not one of the chip's rates 1125 Hz / (1 + divider).
fn odr_note(odr_hz: f64, divider: u8) -> Option<String> {
    let actual = 1125.0 / (1.0 + f64::from(divider));
    ((actual - odr_hz).abs() > 1e-9 * odr_hz).then(|| {
        format!("--odr {odr_hz} Hz runs at {actual:.1} Hz, the nearest rate the ICM-20948 has (1125 Hz / {})", 1 + u16::from(divider))
    })
}

/// Retries of a failed bus operation, and the wait before each, µs: 0.5, 1, 2, 4 and 8 ms
/// (15.5 ms in all, longer than the 11 ms an ICM-20948 takes to answer after a reset).
pub const RETRY_BACKOFF_US: [u32; 5] = [500, 1_000, 2_000, 4_000, 8_000];

/// The health check ([`Icm20948::health`]) runs every this many reads (about 50 ms), and
/// after a read that should have brought samples but did not.
pub const HEALTH_EVERY_READS: u64 = 5;

/// While reads keep failing, the wait before the next one doubles from the poll period up to
/// this, ms: under half of what the FIFO holds at the default rate (187 ms), so a bus that
/// comes back soon loses no samples.
pub const MAX_READ_BACKOFF_MS: u32 = 80;

/// Runs `op` on the device, retrying a failure after each wait of [`RETRY_BACKOFF_US`];
/// `retries` counts the failed attempts that were retried.
fn retry<I2C, D, T, E>(
    dev: &mut Icm20948<I2C>,
    delay: &mut D,
    retries: &mut u64,
    mut op: impl FnMut(&mut Icm20948<I2C>, &mut D) -> Result<T, Error<E>>,
) -> Result<T, Error<E>>
where
    D: DelayNs,
{
    let mut result = op(dev, delay);
    for wait_us in RETRY_BACKOFF_US {
        match result {
            // Bus errors are worth another try; a wrong id or a bad configuration is not.
            Err(Error::I2c(_) | Error::NotFound { .. } | Error::MagnetometerTimeout) => {
                *retries += 1;
                delay.delay_us(wait_us);
                result = op(dev, delay);
            }
            _ => break,
        }
    }
    result
}

/// The FIFO reader: `imu-driver` over any `I2c`, paced by a `DelayNs`, timed by a [`Clock`].
///
/// It survives what a shared, bumped bus does: failed transactions are retried with backoff
/// ([`RETRY_BACKOFF_US`]); a health check every [`HEALTH_EVERY_READS`] reads (and after a
/// read that brought nothing when samples were due) finds a chip that reset itself, sets it
/// up again and carries the sample numbering on from the host's clock, so the gap shows
/// in the indices and is reported ([`GapCause::DeviceReset`]); a magnetometer that stops
/// answering is reported, its field withheld ([`Reading::mag_lost`]) and it is set up anew
/// once it answers.
pub struct FifoSource<I2C, D, C> {
    dev: Icm20948<I2C>,
    delay: D,
    clock: C,
    config: Config,
    info: SourceInfo,
    bus: String,
    period_ns: f64,
    poll_us: u32,
    last_read_ns: Option<u64>,
    fifo_buf: Vec<u8>,
    samples: Vec<Sample>,
    /// Added to the driver's sample indices: the numbering carries on across re-inits.
    index_base: u64,
    /// The newest sample delivered (index) and the host time of the read that brought it.
    newest: Option<(u64, u64)>,
    reads: u64,
    /// The previous read brought nothing although samples were due, or failed.
    suspect: bool,
    /// The last health check was inconclusive (two reads disagreed).
    recheck: bool,
    /// Reads in a row that failed (for the backoff).
    failures: u32,
    mag_present: bool,
    /// Health checks in a row that saw the magnetometer NACK (one may be a corrupted read of
    /// `I2C_MST_STATUS`; two in a row are believed).
    mag_nacks: u32,
    /// Latest magnetometer (µT, body) and temperature (°C) readings.
    mag_ut: Option<[f64; 3]>,
    temp_c: Option<f64>,
}

impl<I2C, E, D, C> FifoSource<I2C, D, C>
where
    I2C: I2c<Error = E>,
    E: fmt::Debug,
    D: DelayNs,
    C: Clock,
{
    /// Initialises the ICM-20948 at `settings.address` on `i2c` and starts its FIFO.
    /// `bus` names the bus in messages (`/dev/i2c-1`). Bus errors during the bring-up are
    /// retried a few times; a device that does not answer fails within milliseconds.
    ///
    /// # Errors
    /// Nothing answers at the address, the chip is not an ICM-20948, or the set-up fails:
    /// the message says which, e.g. `no ICM-20948 at 0x68 on /dev/i2c-1: read WHO_AM_I 0x05`.
    pub fn open(
        i2c: I2C,
        mut delay: D,
        clock: C,
        settings: &DeviceSettings,
        bus: &str,
        simulated: bool,
    ) -> Result<Self, OpenError> {
        let config = settings.driver_config()?;
        let address = settings.address;
        let mut dev = Icm20948::new(i2c, Address::Custom(address));
        let nowhere =
            |what: String| OpenError(format!("no ICM-20948 at 0x{address:02x} on {bus}: {what}"));
        let mut retries = 0;
        retry(&mut dev, &mut delay, &mut retries, |dev, delay| {
            dev.init(delay, &config)
        })
        .map_err(|e| match e {
            Error::UnexpectedDeviceId(id) => {
                nowhere(format!("read WHO_AM_I 0x{id:02X} (expected 0xEA)"))
            }
            Error::I2c(e) | Error::NotFound { error: e, .. } => {
                nowhere(format!("nothing answered ({e:?})"))
            }
            other => OpenError(format!("ICM-20948 at 0x{address:02x} on {bus}: {other}")),
        })?;
        let mut source = Self {
            dev,
            delay,
            clock,
            config,
            info: SourceInfo {
                description: format!("{bus} at address 0x{address:02x}"),
                simulated,
                nominal_odr_hz: 0.0,
                odr_hz: 0.0,
                timebase_correction: 0,
                device_config: config_json(&config, settings.preset),
                accel_full_scale_mps2: Some(
                    f64::from(config.accel_range.full_scale_g()) * f64::from(STANDARD_GRAVITY_MPS2),
                ),
                gyro_full_scale_rad_s: Some(
                    f64::from(config.gyro_range.full_scale_dps()).to_radians(),
                ),
            },
            bus: bus.to_owned(),
            period_ns: 0.0,
            poll_us: 0,
            last_read_ns: None,
            fifo_buf: vec![0; imu_driver::FIFO_SIZE_BYTES],
            samples: vec![Sample::default(); imu_driver::FIFO_SIZE_BYTES / 12],
            index_base: 0,
            newest: None,
            reads: 0,
            suspect: false,
            recheck: false,
            failures: 0,
            mag_present: config.magnetometer.is_on(),
            mag_nacks: 0,
            mag_ut: None,
            temp_c: None,
        };
        source.start().map_err(|e| {
            OpenError(format!(
                "ICM-20948 at 0x{address:02x} on {bus}: starting the FIFO: {e}"
            ))
        })?;
        Ok(source)
    }

    /// After `init`: waits for the first magnetometer measurement, starts the FIFO and takes
    /// the rates the driver now reports.
    fn start(&mut self) -> Result<(), Error<E>> {
        // Wait for the first magnetometer measurement (100 Hz: within 10 ms), so the first
        // samples already carry a field rather than the copy's power-on zeros.
        self.mag_ut = None;
        if self.config.magnetometer.is_on() {
            for _ in 0..25 {
                if let Ok(s) = self.dev.read_sample()
                    && let Some(m) = s.mag.filter(|m| m.data_ready && !m.overflow)
                {
                    self.mag_ut = Some(m.field_ut.map(f64::from));
                    break;
                }
                self.delay.delay_ms(2);
            }
        }
        let mut retries = 0;
        retry(&mut self.dev, &mut self.delay, &mut retries, |dev, _| {
            dev.enable_fifo()
        })?;
        let odr_hz = f64::from(self.dev.odr_hz());
        self.info.nominal_odr_hz = f64::from(self.dev.nominal_odr_hz());
        self.info.odr_hz = odr_hz;
        self.info.timebase_correction = self.dev.timebase_correction();
        self.period_ns = 1e9 / odr_hz;
        // Read about every 10 ms (the FIFO holds 42 samples, 187 ms at 225 Hz), and at
        // least every two samples at low rates.
        self.poll_us = (10_000.0_f64).min(2e6 / odr_hz) as u32;
        self.last_read_ns = Some(self.clock.now_ns());
        Ok(())
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.dev.destroy()
    }

    /// What is added to the driver's sample numbers: 0 until the chip was set up again
    /// after a reset, then where its new numbering starts on the old one.
    #[must_use]
    pub fn index_base(&self) -> u64 {
        self.index_base
    }

    fn reading(&self, s: &Sample) -> Reading {
        let index = self.index_base + s.index;
        Reading {
            sample: ImuSample {
                t_ns: (index as f64 * self.period_ns).round() as i64,
                gyro_rad_s: s.gyro_rad_s.map(f64::from),
                accel_mps2: s.accel_mps2.map(f64::from),
                mag_ut: self.mag_ut.filter(|_| self.mag_present),
                temp_c: self.temp_c,
            },
            index,
            accel_saturated: s.accel_saturated.iter().any(|&b| b),
            gyro_saturated: s.gyro_saturated.iter().any(|&b| b),
            mag_lost: self.config.magnetometer.is_on() && !self.mag_present,
            ..Reading::default()
        }
    }

    /// Checks the chip; sets it up again if it reset, follows the magnetometer.
    fn check_health(&mut self, report: &mut ReadReport) -> anyhow::Result<()> {
        let mut check = || {
            retry(
                &mut self.dev,
                &mut self.delay,
                &mut report.retries,
                |dev, _| dev.health(),
            )
        };
        let health = check()
            .map_err(|e| anyhow::anyhow!("checking the ICM-20948 (health read-back): {e}"))?;
        if !health.is_ok() {
            // A corrupted read is not a reset: believe it only if a second read says the
            // same; if they differ, look again at the next read.
            let again = check()
                .map_err(|e| anyhow::anyhow!("checking the ICM-20948 (health read-back): {e}"))?;
            if again.is_ok() {
                return Ok(());
            }
            if again != health {
                self.recheck = true;
                return Ok(());
            }
            tracing::warn!(
                "the ICM-20948 on {} lost its configuration (WHO_AM_I 0x{:02X}): setting it up again",
                self.bus,
                again.who_am_i
            );
            return self.reinitialise(report);
        }
        if self.config.magnetometer.is_on() {
            self.follow_magnetometer(health.mag_nack, report);
        }
        Ok(())
    }

    fn follow_magnetometer(&mut self, nack: bool, report: &mut ReadReport) {
        self.mag_nacks = if nack { self.mag_nacks + 1 } else { 0 };
        if self.mag_present && nack && self.mag_nacks < 2 {
            // Look again at the next read before believing it.
            self.recheck = true;
        } else if self.mag_present && nack {
            tracing::warn!("the magnetometer (AK09916) stopped answering: no heading from it");
            self.mag_present = false;
            self.mag_ut = None;
            report.mag_present = Some(false);
        } else if !self.mag_present && !nack {
            // Answering again; it may have lost power too: set it up as init does.
            let mut retries = 0;
            if retry(
                &mut self.dev,
                &mut self.delay,
                &mut retries,
                Icm20948::restart_magnetometer,
            )
            .is_ok()
            {
                tracing::warn!("the magnetometer (AK09916) answers again");
                self.mag_present = true;
                report.mag_present = Some(true);
            }
            report.retries += retries;
        }
    }

    /// Brings a chip that reset itself back, and carries the numbering on: the newest sample
    /// delivered was taken at about the time of the read that brought it, the new capture
    /// starts one period after the FIFO is enabled.
    fn reinitialise(&mut self, report: &mut ReadReport) -> anyhow::Result<()> {
        let config = self.config;
        retry(
            &mut self.dev,
            &mut self.delay,
            &mut report.retries,
            |dev, delay| dev.init(delay, &config),
        )
        .map_err(|e| anyhow::anyhow!("setting the ICM-20948 up again after a reset: {e}"))?;
        self.start()
            .map_err(|e| anyhow::anyhow!("restarting the FIFO after a reset: {e}"))?;
        let now = self.clock.now_ns();
        let (next, lost) = match self.newest {
            Some((index, read_ns)) => {
                let elapsed = now.saturating_sub(read_ns) as f64;
                let missed = (elapsed / self.period_ns).round() as u64;
                (index + 1 + missed, missed)
            }
            None => (0, 0),
        };
        self.index_base = next;
        report.lose(lost, GapCause::DeviceReset);
        // A reset device with the magnetometer: `start` read it afresh.
        if self.config.magnetometer.is_on() && !self.mag_present && self.mag_ut.is_some() {
            self.mag_present = true;
            report.mag_present = Some(true);
        }
        Ok(())
    }

    fn read_inner(
        &mut self,
        out: &mut Vec<Reading>,
        report: &mut ReadReport,
    ) -> anyhow::Result<()> {
        self.reads += 1;
        if self.suspect
            || std::mem::take(&mut self.recheck)
            || self.reads.is_multiple_of(HEALTH_EVERY_READS)
        {
            self.check_health(report)?;
        }
        // The magnetometer copy and the die temperature, once per read: both change slowly.
        let s = retry(
            &mut self.dev,
            &mut self.delay,
            &mut report.retries,
            |dev, _| dev.read_sample(),
        )
        .map_err(|e| anyhow::anyhow!("reading the ICM-20948 data registers: {e}"))?;
        self.temp_c = s.temp_c.map(f64::from);
        // The copy shows DRDY only on the first read after each measurement; before the
        // first one it holds zeros.
        if let Some(m) = s
            .mag
            .filter(|m| self.mag_present && !m.overflow && (m.data_ready || self.mag_ut.is_some()))
        {
            self.mag_ut = Some(m.field_ut.map(f64::from));
        }
        let (clock, last_read_ns) = (&self.clock, &mut self.last_read_ns);
        let (buf, samples) = (&mut self.fifo_buf, &mut self.samples);
        let read = retry(
            &mut self.dev,
            &mut self.delay,
            &mut report.retries,
            |dev, _| {
                // The time since the previous attempt: the driver adds up the failed ones.
                let now = clock.now_ns();
                let since_s = last_read_ns.map(|t| now.saturating_sub(t) as f32 * 1e-9);
                *last_read_ns = Some(now);
                dev.read_fifo_samples(buf, samples, since_s)
            },
        )
        .map_err(|e| anyhow::anyhow!("reading the ICM-20948 FIFO: {e}"))?;
        if read.resynchronised {
            report.lose(u64::from(read.lost_samples), GapCause::BusFault);
        } else if read.overflow {
            report.lose(u64::from(read.lost_samples), GapCause::FifoOverflow);
        }
        for i in 0..read.packets {
            let r = self.reading(&self.samples[i]);
            out.push(r);
        }
        report.samples = read.packets;
        if let Some(last) = out.last() {
            self.newest = Some((last.index, self.clock.now_ns()));
        }
        // Nothing in 3 sample periods or more: the chip may have reset. Look next time.
        let due = self.newest.map_or(0.0, |(_, t)| {
            self.clock.now_ns().saturating_sub(t) as f64 / self.period_ns
        });
        self.suspect = read.packets == 0 && due >= 3.0;
        Ok(())
    }
}

impl<I2C, E, D, C> ImuSource for FifoSource<I2C, D, C>
where
    I2C: I2c<Error = E>,
    E: fmt::Debug,
    D: DelayNs,
    C: Clock,
{
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn read(&mut self, out: &mut Vec<Reading>) -> anyhow::Result<ReadReport> {
        // While reads fail, wait longer and longer before the next one.
        let backoff_us = if self.failures == 0 {
            0
        } else {
            (u64::from(self.poll_us) << self.failures.min(10))
                .min(u64::from(MAX_READ_BACKOFF_MS) * 1000) as u32
        };
        self.delay.delay_us(self.poll_us + backoff_us);
        let mut report = ReadReport::default();
        match self.read_inner(out, &mut report) {
            Ok(()) => {
                self.failures = 0;
                Ok(report)
            }
            Err(e) => {
                self.failures += 1;
                // Whatever failed, look at the chip before the next read.
                self.suspect = true;
                Err(e.context(format!("{} retries", report.retries)))
            }
        }
    }
}

/// The device configuration as the sidecar records it.
#[must_use]
pub fn config_json(c: &Config, preset: Preset) -> Value {
    json!({
        "preset": match preset { Preset::Default => "default", Preset::Lab => "lab" },
        "accel_range": format!("{:?}", c.accel_range),
        "accel_dlpf": format!("{:?}", c.accel_dlpf),
        "accel_divider": c.accel_divider,
        "gyro_range": format!("{:?}", c.gyro_range),
        "gyro_dlpf": format!("{:?}", c.gyro_dlpf),
        "gyro_divider": c.gyro_divider,
        "magnetometer": format!("{:?}", c.magnetometer),
        "fifo": c.fifo.map(|f| json!({"temperature": f.temperature, "magnetometer": f.magnetometer})),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odr_to_divider() {
        let s = |odr| DeviceSettings {
            odr_hz: Some(odr),
            ..DeviceSettings::default()
        };
        assert_eq!(s(225.0).driver_config().unwrap().gyro_divider, 4);
        assert_eq!(s(1125.0).driver_config().unwrap().gyro_divider, 0);
        assert_eq!(s(100.0).driver_config().unwrap().accel_divider, 10);
        assert_eq!(
            odr_note(100.0, 10).unwrap(),
            "--odr 100 Hz runs at 102.3 Hz, the nearest rate the ICM-20948 has (1125 Hz / 11)"
        );
        assert_eq!(odr_note(225.0, 4), None);
        assert!(s(2000.0).driver_config().is_err());
        assert!(
            s(1.0)
                .driver_config()
                .unwrap_err()
                .to_string()
                .contains("4.4")
        );
        let lab = DeviceSettings {
            preset: Preset::Lab,
            ..DeviceSettings::default()
        };
        assert_eq!(lab.driver_config().unwrap(), Config::LAB_VENDOR);
        assert_eq!(
            DeviceSettings::default().driver_config().unwrap(),
            Config::default()
        );
    }
}
