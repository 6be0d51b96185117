//! Trace I/O throughput in MB/s: parsing (`TraceReader`, `Trace::load`) and writing
//! (`TraceWriter`) the canonical CSV.
//!
//! `cargo bench -p host-sim --bench trace`. The input is a simulated 60 s capture at 225 Hz
//! (the project's default rate) written by `TraceWriter` itself, with and without the
//! magnetometer and temperature columns, so its numbers look like a real recording's.

#![allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented function"
)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};
use host_sim::trace::{Columns, ImuSample, Trace, TraceReader, TraceWriter};

/// 60 s of the `rounds` scenario at 225 Hz with datasheet errors: moving and still rows.
fn samples() -> Vec<ImuSample> {
    let trajectory = scenario::build(
        "rounds",
        &Options {
            duration_s: Some(60.0),
            ..Options::default()
        },
    )
    .expect("built-in scenario");
    simulate(&SimSpec::new(trajectory, 7)).imu
}

fn csv_bytes(samples: &[ImuSample], columns: Columns) -> Vec<u8> {
    let mut w = TraceWriter::new(Vec::new(), columns).expect("header");
    for s in samples {
        let mut s = *s;
        s.mag_ut = columns.mag.then(|| s.mag_ut.unwrap_or([21.0, -4.5, -40.2]));
        s.temp_c = columns.temp.then(|| s.temp_c.unwrap_or(27.25));
        w.write(&s).expect("write to memory");
    }
    w.into_inner().expect("flush to memory")
}

fn bench(c: &mut Criterion) {
    let samples = samples();
    let mut g = c.benchmark_group("trace");
    g.sample_size(20);
    for (name, columns) in [
        ("6-axis", Columns::default()),
        (
            "6-axis+mag+temp",
            Columns {
                mag: true,
                temp: true,
            },
        ),
    ] {
        let bytes = csv_bytes(&samples, columns);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_function(format!("parse {name} ({} rows)", samples.len()), |b| {
            b.iter(|| {
                let reader = TraceReader::new(black_box(&bytes[..]), "bench.csv").unwrap();
                reader.map(|r| r.unwrap().t_ns).last()
            });
        });
        g.bench_function(format!("write {name} ({} rows)", samples.len()), |b| {
            b.iter(|| csv_bytes(black_box(&samples), columns).len());
        });

        let dir = tempfile::tempdir().expect("temporary directory");
        let path = dir.path().join(format!("{name}.csv"));
        std::fs::write(&path, &bytes).expect("write the trace");
        g.bench_function(format!("Trace::load {name} from a file"), |b| {
            b.iter(|| Trace::load(black_box(&path)).unwrap().samples.len());
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
