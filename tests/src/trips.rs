//! Hand-pushed trips drawn at random on host-sim and recorded the ways the lab recorded its
//! traces: recordings beyond the shared ones, with known truth, for checking that what the
//! estimator does on the lab's seven files is not fitted to them.
//!
//! A trip is a there-and-back (once or three times) of a random length and pace along body x,
//! starting from a random tilt of up to 8° (a board on a bench; the lab's restored traces started
//! 7.4–7.7° off level), with or without a pause at the far end, still or held by a hand that keeps
//! rocking the board. Half the trips glide; the others are pushed in strokes that rock, yaw and
//! shake the board as a hand does. Each trip is recorded five ways ([`Recording`]): through the
//! FIFO at 225 Hz, polled at 10 Hz behind the 5.7 Hz low-pass, as the lab's 10 Hz recorder did
//! (late reads, 10 ms stamps, gravity restored), at 225 Hz with the course recorder's start-up mean
//! subtracted and gravity put back on z (its "gravity restored" traces), and at 225 Hz with the
//! accelerometer calibrated.

use std::ops::RangeInclusive;

use fusion_core::dead_reckoning::Dims;
use host_sim::config::ChipConfig;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{Scenario, parse_segments};
use host_sim::sensor::PartErrors;
use host_sim::trace::{GroundTruth, ImuSample, Trace, TruthSample, newest_at_each_read};
use rand::{Rng as _, SeedableRng as _};
use rand_chacha::ChaCha8Rng;

use reckon::dead_reckoning::{Metrics, Options, RunError, run};

use crate::lab::{Lab, default_with, geometry_error};

/// How a trip was recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recording {
    /// `reckon record`'s FIFO at 225 Hz.
    Fifo225,
    /// A poller reading the data registers every 0.1 s, both low-passes at 5.7 Hz
    /// (`DLPFCFG` 6).
    Poll10,
    /// 225 Hz with the mean of the first second subtracted and `+g` added on z.
    GravityRestored,
    /// The lab's 10 Hz recorder: the vendor driver's settings ([`ChipConfig::lab`], 140.6 Hz
    /// behind the 5.7 Hz low-pass) read by a loop sleeping 0.1 s, each reading stamped with
    /// the time it was read to 10 ms (`time.time()` printed with two decimals), and gravity
    /// restored as in [`Recording::GravityRestored`].
    LabPoll10,
    /// 225 Hz corrected by the part's own accelerometer bias and scale, what a six-position
    /// calibration finds (`reckon calibrate accel` gets within 2 mm/s² of them on host-sim);
    /// the cross-axis coupling stays.
    Calibrated,
}

impl Recording {
    /// All five, in table order.
    pub const ALL: [Self; 5] = [
        Self::Fifo225,
        Self::Poll10,
        Self::LabPoll10,
        Self::GravityRestored,
        Self::Calibrated,
    ];

    /// A short label for tables.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Fifo225 => "FIFO 225 Hz",
            Self::Poll10 => "poll 10 Hz",
            Self::LabPoll10 => "lab's 10 Hz recorder",
            Self::GravityRestored => "225 Hz, gravity restored",
            Self::Calibrated => "225 Hz, calibrated",
        }
    }
}

/// A trip's plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Its segment file (host-sim's format).
    pub segments: String,
    /// How far it goes, m.
    pub stated_m: f64,
    /// Its whole path, m.
    pub travelled_m: f64,
    /// Pushed in strokes, rocking (else a smooth glide).
    pub strokes: bool,
    /// It pauses at the far end with the hand keeping hold of the board, which rocks on the
    /// spot (else a pause, if any, is still).
    pub held_pause: bool,
}

