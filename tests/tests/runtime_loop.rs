//! The whole processing loop of `reckon run` through the real driver on host-sim's register
//! model, for every named scenario: every sample arrives once (none lost, none repeated),
//! estimates come at the chosen rate with contiguous sequence numbers through the binary
//! stream, and the estimates end near the ground truth.

use fusion_core::noise::ImuNoise;
use std::io::Write;
use std::time::Duration;

use reckon::commands::run::stream;
use reckon::io::StopFlag;
use reckon::pipeline::ImuSource;
use reckon::pipeline::device::open_sim;
use reckon::pipeline::source::DeviceSettings;
use reckon::stream::binary::FrameDecoder;
use reckon::stream::{EstimateWriter, Format};
use reckon_tests::SharedBuf;

#[test]
fn runtime_loop_every_scenario_through_the_driver() {
    let names: Vec<&str> = host_sim::scenario::list()
        .iter()
        .map(|i| i.name)
        .filter(|n| *n != "FILE")
        .collect();
    assert!(names.len() >= 7, "{names:?}");
    for name in names {
        let mut src = open_sim(name, 5, &DeviceSettings::default(), false, None).unwrap();
        let duration_s = src.scenario().trajectory.duration_s();
        let odr_hz = src.info().odr_hz;
        let end = Duration::from_secs_f64(duration_s);

        let bytes = SharedBuf::default();
        let mut out = EstimateWriter::new(
            Box::new(bytes.clone()) as Box<dyn Write + Send>,
            Format::Binary,
        );
        let s = stream(
            &mut src,
            &mut out,
            50.0,
            None,
            None,
            ImuNoise::DATASHEET,
            Some(end),
            &StopFlag::new(),
        )
        .unwrap();
        let c = s.loop_summary.counters;

        // Every sample the simulated chip produced in that time, once.
        let expected = (duration_s * odr_hz).ceil() as u64;
        assert!(
            c.samples.abs_diff(expected) <= 1,
            "{name}: {} samples, expected {expected}",
            c.samples
        );
        assert_eq!((c.lost, c.duplicated, c.read_errors), (0, 0, 0), "{name}");

        let mut estimates = Vec::new();
        let mut decoder = FrameDecoder::new();
        decoder.feed(&bytes.bytes(), &mut estimates);
        assert_eq!(decoder.stats().errors(), 0, "{name}");
        assert_eq!(estimates.len() as u64, s.estimates, "{name}");
        let want = (duration_s * 50.0).round() as i64;
        assert!(
            (estimates.len() as i64 - want).abs() <= 1,
            "{name}: {} estimates, want {want}",
            estimates.len()
        );
        assert!(
            estimates.windows(2).all(|w| w[1].seq == w[0].seq + 1),
            "{name}"
        );
        assert!(
            estimates
                .iter()
                .all(|e| e.flags.contains(reckon::estimate::Flags::SIMULATED))
        );

        // The last estimate against the truth at the last sample's time.
        let last = estimates.last().unwrap();
        let t_s = last.t_ns as f64 * 1e-9;
        let truth = src.scenario().trajectory.state(t_s);
        let p_true = truth.position_m;
        let err = ((f64::from(last.position_m[0]) - p_true.x).powi(2)
            + (f64::from(last.position_m[1]) - p_true.y).powi(2)
            + (f64::from(last.position_m[2]) - p_true.z).powi(2))
        .sqrt();
        eprintln!(
            "{name}: {duration_s:.1} s, final position error {err:.3} m, tilt {:.2}°",
            last.tilt_deg
        );
        // A gross-error bound (units, timestamps, frames): 15% of the path, 10 cm at least.
        let bound = (0.15 * src.scenario().trajectory.path_length_m()).max(0.1);
        assert!(
            err < bound,
            "{name}: final position {:?}, truth {p_true:?}, bound {bound} m",
            last.position_m
        );
        let q = truth.q_nb.quaternion();
        let true_tilt = reckon::estimate::tilt_deg([q.w, q.i, q.j, q.k].map(|v| v as f32));
        assert!(
            (last.tilt_deg - true_tilt).abs() < 2.0,
            "{name}: tilt {} vs {true_tilt}",
            last.tilt_deg
        );
        // Every scenario ends at rest; the zero-velocity detector says so where the estimator
        // has kept its velocity error small (not after 30 s of motion without a stop).
        if name != "figure-eight" {
            assert!(last.stationary(), "{name}: {last:?}");
        }
    }
}

/// `run` and `record` open a scenario with `--sim` and no `--duration` to end at its end:
/// the last sample delivered is the last one the chip took within the scenario (as
/// `reckon sim` writes), after which the loop stops by itself.
#[test]
fn without_a_duration_a_scenario_ends_at_its_end() {
    use reckon::pipeline::device::{DeviceArgs, Pace};
    use reckon::pipeline::{Flow, StopReason, drive};
    let device = DeviceArgs {
        sim: Some("there-and-back".into()),
        seed: 5,
        pace: Pace::Fast,
        ..DeviceArgs::default()
    };
    let mut src = device
        .open_to_end(&reckon::config::Config::default(), false, None)
        .unwrap();
    let end_s =
        host_sim::scenario::build("there-and-back", &host_sim::scenario::Options::default())
            .unwrap()
            .trajectory
            .duration_s();
    let period_s = 1.0 / src.info().odr_hz;
    let mut last_true_s = 0.0;
    let summary = drive(src.as_mut(), &StopFlag::new(), None, |batch, source| {
        for r in batch.readings {
            last_true_s = source.true_time_s(r).unwrap();
        }
        // Without the end this would hold still for ever: give up well past it.
        Ok(if last_true_s > end_s + 5.0 {
            Flow::Stop
        } else {
            Flow::Continue
        })
    })
    .unwrap();
    assert_eq!(summary.reason, StopReason::SourceEnded);
    assert!(
        last_true_s <= end_s && last_true_s > end_s - 1.5 * period_s,
        "last sample at {last_true_s} s, the scenario ends at {end_s} s"
    );
    assert!(
        summary.to_string().ends_with("; end of the scenario"),
        "{summary}"
    );
}
