//! The FIFO: enabling, counting, burst reads of whole packets, decoding, overflow, resync.

mod common;
use common::*;

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cTrans};
use imu_driver::{
    Config, ConfigError, Error, FifoContents, Icm20948, MagMode, Sample, SamplesLost,
};

/// `enable_fifo` for accel + gyro with the magnetometer master on (`USER_CTRL.I2C_MST_EN`).
fn enable_default() -> Vec<I2cTrans> {
    vec![
        wr(B0::FIFO_EN_2, &[0x1E]), // ACCEL_FIFO_EN | GYRO_{X,Y,Z}_FIFO_EN
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]), // FIFO_EN | I2C_MST_EN
    ]
}

fn count(n: u16) -> I2cTrans {
    rd(B0::FIFO_COUNTH, &n.to_be_bytes())
}

/// `n` accel+gyro packets whose words count up from `first`.
fn packets(first: i16, n: usize) -> Vec<u8> {
    let words: Vec<i16> = (0..n * 6).map(|i| first.wrapping_add(i as i16)).collect();
    be_words(&words)
}

fn fifo_device() -> (Icm20948<I2cMock>, I2cMock) {
    let (mut dev, mut i2c) = default_device();
    i2c.update_expectations(&enable_default());
    dev.enable_fifo().unwrap();
    i2c.update_expectations(&[]);
    (dev, i2c)
}

#[test]
fn enable_selects_the_contents_resets_and_starts() {
    let (dev, _) = fifo_device();
    destroy_i2c(dev);
}

#[test]
fn enabling_again_restarts_the_capture_and_keeps_the_fifo_on() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)),
        // The contents are already selected: only the reset and the enable again.
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]), // FIFO_EN still set, not toggled off
        count(12),
        rd(B0::FIFO_R_W, &packets(0, 1)),
    ]);
    let mut buf = [0; 512];
    dev.read_fifo(&mut buf, None).unwrap();
    dev.enable_fifo().unwrap();
    assert_eq!(dev.read_fifo(&mut buf, None).unwrap().first_index, 0);
    destroy_i2c(dev);
}

#[test]
fn temperature_and_magnetometer_make_23_byte_packets() {
    let config = Config {
        fifo: Some(FifoContents {
            temperature: true,
            magnetometer: true,
        }),
        ..Config::default()
    };
    let (mut dev, mut i2c) = initialized(&config, &default_init(0));
    let mut packet = be_words(&[1, 2, 3, 4, 5, 6, 333]);
    packet.extend(mag_bytes(0x01, [7, 8, 9], 0));
    assert_eq!(packet.len(), 23);
    let mut two = packet.clone();
    two.extend(&packet);
    i2c.update_expectations(&[
        wr(B0::FIFO_EN_1, &[0x01]), // SLV_0_FIFO_EN
        wr(B0::FIFO_EN_2, &[0x1F]), // + TEMP_FIFO_EN
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]),
        count(46 + 5),
        count(46 + 5), // not whole packets: read again
        rd(B0::FIFO_R_W, &two),
    ]);
    dev.enable_fifo().unwrap();
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 8];
    let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!((read.packets, read.bytes), (2, 46));
    let s = out[1];
    assert_eq!(s.index, 1);
    assert_eq!(s.accel_raw, [1, 2, 3]);
    assert_eq!(s.gyro_raw, [4, 5, 6]);
    assert_eq!(s.temp_raw, Some(333));
    assert_eq!(s.mag.unwrap().raw, [7, 8, 9]);
    destroy_i2c(dev);
}

#[test]
fn whole_packets_are_read_in_one_burst_and_a_partial_one_is_left() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        // A count that is not whole packets is read again (a flipped bit never changes it
        // by whole packets); a packet being written is such a count too.
        count(3 * 12 + 7),
        count(3 * 12 + 8),
        rd(B0::FIFO_R_W, &packets(0, 3)),
        count(2 * 12 + 7),
        count(2 * 12 + 7),
        rd(B0::FIFO_R_W, &packets(100, 2)),
        count(5),
        count(5),
    ]);
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 42];
    let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!(
        (read.packets, read.first_index, read.overflow),
        (3, 0, false)
    );
    assert_eq!(out[2].accel_raw, [12, 13, 14]);
    assert_eq!(out[2].index, 2);
    let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!((read.packets, read.first_index), (2, 3));
    assert_eq!(out[0].accel_raw, [100, 101, 102]);
    assert_eq!(out[1].index, 4);
    // Less than a packet: no data transaction at all.
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.packets, read.first_index), (0, 5));
    destroy_i2c(dev);
}

