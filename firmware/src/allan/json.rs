//! The Allan JSON (shared contract 3): what `reckon allan --json` prints and writes to
//! `allan.json`, what host-sim reads to reproduce a measured sensor, and what the filters'
//! [`ImuNoise`] is made from.
//!
//! ```json
//! {"series": [{"name": "gyro_x", "unit": "rad/s", "rate_hz": 100.0, "tau_s": [...],
//!              "adev": [...], "adev_lo": [...], "adev_hi": [...], "n_terms": [...], ...}, ...],
//!  "noise": {"gyro_x": {"white_noise": ..., "bias_instability": ..., "random_walk": ...,
//!                       "units": {...}, "quality": "ok", ...}, ...}}
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, bail};
use fusion_core::allan::NoiseFit;
use fusion_core::noise::{ImuNoise, SensorNoise};
use serde::{Deserialize, Serialize};

use super::input::Sensor;

/// The whole document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AllanJson {
    /// One curve per axis, in input order.
    pub series: Vec<SeriesJson>,
    /// The noise parameters per axis, by series name.
    pub noise: BTreeMap<String, NoiseJson>,
}

/// One axis's curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeriesJson {
    /// `gyro_x` … `accel_z`, `mag_x` … `mag_z`, or `value`.
    pub name: String,
    /// Unit of the samples and of the deviations.
    pub unit: String,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// The statistic (`"oadev"`).
    #[serde(default = "default_statistic")]
    pub statistic: String,
    /// Averaging times, s.
    pub tau_s: Vec<f64>,
    /// The deviation at each τ, in `unit`.
    pub adev: Vec<f64>,
    /// Lower confidence bound (`null` where no EDF is defined).
    pub adev_lo: Vec<Option<f64>>,
    /// Upper confidence bound.
    pub adev_hi: Vec<Option<f64>>,
    /// Number of terms at each τ.
    pub n_terms: Vec<usize>,
    /// Confidence level of the bounds (0.6827 = 1 σ).
    #[serde(default)]
    pub confidence: f64,
    /// Equivalent degrees of freedom at each τ.
    #[serde(default)]
    pub edf: Vec<Option<f64>>,
    /// Noise type (power-law exponent α: 0 white, −1 flicker, −2 random-walk frequency
    /// noise, +1/+2 phase noise) assumed for each bound.
    #[serde(default)]
    pub noise_alpha: Vec<i32>,
}

fn default_statistic() -> String {
    "oadev".to_owned()
}

/// Units of the three parameters.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NoiseUnits {
    /// Unit of `white_noise`.
    pub white_noise: String,
    /// Unit of `bias_instability`.
    pub bias_instability: String,
    /// Unit of `random_walk`.
    pub random_walk: String,
}

/// Where two fitted lines cross.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Breakpoints {
    /// τ (s) where the −1/2 line meets the floor.
    pub white_to_flat: f64,
    /// τ (s) where the floor meets the +1/2 line.
    pub flat_to_random_walk: Option<f64>,
}

/// One axis's noise parameters (SI units for gyro and accelerometer, µT for the
/// magnetometer), with where they were read and in the units people quote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseJson {
    /// White noise density `N`: σ of the −1/2 line at τ = 1 s.
    pub white_noise: f64,
    /// Bias instability `B`: the Allan floor divided by 0.664.
    pub bias_instability: f64,
    /// Random walk `K`: σ of the +1/2 line at τ = 3 s; `null` without a +1/2 region.
    pub random_walk: Option<f64>,
    /// Units of the three.
    pub units: NoiseUnits,
    /// `"ok"`, or the reasons a region is missing, comma-separated
    /// (`"no_random_walk_region"`, `"no_white_noise_region"`, `"no_minimum"`,
    /// `"too_few_points"`).
    pub quality: String,
    /// τ range (s) of the −1/2 fit.
    #[serde(default)]
    pub white_noise_fit_tau_s: Option<[f64; 2]>,
    /// The Allan floor (minimum) itself, = 0.664·B.
    #[serde(default)]
    pub floor: f64,
    /// τ (s) of the floor.
    #[serde(default)]
    pub floor_tau_s: f64,
    /// τ range (s) of the flat region.
    #[serde(default)]
    pub flat_tau_s: Option<[f64; 2]>,
    /// τ range (s) of the +1/2 fit.
    #[serde(default)]
    pub random_walk_fit_tau_s: Option<[f64; 2]>,
    /// The strongest random walk the curve allows (min σ·√(3/τ) over the points with
    /// EDF ≥ 10): an upper bound on `K` for filters that need a number when `random_walk` is
    /// `null`.
    #[serde(default)]
    pub random_walk_bound: f64,
    /// Where the fitted lines cross.
    #[serde(default)]
    pub breakpoints_tau_s: Option<Breakpoints>,
    /// The parameters in the units people quote, names carrying the unit
    /// (`white_noise_deg_sqrt_h`, `bias_instability_deg_h`, `random_walk_deg_h_sqrt_h`;
    /// `white_noise_m_s_sqrt_h`, `white_noise_ug_sqrt_hz`, `bias_instability_ug`,
    /// `bias_instability_mg`, `random_walk_m_s_h_sqrt_h`).
    #[serde(flatten)]
    pub human: BTreeMap<String, f64>,
}

