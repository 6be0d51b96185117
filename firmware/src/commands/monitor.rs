//! `reckon monitor`: on the host: decode and show the stream from `reckon run`, optionally recording it.

use std::io::{IsTerminal, Write};
use std::os::unix::fs::FileTypeExt as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use host_sim::trace::Sidecar;
use serde_json::{Value, json};

use crate::estimate::Estimate;
use crate::io::{PolledFd, StopFlag, TimedRead, open_serial, serial_error};
use crate::provenance::{TracePaths, common_fields};
use crate::stream::binary::{DecoderStats, FrameDecoder, KIND_ESTIMATE, VERSION};
use crate::stream::text::JsonlDecoder;
use crate::stream::{EstimateWriter, Format};

/// Arguments of `reckon monitor`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon monitor --serial /dev/ttyUSB0                 # live values from a Pi's serial port
  ssh pi@raspberrypi.local reckon run --format binary | reckon monitor --stdin
  reckon monitor --serial /dev/ttyUSB0 --record walk  # also keep them in walk.csv
  reckon monitor --stdin --print csv < frames.bin > estimates.csv

The summary at the end counts good frames, CRC errors, undecodable chunks (garbage) and
gaps in the sequence numbers (frames lost on the way). A serial port that goes away (cable
pulled, adapter reset) is waited for and read again when it comes back; bytes without a
single frame earn a hint about the baud rate (or, for well-formed frames of another version,
say so). A stream that ends without one valid frame is an error (exit status 1); bad frames
among good ones are only counted. The first 5 bad jsonl lines are named by their number.")]
pub struct MonitorArgs {
    /// Serial port to read (e.g. /dev/ttyUSB0).
    #[arg(
        long,
        value_name = "PORT",
        conflicts_with = "stdin",
        required_unless_present = "stdin"
    )]
    pub serial: Option<String>,
    /// Serial baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Read the stream from standard input.
    #[arg(long)]
    pub stdin: bool,
    /// Stream format sent by `reckon run --format`.
    #[arg(long, value_enum, default_value_t = InputFormat::Binary)]
    pub format: InputFormat,
    /// Also write every estimate received to NAME.csv (+ NAME.json summary).
    #[arg(long, value_name = "NAME")]
    pub record: Option<PathBuf>,
    /// Overwrite the --record files if they exist.
    #[arg(long)]
    pub force: bool,
    /// Print every estimate received to stdout in this format.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub print: Option<PrintFormat>,
    /// Stop after this long (e.g. 30s, 5m); default: until the stream ends or Ctrl-C.
    #[arg(long, value_parser = crate::cli::parse_duration)]
    pub duration: Option<Duration>,
}

/// The stream formats `monitor` decodes (of `reckon run --format`'s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputFormat {
    /// COBS-framed binary frames.
    Binary,
    /// One JSON object per line.
    Jsonl,
}

impl From<InputFormat> for Format {
    fn from(f: InputFormat) -> Self {
        match f {
            InputFormat::Binary => Self::Binary,
            InputFormat::Jsonl => Self::Jsonl,
        }
    }
}

/// The formats `--print` writes to stdout: the line formats (binary frames are what came in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrintFormat {
    /// `label:value` pairs, one line per estimate.
    Text,
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON object per line.
    Jsonl,
}

impl From<PrintFormat> for Format {
    fn from(f: PrintFormat) -> Self {
        match f {
            PrintFormat::Text => Self::Text,
            PrintFormat::Csv => Self::Csv,
            PrintFormat::Jsonl => Self::Jsonl,
        }
    }
}

/// The decoder for one input format.
pub enum Decoder {
    /// COBS binary frames.
    Binary(Box<FrameDecoder>),
    /// JSON lines.
    Jsonl(JsonlDecoder),
}

