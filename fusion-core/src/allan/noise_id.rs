//! Which power-law noise dominates at a given tau: the lag-1 autocorrelation method of
//! W. J. Riley and C. A. Greenhall, "Power law noise identification using the lag 1
//! autocorrelation", EFTF 2004 (what Stable32 and `allantools.autocorr_noise_id` do).
//!
//! At factor `m` the phase is decimated to every m-th point, its quadratic trend removed,
//! and differenced `d` times (d ≤ 2) until the lag-1 autocorrelation r₁ gives
//! δ = r₁/(1 + r₁) < 0.25; then α = 2 − 2(δ + d), rounded to an integer. It needs at least
//! 30 decimated points. It runs in two passes over the slice and allocates nothing.

use libm::rint;

/// A power-law noise type, named for clocks (the frequency-PSD exponent α) and for IMUs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NoiseType {
    /// α = +2, white phase noise (ADEV slope −1; quantisation of an integrated signal).
    WhitePhase,
    /// α = +1, flicker phase noise (ADEV slope −1).
    FlickerPhase,
    /// α = 0, white frequency noise: an IMU's white rate noise, i.e. angle (velocity) random
    /// walk (ADEV slope −1/2).
    WhiteFrequency,
    /// α = −1, flicker frequency noise: an IMU's bias instability (ADEV slope 0).
    FlickerFrequency,
    /// α = −2, random-walk frequency noise: an IMU's rate (acceleration) random walk
    /// (ADEV slope +1/2).
    RandomWalkFrequency,
}

impl NoiseType {
    /// The frequency-PSD exponent α.
    #[must_use]
    pub const fn alpha(self) -> i32 {
        match self {
            Self::WhitePhase => 2,
            Self::FlickerPhase => 1,
            Self::WhiteFrequency => 0,
            Self::FlickerFrequency => -1,
            Self::RandomWalkFrequency => -2,
        }
    }

    /// The type with exponent `alpha`, clamped to −2..=2 (steeper noises are counted as
    /// random-walk frequency noise, the steepest the Allan variance converges for).
    #[must_use]
    pub const fn from_alpha(alpha: i32) -> Self {
        match alpha {
            i32::MIN..=-2 => Self::RandomWalkFrequency,
            -1 => Self::FlickerFrequency,
            0 => Self::WhiteFrequency,
            1 => Self::FlickerPhase,
            _ => Self::WhitePhase,
        }
    }
}

/// What the lag-1 method found at one factor.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Identified {
    /// The noise type (α rounded and clamped).
    pub noise: NoiseType,
    /// α as a real number, 2 − 2(δ + d).
    pub alpha: f64,
    /// Number of differences taken.
    pub d: u32,
    /// δ = r₁/(1 + r₁) of the final series.
    pub delta: f64,
}

/// Fewest decimated points the method is used on.
pub const MIN_POINTS: usize = 30;

/// Identifies the dominant noise at factor `m` in the phase series `phase`, or `None` when
/// there are fewer than [`MIN_POINTS`] decimated points or the series is constant.
#[must_use]
pub fn lag1(phase: &[f64], m: usize) -> Option<Identified> {
    const D_MAX: u32 = 2;
    if m == 0 {
        return None;
    }
    let k = phase.len().div_ceil(m);
    if k < MIN_POINTS {
        return None;
    }
    // The decimated points, every m-th phase point.
    let points = || phase.iter().step_by(m).copied();
    let trend = QuadraticFit::of(k, points())?;
    // One pass: lag-1 sums of the residuals and of their first and second differences.
    let mut sums = [Lag1Sums::default(); 3];
    let (mut e1, mut d1) = (0.0, 0.0); // previous residual and previous first difference
    for (i, (zi, u)) in points().zip(trend.grid()).enumerate() {
        let e = zi - trend.at(u);
        let d = e - e1;
        match i {
            0 => sums[0].first(e),
            1 => {
                sums[0].push(e1, e);
                sums[1].first(d);
            }
            2 => {
                sums[0].push(e1, e);
                sums[1].push(d1, d);
                sums[2].first(d - d1);
            }
            _ => {
                sums[0].push(e1, e);
                sums[1].push(d1, d);
                let dd = d - d1;
                sums[2].push(sums[2].last, dd);
            }
        }
        e1 = e;
        d1 = d;
    }
    // A series that is a quadratic (a constant, a ramp) has no noise to identify: only
    // rounding is left after the fit.
    if sums[0].sum_sq <= 1e-24 * trend.sum_sq {
        return None;
    }
    for (d, s) in (0_u32..).zip(&sums) {
        let r1 = s.r1()?;
        let delta = r1 / (1.0 + r1);
        if delta < 0.25 || d >= D_MAX {
            let alpha = 2.0 - 2.0 * (delta + f64::from(d));
            let alpha_int = 2 - rint(2.0 * delta) as i32 - 2 * d as i32;
            return Some(Identified {
                noise: NoiseType::from_alpha(alpha_int),
                alpha,
                d,
                delta,
            });
        }
    }
    None
}

/// Running sums for a lag-1 autocorrelation with the mean removed.
#[derive(Debug, Default, Clone, Copy)]
struct Lag1Sums {
    n: f64,
    sum: f64,
    sum_sq: f64,
    sum_lag1: f64,
    first: f64,
    last: f64,
}

