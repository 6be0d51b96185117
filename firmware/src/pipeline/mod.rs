//! The processing loop, written once for the real bus and the simulator: read the FIFO,
//! count lost and repeated samples, hand every sample to a consumer (the estimators for
//! `run`, the trace writer for `record`, the chart for `tilt`), stop cleanly on a signal or
//! after a duration.

pub mod device;
pub mod fusion;
pub mod source;

use std::time::{Duration, Instant};

use crate::io::StopFlag;
pub use source::{Clock, FifoSource, ImuSource, MonotonicClock, Reading, SourceInfo};

/// Running totals of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Samples delivered.
    pub samples: u64,
    /// Samples the sensor produced that never arrived (FIFO overflow), from its sample
    /// numbers.
    pub lost: u64,
    /// Samples whose six values equal the previous sample's exactly (delivered, flagged).
    pub duplicated: u64,
    /// Reads that failed on the bus and were retried.
    pub read_errors: u64,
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

/// After this many failed reads in a row the loop gives up.
pub const MAX_CONSECUTIVE_READ_ERRORS: u32 = 20;

/// Whether the consumer wants more.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep reading.
    Continue,
    /// Stop after this batch.
    Stop,
}

/// Reads `source` until `stop` is raised or `duration` of sensor time has passed, handing
/// each batch of new samples to `consume` with the running totals and the source (for its
/// ground truth).
///
/// Samples past `duration` are not delivered, so a 10 s run has 10 s of samples whatever the
/// read size.
///
/// # Errors
/// The bus failed [`MAX_CONSECUTIVE_READ_ERRORS`] times in a row, or `consume` failed.
pub fn drive(
    source: &mut dyn ImuSource,
    stop: &StopFlag,
    duration: Option<Duration>,
    mut consume: impl FnMut(&[Reading], &Counters, &dyn ImuSource) -> anyhow::Result<Flow>,
) -> anyhow::Result<LoopSummary> {
    let start = Instant::now();
    let limit_ns = duration.map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
    let mut counters = Counters::default();
    let mut batch = Vec::with_capacity(64);
    let mut previous: Option<Reading> = None;
    let mut failures = 0u32;
    let mut sensor_time_s = 0.0;
    let reason = loop {
        if stop.is_raised() {
            break StopReason::Signal;
        }
        batch.clear();
        match source.read(&mut batch) {
            Ok(report) => {
                failures = 0;
                counters.lost += report.lost;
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
        let mut past_end = false;
        if let Some(limit) = limit_ns
            && let Some(cut) = batch.iter().position(|r| r.sample.t_ns >= limit)
        {
            batch.truncate(cut);
            past_end = true;
        }
        for r in &batch {
            if previous.is_some_and(|p| p.sample.same_imu_values(&r.sample)) {
                counters.duplicated += 1;
            }
            previous = Some(*r);
        }
        counters.samples += batch.len() as u64;
        if let Some(last) = batch.last() {
            sensor_time_s = last.sample.t_s();
        }
        let flow = if batch.is_empty() {
            Flow::Continue
        } else {
            consume(&batch, &counters, &*source)?
        };
        if past_end {
            break StopReason::Duration;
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
            "{} samples over {:.2} s of sensor time ({:.2} s wall), {} lost, {} duplicated, {} read errors; {}",
            c.samples,
            self.sensor_time_s,
            self.wall_time_s,
            c.lost,
            c.duplicated,
            c.read_errors,
            match self.reason {
                StopReason::Signal => "stopped by signal",
                StopReason::Duration => "duration reached",
                StopReason::Consumer => "stopped",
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
        fn read(&mut self, out: &mut Vec<Reading>) -> anyhow::Result<source::ReadReport> {
            self.reads += 1;
            if self.reads == 3 {
                anyhow::bail!("bus error");
            }
            let mut report = source::ReadReport::default();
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
        let s = drive(
            &mut src,
            &StopFlag::new(),
            Some(Duration::from_millis(500)),
            |b, _, _| {
                seen.extend(b.iter().map(|r| r.index));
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
    }

    #[test]
    fn stops_on_signal_and_consumer() {
        let stop = StopFlag::new();
        let mut src = script(1000);
        let s = drive(&mut src, &stop, None, |_, c, _| {
            if c.samples >= 8 {
                stop.raise();
            }
            Ok(Flow::Continue)
        })
        .unwrap();
        assert_eq!(s.reason, StopReason::Signal);
        assert_eq!(s.counters.samples, 8);

        let mut src = script(1000);
        let s = drive(&mut src, &StopFlag::new(), None, |_, _, _| Ok(Flow::Stop)).unwrap();
        assert_eq!(s.reason, StopReason::Consumer);
    }

    #[test]
    fn gives_up_after_repeated_bus_errors() {
        struct Broken(SourceInfo);
        impl ImuSource for Broken {
            fn info(&self) -> &SourceInfo {
                &self.0
            }
            fn read(&mut self, _: &mut Vec<Reading>) -> anyhow::Result<source::ReadReport> {
                anyhow::bail!("EREMOTEIO")
            }
        }
        let mut b = Broken(script(0).info);
        let e = drive(&mut b, &StopFlag::new(), None, |_, _, _| Ok(Flow::Continue)).unwrap_err();
        assert!(
            format!("{e:#}").contains("20 reads in a row failed"),
            "{e:#}"
        );
    }
}
