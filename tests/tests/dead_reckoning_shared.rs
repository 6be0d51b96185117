//! Dead reckoning on the lab's real recordings (`$RECKON_SHARED_DIR/traces`).
//!
//! Runs the lab's `seed` preset in 1-D along body x (both `Q` variants; `reckon replay --model
//! seed --dims 1 [--seed-q text]`) and the default estimator (forward, and
//! smoothed offline) on every trace whose geometry is known — there-and-back, repeated
//! there-and-back, stationary — prints the table the README shows and checks the targets.
//!
//! ```text
//! RECKON_SHARED_DIR=/work/shared cargo test -p reckon-tests --release \
//!     --test dead_reckoning_shared -- --ignored --nocapture
//! ```
//!
//! Traces and scores are [`reckon_tests::lab`]'s (the geometry error is the larger of the
//! back-at-start error and the peak displacement's error).

use fusion_core::seed::SeedQ;
use reckon::dead_reckoning::Options;
use reckon_tests::lab::{Lab, geometry_error, labs, median, score, seed};

/// One trace's results: `(back-at-start m, peak displacement m)` per estimator.
struct Row<'a> {
    lab: &'a Lab,
    runs: Vec<(f64, f64)>,
}

const LABELS: [&str; 4] = [
    "seed 1-D (Q = 0.1·I)",
    "seed 1-D (Q = I)",
    "default",
    "default + RTS",
];

fn rows(labs: &[Lab]) -> Vec<Row<'_>> {
    labs.iter()
        .map(|lab| {
            let options = [
                seed(SeedQ::Code),
                seed(SeedQ::Text),
                Options::default_in(lab.dims, false),
                Options::default_in(lab.dims, true),
            ];
            Row {
                lab,
                runs: options.iter().map(|o| score(lab, o).unwrap()).collect(),
            }
        })
        .collect()
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_dead_reckoning_table() {
    let dir = reckon_tests::shared_dir()
        .expect("shared data folder")
        .join("traces");
    let labs = labs(&dir).unwrap();
    let rows = rows(&labs);
    assert!(
        rows.len() >= 6,
        "{} traces with a known geometry",
        rows.len()
    );
    println!(
        "| trace | rate Hz | stated m | travelled m | {} |",
        LABELS.map(|l| format!("{l}: back / peak m")).join(" | ")
    );
    let mut wins = [0usize; 2];
    let mut rts_wins = [0usize; 2];
    let mut pct = Vec::new();
    let mut seed_pct = Vec::new();
    for r in &rows {
        let cells: Vec<String> = r
            .runs
            .iter()
            .map(|(b, p)| match r.lab.travelled_m {
                Some(d) => format!("{b:.3} ({:.0}%) / {p:.3}", 100.0 * b / d),
                None => format!("{b:.3} / {p:.3}"),
            })
            .collect();
        println!(
            "| {} | {:.0} | {:.3} | {} | {} |",
            r.lab.name,
            r.lab.rate_hz,
            r.lab.stated_m,
            r.lab.travelled_m.map_or("?".into(), |d| format!("{d:.3}")),
            cells.join(" | ")
        );
        let g: Vec<f64> = r
            .runs
            .iter()
            .map(|x| geometry_error(*x, r.lab.stated_m))
            .collect();
        for i in 0..2 {
            wins[i] += usize::from(g[2] < g[i]);
            rts_wins[i] += usize::from(g[3] < g[i]);
        }
        if let Some(d) = r.lab.travelled_m {
            pct.push(100.0 * r.runs[2].0 / d);
            seed_pct.push(100.0 * r.runs[0].0 / d);
        }
    }
    let n = rows.len();
    println!(
        "default beats seed (Q = 0.1·I) on {}/{n} and seed (Q = I) on {}/{n} traces (geometry error), \
         smoothed on {}/{n} and {}/{n}; median back-at-start error {:.0}% of the distance travelled \
         (seed: {:.0}%) over {} traces",
        wins[0],
        wins[1],
        rts_wins[0],
        rts_wins[1],
        median(pct.clone()),
        median(seed_pct),
        pct.len()
    );
    // What holds on every recording whose rate resolves the motion (99 Hz and up): the
    // default comes back within 10% of the distance travelled and beats both seed presets'
    // geometry error, except where a seed preset's inertia happens to land it near the start.
    for r in rows.iter().filter(|r| r.lab.rate_hz >= 50.0) {
        if let Some(d) = r.lab.travelled_m {
            assert!(r.runs[2].0 < 0.10 * d, "{}: {:?}", r.lab.name, r.runs[2]);
        }
        assert!(
            r.runs[2].0 < 0.05 + 0.1 * r.lab.stated_m,
            "{}: {:?}",
            r.lab.name,
            r.runs[2]
        );
    }
}
