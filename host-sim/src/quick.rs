//! The quick path: a scenario straight to samples, without the register model.
//!
//! [`simulate`] runs the same sensing element ([`crate::sensor::SensorSim`]) the register
//! model uses and converts each output tick the way a driver does (counts ÷ sensitivity,
//! the AK09916's axes mapped into the body frame), so it yields what the driver would read
//! from the FIFO, at the chip's real ODR (the clock error included) and with the chip's
//! quantization, plus the ground truth at each sample's true time. A 10-minute stationary
//! run at 225 Hz takes well under a second in release.
//!
//! ```
//! use host_sim::quick::{simulate, SimSpec};
//!
//! let spec = SimSpec::named("there-and-back", 7).unwrap(); // datasheet errors, seed 7
//! let out = simulate(&spec);
//! assert_eq!(out.imu.len(), out.truth.len());
//! assert!((out.nominal_odr_hz - 225.0).abs() < 1e-9);
//! // Lying flat: about +9.81 m/s² on z, whatever the seed's biases.
//! assert!((out.imu[0].accel_mps2[2] - 9.81).abs() < 0.5);
//! // Ground truth: back where it started.
//! let end = out.truth.last().unwrap();
//! assert!(end.position_m[0].abs() < 1e-9);
//! ```
//!
//! To tune what the sensor gets wrong, build the [`SimSpec`] yourself:
//!
//! ```
//! use host_sim::{errors::SensorErrors, quick::{simulate, SimSpec}, scenario};
//!
//! let spec = SimSpec {
//!     errors: SensorErrors::ideal(),
//!     ..SimSpec::new(scenario::build("stationary", &Default::default()).unwrap(), 1)
//! };
//! let out = simulate(&spec);
//! assert_eq!(out.imu.len(), 60 * 225 + 1);
//! assert_eq!(out.imu[100].gyro_rad_s, [0.0; 3]);
//! ```

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::config::{ChipConfig, TEMP_LSB_PER_C, TEMP_ZERO_C};
use crate::errors::SensorErrors;
use crate::scenario::{self, Options, Scenario, ScenarioError};
use crate::sensor::{PartErrors, SensorSim};
use crate::trace::{
    Columns, ImuSample, Sidecar, TraceError, TraceWriter, TruthSample, TruthWriter, sidecar_path,
    truth_path,
};

const ACCEL_RANGE_G: [u32; 4] = [2, 4, 8, 16];
const GYRO_RANGE_DPS: [u32; 4] = [250, 500, 1000, 2000];

/// The magnetometer's rate in continuous mode 4, Hz.
pub const MAG_RATE_HZ: f64 = 100.0;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSpec {
    /// The motion.
    pub scenario: Scenario,
    /// What the sensor gets wrong.
    pub errors: SensorErrors,
    /// Seed of every random draw (per-part errors and noise).
    pub seed: u64,
    /// Chip settings.
    pub config: ChipConfig,
    /// Include the magnetometer (AK09916 at 100 Hz, sampled and held at the ODR).
    pub mag: bool,
    /// Include the die temperature.
    pub temperature: bool,
}

impl SimSpec {
    /// `scenario` with datasheet errors, the default chip settings, magnetometer and
    /// temperature on.
    #[must_use]
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        Self {
            scenario,
            errors: SensorErrors::datasheet(),
            seed,
            config: ChipConfig::default(),
            mag: true,
            temperature: true,
        }
    }

    /// A named scenario with default options.
    ///
    /// # Errors
    /// The name is not a scenario (nor a segment file).
    pub fn named(name: &str, seed: u64) -> Result<Self, ScenarioError> {
        Ok(Self::new(scenario::build(name, &Options::default())?, seed))
    }
}

/// What a simulation produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutput {
    /// Samples as a driver reads them, stamped with their true time (ns from the start).
    pub imu: Vec<ImuSample>,
    /// Ground truth at the same instants.
    pub truth: Vec<TruthSample>,
    /// The rate the samples really come at, Hz (nominal · (1 + clock error)).
    pub odr_hz: f64,
    /// The rate the settings ask for, Hz.
    pub nominal_odr_hz: f64,
    /// The rate a driver computes from TIMEBASE_CORRECTION_PLL, Hz.
    pub corrected_odr_hz: f64,
    /// Which optional columns the samples carry.
    pub columns: Columns,
    /// The per-part errors that were drawn.
    pub part: PartErrors,
}

