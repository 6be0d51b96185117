//! The scenarios' ground truth is self-consistent: integrating the true angular rate gives
//! the true attitude, and integrating the true specific force (rotated into ENU, gravity
//! removed) twice gives the true position to 1e-6 m.

use host_sim::motion::Trajectory;
use host_sim::scenario::{self, Options, Speed};
use host_sim::trace::G_MPS2;
use nalgebra::{UnitQuaternion, Vector3};

/// Kinematic acceleration in ENU from the truth's body-frame specific force.
fn accel_n(t: &Trajectory, at: f64) -> Vector3<f64> {
    let s = t.state(at);
    s.q_nb * s.specific_force_b() - Vector3::new(0.0, 0.0, G_MPS2)
}

/// Largest position (m) and attitude (rad) error of strapdown integration of the truth.
fn integrate(t: &Trajectory) -> (f64, f64) {
    let h = 1e-3;
    let s0 = t.state(0.0);
    let (mut p, mut v, mut q) = (s0.position_m, s0.velocity_mps, s0.q_nb);
    let (mut max_p, mut max_q) = (0.0f64, 0.0f64);
    let n = (t.duration_s() / h).ceil() as usize + 100;
    for k in 0..n {
        let t0 = k as f64 * h;
        let (a0, am, a1) = (accel_n(t, t0), accel_n(t, t0 + h / 2.0), accel_n(t, t0 + h));
        // Simpson for v, and the matching exact-for-cubics rule for p.
        p += v * h + (a0 + am * 2.0) * (h * h / 6.0);
        v += (a0 + am * 4.0 + a1) * (h / 6.0);
        // Rotations in one segment are about a fixed body axis, so the Simpson mean rate
        // over the step gives the rotation exactly up to O(h⁵); a wobble's second axis adds
        // a coning error far below the bound at this step.
        let w = (t.state(t0).gyro_rad_s
            + t.state(t0 + h / 2.0).gyro_rad_s * 4.0
            + t.state(t0 + h).gyro_rad_s)
            / 6.0;
        q *= UnitQuaternion::from_scaled_axis(w * h);
        let truth = t.state(t0 + h);
        max_p = max_p.max((p - truth.position_m).norm());
        max_q = max_q.max(q.angle_to(&truth.q_nb));
    }
    (max_p, max_q)
}

#[test]
fn every_scenario_integrates_to_its_own_truth() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mixed.txt");
    std::fs::write(
        &file,
        "start 0.5 0 0 attitude 10 -5 30\nhold 1\nmove 1 1 0.2 rotate 20 10 -60 in 4\n\
         rotate 0 0 0 in 2 ramp 0.4\nmove 0.5 0 0 in 3\nhold 1\n\
         move 0 0.3 0 rotate 5 -3 10 in 1.5 wobble 2 4.5 1 0.5 0\nmove 0 0 0 in 1 wobble 1 7 0 0 1\n",
    )
    .unwrap();
    let mut names: Vec<String> = scenario::list()
        .iter()
        .filter(|i| i.name != "FILE")
        .map(|i| i.name.to_owned())
        .collect();
    names.push(file.to_str().unwrap().to_owned());
    for name in &names {
        for speed in [Speed::Slow, Speed::Fast] {
            let opts = Options {
                speed,
                duration_s: (name == "stationary").then_some(20.0),
                ..Options::default()
            };
            let s = scenario::build(name, &opts).unwrap();
            let (dp, dq) = integrate(&s.trajectory);
            assert!(dp < 1e-6, "{name} {speed:?}: position off by {dp} m");
            assert!(dq < 1e-6, "{name} {speed:?}: attitude off by {dq} rad");
        }
    }
}

#[test]
fn acceleration_is_continuous() {
    for info in scenario::list().iter().filter(|i| i.name != "FILE") {
        let s = scenario::build(info.name, &Options::default()).unwrap();
        let t = &s.trajectory;
        let h = 1e-4;
        let n = (t.duration_s() / h) as usize;
        let mut prev = accel_n(t, 0.0);
        for k in 1..n {
            let a = accel_n(t, k as f64 * h);
            // Peak jerk here is far below 100 m/s³, so a step of 1 cm/s² in 0.1 ms is a jump.
            assert!(
                (a - prev).norm() < 1e-2,
                "{}: acceleration jumps at {} s",
                info.name,
                k as f64 * h
            );
            prev = a;
        }
    }
}
