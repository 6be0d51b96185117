//! How much a hand shakes the board, on the lab's traces and on the simulated trips
//! (`reckon_tests::trips`), so the trips' shake can be held against the lab's.
//!
//! ```text
//! RECKON_SHARED_DIR=/work/shared cargo run --release -p reckon-tests --example dead_reckoning_motion [N]
//! ```
//!
//! Per recording, while the board turns faster than 0.05 rad/s: the RMS body rate and the RMS
//! of what is left after a 0.5 s moving mean (the shake, above about 2 Hz). And the tilt
//! check: between two still periods, the gravity direction the gyro's rotation predicts from
//! the first against the one the accelerometer reads at the second, summed over the trip, as
//! degrees and as a share of the rotation turned through, and the net rotation between the
//! stops. The lab's fast traces are also read every 0.1 s, from five phases of the first
//! read (what a 10 Hz poll of the same hand would have got). A recording with its start-up
//! mean subtracted and gravity restored misses in proportion to the net rotation (by about
//! the start tilt, in radians, times it); a gyro that loses the rotation misses by more.
//! Without `RECKON_SHARED_DIR` only the N (default 10) trips, of which the stroked ones are
//! printed.

use std::path::Path;

use anyhow::Result;
use host_sim::trace::{ImuSample, newest_at_each_read};
use nalgebra::{UnitQuaternion, Vector3};
use reckon_tests::trips::{Recording, trip};

const STILL_HALF_WINDOW_NS: i64 = 150_000_000;

fn gyro(s: &ImuSample) -> Vector3<f64> {
    Vector3::from(s.gyro_rad_s)
}

fn accel(s: &ImuSample) -> Vector3<f64> {
    Vector3::from(s.accel_mps2)
}

/// The mean gyro and |a| over the first second (the board is still there).
fn at_rest(s: &[ImuSample]) -> (Vector3<f64>, f64) {
    let first: Vec<_> = s
        .iter()
        .take_while(|x| x.t_ns - s[0].t_ns < 1_000_000_000)
        .collect();
    let n = first.len() as f64;
    (
        first.iter().map(|x| gyro(x)).sum::<Vector3<f64>>() / n,
        first.iter().map(|x| accel(x).norm()).sum::<f64>() / n,
    )
}

/// (RMS rate, RMS rate above ~2 Hz), rad/s, over the samples turning faster than 0.05 rad/s.
fn shake(s: &[ImuSample], bias: Vector3<f64>) -> (f64, f64) {
    let rate_hz = (s.len() - 1) as f64 / ((s[s.len() - 1].t_ns - s[0].t_ns) as f64 * 1e-9);
    let k = ((0.5 * rate_hz) as usize).max(1);
    let (mut all, mut fast, mut n) = (0.0, 0.0, 0.0);
    for i in 0..s.len() {
        let w = gyro(&s[i]) - bias;
        if w.norm() <= 0.05 {
            continue;
        }
        let lo = i.saturating_sub(k / 2);
        let window = &s[lo..(lo + k).min(s.len())];
        let mean =
            window.iter().map(|x| gyro(x) - bias).sum::<Vector3<f64>>() / window.len() as f64;
        all += w.norm_squared();
        fast += (w - mean).norm_squared();
        n += 1.0;
    }
    ((all / n).sqrt(), (fast / n).sqrt())
}

/// Still periods of at least 0.3 s: every sample within 0.15 s has |a| within 0.2 m/s² of
/// its rest value and turns slower than 0.04 rad/s.
fn still_runs(s: &[ImuSample], bias: Vector3<f64>, g: f64) -> Vec<(usize, usize)> {
    let quiet = |x: &ImuSample| (accel(x).norm() - g).abs() < 0.2 && (gyro(x) - bias).norm() < 0.04;
    let still: Vec<bool> = s
        .iter()
        .map(|c| {
            // The samples within the window of `c` (the times are in order).
            let from = s.partition_point(|x| x.t_ns < c.t_ns - STILL_HALF_WINDOW_NS);
            let to = s.partition_point(|x| x.t_ns <= c.t_ns + STILL_HALF_WINDOW_NS);
            to - from >= 3 && s[from..to].iter().all(quiet)
        })
        .collect();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let start = i;
        while i < s.len() && still[i] {
            i += 1;
        }
        if i > start && s[i - 1].t_ns - s[start].t_ns >= 300_000_000 {
            runs.push((start, i - 1));
        }
        i += 1;
    }
    runs
}

/// (tilt check error, rotation turned through, net rotation), degrees, summed over the moves
/// between stops.
fn tilt_check(s: &[ImuSample], bias: Vector3<f64>, g: f64) -> (f64, f64, f64) {
    let down =
        |(a, b): (usize, usize)| s[a..=b].iter().map(accel).sum::<Vector3<f64>>().normalize();
    let (mut error, mut turned, mut net) = (0.0, 0.0, 0.0);
    for pair in still_runs(s, bias, g).windows(2) {
        let mut q = UnitQuaternion::identity();
        for j in pair[0].1..pair[1].0 {
            let dt = (s[j + 1].t_ns - s[j].t_ns) as f64 * 1e-9;
            let w = 0.5 * (gyro(&s[j]) + gyro(&s[j + 1])) - bias;
            turned += w.norm() * dt;
            q *= UnitQuaternion::from_scaled_axis(w * dt);
        }
        let predicted = q.inverse_transform_vector(&down(pair[0]));
        error += predicted.dot(&down(pair[1])).clamp(-1.0, 1.0).acos();
        net += q.angle();
    }
    (error.to_degrees(), turned.to_degrees(), net.to_degrees())
}

fn row(name: &str, s: &[ImuSample]) {
    let (bias, g) = at_rest(s);
    let (all, fast) = shake(s, bias);
    let (error, turned, net) = tilt_check(s, bias, g);
    println!(
        "| {name} | {all:.3} | {fast:.3} | {error:.2} of {turned:.0} ({:.2}%) | {net:.1} |",
        100.0 * error / turned.max(1e-9)
    );
}

fn main() -> Result<()> {
    println!(
        "| recording | RMS rate rad/s | above ~2 Hz rad/s | tilt check deg of deg turned \
         | net turn deg |"
    );
    println!("|---|---:|---:|---|---:|");
    if let Some(dir) = std::env::var_os("RECKON_SHARED_DIR") {
        for lab in reckon_tests::lab::labs(&Path::new(&dir).join("traces"))? {
            if lab.stated_m > 0.0 && lab.rate_hz >= 10.0 {
                row(
                    &format!("{} ({:.0} Hz)", lab.name, lab.rate_hz),
                    &lab.trace.samples,
                );
            }
            if lab.stated_m > 0.0 && lab.rate_hz > 50.0 {
                let samples = &lab.trace.samples;
                for phase_ms in [0i64, 20, 40, 60, 80] {
                    row(
                        &format!("{}, read every 0.1 s from +{phase_ms} ms", lab.name),
                        &newest_at_each_read(
                            samples,
                            samples[0].t_ns + phase_ms * 1_000_000,
                            100_000_000,
                        )
                        .into_iter()
                        .map(|(i, _)| samples[i])
                        .collect::<Vec<_>>(),
                    );
                }
            }
        }
    }
    let n: u64 = std::env::args().nth(1).map_or(Ok(10), |a| a.parse())?;
    for recording in [Recording::Fifo225, Recording::Poll10, Recording::LabPoll10] {
        for index in 0..n {
            let t = trip(index, recording);
            if t.plan.strokes {
                row(
                    &format!("trip {index}, {}", recording.label()),
                    &t.lab.trace.samples,
                );
            }
        }
    }
    Ok(())
}
