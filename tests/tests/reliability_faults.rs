//! Bus faults injected through host-sim's fault plan, on the real driver and the real
//! processing loop: each test asserts the recovery and what is reported (counters, marks on
//! the samples, flags on the estimates, the summary).

use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use host_sim::clock::SimClock;
use host_sim::device::SenseHat;
use host_sim::errors::SensorErrors;
use host_sim::faults::{Fault, FaultPlan, Trigger};
use host_sim::scenario::Options;
use reckon::commands::run::{RunSummary, stream};
use reckon::estimate::{Estimate, Flags};
use reckon::io::StopFlag;
use reckon::pipeline::device::{SharedHat, SimSource, open_sim_with_faults};
use reckon::pipeline::fusion::MagSettings;
use reckon::pipeline::source::{DeviceSettings, FifoSource, RETRY_BACKOFF_US};
use reckon::pipeline::{Flow, GapCause, LoopSummary, Reading, drive};
use reckon::stream::binary::FrameDecoder;
use reckon::stream::{EstimateWriter, Format};
use reckon_tests::SharedBuf;

const G: f64 = 9.80665;
const S: u64 = 1_000_000_000;

fn sim(scenario: &str, seconds: f64, plan: FaultPlan) -> SimSource {
    open_sim_with_faults(
        scenario,
        7,
        &DeviceSettings::default(),
        false,
        Some(Duration::from_secs_f64(seconds)),
        plan,
    )
    .expect("the simulator")
}

/// One fault at a simulated time.
fn at(t_s: f64, fault: Fault) -> FaultPlan {
    FaultPlan::new().with(Trigger::AtTimeNs((t_s * 1e9) as u64), fault)
}

/// Every reading with its true time (s), through the loop.
fn readings(scenario: &str, seconds: f64, plan: FaultPlan) -> (Vec<(Reading, f64)>, LoopSummary) {
    let mut src = sim(scenario, seconds, plan);
    let mut out = Vec::new();
    let summary = drive(
        &mut src,
        &StopFlag::new(),
        Some(Duration::from_secs_f64(seconds)),
        |b, source| {
            for r in b.readings {
                out.push((*r, source.true_time_s(r).expect("a true time")));
            }
            Ok(Flow::Continue)
        },
    )
    .expect("the loop survives");
    (out, summary)
}

/// `reckon run`'s loop at 100 Hz into a binary stream, decoded back.
fn run(
    scenario: &str,
    seconds: f64,
    plan: FaultPlan,
    use_mag: bool,
) -> (RunSummary, Vec<Estimate>) {
    let mut src = sim(scenario, seconds, plan);
    let bytes = SharedBuf::default();
    let mut out = EstimateWriter::new(
        Box::new(bytes.clone()) as Box<dyn Write + Send>,
        Format::Binary,
    );
    let summary = stream(
        &mut src,
        &mut out,
        100.0,
        use_mag.then(MagSettings::default),
        None,
        fusion_core::noise::ImuNoise::DATASHEET,
        Some(Duration::from_secs_f64(seconds)),
        &StopFlag::new(),
    )
    .expect("run survives");
    let mut estimates = Vec::new();
    let mut decoder = FrameDecoder::new();
    decoder.feed(&bytes.bytes(), &mut estimates);
    assert_eq!(decoder.stats().errors(), 0);
    (summary, estimates)
}

/// Finite everywhere, a unit quaternion.
fn assert_sane(estimates: &[Estimate]) {
    for e in estimates {
        let angles = [e.roll_deg, e.pitch_deg, e.yaw_deg, e.tilt_deg];
        let mut values = e
            .q_nb
            .iter()
            .chain(&e.position_m)
            .chain(&e.velocity_mps)
            .chain(&angles);
        assert!(values.all(|v| v.is_finite()), "{e:?}");
        let n = e.q_nb.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-4, "{e:?}");
    }
}

