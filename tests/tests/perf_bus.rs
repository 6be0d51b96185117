//! Bus budget (issue 9) on host-sim's wire-time model: the highest output data rate each way
//! of reading the ICM-20948 sustains at 100 and 400 kHz, computed from the model's own
//! transaction times, then checked by running the real driver (and `reckon run`'s FIFO
//! source) on the simulated bus, whose transactions take their wire time on the simulated
//! clock: zero lost samples at the computed limit, losses one rate step above it.
//!
//! `cargo test -p reckon-tests --release --test perf_bus -- --nocapture` prints the tables
//! the README quotes. The driver's own tests (`imu-driver/tests/sim_bus_budget.rs`) cover
//! the plain accel + gyro FIFO at 1125 Hz; this file adds the other modes, the computed
//! limits and the traffic of `reckon run`'s loop.

use std::cell::RefCell;

use embedded_hal_bus::i2c::RefCellDevice;
use host_sim::bus_timing::BusTiming;
use host_sim::device::{Event, LoggedOp, SenseHat};
use host_sim::errors::SensorErrors;
use host_sim::scenario::{self, Options};
use imu_driver::{Address, Config, FifoContents, Icm20948, MagMode, Sample};
use reckon::config::Preset;
use reckon::pipeline::source::{DeviceSettings, FifoSource, ImuSource};

/// The chip's base rate, Hz; the output data rate is `BASE_HZ / (1 + divider)`.
const BASE_HZ: f64 = 1125.0;
/// FIFO size, bytes.
const FIFO_BYTES: usize = 512;
/// How long `reckon run`'s source sleeps before each read at `odr_hz`, s: `FifoSource`
/// waits 10 ms or two sample periods, whichever is shorter.
fn run_poll_s(odr_hz: f64) -> f64 {
    0.010_f64.min(2.0 / odr_hz)
}

/// A way of reading the chip.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// `read_sample` once per sample, paced by the INT pin (no bus traffic to wait):
    /// accel, gyro, temperature (14 bytes) and with the magnetometer copy (23 bytes).
    Polled { mag: bool },
    /// `read_fifo` back to back: FIFO count, then every whole packet (12 bytes accel +
    /// gyro, 23 with temperature and magnetometer).
    Fifo { packet: usize },
    /// `reckon run`'s `FifoSource`: sleep ([`run_poll_s`]), one 23-byte `read_sample`
    /// (magnetometer and temperature), then the accel + gyro FIFO.
    ReckonRun,
}

impl Mode {
    fn name(self) -> String {
        match self {
            Self::Polled { mag: false } => "polled (14-byte burst)".into(),
            Self::Polled { mag: true } => "polled with magnetometer (23)".into(),
            Self::Fifo { packet } => format!("FIFO, {packet}-byte packets"),
            Self::ReckonRun => "reckon run (FifoSource)".into(),
        }
    }

    /// The highest sample rate this mode keeps up with on `bus`, Hz, from the model's
    /// transaction times: one read per sample when polled; for the FIFO, a read cycle of `N`
    /// packets takes `fixed + N·per_packet`, which must fit in the `N` sample periods it
    /// covers with `N` no larger than the FIFO holds.
    fn max_rate_hz(self, bus: &BusTiming) -> f64 {
        let t = |bytes: &[usize]| bus.wire_time_ns(bytes) as f64 * 1e-9;
        match self {
            Self::Polled { mag } => 1.0 / t(&[1, if mag { 23 } else { 14 }]),
            Self::Fifo { packet } => {
                let (per_packet, fixed) = fifo_costs(bus, packet);
                let capacity = (FIFO_BYTES / packet) as f64;
                1.0 / (per_packet + fixed / capacity)
            }
            Self::ReckonRun => {
                // The sleep depends on the rate: search for the fastest rate that fits.
                (1..=20_000)
                    .map(f64::from)
                    .take_while(|&hz| run_packets_per_read(bus, hz).is_some())
                    .last()
                    .unwrap_or(0.0)
            }
        }
    }
}

/// The bus time of a FIFO read cycle: per packet of `packet` bytes, and fixed (the count and
/// the data read's address bytes), s.
fn fifo_costs(bus: &BusTiming, packet: usize) -> (f64, f64) {
    let t = |bytes: &[usize]| bus.wire_time_ns(bytes) as f64 * 1e-9;
    (t(&[1, packet]) - t(&[1, 0]), t(&[1, 2]) + t(&[1, 0]))
}

