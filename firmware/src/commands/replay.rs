//! `reckon replay`: run the estimators over a recorded trace and score them against ground truth.

/// Arguments of `reckon replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {}

/// Runs `reckon replay`.
///
/// # Errors
/// Always, until the command is implemented.
pub fn run(_args: &ReplayArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reckon replay` is not implemented yet")
}
