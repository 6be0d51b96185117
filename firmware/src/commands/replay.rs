//! `reckon replay`: run the estimators over a recorded trace and score them against ground truth.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use fusion_core::calibration::AccelCalibration;
use fusion_core::dead_reckoning::Dims;
use fusion_core::seed::{SeedDims, SeedQ};
use host_sim::trace::{
    GroundTruth, Sidecar, Trace, TraceErrorKind, TruthSample, read_truth, sidecar_path, truth_path,
};
use nalgebra::Vector3;

use crate::allan::AllanJson;
use crate::commands::calibrate::accel::load_accel_calibration;
use crate::dead_reckoning::notes::{Note, notes};
use crate::dead_reckoning::{self, Estimator, Options};
use crate::estimate::Estimate;
use crate::pipeline::Reading;
use crate::pipeline::fusion::{Fusion, FusionSettings};
use crate::plots::{self, AXIS_COLORS, Chart, Series, TRUTH_COLOR};
use crate::score::{self, Heading, Score, TruthFrame};
use crate::stream::{EstimateWriter, Format};

/// A learned body-frame accelerometer bias this large (m/s²) is reported in the text output
/// (a board within 1 mg of its calibration says nothing).
const BODY_BIAS_REPORT_MPS2: f64 = 0.01;

/// Which estimator family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Model {
    /// The project's estimator: AHRS attitude, Kalman filter per axis with a bias state,
    /// zero-velocity updates.
    #[default]
    Default,
    /// The lab's seed preset (what the course's Python did), for comparison.
    Seed,
}

/// The seed preset's process noise: the lab's code and its write-up disagree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SeedQArg {
    /// `Q = 0.1·I`, what the lab's code ran.
    Code,
    /// `Q = I`, what the lab's write-up states.
    Text,
}

impl From<SeedQArg> for SeedQ {
    fn from(q: SeedQArg) -> Self {
        match q {
            SeedQArg::Code => Self::Code,
            SeedQArg::Text => Self::Text,
        }
    }
}

/// Arguments of `reckon replay`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Examples:
  reckon replay walk.csv --out walk-replay      # estimates.csv, position.png, trajectory.png
  reckon replay walk.csv --dims 1 --model seed  # the lab's 1-D method, for comparison
  reckon replay walk.csv --dims 1 --model seed --seed-q text   # with the write-up's Q = I
  reckon replay tab.csv --smooth --json         # one JSON object on stdout
  reckon replay walk.csv --noise still.json     # Q and R from `reckon allan still.csv --json`
  reckon replay walk.csv --accel-cal six.accelcal.json   # accelerometer bias and scale removed

With NAME.truth.csv beside the trace (reckon record --sim writes one), the errors against it
are scored and error_vs_distance.png is drawn; ground truth stated in NAME.json (real
recordings) is compared as well. Replaying into the folder of an earlier replay replaces its
files.")]
pub struct ReplayArgs {
    /// The trace (canonical CSV; its sidecar NAME.json and truth NAME.truth.csv are read if
    /// present).
    pub trace: PathBuf,
    /// Dead-reckoning dimensions: 1 (along body x), 2 (the plane, with yaw) or 3 [default:
    /// 1 for a sidecar scenario ending in `_1d`, else 3].
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub dims: Option<u8>,
    /// Estimator.
    #[arg(long, value_enum, default_value_t = Model::Default)]
    pub model: Model,
    /// The seed preset's process noise: code (`Q = 0.1·I`, what the lab's code ran) or
    /// text (`Q = I`, what its write-up states) [default: code].
    #[arg(long, value_enum, value_name = "code|text")]
    pub seed_q: Option<SeedQArg>,
    /// Smooth the default estimator's result backwards (Rauch–Tung–Striebel).
    #[arg(long)]
    pub smooth: bool,
    /// Print exactly one JSON object with the score on stdout (and nothing else there).
    #[arg(long)]
    pub json: bool,
    /// Folder for estimates.csv and the plots (default: NAME-replay beside the trace).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write no plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Tune the default estimator's Q and R from this sensor's noise, a `reckon allan
    /// --json` result of a still capture (default: the datasheet's figures).
    #[arg(long, value_name = "ALLAN_JSON")]
    pub noise: Option<PathBuf>,
    /// Correct every accelerometer sample by this calibration from `reckon calibrate accel`
    /// before the estimators.
    #[arg(long, value_name = "FILE")]
    pub accel_cal: Option<PathBuf>,
}

