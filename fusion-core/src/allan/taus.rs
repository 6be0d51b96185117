//! The averaging factors `m` (τ = m / rate) of the usual tau sets, as `allantools`
//! generates them for a phase series of `N` points:
//!
//! - [`TauSet::Octave`]: 1, 2, 4, …, 2^⌊log₂ N⌋;
//! - [`TauSet::Decade`]: 1, 2, 4, 10, 20, 40, 100, … up to 4·10^⌊log₁₀ N⌋ (Stable32's spacing);
//! - [`TauSet::All`]: every m from 1 to N − 1.
//!
//! All of them keep only m < N; a statistic then drops the factors with fewer than two
//! terms ([`super::Statistic::max_factor`]).

/// A tau set named by a keyword.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TauSet {
    /// Powers of two.
    Octave,
    /// 1, 2, 4 times powers of ten.
    Decade,
    /// Every factor.
    All,
}

impl TauSet {
    /// The keyword (`"octave"`, `"decade"`, `"all"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Octave => "octave",
            Self::Decade => "decade",
            Self::All => "all",
        }
    }

    /// The averaging factors for `n_phase` phase points, ascending, each below `n_phase`.
    pub fn factors(self, n_phase: usize) -> impl Iterator<Item = usize> + Clone {
        let (octave, decade, all) = match self {
            Self::Octave => (true, false, false),
            Self::Decade => (false, true, false),
            Self::All => (false, false, true),
        };
        let top_octave = n_phase.checked_ilog2().unwrap_or(0);
        let top_decade = n_phase.checked_ilog10().unwrap_or(0);
        let octaves = (0..=top_octave)
            .filter(move |_| octave)
            .map(|k| 1_usize << k);
        let decades = (0..=top_decade).filter(move |_| decade).flat_map(|k| {
            let p = 10_usize.pow(k);
            [p, 2 * p, 4 * p]
        });
        let every = (1..n_phase).filter(move |_| all);
        octaves
            .chain(decades)
            .chain(every)
            .filter(move |&m| m >= 1 && m < n_phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collect<const N: usize>(it: impl Iterator<Item = usize>) -> heapless::Vec<usize, N> {
        it.collect()
    }

    #[test]
    fn octave_decade_all() {
        assert_eq!(
            collect::<16>(TauSet::Octave.factors(1001)).as_slice(),
            [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]
        );
        assert_eq!(
            collect::<16>(TauSet::Octave.factors(1024)).as_slice(),
            [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]
        );
        assert_eq!(
            collect::<16>(TauSet::Decade.factors(1001)).as_slice(),
            [1, 2, 4, 10, 20, 40, 100, 200, 400, 1000]
        );
        assert_eq!(
            collect::<16>(TauSet::Decade.factors(1000)).as_slice(),
            [1, 2, 4, 10, 20, 40, 100, 200, 400]
        );
        assert_eq!(
            collect::<16>(TauSet::Decade.factors(999)).as_slice(),
            [1, 2, 4, 10, 20, 40, 100, 200, 400]
        );
        assert_eq!(
            collect::<16>(TauSet::All.factors(6)).as_slice(),
            [1, 2, 3, 4, 5]
        );
        assert_eq!(TauSet::Octave.factors(0).count(), 0);
        assert_eq!(TauSet::Octave.factors(1).count(), 0);
        assert_eq!(TauSet::Decade.factors(3).count(), 2);
    }
}
