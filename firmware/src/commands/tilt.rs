//! `reckon tilt`: the lab's gravity level, live in the terminal: tilt by accelerometer, gyro and fusion.

/// Arguments of `reckon tilt`.
#[derive(Debug, Clone, clap::Args)]
pub struct TiltArgs {}

/// Runs `reckon tilt`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &TiltArgs, _config: &crate::config::Config) -> anyhow::Result<()> {
    anyhow::bail!("`reckon tilt` is not implemented yet")
}