/// How far (as a factor either way) an Allan JSON's noise may be from the datasheet's before
/// [`AllanJson::imu_noise`] refuses it (see there).
pub const NOISE_RANGE: f64 = 1000.0;

const DEG: f64 = 180.0 / std::f64::consts::PI;
const G: f64 = host_sim::trace::G_MPS2;

impl NoiseJson {
    /// The entry for a fit of `sensor` data.
    #[must_use]
    pub fn new(sensor: Sensor, fit: &NoiseFit, phase_input: bool) -> Self {
        let u = match sensor {
            Sensor::Value if phase_input => "value/s",
            s => s.unit(),
        };
        let units = match sensor {
            Sensor::Gyro => NoiseUnits {
                white_noise: "rad/s/sqrt(Hz)".into(),
                bias_instability: "rad/s".into(),
                random_walk: "rad/s^2/sqrt(Hz)".into(),
            },
            Sensor::Accel => NoiseUnits {
                white_noise: "m/s^2/sqrt(Hz)".into(),
                bias_instability: "m/s^2".into(),
                random_walk: "m/s^3/sqrt(Hz)".into(),
            },
            _ => NoiseUnits {
                white_noise: format!("{u}/sqrt(Hz)"),
                bias_instability: u.to_owned(),
                random_walk: format!("{u}/s/sqrt(Hz)"),
            },
        };
        let (n, b, k) = (fit.white_noise, fit.bias_instability, fit.random_walk);
        let mut human = BTreeMap::new();
        match sensor {
            Sensor::Gyro => {
                human.insert("white_noise_deg_sqrt_h".into(), n * DEG * 60.0);
                human.insert("white_noise_deg_s_sqrt_hz".into(), n * DEG);
                human.insert("bias_instability_deg_h".into(), b * DEG * 3600.0);
                if let Some(k) = k {
                    human.insert("random_walk_deg_h_sqrt_h".into(), k * DEG * 3600.0 * 60.0);
                }
            }
            Sensor::Accel => {
                human.insert("white_noise_m_s_sqrt_h".into(), n * 60.0);
                human.insert("white_noise_ug_sqrt_hz".into(), n / G * 1e6);
                human.insert("bias_instability_ug".into(), b / G * 1e6);
                human.insert("bias_instability_mg".into(), b / G * 1e3);
                if let Some(k) = k {
                    human.insert("random_walk_m_s_h_sqrt_h".into(), k * 3600.0 * 60.0);
                }
            }
            Sensor::Mag => {
                human.insert("white_noise_nt_sqrt_hz".into(), n * 1e3);
                human.insert("bias_instability_nt".into(), b * 1e3);
            }
            Sensor::Value => {}
        }
        let reasons: Vec<&str> = fit.quality.reasons().collect();
        Self {
            white_noise: n,
            bias_instability: b,
            random_walk: k,
            units,
            quality: if reasons.is_empty() {
                "ok".to_owned()
            } else {
                reasons.join(",")
            },
            white_noise_fit_tau_s: fit.white_noise_tau_s.map(|(a, b)| [a, b]),
            floor: fit.floor,
            floor_tau_s: fit.floor_tau_s,
            flat_tau_s: Some([fit.flat_tau_s.0, fit.flat_tau_s.1]),
            random_walk_fit_tau_s: fit.random_walk_tau_s.map(|(a, b)| [a, b]),
            random_walk_bound: fit.random_walk_bound,
            breakpoints_tau_s: Some(Breakpoints {
                white_to_flat: fit.white_to_flat_tau_s(),
                flat_to_random_walk: fit.flat_to_random_walk_tau_s(),
            }),
            human,
        }
    }

    /// `K`, or the bound when the capture has no random-walk region.
    #[must_use]
    pub fn random_walk_or_bound(&self) -> f64 {
        self.random_walk.unwrap_or(self.random_walk_bound)
    }
}