/// At rest, flat: gravity up, no rotation (the simulated part's gyro bias is below 0.1 rad/s).
fn at_rest(r: &Reading) -> bool {
    let a = r.sample.accel_mps2;
    (a[2] - G).abs() < 1.0
        && a[0].abs() < 1.0
        && a[1].abs() < 1.0
        && r.sample.gyro_rad_s.iter().all(|w| w.abs() < 0.1)
}

/// Sensor timestamps agree with the true times (from the first sample), within `tol_s`.
fn assert_timestamps(readings: &[(Reading, f64)], tol_s: f64) {
    let t0 = readings[0].1;
    for (r, t) in readings {
        let err = r.sample.t_s() - (t - t0);
        assert!(
            err.abs() < tol_s,
            "sample {} at {} s is {err} s off",
            r.index,
            r.sample.t_s()
        );
    }
}

#[test]
fn transient_bus_errors_and_nack_bursts_are_retried_and_counted() {
    let plan = at(1.0, Fault::BusErrors { transactions: 3 }).with(
        Trigger::AtTimeNs(2 * S),
        Fault::NackBurst { transactions: 4 },
    );
    let (summary, estimates) = run("stationary", 4.0, plan, false);
    let c = summary.loop_summary.counters;
    // Each failed transaction was retried; no read failed for good.
    assert_eq!(c.retries, 7, "{c:?}");
    assert_eq!(c.read_errors, 0);
    assert_eq!(summary.estimates, 400, "the loop went on");
    // The NACKs reached nothing; a bus error in a FIFO burst costs that read's samples,
    // counted, and the FIFO restarted on a packet boundary.
    assert!(c.lost <= 4 && c.lost == 0 || c.bus_resyncs == 1, "{c:?}");
    let retried: Vec<f64> = estimates
        .iter()
        .filter(|e| e.flags.contains(Flags::BUS_RETRIES))
        .map(Estimate::t_s)
        .collect();
    assert_eq!(
        retried.len(),
        2,
        "one estimate after each burst: {retried:?}"
    );
    assert_sane(&estimates);
    let text = summary.loop_summary.to_string();
    assert!(text.contains("7 bus retries"), "{text}");
    let last = estimates.last().unwrap();
    assert!(last.position_m.iter().all(|p| p.abs() < 0.01), "{last:?}");
}

#[test]
fn a_nack_burst_longer_than_the_retries_is_survived_and_the_gap_marked() {
    // 40 transactions: several reads fail for good, waits grow, the FIFO overflows.
    let (rs, summary) = readings(
        "stationary",
        4.0,
        at(1.5, Fault::NackBurst { transactions: 40 }),
    );
    let c = summary.counters;
    assert!(c.read_errors >= 3, "{c:?}");
    assert_eq!(c.gaps, 1, "{c:?}");
    assert!((summary.sensor_time_s - 4.0).abs() < 0.01, "ran to the end");
    let gaps: Vec<&Reading> = rs
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.gap_before > 0)
        .collect();
    assert_eq!(gaps.len(), 1);
    assert_eq!(gaps[0].gap_before, c.lost);
    // Every sample there is whole (a shifted packet would not be at rest), and the samples
    // after the gap keep their place on the clock.
    assert!(rs.iter().all(|(r, _)| at_rest(r)));
    assert_timestamps(&rs, 0.005);
}

