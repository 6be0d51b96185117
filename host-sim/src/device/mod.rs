//! The register-level model of the Sense HAT (B)'s IMU: an ICM-20948 at 0x68 with an
//! AK09916 behind its auxiliary I2C master, on a simulated I2C bus implementing
//! [`embedded_hal::i2c::I2c`].
//!
//! Written from the datasheet (DS-000189 rev 1.3) with its own register definitions; it
//! never uses imu-driver. What it models:
//!
//! - the four register banks and REG_BANK_SEL, reset values, WHO_AM_I = 0xEA;
//! - PWR_MGMT_1 sleep (the chip powers up asleep), DEVICE_RESET (every register back to
//!   reset, the chip NACKs for 11 ms), CLKSEL = 7 stops the clock, LP_EN blocks writes
//!   except to the registers §14 lists; PWR_MGMT_2 sensor enables; start-up of 35 ms
//!   (gyro) / 20 ms (accel only) before the first sample after waking;
//! - GYRO/ACCEL_CONFIG full scales and DLPF (bandwidth, and ODR 1125/(1+div) or the
//!   bypass rates), the sample-rate dividers, data-ready (INT_STATUS_1, DATA_RDY_STATUS),
//!   PLL_RDY, temperature, the gyro and accel offset registers (added to the output;
//!   1/32.768 °/s and 1/1024 g per LSB as in the MPU-9250 register map, which the
//!   datasheet does not restate);
//! - the FIFO: 512 bytes, packets per FIFO_EN_1/2 in register order (accel, gyro, temp,
//!   EXT_SLV_SENS_DATA of the enabled slaves: the project's shared contract 2, the
//!   datasheet does not document the layout), FIFO_COUNTH latching the count, FIFO_R_W
//!   bursts that pop without moving the register pointer, FIFO_RST held and released;
//!   overflow sets INT_STATUS_2: in stream mode the oldest *bytes* are overwritten (so the
//!   stored data is no longer packet-aligned: a driver must reset), in snapshot mode a
//!   packet that does not fit is dropped whole;
//! - TIMEBASE_CORRECTION_PLL: the per-part clock error, 0.079 % per LSB;
//! - the auxiliary I2C master at the sample rate: SLV0..SLV3 reads into
//!   EXT_SLV_SENS_DATA (packed in slave order) and writes, REG_DIS, I2C_SLVn_DELAY_EN with
//!   I2C_SLV4_DLY, SLV4 single-byte transfers with SLV4_DONE/NACK in I2C_MST_STATUS, and
//!   pass-through (BYPASS_EN with the master off puts the AK09916 at 0x0C on the host bus);
//! - the AK09916 (see its module): WIA, modes, ST1 DRDY/DOR, ST2/HOFL, data protection.
//!
//! Not modelled: the DMP, wake-on-motion, FSYNC, low-power duty cycling (LP_CONFIG),
//! self-test responses, interrupt pin timing, BYTE_SW/GRP, I2C_MST_ODR_CONFIG with both
//! sensors off. The bus also carries the HAT's LPS22HB barometer at 0x5C ([`lps22hb`]) and
//! SHTC3 humidity sensor at 0x70 ([`shtc3`]); every other address (and the AK09916's 0x0C
//! outside pass-through) answers `NoAcknowledge(Address)`.
//!
//! ```
//! use embedded_hal::i2c::I2c;
//! use host_sim::device::SenseHat;
//! use host_sim::{errors::SensorErrors, scenario};
//!
//! let s = scenario::build("stationary", &Default::default()).unwrap();
//! let mut hat = SenseHat::new(s.trajectory, &SensorErrors::datasheet(), 1);
//! let mut id = [0];
//! hat.write_read(0x68, &[0x00], &mut id).unwrap(); // WHO_AM_I
//! assert_eq!(id[0], 0xEA);
//! assert!(hat.write(0x69, &[0x00]).is_err());
//! ```

mod ak09916;
mod icm20948;
pub mod lps22hb;
mod regs;
pub mod shtc3;

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use icm20948::{FIFO_SIZE, GYRO_STARTUP_S, RESET_STARTUP_NS};
pub use regs::{AK_ADDRESS, ICM_ADDRESS, LPS22HB_ADDRESS, SHTC3_ADDRESS};

use crate::bus_timing::BusTiming;
use crate::clock::{SimClock, SimDelay};
use crate::errors::SensorErrors;
use crate::faults::{Fault, FaultPlan};
use crate::motion::{State, Trajectory};
use crate::sensor::SensorSim;
use icm20948::{Icm, Note};
use lps22hb::Lps22hb;
use shtc3::{ReadGate, Shtc3};

