//! Orientation accuracy against host-sim ground truth: the figures, on simulated
//! ICM-20948s with datasheet noise (white noise, bias instability and random walk on every
//! axis, the DLPF, quantisation, the sample-clock error, magnetometer noise with per-part
//! hard and soft iron), averaged over ten seeds.
//!
//! Each test prints a table of every filter beside the AHRS; the README's accuracy table is
//! that output (`cargo test -p fusion-core --release --test orientation_accuracy --
//! --nocapture`).
//!
//! Timing: a driver knows only the corrected output data rate, so every filter steps with
//! `dt = 1 / corrected_odr_hz`, not with the simulator's true timestamps.

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::complementary::{Complementary, LabComplementary};
use fusion_core::convention::wrap_pi;
use fusion_core::gyro_integration::{LabEulerIntegrator, QuaternionIntegrator};
use fusion_core::mag_calibration::{EllipsoidFit, MagCalibration};
use fusion_core::tilt::roll_pitch_from_accel;
use host_sim::motion::Trajectory;
use host_sim::quick::{SimOutput, SimSpec, simulate};
use host_sim::scenario::{self, Options, Scenario};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Ten parts.
const SEEDS: std::ops::Range<u64> = 1..11;

/// One simulated run, in the filters' `f32`.
struct Run {
    gyro: Vec<Vector3<f32>>,
    accel: Vec<Vector3<f32>>,
    mag: Vec<Option<Vector3<f32>>>,
    truth: Vec<UnitQuaternion<f32>>,
    moving: Vec<bool>,
    dt_s: f32,
    /// True declination of the simulated Earth field, degrees.
    declination_deg: f32,
}

fn v32(v: [f64; 3]) -> Vector3<f32> {
    Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

fn run(spec: &SimSpec) -> Run {
    let out: SimOutput = simulate(spec);
    let e = spec.errors.earth_field.enu_ut;
    Run {
        gyro: out.imu.iter().map(|s| v32(s.gyro_rad_s)).collect(),
        accel: out.imu.iter().map(|s| v32(s.accel_mps2)).collect(),
        mag: out.imu.iter().map(|s| s.mag_ut.map(v32)).collect(),
        truth: out
            .truth
            .iter()
            .map(|t| {
                let [w, x, y, z] = t.q_nb;
                UnitQuaternion::new_normalize(Quaternion::new(
                    w as f32, x as f32, y as f32, z as f32,
                ))
            })
            .collect(),
        moving: out
            .truth
            .iter()
            .map(|t| t.gyro_rad_s.iter().any(|w| w.abs() > 1e-9))
            .collect(),
        dt_s: (1.0 / out.corrected_odr_hz) as f32,
        declination_deg: (e[0].atan2(e[1])).to_degrees() as f32,
    }
}

/// The setting: datasheet noise (white noise, bias instability and random walk on
/// every axis) without per-part accelerometer and gyro errors; the magnetometer keeps its
/// per-part hard and soft iron, which the heading tests calibrate out.
fn noise_spec(scenario: Scenario, seed: u64) -> SimSpec {
    let mut spec = SimSpec::new(scenario, seed);
    spec.errors.gyro = spec.errors.gyro.noise_only();
    spec.errors.accel = spec.errors.accel.noise_only();
    spec
}

fn named(name: &str, seed: u64) -> Run {
    run(&noise_spec(
        scenario::build(name, &Options::default()).unwrap(),
        seed,
    ))
}

/// The angle between estimated and true gravity in the body frame, degrees: the tilt
/// error, independent of heading.
fn tilt_error_deg(est: &UnitQuaternion<f32>, truth: &UnitQuaternion<f32>) -> f32 {
    let a = est.inverse() * Vector3::z();
    let b = truth.inverse() * Vector3::z();
    a.angle(&b).to_degrees()
}

/// Heading error of body x, degrees, wrapped to ±180°.
fn heading_error_deg(est: &UnitQuaternion<f32>, truth: &UnitQuaternion<f32>) -> f32 {
    let yaw = |q: &UnitQuaternion<f32>| {
        let x = q * Vector3::x();
        x.y.atan2(x.x)
    };
    wrap_pi(yaw(est) - yaw(truth)).to_degrees()
}

fn rms(v: impl Iterator<Item = f32>) -> f32 {
    let (s, n) = v.fold((0.0_f64, 0_usize), |(s, n), x| {
        (s + f64::from(x * x), n + 1)
    });
    (s / n.max(1) as f64).sqrt() as f32
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len() as f32
}

/// Every filter of the comparison, as "attitude after this sample".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Filter {
    AccelOnly,
    LabGyro,
    GyroOnly,
    LabComplementary,
    Complementary,
    Ahrs,
}

