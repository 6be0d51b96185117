//! The simulated sensing element: turns the true motion into the counts an ICM-20948's data
//! registers hold, sample by sample, on the chip's own (imperfect) clock.
//!
//! Both the quick path ([`crate::quick`]) and the register model ([`crate::device`]) drive
//! this one generator, so they produce the same numbers for the same seed and settings.
//!
//! Per internal step (1125 Hz with the DLPF on; 9 kHz gyro / 4.5 kHz accel bypassed), for
//! each triad: `y = M·x_true + b₀ + c·(T − 25 °C) + b_rw + b_flicker + white`, then the
//! DLPF (a 2nd-order section with the datasheet's 3 dB *and* noise bandwidth), and at each output
//! tick the value is rounded to 16-bit counts at the configured full scale and saturated.
//! `M = I + diag(scale) + cross-axis`. The bias random walk and flicker (a sum of eight
//! Gauss-Markov processes with correlation times 0.3 s … 950 s, two per decade, which gives
//! a flat Allan floor of 0.664·B over that range) are updated every 16 internal steps.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::config::{
    ACCEL_BYPASS_HZ, BASE_RATE_HZ, ChipConfig, GYRO_BYPASS_HZ, MAG_MAX_COUNTS, MAG_UT_PER_LSB,
    TBC_PER_LSB, TEMP_LSB_PER_C, TEMP_ZERO_C,
};
use crate::errors::{ClockError, SensorErrors, TriadErrors};
use crate::motion::{State, Trajectory};

/// The chip clock's tick rate, Hz: everything on the chip happens on a multiple of it.
pub const TICK_HZ: f64 = 9000.0;
/// Flicker processes per axis.
const FLICKER_N: usize = 8;
/// Shortest flicker correlation time, s; each next one is √10 times longer.
const FLICKER_T0_S: f64 = 0.3;
/// Per-process σ as a fraction of B for two processes per decade: √(ln √10 / π).
const FLICKER_SIGMA_PER_B: f64 = 0.605_3;
/// Internal steps between bias-process updates.
const SLOW_EVERY: u32 = 16;
/// Reference temperature of the turn-on bias, °C.
pub const TEMP_REF_C: f64 = 25.0;

/// The per-part errors drawn from the seed at power-on: what a calibration would find.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartErrors {
    /// Gyro turn-on bias at 25 °C, rad/s.
    pub gyro_bias_rad_s: [f64; 3],
    /// Accel turn-on bias at 25 °C, m/s².
    pub accel_bias_mps2: [f64; 3],
    /// Gyro scale/cross-axis matrix `M` (rows), true → measured.
    pub gyro_matrix: [[f64; 3]; 3],
    /// Accel scale/cross-axis matrix `M` (rows).
    pub accel_matrix: [[f64; 3]; 3],
    /// Gyro bias temperature coefficient, rad/s/°C.
    pub gyro_temp_coeff: [f64; 3],
    /// Accel bias temperature coefficient, m/s²/°C.
    pub accel_temp_coeff: [f64; 3],
    /// Hard iron, µT, body frame.
    pub hard_iron_ut: [f64; 3],
    /// Soft iron matrix (rows), body frame.
    pub soft_iron: [[f64; 3]; 3],
    /// Sample-clock rate error, fraction (+ = fast).
    pub clock_error: f64,
    /// What TIMEBASE_CORRECTION_PLL reads (0.079 % per LSB).
    pub timebase_correction: i8,
    /// The factory trim XA/YA/ZA_OFFS reset to (15-bit), already part of the bias.
    pub accel_offset_trim: [i16; 3],
}

impl PartErrors {
    /// The sample rate the chip really has for a nominal rate, Hz.
    #[must_use]
    pub fn actual_rate_hz(&self, nominal_hz: f64) -> f64 {
        nominal_hz * (1.0 + self.clock_error)
    }

    /// The rate a driver computes from TIMEBASE_CORRECTION_PLL, Hz.
    #[must_use]
    pub fn corrected_rate_hz(&self, nominal_hz: f64) -> f64 {
        nominal_hz * (1.0 + f64::from(self.timebase_correction) * TBC_PER_LSB)
    }
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample::<f64, _>(StandardNormal)
}

