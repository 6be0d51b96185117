//! The config file through the built binary: a file named by `--config` or `$RECKON_CONFIG`
//! is read and checked whatever the command, and a value out of range names the file, line
//! and key, not a flag.

use std::path::Path;
use std::process::{Command, Output};

fn reckon(args: &[&str], env_config: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_reckon"));
    c.args(args).env_remove("RECKON_CONFIG");
    if let Some(path) = env_config {
        c.env("RECKON_CONFIG", path);
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_broken_config_file_is_an_error_for_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("syntax.toml");
    std::fs::write(&bad, "[run\nformat = \"csv\"\n").unwrap();
    let unknown = dir.path().join("unknown.toml");
    std::fs::write(&unknown, "[run]\nbaud = 9600\nfromat = \"csv\"\n").unwrap();
    let good = dir.path().join("good.toml");
    std::fs::write(&good, "[run]\nbaud = 9600\n").unwrap();
    let bad_s = bad.to_str().unwrap();
    // `sim --list` reads no settings at all: it used to succeed.
    for args in [
        &["--config", bad_s, "sim", "--list"][..],
        &["sim", "--list", "--config", bad_s],
    ] {
        let o = reckon(args, None);
        assert!(!o.status.success(), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains(&format!("{bad_s}:1:")), "{e}");
        assert!(o.stdout.is_empty(), "nothing is done: {e}");
    }
    let o = reckon(&["sim", "--list"], Some(&unknown));
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "{}:3:1: unknown field `fromat`",
            unknown.display()
        )),
        "{e}"
    );
    // A good file, or none, changes nothing for such a command.
    assert!(reckon(&["sim", "--list"], Some(&good)).status.success());
    assert!(reckon(&["sim", "--list"], None).status.success());
}

#[test]
fn a_value_out_of_range_in_the_file_names_the_file_and_key_not_a_flag() {
    let dir = tempfile::tempdir().unwrap();
    let odr = dir.path().join("odr_zero.toml");
    std::fs::write(&odr, "[device]\nodr_hz = 0.0\n").unwrap();
    let out = dir.path().join("x.csv");
    let o = reckon(
        &[
            "--config",
            odr.to_str().unwrap(),
            "run",
            "--sim",
            "stationary",
            "--duration",
            "1s",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "{}:2:10: device.odr_hz = 0.0 Hz is out of range",
            odr.display()
        )) && !e.contains("--odr"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
    // The flag's own value is still reported as the flag.
    let o = reckon(
        &[
            "run",
            "--sim",
            "stationary",
            "--odr",
            "0",
            "--duration",
            "1s",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        stderr(&o).contains("--odr 0 Hz is out of range"),
        "{}",
        stderr(&o)
    );
}

/// A relative path in the config file is from the file's folder, whatever the working
/// directory; a path that cannot be read names the config file and the key.
#[test]
fn relative_paths_in_the_file_are_from_its_folder_and_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("conf")).unwrap();
    std::fs::create_dir_all(dir.path().join("cal")).unwrap();
    std::fs::create_dir_all(dir.path().join("elsewhere")).unwrap();
    std::fs::write(
        dir.path().join("cal/m.json"),
        "{\"hard_iron_ut\": [0, 0, 0], \"soft_iron\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \
         \"field_ut\": 48}",
    )
    .unwrap();
    let config = dir.path().join("conf/r.toml");
    let run = |mag_cal: &str| {
        std::fs::write(&config, format!("[run]\nmag_cal = \"{mag_cal}\"\n")).unwrap();
        Command::new(env!("CARGO_BIN_EXE_reckon"))
            .args(["--config", config.to_str().unwrap(), "run"])
            .args([
                "--sim",
                "stationary",
                "--duration",
                "0.2s",
                "--format",
                "csv",
            ])
            .env_remove("RECKON_CONFIG")
            .current_dir(dir.path().join("elsewhere"))
            .output()
            .unwrap()
    };
    let o = run("../cal/m.json");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run("../cal/missing.json");
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "{}: run.mag_cal: cannot read the magnetometer calibration {}",
            config.display(),
            dir.path().join("conf/../cal/missing.json").display()
        )),
        "{e}"
    );
}