/// Packets each of `reckon run`'s reads gathers at `odr_hz` in the steady state, or `None`
/// if it cannot keep up: a cycle is the sleep, a 23-byte read and the FIFO read of `N`
/// packets, and must last `N` sample periods, with `N` no more than the FIFO holds.
fn run_packets_per_read(bus: &BusTiming, odr_hz: f64) -> Option<f64> {
    let (per_packet, fixed) = fifo_costs(bus, 12);
    let sample = bus.wire_time_ns(&[1, 23]) as f64 * 1e-9;
    let period = 1.0 / odr_hz;
    let n = (run_poll_s(odr_hz) + sample + fixed) / (period - per_packet);
    (period > per_packet && n <= (FIFO_BYTES / 12) as f64).then_some(n)
}

/// The highest output data rate setting at or below `rate_hz`, and its divider.
fn best_setting(rate_hz: f64) -> (u8, f64) {
    (0..=255_u8)
        .map(|d| (d, BASE_HZ / (1.0 + f64::from(d))))
        .find(|&(_, odr)| odr <= rate_hz)
        .expect("divider 255 is 4.4 Hz")
}

fn hat(seconds: f64) -> SenseHat {
    let s = scenario::build(
        "stationary",
        &Options {
            duration_s: Some(seconds + 5.0),
            ..Options::default()
        },
    )
    .unwrap();
    let mut hat = SenseHat::new(s.trajectory, &SensorErrors::ideal(), 9);
    hat.set_logging(false);
    hat
}

fn config(mode: Mode, divider: u8) -> Config {
    let mut c = Config {
        gyro_divider: divider,
        accel_divider: u16::from(divider),
        ..Config::default()
    };
    match mode {
        Mode::Polled { mag } => {
            c.fifo = None;
            if !mag {
                c.magnetometer = MagMode::Off;
            }
        }
        Mode::Fifo { packet } => {
            let full = packet == 23;
            c.fifo = Some(FifoContents {
                temperature: full,
                magnetometer: full,
            });
            if !full {
                c.magnetometer = MagMode::Off;
            }
        }
        Mode::ReckonRun => {}
    }
    c
}

/// What a simulated run saw.
#[derive(Debug, Clone, Copy, Default)]
struct Outcome {
    /// Samples the chip produced while reading.
    produced: u64,
    /// Samples read.
    read: u64,
    /// Samples the driver reported lost (FIFO overflow).
    lost: u64,
    /// Bus transactions and bytes on the wire (address bytes included) while reading.
    transactions: u64,
    bytes: u64,
    /// Of those, `REG_BANK_SEL` writes (3 bytes each).
    bank_switches: u64,
    /// Time the bus was busy, ns.
    wire_ns: u64,
    /// Simulated time the reading took, s.
    seconds: f64,
}

impl Outcome {
    /// Every sample read: polled, one read per sample produced; from the FIFO, no overflow
    /// (the driver counts the samples an overflow drops) and no more left unread at the end
    /// than one read's worth.
    fn keeps_up(&self, mode: Mode) -> bool {
        let unread = self.produced.saturating_sub(self.read);
        match mode {
            Mode::Polled { .. } => unread <= 2 && self.read <= self.produced + 2,
            Mode::Fifo { .. } | Mode::ReckonRun => {
                self.lost == 0 && unread <= (FIFO_BYTES / 12) as u64
            }
        }
    }
}

/// Bytes on the wire of the logged transactions: the data (register addresses included)
/// plus one address byte per segment (a run of adjacent writes or adjacent reads).
fn wire_bytes(hat: &SenseHat) -> u64 {
    let mut bytes = 0;
    for e in hat.transactions() {
        if let Event::Transaction { ops, .. } = e {
            let mut previous_read = None;
            for op in ops {
                let (read, len) = match op {
                    LoggedOp::Read(r) => (true, r.len()),
                    LoggedOp::Write(w) => (false, w.len()),
                };
                if previous_read != Some(read) {
                    bytes += 1;
                }
                previous_read = Some(read);
                bytes += len as u64;
            }
        }
    }
    bytes
}

/// True time of the chip's next output sample (sample-rate tick) not yet processed, s.
fn next_sample_s(hat: &SenseHat) -> f64 {
    let sensor = hat.sensor();
    let t0 = sensor.tick_time_s(0).unwrap();
    let tick_s = sensor.tick_time_s(1).unwrap() - t0;
    let next_tick = ((sensor.next_tick_s().unwrap() - t0) / tick_s).round() as u64;
    let period = sensor.sample_period_ticks();
    sensor
        .tick_time_s(next_tick.div_ceil(period) * period)
        .unwrap()
}

