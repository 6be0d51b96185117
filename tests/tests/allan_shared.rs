//! `reckon allan` on the lab's 40-minute stationary capture (`$RECKON_SHARED_DIR/traces/
//! clann__data2.csv`, 2.2 Hz with ordinary timestamp jitter): it must analyse, not be taken
//! for a trace with gaps.
//!
//! `RECKON_SHARED_DIR=/work/shared cargo test --release -p reckon-tests --test allan_shared
//! -- --ignored`

use reckon::allan::AllanJson;

#[test]
#[ignore = "needs the lab's shared recordings (../shared or RECKON_SHARED_DIR); run by .ci/run"]
fn shared_the_lab_capture_with_jittery_timestamps_analyses() {
    let trace = reckon_tests::shared_dir()
        .expect("the shared data folder (set RECKON_SHARED_DIR)")
        .join("traces/clann__data2.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args =
        reckon::commands::allan::parse(&[trace.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .unwrap();
    let (mut stdout, mut stderr) = (Vec::new(), Vec::new());
    reckon::commands::allan::run_to(&args, &mut stdout, &mut stderr).unwrap();
    let table = String::from_utf8(stdout).unwrap();
    assert!(
        table.starts_with(
            "reckon allan: clann__data2.csv: 5359 samples at 2.22 Hz from the timestamps"
        ),
        "{table}"
    );
    let notes = String::from_utf8(stderr).unwrap();
    assert!(!notes.contains("warning"), "{notes}");
    let json = AllanJson::read(&out.join("allan.json")).unwrap();
    for axis in [
        "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
    ] {
        let n = json.noise[axis].white_noise;
        assert!(n.is_finite() && n > 0.0, "{axis}: {n}");
    }
    assert!(out.join("gyro.png").exists() && out.join("accel.png").exists());
}