#[test]
fn a_short_maximum_burst_splits_the_read_into_whole_packets() {
    let (mut dev, mut i2c) = fifo_device();
    assert_eq!(dev.max_burst_len(), usize::MAX); // no limit by default
    dev.set_max_burst_len(32); // SMBus block limit: 2 packets per burst
    assert_eq!(dev.max_burst_len(), 32);
    let data = packets(0, 5);
    i2c.update_expectations(&[
        count(60),
        rd(B0::FIFO_R_W, &data[..24]),
        rd(B0::FIFO_R_W, &data[24..48]),
        rd(B0::FIFO_R_W, &data[48..]),
    ]);
    let mut buf = [0; 512];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!(read.bytes, 60);
    assert_eq!(&buf[..60], &data[..]);
    // One packet per burst is still enough.
    dev.set_max_burst_len(12);
    i2c.update_expectations(&[
        count(24),
        rd(B0::FIFO_R_W, &data[..12]),
        rd(B0::FIFO_R_W, &data[12..24]),
    ]);
    assert_eq!(dev.read_fifo(&mut buf, None).unwrap().packets, 2);
    dev.set_max_burst_len(8);
    assert_eq!(
        dev.read_fifo(&mut buf, None),
        Err(Error::InvalidConfig(ConfigError::BurstTooShort(12)))
    );
    destroy_i2c(dev);
}

#[test]
fn a_small_buffer_leaves_packets_pending_without_loss() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(60),
        rd(B0::FIFO_R_W, &packets(0, 2)),
        count(36),
        rd(B0::FIFO_R_W, &packets(12, 2)),
    ]);
    let mut buf = [0; 24];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.packets, read.pending_packets), (2, 3));
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!(
        (read.packets, read.first_index, read.pending_packets),
        (2, 2, 1)
    );
    destroy_i2c(dev);
}

#[test]
fn a_full_fifo_without_the_overflow_flag_is_not_an_overflow() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(504), // 42 packets: no room for another, so the flag is checked
        rd(B0::INT_STATUS_2, &[0x00]),
        rd(B0::FIFO_R_W, &packets(0, 42)),
    ]);
    let mut buf = [0; 512];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!(
        (read.packets, read.overflow, read.lost_samples),
        (42, false, 0)
    );
    read.check().unwrap();
    destroy_i2c(dev);
}

#[test]
fn room_for_exactly_one_more_packet_is_not_checked_for_overflow() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(500), // 41 packets and 8 bytes: 12 bytes free
        count(500),
        rd(B0::FIFO_R_W, &packets(0, 41)),
    ]);
    let mut buf = [0; 512];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.packets, read.overflow), (41, false));
    destroy_i2c(dev);
}

#[test]
fn overflow_delivers_the_stored_packets_resets_and_counts_the_loss() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(512), // 42 packets and 8 bytes of a partial one
        count(512),
        rd(B0::INT_STATUS_2, &[0x01]),
        rd(B0::FIFO_R_W, &packets(0, 42)),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        count(24),
        rd(B0::FIFO_R_W, &packets(500, 2)),
    ]);
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 42];
    // 0.3 s since the last read at 225 Hz: 67.5 → 68 samples produced, 42 delivered.
    let read = dev
        .read_fifo_samples(&mut buf, &mut out, Some(0.3))
        .unwrap();
    assert_eq!((read.packets, read.first_index), (42, 0));
    assert!(read.overflow);
    assert_eq!(read.lost_samples, 26);
    assert_eq!(
        read.check(),
        Err(SamplesLost {
            lost_samples: 26,
            resynchronised: false
        })
    );
    assert_eq!(out[41].accel_raw, [246, 247, 248]);
    // After the reset the FIFO restarts on a packet boundary; indices skip the lost ones.
    let read = dev
        .read_fifo_samples(&mut buf, &mut out, Some(0.01))
        .unwrap();
    assert_eq!(
        (read.packets, read.first_index, read.overflow),
        (2, 68, false)
    );
    assert_eq!(out[0].accel_raw, [500, 501, 502]);
    assert_eq!(out[0].index, 68);
    destroy_i2c(dev);
}

