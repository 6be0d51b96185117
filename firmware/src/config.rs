//! The TOML config file (`--config FILE` or `$RECKON_CONFIG`): settings for `run`, `tilt`
//! and `record`, so a systemd unit can start `reckon run` without a long command line.
//! Flags on the command line override it. A file named is read and checked (syntax, keys,
//! types, ranges) whatever the command, so a broken one never goes unnoticed. A relative
//! path in it is from the folder of the file (so a config and its calibrations can move
//! together); one given by a flag is from the working directory.
//!
//! ```toml
//! [device]
//! i2c = "/dev/i2c-1"    # the bus
//! address = 0x68        # 7-bit I2C address
//! preset = "default"    # "default" (±4 g, ±500 °/s, 225 Hz) or "lab" (the vendor driver's)
//! odr_hz = 225.0        # output data rate asked of the IMU
//!
//! [run]
//! out = "/dev/serial0"  # "-" for stdout, a serial port, or a file
//! baud = 115200         # for serial ports
//! format = "binary"     # text, csv, jsonl, binary
//! rate_hz = 100.0       # estimates per second
//! mag_cal = "/etc/reckon/magcal.json"   # heading from the calibrated magnetometer
//! accel_cal = "/etc/reckon/accelcal.json"   # accelerometer bias and scale removed
//! declination_deg = 13.0                # magnetic declination, degrees east (true north)
//! noise = "/etc/reckon/allan.json"      # dead reckoning tuned from reckon allan --json
//! ```

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Deserialize;
use toml::Spanned;

use crate::stream::Format;

/// The whole config file. Every field is optional; unknown keys are errors (a typo must not
/// silently fall back to a default).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Where the IMU is and how to set it up.
    #[serde(default)]
    pub device: DeviceConfig,
    /// Output of `reckon run`.
    #[serde(default)]
    pub run: RunConfig,
    /// The file this was read from, for errors about its values.
    #[serde(skip)]
    pub file: Option<PathBuf>,
}

/// `[device]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeviceConfig {
    /// I2C bus device, e.g. `/dev/i2c-1`.
    pub i2c: Option<PathBuf>,
    /// 7-bit I2C address (0x68 or 0x69).
    pub address: Option<u8>,
    /// Sensor settings preset.
    pub preset: Option<Preset>,
    /// Output data rate, Hz.
    pub odr_hz: Option<f64>,
}

/// `[run]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// `-` (stdout), a serial port, or a file.
    pub out: Option<String>,
    /// Serial baud rate.
    pub baud: Option<u32>,
    /// Stream format.
    pub format: Option<Format>,
    /// Estimates per second, Hz.
    pub rate_hz: Option<f64>,
    /// A magnetometer calibration from `reckon calibrate mag` (JSON): heading from the
    /// corrected magnetometer.
    pub mag_cal: Option<PathBuf>,
    /// An accelerometer calibration from `reckon calibrate accel` (JSON): every sample
    /// corrected before the estimators.
    pub accel_cal: Option<PathBuf>,
    /// Magnetic declination, degrees east of true north, when the magnetometer is used.
    pub declination_deg: Option<f32>,
    /// A `reckon allan --json` result of this sensor at rest: dead reckoning's Q and R from
    /// its noise instead of the datasheet's.
    pub noise: Option<PathBuf>,
}

/// Sensor settings presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The project default: ±4 g, ±500 °/s, DLPF ≈ 50 Hz, 225 Hz, magnetometer at 100 Hz.
    #[default]
    Default,
    /// The course's vendor Python driver: ±2 g, ±1000 °/s, divider 7, DLPF config 6.
    Lab,
}

