//! The deviations of a phase series held in a slice: the batch form.
//!
//! Each statistic takes the `N` phase points `x` (see [`super::phase`]) at `rate_hz` and an
//! averaging factor `m` (τ = m / `rate_hz`), exactly as NIST SP 1065 and `allantools` define
//! them:
//!
//! | statistic | σ²(τ) | terms |
//! |---|---|---|
//! | [`Statistic::Adev`] | `Σ (x[i+2m] − 2x[i+m] + x[i])² / (2 n τ²)`, i = 0, m, 2m, … | ⌈(N − 2m)/m⌉ |
//! | [`Statistic::Oadev`] | the same over every i | N − 2m |
//! | [`Statistic::Mdev`] | `Σⱼ (Σᵢ₌ⱼ^{j+m−1} x[i+2m] − 2x[i+m] + x[i])² / (2 m² n τ²)` | N − 3m + 1 |
//! | [`Statistic::Tdev`] | τ² · σ²(MDEV) / 3 (in phase units) | N − 3m + 1 |
//!
//! A factor with fewer than two terms has no point (as `allantools` drops it).

use libm::sqrt;

use super::Point;
use super::edf;
use super::noise_id::NoiseType;

/// Which deviation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Statistic {
    /// Non-overlapping Allan deviation (`allantools.adev`).
    Adev,
    /// Overlapping Allan deviation (`allantools.oadev`): the usual IMU curve.
    Oadev,
    /// Modified Allan deviation (`allantools.mdev`): separates white from flicker phase noise.
    Mdev,
    /// Time deviation (`allantools.tdev`), τ·MDEV/√3, in phase units (rad for a gyro).
    Tdev,
}

impl Statistic {
    /// Every statistic, in a fixed order.
    pub const ALL: [Self; 4] = [Self::Adev, Self::Oadev, Self::Mdev, Self::Tdev];

    /// Short lower-case name (`"oadev"`, ...), as `allantools` names the function.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Adev => "adev",
            Self::Oadev => "oadev",
            Self::Mdev => "mdev",
            Self::Tdev => "tdev",
        }
    }

    /// Number of terms at factor `m` for `n_phase` phase points (0 when there are none).
    #[must_use]
    pub const fn n_terms(self, n_phase: usize, m: usize) -> usize {
        if m == 0 {
            return 0;
        }
        match self {
            Self::Adev => match n_phase.checked_sub(2 * m) {
                Some(r) if r > 0 => r.div_ceil(m),
                _ => 0,
            },
            Self::Oadev => n_phase.saturating_sub(2 * m),
            Self::Mdev | Self::Tdev => match n_phase.checked_sub(3 * m) {
                Some(r) => r + 1,
                None => 0,
            },
        }
    }

    /// The largest factor with at least two terms (0 if there is none).
    #[must_use]
    pub const fn max_factor(self, n_phase: usize) -> usize {
        match self {
            // ADEV: ⌈(N − 2m)/m⌉ ≥ 2 ⇔ N − 2m > m ⇔ m ≤ (N − 1)/3; MDEV: N − 3m + 1 ≥ 2.
            Self::Adev | Self::Mdev | Self::Tdev => n_phase.saturating_sub(1) / 3,
            Self::Oadev => n_phase.saturating_sub(2) / 2,
        }
    }

    /// The deviation at factor `m` of the phase series `phase` sampled at `rate_hz`, or
    /// `None` when it has fewer than two terms.
    #[must_use]
    pub fn point(self, phase: &[f64], rate_hz: f64, m: usize) -> Option<Point> {
        let n = self.n_terms(phase.len(), m);
        if n < 2 {
            return None;
        }
        let tau_s = m as f64 / rate_hz;
        let mf = m as f64;
        let dev = match self {
            Self::Adev => sqrt(adev_sum(phase, m) / (2.0 * n as f64)) / mf * rate_hz,
            Self::Oadev => sqrt(oadev_sum(phase, m) / (2.0 * n as f64)) / mf * rate_hz,
            Self::Mdev => mdev(phase, m, n, rate_hz),
            Self::Tdev => tau_s * mdev(phase, m, n, rate_hz) / sqrt(3.0),
        };
        Some(Point {
            m,
            tau_s,
            dev,
            n_terms: n,
        })
    }

    /// Greenhall's equivalent degrees of freedom of this statistic at factor `m` for
    /// `n_phase` phase points and noise type `noise` (see [`edf::greenhall`]).
    #[must_use]
    pub fn edf(self, noise: NoiseType, m: usize, n_phase: usize) -> Option<f64> {
        let (overlapping, modified) = match self {
            Self::Adev => (false, false),
            Self::Oadev => (true, false),
            Self::Mdev | Self::Tdev => (true, true),
        };
        edf::greenhall(noise.alpha(), 2, m, n_phase, overlapping, modified)
    }
}

/// `Σ (x[i+2m] − 2x[i+m] + x[i])²` over every i with i + 2m < N.
///
/// The sum runs in eight independent lanes so the compiler vectorises it.
#[must_use]
pub fn oadev_sum(phase: &[f64], m: usize) -> f64 {
    let n = phase.len().saturating_sub(2 * m);
    if n == 0 {
        return 0.0;
    }
    second_difference_sum(&phase[..n], &phase[m..m + n], &phase[2 * m..2 * m + n])
}

