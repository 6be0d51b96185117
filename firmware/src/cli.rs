//! Command-line parsing and dispatch.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};

use crate::commands;

/// reckon: a calibrated inertial sensor from a Raspberry Pi 4 + Waveshare Sense HAT (B).
///
/// Every command can run without hardware: `--sim SCENARIO` (or `reckon demo`) uses the
/// simulated ICM-20948.
#[derive(Debug, Parser)]
#[command(name = "reckon", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Settings file (TOML) for run, tilt and record; flags override it. Checked whatever the
    /// command: a broken file is an error, not ignored.
    #[arg(long, global = true, env = "RECKON_CONFIG", value_name = "FILE")]
    pub config: Option<PathBuf>,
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
    /// Calibrate from a recorded trace: mag fits the magnetometer's hard and soft iron from a
    /// rotation sweep, for run --mag-cal; accel solves the accelerometer's bias and scale from
    /// six still poses, for run/replay --accel-cal (or guides the poses live: accel --live).
    Calibrate(commands::calibrate::CalibrateArgs),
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
        // The reader went away (`reckon replay ... --json | head`): stop quietly, as Unix tools do.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reckon: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Runs a parsed command line.
///
/// # Errors
/// Whatever the command reports.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    // Read and checked before any command, even one that does not use it: a file named on
    // the command line or in $RECKON_CONFIG that is broken must not go unnoticed.
    let config = crate::config::Config::from_option(cli.config.as_deref())?;
    match cli.command {
        Command::Demo(args) => commands::demo::run(&args, &mut std::io::stdout().lock()),
        Command::Run(args) => commands::run::run(&args, &config),
        Command::Tilt(args) => commands::tilt::run(&args, &config),
        Command::Record(args) => commands::record::run(&args, &config),
        Command::Replay(args) => commands::replay::run(&args),
        Command::Allan(args) => commands::allan::run(&args),
        Command::Calibrate(args) => commands::calibrate::run(&args, &config),
        Command::Sim(args) => commands::sim::run(&args),
        Command::Convert(args) => commands::convert::run(&args),
        Command::Monitor(args) => commands::monitor::run(&args),
    }
}

/// Parses a duration: `90` or `90s` (seconds), `500ms`, `2m`, `1h`, `1.5s`.
///
/// # Errors
/// The text is not such a duration.
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("{text:?} is not a duration (try 30s, 500ms, 5m, 1h)"))?;
    let seconds = match unit.trim() {
        "" | "s" => value,
        "ms" => value * 1e-3,
        "m" | "min" => value * 60.0,
        "h" => value * 3600.0,
        other => {
            return Err(format!(
                "unknown unit {other:?} in {text:?} (use ms, s, m or h)"
            ));
        }
    };
    Duration::try_from_secs_f64(seconds).map_err(|e| format!("{text:?}: {e}"))
}

/// [`parse_duration`], refusing zero: for `record`, where it would write an empty trace.
///
/// # Errors
/// The text is not a duration, or is zero.
pub fn parse_positive_duration(text: &str) -> Result<Duration, String> {
    let d = parse_duration(text)?;
    if d.is_zero() {
        return Err(format!(
            "{text:?} records nothing: give a positive duration, or leave --duration out \
             to record until Ctrl-C"
        ));
    }
    Ok(d)
}

/// Logs go to stderr, filtered by `RUST_LOG` (default `warn`); colours only on a terminal, so
/// a log file or journald gets plain text.
fn init_logging() {
    use std::io::IsTerminal as _;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("90"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_duration("1.5s"), Ok(Duration::from_millis(1500)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("1h"), Ok(Duration::from_secs(3600)));
        assert!(parse_duration("fast").is_err());
        assert_eq!(parse_duration("0s"), Ok(Duration::ZERO));
        assert!(
            parse_positive_duration("0s")
                .unwrap_err()
                .contains("records nothing")
        );
        assert_eq!(parse_positive_duration("1ms"), Ok(Duration::from_millis(1)));
        assert!(
            parse_duration("3 days")
                .unwrap_err()
                .contains("unknown unit")
        );
    }

    #[test]
    fn every_subcommand_parses_its_help() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