/// The estimator options for these flags.
#[must_use]
pub fn options(dims: u8, model: Model, smooth: bool) -> Options {
    match model {
        Model::Default => Options::default_in(
            match dims {
                1 => Dims::One,
                2 => Dims::Two,
                _ => Dims::Three,
            },
            smooth,
        ),
        Model::Seed => Options::seed(match dims {
            1 => SeedDims::One(fusion_core::seed::Axis::X),
            2 => SeedDims::Two,
            _ => SeedDims::Three,
        }),
    }
}

/// The dimensions to run `trace` in: `--dims`, else what its sidecar's scenario implies
/// ([`dead_reckoning::scenario_dims`], as the README's lab table runs it), with the reason
/// when the sidecar decided something other than 3-D.
fn dims_for(args: &ReplayArgs, trace: &Trace) -> (u8, Option<String>) {
    if let Some(d) = args.dims {
        return (d, None);
    }
    let scenario = trace.sidecar.as_ref().and_then(|s| s.scenario.as_deref());
    match dead_reckoning::scenario_dims(scenario) {
        Dims::Three => (3, None),
        d => {
            let n = if d == Dims::One { 1 } else { 2 };
            let why = format!(
                "{n}-D: the sidecar's scenario {} (--dims to change)",
                scenario.unwrap_or_default()
            );
            (n, Some(why))
        }
    }
}

/// The estimator options for these arguments in `dims`: [`options`], with the default
/// estimator told that the accelerometer is calibrated (`--accel-cal`) and tuned from
/// `--noise`, or the seed preset given `--seed-q`.
///
/// # Errors
/// `--smooth` or `--noise` with the seed preset, `--seed-q` with the default estimator, or
/// an Allan JSON that cannot be read or holds noise out of range.
fn estimator_options(args: &ReplayArgs, dims: u8) -> anyhow::Result<Options> {
    if args.smooth && args.model == Model::Seed {
        anyhow::bail!("--smooth smooths the default estimator; the seed preset has no smoother");
    }
    let mut opts = options(dims, args.model, args.smooth);
    if let Some(q) = args.seed_q {
        let Estimator::Seed(s) = &mut opts.estimator else {
            anyhow::bail!(
                "--seed-q sets the seed preset's Q (with --model seed); the default estimator's \
                 comes from the sensor's noise (--noise)"
            );
        };
        s.q = q.into();
    }
    if args.accel_cal.is_some()
        && let Estimator::Default(s) = &mut opts.estimator
    {
        *s = s.with_calibrated_accel();
    }
    if let Some(path) = &args.noise {
        let Estimator::Default(s) = &mut opts.estimator else {
            anyhow::bail!(
                "--noise tunes the default estimator; the seed preset keeps the lab's Q and R"
            );
        };
        s.noise = AllanJson::read_imu_noise(path)?;
    }
    Ok(opts)
}

/// A replay: estimates per row and their score.
#[derive(Debug, Clone)]
pub struct Replay {
    /// What ran.
    pub label: String,
    /// One estimate per row: position and velocity from the dead-reckoning run, attitude
    /// from the AHRS as `reckon run` computes it.
    pub estimates: Vec<Estimate>,
    /// The score.
    pub score: Score,
    /// The truth, when the trace had a truth file.
    pub truth: Option<Vec<TruthSample>>,
    /// The ground truth the sidecar states, if any.
    pub stated: Option<GroundTruth>,
    /// The dead-reckoning runner's own metrics (error as a percentage of the distance
    /// travelled, duplicates dropped).
    pub metrics: dead_reckoning::Metrics,
    /// What the positions' yaw is measured from ([`dead_reckoning::Run::heading`]).
    pub heading: Heading,
    /// What in the recording limits the result.
    pub notes: Vec<Note>,
    /// What about the input makes the score mean less (an unfinished recording).
    pub warnings: Vec<String>,
}

