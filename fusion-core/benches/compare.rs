//! reckon's side of `bench/compare.sh`: the same steps the Python tools are timed on, over the
//! same input files, timed here or run for `valgrind --tool=callgrind` to count.
//!
//! Not a criterion benchmark: `bench/compare.sh` builds it (`cargo bench -p fusion-core
//! --bench compare --no-run`) and runs the executable:
//!
//! ```text
//! compare time TASK DIR [REPEATS]   # prints "result reckon.<name> <value> <unit>" lines
//! compare count TASK DIR STEPS      # runs STEPS steps of TASK through a step_* function
//! ```
//!
//! Tasks (inputs written by `bench/compare.py gen DIR`, little-endian f64 files):
//! - `kf3`: the lab's 1-D filter (`[p, v, a]`, `H = [0, 0, 1]`, `Q = 0.1·I`, `R = 100`),
//!   one `predict` + `update` per measurement of `kf_z.f64`, in `f64` and in `f32`; and the
//!   whole 1-D `seed` preset per sample (clamp, matrices, predict, update);
//! - `kf9`: the 3-D form (9 states, 3 measurements, `kf9_z.f64`); and the 3-D `seed` preset;
//! - `estimator`: the default dead-reckoning estimator (`DeadReckoning::update`: AHRS, ZUPT
//!   detector, three Kalman filters) and the ZUPT detector alone, per sample of a simulated
//!   `square` (host-sim, datasheet noise, 225 Hz);
//! - `ahrs`: `Ahrs::update` without and with the magnetometer over `ahrs.csv`.
//!
//! Allan deviation against allantools is timed by its owner's `bash bench/allantools/run.sh
//! speed` (reckon's full analysis path, curves checked equal), which `bench/compare.sh` calls.
//!
//! `count` runs each step through an `#[inline(never)] step_<name>` function so callgrind's
//! `--toggle-collect=*step_<name>*` counts exactly the steps.

mod common;

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
use fusion_core::kalman::KalmanFilter;
use fusion_core::seed::{Seed, SeedDims, SeedSettings};
use fusion_core::zupt::{Zupt, ZuptSettings};
use host_sim::quick::{SimSpec, simulate};
use nalgebra::{RealField, SMatrix, SVector};

use common::{AhrsInput, f32_samples, read_ahrs_inputs};

/// Sample period of the Kalman inputs, s (the lab's 100 Hz).
const KF_DT_S: f64 = 0.01;

fn read_f64(path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len().is_multiple_of(8),
        "{}: not a f64 file",
        path.display()
    );
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect()
}

/// The lab's `[p, v, a]` filter for `M` axes (`N = 3·M` states), with constant matrices as
/// filterpy holds them.
struct Pva<T: RealField + Copy, const N: usize, const M: usize> {
    kf: KalmanFilter<T, N>,
    f: SMatrix<T, N, N>,
    q: SMatrix<T, N, N>,
    h: SMatrix<T, M, N>,
    r: SMatrix<T, M, M>,
}

impl<T: RealField + Copy, const N: usize, const M: usize> Pva<T, N, M> {
    fn new() -> Self {
        let c = |v: f64| -> T { nalgebra::convert(v) };
        let dt = c(KF_DT_S);
        let mut f = SMatrix::<T, N, N>::identity();
        let mut h = SMatrix::<T, M, N>::zeros();
        for axis in 0..M {
            let i = 3 * axis;
            f[(i, i + 1)] = dt;
            f[(i, i + 2)] = dt * dt / c(2.0);
            f[(i + 1, i + 2)] = dt;
            h[(axis, i + 2)] = T::one();
        }
        Self {
            kf: KalmanFilter::new(SVector::zeros(), SMatrix::identity() * c(0.01)).expect("finite"),
            f,
            q: SMatrix::identity() * c(0.1),
            h,
            r: SMatrix::identity() * c(100.0),
        }
    }

    fn step(&mut self, z: &SVector<T, M>) {
        self.kf.predict(&self.f, &self.q).expect("finite");
        self.kf.update(z, &self.h, &self.r).expect("finite");
    }
}