#[test]
fn a_device_reset_mid_run_is_found_set_up_again_and_the_gap_marked() {
    let (rs, summary) = readings("there-and-back", 8.0, at(3.0, Fault::DeviceReset));
    let c = summary.counters;
    assert_eq!((c.device_resets, c.gaps), (1, 1), "{c:?}");
    let (i, (after, _)) = rs
        .iter()
        .enumerate()
        .find(|(_, (r, _))| r.gap_before > 0)
        .unwrap();
    assert_eq!(after.gap_cause, Some(GapCause::DeviceReset));
    assert_eq!(after.gap_before, c.lost);
    // Found within a health-check period, back within the bring-up (100 ms reset wait,
    // 35 ms wake, the magnetometer): about 0.2 s in all.
    let gap_s = after.sample.t_s() - rs[i - 1].0.sample.t_s();
    assert!((0.12..0.3).contains(&gap_s), "{gap_s} s");
    assert!(
        (c.lost as f64 - gap_s * 225.0).abs() <= 1.5,
        "{} lost in {gap_s} s",
        c.lost
    );
    // The numbering carried on from the host's clock: the timestamps after the reset are
    // where the samples really were, within two sample periods.
    assert_timestamps(&rs, 2.0 / 225.0);
    // The stream: flagged, and the estimator bridged the short gap (no restart), still
    // coming back to the start.
    let (summary, estimates) = run("there-and-back", 20.0, at(8.0, Fault::DeviceReset), false);
    let flagged: Vec<&Estimate> = estimates
        .iter()
        .filter(|e| e.flags.contains(Flags::DEVICE_RESET))
        .collect();
    assert_eq!(flagged.len(), 1);
    assert!(flagged[0].flags.contains(Flags::SAMPLES_LOST));
    assert_eq!(summary.restarts, 0);
    assert_sane(&estimates);
    let last = estimates.last().unwrap();
    let home = last.position_m.iter().map(|p| p * p).sum::<f32>().sqrt();
    assert!(home < 0.15, "{last:?}");
}

#[test]
fn a_fifo_overflow_is_counted_and_no_sample_is_misaligned() {
    let (rs, summary) = readings("stationary", 4.0, at(2.0, Fault::FifoOverflow));
    let c = summary.counters;
    assert_eq!((c.fifo_overflows, c.gaps), (1, 1), "{c:?}");
    // The stall filled the FIFO and dropped three more packets, besides the zero to three
    // that were waiting when it began (the loop reads every 8.9 ms).
    assert!((3..=7).contains(&c.lost), "{c:?}");
    let gap = rs.iter().find(|(r, _)| r.gap_before > 0).unwrap();
    assert_eq!(
        (gap.0.gap_before, gap.0.gap_cause),
        (c.lost, Some(GapCause::FifoOverflow))
    );
    assert!(rs.iter().all(|(r, _)| at_rest(r)), "a misaligned packet");
    assert_timestamps(&rs, 2.0 / 225.0);
    // Every sample the chip made is delivered or counted: the numbering skips exactly the
    // lost ones, and the timestamps (checked above) put the numbers on the true clock.
    let last = &rs.last().unwrap().0;
    assert_eq!(c.samples + c.lost, last.index + 1, "{c:?}");
    for w in rs.windows(2) {
        assert_eq!(w[1].0.index - w[0].0.index, 1 + w[1].0.gap_before);
    }
}

