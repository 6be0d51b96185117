//! The IMU noise parameters read off an Allan-deviation curve (IEEE Std 952-1997 Annex C).
//!
//! For rate samples in unit `u` (rad/s, m/s²) at τ in seconds:
//! - **white noise `N`** (angle / velocity random walk), u/√Hz: the −1/2-slope line
//!   σ = N/√τ fitted over the white-noise region, read at τ = 1 s;
//! - **bias instability `B`**, u: the flat minimum `σ_min` of the curve **divided by 0.664**
//!   (√(2 ln 2/π), the flicker-noise floor factor), so `B` is the flicker coefficient, not
//!   the raw minimum. Tools disagree here by up to 1.5×: Kalibr-style tools and many
//!   datasheets quote `σ_min` itself, which is 0.664·B;
//! - **random walk `K`** (rate / acceleration random walk), u/s/√Hz = u/√s: the +1/2-slope
//!   line σ = K·√(τ/3) fitted over the random-walk region, read at τ = 3 s, or `None` when
//!   the curve has no such region (short captures usually have none).
//!
//! # How the regions are found
//! 1. The curve is thinned to about one point per octave (a point is kept when its τ is at
//!    least 1.9× the last kept one), and the log-log slope of each segment between kept
//!    points is taken.
//! 2. The **white-noise region** is the longest run of segments with slope in
//!    −1/2 ± [`SLOPE_TOLERANCE`] (the earliest if several are as long). Low-pass filtered
//!    samples (the ICM-20948's DLPF) bend the first taus away from −1/2; that part is not in
//!    the run. `N` is the mean of ln(σ·√τ) over the run's thinned points, one weight per
//!    octave (the huge EDF of the shortest taus would otherwise pull the line towards the
//!    filter's bend), after dropping end points more than [`FIT_TRIM`] off the line. Only
//!    points at least [`WHITE_FLOOR_CLEARANCE`] times above the floor (step 3) count, so
//!    the floor, which already lifts the −1/2 run where it joins the minimum (a short
//!    capture has little else), does not lift `N`.
//! 3. The **floor** `σ_min` is the lowest point at or after the white region's start among
//!    those with at least [`MIN_FLOOR_EDF`] degrees of freedom (the last taus, with few, often
//!    dip by chance), and `B` = `σ_min`/0.664. The flat range reported extends from it over
//!    the thinned points where the curve, smoothed over three points, has a slope within
//!    ±[`FLAT_TOLERANCE`]. If it spans less than [`MIN_FLAT_SPAN`] in τ, the fit is flagged [`Quality::NO_FLAT_REGION`]: the minimum is then just where the
//!    white-noise and random-walk lines cross, and `B` an upper bound. If no reliable point
//!    follows the floor, the curve may still be falling: `B` is again an upper bound and the
//!    fit is flagged [`Quality::NO_MINIMUM`] instead.
//! 4. The **random-walk region** is the longest run, after the flat range, of segments with
//!    slope in +1/2 ± [`SLOPE_TOLERANCE`] whose last point lies significantly above the
//!    flat range (its [`RISE_CONFIDENCE`] lower confidence bound is above the range's
//!    EDF-weighted mean level); `K` is the mean of ln(σ·√(3/τ)) over it, fitted like `N`.
//! 5. A region that is missing sets a [`Quality`] flag. `N` then falls back to the highest
//!    −1/2 line touching the curve (max σ√τ before the minimum) and `K` to `None`;
//!    [`NoiseFit::random_walk_bound`] is always the strongest random walk the curve allows,
//!    min σ·√(3/τ) over the points with at least [`MIN_FLOOR_EDF`] degrees of freedom, which
//!    filters that need a number can use.

use libm::{exp, log, sqrt};

use super::ci;

