//! Agreement with allantools 2024.6 to 1e-9 relative, term counts and taus exact.
//!
//! The series are regenerated here bit-identically from the generator in
//! `bench/allantools/datasets.py`; `bench/allantools/golden.json` holds what allantools
//! (and scipy) computed from them (`bench/allantools/run.sh golden` remakes it).

use fusion_core::allan::{
    NoiseType, Statistic, ci, noise_id, phase::freq_to_phase_in_place, taus::TauSet,
};
use serde_json::Value;

/// The 64-bit LCG of `datasets.py`.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1_u64 << 53) as f64
    }

    fn gauss(&mut self) -> f64 {
        let mut total = 0.0;
        for _ in 0..4 {
            total += self.uniform();
        }
        total - 2.0
    }
}

/// `datasets.dataset(name)`: values, rate, whether they are phase.
fn dataset(name: &str) -> (Vec<f64>, f64, bool) {
    match name {
        "white_fm" => {
            let mut g = Lcg(1);
            (
                (0..20_000).map(|_| 0.05 + 1e-3 * g.gauss()).collect(),
                100.0,
                false,
            )
        }
        "random_walk_fm" => {
            let mut g = Lcg(2);
            let mut walk = 0.0;
            let v = (0..20_000)
                .map(|_| {
                    walk += 1e-5 * g.gauss();
                    walk + 1e-4 * g.gauss()
                })
                .collect();
            (v, 50.0, false)
        }
        "imu_like" => {
            let mut g = Lcg(3);
            let (mut markov, mut walk) = (0.0, 0.0);
            let v = (0..50_000)
                .map(|_| {
                    markov = 0.999 * markov + 2e-5 * g.gauss();
                    walk += 2e-6 * g.gauss();
                    9.80665 + 2e-3 * g.gauss() + markov + walk
                })
                .collect();
            (v, 200.0, false)
        }
        "white_pm_phase" => {
            let mut g = Lcg(4);
            ((0..10_000).map(|_| 1e-9 * g.gauss()).collect(), 1.0, true)
        }
        "small_all" => {
            let mut g = Lcg(5);
            let mut walk = 0.0;
            let v = (0..700)
                .map(|_| {
                    walk += 0.01 * g.gauss();
                    walk + g.gauss()
                })
                .collect();
            (v, 10.0, false)
        }
        _ => panic!("unknown dataset {name}"),
    }
}

fn golden() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../bench/allantools/golden.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect(path)).unwrap()
}

