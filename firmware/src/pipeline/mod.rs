//! The processing loop, written once for the real bus and the simulator: read the FIFO,
//! count lost and repeated samples, hand every sample to a consumer (the estimators for
//! `run`, the trace writer for `record`, the chart for `tilt`), stop cleanly on a signal or
//! after a duration.

pub mod checks;
pub mod device;
pub mod events;
pub mod fusion;
pub mod source;

use std::time::{Duration, Instant};

use crate::io::StopFlag;
pub use source::{
    Clock, FifoSource, GapCause, ImuSource, MonotonicClock, ReadReport, Reading, SourceInfo,
};

/// Running totals of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Samples delivered.
    pub samples: u64,
    /// Samples the sensor produced that never arrived (FIFO overflow, a reset after a failed
    /// read, a device reset), from its sample numbers.
    pub lost: u64,
    /// Samples whose six values equal the previous sample's exactly (delivered, flagged).
    pub duplicated: u64,
    /// Reads that failed even after their retries (the loop carried on).
    pub read_errors: u64,
    /// Bus transactions that failed and were retried.
    pub retries: u64,
    /// Places where samples were lost (one per gap, however long).
    pub gaps: u64,
    /// FIFO overflows.
    pub fifo_overflows: u64,
    /// FIFO resets after a read failed part-way.
    pub bus_resyncs: u64,
    /// Times the chip reset itself and was set up again.
    pub device_resets: u64,
    /// Runs of stuck (frozen) data.
    pub stuck_runs: u64,
    /// Samples marked stuck.
    pub stuck_samples: u64,
    /// Samples marked implausible (a corrupted value).
    pub implausible: u64,
    /// Times the magnetometer stopped answering.
    pub mag_losses: u64,
}

impl Counters {
    /// The fault counters as a JSON object (for sidecars).
    #[must_use]
    pub fn faults_json(&self) -> serde_json::Value {
        serde_json::json!({
            "read_errors": self.read_errors,
            "bus_retries": self.retries,
            "gaps": self.gaps,
            "fifo_overflows": self.fifo_overflows,
            "bus_resyncs": self.bus_resyncs,
            "device_resets": self.device_resets,
            "stuck_runs": self.stuck_runs,
            "stuck_samples": self.stuck_samples,
            "implausible_samples": self.implausible,
            "magnetometer_losses": self.mag_losses,
        })
    }
}

impl Counters {
    /// Adds what one read reported.
    fn count(&mut self, report: &ReadReport) {
        self.lost += report.lost;
        self.retries += report.retries;
        match report.gap {
            Some(GapCause::FifoOverflow) => self.fifo_overflows += 1,
            Some(GapCause::BusFault) => self.bus_resyncs += 1,
            Some(GapCause::DeviceReset) => self.device_resets += 1,
            None => {}
        }
        if report.mag_present == Some(false) {
            self.mag_losses += 1;
        }
    }
}

/// Marks each reading with the samples lost just before it (from the sensor's numbering)
/// and counts the batch; `cause` is why the next gap happened, as the reads reported it.
fn mark_gaps(
    batch: &mut [Reading],
    previous: &mut Option<Reading>,
    cause: &mut Option<GapCause>,
    counters: &mut Counters,
) {
    for r in batch.iter_mut() {
        if let Some(p) = previous {
            if p.sample.same_imu_values(&r.sample) {
                counters.duplicated += 1;
            }
            r.gap_before = r.index.saturating_sub(p.index + 1);
            if r.gap_before > 0 {
                counters.gaps += 1;
                r.gap_cause = Some(cause.take().unwrap_or(GapCause::FifoOverflow));
            }
        }
        *previous = Some(*r);
    }
    counters.samples += batch.len() as u64;
}

/// Why the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// SIGINT or SIGTERM (or [`StopFlag::raise`]).
    Signal,
    /// The requested duration of sensor time was reached.
    Duration,
    /// The consumer asked to stop.
    Consumer,
    /// The source ended: the simulated scenario reached its end ([`ImuSource::ended`]).
    SourceEnded,
}

/// What the loop did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSummary {
    /// Totals.
    pub counters: Counters,
    /// Sensor time of the last sample, s.
    pub sensor_time_s: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Why it ended.
    pub reason: StopReason,
}

/// After this many failed reads in a row (each with its retries, 15.5 ms, and a wait
/// growing to [`source::MAX_READ_BACKOFF_MS`]: about 4.5 s in all) the loop gives up.
pub const MAX_CONSECUTIVE_READ_ERRORS: u32 = 50;

/// Whether the consumer wants more.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep reading.
    Continue,
    /// Stop after this batch.
    Stop,
}

