//! Zero-velocity detection: a SHOE-style detector with thresholds in physical units.
//!
//! The stance hypothesis optimal estimator (SHOE, Skog et al., "Zero-velocity detection — an
//! algorithm evaluation", IEEE TBME 2010) declares the board still when, over a short window
//! of samples, the specific force stays on one direction with the magnitude of gravity and the
//! angular rate stays at zero:
//!
//! ```text
//! T = (1/n) Σ ‖aₖ − g·ā/‖ā‖‖² / σ_a²  +  (1/n) Σ ‖ωₖ − b_ω‖² / σ_ω²   <   1
//! ```
//!
//! Here `σ_a` ([`ZuptSettings::accel_mps2`], m/s²) and `σ_ω` ([`ZuptSettings::gyro_rad_s`],
//! rad/s) are the RMS accelerometer deviation and RMS angular rate that, each on its own, put
//! the board at the threshold; `T` is reported so callers can see the margin. The window is a
//! duration ([`ZuptSettings::window_s`]), so the detector behaves the same at 10 Hz and at
//! 1 kHz (at least [`ZuptSettings::min_samples`] and at most `W` samples are held).
//!
//! Two quantities the formula needs are learned rather than assumed, because a real
//! accelerometer's magnitude at rest is rarely 9.80665 m/s² (scale and offset errors of 1–2%)
//! and a real gyroscope's zero-rate offset reaches several °/s: once the window has been
//! *steady* (accelerometer and gyroscope variances under the thresholds) for
//! [`ZuptSettings::learn_after_s`], the window's mean |a| becomes the gravity reference and its
//! mean ω the gyro bias; after that, every still sample refines both (a running mean over up
//! to the last 10 s of still time). Until then the detector reports [`Zupt::learned`] = false
//! and never says still. The accelerometer's offsets and scale errors also make |a| at rest
//! depend on the attitude (by 0.09 m/s² on its side for a simulated datasheet part, over the
//! threshold): a window that stays steady and not rotating, off only in magnitude, for
//! [`ZuptSettings::relearn_after_s`] is a new attitude, and its |a| the gravity reference
//! from then on ([`Zupt::gravity_relearned`]).
//!
//! A gyro's zero-rate output can also move while the board sits still (a reset, a supply
//! glitch; up to its ±5 °/s turn-on spread), after which nothing would look still again. A
//! steady window whose rate stays off the bias, while gravity does not swing in the body
//! frame as that rate would swing it, is such a change: after
//! [`ZuptSettings::relearn_after_s`] the bias is learned again
//! ([`Zupt::bias_relearned`], [`Zupt::relearn_angle_rad`]). An offset about the vertical,
//! which a steady turn on the spot also gives, waits for
//! [`ZuptSettings::relearn_vertical_after_s`]; neither takes more than 0.1 rad/s.
//!
//! What an IMU cannot tell apart: a board at rest and one gliding at constant velocity read
//! the same, and a constant acceleration along the window looks, to the window alone, like a
//! slightly tilted rest. "Still" here means *unaccelerated and not rotating*; the estimator
//! ([`crate::dead_reckoning`]) decides whether that means zero velocity (its velocity
//! estimate must agree) and checks the acceleration against its own orientation.
//!
//! Sums are kept relative to a recentred reference and recomputed from the window every `W`
//! samples, so a sample costs O(1) and rounding does not accumulate in `f32`.
//!
//! ```
//! use fusion_core::zupt::{Zupt, ZuptSettings};
//!
//! let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
//! let mut t_ns = 0;
//! for _ in 0..200 {
//!     // 1 s still at 200 Hz, gyro offset 0.05 rad/s, accelerometer reads 9.9 m/s².
//!     zupt.update(t_ns, [0.0, 0.0, 0.05], [0.0, 0.0, 9.9]);
//!     t_ns += 5_000_000;
//! }
//! assert!(zupt.state().still);
//! assert!((zupt.gyro_bias_rad_s()[2] - 0.05).abs() < 1e-6);
//! let moving = zupt.update(t_ns, [0.0, 0.0, 0.05], [0.8, 0.0, 9.9]);
//! assert!(!moving.still);
//! ```

