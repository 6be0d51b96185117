//! One analysis: every axis's curve and noise fit, and what is made of them (the JSON, the
//! table, Kalibr's `imu.yaml`, the filters' [`ImuNoise`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use fusion_core::allan::{NoiseFit, Statistic, ci, identify, phase::freq_to_phase_in_place};
use fusion_core::noise::ImuNoise;

use super::compute::{Curve, Taus, curve};
use super::input::{Input, Sensor, row_location};
use super::json::{AllanJson, NoiseJson, SeriesJson};
use super::table::sig3;

/// How to analyse.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The taus.
    pub taus: Taus,
    /// Confidence level of the intervals (default 1 σ, 0.6827).
    pub confidence: f64,
    /// The deviation computed (default the overlapping Allan deviation). The noise
    /// parameters are fitted only on an Allan deviation (`Oadev`, `Adev`): their slopes and
    /// constants are the Allan variance's.
    pub statistic: Statistic,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            taus: Taus::default(),
            confidence: ci::ONE_SIGMA,
            statistic: Statistic::Oadev,
        }
    }
}

/// What a statistic is called in titles and tables.
#[must_use]
pub fn long_name(statistic: Statistic) -> &'static str {
    match statistic {
        Statistic::Adev => "Allan deviation",
        Statistic::Oadev => "overlapping Allan deviation",
        Statistic::Mdev => "modified Allan deviation",
        Statistic::Tdev => "time deviation",
    }
}

/// Whether the noise parameters are fitted on `statistic`.
#[must_use]
pub fn fits_noise(statistic: Statistic) -> bool {
    matches!(statistic, Statistic::Adev | Statistic::Oadev)
}

/// One axis's result.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Series name (`gyro_x`, ...).
    pub name: String,
    /// The sensor.
    pub sensor: Sensor,
    /// The deviation curve ([`Options::statistic`]).
    pub curve: Curve,
    /// The noise parameters, `None` if the curve is empty (a constant series) or not an
    /// Allan deviation.
    pub fit: Option<NoiseFit>,
    /// When the curve has a non-finite point (the sums overflowed): the 0-based sample
    /// most likely to blame, the one farthest from the mean (for phase input, the largest).
    pub overflow_row: Option<usize>,
}

/// The analysis of one input.
#[derive(Debug, Clone)]
pub struct Report {
    /// The input file.
    pub path: PathBuf,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Whether the rate was given (else from the timestamps).
    pub rate_given: bool,
    /// Samples per axis.
    pub samples: usize,
    /// The input held phase.
    pub is_phase: bool,
    /// The taus asked for.
    pub taus: Taus,
    /// The deviation computed.
    pub statistic: Statistic,
    /// Every axis, in input order.
    pub axes: Vec<Axis>,
    /// Warnings about the input (`reckon allan` prints them on stderr, not in the table).
    pub warnings: Vec<String>,
}

/// Analyses every series of `input` (consuming it: each series is integrated to phase in
/// place and freed once its curve is computed, so memory stays at the data's size).
#[must_use]
pub fn analyze(input: Input, options: &Options) -> Report {
    let mut axes = Vec::with_capacity(input.series.len());
    let mut warnings = input.warnings;
    let n_phase = input.samples + usize::from(!input.is_phase);
    let max_factor = options.statistic.max_factor(n_phase);
    let unusable = options.taus.unusable(input.rate_hz, max_factor);
    let listed = match &options.taus {
        Taus::List(l) => l.len(),
        Taus::Set(_) => 0,
    };
    if !unusable.is_empty() && unusable.len() < listed {
        let texts: Vec<String> = unusable.iter().map(|t| format!("{t} s")).collect();
        warnings.push(format!(
            "--taus: {} dropped: these data allow τ from {} s (one sample) to {} s",
            texts.join(", "),
            sig3(1.0 / input.rate_hz),
            sig3(max_factor as f64 / input.rate_hz)
        ));
    }
    for series in input.series {
        let mut phase = series.values;
        if !input.is_phase {
            phase.push(0.0);
            freq_to_phase_in_place(&mut phase, input.rate_hz);
        }
        let c = curve(
            &phase,
            input.rate_hz,
            options.statistic,
            &options.taus,
            options.confidence,
        );
        let overflow_row = c
            .points
            .iter()
            .any(|p| !p.point.dev.is_finite())
            .then(|| largest_step(&phase, input.is_phase));
        drop(phase);
        let fit = if fits_noise(options.statistic) {
            identify::fit(&c.fit_points())
        } else {
            None
        };
        axes.push(Axis {
            name: series.name,
            sensor: series.sensor,
            curve: c,
            fit,
            overflow_row,
        });
    }
    Report {
        path: input.path,
        rate_hz: input.rate_hz,
        rate_given: input.rate_given,
        samples: input.samples,
        is_phase: input.is_phase,
        taus: options.taus.clone(),
        statistic: options.statistic,
        axes,
        warnings,
    }
}

