//! The default dead-reckoning estimator: orientation, gravity removal, a Kalman filter per
//! navigation axis and zero-velocity updates.
//!
//! For each sample (body angular rate ω, specific force f, time t):
//! 1. exact duplicates of the previous sample's six values are dropped (a poller faster than
//!    the sensor read the same registers twice; runs longer than
//!    [`DeadReckoningSettings::max_duplicates`] are kept); time counts between the samples kept;
//! 2. the zero-velocity detector ([`crate::zupt`]) looks at a short window and learns the gyro
//!    bias and the accelerometer's own reading of gravity while the board is still;
//! 3. the specific force is corrected with the accelerometer bias learned in the body frame
//!    so far ([`BodyBias`], below);
//! 4. the board is **unaccelerated** when the detector says still *and* the specific force,
//!    rotated into ENU with gravity and the estimated bias removed, is near zero
//!    ([`DeadReckoningSettings::moving_accel_mps2`] plus three standard deviations of the bias
//!    estimate): the window alone misses a slow push, the orientation catches it;
//! 5. the orientation source ([`Attitude`], by default the project's AHRS) integrates ω less
//!    the bias (trapezoidal rate over the interval) and is levelled by the accelerometer only
//!    while unaccelerated; whatever the levelling moves out of the acceleration is moved out
//!    of the bias estimate too, so the two never fight;
//! 6. the specific force is rotated into ENU, `a = q_nb·f − [0, 0, g]`, and averaged with the
//!    previous sample's (trapezoidal integration, which matters at 10 Hz);
//! 7. three independent Kalman filters, one per ENU axis with state `[p, v, b]` (position m,
//!    velocity m/s, acceleration bias m/s²), predict with `a` as a known input:
//!    `F = [[1, dt, −dt²/2], [0, 1, −dt], [0, 0, 1]]`, `B = [dt²/2, dt, 0]ᵀ`;
//! 8. while unaccelerated, `a` measures the bias (`b = a`, `R = N_a²/dt`); and if the filter's
//!    velocity is consistent with zero (chi-square gate on the joint NIS of the three axes)
//!    each axis is updated with the measurement `v = 0` (a zero-velocity update, ZUPT).
//!    A board turning on the spot is not still to the detector (its rate is high), yet
//!    its specific force in ENU stays gravity: when the board has stopped, that has held
//!    at every sample since, and the turn between samples is fine enough to tell
//!    (`g·|ω|·dt` under the motion threshold), the gated zero-velocity update is applied too
//!    ([`DeadReckoningSettings::zupt_while_turning`]), and so it is once the specific force
//!    has matched gravity within the threshold itself for as long as a push lasts (a hand
//!    that stops the board but keeps rocking it), if the board has turned by less than 4°
//!    since the last sign of a push or the filter knew it had stopped then (a board tilted
//!    while it glides matches gravity too, and its velocity is then in doubt enough for the
//!    gate); otherwise the tilt error a turn makes
//!    (gyro scale and cross-axis errors, the body-fixed accelerometer bias seen at a new
//!    heading) would be integrated into metres of drift.
//!    While moving, `a` is a weak measurement of the bias too (a hand-moved board's linear
//!    acceleration, 0.3 m/s² RMS over 0.5 s: `R = σ²·τ/dt`), which matters only where the
//!    filter knows its tilt to be poor.
//!
//! An IMU cannot tell a still board from one gliding at constant velocity: the gate is what
//! keeps a glide from being stopped, and a velocity uncertainty that grows while a still-
//! looking board is refused ([`DeadReckoningSettings::coast_velocity_walk_mps`]) is what lets a
//! real stop after some drift be accepted.
//!
//! # Why per axis, and why the bias lives in ENU
//! With the orientation taken from the attitude source, the axes only couple through the
//! accelerometer bias, which is fixed in the body frame. Levelling the attitude with a biased
//! accelerometer at rest folds the horizontal bias into the tilt (the levelled board then
//! reads zero horizontal acceleration at rest, at any heading), so what is left to estimate
//! is a bias in ENU: the vertical offset, and the error that tilt drift adds during a move.
//! Three 3-state filters cost about a ninth of one 9-state filter, and each can be smoothed
//! on its own ([`smooth_axis`]).
//!
//! That holds at one attitude. When the board turns, gravity turns with the rotation the
//! gyro measured and the bias does not, so the bias folded into the tilt would reappear in a
//! new ENU direction. [`BodyBias`] learns the body-frame bias from exactly that (still
//! readings before and after a turn) and the specific force is corrected with it; a change
//! re-levels the tilt at once on the corrected window, and what that moves in ENU goes into
//! the ENU bias, so nothing jumps ([`DeadReckoningSettings::body_bias_sigma_mps2`]).
//!
//! # Tuning from noise parameters
//! `Q` comes from [`ImuNoise`](crate::noise::ImuNoise) (a `reckon allan --json` result, or
//! [`ImuNoise::DATASHEET`](crate::noise::ImuNoise::DATASHEET)) through
//! [`process_noise::position_velocity_bias`]: the white acceleration noise `N_a` (the largest
//! body axis) and a bias random walk `K` per axis with
//! `K² = K_a² + (g·N_g)² + (g·ε·|ω|)²·3 s + (g·c·|Δω|)²·dt` horizontally (the same without
//! the `N_g` term vertically): the accelerometer's own random walk `K_a`, the tilt random
//! walk from the gyro's angle random walk `N_g` leaking gravity, the tilt error that rotations
//! at rate `|ω|` make from the gyro's scale and cross-axis error `ε`
//! ([`DeadReckoningSettings::gyro_scale_error`], systematic over a move, hence a 3 s
//! correlation time), and the rotation the samples do not resolve, a fraction `c` of the rate
//! change `|Δω|` between samples ([`DeadReckoningSettings::unresolved_rotation`]). The initial
//! bias variance is `B_a² + σ_level²`. Nothing is tuned per recording.
//!
//! # Frames
//! Body frame as printed on the HAT; navigation frame ENU with its origin where navigation
//! started. Without a magnetometer the heading is relative: x is the horizontal direction of
//! body x at the start.
//!
//! # When the orientation is found wrong
//! Levelling happens only while unaccelerated, and unaccelerated needs the orientation to
//! agree that the specific force is gravity: a tilt error of more than about 0.6° would lock
//! itself in. Two things break the lock. When the detector learns its gyro bias again (the
//! zero-rate output moved while the board sat still, [`crate::zupt`]), the rotation the old
//! bias integrated meanwhile is taken back ([`Attitude::unturn`]). And whenever the detector
//! has said still for [`DeadReckoningSettings::relevel_after_s`] while its window's specific
//! force in ENU stays steadily off gravity (a push varies; a glide matches gravity), right
//! after a bias change, or when gravity has turned between two still readings otherwise than
//! the gyro says ([`BodyBias::refused`]: a knock faster than the gyro's full scale), the
//! tilt is levelled on the window ([`Attitude::relevel`]), `v = 0` is
//! applied without the gate (its position correction is what the velocity error implies)
//! and the ENU bias restarts ([`DeadReckoning::relevels`]). On host-sim a 2–3 °/s jump of
//! the gyro offset during a still start costs 0.8–1.6 cm instead of 150 m: after a bias
//! change the position also goes back to that of the last zero-velocity update, the board
//! having been still since.
//!
//! # Start-up
//! Navigation starts once the detector has learned gravity and the gyro bias from a still
//! period ([`crate::zupt::ZuptSettings::learn_after_s`]), which is how every recording begins;
//! if the board is never still, it starts after [`DeadReckoningSettings::startup_timeout_s`],
//! levelled on the latest sample. Until then the estimate stays at the origin. A gap in the
//! data longer than [`DeadReckoningSettings::max_gap_s`] starts navigation again the same way,
//! from the position reached: nothing is integrated across it.
//!
//! The device runs it in `f32`; the filters are the generic [`crate::kalman`] ones.
//!
//! ```
//! use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
//!
//! let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
//! let dt_ns = 5_000_000; // 200 Hz
//! for k in 0..1200_i64 {
//!     let t = k as f32 * 0.005;
//!     // Still 2 s, then 1 s at +0.4 m/s² and 1 s at −0.4 m/s² along x, then still.
//!     let ax = if (2.0..3.0).contains(&t) { 0.4 } else if (3.0..4.0).contains(&t) { -0.4 } else { 0.0 };
//!     dr.update(k * dt_ns, [0.0; 3], [ax, 0.0, 9.80665]).unwrap();
//! }
//! let e = dr.estimate();
//! assert!((e.position_m[0] - 0.4).abs() < 0.01, "{:?}", e.position_m);
//! assert!(e.still);
//! ```

