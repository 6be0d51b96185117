//! FIFO capture against host-sim: every sample of a moving run, each matching the ground
//! truth at its own time; overflow detected, counted and resynchronised.

mod sim_common;
use sim_common::*;

use host_sim::device::{Event, LoggedOp};
use host_sim::errors::{ClockError, SensorErrors};
use host_sim::faults::{Fault, FaultPlan, Trigger};
use imu_driver::{Config, FIFO_SIZE_BYTES, FifoContents, Icm20948, Sample};

/// Read intervals, ms: a deterministic jitter between 10 and 170 ms (the FIFO holds 187 ms).
fn intervals() -> impl Iterator<Item = u64> {
    let mut x: u32 = 12345;
    std::iter::repeat_with(move || {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        10 + u64::from(x >> 16) % 161
    })
}

/// Checks one sample against the truth at the time the model took it.
fn check_against_truth(h: &host_sim::device::SenseHat, s: &Sample, tol_mps2: f64, tol_rad_s: f64) {
    let t_s = h.fifo_sample_time_s(s.index).expect("sample time");
    let truth = h.truth(t_s);
    let f = truth.specific_force_b();
    for i in 0..3 {
        assert_close(
            f64::from(s.accel_mps2[i]),
            f[i],
            tol_mps2,
            &format!("#{} a[{i}] at {t_s:.3} s", s.index),
        );
        assert_close(
            f64::from(s.gyro_rad_s[i]),
            truth.gyro_rad_s[i],
            tol_rad_s,
            &format!("#{} w[{i}] at {t_s:.3} s", s.index),
        );
    }
}

#[test]
fn sim_fifo_captures_every_sample_of_a_moving_run_each_matching_the_truth() {
    let errors = SensorErrors {
        clock: ClockError::Fixed(0.0123),
        ..SensorErrors::ideal()
    };
    let rig = Rig::new(hat("square", &errors, 45.0, 6));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let mut next = 0;
    for ms in intervals().take_while(|_| rig.clock.now_s() < 40.0) {
        rig.advance_ms(ms);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(ms as f32 / 1000.0))
            .unwrap();
        assert!(!read.overflow && read.lost_samples == 0);
        assert_eq!(read.first_index, next, "no gap, no repeat");
        next += read.packets as u64;
        let h = rig.bus.borrow();
        for s in &out[..read.packets] {
            // The ideal sensor still low-passes at 50 Hz: allow its few-ms lag on the
            // square's gentle accelerations and turns.
            check_against_truth(&h, s, 0.02, 0.005);
        }
    }
    let h = rig.bus.borrow();
    let (ticks, dropped) = h.fifo_samples();
    assert_eq!(dropped, 0);
    assert!(
        ticks - next < 2,
        "all but the sample in flight: {ticks} produced, {next} read"
    );
    // Sensor-clock timestamps: index × corrected period against the model's true times.
    // TIMEBASE_CORRECTION_PLL quantizes the 1.23 % error to 16 × 0.079 % = 1.264 %.
    let t_true = h.fifo_sample_time_s(next - 1).unwrap() - h.fifo_sample_time_s(0).unwrap();
    let t_driver = (next - 1) as f64 * dev.sample_period_s();
    assert_close(
        t_driver,
        t_true,
        0.0005 * t_true,
        "timestamp of the last sample",
    );
    let t_nominal = (next - 1) as f64 / f64::from(dev.nominal_odr_hz());
    assert!(
        (t_nominal - t_true).abs() > 0.01 * t_true,
        "without the correction it is 1.2 % off"
    );
}

#[test]
fn sim_fifo_overflow_is_detected_counted_and_resynchronised() {
    let rig = Rig::new(hat("tilt-steps", &SensorErrors::ideal(), 60.0, 7));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let mut next = 0;
    let mut overflows = 0;
    for (k, ms) in intervals().take(200).enumerate() {
        // Every 50th read the host stalls for a second.
        let ms = if k % 50 == 49 { 1000 } else { ms };
        rig.advance_ms(ms);
        let dropped_before = rig.bus.borrow().fifo_samples().1;
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(ms as f32 / 1000.0))
            .unwrap();
        assert_eq!(read.first_index, next);
        let h = rig.bus.borrow();
        for s in &out[..read.packets] {
            check_against_truth(&h, s, 0.05, 0.01);
        }
        if read.overflow {
            overflows += 1;
            let dropped = h.fifo_samples().1 - dropped_before;
            assert_eq!(read.packets, 42);
            assert!(
                u64::from(read.lost_samples).abs_diff(dropped) <= 1,
                "lost {} vs {dropped}",
                read.lost_samples
            );
        } else {
            assert_eq!(read.lost_samples, 0);
        }
        next = read.first_index + read.packets as u64 + u64::from(read.lost_samples);
        // The driver's next index is the model's next sample (±1 for an estimate's rounding).
        assert!(
            h.fifo_samples().0.abs_diff(next) <= 1,
            "model {} vs driver {next}",
            h.fifo_samples().0
        );
    }
    assert_eq!(overflows, 4);
}