fn phase_of(name: &str) -> (Vec<f64>, f64) {
    let (mut v, rate, is_phase) = dataset(name);
    if !is_phase {
        v.push(0.0);
        freq_to_phase_in_place(&mut v, rate);
    }
    (v, rate)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// The factors allantools uses for a tau list: round(τ·rate) half to even, 0 < m < N,
/// unique and sorted.
fn factors_of_list(taus: &[f64], rate: f64, n_phase: usize) -> Vec<usize> {
    let mut m: Vec<usize> = taus
        .iter()
        .map(|t| (t * rate).round_ties_even() as usize)
        .filter(|&m| m > 0 && m < n_phase)
        .collect();
    m.sort_unstable();
    m.dedup();
    m
}

#[test]
fn deviations_taus_and_term_counts_match_allantools() {
    let g = golden();
    let mut compared = 0;
    for (name, entry) in g["datasets"].as_object().unwrap() {
        let (phase, rate) = phase_of(name);
        assert_eq!(rate, entry["rate_hz"].as_f64().unwrap());
        for (set, stats) in entry["taus"].as_object().unwrap() {
            let factors: Vec<usize> = match set.as_str() {
                "octave" => TauSet::Octave.factors(phase.len()).collect(),
                "decade" => TauSet::Decade.factors(phase.len()).collect(),
                "all" => TauSet::All.factors(phase.len()).collect(),
                _ => factors_of_list(&[0.5, 1.0, 3.0, 7.7, 12.3, 40.0], rate, phase.len()),
            };
            for stat in Statistic::ALL {
                let want = &stats[stat.name()];
                let points: Vec<_> = factors
                    .iter()
                    .filter_map(|&m| stat.point(&phase, rate, m))
                    .collect();
                let (taus, devs) = (floats(&want["tau_s"]), floats(&want["dev"]));
                let ns: Vec<usize> = want["n"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| n.as_u64().unwrap() as usize)
                    .collect();
                let what = format!("{name} {set} {}", stat.name());
                assert_eq!(points.len(), taus.len(), "{what}: number of taus");
                for (i, p) in points.iter().enumerate() {
                    assert_eq!(p.tau_s, taus[i], "{what}: tau {i}");
                    assert_eq!(p.n_terms, ns[i], "{what}: n at tau {}", p.tau_s);
                    assert!(
                        close(p.dev, devs[i], 1e-9),
                        "{what}: tau {} dev {} vs allantools {}",
                        p.tau_s,
                        p.dev,
                        devs[i]
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 1000, "compared only {compared} points");
}

#[test]
fn edf_confidence_intervals_and_noise_id_match_allantools() {
    let g = golden();
    for (name, entry) in g["datasets"].as_object().unwrap() {
        let (phase, rate) = phase_of(name);
        let ci_ref = &entry["oadev_octave_ci"];
        let dev_ref = floats(&entry["taus"]["octave"]["oadev"]["dev"]);
        let ms: Vec<usize> = ci_ref["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_u64().unwrap() as usize)
            .collect();
        let (edf_w, lo_w, hi_w) = (
            floats(&ci_ref["edf_white_fm"]),
            floats(&ci_ref["lo_white_fm"]),
            floats(&ci_ref["hi_white_fm"]),
        );
        for (i, &m) in ms.iter().enumerate() {
            let p = Statistic::Oadev.point(&phase, rate, m).unwrap();
            let edf = Statistic::Oadev
                .edf(NoiseType::WhiteFrequency, m, phase.len())
                .unwrap();
            assert!(
                close(edf, edf_w[i], 1e-9),
                "{name} m={m}: edf {edf} vs {}",
                edf_w[i]
            );
            let (lo, hi) = ci::interval(p.dev, edf, ci::ONE_SIGMA);
            assert!(
                close(lo, lo_w[i], 1e-9),
                "{name} m={m}: lo {lo} vs {}",
                lo_w[i]
            );
            assert!(
                close(hi, hi_w[i], 1e-9),
                "{name} m={m}: hi {hi} vs {}",
                hi_w[i]
            );
            assert!(close(p.dev, dev_ref[i], 1e-9));
        }
        // Noise identification where allantools does it (≥ 30 decimated points).
        let alphas = ci_ref["alpha_id"].as_array().unwrap();
        let (edf_id, lo_id) = (floats(&ci_ref["edf_id"]), floats(&ci_ref["lo_id"]));
        for (i, alpha) in alphas.iter().enumerate() {
            let m = ms[i];
            let want = NoiseType::from_alpha(alpha.as_i64().unwrap() as i32);
            let id = noise_id::lag1(&phase, m).unwrap();
            assert_eq!(id.noise, want, "{name} m={m}: {id:?}");
            let edf = Statistic::Oadev.edf(id.noise, m, phase.len()).unwrap();
            assert!(
                close(edf, edf_id[i], 1e-9),
                "{name} m={m}: edf {edf} vs {}",
                edf_id[i]
            );
            let p = Statistic::Oadev.point(&phase, rate, m).unwrap();
            let (lo, _) = ci::interval(p.dev, edf, ci::ONE_SIGMA);
            assert!(close(lo, lo_id[i], 1e-9), "{name} m={m}");
        }
        assert!(
            noise_id::lag1(&phase, phase.len().div_ceil(29)).is_none(),
            "fewer than 30 points"
        );
    }
}

#[test]
fn chi2_quantiles_match_scipy() {
    let g = golden();
    for row in g["chi2_ppf"].as_array().unwrap() {
        let (p, k, want) = (
            row[0].as_f64().unwrap(),
            row[1].as_f64().unwrap(),
            row[2].as_f64().unwrap(),
        );
        let got = ci::chi2_quantile(p, k);
        assert!(
            close(got, want, 1e-10),
            "p={p} k={k}: {got} vs scipy {want}"
        );
    }
}