mod attitude;
mod body_bias;
mod estimate;
mod settings;

pub use attitude::{Attitude, LevelledGyro, Planar};
pub use body_bias::{BodyBias, BodyBiasNoise};
pub(crate) use estimate::elapsed_ns;
pub use estimate::{Estimate, EstimatorError, Status, Step};
pub use settings::{CALIBRATED_BODY_BIAS_SIGMA_MPS2, DeadReckoningSettings, Dims};

use settings::max3;

use core::ops::AddAssign as _;

use nalgebra::{Matrix1, Matrix1x3, Matrix3, UnitQuaternion, Vector1, Vector3};

use crate::ahrs::{Ahrs, AhrsSettings};
use crate::kalman::{KalmanError, KalmanFilter};
use crate::process_noise;
use crate::smoother::{StepRecord, rts_smooth};
use crate::zupt::{Zupt, ZuptState};

/// A disagreement between the detector and the orientation is steady when the window mean's
/// specific force in ENU, gravity removed, stays within this range, m/s² (a push varies by
/// more). The ENU bias estimate is left out: while the board seems to accelerate it follows
/// the disagreement, which would then never look steady.
const STEADY_DISAGREEMENT_MPS2: f32 = 0.05;

/// A body-bias change this large (m/s²) re-levels the tilt at once; smaller ones are left to
/// the attitude's own levelling (a tenth of the motion threshold).
const BODY_BIAS_RELEVEL_MPS2: f32 = 0.01;

/// A hand that holds a board still and rocks it brings it back: turned by less than this since
/// the specific force last looked like a push, a board may be one a hand holds, rad (4°: the
/// trips' held pauses, rocked by 0.5–2°, need 2°).
const ROCKING_SWING_RAD: f32 = 0.07;

/// The slowest a hand pushes a board, m/s (the trips' legs average 0.2–0.8 m/s, host-sim's
/// slow there-and-back 0.3 m/s).
const SLOWEST_GLIDE_MPS: f32 = 0.2;

/// Tilt error from gyro scale errors is systematic over a move; as a random walk it is given
/// this correlation time, s, so its variance after a few seconds of turning is about right.
const TILT_ERROR_MEMORY_S: f32 = 3.0;

/// The detector says still, the orientation says accelerating: since when, and the range
/// of the window mean's ENU specific force, gravity removed, meanwhile (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Disagreement {
    since_ns: i64,
    low: Vector3<f32>,
    high: Vector3<f32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Last {
    t_ns: i64,
    gyro: [f32; 3],
    accel: [f32; 3],
}

/// The default dead-reckoning estimator over an orientation source `A`, with a
/// zero-velocity detector window of up to `W` samples ([`Zupt`]).
///
/// The window is [`ZuptSettings::window_s`](crate::zupt::ZuptSettings::window_s) long but holds at most `W` samples (28 bytes
/// each): the default 256 covers 0.2 s up to 1.28 kHz; a device at 225 Hz needs 45, so
/// `DeadReckoning<Ahrs, 64>` (1.75 KiB of window instead of 7 KiB) loses nothing there. With
/// fewer samples than the duration needs, the window is the latest `W` samples.
///
/// ```
/// use fusion_core::ahrs::{Ahrs, AhrsSettings};
/// use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
///
/// let dr = DeadReckoning::<Ahrs, 64>::with_window(
///     DeadReckoningSettings::default(),
///     Ahrs::new(AhrsSettings::default()),
/// );
/// assert!(size_of_val(&dr) + 5 * 1024 <= size_of::<DeadReckoning>());
/// ```
#[derive(Debug, Clone)]
pub struct DeadReckoning<A: Attitude = Ahrs, const W: usize = 256> {
    settings: DeadReckoningSettings,
    attitude: A,
    zupt: Zupt<W>,
    axes: [KalmanFilter<f32, 3>; 3],
    last: Option<Last>,
    first_ns: Option<i64>,
    navigating: bool,
    a_nav_prev: Vector3<f32>,
    /// Bias-corrected rate of the previous sample, rad/s.
    w_prev: [f32; 3],
    gravity_mps2: f32,
    estimate: Estimate,
    duplicates: u64,
    /// Exact repeats of the last distinct sample in a row.
    repeats: u32,
    /// The board has had a zero-velocity update while unaccelerated, and the specific force
    /// in ENU has matched gravity plus the bias at every sample since.
    quiet_since_rest: bool,
    /// How long the specific force in ENU has matched gravity plus the bias within the motion
    /// threshold itself, without the bias's doubt added, s.
    matched_for_s: f32,
    /// Whether the filter knew the board had stopped ([`Self::known_stopped`]) when the
    /// specific force last began to match gravity quietly; `None` while it does not.
    stopped_when_quiet: Option<bool>,
    /// The gyro's net rotation since then, rad.
    quiet_turn_rad: Vector3<f32>,
    disagreement: Option<Disagreement>,
    relevels: u32,
    /// The detector's count of bias changes this estimator has acted on.
    relearned_seen: u32,
    /// The body-bias estimate's count of refused readings this estimator has acted on.
    refused_seen: u32,
    /// Time (ns) and position (m, ENU) of the latest zero-velocity update.
    last_rest: Option<(i64, Vector3<f32>)>,
    /// Gaps in the data navigation started again after.
    gaps: u32,
    body_bias: BodyBias,
    /// The gyro's rotation since the tilt was last levelled (the integral of the rate), rad.
    turned_rad: Vector3<f32>,
    /// The ENU bias variances when the tilt was last levelled, (m/s²)².
    levelled_bias_var: [f32; 3],
}

/// The NIS above which a "barely accelerates" sample counts as no more than this (the 99%
/// point of chi-square with one degree of freedom).
const MOVING_ACCEL_GATE: f32 = crate::kalman::CHI_SQUARE_99[0] as f32;

/// The measurement variance that keeps a sample with innovation `y` (prior variance `p`)
/// from counting for more than [`MOVING_ACCEL_GATE`]: `r` itself unless the NIS
/// `y²/(p + r)` exceeds the gate, then the variance that puts it exactly there (a Huber
/// weight). A hand's acceleration has heavy tails, a knock or a stroke's peak, and at
/// 10 Hz one such sample, read as bias, moved a lab trace's position by 1.3 m through the
/// bias's correlation with it. `None` when that variance is not finite: the sample says
/// nothing.
fn huber_variance(y: f32, p: f32, r: f32) -> Option<f32> {
    let s = y * y / MOVING_ACCEL_GATE;
    let v = if s > p + r { s - p } else { r };
    v.is_finite().then_some(v)
}

/// `F` of the `[p, v, b]` model for one step of `dt_s`.
#[must_use]
pub fn transition(dt_s: f32) -> Matrix3<f32> {
    Matrix3::new(
        1.0,
        dt_s,
        -0.5 * dt_s * dt_s,
        0.0,
        1.0,
        -dt_s,
        0.0,
        0.0,
        1.0,
    )
}

impl DeadReckoning<Ahrs> {
    /// An estimator with the project's AHRS ([`crate::ahrs`], default settings) as its
    /// orientation source.
    ///
    /// # Panics
    /// As [`DeadReckoning::with_window`].
    #[must_use]
    pub fn new(settings: DeadReckoningSettings) -> Self {
        Self::with_attitude(settings, Ahrs::new(AhrsSettings::default()))
    }
}

