//! `reckon record`: record a trace (canonical CSV + JSON sidecar) from the IMU or the simulator.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context;
use host_sim::trace::{Columns, GroundTruth, Sidecar, TraceWriter, TruthWriter};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

use crate::allan::{LiveNoise, Taus};
use crate::commands::allan::{self, AllanArgs};
use crate::config::Config;
use crate::io::StopFlag;
use crate::pipeline::device::DeviceArgs;
use crate::pipeline::events::EventLog;
use crate::pipeline::{Counters, Flow, ImuSource, LoopSummary, Reading, SourceInfo, drive};
use crate::provenance::{TracePaths, beside, common_fields, rfc3339_utc};

/// Arguments of `reckon record`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon record --out still-10min --duration 10m --note \"on the lab bench, 24 °C\"
  reckon record --out walk --note \"6 ft there and back along x\" --truth walk-truth.json
  reckon record --sim there-and-back --out tab --duration 20s
  reckon record --out still-30min --duration 30m --allan --note \"stationary, for the noise\"

Writes NAME.csv (canonical trace, flushed to disk every second: a kill or power loss loses
at most the last second) and NAME.json (device settings, ODR and corrected ODR, PLL
correction, temperature, software, host, start time, note, ground truth). A simulated
recording also gets NAME.truth.csv, and its sidecar the seed, noise profile and the part's
drawn errors. An existing trace is never overwritten unless --force.

The progress line shows the sensor time, what is left, samples, lost samples, die temperature
and, for a stationary capture, the white noise measured so far (ARW per gyro axis, VRW per
accelerometer axis). --allan analyses the finished trace as `reckon allan NAME.csv` does:
the table on stdout and allan.json, imu.yaml and the plots in NAME_allan/.

--truth FILE is a JSON object of what is known of the motion, e.g.
  {\"path\": \"there_and_back\", \"distance_m\": 1.8288, \"returns_to_start\": true}")]
pub struct RecordArgs {
    /// Where the samples come from.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// The trace to write: NAME.csv and NAME.json (NAME's folder is created if missing).
    #[arg(long, value_name = "NAME")]
    pub out: PathBuf,
    /// Stop after this much sensor time (e.g. 30s, 10m); a scenario shorter than that holds
    /// still at its end. Default: until Ctrl-C, or with --sim the scenario's end.
    #[arg(long, value_parser = crate::cli::parse_positive_duration)]
    pub duration: Option<Duration>,
    /// What was done during the recording, kept in the sidecar.
    #[arg(long)]
    pub note: Option<String>,
    /// Ground truth for the sidecar: a JSON file (see below).
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Overwrite NAME.* if they exist.
    #[arg(long)]
    pub force: bool,
    /// At the end, run the Allan analysis of the trace (table; files in NAME_allan/).
    #[expect(
        clippy::doc_markdown,
        reason = "--help text, where backticks would show"
    )]
    #[arg(long)]
    pub allan: bool,
}

/// A file whose `flush` reaches the disk (`fdatasync`), so a power loss loses only what was
/// written since.
pub struct DurableFile {
    inner: BufWriter<File>,
}

impl DurableFile {
    /// Creates `path`, failing if it exists.
    ///
    /// # Errors
    /// The file exists or cannot be created.
    pub fn create_new(path: &Path) -> io::Result<Self> {
        Ok(Self {
            inner: BufWriter::with_capacity(1 << 16, File::create_new(path)?),
        })
    }
}

impl Write for DurableFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.inner.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()?;
        self.inner.get_ref().sync_data()
    }
}

/// What a recording did.
#[derive(Debug, Clone)]
pub struct RecordSummary {
    /// The loop's totals.
    pub loop_summary: LoopSummary,
    /// Die temperature at the first and last sample, and the mean, °C.
    pub temperature_c: Option<(f64, f64, f64)>,
}

