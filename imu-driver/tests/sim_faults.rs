//! The driver's fault handling against host-sim's fault injection: a reset chip is seen by
//! the health check and comes back with `init`; a silent magnetometer is seen and restarted;
//! a failed FIFO burst and a corrupted count never misalign a sample.

mod sim_common;
use sim_common::*;

use host_sim::faults::{Fault, FaultPlan, Trigger};
use imu_driver::{Config, FIFO_SIZE_BYTES, Sample};

/// Reads the FIFO every `step_ms` for `reads` reads; every sample must be gravity-up and
/// still, with consecutive indices apart from the reported losses.
fn read_still(
    rig: &Rig,
    dev: &mut imu_driver::Icm20948<
        embedded_hal_bus::i2c::RefCellDevice<'_, host_sim::device::SenseHat>,
    >,
    reads: usize,
    step_ms: u64,
) -> (u64, u64, usize) {
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let (mut next, mut lost, mut resyncs) = (None::<u64>, 0, 0);
    let mut delivered = 0;
    for _ in 0..reads {
        rig.clock.advance_ns(step_ms * 1_000_000);
        let Ok(read) = dev.read_fifo_samples(&mut buf, &mut out, Some(step_ms as f32 * 1e-3))
        else {
            continue;
        };
        lost += u64::from(read.lost_samples);
        resyncs += usize::from(read.resynchronised);
        for s in &out[..read.packets] {
            if let Some(n) = next {
                assert!(s.index >= n, "index {} after {n}", s.index);
            }
            // A misaligned packet would put gyro words in the accelerometer's place.
            assert!((f64::from(s.accel_mps2[2]) - G).abs() < 0.6, "{s:?}");
            assert!(s.gyro_rad_s.iter().all(|w| w.abs() < 0.2), "{s:?}");
            next = Some(s.index + 1);
            delivered += 1;
        }
        if read.resynchronised {
            next = Some(read.first_index);
        } else if read.overflow {
            next = Some(read.first_index + read.packets as u64 + u64::from(read.lost_samples));
        }
    }
    (delivered, lost, resyncs)
}

#[test]
fn a_reset_is_seen_and_init_brings_the_chip_back() {
    let rig = Rig::new(hat("stationary", &noise_only(), 10.0, 1));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    assert!(dev.health().unwrap().is_ok());
    let now = rig.clock.now_ns();
    rig.bus
        .borrow_mut()
        .set_faults(FaultPlan::new().with(Trigger::AtTimeNs(now), Fault::DeviceReset));
    assert!(dev.health().is_err(), "restarting: no acknowledge");
    rig.clock.advance_ns(20_000_000);
    let h = dev.health().unwrap();
    assert!(!h.configured, "{h:?}");
    dev.init(&mut rig.delay(), &Config::default()).unwrap();
    dev.enable_fifo().unwrap();
    assert!(dev.health().unwrap().is_ok());
    let (delivered, lost, _) = read_still(&rig, &mut dev, 20, 10);
    assert!(delivered >= 40 && lost == 0, "{delivered} {lost}");
}

#[test]
fn a_silent_magnetometer_is_seen_and_restarted_when_it_answers() {
    let rig = Rig::new(hat("stationary", &noise_only(), 10.0, 2));
    let mut dev = rig.device(&Config::default());
    let now = rig.clock.now_ns();
    rig.bus.borrow_mut().set_faults(FaultPlan::new().with(
        Trigger::AtTimeNs(now),
        Fault::MagDisappears {
            duration_ns: Some(200_000_000),
        },
    ));
    assert!(!dev.health().unwrap().mag_nack, "fires at this transaction");
    rig.clock.advance_ns(50_000_000);
    assert!(dev.health().unwrap().mag_nack);
    assert!(
        dev.restart_magnetometer(&mut rig.delay()).is_err(),
        "still away"
    );
    rig.clock.advance_ns(200_000_000);
    let _ = dev.health().unwrap(); // clears the NACKs from before it came back
    rig.clock.advance_ns(20_000_000);
    assert!(!dev.health().unwrap().mag_nack);
    dev.restart_magnetometer(&mut rig.delay()).unwrap();
    rig.clock.advance_ns(20_000_000);
    let s = dev.read_sample().unwrap();
    let m = s.mag.unwrap();
    let field = m.field_ut.iter().map(|v| v * v).sum::<f32>().sqrt();
    assert!((20.0..80.0).contains(&field), "{m:?}");
}

#[test]
fn bus_errors_during_fifo_reads_never_misalign_a_sample() {
    let rig = Rig::new(hat("stationary", &noise_only(), 20.0, 3));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let n = rig.bus.borrow().stats().transactions;
    let mut plan = FaultPlan::new();
    // Errors on the count and on the data burst, alternately, over many reads.
    for k in 0..20 {
        plan.push(
            Trigger::AtTransaction(n + 7 * k + (k % 2)),
            Fault::BusErrors { transactions: 1 },
        );
    }
    rig.bus.borrow_mut().set_faults(plan);
    let (delivered, lost, resyncs) = read_still(&rig, &mut dev, 120, 10);
    assert!(resyncs > 0, "some bursts failed");
    // 1.2 s at 225 Hz = 270 samples, every one delivered or counted lost (±1 per resync).
    let total = delivered as i64 + lost as i64;
    assert!(
        (total - 270).abs() <= 2 + resyncs as i64,
        "{delivered} + {lost}, {resyncs} resyncs"
    );
}

#[test]
fn bit_flips_in_every_read_never_misalign_a_sample() {
    let rig = Rig::new(hat("stationary", &noise_only(), 20.0, 4));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let n = rig.bus.borrow().stats().transactions;
    // One corrupted transfer in five (every read is two: count and data).
    let mut plan = FaultPlan::new();
    for k in 0..24 {
        plan.push(
            Trigger::AtTransaction(n + 5 * k),
            Fault::BitFlips { transactions: 1 },
        );
    }
    rig.bus.borrow_mut().set_faults(plan);
    // Flips in the data may make single samples wrong (the pipeline looks for those), but a
    // flip in the count must not shift the packets: check alignment on the gyro/accel split
    // through the samples' plausibility, except the one sample a flip hit.
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let mut implausible = 0;
    let mut next = 0;
    for _ in 0..60 {
        rig.clock.advance_ns(10_000_000);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.01))
            .unwrap();
        for s in &out[..read.packets] {
            assert_eq!(s.index, next, "indices run on");
            next += 1;
            // Still and level: accel (0, 0, 1 g) = (0, 0, 8192) counts at ±4 g, gyro near 0.
            let expected = [0, 0, 8192, 0, 0, 0];
            let raw = s.accel_raw.iter().chain(&s.gyro_raw);
            let off = raw
                .zip(expected)
                .filter(|&(&v, e)| (i32::from(v) - e).abs() > 400)
                .count();
            // One flipped bit changes one value; garbage from past the FIFO's end or a
            // shifted packet would change them all.
            assert!(off <= 1, "{s:?}");
            implausible += off;
        }
        next += u64::from(read.lost_samples);
    }
    // 24 flips, half in the FIFO data; at most one sample each.
    assert!((1..=24).contains(&implausible), "{implausible}");
    // Every sample the chip produced was delivered or counted (the last ones may still wait).
    let (produced, dropped) = rig.bus.borrow().fifo_samples();
    assert_eq!(dropped, 0);
    assert!(
        next <= produced && next + 3 >= produced,
        "{next} of {produced}"
    );
}