/// One operation of a logged transaction, with the bytes that went over the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LoggedOp {
    /// Bytes the host wrote.
    Write(Vec<u8>),
    /// Bytes the host read.
    Read(Vec<u8>),
}

/// Everything that happened on the bus, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Event {
    /// One `I2c::transaction`.
    Transaction {
        /// Simulated time at its start, ns.
        t_ns: u64,
        /// 7-bit address.
        address: u8,
        /// The operations as the host passed them.
        ops: Vec<LoggedOp>,
        /// What it returned.
        result: Result<(), ErrorKind>,
        /// Wire time per the bus-timing model, ns (0 without one).
        wire_ns: u64,
    },
    /// REG_BANK_SEL was written.
    BankSwitch {
        /// Simulated time, ns.
        t_ns: u64,
        /// Bank before.
        from: u8,
        /// Bank after.
        to: u8,
    },
    /// The ICM-20948 reset (DEVICE_RESET or a fault).
    Reset {
        /// Simulated time, ns.
        t_ns: u64,
    },
    /// A scheduled fault fired.
    Fault {
        /// Simulated time, ns.
        t_ns: u64,
        /// Which.
        fault: Fault,
    },
}

/// Counters kept even when the detailed log is off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusStats {
    /// Transactions.
    pub transactions: u64,
    /// Transactions that failed.
    pub errors: u64,
    /// Data bytes written (register addresses included).
    pub bytes_written: u64,
    /// Data bytes read.
    pub bytes_read: u64,
    /// REG_BANK_SEL writes.
    pub bank_switches: u64,
    /// Total wire time, ns.
    pub wire_ns: u64,
}

/// A simulated Sense HAT (B) I2C bus with its ICM-20948 + AK09916.
pub struct SenseHat {
    icm: Icm,
    clock: SimClock,
    address: u8,
    log: Vec<Event>,
    logging: bool,
    stats: BusStats,
    faults: FaultPlan,
    nacks_left: u32,
    bus_errors_left: u32,
    flips_left: u32,
    mag_back_ns: Option<u64>,
    flip_rng: ChaCha8Rng,
    timing: Option<BusTiming>,
    lps: Lps22hb,
    shtc: Shtc3,
}

impl SenseHat {
    /// A HAT moved along `trajectory`, its sensor errors drawn from `seed`, on a new
    /// simulated clock at 0. The chip is powered, asleep, at its reset values.
    #[must_use]
    pub fn new(trajectory: Trajectory, errors: &SensorErrors, seed: u64) -> Self {
        Self::with_clock(trajectory, errors, seed, SimClock::simulated())
    }

    /// The same on a given clock (e.g. [`SimClock::real_time`] for paced runs).
    #[must_use]
    pub fn with_clock(
        trajectory: Trajectory,
        errors: &SensorErrors,
        seed: u64,
        clock: SimClock,
    ) -> Self {
        let mut flip_rng = ChaCha8Rng::seed_from_u64(seed);
        flip_rng.set_stream(30);
        Self {
            icm: Icm::new(SensorSim::new(trajectory, errors, seed)),
            clock,
            address: ICM_ADDRESS,
            log: Vec::new(),
            logging: false,
            stats: BusStats::default(),
            faults: FaultPlan::new(),
            nacks_left: 0,
            bus_errors_left: 0,
            flips_left: 0,
            mag_back_ns: None,
            flip_rng,
            timing: None,
            lps: Lps22hb::new(),
            shtc: Shtc3::new(),
        }
    }

    /// Answers at 0x69 (AD0 = 1) instead of 0x68.
    #[must_use]
    pub fn at_address(mut self, address: u8) -> Self {
        self.address = address;
        self
    }

    /// The clock.
    #[must_use]
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// A delay on this HAT's clock, for the driver's waits.
    #[must_use]
    pub fn delay(&self) -> SimDelay {
        self.clock.delay()
    }

    /// Schedules faults (replacing any earlier plan).
    pub fn set_faults(&mut self, plan: FaultPlan) {
        self.faults = plan;
    }

    /// Sets the bus-timing model (`None`: transactions take no time).
    pub fn set_bus_timing(&mut self, timing: Option<BusTiming>) {
        self.timing = timing;
    }

    /// Turns the detailed log ([`log`](Self::log)) on or off; it is off by default. The
    /// counters ([`stats`](Self::stats)) are always kept. The log keeps every event until
    /// [`clear_log`](Self::clear_log): polling at 225 Hz logs about 225 events per second
    /// (some 190 B each), so clear it now and then on a long run.
    pub fn set_logging(&mut self, on: bool) {
        self.logging = on;
    }