/// Reads the ground-truth JSON of `--truth`.
///
/// # Errors
/// The file cannot be read or is not a JSON object of ground-truth fields.
pub fn read_truth_json(path: &Path) -> anyhow::Result<GroundTruth> {
    let text = host_sim::trace::read_text(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let at = |e: &serde_json::Error| anyhow::anyhow!("{}:{}: {e}", path.display(), e.line());
    let value: Value = serde_json::from_str(&text).map_err(|e| at(&e))?;
    if !value.is_object() {
        let found = match value {
            Value::Array(_) => "an array",
            Value::String(_) => "a string",
            Value::Number(_) => "a number",
            Value::Bool(_) => "a boolean",
            _ => "null",
        };
        anyhow::bail!(
            "{}: --truth expects a JSON object of what is known of the motion, e.g. \
             {{\"path\": \"there_and_back\", \"distance_m\": 1.8288, \"returns_to_start\": true}}, \
             not {found}",
            path.display()
        );
    }
    serde_json::from_str(&text).map_err(|e| at(&e))
}

/// The CSV and the truth file reach the disk at least this often; the sidecar is rewritten
/// (atomically) as often, with the counts so far.
pub const FLUSH_INTERVAL: Duration = Duration::from_secs(1);

/// Puts the counts of a recording into its sidecar.
fn note_counts(sidecar: &mut Sidecar, summary_like: (&Counters, f64), events: &EventLog) {
    let (c, duration_s) = summary_like;
    let extra = &mut sidecar.extra;
    extra.insert("sample_count".into(), c.samples.into());
    extra.insert("lost_samples".into(), c.lost.into());
    extra.insert("duplicated_samples".into(), c.duplicated.into());
    extra.insert("read_errors".into(), c.read_errors.into());
    extra.insert("duration_s".into(), duration_s.into());
    extra.insert("faults".into(), c.faults_json());
    extra.insert("events".into(), events.to_json());
    if events.dropped() > 0 {
        extra.insert("events_not_listed".into(), events.dropped().into());
    }
}

/// Records `source` into `paths` until `stop` or `duration`, flushing every
/// [`FLUSH_INTERVAL`]: the CSV and truth file to the disk (`fdatasync`), and the sidecar,
/// rewritten atomically with the counts and events so far and `status: "recording"`. A
/// recording killed by anything, SIGKILL or a power cut included, keeps every row up to the
/// last flush and a sidecar that says what it is.
///
/// # Errors
/// The files exist or cannot be written, or the device fails.
pub fn record(
    source: &mut dyn ImuSource,
    paths: &TracePaths,
    sidecar: &mut Sidecar,
    duration: Option<Duration>,
    stop: &StopFlag,
    progress: &ProgressBar,
) -> anyhow::Result<RecordSummary> {
    let mut files = TraceFiles::create(paths, source.scenario().is_some())?;
    // A sidecar from the start, so a killed recording still says what it is.
    sidecar
        .extra
        .insert("status".into(), Value::String("recording".into()));
    sidecar.write_atomic(&paths.sidecar)?;
    let mut last_flush = Instant::now();
    let mut events = EventLog::new();
    // The white noise so far, for the progress line (refitted once a second).
    let mut live = LiveNoise::new(source.info().odr_hz);
    let mut live_line = (Instant::now(), live.estimate().summary());
    let loop_summary = drive(source, stop, duration, |batch, source| {
        let counters = batch.counters;
        for r in batch.readings {
            events.push(r);
            files.write(r, source)?;
            live.push_sample(&r.sample);
        }
        if last_flush.elapsed() >= FLUSH_INTERVAL {
            files.flush()?;
            let t_s = batch.readings.last().map_or(0.0, |r| r.sample.t_s());
            note_counts(sidecar, (counters, t_s), &events);
            sidecar.write_atomic(&paths.sidecar)?;
            last_flush = Instant::now();
        }
        if let Some(last) = batch.readings.last() {
            if live_line.0.elapsed() >= Duration::from_secs(1) {
                live_line = (Instant::now(), live.estimate().summary());
            }
            let temp = last
                .sample
                .temp_c
                .map_or_else(String::new, |t| format!(", {t:.1} °C"));
            progress.set_position(last.sample.t_ns.max(0) as u64 / 1_000_000);
            progress.set_message(format!(
                "{} samples, {} lost, {} duplicated{temp}  {}",
                counters.samples, counters.lost, counters.duplicated, live_line.1
            ));
        }
        Ok(Flow::Continue)
    })?;
    let temperature_c = files.finish()?;
    note_counts(
        sidecar,
        (&loop_summary.counters, loop_summary.sensor_time_s),
        &events,
    );
    Ok(RecordSummary {
        loop_summary,
        temperature_c,
    })
}

/// The trace CSV and, for the simulator, its truth file, as they are written (also by
/// `reckon calibrate accel --live --trace`).
pub(crate) struct TraceFiles<'a> {
    paths: &'a TracePaths,
    /// The CSV before its first row (the columns are those the first sample has).
    file: Option<DurableFile>,
    writer: Option<TraceWriter<DurableFile>>,
    truth: Option<TruthWriter<DurableFile>>,
    /// The previous row: a sample missing an optional value repeats it (the magnetometer is
    /// sampled and held anyway).
    held: host_sim::trace::ImuSample,
    /// Die temperature: first, last, sum, count.
    temps: (Option<f64>, Option<f64>, f64, u64),
}