impl Decoder {
    /// A decoder for `format` (binary or jsonl).
    ///
    /// # Errors
    /// `format` is one `monitor` cannot decode.
    pub fn new(format: Format) -> anyhow::Result<Self> {
        match format {
            Format::Binary => Ok(Self::Binary(Box::default())),
            Format::Jsonl => Ok(Self::Jsonl(JsonlDecoder::new())),
            other => anyhow::bail!(
                "monitor decodes binary or jsonl streams, not {other:?}; \
                 run `reckon run --format binary`"
            ),
        }
    }

    /// Feeds received bytes; appends every good estimate to `out`.
    pub fn feed(&mut self, input: &[u8], out: &mut Vec<Estimate>) {
        match self {
            Self::Binary(d) => d.feed(input, out),
            Self::Jsonl(d) => d.feed(input, out),
        }
    }

    /// The input ended: a partial frame left over is counted as undecodable, a last line
    /// without its newline is decoded.
    pub fn finish(&mut self, out: &mut Vec<Estimate>) {
        match self {
            Self::Binary(d) => d.finish(),
            Self::Jsonl(d) => d.finish(out),
        }
    }

    /// Counters so far.
    #[must_use]
    pub fn stats(&self) -> DecoderStats {
        match self {
            Self::Binary(d) => d.stats(),
            Self::Jsonl(d) => d.stats(),
        }
    }

    /// Warnings since the last call (the first bad `jsonl` lines, with their numbers).
    pub fn take_warnings(&mut self) -> Vec<String> {
        match self {
            Self::Binary(_) => Vec::new(),
            Self::Jsonl(d) => d.take_warnings(),
        }
    }
}

/// What a monitor session saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Decoder counters.
    pub stats: DecoderStats,
    /// Bytes read.
    pub bytes: u64,
    /// The newest estimate.
    pub last: Option<Estimate>,
    /// Wall-clock time spent, s.
    pub elapsed_s: f64,
    /// Said once when many bytes arrived and not one frame decoded (a wrong baud rate or
    /// format, most likely).
    pub hint: Option<String>,
    /// Times the serial port went away and came back.
    pub reconnects: u64,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.stats;
        write!(
            f,
            "{} frames, {} CRC errors, {} undecodable chunks, {} overruns, {} unsupported, \
             {} gaps ({} frames missing); {} bytes in {:.1} s",
            s.frames,
            s.crc_errors,
            s.bad_frames,
            s.overruns,
            s.unsupported,
            s.gaps,
            s.missing,
            self.bytes,
            self.elapsed_s
        )?;
        if let Some(e) = &self.last {
            write!(f, "; last seq {} at t = {:.3} s", e.seq, e.t_s())?;
        }
        if let Some(at) = s.last_error_at_byte {
            write!(f, "; last bad data at byte {at}")?;
        }
        if self.reconnects > 0 {
            write!(
                f,
                "; the port went away and came back {} times",
                self.reconnects
            )?;
        }
        Ok(())
    }
}

/// Called with every estimate as it arrives.
pub type EstimateSink<'a> = &'a mut dyn FnMut(&Estimate) -> std::io::Result<()>;

/// Where decoded estimates go besides the live display.
#[derive(Default)]
pub struct Sinks<'a> {
    /// Every estimate, as they arrive.
    pub on_estimate: Option<EstimateSink<'a>>,
    /// The live status line (written about ten times a second).
    pub status: Option<&'a mut dyn Write>,
}

