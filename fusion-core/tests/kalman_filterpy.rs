//! The Kalman filter, the process-noise forms, the smoother and the 1-D seed preset against
//! filterpy and scipy, on the same synthetic inputs (10 000 steps each).
//!
//! The reference CSVs in `tests/data/` were generated once by `bash bench/filterpy/run
//! reference` (filterpy 1.4.5, scipy's `expm` for Van Loan's integral). The inputs come from
//! a 64-bit LCG whose draws are exact doubles, rebuilt here bit for bit, so the two sides see
//! identical numbers and only the filters' arithmetic can differ. Agreement is asked to
//! 1e-6 relative to each column's scale (its largest magnitude), at every 10th step.

use fusion_core::kalman::KalmanFilter;
use fusion_core::process_noise as pn;
use fusion_core::seed::{Seed, SeedSettings};
use fusion_core::smoother::{StepRecord, rts_smooth};
use nalgebra::{Matrix1, Matrix1x3, Matrix2, Matrix2x3, Matrix3, Vector1, Vector2, Vector3};

const STEPS: usize = 10_000;
const TOLERANCE: f64 = 1e-6;

struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 * (1.0 / 9007199254740992.0)
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

/// Rows of a reference CSV keyed by step (`k` column), all other columns as f64.
fn reference(name: &str) -> (Vec<String>, Vec<(usize, Vec<f64>)>) {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut r = csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            let k = rec[0].parse().unwrap();
            let v = rec.iter().skip(1).map(|x| x.parse().unwrap()).collect();
            (k, v)
        })
        .collect();
    (header, rows)
}

/// Compares `ours[k]` with the reference rows, column by column, relative to each column's
/// largest magnitude. Returns the worst relative error seen.
fn compare(name: &str, ours: &[Option<Vec<f64>>]) -> f64 {
    let (header, rows) = reference(name);
    let cols = header.len() - 1;
    let scale: Vec<f64> = (0..cols)
        .map(|c| {
            rows.iter()
                .map(|(_, v)| v[c].abs())
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE)
        })
        .collect();
    let mut worst = 0.0_f64;
    assert!(rows.len() >= STEPS / 10 - 10, "{name}: {} rows", rows.len());
    for (k, want) in &rows {
        let got = ours[*k]
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: no step {k}"));
        for c in 0..cols {
            if want[c].is_nan() {
                assert!(
                    got[c].is_nan(),
                    "{name} step {k} {}: {} vs NaN",
                    header[c + 1],
                    got[c]
                );
                continue;
            }
            let rel = (got[c] - want[c]).abs() / scale[c];
            worst = worst.max(rel);
            assert!(
                rel <= TOLERANCE,
                "{name} step {k} column {}: {} vs filterpy {} (relative {rel:e})",
                header[c + 1],
                got[c],
                want[c]
            );
        }
    }
    worst
}

#[test]
fn seed_1d_matches_the_labs_filterpy_loop() {
    // The lab's filter as `seed` runs it: 1 s calibration, clamp, predict, update, damping.
    let mut settings = SeedSettings::<f64>::one_d_x();
    settings.damping = true;
    let mut seed = Seed::new(settings);
    let mut rng = Lcg(1);
    let mut ours = vec![None; STEPS];
    for (k, slot) in ours.iter_mut().enumerate() {
        let phase = k % 2000;
        let signal = if (500..600).contains(&phase) || (1600..1700).contains(&phase) {
            0.5
        } else if (600..700).contains(&phase) || (1500..1600).contains(&phase) {
            -0.5
        } else {
            0.0
        };
        let raw = 0.05 + signal + 0.02 * rng.sym();
        let t_ns = k as i64 * 10_000_000;
        let e = seed.update(t_ns, [0.0; 3], [raw, 0.0, 9.81]).unwrap();
        if !e.calibrating {
            let (pp, pv, pa) = seed.variances();
            *slot = Some(vec![
                e.position_m[0],
                e.velocity_mps[0],
                e.accel_mps2[0],
                pp[0],
                pv[0],
                pa[0],
            ]);
        }
    }
    let worst = compare("filterpy_seed1d.csv", &ours);
    println!("seed 1-D vs filterpy: worst relative difference {worst:e}");
}