/// Converts a register-level sample to SI the way the driver does (counts ÷ sensitivity,
/// computed so that each value is one correctly rounded `f64`).
#[must_use]
pub fn to_si(cfg: &ChipConfig, accel: [i16; 3], gyro: [i16; 3]) -> ([f64; 3], [f64; 3]) {
    let lsb_per_g = crate::config::ACCEL_LSB_PER_G[usize::from(cfg.accel_fs_sel & 3)];
    let g = cfg.gyro_lsb_per_rad_s();
    (
        accel.map(|c| f64::from(c) * crate::trace::G_MPS2 / lsb_per_g),
        gyro.map(|c| f64::from(c) / g),
    )
}

/// AK09916 counts (its own axes) to µT in the body frame: `(x, −y, −z)` · 0.15 µT.
#[must_use]
pub fn mag_to_body_ut(ak: [i16; 3]) -> [f64; 3] {
    // 0.15 = 3/20: multiply then divide so 102 counts read 15.3, not 15.299999999999999.
    let [x, y, z] = ak.map(|c| f64::from(c) * 3.0 / 20.0);
    [x, -y, -z]
}

/// TEMP_OUT counts to °C.
#[must_use]
pub fn temp_to_c(counts: i16) -> f64 {
    f64::from(counts) / TEMP_LSB_PER_C + TEMP_ZERO_C
}

/// Runs the scenario and returns every sample with its ground truth.
#[must_use]
pub fn simulate(spec: &SimSpec) -> SimOutput {
    let traj = spec.scenario.trajectory.clone();
    let end_s = traj.duration_s();
    let mut sim = SensorSim::new(traj, &spec.errors, spec.seed);
    sim.set_config(spec.config);
    sim.start(0.0);
    let cfg = spec.config;
    let nominal = cfg.sample_rate_hz();
    let n_est = (end_s * nominal * 1.1) as usize + 2;
    let mut imu = Vec::with_capacity(n_est);
    let mut truth = Vec::with_capacity(n_est);
    let mut next_mag_s = 0.0;
    let mut mag = None;
    while let Some((t, tick)) = sim.next_tick(end_s) {
        if !tick.sample {
            continue;
        }
        if spec.mag && t >= next_mag_s {
            // The latest AK09916 measurement completed at or before this sample.
            let k = (t * MAG_RATE_HZ).floor();
            let (counts, _hofl) = sim.mag_measure(k / MAG_RATE_HZ);
            mag = Some(mag_to_body_ut(counts));
            next_mag_s = (k + 1.0) / MAG_RATE_HZ;
        }
        let (accel, gyro) = to_si(&cfg, sim.accel_counts(), sim.gyro_counts());
        let t_ns = (t * 1e9).round() as i64;
        imu.push(ImuSample {
            t_ns,
            gyro_rad_s: gyro,
            accel_mps2: accel,
            mag_ut: if spec.mag { mag } else { None },
            temp_c: spec.temperature.then(|| temp_to_c(sim.temp_counts(t))),
        });
        truth.push(sim.truth(t).truth(t_ns));
    }
    let part = sim.part().clone();
    SimOutput {
        imu,
        truth,
        odr_hz: part.actual_rate_hz(nominal),
        nominal_odr_hz: nominal,
        corrected_odr_hz: part.corrected_rate_hz(nominal),
        columns: Columns {
            mag: spec.mag,
            temp: spec.temperature,
        },
        part,
    }
}

/// What a simulated trace's sidecar records.
#[derive(Debug, Clone, Copy)]
pub struct Provenance<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The error model.
    pub errors: &'a SensorErrors,
    /// The seed.
    pub seed: u64,
    /// The chip settings.
    pub config: &'a ChipConfig,
    /// The drawn per-part errors.
    pub part: &'a PartErrors,
    /// Nominal, true and corrected sample rates, Hz.
    pub rates_hz: (f64, f64, f64),
    /// What produced the trace (e.g. `reckon sim (imu-driver FIFO reads)`).
    pub producer: &'a str,
}

