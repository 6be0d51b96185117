//! The README's bus budget against host-sim's wire-time model: bytes per FIFO read from
//! the model's log, and which sample rates each mode sustains at 100 and 400 kHz.

mod sim_common;
use sim_common::*;

use host_sim::bus_timing::BusTiming;
use host_sim::device::{Event, LoggedOp};
use host_sim::errors::SensorErrors;
use imu_driver::{AccelDlpf, Config, GyroDlpf, MagMode, Sample};

/// Bytes on the wire of the logged transactions: one address byte per segment plus data.
fn wire_bytes(rig: &Rig) -> (usize, usize) {
    let h = rig.bus.borrow();
    let mut transactions = 0;
    let mut bytes = 0;
    for e in h.transactions() {
        if let Event::Transaction { ops, .. } = e {
            transactions += 1;
            bytes += ops
                .iter()
                .map(|op| {
                    1 + match op {
                        LoggedOp::Read(r) | LoggedOp::Write(r) => r.len(),
                    }
                })
                .sum::<usize>();
        }
    }
    (transactions, bytes)
}

#[test]
fn sim_a_fifo_read_of_n_packets_is_8_plus_12n_bytes_on_the_wire() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 20));
    rig.bus.borrow_mut().set_logging(true);
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; 512];
    for ms in [9, 45, 94, 160] {
        rig.advance_ms(ms);
        rig.bus.borrow_mut().clear_log();
        let read = dev.read_fifo(&mut buf, None).unwrap();
        let n = read.packets;
        assert!(n > 0);
        assert_eq!(wire_bytes(&rig), (2, 8 + 12 * n), "{n} packets");
    }
}

#[test]
fn sim_wire_time_of_a_fifo_read_matches_the_readme_formula() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 21));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; 512];
    for (timing, scl_hz) in [
        (BusTiming::standard_mode(), 100e3),
        (BusTiming::fast_mode(), 400e3),
    ] {
        rig.advance_ms(94); // 21 packets
        rig.bus.borrow_mut().set_bus_timing(Some(timing));
        let before = rig.bus.borrow().stats().wire_ns;
        let read = dev.read_fifo(&mut buf, None).unwrap();
        let wire_ns = (rig.bus.borrow().stats().wire_ns - before) as f64;
        // README: 78 + 108 N SCL clocks (START/Sr/STOP counted as one clock each).
        let n = read.packets as f64;
        let formula_ns = (78.0 + 108.0 * n) / scl_hz * 1e9;
        assert_close(
            wire_ns,
            formula_ns,
            0.03 * formula_ns,
            &format!("{scl_hz} Hz, {n} packets"),
        );
    }
}

/// Samples captured and lost over `seconds` with the FIFO read back to back on a bus
/// whose transactions advance the clock by their wire time.
fn fifo_back_to_back(timing: BusTiming, divider: u8, seconds: f64) -> (u64, u64) {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), seconds + 5.0, 22));
    let config = Config {
        gyro_divider: divider,
        accel_divider: u16::from(divider),
        gyro_dlpf: GyroDlpf::Hz197,
        accel_dlpf: AccelDlpf::Hz246,
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    let mut dev = rig.device(&config);
    dev.enable_fifo().unwrap();
    rig.bus
        .borrow_mut()
        .set_bus_timing(Some(timing.advancing()));
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 42];
    let (mut captured, mut lost) = (0, 0);
    let end = rig.clock.now_s() + seconds;
    while rig.clock.now_s() < end {
        let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
        captured += read.packets as u64;
        lost += u64::from(read.lost_samples);
    }
    (captured, lost)
}

#[test]
fn sim_fifo_sustains_1125_hz_at_400_khz_but_not_at_100_khz() {
    let (captured, lost) = fifo_back_to_back(BusTiming::fast_mode(), 0, 3.0);
    assert_eq!(lost, 0);
    assert!(captured.abs_diff(3375) <= 45, "{captured}");

    let (_, lost) = fifo_back_to_back(BusTiming::standard_mode(), 0, 3.0);
    assert!(lost > 0, "121 500 clocks/s of payload cannot fit 100 kHz");

    // 562.5 Hz (divider 1) fits 100 kHz: 108 clocks a sample is 61 % of the bus.
    let (captured, lost) = fifo_back_to_back(BusTiming::standard_mode(), 1, 3.0);
    assert_eq!(lost, 0);
    assert!(captured.abs_diff(1688) <= 45, "{captured}");
}

/// Samples read by polling data-ready and reading each sample, back to back.
fn polled_back_to_back(timing: BusTiming, seconds: f64) -> (u64, u64) {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), seconds + 5.0, 23));
    let config = Config {
        gyro_divider: 0,
        accel_divider: 0,
        gyro_dlpf: GyroDlpf::Hz197,
        accel_dlpf: AccelDlpf::Hz246,
        magnetometer: MagMode::Off,
        fifo: None,
        ..Config::default()
    };
    let mut dev = rig.device(&config);
    rig.bus
        .borrow_mut()
        .set_bus_timing(Some(timing.advancing()));
    let start = rig.clock.now_s();
    let mut read = 0;
    while rig.clock.now_s() < start + seconds {
        if dev.data_ready().unwrap() {
            dev.read_sample().unwrap();
            read += 1;
        }
    }
    (read, (seconds * 1125.0) as u64)
}

#[test]
fn sim_polled_reads_keep_up_with_1125_hz_only_at_400_khz() {
    let (read, produced) = polled_back_to_back(BusTiming::fast_mode(), 2.0);
    assert!(read.abs_diff(produced) <= 2, "{read} of {produced}");
    // At 100 kHz a poll (4 bytes) and a read (17) take about 2 ms: under 500 samples/s.
    let (read, produced) = polled_back_to_back(BusTiming::standard_mode(), 2.0);
    assert!(read < produced / 2, "{read} of {produced}");
}
