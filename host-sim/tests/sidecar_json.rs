//! A sidecar's numbers read back exactly as they were written: the simulated part's drawn
//! errors and the rates a replay and an Allan analysis take from it.

use host_sim::trace::Sidecar;
use serde_json::json;

#[test]
fn a_sidecars_floats_read_back_bit_identical() {
    // Values whose shortest decimal form is 17 digits: serde_json's default parser can be
    // one unit in the last place off on them.
    let values = [
        0.040_102_276_970_259_844_f64,
        0.010_926_020_544_917_004,
        221.800_506_591_796_88,
        -9.003_909_577_428_79,
    ];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.json");
    let mut side = Sidecar {
        rate_hz: Some(values[2]),
        ..Sidecar::default()
    };
    side.extra.insert("numbers".into(), json!(values));
    side.write_atomic(&path).unwrap();
    let back = Sidecar::read(&path).unwrap();
    assert_eq!(back.rate_hz.map(f64::to_bits), Some(values[2].to_bits()));
    let numbers: Vec<f64> = serde_json::from_value(back.extra["numbers"].clone()).unwrap();
    assert_eq!(
        numbers.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}
