//! Criterion benchmarks: Kalman predict+update of the 3-state seed filter (the step filterpy
//! takes ~19 µs for) and of the 9-state 3-D seed filter, the seed preset per sample, the
//! zero-velocity detector, and the full default estimator (AHRS + detector + filters) per
//! sample on a simulated there-and-back.
//!
//! `cargo bench -p fusion-core --bench kalman`; `bash bench/filterpy/run compare` times
//! filterpy on the same machine and prints the ratio. With `RECKON_CALLGRIND=1` set the
//! binary instead runs 100 000 default-estimator samples once (`RECKON_CALLGRIND=seed`: a
//! million 3-state predict+update steps), for `valgrind --tool=callgrind`.
#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group};
use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
use fusion_core::kalman::KalmanFilter;
use fusion_core::seed::{Seed, SeedDims, SeedSettings};
use fusion_core::zupt::{Zupt, ZuptSettings};
use host_sim::quick::{SimSpec, simulate};
use host_sim::trace::ImuSample;
use nalgebra::{SMatrix, SVector};

/// The lab's `[p, v, a]` matrices for `M` axes (`N = 3·M` states), `dt` = 10 ms.
fn seed_matrices<T: nalgebra::RealField + Copy, const N: usize, const M: usize>() -> (
    SMatrix<T, N, N>,
    SMatrix<T, N, N>,
    SMatrix<T, M, N>,
    SMatrix<T, M, M>,
) {
    let dt: T = nalgebra::convert::<f64, T>(0.01);
    let mut f = SMatrix::<T, N, N>::identity();
    let mut h = SMatrix::<T, M, N>::zeros();
    for axis in 0..M {
        let i = 3 * axis;
        f[(i, i + 1)] = dt;
        f[(i, i + 2)] = dt * dt * nalgebra::convert(0.5);
        f[(i + 1, i + 2)] = dt;
        h[(axis, i + 2)] = T::one();
    }
    let q = SMatrix::<T, N, N>::identity() * nalgebra::convert::<f64, T>(0.1);
    let r = SMatrix::<T, M, M>::identity() * nalgebra::convert::<f64, T>(100.0);
    (f, q, h, r)
}

fn bench_step<T: nalgebra::RealField + Copy, const N: usize, const M: usize>(
    c: &mut Criterion,
    name: &str,
) {
    let (f, q, h, r) = seed_matrices::<T, N, M>();
    let p0 = SMatrix::<T, N, N>::identity() * nalgebra::convert::<f64, T>(0.01);
    let mut kf = KalmanFilter::new(SVector::zeros(), p0).unwrap();
    let mut k = 0_u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let z = SVector::<T, M>::repeat(nalgebra::convert(f64::from(k % 7) * 0.1 - 0.3));
            kf.predict(black_box(&f), black_box(&q)).unwrap();
            black_box(kf.update(&z, black_box(&h), black_box(&r)).unwrap());
        });
    });
}

fn trace() -> Vec<ImuSample> {
    simulate(&SimSpec::named("there-and-back", 1).unwrap()).imu
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// Samples re-stamped so that a benchmark can cycle through them for ever.
struct Cycle {
    samples: Vec<(i64, [f32; 3], [f32; 3])>,
    period_ns: i64,
    at: usize,
    offset_ns: i64,
}

impl Cycle {
    fn new(samples: &[ImuSample]) -> Self {
        let s: Vec<_> = samples
            .iter()
            .map(|s| (s.t_ns, f32x3(s.gyro_rad_s), f32x3(s.accel_mps2)))
            .collect();
        let period_ns = s.last().unwrap().0 - s[0].0 + 4_444_444;
        Self {
            samples: s,
            period_ns,
            at: 0,
            offset_ns: 0,
        }
    }

    fn next(&mut self) -> (i64, [f32; 3], [f32; 3]) {
        let (t, g, a) = self.samples[self.at];
        let out = (t + self.offset_ns, g, a);
        self.at += 1;
        if self.at == self.samples.len() {
            self.at = 0;
            self.offset_ns += self.period_ns;
        }
        out
    }
}

const BATCH: usize = 1000;

fn benches(c: &mut Criterion) {
    bench_step::<f64, 3, 1>(c, "seed 1-D predict+update (3 states, f64)");
    bench_step::<f32, 3, 1>(c, "seed 1-D predict+update (3 states, f32)");
    bench_step::<f32, 9, 3>(c, "seed 3-D predict+update (9 states, f32)");

    let samples = trace();
    let mut group = c.benchmark_group("per sample");
    group.throughput(Throughput::Elements(BATCH as u64));

    let mut cycle = Cycle::new(&samples);
    let mut seed = Seed::new(SeedSettings::<f32>::new(SeedDims::One(
        fusion_core::seed::Axis::X,
    )));
    group.bench_function("seed 1-D preset", |b| {
        b.iter(|| {
            for _ in 0..BATCH {
                let (t, g, a) = cycle.next();
                black_box(seed.update(t, g, a).unwrap());
            }
        });
    });

    let mut cycle = Cycle::new(&samples);
    let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
    group.bench_function("zero-velocity detector", |b| {
        b.iter(|| {
            for _ in 0..BATCH {
                let (t, g, a) = cycle.next();
                black_box(zupt.update(t, g, a));
            }
        });
    });

    let mut cycle = Cycle::new(&samples);
    let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
    group.bench_function("default estimator (AHRS + ZUPT + KF)", |b| {
        b.iter(|| {
            for _ in 0..BATCH {
                let (t, g, a) = cycle.next();
                black_box(dr.update(t, g, a).unwrap());
            }
        });
    });
    group.finish();
}

criterion_group!(all, benches);

fn main() {
    if std::env::var("RECKON_CALLGRIND").as_deref() == Ok("seed") {
        let (f, q, h, r) = seed_matrices::<f64, 3, 1>();
        let p0 = SMatrix::<f64, 3, 3>::identity() * 0.01;
        let mut kf = KalmanFilter::new(SVector::zeros(), p0).unwrap();
        for k in 0..1_000_000_u32 {
            let z = SVector::<f64, 1>::new(f64::from(k % 7) * 0.1 - 0.3);
            kf.predict(black_box(&f), black_box(&q)).unwrap();
            black_box(kf.update(&z, black_box(&h), black_box(&r)).unwrap());
        }
        return;
    }
    if std::env::var_os("RECKON_CALLGRIND").is_some() {
        let samples = trace();
        let mut cycle = Cycle::new(&samples);
        let mut dr = DeadReckoning::new(DeadReckoningSettings::default());
        for _ in 0..100_000 {
            let (t, g, a) = cycle.next();
            black_box(dr.update(t, g, a).unwrap());
        }
        return;
    }
    all();
    Criterion::default().configure_from_args().final_summary();
}
