//! The lab's motions as named scenarios, and free-form scenarios from a segment file.
//!
//! [`list`] names every scenario with a one-line description (what `reckon sim --list`
//! prints); [`build`] turns a name and [`Options`] into a [`Trajectory`] with a
//! [`GroundTruth`] summary for the trace's sidecar.
//!
//! ```
//! use host_sim::scenario::{self, Options, Speed};
//!
//! let s = scenario::build("there-and-back", &Options { speed: Speed::Fast, ..Options::default() })
//!     .unwrap();
//! assert_eq!(s.truth.path.as_deref(), Some("there_and_back"));
//! assert_eq!(s.truth.distance_m, Some(1.8288));
//! assert!(s.trajectory.state(s.trajectory.duration_s()).position_m.norm() < 1e-12);
//! ```
//!
//! # Segment files
//!
//! A free-form scenario is a text file, one segment per line, `#` starts a comment:
//!
//! ```text
//! start 0 0 0 attitude 0 0 0   # optional first line: position m (ENU), roll pitch yaw deg
//! hold 2                       # stay still 2 s
//! move 1.8288 0 0 in 7         # straight line to the point (m, ENU) in 7 s
//! rotate 0 45 0 in 2           # turn to the attitude roll pitch yaw (deg, ZYX) in 2 s
//! move 0 0 0 rotate 0 0 90 in 6 ramp 1.5   # both at once; ramps of 1.5 s (default T/4)
//! ```

use std::f64::consts::PI;
use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use crate::motion::{Trajectory, TrajectoryBuilder, Wobble};
use crate::trace::GroundTruth;

/// One foot, m.
pub const FOOT_M: f64 = 0.3048;
/// Six feet, m (the lab's leg length).
pub const SIX_FEET_M: f64 = 1.8288;

/// Body axes `mag-sweep` turns about, in order: x, y, z and three diagonals, so the field's
/// direction in the body frame traces six great circles, enough for an ellipsoid fit.
const MAG_SWEEP_AXES: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 1.0],
    [1.0, 0.0, -1.0],
];

/// Turn rate of `mag-sweep`, rad/s (90 °/s, whatever `--speed`: a calibration sweep by hand).
const MAG_SWEEP_RATE_RAD_S: f64 = PI / 2.0;

/// Attitudes `six-position` holds, in order (roll, pitch, yaw, degrees; ZYX): +z up
/// (level), +x up, −z up, −x up, +y up, −y up: each one body axis pointing up or down. The
/// turns between are 90°, except −x up to +y up (120°) and the flip to −y up (180°).
const SIX_POSITION_POSES_DEG: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [0.0, -90.0, 0.0],
    [0.0, 180.0, 0.0],
    [0.0, 90.0, 0.0],
    [90.0, 0.0, 0.0],
    [-90.0, 0.0, 0.0],
];

/// Time `six-position` takes to turn from one pose to the next, s (raised-cosine ramps of a
/// quarter of it: a 90° turn peaks at 48 °/s, the 180° flip at 96 °/s).
const SIX_POSITION_TURN_S: f64 = 2.5;

/// How fast the board is moved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Speed {
    /// Walking pace: translation peaks at 0.3 m/s (about 7 s per 6 ft leg), turns at 30 °/s.
    #[default]
    Slow,
    /// Brisk: translation peaks at 1 m/s (about 2.6 s per 6 ft leg), turns at 90 °/s.
    Fast,
}

impl Speed {
    /// Peak translation speed, m/s, and ramp time, s (peak accel = 2·v/T_r: 0.6 or 2.5 m/s²).
    #[must_use]
    pub fn translation(self) -> (f64, f64) {
        match self {
            Self::Slow => (0.3, 1.0),
            Self::Fast => (1.0, 0.8),
        }
    }

    /// Peak turn rate, rad/s, and ramp time, s.
    #[must_use]
    pub fn rotation(self) -> (f64, f64) {
        match self {
            Self::Slow => (30f64.to_radians(), 1.5),
            Self::Fast => (90f64.to_radians(), 0.75),
        }
    }

    /// `slow` or `fast`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Slow => "slow",
            Self::Fast => "fast",
        }
    }
}

impl std::str::FromStr for Speed {
    type Err = UnknownSpeed;
    fn from_str(s: &str) -> Result<Self, UnknownSpeed> {
        match s {
            "slow" => Ok(Self::Slow),
            "fast" => Ok(Self::Fast),
            _ => Err(UnknownSpeed { name: s.to_owned() }),
        }
    }
}

/// A speed name other than `slow` and `fast` ([`Speed`]'s `FromStr`).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct UnknownSpeed {
    /// The name given.
    pub name: String,
}

impl fmt::Display for UnknownSpeed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown speed {:?}: expected `slow` or `fast`",
            self.name
        )
    }
}

impl std::error::Error for UnknownSpeed {}