impl<'a> TraceFiles<'a> {
    pub(crate) fn create(paths: &'a TracePaths, with_truth: bool) -> anyhow::Result<Self> {
        let file = DurableFile::create_new(&paths.csv)
            .with_context(|| format!("cannot create {}", paths.csv.display()))?;
        // The simulator knows the truth: one row per IMU row, same timestamps.
        let truth = if with_truth {
            let f = DurableFile::create_new(&paths.truth)
                .with_context(|| format!("cannot create {}", paths.truth.display()))?;
            Some(
                TruthWriter::new(f)
                    .with_context(|| format!("writing {}", paths.truth.display()))?,
            )
        } else {
            None
        };
        Ok(Self {
            paths,
            file: Some(file),
            writer: None,
            truth,
            held: host_sim::trace::ImuSample::default(),
            temps: (None, None, 0.0, 0),
        })
    }

    fn csv_err(&self, e: &io::Error) -> anyhow::Error {
        anyhow::anyhow!("writing {}: {e}", self.paths.csv.display())
    }

    fn truth_err(&self, e: &io::Error) -> anyhow::Error {
        anyhow::anyhow!("writing {}: {e}", self.paths.truth.display())
    }

    pub(crate) fn write(&mut self, r: &Reading, source: &dyn ImuSource) -> anyhow::Result<()> {
        let mut s = r.sample;
        if let Some(f) = self.file.take() {
            let columns = Columns {
                mag: s.mag_ut.is_some(),
                temp: s.temp_c.is_some(),
            };
            let mut w = TraceWriter::new(f, columns).map_err(|e| self.csv_err(&e))?;
            // The header on disk at once: even a recording killed now is a valid trace.
            w.flush().map_err(|e| self.csv_err(&e))?;
            self.writer = Some(w);
        }
        s.mag_ut = s.mag_ut.or(self.held.mag_ut);
        s.temp_c = s.temp_c.or(self.held.temp_c);
        self.held = s;
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.write(&s)
        {
            return Err(self.csv_err(&e));
        }
        if let Some(tw) = self.truth.as_mut() {
            let t = source.truth(r).ok_or_else(|| {
                anyhow::anyhow!("the simulator has no truth for sample {}", r.index)
            })?;
            if let Err(e) = tw.write(&t) {
                return Err(self.truth_err(&e));
            }
        }
        if let Some(t) = s.temp_c {
            self.temps.0.get_or_insert(t);
            self.temps.1 = Some(t);
            self.temps.2 += t;
            self.temps.3 += 1;
        }
        Ok(())
    }

    /// Rows so far to the disk.
    pub(crate) fn flush(&mut self) -> anyhow::Result<()> {
        if let Some(w) = self.writer.as_mut()
            && let Err(e) = w.flush()
        {
            return Err(self.csv_err(&e));
        }
        if let Some(tw) = self.truth.as_mut()
            && let Err(e) = tw.flush()
        {
            return Err(self.truth_err(&e));
        }
        Ok(())
    }

    /// Flushes and closes; the die temperature at the first and last sample and the mean.
    pub(crate) fn finish(mut self) -> anyhow::Result<Option<(f64, f64, f64)>> {
        self.flush()?;
        // No sample at all: still a valid (empty) trace.
        if let Some(f) = self.file.take() {
            TraceWriter::new(f, Columns::default())
                .and_then(TraceWriter::into_inner)
                .map_err(|e| self.csv_err(&e))?;
        }
        Ok(match self.temps {
            (Some(a), Some(b), sum, n) if n > 0 => Some((a, b, sum / n as f64)),
            _ => None,
        })
    }
}

