//! What in a recording limits dead reckoning, told to the person replaying it.
//!
//! A replay that ends metres off says nothing about why. These notes name the recording's
//! conditions that the estimator cannot undo (too low a rate for a hand's rotation, the
//! course recorder's gravity restoration, no stop to end the drift) with what each costs on
//! the simulated hand-pushed trips (`reckon_tests::trips`, the README's table) and what to
//! record instead.

use std::fmt;

use fusion_core::gyro_integration::StartBias;
use host_sim::trace::Trace;
use nalgebra::Vector3;

use super::{Estimator, Options, Run, max_gap_s};

/// Below this sample rate a hand's rotation (the lab's traces turn at up to 0.2 rad/s RMS
/// above 2 Hz) is not resolved, Hz.
pub const LOW_RATE_HZ: f64 = 40.0;

/// A board turning faster than this was moved by hand (the lab's rocked at 0.2–0.4 rad/s;
/// a still gyro reads under 0.01), rad/s.
const HAND_RATE_RAD_S: f64 = 0.1;

/// One condition of a recording that limits dead reckoning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Note {
    /// Sampled below [`LOW_RATE_HZ`] while the board turned.
    LowRate {
        /// Distinct samples per second.
        rate_hz: f64,
        /// The run was smoothed already.
        smoothed: bool,
    },
    /// The sidecar says the recorder subtracted its start-up mean and put `+g` back on z.
    GravityRestored,
    /// No zero-velocity update after the board began to move (default estimator only).
    NoStopAfterMoving,
    /// No zero-velocity update at all (default estimator only).
    NeverStill,
    /// Steps between rows longer than the estimator's `max_gap_s`: gaps in the data.
    Gaps {
        /// How many.
        count: usize,
        /// The longest, s.
        longest_s: f64,
        /// The line of the row after the first (the header is line 1).
        first_line: usize,
    },
    /// Exact duplicate rows were dropped.
    Duplicates {
        /// How many.
        dropped: u64,
        /// Rows in the trace.
        rows: usize,
    },
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::LowRate { rate_hz, smoothed } => {
                write!(
                    f,
                    "{rate_hz:.1} Hz is too slow for a hand's rotation: the tilt, and the gravity \
                     it leaks, are off between stops (simulated hand-pushed trips at 10 Hz \
                     stray about 1 m along the way, 0.2 m smoothed)"
                )?;
                if !smoothed {
                    write!(f, "; --smooth repairs the path between stops")?;
                }
                write!(f, ". Record at 225 Hz (reckon record)")
            }
            Self::GravityRestored => write!(
                f,
                "the recorder subtracted its start-up mean, gravity included, and put +g back \
                 on z: the board's start tilt is now an accelerometer bias that comes back at \
                 every turn, which the estimator can only learn from the turns. Record raw"
            ),
            Self::NoStopAfterMoving => write!(
                f,
                "no zero-velocity update after the board began to move: nothing stops the \
                 drift, which grows with the square of the time. Hold the board still for \
                 2-3 s at each end"
            ),
            Self::NeverStill => write!(
                f,
                "the board was never still long enough for a zero-velocity update: the tilt \
                 was never levelled and nothing stops the drift. Start and end with 2-3 s of \
                 stillness"
            ),
            Self::Gaps {
                count,
                longest_s,
                first_line,
            } => write!(
                f,
                "{count} gap(s) in the data longer than {max_gap_s} s (the first before line \
                 {first_line}, the longest {longest_s:.1} s): the default estimator integrates \
                 nothing across one and starts navigating again from where it was once the \
                 board is still; the seed preset integrates straight through",
                max_gap_s = max_gap_s()
            ),
            Self::Duplicates { dropped, rows } => write!(
                f,
                "{dropped} of {rows} rows were exact repeats of the row before (a poller \
                 faster than the sensor) and were dropped"
            ),
        }
    }
}

/// The notes for `run`, the result of `options` over `trace`.
#[must_use]
pub fn notes(trace: &Trace, run: &Run, options: &Options) -> Vec<Note> {
    let mut notes = Vec::new();
    let m = &run.metrics;
    let span_s = trace.duration_s();
    let distinct = m
        .track
        .samples
        .saturating_sub(usize::try_from(m.duplicates_dropped).unwrap_or(0));
    if span_s > 0.0 && distinct > 1 {
        let rate_hz = (distinct - 1) as f64 / span_s;
        // Against the first second's mean (the lab's gyro calibration): a still gyro's
        // offset can be up to 0.09 rad/s.
        let rate = |x: &host_sim::trace::ImuSample| Vector3::from(x.gyro_rad_s.map(|v| v as f32));
        let mut start = StartBias::new(1.0);
        for x in &trace.samples {
            start.update(x.t_ns, &rate(x));
            if start.done() {
                break;
            }
        }
        let offset = start.bias_rad_s();
        let turned = trace
            .samples
            .iter()
            .any(|x| f64::from((rate(x) - offset).norm()) > HAND_RATE_RAD_S);
        if rate_hz < LOW_RATE_HZ && turned {
            notes.push(Note::LowRate {
                rate_hz,
                smoothed: options.smooth,
            });
        }
    }
    if trace
        .sidecar
        .as_ref()
        .and_then(|s| s.gravity_restored)
        .unwrap_or(false)
    {
        notes.push(Note::GravityRestored);
    }
    if matches!(options.estimator, Estimator::Default(_)) {
        let zupt: Vec<bool> = run.points.iter().map(|p| p.zero_velocity).collect();
        match zupt.iter().position(|&z| z) {
            None => notes.push(Note::NeverStill),
            Some(first) => {
                let moved = zupt[first..].iter().position(|&z| !z).map(|i| first + i);
                if moved.is_some_and(|i| !zupt[i..].contains(&true)) {
                    notes.push(Note::NoStopAfterMoving);
                }
            }
        }
    }
    let gaps: Vec<(usize, f64)> = trace
        .samples
        .windows(2)
        .enumerate()
        .map(|(k, w)| (k + 1, (w[1].t_ns - w[0].t_ns) as f64 * 1e-9))
        .filter(|&(_, dt_s)| dt_s > max_gap_s())
        .collect();
    if let Some(&(row, _)) = gaps.first() {
        notes.push(Note::Gaps {
            count: gaps.len(),
            longest_s: gaps.iter().map(|&(_, dt_s)| dt_s).fold(0.0, f64::max),
            first_line: row + 2,
        });
    }
    if m.duplicates_dropped > 0 {
        notes.push(Note::Duplicates {
            dropped: m.duplicates_dropped,
            rows: m.track.samples,
        });
    }
    notes
}

