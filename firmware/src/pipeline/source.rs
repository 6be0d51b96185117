//! Samples from the ICM-20948 through its FIFO, generic over the bus, the delay and the
//! clock, so the same code reads the Pi's `/dev/i2c-1` and the simulated chip.

use std::fmt;

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use host_sim::trace::ImuSample;
use imu_driver::{Address, Config, Error, Icm20948, Sample};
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
}

/// What a source reports about itself (for sidecars and summaries).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceInfo {
    /// `/dev/i2c-1 0x68` or `simulated ICM-20948 (scenario walk, seed 1)`.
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
}

/// Counters of one read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadReport {
    /// Samples appended.
    pub samples: usize,
    /// Samples the FIFO dropped before these (overflow).
    pub lost: u64,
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

    /// The ground truth at a sample, when the source knows it (the simulator), stamped with
    /// the sample's `t_ns`.
    fn truth(&self, _reading: &Reading) -> Option<host_sim::trace::TruthSample> {
        None
    }

    /// The simulated scenario's name and ground-truth summary, for a simulator.
    fn scenario(&self) -> Option<(&str, &host_sim::trace::GroundTruth)> {
        None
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
            if !(odr.is_finite() && (1125.0 / 256.0..=1125.0).contains(&odr)) {
                return Err(OpenError(format!(
                    "--odr {odr} Hz is out of range: the ICM-20948 samples at 1125 Hz / (1 + divider), \
                     divider 0..=255, so 4.4..=1125 Hz"
                )));
            }
            let divider = (1125.0 / odr - 1.0).round().clamp(0.0, 255.0) as u8;
            c.gyro_divider = divider;
            c.accel_divider = u16::from(divider);
        }
        Ok(c)
    }
}

/// The FIFO reader: `imu-driver` over any `I2c`, paced by a `DelayNs`, timed by a [`Clock`].
pub struct FifoSource<I2C, D, C> {
    dev: Icm20948<I2C>,
    delay: D,
    clock: C,
    info: SourceInfo,
    period_ns: f64,
    poll_us: u32,
    last_read_ns: Option<u64>,
    fifo_buf: Vec<u8>,
    samples: Vec<Sample>,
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
    /// `bus` names the bus in messages (`/dev/i2c-1`).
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
        dev.init(&mut delay, &config).map_err(|e| match e {
            Error::UnexpectedDeviceId(id) => {
                nowhere(format!("read WHO_AM_I 0x{id:02X} (expected 0xEA)"))
            }
            Error::I2c(e) => nowhere(format!("nothing answered ({e:?})")),
            other => OpenError(format!("ICM-20948 at 0x{address:02x} on {bus}: {other}")),
        })?;
        // Wait for the first magnetometer measurement (100 Hz: within 10 ms), so the first
        // samples already carry a field rather than the copy's power-on zeros.
        let mut mag_ut = None;
        if config.magnetometer.is_on() {
            for _ in 0..25 {
                if let Ok(s) = dev.read_sample()
                    && let Some(m) = s.mag.filter(|m| m.data_ready && !m.overflow)
                {
                    mag_ut = Some(m.field_ut.map(f64::from));
                    break;
                }
                delay.delay_ms(2);
            }
        }
        dev.enable_fifo().map_err(|e| {
            OpenError(format!(
                "ICM-20948 at 0x{address:02x} on {bus}: starting the FIFO: {e}"
            ))
        })?;
        let odr_hz = f64::from(dev.odr_hz());
        let info = SourceInfo {
            description: format!("{bus} 0x{address:02x}"),
            simulated,
            nominal_odr_hz: f64::from(dev.nominal_odr_hz()),
            odr_hz,
            timebase_correction: dev.timebase_correction(),
            device_config: config_json(&config, settings.preset),
        };
        // Read about every 10 ms (the FIFO holds 42 samples, 187 ms at 225 Hz), and at
        // least every two samples at low rates.
        let poll_us = (10_000.0_f64).min(2e6 / odr_hz) as u32;
        Ok(Self {
            dev,
            delay,
            clock,
            info,
            period_ns: 1e9 / odr_hz,
            poll_us,
            last_read_ns: None,
            fifo_buf: vec![0; imu_driver::FIFO_SIZE_BYTES],
            samples: vec![Sample::default(); imu_driver::FIFO_SIZE_BYTES / 12],
            mag_ut,
            temp_c: None,
        })
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.dev.destroy()
    }

    fn reading(&self, s: &Sample) -> Reading {
        Reading {
            sample: ImuSample {
                t_ns: (s.index as f64 * self.period_ns).round() as i64,
                gyro_rad_s: s.gyro_rad_s.map(f64::from),
                accel_mps2: s.accel_mps2.map(f64::from),
                mag_ut: self.mag_ut,
                temp_c: self.temp_c,
            },
            index: s.index,
            accel_saturated: s.accel_saturated.iter().any(|&b| b),
            gyro_saturated: s.gyro_saturated.iter().any(|&b| b),
        }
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
        self.delay.delay_us(self.poll_us);
        let now = self.clock.now_ns();
        let since_s = self
            .last_read_ns
            .map(|t| (now.saturating_sub(t)) as f32 * 1e-9);
        self.last_read_ns = Some(now);
        // The magnetometer copy and the die temperature, once per read: both change slowly.
        match self.dev.read_sample() {
            Ok(s) => {
                self.temp_c = s.temp_c.map(f64::from);
                // The copy shows DRDY only on the first read after each measurement; before
                // the first one it holds zeros.
                if let Some(m) = s
                    .mag
                    .filter(|m| !m.overflow && (m.data_ready || self.mag_ut.is_some()))
                {
                    self.mag_ut = Some(m.field_ut.map(f64::from));
                }
            }
            Err(e) => anyhow::bail!("reading the ICM-20948 data registers: {e}"),
        }
        let read = self
            .dev
            .read_fifo_samples(&mut self.fifo_buf, &mut self.samples, since_s)
            .map_err(|e| anyhow::anyhow!("reading the ICM-20948 FIFO: {e}"))?;
        for i in 0..read.packets {
            let r = self.reading(&self.samples[i]);
            out.push(r);
        }
        Ok(ReadReport {
            samples: read.packets,
            lost: u64::from(read.lost_samples),
        })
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
