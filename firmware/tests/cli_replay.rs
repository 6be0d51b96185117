//! `reckon replay`'s notes on stderr about its input, through the built binary.

use std::path::Path;
use std::process::{Command, Output};

fn reckon(args: &[&str], dir: &Path) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .args(args)
        .current_dir(dir)
        .env_remove("RECKON_CONFIG")
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {o:?}");
    o
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn replay_tells_of_a_missing_sidecar_and_an_unfinished_recording() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    reckon(
        &["sim", "there-and-back", "--out", ".", "--name", "trip"],
        d,
    );
    let replay = |flags: &[&str]| {
        let mut args = vec!["replay", "trip.csv", "--no-plots", "--out", "r"];
        args.extend(flags);
        reckon(&args, d)
    };
    let with_sidecar = stderr(&replay(&[]));
    assert!(!with_sidecar.contains("sidecar"), "{with_sidecar}");
    assert!(!with_sidecar.contains("warning"), "{with_sidecar}");

    // Killed recorders leave `"status": "recording"`.
    let side = d.join("trip.json");
    let text = std::fs::read_to_string(&side).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["status"] = "recording".into();
    std::fs::write(&side, v.to_string()).unwrap();
    let o = replay(&[]);
    let e = stderr(&o);
    assert!(
        e.contains(
            "reckon: warning: trip.json: status \"recording\": the recording did not finish"
        ),
        "{e}"
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("stated truth"), "{out}");
    assert!(out.contains("against the truth"), "{out}");

    std::fs::remove_file(&side).unwrap();
    let e = stderr(&replay(&[]));
    assert!(
        e.contains(
            "reckon: note: no sidecar trip.json: it runs in 3-D unless --dims says otherwise, \
             and there is no stated ground truth (distance, return to the start) to compare with"
        ),
        "{e}"
    );
    let e = stderr(&replay(&["--dims", "1", "--json"]));
    assert!(
        e.contains(
            "reckon: note: no sidecar trip.json: there is no stated ground truth (distance, \
             return to the start) to compare with"
        ),
        "{e}"
    );
}