impl AllanJson {
    /// Reads an `allan.json`.
    ///
    /// # Errors
    /// The file cannot be read or is not an Allan JSON (the error names the line).
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = host_sim::trace::read_text(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}:{}: not an Allan JSON: {e}", path.display(), e.line()))
    }

    /// The noise parameters of the Allan JSON at `path` ([`Self::read`], then
    /// [`Self::imu_noise`]): what `--noise FILE` tunes the filters with.
    ///
    /// # Errors
    /// The file cannot be read, is not an Allan JSON, lacks an IMU axis or has a value out of
    /// range (naming the file and the entry).
    pub fn read_imu_noise(path: &Path) -> anyhow::Result<ImuNoise> {
        Self::read(path)?
            .imu_noise()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// The noise parameters the filters and the simulator take, from the six IMU axes.
    /// Where an axis has no random-walk region, its bound (`random_walk_bound`, the
    /// strongest random walk the curve allows) is used, so the filter never assumes a
    /// perfectly stable bias.
    ///
    /// Every value must be finite and at most [`NOISE_RANGE`] times the datasheet's
    /// ([`ImuNoise::DATASHEET`]); the white noise, which sets `R`, must also be at least the
    /// datasheet's divided by it. A still capture of a MEMS part is far inside that; outside
    /// it the file is not of an IMU at rest (or not in SI units), and a filter tuned from it
    /// either trusts the sensor completely (zero noise) or overflows `f32` (`R` is the
    /// density squared), failing later as if the trace were bad.
    ///
    /// # Errors
    /// An IMU axis is missing (e.g. the JSON of a one-column file), or a value is out of that
    /// range (naming the entry, `noise.gyro_x.white_noise`).
    pub fn imu_noise(&self) -> anyhow::Result<ImuNoise> {
        let triad = |sensor: &str, datasheet: &SensorNoise| -> anyhow::Result<SensorNoise> {
            let mut out = SensorNoise::ZERO;
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let name = format!("{sensor}_{axis}");
                let Some(e) = self.noise.get(&name) else {
                    bail!("the Allan JSON has no `{name}` noise entry");
                };
                let check =
                    |field: &str, v: f64, datasheet: f32, min: f64| -> anyhow::Result<f32> {
                        let max = f64::from(datasheet) * NOISE_RANGE;
                        if v.is_finite() && v >= min && v <= max {
                            Ok(v as f32)
                        } else {
                            bail!(
                                "`noise.{name}.{field}` is {v:e}, expected {min:.3e} to {max:.3e} \
                             (within a factor {NOISE_RANGE} of the datasheet's)"
                            )
                        }
                    };
                let min_white = f64::from(datasheet.noise_density[i]) / NOISE_RANGE;
                out.noise_density[i] = check(
                    "white_noise",
                    e.white_noise,
                    datasheet.noise_density[i],
                    min_white,
                )?;
                out.bias_instability[i] = check(
                    "bias_instability",
                    e.bias_instability,
                    datasheet.bias_instability[i],
                    0.0,
                )?;
                let rw_field = if e.random_walk.is_some() {
                    "random_walk"
                } else {
                    "random_walk_bound"
                };
                out.random_walk[i] = check(
                    rw_field,
                    e.random_walk_or_bound(),
                    datasheet.random_walk[i],
                    0.0,
                )?;
            }
            Ok(out)
        };
        Ok(ImuNoise {
            gyro: triad("gyro", &ImuNoise::DATASHEET.gyro)?,
            accel: triad("accel", &ImuNoise::DATASHEET.accel)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An Allan JSON whose six IMU axes have the datasheet's noise.
    fn datasheet_json() -> AllanJson {
        let n = ImuNoise::DATASHEET;
        let mut noise = BTreeMap::new();
        for (sensor, s) in [("gyro", n.gyro), ("accel", n.accel)] {
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let entry = serde_json::json!({
                    "white_noise": s.noise_density[i],
                    "bias_instability": s.bias_instability[i],
                    "random_walk": null,
                    "random_walk_bound": s.random_walk[i],
                    "units": {"white_noise": "", "bias_instability": "", "random_walk": ""},
                    "quality": "no_random_walk_region",
                });
                noise.insert(
                    format!("{sensor}_{axis}"),
                    serde_json::from_value(entry).unwrap(),
                );
            }
        }
        AllanJson {
            series: Vec::new(),
            noise,
        }
    }

    /// Zero, negative, absurd or non-finite noise is refused, naming the entry.
    #[test]
    fn noise_out_of_range_is_refused() {
        assert!(datasheet_json().imu_noise().is_ok());
        for (field, v) in [
            ("white_noise", 0.0),
            ("white_noise", -1.0),
            ("white_noise", 1e300),
            ("white_noise", f64::NAN),
            ("bias_instability", -1e-3),
            ("random_walk_bound", f64::INFINITY),
        ] {
            let mut j = datasheet_json();
            let e = j.noise.get_mut("accel_y").unwrap();
            match field {
                "white_noise" => e.white_noise = v,
                "bias_instability" => e.bias_instability = v,
                _ => e.random_walk_bound = v,
            }
            let msg = j.imu_noise().unwrap_err().to_string();
            assert!(
                msg.starts_with(&format!("`noise.accel_y.{field}` is {v:e}, expected ")),
                "{msg}"
            );
        }
    }
}
