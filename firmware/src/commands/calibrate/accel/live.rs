//! `reckon calibrate accel --live`: the six-position calibration read from the IMU (or the
//! simulator) as it happens, guiding the user pose by pose, as PX4's and `ArduPilot`'s
//! accelerometer calibrations do.
//!
//! The samples go through the offline path's own still-period detector ([`StillRuns`]) and
//! pose book ([`PoseBook`]) one at a time, and the six poses are solved by the same
//! [`solve`]: the file written is the one `reckon calibrate accel` writes from a trace of the
//! same samples, and `--trace` keeps that trace (re-solving it gives the same numbers).
//!
//! ```text
//! reckon calibrate accel --live --trace six.csv   # writes six.csv and six.accelcal.json
//! ```

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use fusion_core::calibration::Pose;
use host_sim::trace::{ImuSample, Sidecar};
use nalgebra::Vector3;
use serde_json::Value;

use super::{
    AccelArgs, MAX_TILT_DEG, MIN_STILL_S, Offered, PoseBook, PoseUse, Source, StillRuns,
    check_gravity, default_out, missing_message, pose_name, solve, tilt_deg, write,
};
use crate::commands::calibrate::check_out;
use crate::commands::record::{FLUSH_INTERVAL, TraceFiles, initial_sidecar};
use crate::config::Config;
use crate::io::StopFlag;
use crate::pipeline::{Flow, ImuSource, LoopSummary, StopReason, drive};
use crate::provenance::TracePaths;

/// A still period held this long is enough, s: the user is told to turn to the next pose,
/// and when it is the last pose missing the capture ends there. Above the 3-4 s the poses
/// need, so a board turned on after 4 s (as `--sim six-position` is) is never cut short.
pub const HOLD_S: f64 = 5.0;

/// The order the poses are asked for: each a quarter turn from the one before, as
/// `reckon sim six-position` turns (any order works).
const GUIDE_ORDER: [Pose; 6] = [
    Pose {
        axis: 2,
        positive: true,
    },
    Pose {
        axis: 0,
        positive: true,
    },
    Pose {
        axis: 2,
        positive: false,
    },
    Pose {
        axis: 0,
        positive: false,
    },
    Pose {
        axis: 1,
        positive: true,
    },
    Pose {
        axis: 1,
        positive: false,
    },
];

/// Still periods shorter than this, s, pass without a word (the detector flickers while the
/// board turns slowly).
const QUIET_BELOW_S: f64 = 0.3;

/// The live capture: samples in, progress lines and, at the end, the pose book.
pub struct LiveCapture {
    gravity_mps2: f64,
    runs: StillRuns,
    book: Option<PoseBook>,
    /// The samples from the start of the still period in progress (all samples are kept
    /// only while the board is still).
    held: Vec<ImuSample>,
    /// Index of `held[0]` among the samples fed.
    base: usize,
    /// Samples fed.
    fed: usize,
    /// The still period in progress has been told "enough".
    enough_said: bool,
}

impl LiveCapture {
    /// A capture of samples at `rate_hz`.
    #[must_use]
    pub fn new(rate_hz: f64, gravity_mps2: f64) -> Self {
        Self {
            gravity_mps2,
            runs: StillRuns::new(rate_hz, gravity_mps2),
            book: None,
            held: Vec::new(),
            base: 0,
            fed: 0,
            enough_said: false,
        }
    }

    /// Feeds one sample; the progress lines it brings (a pose held, captured, not used).
    pub fn push(&mut self, s: &ImuSample) -> Vec<String> {
        let mut lines = Vec::new();
        let book = self
            .book
            .get_or_insert_with(|| PoseBook::new(self.gravity_mps2, s.t_ns));
        let was_still = self.runs.ongoing().is_some();
        self.held.push(*s);
        self.fed += 1;
        if let Some(run) = self.runs.push(s) {
            let offered = book.offer(&self.held[run.start - self.base..run.end - self.base]);
            lines.extend(describe(&offered, book));
        }
        match self.runs.ongoing() {
            None => {
                self.base = self.fed;
                self.held.clear();
                self.enough_said = false;
            }
            Some(s0) if !was_still => lines.push(holding(&self.held[s0 - self.base], book)),
            Some(s0) => {
                let first = self.held[s0 - self.base].t_ns;
                if !self.enough_said && (s.t_ns - first) as f64 * 1e-9 >= HOLD_S {
                    self.enough_said = true;
                    if book.missing().len() > 1 {
                        lines.push(format!(
                            "  held {HOLD_S} s: enough, turn the board to the next pose"
                        ));
                    }
                }
            }
        }
        lines
    }

