//! Orientation on the lab's real tilt recordings (`cbeaver__18_degrees`,
//! `cbeaver__forward_tilt`): accelerometer-only, gyro-only, the lab's complementary blend,
//! the time-constant complementary filter and the AHRS, side by side.
//!
//! These recordings were polled at about 3 Hz (a sleep in the recording loop), so a tilt
//! that takes a fraction of a second falls between two or three samples: the gyro's
//! integral cannot follow it, and the AHRS has to notice and recover (its acceleration
//! rejection times out and it trusts gravity again). The accelerometer is the reference.
//!
//! `RECKON_SHARED_DIR=/work/shared cargo test -p reckon-tests --release --test
//! orientation_shared -- --ignored --nocapture`

use std::fmt::Write as _;

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::complementary::{Complementary, LabComplementary};
use fusion_core::gyro_integration::LabEulerIntegrator;
use fusion_core::tilt::{
    lab_tilt_rad, roll_pitch_from_accel, tilt_from_level_rad, tilt_of_attitude_rad,
};
use host_sim::trace::Trace;
use nalgebra::Vector3;

struct Tilts {
    accel: Vec<f32>,
    lab_accel: Vec<f32>,
    lab_gyro: Vec<f32>,
    lab_complementary: Vec<f32>,
    complementary: Vec<f32>,
    ahrs: Vec<f32>,
}

fn tilts(name: &str) -> Tilts {
    let dir = reckon_tests::shared_dir()
        .expect("the shared data folder (set RECKON_SHARED_DIR)")
        .join("traces");
    let trace = Trace::load(dir.join(format!("{name}.csv"))).unwrap_or_else(|e| panic!("{e}"));
    let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let mut t = Tilts {
        accel: vec![],
        lab_accel: vec![],
        lab_gyro: vec![],
        lab_complementary: vec![],
        complementary: vec![],
        ahrs: vec![],
    };
    let mut lab_gyro = LabEulerIntegrator::default();
    let mut lab_cf = LabComplementary::default();
    let mut cf = Complementary::new(1.0);
    let mut ahrs = Ahrs::new(AhrsSettings::default());
    let mut last_ns = trace.samples[0].t_ns;
    for s in &trace.samples {
        let dt = ((s.t_ns - last_ns) as f64 * 1e-9) as f32;
        last_ns = s.t_ns;
        let (g, a) = (v(s.gyro_rad_s), v(s.accel_mps2));
        let rp = roll_pitch_from_accel(&a).unwrap();
        t.accel.push(tilt_from_level_rad(&a).unwrap().to_degrees());
        t.lab_accel.push(lab_tilt_rad(&rp).to_degrees());
        let e = lab_gyro.update(&g, dt);
        t.lab_gyro.push(e.roll_rad.hypot(e.pitch_rad).to_degrees());
        let e = lab_cf.update(&g, &a, dt);
        t.lab_complementary
            .push(e.roll_rad.hypot(e.pitch_rad).to_degrees());
        cf.update(&g, &a, dt);
        t.complementary
            .push(tilt_of_attitude_rad(&cf.quaternion()).to_degrees());
        let flags = ahrs.update(g, a, None, dt);
        assert!(!flags.non_finite_input);
        t.ahrs
            .push(tilt_of_attitude_rad(&ahrs.quaternion()).to_degrees());
    }
    t
}

/// Mean of the last `n` values.
fn tail_mean(v: &[f32], n: usize) -> f32 {
    v[v.len() - n..].iter().sum::<f32>() / n as f32
}

fn report(name: &str, t: &Tilts) {
    let n = 9; // the last 3 s
    let mut out = format!("\n{name}: tilt over the last 3 s (deg)\n");
    for (label, v) in [
        ("accelerometer", &t.accel),
        ("lab sqrt(roll^2+pitch^2), accel", &t.lab_accel),
        ("gyro only (lab, per axis)", &t.lab_gyro),
        ("lab complementary (0.98)", &t.lab_complementary),
        ("complementary (tau 1 s)", &t.complementary),
        ("AHRS", &t.ahrs),
    ] {
        let _ = writeln!(out, "{label:<34} {:>7.2}", tail_mean(v, n));
    }
    print!("{out}");
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_eighteen_degree_tilt() {
    let t = tilts("cbeaver__18_degrees");
    report("cbeaver__18_degrees", &t);
    let accel = tail_mean(&t.accel, 9);
    // The file says 18°; the data reads about 17° (the sidecar's own check).
    assert!((accel - 18.0).abs() < 2.0, "accelerometer tilt {accel}");
    let ahrs = tail_mean(&t.ahrs, 9);
    assert!(
        (ahrs - accel).abs() < 1.0,
        "AHRS {ahrs} vs accelerometer {accel}"
    );
    // Level at the start.
    assert!(t.ahrs[..8].iter().all(|&x| x < 1.5), "{:?}", &t.ahrs[..8]);
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_forward_tilt_to_ninety_degrees() {
    let t = tilts("cbeaver__forward_tilt");
    report("cbeaver__forward_tilt", &t);
    let accel = tail_mean(&t.accel, 9);
    assert!((accel - 90.0).abs() < 3.0, "accelerometer tilt {accel}");
    let ahrs = tail_mean(&t.ahrs, 9);
    assert!(
        (ahrs - accel).abs() < 2.0,
        "AHRS {ahrs} vs accelerometer {accel}"
    );
    assert!(t.ahrs.iter().all(|x| x.is_finite()));
}