/// Runs the estimator over `trace` (with `truth` when given).
///
/// # Errors
/// The estimator refuses a row (naming file and line), or the truth does not match the trace
/// (another length, a row at another time).
pub fn replay(
    trace: &Trace,
    truth: Option<Vec<TruthSample>>,
    options: &Options,
) -> anyhow::Result<Replay> {
    if let Some(t) = &truth {
        dead_reckoning::check_truth_times(trace, t).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let run = dead_reckoning::run(trace, truth.as_deref(), options)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut fusion = Fusion::new(FusionSettings {
        mag: None,
        // `run` corrects the trace's samples themselves, for both estimators.
        accel: None,
        simulated: trace.sidecar.as_ref().is_some_and(|s| {
            s.ground_truth
                .as_ref()
                .and_then(|g| g.confidence.as_deref())
                == Some("simulated")
        }),
        noise: match options.estimator {
            Estimator::Default(s) => s.noise,
            Estimator::Seed(_) => fusion_core::noise::ImuNoise::DATASHEET,
        },
    });
    let t0 = trace.samples.first().map_or(0, |s| s.t_ns);
    let mut estimates = Vec::with_capacity(trace.samples.len());
    for (i, (s, p)) in trace.samples.iter().zip(&run.points).enumerate() {
        fusion.update(&Reading {
            sample: *s,
            index: i as u64,
            ..Reading::default()
        });
        let mut e = fusion.take();
        e.seq = i as u32;
        e.t_ns = u64::try_from(s.t_ns - t0).unwrap_or(0);
        e.position_m = p.position_m.map(|v| v as f32);
        e.velocity_mps = p.velocity_mps.map(|v| v as f32);
        e.flags
            .set(crate::estimate::Flags::STATIONARY, p.zero_velocity);
        e.samples = i as u32 + 1;
        estimates.push(e);
    }
    // An unfinished recording stopped short of what its sidecar states.
    let warnings: Vec<String> = unfinished_warning(trace).into_iter().collect();
    let stated = trace
        .sidecar
        .as_ref()
        .filter(|_| warnings.is_empty())
        .and_then(|s| s.ground_truth.clone());
    let score = score::score(
        run.metrics.track,
        run.metrics.truth,
        &estimates,
        truth.as_deref(),
        stated.as_ref(),
    );
    let mut notes = notes(trace, &run, options);
    if !warnings.is_empty() {
        // Cut short, it may end mid-move: no stop at its end is the cut, not the recording.
        notes.retain(|n| *n != Note::NoStopAfterMoving);
    }
    Ok(Replay {
        notes,
        label: run.label,
        estimates,
        score,
        truth,
        stated,
        metrics: run.metrics,
        heading: run.heading,
        warnings,
    })
}

/// Every file [`write_outputs`] may write into its folder.
pub const OUTPUT_FILES: [&str; 4] = [
    "estimates.csv",
    "position.png",
    "trajectory.png",
    "error_vs_distance.png",
];

/// Writes estimates.csv and the plots into `dir`, removing those of [`OUTPUT_FILES`] this
/// replay does not write (an earlier replay's plots would otherwise pass for this one's);
/// returns the files written.
///
/// # Errors
/// A file cannot be written or an old one removed.
pub fn write_outputs(r: &Replay, dir: &Path, plots_too: bool) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for name in &OUTPUT_FILES[1..] {
        let path = dir.join(name);
        let written = plots_too && (*name != "error_vs_distance.png" || draws_error_plot(r));
        if !written && path.exists() {
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove the old {}", path.display()))?;
        }
    }
    let csv = dir.join("estimates.csv");
    let file =
        std::fs::File::create(&csv).with_context(|| format!("cannot create {}", csv.display()))?;
    let mut w = EstimateWriter::new(std::io::BufWriter::new(file), Format::Csv);
    for e in &r.estimates {
        w.write(e)
            .with_context(|| format!("writing {}", csv.display()))?;
    }
    w.flush()
        .with_context(|| format!("writing {}", csv.display()))?;
    let mut written = vec![csv];
    if !plots_too {
        return Ok(written);
    }
    let truth = r.truth.as_ref().map(|t| Truth::new(t, r.heading));
    for (name, chart) in [
        ("position.png", position_chart(r, truth.as_ref())),
        ("trajectory.png", trajectory_chart(r, truth.as_ref())),
    ] {
        let path = dir.join(name);
        plots::draw(&chart, &path)?;
        written.push(path);
    }
    if let Some(t) = truth.as_ref().filter(|_| draws_error_plot(r)) {
        let path = dir.join("error_vs_distance.png");
        plots::draw(&error_chart(r, t), &path)?;
        written.push(path);
    }
    Ok(written)
}