fn gauss3(rng: &mut ChaCha8Rng, sigma: f64) -> Vector3<f64> {
    Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * sigma
}

fn draw_matrix(rng: &mut ChaCha8Rng, scale: f64, cross: f64) -> Matrix3<f64> {
    let mut m = Matrix3::identity();
    for i in 0..3 {
        for j in 0..3 {
            m[(i, j)] += gauss(rng) * if i == j { scale } else { cross };
        }
    }
    m
}

/// A 2nd-order low-pass section (RBJ biquad: bilinear transform, prewarped), unity DC gain.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    z1: f64,
    z2: f64,
}

impl Biquad {
    /// The analog section `1/(s²/ω0² + s/(Q·ω0) + 1)` mapped pole by pole (`z = e^{sT}`)
    /// to an all-pole digital section with unity DC gain. Unlike the bilinear transform it
    /// puts no zero at Nyquist, so it can reach the wide noise bandwidths of the datasheet's
    /// filters near the 1125 Hz rate.
    fn lowpass_q(f0_hz: f64, q: f64, rate_hz: f64) -> Self {
        let w0 = 2.0 * std::f64::consts::PI * f0_hz;
        let t = 1.0 / rate_hz;
        let disc = 1.0 / (4.0 * q * q) - 1.0;
        let (a1, a2) = if disc >= 0.0 {
            let z1 = (w0 * (-1.0 / (2.0 * q) + disc.sqrt()) * t).exp();
            let z2 = (w0 * (-1.0 / (2.0 * q) - disc.sqrt()) * t).exp();
            (-(z1 + z2), z1 * z2)
        } else {
            let r = (-w0 / (2.0 * q) * t).exp();
            (-2.0 * r * (w0 * (-disc).sqrt() * t).cos(), r * r)
        };
        Self {
            b0: 1.0 + a1 + a2,
            b1: 0.0,
            b2: 0.0,
            a1,
            a2,
            z1: 0.0,
            z2: 0.0,
        }
    }

    /// |H|² at `f_hz`.
    fn gain2(&self, f_hz: f64, rate_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f_hz / rate_hz;
        let (s1, c1) = w.sin_cos();
        let (s2, c2) = (2.0 * w).sin_cos();
        let num =
            (self.b0 + self.b1 * c1 + self.b2 * c2).powi(2) + (self.b1 * s1 + self.b2 * s2).powi(2);
        let den =
            (1.0 + self.a1 * c1 + self.a2 * c2).powi(2) + (self.a1 * s1 + self.a2 * s2).powi(2);
        num / den
    }

