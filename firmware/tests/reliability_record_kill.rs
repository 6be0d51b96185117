//! `reckon record` killed with SIGINT, SIGTERM or SIGKILL (the built binary, a real-time
//! simulated recording): the CSV reads up to its last complete row, at most the last flush
//! interval is lost, and the sidecar is always whole JSON (it is replaced by a rename).

use std::io::Cursor;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use host_sim::trace::{Sidecar, TraceReader, read_truth, sidecar_path, truth_path};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// What was on disk after the kill.
struct Left {
    /// Complete rows.
    rows: usize,
    /// Time of the last complete row, s.
    last_t_s: f64,
    /// Wall time from the first row being on disk to the kill, s.
    recorded_s: f64,
    sidecar: Sidecar,
    exit: std::process::ExitStatus,
}

fn record_and_kill(signal: Signal, after: Duration) -> Left {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("killed");
    let csv = dir.path().join("killed.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .args([
            "record",
            "--sim",
            "stationary",
            "--pace",
            "realtime",
            "--out",
        ])
        .arg(&out)
        .args(["--duration", "60s"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The recording has begun once its first flush reached the disk.
    let wait_start = Instant::now();
    let started = loop {
        let rows = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if rows > 1 {
            break Instant::now();
        }
        assert!(
            wait_start.elapsed() < Duration::from_secs(20),
            "no rows on disk"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    std::thread::sleep(after);
    let recorded_s = started.elapsed().as_secs_f64();
    kill(Pid::from_raw(child.id() as i32), signal).unwrap();
    let exit = child.wait().unwrap();
    let text = std::fs::read(&csv).unwrap();
    // Up to the last newline: what a reader can rely on.
    let end = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let rows: Vec<_> = TraceReader::new(Cursor::new(&text[..end]), &csv)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("{signal}: the CSV does not parse: {e}"));
    // The ground truth, likewise up to its last complete row.
    let truth = std::fs::read(truth_path(&csv)).unwrap();
    let truth_end = truth.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let cut = dir.path().join("cut.truth.csv");
    std::fs::write(&cut, &truth[..truth_end]).unwrap();
    let truth_rows = read_truth(&cut)
        .unwrap_or_else(|e| panic!("{signal}: the truth does not parse: {e}"))
        .len();
    std::fs::remove_file(&cut).unwrap();
    assert!(truth_rows > 0 || rows.is_empty());
    let sidecar = Sidecar::read(sidecar_path(&csv))
        .unwrap_or_else(|e| panic!("{signal}: the sidecar is not whole: {e}"));
    // Nothing but the trace, its truth, the sidecar (and perhaps a half-written temporary).
    for f in std::fs::read_dir(dir.path()).unwrap() {
        let name = f.unwrap().file_name().into_string().unwrap();
        assert!(
            [
                "killed.csv",
                "killed.truth.csv",
                "killed.json",
                "killed.json.tmp"
            ]
            .contains(&name.as_str()),
            "{name}"
        );
    }
    Left {
        rows: rows.len(),
        last_t_s: rows
            .last()
            .map_or(0.0, |s: &host_sim::trace::ImuSample| s.t_s()),
        recorded_s,
        sidecar,
        exit,
    }
}

fn status(s: &Sidecar) -> &str {
    s.extra["status"].as_str().unwrap()
}

#[test]
fn sigint_and_sigterm_stop_the_recording_cleanly() {
    for signal in [Signal::SIGINT, Signal::SIGTERM] {
        let left = record_and_kill(signal, Duration::from_millis(1500));
        assert!(left.exit.success(), "{signal}: {:?}", left.exit);
        assert_eq!(status(&left.sidecar), "complete", "{signal}");
        // Every sample up to the signal is kept: ~1.5 s of recording after the first flush
        // (which itself came a second in).
        assert!(
            left.last_t_s > left.recorded_s + 0.8,
            "{signal}: {} s",
            left.last_t_s
        );
        let samples = left.sidecar.extra["sample_count"].as_u64();
        assert_eq!(
            samples,
            Some(left.rows as u64),
            "{signal}: {:?}",
            left.sidecar.extra
        );
    }
}

#[test]
fn sigkill_loses_at_most_the_last_flush_interval() {
    for after_ms in [1300, 2100] {
        let left = record_and_kill(Signal::SIGKILL, Duration::from_millis(after_ms));
        assert!(!left.exit.success());
        // The sidecar says the recording never finished.
        assert_eq!(status(&left.sidecar), "recording");
        // The first flush was at about 1 s of sensor time; the kill came `recorded_s` later.
        // At most one flush interval (1 s) is lost, with 0.3 s for the host's timing.
        let sensor_at_kill_s = 1.0 + left.recorded_s;
        eprintln!(
            "SIGKILL at ~{sensor_at_kill_s:.2} s of sensor time: {} rows kept, the last at {:.2} s",
            left.rows, left.last_t_s
        );
        assert!(
            left.last_t_s > sensor_at_kill_s - 1.0 - 0.3,
            "{} s kept of {sensor_at_kill_s} s",
            left.last_t_s
        );
        // The sidecar's counts are from a flush the CSV already holds.
        let samples = left.sidecar.extra["sample_count"].as_u64().unwrap();
        assert!(samples as usize <= left.rows, "{samples} > {}", left.rows);
        assert!(left.rows > 200, "{}", left.rows);
    }
}