#[test]
fn stuck_data_is_found_and_left_out_short_runs_bridged_long_ones_restarted() {
    // 0.3 s frozen: stuck after 8 identical samples, left out, bridged.
    let (rs, summary) = readings(
        "stationary",
        4.0,
        at(
            2.0,
            Fault::StuckData {
                duration_ns: 300_000_000,
            },
        ),
    );
    let c = summary.counters;
    assert_eq!(c.stuck_runs, 1, "{c:?}");
    let stuck: Vec<u64> = rs
        .iter()
        .filter(|(r, _)| r.stuck)
        .map(|(r, _)| r.index)
        .collect();
    assert!(
        stuck.windows(2).all(|w| w[1] == w[0] + 1),
        "one run: {stuck:?}"
    );
    // 0.3 s at 225 Hz = 67 samples, less the 7 repeats before the run counts as stuck.
    assert!((55..=62).contains(&stuck.len()), "{}", stuck.len());
    assert_eq!(c.stuck_samples, stuck.len() as u64);
    let (summary, estimates) = run(
        "stationary",
        6.0,
        at(
            2.0,
            Fault::StuckData {
                duration_ns: 300_000_000,
            },
        ),
        false,
    );
    assert_eq!(summary.restarts, 0);
    assert!(
        estimates
            .iter()
            .any(|e| e.flags.contains(Flags::STUCK_DATA))
    );
    // 1.5 s frozen: longer than the bridge, so the estimators start again, and the output
    // goes on from where it was (still level, still at the origin).
    let (summary, estimates) = run(
        "stationary",
        8.0,
        at(
            2.0,
            Fault::StuckData {
                duration_ns: 1_500_000_000,
            },
        ),
        false,
    );
    assert_eq!(summary.restarts, 1);
    let restarted: Vec<&Estimate> = estimates
        .iter()
        .filter(|e| e.flags.contains(Flags::ESTIMATOR_RESTARTED))
        .collect();
    assert_eq!(restarted.len(), 1);
    // Frozen from 2 s to 3.5 s on the simulator's clock, which runs about 0.2 s ahead of
    // the sensor's timestamps.
    assert!(
        (3.2..3.45).contains(&restarted[0].t_s()),
        "{:?}",
        restarted[0]
    );
    assert_sane(&estimates);
    for e in &estimates {
        assert!(e.tilt_deg < 1.0 || e.t_s() < 1.0, "{e:?}");
        assert!(e.position_m.iter().all(|p| p.abs() < 0.02), "{e:?}");
    }
    assert!(
        summary
            .loop_summary
            .to_string()
            .contains("1 stuck-data runs")
    );
}

#[test]
fn bit_flips_are_found_as_implausible_samples_and_left_out() {
    // Every read transfer from 1 s on corrupted, 200 in all (FIFO counts and data alike).
    let plan = at(1.0, Fault::BitFlips { transactions: 200 });
    let (rs, summary) = readings("stationary", 4.0, plan.clone());
    let c = summary.counters;
    let bad: Vec<&Reading> = rs
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.implausible)
        .collect();
    assert!(bad.len() >= 5, "{c:?}");
    assert_eq!(c.implausible, bad.len() as u64);
    // No false alarm: each one really is off by more than a tenth of the full scale...
    assert!(bad.iter().all(|r| !at_rest(r)));
    // ...and what passes is within that of the truth (flips in the lower bits).
    for (r, _) in rs.iter().filter(|(r, _)| !r.implausible) {
        let a = r.sample.accel_mps2;
        assert!(
            (a[2] - G).abs() < 4.0 && a[0].abs() < 4.0 && a[1].abs() < 4.0,
            "{r:?}"
        );
        assert!(r.sample.gyro_rad_s.iter().all(|w| w.abs() < 0.9), "{r:?}");
    }
    assert_timestamps(&rs, 2.0 / 225.0);
    let (_, estimates) = run("stationary", 4.0, plan, false);
    assert!(
        estimates
            .iter()
            .any(|e| e.flags.contains(Flags::IMPLAUSIBLE_SAMPLE))
    );
    assert_sane(&estimates);
    // Level once the first still period has levelled the AHRS (about 0.5 s).
    assert!(
        estimates
            .iter()
            .filter(|e| e.t_s() > 1.0)
            .all(|e| e.tilt_deg < 1.0)
    );
}