#[cfg(test)]
mod tests {
    use host_sim::quick::{SimSpec, simulate};
    use host_sim::trace::{ImuSample, Sidecar, newest_at_each_read};

    use super::*;
    use crate::dead_reckoning::run;

    fn trip() -> Vec<ImuSample> {
        simulate(&SimSpec::named("there-and-back", 4).unwrap()).imu
    }

    fn notes_of(samples: Vec<ImuSample>, sidecar: Option<Sidecar>, options: &Options) -> Vec<Note> {
        let trace = Trace {
            samples,
            sidecar,
            ..Trace::default()
        };
        notes(&trace, &run(&trace, None, options).unwrap(), options)
    }

    /// What a poller reading every 0.1 s records, stamped with the samples' own times.
    fn polled(samples: &[ImuSample]) -> Vec<ImuSample> {
        newest_at_each_read(samples, 0, 100_000_000)
            .into_iter()
            .map(|(i, _)| samples[i])
            .collect()
    }

    #[test]
    fn a_225_hz_trip_with_stops_has_nothing_to_say() {
        assert_eq!(notes_of(trip(), None, &Options::default()), []);
    }

    #[test]
    fn a_10_hz_trip_that_turns_is_told_to_smooth_unless_it_did() {
        let trajectory = host_sim::scenario::parse_segments(
            "hold 2\nmove 1 0 0 rotate 8 -5 3 in 2 wobble 1.5 4 1 1 0\nhold 2\n\
             move 0 0 0 rotate 0 0 0 in 2\nhold 2\n",
        )
        .unwrap()
        .build();
        let spec = SimSpec::new(
            host_sim::scenario::Scenario {
                name: "rocked".into(),
                trajectory,
                truth: host_sim::trace::GroundTruth::default(),
            },
            4,
        );
        let rocked = simulate(&spec).imu;
        for smooth in [false, true] {
            let options = Options::default_in(fusion_core::dead_reckoning::Dims::Three, smooth);
            let n = notes_of(polled(&rocked), None, &options);
            let [Note::LowRate { rate_hz, smoothed }] = n[..] else {
                panic!("{n:?}");
            };
            assert!((rate_hz - 10.0).abs() < 0.1 && smoothed == smooth, "{n:?}");
            assert_eq!(n[0].to_string().contains("--smooth"), !smooth);
        }
        // Polled at 10 Hz, a trip that does not turn loses nothing to the rate, nor does a
        // still board whose gyro reads 0.15 rad/s (an offset, as the first second shows).
        assert_eq!(notes_of(polled(&trip()), None, &Options::default()), []);
        let mut still = simulate(&SimSpec::named("stationary", 4).unwrap()).imu;
        for s in &mut still {
            s.gyro_rad_s[0] += 0.15;
        }
        assert_eq!(notes_of(polled(&still), None, &Options::default()), []);
    }

    #[test]
    fn the_recording_s_own_conditions_are_named() {
        let restored = Sidecar {
            gravity_restored: Some(true),
            ..Sidecar::default()
        };
        assert_eq!(
            notes_of(trip(), Some(restored), &Options::default()),
            [Note::GravityRestored]
        );
        // Cut 1 s into the first move: the drift is never stopped again.
        let samples = trip();
        let t0 = samples[0].t_ns;
        let cut: Vec<_> = samples
            .into_iter()
            .take_while(|s| s.t_ns - t0 < 3_000_000_000)
            .collect();
        assert_eq!(
            notes_of(cut.clone(), None, &Options::default()),
            [Note::NoStopAfterMoving]
        );
        // The seed preset has no zero-velocity updates to judge by.
        assert_eq!(
            notes_of(cut, None, &Options::seed(fusion_core::seed::SeedDims::Two)),
            []
        );
        // An hour's pause a second in, while still: named, with the line after it.
        let mut paused = trip();
        let t0 = paused[0].t_ns;
        let k = paused
            .iter()
            .position(|s| s.t_ns - t0 >= 1_000_000_000)
            .unwrap();
        for s in &mut paused[k..] {
            s.t_ns += 3_600_000_000_000;
        }
        let n = notes_of(paused, None, &Options::default());
        let [
            Note::Gaps {
                count: 1,
                longest_s,
                first_line,
            },
        ] = n[..]
        else {
            panic!("{n:?}");
        };
        assert!(
            (longest_s - 3600.0).abs() < 0.1 && first_line == k + 2,
            "{n:?}"
        );
        let doubled: Vec<_> = trip().into_iter().flat_map(|s| [s, s]).collect();
        let rows = doubled.len();
        assert_eq!(
            notes_of(doubled, None, &Options::default()),
            [Note::Duplicates {
                dropped: rows as u64 / 2,
                rows
            }]
        );
    }
}