    /// The detailed log: empty unless [`set_logging`](Self::set_logging) turned it on.
    #[must_use]
    pub fn log(&self) -> &[Event] {
        &self.log
    }

    /// Empties the detailed log.
    pub fn clear_log(&mut self) {
        self.log.clear();
    }

    /// The transactions in the log (none unless [`set_logging`](Self::set_logging) turned
    /// it on).
    pub fn transactions(&self) -> impl Iterator<Item = &Event> {
        self.log
            .iter()
            .filter(|e| matches!(e, Event::Transaction { .. }))
    }

    /// Counters.
    #[must_use]
    pub fn stats(&self) -> BusStats {
        self.stats
    }

    /// The sensing element (per-part errors, settings in force, trajectory).
    #[must_use]
    pub fn sensor(&self) -> &SensorSim {
        &self.icm.sensor
    }

    /// The true state at simulated time `t_s`.
    #[must_use]
    pub fn truth(&self, t_s: f64) -> State {
        self.icm.sensor.truth(t_s)
    }

    /// A register's current value, without side effects (for tests).
    #[must_use]
    pub fn register(&self, bank: u8, reg: u8) -> u8 {
        self.icm.peek(bank, reg)
    }

    /// The selected register bank.
    #[must_use]
    pub fn bank(&self) -> u8 {
        self.icm.bank()
    }

    /// Bytes in the FIFO.
    #[must_use]
    pub fn fifo_len(&self) -> usize {
        self.icm.fifo_len()
    }

    /// Sample ticks since USER_CTRL.FIFO_EN was last set, and the packets overflow dropped.
    #[must_use]
    pub fn fifo_samples(&self) -> (u64, u64) {
        (self.icm.fifo_samples, self.icm.fifo_dropped)
    }

    /// AK09916 measurements so far.
    #[must_use]
    pub fn mag_measurements(&self) -> u64 {
        self.icm.ak.measurements
    }

    /// True time, s, of the `i`-th sample since USER_CTRL.FIFO_EN was last set (the
    /// driver's sample index; lost samples count), while the settings stay the same.
    #[must_use]
    pub fn fifo_sample_time_s(&self, i: u64) -> Option<f64> {
        let first = self.icm.fifo_first_tick?;
        let period = self.icm.sensor.sample_period_ticks();
        self.icm.sensor.tick_time_s(first + i * period)
    }

    /// Lets the chip run up to the clock's present time (transactions do this by
    /// themselves).
    pub fn catch_up(&mut self) {
        self.icm.catch_up(self.clock.now_s());
    }

    fn apply_fault(&mut self, fault: Fault, now_ns: u64) {
        match fault {
            Fault::NackBurst { transactions } => self.nacks_left += transactions,
            Fault::BusErrors { transactions } => self.bus_errors_left += transactions,
            Fault::StuckData { duration_ns } => {
                self.icm.stuck_until_s = (now_ns + duration_ns) as f64 * 1e-9;
            }
            Fault::DeviceReset => {
                self.icm.reset(now_ns);
            }
            Fault::FifoOverflow => {
                // Stall long enough for the FIFO to fill from empty and drop a few more.
                let rate = self.icm.sensor.config().sample_rate_hz().max(1.0);
                let packet = 12.0;
                let stall_s = (FIFO_SIZE as f64 / packet + 3.0) / rate;
                self.clock.advance_ns((stall_s * 1e9) as u64);
                self.catch_up();
            }
            Fault::MagDisappears { duration_ns } => {
                self.icm.ak.present = false;
                self.mag_back_ns = duration_ns.map(|d| now_ns + d);
            }
            Fault::BitFlips { transactions } => self.flips_left += transactions,
        }
    }

    fn record(&mut self, ev: Event) {
        if self.logging {
            self.log.push(ev);
        }
    }

    fn drain_notes(&mut self, t_ns: u64) {
        for note in std::mem::take(&mut self.icm.notes) {
            match note {
                Note::BankSwitch { from, to } => {
                    self.stats.bank_switches += 1;
                    self.record(Event::BankSwitch { t_ns, from, to });
                }
                Note::Reset => self.record(Event::Reset { t_ns }),
            }
        }
    }