use nalgebra::Vector3;

use crate::dead_reckoning::elapsed_ns;

/// The gravity reference and the gyro bias average over at most this much still time, s.
const BIAS_MEMORY_S: f32 = 10.0;

/// Largest change of the gyro bias learned again without a still period, rad/s (5.7 °/s:
/// the ICM-20948's ±5 °/s zero-rate tolerance). A steadier, faster rate is a turn.
const MAX_BIAS_CHANGE_RAD_S: f32 = 0.1;

/// A rotation that would have swung gravity by this much in the body frame is one the
/// accelerometer can confirm or deny, rad (1.1°: twenty times the window mean's noise).
const MIN_SWING_RAD: f32 = 0.02;

/// Settings of the zero-velocity detector, physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ZuptSettings {
    /// Window length, s. Default 0.2 s: shorter than a stop, longer than a hand's tremor.
    pub window_s: f32,
    /// RMS deviation of the specific force from gravity that alone reaches the threshold,
    /// m/s². Default 0.06 m/s²: well above the ICM-20948's noise (≈ 0.02 m/s² RMS at 225 Hz
    /// with the 50 Hz filter) and below a push by hand (0.1–1 m/s²).
    pub accel_mps2: f32,
    /// RMS angular rate (bias removed) that alone reaches the threshold, rad/s. Default
    /// 0.02 rad/s (1.1 °/s): ten times the gyro noise, below the wobble of a moved board.
    pub gyro_rad_s: f32,
    /// A window steady this long updates the gravity reference and the gyro bias, s.
    /// Default 0.5 s.
    pub learn_after_s: f32,
    /// The window holds at least this many samples, whatever its duration: a variance needs a
    /// few, and at 2–10 Hz a 0.2 s window would hold one. Default 3.
    pub min_samples: usize,
    /// A steady window whose rate stays off the learned bias this long while gravity stays
    /// put in the body frame (a rotation would have swung it) means the gyro's zero-rate
    /// output has changed (a reset, a supply glitch): the bias is learned again, s. A steady,
    /// unrotating window off the gravity reference in magnitude this long is a new attitude:
    /// the reference is learned again. Default 1 s (a turn at the smallest rate seen would
    /// have swung gravity by 1.1°; a hand does not push that evenly that long).
    pub relearn_after_s: f32,
    /// The same for an offset along gravity, which a steady turn about the vertical would
    /// also give: only after this long, s. Default 10 s.
    pub relearn_vertical_after_s: f32,
}

impl Default for ZuptSettings {
    fn default() -> Self {
        Self {
            window_s: 0.2,
            accel_mps2: 0.06,
            gyro_rad_s: 0.02,
            learn_after_s: 0.5,
            min_samples: 3,
            relearn_after_s: 1.0,
            relearn_vertical_after_s: 10.0,
        }
    }
}

/// What the detector says about the latest window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ZuptState {
    /// The board is still (zero velocity).
    pub still: bool,
    /// The SHOE statistic `T` (still below 1); 0 before anything is learned.
    pub statistic: f32,
    /// RMS deviation of the specific force from the learned gravity along its mean
    /// direction, m/s².
    pub accel_rms_mps2: f32,
    /// RMS angular rate after removing the learned bias, rad/s.
    pub gyro_rms_rad_s: f32,
    /// Samples in the window.
    pub samples: usize,
}

/// One sample in the window. Its time is kept as the gap since the sample before it (28
/// bytes an entry instead of 32 with an absolute `i64`: the window is most of a device's
/// estimator); a gap over `u32::MAX` ns (4.3 s) counts as that much, far beyond any window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Entry {
    gap_ns: u32,
    a: [f32; 3],
    w: [f32; 3],
}

/// Centred running sums over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sums {
    a: Vector3<f32>,
    a2: f32,
    w: Vector3<f32>,
    w2: f32,
}