/// Reads the chip in `mode` at `divider` for `seconds` on a bus that takes the time `bus`
/// says (advancing the simulated clock). A FIFO is read every `fifo_every_s` (0: back to
/// back).
fn simulate(mode: Mode, bus: BusTiming, divider: u8, seconds: f64, fifo_every_s: f64) -> Outcome {
    let cell = RefCell::new(hat(seconds));
    let clock = cell.borrow().clock().clone();
    let odr = BASE_HZ / (1.0 + f64::from(divider));
    let mut out = Outcome::default();
    let start_counts = |out: &mut Outcome, hat: &mut SenseHat| {
        hat.clear_log();
        hat.set_logging(true);
        let s = hat.stats();
        out.transactions = s.transactions;
        out.wire_ns = s.wire_ns;
        out.bank_switches = s.bank_switches;
        out.seconds = hat.clock().now_s();
    };
    let end_counts = |out: &mut Outcome, hat: &SenseHat| {
        let s = hat.stats();
        out.transactions = s.transactions - out.transactions;
        out.bytes = wire_bytes(hat);
        out.wire_ns = s.wire_ns - out.wire_ns;
        out.bank_switches = s.bank_switches - out.bank_switches;
        out.seconds = hat.clock().now_s() - out.seconds;
    };
    match mode {
        Mode::Polled { .. } | Mode::Fifo { .. } => {
            let mut dev = Icm20948::new(RefCellDevice::new(&cell), Address::Default);
            dev.init(&mut clock.delay(), &config(mode, divider))
                .unwrap();
            if let Mode::Fifo { .. } = mode {
                dev.enable_fifo().unwrap();
            }
            cell.borrow_mut().set_bus_timing(Some(bus.advancing()));
            start_counts(&mut out, &mut cell.borrow_mut());
            let t0 = clock.now_s();
            let end = t0 + seconds;
            let mut buf = [0; FIFO_BYTES];
            let mut samples = [Sample::default(); FIFO_BYTES / 12];
            while clock.now_s() < end {
                if let Mode::Polled { .. } = mode {
                    // Wait for the next sample, as a data-ready interrupt would say.
                    cell.borrow_mut().catch_up();
                    let next = next_sample_s(&cell.borrow());
                    let now = clock.now_s();
                    if next > now {
                        clock.advance_ns(((next - now) * 1e9).ceil() as u64 + 1);
                    }
                    dev.read_sample().unwrap();
                    out.read += 1;
                } else {
                    clock.advance_ns((fifo_every_s * 1e9) as u64);
                    let r = dev.read_fifo_samples(&mut buf, &mut samples, None).unwrap();
                    out.read += r.packets as u64;
                    out.lost += u64::from(r.lost_samples);
                }
            }
            out.produced = ((clock.now_s() - t0) * odr).round() as u64;
            end_counts(&mut out, &cell.borrow());
        }
        Mode::ReckonRun => {
            let settings = DeviceSettings {
                address: 0x68,
                preset: Preset::Default,
                odr_hz: Some(odr),
            };
            let mut source = FifoSource::open(
                RefCellDevice::new(&cell),
                clock.delay(),
                clock.clone(),
                &settings,
                "sim",
                true,
            )
            .unwrap();
            cell.borrow_mut().set_bus_timing(Some(bus.advancing()));
            start_counts(&mut out, &mut cell.borrow_mut());
            let t0 = clock.now_s();
            let mut readings = Vec::new();
            let mut next_index = None;
            while clock.now_s() < t0 + seconds {
                readings.clear();
                let r = source.read(&mut readings).unwrap();
                out.lost += r.lost;
                for reading in &readings {
                    if let Some(expected) = next_index {
                        out.lost += reading.index.saturating_sub(expected);
                    }
                    next_index = Some(reading.index + 1);
                }
                out.read += readings.len() as u64;
            }
            out.produced = ((clock.now_s() - t0) * odr).round() as u64;
            end_counts(&mut out, &cell.borrow());
        }
    }
    out
}

const MODES: [Mode; 5] = [
    Mode::Polled { mag: false },
    Mode::Polled { mag: true },
    Mode::Fifo { packet: 12 },
    Mode::Fifo { packet: 23 },
    Mode::ReckonRun,
];

