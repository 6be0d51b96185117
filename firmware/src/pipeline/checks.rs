//! Plausibility checks on the samples themselves: frozen data registers and corrupted
//! transfers show in the numbers even when the bus reports nothing wrong.
//!
//! - **Stuck data**: a real ICM-20948 at rest still moves its six raw values by several
//!   counts from sample to sample (noise); [`STUCK_AFTER`] identical samples in a row cannot
//!   be noise, so from then on the run is marked [`Reading::stuck`] until a value changes.
//! - **Corrupted values**: a flipped bit in a transfer makes one value jump away and come
//!   straight back. A value is [`Reading::implausible`] when it differs from both neighbours
//!   by more than a tenth of the full scale, in the same direction, while the neighbours agree
//!   with each other within half that: the ICM-20948's low-pass filter (≤ 250 Hz at the
//!   project's settings, 50 Hz by default) does not let a real signal do that in one sample.
//!   Flips in the lower bits (less than a tenth of the full scale) pass unnoticed; they are
//!   within what one sample of a vibration can be.
//!
//! The check needs the next sample, so [`Checks`] holds one sample back.

use super::Reading;

/// This many identical samples in a row are stuck data (8 at 225 Hz is 36 ms).
pub const STUCK_AFTER: u32 = 8;

/// A jump beyond this fraction of the full scale, away and back, is a corrupted value.
pub const SPIKE_FRACTION_OF_FULL_SCALE: f64 = 0.1;

/// What the checks found in one batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Found {
    /// Runs of stuck samples that began.
    pub stuck_runs: u64,
    /// Samples marked stuck.
    pub stuck_samples: u64,
    /// Samples marked implausible.
    pub implausible: u64,
}

/// The checks, over the stream of readings in order.
#[derive(Debug, Clone)]
pub struct Checks {
    /// Spike thresholds, accel (m/s²) and gyro (rad/s); `None` disables the spike check.
    spike: Option<(f64, f64)>,
    /// The last sample handed on (the left neighbour of the held one).
    previous: Option<Reading>,
    /// The last sample handed on that was not implausible (the left neighbour for the spike
    /// check, so that two corrupted samples in a row are both found).
    last_good: Option<Reading>,
    held: Option<Reading>,
    /// Identical samples in a row so far (1 = no repeat).
    run: u32,
}

impl Checks {
    /// Checks with spike thresholds from the full scales (m/s², rad/s), if known.
    #[must_use]
    pub fn new(accel_full_scale_mps2: Option<f64>, gyro_full_scale_rad_s: Option<f64>) -> Self {
        Self {
            spike: accel_full_scale_mps2
                .zip(gyro_full_scale_rad_s)
                .map(|(a, g)| {
                    (
                        a * SPIKE_FRACTION_OF_FULL_SCALE,
                        g * SPIKE_FRACTION_OF_FULL_SCALE,
                    )
                }),
            previous: None,
            last_good: None,
            held: None,
            run: 0,
        }
    }

    /// Checks `batch` in place against what came before, appending to `out` every sample that
    /// is now decided (all but the newest, which waits for its right neighbour).
    pub fn push(&mut self, batch: &[Reading], out: &mut Vec<Reading>, found: &mut Found) {
        for r in batch {
            let mut r = *r;
            self.mark_stuck(&mut r, found);
            if let Some(mut middle) = self.held.take() {
                if self.is_spike(&middle, &r) {
                    middle.implausible = true;
                    found.implausible += 1;
                }
                self.previous = Some(middle);
                if !middle.implausible {
                    self.last_good = Some(middle);
                }
                out.push(middle);
            }
            self.held = Some(r);
        }
    }

    /// The stream ended: the sample held back, unchecked against a right neighbour.
    pub fn finish(&mut self, out: &mut Vec<Reading>) {
        if let Some(r) = self.held.take() {
            self.previous = Some(r);
            self.last_good = Some(r);
            out.push(r);
        }
    }

    fn mark_stuck(&mut self, r: &mut Reading, found: &mut Found) {
        let last = self.held.or(self.previous);
        let same =
            last.is_some_and(|p| p.index + 1 == r.index && p.sample.same_imu_values(&r.sample));
        self.run = if same { self.run + 1 } else { 1 };
        if self.run >= STUCK_AFTER {
            if self.run == STUCK_AFTER {
                found.stuck_runs += 1;
            }
            r.stuck = true;
            found.stuck_samples += 1;
        }
    }