/// A steady stretch whose rate is off the learned bias: a turn, or a changed bias.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Offset {
    /// Time the offset has lasted, s.
    elapsed_s: f32,
    /// Gravity's direction in the body frame when it began.
    up0: Vector3<f32>,
    /// The rate less the bias, integrated since, rad.
    angle: Vector3<f32>,
}

/// How long, s, a condition of the window has held at `t_ns`: since the start of the window
/// (`window_ns` long) it was first seen in, which `since` keeps.
fn held_s(since: &mut Option<i64>, window_ns: i64, t_ns: i64) -> f32 {
    let since = *since.get_or_insert(t_ns.saturating_sub(window_ns));
    elapsed_ns(since, t_ns).unwrap_or(0) as f32 * 1e-9
}

/// A zero-velocity detector over a window of up to `W` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zupt<const W: usize = 256> {
    settings: ZuptSettings,
    ring: [Entry; W],
    /// Index of the oldest entry.
    head: usize,
    len: usize,
    /// Time from the oldest entry to the newest, ns (their gaps summed).
    span_ns: i64,
    pushes_since_refresh: usize,
    centre_a: Vector3<f32>,
    centre_w: Vector3<f32>,
    sums: Sums,
    steady_since_ns: Option<i64>,
    last_ns: Option<i64>,
    learned: bool,
    /// Still time the references average over, s.
    learned_s: f32,
    gravity_mps2: f32,
    gyro_bias: Vector3<f32>,
    state: ZuptState,
    offset: Option<Offset>,
    relearned: u32,
    relearn_angle: Vector3<f32>,
    relearn_s: f32,
    /// Since when a steady, unrotating window's magnitude has been off the gravity reference.
    off_gravity_since_ns: Option<i64>,
    gravity_relearned: u32,
}