/// `Σ (c[i] − 2b[i] + a[i])²` for equal-length slices, in eight lanes.
fn second_difference_sum(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0.0_f64; LANES];
    let (ac, bc, cc) = (
        a.chunks_exact(LANES),
        b.chunks_exact(LANES),
        c.chunks_exact(LANES),
    );
    let (ar, br, cr) = (ac.remainder(), bc.remainder(), cc.remainder());
    for ((a, b), c) in ac.zip(bc).zip(cc) {
        for k in 0..LANES {
            let d = c[k] - 2.0 * b[k] + a[k];
            acc[k] += d * d;
        }
    }
    let mut sum = 0.0;
    for ((a, b), c) in ar.iter().zip(br).zip(cr) {
        let d = c - 2.0 * b + a;
        sum += d * d;
    }
    // Pairwise reduction of the lanes.
    let s4 = [
        acc[0] + acc[4],
        acc[1] + acc[5],
        acc[2] + acc[6],
        acc[3] + acc[7],
    ];
    (s4[0] + s4[2]) + (s4[1] + s4[3]) + sum
}

/// `Σ (x[i+2m] − 2x[i+m] + x[i])²` for i = 0, m, 2m, … with i + 2m < N.
fn adev_sum(phase: &[f64], m: usize) -> f64 {
    let mut sum = 0.0;
    let mut i = 0;
    while i + 2 * m < phase.len() {
        let d = phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i];
        sum += d * d;
        i += m;
    }
    sum
}

/// Modified Allan deviation with `n` terms, by the running-sum recursion of SP 1065 eq. (14)
/// (each inner sum is the previous one plus a third difference).
fn mdev(phase: &[f64], m: usize, n: usize, rate_hz: f64) -> f64 {
    let x = phase;
    let mut v: f64 = (0..m).map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i]).sum();
    let mut sum = v * v;
    for i in 0..n - 1 {
        v += x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i];
        sum += v * v;
    }
    let mf = m as f64;
    sqrt(sum / (2.0 * n as f64)) / (mf * mf) * rate_hz
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The NBS14 1000-point frequency set, regenerated from its formula (NIST SP 1065
    /// §12.2): n₀ = 1234567890, nᵢ₊₁ = 16807·nᵢ mod 2147483647, yᵢ = nᵢ / 2147483647.
    fn nbs14_1000_phase() -> [f64; 1001] {
        let mut buf = [0.0; 1001];
        let mut n: u64 = 1_234_567_890;
        for slot in buf.iter_mut().take(1000) {
            *slot = n as f64 / 2_147_483_647.0;
            n = n * 16_807 % 2_147_483_647;
        }
        super::super::phase::freq_to_phase_in_place(&mut buf, 1.0);
        buf
    }

    #[test]
    fn term_counts_follow_sp1065() {
        let n = 1001;
        assert_eq!(Statistic::Oadev.n_terms(n, 1), 999);
        assert_eq!(Statistic::Oadev.n_terms(n, 128), 745);
        assert_eq!(Statistic::Adev.n_terms(n, 1), 999);
        assert_eq!(Statistic::Adev.n_terms(n, 2), 499);
        assert_eq!(Statistic::Adev.n_terms(n, 3), 332);
        assert_eq!(Statistic::Mdev.n_terms(n, 1), 999);
        assert_eq!(Statistic::Mdev.n_terms(n, 10), 972);
        assert_eq!(Statistic::Oadev.n_terms(n, 0), 0);
        assert_eq!(Statistic::Oadev.n_terms(n, 600), 0);
        for s in Statistic::ALL {
            let max = s.max_factor(n);
            assert!(s.n_terms(n, max) >= 2, "{s:?}");
            assert!(s.n_terms(n, max + 1) < 2, "{s:?}");
        }
    }

    #[test]
    fn nbs14_1000_point_published_values() {
        // NIST SP 1065 Table 32 (τ = 1, 10, 100 s).
        let expect = [
            (Statistic::Adev, [0.2922319, 0.09965736, 0.03897804]),
            (Statistic::Oadev, [0.2922319, 0.09159953, 0.03241343]),
            (Statistic::Mdev, [0.2922319, 0.06172376, 0.02170921]),
            (Statistic::Tdev, [0.1687202, 0.3563623, 1.253382]),
        ];
        let phase = nbs14_1000_phase();
        for (s, values) in expect {
            for (m, want) in [1, 10, 100].into_iter().zip(values) {
                let p = s.point(&phase, 1.0, m).unwrap();
                assert!(
                    (p.dev - want).abs() < 1e-6 * want,
                    "{s:?} m={m}: {} vs {want}",
                    p.dev
                );
            }
        }
    }

    #[test]
    fn too_few_terms_give_no_point() {
        assert!(Statistic::Oadev.point(&[0.0, 1.0, 2.0], 1.0, 1).is_none());
        assert!(
            Statistic::Oadev
                .point(&[0.0, 1.0, 2.0, 4.0], 1.0, 1)
                .is_some()
        );
        let x = [0.0, 1.0, 3.0, 2.0, 5.0, 4.0, 4.0];
        assert!(Statistic::Mdev.point(&x, 1.0, 2).is_some());
        assert!(Statistic::Mdev.point(&x, 1.0, 3).is_none());
        assert!(Statistic::Oadev.point(&x, 1.0, 0).is_none());
    }

    #[test]
    fn lanes_match_a_plain_sum() {
        let x: [f64; 37] = core::array::from_fn(|i| ((i * i) % 11) as f64 - 0.3 * i as f64);
        for m in 1..=17 {
            let plain: f64 = (0..37 - 2 * m)
                .map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2))
                .sum();
            assert!((oadev_sum(&x, m) - plain).abs() <= 1e-12 * plain, "m={m}");
        }
        assert_eq!(oadev_sum(&x, 19), 0.0);
    }
}