/// Below this true path length, m, an error against the distance travelled has no x-axis
/// (`tilt-steps` turns on the spot: 0.05 mm).
const MIN_TRAVELLED_FOR_PLOT_M: f64 = 0.01;

/// Whether `error_vs_distance.png` is drawn: there is ground truth, and it goes somewhere.
fn draws_error_plot(r: &Replay) -> bool {
    r.truth.is_some()
        && r.score
            .truth
            .as_ref()
            .is_some_and(|t| t.true_path_length_m >= MIN_TRAVELLED_FOR_PLOT_M)
}

/// Ground truth in the estimates' frame ([`TruthFrame`]), as the score compares them.
struct Truth<'a> {
    rows: &'a [TruthSample],
    frame: TruthFrame,
    t0_ns: i64,
}

impl<'a> Truth<'a> {
    fn new(rows: &'a [TruthSample], heading: Heading) -> Self {
        let first = rows.first().copied().unwrap_or_default();
        Self {
            rows,
            frame: TruthFrame::new(&first, heading),
            t0_ns: first.t_ns,
        }
    }

    fn position(&self, s: &TruthSample) -> [f64; 3] {
        self.frame.position_m(s)
    }
}

fn position_chart(r: &Replay, truth: Option<&Truth<'_>>) -> Chart<'static> {
    let mut series = Vec::new();
    for axis in 0..3 {
        series.push(Series {
            // Replay uses no magnetometer: the heading is relative, x the horizontal
            // direction of body x at the start (not east).
            label: [
                "x estimate (body x at the start)",
                "y estimate (left of x)",
                "z (up) estimate",
            ][axis],
            points: r
                .estimates
                .iter()
                .map(|e| (e.t_s(), f64::from(e.position_m[axis])))
                .collect(),
            color: AXIS_COLORS[axis],
            dashed: false,
        });
        if let Some(t) = truth {
            series.push(Series {
                label: ["x truth", "y truth", "z truth"][axis],
                points: t
                    .rows
                    .iter()
                    .map(|s| ((s.t_ns - t.t0_ns) as f64 * 1e-9, t.position(s)[axis]))
                    .collect(),
                color: AXIS_COLORS[axis],
                dashed: true,
            });
        }
    }
    Chart {
        title: format!("position per axis ({})", r.label),
        x_label: "t [s]",
        y_label: "position [m]",
        series,
        equal_axes: false,
    }
}

fn trajectory_chart(r: &Replay, truth: Option<&Truth<'_>>) -> Chart<'static> {
    let mut series = vec![Series {
        label: "estimate",
        points: r
            .estimates
            .iter()
            .map(|e| (f64::from(e.position_m[0]), f64::from(e.position_m[1])))
            .collect(),
        color: AXIS_COLORS[2],
        dashed: false,
    }];
    if let Some(t) = truth {
        series.push(Series {
            label: "truth",
            points: t
                .rows
                .iter()
                .map(|s| {
                    let p = t.position(s);
                    (p[0], p[1])
                })
                .collect(),
            color: TRUTH_COLOR,
            dashed: true,
        });
    }
    Chart {
        title: format!("trajectory in the plane ({})", r.label),
        x_label: "x, body x at the start (horizontal) [m]",
        y_label: "y, left of x [m]",
        series,
        equal_axes: true,
    }
}

fn error_chart(r: &Replay, t: &Truth<'_>) -> Chart<'static> {
    let positions = r.estimates.iter().map(|e| e.position_m.map(f64::from));
    let points = score::row_errors(positions, t.rows, t.frame)
        .map(|e| {
            let [x, y, z] = e.error_m;
            (e.true_travelled_m, x.hypot(y).hypot(z))
        })
        .collect();
    Chart {
        title: format!("position error against distance travelled ({})", r.label),
        x_label: "distance travelled [m]",
        y_label: "position error [m]",
        series: vec![Series {
            label: "|estimate - truth|",
            points,
            color: AXIS_COLORS[0],
            dashed: false,
        }],
        equal_axes: false,
    }
}

/// The JSON `--json` prints: the score plus what ran and the runner's extra metrics.
#[must_use]
pub fn json(r: &Replay) -> serde_json::Value {
    let mut v = serde_json::to_value(&r.score).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.insert("estimator".into(), r.label.clone().into());
        o.insert(
            "error_percent_of_distance".into(),
            r.metrics.error_pct_of_distance.into(),
        );
        o.insert(
            "duplicates_dropped".into(),
            r.metrics.duplicates_dropped.into(),
        );
        o.insert(
            "gyro_bias_relearned".into(),
            r.metrics.gyro_bias_relearned.into(),
        );
        o.insert("relevels".into(), r.metrics.relevels.into());
        o.insert(
            "notes".into(),
            r.warnings
                .iter()
                .cloned()
                .chain(r.notes.iter().map(ToString::to_string))
                .collect::<Vec<_>>()
                .into(),
        );
        o.insert(
            "body_accel_bias_mps2".into(),
            serde_json::to_value(r.metrics.body_accel_bias_mps2).unwrap_or_default(),
        );
    }
    v
}

/// Applies an accelerometer calibration to every sample of `trace`, as `reckon run
/// --accel-cal` does live.
pub fn correct_accel(trace: &mut Trace, cal: &AccelCalibration) {
    for s in &mut trace.samples {
        let a = Vector3::from(s.accel_mps2.map(|v| v as f32));
        s.accel_mps2 = cal.apply(&a).map(f64::from).into();
    }
}

/// Runs `reckon replay`.
///
/// # Errors
/// The trace cannot be read (naming file and line), the estimator fails, or writing fails.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let mut trace = load_trace(&args.trace)?;
    let side = sidecar_path(&args.trace);
    for w in trace.sidecar.iter().flat_map(Sidecar::warnings) {
        eprintln!("reckon: warning: {}: {w}", side.display());
    }
    if trace.sidecar.is_none() {
        eprintln!(
            "reckon: note: {}",
            no_sidecar_note(&side, args.dims.is_some())
        );
    }
    if trace.samples.is_empty() {
        anyhow::bail!("{}: no samples", args.trace.display());
    }
    if let Some(path) = &args.accel_cal {
        let cal = load_accel_calibration(path)?;
        correct_accel(&mut trace, &cal);
    }
    let tp = truth_path(&args.trace);
    let truth = if tp.exists() {
        Some(read_truth(&tp)?)
    } else {
        None
    };
    let (dims, why) = dims_for(args, &trace);
    let options = estimator_options(args, dims)?;
    let dir = args.out.clone().unwrap_or_else(|| {
        let mut d = args.trace.with_extension("").into_os_string();
        d.push("-replay");
        PathBuf::from(d)
    });
    let mut inputs = vec![args.trace.clone(), sidecar_path(&args.trace), tp];
    inputs.extend(args.noise.iter().chain(&args.accel_cal).cloned());
    let previous = check_outputs(&dir, &inputs)?;
    if let Some(why) = why {
        eprintln!("reckon: {why}");
    }
    let r = replay(&trace, truth, &options)?;
    for w in &r.warnings {
        eprintln!("reckon: warning: {w}");
    }
    let written = write_outputs(&r, &dir, !args.no_plots)?;
    if args.json {
        let mut out = std::io::stdout().lock();
        serde_json::to_writer(&mut out, &json(&r))?;
        writeln!(out)?;
    } else {
        for line in summary(&r, &args.trace) {
            println!("{line}");
        }
    }
    if previous {
        eprintln!("reckon: replaced the previous replay in {}", dir.display());
    }
    for w in &written {
        eprintln!("reckon: wrote {}", w.display());
    }
    Ok(())
}

/// Reads the trace; a file that is not one (empty, an estimates CSV, the trace's sidecar or
/// truth) is named for what it is, with the trace to pass instead.
///
/// # Errors
/// The trace cannot be read (naming file and line).
fn load_trace(path: &Path) -> anyhow::Result<Trace> {
    let e = match Trace::load(path) {
        Ok(trace) => return Ok(trace),
        Err(e) => e,
    };
    let shown = path.display();
    if let TraceErrorKind::MissingHeader(found) = &e.kind {
        let blank = std::fs::read(path).is_ok_and(|b| b.iter().all(u8::is_ascii_whitespace));
        if found.is_empty() && blank {
            anyhow::bail!(
                "{shown}: the file is empty; a trace CSV starts with the header \
                 `{TRACE_HEADER_START}`"
            );
        }
        if found.starts_with("seq,t_s,") {
            anyhow::bail!(
                "{shown}: an estimates file (the `seq,t_s,q_w,…` columns `reckon replay` and \
                 `reckon monitor --record` write), not a trace: replay the trace the estimates \
                 came from (its header starts `{TRACE_HEADER_START}`)"
            );
        }
    }
    let name = path.to_string_lossy();
    let stem = [".truth.csv", ".json"]
        .iter()
        .find_map(|ext| name.strip_suffix(ext));
    match stem {
        Some(stem)
            if matches!(
                e.kind,
                TraceErrorKind::MissingHeader(_) | TraceErrorKind::BadHeader(_)
            ) =>
        {
            anyhow::bail!(
                "{e}; pass the trace CSV, {stem}.csv (replay reads {stem}.json and \
                 {stem}.truth.csv beside it)"
            )
        }
        _ => Err(e.into()),
    }
}

/// How a trace's header starts.
const TRACE_HEADER_START: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],…";

