//! `reckon allan`: Allan deviation of every axis of a stationary capture, with the noise
//! parameters, plots, the Allan JSON and Kalibr's `imu.yaml`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use fusion_core::allan::Statistic;

use crate::allan::{Input, Options, Taus, analyze};

/// Arguments of `reckon allan`.
#[derive(Debug, Clone, clap::Args)]
pub struct AllanArgs {
    /// A trace in the canonical format (all six IMU axes, the magnetometer too when present)
    /// or a text file with one number per line.
    pub input: PathBuf,
    /// Sample rate, Hz (default: from the trace's timestamps; required for a one-column file).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Taus: octave (1, 2, 4, … samples), decade (1, 2, 4, 10, 20, 40, …), all, or a
    /// comma-separated list of seconds.
    #[arg(long, default_value = "octave", value_name = "octave|decade|all|LIST")]
    pub taus: Taus,
    /// The one-column file holds phase (an integrated quantity: angle, time) rather than
    /// rate samples.
    #[arg(long)]
    pub phase: bool,
    /// The deviation: oadev (overlapping Allan, the usual IMU curve) or adev
    /// (non-overlapping), both with the noise parameters N, B, K; or mdev (modified Allan,
    /// which tells white from flicker phase noise; its table is the curve).
    #[arg(long, value_enum, default_value_t = Deviation::Oadev)]
    pub statistic: Deviation,
    /// Print exactly one JSON object (the Allan JSON) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Folder for the plots (PNG and SVG), allan.json and imu.yaml (default: `<input
    /// name>_allan` beside the input, the folder `record --allan` writes too).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The deviations `reckon allan` computes (the library also has the time deviation, in
/// phase units, which these plots and tables are not labelled for).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Deviation {
    /// Overlapping Allan deviation (`allantools.oadev`).
    Oadev,
    /// Non-overlapping Allan deviation (`allantools.adev`).
    Adev,
    /// Modified Allan deviation (`allantools.mdev`).
    Mdev,
}

impl From<Deviation> for Statistic {
    fn from(d: Deviation) -> Self {
        match d {
            Deviation::Oadev => Self::Oadev,
            Deviation::Adev => Self::Adev,
            Deviation::Mdev => Self::Mdev,
        }
    }
}

/// Parses the arguments of `reckon allan` (after the subcommand name), as the CLI does.
///
/// # Errors
/// The arguments are invalid (the message is clap's).
pub fn parse(args: &[&str]) -> Result<AllanArgs, clap::Error> {
    #[derive(clap::Parser)]
    #[command(name = "reckon allan")]
    struct Wrapper {
        #[command(flatten)]
        args: AllanArgs,
    }
    <Wrapper as clap::Parser>::try_parse_from(
        std::iter::once("reckon allan").chain(args.iter().copied()),
    )
    .map(|w| w.args)
}

/// Runs `reckon allan`, writing to stdout and stderr.
///
/// # Errors
/// The input cannot be read (the error names the file and line) or the outputs cannot be
/// written.
pub fn run(args: &AllanArgs) -> anyhow::Result<()> {
    run_to(
        args,
        &mut std::io::stdout().lock(),
        &mut std::io::stderr().lock(),
    )
}

/// The default output folder: `<stem>_allan` beside the input (where `record --allan` puts
/// it; `replay` puts its `NAME-replay` beside the trace too), not in the current folder.
#[must_use]
pub fn default_out_dir(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map_or_else(|| "input".into(), |s| s.to_string_lossy().into_owned());
    input.with_file_name(format!("{stem}_allan"))
}

/// Runs `reckon allan` with its table (or JSON) on `out` and notes on `err`.
///
/// # Errors
/// As [`run`].
pub fn run_to(args: &AllanArgs, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<()> {
    let input = Input::read(&args.input, args.rate, args.phase)?;
    let options = Options {
        taus: args.taus.clone(),
        statistic: args.statistic.into(),
        ..Options::default()
    };
    let report = analyze(input, &options);
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(&args.input));
    let written = report.write_outputs(&dir)?;
    // On stderr in both modes: `> table.txt` would hide them.
    for w in &report.warnings {
        writeln!(err, "reckon allan: warning: {w}")?;
    }
    if args.json {
        serde_json::to_writer(&mut *out, &report.to_json()).context("writing the JSON")?;
        writeln!(out)?;
    } else {
        write!(out, "{}", report.table())?;
    }
    let left_out: Vec<&str> = report
        .axes
        .iter()
        .filter(|a| !crate::allan::plot::plotted(a))
        .map(|a| a.name.as_str())
        .collect();
    if !left_out.is_empty() {
        writeln!(
            err,
            "reckon allan: not plotted (constant series): {}",
            left_out.join(", ")
        )?;
    }
    let names: Vec<String> = written
        .iter()
        .map(|p| {
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    writeln!(
        err,
        "reckon allan: wrote {} in {}",
        names.join(", "),
        dir.display()
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_folder_is_beside_the_input() {
        assert_eq!(
            default_out_dir(Path::new("caps/bench/still.csv")),
            Path::new("caps/bench/still_allan")
        );
        assert_eq!(
            default_out_dir(Path::new("still.csv")),
            Path::new("still_allan")
        );
        assert_eq!(
            default_out_dir(Path::new("/data/values.txt")),
            Path::new("/data/values_allan")
        );
    }

    /// `--help` says where the files go, and it is where `record --allan` puts them.
    #[test]
    fn the_help_names_the_default_folder_truly() {
        let help = parse(&["--help"]).unwrap_err().to_string();
        let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            help.contains(
                "(default: `<input name>_allan` beside the input, the folder `record --allan` \
                 writes too)"
            ),
            "{help}"
        );
        let csv = Path::new("caps/still.csv");
        assert_eq!(
            default_out_dir(csv),
            crate::commands::record::allan_dir(csv)
        );
    }
}
