//! What the gravity restoration of the lab's `pstrutz` recordings hides, and whether undoing
//! it would rescue them.
//!
//! ```text
//! RECKON_SHARED_DIR=/work/shared cargo run --release -p reckon-tests --example dead_reckoning_start_tilt
//! ```
//!
//! The course's recorder subtracted the start-up mean (gravity included) and the traces have
//! `+g` added back on z: for a board that sat at a tilt, that is a level start plus a
//! body-fixed bias `g·(ẑ − u₀)`, `u₀` the true up in the body. Two things are printed per
//! trace:
//! - the axis the board turned about (the principal axis of the gyro samples turning faster
//!   than 0.02 rad/s): on a table that is the true up, `u₀`;
//! - an oracle: the default estimator's geometry error with the restoration undone for every
//!   start tilt `u₀ = (x, y, √(1 − x² − y²))`, `x, y` from −0.08 to 0.08 (±4.6°), the best
//!   five, and how many of the 289 beat the seed preset.
//!
//! Last, how far off level the recordings that were not restored started (the mean of their
//! first second): what a restored trace's start tilt may have been.

use anyhow::{Context as _, Result};
use fusion_core::seed::SeedQ;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use reckon_tests::lab::{Lab, default_with, geometry_error, labs, score, seed};

fn main() -> Result<()> {
    let dir = reckon_tests::shared_dir()
        .context("no shared data: set RECKON_SHARED_DIR to the lab's shared folder")?
        .join("traces");
    let g = fusion_core::noise::G_MPS2 as f64;
    for lab in labs(&dir)? {
        let restored = lab
            .trace
            .sidecar
            .as_ref()
            .and_then(|s| s.gravity_restored)
            .unwrap_or(false);
        if !restored {
            continue;
        }
        let axis = turn_axis(&lab);
        let seed_error = geometry_error(score(&lab, &seed(SeedQ::Code))?, lab.stated_m);
        let default = score(&lab, &default_with(&lab, false, |_| {}))?;
        println!(
            "{} ({:.0} Hz): turns about ({:+.3}, {:+.3}, {:+.3}); seed {:.3} m, default {:.3} m (back {:.3}, peak {:.3})",
            lab.name,
            lab.rate_hz,
            axis.x,
            axis.y,
            axis.z,
            seed_error,
            geometry_error(default, lab.stated_m),
            default.0,
            default.1
        );
        let mut grid = Vec::new();
        for ix in -8_i32..=8 {
            for iy in -8_i32..=8 {
                let (ux, uy) = (f64::from(ix) * 0.01, f64::from(iy) * 0.01);
                let uz = (1.0 - ux * ux - uy * uy).sqrt();
                let mut undone = lab.clone();
                for s in &mut undone.trace.samples {
                    s.accel_mps2[0] += g * ux;
                    s.accel_mps2[1] += g * uy;
                    s.accel_mps2[2] += g * (uz - 1.0);
                }
                let r = score(&undone, &default_with(&undone, false, |_| {}))?;
                grid.push((geometry_error(r, lab.stated_m), ux, uy, r));
            }
        }
        grid.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (error, ux, uy, r) in grid.iter().take(5) {
            println!(
                "    u0 = ({ux:+.2}, {uy:+.2}): {error:.3} m (back {:.3}, peak {:.3})",
                r.0, r.1
            );
        }
        println!(
            "    {} of {} start tilts beat the seed preset",
            grid.iter().filter(|x| x.0 < seed_error).count(),
            grid.len()
        );
    }
    println!("start tilt of the recordings not restored (mean of the first second):");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json"))?)?;
    for entry in index["traces"]
        .as_array()
        .context("index.json: no traces")?
    {
        if entry["gravity_restored"].as_bool() != Some(false) {
            continue;
        }
        let csv = entry["csv"]
            .as_str()
            .context("index.json: entry without csv")?;
        let trace = host_sim::trace::Trace::load(dir.join(csv))?;
        let t0 = trace.samples.first().map_or(0, |s| s.t_ns);
        let up: Vector3<f64> = trace
            .samples
            .iter()
            .take_while(|s| s.t_ns - t0 < 1_000_000_000)
            .map(|s| Vector3::from(s.accel_mps2))
            .sum();
        let up = up.normalize();
        println!(
            "    {csv}: up ({:+.3}, {:+.3}, {:+.3}), {:.1}° off level",
            up.x,
            up.y,
            up.z,
            up.z.acos().to_degrees()
        );
    }
    Ok(())
}

/// The principal axis of the gyro samples turning faster than 0.02 rad/s, z up.
fn turn_axis(lab: &Lab) -> Vector3<f64> {
    let mut c = Matrix3::zeros();
    for s in &lab.trace.samples {
        let w = Vector3::from(s.gyro_rad_s);
        if w.amax() > 0.02 {
            c += w * w.transpose();
        }
    }
    let eigen = SymmetricEigen::new(c);
    let axis = eigen
        .eigenvectors
        .column(eigen.eigenvalues.imax())
        .into_owned();
    if axis.z < 0.0 { -axis } else { axis }
}