/// What a trace without a sidecar at `side` means for its replay.
fn no_sidecar_note(side: &Path, dims_given: bool) -> String {
    let dims = if dims_given {
        ""
    } else {
        "it runs in 3-D unless --dims says otherwise, and "
    };
    format!(
        "no sidecar {}: {dims}there is no stated ground truth (distance, return to the start) \
         to compare with",
        side.display()
    )
}

/// The warning for a trace whose sidecar's `status` says the recording did not finish (`reckon
/// record` writes `"recording"` until it ends and `"complete"` when it has; a killed recorder
/// leaves `"recording"`), `None` for a finished one or one without a status.
fn unfinished_warning(trace: &Trace) -> Option<String> {
    let status = trace.sidecar.as_ref()?.extra.get("status")?;
    if status.as_str() == Some("complete") {
        return None;
    }
    Some(format!(
        "{}: status {status}: the recording did not finish (the recorder was \
         stopped or killed) and may end mid-move, so the ground truth it states (distances, \
         return to the start) is not compared; the truth file, if any, still is",
        sidecar_path(&trace.path).display()
    ))
}

/// Refuses an output folder where a file replay writes ([`OUTPUT_FILES`]) is one of
/// `inputs` (a trace named `estimates.csv` replayed into its own folder would be replaced
/// by its estimates); returns whether an earlier replay's files are there.
///
/// # Errors
/// An output file is an input.
fn check_outputs(dir: &Path, inputs: &[PathBuf]) -> anyhow::Result<bool> {
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok())
        .collect();
    let mut previous = false;
    for name in OUTPUT_FILES {
        let Ok(out) = std::fs::canonicalize(dir.join(name)) else {
            continue;
        };
        if inputs.contains(&out) {
            anyhow::bail!(
                "{}: replay writes its {name} there, over this input; choose another --out",
                out.display()
            );
        }
        previous = true;
    }
    Ok(previous)
}

