//! Criterion benchmarks of every orientation filter's update, and the reckon side of the
//! instruction-count comparison with x-io Fusion (`bench/fusion-c/run.sh`).
//!
//! `cargo bench -p fusion-core --bench orientation` runs the criterion benchmarks. With
//! `RECKON_CALLGRIND=6` or `9` set it instead runs the AHRS over the inputs in the CSV named
//! by `RECKON_CALLGRIND_INPUTS` (writing that file first if it does not exist), through
//! `step6`/`step9`, the functions callgrind counts.
#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

mod common;

use std::hint::black_box;
use std::io::Write as _;

use criterion::{Criterion, criterion_group};
use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::compass::Compass;
use fusion_core::complementary::{Complementary, LabComplementary};
use fusion_core::convention::G_MPS2;
use fusion_core::gyro_integration::{LabEulerIntegrator, QuaternionIntegrator};
use fusion_core::mag_calibration::EllipsoidFit;
use fusion_core::stillness::{StillnessDetector, StillnessSettings};
use fusion_core::tilt::{roll_pitch_from_accel, tilt_from_level_rad};
use nalgebra::{UnitQuaternion, Vector3};

use common::{AhrsInput, read_ahrs_inputs};

/// One IMU sample: gyro rad/s, accel m/s², mag µT, period s.
type Sample = AhrsInput;