#[test]
fn overflow_without_a_time_reports_a_lower_bound() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(512),
        count(512),
        rd(B0::INT_STATUS_2, &[0x01]),
        rd(B0::FIFO_R_W, &packets(0, 10)),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
    ]);
    // Room for 10 packets only: 32 whole ones are discarded by the reset, plus at least
    // the one the full FIFO refused.
    let mut buf = [0; 120];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!(
        (read.packets, read.overflow, read.lost_samples),
        (10, true, 33)
    );
    destroy_i2c(dev);
}

#[test]
fn a_count_with_a_flipped_bit_is_read_again_and_no_packet_read_past_the_end() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(0x18 ^ 0x20), // 56: bit 5 flipped on the wire, plausible by size and time
        count(24),          // read again: the smaller is believed
        rd(B0::FIFO_R_W, &packets(0, 2)),
    ]);
    let mut buf = [0; 512];
    // 20 ms at 225 Hz: 4.5 samples, so 4 packets would pass the clock check.
    let read = dev.read_fifo(&mut buf, Some(0.02)).unwrap();
    assert_eq!((read.packets, read.pending_packets), (2, 0));
    destroy_i2c(dev);
}

#[test]
fn the_count_is_13_bits_and_an_impossible_count_is_read_again() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        rd(B0::FIFO_COUNTH, &[0xE0, 0x18]), // reserved bits set: 24 bytes
        rd(B0::FIFO_COUNTH, &[0xFF, 0xFF]), // 8191: more than the FIFO can hold
        rd(B0::FIFO_COUNTH, &[0x00, 0x18]), // read again: 24
        rd(B0::FIFO_R_W, &packets(0, 2)),
        // Twice impossible: taken as a full FIFO.
        rd(B0::FIFO_COUNTH, &[0x1F, 0xFF]),
        rd(B0::FIFO_COUNTH, &[0x1F, 0xFF]),
        rd(B0::INT_STATUS_2, &[0x00]),
        rd(B0::FIFO_R_W, &packets(0, 2)),
        // Whole packets, but more than the FIFO holds: read again too.
        count(43 * 12),
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)),
    ]);
    assert_eq!(dev.fifo_count().unwrap(), 24);
    let mut buf = [0; 24];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!(read.packets, 2);
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.packets, read.pending_packets), (2, 40));
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.packets, read.pending_packets), (2, 0));
    destroy_i2c(dev);
}

#[test]
fn a_count_the_clock_cannot_have_produced_is_read_again() {
    let (mut dev, mut i2c) = fifo_device();
    // 20 ms at 225 Hz: 4.5 samples. A flipped bit 8 says 24 + 256 bytes (23 packets).
    i2c.update_expectations(&[count(24 + 256), count(24), rd(B0::FIFO_R_W, &packets(0, 2))]);
    let mut buf = [0; 512];
    let read = dev.read_fifo(&mut buf, Some(0.02)).unwrap();
    assert_eq!((read.packets, read.overflow), (2, false));
    // Twice not whole packets and more than the clock produced: both reads may be
    // corrupted, so no more than the 4 packets produced (4.4999 in f32), without the margin.
    i2c.update_expectations(&[
        count(6 * 12 + 1),
        count(6 * 12 + 1),
        rd(B0::FIFO_R_W, &packets(0, 4)),
    ]);
    let read = dev.read_fifo(&mut buf, Some(0.02)).unwrap();
    assert_eq!((read.packets, read.pending_packets), (4, 0));
    destroy_i2c(dev);
}

