//! The register model against the datasheet: transactions, banks, reset values, scale
//! factors, ODR, the FIFO and its packet layout, power, the auxiliary master and AK09916.

mod common;

use common::*;
use embedded_hal::i2c::{ErrorKind, I2c, NoAcknowledgeSource, Operation};
use host_sim::device::{Event, LoggedOp};
use host_sim::errors::{ClockError, SensorErrors};
use host_sim::motion::Trajectory;
use nalgebra::Vector3;

#[test]
fn reset_values_and_who_am_i() {
    let mut h = ideal();
    assert_eq!(rd1(&mut h, WHO_AM_I), 0xEA);
    assert_eq!(rd1(&mut h, PWR_MGMT_1), 0x41);
    assert_eq!(rd1(&mut h, LP_CONFIG), 0x40);
    assert_eq!(rd1(&mut h, PWR_MGMT_2), 0x00);
    assert_eq!(rd1(&mut h, USER_CTRL), 0x00);
    assert_eq!(rd1(&mut h, BANK_SEL), 0x00);
    bank(&mut h, 2);
    assert_eq!(rd(&mut h, GYRO_SMPLRT_DIV, 2), [0x00, 0x01]);
    assert_eq!(rd1(&mut h, ACCEL_CONFIG), 0x01);
    assert_eq!(rd1(&mut h, MOD_CTRL_USR), 0x03);
    assert_eq!(rd1(&mut h, BANK_SEL), 0x20);
    bank(&mut h, 1);
    assert_eq!(rd1(&mut h, TIMEBASE_CORRECTION_PLL), 0);
    bank(&mut h, 3);
    assert_eq!(rd(&mut h, 0x00, 0x18), vec![0; 0x18]);
}

/// A long run must not grow without bound: the detailed log is off unless asked for; the
/// counters are always kept.
#[test]
fn the_detailed_log_is_off_by_default_and_the_counters_are_kept() {
    let mut h = ideal();
    assert_eq!(rd1(&mut h, WHO_AM_I), 0xEA);
    assert!(h.log().is_empty(), "{:?}", h.log());
    assert_eq!(h.stats().transactions, 1);
    h.set_logging(true);
    assert_eq!(rd1(&mut h, WHO_AM_I), 0xEA);
    assert_eq!((h.transactions().count(), h.stats().transactions), (1, 2));
}

#[test]
fn wrong_address_is_not_acknowledged_and_logged() {
    let mut h = ideal();
    h.set_logging(true);
    let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    assert_eq!(h.write(0x69, &[0x00]), Err(nack));
    assert_eq!(h.write(0x29, &[0x0F]), Err(nack)); // nothing there
    // The AK09916 is not on the host bus unless in pass-through.
    assert_eq!(h.write(AK, &[0x00]), Err(nack));
    let last = h.transactions().last().unwrap().clone();
    assert_eq!(
        last,
        Event::Transaction {
            t_ns: 0,
            address: AK,
            ops: vec![LoggedOp::Write(vec![0x00])],
            result: Err(nack),
            wire_ns: 0
        }
    );
    assert_eq!(h.stats().errors, 3);
}

