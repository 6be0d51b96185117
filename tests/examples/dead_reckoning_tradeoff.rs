//! Why no single setting of the default estimator meets the issue's real-trace targets: a grid
//! over the two settings that decide how far the filter lets its ENU bias follow the
//! acceleration while moving, on every lab trace with a known geometry.
//!
//! ```text
//! RECKON_SHARED_DIR=/work/shared cargo run --release -p reckon-tests --example dead_reckoning_tradeoff
//! ```
//!
//! - `moving_accel_sigma_mps2` (σ, the "a hand-moved board barely accelerates" measurement,
//!   correlated over 0.5 s; 0 turns it off; default 0.3 m/s²): strong, it rescues the 10 Hz
//!   traces, whose tilt the samples cannot follow, by eating real acceleration; weak, fast
//!   pushes integrate faithfully and the 10 Hz traces run away.
//! - `gyro_scale_error` (ε, default 0.02): how much rotation makes the filter doubt its tilt,
//!   hence how quickly the bias may move while the board turns.
//!
//! Each row: the default estimator forward (`fwd`) or smoothed (`rts`), how many traces it
//! beats the seed preset (`Q = 0.1·I`) on by geometry error, the median back-at-start error
//! as % of the distance travelled, and per trace `back / peak` in metres.

use anyhow::{Context as _, Result};
use fusion_core::seed::SeedQ;
use reckon_tests::lab::{default_with, geometry_error, labs, median, score, seed};

fn main() -> Result<()> {
    let dir = reckon_tests::shared_dir()
        .context("no shared data: set RECKON_SHARED_DIR to the lab's shared folder")?
        .join("traces");
    let labs = labs(&dir)?;
    let seed_errors = labs
        .iter()
        .map(|lab| {
            Ok(geometry_error(
                score(lab, &seed(SeedQ::Code))?,
                lab.stated_m,
            ))
        })
        .collect::<Result<Vec<f64>>>()?;
    println!(
        "| σ m/s² | ε | pass | beats seed | median % | {} |",
        labs.iter()
            .map(|l| format!("{} ({:.0} Hz)", l.name, l.rate_hz))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    for sigma in [0.0, 0.1, 0.2, 0.3, 0.5, 1.0] {
        for eps in [0.02, 0.01, 0.0] {
            for smooth in [false, true] {
                let mut wins = 0;
                let mut pct = Vec::new();
                let mut cells = Vec::new();
                for (lab, seed_error) in labs.iter().zip(&seed_errors) {
                    let options = default_with(lab, smooth, |s| {
                        s.moving_accel_sigma_mps2 = sigma;
                        s.gyro_scale_error = eps;
                    });
                    let r = score(lab, &options)?;
                    wins += usize::from(geometry_error(r, lab.stated_m) < *seed_error);
                    if let Some(d) = lab.travelled_m {
                        pct.push(100.0 * r.0 / d);
                    }
                    cells.push(format!("{:.2} / {:.2}", r.0, r.1));
                }
                println!(
                    "| {sigma} | {eps} | {} | {wins}/{} | {:.0} | {} |",
                    if smooth { "rts" } else { "fwd" },
                    labs.len(),
                    median(pct),
                    cells.join(" | ")
                );
            }
        }
    }
    Ok(())
}
