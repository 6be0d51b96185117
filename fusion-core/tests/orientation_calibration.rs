//! Stillness detection and calibration on host-sim parts with the full datasheet error model
//! (turn-on biases, scale and cross-axis errors), checked against the biases and scale
//! factors the simulator drew for each part.

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::calibration::{AccelCalibration, Pose, SixPosition, StillAverager};
use fusion_core::convention::G_MPS2;
use fusion_core::stillness::{StillnessDetector, StillnessSettings};
use host_sim::errors::SensorErrors;
use host_sim::motion::{Trajectory, TrajectoryBuilder};
use host_sim::quick::{SimOutput, SimSpec, simulate};
use host_sim::scenario::{self, Options, Scenario};
use nalgebra::{UnitQuaternion, Vector3};

const SEEDS: std::ops::Range<u64> = 1..11;

fn v32(v: [f64; 3]) -> Vector3<f32> {
    Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

fn scenario(name: &str, trajectory: Trajectory) -> Scenario {
    Scenario {
        name: name.into(),
        trajectory,
        truth: host_sim::trace::GroundTruth::default(),
    }
}

/// Datasheet errors at a constant 25 °C (no thermal drift between the poses).
fn datasheet(s: Scenario, seed: u64) -> SimOutput {
    simulate(&SimSpec {
        errors: SensorErrors::datasheet().at_constant_temperature(25.0),
        ..SimSpec::new(s, seed)
    })
}

/// Averages the samples the detector calls still.
fn still_average(out: &SimOutput) -> StillAverager {
    let mut detector = StillnessDetector::<64>::new(StillnessSettings {
        // An uncalibrated gyro: its turn-on bias (up to ±5 °/s) must not hide stillness.
        gyro_rms_max_rad_s: 0.15,
        ..StillnessSettings::default()
    });
    let mut avg = StillAverager::new();
    for s in &out.imu {
        let (g, a) = (v32(s.gyro_rad_s), v32(s.accel_mps2));
        if detector.update(&g, &a) {
            avg.add(&g, &a);
        }
    }
    avg
}

/// The six poses as (roll, pitch) in degrees, and the pose each must be recognised as.
const POSES: [(f64, f64, usize, bool); 6] = [
    (0.0, 0.0, 2, true),
    (180.0, 0.0, 2, false),
    (0.0, -90.0, 0, true),
    (0.0, 90.0, 0, false),
    (90.0, 0.0, 1, true),
    (-90.0, 0.0, 1, false),
];

fn six_position(seed: u64) -> AccelCalibration {
    let mut six = SixPosition::new(G_MPS2);
    for (roll, pitch, axis, positive) in POSES {
        let q0 = UnitQuaternion::from_euler_angles(roll.to_radians(), pitch.to_radians(), 0.7);
        let t = TrajectoryBuilder::new(Vector3::zeros(), q0)
            .hold(4.0)
            .build();
        let avg = still_average(&datasheet(scenario("pose", t), seed));
        assert!(
            avg.count() > 700,
            "most of the 4 s hold is still: {}",
            avg.count()
        );
        let pose = six.add_pose(&avg.accel_mean_mps2()).unwrap();
        assert_eq!(pose, Pose { axis, positive });
    }
    six.solve().unwrap()
}

#[test]
fn six_position_recovers_each_parts_bias_and_scale() {
    let (mut bias_err, mut scale_err) = (0.0_f32, 0.0_f32);
    for seed in SEEDS {
        let cal = six_position(seed);
        let part = datasheet(
            scenario("probe", Trajectory::builder().hold(0.1).build()),
            seed,
        )
        .part;
        for i in 0..3 {
            bias_err = bias_err.max((cal.bias_mps2[i] - part.accel_bias_mps2[i] as f32).abs());
            scale_err = scale_err.max((cal.scale[i] - part.accel_matrix[i][i] as f32).abs());
        }
    }
    println!(
        "\nsix-position: worst bias error {bias_err:.5} m/s^2, worst scale error {scale_err:.6}"
    );
    // Turn-on biases are drawn with σ = 25/3 mg (0.08 m/s²); recovered to 0.5 mg.
    assert!(bias_err < 0.005, "{bias_err}");
    assert!(scale_err < 5e-4, "{scale_err}");
}

#[test]
fn gyro_bias_from_a_still_period() {
    let mut worst = 0.0_f32;
    for seed in SEEDS {
        let out = datasheet(
            scenario::build("stationary", &Options::default()).unwrap(),
            seed,
        );
        let avg = still_average(&out);
        assert!(avg.count() > 12_000, "{}", avg.count());
        let err = (avg.gyro_bias_rad_s() - v32(out.part.gyro_bias_rad_s)).norm();
        worst = worst.max(err);
    }
    println!(
        "\ngyro bias from 60 s still: worst error {:.4} deg/s",
        worst.to_degrees()
    );
    // Turn-on biases are σ = 5/3 °/s; recovered to 0.05 °/s. What is left is mostly the
    // bias's own random walk over the minute (3e-5 rad/s²/√Hz · √60 s ≈ 0.013 °/s).
    assert!(worst.to_degrees() < 0.05, "{}", worst.to_degrees());
}

/// On `there-and-back` (still, 1.8 m out, 2 s stop, back, still) the detector's "still" is
/// right: never while the board turns or its acceleration changes within the window by more
/// than 0.3 m/s², and most of the time it does neither. (A steady acceleration, or gliding
/// at constant velocity, looks like a tilted board at rest to an accelerometer window;
/// telling them apart takes the attitude or a velocity estimate.)
#[test]
fn stillness_detector_on_there_and_back() {
    const WINDOW: usize = 56;
    for seed in SEEDS {
        let mut spec = SimSpec::named("there-and-back", seed).unwrap();
        spec.errors.gyro = spec.errors.gyro.noise_only();
        spec.errors.accel = spec.errors.accel.noise_only();
        let out = simulate(&spec);
        let mut d = StillnessDetector::<WINDOW>::new(StillnessSettings::default());
        let turning =
            |t: &host_sim::trace::TruthSample| t.gyro_rad_s.iter().any(|w| w.abs() > 1e-9);
        let force = |t: &host_sim::trace::TruthSample| Vector3::from(t.accel_mps2);
        let (mut false_still, mut still_hits, mut still_total) = (0, 0, 0);
        for (i, s) in out.imu.iter().enumerate() {
            let said = d.update(&v32(s.gyro_rad_s), &v32(s.accel_mps2));
            if i < WINDOW {
                continue;
            }
            let window = &out.truth[i + 1 - WINDOW..=i];
            let spread = window
                .iter()
                .map(|t| (force(t) - force(&out.truth[i])).norm())
                .fold(0.0, f64::max);
            if said && (spread > 0.3 || window.iter().any(turning)) {
                false_still += 1;
            }
            // Truly still: no change at all in the window.
            if spread < 1e-9
                && !window.iter().any(turning)
                && window.iter().all(|t| t.velocity_mps == [0.0; 3])
            {
                still_total += 1;
                still_hits += usize::from(said);
            }
        }
        let recall = still_hits as f32 / still_total as f32;
        assert_eq!(false_still, 0, "seed {seed}: moving samples called still");
        assert!(
            recall > 0.95,
            "seed {seed}: only {recall} of the still time found"
        );
    }
}

/// With the full datasheet errors, calibrating first (six-position accelerometer, gyro bias
/// from the first still second) is what brings the AHRS near the noise-only figures.
#[test]
fn calibration_improves_the_ahrs_on_a_real_part() {
    let (mut raw, mut cal) = (vec![], vec![]);
    for seed in SEEDS {
        let accel_cal = six_position(seed);
        let out = datasheet(
            scenario::build("tilt-steps", &Options::default()).unwrap(),
            seed,
        );
        let dt = (1.0 / out.corrected_odr_hz) as f32;
        // The gyro bias from the first 2.5 s (the scenario holds still for 3 s).
        let mut first = StillAverager::new();
        for s in out.imu.iter().take((2.5 / f64::from(dt)) as usize) {
            first.add(&v32(s.gyro_rad_s), &v32(s.accel_mps2));
        }
        for (calibrated, errs) in [(false, &mut raw), (true, &mut cal)] {
            let mut ahrs = Ahrs::new(AhrsSettings::default());
            if calibrated {
                ahrs.set_gyro_bias_rad_s(first.gyro_bias_rad_s());
            }
            let mut sq = 0.0_f64;
            let mut n = 0;
            for (s, t) in out.imu.iter().zip(&out.truth) {
                let mut a = v32(s.accel_mps2);
                if calibrated {
                    a = accel_cal.apply(&a);
                }
                ahrs.update(v32(s.gyro_rad_s), a, None, dt);
                if t.gyro_rad_s.iter().all(|w| w.abs() < 1e-9) {
                    let q = t.q_nb;
                    let truth = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        q[0] as f32,
                        q[1] as f32,
                        q[2] as f32,
                        q[3] as f32,
                    ));
                    let e = (ahrs.quaternion().inverse() * Vector3::z())
                        .angle(&(truth.inverse() * Vector3::z()));
                    sq += f64::from(e.to_degrees().powi(2));
                    n += 1;
                }
            }
            errs.push((sq / f64::from(n)).sqrt() as f32);
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    println!(
        "\ntilt-steps with datasheet errors, AHRS RMS tilt error in the holds: uncalibrated {:.3} deg, calibrated {:.3} deg",
        mean(&raw),
        mean(&cal)
    );
    // What calibration leaves is the accelerometer's cross-axis error (σ 0.67 %, not
    // modelled by the six-position fit) and the gyro's scale error after each move.
    assert!(mean(&cal) < 0.25 * mean(&raw));
    assert!(mean(&cal) < 0.7, "{}", mean(&cal));
}