impl Config {
    /// Reads and checks a config file.
    ///
    /// # Errors
    /// The file cannot be read, is not TOML, or has an unknown key, a value of the wrong
    /// type or one out of range (the error names the file, line and column, and the key).
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config file {}", path.display()))?;
        Self::parse(&text, path)
    }

    /// Parses config text; `path` is used in errors.
    ///
    /// # Errors
    /// As [`Config::load`].
    pub fn parse(text: &str, path: &Path) -> anyhow::Result<Self> {
        let at = |span: Option<std::ops::Range<usize>>, what: &str| match span {
            Some(s) => {
                let (l, c) = line_col(text, s.start);
                anyhow::anyhow!("{}:{l}:{c}: {what}", path.display())
            }
            None => anyhow::anyhow!("{}: {what}", path.display()),
        };
        let at_key = |e: &toml::de::Error| {
            let message = match e.span().and_then(|s| value_key(text, s.start)) {
                Some(key) => format!("{key}: {}", e.message()),
                None => e.message().to_owned(),
            };
            at(e.span(), &message)
        };
        let mut config: Self = toml::from_str(text).map_err(|e| at_key(&e))?;
        // The same text again, keeping where each number is, to check its range.
        let numbers: Numbers = toml::from_str(text).map_err(|e| at(e.span(), e.message()))?;
        numbers
            .check(text)
            .map_err(|(span, what)| at(Some(span), &what))?;
        let folder = path.parent().unwrap_or(Path::new(""));
        let beside = |p: &mut Option<PathBuf>| {
            if let Some(p) = p.as_mut().filter(|p| p.is_relative()) {
                *p = folder.join(&*p);
            }
        };
        beside(&mut config.device.i2c);
        beside(&mut config.run.mag_cal);
        beside(&mut config.run.accel_cal);
        beside(&mut config.run.noise);
        if let Some(out) = config.run.out.as_mut()
            && out != "-"
            && Path::new(out).is_relative()
        {
            *out = folder.join(&*out).to_string_lossy().into_owned();
        }
        config.file = Some(path.to_path_buf());
        Ok(config)
    }

    /// Reads the file a flag names, or else the one this config's `key` (e.g.
    /// `run.mag_cal`) names, `value`; an error about the config's file names the config
    /// file and the key.
    ///
    /// # Errors
    /// What `read` reports.
    pub fn read_path<T>(
        &self,
        flag: Option<&Path>,
        value: Option<&Path>,
        key: &str,
        read: impl FnOnce(&Path) -> anyhow::Result<T>,
    ) -> anyhow::Result<Option<T>> {
        match (flag, value) {
            (Some(p), _) => read(p).map(Some),
            (None, Some(p)) => read(p).map(Some).with_context(|| {
                let file = self.file.as_deref().unwrap_or(Path::new("the config file"));
                format!("{}: {key}", file.display())
            }),
            (None, None) => Ok(None),
        }
    }

    /// The config named by `--config`/`$RECKON_CONFIG`, or the empty config.
    ///
    /// # Errors
    /// As [`Config::load`].
    pub fn from_option(path: Option<&Path>) -> anyhow::Result<Self> {
        path.map_or_else(|| Ok(Self::default()), Self::load)
    }
}

/// Output data rates the ICM-20948 can be set to, Hz: 1125 Hz / (1 + divider), divider
/// 0..=255 (`--odr` and `device.odr_hz`).
pub const ODR_RANGE_HZ: RangeInclusive<f64> = 1125.0 / 256.0..=1125.0;

/// The numbers of the config file with where they are, for the range checks that types
/// cannot make (the flags make the same checks where they are used).
#[derive(Deserialize, Default)]
struct Numbers {
    #[serde(default)]
    device: DeviceNumbers,
    #[serde(default)]
    run: RunNumbers,
}

