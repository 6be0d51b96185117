//! The sensor error model: what separates what an ICM-20948 + AK09916 reports from the truth.
//!
//! All parameters are in SI units per body axis. The defaults ([`SensorErrors::datasheet`])
//! come from the ICM-20948 datasheet (DS-000189 rev 1.3, as restated in the project's
//! `icm20948-facts.md`); where the datasheet gives a "±typical" spread, the simulator draws a
//! per-part value from a normal distribution with **σ = the datasheet figure / 3** (so the
//! datasheet's range covers 99.7 % of simulated parts). Figures the datasheet does not give
//! are marked *assumed* and are typical of consumer MEMS parts; replace them with a measured
//! `reckon allan --json` result ([`SensorErrors::with_allan_json`]).
//!
//! | term | gyro | accel | source |
//! |---|---|---|---|
//! | white noise density `N` | 0.015 °/s/√Hz | 230 µg/√Hz | datasheet |
//! | bias instability `B` | 10 °/h | 40 µg | assumed (same as `fusion_core::noise::ImuNoise::DATASHEET`) |
//! | random walk `K` | 3e-5 rad/s²/√Hz | 1e-4 m/s³/√Hz | assumed (same) |
//! | turn-on bias σ | 5/3 °/s | 25/3 mg | datasheet ±5 °/s, ±25 mg |
//! | scale-factor error σ | 1.5/3 % | 0.5/3 % | datasheet |
//! | cross-axis σ | 2/3 % | 2/3 % | datasheet |
//! | bias temperature coefficient σ | 0.05/3 °/s/°C | 0.80/3 mg/°C | datasheet |
//!
//! Magnetometer (AK09916): noise 0.5 µT RMS per axis (*assumed*), hard iron σ 15 µT per
//! axis and soft iron σ 3 % per matrix entry (*assumed*, a board with a Pi underneath);
//! quantization 0.15 µT/LSB (datasheet). Earth's field: [`EarthField::default`].
//!
//! Die temperature: [`TemperatureProfile::default`] (warming from 25 °C by 2 °C with a
//! 300 s time constant, *assumed*), sensor noise 0.01 °C RMS (*assumed*). Bias follows
//! `b(T) = b₀ + c·(T − 25 °C)`.
//!
//! Clock: the sample clock runs `1 + e` times the nominal rate, `e` drawn uniformly in
//! ±3 % (the datasheet allows ±9 % for the PLL without correction; "a few percent" is what
//! Sense HATs show); TIMEBASE_CORRECTION_PLL reports `round(e / 0.079 %)`.

use std::f64::consts::PI;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::trace::G_MPS2;

const DEG: f64 = PI / 180.0;

/// Error terms of one triad (gyro in rad/s units, accel in m/s² units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriadErrors {
    /// White noise density `N`, unit/√Hz (rad/s/√Hz or m/s²/√Hz).
    pub noise_density: [f64; 3],
    /// Bias instability `B` (flicker; the Allan floor is 0.664·B), unit.
    pub bias_instability: [f64; 3],
    /// Random walk `K` of the bias, unit/√s (rad/s²/√Hz or m/s³/√Hz).
    pub random_walk: [f64; 3],
    /// Turn-on bias, 1σ per axis, unit.
    pub turn_on_bias_sigma: f64,
    /// Scale-factor error, 1σ, fraction.
    pub scale_factor_sigma: f64,
    /// Cross-axis sensitivity, 1σ per off-diagonal entry, fraction.
    pub cross_axis_sigma: f64,
    /// Bias temperature coefficient, 1σ per axis, unit/°C.
    pub temp_coeff_sigma: f64,
}

impl TriadErrors {
    /// No error at all.
    pub const IDEAL: Self = Self {
        noise_density: [0.0; 3],
        bias_instability: [0.0; 3],
        random_walk: [0.0; 3],
        turn_on_bias_sigma: 0.0,
        scale_factor_sigma: 0.0,
        cross_axis_sigma: 0.0,
        temp_coeff_sigma: 0.0,
    };

    /// ICM-20948 gyroscope (see the module table).
    pub const GYRO_DATASHEET: Self = Self {
        noise_density: [0.015 * DEG; 3],
        bias_instability: [10.0 * DEG / 3600.0; 3],
        random_walk: [3.0e-5; 3],
        turn_on_bias_sigma: 5.0 / 3.0 * DEG,
        scale_factor_sigma: 0.015 / 3.0,
        cross_axis_sigma: 0.02 / 3.0,
        temp_coeff_sigma: 0.05 / 3.0 * DEG,
    };