#[test]
fn auto_increment_repeated_start_and_merged_writes() {
    let mut h = ideal();
    bank(&mut h, 2);
    // One write of the register address then three data bytes auto-increments.
    h.write(ICM, &[XG_OFFS_USRH, 0x12, 0x34, 0x56]).unwrap();
    assert_eq!(rd(&mut h, XG_OFFS_USRH, 4), [0x12, 0x34, 0x56, 0x00]);
    // Adjacent writes are one segment: [reg] then [data] is the same as [reg, data].
    h.transaction(
        ICM,
        &mut [
            Operation::Write(&[XG_OFFS_USRH + 3]),
            Operation::Write(&[0x78, 0x9A]),
        ],
    )
    .unwrap();
    assert_eq!(
        rd(&mut h, XG_OFFS_USRH, 6),
        [0x12, 0x34, 0x56, 0x78, 0x9A, 0x00]
    );
    // A read without a register write continues from the pointer.
    let mut b = [0; 2];
    h.write(ICM, &[XG_OFFS_USRH + 1]).unwrap();
    h.read(ICM, &mut b).unwrap();
    assert_eq!(b, [0x34, 0x56]);
    h.read(ICM, &mut b).unwrap();
    assert_eq!(b, [0x78, 0x9A]);
    // Write, repeated start, read, repeated start, read: the reads continue.
    let (mut x, mut y) = ([0; 1], [0; 2]);
    h.transaction(
        ICM,
        &mut [
            Operation::Write(&[XG_OFFS_USRH]),
            Operation::Read(&mut x),
            Operation::Read(&mut y),
        ],
    )
    .unwrap();
    assert_eq!((x, y), ([0x12], [0x34, 0x56]));
    // Read-only registers ignore writes.
    bank(&mut h, 0);
    wr(&mut h, WHO_AM_I, 0x00);
    assert_eq!(rd1(&mut h, WHO_AM_I), 0xEA);
}

#[test]
fn bank_switches_are_tracked_and_logged() {
    let mut h = ideal();
    h.set_logging(true);
    bank(&mut h, 2);
    assert_eq!(h.bank(), 2);
    assert_eq!(rd1(&mut h, GYRO_CONFIG_1), 0x01);
    bank(&mut h, 0);
    assert_eq!(rd1(&mut h, GYRO_CONFIG_1), 0x00); // 0x01 in bank 0 is reserved
    let switches: Vec<_> = h
        .log()
        .iter()
        .filter_map(|e| match e {
            Event::BankSwitch { from, to, .. } => Some((*from, *to)),
            _ => None,
        })
        .collect();
    assert_eq!(switches, [(0, 2), (2, 0)]);
    assert_eq!(h.stats().bank_switches, 2);
}

#[test]
fn asleep_at_power_up_then_data_after_the_start_up_time() {
    let mut h = ideal();
    sleep_ms(&h, 100);
    assert_eq!(rd(&mut h, ACCEL_XOUT_H, 6), [0; 6], "asleep: no data");
    wr(&mut h, PWR_MGMT_1, 0x01);
    sleep_ms(&h, 30);
    assert_eq!(
        rd(&mut h, ACCEL_XOUT_H, 6),
        [0; 6],
        "gyro start-up is 35 ms"
    );
    sleep_ms(&h, 6);
    // Reset config: ±2 g → 16384 LSB/g.
    assert_eq!(i16s(&rd(&mut h, ACCEL_XOUT_H, 6)), [0, 0, 16384]);
    assert_eq!(rd1(&mut h, INT_STATUS_1), 0x01);
    assert_eq!(rd1(&mut h, INT_STATUS_1), 0x00, "cleared on read");
    assert_eq!(rd1(&mut h, DATA_RDY_STATUS) & 0x0F, 0x01);
    assert_ne!(rd1(&mut h, INT_STATUS) & 0x04, 0, "PLL ready");
    // Temperature at 25 °C: (25 − 21)·333.87 = 1335.48 → 1335.
    assert_eq!(i16s(&rd(&mut h, TEMP_OUT_H, 2)), [1335]);
    // Back to sleep: data stops.
    wr(&mut h, PWR_MGMT_1, 0x41);
    assert!(!h.sensor().running());
}