#[test]
fn sim_fifo_overflow_without_a_time_reports_a_lower_bound() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 8));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    rig.advance_ms(500);
    let mut buf = [0; FIFO_SIZE_BYTES];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    let dropped = rig.bus.borrow().fifo_samples().1;
    assert!(read.overflow && read.lost_samples >= 1 && u64::from(read.lost_samples) <= dropped);
    assert!(read.check().is_err());
}

#[test]
fn sim_an_injected_host_stall_overflow_is_survived() {
    let mut h = hat("stationary", &SensorErrors::ideal(), 20.0, 9);
    h.set_faults(FaultPlan::new().with(Trigger::AtTimeNs(3_000_000_000), Fault::FifoOverflow));
    let rig = Rig::new(h);
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let (mut overflows, mut samples) = (0, 0);
    for _ in 0..200 {
        rig.advance_ms(25);
        let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
        overflows += usize::from(read.overflow);
        samples += read.packets;
        for s in &out[..read.packets] {
            // Always aligned: gravity on z, nothing else.
            assert_eq!(s.accel_raw, [0, 0, 8192], "#{}", s.index);
        }
    }
    assert_eq!(overflows, 1);
    assert!(samples > 1000);
}

#[test]
fn sim_fifo_with_temperature_and_magnetometer_bytes() {
    let rig = Rig::new(hat("rotate-in-place", &SensorErrors::ideal(), 30.0, 10));
    let config = Config {
        fifo: Some(FifoContents {
            temperature: true,
            magnetometer: true,
        }),
        ..Config::default()
    };
    let mut dev = rig.device(&config);
    dev.enable_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 22];
    let (mut next, mut fresh) = (0, 0);
    let earth = SensorErrors::ideal().earth_field.enu_ut;
    for _ in 0..250 {
        rig.advance_ms(80); // 22 packets of 23 bytes fill the FIFO in 98 ms
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.08))
            .unwrap();
        assert!(!read.overflow);
        assert_eq!(read.first_index, next);
        next += read.packets as u64;
        let h = rig.bus.borrow();
        for s in &out[..read.packets] {
            check_against_truth(&h, s, 0.02, 0.01);
            assert_close(f64::from(s.temp_c.unwrap()), 25.0, 0.01, "temperature");
            let m = s.mag.unwrap();
            assert!(!m.overflow);
            fresh += usize::from(m.data_ready);
            if fresh == 0 {
                continue; // the AK09916's first measurement has not arrived yet
            }
            // The field in the body frame: q_nb⁻¹ · B_ENU, within one 100 Hz measurement.
            let t_s = h.fifo_sample_time_s(s.index).unwrap();
            let want = h.truth(t_s).q_nb.inverse_transform_vector(&earth.into());
            for i in 0..3 {
                assert_close(
                    f64::from(m.field_ut[i]),
                    want[i],
                    0.5,
                    &format!("#{} m[{i}]", s.index),
                );
            }
        }
    }
    // 20 s of 100 Hz measurements, each flagged fresh once.
    assert!((1990..=2010).contains(&fresh), "{fresh}");
}

#[test]
fn sim_fifo_in_smbus_sized_bursts() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 11));
    rig.bus.borrow_mut().set_logging(true);
    let mut dev = rig.device(&Config::default());
    dev.set_max_burst_len(32);
    dev.enable_fifo().unwrap();
    rig.bus.borrow_mut().clear_log();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let mut total = 0;
    for _ in 0..50 {
        rig.advance_ms(100);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.1))
            .unwrap();
        assert!(!read.overflow);
        assert!(
            out[..read.packets]
                .iter()
                .all(|s| s.accel_raw == [0, 0, 8192])
        );
        total += read.packets;
    }
    assert!((1124..=1126).contains(&total), "{total}");
    let longest = rig
        .bus
        .borrow()
        .transactions()
        .filter_map(|e| match e {
            Event::Transaction { ops, .. } => ops
                .iter()
                .map(|op| match op {
                    LoggedOp::Read(r) => r.len(),
                    LoggedOp::Write(_) => 0,
                })
                .max(),
            _ => None,
        })
        .max()
        .unwrap();
    assert_eq!(longest, 24, "two whole packets per burst");
    let _ = Icm20948::<()>::new;
}
