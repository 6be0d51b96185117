//! Criterion benchmark of the zero-velocity detector (`fusion_core::zupt::Zupt::update`) per
//! sample, on simulated captures at 225 Hz (the project's default rate) and 1125 Hz (the
//! chip's maximum, where the 0.2 s window holds 225 samples).
//!
//! `cargo bench -p fusion-core --bench zupt`. Its instruction count per update is in
//! `bash bench/compare.sh`.
#![expect(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fusion_core::zupt::{Zupt, ZuptSettings};
use host_sim::config::ChipConfig;
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};

use common::f32_samples;

type Samples = Vec<(i64, [f32; 3], [f32; 3])>;

/// The `rounds` scenario (moves and stops) with datasheet noise at the given sample-rate
/// divider.
fn samples(divider: u16) -> Samples {
    let trajectory = scenario::build("rounds", &Options::default()).expect("built-in scenario");
    let spec = SimSpec {
        config: ChipConfig {
            accel_div: divider,
            gyro_div: divider as u8,
            ..ChipConfig::default()
        },
        ..SimSpec::new(trajectory, 3)
    };
    f32_samples(&simulate(&spec).imu)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("zupt");
    for (name, divider) in [("225 Hz", 4), ("1125 Hz", 0)] {
        let input = samples(divider);
        g.throughput(Throughput::Elements(input.len() as u64));
        g.bench_function(
            format!("Zupt::update, rounds at {name} ({} samples)", input.len()),
            |b| {
                b.iter(|| {
                    let mut zupt: Zupt = Zupt::new(ZuptSettings::default());
                    let mut still = 0_u32;
                    for &(t, w, a) in black_box(&input) {
                        still += u32::from(zupt.update(t, w, a).still);
                    }
                    still
                });
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