#[test]
fn scale_factors_match_the_datasheet() {
    // Turning about z at a constant 100 °/s in the middle of the run, lying flat.
    let t = Trajectory::builder()
        .hold(0.5)
        .rotate_at(
            Vector3::z(),
            20f64.to_radians() * 100.0,
            100f64.to_radians(),
            0.2,
        )
        .build();
    let mut h = host_sim::device::SenseHat::new(t, &SensorErrors::ideal(), 1);
    wake(&mut h);
    sleep_ms(&h, 3000);
    for fs in 0..4u8 {
        bank(&mut h, 2);
        wr(&mut h, GYRO_CONFIG_1, (fs << 1) | 1);
        wr(&mut h, ACCEL_CONFIG, (fs << 1) | 1);
        bank(&mut h, 0);
        sleep_ms(&h, 50);
        let b = rd(&mut h, ACCEL_XOUT_H, 12);
        let v = i16s(&b);
        let accel_lsb_g = [16384.0, 8192.0, 4096.0, 2048.0][usize::from(fs)];
        let gyro_lsb_dps = [131.0, 65.5, 32.8, 16.4][usize::from(fs)];
        assert_eq!(f64::from(v[2]), accel_lsb_g, "accel FS {fs}");
        assert_eq!(
            f64::from(v[5]),
            (100.0f64 * gyro_lsb_dps).round(),
            "gyro FS {fs}"
        );
        assert_eq!(&v[3..5], [0, 0]);
    }
}

#[test]
fn odr_follows_the_divider_formula_and_the_clock_error() {
    for (div, clock) in [(0u8, 0.0), (4, 0.0), (10, 0.0), (4, 0.02)] {
        let errors = SensorErrors {
            clock: ClockError::Fixed(clock),
            ..SensorErrors::ideal()
        };
        let mut h = hat("stationary", &errors);
        wake(&mut h);
        bank(&mut h, 2);
        wr(&mut h, GYRO_SMPLRT_DIV, div);
        h.write(ICM, &[ACCEL_SMPLRT_DIV_1, 0, div]).unwrap();
        start_fifo(&mut h, 0x1E);
        sleep_ms(&h, 100);
        h.catch_up();
        let (n, _) = h.fifo_samples();
        let want = 0.1 * 1125.0 / (1.0 + f64::from(div)) * (1.0 + clock);
        assert!(
            (n as f64 - want).abs() <= 1.0,
            "div {div}: {n} samples in 100 ms, want {want}"
        );
        assert_eq!(fifo_count(&mut h), (12 * n as usize).min(512));
        bank(&mut h, 1);
        let tbc = rd1(&mut h, TIMEBASE_CORRECTION_PLL) as i8;
        assert_eq!(f64::from(tbc), (clock / 0.00079).round());
    }
}

#[test]
fn fifo_packet_layout_is_accel_gyro_temp_then_slave_bytes() {
    let mut h = ideal();
    wake(&mut h);
    start_mag(&mut h);
    sleep_ms(&h, 30);
    wr(&mut h, FIFO_EN_1, 0x01); // SLV0
    start_fifo(&mut h, 0x1F); // accel, gyro x/y/z, temp
    sleep_ms(&h, 20);
    let n = fifo_count(&mut h);
    assert_eq!(n % 23, 0, "{n}");
    let p = rd(&mut h, FIFO_R_W, 23);
    // Accel (big-endian) 0, 0, +1 g at ±2 g; gyro 0; temp 1335.
    assert_eq!(
        &p[..14],
        [0, 0, 0, 0, 0x40, 0, 0, 0, 0, 0, 0, 0, 0x05, 0x37]
    );
    // Then EXT_SLV_SENS_DATA_00..08, the AK09916's ST1, HX..HZ (little-endian), TMPS, ST2.
    let ext = rd(&mut h, EXT_SLV_SENS_DATA_00, 9);
    assert_eq!(&p[14..], &ext[..]);
    let field = SensorErrors::ideal().earth_field.enu_ut;
    let hx = i16::from_le_bytes([ext[1], ext[2]]);
    let hy = i16::from_le_bytes([ext[3], ext[4]]);
    let hz = i16::from_le_bytes([ext[5], ext[6]]);
    // Flat: body = ENU; AK axes are (x, −y, −z) of the body frame; 0.15 µT/LSB.
    assert_eq!(hx, (field[0] / 0.15).round() as i16);
    assert_eq!(hy, (-field[1] / 0.15).round() as i16);
    assert_eq!(hz, (-field[2] / 0.15).round() as i16);
    assert_eq!(ext[8] & 0x08, 0, "no HOFL");
    // The FIFO_R_W burst did not move the pointer: 23 more bytes come from the FIFO.
    assert_eq!(fifo_count(&mut h), n - 23);
}

