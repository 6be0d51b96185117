//! `reckon monitor`: on the host: decode and show the stream from `reckon run`, optionally recording it.

/// Arguments of `reckon monitor`.
#[derive(Debug, Clone, clap::Args)]
pub struct MonitorArgs {}

/// Runs `reckon monitor`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &MonitorArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reckon monitor` is not implemented yet")
}