/// Slopes within this distance of −1/2 (+1/2) count as white noise (random walk).
pub const SLOPE_TOLERANCE: f64 = 0.2;
/// The flicker floor factor √(2 ln 2/π) = 0.66428…: `σ_min` = 0.664·B. All the digits an
/// `f64` holds (a test checks them against the expression), not the rounded 0.664.
pub const FLOOR_FACTOR: f64 = 0.664_282_470_267_960_1;
/// Largest distance (in ln σ, about 6 %) of a fitted line's end points from it.
pub const FIT_TRIM: f64 = 0.06;
/// Slopes within this distance of 0 count as flat.
pub const FLAT_TOLERANCE: f64 = 0.25;
/// Confidence with which the last point of a random-walk region must lie above the floor.
pub const RISE_CONFIDENCE: f64 = 0.95;
/// Narrowest flat region (ratio of its longest to shortest τ) counted as a bias-instability
/// floor. A V-shaped minimum between a −1/2 and a +1/2 line looks flat over at most 4×,
/// and noise can stretch that by an octave.
pub const MIN_FLAT_SPAN: f64 = 16.0;
/// Fewest equivalent degrees of freedom a point needs to be taken as the floor (about ±25 %
/// at 1 σ; the last taus of a curve, with fewer, often dip by chance).
pub const MIN_FLOOR_EDF: f64 = 10.0;
/// A point counts in the white-noise fit only if its σ is at least this many times the
/// floor: there the floor adds under 6 % to σ.
pub const WHITE_FLOOR_CLEARANCE: f64 = 3.0;
/// Thinned points kept at most (τ spans 1.9^64 then, far beyond any capture).
const MAX_THINNED: usize = 64;

/// One point of the curve to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FitPoint {
    /// τ, s.
    pub tau_s: f64,
    /// Allan deviation at τ, unit `u`.
    pub dev: f64,
    /// Equivalent degrees of freedom (the fit's weight).
    pub edf: f64,
}

/// Why a fit is not fully trustworthy; empty means "ok".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Quality(u8);

impl Quality {
    /// Everything was found.
    pub const OK: Self = Self(0);
    /// No run of −1/2 slopes: `N` is the upper bound max σ√τ.
    pub const NO_WHITE_NOISE_REGION: Self = Self(1);
    /// The curve is still falling at the longest τ: `B` is an upper bound.
    pub const NO_MINIMUM: Self = Self(2);
    /// No run of +1/2 slopes after the minimum: `K` is `None`.
    pub const NO_RANDOM_WALK_REGION: Self = Self(4);
    /// Fewer than three points an octave apart.
    pub const TOO_FEW_POINTS: Self = Self(8);
    /// The minimum is a narrow dip (flat over less than [`MIN_FLAT_SPAN`] in τ), as where
    /// the white-noise and random-walk lines meet without a flicker floor between them:
    /// `B` is then an upper bound.
    pub const NO_FLAT_REGION: Self = Self(16);

    const NAMES: [(Self, &'static str); 5] = [
        (Self::TOO_FEW_POINTS, "too_few_points"),
        (Self::NO_WHITE_NOISE_REGION, "no_white_noise_region"),
        (Self::NO_MINIMUM, "no_minimum"),
        (Self::NO_FLAT_REGION, "no_flat_region"),
        (Self::NO_RANDOM_WALK_REGION, "no_random_walk_region"),
    ];

    /// No flag set.
    #[must_use]
    pub const fn is_ok(self) -> bool {
        self.0 == 0
    }

    /// Whether every flag of `other` is set.
    #[must_use]
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// The flags set, as short snake-case reasons (`"no_random_walk_region"`, ...).
    pub fn reasons(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .into_iter()
            .filter(move |(flag, _)| self.contains(*flag))
            .map(|(_, name)| name)
    }
}

impl core::ops::BitOr for Quality {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl core::ops::BitOrAssign for Quality {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// The noise parameters of one axis and where on the curve they were read.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NoiseFit {
    /// White noise density `N`, u/√Hz (σ of the −1/2 line at τ = 1 s).
    pub white_noise: f64,
    /// τ range (s) of the white-noise fit, `None` if there is no such region.
    pub white_noise_tau_s: Option<(f64, f64)>,
    /// Bias instability `B` = `σ_min` / [`FLOOR_FACTOR`] (0.664), u.
    pub bias_instability: f64,
    /// The minimum `σ_min` itself, u.
    pub floor: f64,
    /// τ of the minimum, s.
    pub floor_tau_s: f64,
    /// τ range (s) of the flat region around the minimum.
    pub flat_tau_s: (f64, f64),
    /// Random walk `K`, u/√s (σ of the +1/2 line at τ = 3 s), `None` without a region.
    pub random_walk: Option<f64>,
    /// τ range (s) of the random-walk fit.
    pub random_walk_tau_s: Option<(f64, f64)>,
    /// The largest random walk consistent with the curve, min σ·√(3/τ) over the points with
    /// at least [`MIN_FLOOR_EDF`] degrees of freedom (over all if none has), u/√s.
    pub random_walk_bound: f64,
    /// What was not found.
    pub quality: Quality,
}

impl NoiseFit {
    /// τ (s) where the white-noise line meets the floor, (N/`σ_min`)².
    #[must_use]
    pub fn white_to_flat_tau_s(&self) -> f64 {
        let r = self.white_noise / self.floor;
        r * r
    }