#[test]
fn the_clock_check_allows_one_packet_and_a_sixteenth_more() {
    let (mut dev, mut i2c) = fifo_device();
    // 0.1 s at 225 Hz: 22.5 → 23 samples, so up to 23 + 1 + 23 / 16 = 25 packets are
    // believed at once; 26 are read again and no more than 25 read.
    i2c.update_expectations(&[
        count(25 * 12),
        rd(B0::FIFO_R_W, &packets(0, 25)),
        count(26 * 12),
        count(26 * 12),
        rd(B0::FIFO_R_W, &packets(0, 25)),
    ]);
    let mut buf = [0; 512];
    assert_eq!(dev.read_fifo(&mut buf, Some(0.1)).unwrap().packets, 25);
    let read = dev.read_fifo(&mut buf, Some(0.1)).unwrap();
    assert_eq!((read.packets, read.first_index), (25, 25));
    destroy_i2c(dev);
}

#[test]
fn a_failed_burst_resets_the_fifo_before_the_next_read_and_counts_what_it_held() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)).with_error(ErrorKind::Other),
        // The next read: the FIFO may have lost bytes unseen, so it is reset first.
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        count(12),
        rd(B0::FIFO_R_W, &packets(100, 1)),
    ]);
    let mut buf = [0; 512];
    assert_eq!(
        dev.read_fifo(&mut buf, Some(0.1)),
        Err(Error::I2c(ErrorKind::Other))
    );
    // 0.1 s + 0.02 s since the last good read at 225 Hz: 27 samples.
    let read = dev.read_fifo(&mut buf, Some(0.02)).unwrap();
    assert!(read.resynchronised && !read.overflow);
    assert_eq!(
        (read.packets, read.lost_samples, read.first_index),
        (0, 27, 27)
    );
    // Samples were lost before `first_index`: `check` says so, as for an overflow.
    let lost = read.check().unwrap_err();
    assert_eq!(
        lost,
        SamplesLost {
            lost_samples: 27,
            resynchronised: true
        }
    );
    assert!(
        lost.to_string().contains("reset: about 27 samples lost"),
        "{lost}"
    );
    let read = dev.read_fifo(&mut buf, Some(0.005)).unwrap();
    assert!(!read.resynchronised);
    assert_eq!((read.packets, read.first_index), (1, 27));
    destroy_i2c(dev);
}

#[test]
fn a_time_that_is_not_finite_and_positive_is_ignored() {
    let (mut dev, mut i2c) = fifo_device();
    let mut buf = [0; 512];
    for t in [0.0, -0.0, f32::NAN, -1.0, f32::INFINITY] {
        // As without a time: both packets in one burst, the count believed at once (a time
        // of 0 would allow no more than 1 packet).
        i2c.update_expectations(&[count(24), rd(B0::FIFO_R_W, &packets(0, 2))]);
        assert_eq!(dev.read_fifo(&mut buf, Some(t)).unwrap().packets, 2, "{t}");
    }
    // Nor does such a time of a failed read count towards the next estimate.
    i2c.update_expectations(&[
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)).with_error(ErrorKind::Other),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
    ]);
    assert!(dev.read_fifo(&mut buf, Some(-0.1)).is_err());
    // 0.12 s at 225 Hz: 27 samples.
    let read = dev.read_fifo(&mut buf, Some(0.12)).unwrap();
    assert_eq!((read.resynchronised, read.lost_samples), (true, 27));
    destroy_i2c(dev);
}

#[test]
fn a_burst_the_chip_never_acknowledged_keeps_the_fifo_and_the_index() {
    let nack = ErrorKind::NoAcknowledge(embedded_hal::i2c::NoAcknowledgeSource::Address);
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)).with_error(nack),
        count(24),
        rd(B0::FIFO_R_W, &packets(0, 2)),
    ]);
    let mut buf = [0; 512];
    assert_eq!(dev.read_fifo(&mut buf, None), Err(Error::I2c(nack)));
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert_eq!((read.first_index, read.resynchronised), (0, false));
    destroy_i2c(dev);
}

