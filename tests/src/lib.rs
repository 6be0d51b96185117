//! Workspace-level integration tests for reckon live in `tests/`; this library only holds
//! helpers they (and the examples beside them) share.

use std::path::{Path, PathBuf};

pub mod lab;
pub mod trips;

/// The lab's shared data folder (`../shared` beside the workspace, or `$RECKON_SHARED_DIR`),
/// if it exists. Tests that need it are `#[ignore]`d and named `shared_*`.
#[must_use]
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("RECKON_SHARED_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
        PathBuf::from,
    );
    dir.is_dir().then_some(dir)
}

/// Runs the `reckon` command line in-process with `args` (without the program name), as the
/// binary would, so a test sees the same parsing, defaults and errors.
///
/// # Errors
/// The arguments do not parse, or the command fails.
pub fn reckon(args: &[&str]) -> anyhow::Result<()> {
    use clap::Parser as _;
    let all = std::iter::once("reckon").chain(args.iter().copied());
    reckon::cli::run(reckon::cli::Cli::try_parse_from(all)?)
}

/// Runs `reckon allan <args>` in-process (`args[0]` is `"allan"`) and returns (stdout,
/// stderr), or the error as `reckon` prints it.
///
/// # Errors
/// The arguments do not parse or the analysis fails: the message `reckon` would print.
///
/// # Panics
/// `args[0]` is not `"allan"`, or the output is not UTF-8.
pub fn reckon_allan(args: &[&str]) -> Result<(String, String), String> {
    assert_eq!(args[0], "allan");
    let a = reckon::commands::allan::parse(&args[1..]).map_err(|e| e.to_string())?;
    let (mut out, mut err) = (Vec::new(), Vec::new());
    reckon::commands::allan::run_to(&a, &mut out, &mut err).map_err(|e| format!("{e:#}"))?;
    Ok((
        String::from_utf8(out).expect("utf-8 stdout"),
        String::from_utf8(err).expect("utf-8 stderr"),
    ))
}

/// A path as an argument for [`reckon()`].
///
/// # Panics
/// The path is not UTF-8 (a temporary directory's always is).
#[must_use]
pub fn arg(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// A JSON array of three numbers (a calibration file's `bias_mps2`, say) as a vector.
///
/// # Panics
/// `v` has no three numbers.
#[must_use]
pub fn vec3(v: &serde_json::Value) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::from_fn(|i, _| v[i].as_f64().expect("a number"))
}

/// The errors host-sim draws for part `seed` (datasheet profile, as `reckon sim` and `--sim`
/// use) on `scenario`'s trajectory: the truth a calibration is checked against.
///
/// # Panics
/// `scenario` is not one of host-sim's named scenarios.
#[must_use]
pub fn true_part(scenario: &str, seed: u64) -> host_sim::sensor::PartErrors {
    let built = host_sim::scenario::build(scenario, &host_sim::scenario::Options::default())
        .expect("a named scenario");
    let hat = host_sim::device::SenseHat::new(
        built.trajectory,
        &host_sim::errors::SensorErrors::datasheet(),
        seed,
    );
    hat.sensor().part().clone()
}

/// A `Write` sink a test keeps a handle to and reads afterwards (clones share one buffer), so
/// it can be boxed into an `EstimateWriter` that the code under test owns.
#[derive(Clone, Default)]
pub struct SharedBuf(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl SharedBuf {
    /// A copy of everything written so far.
    ///
    /// # Panics
    /// A writer panicked while holding the buffer.
    #[must_use]
    pub fn bytes(&self) -> Vec<u8> {
        self.0.lock().expect("buffer lock").clone()
    }
}

impl std::io::Write for SharedBuf {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().expect("buffer lock").extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
