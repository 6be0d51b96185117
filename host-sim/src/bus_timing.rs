//! How long a transaction occupies the I2C wire.
//!
//! Each segment (a run of writes or of reads) costs a START (or repeated START) and the
//! address byte, each byte is 9 clocks (8 data + ACK/NACK), and the transaction ends with a
//! STOP and the bus-free time before the next START. Condition times are the I2C-bus
//! specification's minimums (UM10204; the ICM-20948 datasheet's Table 7 gives the same
//! Fast-mode figures): Standard mode (≤ 100 kHz) tHD;STA 4.0 µs, tSU;STA 4.7 µs, tSU;STO
//! 4.0 µs, tBUF 4.7 µs; Fast mode tHD;STA 0.6 µs, tSU;STA 0.6 µs, tSU;STO 0.6 µs,
//! tBUF 1.3 µs. Clock stretching and host software overhead are not on the wire; the latter
//! can be added per transaction.
//!
//! ```
//! use host_sim::bus_timing::BusTiming;
//!
//! let t = BusTiming::fast_mode();
//! // A 2-byte FIFO_COUNT read: write [reg], then read 2 bytes: 2 segments, 4 bytes.
//! let ns = t.wire_time_ns(&[1, 2]);
//! assert_eq!(ns, 600 + 2 * 9 * 2_500 + 600 + 3 * 9 * 2_500 + 600 + 1_300);
//! ```

/// The wire-time model of one bus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusTiming {
    /// SCL frequency, Hz.
    pub scl_hz: f64,
    /// Host software overhead per transaction, ns (e.g. a Linux `ioctl`), added on top.
    pub host_overhead_ns: u64,
    /// Whether each transaction advances the simulated clock by its duration.
    pub advance_clock: bool,
}

impl BusTiming {
    /// 100 kHz Standard mode (the Pi's default), not advancing the clock.
    #[must_use]
    pub fn standard_mode() -> Self {
        Self {
            scl_hz: 100_000.0,
            host_overhead_ns: 0,
            advance_clock: false,
        }
    }

    /// 400 kHz Fast mode, not advancing the clock.
    #[must_use]
    pub fn fast_mode() -> Self {
        Self {
            scl_hz: 400_000.0,
            ..Self::standard_mode()
        }
    }

    /// The same timing, advancing the simulated clock.
    #[must_use]
    pub fn advancing(self) -> Self {
        Self {
            advance_clock: true,
            ..self
        }
    }

    /// `(tHD;STA, tSU;STA, tSU;STO, tBUF)`, ns.
    fn conditions_ns(&self) -> (u64, u64, u64, u64) {
        if self.scl_hz <= 100_000.0 {
            (4_000, 4_700, 4_000, 4_700)
        } else {
            (600, 600, 600, 1_300)
        }
    }

    /// Wire time of a transaction whose segments carry `bytes[i]` data bytes each (a
    /// segment is a run of adjacent writes or adjacent reads), ns, plus the host overhead.
    #[must_use]
    pub fn wire_time_ns(&self, segment_bytes: &[usize]) -> u64 {
        let (hd_sta, su_sta, su_sto, buf) = self.conditions_ns();
        let bit_ns = 1e9 / self.scl_hz;
        let mut ns = 0.0;
        for (i, &n) in segment_bytes.iter().enumerate() {
            ns += (if i == 0 { hd_sta } else { su_sta }) as f64;
            ns += 9.0 * (1 + n) as f64 * bit_ns;
        }
        ns += (su_sto + buf) as f64;
        ns.round() as u64 + self.host_overhead_ns
    }

    /// Wire time of reading `n` bytes from one register (write the register address, then a
    /// repeated-start read), ns.
    #[must_use]
    pub fn register_read_ns(&self, n: usize) -> u64 {
        self.wire_time_ns(&[1, n])
    }
}