impl<A: Attitude> DeadReckoning<A> {
    /// An estimator over the orientation source `attitude` (detector window of up to 256
    /// samples).
    ///
    /// # Panics
    /// As [`DeadReckoning::with_window`].
    #[must_use]
    pub fn with_attitude(settings: DeadReckoningSettings, attitude: A) -> Self {
        Self::with_window(settings, attitude)
    }
}

impl<A: Attitude, const W: usize> DeadReckoning<A, W> {
    /// An estimator over the orientation source `attitude`, with a detector window of up to
    /// `W` samples (name `W` with the type: `DeadReckoning::<Ahrs, 64>::with_window`;
    /// `W < 2` does not compile, as [`Zupt::new`]).
    ///
    /// # Panics
    /// If `settings.body_bias_sigma_mps2` is not finite or too large to square: check
    /// settings read from a file with [`DeadReckoningSettings::check`] first.
    #[must_use]
    pub fn with_window(settings: DeadReckoningSettings, attitude: A) -> Self {
        let kf = KalmanFilter::new(Vector3::zeros(), Matrix3::zeros()).expect("finite constants");
        Self {
            settings,
            attitude,
            zupt: Zupt::new(settings.zupt),
            axes: [kf; 3],
            last: None,
            first_ns: None,
            navigating: false,
            a_nav_prev: Vector3::zeros(),
            w_prev: [0.0; 3],
            gravity_mps2: crate::noise::G_MPS2,
            estimate: Estimate {
                q_nb: [1.0, 0.0, 0.0, 0.0],
                ..Estimate::default()
            },
            duplicates: 0,
            repeats: 0,
            quiet_since_rest: false,
            matched_for_s: 0.0,
            stopped_when_quiet: None,
            quiet_turn_rad: Vector3::zeros(),
            disagreement: None,
            relevels: 0,
            relearned_seen: 0,
            refused_seen: 0,
            last_rest: None,
            gaps: 0,
            body_bias: BodyBias::new(settings.body_bias_sigma_mps2)
                .expect("body_bias_sigma_mps2 is not finite (DeadReckoningSettings::check)"),
            turned_rad: Vector3::zeros(),
            levelled_bias_var: [0.0; 3],
        }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &DeadReckoningSettings {
        &self.settings
    }

    /// The orientation source.
    #[must_use]
    pub fn attitude(&self) -> &A {
        &self.attitude
    }

    /// The latest estimate.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        self.estimate
    }

    /// The zero-velocity detector.
    #[must_use]
    pub fn zupt(&self) -> &Zupt<W> {
        &self.zupt
    }

    /// How many times the tilt was levelled again because the detector and the orientation
    /// disagreed ([`DeadReckoningSettings::relevel_after_s`]), the gyro bias was learned again,
    /// or gravity turned otherwise than the gyro said ([`BodyBias::refused`]).
    #[must_use]
    pub fn relevels(&self) -> u32 {
        self.relevels
    }

    /// The accelerometer bias learned in the body frame, m/s² (zero until the board has
    /// turned between two rests; [`DeadReckoningSettings::body_bias_sigma_mps2`]).
    #[must_use]
    pub fn body_accel_bias_mps2(&self) -> [f32; 3] {
        self.body_bias.bias_mps2().into()
    }

    /// The body-frame bias estimator.
    #[must_use]
    pub fn body_bias(&self) -> &BodyBias {
        &self.body_bias
    }

    /// How many gaps in the data ([`DeadReckoningSettings::max_gap_s`]) navigation started
    /// again after.
    #[must_use]
    pub fn gaps(&self) -> u32 {
        self.gaps
    }

    /// Samples dropped as exact duplicates so far.
    #[must_use]
    pub fn duplicates_dropped(&self) -> u64 {
        self.duplicates
    }

    /// The per-axis filters' covariances (ENU x, y, z; state `[p, v, b]`).
    #[must_use]
    pub fn covariances(&self) -> [Matrix3<f32>; 3] {
        [0, 1, 2].map(|i| *self.axes[i].covariance())
    }

    /// Feeds one sample: time (ns), body angular rate (rad/s), body specific force (m/s²).
    ///
    /// # Errors
    /// [`EstimatorError::NonFinite`] for a NaN or infinite value and
    /// [`EstimatorError::TimeBackwards`] for a timestamp before the previous sample's (the
    /// estimator is unchanged after either); [`EstimatorError::Filter`] if a filter step would
    /// not be finite (the filters are unchanged); [`EstimatorError::Setting`] from the sample
    /// navigation would start at, and every one after, if the settings fail
    /// [`DeadReckoningSettings::check`].
    pub fn update(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
    ) -> Result<Estimate, EstimatorError> {
        self.update_with_hint(t_ns, gyro_rad_s, accel_mps2, false)
    }

    /// As [`DeadReckoning::update`], with a hint from outside: `moving` says the board is
    /// known to accelerate at this sample (no zero-velocity update, no levelling). An offline
    /// run uses it to look ahead: the detector's window reacts to the start of a move only
    /// after part of the window has seen it, and the samples just before a detected move are
    /// better treated as moving.
    ///
    /// # Errors
    /// As [`DeadReckoning::update`].
    pub fn update_with_hint(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        moving: bool,
    ) -> Result<Estimate, EstimatorError> {
        self.advance(t_ns, gyro_rad_s, accel_mps2, moving, None)
    }

    /// As [`DeadReckoning::update_with_hint`], and `step` receives the filter records of the
    /// sample if it was a navigation step (for [`smooth_axis`]), `None` otherwise. The
    /// records are the caller's to keep: the estimator holds none (they would be 0.3 KiB of
    /// a microcontroller's RAM).
    ///
    /// # Errors
    /// As [`DeadReckoning::update`] (`step` is `None` then).
    pub fn update_recording(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        moving: bool,
        step: &mut Option<Step>,
    ) -> Result<Estimate, EstimatorError> {
        *step = None;
        let result = self.advance(t_ns, gyro_rad_s, accel_mps2, moving, Some(step));
        if result.is_err() {
            *step = None;
        }
        result
    }

    fn advance(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        moving: bool,
        step: Option<&mut Option<Step>>,
    ) -> Result<Estimate, EstimatorError> {
        if !gyro_rad_s.iter().chain(&accel_mps2).all(|v| v.is_finite()) {
            return Err(EstimatorError::NonFinite);
        }
        let since_last_ns = self.last.map(|l| elapsed_ns(l.t_ns, t_ns)).transpose()?;
        if let Some(last) = self.last {
            let repeat = last.gyro == gyro_rad_s && last.accel == accel_mps2;
            self.repeats = if repeat { self.repeats + 1 } else { 0 };
            if repeat && self.repeats <= self.settings.max_duplicates {
                self.duplicates += 1;
                self.estimate.status = Status::Duplicate;
                self.estimate.t_ns = t_ns;
                return Ok(self.estimate);
            }
        }
        if self.navigating
            && since_last_ns.is_some_and(|ns| ns as f32 * 1e-9 > self.settings.max_gap_s)
        {
            self.restart_after_gap(t_ns);
        }
        let first = *self.first_ns.get_or_insert(t_ns);
        let zupt = self.zupt.update(t_ns, gyro_rad_s, accel_mps2);
        let result = if self.navigating {
            self.navigate(t_ns, gyro_rad_s, accel_mps2, zupt, moving, step)
        } else {
            let waited_s = elapsed_ns(first, t_ns).unwrap_or(0) as f32 * 1e-9;
            if self.zupt.learned() || waited_s >= self.settings.startup_timeout_s {
                self.start(gyro_rad_s, accel_mps2)
            } else {
                Ok(())
            }
        };
        // The filters are untouched when they refuse a step (they only do so for results
        // that would not be finite); the detector and the attitude have seen the sample.
        result?;
        if !self.navigating {
            self.estimate.status = Status::Startup;
        }
        self.last = Some(Last {
            t_ns,
            gyro: gyro_rad_s,
            accel: accel_mps2,
        });
        self.estimate.t_ns = t_ns;
        Ok(self.estimate)
    }

