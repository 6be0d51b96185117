//! `reckon record`'s checks of its flags and its output folder, through the built binary.

use std::path::Path;
use std::process::{Command, Output};

fn record(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reckon"))
        .arg("record")
        .args(args)
        .env_remove("RECKON_CONFIG")
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_zero_duration_is_refused_before_any_file_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let o = record(
        &["--sim", "stationary", "--duration", "0s", "--out", "new/x"],
        dir.path(),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--duration") && e.contains("records nothing"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "{e}");
}

#[test]
fn the_folder_of_out_is_created_as_sim_does() {
    let dir = tempfile::tempdir().unwrap();
    let o = record(
        &[
            "--sim",
            "stationary",
            "--duration",
            "0.2s",
            "--out",
            "new/sub/x",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["x.csv", "x.json", "x.truth.csv"] {
        assert!(dir.path().join("new/sub").join(name).is_file(), "{name}");
    }
}

#[test]
fn truth_that_is_not_an_object_says_what_is_expected() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("arr.json"), "[1.8288, true]\n").unwrap();
    let o = record(
        &[
            "--sim",
            "stationary",
            "--duration",
            "0.2s",
            "--out",
            "x",
            "--truth",
            "arr.json",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("arr.json: --truth expects a JSON object of what is known of the motion")
            && e.contains("\"distance_m\"")
            && e.ends_with("not an array\n")
            && !e.contains("RawGroundTruth"),
        "{e}"
    );
    assert!(!dir.path().join("x.csv").exists());
}

#[test]
fn a_simulated_recording_without_a_duration_ends_with_its_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let o = record(
        &["--sim", "there-and-back", "--pace", "fast", "--out", "tab"],
        dir.path(),
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("reckon record: the scenario there-and-back ended after "),
        "{e}"
    );
    let sidecar = std::fs::read_to_string(dir.path().join("tab.json")).unwrap();
    assert!(sidecar.contains("\"status\": \"complete\""), "{sidecar}");
}
