//! Simulated time: a clock shared by the bus model and a [`DelayNs`] so a driver's waits
//! pass simulated time, deterministically (30 simulated minutes run in seconds), or a
//! real-time clock that paces the simulation to the wall clock for interactive runs.
//!
//! ```
//! use embedded_hal::delay::DelayNs;
//! use host_sim::clock::SimClock;
//!
//! let clock = SimClock::simulated();
//! let mut delay = clock.delay();
//! delay.delay_ms(35);
//! assert_eq!(clock.now_ns(), 35_000_000);
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use embedded_hal::delay::DelayNs;

#[derive(Debug)]
enum Mode {
    Simulated(AtomicU64),
    RealTime { start: Instant, speed: f64 },
}

/// A clock handle; clones share the same time.
#[derive(Debug, Clone)]
pub struct SimClock(Arc<Mode>);

impl SimClock {
    /// Simulated time starting at 0, advanced only by [`SimClock::advance_ns`] (and so by
    /// [`SimDelay`] and, if enabled, the bus-timing model).
    #[must_use]
    pub fn simulated() -> Self {
        Self(Arc::new(Mode::Simulated(AtomicU64::new(0))))
    }

    /// Wall-clock time since now, scaled by `speed` (1.0 = real time); delays sleep.
    #[must_use]
    pub fn real_time(speed: f64) -> Self {
        Self(Arc::new(Mode::RealTime {
            start: Instant::now(),
            speed: if speed > 0.0 { speed } else { 1.0 },
        }))
    }

    /// Whether this clock follows the wall clock.
    #[must_use]
    pub fn is_real_time(&self) -> bool {
        matches!(*self.0, Mode::RealTime { .. })
    }

    /// Current time, ns.
    #[must_use]
    pub fn now_ns(&self) -> u64 {
        match &*self.0 {
            Mode::Simulated(t) => t.load(Ordering::SeqCst),
            Mode::RealTime { start, speed } => (start.elapsed().as_secs_f64() * speed * 1e9) as u64,
        }
    }

    /// Current time, s.
    #[must_use]
    pub fn now_s(&self) -> f64 {
        self.now_ns() as f64 * 1e-9
    }

    /// Lets `ns` pass: adds to simulated time, or sleeps in real time.
    pub fn advance_ns(&self, ns: u64) {
        match &*self.0 {
            Mode::Simulated(t) => {
                t.fetch_add(ns, Ordering::SeqCst);
            }
            Mode::RealTime { speed, .. } => {
                std::thread::sleep(Duration::from_secs_f64(ns as f64 * 1e-9 / speed));
            }
        }
    }

    /// A [`DelayNs`] on this clock.
    #[must_use]
    pub fn delay(&self) -> SimDelay {
        SimDelay(self.clone())
    }
}

/// A delay that passes time on a [`SimClock`].
#[derive(Debug, Clone)]
pub struct SimDelay(SimClock);

impl DelayNs for SimDelay {
    fn delay_ns(&mut self, ns: u32) {
        self.0.advance_ns(u64::from(ns));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_clock_is_shared_and_moves_only_when_advanced() {
        let c = SimClock::simulated();
        let d = c.clone();
        assert_eq!(c.now_ns(), 0);
        d.advance_ns(1_500);
        c.delay().delay_us(2);
        assert_eq!(c.now_ns(), 3_500);
        assert!(!c.is_real_time());
    }

    #[test]
    fn real_time_clock_follows_the_wall_clock_scaled() {
        // At 1000× a simulated second passes in a real millisecond.
        let c = SimClock::real_time(1000.0);
        assert!(c.is_real_time());
        let t0 = c.now_ns();
        c.advance_ns(1_000_000_000);
        assert!(c.now_ns() - t0 >= 1_000_000_000);
    }
}
