//! `reckon allan`: allan deviation of every axis of a stationary capture, with the noise parameters.

/// Arguments of `reckon allan`.
#[derive(Debug, Clone, clap::Args)]
pub struct AllanArgs {}

/// Runs `reckon allan`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &AllanArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reckon allan` is not implemented yet")
}