    /// τ (s) where the floor meets the random-walk line, 3(`σ_min`/K)².
    #[must_use]
    pub fn flat_to_random_walk_tau_s(&self) -> Option<f64> {
        self.random_walk.map(|k| {
            let r = self.floor / k;
            3.0 * r * r
        })
    }
}

/// Fits the noise parameters to a curve given by increasing τ, or `None` if it has no point
/// with a positive deviation.
#[must_use]
pub fn fit(curve: &[FitPoint]) -> Option<NoiseFit> {
    let t = Thinned::new(curve)?;
    let mut quality = Quality::OK;
    if t.len < 3 {
        quality |= Quality::TOO_FEW_POINTS;
    }
    let segments = t.segments();

    // White-noise region, then the minimum at or after its start.
    let white = longest_run(0, segments, |s| (t.slope(s) + 0.5).abs() <= SLOPE_TOLERANCE);
    let search_from = white.map_or(0, |(a, _)| t.kept[a]);
    let candidate = |i: usize| valid(&curve[i]) && curve[i].edf >= MIN_FLOOR_EDF;
    let lowest = |ok: &dyn Fn(usize) -> bool| {
        (search_from..curve.len())
            .filter(|&i| ok(i))
            .min_by(|&i, &j| curve[i].dev.total_cmp(&curve[j].dev))
    };
    let i_min = lowest(&candidate).or_else(|| lowest(&|i| valid(&curve[i])))?;
    let floor = curve[i_min].dev;
    let floor_tau_s = curve[i_min].tau_s;
    // The flat range: from the thinned point nearest the minimum, while segments are flat.
    let k_min = (0..t.len)
        .min_by(|&a, &b| {
            let d = |k: usize| (log(t.point(k).tau_s) - log(floor_tau_s)).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap_or(0);
    let is_flat = |k: usize| t.centered_slope(k).abs() <= FLAT_TOLERANCE;
    let (mut lo, mut hi) = (k_min, k_min);
    while lo > 0 && is_flat(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < t.len && is_flat(hi + 1) {
        hi += 1;
    }
    let flat_tau_s = (
        t.point(lo).tau_s.min(floor_tau_s),
        t.point(hi).tau_s.max(floor_tau_s),
    );
    if (i_min + 1..curve.len()).all(|i| !candidate(i)) {
        quality |= Quality::NO_MINIMUM;
    } else if flat_tau_s.1 / flat_tau_s.0 < MIN_FLAT_SPAN {
        quality |= Quality::NO_FLAT_REGION;
    }

    let (white_noise, white_noise_tau_s) = if let Some((first, mut last)) = white {
        // Segments first..=last join points first..=last + 1: keep two points at least.
        while last > first && t.point(last + 1).dev < WHITE_FLOOR_CLEARANCE * floor {
            last -= 1;
        }
        let (n, range) = t.line_fit((first, last), |p| p.dev * sqrt(p.tau_s));
        (n, Some(range))
    } else {
        quality |= Quality::NO_WHITE_NOISE_REGION;
        let n = curve[..=i_min]
            .iter()
            .filter(|p| valid(p))
            .map(|p| p.dev * sqrt(p.tau_s))
            .fold(0.0, f64::max);
        (n, None)
    };

    // Random walk: after the flat range, rising clearly above its level (its EDF-weighted
    // mean, so that a dip at the minimum does not make noise look like a rise).
    let rw_from = hi;
    let flat_level = weighted_log_mean(curve, flat_tau_s, |p| p.dev).max(floor);
    let (random_walk, random_walk_tau_s) = if let Some(run) = t.random_walk_run(rw_from, flat_level)
    {
        let (k, range) = t.line_fit(run, |p| p.dev * sqrt(3.0 / p.tau_s));
        (Some(k), Some(range))
    } else {
        quality |= Quality::NO_RANDOM_WALK_REGION;
        (None, None)
    };
    // Over the reliable points only, as the floor: a last τ with EDF ≈ 1 that dipped by
    // chance would otherwise set a bound well below the fitted K.
    let bound_over = |ok: &dyn Fn(&FitPoint) -> bool| {
        curve
            .iter()
            .filter(|p| ok(p))
            .map(|p| p.dev * sqrt(3.0 / p.tau_s))
            .fold(f64::INFINITY, f64::min)
    };
    let mut random_walk_bound = bound_over(&|p| valid(p) && p.edf >= MIN_FLOOR_EDF);
    if random_walk_bound == f64::INFINITY {
        random_walk_bound = bound_over(&valid);
    }

    Some(NoiseFit {
        white_noise,
        white_noise_tau_s,
        bias_instability: floor / FLOOR_FACTOR,
        floor,
        floor_tau_s,
        flat_tau_s,
        random_walk,
        random_walk_tau_s,
        random_walk_bound,
        quality,
    })
}

fn valid(p: &FitPoint) -> bool {
    p.dev > 0.0 && p.dev.is_finite() && p.tau_s > 0.0
}

/// The curve thinned to about one point per octave: indices into it, and the log-log
/// slopes of the segments between them.
struct Thinned<'a> {
    curve: &'a [FitPoint],
    kept: [usize; MAX_THINNED],
    len: usize,
}

impl<'a> Thinned<'a> {
    fn new(curve: &'a [FitPoint]) -> Option<Self> {
        let mut t = Self {
            curve,
            kept: [0; MAX_THINNED],
            len: 0,
        };
        for (i, p) in curve.iter().enumerate() {
            if !valid(p) || t.len == MAX_THINNED {
                continue;
            }
            if t.len == 0 || p.tau_s >= 1.9 * curve[t.kept[t.len - 1]].tau_s {
                t.kept[t.len] = i;
                t.len += 1;
            }
        }
        (t.len > 0).then_some(t)
    }

    fn segments(&self) -> usize {
        self.len - 1
    }

    fn point(&self, k: usize) -> &FitPoint {
        &self.curve[self.kept[k]]
    }

    fn slope(&self, seg: usize) -> f64 {
        let (a, b) = (self.point(seg), self.point(seg + 1));
        (log(b.dev) - log(a.dev)) / (log(b.tau_s) - log(a.tau_s))
    }

    /// ln σ at thinned point `k`, averaged with its two neighbours (one at the ends), so a
    /// single point that dips or peaks by chance does not break a flat range.
    fn smoothed_ln_dev(&self, k: usize) -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(self.len - 1));
        (a..=b).map(|j| log(self.point(j).dev)).sum::<f64>() / (b - a + 1) as f64
    }

    /// Slope of the smoothed curve at thinned point `k`, over its two neighbours.
    fn centered_slope(&self, k: usize) -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(self.len - 1));
        if a == b {
            return 0.0;
        }
        let dt = log(self.point(b).tau_s) - log(self.point(a).tau_s);
        (self.smoothed_ln_dev(b) - self.smoothed_ln_dev(a)) / dt
    }