/// The sidecar of a recording before it starts.
#[must_use]
pub fn initial_sidecar(
    paths: &TracePaths,
    info: &SourceInfo,
    scenario: Option<&str>,
    note: Option<&str>,
    truth: Option<GroundTruth>,
) -> Sidecar {
    let mut extra = common_fields("record");
    extra.insert(
        "start_time".into(),
        Value::String(rfc3339_utc(SystemTime::now())),
    );
    extra.insert(
        "device".into(),
        json!({
            "source": info.description,
            "simulated": info.simulated,
            "config": info.device_config,
        }),
    );
    extra.insert(
        "output_data_rate_hz".into(),
        json!({
            "nominal": info.nominal_odr_hz,
            "corrected": info.odr_hz,
            "timebase_correction_pll": info.timebase_correction,
            "timebase_correction_fraction": f64::from(info.timebase_correction) * f64::from(imu_driver::TIMEBASE_FRACTION_PER_LSB),
        }),
    );
    extra.insert(
        "timestamps".into(),
        json!({
            "kind": "sensor_clock",
            "source": "FIFO sample number × corrected sample period (lost samples keep their slot)",
        }),
    );
    if let Some(n) = note {
        extra.insert("note".into(), Value::String(n.to_owned()));
    }
    Sidecar {
        name: Some(paths.name()),
        scenario: scenario.map(str::to_owned),
        rate_hz: Some(info.odr_hz),
        gravity_restored: Some(false),
        ground_truth: truth,
        extra,
    }
}

/// Runs `reckon record`.
///
/// # Errors
/// The trace exists (without --force), the device is missing, or writing fails.
pub fn run(args: &RecordArgs, config: &Config) -> anyhow::Result<()> {
    let paths = TracePaths::new(&args.out);
    let truth = args.truth.as_deref().map(read_truth_json).transpose()?;
    paths.claim(args.force)?;
    let stop = StopFlag::from_signals()?;
    let mut source = args.device.open_to_end(config, false, args.duration)?;
    // As `reckon sim --out` does; only once the device is there, so a failed start leaves
    // no empty folder behind.
    if let Some(folder) = paths.csv.parent().filter(|f| !f.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("cannot create the folder {}", folder.display()))?;
    }
    let info = source.info().clone();
    // A simulated scenario states its own ground truth; --truth overrides it.
    let (scenario, truth) = match source.scenario() {
        Some((name, gt)) => (Some(name.to_owned()), truth.or_else(|| Some(gt.clone()))),
        None => (None, truth),
    };
    let mut sidecar = initial_sidecar(
        &paths,
        &info,
        scenario.as_deref(),
        args.note.as_deref(),
        truth,
    );
    if scenario.is_some() {
        // Beside the sidecar, so named relative to it.
        let truth_name = paths.truth.file_name().unwrap_or_default();
        sidecar.extra.insert(
            "truth_csv".into(),
            Value::String(truth_name.to_string_lossy().into_owned()),
        );
    }
    if let Some(simulation) = source.simulation() {
        sidecar.extra.extend(simulation);
    }
    let progress = progress_bar(args.duration, &paths.csv.display().to_string());
    let summary = record(
        source.as_mut(),
        &paths,
        &mut sidecar,
        args.duration,
        &stop,
        &progress,
    );
    progress.finish_and_clear();
    let summary = match summary {
        Ok(s) => s,
        Err(e) => {
            // Say so in the sidecar; the rows up to the last flush are kept.
            sidecar
                .extra
                .insert("status".into(), Value::String("failed".into()));
            sidecar
                .extra
                .insert("error".into(), Value::String(format!("{e:#}")));
            let _ = sidecar.write_atomic(&paths.sidecar);
            return Err(e);
        }
    };
    sidecar
        .extra
        .insert("status".into(), Value::String("complete".into()));
    if let Some((first, last, mean)) = summary.temperature_c {
        sidecar.extra.insert(
            "temperature_c".into(),
            json!({"start": first, "end": last, "mean": mean}),
        );
    }
    sidecar.write_atomic(&paths.sidecar)?;
    if let Some(line) =
        crate::commands::run::ended_line("record", &summary.loop_summary, source.as_ref())
    {
        eprintln!("{line}");
    }
    eprintln!(
        "reckon record: {} + {}: {}",
        paths.csv.display(),
        paths.sidecar.display(),
        summary.loop_summary
    );
    if args.allan {
        analyse(&paths.csv)?;
    }
    Ok(())
}