/// A deterministic 100 Hz motion: a slow tumble with small hand-held accelerations and a
/// little noise, so every branch of the filters (acceptance, occasional rejection) is taken.
fn samples(n: usize) -> Vec<Sample> {
    let dt = 0.01_f32;
    let field = Vector3::new(0.0, 21.0, -40.0);
    let mut q = UnitQuaternion::identity();
    let mut lcg = 0x2545_f491_u32;
    let mut noise = move |scale: f32| {
        lcg = lcg.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (f32::from((lcg >> 16) as u16) / 65535.0 - 0.5) * scale
    };
    (0..n)
        .map(|i| {
            let t = i as f32 * dt;
            let gyro = Vector3::new(0.4 * (0.7 * t).sin(), 0.3 * (0.5 * t).cos(), 0.2);
            q *= UnitQuaternion::from_scaled_axis(gyro * dt);
            let linear = Vector3::new(0.5 * (1.3 * t).sin(), 0.0, 0.3 * (0.9 * t).cos());
            let accel = q.inverse() * (Vector3::new(0.0, 0.0, G_MPS2) + linear);
            Sample {
                gyro: gyro + Vector3::new(noise(0.004), noise(0.004), noise(0.004)),
                accel: accel + Vector3::new(noise(0.04), noise(0.04), noise(0.04)),
                mag: q.inverse() * field + Vector3::new(noise(0.5), noise(0.5), noise(0.5)),
                dt,
            }
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let input = samples(1000);
    let mut k = 0;
    let mut next = || {
        k = (k + 1) % input.len();
        input[k]
    };

    c.bench_function("tilt::roll_pitch_from_accel", |b| {
        b.iter(|| roll_pitch_from_accel(black_box(&next().accel)));
    });
    c.bench_function("tilt::tilt_from_level_rad", |b| {
        b.iter(|| tilt_from_level_rad(black_box(&next().accel)));
    });
    let mut lab = LabEulerIntegrator::default();
    c.bench_function("gyro_integration::LabEulerIntegrator::update", |b| {
        b.iter(|| {
            let s = next();
            lab.update(black_box(&s.gyro), s.dt)
        });
    });
    let mut quat = QuaternionIntegrator::default();
    c.bench_function("gyro_integration::QuaternionIntegrator::update", |b| {
        b.iter(|| {
            let s = next();
            quat.update(black_box(&s.gyro), s.dt)
        });
    });
    let mut lab_cf = LabComplementary::default();
    c.bench_function("complementary::LabComplementary::update", |b| {
        b.iter(|| {
            let s = next();
            lab_cf.update(black_box(&s.gyro), &s.accel, s.dt)
        });
    });
    let mut cf = Complementary::new(0.5);
    c.bench_function("complementary::Complementary::update", |b| {
        b.iter(|| {
            let s = next();
            cf.update(black_box(&s.gyro), &s.accel, s.dt)
        });
    });
    let mut ahrs6 = Ahrs::new(AhrsSettings::default());
    c.bench_function("ahrs::Ahrs::update (6-axis)", |b| {
        b.iter(|| {
            let s = next();
            ahrs6.update(black_box(s.gyro), s.accel, None, s.dt)
        });
    });
    let mut ahrs9 = Ahrs::new(AhrsSettings::default());
    c.bench_function("ahrs::Ahrs::update (9-axis)", |b| {
        b.iter(|| {
            let s = next();
            ahrs9.update(black_box(s.gyro), s.accel, Some(s.mag), s.dt)
        });
    });
    c.bench_function("ahrs::Ahrs::euler", |b| {
        b.iter(|| black_box(&ahrs9).euler());
    });
    let compass = Compass::new(2.0);
    c.bench_function("compass::Compass::heading_rad", |b| {
        b.iter(|| {
            let s = next();
            compass.heading_rad(black_box(&s.accel), &s.mag)
        });
    });
    let mut fit = EllipsoidFit::new();
    c.bench_function("mag_calibration::EllipsoidFit::add", |b| {
        b.iter(|| fit.add(black_box(&next().mag)));
    });
    let mut sweep = EllipsoidFit::new();
    for s in &input {
        sweep.add(&s.mag);
    }
    c.bench_function("mag_calibration::EllipsoidFit::solve", |b| {
        b.iter(|| black_box(&sweep).solve());
    });
    let mut still = StillnessDetector::<64>::new(StillnessSettings::default());
    c.bench_function("stillness::StillnessDetector<64>::update", |b| {
        b.iter(|| {
            let s = next();
            still.update(black_box(&s.gyro), &s.accel)
        });
    });
}

criterion_group!(all, benches);

/// The 6-axis update callgrind counts (`--toggle-collect=*step6*`).
#[inline(never)]
fn step6(ahrs: &mut Ahrs, s: &Sample) {
    ahrs.update(s.gyro, s.accel, None, s.dt);
}

/// The 9-axis update callgrind counts (`--toggle-collect=*step9*`).
#[inline(never)]
fn step9(ahrs: &mut Ahrs, s: &Sample) {
    ahrs.update(s.gyro, s.accel, Some(s.mag), s.dt);
}

/// Reads (or first writes) the shared input CSV: gx gy gz [rad/s], ax ay az [m/s²],
/// mx my mz [µT], dt [s], one sample per line.
fn callgrind_inputs(path: &str) -> Vec<Sample> {
    if !std::path::Path::new(path).exists() {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("create inputs"));
        for s in samples(20_000) {
            let line: Vec<String> = s.values().iter().map(|x| format!("{x:e}")).collect();
            writeln!(out, "{}", line.join(",")).expect("write inputs");
        }
    }
    read_ahrs_inputs(std::path::Path::new(path))
}

fn callgrind(axes: &str) {
    let path = std::env::var("RECKON_CALLGRIND_INPUTS").expect("RECKON_CALLGRIND_INPUTS");
    let input = callgrind_inputs(&path);
    let mut ahrs = Ahrs::new(AhrsSettings::default());
    match axes {
        "6" => input.iter().for_each(|s| step6(&mut ahrs, s)),
        "9" => input.iter().for_each(|s| step9(&mut ahrs, s)),
        "write" => {}
        other => panic!("RECKON_CALLGRIND must be 6, 9 or write, not {other}"),
    }
    let e = ahrs.euler().to_degrees();
    println!(
        "reckon {axes}-axis: {} updates, final roll/pitch/yaw {e:?} deg",
        input.len()
    );
}

fn main() {
    if let Ok(axes) = std::env::var("RECKON_CALLGRIND") {
        callgrind(&axes);
        return;
    }
    all();
    Criterion::default().configure_from_args().final_summary();
}
