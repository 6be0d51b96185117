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
    /// choice). Where an axis has no random-walk region its bound is used, and a comment
    /// says so.
    #[must_use]
    pub fn kalibr_yaml(&self) -> Option<String> {
        let json = self.to_json();
        let worst = |sensor: &str, f: &dyn Fn(&NoiseJson) -> f64| -> Option<f64> {
            ["x", "y", "z"]
                .iter()
                .map(|a| json.noise.get(&format!("{sensor}_{a}")).map(f))
                .try_fold(0.0_f64, |acc, v| v.map(|v| acc.max(v)))
        };
        let bounded = |sensor: &str| {
            ["x", "y", "z"].iter().any(|a| {
                json.noise
                    .get(&format!("{sensor}_{a}"))
                    .is_some_and(|e| e.random_walk.is_none())
            })
        };
        let an = worst("accel", &|e| e.white_noise)?;
        let ak = worst("accel", &NoiseJson::random_walk_or_bound)?;
        let gn = worst("gyro", &|e| e.white_noise)?;
        let gk = worst("gyro", &NoiseJson::random_walk_or_bound)?;
        let note = |b: bool| {
            if b {
                "; upper bound: no +1/2 region in this capture"
            } else {
                ""
            }
        };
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
            "accelerometer_noise_density: {an:.6e}  # [m/s^2/sqrt(Hz)] white noise (continuous time)"
        );
        let _ = writeln!(
            y,
            "accelerometer_random_walk: {ak:.6e}  # [m/s^3/sqrt(Hz)] bias random walk{}",
            note(bounded("accel"))
        );
        let _ = writeln!(y, "#Gyroscopes");
        let _ = writeln!(
            y,
            "gyroscope_noise_density: {gn:.6e}  # [rad/s/sqrt(Hz)] white noise (continuous time)"
        );
        let _ = writeln!(
            y,
            "gyroscope_random_walk: {gk:.6e}  # [rad/s^2/sqrt(Hz)] bias random walk{}",
            note(bounded("gyro"))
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
