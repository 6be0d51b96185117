//! `reckon sim`: simulate a scenario through the real driver and the simulated ICM-20948; write a trace.

/// Arguments of `reckon sim`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimArgs {}

/// Runs `reckon sim`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &SimArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reckon sim` is not implemented yet")
}
