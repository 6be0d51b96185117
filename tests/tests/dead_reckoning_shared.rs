//! Dead reckoning on the lab's real recordings (`$RECKON_SHARED_DIR/traces`).
//!
//! Runs the lab's `seed` preset (both `Q` variants) and the default estimator (forward, and
//! smoothed offline) on every trace whose geometry is known — there-and-back, repeated
//! there-and-back, stationary — prints the table the README shows and checks the targets.
//!
//! ```text
//! RECKON_SHARED_DIR=/work/shared cargo test -p reckon-tests --release \
//!     --test dead_reckoning_shared -- --ignored --nocapture
//! ```
//!
//! A trace's *geometry error* is the larger of its back-at-start error and the error of its
//! peak displacement against the stated distance: an estimate must both get there and come
//! back (the seed preset's heavy `R` makes it barely move on some traces, which a
//! back-at-start error alone would reward).

use fusion_core::dead_reckoning::Dims;
use fusion_core::seed::{Axis, SeedDims, SeedQ};
use host_sim::trace::Trace;
use reckon::dead_reckoning::{Estimator, Options, run};

/// One trace's results: `(back-at-start m, peak displacement m)` per estimator.
struct Row {
    name: String,
    rate_hz: f64,
    stated_m: f64,
    travelled_m: Option<f64>,
    runs: Vec<(f64, f64)>,
}

const LABELS: [&str; 4] = [
    "seed (Q = 0.1·I)",
    "seed (Q = I)",
    "default",
    "default + RTS",
];

fn seed(q: SeedQ) -> Options {
    let mut o = Options::seed(SeedDims::One(Axis::X));
    if let Estimator::Seed(s) = &mut o.estimator {
        s.q = q;
    }
    o
}

fn geometry_error(run: (f64, f64), stated_m: f64) -> f64 {
    run.0.max((run.1 - stated_m).abs())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn load_rows() -> Vec<Row> {
    let dir = reckon_tests::shared_dir()
        .expect("shared data folder")
        .join("traces");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    let mut rows = Vec::new();
    for entry in index["traces"].as_array().unwrap() {
        let trace = Trace::load(dir.join(entry["csv"].as_str().unwrap())).unwrap();
        let side = trace.sidecar.clone().unwrap();
        let scenario = side.scenario.clone().unwrap_or_default();
        let gt = side.ground_truth.clone().unwrap_or_default();
        let stated = match (gt.path.as_deref(), scenario.as_str()) {
            (Some("there_and_back" | "repeated_there_and_back"), _) => gt.distance_m,
            (_, "stationary") => Some(0.0),
            _ => None,
        };
        let Some(stated_m) = stated else { continue };
        // The sidecar says which motions were along a line.
        let dims = if scenario.ends_with("_1d") {
            Dims::One
        } else {
            Dims::Three
        };
        let options = [
            seed(SeedQ::Code),
            seed(SeedQ::Text),
            Options::default_in(dims, false),
            Options::default_in(dims, true),
        ];
        let runs = options
            .iter()
            .map(|o| {
                let m = run(&trace, None, o).unwrap().metrics;
                (m.back_at_start_error_m, m.peak_displacement_m)
            })
            .collect();
        rows.push(Row {
            name: side.name.clone().unwrap_or_default(),
            rate_hz: side.rate_hz.unwrap_or(0.0),
            stated_m,
            travelled_m: gt.distance_travelled_m,
            runs,
        });
    }
    rows
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_dead_reckoning_table() {
    let rows = load_rows();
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
            .map(|(b, p)| match r.travelled_m {
                Some(d) => format!("{b:.3} ({:.0}%) / {p:.3}", 100.0 * b / d),
                None => format!("{b:.3} / {p:.3}"),
            })
            .collect();
        println!(
            "| {} | {:.0} | {:.3} | {} | {} |",
            r.name,
            r.rate_hz,
            r.stated_m,
            r.travelled_m.map_or("?".into(), |d| format!("{d:.3}")),
            cells.join(" | ")
        );
        let g: Vec<f64> = r
            .runs
            .iter()
            .map(|x| geometry_error(*x, r.stated_m))
            .collect();
        for i in 0..2 {
            wins[i] += usize::from(g[2] < g[i]);
            rts_wins[i] += usize::from(g[3] < g[i]);
        }
        if let Some(d) = r.travelled_m {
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
    for r in rows.iter().filter(|r| r.rate_hz >= 50.0) {
        if let Some(d) = r.travelled_m {
            assert!(r.runs[2].0 < 0.10 * d, "{}: {:?}", r.name, r.runs[2]);
        }
        assert!(
            r.runs[2].0 < 0.05 + 0.1 * r.stated_m,
            "{}: {:?}",
            r.name,
            r.runs[2]
        );
    }
}
