//! The batch computation: a deviation curve with term counts, noise types and confidence
//! intervals, from a phase series in memory, in parallel over taus.

use std::fmt;
use std::str::FromStr;

use fusion_core::allan::taus::TauSet;
use fusion_core::allan::{NoiseType, Point, Statistic, ci, identify::FitPoint, noise_id};
use rayon::prelude::*;

/// Which taus: a named set or a list of seconds.
#[derive(Debug, Clone, PartialEq)]
pub enum Taus {
    /// `octave`, `decade` or `all`.
    Set(TauSet),
    /// Taus in seconds, rounded to whole samples (half to even, as `allantools` does).
    List(Vec<f64>),
}

impl Default for Taus {
    fn default() -> Self {
        Self::Set(TauSet::Octave)
    }
}

impl FromStr for Taus {
    type Err = String;

    /// `octave`, `decade`, `all`, or comma-separated taus in seconds (`0.1,1,10`).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "octave" => Ok(Self::Set(TauSet::Octave)),
            "decade" => Ok(Self::Set(TauSet::Decade)),
            "all" => Ok(Self::Set(TauSet::All)),
            list => list
                .split(',')
                .map(|t| match t.trim().parse::<f64>() {
                    Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                    _ => Err(format!(
                        "{t:?} is not a tau: expected octave, decade, all or positive seconds like 0.1,1,10"
                    )),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Self::List),
        }
    }
}

impl fmt::Display for Taus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Set(set) => f.write_str(set.name()),
            Self::List(list) => {
                let texts: Vec<String> = list.iter().map(ToString::to_string).collect();
                f.write_str(&texts.join(","))
            }
        }
    }
}

impl Taus {
    /// The averaging factors for `n_phase` phase points at `rate_hz`, ascending and unique,
    /// each below `n_phase` (a statistic then keeps those with two terms or more).
    #[must_use]
    pub fn factors(&self, rate_hz: f64, n_phase: usize) -> Vec<usize> {
        match self {
            Self::Set(set) => set.factors(n_phase).collect(),
            Self::List(taus) => {
                let mut m: Vec<usize> = taus
                    .iter()
                    .map(|t| (t * rate_hz).round_ties_even())
                    .filter(|&m| m >= 1.0 && m < n_phase as f64)
                    .map(|m| m as usize)
                    .collect();
                m.sort_unstable();
                m.dedup();
                m
            }
        }
    }
}

impl Taus {
    /// The listed taus (none for a named set) that round to no usable factor at `rate_hz`:
    /// shorter than one sample, or longer than `max_factor` samples (the longest τ the
    /// statistic has two terms at).
    #[must_use]
    pub fn unusable(&self, rate_hz: f64, max_factor: usize) -> Vec<f64> {
        match self {
            Self::Set(_) => Vec::new(),
            Self::List(taus) => taus
                .iter()
                .copied()
                .filter(|t| {
                    let m = (t * rate_hz).round_ties_even();
                    !(m >= 1.0 && m <= max_factor as f64)
                })
                .collect(),
        }
    }
}

/// One point of a curve with its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The deviation, its factor, τ and term count.
    pub point: Point,
    /// Noise type assumed for the interval.
    pub noise: NoiseType,
    /// Whether `noise` was identified at this τ (else carried over from a shorter τ, or
    /// white frequency noise when nothing could be identified).
    pub noise_identified: bool,
    /// Greenhall's equivalent degrees of freedom for `noise`.
    pub edf: Option<f64>,
    /// Lower and upper confidence bounds.
    pub interval: Option<(f64, f64)>,
}

/// A deviation curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The statistic.
    pub statistic: Statistic,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Phase points the curve was computed from.
    pub n_phase: usize,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// The points, by increasing τ.
    pub points: Vec<CurvePoint>,
}

impl Curve {
    /// The points as the noise fit takes them (EDF as weight, term count if it is missing).
    #[must_use]
    pub fn fit_points(&self) -> Vec<FitPoint> {
        self.points
            .iter()
            .map(|p| FitPoint {
                tau_s: p.point.tau_s,
                dev: p.point.dev,
                edf: p.edf.unwrap_or(p.point.n_terms as f64),
            })
            .collect()
    }
}