fn fifo_count_after(h: &mut host_sim::device::SenseHat, hi: u8) -> usize {
    sleep_ms(h, 10); // more packets arrive
    let lo = rd1(h, 0x71);
    usize::from(u16::from_be_bytes([hi & 0x1F, lo]))
}

#[test]
fn fifo_count_is_latched_by_the_high_byte() {
    let mut h = ideal();
    wake(&mut h);
    start_fifo(&mut h, 0x1E);
    sleep_ms(&h, 20);
    let hi = rd1(&mut h, FIFO_COUNTH);
    let latched = fifo_count_after(&mut h, hi);
    assert_eq!(latched % 12, 0);
    // Count just after a fresh burst read is larger: the latch held the old value.
    assert!(fifo_count(&mut h) > latched);
}

#[test]
fn fifo_overflow_stream_overwrites_oldest_snapshot_drops_newest() {
    // Stream (FIFO_MODE = 0): the count stays at 512 and the oldest bytes go.
    let mut h = ideal();
    wake(&mut h);
    start_fifo(&mut h, 0x1E);
    sleep_ms(&h, 500); // 112 packets ≫ 42
    assert_eq!(fifo_count(&mut h), 512);
    assert_eq!(rd1(&mut h, INT_STATUS_2), 0x01);
    assert_eq!(rd1(&mut h, INT_STATUS_2), 0x00, "cleared on read");
    // 512 is not a multiple of 12: the oldest bytes were overwritten one by one, so the
    // stored data starts inside a packet.
    let (pushed, _) = h.fifo_samples();
    let offset = (12 * pushed as usize - 512) % 12;
    assert_ne!(offset, 0);
    let packet = [0, 0, 0, 0, 0x40, 0, 0, 0, 0, 0, 0, 0];
    let want: Vec<u8> = (0..12).map(|i| packet[(offset + i) % 12]).collect();
    assert_eq!(rd(&mut h, FIFO_R_W, 12), want);
    // Snapshot (FIFO_MODE = 1): 42 whole packets stay, later ones are dropped.
    let mut h = ideal();
    wake(&mut h);
    wr(&mut h, FIFO_MODE, 0x01);
    start_fifo(&mut h, 0x1E);
    sleep_ms(&h, 500);
    assert_eq!(fifo_count(&mut h), 504);
    assert_eq!(rd1(&mut h, INT_STATUS_2), 0x01);
    assert_eq!(
        rd(&mut h, FIFO_R_W, 12),
        [0, 0, 0, 0, 0x40, 0, 0, 0, 0, 0, 0, 0]
    );
    let (samples, dropped) = h.fifo_samples();
    assert_eq!(samples - dropped, 42);
    // FIFO_RST held: size 0.
    wr(&mut h, FIFO_RST, 0x1F);
    sleep_ms(&h, 50);
    assert_eq!(fifo_count(&mut h), 0);
}

#[test]
fn device_reset_restores_registers_and_nacks_during_start_up() {
    let mut h = ideal();
    h.set_logging(true);
    wake(&mut h);
    bank(&mut h, 2);
    wr(&mut h, GYRO_CONFIG_1, 0x0B);
    bank(&mut h, 0);
    wr(&mut h, PWR_MGMT_1, 0x80);
    let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    assert_eq!(h.write(ICM, &[WHO_AM_I]), Err(nack));
    sleep_ms(&h, 11);
    assert_eq!(rd1(&mut h, PWR_MGMT_1), 0x41);
    assert_eq!(h.bank(), 0);
    bank(&mut h, 2);
    assert_eq!(rd1(&mut h, GYRO_CONFIG_1), 0x01);
    assert!(h.log().iter().any(|e| matches!(e, Event::Reset { .. })));
}

