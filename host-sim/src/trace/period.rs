//! Sample timing: the median period, and what a poller at another rate reads.

use super::ImuSample;
#[cfg(doc)]
use super::Trace;

/// What a poller reading every `period_ns` from `first_ns` on gets from `samples` (in time
/// order): at each read the newest sample not after it, as (its index, the read's time), ns,
/// until the read that sees the last sample. A poller slower than the sensor skips samples
/// (a 10 Hz recording of a simulated 225 Hz one); one faster reads a sample again. Reads
/// before the first sample get nothing.
///
/// # Panics
/// If `period_ns` is not positive.
#[must_use]
pub fn newest_at_each_read(
    samples: &[ImuSample],
    first_ns: i64,
    period_ns: i64,
) -> Vec<(usize, i64)> {
    assert!(period_ns > 0, "a poller's period must be positive");
    let mut reads = Vec::new();
    let mut seen = 0;
    let mut read_ns = first_ns;
    while seen < samples.len() {
        seen += samples[seen..].partition_point(|s| s.t_ns <= read_ns);
        if seen > 0 {
            reads.push((seen - 1, read_ns));
        }
        read_ns += period_ns;
    }
    reads
}

/// Median interval between consecutive samples, s (0 for fewer than two): what
/// [`Trace::median_period_s`] gives, for samples not in a [`Trace`].
#[must_use]
pub fn median_period_s(samples: &[ImuSample]) -> f64 {
    let mut dt: Vec<i64> = samples
        .windows(2)
        .map(|w| w[1].t_ns.saturating_sub(w[0].t_ns))
        .collect();
    median_ns(&mut dt).map_or(0.0, |m| m as f64 * 1e-9)
}

/// The median of `values_ns` (of an even count, the upper of the two middle ones), which it
/// reorders; `None` when empty.
pub fn median_ns(values_ns: &mut [i64]) -> Option<i64> {
    if values_ns.is_empty() {
        return None;
    }
    let mid = values_ns.len() / 2;
    Some(*values_ns.select_nth_unstable(mid).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_poller_gets_the_newest_sample_at_each_read() {
        let at = |ts: &[i64]| -> Vec<ImuSample> {
            ts.iter()
                .map(|&t| ImuSample::new(t, [0.0; 3], [0.0; 3]))
                .collect()
        };
        // Slower than the sensor: samples skipped.
        let fast = at(&[0, 10, 20, 30, 40, 50]);
        assert_eq!(
            newest_at_each_read(&fast, 5, 25),
            [(0, 5), (3, 30), (5, 55)]
        );
        // Faster than the sensor (or a gap): a sample read again.
        let gap = at(&[0, 10, 100]);
        assert_eq!(
            newest_at_each_read(&gap, 0, 25),
            [(0, 0), (1, 25), (1, 50), (1, 75), (2, 100)]
        );
        // Reads before the first sample get nothing.
        assert_eq!(
            newest_at_each_read(&at(&[50, 60]), 0, 25),
            [(0, 50), (1, 75)]
        );
        assert_eq!(newest_at_each_read(&[], 0, 25), []);
    }
}