    /// ICM-20948 accelerometer (see the module table).
    pub const ACCEL_DATASHEET: Self = Self {
        noise_density: [230e-6 * G_MPS2; 3],
        bias_instability: [40e-6 * G_MPS2; 3],
        random_walk: [1.0e-4; 3],
        turn_on_bias_sigma: 25e-3 / 3.0 * G_MPS2,
        scale_factor_sigma: 0.005 / 3.0,
        cross_axis_sigma: 0.02 / 3.0,
        temp_coeff_sigma: 0.80e-3 / 3.0 * G_MPS2,
    };

    /// Only the stochastic part (noise, flicker, random walk); no per-part errors.
    #[must_use]
    pub fn noise_only(self) -> Self {
        Self {
            turn_on_bias_sigma: 0.0,
            scale_factor_sigma: 0.0,
            cross_axis_sigma: 0.0,
            temp_coeff_sigma: 0.0,
            ..self
        }
    }
}

/// Magnetometer errors, µT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagErrors {
    /// White noise, µT RMS per axis per measurement.
    pub noise_ut: f64,
    /// Hard iron (constant offset, body frame), 1σ per axis, µT.
    pub hard_iron_sigma_ut: f64,
    /// Soft iron (`I + E`, E symmetric), 1σ per entry of E, fraction.
    pub soft_iron_sigma: f64,
}

impl MagErrors {
    /// No error.
    pub const IDEAL: Self = Self {
        noise_ut: 0.0,
        hard_iron_sigma_ut: 0.0,
        soft_iron_sigma: 0.0,
    };
    /// Defaults (see the module docs).
    pub const DEFAULT: Self = Self {
        noise_ut: 0.5,
        hard_iron_sigma_ut: 15.0,
        soft_iron_sigma: 0.03,
    };
}

/// Earth's magnetic field where the board is, µT, ENU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthField {
    /// Field vector, µT, ENU (x east, y north, z up).
    pub enu_ut: [f64; 3],
}

impl EarthField {
    /// The default field's total intensity, µT.
    pub const DEFAULT_TOTAL_UT: f64 = 48.0;
    /// The default field's inclination, degrees below horizontal.
    pub const DEFAULT_INCLINATION_DEG: f64 = 61.0;
    /// The default field's declination, degrees east of true north. The simulated board's
    /// truth is against true north, so a heading from its magnetometer is this much off
    /// unless the filter is told: pass it as `fusion_core::ahrs::AhrsSettings::declination_deg`
    /// (which defaults to 0), or read it from any field with
    /// [`declination_deg`](Self::declination_deg).
    pub const DEFAULT_DECLINATION_DEG: f64 = 13.0;

    /// The declination, degrees east of true north (the angle of the horizontal field from
    /// ENU north, towards east).
    #[must_use]
    pub fn declination_deg(&self) -> f64 {
        self.enu_ut[0].atan2(self.enu_ut[1]).to_degrees()
    }

    /// A field from total intensity (µT), inclination (deg, positive down) and declination
    /// (deg, positive east of true north).
    #[must_use]
    pub fn from_angles(total_ut: f64, inclination_deg: f64, declination_deg: f64) -> Self {
        let h = total_ut * (inclination_deg * DEG).cos();
        let z = -total_ut * (inclination_deg * DEG).sin();
        let (sd, cd) = (declination_deg * DEG).sin_cos();
        Self {
            enu_ut: [h * sd, h * cd, z],
        }
    }
}

impl Default for EarthField {
    /// About the field at Stanford, CA (where the lab's course runs): 48 µT total,
    /// inclination 61° down, declination 13° east (rounded from a world magnetic model; the
    /// `DEFAULT_*` constants). The declination is not 0: see
    /// [`DEFAULT_DECLINATION_DEG`](Self::DEFAULT_DECLINATION_DEG).
    fn default() -> Self {
        Self::from_angles(
            Self::DEFAULT_TOTAL_UT,
            Self::DEFAULT_INCLINATION_DEG,
            Self::DEFAULT_DECLINATION_DEG,
        )
    }
}

/// The die temperature over a run, °C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TemperatureProfile {
    /// Constant.
    Constant {
        /// °C.
        c: f64,
    },
    /// `start + rise·(1 − e^(−t/τ))`: a board warming up after power-on.
    WarmUp {
        /// °C at t = 0.
        start_c: f64,
        /// Total rise, °C.
        rise_c: f64,
        /// Time constant, s.
        tau_s: f64,
    },
}

impl Default for TemperatureProfile {
    /// Warming from 25 °C by 2 °C with τ = 300 s.
    fn default() -> Self {
        Self::WarmUp {
            start_c: 25.0,
            rise_c: 2.0,
            tau_s: 300.0,
        }
    }
}

impl TemperatureProfile {
    /// Temperature at `t_s`, °C.
    #[must_use]
    pub fn at(&self, t_s: f64) -> f64 {
        match *self {
            Self::Constant { c } => c,
            Self::WarmUp {
                start_c,
                rise_c,
                tau_s,
            } => start_c + rise_c * (1.0 - (-t_s / tau_s.max(1e-9)).exp()),
        }
    }
}

