//! Faults on demand, scheduled by simulated time or by transaction count.
//!
//! ```
//! use host_sim::faults::{Fault, FaultPlan, Trigger};
//!
//! let plan = FaultPlan::new()
//!     .with(Trigger::AtTransaction(10), Fault::NackBurst { transactions: 3 })
//!     .with(Trigger::AtTimeNs(2_000_000_000), Fault::DeviceReset);
//! assert_eq!(plan.len(), 2);
//! ```

/// When a fault happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// At the first transaction at or after this simulated time, ns.
    AtTimeNs(u64),
    /// At the transaction with this 0-based index (counting every transaction on the bus).
    AtTransaction(u64),
}

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The ICM-20948 does not acknowledge its address for this many transactions
    /// (`NoAcknowledge(Address)`); nothing reaches the chip.
    NackBurst {
        /// Transactions affected.
        transactions: u32,
    },
    /// Transient bus errors (`ErrorKind::Bus`, e.g. a glitch on SDA) for this many
    /// transactions; nothing reaches the chip.
    BusErrors {
        /// Transactions affected.
        transactions: u32,
    },
    /// The sensor data registers (and the FIFO's sensor bytes) freeze at their current
    /// values for this long, while the sample clock and status bits go on.
    StuckData {
        /// Duration, ns.
        duration_ns: u64,
    },
    /// A device reset: every ICM-20948 register back to its reset value (asleep, FIFO off
    /// and empty), and the chip unavailable for its start-up time.
    DeviceReset,
    /// The host stalls (the clock advances within this transaction) long enough for the
    /// FIFO to fill and overflow by a few packets.
    FifoOverflow,
    /// The AK09916 stops answering on the auxiliary bus: SLV0..SLV4 transfers NACK
    /// (I2C_MST_STATUS) and EXT_SLV_SENS_DATA keeps its last bytes.
    MagDisappears {
        /// For this long, ns; `None` for the rest of the run.
        duration_ns: Option<u64>,
    },
    /// One random bit flipped in the read data of each of this many read transactions.
    BitFlips {
        /// Read transactions affected.
        transactions: u32,
    },
}

/// A schedule of faults.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FaultPlan {
    entries: Vec<(Trigger, Fault, bool)>,
}

impl FaultPlan {
    /// No faults.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a fault.
    #[must_use]
    pub fn with(mut self, trigger: Trigger, fault: Fault) -> Self {
        self.push(trigger, fault);
        self
    }

    /// Adds a fault.
    pub fn push(&mut self, trigger: Trigger, fault: Fault) {
        self.entries.push((trigger, fault, false));
    }

    /// Number of scheduled faults.
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing is scheduled.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The faults due at transaction `index` at time `now_ns`, each returned once.
    pub fn due(&mut self, index: u64, now_ns: u64) -> Vec<Fault> {
        let mut out = Vec::new();
        for (trigger, fault, fired) in &mut self.entries {
            let due = match *trigger {
                Trigger::AtTimeNs(t) => now_ns >= t,
                Trigger::AtTransaction(n) => index >= n,
            };
            if due && !*fired {
                *fired = true;
                out.push(*fault);
            }
        }
        out
    }
}
