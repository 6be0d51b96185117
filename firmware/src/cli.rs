//! Command-line parsing and dispatch.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::commands;

/// reckon: a calibrated inertial sensor from a Raspberry Pi 4 + Waveshare Sense HAT (B).
///
/// Every command can run without hardware: `--sim SCENARIO` (or `reckon demo`) uses the
/// simulated ICM-20948.
#[derive(Debug, Parser)]
#[command(name = "reckon", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole pipeline on the simulated ICM-20948 over the lab's scenarios and report
    /// the error against ground truth.
    Demo(commands::demo::DemoArgs),
    /// Read the IMU (or a simulated one) through the FIFO, fuse, dead-reckon and stream estimates.
    Run(commands::run::RunArgs),
    /// The lab's gravity level, live in the terminal: tilt by accelerometer, gyro and fusion.
    Tilt(commands::tilt::TiltArgs),
    /// Record a trace (canonical CSV + JSON sidecar) from the IMU or the simulator.
    Record(commands::record::RecordArgs),
    /// Run the estimators over a recorded trace and score them against ground truth.
    Replay(commands::replay::ReplayArgs),
    /// Allan deviation of every axis of a stationary capture, with the noise parameters.
    Allan(commands::allan::AllanArgs),
    /// Simulate a scenario through the real driver and the simulated ICM-20948; write a trace.
    Sim(commands::sim::SimArgs),
    /// Import what the course's Python recorders wrote into the canonical trace format.
    Convert(commands::convert::ConvertArgs),
    /// On the host: decode and show the stream from `reckon run`, optionally recording it.
    Monitor(commands::monitor::MonitorArgs),
}

/// Parses `std::env::args`, runs the command, prints any error and returns the exit code.
#[must_use]
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reckon: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs a parsed command line.
///
/// # Errors
/// Whatever the command reports.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo(args) => commands::demo::run(&args, &mut std::io::stdout().lock()),
        Command::Run(args) => commands::run::run(&args),
        Command::Tilt(args) => commands::tilt::run(&args),
        Command::Record(args) => commands::record::run(&args),
        Command::Replay(args) => commands::replay::run(&args),
        Command::Allan(args) => commands::allan::run(&args),
        Command::Sim(args) => commands::sim::run(&args),
        Command::Convert(args) => commands::convert::run(&args),
        Command::Monitor(args) => commands::monitor::run(&args),
    }
}

/// Logs go to stderr, filtered by `RUST_LOG` (default `warn`).
fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}