/// Decodes `input` until it ends, `stop` is raised, or `duration` has passed.
///
/// # Errors
/// Reading fails, or a sink fails.
pub fn decode_from(
    input: &mut dyn TimedRead,
    decoder: &mut Decoder,
    sinks: &mut Sinks<'_>,
    stop: &StopFlag,
    duration: Option<Duration>,
) -> anyhow::Result<Summary> {
    let start = Instant::now();
    let mut buf = [0u8; 4096];
    let mut out = Vec::new();
    let mut summary = Summary {
        stats: DecoderStats::default(),
        bytes: 0,
        last: None,
        elapsed_s: 0.0,
        hint: None,
        reconnects: 0,
    };
    let mut last_status: Option<Instant> = None;
    let mut ended = false;
    while !ended && !stop.is_raised() && duration.is_none_or(|d| start.elapsed() < d) {
        out.clear();
        if let Some(n) = input.read_timeout(&mut buf).context("reading the stream")? {
            summary.bytes += n as u64;
            decoder.feed(&buf[..n], &mut out);
            if summary.hint.is_none() {
                summary.hint = wrong_rate_hint(summary.bytes, &decoder.stats());
                if let Some(h) = &summary.hint {
                    eprintln!("reckon monitor: {h}");
                }
            }
        } else {
            decoder.finish(&mut out);
            ended = true;
        }
        for w in decoder.take_warnings() {
            eprintln!("reckon monitor: {w}");
        }
        if let Some(f) = sinks.on_estimate.as_mut() {
            for e in &out {
                f(e).context("writing an estimate")?;
            }
        }
        if let Some(e) = out.last() {
            summary.last = Some(*e);
        }
        if let Some(w) = sinks.status.as_mut()
            && last_status.is_none_or(|t| t.elapsed() >= Duration::from_millis(100))
        {
            last_status = Some(Instant::now());
            let _ = write!(
                w,
                "\r\x1b[2K{}",
                status_line(summary.last.as_ref(), &decoder.stats())
            );
            let _ = w.flush();
        }
    }
    if let Some(w) = sinks.status.as_mut() {
        let _ = writeln!(w);
    }
    summary.stats = decoder.stats();
    summary.elapsed_s = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// Bytes after which a stream without a single good frame earns a hint (about ten frames).
pub const HINT_AFTER_BYTES: u64 = 1024;

/// The hint for a stream that delivers bytes but no frames: at a wrong baud rate a UART
/// turns every byte into garbage, and a wrong `--format` decodes nothing either. Frames that
/// are well-formed (good CRC) but of another version or kind come from another reckon, and
/// the hint says so instead.
#[must_use]
pub fn wrong_rate_hint(bytes: u64, s: &DecoderStats) -> Option<String> {
    if !(bytes >= HINT_AFTER_BYTES && s.frames == 0 && s.errors() > 0) {
        return None;
    }
    Some(match s.unsupported_seen {
        Some((version, _)) if version != VERSION => format!(
            "{bytes} bytes and not one frame this reckon reads: frame version {version}, this \
             reckon reads version {VERSION} (run the same reckon version on both ends)"
        ),
        Some((_, kind)) => format!(
            "{bytes} bytes and not one frame this reckon reads: frames of kind {kind}, this \
             reckon reads kind {KIND_ESTIMATE} (estimates; run the same reckon version on both ends)"
        ),
        None => format!(
            "{bytes} bytes and not one valid frame: is the baud rate right (--baud must match \
             `reckon run --baud`, default 115200) and the format (--format binary|jsonl)?"
        ),
    })
}

/// A serial port whose read errors end the session instead of the program (the port went
/// away: a cable pulled, a USB adapter reset).
struct Port {
    inner: Box<dyn serialport::SerialPort>,
    error: Option<std::io::Error>,
}

impl TimedRead for Port {
    fn read_timeout(&mut self, buf: &mut [u8]) -> std::io::Result<Option<usize>> {
        match self.inner.read_timeout(buf) {
            Err(e) => {
                self.error = Some(e);
                Ok(None)
            }
            ok => ok,
        }
    }
}

/// Decodes the serial port `path` until `stop` or `duration`; when the port goes away
/// (read error), waits for it to come back (polling every 200 ms) and carries on with the
/// same decoder and counters. A port that is not there at the start is an error.
///
/// # Errors
/// The port cannot be opened at the start, or a sink fails.
pub fn follow_serial(
    path: &str,
    baud: u32,
    decoder: &mut Decoder,
    sinks: &mut Sinks<'_>,
    stop: &StopFlag,
    duration: Option<Duration>,
) -> anyhow::Result<Summary> {
    let start = Instant::now();
    let left = || duration.map(|d| d.saturating_sub(start.elapsed()));
    let over = || stop.is_raised() || left().is_some_and(|d| d.is_zero());
    let mut port = open_serial(path, baud).map_err(|e| serial_error(path, &e))?;
    let mut total: Option<Summary> = None;
    loop {
        let mut input = Port {
            inner: port,
            error: None,
        };
        let s = decode_from(&mut input, decoder, sinks, stop, left())?;
        total = Some(match total {
            None => s,
            Some(t) => Summary {
                stats: s.stats,
                bytes: t.bytes + s.bytes,
                last: s.last.or(t.last),
                elapsed_s: 0.0,
                hint: t.hint.or(s.hint),
                reconnects: t.reconnects + 1,
            },
        });
        if over() {
            break;
        }
        let why = input
            .error
            .map_or_else(|| "end of input".to_owned(), |e| e.to_string());
        eprintln!(
            "reckon monitor: {path} went away ({why}); waiting for it to come back (Ctrl-C stops)"
        );
        let back = loop {
            if over() {
                break None;
            }
            std::thread::sleep(Duration::from_millis(200));
            if let Ok(p) = open_serial(path, baud) {
                break Some(p);
            }
        };
        let Some(p) = back else { break };
        eprintln!("reckon monitor: {path} is back");
        port = p;
    }
    let mut summary = total.context("no session")?;
    summary.elapsed_s = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// The live status line.
#[must_use]
pub fn status_line(e: Option<&Estimate>, s: &DecoderStats) -> String {
    let counts = format!(
        "frames {} crc {} bad {} gaps {}",
        s.frames,
        s.crc_errors,
        s.bad_frames + s.overruns + s.unsupported,
        s.gaps
    );
    let Some(e) = e else {
        return format!("waiting for frames... {counts}");
    };
    let [x, y, z] = e.position_m;
    let [vx, vy, vz] = e.velocity_mps;
    format!(
        "t {:8.2} s  roll {:+7.2}°  pitch {:+7.2}°  yaw {:+7.2}°  tilt {:6.2}°  \
         p ({x:+.3}, {y:+.3}, {z:+.3}) m  v ({vx:+.3}, {vy:+.3}, {vz:+.3}) m/s  {}  | {counts}",
        e.t_s(),
        e.roll_deg,
        e.pitch_deg,
        e.yaw_deg,
        e.tilt_deg,
        if e.stationary() { "still " } else { "moving" },
    )
}

/// Opens `--serial PORT`; a file that is not a terminal (a saved stream, /dev/null) is
/// named as not a serial port, with how to decode a saved stream.
fn open_port(port: &str, baud: u32) -> anyhow::Result<Box<dyn serialport::SerialPort>> {
    let not_a_port = || {
        anyhow::anyhow!(
            "--serial {port}: {port} is not a serial port; to decode a saved stream, \
             read it from standard input: reckon monitor --stdin < {port}"
        )
    };
    if std::fs::metadata(port).is_ok_and(|m| !m.file_type().is_char_device()) {
        return Err(not_a_port());
    }
    open_serial(port, baud).map_err(|e| {
        if crate::io::is_not_a_tty(&e) {
            not_a_port()
        } else {
            serial_error(port, &e)
        }
    })
}

/// Runs `reckon monitor`.
///
/// # Errors
/// The input cannot be opened or read, or the record files exist or cannot be written.
pub fn run(args: &MonitorArgs) -> anyhow::Result<()> {
    let mut decoder = Decoder::new(args.format.into())?;
    let stop = StopFlag::from_signals()?;
    if let Some(port) = &args.serial {
        // Fail now, before any file is created, if the port is not there.
        drop(open_port(port, args.baud)?);
    }
    let source = args.serial.clone().unwrap_or_else(|| "stdin".to_owned());

    let mut record = match &args.record {
        Some(name) => {
            let paths = TracePaths::new(name);
            paths.claim(args.force)?;
            let file = std::fs::File::create_new(&paths.csv)
                .with_context(|| format!("cannot create {}", paths.csv.display()))?;
            Some((
                paths,
                EstimateWriter::new(std::io::BufWriter::new(file), Format::Csv),
            ))
        }
        None => None,
    };
    let mut printer = args
        .print
        .map(|f| EstimateWriter::new(std::io::stdout().lock(), f.into()));
    let mut last_flush = Instant::now();
    let mut on_estimate = |e: &Estimate| -> std::io::Result<()> {
        if let Some((_, w)) = record.as_mut() {
            w.write(e)?;
            // At most a second of estimates is lost if the host dies.
            if last_flush.elapsed() >= Duration::from_secs(1) {
                w.flush()?;
                last_flush = Instant::now();
            }
        }
        if let Some(p) = printer.as_mut() {
            p.write(e)?;
            p.flush()?;
        }
        Ok(())
    };
    let mut stderr = std::io::stderr();
    let live = stderr.is_terminal();
    let mut sinks = Sinks {
        on_estimate: Some(&mut on_estimate),
        status: if live { Some(&mut stderr) } else { None },
    };
    let summary = match &args.serial {
        Some(port) => follow_serial(
            port,
            args.baud,
            &mut decoder,
            &mut sinks,
            &stop,
            args.duration,
        )?,
        None => decode_from(
            &mut PolledFd(std::io::stdin()),
            &mut decoder,
            &mut sinks,
            &stop,
            args.duration,
        )?,
    };
    if let Some((paths, mut w)) = record {
        w.flush()
            .with_context(|| format!("writing {}", paths.csv.display()))?;
        let mut extra = common_fields("monitor");
        extra.insert("kind".into(), Value::String("estimates".into()));
        extra.insert("source".into(), Value::String(source.clone()));
        extra.insert(
            "stream_format".into(),
            json!(format!("{:?}", args.format).to_lowercase()),
        );
        extra.insert("stream".into(), stream_json(&summary));
        Sidecar {
            name: Some(paths.name()),
            extra,
            ..Sidecar::default()
        }
        .write_atomic(&paths.sidecar)?;
        eprintln!(
            "reckon: recorded {} estimates to {}",
            summary.stats.frames,
            paths.csv.display()
        );
    }
    eprintln!("reckon monitor ({source}): {summary}");
    if summary.stats.frames == 0 {
        anyhow::bail!("{}", no_frame_error(&source, &summary));
    }
    Ok(())
}

/// The counters of a session, for the `--record` sidecar.
fn stream_json(summary: &Summary) -> Value {
    json!({
        "frames": summary.stats.frames,
        "crc_errors": summary.stats.crc_errors,
        "undecodable_chunks": summary.stats.bad_frames,
        "overruns": summary.stats.overruns,
        "unsupported": summary.stats.unsupported,
        "gaps": summary.stats.gaps,
        "missing_frames": summary.stats.missing,
        "bytes": summary.bytes,
        "reconnects": summary.reconnects,
    })
}

/// The error of a session that ended without a single valid frame: nothing was monitored,
/// which a script must not take for success (bad frames among good ones are only counted).
/// A hint, when there is one, was printed as it was found.
#[must_use]
pub fn no_frame_error(source: &str, summary: &Summary) -> String {
    match (summary.bytes, &summary.hint) {
        (0, _) => format!("{source}: the stream ended without a single byte"),
        (n, Some(_)) => format!("{source}: not one valid frame in {n} bytes (see the hint above)"),
        (n, None) => format!(
            "{source}: not one valid frame in {n} bytes; is it the stream of `reckon run \
             --format binary` (or jsonl, with --format jsonl)?"
        ),
    }
}