    /// Nothing is known of what happened during a gap: start again as at start-up (a fresh
    /// detector, which must see the board still or time out), from the position reached.
    fn restart_after_gap(&mut self, t_ns: i64) {
        self.gaps += 1;
        self.navigating = false;
        self.first_ns = Some(t_ns);
        self.zupt = Zupt::new(self.settings.zupt);
        self.relearned_seen = 0;
        self.estimate.velocity_mps = [0.0; 3];
        self.quiet_since_rest = false;
        self.matched_for_s = 0.0;
        self.stopped_when_quiet = None;
        self.quiet_turn_rad = Vector3::zeros();
        self.disagreement = None;
        self.last_rest = None;
    }

    /// Starts navigating; refuses (unchanged) with settings the filters cannot start from.
    ///
    /// Not inlined: it runs at start-up and after a gap, and inlined into `update` its three
    /// filters under construction stayed in every sample's stack frame (+1.2 KiB on the
    /// Cortex-M4F, `bash bench/footprint.sh`).
    #[inline(never)]
    fn start(&mut self, gyro_rad_s: [f32; 3], accel_mps2: [f32; 3]) -> Result<(), EstimatorError> {
        self.settings.check()?;
        let p0 = Matrix3::from_diagonal(&Vector3::new(
            0.0,
            self.settings.zupt_sigma_mps * self.settings.zupt_sigma_mps,
            self.settings.initial_bias_variance(),
        ));
        // From where the estimate stands: the origin at first, the position reached before a
        // gap after one (start-up leaves it untouched).
        let start_m = self.estimate.position_m;
        let mut axes = self.axes;
        for (i, kf) in axes.iter_mut().enumerate() {
            let x0 = Vector3::new(start_m[i], 0.0, 0.0);
            *kf = KalmanFilter::new(x0, p0)?;
        }
        let bias = self.zupt.gyro_bias_rad_s();
        self.w_prev = [0, 1, 2].map(|i| gyro_rad_s[i] - bias[i]);
        let level_on = if self.zupt.learned() {
            self.gravity_mps2 = self.zupt.gravity_mps2();
            self.zupt.mean_accel_mps2()
        } else {
            self.gravity_mps2 = Vector3::from(accel_mps2).norm();
            accel_mps2
        };
        self.body_bias.forget_anchor();
        if self.gaps == 0 {
            self.attitude.level(self.corrected(level_on));
        } else {
            // After a gap: level the tilt, keep the heading (the best guess, as the position).
            self.attitude.relevel(self.corrected(level_on));
        }
        self.axes = axes;
        // Levelled just now, whether or not the board was still.
        self.mark_levelled();
        self.a_nav_prev = self.nav_accel(accel_mps2);
        self.navigating = true;
        let q = self.attitude.q_nb();
        self.estimate.q_nb = [q.w, q.i, q.j, q.k];
        self.estimate.status = Status::Navigating;
        Ok(())
    }

    /// The specific force less the body-frame bias learned so far, m/s².
    fn corrected(&self, accel_mps2: [f32; 3]) -> [f32; 3] {
        (Vector3::from(accel_mps2) - self.body_bias.bias_mps2()).into()
    }

    /// Feeds the body-frame bias estimator and returns the specific force corrected with
    /// its latest estimate. A reading after a turn can move the estimate by tenths of a
    /// m/s²: the tilt is then levelled on the corrected window at once (the board is still),
    /// and the change in the ENU acceleration it makes is moved into the ENU bias, so that
    /// neither the filters nor the motion test see a jump.
    fn learn_body_bias(
        &mut self,
        w_mid: [f32; 3],
        dw_rad_s: f32,
        accel_mps2: [f32; 3],
        dt_s: f32,
        still: bool,
    ) -> Result<[f32; 3], EstimatorError> {
        let noise = BodyBiasNoise {
            accel_density: self.settings.accel_density(),
            gyro_density: max3(self.settings.noise.gyro.noise_density),
            gyro_scale_error: self.settings.gyro_scale_error,
            unresolved_rotation: self.settings.unresolved_rotation,
            // The motion threshold as two standard deviations.
            residual_accel_mps2: 0.5 * self.settings.moving_accel_mps2,
        };
        let change = self
            .body_bias
            .update(w_mid, dw_rad_s, accel_mps2, dt_s, still, &noise)?;
        let f_c = self.corrected(accel_mps2);
        if still && change.norm() >= BODY_BIAS_RELEVEL_MPS2 {
            let before = self.nav_accel((Vector3::from(f_c) + change).into());
            self.attitude
                .relevel(self.corrected(self.zupt.mean_accel_mps2()));
            let shift = self.nav_accel(f_c) - before;
            if !shift.iter().all(|v| v.is_finite()) {
                return Err(EstimatorError::NonFinite);
            }
            for (i, kf) in self.axes.iter_mut().enumerate() {
                let mut x = *kf.state();
                x[2] += shift[i];
                kf.set_state(x)?;
            }
            self.a_nav_prev += shift;
        }
        Ok(f_c)
    }

    fn nav_accel(&self, accel_mps2: [f32; 3]) -> Vector3<f32> {
        self.attitude.q_nb() * Vector3::from(accel_mps2) - Vector3::new(0.0, 0.0, self.gravity_mps2)
    }

    /// The window cannot see a slow push; the orientation can: the specific force, rotated
    /// into ENU with gravity and the bias removed, is within the threshold plus three
    /// standard deviations of the bias estimate (so a tilt error the filter knows it has
    /// does not read as motion for ever). Unaccelerated: this and the detector says still.
    ///
    /// Also returns whether it is within the threshold itself, the bias's doubt left out.
    fn matches_gravity(&self, accel_mps2: [f32; 3]) -> (bool, bool) {
        let residual = self.residual(accel_mps2);
        let threshold = self.settings.moving_accel_mps2;
        let within = (0..3).all(|i| {
            let sigma_b = libm::sqrtf(self.axes[i].covariance()[(2, 2)].max(0.0));
            residual[i].abs() < threshold + 3.0 * sigma_b
        });
        (within, residual.iter().all(|r| r.abs() < threshold))
    }

    /// The specific force rotated into ENU with gravity and the estimated bias removed, m/s²:
    /// zero for a still board whose orientation is right.
    fn residual(&self, accel_mps2: [f32; 3]) -> Vector3<f32> {
        self.nav_accel(accel_mps2) - Vector3::from(self.axis_states(2))
    }

    /// State `k` (0 position, 1 velocity, 2 bias) of the three ENU axes.
    fn axis_states(&self, k: usize) -> [f32; 3] {
        [0, 1, 2].map(|i| self.axes[i].state()[k])
    }

    /// The estimate of a navigation step at `t_ns` from the filters and the attitude.
    fn navigation_estimate(&self, t_ns: i64, still: bool, unaccelerated: bool) -> Estimate {
        let q = self.attitude.q_nb();
        Estimate {
            t_ns,
            position_m: self.axis_states(0),
            velocity_mps: self.axis_states(1),
            accel_bias_mps2: self.axis_states(2),
            q_nb: [q.w, q.i, q.j, q.k],
            still,
            unaccelerated,
            status: Status::Navigating,
        }
    }

    /// Follows a disagreement between the detector (still) and the orientation (accelerating);
    /// true once it has lasted [`DeadReckoningSettings::relevel_after_s`] and stayed steady.
    fn disagrees_steadily(&mut self, t_ns: i64) -> bool {
        let r = self.nav_accel(self.corrected(self.zupt.mean_accel_mps2()));
        let d = self.disagreement.get_or_insert(Disagreement {
            since_ns: t_ns,
            low: r,
            high: r,
        });
        d.low = d.low.inf(&r);
        d.high = d.high.sup(&r);
        if (d.high - d.low).max() >= STEADY_DISAGREEMENT_MPS2 {
            // A push: look again from here.
            *d = Disagreement {
                since_ns: t_ns,
                low: r,
                high: r,
            };
        }
        elapsed_ns(d.since_ns, t_ns).unwrap_or(0) as f32 * 1e-9 >= self.settings.relevel_after_s
    }

