//! The overlapping Allan deviation at octave taus, one sample at a time, in fixed memory.
//!
//! [`StreamingAllan<H>`] keeps the last `H` samples (`H` a power of two) and, for each
//! octave factor m = 1, 2, 4, …, H/2, two running window sums (the last m samples and the m
//! before them) and the sum of squares of their difference. After N samples its numbers are
//! those of [`Statistic::Oadev`] on the whole series (`allantools.oadev(y, rate,
//! data_type='freq', taus='octave')` up to m = H/2): the same terms, n = N + 1 − 2m of
//! them, equal to rounding. Each sample costs O(log₂ H); memory is `8·H` bytes plus 32
//! bytes per level.
//!
//! The window sums are of `y − y₀` (the first sample) so they stay small, and they are
//! recomputed exactly from the history every `H` samples so rounding never accumulates.
//!
//! ```
//! use fusion_core::allan::StreamingAllan;
//!
//! let mut allan = StreamingAllan::<64>::new(100.0);
//! for i in 0..1000 {
//!     allan.push(if i % 2 == 0 { 0.01 } else { -0.01 });
//! }
//! // Alternating ±0.01: at m = 1, every term is (−0.01 − 0.01)² → σ = 0.02/√2.
//! let p = allan.point(0).unwrap();
//! assert_eq!((p.m, p.n_terms), (1, 999));
//! assert!((p.dev - 0.02 / 2f64.sqrt()).abs() < 1e-15);
//! assert_eq!(allan.points().count(), 6); // m = 1 … 32
//! ```

use super::{Point, Statistic};

/// Most octave levels any history can have (m up to 2³¹).
const MAX_LEVELS: usize = 32;

/// Running sums for one octave factor.
#[derive(Debug, Clone, Copy, Default)]
struct Level {
    /// Σ of the last m samples (minus the reference).
    recent: f64,
    /// Σ of the m samples before those.
    previous: f64,
    /// Σ (recent − previous)² over the terms so far.
    sum_sq: f64,
    /// Terms so far.
    terms: u64,
}

/// Streaming overlapping Allan deviation of one axis at the octave factors 1 … `H`/2.
#[derive(Debug, Clone)]
pub struct StreamingAllan<const H: usize> {
    rate_hz: f64,
    history: [f64; H],
    count: u64,
    reference: f64,
    rejected: u64,
    levels: [Level; MAX_LEVELS],
}

impl<const H: usize> StreamingAllan<H> {
    /// Number of octave levels: m = 1, 2, …, H/2.
    pub const LEVELS: usize = H.trailing_zeros() as usize;

    /// An empty accumulator for samples at `rate_hz`.
    #[must_use]
    pub fn new(rate_hz: f64) -> Self {
        const {
            assert!(
                H >= 2 && H.is_power_of_two() && H.trailing_zeros() as usize <= MAX_LEVELS,
                "StreamingAllan history must be a power of two from 2 to 2^32"
            );
        }
        Self {
            rate_hz,
            history: [0.0; H],
            count: 0,
            reference: 0.0,
            rejected: 0,
            levels: [Level::default(); MAX_LEVELS],
        }
    }

    /// Forgets every sample.
    pub fn reset(&mut self) {
        self.count = 0;
        self.rejected = 0;
        self.levels = [Level::default(); MAX_LEVELS];
    }

    /// Sample rate, Hz.
    #[must_use]
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Samples taken so far.
    #[must_use]
    pub fn len(&self) -> u64 {
        self.count
    }

    /// No sample yet.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Non-finite samples ignored so far (they are not counted in [`Self::len`]).
    #[must_use]
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Adds one rate sample (rad/s, m/s², …). A NaN or infinite sample is ignored and
    /// counted in [`Self::rejected`].
    pub fn push(&mut self, y: f64) {
        if !y.is_finite() {
            self.rejected += 1;
            return;
        }
        if self.count == 0 {
            self.reference = y;
        }
        let v = y - self.reference;
        let c = self.count as usize; // index of this sample
        let mask = H - 1;
        let new_count = self.count + 1;
        for (k, level) in self.levels.iter_mut().enumerate().take(Self::LEVELS) {
            let m = 1_usize << k;
            let leaving_recent = if c >= m {
                self.history[(c - m) & mask]
            } else {
                0.0
            };
            level.recent += v - leaving_recent;
            if c >= m {
                let leaving_previous = if c >= 2 * m {
                    self.history[(c - 2 * m) & mask]
                } else {
                    0.0
                };
                level.previous += leaving_recent - leaving_previous;
            }
            if new_count >= 2 * m as u64 {
                let d = level.recent - level.previous;
                level.sum_sq += d * d;
                level.terms += 1;
            }
        }
        self.history[c & mask] = v;
        self.count = new_count;
        if self.count.is_multiple_of(H as u64) {
            self.refresh();
        }
    }