/// The longest simulation, s (24 h): eight times the longest the project runs (a 3-hour
/// Allan capture). A simulation holds every sample in memory before writing, so a longer
/// one (`hold 1e308`) would grow until the machine runs out of memory; it is refused first.
pub const MAX_DURATION_S: f64 = 24.0 * 3600.0;

/// Options common to the scenarios; each scenario uses the ones that apply to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Total duration, s. For `stationary` and `rotate-in-place` the length of the run
    /// (defaults 60 s and the turn plus holds); for the others a final hold pads the
    /// scenario to this length (an error if shorter than the motion itself).
    pub duration_s: Option<f64>,
    /// How fast the board is moved.
    pub speed: Speed,
    /// Repetitions: back-and-forths for `rounds` (default 5), laps for `figure-eight`
    /// (default 1), turns for `rotate-in-place` (default 1).
    pub rounds: Option<u32>,
    /// Leg length, m, for `there-and-back` (default 6 ft), `rounds` (1 ft) and `square`
    /// (6 ft side).
    pub distance_m: Option<f64>,
    /// Hold at the start and end, s (default 2 s; `tilt-steps` also holds this long
    /// between steps, default 3 s there; `six-position` holds each pose this long, default
    /// 4 s).
    pub hold_s: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            duration_s: None,
            speed: Speed::Slow,
            rounds: None,
            distance_m: None,
            hold_s: None,
        }
    }
}

/// A named scenario and what it does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Info {
    /// The name `reckon sim` takes.
    pub name: &'static str,
    /// One line.
    pub description: &'static str,
}

/// Every named scenario, in the order `reckon sim --list` shows them.
#[must_use]
pub fn list() -> &'static [Info] {
    const LIST: &[Info] = &[
        Info {
            name: "stationary",
            description: "lying flat and still (default 60 s; --duration any length)",
        },
        Info {
            name: "tilt-steps",
            description: "0 -> 45 -> 90 -> 0 deg about x, then about y, holding 3 s between (the lab's Part I)",
        },
        Info {
            name: "there-and-back",
            description: "6 ft (1.8288 m) along x, stop 2 s, back; --speed slow (0.3 m/s, ~7 s a leg) or fast (1 m/s, ~2.6 s)",
        },
        Info {
            name: "rounds",
            description: "1 ft back and forth along x --rounds N times (default 5), pausing 0.5 s at each end",
        },
        Info {
            name: "square",
            description: "6 ft x 6 ft square in the x-y plane, stopping 2 s at each corner (the lab's Part III)",
        },
        Info {
            name: "figure-eight",
            description: "a 6 ft x 3 ft figure-eight in the x-y plane, --rounds laps (default 1), no stops",
        },
        Info {
            name: "rotate-in-place",
            description: "a slow 360 deg yaw turn on the spot (--rounds turns; --speed fast for 90 deg/s)",
        },
        Info {
            name: "mag-sweep",
            description: "full turns about x, y, z and three diagonals at 90 deg/s, holding 1 s between: a magnetometer calibration sweep (reckon calibrate mag)",
        },
        Info {
            name: "six-position",
            description: "each body axis up then down (+z, +x, -z, -x, +y, -y), held 4 s, 2.5 s turns between, back to level: an accelerometer calibration (reckon calibrate accel)",
        },
        Info {
            name: "FILE",
            description: "any other name is read as a segment file (start / hold / move / rotate lines; `wobble` shakes a move)",
        },
    ];
    LIST
}

/// A built scenario: the trajectory and what the sidecar says about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name (a named scenario, or the segment file's stem).
    pub name: String,
    /// The motion.
    pub trajectory: Trajectory,
    /// The sidecar's ground-truth summary.
    pub truth: GroundTruth,
}

/// Why a scenario could not be built.
///
/// The messages name no flag of a binary: a command that takes the duration from a flag
/// says so itself.
#[derive(Debug)]
#[non_exhaustive]
pub enum ScenarioError {
    /// [`Options::duration_s`] is negative or not finite, s.
    InvalidDuration(f64),
    /// [`Options::duration_s`] is longer than [`MAX_DURATION_S`], s.
    DurationTooLong(f64),
    /// The scenario lasts longer than [`Options::duration_s`].
    LongerThanDuration {
        /// The scenario's name.
        name: String,
        /// How long it lasts, s.
        lasts_s: f64,
        /// The duration asked for, s.
        duration_s: f64,
    },
    /// The name is not a named scenario, and no segment file of that name can be read.
    UnknownName {
        /// The name, read as a path.
        path: PathBuf,
        /// Why the file cannot be read.
        error: io::Error,
    },
    /// A segment file has a bad line.
    Segments {
        /// The segment file.
        path: PathBuf,
        /// The line and what is wrong with it.
        error: SegmentError,
    },
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidDuration(d) => write!(f, "duration {d} must be >= 0 s"),
            Self::DurationTooLong(d) => write!(
                f,
                "duration {d:e} s is longer than a simulation may last ({MAX_DURATION_S} s = 24 h)"
            ),
            Self::LongerThanDuration {
                name,
                lasts_s,
                duration_s,
            } => write!(
                f,
                "scenario {name} lasts {lasts_s:.1} s, longer than the {duration_s} s duration \
                 asked for"
            ),
            Self::UnknownName { path, error } => {
                let names: Vec<&str> = list()
                    .iter()
                    .map(|i| i.name)
                    .filter(|n| *n != "FILE")
                    .collect();
                write!(
                    f,
                    "{}: not a named scenario ({}) and not a readable segment file: {error}",
                    path.display(),
                    names.join(", ")
                )
            }
            Self::Segments { path, error } => {
                write!(f, "{}:{}: {}", path.display(), error.line, error.message)
            }
        }
    }
}