    /// The detector has said still for a while and the orientation disagrees, steadily: the
    /// tilt is wrong. Level it on the window, apply `v = 0` without the gate (its position
    /// correction is what the velocity error implies) or, when the board is known to have
    /// been at rest since, go back to the position `rest_m` of then; restart the ENU bias.
    fn relevel(
        &mut self,
        t_ns: i64,
        accel_mps2: [f32; 3],
        rest_m: Option<Vector3<f32>>,
    ) -> Result<(), EstimatorError> {
        self.attitude
            .relevel(self.corrected(self.zupt.mean_accel_mps2()));
        let (h, r) = self.zupt_model();
        let mut axes = self.axes;
        for (i, kf) in axes.iter_mut().enumerate() {
            kf.update(&Vector1::new(0.0), &h, &r)?;
            let mut x = *kf.state();
            if let Some(p) = rest_m {
                x[0] = p[i];
            }
            x[2] = 0.0;
            let mut p = *kf.covariance();
            for j in 0..3 {
                p[(2, j)] = 0.0;
                p[(j, 2)] = 0.0;
            }
            p[(2, 2)] = self.settings.initial_bias_variance();
            kf.reset(x, p)?;
        }
        self.axes = axes;
        self.mark_levelled();
        self.disagreement = None;
        self.relevels += 1;
        self.a_nav_prev = self.nav_accel(accel_mps2);
        self.quiet_since_rest = true;
        self.estimate = self.navigation_estimate(t_ns, true, true);
        Ok(())
    }

    /// Turning on the spot: stopped, then turning without a sign of acceleration since (a
    /// turn during a move is not one, however the gate would judge it); or turning while the
    /// specific force has matched gravity closely for as long as a push lasts
    /// (`moving_accel_memory_s`: a push would have shown by now), as when a hand stops the
    /// board but keeps rocking it. A board tilted or turned while it glides matches gravity
    /// too, and its turn makes the velocity uncertain enough for the gate to let it be
    /// stopped, so this also needs the board to have turned by less than
    /// [`ROCKING_SWING_RAD`] since the specific force began to match quietly (a hand holding
    /// it rocks it back), or the filter to have known it stopped then ([`Self::known_stopped`]:
    /// turned on the spot as soon as it stopped). Either way the turn between samples must be
    /// fine enough to tell a turn from a push.
    fn turning_on_the_spot(&self, zupt: &ZuptState, w: [f32; 3], dt_s: f32) -> bool {
        self.settings.zupt_while_turning
            && !zupt.still
            && zupt.gyro_rms_rad_s > self.settings.zupt.gyro_rad_s
            && (self.quiet_since_rest
                || (self.matched_for_s >= self.settings.moving_accel_memory_s
                    && (self.quiet_turn_rad.norm() < ROCKING_SWING_RAD
                        || self.stopped_when_quiet == Some(true))))
            && self.resolves_rotation(w, dt_s)
    }

    /// The turn between two samples is fine enough for the ENU specific force to tell a turn
    /// from a push: the gravity it moves, `g·|ω|·dt`, is under the motion threshold.
    fn resolves_rotation(&self, w: [f32; 3], dt_s: f32) -> bool {
        crate::noise::G_MPS2 * Vector3::from(w).norm() * dt_s < self.settings.moving_accel_mps2
    }

    /// The tilt has just been levelled: the rotation the rocking bound counts starts again
    /// from here, and from the ENU bias variances the filters hold now.
    fn mark_levelled(&mut self) {
        self.turned_rad = Vector3::zeros();
        self.levelled_bias_var = [0, 1, 2].map(|i| self.axes[i].covariance()[(2, 2)]);
    }

    /// Bias random-walk densities per ENU axis for a step turning at `w` rad/s: rotation turns
    /// the gyro's scale and cross-axis errors into tilt error, which leaks gravity, and moves
    /// the accelerometer's unknown body-frame bias into new ENU directions.
    ///
    /// Both are fixed errors, so what they can add since the tilt was last levelled depends on
    /// the net rotation since then, not on how much the board has turned back and forth: at
    /// most `(g·ε)² + σ_body²` times its square. While the board turns (its rate over the
    /// detector's) and is not unaccelerated, the walk is held under that bound; a board
    /// rocked in the hand would otherwise grow a bias variance that lets its pushes move the
    /// bias and the position.
    fn bias_walk(&self, w: [f32; 3], dw_rad_s: f32, dt_s: f32, levelled: bool) -> [f32; 3] {
        let rate = Vector3::from(w).norm();
        let ge = crate::noise::G_MPS2 * self.settings.gyro_scale_error;
        let rot = ge * rate * libm::sqrtf(TILT_ERROR_MEMORY_S);
        // Only while it moves: at rest the bias is measured, and the walk is what lets the
        // velocity's doubt grow until a stop after drift is accepted.
        let turning = rate > self.settings.zupt.gyro_rad_s && !levelled;
        let bound = turning.then(|| {
            let body_var = if self.settings.body_bias_sigma_mps2 > 0.0 {
                self.body_bias.covariance().trace() / 3.0
            } else {
                0.0
            };
            (ge * ge + body_var) * self.turned_rad.norm_squared()
        });
        let alias = crate::noise::G_MPS2 * self.settings.unresolved_rotation * dw_rad_s;
        let k = self.settings.bias_random_walk();
        [0, 1, 2].map(|i| {
            let mut rot2 = rot * rot;
            if let Some(bound) = bound {
                let room = self.levelled_bias_var[i] + bound - self.axes[i].covariance()[(2, 2)];
                rot2 = rot2.min(room.max(0.0) / dt_s.max(1e-6));
            }
            libm::sqrtf(k[i] * k[i] + rot2 + alias * alias * dt_s)
        })
    }

    fn navigate(
        &mut self,
        t_ns: i64,
        gyro_rad_s: [f32; 3],
        accel_mps2: [f32; 3],
        zupt: ZuptState,
        moving: bool,
        step: Option<&mut Option<Step>>,
    ) -> Result<(), EstimatorError> {
        let dt_s = self
            .last
            .map_or(0.0, |l| elapsed_ns(l.t_ns, t_ns).unwrap_or(0) as f32 * 1e-9);
        let bias = self.zupt.gyro_bias_rad_s();
        let w = [0, 1, 2].map(|i| gyro_rad_s[i] - bias[i]);
        let f_c = self.corrected(accel_mps2);
        let quiet = self.track_gravity(f_c, w, moving, dt_s);
        if let Some(rest_m) = self.relevel_target(t_ns, zupt.still && !moving, quiet) {
            self.w_prev = w;
            return self.relevel(t_ns, f_c, rest_m);
        }
        self.quiet_since_rest &= quiet;
        let unaccelerated = zupt.still && quiet;
        let turning = self.turning_on_the_spot(&zupt, w, dt_s);
        // Trapezoidal rate over the interval: second-order accurate, which matters when the
        // board turns between samples of a 10 Hz recording.
        let w_mid = [0, 1, 2].map(|i| 0.5 * (w[i] + self.w_prev[i]));
        let dw = Vector3::from(w) - Vector3::from(self.w_prev);
        self.w_prev = w;
        let f_c = if self.settings.body_bias_sigma_mps2 > 0.0 {
            self.learn_body_bias(w_mid, dw.norm(), accel_mps2, dt_s, zupt.still && !moving)?
        } else {
            f_c
        };
        let (a_nav, handoff) = self.turn_attitude(w, w_mid, f_c, dt_s, unaccelerated);
        let k_b = self.bias_walk(w, dw.norm(), dt_s, unaccelerated);
        let mut axes = self.axes;
        self.predict(&mut axes, a_nav, handoff, k_b, dt_s)?;
        let zero_velocity = if unaccelerated {
            self.gate_zero_velocity(&mut axes, dt_s, true)?
        } else {
            turning && self.gate_zero_velocity(&mut axes, dt_s, false)?
        };
        self.quiet_since_rest |= zero_velocity && unaccelerated;
        let records = step.map(|s| &mut s.insert(Step::empty(dt_s)).axes);
        self.measure(
            &mut axes,
            a_nav,
            dt_s,
            unaccelerated,
            zero_velocity,
            records,
        )?;
        self.axes = axes;
        if zero_velocity && unaccelerated {
            self.last_rest = Some((t_ns, Vector3::from(self.axis_states(0))));
        }
        self.a_nav_prev = a_nav;
        self.estimate = self.navigation_estimate(t_ns, zero_velocity, unaccelerated);
        Ok(())
    }