/// The text summary: what ran and where it ended, then each comparison with the truth the
/// trace has (its truth file, the sidecar's stated truth), the learned biases and the notes.
#[must_use]
pub fn summary(r: &Replay, trace: &Path) -> Vec<String> {
    let s = &r.score;
    let mut lines = vec![format!(
        "{}: {} ({} samples, {:.2} s): ends {:.3} m from the start, peak {:.3} m, path {:.3} m; \
         final roll {:.2}°, pitch {:.2}°, yaw {:.2}°, tilt {:.2}° from level",
        trace.display(),
        r.label,
        s.track.samples,
        s.track.duration_s,
        s.track.final_distance_m,
        s.track.max_displacement_m,
        s.track.path_length_m,
        s.final_roll_deg,
        s.final_pitch_deg,
        s.final_yaw_deg,
        s.final_tilt_deg
    )];
    if let Some(t) = &s.truth {
        lines.push(format!(
            "  against the truth: final error {:.3} m, RMS {:.3} m, max {:.3} m",
            t.final_error_m, t.rms_error_m, t.max_error_m
        ));
    }
    if let Some(g) = &r.stated {
        let how = g.confidence.as_deref().unwrap_or("unknown");
        let mut stated = |what: String| lines.push(format!("  stated truth ({how}): {what}"));
        if g.returns_to_start == Some(true) {
            stated(format!(
                "returns to its start; the estimate ends {:.3} m from it",
                s.track.final_distance_m
            ));
        }
        if let (Some(peak), Some(d)) = (score::stated_peak_m(g), g.distance_m) {
            let path = g.path.as_deref().unwrap_or("distance");
            stated(format!(
                "farthest {peak:.3} m ({path} of {d:.3} m); estimated peak {:.3} m ({:+.3} m)",
                s.track.max_displacement_m,
                s.track.max_displacement_m - peak
            ));
        }
        if let Some(d) = g.distance_travelled_m {
            stated(format!(
                "path {d:.3} m; estimated {:.3} m ({:+.3} m)",
                s.track.path_length_m,
                s.track.path_length_m - d
            ));
        }
        if let Some(tilt) = g.tilt_deg {
            stated(format!(
                "tilt {tilt:.2}°; estimated {:.2}° ({:+.2}°)",
                s.final_tilt_deg,
                s.final_tilt_deg - tilt
            ));
        }
    }
    let m = &r.metrics;
    if m.gyro_bias_relearned + m.relevels > 0 {
        lines.push(format!(
            "  the gyro's zero-rate output moved while still {}×; the tilt was levelled again {}×",
            m.gyro_bias_relearned, m.relevels
        ));
    }
    if let Some([x, y, z]) = m.body_accel_bias_mps2
        && x.hypot(y).hypot(z) >= BODY_BIAS_REPORT_MPS2
    {
        lines.push(format!(
            "  accelerometer bias learned from the turns (body frame): {x:+.3} {y:+.3} {z:+.3} m/s²"
        ));
    }
    lines.extend(r.notes.iter().map(|n| format!("  note: {n}")));
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use fusion_core::dead_reckoning::{CALIBRATED_BODY_BIAS_SIGMA_MPS2, DeadReckoningSettings};

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        replay: ReplayArgs,
    }

    fn body_bias_sigma(flags: &[&str]) -> f32 {
        let all = ["replay", "walk.csv"]
            .into_iter()
            .chain(flags.iter().copied());
        match estimator_options(&Wrap::parse_from(all).replay, 3)
            .unwrap()
            .estimator
        {
            Estimator::Default(s) => s.body_bias_sigma_mps2,
            Estimator::Seed(_) => panic!("the default estimator"),
        }
    }

    /// A calibrated accelerometer's body-frame bias is known to the calibration's accuracy,
    /// not to the datasheet's offset.
    #[test]
    fn accel_cal_tells_the_estimator_its_bias_is_known() {
        let datasheet = DeadReckoningSettings::default().body_bias_sigma_mps2;
        assert_eq!(body_bias_sigma(&[]), datasheet);
        assert_eq!(
            body_bias_sigma(&["--accel-cal", "six.accelcal.json"]),
            CALIBRATED_BODY_BIAS_SIGMA_MPS2
        );
        assert!(CALIBRATED_BODY_BIAS_SIGMA_MPS2 < datasheet);
    }

    /// Two seconds of a board at rest, level, with this sidecar.
    fn still(sidecar: Sidecar) -> Trace {
        let samples = (0..400)
            .map(|k| host_sim::trace::ImuSample::new(k * 5_000_000, [0.0; 3], [0.0, 0.0, 9.80665]))
            .collect();
        Trace {
            samples,
            sidecar: Some(sidecar),
            ..Trace::default()
        }
    }

    /// Without `--dims`, a `_1d` scenario runs in 1-D and says why; `--dims` wins.
    #[test]
    fn dims_follow_the_sidecar_scenario_unless_given() {
        let args = |flags: &[&str]| {
            let all = ["replay", "walk.csv"]
                .into_iter()
                .chain(flags.iter().copied());
            Wrap::parse_from(all).replay
        };
        let lab = still(Sidecar {
            scenario: Some("there_and_back_1d".into()),
            ..Default::default()
        });
        assert_eq!(
            dims_for(&args(&[]), &lab),
            (
                1,
                Some("1-D: the sidecar's scenario there_and_back_1d (--dims to change)".into())
            )
        );
        assert_eq!(dims_for(&args(&["--dims", "3"]), &lab), (3, None));
        let sim = still(Sidecar {
            scenario: Some("square".into()),
            ..Default::default()
        });
        assert_eq!(dims_for(&args(&[]), &sim), (3, None));
    }

    /// The text summary compares with each stated truth (and only those), and gives the tilt.
    #[test]
    fn the_summary_compares_with_the_stated_truth() {
        let square = GroundTruth {
            path: Some("square".into()),
            distance_m: Some(1.0),
            returns_to_start: Some(true),
            distance_travelled_m: Some(4.0),
            tilt_deg: Some(18.0),
            confidence: Some("documented".into()),
            ..GroundTruth::default()
        };
        let trace = still(Sidecar {
            ground_truth: Some(square),
            ..Default::default()
        });
        let r = replay(&trace, None, &options(3, Model::Default, false)).unwrap();
        let lines = summary(&r, Path::new("sq.csv"));
        assert!(
            lines[0].ends_with(", tilt 0.00° from level"),
            "{}",
            lines[0]
        );
        let stated: Vec<&str> = lines
            .iter()
            .filter_map(|l| l.strip_prefix("  stated truth (documented): "))
            .collect();
        assert_eq!(stated.len(), 4, "{lines:#?}");
        assert!(stated[0].starts_with("returns to its start; the estimate ends 0.0"));
        assert!(stated[1].starts_with("farthest 1.414 m (square of 1.000 m); estimated peak 0.0"));
        assert!(stated[1].ends_with("(-1.414 m)"), "{}", stated[1]);
        assert!(stated[2].starts_with("path 4.000 m; estimated 0.000 m (-4.000 m)"));
        assert_eq!(stated[3], "tilt 18.00°; estimated 0.00° (-18.00°)");

        let bare = still(Sidecar::default());
        let r = replay(&bare, None, &options(3, Model::Default, false)).unwrap();
        let lines = summary(&r, Path::new("still.csv"));
        assert!(!lines.iter().any(|l| l.contains("stated")), "{lines:#?}");
    }

    /// Truth that goes nowhere (a board turning on the spot) gets no error-against-distance
    /// chart, and one left by an earlier replay is removed.
    #[test]
    fn no_error_chart_when_the_truth_goes_nowhere() {
        let trace = still(Sidecar::default());
        let truth: Vec<TruthSample> = trace
            .samples
            .iter()
            .map(|s| TruthSample {
                t_ns: s.t_ns,
                q_nb: [1.0, 0.0, 0.0, 0.0],
                ..TruthSample::default()
            })
            .collect();
        let r = replay(&trace, Some(truth), &options(3, Model::Default, false)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("error_vs_distance.png"), b"old").unwrap();
        let written = write_outputs(&r, dir.path(), true).unwrap();
        assert!(dir.path().join("position.png").exists(), "{written:?}");
        assert!(
            !dir.path().join("error_vs_distance.png").exists(),
            "{written:?}"
        );
    }
}