#[test]
fn position_velocity_bias_with_inputs_and_two_kinds_of_update() {
    let mut rng = Lcg(2);
    let (n_a, k_b) = (2.2555e-3, 1.0e-4);
    let mut kf = KalmanFilter::new(
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-6, 1e-2)),
    )
    .unwrap();
    let mut ours = vec![None; STEPS];
    for (k, slot) in ours.iter_mut().enumerate() {
        let dt_ns = 4_000_000 + (rng.uniform() * 2_000_000.0) as i64;
        let dt = dt_ns as f64 / 1e9;
        let phase = k % 1000;
        let signal = if (300..400).contains(&phase) {
            0.4
        } else if (400..500).contains(&phase) {
            -0.4
        } else {
            0.0
        };
        let u = 0.02 + signal + 0.3 * rng.sym();
        let f = Matrix3::new(1.0, dt, -0.5 * dt * dt, 0.0, 1.0, -dt, 0.0, 0.0, 1.0);
        let b = Vector3::new(0.5 * dt * dt, dt, 0.0);
        let q = pn::position_velocity_bias(dt, n_a, k_b);
        kf.predict_with_input(&f, &b, &Vector1::new(u), &q).unwrap();
        let mut nis = f64::NAN;
        if k % 250 == 249 {
            let z = Vector2::new(0.1 * rng.sym(), 0.0);
            let h = Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
            let r = Matrix2::from_diagonal(&Vector2::new(1e-4, 1e-4));
            nis = kf.update(&z, &h, &r).unwrap().nis;
        } else if phase < 200 {
            let h = Matrix1x3::new(0.0, 1.0, 0.0);
            nis = kf
                .update(&Vector1::new(0.0), &h, &Matrix1::new(1e-4))
                .unwrap()
                .nis;
        }
        let x = kf.state();
        let p = kf.covariance();
        *slot = Some(vec![x[0], x[1], x[2], p[(0, 0)], p[(1, 1)], p[(2, 2)], nis]);
    }
    let worst = compare("filterpy_pvb.csv", &ours);
    println!("[p, v, b] vs filterpy: worst relative difference {worst:e}");
}

#[test]
fn rts_smoother_matches_filterpy() {
    let mut rng = Lcg(3);
    let mut kf = KalmanFilter::new(Vector3::zeros(), Matrix3::identity()).unwrap();
    let mut steps = Vec::with_capacity(STEPS);
    let mut dts = Vec::with_capacity(STEPS);
    let f_of = |dt: f64| Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
    for k in 0..STEPS {
        let dt_ns = 8_000_000 + (rng.uniform() * 4_000_000.0) as i64;
        let dt = dt_ns as f64 / 1e9;
        kf.predict(&f_of(dt), &pn::white_noise_jerk(dt, 0.5))
            .unwrap();
        let (x_pred, p_pred) = (*kf.state(), *kf.covariance());
        let phase = k % 400;
        let accel = if phase < 50 {
            0.3
        } else if phase < 100 {
            -0.3
        } else {
            0.0
        };
        let z = Vector1::new(accel + 0.2 * rng.sym());
        kf.update(&z, &Matrix1x3::new(0.0, 0.0, 1.0), &Matrix1::new(0.04))
            .unwrap();
        if k % 50 == 49 {
            let z = Vector1::new(0.05 * rng.sym());
            kf.update(&z, &Matrix1x3::new(1.0, 0.0, 0.0), &Matrix1::new(1e-4))
                .unwrap();
        }
        steps.push(StepRecord::new(
            x_pred,
            p_pred,
            *kf.state(),
            *kf.covariance(),
        ));
        dts.push(dt);
    }
    let filtered: Vec<Vector3<f64>> = steps.iter().map(|s| s.x).collect();
    rts_smooth(&mut steps, |k| f_of(dts[k])).unwrap();
    let ours: Vec<Option<Vec<f64>>> = steps
        .iter()
        .zip(&filtered)
        .map(|(s, x)| {
            Some(vec![
                x[0],
                x[1],
                x[2],
                s.x[0],
                s.x[1],
                s.x[2],
                s.p[(0, 0)],
                s.p[(1, 1)],
                s.p[(2, 2)],
            ])
        })
        .collect();
    let worst = compare("filterpy_rts.csv", &ours);
    println!("RTS vs filterpy: worst relative difference {worst:e}");
}

#[test]
fn process_noise_forms_match_filterpy_and_van_loan() {
    let path = format!(
        "{}/tests/data/process_noise.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut r = csv::Reader::from_path(&path).unwrap();
    let mut n = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let form = rec[0].to_owned();
        let dt: f64 = rec[1].parse().unwrap();
        let want: Vec<f64> = (2..11).map(|i| rec[i].parse().unwrap()).collect();
        let got: Vec<f64> = match form.as_str() {
            "discrete_white_noise_2" => {
                let q = pn::discrete_white_noise_2(dt, 0.7);
                let mut v = row_major2(&q);
                v.resize(9, 0.0);
                v
            }
            "discrete_white_noise_3" => row_major3(&pn::discrete_white_noise_3(dt, 0.7)),
            "white_noise_jerk" => row_major3(&pn::white_noise_jerk(dt, 0.7)),
            "white_noise_acceleration" => {
                let mut v = row_major2(&pn::white_noise_acceleration(dt, 2.2555e-3));
                v.resize(9, 0.0);
                v
            }
            "position_velocity_bias" => {
                row_major3(&pn::position_velocity_bias(dt, 2.2555e-3, 1e-4))
            }
            other => panic!("unknown form {other}"),
        };
        let scale = want.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            // Each entry to 1e-9 of its own size (1e-12 of the matrix's largest entry
            // for entries that are exactly 0 or cancel in Van Loan's exponential).
            let tol = (w.abs() * 1e-9).max(scale * 1e-12);
            assert!((g - w).abs() <= tol, "{form} dt={dt} q{i}: {g} vs {w}");
        }
        n += 1;
    }
    assert_eq!(n, 25);
}

fn row_major2(m: &Matrix2<f64>) -> Vec<f64> {
    vec![m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

fn row_major3(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
        .collect()
}