impl Filter {
    const ALL: [Self; 6] = [
        Self::AccelOnly,
        Self::LabGyro,
        Self::GyroOnly,
        Self::LabComplementary,
        Self::Complementary,
        Self::Ahrs,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::AccelOnly => "accelerometer only",
            Self::LabGyro => "gyro only (lab, per axis)",
            Self::GyroOnly => "gyro only (quaternion)",
            Self::LabComplementary => "lab complementary (0.98)",
            Self::Complementary => "complementary (tau 1 s)",
            Self::Ahrs => "AHRS (6-axis)",
        }
    }

    /// Runs over `r` and returns the attitude after each sample.
    fn attitudes(self, r: &Run) -> Vec<UnitQuaternion<f32>> {
        let n = r.gyro.len();
        let first_tilt = roll_pitch_from_accel(&r.accel[0]).unwrap().to_quaternion();
        match self {
            Self::AccelOnly => r
                .accel
                .iter()
                .map(|a| roll_pitch_from_accel(a).unwrap().to_quaternion())
                .collect(),
            Self::LabGyro => {
                let rp = roll_pitch_from_accel(&r.accel[0]).unwrap();
                let mut f = LabEulerIntegrator::new(rp.with_yaw(0.0));
                (0..n)
                    .map(|i| f.update(&r.gyro[i], r.dt_s).to_quaternion())
                    .collect()
            }
            Self::GyroOnly => {
                // Started from the first accelerometer sample, as every filter here.
                let mut f = QuaternionIntegrator::new(first_tilt);
                (0..n).map(|i| f.update(&r.gyro[i], r.dt_s)).collect()
            }
            Self::LabComplementary => {
                let mut f = LabComplementary::default();
                (0..n)
                    .map(|i| f.update(&r.gyro[i], &r.accel[i], r.dt_s).to_quaternion())
                    .collect()
            }
            Self::Complementary => {
                let mut f = Complementary::new(1.0);
                (0..n)
                    .map(|i| {
                        f.update(&r.gyro[i], &r.accel[i], r.dt_s);
                        f.quaternion()
                    })
                    .collect()
            }
            Self::Ahrs => {
                let mut f = Ahrs::new(AhrsSettings::default());
                (0..n)
                    .map(|i| {
                        f.update(r.gyro[i], r.accel[i], None, r.dt_s);
                        f.quaternion()
                    })
                    .collect()
            }
        }
    }
}

/// `tilt-steps` (0 → 45 → 90 → 0° about x, then about y, 3 s holds): RMS tilt error in the
/// holds and in the moves, per filter, averaged over the seeds.
#[test]
fn tilt_steps_tilt_error() {
    let runs: Vec<Run> = SEEDS.map(|s| named("tilt-steps", s)).collect();
    println!(
        "\ntilt-steps, RMS tilt error (deg), mean of {} seeds",
        runs.len()
    );
    println!("{:<28} {:>8} {:>8}", "filter", "holds", "moves");
    let mut ahrs = (0.0, 0.0);
    for f in Filter::ALL {
        let (mut holds, mut moves) = (vec![], vec![]);
        for r in &runs {
            let est = f.attitudes(r);
            let err: Vec<(f32, bool)> = est
                .iter()
                .zip(&r.truth)
                .zip(&r.moving)
                .map(|((e, t), m)| (tilt_error_deg(e, t), *m))
                .collect();
            holds.push(rms(err.iter().filter(|e| !e.1).map(|e| e.0)));
            moves.push(rms(err.iter().filter(|e| e.1).map(|e| e.0)));
            for e in &est {
                assert!((e.norm() - 1.0).abs() < 1e-4 && e.coords.iter().all(|c| c.is_finite()));
            }
        }
        println!(
            "{:<28} {:>8.3} {:>8.3}",
            f.name(),
            mean(&holds),
            mean(&moves)
        );
        if f == Filter::Ahrs {
            ahrs = (mean(&holds), mean(&moves));
        }
    }
    assert!(
        ahrs.0 <= 0.5,
        "AHRS RMS tilt error in the holds {} deg",
        ahrs.0
    );
    assert!(
        ahrs.1 <= 2.0,
        "AHRS RMS tilt error in the moves {} deg",
        ahrs.1
    );
}

