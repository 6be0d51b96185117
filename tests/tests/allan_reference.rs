//! The lab's Allan reference datasets (`../shared/allan-ref/`: NBS14, PHASE.DAT, pink noise,
//! OCXO, a Keysight 53230A noise floor) against their published / Stable32 values, within
//! the tolerances recorded there, term counts exact; and the confidence intervals from
//! Greenhall's EDF with the tables' noise types.
//!
//! Only the deviations reckon computes (ADEV, OADEV, MDEV, TDEV) are checked. Where a
//! table gives Stable32's noise type per tau, the lag-1 noise identification must find the
//! same one.

use std::path::{Path, PathBuf};

use fusion_core::allan::{NoiseType, Statistic, ci, phase::freq_to_phase_in_place};
use serde_json::Value;

fn reference_dir() -> PathBuf {
    reckon_tests::shared_dir()
        .expect("shared data folder (RECKON_SHARED_DIR)")
        .join("allan-ref")
}

fn read_values(path: &Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

/// The phase series of a dataset (converted and pre-processed as its entry says) and its
/// rate.
fn phase_of(dir: &Path, dataset: &Value) -> (Vec<f64>, f64) {
    let mut v = read_values(&dir.join(dataset["file"].as_str().unwrap()));
    assert_eq!(v.len() as u64, dataset["count"].as_u64().unwrap());
    let rate = dataset["rate_hz"].as_f64().unwrap();
    if dataset.get("preprocessing").is_some() {
        // ocxo_frequency_hz: y = (f − 1e7)/1e7.
        for f in &mut v {
            *f = (*f - 1.0e7) / 1.0e7;
        }
    }
    if dataset["data_type"] == "freq" {
        v.push(0.0);
        freq_to_phase_in_place(&mut v, rate);
    }
    (v, rate)
}

fn statistic(name: &str) -> Option<Statistic> {
    Statistic::ALL.into_iter().find(|s| s.name() == name)
}

#[test]
#[ignore = "needs the lab's shared data; run by .ci/run"]
fn shared_allan_reference_values_term_counts_and_intervals() {
    let dir = reference_dir();
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let datasets = &json["datasets"];
    let (mut points, mut counts, mut intervals) = (0, 0, 0);
    let (mut id_same, mut id_total) = (0, 0);
    for (case, entry) in json["expected"].as_object().unwrap() {
        for input in entry["datasets"].as_array().unwrap() {
            let dataset = &datasets[input.as_str().unwrap()];
            let (phase, rate) = phase_of(&dir, dataset);
            let tau0 = dataset["tau0_s"].as_f64().unwrap();
            for (stat_name, tables) in entry["statistics"].as_object().unwrap() {
                let Some(stat) = statistic(stat_name) else {
                    continue;
                };
                for (t, table) in tables.as_array().unwrap().iter().enumerate() {
                    let what = format!("{case}/{input}/{stat_name}[{t}]");
                    let rel = table["tolerance"]["rel"].as_f64().unwrap();
                    let afs = table["af"].as_array().unwrap();
                    for (i, pt) in table["points"].as_array().unwrap().iter().enumerate() {
                        let (tau, want) = (pt[0].as_f64().unwrap(), pt[1].as_f64().unwrap());
                        let m = afs[i].as_u64().unwrap() as usize;
                        assert!((tau - m as f64 * tau0).abs() < 1e-9 * tau, "{what}: tau");
                        let p = stat
                            .point(&phase, rate, m)
                            .unwrap_or_else(|| panic!("{what}: no point at m={m}"));
                        assert!(
                            (p.dev - want).abs() <= rel * want,
                            "{what}: m={m} dev {} vs {want} (rel {:.2e} > {rel:e})",
                            p.dev,
                            (p.dev - want).abs() / want
                        );
                        points += 1;
                        if let Some(n) = table.get("n") {
                            assert_eq!(p.n_terms as u64, n[i].as_u64().unwrap(), "{what}: m={m}");
                            counts += 1;
                        }
                        if let Some(bounds) = table.get("ci_1sigma") {
                            let alpha = table["alpha"][i].as_i64().unwrap() as i32;
                            let ci_rel = table["ci_tolerance"]["rel"].as_f64().unwrap_or(1e-3);
                            let noise = NoiseType::from_alpha(alpha);
                            let edf = stat.edf(noise, m, phase.len()).unwrap();
                            let (lo, hi) = ci::interval(p.dev, edf, ci::ONE_SIGMA);
                            let (want_lo, want_hi) = (
                                bounds[i][0].as_f64().unwrap(),
                                bounds[i][1].as_f64().unwrap(),
                            );
                            assert!(
                                (lo - want_lo).abs() <= ci_rel * want_lo
                                    && (hi - want_hi).abs() <= ci_rel * want_hi,
                                "{what}: m={m} alpha={alpha} CI [{lo}, {hi}] vs [{want_lo}, {want_hi}]"
                            );
                            intervals += 1;
                            if let Some(id) = fusion_core::allan::noise_id::lag1(&phase, m) {
                                id_total += 1;
                                if id.noise == noise {
                                    id_same += 1;
                                } else {
                                    eprintln!(
                                        "{what}: m={m} lag-1 {:?} vs Stable32 alpha {alpha}",
                                        id.noise
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("{points} deviations, {counts} term counts, {intervals} intervals checked");
    eprintln!("lag-1 noise id equals Stable32's alpha at {id_same} of {id_total} taus");
    assert!(points > 1500 && counts > 1500 && intervals > 50);
    assert!(id_total > 50 && id_same == id_total);
}