#[test]
fn misuse_is_an_error_without_io() {
    let (mut dev, _i2c) = default_device();
    let mut buf = [0; 512];
    assert_eq!(
        dev.read_fifo(&mut buf, None),
        Err(Error::InvalidConfig(ConfigError::FifoDisabled))
    );
    destroy_i2c(dev);

    let (mut dev, mut i2c) = fifo_device();
    assert_eq!(
        dev.read_fifo(&mut buf[..11], None),
        Err(Error::InvalidConfig(ConfigError::BufferTooSmall(12)))
    );
    // Exactly one packet fits.
    i2c.update_expectations(&[count(24), rd(B0::FIFO_R_W, &packets(0, 1))]);
    let read = dev.read_fifo(&mut buf[..12], None).unwrap();
    assert_eq!((read.packets, read.pending_packets), (1, 1));
    destroy_i2c(dev);

    let config = Config {
        fifo: None,
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    let mut seq = reset_and_wake();
    seq.extend(rates(true, 4, 0x1B, 4, 0x1B));
    seq.extend([bank(1), rd(B1::TIMEBASE_CORRECTION_PLL, &[0])]);
    let (mut dev, _i2c) = initialized(&config, &seq);
    assert_eq!(
        dev.enable_fifo(),
        Err(Error::InvalidConfig(ConfigError::FifoDisabled))
    );
    destroy_i2c(dev);
}

#[test]
fn reset_restarts_the_indices_and_disable_stops_the_fifo() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(12),
        rd(B0::FIFO_R_W, &packets(0, 1)),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        count(12),
        rd(B0::FIFO_R_W, &packets(0, 1)),
        wr(B0::USER_CTRL, &[0x20]),
        wr(B0::FIFO_EN_2, &[0x00]),
    ]);
    let mut buf = [0; 512];
    dev.read_fifo(&mut buf, None).unwrap();
    dev.reset_fifo().unwrap();
    assert_eq!(dev.read_fifo(&mut buf, None).unwrap().first_index, 0);
    dev.disable_fifo().unwrap();
    assert!(dev.read_fifo(&mut buf, None).is_err());
    destroy_i2c(dev);
}

#[test]
fn a_range_change_empties_the_fifo_of_old_scale_packets() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(12),
        rd(B0::FIFO_R_W, &packets(0, 1)),
        bank(2),
        wr(B2::ACCEL_CONFIG, &[0x1F]), // ±16 g
        bank(0),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        count(12),
        rd(B0::FIFO_R_W, &be_words(&[2048, 0, 0, 0, 0, 0])),
    ]);
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 4];
    dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    dev.set_accel_range(
        &mut embedded_hal_mock::eh1::delay::NoopDelay::new(),
        imu_driver::AccelRange::G16,
    )
    .unwrap();
    let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!(read.first_index, 0);
    assert!((out[0].accel_mps2[0] - 9.80665).abs() < 1e-4);
    destroy_i2c(dev);
}

#[test]
fn a_full_fifo_short_of_what_the_clock_produced_is_an_overflow_even_without_the_flag() {
    let (mut dev, mut i2c) = fifo_device();
    i2c.update_expectations(&[
        count(504),
        rd(B0::INT_STATUS_2, &[0x00]),
        rd(B0::FIFO_R_W, &packets(0, 42)),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        // Full again, and the 0.19 s since the last read produced 43 samples (42.75):
        // within rounding of the 42 stored, so not an overflow.
        count(504),
        rd(B0::INT_STATUS_2, &[0x00]),
        rd(B0::FIFO_R_W, &packets(0, 42)),
    ]);
    let mut buf = [0; 512];
    // 0.5 s at 225 Hz: 113 samples produced, 42 stored.
    let read = dev.read_fifo(&mut buf, Some(0.5)).unwrap();
    assert!(read.overflow);
    assert_eq!(read.lost_samples, 113 - 42);
    let read = dev.read_fifo(&mut buf, Some(0.19)).unwrap();
    assert!(!read.overflow);
    assert_eq!(read.first_index, 113);
    // Full, and 0.1956 s produced 44 samples (44.01): two more than stored, an overflow.
    i2c.update_expectations(&[
        count(504),
        rd(B0::INT_STATUS_2, &[0x00]),
        rd(B0::FIFO_R_W, &packets(0, 42)),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
    ]);
    let read = dev.read_fifo(&mut buf, Some(0.1956)).unwrap();
    assert_eq!((read.overflow, read.lost_samples), (true, 2));
    destroy_i2c(dev);
}