/// The sample clock's rate error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockError {
    /// Drawn per part, uniformly in ±`max` (fraction).
    Drawn {
        /// Largest error, fraction.
        max: f64,
    },
    /// Exactly this (fraction; +0.01 = 1 % fast).
    Fixed(f64),
}

/// Everything the simulated sensor gets wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorErrors {
    /// Profile name for the sidecar: `ideal`, `datasheet`, or the Allan file.
    pub name: String,
    /// Gyroscope, rad/s units.
    pub gyro: TriadErrors,
    /// Accelerometer, m/s² units.
    pub accel: TriadErrors,
    /// Magnetometer.
    pub mag: MagErrors,
    /// Earth's field.
    pub earth_field: EarthField,
    /// Die temperature over the run.
    pub temperature: TemperatureProfile,
    /// Temperature sensor noise, °C RMS.
    pub temp_noise_c: f64,
    /// Sample-clock rate error.
    pub clock: ClockError,
}

/// An Allan JSON noise value more than this many times the datasheet's is refused: a MEMS
/// part at rest is far inside it, and beyond it the file is of something else.
pub const MAX_NOISE_OVER_DATASHEET: f64 = 1000.0;

impl SensorErrors {
    /// The datasheet's sensor (module docs).
    #[must_use]
    pub fn datasheet() -> Self {
        Self {
            name: "datasheet".into(),
            gyro: TriadErrors::GYRO_DATASHEET,
            accel: TriadErrors::ACCEL_DATASHEET,
            mag: MagErrors::DEFAULT,
            earth_field: EarthField::default(),
            temperature: TemperatureProfile::default(),
            temp_noise_c: 0.01,
            clock: ClockError::Drawn { max: 0.03 },
        }
    }

    /// A perfect sensor: still quantized to 16-bit counts and filtered by the DLPF (that is
    /// the chip, not an error), but no noise, bias, scale or clock error; constant 25 °C.
    #[must_use]
    pub fn ideal() -> Self {
        Self {
            name: "ideal".into(),
            gyro: TriadErrors::IDEAL,
            accel: TriadErrors::IDEAL,
            mag: MagErrors::IDEAL,
            earth_field: EarthField::default(),
            temperature: TemperatureProfile::Constant { c: 25.0 },
            temp_noise_c: 0.0,
            clock: ClockError::Fixed(0.0),
        }
    }

    /// Datasheet errors with the stochastic terms (N, B, K per axis) of a
    /// `reckon allan --json` result (shared contract 3). A `null` random walk means none.
    ///
    /// Zero is allowed (an ideal axis); more than [`MAX_NOISE_OVER_DATASHEET`] times the
    /// datasheet's figure is not (the same bound `reckon` puts on a filter's noise file).
    ///
    /// # Errors
    /// The file cannot be read, is not JSON, lacks a gyro/accel axis or a number, or a value
    /// is negative or beyond that bound (naming the entry, `noise.gyro_x.white_noise`).
    pub fn with_allan_json(path: impl AsRef<Path>) -> Result<Self, NoiseFileError> {
        let path = path.as_ref();
        let err = |msg: String| NoiseFileError {
            path: path.to_path_buf(),
            msg,
        };
        let text = crate::trace::read_text(path).map_err(|e| err(e.to_string()))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| err(format!("line {}: {e}", e.line())))?;
        let mut s = Self::datasheet();
        s.name = path.display().to_string();
        for (triad, prefix) in [(&mut s.gyro, "gyro"), (&mut s.accel, "accel")] {
            let datasheet = *triad;
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let key = format!("{prefix}_{axis}");
                let entry = v
                    .get("noise")
                    .and_then(|n| n.get(&key))
                    .ok_or_else(|| err(format!("missing `noise.{key}`")))?;
                let field = |name: &str, nullable: bool, datasheet: f64| {
                    let v = match entry.get(name) {
                        Some(serde_json::Value::Null) | None if nullable => return Ok(0.0),
                        Some(x) => x
                            .as_f64()
                            .filter(|x| x.is_finite() && *x >= 0.0)
                            .ok_or_else(|| {
                                err(format!("`noise.{key}.{name}` is {x}, not a number >= 0"))
                            })?,
                        None => return Err(err(format!("missing `noise.{key}.{name}`"))),
                    };
                    let max = datasheet * MAX_NOISE_OVER_DATASHEET;
                    if v > max {
                        return Err(err(format!(
                            "`noise.{key}.{name}` is {v:e}, more than {MAX_NOISE_OVER_DATASHEET}× the datasheet's {datasheet:e} (not an IMU at rest, or not SI units)"
                        )));
                    }
                    Ok(v)
                };
                triad.noise_density[i] = field("white_noise", false, datasheet.noise_density[i])?;
                triad.bias_instability[i] =
                    field("bias_instability", true, datasheet.bias_instability[i])?;
                triad.random_walk[i] = field("random_walk", true, datasheet.random_walk[i])?;
            }
        }
        Ok(s)
    }

    /// `ideal`, `datasheet`, or a path to a `reckon allan --json` file.
    ///
    /// # Errors
    /// As [`SensorErrors::with_allan_json`].
    pub fn from_profile(profile: &str) -> Result<Self, NoiseFileError> {
        match profile {
            "ideal" => Ok(Self::ideal()),
            "datasheet" => Ok(Self::datasheet()),
            path => Self::with_allan_json(path),
        }
    }

    /// The same errors with a constant temperature (`c`, °C): no thermal drift.
    #[must_use]
    pub fn at_constant_temperature(mut self, c: f64) -> Self {
        self.temperature = TemperatureProfile::Constant { c };
        self
    }
}