#[test]
fn the_magnetometer_disappearing_leaves_heading_to_the_gyro_and_it_comes_back() {
    let plan = at(
        4.0,
        Fault::MagDisappears {
            duration_ns: Some(2 * S),
        },
    );
    let (summary, estimates) = run("stationary", 10.0, plan, true);
    assert_eq!(summary.loop_summary.counters.mag_losses, 1);
    let lost: Vec<f64> = estimates
        .iter()
        .filter(|e| e.flags.contains(Flags::MAG_LOST))
        .map(Estimate::t_s)
        .collect();
    let (first, last) = (lost[0], *lost.last().unwrap());
    // Found within a health-check period or two; back as soon as it answers.
    assert!((3.75..3.95).contains(&first), "{first}");
    assert!((5.75..5.95).contains(&last), "{last}");
    for e in &estimates {
        let t = e.t_s();
        let lost = e.flags.contains(Flags::MAG_LOST);
        assert_eq!(lost, (first..=last).contains(&t), "{e:?}");
        // Back in use once the AK09916 is set up again and has measured (within 0.15 s).
        let coming_back = t > last && t < last + 0.15;
        if lost {
            assert!(!e.flags.contains(Flags::MAG_IN_USE), "{e:?}");
        } else if t > 0.5 && !coming_back {
            assert!(e.flags.contains(Flags::MAG_IN_USE), "{e:?}");
        }
    }
    // The heading carried on from the gyro: no jump when the magnetometer went or came.
    let yaw: Vec<f32> = estimates.iter().map(|e| e.yaw_deg).collect();
    assert!(
        yaw.windows(2).skip(50).all(|w| (w[1] - w[0]).abs() < 0.5),
        "{yaw:?}"
    );
    assert_sane(&estimates);
}

#[test]
fn a_device_absent_at_start_is_a_clear_error_not_a_hang() {
    // A chip that does not acknowledge its first 10 000 transactions: far more than the
    // bring-up's retries, so a bring-up that kept trying would get through and open.
    let never_answers = || {
        FaultPlan::new().with(
            Trigger::AtTransaction(0),
            Fault::NackBurst {
                transactions: 10_000,
            },
        )
    };
    let e = open_sim_with_faults(
        "stationary",
        1,
        &DeviceSettings::default(),
        false,
        None,
        never_answers(),
    )
    .err()
    .expect("no device");
    assert!(
        e.to_string().starts_with(
            "no ICM-20948 at 0x68 on the simulator (scenario stationary, seed 1): nothing answered"
        ),
        "{e}"
    );

    // Not a hang: counted on the simulated bus and clock (the bring-up's waits pass simulated
    // time), so a loaded machine cannot fail it. One try and one per backoff step, within
    // their 15.5 ms of waits.
    let built = host_sim::scenario::build("stationary", &Options::default()).unwrap();
    let clock = SimClock::simulated();
    let mut hat = SenseHat::with_clock(
        built.trajectory,
        &SensorErrors::datasheet(),
        1,
        clock.clone(),
    );
    hat.set_faults(never_answers());
    let hat = Arc::new(Mutex::new(hat));
    let e = FifoSource::open(
        SharedHat(Arc::clone(&hat)),
        clock.delay(),
        clock.clone(),
        &DeviceSettings::default(),
        "the bus",
        true,
    )
    .err()
    .expect("no device");
    assert!(e.to_string().contains("nothing answered"), "{e}");
    let stats = hat.lock().unwrap().stats();
    assert_eq!(stats.errors, stats.transactions, "{stats:?}");
    assert_eq!(
        stats.transactions,
        1 + RETRY_BACKOFF_US.len() as u64,
        "{stats:?}"
    );
    let waits_ns: u64 = RETRY_BACKOFF_US
        .iter()
        .map(|&us| u64::from(us) * 1000)
        .sum();
    assert!(
        clock.now_ns() <= waits_ns + 1_000_000,
        "{} ns",
        clock.now_ns()
    );
}

#[test]
fn a_device_that_goes_away_for_good_ends_the_run_with_an_error() {
    let mut src = sim(
        "stationary",
        30.0,
        at(
            1.0,
            Fault::NackBurst {
                transactions: u32::MAX,
            },
        ),
    );
    let e = drive(&mut src, &StopFlag::new(), None, |_, _| Ok(Flow::Continue)).unwrap_err();
    let text = format!("{e:#}");
    assert!(text.contains("50 reads in a row failed"), "{text}");
    assert!(text.contains("NoAcknowledge"), "{text}");
}
