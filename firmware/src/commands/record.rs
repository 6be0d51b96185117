//! `reckon record`: record a trace (canonical CSV + JSON sidecar) from the IMU or the simulator.

/// Arguments of `reckon record`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {}

/// Runs `reckon record`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &RecordArgs, _config: &crate::config::Config) -> anyhow::Result<()> {
    anyhow::bail!("`reckon record` is not implemented yet")
}