fn buses() -> [(&'static str, BusTiming); 2] {
    [
        ("100 kHz", BusTiming::standard_mode()),
        ("400 kHz", BusTiming::fast_mode()),
    ]
}

#[test]
fn computed_rate_limits_hold_on_the_simulated_bus() {
    println!(
        "{:<40} {:>8} {:>11} {:>12} {:>16}",
        "mode", "bus", "computed", "best ODR", "one step up"
    );
    for mode in MODES {
        for (bus_name, bus) in buses() {
            let limit = mode.max_rate_hz(&bus);
            let (divider, odr) = best_setting(limit);
            let at = simulate(mode, bus, divider, 1.5, 0.0);
            assert!(
                at.keeps_up(mode),
                "{} at {bus_name}: computed {limit:.0} Hz, but {odr} Hz loses samples: {at:?}",
                mode.name()
            );
            let above = if divider > 0 {
                let o = simulate(mode, bus, divider - 1, 1.5, 0.0);
                assert!(
                    !o.keeps_up(mode),
                    "{} at {bus_name}: computed {limit:.0} Hz, yet {} Hz keeps up: {o:?}",
                    mode.name(),
                    BASE_HZ / f64::from(divider)
                );
                format!(
                    "{:.1} Hz loses {:.0} %",
                    BASE_HZ / f64::from(divider),
                    100.0 * (1.0 - o.read as f64 / o.produced as f64)
                )
            } else {
                "(1125 Hz is the top)".to_owned()
            };
            println!(
                "{:<40} {bus_name:>8} {:>8.0} Hz {:>9.1} Hz {above:>16}",
                mode.name(),
                limit,
                odr
            );
        }
    }
}

/// How long the bytes-per-sample table sleeps between FIFO reads, s: 10 ms, except for 23-byte packets at 1125 Hz on 400 kHz. Reading `N` packets takes
/// `N × 0.52 ms` of the bus there, so a 10 ms sleep lets `N = (10 + 0.2) / (0.889 − 0.52)`
/// ≈ 28 packets (644 bytes) pile up: more than the FIFO's 512. The sleep must stay under
/// about 7.9 ms; 5 ms is used.
fn fifo_sleep_s(mode: Mode, divider: u8) -> f64 {
    if mode == (Mode::Fifo { packet: 23 }) && divider == 0 {
        0.005
    } else {
        0.010
    }
}

/// Bytes and transactions per sample at about 100 Hz (divider 10: 102.3 Hz) and at 1125 Hz,
/// on a 400 kHz bus, against the driver README's formulas: a register read of `n` bytes is
/// `3 + n` bytes on the wire (address + W, register, address + R, data). FIFO reads are
/// 10 ms apart plus their time on the wire, as `reckon run`'s (see [`fifo_sleep_s`]).
#[test]
fn bytes_and_transactions_per_sample() {
    println!(
        "{:<40} {:>9} {:>14} {:>19} {:>9} {:>8}",
        "mode", "ODR", "bytes/sample", "transactions/sample", "bus busy", "sleep"
    );
    let bus = BusTiming::fast_mode();
    for mode in MODES {
        for divider in [10_u8, 0] {
            let odr = BASE_HZ / (1.0 + f64::from(divider));
            let sleep_s = fifo_sleep_s(mode, divider);
            let o = simulate(mode, bus, divider, 2.0, sleep_s);
            assert!(o.keeps_up(mode), "{} at {odr} Hz: {o:?}", mode.name());
            // The driver tracks the register bank: at most the one switch back to bank 0
            // after set-up, never one per read.
            assert!(o.bank_switches <= 1, "{o:?}");
            let (t, b) = (
                o.transactions - o.bank_switches,
                o.bytes - 3 * o.bank_switches,
            );
            let n = o.read as f64;
            let (bytes, transactions) = (o.bytes as f64 / n, o.transactions as f64 / n);
            match mode {
                Mode::Polled { mag } => {
                    assert_eq!(t, o.read);
                    assert_eq!(b, o.read * if mag { 26 } else { 17 });
                }
                Mode::Fifo { packet } => {
                    // Two transactions per read, 8 + packet·N bytes for N packets.
                    assert_eq!(t % 2, 0);
                    assert_eq!(b, 8 * t / 2 + packet as u64 * o.read);
                }
                Mode::ReckonRun => {
                    // Three per read: the 23-byte sample, the count, the packets; and every
                    // fifth read the health check's two (WHO_AM_I..PWR_MGMT_1, 10 bytes, and
                    // I2C_MST_STATUS, 4 bytes).
                    let reads = (0..=t / 3)
                        .find(|r| 3 * r + 2 * (r / 5) == t)
                        .unwrap_or_else(|| panic!("{t} transactions: {o:?}"));
                    assert_eq!(b, 34 * reads + 14 * (reads / 5) + 12 * o.read);
                    // A read cycle is the sleep plus its wire time.
                    let want = run_packets_per_read(&bus, odr).unwrap();
                    let per_read = n / reads as f64;
                    assert!((per_read / want - 1.0).abs() < 0.05, "{per_read} vs {want}");
                }
            }
            let sleep = match mode {
                Mode::Polled { .. } => "INT".to_owned(),
                Mode::Fifo { .. } => format!("{:.0} ms", 1e3 * sleep_s),
                Mode::ReckonRun => format!("{:.1} ms", 1e3 * run_poll_s(odr)),
            };
            println!(
                "{:<40} {:>6.1} Hz {bytes:>14.2} {transactions:>19.3} {:>8.1} % {sleep:>8}",
                mode.name(),
                odr,
                100.0 * o.wire_ns as f64 * 1e-9 / o.seconds
            );
        }
    }
}
