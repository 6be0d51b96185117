//! The bus-timing model: wire time per transaction, and which output data rates a bus
//! speed sustains when the FIFO is drained as fast as the wire allows.

mod common;

use common::*;
use embedded_hal::i2c::I2c;
use host_sim::bus_timing::BusTiming;
use host_sim::device::Event;

#[test]
fn wire_time_counts_bits_and_conditions() {
    let fm = BusTiming::fast_mode();
    // Write [reg, value]: START, address + 2 bytes = 27 clocks, STOP + bus free.
    assert_eq!(fm.wire_time_ns(&[2]), 600 + 27 * 2_500 + 600 + 1_300);
    // Standard mode, a 12-byte FIFO read: 2 segments, 1 + 1 and 1 + 12 bytes.
    let sm = BusTiming::standard_mode();
    assert_eq!(
        sm.register_read_ns(12),
        4_000 + 18 * 10_000 + 4_700 + 117 * 10_000 + 4_000 + 4_700
    );
    let with_host = BusTiming {
        host_overhead_ns: 50_000,
        ..fm
    };
    assert_eq!(with_host.wire_time_ns(&[2]), fm.wire_time_ns(&[2]) + 50_000);
}

#[test]
fn logged_transactions_carry_their_wire_time_and_advance_the_clock() {
    let mut h = ideal();
    h.set_logging(true);
    h.set_bus_timing(Some(BusTiming::fast_mode().advancing()));
    let t0 = h.clock().now_ns();
    let _ = rd(&mut h, WHO_AM_I, 1);
    let want = BusTiming::fast_mode().register_read_ns(1);
    assert_eq!(h.clock().now_ns() - t0, want);
    match h.transactions().last() {
        Some(Event::Transaction { wire_ns, .. }) => assert_eq!(*wire_ns, want),
        other => panic!("{other:?}"),
    }
    // A NACKed address costs only the address byte.
    assert!(h.write(0x69, &[0, 1, 2]).is_err());
    assert_eq!(
        h.clock().now_ns() - t0,
        want + BusTiming::fast_mode().wire_time_ns(&[0])
    );
}

/// Drains the FIFO as fast as the wire allows for `seconds` at `odr_div`, returning the
/// packets dropped (snapshot mode drops whole packets when full).
fn dropped(timing: BusTiming, div: u8, seconds: f64) -> u64 {
    let mut h = ideal();
    wake(&mut h);
    bank(&mut h, 2);
    wr(&mut h, GYRO_SMPLRT_DIV, div);
    h.write(ICM, &[ACCEL_SMPLRT_DIV_1, 0, div]).unwrap();
    wr(&mut h, FIFO_MODE, 0x01);
    start_fifo(&mut h, 0x1E);
    h.set_logging(false);
    h.set_bus_timing(Some(timing.advancing()));
    let end = h.clock().now_ns() + (seconds * 1e9) as u64;
    let mut buf = vec![0u8; 504];
    while h.clock().now_ns() < end {
        let n = fifo_count(&mut h) / 12 * 12;
        if n > 0 {
            h.write_read(ICM, &[FIFO_R_W], &mut buf[..n]).unwrap();
        }
    }
    h.fifo_samples().1
}

#[test]
fn which_odrs_each_bus_speed_sustains() {
    // 1125 Hz × 12 bytes needs > 121.5 kbit/s of payload: too much for 100 kHz.
    assert!(dropped(BusTiming::standard_mode(), 0, 2.0) > 0);
    assert_eq!(dropped(BusTiming::standard_mode(), 1, 2.0), 0); // 562.5 Hz
    assert_eq!(dropped(BusTiming::fast_mode(), 0, 2.0), 0); // 1125 Hz
    // With 2 ms of host overhead per transaction (a slow userspace loop) 400 kHz still keeps
    // up at 225 Hz, since each read takes many packets at once.
    let slow_host = BusTiming {
        host_overhead_ns: 2_000_000,
        ..BusTiming::fast_mode()
    };
    assert_eq!(dropped(slow_host, 4, 2.0), 0);
}
