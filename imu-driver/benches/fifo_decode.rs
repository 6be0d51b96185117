//! Criterion benchmarks: decoding a full FIFO (42 accel + gyro packets) and a polled burst.
//!
//! `cargo bench -p imu-driver --bench fifo_decode`
#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imu_driver::{Config, Decoder, FIFO_SIZE_BYTES, FifoLayout, Sample};

/// `FIFO_SIZE_BYTES` worth of packets of `layout`, words counting through the whole i16 range.
fn fifo_bytes(layout: FifoLayout) -> Vec<u8> {
    let n = FIFO_SIZE_BYTES / layout.packet_len() * layout.packet_len();
    (0..n).map(|i| (i * 37 % 251) as u8).collect()
}

fn decode(c: &mut Criterion) {
    let config = Config::default();
    let mut group = c.benchmark_group("fifo_decode");
    for (name, layout) in [
        ("accel_gyro_12B", FifoLayout::default()),
        (
            "accel_gyro_temp_mag_23B",
            FifoLayout {
                temperature: true,
                magnetometer: true,
            },
        ),
    ] {
        let decoder = Decoder::new(&config, layout);
        let bytes = fifo_bytes(layout);
        let packets = bytes.len() / layout.packet_len();
        let mut out = vec![Sample::default(); packets];
        group.throughput(Throughput::Elements(packets as u64));
        group.bench_function(name, |b| {
            b.iter(|| decoder.decode_into(black_box(&bytes), 0, black_box(&mut out)));
        });
    }
    group.finish();
}

criterion_group!(all, decode);
criterion_main!(all);