#[test]
fn lp_en_blocks_writes_but_not_power_registers() {
    let mut h = ideal();
    wr(&mut h, PWR_MGMT_1, 0x21); // LP_EN, awake
    bank(&mut h, 2);
    wr(&mut h, GYRO_CONFIG_1, 0x0B);
    assert_eq!(rd1(&mut h, GYRO_CONFIG_1), 0x01, "blocked");
    bank(&mut h, 0);
    wr(&mut h, PWR_MGMT_1, 0x01);
    bank(&mut h, 2);
    wr(&mut h, GYRO_CONFIG_1, 0x0B);
    assert_eq!(rd1(&mut h, GYRO_CONFIG_1), 0x0B);
}

#[test]
fn offsets_are_added_to_the_output() {
    let mut h = ideal();
    wake(&mut h);
    bank(&mut h, 2);
    // Gyro ±250 °/s (reset): 1 offset LSB = 1/32.768 °/s = 4 counts at 131 LSB/°/s.
    h.write(ICM, &[XG_OFFS_USRH, 0x00, 0x0A]).unwrap();
    bank(&mut h, 1);
    let trim = rd(&mut h, XA_OFFS_H, 2);
    let t = i16::from_be_bytes([trim[0], trim[1]]) >> 1;
    // +16 offset LSB on accel x = 16/1024 g = 256 counts at ±2 g; L bit 0 kept.
    let v = (((t + 16) << 1) as u16).to_be_bytes();
    h.write(ICM, &[XA_OFFS_H, v[0], v[1] | (trim[1] & 1)])
        .unwrap();
    bank(&mut h, 0);
    sleep_ms(&h, 10);
    let d = i16s(&rd(&mut h, ACCEL_XOUT_H, 12));
    assert_eq!(d[0], 256);
    assert_eq!(d[3], (10.0f64 * 131.0 / 32.768).round() as i16);
}

#[test]
fn aux_master_slv4_and_slv0_reach_the_ak09916() {
    let mut h = ideal();
    wake(&mut h);
    wr(&mut h, USER_CTRL, 0x20);
    bank(&mut h, 3);
    // SLV4 read WIA1.
    h.write(ICM, &[I2C_SLV4_ADDR, 0x80 | AK, AK_WIA1, 0x80])
        .unwrap();
    bank(&mut h, 0);
    sleep_ms(&h, 5);
    assert_eq!(rd1(&mut h, I2C_MST_STATUS), 0x40);
    bank(&mut h, 3);
    assert_eq!(rd1(&mut h, I2C_SLV4_DI), 0x48);
    assert_eq!(rd1(&mut h, I2C_SLV4_ADDR + 2) & 0x80, 0, "EN self-clears");
    // A slave that is not there NACKs.
    h.write(ICM, &[I2C_SLV4_ADDR, 0x80 | 0x0D, AK_WIA1, 0x80])
        .unwrap();
    bank(&mut h, 0);
    sleep_ms(&h, 5);
    assert_eq!(rd1(&mut h, I2C_MST_STATUS), 0x50);
    start_mag(&mut h);
    // SLV0 reads ST1..ST2 every sample (1125 Hz here), so the copy of ST1 shows DRDY only
    // on the first sample after each 100 Hz measurement: about 1 in 11.
    let mut ready = 0;
    let mut ext = vec![];
    for _ in 0..200 {
        sleep_ms(&h, 1);
        ext = rd(&mut h, EXT_SLV_SENS_DATA_00, 9);
        ready += usize::from(ext[0] & 0x01);
    }
    assert_ne!(i16::from_le_bytes([ext[3], ext[4]]), 0, "field read");
    assert!((12..=25).contains(&ready), "{ready}");
    let m0 = h.mag_measurements();
    sleep_ms(&h, 1000);
    h.catch_up();
    assert!((h.mag_measurements() - m0).abs_diff(100) <= 1);
}

