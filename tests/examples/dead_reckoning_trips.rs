//! The seed preset and the default estimator on hand-pushed trips drawn at random on host-sim
//! (`reckon_tests::trips`), recorded the ways the lab recorded and once calibrated:
//! recordings beyond the lab's shared ones.
//!
//! ```text
//! cargo run --release -p reckon-tests --example dead_reckoning_trips [N]   # N trips, default 30
//! SEGMENTS=9 cargo run --release -p reckon-tests --example dead_reckoning_trips  # trip 9's segment file
//! ```
//!
//! Per recording and kind of trip: how often the default beats the seed preset by geometry
//! error (forward / smoothed), and the medians of the back-at-start error (% of the distance
//! travelled), of the peak displacement's error (% of the distance) and of the largest error
//! against the truth anywhere along the trip (cm).

use anyhow::Result;
use fusion_core::seed::SeedQ;
use reckon::dead_reckoning::Options;
use reckon_tests::lab::{median, seed};
use reckon_tests::trips::{Recording, Trip, plan, trip};

/// One estimator on one trip: (back-at-start %, |peak error| %, worst error cm, geometry m).
fn score(trip: &Trip, options: &Options) -> Result<[f64; 4]> {
    let m = trip.score(options)?;
    let stated = trip.lab.stated_m;
    Ok([
        100.0 * m.track.final_distance_m / trip.plan.travelled_m,
        100.0 * (m.track.max_displacement_m - stated).abs() / stated,
        100.0 * m.truth.unwrap_or_default().max_error_m,
        trip.geometry_error(&m),
    ])
}

fn main() -> Result<()> {
    if let Some(i) = std::env::var_os("SEGMENTS") {
        print!("{}", plan(i.to_string_lossy().parse()?).segments);
        return Ok(());
    }
    let n: u64 = std::env::args().nth(1).map_or(Ok(30), |a| a.parse())?;
    println!(
        "| recording | trips | beats seed fwd / rts | back-at-start % seed / fwd / rts \
         | peak error % seed / fwd / rts | worst error cm seed / fwd / rts |"
    );
    println!("|---|---|---|---|---|---|");
    for recording in Recording::ALL {
        let mut rows = Vec::new();
        for index in 0..n {
            let trip = trip(index, recording);
            let s = score(&trip, &seed(SeedQ::Code))?;
            let d = score(&trip, &trip.default_options(false))?;
            let r = score(&trip, &trip.default_options(true))?;
            rows.push((trip.plan.strokes, [s, d, r]));
        }
        for (kind, pick) in [
            ("all", None),
            ("glide", Some(false)),
            ("strokes", Some(true)),
        ] {
            let rows: Vec<_> = rows
                .iter()
                .filter(|(strokes, _)| pick.is_none_or(|p| p == *strokes))
                .map(|(_, r)| r)
                .collect();
            let wins = |k: usize| rows.iter().filter(|r| r[k][3] < r[0][3]).count();
            let med = |col: usize| {
                [0, 1, 2]
                    .map(|k| format!("{:.1}", median(rows.iter().map(|r| r[k][col]).collect())))
                    .join(" / ")
            };
            println!(
                "| {} | {kind} ({}) | {} / {} | {} | {} | {} |",
                recording.label(),
                rows.len(),
                wins(1),
                wins(2),
                med(0),
                med(1),
                med(2)
            );
        }
    }
    Ok(())
}