impl<const W: usize> Zupt<W> {
    /// A detector that has seen nothing yet.
    #[must_use]
    pub fn new(settings: ZuptSettings) -> Self {
        const { assert!(W >= 2, "the window needs room for two samples") };
        Self {
            settings,
            ring: [Entry::default(); W],
            head: 0,
            len: 0,
            span_ns: 0,
            pushes_since_refresh: 0,
            centre_a: Vector3::zeros(),
            centre_w: Vector3::zeros(),
            sums: Sums::default(),
            steady_since_ns: None,
            last_ns: None,
            learned: false,
            learned_s: 0.0,
            gravity_mps2: crate::noise::G_MPS2,
            gyro_bias: Vector3::zeros(),
            state: ZuptState::default(),
            offset: None,
            relearned: 0,
            relearn_angle: Vector3::zeros(),
            relearn_s: 0.0,
            off_gravity_since_ns: None,
            gravity_relearned: 0,
        }
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &ZuptSettings {
        &self.settings
    }

    /// The latest decision.
    #[must_use]
    pub fn state(&self) -> ZuptState {
        self.state
    }

    /// True once a steady period has set the gravity reference and the gyro bias.
    #[must_use]
    pub fn learned(&self) -> bool {
        self.learned
    }

    /// The learned magnitude of gravity as this accelerometer reads it, m/s².
    #[must_use]
    pub fn gravity_mps2(&self) -> f32 {
        self.gravity_mps2
    }

    /// The learned gyroscope bias, rad/s, body frame.
    #[must_use]
    pub fn gyro_bias_rad_s(&self) -> [f32; 3] {
        self.gyro_bias.into()
    }

    /// Before the bias is learned, while the window is steady: its mean rate, rad/s, body
    /// frame, which is what the bias will be learned as if the window stays steady. A filter
    /// started at once can subtract it rather than integrate the whole bias meanwhile.
    /// `None` once the bias is learned, or while the window is not steady.
    #[must_use]
    pub fn provisional_gyro_bias_rad_s(&self) -> Option<[f32; 3]> {
        (!self.learned && self.steady_since_ns.is_some()).then(|| self.mean_w().into())
    }

    /// How many times the gyro bias was learned again after a change (see
    /// [`ZuptSettings::relearn_after_s`]).
    #[must_use]
    pub fn bias_relearned(&self) -> u32 {
        self.relearned
    }

    /// How many times the gravity reference was learned again at a new attitude.
    #[must_use]
    pub fn gravity_relearned(&self) -> u32 {
        self.gravity_relearned
    }

    /// The rotation the old bias made a gyro integration turn by, over the stretch that
    /// showed the change (body frame, rad): an orientation integrated meanwhile can take it
    /// back.
    #[must_use]
    pub fn relearn_angle_rad(&self) -> [f32; 3] {
        self.relearn_angle.into()
    }

    /// How long that stretch lasted, s: the board was still for at least this long.
    #[must_use]
    pub fn relearn_span_s(&self) -> f32 {
        self.relearn_s
    }

    /// Mean specific force over the window, m/s², body frame.
    #[must_use]
    pub fn mean_accel_mps2(&self) -> [f32; 3] {
        self.mean_a().into()
    }

    fn n(&self) -> f32 {
        self.len.max(1) as f32
    }

    fn mean_a(&self) -> Vector3<f32> {
        self.centre_a + self.sums.a / self.n()
    }

    fn mean_w(&self) -> Vector3<f32> {
        self.centre_w + self.sums.w / self.n()
    }

    fn entry(&self, i: usize) -> &Entry {
        &self.ring[(self.head + i) % W]
    }

    fn add(&mut self, e: &Entry, sign: f32) {
        let a = Vector3::from(e.a) - self.centre_a;
        let w = Vector3::from(e.w) - self.centre_w;
        self.sums.a += a * sign;
        self.sums.a2 += a.norm_squared() * sign;
        self.sums.w += w * sign;
        self.sums.w2 += w.norm_squared() * sign;
    }

    /// Recentres on the window mean and recomputes the sums exactly.
    fn refresh(&mut self) {
        self.centre_a = self.mean_a();
        self.centre_w = self.mean_w();
        self.sums = Sums::default();
        for i in 0..self.len {
            let e = *self.entry(i);
            self.add(&e, 1.0);
        }
        self.pushes_since_refresh = 0;
    }

    /// Feeds one sample: time (ns), body angular rate (rad/s), body specific force (m/s²).
    /// Samples must come in time order (one before the previous counts as no time passing);
    /// the caller drops duplicates and non-finite values.
    pub fn update(&mut self, t_ns: i64, gyro_rad_s: [f32; 3], accel_mps2: [f32; 3]) -> ZuptState {
        let elapsed = self.last_ns.map_or(0, |l| elapsed_ns(l, t_ns).unwrap_or(0));
        let dt_s = elapsed as f32 * 1e-9;
        let gap_ns = u32::try_from(elapsed).unwrap_or(u32::MAX);
        self.last_ns = Some(t_ns);
        let e = Entry {
            gap_ns,
            a: accel_mps2,
            w: gyro_rad_s,
        };
        if self.len == 0 {
            self.centre_a = Vector3::from(accel_mps2);
            self.centre_w = Vector3::from(gyro_rad_s);
        }
        if self.len == W {
            self.pop_oldest();
        }
        self.ring[(self.head + self.len) % W] = e;
        if self.len > 0 {
            self.span_ns += i64::from(gap_ns);
        }
        self.len += 1;
        self.add(&e, 1.0);
        let window_ns = (self.settings.window_s * 1e9) as i64;
        let keep = self.settings.min_samples.clamp(1, W);
        while self.len > keep && self.span_ns > window_ns {
            self.pop_oldest();
        }
        self.pushes_since_refresh += 1;
        if self.pushes_since_refresh >= W {
            self.refresh();
        }
        self.decide(
            t_ns,
            dt_s,
            Vector3::from(gyro_rad_s),
            Vector3::from(accel_mps2).norm(),
        )
    }

    fn decide(
        &mut self,
        t_ns: i64,
        dt_s: f32,
        w_now: Vector3<f32>,
        accel_now_norm: f32,
    ) -> ZuptState {
        let n = self.n();
        let s = self.settings;
        let mean_da = self.sums.a / n;
        let mean_dw = self.sums.w / n;
        // Variances about the window means (centred sums keep them accurate in f32).
        let var_a = (self.sums.a2 / n - mean_da.norm_squared()).max(0.0);
        let var_w = (self.sums.w2 / n - mean_dw.norm_squared()).max(0.0);
        let mean_a = self.mean_a();
        let mean_w = self.mean_w();
        let steady = var_a < s.accel_mps2 * s.accel_mps2 && var_w < s.gyro_rad_s * s.gyro_rad_s;
        if !steady {
            self.steady_since_ns = None;
        } else if !self.learned {
            let window_ns = self.window_ns();
            if held_s(&mut self.steady_since_ns, window_ns, t_ns) >= s.learn_after_s {
                self.gravity_mps2 = mean_a.norm();
                self.gyro_bias = mean_w;
                self.learned_s = s.window_s;
                self.learned = true;
            }
        }
        // SHOE: variance plus the squared offsets of the means from the references.
        let offset = mean_a.norm() - self.gravity_mps2;
        let accel_ms = var_a + offset * offset;
        let gyro_ms = var_w + (mean_w - self.gyro_bias).norm_squared();
        let statistic =
            accel_ms / (s.accel_mps2 * s.accel_mps2) + gyro_ms / (s.gyro_rad_s * s.gyro_rad_s);
        let still = self.learned && statistic < 1.0;
        let accel_still = accel_ms < s.accel_mps2 * s.accel_mps2;
        if self.learned
            && steady
            && accel_still
            && !still
            && (mean_w - self.gyro_bias).norm() < MAX_BIAS_CHANGE_RAD_S
        {
            self.follow_offset(dt_s, w_now, mean_a);
        } else {
            self.offset = None;
        }
        let rotating = gyro_ms >= s.gyro_rad_s * s.gyro_rad_s;
        self.follow_gravity(t_ns, self.learned && steady && !still && !rotating, mean_a);
        if still {
            // Average over all the still time seen (up to the last 10 s): a 2 s start-up
            // hold gives a 2 s mean, not a window's.
            self.learned_s = (self.learned_s + dt_s).min(BIAS_MEMORY_S);
            let alpha = (dt_s / self.learned_s).clamp(0.0, 1.0);
            self.gravity_mps2 += alpha * (accel_now_norm - self.gravity_mps2);
            self.gyro_bias += (w_now - self.gyro_bias) * alpha;
        }
        self.state = ZuptState {
            still,
            statistic: if self.learned { statistic } else { 0.0 },
            accel_rms_mps2: libm::sqrtf(accel_ms),
            gyro_rms_rad_s: libm::sqrtf(gyro_ms),
            samples: self.len,
        };
        self.state
    }

    /// The gravity reference is |a| at the attitude it was learned at; an accelerometer's
    /// offsets and scale errors make |a| at rest depend on the attitude (0.09 m/s² on its side
    /// for a simulated datasheet part), beyond the threshold, and nothing would look still
    /// there. A window that is steady and not rotating, only off in magnitude, for
    /// [`ZuptSettings::relearn_after_s`] is that: a hand does not push that evenly that long.
    /// Learns the reference again ([`Zupt::gravity_relearned`]); `off` says whether the window
    /// is such.
    fn follow_gravity(&mut self, t_ns: i64, off: bool, mean_a: Vector3<f32>) {
        if !off {
            self.off_gravity_since_ns = None;
            return;
        }
        let window_ns = self.window_ns();
        if held_s(&mut self.off_gravity_since_ns, window_ns, t_ns) >= self.settings.relearn_after_s
        {
            self.gravity_mps2 = mean_a.norm();
            self.learned_s = self.settings.window_s;
            self.gravity_relearned += 1;
            self.off_gravity_since_ns = None;
        }
    }

    /// A steady window off the learned rate: if gravity has not moved in the body frame as a
    /// rotation by the integrated offset would have moved it, the bias has changed.
    fn follow_offset(&mut self, dt_s: f32, w_now: Vector3<f32>, mean_a: Vector3<f32>) {
        let Some(up) = mean_a.try_normalize(1e-3) else {
            self.offset = None;
            return;
        };
        let bias = self.gyro_bias;
        let o = self.offset.get_or_insert(Offset {
            elapsed_s: 0.0,
            up0: up,
            angle: Vector3::zeros(),
        });
        o.angle += (w_now - bias) * dt_s;
        o.elapsed_s += dt_s;
        let age_s = o.elapsed_s;
        // How far a real rotation would have swung gravity, and how far it moved.
        let swing = o.angle.cross(&o.up0).norm();
        let moved = o.up0.cross(&up).norm();
        let changed = if swing >= MIN_SWING_RAD {
            age_s >= self.settings.relearn_after_s && moved < 0.25 * swing
        } else {
            age_s >= self.settings.relearn_vertical_after_s
        };
        if changed {
            self.gyro_bias += o.angle / age_s;
            self.learned_s = age_s.min(BIAS_MEMORY_S);
            self.relearned += 1;
            self.relearn_angle = o.angle;
            self.relearn_s = age_s;
            self.offset = None;
        } else if swing >= MIN_SWING_RAD && moved >= 0.5 * swing {
            // Gravity followed the gyro: a real turn. Look again from here.
            self.offset = None;
        }
    }

    fn window_ns(&self) -> i64 {
        self.span_ns
    }

    /// Drops the oldest entry; the span loses the gap to the one after it.
    fn pop_oldest(&mut self) {
        let old = *self.entry(0);
        self.add(&old, -1.0);
        if self.len > 1 {
            self.span_ns -= i64::from(self.entry(1).gap_ns);
        }
        self.head = (self.head + 1) % W;
        self.len -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic noise in [-1, 1).
    fn noise(k: u64) -> f32 {
        let x = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }

    fn feed<const W: usize>(
        z: &mut Zupt<W>,
        rate_hz: f64,
        seconds: f64,
        f: impl Fn(f64, u64) -> ([f32; 3], [f32; 3]),
    ) -> usize {
        let n = (rate_hz * seconds) as u64;
        let t0 = z.last_ns.unwrap_or(0);
        let mut still = 0;
        for k in 1..=n {
            let t = k as f64 / rate_hz;
            let (w, a) = f(t, k);
            if z.update(t0 + (t * 1e9) as i64, w, a).still {
                still += 1;
            }
        }
        still
    }

    #[test]
    fn the_provisional_bias_is_the_steady_windows_rate_until_learned() {
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        let still = |_, k| ([0.04 + 0.002 * noise(k), -0.03, 0.0], [0.0, 0.0, 9.81]);
        feed(&mut z, 225.0, 0.3, still);
        assert!(!z.learned());
        let b = z.provisional_gyro_bias_rad_s().expect("a steady window");
        assert!(
            (b[0] - 0.04).abs() < 1e-3 && (b[1] + 0.03).abs() < 1e-6,
            "{b:?}"
        );
        // Shaken: not steady, so no provisional bias.
        feed(&mut z, 225.0, 0.1, |_, k| {
            ([0.5 * noise(k), 0.0, 0.0], [0.0, 0.0, 9.81])
        });
        assert_eq!(z.provisional_gyro_bias_rad_s(), None);
        // Learned: the learned bias takes over.
        feed(&mut z, 225.0, 1.0, still);
        assert!(z.learned());
        assert_eq!(z.provisional_gyro_bias_rad_s(), None);
    }

    #[test]
    fn still_board_with_biases_is_still_at_any_rate() {
        for rate in [10.0, 100.0, 225.0, 1000.0] {
            let mut z: Zupt = Zupt::new(ZuptSettings::default());
            let still = feed(&mut z, rate, 3.0, |_, k| {
                let n = 0.02 * noise(k);
                (
                    [0.08 + 0.002 * n, -0.03, 0.01],
                    [0.3 + n, -0.2 - n, 9.95 + n],
                )
            });
            let n = (rate * 3.0) as usize;
            assert!(z.learned(), "{rate} Hz");
            assert!(still > n * 3 / 4, "{rate} Hz: {still} of {n}");
            assert!(
                (z.gravity_mps2() - 9.9571).abs() < 0.01,
                "{}",
                z.gravity_mps2()
            );
            assert!((z.gyro_bias_rad_s()[0] - 0.08).abs() < 1e-3);
        }
    }

    #[test]
    fn the_window_spans_its_samples_across_a_long_pause() {
        // 200 Hz, then a 10 s pause (more than a gap's 4.3 s field holds), then 200 Hz again:
        // right after the pause the window keeps its minimum of samples, then fills back to
        // 0.2 s, and its span is the samples' own.
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        let still = |_: f64, k: u64| ([0.001 * noise(k), 0.0, 0.0], [0.0, 0.0, 9.81]);
        feed(&mut z, 200.0, 1.0, still);
        assert_eq!(z.state().samples, 41);
        assert_eq!(z.window_ns(), 200_000_000);
        let t = z.last_ns.unwrap();
        z.update(t + 10_000_000_000, [0.0; 3], [0.0, 0.0, 9.81]);
        assert_eq!(z.state().samples, 3);
        assert_eq!(z.window_ns(), 5_000_000 + i64::from(u32::MAX));
        feed(&mut z, 200.0, 0.5, still);
        assert_eq!(z.state().samples, 41);
        assert_eq!(z.window_ns(), 200_000_000);
        assert!(z.state().still);
    }

    #[test]
    fn motion_is_not_still() {
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        feed(&mut z, 225.0, 1.0, |_, _| ([0.0; 3], [0.0, 0.0, 9.81]));
        // A brisk push: raised-cosine acceleration up to 2 m/s² and back in 0.5 s each way.
        let push = |t: f64| 1.0 - (2.0 * core::f64::consts::PI * t).cos();
        let still = feed(&mut z, 225.0, 1.0, |t, _| {
            let a = push(t) * if t < 0.5 { 1.0 } else { -1.0 };
            ([0.0; 3], [a as f32, 0.0, 9.81])
        });
        // Only the first and last instants of the ramps (|a| < 0.05 m/s²) can look still.
        assert!(still < 25, "{still}");
        // The blind spot: a slow push (0.6 m/s² peak over 1 s) keeps the window's variance
        // and |a| within the thresholds for a good part of it; the estimator's own
        // orientation check is what catches it.
        let still = feed(&mut z, 225.0, 1.0, |t, _| {
            let a = 0.3 * (1.0 - (2.0 * core::f64::consts::PI * t).cos());
            ([0.0; 3], [a as f32, 0.0, 9.81])
        });
        assert!(still > 40, "{still}");
        // Turning on the spot at 3 °/s is motion too, and does not become the bias.
        let still = feed(&mut z, 225.0, 2.0, |_, _| {
            ([0.0, 0.0, 0.05], [0.0, 0.0, 9.81])
        });
        assert_eq!(still, 0);
        assert!(z.gyro_bias_rad_s()[2].abs() < 1e-6);
        // And still again afterwards; none of it was taken for a new attitude's gravity.
        let still = feed(&mut z, 225.0, 1.0, |_, _| ([0.0; 3], [0.0, 0.0, 9.81]));
        assert!(still > 150, "{still}");
        assert_eq!(z.gravity_relearned(), 0);
    }

    #[test]
    fn gravity_is_learned_again_at_a_new_attitude() {
        // Flat, the accelerometer reads 9.70 m/s²; on its side, after a turn, 9.79 (offsets
        // and scale errors): 0.09 m/s² off the reference, over the threshold.
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        feed(&mut z, 225.0, 1.0, |_, k| {
            ([0.001 * noise(k), 0.0, 0.0], [0.0, 0.0, 9.70])
        });
        assert!(z.state().still);
        let side = |_, k| ([0.001 * noise(k), 0.0, 0.0], [0.0, 9.79, 0.0]);
        // Not while it has been so for less than a second (the window's 0.2 s included).
        let still = feed(&mut z, 225.0, 0.75, side);
        assert_eq!((still, z.gravity_relearned()), (0, 0));
        let still = feed(&mut z, 225.0, 1.0, side);
        assert!(still > 150, "{still}");
        assert_eq!(z.gravity_relearned(), 1);
        assert!(
            (z.gravity_mps2() - 9.79).abs() < 1e-3,
            "{}",
            z.gravity_mps2()
        );
    }

    #[test]
    fn a_changed_bias_is_learned_again_but_a_turn_is_not() {
        let level = [0.0, 0.0, 9.81];
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        feed(&mut z, 225.0, 1.0, |_, _| ([0.0; 3], level));
        // The zero-rate output moves by 0.03 rad/s on x and y; gravity stays put, which a
        // turn about a horizontal axis would not allow: the bias changed.
        let w = [0.03, -0.02, 0.0];
        feed(&mut z, 225.0, 1.5, |_, _| (w, level));
        assert_eq!(z.bias_relearned(), 1);
        assert!(
            (Vector3::from(z.gyro_bias_rad_s()) - Vector3::from(w)).norm() < 1e-4,
            "{:?} {:?}",
            z.gyro_bias_rad_s(),
            z.relearn_angle_rad()
        );
        assert!((Vector3::from(z.relearn_angle_rad()) - Vector3::from(w)).norm() < 0.01);
        assert!(z.state().still);
        // An offset about the vertical, which a steady turn on the spot also gives: only
        // after `relearn_vertical_after_s`.
        let w = [0.03, -0.02, 0.04];
        // (The first tenth of a second still looks still: the window fills.)
        assert!(feed(&mut z, 225.0, 5.0, |_, _| (w, level)) < 25);
        assert_eq!(z.bias_relearned(), 1);
        feed(&mut z, 225.0, 6.0, |_, _| (w, level));
        assert_eq!(z.bias_relearned(), 2);
        assert!((z.gyro_bias_rad_s()[2] - 0.04).abs() < 1e-4);
        // A real slow turn about body x swings gravity in the body frame: never the bias.
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        feed(&mut z, 225.0, 1.0, |_, _| ([0.0; 3], level));
        feed(&mut z, 225.0, 4.0, |t, _| {
            let a = 0.03 * t as f32;
            ([0.03, 0.0, 0.0], [0.0, 9.81 * a.sin(), 9.81 * a.cos()])
        });
        assert_eq!(z.bias_relearned(), 0);
        // (The first samples, before the window fills, nudge the running mean, which after
        // 1 s of rest averages over 1 s only: 14% of the rate.)
        assert!(
            Vector3::from(z.gyro_bias_rad_s()).norm() < 0.2 * 0.03,
            "{:?}",
            z.gyro_bias_rad_s()
        );
        // Nor is a fast turn about the vertical, however long and steady.
        feed(&mut z, 225.0, 20.0, |_, _| {
            (
                [0.0, 0.0, 0.2],
                [0.0, 9.81 * 0.12f32.sin(), 9.81 * 0.12f32.cos()],
            )
        });
        assert_eq!(z.bias_relearned(), 0);
    }

    #[test]
    fn nothing_is_still_before_learning() {
        let mut z: Zupt = Zupt::new(ZuptSettings::default());
        let still = feed(&mut z, 100.0, 0.4, |_, _| ([0.0; 3], [0.0, 0.0, 9.81]));
        assert_eq!(still, 0);
        assert!(!z.learned());
    }

    #[test]
    fn long_runs_do_not_accumulate_rounding() {
        let mut z: Zupt<64> = Zupt::new(ZuptSettings::default());
        feed(&mut z, 1000.0, 600.0, |_, k| {
            let n = 0.02 * noise(k);
            ([n * 0.01, 0.0, 0.0], [n, 0.1, 9.8 + n])
        });
        let s = z.state();
        assert!(s.still);
        // The same uniform noise (σ = 0.02/√3) on x and z: RMS deviation ≈ 0.0163 m/s².
        assert!((s.accel_rms_mps2 - 0.0163).abs() < 0.003, "{s:?}");
    }
}