#[inline(never)]
fn step_kf3_f64(kf: &mut Pva<f64, 3, 1>, z: SVector<f64, 1>) {
    kf.step(&z);
}

#[inline(never)]
fn step_kf3_f32(kf: &mut Pva<f32, 3, 1>, z: SVector<f32, 1>) {
    kf.step(&z);
}

#[inline(never)]
fn step_kf9_f64(kf: &mut Pva<f64, 9, 3>, z: &SVector<f64, 3>) {
    kf.step(z);
}

#[inline(never)]
fn step_kf9_f32(kf: &mut Pva<f32, 9, 3>, z: &SVector<f32, 3>) {
    kf.step(z);
}

#[inline(never)]
fn step_seed1d(seed: &mut Seed<f32>, t_ns: i64, gyro: [f32; 3], accel: [f32; 3]) {
    black_box(seed.update(t_ns, gyro, accel).expect("finite"));
}

#[inline(never)]
fn step_seed3d(seed: &mut Seed<f32>, t_ns: i64, gyro: [f32; 3], accel: [f32; 3]) {
    black_box(seed.update(t_ns, gyro, accel).expect("finite"));
}

#[inline(never)]
fn step_estimator(dr: &mut DeadReckoning, t_ns: i64, gyro: [f32; 3], accel: [f32; 3]) {
    black_box(dr.update(t_ns, gyro, accel).expect("finite"));
}

#[inline(never)]
fn step_zupt(zupt: &mut Zupt, t_ns: i64, gyro: [f32; 3], accel: [f32; 3]) {
    black_box(zupt.update(t_ns, gyro, accel));
}

#[inline(never)]
fn step_ahrs6(ahrs: &mut Ahrs, s: &AhrsInput) {
    black_box(ahrs.update(s.gyro, s.accel, None, s.dt));
}

#[inline(never)]
fn step_ahrs9(ahrs: &mut Ahrs, s: &AhrsInput) {
    black_box(ahrs.update(s.gyro, s.accel, Some(s.mag), s.dt));
}

/// Seed-preset inputs from the 1-D measurements: a still second (calibration), then the
/// measured accelerations on x over gravity on z.
fn seed_samples(z: &[f64], axes: usize) -> Vec<(i64, [f32; 3], [f32; 3])> {
    let still = (0..100).map(|_| [0.0; 3]);
    let moving = z.chunks_exact(axes).map(|c| {
        let mut a = [0.0; 3];
        for (k, v) in c.iter().enumerate() {
            a[k] = *v as f32;
        }
        a
    });
    still
        .chain(moving)
        .enumerate()
        .map(|(k, mut a)| {
            a[2] += 9.80665;
            (
                (k as f64 * KF_DT_S * 1e9) as i64,
                [0.001, -0.002, 0.0005],
                a,
            )
        })
        .collect()
}

/// A simulated `square` (datasheet noise, seed 1, 225 Hz) as f32 samples.
fn square_samples() -> Vec<(i64, [f32; 3], [f32; 3])> {
    f32_samples(&simulate(&SimSpec::named("square", 1).expect("built-in scenario")).imu)
}

/// CPU time this thread has run, ns (`CLOCK_THREAD_CPUTIME_ID`): on a loaded machine
/// wall-clock time also counts the time spent waiting for a core. `None` where the clock
/// cannot be read.
fn thread_cpu_ns() -> Option<u64> {
    let t = nix::time::clock_gettime(nix::time::ClockId::CLOCK_THREAD_CPUTIME_ID).ok()?;
    Some(t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64)
}

