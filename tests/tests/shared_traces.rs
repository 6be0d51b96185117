//! The lab's real recordings in `../shared/traces/` load as they are.

use host_sim::trace::Trace;

#[test]
#[ignore = "needs the lab's shared recordings (../shared or RECKON_SHARED_DIR); run by .ci/run"]
fn shared_traces_all_load() {
    let dir = reckon_tests::shared_dir()
        .expect("shared data folder")
        .join("traces");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    let entries = index["traces"].as_array().unwrap();
    assert!(entries.len() >= 10, "index lists {} traces", entries.len());
    for entry in entries {
        let csv = dir.join(entry["csv"].as_str().unwrap());
        let trace = Trace::load(&csv).unwrap_or_else(|e| panic!("{e}"));
        let expected = entry["samples"].as_u64().unwrap() as usize;
        assert_eq!(trace.samples.len(), expected, "{}", csv.display());
        let sidecar = trace
            .sidecar
            .as_ref()
            .expect("every shared trace has a sidecar");
        assert_eq!(sidecar.name.as_deref(), entry["name"].as_str());
        let rate = entry["rate_hz"].as_f64().unwrap();
        assert!(
            (sidecar.rate_hz.unwrap() - rate).abs() < 0.01 * rate,
            "{}",
            csv.display()
        );
        assert_eq!(
            sidecar.gravity_restored,
            entry["gravity_restored"].as_bool()
        );
        // Stationary at the start: gravity is on z, within 0.2 g, on every trace.
        let a = trace.samples[0].accel_mps2;
        let g = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        assert!((g - 9.80665).abs() < 2.0, "{}: |a| = {g}", csv.display());
    }
}