    /// Whether the six poses are in: each has a still period that ended, or the last one
    /// missing has been held [`HOLD_S`] (it ends where the samples fed so far end).
    #[must_use]
    pub fn is_complete(&self) -> bool {
        let Some(book) = &self.book else {
            return false;
        };
        if book.is_complete() {
            return true;
        }
        let Some(run) = self.runs.finish() else {
            return false;
        };
        let run = &self.held[run.start - self.base..run.end - self.base];
        let held_s = match (run.first(), run.last()) {
            (Some(a), Some(b)) => (b.t_ns - a.t_ns) as f64 * 1e-9,
            _ => 0.0,
        };
        if held_s < HOLD_S {
            return false;
        }
        let mut trial = book.clone();
        trial.offer(run);
        trial.is_complete()
    }

    /// Ends the capture as a trace of the same samples would end: the still period in
    /// progress is offered as it stands. The pose book (`None` if no sample came) and the
    /// progress lines.
    #[must_use]
    pub fn finish(mut self) -> (Option<PoseBook>, Vec<String>) {
        let mut lines = Vec::new();
        if let (Some(book), Some(run)) = (self.book.as_mut(), self.runs.finish()) {
            let offered = book.offer(&self.held[run.start - self.base..run.end - self.base]);
            lines.extend(describe(&offered, book));
        }
        (self.book, lines)
    }
}

/// "hold the board still with -x up (then ...)", or that all six are in.
fn to_go(book: &PoseBook) -> String {
    let missing = book.missing();
    let next: Vec<String> = GUIDE_ORDER
        .into_iter()
        .filter(|p| missing.contains(p))
        .map(pose_name)
        .collect();
    match next.as_slice() {
        [] => "  all six poses captured".into(),
        [only] => format!("  1 to go: hold the board still with {only}"),
        [first, rest @ ..] => format!(
            "  {} to go: hold the board still with {first} (then {})",
            next.len(),
            rest.join(", ")
        ),
    }
}

/// The line for a still period that has just begun at `s`.
fn holding(s: &ImuSample, book: &PoseBook) -> String {
    let a = Vector3::from(s.accel_mps2);
    let tilt = tilt_deg(&a);
    if tilt > MAX_TILT_DEG || a.norm() < 1e-9 {
        return format!(
            "  still, but {tilt:.0}° off every axis: set the board square on a face or an edge"
        );
    }
    let axis = a.iamax();
    let pose = Pose {
        axis,
        positive: a[axis] > 0.0,
    };
    let again = if book.missing().contains(&pose) {
        ""
    } else {
        " (captured already: a longer hold replaces it)"
    };
    format!("  holding {} …{again}", pose_name(pose))
}

/// The ✓ line of a pose.
fn tick(p: &PoseUse, note: &str) -> String {
    let [x, y, z] = p.mean_mps2;
    format!(
        "✓ {:<6} mean {x:8.4} {y:8.4} {z:8.4} m/s²   tilt {:.1}°   {:.2} s{note}",
        p.pose, p.tilt_deg, p.seconds
    )
}

/// The lines for a still period that ended.
fn describe(offered: &Offered, book: &PoseBook) -> Vec<String> {
    match offered {
        Offered::TooShort(s) if *s < QUIET_BELOW_S => vec![],
        Offered::TooShort(s) => vec![format!(
            "  moved after {s:.1} s: hold each pose still for {MIN_STILL_S} s or more (3-4 s is better)"
        )],
        Offered::OffAxis(u) => vec![format!("  not used: {}", u.reason), to_go(book)],
        Offered::Captured(p) => vec![tick(p, ""), to_go(book)],
        Offered::Longer(p) => vec![tick(p, " (longer: replaces the earlier hold)"), to_go(book)],
        Offered::Shorter(p) => vec![
            format!(
                "  {} again for {:.2} s: the longer hold is kept",
                p.pose, p.seconds
            ),
            to_go(book),
        ],
    }
}

