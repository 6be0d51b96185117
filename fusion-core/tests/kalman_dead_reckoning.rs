//! The default dead-reckoning estimator on the simulator: sample rates from 10 Hz to 1 kHz,
//! jittery timestamps, a poller faster than the sensor, a gyro bias that jumps while the
//! board is still, arbitrary finite input, and (behind `long_`) a ten-minute run with
//! smoothing.

use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings, Status, smooth_axis};
use fusion_core::smoother::StepRecord;
use host_sim::config::ChipConfig;
use host_sim::quick::{SimOutput, SimSpec, simulate};
use host_sim::scenario::{self, Options, Speed};
use host_sim::trace::{ImuSample, TruthSample};
use proptest::prelude::*;

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// Runs the estimator over `samples`; returns the final position error against `truth` (m)
/// and the number of duplicates dropped.
fn final_error(samples: &[ImuSample], truth: &TruthSample) -> (f64, u64) {
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    for s in samples {
        let e = dr
            .update(s.t_ns, f32x3(s.gyro_rad_s), f32x3(s.accel_mps2))
            .unwrap();
        assert!(e.position_m.iter().all(|p| p.is_finite()));
    }
    let p = dr.estimate().position_m;
    let err = (0..3)
        .map(|i| (f64::from(p[i]) - truth.position_m[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    (err, dr.duplicates_dropped())
}

fn fast_there_and_back(config: ChipConfig, seed: u64) -> (Vec<ImuSample>, TruthSample) {
    let sc = scenario::build(
        "there-and-back",
        &Options {
            speed: Speed::Fast,
            ..Options::default()
        },
    )
    .unwrap();
    let out = simulate(&SimSpec {
        config,
        ..SimSpec::new(sc, seed)
    });
    (out.imu, *out.truth.last().unwrap())
}

#[test]
fn rates_from_10_hz_to_1_khz() {
    // Dividers 111, 10 and 0: about 10, 102 and 1125 Hz. At 10 Hz the lab's 5.7 Hz filter
    // (DLPFCFG 6) keeps the samples from aliasing; the others use the project default.
    for (div, dlpf, bound_m) in [(111_u8, 6_u8, 0.05), (10, 3, 0.03), (0, 3, 0.03)] {
        let config = ChipConfig {
            accel_div: u16::from(div),
            gyro_div: div,
            accel_dlpf: Some(dlpf),
            gyro_dlpf: Some(dlpf),
            ..ChipConfig::default()
        };
        let mut worst = 0.0_f64;
        for seed in 0..3 {
            let (samples, truth) = fast_there_and_back(config, seed);
            worst = worst.max(final_error(&samples, &truth).0);
        }
        println!("divider {div}: worst back-at-start error {worst:.4} m over 3 seeds");
        assert!(worst < bound_m, "divider {div}: {worst} m");
    }
}

/// A 64-sample detector window (1.75 KiB instead of 7 KiB, for a device) holds the whole
/// 0.2 s window at the default 225 Hz: the estimate is the default's.
#[test]
fn a_64_sample_window_is_enough_at_225_hz() {
    use fusion_core::ahrs::{Ahrs, AhrsSettings};
    let (samples, _) = fast_there_and_back(ChipConfig::default(), 2);
    let settings = DeadReckoningSettings::default();
    let mut big = DeadReckoning::new(settings);
    let mut small =
        DeadReckoning::<Ahrs, 64>::with_window(settings, Ahrs::new(AhrsSettings::default()));
    // 192 fewer entries of 28 bytes.
    assert!(size_of_val(&small) + 5 * 1024 <= size_of_val(&big));
    let mut still = 0;
    for s in &samples {
        let (g, a) = (f32x3(s.gyro_rad_s), f32x3(s.accel_mps2));
        let (eb, es) = (
            big.update(s.t_ns, g, a).unwrap(),
            small.update(s.t_ns, g, a).unwrap(),
        );
        assert_eq!(eb.still, es.still, "{}", s.t_ns);
        still += usize::from(es.still);
        for i in 0..3 {
            assert!(
                (eb.position_m[i] - es.position_m[i]).abs() < 1e-3,
                "{eb:?} {es:?}"
            );
        }
    }
    assert!(still > samples.len() / 4, "{still}");
}

#[test]
fn jittery_timestamps_cost_little() {
    let (samples, truth) = fast_there_and_back(ChipConfig::default(), 4);
    let (clean, _) = final_error(&samples, &truth);
    // Stamps late by 0–40% of the 4.4 ms period (a scheduler's jitter), order kept.
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    let jittered: Vec<ImuSample> = samples
        .iter()
        .map(|s| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let late_ns = (rng % 1_780_000) as i64;
            ImuSample {
                t_ns: s.t_ns + late_ns,
                ..*s
            }
        })
        .collect();
    let (noisy, _) = final_error(&jittered, &truth);
    println!("clean {clean:.4} m, jittered {noisy:.4} m");
    assert!(noisy < clean + 0.02, "clean {clean} m, jittered {noisy} m");
}

#[test]
fn a_poller_faster_than_the_sensor_is_handled() {
    let (samples, truth) = fast_there_and_back(ChipConfig::default(), 5);
    let (clean, _) = final_error(&samples, &truth);
    // Poll every 1.9 ms (2.3 times the 225 Hz rate): each poll sees the newest sample.
    let poll_ns = 1_900_000;
    let mut polled = Vec::new();
    let mut next = 0;
    let end = samples.last().unwrap().t_ns;
    let mut t = samples[0].t_ns;
    while t <= end {
        while next + 1 < samples.len() && samples[next + 1].t_ns <= t {
            next += 1;
        }
        polled.push(ImuSample {
            t_ns: t,
            ..samples[next]
        });
        t += poll_ns;
    }
    let expected_duplicates = polled.len() - samples.len();
    let (err, dropped) = final_error(&polled, &truth);
    println!("clean {clean:.4} m, polled {err:.4} m, dropped {dropped} of {expected_duplicates}");
    assert!(
        dropped as usize >= expected_duplicates * 9 / 10,
        "{dropped} of {expected_duplicates}"
    );
    assert!(err < clean + 0.02, "clean {clean} m, polled {err} m");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Finite input of any size never gives a NaN or an error.
    #[test]
    fn finite_input_never_goes_bad(
        rows in prop::collection::vec(
            (1_i64..50_000_000, prop::array::uniform3(-40.0_f32..40.0), prop::array::uniform3(-160.0_f32..160.0)),
            1..400,
        )
    ) {
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        let mut t = 0_i64;
        for (dt, g, a) in rows {
            t += dt;
            let e = dr.update(t, g, a).unwrap();
            prop_assert!(e.position_m.iter().chain(&e.velocity_mps).all(|v| v.is_finite()));
            for p in dr.covariances() {
                prop_assert!(p.iter().all(|v| v.is_finite()));
                prop_assert_eq!(p, p.transpose());
            }
        }
    }
}

#[test]
#[ignore = "ten simulated minutes; run by .ci/run"]
fn long_ten_minutes_of_rounds_with_smoothing() {
    let sc = scenario::build(
        "rounds",
        &Options {
            rounds: Some(130),
            ..Options::default()
        },
    )
    .unwrap();
    let out = simulate(&SimSpec::new(sc, 11));
    assert!(out.imu.last().unwrap().t_s() > 540.0);
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    let mut axes: [Vec<StepRecord<f32, 3>>; 3] = Default::default();
    let mut dts = Vec::new();
    for s in &out.imu {
        let mut step = None;
        let e = dr
            .update_recording(
                s.t_ns,
                f32x3(s.gyro_rad_s),
                f32x3(s.accel_mps2),
                false,
                &mut step,
            )
            .unwrap();
        if let Some(step) = step {
            for (a, r) in axes.iter_mut().zip(step.axes) {
                a.push(r);
            }
            dts.push(step.dt_s);
        }
        assert_ne!(e.status, Status::Duplicate);
    }
    let end = out.truth.last().unwrap().position_m;
    let p = dr.estimate().position_m;
    let err = (0..3)
        .map(|i| (f64::from(p[i]) - end[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    println!("after ten minutes: {err:.4} m");
    assert!(err < 0.1, "after ten minutes: {err} m");
    for a in &mut axes {
        smooth_axis(a, &dts).unwrap();
        assert!(a.iter().all(|r| r.x.iter().all(|v| v.is_finite())));
        let eig = a[a.len() / 2].p.symmetric_eigenvalues();
        assert!(eig.iter().all(|&l| l >= -1e-9), "{eig}");
    }
}

/// The fast 6 ft trip after a 6 s still start.
fn late_fast_trip(seed: u64) -> (Vec<ImuSample>, TruthSample) {
    let sc = scenario::build(
        "there-and-back",
        &Options {
            speed: Speed::Fast,
            hold_s: Some(6.0),
            ..Options::default()
        },
    )
    .unwrap();
    let out = simulate(&SimSpec::new(sc, seed));
    (out.imu, *out.truth.last().unwrap())
}

/// Final position error (m), whether a zero-velocity update came in the second before the
/// move, and the estimator.
fn run_to_end(
    samples: &[ImuSample],
    truth: &TruthSample,
    settings: DeadReckoningSettings,
) -> (f64, bool, DeadReckoning) {
    let mut dr = DeadReckoning::new(settings);
    let mut still_before_move = false;
    for s in samples {
        let e = dr
            .update(s.t_ns, f32x3(s.gyro_rad_s), f32x3(s.accel_mps2))
            .unwrap();
        still_before_move |= e.still && (5_000_000_000..6_000_000_000).contains(&s.t_ns);
    }
    let p = dr.estimate().position_m;
    let err = (0..3)
        .map(|i| (f64::from(p[i]) - truth.position_m[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    (err, still_before_move, dr)
}

#[test]
fn a_gyro_bias_jump_while_still_is_learned_again() {
    // During the still start (at 1.5 s) the gyro's zero-rate output jumps by 2–3 °/s per
    // axis, the size of its turn-on spread (a reset, a supply glitch); then the fast trip.
    let jump_rad_s = [0.04, -0.03, 0.05];
    let never = DeadReckoningSettings {
        zupt: fusion_core::zupt::ZuptSettings {
            relearn_after_s: f32::INFINITY,
            relearn_vertical_after_s: f32::INFINITY,
            ..Default::default()
        },
        relevel_after_s: f32::INFINITY,
        ..DeadReckoningSettings::default()
    };
    for seed in 0..3 {
        let (clean, truth) = late_fast_trip(seed);
        let mut jumped = clean.clone();
        for s in jumped.iter_mut().filter(|s| s.t_ns >= 1_500_000_000) {
            for (w, j) in s.gyro_rad_s.iter_mut().zip(jump_rad_s) {
                *w += j;
            }
        }
        let (clean_err, _, clean_dr) = run_to_end(&clean, &truth, DeadReckoningSettings::default());
        // Nothing is learned again or relevelled on a clean run.
        assert_eq!(
            (clean_dr.zupt().bias_relearned(), clean_dr.relevels()),
            (0, 0),
            "seed {seed}"
        );
        let (err, still_before_move, dr) =
            run_to_end(&jumped, &truth, DeadReckoningSettings::default());
        let (stuck_err, stuck_still, _) = run_to_end(&jumped, &truth, never);
        println!(
            "seed {seed}: after the jump {err:.3} m (clean {clean_err:.3} m, never learning again {stuck_err:.1} m)"
        );
        assert!(err < 0.05, "seed {seed}: {err} m");
        assert!(still_before_move, "seed {seed}");
        assert_eq!(dr.zupt().bias_relearned(), 1, "seed {seed}");
        // The new bias is the old one plus the jump.
        let (b, b0) = (
            dr.zupt().gyro_bias_rad_s(),
            clean_dr.zupt().gyro_bias_rad_s(),
        );
        for i in 0..3 {
            assert!(
                (b[i] - b0[i] - jump_rad_s[i] as f32).abs() < 0.003,
                "seed {seed}: {b:?} {b0:?}"
            );
        }
        // Without it the detector never sees a still board again and the trip is lost.
        assert!(
            stuck_err > 10.0 && !stuck_still,
            "seed {seed}: {stuck_err} m"
        );
    }
}

/// The ENU bias variance of a board rocked back and forth for `rock_s` seconds at 0.7 Hz by
/// `amplitude_deg` about x (no linear acceleration, an ideal sensor at 225 Hz), after 2 s
/// still, with nothing measuring the bias while it rocks; (m/s²)² per ENU axis.
fn bias_variance_after_rocking(amplitude_deg: f64, rock_s: f64) -> [f32; 3] {
    let settings = DeadReckoningSettings {
        zupt_while_turning: false,
        moving_accel_sigma_mps2: 0.0,
        ..DeadReckoningSettings::default()
    };
    let mut dr = DeadReckoning::new(settings);
    let (a, w0) = (amplitude_deg.to_radians(), 2.0 * std::f64::consts::PI * 0.7);
    let g = f64::from(fusion_core::noise::G_MPS2);
    for k in 0..((2.0 + rock_s) * 225.0) as i64 {
        let t = k as f64 / 225.0;
        let (roll, rate) = if t < 2.0 {
            (0.0, 0.0)
        } else {
            (a * (w0 * (t - 2.0)).sin(), a * w0 * (w0 * (t - 2.0)).cos())
        };
        // Gravity in the body frame of a board rolled by `roll` about x.
        let accel = [0.0, g * roll.sin(), g * roll.cos()];
        dr.update((t * 1e9) as i64, f32x3([rate, 0.0, 0.0]), f32x3(accel))
            .unwrap();
    }
    dr.covariances().map(|p| p[(2, 2)])
}

/// Rocking by ±10° for 20 s leaves the ENU bias no more uncertain than the net rotation
/// allows: the gyro's scale error and the body-frame bias are fixed, so swinging back undoes
/// what swinging out did. As a random walk in the rotation rate, the variance would keep
/// growing with every swing (σ about 0.8 m/s² after 20 s), and the pushes of a board rocked in
/// the hand would move the bias and, through it, the position.
#[test]
fn rocking_back_and_forth_does_not_grow_the_bias_uncertainty() {
    let short = bias_variance_after_rocking(10.0, 1.0);
    let long = bias_variance_after_rocking(10.0, 20.0);
    // The bound at 10°: ((g·ε)² + σ_body²)·θ², σ_body the 0.49 m/s² prior.
    let s = DeadReckoningSettings::default();
    let ge = fusion_core::noise::G_MPS2 * s.gyro_scale_error;
    let bound = (ge * ge + s.body_bias_sigma_mps2.powi(2)) * 10f32.to_radians().powi(2);
    println!("bias variance after 1 s of rocking {short:?}, after 20 s {long:?}; bound {bound}");
    for (i, v) in long.iter().enumerate() {
        assert!(*v < 2.0 * bound, "axis {i}: {v} > 2 × {bound}");
    }
    assert!(
        long[1] < 3.0 * short[1].max(bound / 4.0),
        "{long:?} vs {short:?}"
    );
}

/// Pushed 0.4 m along x from rest (1 s at +0.4 m/s² and, with `stop`, 1 s at −0.4 m/s²),
/// then rolled back and forth by ±`rock_deg` at 1 Hz for 3 s, as a hand that keeps hold of
/// the board does; 225 Hz, ideal sensor. Returns the fraction of the rocking's samples with a
/// zero-velocity update and the final x position and velocity.
fn push_then_rock(stop: bool, rock_deg: f64) -> (f64, f32, f32) {
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    let (a, w0) = (rock_deg.to_radians(), 2.0 * std::f64::consts::PI);
    let g = f64::from(fusion_core::noise::G_MPS2);
    let rock_from_s = if stop { 4.0 } else { 3.0 };
    let (mut rocking, mut stopped) = (0, 0);
    let mut e = dr.estimate();
    for k in 0..((rock_from_s + 3.0) * 225.0) as i64 {
        let t = k as f64 / 225.0;
        let push = if (2.0..3.0).contains(&t) {
            0.4
        } else if stop && (3.0..4.0).contains(&t) {
            -0.4
        } else {
            0.0
        };
        let (roll, rate) = if t < rock_from_s {
            (0.0, 0.0)
        } else {
            let s = t - rock_from_s;
            (a * (w0 * s).sin(), a * w0 * (w0 * s).cos())
        };
        // Gravity in the body frame of a board rolled by `roll` about x, and the push.
        let accel = [push, g * roll.sin(), g * roll.cos()];
        e = dr
            .update((t * 1e9) as i64, f32x3([rate, 0.0, 0.0]), f32x3(accel))
            .unwrap();
        if t >= rock_from_s {
            rocking += 1;
            stopped += usize::from(e.still);
        }
    }
    (
        stopped as f64 / f64::from(rocking),
        e.position_m[0],
        e.velocity_mps[0],
    )
}

/// A board stopped by a hand that keeps rocking it is not still to the detector (its rate is
/// over 0.02 rad/s), but once its specific force has matched gravity for longer than a push
/// lasts it is turning on the spot, and gets zero-velocity updates; the same rocking while
/// gliding at 0.4 m/s does not stop the glide (the gate refuses). Rocked by ±2°, it swings
/// through 4°, which is as far as a rocking hand is taken to turn a board it holds.
#[test]
fn a_stop_the_hand_keeps_rocking_is_a_stop() {
    for (rock_deg, share) in [(1.0, 0.7), (2.0, 0.5)] {
        let (stopped, x_m, v_mps) = push_then_rock(true, rock_deg);
        println!(
            "held stop, ±{rock_deg}°: {stopped:.2} of the rocking stopped, x {x_m:.4} m, v {v_mps:.5} m/s"
        );
        assert!(stopped > share, "±{rock_deg}°: {stopped}");
        assert!(
            (x_m - 0.4).abs() < 0.01 && v_mps.abs() < 1e-3,
            "±{rock_deg}°: {x_m} {v_mps}"
        );
    }
    let (stopped, x_m, v_mps) = push_then_rock(false, 1.0);
    println!("glide: {stopped:.2} of the rocking stopped, x {x_m:.4} m, v {v_mps:.5} m/s");
    assert_eq!(stopped, 0.0);
    // 0.2 m while accelerating, then 3 s at 0.4 m/s.
    assert!(
        (x_m - 1.4).abs() < 0.05 && (v_mps - 0.4).abs() < 0.02,
        "{x_m} {v_mps}"
    );
}

/// `text`'s segments on the register model with datasheet noise, part `seed`.
fn on_segments(text: &str, seed: u64) -> SimOutput {
    let sc = scenario::Scenario {
        name: "segments".into(),
        trajectory: scenario::parse_segments(text).unwrap().build(),
        truth: host_sim::trace::GroundTruth::default(),
    };
    simulate(&SimSpec::new(sc, seed))
}

/// Final and worst position error (m) of `settings` over `out`, and the estimator.
fn errors_along(out: &SimOutput, settings: DeadReckoningSettings) -> (f64, f64, DeadReckoning) {
    let mut dr = DeadReckoning::new(settings);
    let (mut err, mut worst) = (0.0, 0.0_f64);
    for (s, truth) in out.imu.iter().zip(&out.truth) {
        let p = dr
            .update(s.t_ns, f32x3(s.gyro_rad_s), f32x3(s.accel_mps2))
            .unwrap()
            .position_m;
        err = (0..3)
            .map(|i| (f64::from(p[i]) - truth.position_m[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(err);
    }
    (err, worst, dr)
}

/// Asserts that the default estimator ends `text`'s segments within `final_m` of the truth and
/// is never more than `worst_m` off, on part seeds 0–2.
fn ends_within(what: &str, text: &str, final_m: f64, worst_m: f64) {
    for seed in 0..3 {
        let (err, worst, _) =
            errors_along(&on_segments(text, seed), DeadReckoningSettings::default());
        println!("{what}, seed {seed}: error {err:.3} m, worst {worst:.3} m");
        assert!(
            err < final_m && worst < worst_m,
            "{what}, seed {seed}: {err} m, worst {worst} m"
        );
    }
}

/// Final and worst position error (m) of `settings` on a knock: the still board tipped by
/// 20° about x in 30 ms, faster than the ±500 °/s full scale, so that the gyro sees about
/// two thirds of it; 3 s later turned back level in 1 s, and after 2 s still pushed 0.4 m
/// along x (register model, datasheet noise). Also the estimator.
fn knocked(settings: DeadReckoningSettings, seed: u64) -> (f64, f64, DeadReckoning) {
    let out = on_segments(
        "hold 3\nrotate 20 0 0 in 0.03\nhold 3\nrotate 0 0 0 in 1\nhold 2\nmove 0.4 0 0 in 2\nhold 3\n",
        seed,
    );
    let peak_dps = out
        .imu
        .iter()
        .map(|s| s.gyro_rad_s[0].abs().to_degrees())
        .fold(0.0, f64::max);
    // Clipped: the knock's own peak rate is about 890 °/s.
    assert!(
        (499.0..501.0).contains(&peak_dps),
        "seed {seed}: {peak_dps} °/s"
    );
    errors_along(&out, settings)
}

/// After a knock gravity turned by more than the gyro says, beyond what any bias in doubt
/// explains. Taken as a measurement of the body-frame accelerometer bias, it made a bias of
/// about 2.7 m/s² (prior 0.49) and the trip ended 10–12 m away; the reading is refused and the
/// tilt levelled again at once (the board is still: the reading is a still one). Without the
/// body-bias estimate, the orientation disagrees with the still accelerometer steadily, and
/// after 2 s the tilt is levelled again; that check took the ENU bias estimate into the
/// disagreement, which followed it while the board seemed to accelerate, so it never saw a
/// steady one and the trip ended 38–39 m away.
#[test]
fn a_knock_past_the_gyro_full_scale_is_levelled_again() {
    let without_body_bias = DeadReckoningSettings {
        body_bias_sigma_mps2: 0.0,
        ..DeadReckoningSettings::default()
    };
    for seed in 0..3 {
        let (err, worst, dr) = knocked(DeadReckoningSettings::default(), seed);
        let body_bias = dr.body_accel_bias_mps2();
        println!(
            "seed {seed}: error {err:.3} m (worst {worst:.3} m), {} refused, {} relevelled, body bias {body_bias:?} m/s²",
            dr.body_bias().refused(),
            dr.relevels()
        );
        assert!(
            err < 0.03 && worst < 0.2,
            "seed {seed}: {err} m, worst {worst} m"
        );
        assert_eq!(
            (dr.body_bias().refused(), dr.relevels()),
            (1, 1),
            "seed {seed}"
        );
        assert!(
            body_bias.iter().all(|b| b.abs() < 0.2),
            "seed {seed}: {body_bias:?}"
        );
        let (err, worst, dr) = knocked(without_body_bias, seed);
        println!(
            "  without the body bias: error {err:.3} m (worst {worst:.3} m), {} relevelled",
            dr.relevels()
        );
        // Two seconds at the tilt error's 1.5 m/s² before the relevel.
        assert!(
            err < 0.03 && worst < 3.0,
            "seed {seed}: {err} m, worst {worst} m"
        );
        assert_eq!(dr.relevels(), 1, "seed {seed}");
    }
}

/// Turned onto its side (90° about x, or about y, in 2 s), 3 s still, pushed 0.4 m along x in
/// 2 s, 3 s still (register model, datasheet noise). The part's offsets and scale errors make
/// |a| at rest 0.09 m/s² different on its side from flat, where the detector learned gravity:
/// beyond its 0.06 m/s² threshold, so nothing looked still there, no zero-velocity update
/// came, and the trip ended up to 0.7 m off. The detector learns gravity again at the new
/// attitude after 1 s steady and not rotating.
#[test]
fn a_board_turned_onto_its_side_stops_there() {
    for (axis, turn) in [("x", "90 0 0"), ("y", "0 90 0")] {
        let text = format!("hold 3\nrotate {turn} in 2\nhold 3\nmove 0.4 0 0 in 2\nhold 3\n");
        for seed in 0..3 {
            let out = on_segments(&text, seed);
            let (err, _, dr) = run_to_end(
                &out.imu,
                out.truth.last().unwrap(),
                DeadReckoningSettings::default(),
            );
            println!(
                "about {axis}, seed {seed}: error {err:.3} m, gravity {:.4} m/s² learned again {}×",
                dr.zupt().gravity_mps2(),
                dr.zupt().gravity_relearned()
            );
            assert!(err < 0.03, "about {axis}, seed {seed}: {err} m");
            assert!(
                dr.zupt().gravity_relearned() >= 1,
                "about {axis}, seed {seed}"
            );
        }
    }
}

/// Pushed 0.4 m along x and back, 3 s each way with 2 s still between, while being tilted
/// 30° about x (and back); pushed to (0.5, 0.5) m and back while turning 45° about the
/// vertical; pushed 0.4 m in 4 s while tilted 10° (register model, datasheet noise). Between
/// the ends of each move the board glides and its specific force matches gravity, which is
/// how a board a hand keeps rocking at a stop looks too; the turn makes its velocity
/// uncertain enough for the gate to take the glide for a stop. Taken as one, the trips ended
/// up to 1.2 m (tilted), 2.0 m (turned) and 0.7 m (slowly tilted) away, 0.6–3.1 m at worst. A
/// board turned by more than a rocking hand's swing since the last sign of a push is not
/// stopped.
#[test]
fn a_board_tilted_or_turned_while_it_glides_is_not_stopped() {
    for (what, text) in [
        (
            "tilted",
            "hold 3\nmove 0.4 0 0 rotate 30 0 0 in 3\nhold 2\nmove 0 0 0 rotate 0 0 0 in 3\nhold 3\n",
        ),
        (
            "turned",
            "hold 3\nmove 0.5 0.5 0 rotate 0 0 45 in 3\nhold 2\nmove 0 0 0 rotate 0 0 0 in 3\nhold 3\n",
        ),
        (
            "slowly tilted",
            "hold 3\nmove 0.4 0 0 rotate 10 0 0 in 4\nhold 2\nmove 0 0 0 rotate 0 0 0 in 4\nhold 3\n",
        ),
        (
            "tilted and back in two pushes",
            "hold 3\nmove 0.3 0 0 rotate 20 0 0 in 1.5\nmove 0.6 0 0 rotate 0 0 0 in 1.5\nhold 2\nmove 0 0 0 in 2\nhold 3\n",
        ),
    ] {
        ends_within(what, text, 0.05, 0.4);
    }
}

/// Pushed 0.4 m along x, turned 90° about the vertical on the spot as soon as it stops, and
/// pushed 0.4 m along y (register model, datasheet noise): no moment is still, so the turn is
/// taken for one on the spot only because the filter knew the board had stopped (its velocity
/// consistent with zero, and known well enough to have refused a 0.2 m/s glide) when the push
/// ended. Integrated blind, the turn left the bias doubt that let the second push be read as
/// a bias and its glide stopped: 1.6 m off.
#[test]
fn a_board_turned_on_the_spot_as_soon_as_it_stops_stays_there() {
    let text = "hold 3\nmove 0.4 0 0 in 2\nrotate 0 0 90 in 2\nmove 0.4 0.4 0 in 2\nhold 3\n";
    ends_within("turned on the spot", text, 0.03, 0.1);
}

/// Pushed 0.4 m along x while tilted 20° about x, held there 1.5 s by a hand that rocks it by
/// 1.5° at 1 Hz, then pushed back level (register model, datasheet noise). The tilt leaves the
/// velocity too uncertain to call the end of the push a stop, but the rocking turns the board
/// by less than 4° since, as a hand holding it does: the hold is one. Without that the trips
/// ended 5.6–8.7 cm off (worst 0.37–0.55 m). Part seeds 3–5 end 5–12 cm off either way.
#[test]
fn a_board_held_at_a_new_tilt_is_held() {
    let text = "hold 3\nmove 0.4 0 0 rotate 20 0 0 in 2\nmove 0.4 0 0 rotate 20 0 0 in 1.5 wobble 1.5 1 0.5 0.5 0.7\nmove 0 0 0 rotate 0 0 0 in 2\nhold 3\n";
    ends_within("held at a tilt", text, 0.03, 0.15);
}
