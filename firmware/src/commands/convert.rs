//! `reckon convert`: import what the course's Python recorders wrote into the canonical trace format.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use host_sim::trace::{Columns, G_MPS2, Sidecar, TraceWriter};
use serde_json::{Value, json};

use crate::legacy::{self, AccelUnit, Converted, LegacyFormat, Options, Timestamps};
use crate::provenance::{TracePaths, common_fields};

/// Arguments of `reckon convert`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon convert oct23/6ft_medium_round_straight_c 6ft --restore-gravity
  reckon convert p2_raw_test3.txt p2 --from vendor-demo --rate 10
  reckon convert 6foot2.csv 6foot2_trace --accel-fs 2 --gyro-fs 1000

Writes OUT.csv (canonical trace) and OUT.json (sidecar: source, units, conversion,
timestamps). One canonical row per input sample, in input order.")]
pub struct ConvertArgs {
    /// The recorder's file.
    pub input: PathBuf,
    /// The trace to write (`NAME` or `NAME.csv`; the sidecar is `NAME.json`).
    pub output: PathBuf,
    /// Input format (default: guessed from the first line).
    #[arg(long, value_enum)]
    pub from: Option<LegacyFormat>,
    /// Sample rate, Hz, when the input has no time column.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Accelerometer full scale of raw counts, g (2, 4, 8, 16).
    #[arg(long, value_name = "G", default_value_t = 2)]
    pub accel_fs: u32,
    /// Gyroscope full scale of raw counts, °/s (250, 500, 1000, 2000).
    #[arg(long, value_name = "DPS", default_value_t = 1000)]
    pub gyro_fs: u32,
    /// Unit of accelerometer values in the text formats.
    #[arg(long, value_enum, default_value_t = AccelUnit::G)]
    pub accel_unit: AccelUnit,
    /// The recorder subtracted its start-up mean from the accelerometer (so gravity is gone):
    /// add 1 g (9.80665 m/s²) back on z, and say so in the sidecar.
    #[arg(long)]
    pub restore_gravity: bool,
    /// A note to keep in the sidecar.
    #[arg(long)]
    pub note: Option<String>,
    /// Overwrite OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Runs `reckon convert`.
///
/// # Errors
/// The input cannot be read or is malformed (naming file and line), or OUT exists.
pub fn run(args: &ConvertArgs) -> anyhow::Result<()> {
    let mut text = Vec::new();
    File::open(&args.input)
        .and_then(|f| BufReader::new(f).read_to_end(&mut text))
        .with_context(|| format!("cannot read {}", args.input.display()))?;
    let bytes = text.len();
    let body = host_sim::trace::strip_bom(&text);
    let format = match args.from {
        Some(f) => f,
        None => detect(body, &args.input)?,
    };
    let opts = Options {
        rate_hz: args.rate,
        accel_fs_g: args.accel_fs,
        gyro_fs_dps: args.gyro_fs,
        accel_unit: args.accel_unit,
        restore_gravity: args.restore_gravity,
    };
    let converted = legacy::convert(body, &args.input, format, &opts)?;
    for w in &converted.warnings {
        eprintln!("reckon: warning: {}: {w}", args.input.display());
    }
    let paths = TracePaths::new(&args.output);
    refuse_input_as_output(&args.input, &paths)?;
    paths.claim(args.force)?;
    write_trace(&paths, &converted)?;
    let sidecar = sidecar(args, format, &converted, &paths, bytes);
    sidecar.write_atomic(&paths.sidecar)?;
    eprintln!(
        "reckon: {} samples ({format}) -> {} + {}",
        converted.samples.len(),
        paths.csv.display(),
        paths.sidecar.display(),
        format = format.name(),
    );
    Ok(())
}

/// Refuses an OUT whose CSV, sidecar or truth file is the input itself (`6foot2.csv 6foot2`),
/// even with `--force`: converting would destroy the only copy of the recording.
fn refuse_input_as_output(input: &Path, paths: &TracePaths) -> anyhow::Result<()> {
    let input = std::fs::canonicalize(input)
        .with_context(|| format!("cannot resolve {}", input.display()))?;
    for p in [&paths.csv, &paths.sidecar, &paths.truth] {
        if std::fs::canonicalize(p).is_ok_and(|p| p == input) {
            bail!(
                "{} is the input itself; give OUT another name (convert never overwrites its \
                 input, even with --force)",
                p.display()
            );
        }
    }
    Ok(())
}

fn detect(text: &[u8], path: &Path) -> anyhow::Result<LegacyFormat> {
    let first = String::from_utf8_lossy(text)
        .lines()
        .map(str::to_owned)
        .find(|l| !l.trim().is_empty())
        .unwrap_or_default();
    LegacyFormat::detect(&first).with_context(|| {
        format!(
            "{}: cannot tell the format from its first line {first:?}; \
             pass --from legacy-text, vendor-demo or raw-csv",
            path.display()
        )
    })
}

fn write_trace(paths: &TracePaths, c: &Converted) -> anyhow::Result<()> {
    let mut w = TraceWriter::create_new(&paths.csv, Columns::default())?;
    let io = |e| anyhow::anyhow!("writing {}: {e}", paths.csv.display());
    for s in &c.samples {
        w.write(s).map_err(io)?;
    }
    w.into_inner().map_err(io)?;
    Ok(())
}

fn sidecar(
    args: &ConvertArgs,
    format: LegacyFormat,
    c: &Converted,
    paths: &TracePaths,
    bytes: usize,
) -> Sidecar {
    let n = c.samples.len();
    let duration_s = c
        .samples
        .last()
        .map_or(0.0, host_sim::trace::ImuSample::t_s);
    let median_period_s = host_sim::trace::median_period_s(&c.samples);
    let duplicates = c
        .samples
        .windows(2)
        .filter(|w| w[1].same_imu_values(&w[0]))
        .count();
    let timestamps = match c.timestamps {
        Timestamps::Recorded { first_raw_s } => json!({
            "kind": "recorded",
            "source": "recorded time column, minus its first value",
            "first_raw_value_s": first_raw_s,
        }),
        Timestamps::Synthesized { rate_hz } => json!({
            "kind": "synthesized",
            "source": format!("no time recorded: sample i at i / {rate_hz} Hz (--rate)"),
            "rate_hz": rate_hz,
        }),
    };
    let mut extra = common_fields("convert");
    extra.insert(
        "source".into(),
        json!({
            "path": args.input.display().to_string(),
            "format": format.name(),
            "bytes": bytes,
        }),
    );
    extra.insert(
        "original_units".into(),
        Value::Object(
            c.original_units
                .iter()
                .map(|(k, v)| ((*k).to_owned(), Value::String(v.clone())))
                .collect(),
        ),
    );
    extra.insert(
        "conversion".into(),
        json!({
            "g_m_s2": G_MPS2,
            "accel_full_scale_g": args.accel_fs,
            "gyro_full_scale_dps": args.gyro_fs,
            "frame": "sensor (chip) axes as the recorder wrote them; no axis remapping",
        }),
    );
    extra.insert("timestamps".into(), timestamps);
    extra.insert("sample_count".into(), n.into());
    extra.insert("duration_s".into(), duration_s.into());
    extra.insert("median_sample_period_s".into(), median_period_s.into());
    extra.insert(
        "duplicate_fraction".into(),
        (duplicates as f64 / n.max(1) as f64).into(),
    );
    if args.restore_gravity {
        extra.insert(
            "gravity_restoration".into(),
            Value::String(format!(
                "+{G_MPS2} m/s² added on z to every row: the recorder had subtracted its \
                 start-up mean (gravity included), so the accelerometer bias and the start-up \
                 tilt are gone from this trace"
            )),
        );
    }
    if let Some(note) = &args.note {
        extra.insert("note".into(), Value::String(note.clone()));
    }
    if !c.warnings.is_empty() {
        extra.insert("warnings".into(), json!(c.warnings));
    }
    Sidecar {
        name: Some(paths.name()),
        scenario: None,
        rate_hz: match c.timestamps {
            Timestamps::Synthesized { rate_hz } => Some(rate_hz),
            Timestamps::Recorded { .. } => (median_period_s > 0.0).then(|| 1.0 / median_period_s),
        },
        gravity_restored: Some(args.restore_gravity),
        ground_truth: None,
        extra,
    }
}