/// What the loop hands its consumer: new samples in order, checked and marked.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    /// The samples, each marked with what happened before or to it ([`Reading::gap_before`],
    /// [`Reading::stuck`], [`Reading::implausible`], [`Reading::mag_lost`]).
    pub readings: &'a [Reading],
    /// Totals so far (these samples included).
    pub counters: &'a Counters,
}

/// Reads `source` until `stop` is raised or `duration` of sensor time has passed, handing
/// each batch of new samples to `consume` with the running totals and the source (for its
/// ground truth).
///
/// Every sample is checked ([`checks`]: stuck data, corrupted values) and marked with the
/// samples lost just before it; a read that fails even after its retries is counted and the
/// loop carries on. Samples past `duration` are not delivered, so a 10 s run has 10 s of
/// samples whatever the read size.
///
/// # Errors
/// The bus failed [`MAX_CONSECUTIVE_READ_ERRORS`] times in a row, or `consume` failed.
pub fn drive(
    source: &mut dyn ImuSource,
    stop: &StopFlag,
    duration: Option<Duration>,
    mut consume: impl FnMut(&Batch<'_>, &dyn ImuSource) -> anyhow::Result<Flow>,
) -> anyhow::Result<LoopSummary> {
    let start = Instant::now();
    let limit_ns = duration.map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
    let info = source.info();
    let mut checks = checks::Checks::new(info.accel_full_scale_mps2, info.gyro_full_scale_rad_s);
    let mut counters = Counters::default();
    let mut raw = Vec::with_capacity(64);
    let mut batch = Vec::with_capacity(64);
    let mut previous: Option<Reading> = None;
    let mut gap_cause: Option<GapCause> = None;
    let mut failures = 0u32;
    let mut sensor_time_s = 0.0;
    let reason = loop {
        // On a stop, no more reads: only the sample the checks hold back is delivered.
        let stopping = stop.is_raised();
        raw.clear();
        batch.clear();
        let read = if stopping {
            Ok(ReadReport::default())
        } else {
            source.read(&mut raw)
        };
        match read {
            Ok(report) => {
                failures = 0;
                counters.count(&report);
                gap_cause = gap_cause.max(report.gap);
            }
            Err(e) => {
                failures += 1;
                counters.read_errors += 1;
                tracing::warn!("read failed ({failures} in a row): {e:#}");
                if failures >= MAX_CONSECUTIVE_READ_ERRORS {
                    return Err(e.context(format!("{failures} reads in a row failed")));
                }
            }
        }
        let mut found = checks::Found::default();
        checks.push(&raw, &mut batch, &mut found);
        let mut past_end = source.ended();
        if let Some(limit) = limit_ns
            && let Some(cut) = batch.iter().position(|r| r.sample.t_ns >= limit)
        {
            batch.truncate(cut);
            past_end = true;
        }
        if past_end || stopping {
            // Nothing more comes: the held sample is final (unless it is past the end).
            let before = batch.len();
            checks.finish(&mut batch);
            if limit_ns.is_some_and(|l| batch.len() > before && batch[before].sample.t_ns >= l) {
                batch.truncate(before);
            }
        }
        counters.stuck_runs += found.stuck_runs;
        counters.stuck_samples += found.stuck_samples;
        counters.implausible += found.implausible;
        mark_gaps(&mut batch, &mut previous, &mut gap_cause, &mut counters);
        if let Some(last) = batch.last() {
            sensor_time_s = last.sample.t_s();
        }
        let flow = if batch.is_empty() {
            Flow::Continue
        } else {
            consume(
                &Batch {
                    readings: &batch,
                    counters: &counters,
                },
                &*source,
            )?
        };
        if past_end {
            break if source.ended() {
                StopReason::SourceEnded
            } else {
                StopReason::Duration
            };
        }
        if stopping {
            break StopReason::Signal;
        }
        if flow == Flow::Stop {
            break StopReason::Consumer;
        }
    };
    Ok(LoopSummary {
        counters,
        sensor_time_s,
        wall_time_s: start.elapsed().as_secs_f64(),
        reason,
    })
}

impl std::fmt::Display for LoopSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let c = &self.counters;
        write!(
            f,
            "{} samples over {:.2} s of sensor time ({:.2} s wall), {} lost, {} duplicated, {} read errors",
            c.samples, self.sensor_time_s, self.wall_time_s, c.lost, c.duplicated, c.read_errors,
        )?;
        // The fault counters only when something happened, so a clean run reads as before.
        let faults = [
            (c.retries, "bus retries"),
            (c.gaps, "gaps"),
            (c.fifo_overflows, "FIFO overflows"),
            (c.bus_resyncs, "FIFO resyncs after bus faults"),
            (c.device_resets, "device resets"),
            (c.stuck_runs, "stuck-data runs"),
            (c.implausible, "implausible samples"),
            (c.mag_losses, "magnetometer losses"),
        ];
        for (n, what) in faults {
            if n > 0 {
                write!(f, ", {n} {what}")?;
            }
        }
        write!(
            f,
            "; {}",
            match self.reason {
                StopReason::Signal => "stopped by signal",
                StopReason::Duration => "duration reached",
                StopReason::Consumer => "stopped",
                StopReason::SourceEnded => "end of the scenario",
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use host_sim::trace::ImuSample;

    /// A source of `n` samples at 100 Hz, `per_read` at a time, losing samples 10..13 and
    /// repeating sample 20's values at 21; its third read fails once.
    struct Script {
        info: SourceInfo,
        next: u64,
        n: u64,
        per_read: u64,
        reads: u32,
    }

    impl ImuSource for Script {
        fn info(&self) -> &SourceInfo {
            &self.info
        }
        fn read(&mut self, out: &mut Vec<Reading>) -> anyhow::Result<ReadReport> {
            self.reads += 1;
            if self.reads == 3 {
                anyhow::bail!("bus error");
            }
            let mut report = ReadReport::default();
            for _ in 0..self.per_read {
                if self.next == 10 {
                    self.next = 13;
                    report.lost += 3;
                }
                if self.next >= self.n {
                    break;
                }
                let i = self.next;
                let v = if i == 21 { 20.0 } else { i as f64 };
                out.push(Reading {
                    sample: ImuSample::new(i as i64 * 10_000_000, [v; 3], [0.0, 0.0, v]),
                    index: i,
                    ..Reading::default()
                });
                report.samples += 1;
                self.next += 1;
            }
            Ok(report)
        }
    }

    fn script(n: u64) -> Script {
        Script {
            info: SourceInfo {
                description: "script".into(),
                simulated: true,
                nominal_odr_hz: 100.0,
                odr_hz: 100.0,
                timebase_correction: 0,
                device_config: serde_json::Value::Null,
                accel_full_scale_mps2: None,
                gyro_full_scale_rad_s: None,
            },
            next: 0,
            n,
            per_read: 4,
            reads: 0,
        }
    }

    #[test]
    fn counts_and_stops_at_the_duration() {
        let mut src = script(1000);
        let mut seen = Vec::new();
        let mut gaps = Vec::new();
        let s = drive(
            &mut src,
            &StopFlag::new(),
            Some(Duration::from_millis(500)),
            |b, _| {
                seen.extend(b.readings.iter().map(|r| r.index));
                gaps.extend(
                    b.readings
                        .iter()
                        .filter(|r| r.gap_before > 0)
                        .map(|r| (r.index, r.gap_before)),
                );
                Ok(Flow::Continue)
            },
        )
        .unwrap();
        assert_eq!(s.reason, StopReason::Duration);
        // 0..50 minus the three lost.
        assert_eq!(seen.len(), 47);
        assert_eq!(*seen.last().unwrap(), 49);
        assert_eq!(s.counters.samples, 47);
        assert_eq!(s.counters.lost, 3);
        assert_eq!(s.counters.duplicated, 1);
        assert_eq!(s.counters.read_errors, 1);
        assert!((s.sensor_time_s - 0.49).abs() < 1e-9);
        // The gap is marked on the first sample after it.
        assert_eq!(gaps, [(13, 3)]);
        assert_eq!(s.counters.gaps, 1);
    }

    #[test]
    fn stops_on_signal_and_consumer() {
        let stop = StopFlag::new();
        let mut src = script(1000);
        let s = drive(&mut src, &stop, None, |b, _| {
            if b.counters.samples >= 7 {
                stop.raise();
            }
            Ok(Flow::Continue)
        })
        .unwrap();
        assert_eq!(s.reason, StopReason::Signal);
        // 7 delivered, then the one the checks held back.
        assert_eq!(s.counters.samples, 8);

        let mut src = script(1000);
        let s = drive(&mut src, &StopFlag::new(), None, |_, _| Ok(Flow::Stop)).unwrap();
        assert_eq!(s.reason, StopReason::Consumer);
    }

    #[test]
    fn gives_up_after_repeated_bus_errors() {
        struct Broken(SourceInfo);
        impl ImuSource for Broken {
            fn info(&self) -> &SourceInfo {
                &self.0
            }
            fn read(&mut self, _: &mut Vec<Reading>) -> anyhow::Result<ReadReport> {
                anyhow::bail!("EREMOTEIO")
            }
        }
        let mut b = Broken(script(0).info);
        let e = drive(&mut b, &StopFlag::new(), None, |_, _| Ok(Flow::Continue)).unwrap_err();
        assert!(
            format!("{e:#}").contains("50 reads in a row failed"),
            "{e:#}"
        );
    }
}
