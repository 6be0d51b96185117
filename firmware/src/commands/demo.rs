//! `reckon demo`: the whole pipeline on the simulated ICM-20948, no hardware needed.

use std::io::Write;

/// Arguments of `reckon demo`.
#[derive(Debug, Clone, clap::Args)]
pub struct DemoArgs {}

/// Runs the demo and writes its report to `out`.
///
/// # Errors
/// Writing the report fails.
pub fn run(_args: &DemoArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    writeln!(out, "reckon demo: simulated ICM-20948, no hardware")?;
    writeln!(
        out,
        "not there yet: simulator, driver, fusion, dead reckoning, Allan"
    )?;
    Ok(())
}