/// Runs `f` (which does `ops` operations) `repeats` times; the fastest run's CPU time per
/// operation, ns (wall-clock time where CPU time cannot be read).
fn best_ns_per_op(repeats: usize, ops: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let (wall, cpu) = (Instant::now(), thread_cpu_ns());
            f();
            let ns = match (cpu, thread_cpu_ns()) {
                (Some(a), Some(b)) => (b - a) as f64,
                _ => wall.elapsed().as_secs_f64() * 1e9,
            };
            ns / ops as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn result(name: &str, value: f64, unit: &str) {
    println!("result reckon.{name} {value:.6e} {unit}");
}

fn time_kf3(dir: &Path, repeats: usize) {
    let z = read_f64(&dir.join("kf_z.f64"));
    let z64: Vec<_> = z.iter().map(|&v| SVector::<f64, 1>::new(v)).collect();
    let z32: Vec<_> = z
        .iter()
        .map(|&v| SVector::<f32, 1>::new(v as f32))
        .collect();
    let ns = best_ns_per_op(repeats, z.len(), || {
        let mut kf = Pva::<f64, 3, 1>::new();
        for &z in &z64 {
            step_kf3_f64(&mut kf, z);
        }
        black_box(kf.kf.state());
    });
    result("kf3_f64", ns, "ns");
    let ns = best_ns_per_op(repeats, z.len(), || {
        let mut kf = Pva::<f32, 3, 1>::new();
        for &z in &z32 {
            step_kf3_f32(&mut kf, z);
        }
        black_box(kf.kf.state());
    });
    result("kf3_f32", ns, "ns");
    let samples = seed_samples(&z, 1);
    let ns = best_ns_per_op(repeats, samples.len(), || {
        let mut seed = Seed::new(SeedSettings::<f32>::one_d_x());
        for &(t, g, a) in &samples {
            step_seed1d(&mut seed, t, g, a);
        }
    });
    result("seed1d", ns, "ns");
}

fn time_kf9(dir: &Path, repeats: usize) {
    let z = read_f64(&dir.join("kf9_z.f64"));
    let z64: Vec<_> = z
        .chunks_exact(3)
        .map(SVector::<f64, 3>::from_column_slice)
        .collect();
    let z32: Vec<_> = z64.iter().map(|v| v.map(|x| x as f32)).collect();
    let ns = best_ns_per_op(repeats, z64.len(), || {
        let mut kf = Pva::<f64, 9, 3>::new();
        for z in &z64 {
            step_kf9_f64(&mut kf, z);
        }
        black_box(kf.kf.state());
    });
    result("kf9_f64", ns, "ns");
    let ns = best_ns_per_op(repeats, z32.len(), || {
        let mut kf = Pva::<f32, 9, 3>::new();
        for z in &z32 {
            step_kf9_f32(&mut kf, z);
        }
        black_box(kf.kf.state());
    });
    result("kf9_f32", ns, "ns");
    let samples = seed_samples(&z, 3);
    let ns = best_ns_per_op(repeats, samples.len(), || {
        let mut seed = Seed::new(SeedSettings::<f32>::new(SeedDims::Three));
        for &(t, g, a) in &samples {
            step_seed3d(&mut seed, t, g, a);
        }
    });
    result("seed3d", ns, "ns");
}

fn time_estimator(repeats: usize) {
    let samples = square_samples();
    let ns = best_ns_per_op(repeats, samples.len(), || {
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        for &(t, g, a) in &samples {
            step_estimator(&mut dr, t, g, a);
        }
        black_box(dr.estimate());
    });
    result("estimator", ns, "ns");
    let ns = best_ns_per_op(repeats, samples.len(), || {
        let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
        for &(t, g, a) in &samples {
            step_zupt(&mut zupt, t, g, a);
        }
    });
    result("zupt", ns, "ns");
}

fn time_ahrs(dir: &Path, repeats: usize) {
    let input = read_ahrs_inputs(&dir.join("ahrs.csv"));
    let ns = best_ns_per_op(repeats, input.len(), || {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        for s in &input {
            step_ahrs6(&mut ahrs, s);
        }
        black_box(ahrs.quaternion());
    });
    result("ahrs6", ns, "ns");
    let ns = best_ns_per_op(repeats, input.len(), || {
        let mut ahrs = Ahrs::new(AhrsSettings::default());
        for s in &input {
            step_ahrs9(&mut ahrs, s);
        }
        black_box(ahrs.quaternion());
    });
    result("ahrs9", ns, "ns");
}

fn time(task: &str, dir: &Path, repeats: usize) {
    match task {
        "kf3" => time_kf3(dir, repeats),
        "kf9" => time_kf9(dir, repeats),
        "estimator" => time_estimator(repeats),
        "ahrs" => time_ahrs(dir, repeats),
        other => panic!("unknown task {other}"),
    }
}

/// Runs `steps` steps of one task through its `step_*` function (callgrind counts them).
fn count(task: &str, dir: &Path, steps: usize) {
    let cycle = |n: usize| (0..steps).map(move |i| i % n);
    match task {
        "kf3_f64" | "kf3_f32" | "seed1d" => {
            let z = read_f64(&dir.join("kf_z.f64"));
            assert!(steps <= z.len(), "at most {} steps", z.len());
            let mut a = Pva::<f64, 3, 1>::new();
            let mut b = Pva::<f32, 3, 1>::new();
            let samples = seed_samples(&z, 1);
            let mut seed = Seed::new(SeedSettings::<f32>::one_d_x());
            for i in cycle(z.len()) {
                match task {
                    "kf3_f64" => step_kf3_f64(&mut a, SVector::<f64, 1>::new(z[i])),
                    "kf3_f32" => step_kf3_f32(&mut b, SVector::<f32, 1>::new(z[i] as f32)),
                    // Past the calibration second.
                    _ => {
                        let (t, g, acc) = samples[100 + i];
                        step_seed1d(&mut seed, t, g, acc);
                    }
                }
            }
        }
        "kf9_f64" | "kf9_f32" | "seed3d" => {
            let z = read_f64(&dir.join("kf9_z.f64"));
            let n = z.len() / 3;
            assert!(steps <= n, "at most {n} steps");
            let mut a = Pva::<f64, 9, 3>::new();
            let mut b = Pva::<f32, 9, 3>::new();
            let samples = seed_samples(&z, 3);
            let mut seed = Seed::new(SeedSettings::<f32>::new(SeedDims::Three));
            for i in cycle(n) {
                let v = SVector::<f64, 3>::from_column_slice(&z[3 * i..3 * i + 3]);
                match task {
                    "kf9_f64" => step_kf9_f64(&mut a, &v),
                    "kf9_f32" => step_kf9_f32(&mut b, &v.map(|x| x as f32)),
                    _ => {
                        let (t, g, acc) = samples[100 + i];
                        step_seed3d(&mut seed, t, g, acc);
                    }
                }
            }
        }
        "estimator" | "zupt" => {
            let samples = square_samples();
            assert!(steps <= samples.len(), "at most {} steps", samples.len());
            let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
            let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
            for &(t, g, a) in samples.iter().take(steps) {
                if task == "zupt" {
                    step_zupt(&mut zupt, t, g, a);
                } else {
                    step_estimator(&mut dr, t, g, a);
                }
            }
        }
        "ahrs6" | "ahrs9" => {
            let input = read_ahrs_inputs(&dir.join("ahrs.csv"));
            let mut ahrs = Ahrs::new(AhrsSettings::default());
            for i in cycle(input.len()) {
                if task == "ahrs6" {
                    step_ahrs6(&mut ahrs, &input[i]);
                } else {
                    step_ahrs9(&mut ahrs, &input[i]);
                }
            }
        }
        other => panic!("unknown count task {other}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `cargo bench` runs every bench target with `--bench`: nothing to do then.
    if args.is_empty() || args.iter().any(|a| a == "--bench") {
        eprintln!("usage: compare time TASK DIR [REPEATS] | compare count TASK DIR STEPS");
        return;
    }
    let dir = PathBuf::from(args.get(2).expect("DIR"));
    match args[0].as_str() {
        "time" => {
            let repeats = args.get(3).map_or(5, |r| r.parse().expect("REPEATS"));
            time(&args[1], &dir, repeats);
        }
        "count" => {
            let steps = args.get(3).map_or(10_000, |r| r.parse().expect("STEPS"));
            count(&args[1], &dir, steps);
        }
        other => panic!("unknown mode {other}"),
    }
}
