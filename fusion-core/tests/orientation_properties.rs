//! Properties of the AHRS on arbitrary input: finite input never fails and keeps a unit
//! quaternion; non-finite input is flagged and never gets into the state.

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use nalgebra::Vector3;
use proptest::prelude::*;

fn vector(range: f32) -> impl Strategy<Value = Vector3<f32>> {
    // Zero vectors and exact axes are the interesting corners; mix them in.
    prop_oneof![
        1 => Just(Vector3::zeros()),
        1 => (0..3_usize, -range..range).prop_map(|(i, x)| {
            let mut v = Vector3::zeros();
            v[i] = x;
            v
        }),
        6 => (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector3::new(x, y, z)),
    ]
}

/// One update's input: gyro (±2000 °/s), accel (±16 g), optional mag (±4900 µT), dt.
fn sample() -> impl Strategy<Value = (Vector3<f32>, Vector3<f32>, Option<Vector3<f32>>, f32)> {
    (
        vector(35.0),
        vector(160.0),
        proptest::option::of(vector(4900.0)),
        prop_oneof![Just(0.0_f32), 0.0_f32..1.0],
    )
}

fn non_finite() -> impl Strategy<Value = f32> {
    prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)]
}

proptest! {
    #[test]
    fn finite_input_never_fails(samples in proptest::collection::vec(sample(), 1..200)) {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        for (g, a, m, dt) in samples {
            let flags = ahrs.update(g, a, m, dt);
            prop_assert!(!flags.non_finite_input);
            let q = ahrs.quaternion();
            prop_assert!(q.coords.iter().all(|c| c.is_finite()));
            prop_assert!((q.norm() - 1.0).abs() < 1e-4, "|q| = {}", q.norm());
            let e = ahrs.euler();
            prop_assert!(e.roll_rad.is_finite() && e.pitch_rad.is_finite() && e.yaw_rad.is_finite());
            prop_assert!(ahrs.gyro_bias_rad_s().iter().all(|b| b.abs() <= 0.1));
            prop_assert!(ahrs.linear_accel_nav_mps2().iter().all(|c| c.is_finite()));
        }
    }

    #[test]
    fn non_finite_input_is_flagged_and_kept_out(
        warmup in proptest::collection::vec(sample(), 1..20),
        bad in non_finite(),
        which in 0..10_usize,
    ) {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        for (g, a, m, dt) in warmup {
            ahrs.update(g, a, m, dt);
        }
        let before = ahrs.clone();
        let (mut g, mut a, mut m, mut dt) =
            (Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 9.8), Vector3::new(0.0, 20.0, -40.0), 0.01);
        match which {
            0..=2 => g[which] = bad,
            3..=5 => a[which - 3] = bad,
            6..=8 => m[which - 6] = bad,
            _ => dt = bad,
        }
        let flags = ahrs.update(g, a, Some(m), dt);
        prop_assert!(flags.non_finite_input);
        let q = ahrs.quaternion();
        prop_assert!(q.coords.iter().all(|c| c.is_finite()));
        prop_assert!(ahrs.accel_mps2().iter().all(|c| c.is_finite()));
        prop_assert!(ahrs.gyro_bias_rad_s().iter().all(|c| c.is_finite()));
        if which <= 2 || which == 9 {
            // A bad gyro or period skips the sample altogether.
            prop_assert_eq!(q, before.quaternion());
        }
        if (3..=5).contains(&which) {
            prop_assert!(flags.accel_ignored);
        }
        if (6..=8).contains(&which) {
            prop_assert!(flags.mag_ignored);
        }
    }
}