/// The message already carries the I/O or segment error's text, so there is no separate
/// `source()`: `{:#}` chains (anyhow) would print it twice.
impl std::error::Error for ScenarioError {}

/// A bad line of a segment file ([`parse_segments`]).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct SegmentError {
    /// The 1-based line (the last one for a file without segments).
    pub line: usize,
    /// What is wrong with it, e.g. `hold duration (s): "x" is not a number`.
    pub message: String,
}

impl SegmentError {
    fn new(line: usize, message: String) -> Self {
        Self { line, message }
    }
}

impl fmt::Display for SegmentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for SegmentError {}

fn truth(path: &str, distance_m: Option<f64>, t: &Trajectory) -> GroundTruth {
    let end = t.state(t.duration_s());
    let start = t.state(0.0);
    GroundTruth {
        path: Some(path.to_owned()),
        distance_m,
        returns_to_start: Some((end.position_m - start.position_m).norm() < 1e-9),
        distance_travelled_m: Some(t.path_length_m()),
        tilt_deg: None,
        confidence: Some("simulated".into()),
        extra: serde_json::Map::new(),
    }
}

fn pad(b: TrajectoryBuilder, opts: &Options, name: &str) -> Result<Trajectory, ScenarioError> {
    match opts.duration_s {
        Some(d) if d + 1e-9 < b.duration_s() => Err(ScenarioError::LongerThanDuration {
            name: name.to_owned(),
            lasts_s: b.duration_s(),
            duration_s: d,
        }),
        Some(d) => {
            let rest = d - b.duration_s();
            Ok(b.hold(rest).build())
        }
        None => Ok(b.build()),
    }
}

/// Builds a named scenario, or reads `name` as a segment file if it is not one.
///
/// # Errors
/// Unknown name that is not a readable segment file, a bad option, or a segment file
/// error (naming file and line).
#[expect(clippy::too_many_lines, reason = "one short arm per named scenario")]
pub fn build(name: &str, opts: &Options) -> Result<Scenario, ScenarioError> {
    if let Some(d) = opts.duration_s
        && !(d.is_finite() && d >= 0.0)
    {
        return Err(ScenarioError::InvalidDuration(d));
    }
    if let Some(d) = opts.duration_s
        && d > MAX_DURATION_S
    {
        return Err(ScenarioError::DurationTooLong(d));
    }
    let hold = opts.hold_s.unwrap_or(2.0);
    let (v, vr) = opts.speed.translation();
    let (w, wr) = opts.speed.rotation();
    let b = Trajectory::builder();
    let x = Vector3::x();
    let y = Vector3::y();
    let (path, distance, traj) = match name {
        "stationary" => {
            let t = b.hold(opts.duration_s.unwrap_or(60.0)).build();
            ("stationary", Some(0.0), t)
        }
        "tilt-steps" => {
            let hold = opts.hold_s.unwrap_or(3.0);
            let mut b = b.hold(hold);
            for axis in [x, y] {
                for step in [45.0f64, 45.0, -90.0] {
                    b = b.rotate_at(axis, step.to_radians(), w, wr).hold(hold);
                }
            }
            ("tilt", None, pad(b, opts, name)?)
        }
        "there-and-back" => {
            let d = opts.distance_m.unwrap_or(SIX_FEET_M);
            let b = b
                .hold(hold)
                .move_by_at(x * d, v, vr)
                .hold(2.0)
                .move_by_at(-x * d, v, vr)
                .hold(hold);
            ("there_and_back", Some(d), pad(b, opts, name)?)
        }
        "rounds" => {
            let d = opts.distance_m.unwrap_or(FOOT_M);
            let mut b = b.hold(hold);
            for _ in 0..opts.rounds.unwrap_or(5) {
                b = b
                    .move_by_at(x * d, v, vr)
                    .hold(0.5)
                    .move_by_at(-x * d, v, vr)
                    .hold(0.5);
            }
            let b = b.hold((hold - 0.5).max(0.0));
            ("repeated_there_and_back", Some(d), pad(b, opts, name)?)
        }
        "square" => {
            let d = opts.distance_m.unwrap_or(SIX_FEET_M);
            let mut b = b.hold(hold);
            for dir in [x, y, -x, -y] {
                b = b.move_by_at(dir * d, v, vr).hold(2.0);
            }
            let b = b.hold((hold - 2.0).max(0.0));
            ("square", Some(d), pad(b, opts, name)?)
        }
        "figure-eight" => {
            let laps = opts.rounds.unwrap_or(1).max(1);
            // Speed at the crossing is φ'·√(A² + B²); pick φ' for the requested peak speed.
            let (a, wdt) = (3.0 * FOOT_M, 3.0 * FOOT_M);
            let rate = v / a.hypot(wdt);
            let angle = 2.0 * PI * f64::from(laps);
            let ramp = 2.0 * vr;
            let dur = angle / rate + ramp;
            let b = b
                .hold(hold)
                .figure_eight(a, wdt, laps, dur, ramp)
                .hold(hold);
            ("figure_eight", Some(2.0 * a), pad(b, opts, name)?)
        }
        "rotate-in-place" => {
            let turns = opts.rounds.unwrap_or(1).max(1);
            let mut b = b
                .hold(hold)
                .rotate_at(Vector3::z(), 2.0 * PI * f64::from(turns), w, wr);
            let left = opts.duration_s.map(|d| d - b.duration_s());
            b = b.hold(left.unwrap_or(hold).max(hold));
            let t = pad(
                b,
                &Options {
                    duration_s: None,
                    ..opts.clone()
                },
                name,
            )?;
            ("rotate_in_place", Some(0.0), t)
        }
        "mag-sweep" => ("mag_sweep", Some(0.0), pad(mag_sweep(b, hold), opts, name)?),
        "six-position" => ("six_position", Some(0.0), six_position(b, opts)?),
        _ => return from_file(Path::new(name), opts),
    };
    let mut gt = truth(path, distance, &traj);
    if path == "tilt" {
        // `tilt_deg` is the final tilt (what a tilt recording is scored against), not the
        // largest: tilt-steps goes up to 90° but ends level.
        let up = traj.state(traj.duration_s()).q_nb * Vector3::z();
        gt.tilt_deg = Some(up.xy().norm().atan2(up.z).to_degrees());
    }
    Ok(Scenario {
        name: name.to_owned(),
        trajectory: traj,
        truth: gt,
    })
}