/// `--trace`: the samples as `reckon record` writes them, with a sidecar.
struct LiveTrace<'a> {
    files: TraceFiles<'a>,
    sidecar: Sidecar,
    paths: &'a TracePaths,
}

impl<'a> LiveTrace<'a> {
    /// Creates the files (and, for the simulator, the truth file); the sidecar says
    /// `"status": "recording"` until [`Self::close`].
    fn open(paths: &'a TracePaths, source: &dyn ImuSource) -> anyhow::Result<Self> {
        let files = TraceFiles::create(paths, source.scenario().is_some())?;
        let (scenario, truth) = source
            .scenario()
            .map(|(n, gt)| (n.to_owned(), gt.clone()))
            .unzip();
        let mut sidecar = initial_sidecar(
            paths,
            source.info(),
            scenario.as_deref(),
            Some("reckon calibrate accel --live: the six-position calibration"),
            truth,
        );
        sidecar
            .extra
            .insert("status".into(), Value::String("recording".into()));
        sidecar.write_atomic(&paths.sidecar)?;
        Ok(Self {
            files,
            sidecar,
            paths,
        })
    }

    /// Flushes and closes the files, and says how it ended in the sidecar; the CSV's path.
    fn close(mut self, status: &str, summary: Option<&LoopSummary>) -> anyhow::Result<PathBuf> {
        self.files.finish()?;
        let extra = &mut self.sidecar.extra;
        extra.insert("status".into(), Value::String(status.into()));
        if let Some(summary) = summary {
            extra.insert("sample_count".into(), summary.counters.samples.into());
            extra.insert("duration_s".into(), summary.sensor_time_s.into());
        }
        self.sidecar.write_atomic(&self.paths.sidecar)?;
        Ok(self.paths.csv.clone())
    }
}