#[test]
fn ak09916_in_pass_through() {
    let mut h = ideal();
    wake(&mut h);
    wr(&mut h, INT_PIN_CFG, 0x02); // BYPASS_EN, master off
    let mut id = [0; 2];
    h.write_read(AK, &[AK_WIA1], &mut id).unwrap();
    assert_eq!(id, [0x48, 0x09]);
    h.write(AK, &[AK_CNTL2, 0x01]).unwrap(); // single measurement
    let mut st = [0; 9];
    h.write_read(AK, &[AK_ST1], &mut st).unwrap();
    assert_eq!(st[0] & 1, 0, "not ready yet");
    sleep_ms(&h, 9);
    h.write_read(AK, &[AK_ST1], &mut st).unwrap();
    assert_eq!(st[0] & 1, 1);
    let mut mode = [0];
    h.write_read(AK, &[AK_CNTL2], &mut mode).unwrap();
    assert_eq!(mode, [0], "back to power-down");
    // Auto-increment jumps 0x03 → 0x10 and wraps 0x18 → 0x00.
    let mut b = [0; 6];
    h.write_read(AK, &[0x02], &mut b).unwrap();
    assert_eq!(b[..2], [0, 0]);
    h.write_read(AK, &[AK_ST2], &mut b[..3]).unwrap();
    assert_eq!(b[1..3], [0x48, 0x09]);
    // DOR: a continuous measurement completes over unread data.
    h.write(AK, &[AK_CNTL2, 0x08]).unwrap();
    sleep_ms(&h, 25);
    h.write_read(AK, &[AK_ST1], &mut b[..1]).unwrap();
    assert_eq!(b[0], 0x03, "DRDY | DOR");
}

#[test]
fn ak09916_flags_magnetic_overflow() {
    // |X| + |Y| + |Z| > 4912 µT sets HOFL in ST2.
    let mut errors = SensorErrors::ideal();
    errors.earth_field.enu_ut = [3000.0, 3000.0, 0.0];
    let mut h = hat("stationary", &errors);
    wake(&mut h);
    wr(&mut h, INT_PIN_CFG, 0x02);
    h.write(AK, &[AK_CNTL2, 0x01]).unwrap();
    sleep_ms(&h, 9);
    let mut st = [0; 9];
    h.write_read(AK, &[AK_ST1], &mut st).unwrap();
    assert_eq!(st[8] & 0x08, 0x08, "HOFL");
    assert_eq!(i16::from_le_bytes([st[1], st[2]]), 20000, "3000 µT / 0.15");
}

#[test]
fn real_time_clock_paces_the_chip() {
    use host_sim::clock::SimClock;
    use host_sim::device::SenseHat;
    use std::time::{Duration, Instant};
    // At 100× real time the chip samples as the clock goes, with nothing driving it: wait
    // until the clock has passed 4 simulated seconds since the FIFO started (a few tens of
    // ms; the limit only guards against a clock that stands still), then count.
    let s =
        host_sim::scenario::build("stationary", &host_sim::scenario::Options::default()).unwrap();
    let clock = SimClock::real_time(100.0);
    let mut h = SenseHat::with_clock(s.trajectory, &SensorErrors::ideal(), 1, clock.clone());
    let before_s = clock.now_s();
    wr(&mut h, PWR_MGMT_1, 0x01);
    start_fifo(&mut h, 0x1E);
    let started_s = clock.now_s();
    let give_up = Instant::now() + Duration::from_secs(60);
    while clock.now_s() < started_s + 4.0 {
        assert!(Instant::now() < give_up, "the real-time clock stands still");
        std::thread::sleep(Duration::from_millis(1));
    }
    h.catch_up();
    let after_s = clock.now_s();
    // At least (4 s − start-up) · 1125 Hz (the reset rate) were taken, and no more than the
    // clock allows; the FIFO holds 512 B.
    let taken = h.fifo_samples().0;
    assert!(taken >= 4400, "{:?}", h.fifo_samples());
    assert!(
        taken as f64 <= (after_s - before_s) * 1125.0 + 1.0,
        "{taken} samples in {} s",
        after_s - before_s
    );
    assert_eq!(fifo_count(&mut h), 512);
}