/// The sidecar every simulated trace carries: scenario, seed, noise profile, ground-truth
/// summary, device configuration, rates and provenance.
#[must_use]
pub fn sidecar(name: &str, p: &Provenance<'_>) -> Sidecar {
    let Provenance {
        scenario,
        errors,
        seed,
        config,
        part,
        rates_hz,
        producer,
    } = *p;
    let (nominal, actual, corrected) = rates_hz;
    let mut extra = part_fields(seed, errors, part);
    extra.insert(
        "device".into(),
        json!({
            "chip": "ICM-20948 (simulated, host-sim)",
            "magnetometer": "AK09916 (simulated), continuous mode 4 (100 Hz)",
            "config": config,
            "accel_range_g": ACCEL_RANGE_G[usize::from(config.accel_fs_sel & 3)],
            "gyro_range_dps": GYRO_RANGE_DPS[usize::from(config.gyro_fs_sel & 3)],
            "accel_bandwidth_hz": config.accel_bandwidth_hz(),
            "gyro_bandwidth_hz": config.gyro_bandwidth_hz(),
        }),
    );
    extra.insert("odr_nominal_hz".into(), json!(nominal));
    extra.insert("odr_true_hz".into(), json!(actual));
    extra.insert("odr_corrected_hz".into(), json!(corrected));
    extra.insert(
        "timebase_correction_pll".into(),
        json!(part.timebase_correction),
    );
    extra.insert(
        "provenance".into(),
        json!({
            "source": "simulated",
            "producer": producer,
            "host_sim_version": env!("CARGO_PKG_VERSION"),
        }),
    );
    Sidecar {
        name: Some(name.to_owned()),
        scenario: Some(scenario.name.clone()),
        rate_hz: Some(actual),
        gravity_restored: Some(false),
        ground_truth: Some(scenario.truth.clone()),
        extra,
    }
}

/// What a simulated trace's sidecar states about its part: the `seed`, the `noise_profile`
/// and the errors drawn for the part (`simulated_part`). Also for recordings of the
/// simulator made otherwise (`reckon record --sim`), so both say it alike.
#[must_use]
pub fn part_fields(
    seed: u64,
    errors: &SensorErrors,
    part: &PartErrors,
) -> serde_json::Map<String, Value> {
    let mut fields = serde_json::Map::new();
    fields.insert("seed".into(), json!(seed));
    fields.insert("noise_profile".into(), json!(errors.name));
    fields.insert(
        "simulated_part".into(),
        serde_json::to_value(part).unwrap_or(Value::Null),
    );
    fields
}

/// Writes `<dir>/<name>.csv`, `<name>.truth.csv` and `<name>.json`; refuses to overwrite
/// an existing trace. Returns the CSV's path.
///
/// # Errors
/// A file exists or cannot be written (the error names it).
pub fn write_trace(
    dir: &Path,
    name: &str,
    columns: Columns,
    imu: &[ImuSample],
    truth: &[TruthSample],
    side: &Sidecar,
) -> Result<PathBuf, TraceError> {
    let csv = dir.join(format!("{name}.csv"));
    let mut w = TraceWriter::create_new(&csv, columns)?;
    let io = |p: &Path, e: std::io::Error| TraceError {
        path: p.to_path_buf(),
        line: None,
        kind: crate::trace::TraceErrorKind::Io(e),
    };
    for s in imu {
        w.write(s).map_err(|e| io(&csv, e))?;
    }
    w.into_inner().map_err(|e| io(&csv, e))?;
    let tp = truth_path(&csv);
    let file = std::fs::File::options()
        .write(true)
        .create_new(true)
        .open(&tp)
        .map_err(|e| io(&tp, e))?;
    let mut tw = TruthWriter::new(std::io::BufWriter::new(file)).map_err(|e| io(&tp, e))?;
    for s in truth {
        tw.write(s).map_err(|e| io(&tp, e))?;
    }
    tw.into_inner().map_err(|e| io(&tp, e))?;
    side.write_atomic(sidecar_path(&csv))?;
    Ok(csv)
}

impl SimOutput {
    /// Writes this output as a trace triple in `dir` (see [`write_trace`]).
    ///
    /// # Errors
    /// A file exists or cannot be written.
    pub fn write(&self, dir: &Path, name: &str, spec: &SimSpec) -> Result<PathBuf, TraceError> {
        let side = sidecar(
            name,
            &Provenance {
                scenario: &spec.scenario,
                errors: &spec.errors,
                seed: spec.seed,
                config: &spec.config,
                part: &self.part,
                rates_hz: (self.nominal_odr_hz, self.odr_hz, self.corrected_odr_hz),
                producer: "host_sim::quick::simulate",
            },
        );
        write_trace(dir, name, self.columns, &self.imu, &self.truth, &side)
    }
}