/// `mag-sweep`: a full turn about each of [`MAG_SWEEP_AXES`], holding 1 s between, with
/// `hold_s` at the start and the end.
fn mag_sweep(mut b: TrajectoryBuilder, hold_s: f64) -> TrajectoryBuilder {
    b = b.hold(hold_s);
    for (i, axis) in MAG_SWEEP_AXES.iter().enumerate() {
        if i > 0 {
            b = b.hold(1.0);
        }
        b = b.rotate_at(Vector3::from(*axis), 2.0 * PI, MAG_SWEEP_RATE_RAD_S, 0.5);
    }
    b.hold(hold_s)
}

/// `six-position`: holds `opts.hold_s` (default 4 s) at each of [`SIX_POSITION_POSES_DEG`],
/// turning on the spot between them, then turns back to level and holds 2 s.
fn six_position(mut b: TrajectoryBuilder, opts: &Options) -> Result<Trajectory, ScenarioError> {
    let hold_s = opts.hold_s.unwrap_or(4.0);
    let turn = |b: TrajectoryBuilder, [r, p, y]: [f64; 3]| {
        let to = b.position_m();
        let ramp = SIX_POSITION_TURN_S / 4.0;
        b.move_and_rotate_to(to, euler_deg(r, p, y), SIX_POSITION_TURN_S, ramp)
    };
    for (i, pose) in SIX_POSITION_POSES_DEG.into_iter().enumerate() {
        if i > 0 {
            b = turn(b, pose);
        }
        b = b.hold(hold_s);
    }
    pad(turn(b, [0.0; 3]).hold(2.0), opts, "six-position")
}

fn from_file(path: &Path, opts: &Options) -> Result<Scenario, ScenarioError> {
    let text = crate::trace::read_text(path).map_err(|error| ScenarioError::UnknownName {
        path: path.to_path_buf(),
        error,
    })?;
    let b = parse_segments(&text).map_err(|error| ScenarioError::Segments {
        path: path.to_path_buf(),
        error,
    })?;
    let name = path
        .file_stem()
        .map_or_else(|| "segments".into(), |s| s.to_string_lossy().into_owned());
    let traj = pad(b, opts, &name)?;
    let gt = truth("segments", None, &traj);
    Ok(Scenario {
        name,
        trajectory: traj,
        truth: gt,
    })
}

fn euler_deg(r: f64, p: f64, y: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(r.to_radians(), p.to_radians(), y.to_radians())
}

