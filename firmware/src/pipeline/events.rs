//! A bounded log of what happened to a stream of samples (gaps, stuck data, corrupted
//! values, the magnetometer coming and going), built from the marks the processing loop
//! puts on each [`Reading`], for sidecars and summaries.

use serde_json::{Value, json};

use super::{GapCause, Reading};

/// The log keeps at most this many events (a day-long recording on a bad bus stays small);
/// the rest are only counted.
pub const MAX_EVENTS: usize = 1000;

/// One thing that happened, at sensor time `t_ns` (of the first sample it concerns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Sensor time, ns.
    pub t_ns: i64,
    /// What.
    pub kind: EventKind,
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// `samples` were lost before the sample at `t_ns`, for `cause`.
    Gap {
        /// Why.
        cause: GapCause,
        /// Samples lost.
        samples: u64,
        /// Sensor time between the samples either side, s.
        duration_s: f64,
    },
    /// Frozen data from `t_ns` to `end_t_ns` (the last stuck sample).
    Stuck {
        /// Sensor time of the last stuck sample, ns.
        end_t_ns: i64,
        /// Samples marked stuck.
        samples: u64,
    },
    /// A corrupted value in the sample with this index.
    Implausible {
        /// The sensor's sample number.
        index: u64,
    },
    /// The magnetometer stopped answering.
    MagLost,
    /// The magnetometer answers again.
    MagBack,
}

/// The log.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    events: Vec<Event>,
    dropped: u64,
    previous: Option<Reading>,
    stuck: Option<(i64, i64, u64)>,
    mag_lost: bool,
}

impl EventLog {
    /// An empty log.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn add(&mut self, e: Event) {
        if self.events.len() < MAX_EVENTS {
            self.events.push(e);
        } else {
            self.dropped += 1;
        }
    }

    /// Notes what the marks on `r` say (readings in order).
    pub fn push(&mut self, r: &Reading) {
        let t = r.sample.t_ns;
        if r.gap_before > 0 {
            let duration_s = self
                .previous
                .map_or(0.0, |p| (t - p.sample.t_ns) as f64 * 1e-9);
            self.add(Event {
                t_ns: t,
                kind: EventKind::Gap {
                    cause: r.gap_cause.unwrap_or(GapCause::FifoOverflow),
                    samples: r.gap_before,
                    duration_s,
                },
            });
        }
        if r.stuck {
            let (start, _, n) = self.stuck.unwrap_or((t, t, 0));
            self.stuck = Some((start, t, n + 1));
        } else {
            self.end_stuck();
        }
        if r.implausible {
            self.add(Event {
                t_ns: t,
                kind: EventKind::Implausible { index: r.index },
            });
        }
        if r.mag_lost != self.mag_lost {
            self.mag_lost = r.mag_lost;
            self.add(Event {
                t_ns: t,
                kind: if r.mag_lost {
                    EventKind::MagLost
                } else {
                    EventKind::MagBack
                },
            });
        }
        self.previous = Some(*r);
    }

    fn end_stuck(&mut self) {
        if let Some((start, end, samples)) = self.stuck.take() {
            self.add(Event {
                t_ns: start,
                kind: EventKind::Stuck {
                    end_t_ns: end,
                    samples,
                },
            });
        }
    }

    /// The events so far (a stuck run still going on is included as it stands).
    #[must_use]
    pub fn events(&self) -> Vec<Event> {
        let mut all = self.events.clone();
        if let Some((start, end, samples)) = self.stuck {
            all.push(Event {
                t_ns: start,
                kind: EventKind::Stuck {
                    end_t_ns: end,
                    samples,
                },
            });
        }
        all
    }

    /// Events beyond [`MAX_EVENTS`], counted but not kept.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// The events as a JSON array (times in s of sensor time).
    #[must_use]
    pub fn to_json(&self) -> Value {
        let t = |ns: i64| ns as f64 * 1e-9;
        Value::Array(
            self.events()
                .iter()
                .map(|e| match e.kind {
                    EventKind::Gap {
                        cause,
                        samples,
                        duration_s,
                    } => json!({
                        "kind": cause.name(), "t_s": t(e.t_ns),
                        "lost_samples": samples, "gap_s": duration_s,
                    }),
                    EventKind::Stuck { end_t_ns, samples } => json!({
                        "kind": "stuck_data", "t_s": t(e.t_ns),
                        "end_t_s": t(end_t_ns), "samples": samples,
                    }),
                    EventKind::Implausible { index } => json!({
                        "kind": "implausible_sample", "t_s": t(e.t_ns), "index": index,
                    }),
                    EventKind::MagLost => json!({"kind": "magnetometer_lost", "t_s": t(e.t_ns)}),
                    EventKind::MagBack => json!({"kind": "magnetometer_back", "t_s": t(e.t_ns)}),
                })
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use host_sim::trace::ImuSample;

    fn r(index: u64) -> Reading {
        Reading {
            sample: ImuSample::new(index as i64 * 10_000_000, [0.0; 3], [0.0, 0.0, 9.8]),
            index,
            ..Reading::default()
        }
    }

    #[test]
    fn marks_become_events() {
        let mut log = EventLog::new();
        let mut v: Vec<Reading> = (0..10).map(r).collect();
        v[3].stuck = true;
        v[4].stuck = true;
        v[6].implausible = true;
        v[7].mag_lost = true;
        v[8] = Reading {
            gap_before: 5,
            gap_cause: Some(GapCause::DeviceReset),
            ..r(13)
        };
        for x in &v[..9] {
            log.push(x);
        }
        let j = log.to_json();
        let kinds: Vec<&str> = j
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["kind"].as_str().unwrap())
            .collect();
        assert_eq!(
            kinds,
            [
                "stuck_data",
                "implausible_sample",
                "magnetometer_lost",
                "device_reset",
                "magnetometer_back"
            ]
        );
        assert_eq!(j[0]["samples"], 2);
        assert!((j[0]["end_t_s"].as_f64().unwrap() - 0.04).abs() < 1e-9);
        assert_eq!(j[3]["lost_samples"], 5);
        assert!((j[3]["gap_s"].as_f64().unwrap() - 0.06).abs() < 1e-9);
    }

    #[test]
    fn the_log_is_bounded() {
        let mut log = EventLog::new();
        for i in 0..(MAX_EVENTS as u64 + 50) {
            log.push(&Reading {
                implausible: true,
                ..r(i)
            });
        }
        assert_eq!(log.events().len(), MAX_EVENTS);
        assert_eq!(log.dropped(), 50);
    }
}
