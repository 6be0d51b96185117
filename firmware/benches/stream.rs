//! The stream's cost per estimate: binary frame encode and decode (postcard + CRC-32 + COBS),
//! and the text formats `reckon run` writes.
//!
//! `cargo bench -p firmware --bench stream`.

#![allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented function"
)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use reckon::estimate::Estimate;
use reckon::stream::binary::{FrameDecoder, WIRE_LEN, encode};
use reckon::stream::text::typical_estimate;
use reckon::stream::{EstimateWriter, Format};

/// `n` estimates with changing values, as a run's stream has.
fn estimates(n: u32) -> Vec<Estimate> {
    let base = typical_estimate();
    (0..n)
        .map(|k| {
            let t = k as f32 * 0.01;
            Estimate {
                seq: k,
                t_ns: u64::from(k) * 10_000_000,
                roll_deg: base.roll_deg + t.sin(),
                yaw_deg: base.yaw_deg + 3.0 * t,
                position_m: [0.1 * t, -0.05 * t, 0.001 * t.cos()],
                samples: 2 * k,
                ..base
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let input = estimates(1000);
    let mut g = c.benchmark_group("stream");

    let mut k = 0;
    g.throughput(Throughput::Elements(1));
    g.bench_function("binary::encode (1 frame)", |b| {
        b.iter(|| {
            k = (k + 1) % input.len();
            encode(black_box(&input[k]))
        });
    });

    let wire: Vec<u8> = input.iter().flat_map(encode).collect();
    assert_eq!(wire.len(), input.len() * WIRE_LEN);
    g.throughput(Throughput::Elements(input.len() as u64));
    g.bench_function("binary::FrameDecoder::feed (1000 frames)", |b| {
        let mut out = Vec::with_capacity(input.len());
        b.iter(|| {
            out.clear();
            let mut decoder = FrameDecoder::new();
            decoder.feed(black_box(&wire), &mut out);
            assert_eq!(out.len(), input.len());
            decoder.stats().frames
        });
    });
    // The same bytes as a serial port delivers them: in reads of 64 bytes.
    g.bench_function(
        "binary::FrameDecoder::feed (1000 frames, 64-byte reads)",
        |b| {
            let mut out = Vec::with_capacity(input.len());
            b.iter(|| {
                out.clear();
                let mut decoder = FrameDecoder::new();
                for chunk in black_box(&wire).chunks(64) {
                    decoder.feed(chunk, &mut out);
                }
                decoder.stats().frames
            });
        },
    );

    for format in [Format::Binary, Format::Text, Format::Csv, Format::Jsonl] {
        g.bench_function(format!("EstimateWriter {format:?} (1000 estimates)"), |b| {
            let mut buf = Vec::with_capacity(input.len() * 512);
            b.iter(|| {
                buf.clear();
                let mut w = EstimateWriter::new(&mut buf, format);
                for e in &input {
                    w.write(black_box(e)).unwrap();
                }
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