    /// `middle` stands out from both neighbours on one axis (its direct neighbours in the
    /// sensor's numbering, or on the left the good sample before a corrupted one).
    fn is_spike(&self, middle: &Reading, next: &Reading) -> bool {
        let (Some((accel_t, gyro_t)), Some(prev)) = (self.spike, self.last_good.as_ref()) else {
            return false;
        };
        // The left neighbour may be one further back, past a corrupted sample.
        if middle.index.saturating_sub(prev.index) > 2 || middle.index + 1 != next.index {
            return false;
        }
        let axes = |r: &Reading| {
            let s = &r.sample;
            [
                s.accel_mps2[0],
                s.accel_mps2[1],
                s.accel_mps2[2],
                s.gyro_rad_s[0],
                s.gyro_rad_s[1],
                s.gyro_rad_s[2],
            ]
        };
        let (a, m, b) = (axes(prev), axes(middle), axes(next));
        (0..6).any(|i| {
            let t = if i < 3 { accel_t } else { gyro_t };
            let (up, down) = (m[i] - a[i], m[i] - b[i]);
            up.abs() > t
                && down.abs() > t
                && up.signum() == down.signum()
                && (b[i] - a[i]).abs() < t / 2.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use host_sim::trace::ImuSample;

    fn reading(i: u64, accel_z: f64, gyro_x: f64) -> Reading {
        Reading {
            sample: ImuSample::new(
                i as i64 * 4_444_444,
                [gyro_x, 1e-3 * (i as f64).sin(), 0.0],
                [0.0, 0.0, accel_z],
            ),
            index: i,
            ..Reading::default()
        }
    }

    fn run(checks: &mut Checks, batches: &[Vec<Reading>]) -> (Vec<Reading>, Found) {
        let mut out = Vec::new();
        let mut found = Found::default();
        for b in batches {
            checks.push(b, &mut out, &mut found);
        }
        checks.finish(&mut out);
        (out, found)
    }

    /// ±4 g, ±500 °/s.
    fn checks() -> Checks {
        Checks::new(Some(4.0 * 9.80665), Some(500_f64.to_radians()))
    }

    #[test]
    fn a_flipped_bit_is_one_implausible_sample_across_batches() {
        let mut batch: Vec<Reading> = (0..20).map(|i| reading(i, 9.8, 0.01 * i as f64)).collect();
        // Bit 14 of accel z at ±4 g: +16384 counts = +19.6 m/s²; bit 15 of a small gyro value.
        batch[7].sample.accel_mps2[2] += 19.6;
        batch[13].sample.gyro_rad_s[0] -= 8.7;
        // Two in a row: both are found (the left neighbour of 14 is 12, the last good one).
        batch[14].sample.accel_mps2[0] += 9.8;
        let (a, b) = batch.split_at(8); // the spike is the last of the first batch
        let (out, found) = run(&mut checks(), &[a.to_vec(), b.to_vec()]);
        assert_eq!(out.len(), 20);
        let bad: Vec<u64> = out
            .iter()
            .filter(|r| r.implausible)
            .map(|r| r.index)
            .collect();
        assert_eq!(bad, [7, 13, 14]);
        assert_eq!(found.implausible, 3);
        assert!(out.iter().all(|r| !r.stuck));
    }

    #[test]
    fn steps_ramps_and_gaps_are_not_spikes() {
        let mut v: Vec<Reading> = (0..30).map(|i| reading(i, 9.8, 0.0)).collect();
        // A step (an impact that stays), a fast ramp, and a jump across lost samples.
        for r in &mut v[10..] {
            r.sample.accel_mps2[2] += 15.0;
        }
        for (k, r) in v[20..25].iter_mut().enumerate() {
            r.sample.gyro_rad_s[0] += 0.5 * k as f64;
        }
        v.remove(27);
        v[26].sample.accel_mps2[2] += 19.6;
        let (_, found) = run(&mut checks(), &[v]);
        assert_eq!(found.implausible, 0);
        // Without full scales there is no spike check at all.
        let mut spiky: Vec<Reading> = (0..5).map(|i| reading(i, 9.8, 0.0)).collect();
        spiky[2].sample.accel_mps2[2] += 19.6;
        let (_, found) = run(&mut Checks::new(None, None), &[spiky]);
        assert_eq!(found.implausible, 0);
    }

    #[test]
    fn frozen_registers_are_stuck_after_eight_identical_samples() {
        let mut v: Vec<Reading> = (0..40).map(|i| reading(i, 9.8, 0.001 * i as f64)).collect();
        let frozen = v[9].sample.gyro_rad_s;
        for r in &mut v[10..25] {
            r.sample.gyro_rad_s = frozen;
        }
        // Sample 9 and 10..25 are identical: 16 in a row, stuck from the 8th (index 16).
        let (out, found) = run(&mut checks(), &[v[..12].to_vec(), v[12..].to_vec()]);
        let stuck: Vec<u64> = out.iter().filter(|r| r.stuck).map(|r| r.index).collect();
        assert_eq!(stuck, (16..25).collect::<Vec<_>>());
        assert_eq!((found.stuck_runs, found.stuck_samples), (1, 9));
        // Seven repeats are a coincidence, not a fault.
        let mut w: Vec<Reading> = (0..20).map(|i| reading(i, 9.8, 0.001 * i as f64)).collect();
        let frozen = w[4].sample.gyro_rad_s;
        for r in &mut w[5..11] {
            r.sample.gyro_rad_s = frozen;
        }
        let (_, found) = run(&mut checks(), &[w]);
        assert_eq!(found.stuck_samples, 0);
    }
}