#[derive(Deserialize, Default)]
struct DeviceNumbers {
    address: Option<Spanned<u8>>,
    odr_hz: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
struct RunNumbers {
    rate_hz: Option<Spanned<f64>>,
    declination_deg: Option<Spanned<f64>>,
}

impl Numbers {
    /// The first value out of range: where it is, and what is wrong, naming the key and
    /// quoting the value as `text` has it.
    fn check(&self, text: &str) -> Result<(), (std::ops::Range<usize>, String)> {
        let bad = |span: std::ops::Range<usize>, key: &str, why: &str| {
            let written = text.get(span.clone()).unwrap_or("?");
            Err((span, format!("{key} = {written} {why}")))
        };
        if let Some(a) = &self.device.address
            && *a.get_ref() >= 0x80
        {
            return bad(
                a.span(),
                "device.address",
                "is not a 7-bit I2C address (e.g. 0x68)",
            );
        }
        if let Some(odr) = &self.device.odr_hz
            && !(odr.get_ref().is_finite() && ODR_RANGE_HZ.contains(odr.get_ref()))
        {
            return bad(
                odr.span(),
                "device.odr_hz",
                "Hz is out of range: the ICM-20948 samples at 1125 Hz / (1 + divider), \
                 divider 0..=255, so 4.4..=1125 Hz",
            );
        }
        if let Some(rate) = &self.run.rate_hz
            && !(rate.get_ref().is_finite() && *rate.get_ref() > 0.0)
        {
            return bad(
                rate.span(),
                "run.rate_hz",
                "Hz: it must be a positive number",
            );
        }
        if let Some(d) = &self.run.declination_deg
            && !(d.get_ref().is_finite() && d.get_ref().abs() <= 180.0)
        {
            return bad(d.span(), "run.declination_deg", "is not within ±180°");
        }
        Ok(())
    }
}

/// `table.key` of the value at byte `offset` (`None` if the offset is not in a value), for
/// the errors that only quote the value.
fn value_key(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset)?;
    let line = &before[before.rfind('\n').map_or(0, |i| i + 1)..];
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_matches('"');
    let table = before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(['[', ']']).trim());
    Some(table.map_or_else(|| key.to_owned(), |t| format!("{t}.{key}")))
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_example() {
        let text = "[device]\ni2c = \"/dev/i2c-1\"\naddress = 0x68\npreset = \"lab\"\n\
                    [run]\nout = \"/dev/serial0\"\nbaud = 115200\nformat = \"binary\"\nrate_hz = 100.0\n\
                    mag_cal = \"/etc/reckon/magcal.json\"\ndeclination_deg = -3.5\n\
                    noise = \"allan.json\"\naccel_cal = \"six.accelcal.json\"\n";
        let c = Config::parse(text, Path::new("r.toml")).unwrap();
        assert_eq!(c.device.address, Some(0x68));
        assert_eq!(c.device.preset, Some(Preset::Lab));
        assert_eq!(c.run.format, Some(Format::Binary));
        assert_eq!(c.run.baud, Some(115_200));
        assert_eq!(
            c.run.mag_cal.as_deref(),
            Some(Path::new("/etc/reckon/magcal.json"))
        );
        assert_eq!(c.run.declination_deg, Some(-3.5));
        assert_eq!(c.run.noise.as_deref(), Some(Path::new("allan.json")));
        assert_eq!(
            c.run.accel_cal.as_deref(),
            Some(Path::new("six.accelcal.json"))
        );
        assert_eq!(
            Config::parse("", Path::new("e.toml")).unwrap(),
            Config {
                file: Some("e.toml".into()),
                ..Config::default()
            }
        );
    }

    #[test]
    fn the_shipped_example_parses() {
        let text = include_str!("../systemd/reckon.toml");
        let c = Config::parse(text, Path::new("reckon.toml")).unwrap();
        assert_eq!(c.device.i2c.as_deref(), Some(Path::new("/dev/i2c-1")));
        assert_eq!(c.run.out.as_deref(), Some("/dev/serial0"));
        assert_eq!(c.run.format, Some(Format::Binary));
        // The unit starts `run` with this file.
        let unit = include_str!("../systemd/reckon.service");
        assert!(
            unit.contains("ExecStart=/usr/local/bin/reckon --config /etc/reckon/reckon.toml run")
        );
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = Config::parse(
            "[run]\nbaud = 9600\nfromat = \"csv\"\n",
            Path::new("r.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("r.toml:3:1: unknown field `fromat`"), "{e}");
        let e = Config::parse("[run]\nformat = \"xml\"\n", Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("r.toml:2:10: run.format: unknown variant"),
            "{e}"
        );
    }

    #[test]
    fn a_value_of_the_wrong_type_names_its_key() {
        let e = Config::parse(
            "# settings\n[device]\naddress = 0x68\n\n[run]\nbaud = \"fast\"\n",
            Path::new("ty.toml"),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "ty.toml:6:8: run.baud: invalid type: string \"fast\", expected u32"
        );
        let e = Config::parse("[device]\naddress = true\n", Path::new("ty.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("ty.toml:2:11: device.address: invalid type"),
            "{e}"
        );
    }

    #[test]
    fn relative_paths_are_from_the_config_file_s_folder() {
        let text = "[device]\ni2c = \"/dev/i2c-1\"\n[run]\nmag_cal = \"../cal/m.json\"\n\
                    accel_cal = \"a.json\"\nnoise = \"/abs/n.json\"\nout = \"est.csv\"\n";
        let c = Config::parse(text, Path::new("/etc/reckon/r.toml")).unwrap();
        assert_eq!(c.device.i2c.as_deref(), Some(Path::new("/dev/i2c-1")));
        assert_eq!(
            c.run.mag_cal.as_deref(),
            Some(Path::new("/etc/reckon/../cal/m.json"))
        );
        assert_eq!(
            c.run.accel_cal.as_deref(),
            Some(Path::new("/etc/reckon/a.json"))
        );
        assert_eq!(c.run.noise.as_deref(), Some(Path::new("/abs/n.json")));
        assert_eq!(c.run.out.as_deref(), Some("/etc/reckon/est.csv"));
        let stdout = Config::parse("[run]\nout = \"-\"\n", Path::new("conf/r.toml")).unwrap();
        assert_eq!(stdout.run.out.as_deref(), Some("-"));
    }

    #[test]
    fn out_of_range_values_name_the_file_line_and_key() {
        let err = |text: &str| {
            Config::parse(text, Path::new("k.toml"))
                .unwrap_err()
                .to_string()
        };
        let e = err("[device]\nodr_hz = 0.0\n");
        assert!(
            e.starts_with("k.toml:2:10: device.odr_hz = 0.0 Hz is out of range")
                && e.contains("4.4..=1125 Hz")
                && !e.contains("--odr"),
            "{e}"
        );
        let e = err("[run]\nbaud = 9600\nrate_hz = nan\n");
        assert!(
            e.starts_with("k.toml:3:11: run.rate_hz = nan Hz: it must be a positive number"),
            "{e}"
        );
        let e = err("[run]\ndeclination_deg = 1e40\n");
        assert!(
            e.starts_with("k.toml:2:19: run.declination_deg = 1e40 is not within ±180°"),
            "{e}"
        );
        let e = err("[device]\naddress = 0x90\n");
        assert!(
            e.starts_with("k.toml:2:11: device.address = 0x90 is not a 7-bit"),
            "{e}"
        );
        // At the ends of the ranges: accepted.
        let ok = "[device]\nodr_hz = 1125\naddress = 0x69\n[run]\nrate_hz = 0.5\n\
                  declination_deg = -180.0\n";
        assert!(Config::parse(ok, Path::new("k.toml")).is_ok());
    }
}