    /// A line of fixed slope through the thinned points of segments `first..=last`: the mean
    /// of ln f(p) over them, one weight per point (per octave), so the many degrees of
    /// freedom of the shortest taus do not pull the line towards where a low-pass filter
    /// bends the curve. End points more than [`FIT_TRIM`] off the line are dropped (while
    /// two points remain) and the line refitted. Returns exp(mean) and the τ range used.
    fn line_fit(
        &self,
        (first, last): (usize, usize),
        f: impl Fn(&FitPoint) -> f64,
    ) -> (f64, (f64, f64)) {
        let ln = |k: usize| log(f(self.point(k)));
        let (mut a, mut b) = (first, last + 1);
        loop {
            let mean = (a..=b).map(ln).sum::<f64>() / (b - a + 1) as f64;
            if b - a < 2 {
                return (exp(mean), (self.point(a).tau_s, self.point(b).tau_s));
            }
            let (ra, rb) = ((ln(a) - mean).abs(), (ln(b) - mean).abs());
            if ra.max(rb) <= FIT_TRIM {
                return (exp(mean), (self.point(a).tau_s, self.point(b).tau_s));
            }
            if ra >= rb {
                a += 1;
            } else {
                b -= 1;
            }
        }
    }

    /// The longest run of +1/2 segments from segment `from` on whose last point is clearly
    /// above `floor` (its 95 % lower confidence bound is).
    fn random_walk_run(&self, from: usize, floor: f64) -> Option<(usize, usize)> {
        let rw = |s: usize| (self.slope(s) - 0.5).abs() <= SLOPE_TOLERANCE;
        let rises = |k: usize| {
            let p = self.point(k);
            p.edf > 0.0 && ci::interval(p.dev, p.edf, RISE_CONFIDENCE).0 > floor
        };
        let mut best: Option<(usize, usize)> = None;
        let mut s = from;
        while s < self.segments() {
            if !rw(s) {
                s += 1;
                continue;
            }
            let start = s;
            while s < self.segments() && rw(s) {
                s += 1;
            }
            // Segments start..s end at points start+1..=s; keep up to the last that rises.
            let mut end = s;
            while end > start && !rises(end) {
                end -= 1;
            }
            if end > start && best.is_none_or(|(a, b)| end - start > b + 1 - a) {
                best = Some((start, end - 1));
            }
        }
        best
    }
}

