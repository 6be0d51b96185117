//! Each fault does what it says, when it is scheduled.

mod common;

use common::*;
use embedded_hal::i2c::{ErrorKind, I2c, NoAcknowledgeSource};
use host_sim::device::Event;
use host_sim::errors::SensorErrors;
use host_sim::faults::{Fault, FaultPlan, Trigger};

const NACK: ErrorKind = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);

fn who(h: &mut host_sim::device::SenseHat) -> Result<u8, ErrorKind> {
    let mut b = [0];
    h.write_read(ICM, &[WHO_AM_I], &mut b).map(|()| b[0])
}

#[test]
fn nack_burst_by_transaction_count() {
    let mut h = ideal();
    h.set_logging(true);
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(2),
        Fault::NackBurst { transactions: 3 },
    ));
    let got: Vec<_> = (0..7).map(|_| who(&mut h)).collect();
    assert_eq!(
        got,
        [
            Ok(0xEA),
            Ok(0xEA),
            Err(NACK),
            Err(NACK),
            Err(NACK),
            Ok(0xEA),
            Ok(0xEA)
        ]
    );
    assert!(h.log().iter().any(|e| matches!(
        e,
        Event::Fault {
            fault: Fault::NackBurst { .. },
            ..
        }
    )));
}

#[test]
fn transient_bus_errors_by_time() {
    let mut h = ideal();
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTimeNs(5_000_000),
        Fault::BusErrors { transactions: 2 },
    ));
    assert_eq!(who(&mut h), Ok(0xEA));
    sleep_ms(&h, 5);
    assert_eq!(who(&mut h), Err(ErrorKind::Bus));
    assert_eq!(who(&mut h), Err(ErrorKind::Bus));
    assert_eq!(who(&mut h), Ok(0xEA));
    // A failed write reaches nothing.
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(h.stats().transactions),
        Fault::BusErrors { transactions: 1 },
    ));
    assert_eq!(h.write(ICM, &[PWR_MGMT_1, 0x01]), Err(ErrorKind::Bus));
    assert_eq!(rd1(&mut h, PWR_MGMT_1), 0x41);
}

#[test]
fn stuck_data_registers_freeze_then_recover() {
    let mut h = hat("rotate-in-place", &SensorErrors::datasheet());
    wake(&mut h);
    sleep_ms(&h, 3000); // turning
    let t = h.clock().now_ns();
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTimeNs(t),
        Fault::StuckData {
            duration_ns: 500_000_000,
        },
    ));
    let a = rd(&mut h, ACCEL_XOUT_H, 14);
    for _ in 0..10 {
        sleep_ms(&h, 40);
        assert_eq!(rd(&mut h, ACCEL_XOUT_H, 14), a, "frozen");
        assert_eq!(rd1(&mut h, INT_STATUS_1), 1, "data-ready still ticks");
    }
    sleep_ms(&h, 200);
    assert_ne!(rd(&mut h, ACCEL_XOUT_H, 14), a, "moving again");
}

#[test]
fn device_reset_mid_run() {
    let mut h = ideal();
    wake(&mut h);
    start_fifo(&mut h, 0x1E);
    sleep_ms(&h, 20);
    assert!(fifo_count(&mut h) > 0);
    let now = h.clock().now_ns();
    h.set_faults(FaultPlan::new().with(Trigger::AtTimeNs(now + 1), Fault::DeviceReset));
    sleep_ms(&h, 1);
    assert_eq!(who(&mut h), Err(NACK), "restarting");
    sleep_ms(&h, 11);
    assert_eq!(who(&mut h), Ok(0xEA));
    assert_eq!(rd1(&mut h, PWR_MGMT_1), 0x41, "asleep again");
    assert_eq!(rd1(&mut h, USER_CTRL), 0x00);
    assert_eq!(fifo_count(&mut h), 0);
}

#[test]
fn fifo_overflow_on_demand() {
    let mut h = ideal();
    wake(&mut h);
    start_fifo(&mut h, 0x1E);
    let n = h.stats().transactions;
    h.set_faults(FaultPlan::new().with(Trigger::AtTransaction(n), Fault::FifoOverflow));
    let t0 = h.clock().now_ns();
    assert_eq!(fifo_count(&mut h), 512);
    assert!(
        h.clock().now_ns() - t0 > 42 * 4_444_444 / 5,
        "the host stalled"
    );
    assert_eq!(rd1(&mut h, INT_STATUS_2), 0x01);
}

#[test]
fn magnetometer_disappears_and_comes_back() {
    let mut h = ideal();
    wake(&mut h);
    start_mag(&mut h);
    sleep_ms(&h, 20);
    let before = rd(&mut h, EXT_SLV_SENS_DATA_00, 9);
    let _ = rd1(&mut h, I2C_MST_STATUS);
    let now = h.clock().now_ns();
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTimeNs(now),
        Fault::MagDisappears {
            duration_ns: Some(100_000_000),
        },
    ));
    let _ = rd1(&mut h, WHO_AM_I); // fires
    sleep_ms(&h, 50);
    assert_eq!(rd1(&mut h, I2C_MST_STATUS) & 0x01, 0x01, "SLV0 NACK");
    let during = rd(&mut h, EXT_SLV_SENS_DATA_00, 9);
    assert_eq!(&during[1..7], &before[1..7], "last field kept");
    // SLV4 to the AK09916 NACKs too.
    bank(&mut h, 3);
    h.write(ICM, &[I2C_SLV4_ADDR, 0x80 | AK, AK_WIA1, 0x80])
        .unwrap();
    bank(&mut h, 0);
    sleep_ms(&h, 2);
    assert_eq!(rd1(&mut h, I2C_MST_STATUS) & 0x50, 0x50);
    sleep_ms(&h, 100);
    let _ = rd1(&mut h, I2C_MST_STATUS);
    sleep_ms(&h, 5);
    assert_eq!(rd1(&mut h, I2C_MST_STATUS) & 0x01, 0, "back");
}

#[test]
fn bit_flips_in_read_data() {
    let mut h = ideal();
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(1),
        Fault::BitFlips { transactions: 4 },
    ));
    let _ = who(&mut h);
    for _ in 0..4 {
        let v = who(&mut h).unwrap();
        assert_eq!((v ^ 0xEA).count_ones(), 1, "{v:#x}");
    }
    assert_eq!(who(&mut h), Ok(0xEA));
}