    /// Whether the specific force `f_c` matches gravity quietly (never while `moving`);
    /// adds `dt_s` to the time it has matched gravity closely, or starts that count again;
    /// notes, when it begins to match quietly, whether the board was stopped then.
    fn track_gravity(&mut self, f_c: [f32; 3], w: [f32; 3], moving: bool, dt_s: f32) -> bool {
        let (quiet, matched) = self.matches_gravity(f_c);
        self.matched_for_s = if matched && !moving {
            self.matched_for_s + dt_s
        } else {
            0.0
        };
        if quiet && !moving {
            self.quiet_turn_rad += Vector3::from(w) * dt_s;
            if self.stopped_when_quiet.is_none() {
                self.stopped_when_quiet = Some(self.known_stopped());
            }
        } else {
            self.stopped_when_quiet = None;
            self.quiet_turn_rad = Vector3::zeros();
        }
        quiet && !moving
    }

    /// The orientation found wrong: after a gyro bias change (going back to the last rest
    /// position `p` if the board has been still since, `Some(Some(p))`), or while `still`
    /// after a body-bias reading was refused or a steady disagreement while not `quiet`
    /// (`Some(None)`: relevel where it is).
    /// `None`: it stands.
    ///
    /// Inlined: left out of line at opt-level "s", it took `Attitude::unturn` in with it
    /// (+344 bytes of flash on the Cortex-M4F, `bash bench/footprint.sh`).
    #[expect(
        clippy::option_option,
        reason = "three cases: it stands, relevel in place, relevel back to a rest position"
    )]
    #[inline]
    fn relevel_target(
        &mut self,
        t_ns: i64,
        still: bool,
        quiet: bool,
    ) -> Option<Option<Vector3<f32>>> {
        if self.zupt.bias_relearned() == self.relearned_seen {
            if still && self.body_bias.refused() != self.refused_seen {
                self.refused_seen = self.body_bias.refused();
                return Some(None);
            }
            if still && !quiet {
                self.disagrees_steadily(t_ns).then_some(None)
            } else {
                self.disagreement = None;
                None
            }
        } else {
            // The detector found its gyro bias wrong over a steady stretch: the board was
            // still, and the orientation turned by the old bias meanwhile.
            self.relearned_seen = self.zupt.bias_relearned();
            self.attitude.unturn(self.zupt.relearn_angle_rad());
            self.body_bias.forget_anchor();
            // Still since the last zero-velocity update if the stretch reaches back to it
            // (within the detector's window): the position has not changed since.
            let span_ns =
                ((self.zupt.relearn_span_s() + 2.0 * self.settings.zupt.window_s) * 1e9) as u64;
            Some(
                self.last_rest
                    .filter(|&(since_ns, _)| elapsed_ns(since_ns, t_ns).unwrap_or(0) <= span_ns)
                    .map(|(_, p)| p),
            )
        }
    }

    /// Turns the attitude by the mean rate `w_mid` over `dt_s`, levelling it on `f_c` (m/s²)
    /// when `unaccelerated`, and adds the turn by `w` to the one since the last levelling.
    /// Gives the ENU acceleration, m/s², and, after levelling, what the levelling moved out
    /// of it (m/s²), which the bias estimate must give up too.
    fn turn_attitude(
        &mut self,
        w: [f32; 3],
        w_mid: [f32; 3],
        f_c: [f32; 3],
        dt_s: f32,
        unaccelerated: bool,
    ) -> (Vector3<f32>, Option<Vector3<f32>>) {
        let f_b = Vector3::from(f_c);
        // Only a levelling step corrects the attitude beyond the gyro.
        let q_gyro = unaccelerated.then(|| {
            self.attitude.q_nb() * UnitQuaternion::from_scaled_axis(Vector3::from(w_mid) * dt_s)
        });
        self.attitude.update(w_mid, f_c, dt_s, unaccelerated);
        let a_nav = self.nav_accel(f_c);
        // Whatever the attitude corrected on its own (levelling) moved gravity's leak out of
        // the acceleration; move it out of the bias estimate too, so the two never fight.
        let handoff = q_gyro.map(|q| a_nav - (q * f_b - Vector3::new(0.0, 0.0, self.gravity_mps2)));
        if unaccelerated {
            self.mark_levelled();
        }
        self.turned_rad += Vector3::from(w) * dt_s;
        (a_nav, handoff)
    }

    /// Predicts the three axes over `dt_s`, driven by the interval's mean ENU acceleration
    /// ending at `a_nav` (m/s²), with bias random-walk densities `k_b`; a levelling's
    /// `handoff` (m/s²) moves into the bias estimates first.
    fn predict(
        &self,
        axes: &mut [KalmanFilter<f32, 3>; 3],
        a_nav: Vector3<f32>,
        handoff: Option<Vector3<f32>>,
        k_b: [f32; 3],
        dt_s: f32,
    ) -> Result<(), EstimatorError> {
        let u = (a_nav + self.a_nav_prev) * 0.5;
        let f = transition(dt_s);
        let b = Vector3::new(0.5 * dt_s * dt_s, dt_s, 0.0);
        let n_a = self.settings.accel_density();
        // Q = N_a²·(white-acceleration part) + K²·(bias-walk part), the parts shared by the
        // three axes (process_noise::position_velocity_bias, split).
        let q_accel = process_noise::white_noise_acceleration(dt_s, n_a);
        let q_walk = process_noise::position_velocity_bias(dt_s, 0.0, 1.0);
        for (i, kf) in axes.iter_mut().enumerate() {
            if let Some(handoff) = handoff {
                let mut x = *kf.state();
                x[2] += handoff[i];
                kf.set_state(x)?;
            }
            let mut q = q_walk * (k_b[i] * k_b[i]);
            q.fixed_view_mut::<2, 2>(0, 0).add_assign(&q_accel);
            kf.predict_with_input(&f, &b, &Vector1::new(u[i]), &q)?;
        }
        Ok(())
    }

    /// Zero velocity only if the filter agrees (a board gliding at constant speed reads like
    /// a still one): the joint NIS of the three axes against the gate. When refused and
    /// `coast`, the velocity uncertainty grows, so that a stop that lasts is eventually
    /// believed (not while turning: a turn during a move must not wear the gate down).
    fn gate_zero_velocity(
        &self,
        axes: &mut [KalmanFilter<f32, 3>; 3],
        dt_s: f32,
        coast: bool,
    ) -> Result<bool, EstimatorError> {
        if self.zero_velocity_nis(axes) < self.settings.zupt_gate {
            return Ok(true);
        }
        if !coast {
            return Ok(false);
        }
        let walk = self.settings.coast_velocity_walk_mps;
        let extra = Matrix3::from_diagonal(&Vector3::new(0.0, walk * walk * dt_s, 0.0));
        for kf in axes.iter_mut() {
            kf.add_process_noise(&extra)?;
        }
        Ok(false)
    }

    /// The filter's velocity is consistent with zero (the gate), and it knows its velocity
    /// well enough for that to mean something: the gate would refuse a glide at
    /// [`SLOWEST_GLIDE_MPS`] along any axis.
    fn known_stopped(&self) -> bool {
        let gate = self.settings.zupt_gate;
        self.zero_velocity_nis(&self.axes) < gate
            && self
                .axes
                .iter()
                .all(|kf| self.velocity_nis(kf, SLOWEST_GLIDE_MPS) >= gate)
    }

    /// The joint NIS of `v = 0` over the three axes, with each axis's own velocity.
    fn zero_velocity_nis(&self, axes: &[KalmanFilter<f32, 3>; 3]) -> f32 {
        axes.iter()
            .map(|kf| self.velocity_nis(kf, kf.state()[1]))
            .sum()
    }

    /// The NIS of `v = 0` on one axis whose velocity is `v_mps`: v² / (`P_vv` + R), with
    /// H = [0, 1, 0].
    fn velocity_nis(&self, kf: &KalmanFilter<f32, 3>, v_mps: f32) -> f32 {
        let r = self.settings.zupt_sigma_mps * self.settings.zupt_sigma_mps;
        v_mps * v_mps / (kf.covariance()[(1, 1)] + r)
    }

    fn zupt_model(&self) -> (Matrix1x3<f32>, Matrix1<f32>) {
        let s = self.settings.zupt_sigma_mps;
        (Matrix1x3::new(0.0, 1.0, 0.0), Matrix1::new(s * s))
    }

    /// The step's measurements: zero velocity, the bias while unaccelerated, and the
    /// velocity constraints of 1-D and 2-D; the step's records go to `records` if given.
    fn measure(
        &self,
        axes: &mut [KalmanFilter<f32, 3>; 3],
        a_nav: Vector3<f32>,
        dt_s: f32,
        unaccelerated: bool,
        zero_velocity: bool,
        mut records: Option<&mut [StepRecord<f32, 3>; 3]>,
    ) -> Result<(), EstimatorError> {
        let zero = Vector1::new(0.0);
        let (h, r) = self.zupt_model();
        let first_constrained = match self.settings.dims {
            Dims::One => 1,
            Dims::Two => 2,
            Dims::Three => 3,
        };
        let c = self.settings.constraint_sigma_mps;
        let rc = Matrix1::new(c * c);
        let n_a = self.settings.accel_density();
        let hb = Matrix1x3::new(0.0, 0.0, 1.0);
        let rb = Matrix1::new(n_a * n_a / dt_s.max(1e-6));
        for (i, kf) in axes.iter_mut().enumerate() {
            let (x_pred, p_pred) = (*kf.state(), *kf.covariance());
            if zero_velocity {
                kf.update(&zero, &h, &r)?;
            }
            if unaccelerated && self.settings.bias_from_unaccelerated {
                kf.update(&Vector1::new(a_nav[i]), &hb, &rb)?;
            } else if !unaccelerated && self.settings.moving_accel_sigma_mps2 > 0.0 {
                let sm = self.settings.moving_accel_sigma_mps2;
                let r = sm * sm * self.settings.moving_accel_memory_s / dt_s.max(1e-6);
                let y = a_nav[i] - kf.state()[2];
                if let Some(r) = huber_variance(y, kf.covariance()[(2, 2)], r) {
                    kf.update(&Vector1::new(a_nav[i]), &hb, &Matrix1::new(r))?;
                }
            }
            if i >= first_constrained {
                kf.update(&zero, &h, &rc)?;
            }
            if let Some(records) = records.as_deref_mut() {
                records[i] = StepRecord::new(x_pred, p_pred, *kf.state(), *kf.covariance());
            }
        }
        Ok(())
    }
}