    /// The highest frequency where |H|² falls through 1/2, Hz.
    fn f3db(&self, rate_hz: f64) -> f64 {
        let nyq = rate_hz / 2.0;
        let (mut lo, mut hi) = (0.0, nyq);
        // Past any resonant peak |H| falls monotonically; find the last crossing.
        let steps = 100;
        for k in (0..steps).rev() {
            let f = nyq * f64::from(k) / f64::from(steps);
            if self.gain2(f, rate_hz) >= 0.5 {
                lo = f;
                hi = (f + nyq / f64::from(steps)).min(nyq);
                break;
            }
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if self.gain2(mid, rate_hz) >= 0.5 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Noise bandwidth, Hz: (rate/2)·Σh² (the output variance for unit white input density).
    fn nbw(&self, rate_hz: f64) -> f64 {
        let mut f = *self;
        f.z1 = 0.0;
        f.z2 = 0.0;
        let mut e = 0.0;
        let mut x = 1.0;
        for _ in 0..20_000 {
            let y = f.step(x);
            x = 0.0;
            e += y * y;
            if e > 0.0 && y * y < 1e-18 * e {
                break;
            }
        }
        e * rate_hz / 2.0
    }

    /// The section whose 3 dB and noise bandwidths are the datasheet's: Q by bisection,
    /// and for each Q the f0 that puts the 3 dB point in place.
    fn matching(f3db_hz: f64, nbw_hz: f64, rate_hz: f64) -> Self {
        let with_q = |q: f64| {
            let top = if q > 0.5 { 0.49 } else { 50.0 };
            let (mut lo, mut hi) = (1e-4 * rate_hz, top * rate_hz);
            for _ in 0..32 {
                let mid = (lo * hi).sqrt();
                if Self::lowpass_q(mid, q, rate_hz).f3db(rate_hz) < f3db_hz {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Self::lowpass_q((lo * hi).sqrt(), q, rate_hz)
        };
        // NBW / f3dB falls as Q rises from 0 (one dominant pole) through the damped
        // range, then rises again as the response peaks: take the first crossing.
        let err = |q: f64| with_q(q).nbw(rate_hz) - nbw_hz;
        let grid: Vec<f64> = (0..60)
            .map(|k| 0.01 * 200f64.powf(f64::from(k) / 59.0))
            .collect();
        let errs: Vec<f64> = grid.iter().map(|&q| err(q)).collect();
        let Some(k) = (0..grid.len() - 1).find(|&k| errs[k] >= 0.0 && errs[k + 1] < 0.0) else {
            let best = (0..grid.len())
                .min_by(|&a, &b| errs[a].abs().total_cmp(&errs[b].abs()))
                .unwrap_or(0);
            return with_q(grid[best]);
        };
        let (mut lo, mut hi) = (grid[k], grid[k + 1]);
        for _ in 0..24 {
            let mid = (lo * hi).sqrt();
            if err(mid) >= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        with_q((lo * hi).sqrt())
    }

    /// The datasheet DLPF for `(3 dB, noise bandwidth)` at 1125 Hz, designed once per
    /// setting.
    fn dlpf(f3db_hz: f64, nbw_hz: f64) -> Self {
        use std::sync::{Mutex, OnceLock};
        type Designs = Vec<((u64, u64), Biquad)>;
        static CACHE: OnceLock<Mutex<Designs>> = OnceLock::new();
        let key = (f3db_hz.to_bits(), nbw_hz.to_bits());
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        if let Ok(c) = cache.lock()
            && let Some((_, f)) = c.iter().find(|(k, _)| *k == key)
        {
            return *f;
        }
        let f = Self::matching(f3db_hz, nbw_hz, BASE_RATE_HZ);
        if let Ok(mut c) = cache.lock() {
            c.push((key, f));
        }
        f
    }

    /// Sets the state as if `x` had been the input forever.
    fn settle(&mut self, x: f64) {
        self.z2 = (self.b2 - self.a2) * x;
        self.z1 = (self.b1 - self.a1) * x + self.z2;
    }

    fn step(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.z1;
        self.z1 = self.b1 * x - self.a1 * y + self.z2;
        self.z2 = self.b2 * x - self.a2 * y;
        y
    }
}

/// One triad's stochastic state and filter.
#[derive(Debug, Clone)]
struct Triad {
    p: TriadErrors,
    m: Matrix3<f64>,
    b0: Vector3<f64>,
    tc: Vector3<f64>,
    rw: Vector3<f64>,
    flicker: [[f64; FLICKER_N]; 3],
    filter: Option<[Biquad; 3]>,
    rate_hz: f64,
    settled: bool,
    steps: u32,
    out: Vector3<f64>,
    white: ChaCha8Rng,
    slow: ChaCha8Rng,
}

impl Triad {
    fn new(
        p: TriadErrors,
        m: Matrix3<f64>,
        b0: Vector3<f64>,
        tc: Vector3<f64>,
        seed: u64,
        stream: u64,
    ) -> Self {
        let mut white = ChaCha8Rng::seed_from_u64(seed);
        white.set_stream(stream);
        let mut slow = ChaCha8Rng::seed_from_u64(seed);
        slow.set_stream(stream + 1);
        let mut flicker = [[0.0; FLICKER_N]; 3];
        for (axis, f) in flicker.iter_mut().enumerate() {
            let q = FLICKER_SIGMA_PER_B * p.bias_instability[axis];
            for x in f.iter_mut() {
                *x = gauss(&mut slow) * q;
            }
        }
        Self {
            p,
            m,
            b0,
            tc,
            rw: Vector3::zeros(),
            flicker,
            filter: None,
            rate_hz: BASE_RATE_HZ,
            settled: false,
            steps: 0,
            out: Vector3::zeros(),
            white,
            slow,
        }
    }

    fn configure(&mut self, bandwidths_hz: Option<(f64, f64)>, bypass_rate_hz: f64) {
        let (filter, rate) = match bandwidths_hz {
            Some((f3db, nbw)) => (Some([Biquad::dlpf(f3db, nbw); 3]), BASE_RATE_HZ),
            None => (None, bypass_rate_hz),
        };
        if self.rate_hz != rate || self.filter.map(|f| f[0].b0) != filter.map(|f| f[0].b0) {
            self.filter = filter;
            self.rate_hz = rate;
            self.settled = false;
        }
    }

    fn bias(&self, temp_c: f64) -> Vector3<f64> {
        let mut fl = Vector3::zeros();
        for (axis, f) in self.flicker.iter().enumerate() {
            fl[axis] = f.iter().sum();
        }
        self.b0 + self.tc * (temp_c - TEMP_REF_C) + self.rw + fl
    }

    fn update_slow(&mut self, dt: f64) {
        for axis in 0..3 {
            self.rw[axis] += self.p.random_walk[axis] * dt.sqrt() * gauss(&mut self.slow);
            let q = FLICKER_SIGMA_PER_B * self.p.bias_instability[axis];
            if q == 0.0 {
                continue;
            }
            let mut tau = FLICKER_T0_S;
            for x in &mut self.flicker[axis] {
                let phi = (-dt / tau).exp();
                *x = phi * *x + q * (1.0 - phi * phi).sqrt() * gauss(&mut self.slow);
                tau *= 10f64.sqrt();
            }
        }
    }

    /// One internal step with true input `x` (SI) at temperature `temp_c`; `dt` is the real
    /// time between steps, s.
    fn step(&mut self, x: Vector3<f64>, temp_c: f64, dt: f64) {
        self.steps = self.steps.wrapping_add(1);
        if self.steps.is_multiple_of(SLOW_EVERY) {
            self.update_slow(dt * f64::from(SLOW_EVERY));
        }
        let clean = self.m * x + self.bias(temp_c);
        let mut y = clean;
        for axis in 0..3 {
            let n = self.p.noise_density[axis];
            if n != 0.0 {
                y[axis] += n / dt.sqrt() * gauss(&mut self.white);
            }
        }
        if let Some(f) = &mut self.filter {
            if !self.settled {
                for (axis, b) in f.iter_mut().enumerate() {
                    b.settle(clean[axis]);
                }
            }
            for (axis, b) in f.iter_mut().enumerate() {
                y[axis] = b.step(y[axis]);
            }
        }
        self.settled = true;
        self.out = y;
    }
}

/// Rounds to a 16-bit count, saturating.
#[must_use]
pub fn to_count(x: f64) -> i16 {
    x.round().clamp(-32768.0, 32767.0) as i16
}

/// What happened on one chip-clock tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tick {
    /// New gyro data (the gyro's output tick).
    pub gyro: bool,
    /// New accel data.
    pub accel: bool,
    /// A sample-rate tick: the FIFO takes a packet and the aux I2C master runs.
    pub sample: bool,
    /// The chip-clock tick number since the clock started (9 kHz ticks).
    pub index: u64,
}

/// The simulated sensing element of one ICM-20948 + AK09916 moved along a trajectory.
#[derive(Debug, Clone)]
pub struct SensorSim {
    trajectory: Trajectory,
    errors: SensorErrors,
    part: PartErrors,
    cfg: ChipConfig,
    gyro: Triad,
    accel: Triad,
    soft_iron: Matrix3<f64>,
    mag_rng: ChaCha8Rng,
    temp_rng: ChaCha8Rng,
    tick_period_s: f64,
    start_s: Option<f64>,
    tick: u64,
}

impl SensorSim {
    /// A part with errors drawn from `seed`, moved along `trajectory`.
    #[must_use]
    pub fn new(trajectory: Trajectory, errors: &SensorErrors, seed: u64) -> Self {
        let mut part_rng = ChaCha8Rng::seed_from_u64(seed);
        let g = errors.gyro;
        let a = errors.accel;
        let gm = draw_matrix(&mut part_rng, g.scale_factor_sigma, g.cross_axis_sigma);
        let am = draw_matrix(&mut part_rng, a.scale_factor_sigma, a.cross_axis_sigma);
        let gb = gauss3(&mut part_rng, g.turn_on_bias_sigma);
        let ab = gauss3(&mut part_rng, a.turn_on_bias_sigma);
        let gt = gauss3(&mut part_rng, g.temp_coeff_sigma);
        let at = gauss3(&mut part_rng, a.temp_coeff_sigma);
        let hard = gauss3(&mut part_rng, errors.mag.hard_iron_sigma_ut);
        let mut soft = Matrix3::identity();
        for i in 0..3 {
            for j in i..3 {
                let e = gauss(&mut part_rng) * errors.mag.soft_iron_sigma;
                soft[(i, j)] += e;
                if i != j {
                    soft[(j, i)] += e;
                }
            }
        }
        let u: f64 = part_rng.random_range(-1.0..=1.0);
        let clock_error = match errors.clock {
            ClockError::Drawn { max } => u * max,
            ClockError::Fixed(e) => e,
        };
        let timebase_correction = (clock_error / TBC_PER_LSB).round().clamp(-128.0, 127.0) as i8;
        let accel_offset_trim = [0; 3].map(|_: i16| part_rng.random_range(-3000..=3000i16));
        let part = PartErrors {
            gyro_bias_rad_s: gb.into(),
            accel_bias_mps2: ab.into(),
            gyro_matrix: rows(&gm),
            accel_matrix: rows(&am),
            gyro_temp_coeff: gt.into(),
            accel_temp_coeff: at.into(),
            hard_iron_ut: hard.into(),
            soft_iron: rows(&soft),
            clock_error,
            timebase_correction,
            accel_offset_trim,
        };
        let mut mag_rng = ChaCha8Rng::seed_from_u64(seed);
        mag_rng.set_stream(10);
        let mut temp_rng = ChaCha8Rng::seed_from_u64(seed);
        temp_rng.set_stream(11);
        let mut s = Self {
            trajectory,
            errors: errors.clone(),
            part,
            cfg: ChipConfig::default(),
            gyro: Triad::new(g, gm, gb, gt, seed, 1),
            accel: Triad::new(a, am, ab, at, seed, 3),
            soft_iron: soft,
            mag_rng,
            temp_rng,
            tick_period_s: 1.0 / (TICK_HZ * (1.0 + clock_error)),
            start_s: None,
            tick: 0,
        };
        s.set_config(ChipConfig::default());
        s
    }

    /// The per-part errors drawn at power-on.
    #[must_use]
    pub fn part(&self) -> &PartErrors {
        &self.part
    }

    /// The error model.
    #[must_use]
    pub fn errors(&self) -> &SensorErrors {
        &self.errors
    }

    /// The motion.
    #[must_use]
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The settings in force.
    #[must_use]
    pub fn config(&self) -> ChipConfig {
        self.cfg
    }

    /// Applies new settings (takes effect from the next tick).
    pub fn set_config(&mut self, cfg: ChipConfig) {
        self.cfg = cfg;
        self.gyro.configure(cfg.gyro_filter_hz(), GYRO_BYPASS_HZ);
        self.accel.configure(cfg.accel_filter_hz(), ACCEL_BYPASS_HZ);
    }

    /// Starts the sample clock at real time `t_s`: tick 0 happens then.
    pub fn start(&mut self, t_s: f64) {
        self.start_s = Some(t_s);
        self.tick = 0;
        self.gyro.settled = false;
        self.accel.settled = false;
    }

    /// Stops the sample clock (sleep, or sensors off).
    pub fn stop(&mut self) {
        self.start_s = None;
    }

    /// Whether the sample clock runs.
    #[must_use]
    pub fn running(&self) -> bool {
        self.start_s.is_some()
    }

    /// Real time of the next tick, s, if running.
    #[must_use]
    pub fn next_tick_s(&self) -> Option<f64> {
        self.start_s
            .map(|t0| t0 + self.tick as f64 * self.tick_period_s)
    }

    fn periods(&self) -> (u64, u64, u64, u64) {
        let base = (TICK_HZ / BASE_RATE_HZ) as u64;
        let (g_step, g_odr) = match self.cfg.gyro_dlpf {
            Some(_) => (base, base * (1 + u64::from(self.cfg.gyro_div))),
            None => (1, 1),
        };
        let (a_step, a_odr) = match self.cfg.accel_dlpf {
            Some(_) => (base, base * (1 + u64::from(self.cfg.accel_div & 0x0FFF))),
            None => (2, 2),
        };
        (g_step, g_odr, a_step, a_odr)
    }

    /// Processes the next chip tick at or before `until_s` (real time) and reports what it
    /// produced; `None` when the next tick is later or the clock is stopped. Ticks that
    /// produce nothing are skipped.
    pub fn next_tick(&mut self, until_s: f64) -> Option<(f64, Tick)> {
        let t0 = self.start_s?;
        let (g_step, g_odr, a_step, a_odr) = self.periods();
        let stride = if g_step == 1 || a_step == 1 {
            1
        } else {
            g_step.min(a_step)
        };
        loop {
            let k = self.tick;
            let t = t0 + k as f64 * self.tick_period_s;
            if t > until_s {
                return None;
            }
            self.tick += stride - (k % stride);
            let gyro_step = self.cfg.gyro_on && k.is_multiple_of(g_step);
            let accel_step = self.cfg.accel_on && k.is_multiple_of(a_step);
            if !(gyro_step || accel_step) {
                continue;
            }
            let state = self.trajectory.state(t);
            let temp = self.errors.temperature.at(t);
            if gyro_step {
                let dt = g_step as f64 * self.tick_period_s;
                self.gyro.step(state.gyro_rad_s, temp, dt);
            }
            if accel_step {
                let dt = a_step as f64 * self.tick_period_s;
                self.accel.step(state.specific_force_b(), temp, dt);
            }
            let ev = Tick {
                index: k,
                gyro: self.cfg.gyro_on && k.is_multiple_of(g_odr),
                accel: self.cfg.accel_on && k.is_multiple_of(a_odr),
                sample: if self.cfg.gyro_on {
                    k.is_multiple_of(g_odr)
                } else {
                    self.cfg.accel_on && k.is_multiple_of(a_odr)
                },
            };
            if ev.gyro || ev.accel || ev.sample {
                return Some((t, ev));
            }
        }
    }

    /// Real time of chip tick `k`, s, if running.
    #[must_use]
    pub fn tick_time_s(&self, k: u64) -> Option<f64> {
        self.start_s.map(|t0| t0 + k as f64 * self.tick_period_s)
    }

    /// Chip ticks between sample-rate ticks.
    #[must_use]
    pub fn sample_period_ticks(&self) -> u64 {
        let (_, g_odr, _, a_odr) = self.periods();
        if self.cfg.gyro_on { g_odr } else { a_odr }
    }

    /// The true state at real time `t_s`.
    #[must_use]
    pub fn truth(&self, t_s: f64) -> State {
        self.trajectory.state(t_s)
    }

    /// Current gyro output, counts (before offsets and saturation).
    #[must_use]
    pub fn gyro_counts_f(&self) -> [f64; 3] {
        (self.gyro.out * self.cfg.gyro_lsb_per_rad_s()).into()
    }

    /// Current accel output, counts (before offsets and saturation).
    #[must_use]
    pub fn accel_counts_f(&self) -> [f64; 3] {
        (self.accel.out * self.cfg.accel_lsb_per_mps2()).into()
    }

    /// Gyro data registers' counts.
    #[must_use]
    pub fn gyro_counts(&self) -> [i16; 3] {
        self.gyro_counts_f().map(to_count)
    }

    /// Accel data registers' counts.
    #[must_use]
    pub fn accel_counts(&self) -> [i16; 3] {
        self.accel_counts_f().map(to_count)
    }

    /// TEMP_OUT at real time `t_s` (draws sensor noise).
    pub fn temp_counts(&mut self, t_s: f64) -> i16 {
        let t =
            self.errors.temperature.at(t_s) + self.errors.temp_noise_c * gauss(&mut self.temp_rng);
        to_count((t - TEMP_ZERO_C) * TEMP_LSB_PER_C)
    }

    /// One AK09916 measurement at real time `t_s`: counts in the AK09916's own axes
    /// (`(bx, −by, −bz)` of the body frame) and the HOFL flag (|X|+|Y|+|Z| > 4912 µT).
    pub fn mag_measure(&mut self, t_s: f64) -> ([i16; 3], bool) {
        let s = self.trajectory.state(t_s);
        let b_n = Vector3::from(self.errors.earth_field.enu_ut);
        let b_b = s.q_nb.inverse_transform_vector(&b_n);
        let m = self.soft_iron * b_b
            + Vector3::from(self.part.hard_iron_ut)
            + gauss3(&mut self.mag_rng, self.errors.mag.noise_ut);
        let ak = [m.x, -m.y, -m.z];
        let hofl = ak.iter().map(|v| v.abs()).sum::<f64>() > 4912.0;
        let max = f64::from(MAG_MAX_COUNTS);
        (
            ak.map(|v| (v / MAG_UT_PER_LSB).round().clamp(-max, max) as i16),
            hofl,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dlpf_has_unity_dc_gain_and_its_3db_point() {
        let mut f = Biquad::dlpf(51.2, 73.3);
        let mut y = 0.0;
        for _ in 0..2000 {
            y = f.step(1.0);
        }
        assert!((y - 1.0).abs() < 1e-9);
        // Steady-state amplitude of a 51.2 Hz sine.
        let mut f = Biquad::dlpf(51.2, 73.3);
        let w = 2.0 * std::f64::consts::PI * 51.2 / 1125.0;
        let mut peak: f64 = 0.0;
        for k in 0..20000 {
            let y = f.step((w * k as f64).sin());
            if k > 10000 {
                peak = peak.max(y.abs());
            }
        }
        assert!(
            (peak - std::f64::consts::FRAC_1_SQRT_2).abs() < 2e-3,
            "{peak}"
        );
    }

    #[test]
    fn dlpf_matches_the_datasheet_bandwidths() {
        use crate::config::{
            ACCEL_DLPF_3DB_HZ, ACCEL_DLPF_NBW_HZ, GYRO_DLPF_3DB_HZ, GYRO_DLPF_NBW_HZ,
        };
        use std::fmt::Write as _;
        let mut report = String::new();
        for (f3, nb) in GYRO_DLPF_3DB_HZ
            .iter()
            .zip(GYRO_DLPF_NBW_HZ)
            .chain(ACCEL_DLPF_3DB_HZ.iter().zip(ACCEL_DLPF_NBW_HZ))
        {
            let f = Biquad::dlpf(*f3, nb);
            let (g3, gn) = (f.f3db(1125.0), f.nbw(1125.0));
            let _ = writeln!(report, "{f3} {nb}: {g3:.2} {gn:.2}");
            assert!((g3 / f3 - 1.0).abs() < 0.01, "{report}");
            // Near Nyquist (≥ 240 Hz at 1125 Hz) a 2nd-order section overshoots the noise
            // bandwidth a little.
            let tol = if *f3 > 240.0 { 0.10 } else { 0.01 };
            assert!((gn / nb - 1.0).abs() < tol, "{report}");
        }
    }

    #[test]
    fn ideal_sensor_reads_gravity_in_counts() {
        let t = Trajectory::builder().hold(1.0).build();
        let mut s = SensorSim::new(t, &SensorErrors::ideal(), 1);
        s.start(0.0);
        let mut n = 0;
        while let Some((_, tick)) = s.next_tick(1.0) {
            if tick.sample {
                n += 1;
                assert_eq!(s.accel_counts(), [0, 0, 8192]);
                assert_eq!(s.gyro_counts(), [0, 0, 0]);
            }
        }
        // 225 Hz for 1 s, ticks at 0 and 1 s inclusive.
        assert_eq!(n, 226);
        assert_eq!(s.part().timebase_correction, 0);
    }

    #[test]
    fn clock_error_sets_the_rate_and_the_timebase_register() {
        let t = Trajectory::builder().hold(10.0).build();
        let e = SensorErrors {
            clock: ClockError::Fixed(0.0094),
            ..SensorErrors::ideal()
        };
        let mut s = SensorSim::new(t, &e, 1);
        assert_eq!(s.part().timebase_correction, 12);
        s.start(0.0);
        let mut n = 0;
        while let Some((_, tick)) = s.next_tick(10.0) {
            n += usize::from(tick.sample);
        }
        // 225 Hz · 1.0094 = 227.115 Hz.
        assert_eq!(n, 2272);
    }
}