impl Default for SensorErrors {
    fn default() -> Self {
        Self::datasheet()
    }
}

/// A noise-profile file that could not be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoiseFileError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub msg: String,
}

impl fmt::Display for NoiseFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.msg)
    }
}

impl std::error::Error for NoiseFileError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn earth_field_angles() {
        let f = EarthField::from_angles(50.0, 60.0, 0.0).enu_ut;
        assert!(f[0].abs() < 1e-12);
        assert!((f[1] - 25.0).abs() < 1e-9);
        assert!((f[2] + 43.30127).abs() < 1e-4);
    }

    #[test]
    fn the_default_field_says_its_declination() {
        let d = EarthField::default().declination_deg();
        assert!((d - 13.0).abs() < 1e-9, "{d}");
        assert!((EarthField::from_angles(50.0, 60.0, -3.5).declination_deg() + 3.5).abs() < 1e-9);
    }

    const WN: [f64; 6] = [1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4];

    #[test]
    fn allan_json_is_read_and_errors_name_the_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        let mut noise = serde_json::Map::new();
        for (i, k) in [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
        ]
        .iter()
        .enumerate()
        {
            noise.insert(
                (*k).into(),
                serde_json::json!({"white_noise": WN[i],
                    "bias_instability": 1e-5, "random_walk": if i == 0 { serde_json::Value::Null } else { 2e-6.into() },
                    "units": {}, "quality": "ok"}),
            );
        }
        std::fs::write(
            &p,
            serde_json::json!({"series": [], "noise": noise}).to_string(),
        )
        .unwrap();
        let s = SensorErrors::from_profile(p.to_str().unwrap()).unwrap();
        assert_eq!(s.gyro.noise_density, [1e-4, 2e-4, 3e-4]);
        assert_eq!(s.gyro.random_walk, [0.0, 2e-6, 2e-6]);
        assert_eq!(s.accel.noise_density[2], 6e-4);
        assert_eq!(
            s.gyro.turn_on_bias_sigma,
            TriadErrors::GYRO_DATASHEET.turn_on_bias_sigma
        );

        // A leading UTF-8 BOM (Windows editors write one) is skipped.
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, format!("\u{feff}{text}")).unwrap();
        assert_eq!(
            SensorErrors::from_profile(p.to_str().unwrap()).unwrap(),
            s,
            "with a BOM"
        );

        // Zero is an ideal axis; a thousand times the datasheet's is not an IMU at rest.
        let with_gyro_x = |white_noise: f64| {
            let mut n = noise.clone();
            n["gyro_x"]["white_noise"] = white_noise.into();
            std::fs::write(&p, serde_json::json!({ "noise": n }).to_string()).unwrap();
            SensorErrors::from_profile(p.to_str().unwrap())
        };
        assert_eq!(with_gyro_x(0.0).unwrap().gyro.noise_density[0], 0.0);
        let e = with_gyro_x(1.0).unwrap_err().to_string();
        assert!(
            e.contains("`noise.gyro_x.white_noise` is 1e0, more than 1000× the datasheet's"),
            "{e}"
        );

        std::fs::write(&p, r#"{"noise": {"gyro_x": {"white_noise": "big"}}}"#).unwrap();
        let e = SensorErrors::from_profile(p.to_str().unwrap()).unwrap_err();
        assert!(
            e.to_string()
                .contains("`noise.gyro_x.white_noise` is \"big\""),
            "{e}"
        );
        std::fs::write(&p, r#"{"noise": {}}"#).unwrap();
        let e = SensorErrors::from_profile(p.to_str().unwrap()).unwrap_err();
        assert!(
            e.to_string().ends_with("a.json: missing `noise.gyro_x`"),
            "{e}"
        );
    }
}