/// Smooths one axis of a recorded run in place: `steps[k]` and `dt_s[k]` are the axis's
/// record and time step from [`DeadReckoning::update_recording`] for every navigation step, in
/// order.
///
/// # Errors
/// As [`rts_smooth`].
pub fn smooth_axis(steps: &mut [StepRecord<f32, 3>], dt_s: &[f32]) -> Result<(), KalmanError> {
    debug_assert_eq!(steps.len(), dt_s.len());
    rts_smooth(steps, |k| transition(dt_s.get(k).copied().unwrap_or(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_dropped_and_time_spans_them() {
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        dr.update(0, [0.0; 3], [0.0, 0.0, 9.8]).unwrap();
        let mut step = None;
        let e = dr
            .update_recording(1_000_000, [0.0; 3], [0.0, 0.0, 9.8], false, &mut step)
            .unwrap();
        assert_eq!(e.status, Status::Duplicate);
        assert_eq!(dr.duplicates_dropped(), 1);
        assert!(step.is_none());
        // A constant signal is not a fast poller: after 3 repeats, samples count again.
        for k in 2..5 {
            let e = dr.update(k * 1_000_000, [0.0; 3], [0.0, 0.0, 9.8]).unwrap();
            assert_eq!(
                e.status,
                if k < 4 {
                    Status::Duplicate
                } else {
                    Status::Startup
                }
            );
        }
        assert_eq!(dr.duplicates_dropped(), 3);
    }

    #[test]
    fn an_outlying_acceleration_counts_as_no_more_than_the_gate() {
        let (p, r) = (0.01, 0.45);
        // Within the gate the measurement keeps its own variance.
        assert_eq!(huber_variance(1.0, p, r), Some(r));
        assert_eq!(huber_variance(-1.0, p, r), Some(r));
        // Beyond it, the NIS is held at the gate, and the variance only grows.
        for y in [2.0_f32, -2.5, 10.0] {
            let r_y = huber_variance(y, p, r).unwrap();
            assert!(r_y > r, "{y}: {r_y}");
            let nis = y * y / (p + r_y);
            assert!((nis - MOVING_ACCEL_GATE).abs() < 1e-4, "{y}: {nis}");
        }
        // Continuous at the gate's edge.
        let edge = libm::sqrtf(MOVING_ACCEL_GATE * (p + r));
        assert!((huber_variance(edge * 1.0001, p, r).unwrap() - r).abs() < 1e-3);
        // So far out that the variance overflows: no measurement at all.
        assert_eq!(huber_variance(1e30, p, r), None);
    }

    #[test]
    fn an_absurd_acceleration_while_moving_is_not_an_error() {
        // Still for a second, then pushed, then one finite but absurd sample: the weight
        // that would overflow is skipped, and nothing turns NaN.
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        let mut t_ns = 0;
        for k in 0..200 {
            let a = if k < 100 { 0.0 } else { 0.5 };
            dr.update(t_ns, [0.0; 3], [a, 0.01 * (k % 2) as f32, 9.8])
                .unwrap();
            t_ns += 10_000_000;
        }
        let e = dr.update(t_ns, [0.0; 3], [1e30, 0.0, 9.8]).unwrap();
        assert_eq!(e.status, Status::Navigating);
        assert!(
            e.position_m
                .iter()
                .chain(&e.velocity_mps)
                .all(|v| v.is_finite()),
            "{e:?}"
        );
        assert!(
            dr.covariances()
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()))
        );
    }

    #[test]
    fn nothing_is_integrated_across_a_gap() {
        // The doc example's 0.4 m push, then an hour without samples, after which the board
        // reads 0.01 m/s² off: integrated across the gap that alone would be 65 km.
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        let dt_ns = 5_000_000;
        let mut t_ns = 0;
        for k in 0..1200_i64 {
            t_ns = k * dt_ns;
            let t = k as f32 * 0.005;
            let ax = if (2.0..3.0).contains(&t) {
                0.4
            } else if (3.0..4.0).contains(&t) {
                -0.4
            } else {
                0.0
            };
            dr.update(t_ns, [0.0; 3], [ax, 0.0, 9.80665]).unwrap();
        }
        // Turned on the spot by 0.5 rad about z.
        for k in 1..=200_i64 {
            dr.update(t_ns + k * dt_ns, [0.0, 0.0, 0.5], [0.0, 0.0, 9.80665])
                .unwrap();
        }
        t_ns += 200 * dt_ns;
        for k in 1..=200_i64 {
            dr.update(
                t_ns + k * dt_ns,
                [0.0; 3],
                [0.0, 0.01 * (k % 2) as f32, 9.80665],
            )
            .unwrap();
        }
        t_ns += 200 * dt_ns;
        let yaw = |e: &Estimate| 2.0 * libm::atan2f(e.q_nb[3], e.q_nb[0]);
        let before = dr.estimate().position_m;
        let yaw_before = yaw(&dr.estimate());
        assert!((before[0] - 0.4).abs() < 0.01, "{before:?}");
        assert!((yaw_before - 0.5).abs() < 0.01, "{yaw_before}");
        t_ns += 3_600_000_000_000;
        let after = dr.update(t_ns, [0.0; 3], [0.01, 0.0, 9.80665]).unwrap();
        assert_eq!(after.status, Status::Startup);
        assert_eq!(after.position_m, before);
        assert_eq!(dr.gaps(), 1);
        // Still again: navigation starts from where it was, and stays there.
        for k in 1..600_i64 {
            let e = dr
                .update(
                    t_ns + k * dt_ns,
                    [0.0; 3],
                    [0.01 * (k % 2) as f32, 0.0, 9.80665],
                )
                .unwrap();
            assert!((e.position_m[0] - before[0]).abs() < 0.01, "{k}: {e:?}");
        }
        assert_eq!(dr.estimate().status, Status::Navigating);
        // The heading carries on too.
        assert!((yaw(&dr.estimate()) - yaw_before).abs() < 1e-3);
        // A 0.45 s step (the lab's 2.2 Hz capture) is a sample period, not a gap.
        dr.update(
            t_ns + 600 * dt_ns + 450_000_000,
            [0.0; 3],
            [0.0, 0.0, 9.80665],
        )
        .unwrap();
        assert_eq!(dr.gaps(), 1);
        assert_eq!(dr.estimate().status, Status::Navigating);
    }

    #[test]
    fn bad_samples_are_errors() {
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        dr.update(10, [0.0; 3], [0.0, 0.0, 9.8]).unwrap();
        assert_eq!(
            dr.update(20, [0.0, f32::INFINITY, 0.0], [0.0; 3]),
            Err(EstimatorError::NonFinite)
        );
        assert!(matches!(
            dr.update(5, [0.0; 3], [0.0, 0.0, 9.7]),
            Err(EstimatorError::TimeBackwards { .. })
        ));
    }

    #[test]
    fn time_backwards_reads_in_seconds() {
        extern crate std;
        use std::string::ToString as _;
        let e = EstimatorError::TimeBackwards {
            previous_ns: 1_505_000_000,
            t_ns: 0,
        };
        assert_eq!(
            e.to_string(),
            "time goes backwards: 0.000000 s after 1.505000 s"
        );
    }

    #[test]
    fn settings_check_names_a_prior_that_is_not_finite() {
        let bad = |f: fn(&mut DeadReckoningSettings)| {
            let mut s = DeadReckoningSettings::default();
            f(&mut s);
            s.check()
        };
        assert_eq!(DeadReckoningSettings::default().check(), Ok(()));
        assert_eq!(
            bad(|s| s.zupt_sigma_mps = f32::NAN),
            Err(EstimatorError::Setting("zupt_sigma_mps"))
        );
        assert_eq!(
            bad(|s| s.body_bias_sigma_mps2 = f32::INFINITY),
            Err(EstimatorError::Setting("body_bias_sigma_mps2"))
        );
        // Finite, but its square (the variance) is not.
        assert_eq!(
            bad(|s| s.level_sigma_mps2 = 1e20),
            Err(EstimatorError::Setting("level_sigma_mps2"))
        );
        assert_eq!(
            bad(|s| s.noise.accel.bias_instability = [f32::NAN; 3]),
            Err(EstimatorError::Setting("noise.accel.bias_instability"))
        );
    }

    #[test]
    fn a_bad_setting_is_an_error_when_navigation_would_start() {
        let mut dr = DeadReckoning::new(DeadReckoningSettings {
            zupt_sigma_mps: f32::NAN,
            ..DeadReckoningSettings::default()
        });
        // Still samples: waiting until the detector has learned its references, then refused.
        let bad = Err(EstimatorError::Setting("zupt_sigma_mps"));
        let mut refused_from = None;
        for k in 0..400_i64 {
            let r = dr.update(k * 10_000_000, [0.0; 3], [0.0, 0.0, 9.8 + 1e-5 * k as f32]);
            match refused_from {
                None if r.is_ok() => assert_eq!(r.map(|e| e.status), Ok(Status::Startup)),
                None => {
                    assert_eq!(r, bad, "{k}");
                    refused_from = Some(k);
                }
                Some(_) => assert_eq!(r, bad, "{k}"),
            }
        }
        assert!(refused_from.is_some_and(|k| k > 10), "{refused_from:?}");
        assert_eq!(dr.estimate().status, Status::Startup);
        assert_eq!(dr.estimate().position_m, [0.0; 3]);
    }

    #[test]
    #[should_panic(expected = "body_bias_sigma_mps2 is not finite")]
    fn a_bad_body_bias_sigma_panics_at_construction() {
        let _ = DeadReckoning::new(DeadReckoningSettings {
            body_bias_sigma_mps2: f32::NAN,
            ..DeadReckoningSettings::default()
        });
    }

    #[test]
    fn extreme_timestamps_do_not_overflow() {
        use crate::gyro_integration::StartBias;
        use crate::seed::{Seed, SeedDims, SeedSettings};
        use crate::zupt::ZuptSettings;

        assert_eq!(elapsed_ns(i64::MIN, i64::MAX), Ok(u64::MAX));
        // 2⁶³ ns (292 years) is a gap: navigation starts again, from where it was.
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        let status = [(i64::MIN, 9.8), (0, 9.81), (i64::MAX, 9.79)]
            .map(|(t, z)| dr.update(t, [0.0; 3], [0.0, 0.0, z]).map(|e| e.status));
        assert_eq!(
            status,
            [
                Ok(Status::Startup),
                Ok(Status::Navigating),
                Ok(Status::Startup)
            ]
        );
        assert_eq!(dr.gaps(), 1);
        assert_eq!(dr.estimate().position_m, [0.0; 3]);
        assert_eq!(
            dr.update(i64::MIN, [0.0; 3], [0.0, 0.0, 9.7]),
            Err(EstimatorError::TimeBackwards {
                previous_ns: i64::MAX,
                t_ns: i64::MIN
            })
        );
        // The seed preset integrates straight through: a 292-year step is finite in f64.
        let mut seed = Seed::new(SeedSettings::<f64>::new(SeedDims::Three));
        for t in [i64::MIN, 0, i64::MAX] {
            assert!(seed.update(t, [0.0; 3], [0.0, 0.0, 9.8]).is_ok(), "{t}");
        }
        assert!(matches!(
            seed.update(0, [0.0; 3], [0.0, 0.0, 9.8]),
            Err(EstimatorError::TimeBackwards { .. })
        ));
        // The detector and the start bias have no errors: they must simply not overflow.
        let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
        let mut bias = StartBias::new(1.0);
        for t in [i64::MIN, 0, i64::MAX] {
            zupt.update(t, [0.0; 3], [0.0, 0.0, 9.8]);
            bias.update(t, &Vector3::new(0.0, 0.0, 0.01));
        }
        assert!(bias.done());
        assert_eq!(bias.bias_rad_s(), Vector3::new(0.0, 0.0, 0.01));
    }

    #[test]
    fn startup_waits_for_a_still_period_or_times_out() {
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        for k in 0..50 {
            let e = dr
                .update(k * 10_000_000, [0.0; 3], [0.0, 0.01 * (k % 2) as f32, 9.8])
                .unwrap();
            assert_eq!(e.status, Status::Startup, "{k}");
        }
        let mut moving = DeadReckoning::new(DeadReckoningSettings::default());
        let mut last = Status::Startup;
        for k in 0..400_i64 {
            let a = if k % 2 == 0 { 1.0 } else { -1.0 };
            last = moving
                .update(k * 10_000_000, [0.0; 3], [a, 0.0, 9.8])
                .unwrap()
                .status;
        }
        assert_eq!(last, Status::Navigating);
    }
}