/// A full turn about body y from level: through +90° and −90° pitch (and upside down) at
/// 30 °/s. The AHRS never produces a NaN, stays unit length and keeps tracking.
#[test]
fn through_ninety_degrees_pitch() {
    let trajectory = Trajectory::builder()
        .hold(2.0)
        .rotate_at(
            Vector3::y(),
            2.0 * std::f64::consts::PI,
            30f64.to_radians(),
            1.0,
        )
        .hold(2.0)
        .build();
    let scenario = Scenario {
        name: "pitch-loop".into(),
        trajectory,
        truth: host_sim::trace::GroundTruth::default(),
    };
    let mut worst = vec![];
    for seed in SEEDS {
        let r = run(&noise_spec(scenario.clone(), seed));
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        let mut max_err = 0.0_f32;
        let mut max_pitch = 0.0_f32;
        for i in 0..r.gyro.len() {
            ahrs.update(r.gyro[i], r.accel[i], None, r.dt_s);
            let q = ahrs.quaternion();
            assert!(
                q.coords.iter().all(|c| c.is_finite()),
                "seed {seed}, sample {i}"
            );
            assert!((q.norm() - 1.0).abs() < 1e-5);
            let e = ahrs.euler();
            assert!(e.roll_rad.is_finite() && e.pitch_rad.is_finite() && e.yaw_rad.is_finite());
            max_pitch = max_pitch.max(e.pitch_rad.to_degrees().abs());
            max_err = max_err.max(tilt_error_deg(&q, &r.truth[i]));
        }
        assert!(
            max_pitch > 89.0,
            "the loop passed through 90° ({max_pitch})"
        );
        worst.push(max_err);
    }
    println!("\npitch loop: worst tilt error per seed (deg) {worst:.3?}");
    assert!(worst.iter().all(|&e| e < 1.0), "{worst:?}");
}

/// `stationary`, 10 minutes lying flat: roll/pitch drift, and heading drift with and
/// without the magnetometer. Drift is the largest change of the estimate from its value
/// 10 s in (after the start-up transient).
#[test]
fn stationary_ten_minutes_drift() {
    let opts = Options {
        duration_s: Some(600.0),
        ..Options::default()
    };
    let (mut tilt, mut head_mag, mut head_gyro) = (vec![], vec![], vec![]);
    for seed in SEEDS {
        let r = run(&noise_spec(
            scenario::build("stationary", &opts).unwrap(),
            seed,
        ));
        let settle = (10.0 / r.dt_s) as usize;
        for (use_mag, out) in [(true, &mut head_mag), (false, &mut head_gyro)] {
            let mut ahrs = Ahrs::new(AhrsSettings::default());
            let (mut start, mut max_tilt, mut max_head) = (None, 0.0_f32, 0.0_f32);
            for i in 0..r.gyro.len() {
                let mag = if use_mag { r.mag[i] } else { None };
                ahrs.update(r.gyro[i], r.accel[i], mag, r.dt_s);
                if i < settle {
                    continue;
                }
                let q = ahrs.quaternion();
                let q0 = *start.get_or_insert(q);
                max_tilt = max_tilt.max(tilt_error_deg(&q, &r.truth[i]));
                max_head = max_head.max(heading_error_deg(&q, &q0).abs());
            }
            out.push(max_head);
            if use_mag {
                tilt.push(max_tilt);
            }
        }
    }
    let worst = |v: &[f32]| v.iter().copied().fold(0.0_f32, f32::max);
    println!(
        "\nstationary 10 min, AHRS drift (deg), mean (worst) of {} seeds",
        tilt.len()
    );
    println!(
        "roll/pitch (vs truth)          {:>7.3} ({:.3})",
        mean(&tilt),
        worst(&tilt)
    );
    println!(
        "heading with magnetometer      {:>7.3} ({:.3})",
        mean(&head_mag),
        worst(&head_mag)
    );
    println!(
        "heading without magnetometer   {:>7.3} ({:.3})",
        mean(&head_gyro),
        worst(&head_gyro)
    );
    assert!(mean(&tilt) <= 0.2, "roll/pitch drift {} deg", mean(&tilt));
    assert!(
        mean(&head_mag) <= 2.0,
        "heading drift with the magnetometer {} deg",
        mean(&head_mag)
    );
}

