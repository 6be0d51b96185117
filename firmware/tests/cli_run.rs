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