/// Parses a segment file's text into a builder. Errors carry the 1-based line.
///
/// # Errors
/// A line that is not `start`, `hold`, `move` or `rotate` with the right numbers.
pub fn parse_segments(text: &str) -> Result<TrajectoryBuilder, SegmentError> {
    let mut b = Trajectory::builder();
    let mut any = false;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let err = |m: String| SegmentError::new(line_no, m);
        let num = |w: Option<&&str>, what: &str| -> Result<f64, SegmentError> {
            parse_num(w.copied(), what).map_err(err)
        };
        let three = |at: usize, what: &str| -> Result<[f64; 3], SegmentError> {
            Ok([
                num(words.get(at), what)?,
                num(words.get(at + 1), what)?,
                num(words.get(at + 2), what)?,
            ])
        };
        match words[0] {
            "start" => {
                if any {
                    return Err(err("`start` must come before every other segment".into()));
                }
                let p = three(1, "start position (m)")?;
                let mut q = UnitQuaternion::identity();
                if let Some(&kw) = words.get(4) {
                    if kw != "attitude" {
                        return Err(err(format!("expected `attitude`, found {kw:?}")));
                    }
                    let e = three(5, "start attitude (deg)")?;
                    q = euler_deg(e[0], e[1], e[2]);
                }
                b = TrajectoryBuilder::new(Vector3::from(p), q);
            }
            "hold" => {
                let d = num(words.get(1), "hold duration (s)")?;
                if d < 0.0 {
                    return Err(err(format!("hold duration {d} s is negative")));
                }
                b = b.hold(d);
            }
            "move" | "rotate" => b = parse_motion(b, &words, line_no)?,
            other => {
                return Err(err(format!(
                    "unknown segment {other:?}: expected start, hold, move or rotate"
                )));
            }
        }
        if b.duration_s() > MAX_DURATION_S {
            return Err(err(format!(
                "the segments last {:e} s up to here, longer than a simulation may last \
                 ({MAX_DURATION_S} s = 24 h)",
                b.duration_s()
            )));
        }
        any = true;
    }
    if b.duration_s() <= 0.0 {
        return Err(SegmentError::new(
            text.lines().count().max(1),
            "no segments".into(),
        ));
    }
    Ok(b)
}

/// A `move`/`rotate` line: targets, `in SECONDS`, optional `ramp SECONDS` and
/// `wobble DEG HZ X Y Z`.
fn parse_motion(
    b: TrajectoryBuilder,
    words: &[&str],
    line_no: usize,
) -> Result<TrajectoryBuilder, SegmentError> {
    let err = |m: String| SegmentError::new(line_no, m);
    let num = |at: usize, what: &str| -> Result<f64, SegmentError> {
        parse_num(words.get(at).copied(), what).map_err(err)
    };
    let three = |at: usize, what: &str| -> Result<[f64; 3], SegmentError> {
        Ok([num(at, what)?, num(at + 1, what)?, num(at + 2, what)?])
    };
    let mut target_p = b.position_m();
    let mut target_q = b.attitude();
    let mut duration = None;
    let mut ramp = None;
    let mut wobble = None;
    let mut k = 0;
    while k < words.len() {
        match words[k] {
            "move" => {
                target_p = Vector3::from(three(k + 1, "move target (m)")?);
                k += 4;
            }
            "rotate" => {
                let e = three(k + 1, "rotate attitude (deg)")?;
                target_q = euler_deg(e[0], e[1], e[2]);
                k += 4;
            }
            "in" => {
                duration = Some(num(k + 1, "duration (s)")?);
                k += 2;
            }
            "ramp" => {
                ramp = Some(num(k + 1, "ramp (s)")?);
                k += 2;
            }
            "wobble" => {
                let amplitude_deg = num(k + 1, "wobble amplitude (deg)")?;
                let freq_hz = num(k + 2, "wobble frequency (Hz)")?;
                let axis = Vector3::from(three(k + 3, "wobble axis (body x y z)")?);
                if freq_hz <= 0.0 {
                    return Err(err(format!(
                        "wobble frequency {freq_hz} Hz must be positive"
                    )));
                }
                if axis.norm() == 0.0 {
                    return Err(err("wobble axis 0 0 0 has no direction".into()));
                }
                wobble = Some(Wobble {
                    axis_b: axis,
                    amplitude_rad: amplitude_deg.to_radians(),
                    freq_hz,
                });
                k += 6;
            }
            other => return Err(err(format!("unexpected {other:?}"))),
        }
    }
    let d = duration.ok_or_else(|| err("missing `in SECONDS`".into()))?;
    if d <= 0.0 {
        return Err(err(format!("duration {d} s must be positive")));
    }
    let r = ramp.unwrap_or(d / 4.0);
    if r <= 0.0 || r > d / 2.0 {
        return Err(err(format!("ramp {r} s must be in (0, {}] s", d / 2.0)));
    }
    let b = b.move_and_rotate_to(target_p, target_q, d, r);
    Ok(match wobble {
        Some(w) => b.wobble(w),
        None => b,
    })
}