    /// Flips one random bit in the read data, if there is any.
    fn flip_a_bit(&mut self, operations: &mut [Operation<'_>]) {
        let total: usize = operations
            .iter()
            .map(|o| match o {
                Operation::Read(b) => b.len(),
                Operation::Write(_) => 0,
            })
            .sum();
        if total > 0 {
            self.flips_left -= 1;
            let mut at = self.flip_rng.random_range(0..total);
            let bit = self.flip_rng.random_range(0..8u8);
            for op in operations.iter_mut() {
                if let Operation::Read(b) = op {
                    if at < b.len() {
                        b[at] ^= 1 << bit;
                        break;
                    }
                    at -= b.len();
                }
            }
        }
    }

    fn lps_transaction(&mut self, ops: &mut [Operation<'_>], now_ns: u64) {
        let now_s = now_ns as f64 * 1e-9;
        let sensor = &self.icm.sensor;
        let env = |t: f64| {
            (
                sensor.truth(t).position_m.z,
                sensor.errors().temperature.at(t),
            )
        };
        self.lps.catch_up(now_s, &env);
        for_segments(ops, |seg| match seg {
            Segment::Write(bytes) => self.lps.write_segment(&bytes, now_s),
            Segment::Read(buf) => self.lps.read_segment(buf),
        });
    }

    fn shtc_transaction(
        &mut self,
        ops: &mut [Operation<'_>],
        now_ns: u64,
    ) -> Result<(), ErrorKind> {
        let mut now_s = now_ns as f64 * 1e-9;
        for op in ops.iter_mut() {
            match op {
                Operation::Write(bytes) => self.shtc.command(bytes, now_s),
                Operation::Read(buf) => {
                    match self.shtc.gate(now_s) {
                        ReadGate::Ready => {}
                        ReadGate::Nack => {
                            return Err(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address));
                        }
                        ReadGate::WaitUntil(t) => {
                            // Clock stretching: the read waits for the result.
                            self.clock.advance_ns(((t - now_s) * 1e9).ceil() as u64);
                            now_s = t;
                        }
                    }
                    let temp = self.icm.sensor.errors().temperature.at(self.shtc.ready_s());
                    self.shtc.read(buf, temp);
                }
            }
        }
        Ok(())
    }

    /// Counts a transaction and brings the simulation up to its start: the chip runs up to
    /// now, a vanished magnetometer comes back when due, and the faults due are applied
    /// (some advance the clock). Gives the transaction's start time, ns.
    fn begin_transaction(&mut self) -> u64 {
        let index = self.stats.transactions;
        self.stats.transactions += 1;
        let mut now_ns = self.clock.now_ns();
        self.icm.catch_up(now_ns as f64 * 1e-9);
        if let Some(back) = self.mag_back_ns
            && now_ns >= back
        {
            self.icm.ak.present = true;
            self.mag_back_ns = None;
        }
        for fault in self.faults.due(index, now_ns) {
            self.record(Event::Fault {
                t_ns: now_ns,
                fault,
            });
            self.apply_fault(fault, now_ns);
            self.drain_notes(now_ns);
            now_ns = self.clock.now_ns();
        }
        now_ns
    }

    /// The error an injected NACK burst or bus error gives this transaction instead of
    /// running it, if one is pending (NACKs first).
    fn injected_error(&mut self) -> Option<ErrorKind> {
        if self.nacks_left > 0 {
            self.nacks_left -= 1;
            Some(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address))
        } else if self.bus_errors_left > 0 {
            self.bus_errors_left -= 1;
            Some(ErrorKind::Bus)
        } else {
            None
        }
    }

    /// Adds a successful transaction's bytes to the counters.
    fn count_bytes(&mut self, operations: &[Operation<'_>]) {
        for op in operations {
            match op {
                Operation::Write(b) => self.stats.bytes_written += b.len() as u64,
                Operation::Read(b) => self.stats.bytes_read += b.len() as u64,
            }
        }
    }

    /// The transaction's time on the wire, ns (0 without bus timing); the clock advances by
    /// it if the timing says so.
    fn wire_time_ns(&self, operations: &[Operation<'_>], ok: bool) -> u64 {
        let Some(t) = self.timing else {
            return 0;
        };
        // A NACKed address ends the transaction after its first byte.
        let ns = if ok {
            t.wire_time_ns(&segment_sizes(operations))
        } else {
            t.wire_time_ns(&[0])
        };
        if t.advance_clock {
            self.clock.advance_ns(ns);
        }
        ns
    }

    /// Logs a transaction with its data as it stands after it.
    fn log_transaction(
        &mut self,
        address: u8,
        operations: &[Operation<'_>],
        result: Result<(), ErrorKind>,
        t_ns: u64,
        wire_ns: u64,
    ) {
        let ops = operations
            .iter()
            .map(|o| match o {
                Operation::Write(b) => LoggedOp::Write(b.to_vec()),
                Operation::Read(b) => LoggedOp::Read(b.to_vec()),
            })
            .collect();
        self.log.push(Event::Transaction {
            t_ns,
            address,
            ops,
            result,
            wire_ns,
        });
    }

    /// The transaction proper, after faults; `Err` for an absent device.
    fn execute(
        &mut self,
        address: u8,
        ops: &mut [Operation<'_>],
        now_ns: u64,
    ) -> Result<(), ErrorKind> {
        let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        if address == LPS22HB_ADDRESS {
            self.lps_transaction(ops, now_ns);
            return Ok(());
        }
        if address == SHTC3_ADDRESS {
            return self.shtc_transaction(ops, now_ns);
        }
        let to_icm = address == self.address;
        let to_ak = address == AK_ADDRESS && self.icm.bypass() && self.icm.ak.present;
        if !(to_icm || to_ak) || (to_icm && now_ns < self.icm.unavailable_until_ns) {
            return Err(nack);
        }
        let now_s = now_ns as f64 * 1e-9;
        let mut i = 0;
        while i < ops.len() {
            // A segment: adjacent operations of the same kind, one START/SR and address.
            let write = matches!(ops[i], Operation::Write(_));
            let mut j = i;
            while j < ops.len() && matches!(ops[j], Operation::Write(_)) == write {
                j += 1;
            }
            if write {
                let bytes: Vec<u8> = ops[i..j]
                    .iter()
                    .flat_map(|o| match o {
                        Operation::Write(b) => b.to_vec(),
                        Operation::Read(_) => Vec::new(),
                    })
                    .collect();
                if to_icm {
                    self.icm.write_segment(&bytes, now_ns);
                } else if let Some((&reg, data)) = bytes.split_first() {
                    if data.is_empty() {
                        self.icm.ak.set_pointer(reg);
                    } else {
                        self.icm.ak.write(reg, data, now_s);
                    }
                }
            } else {
                for op in &mut ops[i..j] {
                    if let Operation::Read(buf) = op {
                        if to_icm {
                            self.icm.read_segment(buf);
                        } else {
                            self.icm.ak.read(None, buf);
                        }
                    }
                }
            }
            i = j;
        }
        Ok(())
    }
}

/// The bytes of each segment (adjacent operations of the same kind, under one START/SR and
/// address), for the wire time.
fn segment_sizes(operations: &[Operation<'_>]) -> Vec<usize> {
    let mut segments: Vec<usize> = Vec::new();
    let mut last_write = None;
    for op in operations {
        let (write, n) = match op {
            Operation::Write(b) => (true, b.len()),
            Operation::Read(b) => (false, b.len()),
        };
        if last_write == Some(write) {
            if let Some(s) = segments.last_mut() {
                *s += n;
            }
        } else {
            segments.push(n);
        }
        last_write = Some(write);
    }
    segments
}

/// A run of adjacent writes (concatenated) or one read buffer.
enum Segment<'a> {
    Write(Vec<u8>),
    Read(&'a mut [u8]),
}

/// Calls `f` per write segment (adjacent writes merged) and per read buffer.
fn for_segments(ops: &mut [Operation<'_>], mut f: impl FnMut(Segment<'_>)) {
    let mut pending: Option<Vec<u8>> = None;
    for op in ops.iter_mut() {
        match op {
            Operation::Write(b) => pending.get_or_insert_with(Vec::new).extend_from_slice(b),
            Operation::Read(buf) => {
                if let Some(w) = pending.take() {
                    f(Segment::Write(w));
                }
                f(Segment::Read(buf));
            }
        }
    }
    if let Some(w) = pending.take() {
        f(Segment::Write(w));
    }
}

impl ErrorType for SenseHat {
    type Error = ErrorKind;
}

impl I2c for SenseHat {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), ErrorKind> {
        let now_ns = self.begin_transaction();
        let result = match self.injected_error() {
            Some(error) => Err(error),
            None => self.execute(address, operations, now_ns),
        };
        self.drain_notes(now_ns);
        if result.is_ok() && self.flips_left > 0 {
            self.flip_a_bit(operations);
        }
        if result.is_ok() {
            self.count_bytes(operations);
        }
        let wire_ns = self.wire_time_ns(operations, result.is_ok());
        self.stats.wire_ns += wire_ns;
        if result.is_err() {
            self.stats.errors += 1;
        }
        if self.logging {
            self.log_transaction(address, operations, result, now_ns, wire_ns);
        }
        result
    }
}