/// The progress line of a recording of `duration` (or until Ctrl-C), its position the sensor
/// time in ms. The time shown and the time left are sensor time, from the position: the
/// recording ends at `duration` of it, so what is left is known exactly (indicatif's `{eta}`
/// guesses from the rate so far, and at the start it has none).
#[must_use]
pub fn progress_bar(duration: Option<Duration>, prefix: &str) -> ProgressBar {
    let ms = |d: u64| indicatif::HumanDuration(Duration::from_millis(d));
    let keys = |style: ProgressStyle| {
        style
            .with_key(
                "sensor",
                move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:#}", ms(s.pos()));
                },
            )
            .with_key(
                "left",
                move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let left = s.len().unwrap_or(0).saturating_sub(s.pos());
                    let _ = write!(w, "{:#}", ms(left));
                },
            )
    };
    match duration {
        Some(d) => ProgressBar::new(d.as_millis() as u64).with_style(
            ProgressStyle::with_template(
                "{spinner} recording {prefix} [{bar:30}] {percent:>3}% ({sensor}, {left} left) {msg}",
            )
            .map_or_else(|_| ProgressStyle::default_bar(), keys)
            .progress_chars("=> "),
        ),
        None => ProgressBar::new_spinner().with_style(
            ProgressStyle::with_template("{spinner} recording {prefix} ({sensor}) {msg}  Ctrl-C stops")
                .map_or_else(|_| ProgressStyle::default_spinner(), keys),
        ),
    }
    .with_prefix(prefix.to_owned())
}

/// `--allan`: `reckon allan NAME.csv --out NAME_allan` on the finished trace.
///
/// # Errors
/// The trace cannot be analysed or the outputs written (the trace itself is complete).
fn analyse(csv: &Path) -> anyhow::Result<()> {
    let args = AllanArgs {
        input: csv.to_path_buf(),
        rate: None,
        taus: Taus::default(),
        phase: false,
        statistic: allan::Deviation::Oadev,
        json: false,
        out: Some(allan_dir(csv)),
    };
    allan::run(&args).with_context(|| {
        format!(
            "the Allan analysis of {} (the trace is complete)",
            csv.display()
        )
    })
}

/// Where `--allan` writes: `NAME_allan/` next to `NAME.csv`.
#[must_use]
pub fn allan_dir(csv: &Path) -> PathBuf {
    beside(csv, "_allan")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A terminal that keeps what is written to it.
    #[derive(Debug, Clone, Default)]
    struct Screen(Arc<Mutex<String>>);

    impl indicatif::TermLike for Screen {
        fn width(&self) -> u16 {
            200
        }
        fn move_cursor_up(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> io::Result<()> {
            self.write_str(s)
        }
        fn write_str(&self, s: &str) -> io::Result<()> {
            self.0.lock().unwrap().push_str(s);
            Ok(())
        }
        fn clear_line(&self) -> io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> io::Result<()> {
            Ok(())
        }
    }

    /// What is drawn after the position is set.
    fn shown(bar: &ProgressBar, screen: &Screen, pos_ms: u64) -> String {
        screen.0.lock().unwrap().clear();
        bar.set_position(pos_ms);
        bar.tick();
        screen.0.lock().unwrap().clone()
    }

    #[test]
    fn the_time_left_is_the_sensor_time_left_from_the_start() {
        let screen = Screen::default();
        let bar = progress_bar(Some(Duration::from_secs(4)), "p.csv");
        bar.set_draw_target(indicatif::ProgressDrawTarget::term_like(Box::new(
            screen.clone(),
        )));
        let start = shown(&bar, &screen, 0);
        assert!(start.contains("(0s, 4s left)"), "{start}");
        let end = shown(&bar, &screen, 4000);
        assert!(end.contains("100% (4s, 0s left)"), "{end}");
        let spinner = progress_bar(None, "p.csv");
        spinner.set_draw_target(indicatif::ProgressDrawTarget::term_like(Box::new(
            screen.clone(),
        )));
        assert!(shown(&spinner, &screen, 2000).contains("p.csv (2s)"));
    }
}