fn parse_num(w: Option<&str>, what: &str) -> Result<f64, String> {
    let w = w.ok_or_else(|| format!("missing {what}"))?;
    let v: f64 = w
        .parse()
        .map_err(|_| format!("{what}: {w:?} is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what}: {w:?} is not finite"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_scenario_builds_and_stays_human() {
        for info in list().iter().filter(|i| i.name != "FILE") {
            for speed in [Speed::Slow, Speed::Fast] {
                let s = build(
                    info.name,
                    &Options {
                        speed,
                        ..Options::default()
                    },
                )
                .unwrap();
                let t = &s.trajectory;
                assert!(t.duration_s() > 5.0, "{}", info.name);
                let n = (t.duration_s() * 200.0) as usize;
                let max_a = (0..n)
                    .map(|k| t.state(k as f64 / 200.0).accel_mps2.norm())
                    .fold(0.0, f64::max);
                assert!(max_a <= 0.3 * 9.80665, "{}: {max_a} m/s²", info.name);
                assert_eq!(s.truth.confidence.as_deref(), Some("simulated"));
            }
        }
    }

    /// The largest angle, rad, from any direction to the nearest direction the Earth's
    /// field (61° inclination) takes in the body frame during `name`, sampled at 100 Hz.
    fn field_coverage_gap_rad(name: &str) -> f64 {
        let t = build(name, &Options::default()).unwrap().trajectory;
        let field = Vector3::new(0.0, 61f64.to_radians().cos(), -61f64.to_radians().sin());
        let seen: Vec<Vector3<f64>> = (0..(t.duration_s() * 100.0) as usize)
            .map(|k| {
                t.state(k as f64 / 100.0)
                    .q_nb
                    .inverse_transform_vector(&field)
            })
            .collect();
        // 500 directions spread evenly over the sphere (a Fibonacci lattice).
        (0..500)
            .map(|i| {
                let z = 1.0 - (2.0 * f64::from(i) + 1.0) / 500.0;
                let phi = f64::from(i) * PI * (3.0 - 5f64.sqrt());
                let r = (1.0 - z * z).sqrt();
                let u = Vector3::new(r * phi.cos(), r * phi.sin(), z);
                seen.iter().map(|d| d.angle(&u)).fold(PI, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn mag_sweep_turns_the_field_through_every_direction() {
        let s = build("mag-sweep", &Options::default()).unwrap();
        let t = &s.trajectory;
        assert!((t.duration_s() - 36.0).abs() < 1e-9, "{}", t.duration_s());
        assert!(t.state(t.duration_s()).q_nb.angle() < 1e-9, "ends level");
        // Every direction within 40° of one the field took (a turn about one axis leaves
        // half the sphere uncovered).
        let gap = field_coverage_gap_rad("mag-sweep").to_degrees();
        let flat = field_coverage_gap_rad("rotate-in-place").to_degrees();
        eprintln!("largest gap: mag-sweep {gap:.1}°, rotate-in-place {flat:.1}°");
        assert!(gap < 40.0, "{gap}°");
        assert!(flat > 90.0, "{flat}°");
    }

    #[test]
    fn six_position_holds_each_axis_up_and_down() {
        let t = build("six-position", &Options::default())
            .unwrap()
            .trajectory;
        assert!((t.duration_s() - 41.0).abs() < 1e-9, "{}", t.duration_s());
        assert!(t.state(0.0).q_nb.angle() < 1e-12, "starts level");
        assert!(t.state(t.duration_s()).q_nb.angle() < 1e-9, "ends level");
        // Seconds of rest with each body axis (+x, −x, +y, −y, +z, −z) up, and the largest
        // angle of "up" from that axis while at rest.
        let (mut held_s, mut worst_rad, mut peak_rad_s) = ([0.0_f64; 6], 0.0_f64, 0.0_f64);
        let dt = 0.01;
        for k in 0..(t.duration_s() / dt) as usize {
            let s = t.state(k as f64 * dt);
            peak_rad_s = peak_rad_s.max(s.gyro_rad_s.norm());
            assert!(s.velocity_mps.norm() < 1e-12, "turns on the spot");
            if s.gyro_rad_s.norm() > 0.0 {
                continue;
            }
            let up = s.q_nb.inverse_transform_vector(&Vector3::z());
            let axis = up.iamax();
            held_s[2 * axis + usize::from(up[axis] < 0.0)] += dt;
            worst_rad = worst_rad.max(up.angle(&(Vector3::ith(axis, 1.0) * up[axis].signum())));
        }
        eprintln!("six-position: held {held_s:.2?} s; peak rate {peak_rad_s:.2} rad/s");
        assert!(worst_rad < 1e-9, "{worst_rad} rad off an axis");
        // +z up at the start (4 s) and again at the end (2 s).
        let want = [4.0, 4.0, 4.0, 4.0, 6.0, 4.0];
        for (h, w) in held_s.iter().zip(want) {
            assert!((h - w).abs() < 0.05, "{held_s:?}");
        }
        assert!(peak_rad_s < 2.0, "{peak_rad_s} rad/s: by hand");
        let longer = Options {
            hold_s: Some(6.0),
            ..Options::default()
        };
        assert_eq!(
            build("six-position", &longer)
                .unwrap()
                .trajectory
                .duration_s(),
            53.0
        );
    }

    #[test]
    fn there_and_back_legs_match_the_issue() {
        let slow = build("there-and-back", &Options::default()).unwrap();
        let fast = build(
            "there-and-back",
            &Options {
                speed: Speed::Fast,
                ..Options::default()
            },
        )
        .unwrap();
        // 2 s + leg + 2 s + leg + 2 s.
        let leg_slow = (slow.trajectory.duration_s() - 6.0) / 2.0;
        let leg_fast = (fast.trajectory.duration_s() - 6.0) / 2.0;
        assert!((6.5..7.5).contains(&leg_slow), "{leg_slow}");
        assert!((2.3..2.8).contains(&leg_fast), "{leg_fast}");
        let peak = |s: &Scenario| {
            (0..4000)
                .map(|k| s.trajectory.state(k as f64 * 0.01).velocity_mps.norm())
                .fold(0.0, f64::max)
        };
        assert!((peak(&slow) - 0.3).abs() < 1e-9);
        assert!((peak(&fast) - 1.0).abs() < 1e-9);
        let mid = slow.trajectory.state(2.0 + leg_slow + 1.0);
        assert!((mid.position_m.x - 1.8288).abs() < 1e-12);
        assert_eq!(slow.truth.returns_to_start, Some(true));
        assert!((slow.truth.distance_travelled_m.unwrap() - 2.0 * 1.8288).abs() < 1e-12);
    }

    /// The stated tilt is where the scenario ends (level), not the 90° it passes through.
    #[test]
    fn tilt_steps_state_their_final_tilt() {
        let s = build("tilt-steps", &Options::default()).unwrap();
        let tilt = s.truth.tilt_deg.unwrap();
        assert!(tilt.abs() < 1e-6, "{tilt}");
    }

    #[test]
    fn tilt_steps_reach_45_and_90_degrees() {
        let s = build("tilt-steps", &Options::default()).unwrap();
        let t = &s.trajectory;
        let mut rolls = vec![];
        let mut k = 0.0;
        while k < t.duration_s() {
            let st = t.state(k);
            if st.gyro_rad_s.norm() == 0.0 {
                let (r, p, _) = st.q_nb.euler_angles();
                rolls.push((r.to_degrees().round(), p.to_degrees().round()));
            }
            k += 0.5;
        }
        rolls.dedup();
        assert_eq!(
            rolls,
            vec![
                (0.0, 0.0),
                (45.0, 0.0),
                (90.0, 0.0),
                (0.0, 0.0),
                (0.0, 45.0),
                (0.0, 90.0),
                (0.0, 0.0)
            ]
        );
    }

    #[test]
    fn duration_pads_or_complains() {
        let o = Options {
            duration_s: Some(100.0),
            ..Options::default()
        };
        assert_eq!(build("square", &o).unwrap().trajectory.duration_s(), 100.0);
        let o = Options {
            duration_s: Some(3.0),
            ..Options::default()
        };
        let e = build("square", &o).unwrap_err();
        assert_eq!(
            e.to_string(),
            "scenario square lasts 38.4 s, longer than the 3 s duration asked for"
        );
        assert_eq!(
            build("stationary", &o).unwrap().trajectory.duration_s(),
            3.0
        );
    }

    #[test]
    fn segment_files_parse_and_errors_name_the_line() {
        let b = parse_segments(
            "# demo\nstart 1 2 0 attitude 0 0 90\nhold 1\nmove 2 2 0 in 4\nrotate 0 0 0 in 2 ramp 0.5\n",
        )
        .unwrap();
        let t = b.build();
        assert_eq!(t.duration_s(), 7.0);
        let end = t.state(7.0);
        assert!((end.position_m - Vector3::new(2.0, 2.0, 0.0)).norm() < 1e-12);
        assert!(end.q_nb.angle() < 1e-12);
        assert_eq!(t.state(0.0).position_m, Vector3::new(1.0, 2.0, 0.0));

        let e = parse_segments("hold 1\nmove 1 0 in 3\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(
            e.message.contains("not a number") || e.message.contains("missing"),
            "{e}"
        );
        let e = parse_segments("hold 1\n\njump 3\n").unwrap_err();
        assert_eq!(
            e,
            SegmentError::new(
                3,
                "unknown segment \"jump\": expected start, hold, move or rotate".into()
            )
        );
        let e = parse_segments("move 1 0 0\n").unwrap_err();
        assert!(e.message.contains("missing `in SECONDS`"));

        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("walk.txt");
        std::fs::write(&p, "hold 1\nhold x\n").unwrap();
        let e = build(p.to_str().unwrap(), &Options::default()).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("walk.txt:2: hold duration (s): \"x\" is not a number"),
            "{e}"
        );
        std::fs::write(&p, "\u{feff}hold 1\n").unwrap();
        assert!(build(p.to_str().unwrap(), &Options::default()).is_ok());
        let e = build("no-such-scenario", &Options::default()).unwrap_err();
        assert!(e.to_string().contains("not a named scenario"), "{e}");
    }

    /// Comments and blank lines count: the number is the line an editor shows.
    #[test]
    fn a_bad_segment_line_is_named_by_its_number_and_says_what_is_wrong() {
        let text = "# a walk\nhold 1\n\nmove 1 0 0 in 2 ramp 3   # too long a ramp\nhold 1\n";
        let e = parse_segments(text).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        assert!(
            e.message.contains("ramp 3 s") && e.message.contains("(0, 1]"),
            "{e}"
        );
        assert_eq!(e.to_string(), format!("line 4: {}", e.message));

        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("walk.txt");
        std::fs::write(&p, text).unwrap();
        let e = build(p.to_str().unwrap(), &Options::default()).unwrap_err();
        let ScenarioError::Segments { path, error } = &e else {
            panic!("{e:?}");
        };
        assert_eq!((path.as_path(), error.line), (p.as_path(), 4));
        assert_eq!(
            e.to_string(),
            format!("{}:4: ramp 3 s must be in (0, 1] s", p.display())
        );
    }

    /// A library error names no flag of the binary (`reckon sim` adds `--duration` itself).
    #[test]
    fn option_and_speed_errors_are_typed_and_name_no_flag() {
        let opts = |d| Options {
            duration_s: Some(d),
            ..Options::default()
        };
        let e = build("stationary", &opts(-1.0)).unwrap_err();
        assert!(
            matches!(e, ScenarioError::InvalidDuration(d) if d == -1.0),
            "{e:?}"
        );
        let e = build("stationary", &opts(1e5)).unwrap_err();
        assert!(
            matches!(e, ScenarioError::DurationTooLong(d) if d == 1e5),
            "{e:?}"
        );
        let e = build("square", &opts(3.0)).unwrap_err();
        assert!(
            matches!(&e, ScenarioError::LongerThanDuration { name, duration_s, .. }
                if name == "square" && *duration_s == 3.0),
            "{e:?}"
        );
        for d in [-1.0, 1e5, 3.0] {
            let msg = build("square", &opts(d)).unwrap_err().to_string();
            assert!(msg.contains("duration") && !msg.contains("--"), "{msg}");
        }
        let e = "medium".parse::<Speed>().unwrap_err();
        assert_eq!(e.name, "medium");
        assert_eq!(
            e.to_string(),
            "unknown speed \"medium\": expected `slow` or `fast`"
        );
        assert_eq!("fast".parse::<Speed>(), Ok(Speed::Fast));
    }

    #[test]
    fn a_simulation_may_last_up_to_a_day() {
        let e = parse_segments("hold 3600\n# a day and more\nhold 1e308\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.message
                .contains("longer than a simulation may last (86400 s = 24 h)"),
            "{e}"
        );
        let e = parse_segments("move 1 0 0 in 1e7\n").unwrap_err();
        assert_eq!(e.line, 1, "{e}");
        assert!(parse_segments("hold 86400\n").is_ok());
        let opts = |d| Options {
            duration_s: Some(d),
            ..Options::default()
        };
        let e = build("stationary", &opts(1e308)).unwrap_err();
        assert!(
            e.to_string().starts_with("duration 1e308 s is longer than"),
            "{e}"
        );
        let e = build("there-and-back", &opts(86_401.0)).unwrap_err();
        assert!(e.to_string().contains("24 h"), "{e}");
    }

    #[test]
    fn a_wobble_shakes_the_move_and_ends_where_it_would() {
        let plain = parse_segments("move 1 0 0 rotate 0 5 0 in 2\n")
            .unwrap()
            .build();
        let shaken = parse_segments("move 1 0 0 rotate 0 5 0 in 2 wobble 3 4 1 0 0\n")
            .unwrap()
            .build();
        for t in [0.0, 2.0] {
            let (a, b) = (plain.state(t), shaken.state(t));
            assert!(
                a.q_nb.angle_to(&b.q_nb) < 1e-12 && (b.gyro_rad_s - a.gyro_rad_s).norm() < 1e-12
            );
        }
        let mid = |t: &Trajectory| t.state(1.0);
        assert_eq!(mid(&plain).position_m, mid(&shaken).position_m);
        // 1 s into 2 s the envelope is 1 and sin(2π·4·1) = 0: the shake crosses zero at its
        // peak rate A·2π·f about x.
        let extra = mid(&shaken).gyro_rad_s - mid(&plain).gyro_rad_s;
        let peak = 3f64.to_radians() * 2.0 * PI * 4.0;
        assert!((extra.x - peak).abs() < 1e-9, "{extra}");
        for (line, says) in [
            ("move 1 0 0 in 2 wobble 3 0 1 0 0\n", "must be positive"),
            ("move 1 0 0 in 2 wobble 3 4 0 0 0\n", "no direction"),
            ("move 1 0 0 in 2 wobble 3 4 1 0\n", "wobble axis"),
        ] {
            let e = parse_segments(line).unwrap_err();
            assert!(e.line == 1 && e.message.contains(says), "{line}: {e:?}");
        }
    }
}