    /// Recomputes every level's window sums from the history, so rounding errors of the
    /// running updates never accumulate beyond `H` samples.
    fn refresh(&mut self) {
        let mask = H - 1;
        let end = self.count as usize; // one past the newest sample
        for (k, level) in self.levels.iter_mut().enumerate().take(Self::LEVELS) {
            let m = 1_usize << k;
            let recent: f64 = (end - m..end).map(|i| self.history[i & mask]).sum();
            let previous: f64 = (end - 2 * m..end - m).map(|i| self.history[i & mask]).sum();
            level.recent = recent;
            level.previous = previous;
        }
    }

    /// The point at octave level `level` (m = 2^level), or `None` before it has two terms.
    #[must_use]
    pub fn point(&self, level: usize) -> Option<Point> {
        if level >= Self::LEVELS {
            return None;
        }
        let l = &self.levels[level];
        if l.terms < 2 {
            return None;
        }
        let m = 1_usize << level;
        let n = l.terms as f64;
        Some(Point {
            m,
            tau_s: m as f64 / self.rate_hz,
            dev: libm::sqrt(l.sum_sq / (2.0 * n)) / m as f64,
            n_terms: l.terms as usize,
        })
    }

    /// Every point with at least two terms, by increasing tau.
    pub fn points(&self) -> impl Iterator<Item = Point> + '_ {
        (0..Self::LEVELS).map_while(|k| self.point(k))
    }

    /// Number of phase points the curve is computed from (samples + 1), for
    /// [`Statistic::edf`].
    #[must_use]
    pub fn phase_len(&self) -> usize {
        self.count as usize + 1
    }

    /// The statistic this computes.
    pub const STATISTIC: Statistic = Statistic::Oadev;
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::allan::phase::freq_to_phase;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn matches_batch_on_a_ramp_and_noise() {
        let n = 5000;
        let mut seed = 3_u64;
        let y: Vec<f64> = (0..n)
            .map(|i| {
                seed = seed
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                9.81 + 1e-3 * i as f64 / n as f64 + ((seed >> 11) as f64 / 9e15 - 0.5) * 0.01
            })
            .collect();
        let mut s = StreamingAllan::<256>::new(50.0);
        for &v in &y {
            s.push(v);
        }
        let mut phase = vec![0.0; n + 1];
        freq_to_phase(&y, 50.0, &mut phase);
        assert_eq!(s.points().count(), 8);
        for p in s.points() {
            let b = Statistic::Oadev.point(&phase, 50.0, p.m).unwrap();
            assert_eq!(p.n_terms, b.n_terms);
            assert_eq!(p.tau_s, b.tau_s);
            assert!((p.dev - b.dev).abs() < 1e-11 * b.dev, "{p:?} vs {b:?}");
        }
        assert_eq!(s.phase_len(), n + 1);
    }

    #[test]
    fn ignores_non_finite_samples_and_resets() {
        let mut s = StreamingAllan::<4>::new(1.0);
        for v in [1.0, f64::NAN, 2.0, f64::INFINITY, 4.0, 0.0] {
            s.push(v);
        }
        assert_eq!((s.len(), s.rejected()), (4, 2));
        // m = 1 on [1, 2, 4, 0]: differences 1, 2, −4 → σ² = (1 + 4 + 16)/(2·3).
        let p = s.point(0).unwrap();
        assert!((p.dev - (21.0_f64 / 6.0).sqrt()).abs() < 1e-15);
        assert!(s.point(1).is_none()); // m = 2 needs 4 samples for 1 term, 5 for 2
        assert!(s.point(2).is_none()); // beyond H/2
        s.reset();
        assert!(s.is_empty() && s.points().next().is_none());
    }
}