/// The plan of trip `index` (the same index, the same trip).
///
/// Half the trips glide smoothly along each leg; the other half are pushed in strokes of
/// about 0.8 s, the board rocking by up to 10° and yawing by up to 5° with each, at up to
/// about 1 rad/s (the lab's hand-pushed boards rocked at 0.2–0.4 rad/s), and shaking by
/// 0.5–2° at 2–7 Hz about a random axis (a [`host_sim::motion::Wobble`]): the lab's traces
/// turn at 0.06–0.19 rad/s RMS above 2 Hz while moving, these at 0.19–0.26 behind the same
/// low-pass (`examples/dead_reckoning_motion.rs`). Each segment of host-sim starts and ends
/// at rest, so a stroke does too. The shake is drawn from its own stream, so the glides and
/// the strokes' paths are the same as without it.
///
/// Half the trips pause at the far end, for 0.5–2 s, and in half of those the hand keeps
/// hold of the board: it rocks on the spot by 0.5–2° at 0.5–1.5 Hz about a random axis
/// (0.01–0.14 rad/s RMS) without moving. The lab's boards did: their stops turn at
/// 0.003–0.07 rad/s RMS on the 99 Hz traces and 0.05–0.13 on `…withStop` (in 0.5 s windows).
/// That choice, too, has its own stream.
#[must_use]
pub fn plan(index: u64) -> Plan {
    let mut rng = ChaCha8Rng::seed_from_u64(index);
    let mut shake = ChaCha8Rng::seed_from_u64(index | 1 << 32);
    let start: [f64; 2] = [(); 2].map(|()| rng.random_range(-8.0..=8.0));
    let length_m: f64 = rng.random_range(0.3..=1.83);
    let leg_s: f64 = length_m / rng.random_range(0.2..=0.8);
    let rounds = if rng.random_bool(0.5) { 1 } else { 3 };
    let pause_s = if rng.random_bool(0.5) {
        0.0
    } else {
        rng.random_range(0.5..=2.0)
    };
    let mut hand = ChaCha8Rng::seed_from_u64(index | 3 << 32);
    let held_pause = hand.random_bool(0.5) && pause_s > 0.0;
    let (strokes, rock_deg) = if rng.random_bool(0.5) {
        (1, 0.0)
    } else {
        ((leg_s / 0.8).ceil().max(2.0) as u32, 10.0)
    };
    let mut lines = vec![
        format!("start 0 0 0 attitude {:.2} {:.2} 0", start[0], start[1]),
        format!("hold {:.2}", rng.random_range(2.0..=4.0)),
    ];
    for _ in 0..rounds {
        for (from, to) in [(0.0, length_m), (length_m, 0.0)] {
            for j in 1..=strokes {
                let x = from + (to - from) * f64::from(j) / f64::from(strokes);
                let [r, p, y] = if j == strokes {
                    [0.0; 3]
                } else {
                    [rock_deg, rock_deg, 0.5 * rock_deg]
                        .map(|max: f64| rng.random_range(-max..=max))
                };
                let wobble = if strokes > 1 {
                    wobble(&mut shake, 0.5..=2.0, 2.0..=7.0)
                } else {
                    String::new()
                };
                lines.push(format!(
                    "move {x} 0 0 rotate {:.2} {:.2} {y:.2} in {:.3}{wobble}",
                    start[0] + r,
                    start[1] + p,
                    leg_s / f64::from(strokes)
                ));
            }
            if pause_s > 0.0 && to > 0.0 {
                if held_pause {
                    let rock = wobble(&mut hand, 0.5..=2.0, 0.5..=1.5);
                    lines.push(format!(
                        "move {to} 0 0 rotate {:.2} {:.2} 0 in {pause_s:.2}{rock}",
                        start[0], start[1]
                    ));
                } else {
                    lines.push(format!("hold {pause_s:.2}"));
                }
            }
        }
    }
    lines.push(format!("hold {:.2}", rng.random_range(2.0..=4.0)));
    Plan {
        segments: lines.join("\n") + "\n",
        stated_m: length_m,
        travelled_m: 2.0 * length_m * f64::from(rounds),
        strokes: strokes > 1,
        held_pause,
    }
}

/// A segment's ` wobble DEG HZ X Y Z` with the amplitude (degrees) and frequency (Hz) drawn
/// from the ranges and the axis at random.
fn wobble(rng: &mut ChaCha8Rng, deg: RangeInclusive<f64>, hz: RangeInclusive<f64>) -> String {
    let axis: [f64; 3] = [(); 3].map(|()| rng.random_range(-1.0..=1.0));
    format!(
        " wobble {:.2} {:.2} {:.3} {:.3} {:.3}",
        rng.random_range(deg),
        rng.random_range(hz),
        axis[0],
        axis[1],
        axis[2] + 1e-3 // never the zero axis, which does not parse
    )
}

/// One trip as recorded, with its truth.
#[derive(Debug, Clone)]
pub struct Trip {
    /// The recording, scored like a lab trace.
    pub lab: Lab,
    /// The true state at every sample of the recording.
    pub truth: Vec<TruthSample>,
    /// What was planned.
    pub plan: Plan,
    /// How it was recorded.
    pub recording: Recording,
}