impl Lag1Sums {
    fn first(&mut self, w: f64) {
        *self = Self {
            n: 1.0,
            sum: w,
            sum_sq: w * w,
            sum_lag1: 0.0,
            first: w,
            last: w,
        };
    }

    /// Adds `w`, which follows `previous`.
    fn push(&mut self, previous: f64, w: f64) {
        self.sum_lag1 += previous * w;
        self.n += 1.0;
        self.sum += w;
        self.sum_sq += w * w;
        self.last = w;
    }

    /// Σ(wₖ − μ)(wₖ₊₁ − μ) / Σ(wₖ − μ)².
    fn r1(&self) -> Option<f64> {
        if self.n < 2.0 {
            return None;
        }
        let mu = self.sum / self.n;
        let num = self.sum_lag1 - mu * (2.0 * self.sum - self.first - self.last)
            + (self.n - 1.0) * mu * mu;
        let den = self.sum_sq - self.n * mu * mu;
        (den > 0.0).then(|| num / den)
    }
}

/// Least-squares quadratic through `k` points, in the variable u = 2i/(k−1) − 1 ∈ [−1, 1].
struct QuadraticFit {
    c: [f64; 3],
    k: usize,
    /// Σz², the scale rounding is judged against.
    sum_sq: f64,
}

impl QuadraticFit {
    /// The fit to the `k` values of `z`. The grid is symmetric, so Σu = Σu³ = 0 and
    /// Σu², Σu⁴ have closed forms; only the three moments of `z` need a pass.
    fn of(k: usize, z: impl Iterator<Item = f64>) -> Option<Self> {
        let kf = k as f64;
        let s2 = kf * (kf + 1.0) / (3.0 * (kf - 1.0));
        let s4 =
            kf * (kf + 1.0) * (3.0 * kf * kf - 7.0) / (15.0 * (kf - 1.0) * (kf - 1.0) * (kf - 1.0));
        let mut b = [0.0_f64; 3];
        let mut sum_sq = 0.0;
        let fit = Self {
            c: [0.0; 3],
            k,
            sum_sq: 0.0,
        };
        for (zi, u) in z.zip(fit.grid()) {
            b[0] += zi;
            b[1] += zi * u;
            b[2] += zi * u * u;
            sum_sq += zi * zi;
        }
        let g = [[kf, 0.0, s2], [0.0, s2, 0.0], [s2, 0.0, s4]];
        let c = solve3(g, b)?;
        Some(Self { c, k, sum_sq })
    }

    /// The grid u₀ … u_{k−1}.
    fn grid(&self) -> impl Iterator<Item = f64> {
        let step = 2.0 / (self.k as f64 - 1.0);
        (0..self.k).map(move |i| i as f64 * step - 1.0)
    }

    fn at(&self, u: f64) -> f64 {
        self.c[0] + u * (self.c[1] + u * self.c[2])
    }
}

/// Solves a 3×3 system by Gaussian elimination with partial pivoting.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col] == 0.0 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (top, bottom) = a.split_at_mut(col + 1);
        let pivot_row = top[col];
        for (offset, row) in bottom.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
            b[col + 1 + offset] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let mut s = b[row];
        for c in row + 1..3 {
            s -= a[row][c] * x[c];
        }
        x[row] = s / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic Gaussian-ish generator (sum of uniforms).
    fn noise(seed: &mut u64) -> f64 {
        let mut s = 0.0;
        for _ in 0..12 {
            *seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            s += (*seed >> 11) as f64 / (1_u64 << 53) as f64;
        }
        s - 6.0
    }

    #[test]
    fn identifies_white_phase_and_white_frequency() {
        let mut seed = 7;
        let white_phase: [f64; 4096] = core::array::from_fn(|_| noise(&mut seed));
        let id = lag1(&white_phase, 1).unwrap();
        assert_eq!(id.noise, NoiseType::WhitePhase, "{id:?}");
        // Integrated white noise: white frequency noise, at any factor.
        let mut x = 0.0;
        let white_freq: [f64; 4096] = core::array::from_fn(|_| {
            x += noise(&mut seed);
            x
        });
        for m in [1, 4, 16, 64] {
            let id = lag1(&white_freq, m).unwrap();
            assert_eq!(id.noise, NoiseType::WhiteFrequency, "m={m}: {id:?}");
        }
        // Twice integrated: random-walk frequency noise.
        let (mut y, mut x) = (0.0, 0.0);
        let rw: [f64; 4096] = core::array::from_fn(|_| {
            y += noise(&mut seed);
            x += y;
            x
        });
        assert_eq!(lag1(&rw, 8).unwrap().noise, NoiseType::RandomWalkFrequency);
        assert!(lag1(&rw, 200).is_none());
        assert!(lag1(&[1.0; 100], 1).is_none());
    }

    #[test]
    fn alpha_round_trip() {
        for alpha in -2..=2 {
            assert_eq!(NoiseType::from_alpha(alpha).alpha(), alpha);
        }
        assert_eq!(NoiseType::from_alpha(-4), NoiseType::RandomWalkFrequency);
    }
}