/// Computes `statistic` of the phase series `phase` at `taus`, each point with its
/// interval at `confidence` from Greenhall's EDF and the noise type found by the lag-1
/// method at that τ (carried over from shorter taus where too few points remain).
///
/// Runs over the taus in parallel (rayon); memory beyond `phase` is O(number of taus).
#[must_use]
pub fn curve(
    phase: &[f64],
    rate_hz: f64,
    statistic: Statistic,
    taus: &Taus,
    confidence: f64,
) -> Curve {
    let n_phase = phase.len();
    let max = statistic.max_factor(n_phase);
    let factors: Vec<usize> = taus
        .factors(rate_hz, n_phase)
        .into_iter()
        .filter(|&m| m <= max)
        .collect();
    let computed: Vec<(Point, Option<NoiseType>)> = factors
        .par_iter()
        .with_max_len(1)
        .filter_map(|&m| {
            let point = statistic.point(phase, rate_hz, m)?;
            Some((point, noise_id::lag1(phase, m).map(|id| id.noise)))
        })
        .collect();
    let mut carried = NoiseType::WhiteFrequency;
    let typed: Vec<(Point, NoiseType, bool)> = computed
        .into_iter()
        .map(|(p, id)| {
            if let Some(noise) = id {
                carried = noise;
            }
            (p, carried, id.is_some())
        })
        .collect();
    let points = typed
        .into_par_iter()
        .map(|(point, noise, noise_identified)| {
            let edf = statistic.edf(noise, point.m, n_phase);
            let interval = edf.map(|e| ci::interval(point.dev, e, confidence));
            CurvePoint {
                point,
                noise,
                noise_identified,
                edf,
                interval,
            }
        })
        .collect();
    Curve {
        statistic,
        rate_hz,
        n_phase,
        confidence,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fusion_core::allan::phase::freq_to_phase_in_place;

    #[test]
    fn parses_tau_sets_and_lists() {
        assert_eq!("octave".parse::<Taus>(), Ok(Taus::Set(TauSet::Octave)));
        assert_eq!("all".parse::<Taus>(), Ok(Taus::Set(TauSet::All)));
        assert_eq!(
            "0.1, 1,10".parse::<Taus>(),
            Ok(Taus::List(vec![0.1, 1.0, 10.0]))
        );
        assert!("1,-2".parse::<Taus>().unwrap_err().contains("\"-2\""));
        assert!("octaves".parse::<Taus>().is_err());
        assert_eq!(Taus::List(vec![0.5, 2.0]).to_string(), "0.5,2");
        // Half to even like numpy: 0.5 s at 1 Hz is m = 0 (dropped), 2.5 s is m = 2.
        let list = Taus::List(vec![0.5, 2.5, 3.5, 3.4, 100.0]);
        assert_eq!(list.factors(1.0, 50), [2, 3, 4]);
        assert_eq!(list.unusable(1.0, 24), [0.5, 100.0]);
        assert!(Taus::default().unusable(1.0, 1).is_empty());
    }

    #[test]
    fn curve_has_intervals_around_each_point() {
        let mut seed = 11_u64;
        let mut buf: Vec<f64> = (0..4000)
            .map(|_| {
                seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                (seed >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
            })
            .collect();
        buf.push(0.0);
        freq_to_phase_in_place(&mut buf, 10.0);
        let c = curve(
            &buf,
            10.0,
            Statistic::Oadev,
            &Taus::default(),
            ci::ONE_SIGMA,
        );
        assert_eq!(c.points.len(), 11); // m = 1 … 1024 (m ≤ (N − 2)/2 = 1999)
        for p in &c.points {
            let (lo, hi) = p.interval.unwrap();
            assert!(lo < p.point.dev && p.point.dev < hi, "{p:?}");
        }
        // White noise is identified where ≥ 30 points remain, carried over beyond.
        assert!(c.points[..7].iter().all(|p| p.noise_identified));
        assert!(!c.points[10].noise_identified);
        assert_eq!(c.points[0].noise, NoiseType::WhiteFrequency);
        // Longer taus have wider intervals.
        let width = |p: &CurvePoint| p.interval.unwrap().1 / p.interval.unwrap().0;
        assert!(width(&c.points[8]) > width(&c.points[1]));
    }
}
