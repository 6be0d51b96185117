//! How fast the quick path simulates: `cargo bench -p host-sim --bench quick`.

#![allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented function"
)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};

fn bench(c: &mut Criterion) {
    let ten_minutes = scenario::build(
        "stationary",
        &Options {
            duration_s: Some(600.0),
            ..Options::default()
        },
    )
    .unwrap();
    let spec = SimSpec::new(ten_minutes, 1);
    let mut g = c.benchmark_group("quick");
    g.sample_size(10);
    g.bench_function("stationary_10min_225hz_datasheet", |b| {
        b.iter(|| simulate(black_box(&spec)).imu.len());
    });
    let square = SimSpec::named("square", 1).unwrap();
    g.bench_function("square_datasheet", |b| {
        b.iter(|| simulate(black_box(&square)).imu.len());
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
