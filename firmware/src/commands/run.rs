//! `reckon run`: read the IMU (or a simulated one) through the FIFO, fuse, dead-reckon and stream estimates.

/// Arguments of `reckon run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {}

/// Runs `reckon run`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &RunArgs, _config: &crate::config::Config) -> anyhow::Result<()> {
    anyhow::bail!("`reckon run` is not implemented yet")
}