/// The sample farthest from the mean: the largest phase step, or for phase input the
/// largest phase value (the first, if several are not finite).
fn largest_step(phase: &[f64], is_phase: bool) -> usize {
    let size = |v: f64| {
        if v.is_finite() {
            v.abs()
        } else {
            f64::INFINITY
        }
    };
    let sizes: Vec<f64> = if is_phase {
        phase.iter().map(|&x| size(x)).collect()
    } else {
        phase.windows(2).map(|w| size(w[1] - w[0])).collect()
    };
    let mut best = 0;
    for (i, &s) in sizes.iter().enumerate() {
        if s > sizes[best] {
            best = i;
        }
    }
    best
}

/// Every file [`Report::write_outputs`] may write. Those a run does not write are removed
/// from its folder, so the folder holds this run's results only.
pub const OUTPUT_NAMES: [&str; 10] = [
    "allan.json",
    "imu.yaml",
    "gyro.png",
    "gyro.svg",
    "accel.png",
    "accel.svg",
    "mag.png",
    "mag.svg",
    "value.png",
    "value.svg",
];

impl Report {
    /// Duration covered, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.samples as f64 / self.rate_hz
    }

    /// The file name, for titles.
    #[must_use]
    pub fn file_name(&self) -> String {
        self.path.file_name().map_or_else(
            || self.path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    /// The Allan JSON.
    #[must_use]
    pub fn to_json(&self) -> AllanJson {
        let series = self
            .axes
            .iter()
            .map(|a| {
                let pts = &a.curve.points;
                SeriesJson {
                    name: a.name.clone(),
                    unit: if a.sensor == Sensor::Value && self.is_phase {
                        "value/s".to_owned()
                    } else {
                        a.sensor.unit().to_owned()
                    },
                    rate_hz: self.rate_hz,
                    statistic: a.curve.statistic.name().to_owned(),
                    tau_s: pts.iter().map(|p| p.point.tau_s).collect(),
                    adev: pts.iter().map(|p| p.point.dev).collect(),
                    adev_lo: pts.iter().map(|p| p.interval.map(|i| i.0)).collect(),
                    adev_hi: pts.iter().map(|p| p.interval.map(|i| i.1)).collect(),
                    n_terms: pts.iter().map(|p| p.point.n_terms).collect(),
                    confidence: a.curve.confidence,
                    edf: pts.iter().map(|p| p.edf).collect(),
                    noise_alpha: pts.iter().map(|p| p.noise.alpha()).collect(),
                }
            })
            .collect();
        let noise: BTreeMap<String, NoiseJson> = self
            .axes
            .iter()
            .filter_map(|a| {
                let fit = a.fit.as_ref()?;
                Some((a.name.clone(), NoiseJson::new(a.sensor, fit, self.is_phase)))
            })
            .collect();
        AllanJson { series, noise }
    }

    /// The filters' noise parameters (see [`AllanJson::imu_noise`]), `None` for an input
    /// that is not an IMU trace.
    #[must_use]
    pub fn imu_noise(&self) -> Option<ImuNoise> {
        self.to_json().imu_noise().ok()
    }

    /// Kalibr's `imu.yaml`, `None` for an input that is not an IMU trace.
    ///
    /// Kalibr takes one value per sensor: the largest of the three axes (the conservative
    /// choice), and each line's comment names that axis. Where that axis has no random-walk
    /// region its bound is written, and the comment says so.
    #[must_use]
    pub fn kalibr_yaml(&self) -> Option<String> {
        let json = self.to_json();
        // The largest of `sensor`'s axes by `f`: the value, the axis and its entry.
        let worst = |sensor: &str, f: &dyn Fn(&NoiseJson) -> f64| {
            let mut best: Option<(f64, String, &NoiseJson)> = None;
            for a in ["x", "y", "z"] {
                let name = format!("{sensor}_{a}");
                let e = json.noise.get(&name)?;
                if best.as_ref().is_none_or(|b| f(e) > b.0) {
                    best = Some((f(e), name, e));
                }
            }
            best
        };
        let white = |sensor: &str| {
            let (v, axis, _) = worst(sensor, &|e| e.white_noise)?;
            Some((v, format!(", {axis}'s (the largest of x, y, z)")))
        };
        let walk = |sensor: &str| {
            let (v, axis, e) = worst(sensor, &NoiseJson::random_walk_or_bound)?;
            let what = if e.random_walk.is_none() {
                format!(
                    ", {axis}'s upper bound (the largest of x, y, z): no +1/2 region in this \
                     capture"
                )
            } else {
                format!(", {axis}'s (the largest of x, y, z)")
            };
            Some((v, what))
        };
        let (an, an_axis) = white("accel")?;
        let (ak, ak_axis) = walk("accel")?;
        let (gn, gn_axis) = white("gyro")?;
        let (gk, gk_axis) = walk("gyro")?;
        let mut y = String::new();
        let _ = writeln!(
            y,
            "# IMU noise for Kalibr, from `reckon allan {}` ({} samples at {:.3} Hz, {:.1} min).",
            self.file_name(),
            self.samples,
            self.rate_hz,
            self.duration_s() / 60.0
        );
        let _ = writeln!(
            y,
            "# The largest of the three axes; per-axis values and fitted ranges are in allan.json."
        );
        let _ = writeln!(y, "#Accelerometers");
        let _ = writeln!(
            y,
            "accelerometer_noise_density: {an:.6e}  # [m/s^2/sqrt(Hz)] white noise (continuous time){an_axis}"
        );
        let _ = writeln!(
            y,
            "accelerometer_random_walk: {ak:.6e}  # [m/s^3/sqrt(Hz)] bias random walk{ak_axis}"
        );
        let _ = writeln!(y, "#Gyroscopes");
        let _ = writeln!(
            y,
            "gyroscope_noise_density: {gn:.6e}  # [rad/s/sqrt(Hz)] white noise (continuous time){gn_axis}"
        );
        let _ = writeln!(
            y,
            "gyroscope_random_walk: {gk:.6e}  # [rad/s^2/sqrt(Hz)] bias random walk{gk_axis}"
        );
        let _ = writeln!(y, "rostopic: /imu0");
        let _ = writeln!(y, "update_rate: {:.3}  # [Hz]", self.rate_hz);
        Some(y)
    }

    /// The table `reckon allan` prints.
    #[must_use]
    pub fn table(&self) -> String {
        super::table::render(self)
    }

    /// Whether the results can be used: no axis overflowed, and some τ was computed.
    ///
    /// # Errors
    /// A deviation is not finite (the error names the file and line of the value to
    /// blame), or no τ asked for fits the data (the error says the longest that does).
    pub fn check(&self) -> anyhow::Result<()> {
        for a in &self.axes {
            if let Some(row) = a.overflow_row {
                bail!(
                    "{}: this row's {} is too large: the {} overflows (is not finite); a corrupt row?",
                    row_location(&self.path, row, a.sensor != Sensor::Value),
                    a.name,
                    long_name(self.statistic)
                );
            }
        }
        if self.axes.iter().all(|a| a.curve.points.is_empty()) {
            let n_phase = self.axes.first().map_or(0, |a| a.curve.n_phase);
            bail!(
                "--taus {}: no τ fits {} ({} samples at {} Hz): these data allow τ from {} s (one sample) to {} s",
                self.taus,
                self.file_name(),
                self.samples,
                sig3(self.rate_hz),
                sig3(1.0 / self.rate_hz),
                sig3(self.statistic.max_factor(n_phase) as f64 / self.rate_hz)
            );
        }
        Ok(())
    }

    /// Writes `allan.json`, `imu.yaml` (for a trace) and the plots (PNG and SVG per sensor)
    /// into `dir`, creating it, and removes the files of [`OUTPUT_NAMES`] this run does not
    /// write. Returns the files written. Everything is drawn in a staging folder first and
    /// moved in at the end, so an error leaves `dir` as it was.
    ///
    /// # Errors
    /// [`Report::check`] fails, the folder or a file cannot be written, or a plot cannot be
    /// drawn.
    pub fn write_outputs(&self, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
        self.check()?;
        let created = !dir.exists();
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
        let staging = dir.join(".reckon-allan.partial");
        let _ = std::fs::remove_dir_all(&staging);
        let result = self.write_to(&staging).and_then(|names| {
            for n in &names {
                std::fs::rename(staging.join(n), dir.join(n))
                    .with_context(|| format!("{}: cannot write", dir.join(n).display()))?;
            }
            Ok(names)
        });
        let _ = std::fs::remove_dir_all(&staging);
        let names = match result {
            Ok(names) => names,
            Err(e) => {
                if created {
                    let _ = std::fs::remove_dir(dir);
                }
                return Err(e);
            }
        };
        for stale in OUTPUT_NAMES
            .iter()
            .filter(|n| !names.iter().any(|w| w == *n))
        {
            let p = dir.join(stale);
            match std::fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e).with_context(|| {
                        format!("{}: cannot remove the previous run's file", p.display())
                    });
                }
                _ => {}
            }
        }
        Ok(names.iter().map(|n| dir.join(n)).collect())
    }

    /// Writes every output into `dir` (created); returns the file names.
    fn write_to(&self, dir: &Path) -> anyhow::Result<Vec<String>> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
        let mut written = Vec::new();
        let json_path = dir.join("allan.json");
        let text = serde_json::to_string_pretty(&self.to_json())?;
        std::fs::write(&json_path, text + "\n")
            .with_context(|| format!("{}: cannot write", json_path.display()))?;
        written.push(json_path);
        if let Some(yaml) = self.kalibr_yaml() {
            let p = dir.join("imu.yaml");
            std::fs::write(&p, yaml).with_context(|| format!("{}: cannot write", p.display()))?;
            written.push(p);
        }
        written.extend(super::plot::write_plots(self, dir)?);
        Ok(written
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use fusion_core::allan::identify::Quality;

    use super::*;

    /// A fit with white noise `n`, random walk `k` (`None`: no +1/2 region) and bound.
    fn fit(n: f64, k: Option<f64>, bound: f64) -> NoiseFit {
        NoiseFit {
            white_noise: n,
            white_noise_tau_s: Some((0.01, 1.0)),
            bias_instability: 1e-4,
            floor: 0.664e-4,
            floor_tau_s: 30.0,
            flat_tau_s: (10.0, 60.0),
            random_walk: k,
            random_walk_tau_s: k.map(|_| (300.0, 3000.0)),
            random_walk_bound: bound,
            quality: if k.is_some() {
                Quality::OK
            } else {
                Quality::NO_RANDOM_WALK_REGION
            },
        }
    }

    /// A report of six axes with these fits (gyro x, y, z, then accel x, y, z).
    fn report(fits: &[NoiseFit; 6]) -> Report {
        let names = [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
        ];
        let axes = names
            .iter()
            .zip(fits)
            .map(|(name, fit)| Axis {
                name: (*name).to_owned(),
                sensor: if name.starts_with("gyro") {
                    Sensor::Gyro
                } else {
                    Sensor::Accel
                },
                curve: Curve {
                    statistic: Statistic::Oadev,
                    rate_hz: 224.0,
                    n_phase: 1000,
                    confidence: ci::ONE_SIGMA,
                    points: Vec::new(),
                },
                fit: Some(*fit),
                overflow_row: None,
            })
            .collect();
        Report {
            path: "stationary.csv".into(),
            rate_hz: 224.0,
            rate_given: false,
            samples: 999,
            is_phase: false,
            taus: Taus::default(),
            statistic: Statistic::Oadev,
            axes,
            warnings: Vec::new(),
        }
    }

    fn line<'a>(yaml: &'a str, key: &str) -> &'a str {
        yaml.lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("{key} in {yaml}"))
    }

    /// The README's 3 h example: `gyro_x` has only a bound, below `gyro_y`'s fitted K, which
    /// is what is written; the comment calls it neither a bound nor `gyro_x`'s.
    #[test]
    fn imu_yaml_calls_a_value_a_bound_only_when_the_written_axis_is_one() {
        let accel = || fit(2.3e-3, Some(1.3e-4), 2e-4);
        let r = report(&[
            fit(2.69e-4, None, 1.09e-5),
            fit(3.11e-4, Some(1.22e-5), 2e-5),
            fit(2.27e-4, Some(8.18e-6), 2e-5),
            accel(),
            fit(2.5e-3, Some(1.6e-4), 2e-4),
            accel(),
        ]);
        let yaml = r.kalibr_yaml().unwrap();
        assert_eq!(
            line(&yaml, "gyroscope_random_walk:"),
            "gyroscope_random_walk: 1.220000e-5  # [rad/s^2/sqrt(Hz)] bias random walk, \
             gyro_y's (the largest of x, y, z)"
        );
        assert_eq!(
            line(&yaml, "gyroscope_noise_density:"),
            "gyroscope_noise_density: 3.110000e-4  # [rad/s/sqrt(Hz)] white noise (continuous \
             time), gyro_y's (the largest of x, y, z)"
        );
        assert_eq!(
            line(&yaml, "accelerometer_noise_density:"),
            "accelerometer_noise_density: 2.500000e-3  # [m/s^2/sqrt(Hz)] white noise \
             (continuous time), accel_y's (the largest of x, y, z)"
        );

        // With gyro_x's bound the largest, it is written, and called a bound.
        let mut fits = r.axes.iter().map(|a| a.fit.unwrap());
        let mut fits: [NoiseFit; 6] = std::array::from_fn(|_| fits.next().unwrap());
        fits[0].random_walk_bound = 3e-5;
        let yaml = report(&fits).kalibr_yaml().unwrap();
        assert_eq!(
            line(&yaml, "gyroscope_random_walk:"),
            "gyroscope_random_walk: 3.000000e-5  # [rad/s^2/sqrt(Hz)] bias random walk, \
             gyro_x's upper bound (the largest of x, y, z): no +1/2 region in this capture"
        );
        assert!(
            line(&yaml, "accelerometer_random_walk:")
                .ends_with(" accel_y's (the largest of x, y, z)"),
            "{yaml}"
        );
    }
}
