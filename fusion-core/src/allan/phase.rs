//! Rate samples to phase: the integral the Allan deviation is defined on.
//!
//! For rate-type samples `y` (a gyro's rad/s, an accelerometer's m/s²; "fractional
//! frequency" in the timing literature) at `rate_hz`, the phase is
//! `x[0] = 0, x[k] = (y[0] + … + y[k−1] − k·ȳ) / rate_hz` (angle for a gyro, velocity for an
//! accelerometer), as `allantools.frequency2phase` computes it. Removing the mean ȳ changes
//! no deviation (every statistic here differences the phase at least twice) but keeps the
//! phase small, so its differences lose no digits.

/// Mean of a slice (0 for an empty one), summed in blocks of eight so it is both fast and
/// as accurate as a pairwise sum for the lengths met here.
#[must_use]
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut acc = [0.0_f64; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    let mut sum = acc.iter().sum::<f64>();
    for v in rest {
        sum += v;
    }
    sum / values.len() as f64
}

/// Integrates rate samples into phase in place.
///
/// `buf` holds the `N = buf.len() − 1` rate samples in `buf[..N]` (the last slot is room for
/// the extra phase point and its value is ignored); on return it holds the `N + 1` phase
/// points. Phase is in the samples' unit times seconds.
///
/// ```
/// use fusion_core::allan::phase::freq_to_phase_in_place;
///
/// let mut buf = [1.0, 3.0, 2.0, 0.0];
/// freq_to_phase_in_place(&mut buf, 2.0);
/// // mean 2: x = [0, (1−2)/2, (1+3−4)/2, (1+3+2−6)/2]
/// assert_eq!(buf, [0.0, -0.5, 0.0, 0.0]);
/// ```
pub fn freq_to_phase_in_place(buf: &mut [f64], rate_hz: f64) {
    let Some(n) = buf.len().checked_sub(1) else {
        return;
    };
    let mean = mean(&buf[..n]);
    let dt = 1.0 / rate_hz;
    let mut sum = 0.0;
    let mut previous = buf[0];
    buf[0] = 0.0;
    // Each slot takes the sum up to the sample it held before, so shift as we go.
    for slot in &mut buf[1..] {
        let current = *slot;
        sum += previous - mean;
        *slot = sum * dt;
        previous = current;
    }
}

/// Integrates rate samples `freq` into `phase` (which must be one longer).
///
/// # Panics
/// If `phase.len() != freq.len() + 1`.
pub fn freq_to_phase(freq: &[f64], rate_hz: f64, phase: &mut [f64]) {
    assert_eq!(phase.len(), freq.len() + 1, "phase must be one longer");
    phase[..freq.len()].copy_from_slice(freq);
    freq_to_phase_in_place(phase, rate_hz);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_place_matches_the_definition() {
        let y = [0.5, -1.25, 3.0, 2.0, -0.75];
        let mut phase = [0.0; 6];
        freq_to_phase(&y, 4.0, &mut phase);
        let mean = y.iter().sum::<f64>() / 5.0;
        let mut expected = [0.0; 6];
        for k in 1..6 {
            expected[k] = y[..k].iter().map(|v| v - mean).sum::<f64>() / 4.0;
        }
        for (a, b) in phase.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15, "{phase:?} vs {expected:?}");
        }
    }

    #[test]
    fn empty_and_single() {
        let mut empty: [f64; 0] = [];
        freq_to_phase_in_place(&mut empty, 1.0);
        let mut one = [7.0];
        freq_to_phase_in_place(&mut one, 1.0);
        assert_eq!(one, [0.0]);
        assert_eq!(mean(&[]), 0.0);
    }
}