/// The longest run of consecutive indices in `from..to` satisfying `pred`, as
/// (first, last) (the earliest of equally long runs).
fn longest_run(from: usize, to: usize, pred: impl Fn(usize) -> bool) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut i = from;
    while i < to {
        if pred(i) {
            let start = i;
            while i < to && pred(i) {
                i += 1;
            }
            if best.is_none_or(|(a, b)| i - start > b + 1 - a) {
                best = Some((start, i - 1));
            }
        } else {
            i += 1;
        }
    }
    best
}

/// exp of the EDF-weighted mean of ln f(p) over the points with τ in `range`.
fn weighted_log_mean(
    curve: &[FitPoint],
    (lo, hi): (f64, f64),
    f: impl Fn(&FitPoint) -> f64,
) -> f64 {
    let (mut sw, mut s) = (0.0, 0.0);
    for p in curve
        .iter()
        .filter(|p| p.tau_s >= lo && p.tau_s <= hi && p.dev > 0.0)
    {
        let w = if p.edf > 0.0 { p.edf } else { 1.0 };
        sw += w;
        s += w * log(f(p));
    }
    exp(s / sw)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ideal curve σ² = N²/τ + (0.664B)² + K²τ/3 at octave taus with generous EDF.
    fn ideal(n: f64, b: f64, k: f64) -> [FitPoint; 24] {
        core::array::from_fn(|i| {
            let tau = 0.01 * f64::from(1_u32 << i);
            let floor = FLOOR_FACTOR * b;
            // The flicker floor is approached smoothly, like the real 0.664·B curve.
            let flicker = floor * floor * (1.0 - exp(-tau / 5.0));
            FitPoint {
                tau_s: tau,
                dev: sqrt(n * n / tau + flicker + k * k * tau / 3.0),
                edf: 1e9 / f64::from(1_u32 << i),
            }
        })
    }

    #[test]
    fn floor_factor_is_the_flicker_expression() {
        use core::f64::consts::{LN_2, PI};
        assert_eq!(FLOOR_FACTOR, sqrt(2.0 * LN_2 / PI));
    }

    #[test]
    fn the_lifted_last_taus_of_a_short_capture_do_not_set_white_noise() {
        // gyro_z of `reckon record --sim stationary --seed 3 --duration 60s`: the datasheet's
        // 2.618e-4 rad/s/√Hz white noise, the DLPF bend at the first taus, and the taus from
        // 0.5 s on lifted 10–20 % by the bias instability and chance (τ s, σ rad/s, EDF).
        let measured = [
            (0.004_508_555_978_358_883, 2.696_086e-3, 10415.2),
            (0.009_017_111_956_717_765, 2.314_307e-3, 7209.8),
            (0.018_034_223_913_435_53, 1.824_380e-3, 4092.8),
            (0.036_068_447_826_871_06, 1.371_297e-3, 2231.9),
            (0.072_136_895_653_742_12, 9.984_345e-4, 1174.5),
            (0.144_273_791_307_484_24, 6.925_353e-4, 603.1),
            (0.288_547_582_614_968_5, 5.259_141e-4, 309.7),
            (0.577_095_165_229_937, 3.867_498e-4, 153.7),
            (1.154_190_330_459_874, 2.998_018e-4, 75.7),
            (2.308_380_660_919_748, 2.119_172e-4, 36.8),
            (4.616_761_321_839_496, 1.422_437e-4, 17.3),
            (9.233_522_643_678_992, 8.266_623e-5, 7.6),
            (18.467_045_287_357_983, 6.703_496e-5, 3.0),
        ];
        let curve = measured.map(|(tau_s, dev, edf)| FitPoint { tau_s, dev, edf });
        let f = fit(&curve).unwrap();
        let (lo, hi) = f.white_noise_tau_s.unwrap();
        assert!(
            (f.white_noise / 2.618e-4 - 1.0).abs() < 0.05,
            "N {} over {lo}..{hi} s",
            f.white_noise
        );
        assert!(hi < 0.5, "{hi}");
    }

    #[test]
    fn recovers_white_noise_and_random_walk_from_an_ideal_curve() {
        let (n, b, k) = (1e-4, 2e-5, 2e-7);
        let curve = ideal(n, b, k);
        let fit = fit(&curve).unwrap();
        assert!(fit.quality.is_ok(), "{fit:?}");
        assert!((fit.white_noise / n - 1.0).abs() < 0.05, "{fit:?}");
        let k_fit = fit.random_walk.unwrap();
        assert!((k_fit / k - 1.0).abs() < 0.25, "{fit:?}");
        // The floor is at least the flicker floor, and not much more.
        assert!(
            fit.bias_instability > b && fit.bias_instability < 1.6 * b,
            "{fit:?}"
        );
        assert!(fit.random_walk_bound <= k_fit * 1.001 && fit.random_walk_bound >= k);
        assert!(fit.white_to_flat_tau_s() > 1.0);
        assert!(fit.flat_to_random_walk_tau_s().unwrap() > fit.white_to_flat_tau_s());
    }

    #[test]
    fn a_last_tau_with_one_degree_of_freedom_does_not_set_the_random_walk_bound() {
        let (n, b, k) = (1e-4, 2e-5, 2e-7);
        let mut curve = ideal(n, b, k);
        // The last point dipped to 40 % by chance, as one with EDF 1 can.
        let last = curve.len() - 1;
        curve[last].dev *= 0.4;
        curve[last].edf = 1.0;
        // The bound stays above the true K (the curve's reliable points all are).
        let fit = fit(&curve).unwrap();
        assert!(fit.random_walk_bound >= k, "{fit:?}");
    }

    #[test]
    fn short_curve_has_no_random_walk() {
        let curve = ideal(1e-3, 2e-5, 1e-7);
        let fit = fit(&curve[..10]).unwrap();
        assert!(fit.random_walk.is_none());
        assert!(fit.quality.contains(Quality::NO_RANDOM_WALK_REGION));
        assert!(fit.quality.contains(Quality::NO_MINIMUM));
        assert_eq!(
            fit.quality
                .reasons()
                .collect::<heapless::Vec<_, 4>>()
                .as_slice(),
            ["no_minimum", "no_random_walk_region"]
        );
        assert!((fit.white_noise / 1e-3 - 1.0).abs() < 0.05);
        assert!(super::fit(&[]).is_none());
    }

    #[test]
    fn a_v_shaped_minimum_is_not_a_flat_region() {
        // White noise meeting a random walk at τ = √3·N/K ≈ 17 s, no flicker floor.
        let fit = fit(&ideal(1e-4, 0.0, 1e-5)).unwrap();
        assert!(fit.quality.contains(Quality::NO_FLAT_REGION), "{fit:?}");
        assert!(
            !fit.quality.contains(Quality::NO_RANDOM_WALK_REGION),
            "{fit:?}"
        );
        assert!(
            (fit.random_walk.unwrap() / 1e-5 - 1.0).abs() < 0.1,
            "{fit:?}"
        );
        assert!((fit.white_noise / 1e-4 - 1.0).abs() < 0.1, "{fit:?}");
        // With a floor two decades wide, the region is there.
        let fit = super::fit(&ideal(1e-4, 2e-5, 2e-7)).unwrap();
        assert!(fit.quality.is_ok(), "{fit:?}");
    }
}