/// Hard and soft iron of one part (seed) from host-sim's `mag-sweep` (full turns about body
/// x, y, z and three diagonals at 90 °/s).
fn calibrate_mag(seed: u64) -> MagCalibration {
    let r = named("mag-sweep", seed);
    let mut fit = EllipsoidFit::new();
    // The magnetometer runs at 100 Hz and is held at the ODR: take each new value once.
    let mut last = None;
    for m in r.mag.iter().flatten() {
        if last != Some(*m) {
            fit.add(m);
            last = Some(*m);
        }
    }
    fit.solve().unwrap()
}

/// `rotate-in-place` (a slow 360° yaw turn with holds): heading error against the truth,
/// with the magnetometer after hard/soft-iron calibration from a sweep of the same part,
/// and the simulated Earth field's declination given to the filter.
#[test]
fn rotate_in_place_heading_error() {
    let (mut ahrs_err, mut raw_err, mut gyro_err, mut compass_err) =
        (vec![], vec![], vec![], vec![]);
    for seed in SEEDS {
        let cal = calibrate_mag(seed);
        let r = named("rotate-in-place", seed);
        let settings = AhrsSettings {
            declination_deg: r.declination_deg,
            ..AhrsSettings::default()
        };
        let compass = fusion_core::compass::Compass::new(r.declination_deg);
        for (calibrated, out) in [(true, &mut ahrs_err), (false, &mut raw_err)] {
            let mut ahrs = Ahrs::new(settings);
            let mut errs = vec![];
            for i in 0..r.gyro.len() {
                let mag = r.mag[i].map(|m| if calibrated { cal.apply(&m) } else { m });
                ahrs.update(r.gyro[i], r.accel[i], mag, r.dt_s);
                errs.push(heading_error_deg(&ahrs.quaternion(), &r.truth[i]));
            }
            out.push(rms(errs.into_iter()));
        }
        // Gyro only from the true start heading, and the compass on its own.
        let mut gyro = QuaternionIntegrator::new(r.truth[0]);
        let mut g = vec![];
        let mut c = vec![];
        for i in 0..r.gyro.len() {
            g.push(heading_error_deg(
                &gyro.update(&r.gyro[i], r.dt_s),
                &r.truth[i],
            ));
            let m = cal.apply(&r.mag[i].unwrap());
            let yaw = compass.yaw_rad(&r.accel[i], &m).unwrap();
            let x = r.truth[i] * Vector3::x();
            c.push(wrap_pi(yaw - x.y.atan2(x.x)).to_degrees());
        }
        gyro_err.push(rms(g.into_iter()));
        compass_err.push(rms(c.into_iter()));
    }
    println!(
        "\nrotate-in-place, RMS heading error (deg), mean of {} seeds",
        ahrs_err.len()
    );
    println!(
        "AHRS, calibrated magnetometer       {:>7.3}",
        mean(&ahrs_err)
    );
    println!(
        "AHRS, uncalibrated magnetometer     {:>7.3}",
        mean(&raw_err)
    );
    println!(
        "compass alone, calibrated           {:>7.3}",
        mean(&compass_err)
    );
    println!(
        "gyro only (from the true heading)   {:>7.3}",
        mean(&gyro_err)
    );
    assert!(
        mean(&ahrs_err) <= 3.0,
        "AHRS heading error {} deg",
        mean(&ahrs_err)
    );
    assert!(mean(&raw_err) > mean(&ahrs_err), "calibration helps");
}
