//! `reckon convert`: import what the course's Python recorders wrote into the canonical trace format.

/// Arguments of `reckon convert`.
#[derive(Debug, Clone, clap::Args)]
pub struct ConvertArgs {}

/// Runs `reckon convert`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &ConvertArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reckon convert` is not implemented yet")
}
