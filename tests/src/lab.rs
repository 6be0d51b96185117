//! The lab's real recordings with a known geometry, and how dead reckoning is scored on them
//! (`tests/tests/dead_reckoning_shared.rs`, `examples/dead_reckoning_tradeoff.rs`).
//!
//! A trace's *geometry error* is the larger of its back-at-start error and the error of its
//! peak displacement against the stated distance: an estimate must both get there and come
//! back (the seed preset's heavy `R` makes it barely move on some traces, which a
//! back-at-start error alone would reward).

use std::path::Path;

use anyhow::{Context as _, Result};
use fusion_core::dead_reckoning::{DeadReckoningSettings, Dims};
use fusion_core::seed::{Axis, SeedDims, SeedQ};
use host_sim::trace::Trace;
use reckon::dead_reckoning::{Estimator, Options, run};

/// A lab trace with a known geometry.
#[derive(Debug, Clone)]
pub struct Lab {
    /// The trace's name (its sidecar's).
    pub name: String,
    /// The recording.
    pub trace: Trace,
    /// The sidecar's sample rate, Hz.
    pub rate_hz: f64,
    /// How far the trip goes (0 for a stationary trace), m.
    pub stated_m: f64,
    /// The whole path's length, when the sidecar knows it, m.
    pub travelled_m: Option<f64>,
    /// As `reckon replay` runs it without `--dims` ([`reckon::dead_reckoning::scenario_dims`]).
    pub dims: Dims,
}

/// Every trace in `dir/index.json` whose geometry is known: there-and-back, repeated
/// there-and-back, stationary.
///
/// # Errors
/// A missing or malformed index, trace or sidecar (named in the error).
pub fn labs(dir: &Path) -> Result<Vec<Lab>> {
    let index_path = dir.join("index.json");
    let index: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&index_path)
            .with_context(|| format!("reading {}", index_path.display()))?,
    )
    .with_context(|| format!("parsing {}", index_path.display()))?;
    let entries = index["traces"]
        .as_array()
        .with_context(|| format!("{}: no \"traces\" list", index_path.display()))?;
    let mut labs = Vec::new();
    for entry in entries {
        let csv = entry["csv"]
            .as_str()
            .with_context(|| format!("{}: an entry without \"csv\"", index_path.display()))?;
        let trace = Trace::load(dir.join(csv))?;
        let side = trace
            .sidecar
            .clone()
            .with_context(|| format!("{csv}: no sidecar"))?;
        let scenario = side.scenario.clone().unwrap_or_default();
        let gt = side.ground_truth.clone().unwrap_or_default();
        let stated = match (gt.path.as_deref(), scenario.as_str()) {
            (Some("there_and_back" | "repeated_there_and_back"), _) => gt.distance_m,
            (_, "stationary") => Some(0.0),
            _ => None,
        };
        let Some(stated_m) = stated else { continue };
        labs.push(Lab {
            name: side.name.clone().unwrap_or_else(|| csv.to_owned()),
            rate_hz: side.rate_hz.unwrap_or(0.0),
            stated_m,
            travelled_m: gt.distance_travelled_m,
            dims: reckon::dead_reckoning::scenario_dims(Some(&scenario)),
            trace,
        });
    }
    Ok(labs)
}

/// The lab's 1-D seed preset along body x with `Q = q`.
#[must_use]
pub fn seed(q: SeedQ) -> Options {
    let mut o = Options::seed(SeedDims::One(Axis::X));
    if let Estimator::Seed(s) = &mut o.estimator {
        s.q = q;
    }
    o
}

/// The default estimator in the trace's dimensions, its settings changed by `tune`.
#[must_use]
pub fn default_with(lab: &Lab, smooth: bool, tune: impl Fn(&mut DeadReckoningSettings)) -> Options {
    let mut o = Options::default_in(lab.dims, smooth);
    if let Estimator::Default(s) = &mut o.estimator {
        tune(s);
    }
    o
}

/// `(back-at-start m, peak displacement m)` of one estimator on one trace.
///
/// # Errors
/// A sample the estimator refuses.
pub fn score(lab: &Lab, options: &Options) -> Result<(f64, f64)> {
    let m = run(&lab.trace, None, options)?.metrics;
    Ok((m.track.final_distance_m, m.track.max_displacement_m))
}

/// The geometry error of `(back-at-start, peak)` against the stated distance, m.
#[must_use]
pub fn geometry_error(run: (f64, f64), stated_m: f64) -> f64 {
    run.0.max((run.1 - stated_m).abs())
}

/// The median of `v` (NaN for none).
#[must_use]
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
