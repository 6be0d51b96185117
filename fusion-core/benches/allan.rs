//! Criterion benchmarks: Allan deviation, batch (slice) and streaming.
//!
//! `cargo bench -p fusion-core --bench allan`. The side-by-side comparison with allantools
//! is `bash bench/allantools/run.sh speed`.
#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use fusion_core::allan::{Statistic, StreamingAllan, phase, taus::TauSet};

/// Deterministic white rate noise (a 64-bit LCG, sum of four uniforms) around 0.01.
fn white(n: usize) -> Vec<f64> {
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    (0..n)
        .map(|_| {
            let mut s = 0.0;
            for _ in 0..4 {
                seed = seed
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                s += (seed >> 11) as f64 / (1_u64 << 53) as f64;
            }
            0.01 + 1e-3 * (s - 2.0)
        })
        .collect()
}

fn octave_curve(phase: &[f64], rate_hz: f64) -> usize {
    TauSet::Octave
        .factors(phase.len())
        .filter_map(|m| Statistic::Oadev.point(phase, rate_hz, m))
        .count()
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("allan");
    g.sample_size(10);

    // 30 minutes at 1 kHz, one axis, octave taus: the allantools comparison.
    let y = white(1_800_000);
    g.bench_function("oadev_octave_1.8M_freq_to_phase_and_curve", |b| {
        b.iter_batched(
            || {
                let mut buf = Vec::with_capacity(y.len() + 1);
                buf.extend_from_slice(&y);
                buf.push(0.0);
                buf
            },
            |mut buf| {
                phase::freq_to_phase_in_place(&mut buf, 1000.0);
                black_box(octave_curve(&buf, 1000.0))
            },
            BatchSize::LargeInput,
        );
    });

    let mut x = y.clone();
    x.push(0.0);
    phase::freq_to_phase_in_place(&mut x, 1000.0);
    g.bench_function("oadev_m1_1.8M", |b| {
        b.iter(|| black_box(Statistic::Oadev.point(&x, 1000.0, 1)));
    });
    g.bench_function("mdev_octave_1.8M", |b| {
        b.iter(|| {
            TauSet::Octave
                .factors(x.len())
                .filter_map(|m| Statistic::Mdev.point(&x, 1000.0, m))
                .count()
        });
    });

    g.bench_function("streaming_push_1.8M_history_65536", |b| {
        let mut s = Box::new(StreamingAllan::<65536>::new(1000.0));
        b.iter(|| {
            s.reset();
            for &v in &y {
                s.push(v);
            }
            black_box(s.points().count())
        });
    });
    g.finish();
}

criterion_group!(all, benches);
criterion_main!(all);