/// Runs `reckon calibrate accel --live`.
///
/// # Errors
/// The gravity is not the Earth's; the output or the trace exists (without `--force`); the
/// device is missing or fails; the capture stopped (Ctrl-C, `--duration`) before the six
/// poses were in: the message names those missing, and nothing is written but the trace.
pub fn run(args: &AccelArgs, config: &Config, gravity_mps2: f64) -> anyhow::Result<()> {
    check_gravity(gravity_mps2)?;
    let paths = args.record_trace.as_deref().map(TracePaths::new);
    let out = args.out.clone().unwrap_or_else(|| {
        paths.as_ref().map_or_else(
            || PathBuf::from("accel.accelcal.json"),
            |p| default_out(&p.csv),
        )
    });
    check_out(&out, args.force)?;
    if let Some(p) = &paths {
        p.claim(args.force)?;
    }
    let stop = StopFlag::from_signals()?;
    let mut source = args
        .device
        .open(config, std::io::stderr().is_terminal(), args.duration)?;
    let info = source.info().clone();
    let mut trace = paths
        .as_ref()
        .map(|p| LiveTrace::open(p, source.as_ref()))
        .transpose()?;
    eprintln!(
        "reckon calibrate accel --live: {} at {:.1} Hz. Hold the board still for 3-4 s in each \
         of six poses, in any order: flat, component side up (+z up), then on each edge in turn \
         so that +x, -z, -x, +y and -y point up. Rest it against something square. Ctrl-C stops.",
        info.description, info.odr_hz
    );
    let mut capture = LiveCapture::new(info.odr_hz, gravity_mps2);
    eprintln!("{}", to_go(&PoseBook::new(gravity_mps2, 0)));
    let mut last_flush = Instant::now();
    let result = drive(source.as_mut(), &stop, args.duration, |batch, source| {
        for r in batch.readings {
            if let Some(t) = trace.as_mut() {
                t.files.write(r, source)?;
            }
            for line in capture.push(&r.sample) {
                eprintln!("{line}");
            }
        }
        if let Some(t) = trace.as_mut()
            && last_flush.elapsed() >= FLUSH_INTERVAL
        {
            t.files.flush()?;
            last_flush = Instant::now();
        }
        Ok(if capture.is_complete() {
            Flow::Stop
        } else {
            Flow::Continue
        })
    });
    let (book, lines) = capture.finish();
    for line in lines {
        eprintln!("{line}");
    }
    let written = match trace {
        Some(t) => {
            let status = match &result {
                Ok(_) if book.as_ref().is_some_and(PoseBook::is_complete) => "complete",
                Ok(_) => "incomplete",
                Err(_) => "failed",
            };
            Some(t.close(status, result.as_ref().ok())?)
        }
        None => None,
    };
    let summary = result?;
    eprintln!("reckon calibrate accel --live: {summary}");
    let label = info.description.clone();
    let book = book.unwrap_or_else(|| PoseBook::new(gravity_mps2, 0));
    if !book.is_complete() {
        let why = match summary.reason {
            StopReason::Signal => "stopped by Ctrl-C".to_owned(),
            StopReason::Duration => format!("--duration reached ({:.1} s)", summary.sensor_time_s),
            StopReason::Consumer => "ended".to_owned(),
            StopReason::SourceEnded => "the scenario ended".to_owned(),
        };
        let kept = written.as_ref().map_or_else(
            || "nothing written".to_owned(),
            |csv| format!("nothing written but the trace {}", csv.display()),
        );
        bail!(
            "{label}: {why} before the six poses were in ({kept}): {}",
            missing_message(&book)
        );
    }
    let file = solve(book, &label, Source::Live(label.clone(), written))?;
    write(&file, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `seconds` of samples at 200 Hz from `t0_s`, reading `accel` (still) or turning.
    fn hold(t0_s: f64, seconds: f64, accel: [f64; 3], gyro: [f64; 3]) -> Vec<ImuSample> {
        (0..(seconds * 200.0) as i64)
            .map(|i| {
                let t_ns = ((t0_s + i as f64 / 200.0) * 1e9) as i64;
                ImuSample::new(t_ns, gyro, accel)
            })
            .collect()
    }

    #[test]
    fn the_last_pose_held_long_enough_ends_the_capture_and_the_rest_is_guided() {
        const G: f64 = 9.80665;
        let mut samples = Vec::new();
        let mut t = 0.0;
        let turn = [0.0, 1.0, 0.0];
        for (axis, sign) in [
            (2, 1.0),
            (0, 1.0),
            (2, -1.0),
            (0, -1.0),
            (1, 1.0),
            (1, -1.0),
        ] {
            let mut a = [0.0; 3];
            a[axis] = sign * G;
            let secs = if axis == 1 && sign < 0.0 { 6.0 } else { 2.0 };
            samples.extend(hold(t, secs, a, [0.0; 3]));
            t += secs;
            samples.extend(hold(t, 0.5, [0.0, 0.0, G], turn));
            t += 0.5;
        }
        let mut live = LiveCapture::new(200.0, G);
        let mut lines = Vec::new();
        let mut ended_at = None;
        for (i, s) in samples.iter().enumerate() {
            lines.extend(live.push(s));
            if live.is_complete() {
                ended_at = Some(i);
                break;
            }
        }
        let text = lines.join("\n");
        assert_eq!(text.matches('✓').count(), 5, "{text}");
        assert!(text.contains("holding +z up"), "{text}");
        assert!(
            text.contains(
                "5 to go: hold the board still with +x up (then -z up, -x up, +y up, -y up)"
            ),
            "{text}"
        );
        assert!(
            text.contains("1 to go: hold the board still with -y up"),
            "{text}"
        );
        // The -y hold starts at 12.5 s; the detector calls it still once its window (64
        // samples, 0.32 s at 200 Hz) is, at 12.815 s; held 5 s from there ends the capture.
        let end_s = samples[ended_at.unwrap()].t_s();
        assert!(
            (end_s - (12.5 + 63.0 / 200.0 + HOLD_S)).abs() < 0.006,
            "{end_s}"
        );
        let (book, last) = live.finish();
        assert!(book.unwrap().is_complete());
        assert!(last.join("").contains("✓ -y up"), "{last:?}");
    }
}