/// Trip `index` recorded as `recording`, with datasheet sensor errors of part `index`.
///
/// # Panics
/// Never for the segments [`plan`] writes (they always parse).
#[must_use]
pub fn trip(index: u64, recording: Recording) -> Trip {
    let plan = plan(index);
    let trajectory = parse_segments(&plan.segments)
        .expect("generated segments parse")
        .build();
    let scenario = Scenario {
        name: format!("trip{index}"),
        trajectory,
        truth: GroundTruth::default(),
    };
    let mut spec = SimSpec::new(scenario, index);
    spec.mag = false;
    match recording {
        Recording::Poll10 => {
            spec.config = ChipConfig {
                accel_dlpf: Some(6),
                gyro_dlpf: Some(6),
                ..ChipConfig::default()
            };
        }
        Recording::LabPoll10 => spec.config = ChipConfig::lab(),
        _ => {}
    }
    let out = simulate(&spec);
    let (samples, truth) = match recording {
        Recording::Fifo225 => (out.imu, out.truth),
        Recording::Poll10 => {
            // Stamped with the sample's own time, as a recorder that reads the chip's clock.
            let read = newest_at_each_read(&out.imu, 0, 100_000_000);
            (
                read.iter().map(|&(i, _)| out.imu[i]).collect(),
                read.iter().map(|&(i, _)| out.truth[i]).collect(),
            )
        }
        Recording::LabPoll10 => {
            let reads = read_late(&out.imu, index);
            let samples = reads
                .iter()
                .map(|&(i, stamp_ns)| ImuSample {
                    t_ns: stamp_ns,
                    ..out.imu[i]
                })
                .collect();
            (
                restore_gravity(samples, 1_000_000_000),
                reads.iter().map(|&(i, _)| out.truth[i]).collect(),
            )
        }
        Recording::GravityRestored => (restore_gravity(out.imu, 1_000_000_000), out.truth),
        Recording::Calibrated => (calibrate(out.imu, &out.part), out.truth),
    };
    let rate_hz = if matches!(recording, Recording::Poll10 | Recording::LabPoll10) {
        10.0
    } else {
        out.odr_hz
    };
    Trip {
        lab: Lab {
            name: format!("trip {index}"),
            trace: Trace {
                samples,
                ..Trace::default()
            },
            rate_hz,
            stated_m: plan.stated_m,
            travelled_m: Some(plan.travelled_m),
            dims: Dims::Three,
        },
        truth,
        plan,
        recording,
    }
}

impl Trip {
    /// `options` run over the recording and scored against its truth.
    ///
    /// # Errors
    /// A sample the estimator refuses.
    pub fn score(&self, options: &Options) -> Result<Metrics, RunError> {
        Ok(run(&self.lab.trace, Some(&self.truth), options)?.metrics)
    }

    /// The geometry error of a score ([`geometry_error`]), m.
    #[must_use]
    pub fn geometry_error(&self, m: &Metrics) -> f64 {
        geometry_error(
            (m.track.final_distance_m, m.track.max_displacement_m),
            self.lab.stated_m,
        )
    }

    /// The default estimator for this trip (told that the accelerometer is calibrated when it
    /// is, as `reckon replay --accel-cal` does).
    #[must_use]
    pub fn default_options(&self, smooth: bool) -> Options {
        let calibrated = self.recording == Recording::Calibrated;
        default_with(&self.lab, smooth, |s| {
            if calibrated {
                *s = s.with_calibrated_accel();
            }
        })
    }
}

/// What a Python loop sleeping 0.1 s between reads gets: a read every 100.15 ms (the lab's
/// 10 Hz stamps step by 0.10 s, and by 0.11 s once in about 70 reads), each the newest
/// sample, stamped with the read time rounded to 10 ms. The first read's phase is random.
fn read_late(samples: &[ImuSample], seed: u64) -> Vec<(usize, i64)> {
    const PERIOD_NS: i64 = 100_150_000;
    let mut rng = ChaCha8Rng::seed_from_u64(seed | 2 << 32);
    newest_at_each_read(samples, rng.random_range(0..PERIOD_NS), PERIOD_NS)
        .into_iter()
        .map(|(i, read_ns)| (i, (read_ns + 5_000_000) / 10_000_000 * 10_000_000))
        .collect()
}

/// `samples` corrected by `part`'s turn-on accelerometer bias and scale (the diagonal of its
/// matrix).
fn calibrate(mut samples: Vec<ImuSample>, part: &PartErrors) -> Vec<ImuSample> {
    for s in &mut samples {
        for (i, a) in s.accel_mps2.iter_mut().enumerate() {
            *a = (*a - part.accel_bias_mps2[i]) / part.accel_matrix[i][i];
        }
    }
    samples
}

/// The course recorder's treatment: the accelerometer's mean over the first `window_ns`
/// subtracted from every sample (gravity and the start tilt with it), then `+g` on z.
fn restore_gravity(mut samples: Vec<ImuSample>, window_ns: i64) -> Vec<ImuSample> {
    let first: Vec<_> = samples.iter().take_while(|s| s.t_ns < window_ns).collect();
    let mean =
        [0, 1, 2].map(|i| first.iter().map(|s| s.accel_mps2[i]).sum::<f64>() / first.len() as f64);
    let g = f64::from(fusion_core::noise::G_MPS2);
    for s in &mut samples {
        for (a, m) in s.accel_mps2.iter_mut().zip(mean) {
            *a -= m;
        }
        s.accel_mps2[2] += g;
    }
    samples
}
