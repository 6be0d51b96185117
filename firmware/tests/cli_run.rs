//! `reckon run`'s summary through the built binary.

use std::process::Command;

#[test]
fn the_summary_names_the_source_and_its_address() {
    let o = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .args(["run", "--sim", "stationary", "--duration", "1s"])
        .args(["--format", "csv", "--out", "-"])
        .env_remove("RECKON_CONFIG")
        .output()
        .unwrap();
    assert!(o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("reckon run: the simulator (scenario stationary, seed 1) at address 0x68: "),
        "{e}"
    );
}

/// `--sim` without `--duration` ends at the scenario's end, says so, and exits 0.
#[test]
fn a_simulated_run_without_a_duration_ends_with_its_scenario() {
    let o = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .args([
            "run",
            "--sim",
            "there-and-back",
            "--seed",
            "5",
            "--pace",
            "fast",
        ])
        .args(["--format", "csv", "--out", "-"])
        .env_remove("RECKON_CONFIG")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("reckon run: the scenario there-and-back ended after "),
        "{e}"
    );
    assert!(e.contains("; end of the scenario"), "{e}");
}

/// A character device that is no terminal (`/dev/null`) is written to as a file: the
/// serial port check used to miss the "Not a typewriter" wording of ENOTTY.
#[test]
fn out_dev_null_is_written_as_a_file() {
    let o = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .args(["run", "--sim", "stationary", "--duration", "0.2s"])
        .args(["--format", "csv", "--out", "/dev/null"])
        .env_remove("RECKON_CONFIG")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(!e.contains("typewriter"), "{e}");
}
