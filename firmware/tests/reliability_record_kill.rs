//! `reckon record` killed with SIGINT, SIGTERM or SIGKILL (the built binary, a real-time
//! simulated recording): the CSV reads up to its last complete row, at most what came after
//! the last flush is lost, and the sidecar is always whole JSON (it is replaced by a rename).
//! The signals are placed by watching the sidecar's flushes, and the checks are on the data,
//! not on how long anything took.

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
    /// The last flush seen before the signal: its sample count and sensor time, s.
    flushed: (u64, f64),
    sidecar: Sidecar,
    exit: std::process::ExitStatus,
}

/// The sidecar's counts (`sample_count`, `duration_s`), once a flush has written them.
fn flushed(s: &Sidecar) -> Option<(u64, f64)> {
    Some((
        s.extra.get("sample_count")?.as_u64()?,
        s.extra.get("duration_s")?.as_f64()?,
    ))
}

/// Starts a real-time recording, waits until its sidecar has shown `flushes` flushes (each
/// a new count: the CSV held those rows on disk before the sidecar said so), waits `then`
/// (only to vary where in the flush interval the signal lands; nothing is timed) and sends
/// `signal`.
fn record_and_kill(signal: Signal, flushes: usize, then: Duration) -> Left {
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
        .args(["--duration", "120s"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Only against a hang: a flush a second is due, so this is minutes of slack.
    let give_up = Instant::now() + Duration::from_secs(100);
    let mut seen: Vec<(u64, f64)> = Vec::new();
    while seen.len() < flushes {
        if let Some(f) = Sidecar::read(sidecar_path(&csv))
            .ok()
            .as_ref()
            .and_then(flushed)
            && seen.last().is_none_or(|last| f.0 > last.0)
        {
            seen.push(f);
        }
        assert!(Instant::now() < give_up, "{signal}: only {seen:?} flushed");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(then);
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
        flushed: *seen.last().unwrap(),
        sidecar,
        exit,
    }
}

fn status(s: &Sidecar) -> &str {
    s.extra["status"].as_str().unwrap()
}

/// Every row the last flush before the signal had counted is in the CSV.
fn keeps_the_flushed_rows(signal: Signal, left: &Left) {
    let (samples, t_s) = left.flushed;
    assert!(
        left.rows as u64 >= samples && left.last_t_s >= t_s,
        "{signal}: {} rows to {} s kept, {samples} to {t_s} s flushed",
        left.rows,
        left.last_t_s
    );
}

#[test]
fn sigint_and_sigterm_stop_the_recording_cleanly() {
    for (signal, then_ms) in [(Signal::SIGINT, 0), (Signal::SIGTERM, 500)] {
        let left = record_and_kill(signal, 2, Duration::from_millis(then_ms));
        assert!(left.exit.success(), "{signal}: {:?}", left.exit);
        assert_eq!(status(&left.sidecar), "complete", "{signal}");
        keeps_the_flushed_rows(signal, &left);
        // Every sample read up to the signal is kept, the unflushed tail too: the final count
        // is the CSV's rows, and its time the last row's.
        let (samples, t_s) = flushed(&left.sidecar).unwrap();
        assert_eq!(
            samples, left.rows as u64,
            "{signal}: {:?}",
            left.sidecar.extra
        );
        assert!(
            (t_s - left.last_t_s).abs() < 1e-9,
            "{signal}: {t_s} vs {}",
            left.last_t_s
        );
    }
}

#[test]
fn sigkill_loses_at_most_the_last_flush_interval() {
    // Killed right after a flush, and half a flush interval later.
    for (flushes, then_ms) in [(2, 0), (3, 500)] {
        let left = record_and_kill(Signal::SIGKILL, flushes, Duration::from_millis(then_ms));
        assert!(!left.exit.success());
        // The sidecar says the recording never finished.
        assert_eq!(status(&left.sidecar), "recording");
        // What is lost is only what came after the last flush: the rows that flush counted
        // are all there, and the sidecar left behind counts no more than the CSV holds.
        keeps_the_flushed_rows(Signal::SIGKILL, &left);
        let (samples, t_s) = flushed(&left.sidecar).unwrap();
        assert!(samples >= left.flushed.0, "{samples} < {:?}", left.flushed);
        assert!(samples as usize <= left.rows, "{samples} > {}", left.rows);
        assert!(t_s <= left.last_t_s, "{t_s} > {}", left.last_t_s);
        assert!(left.rows > 200, "{}", left.rows);
    }
}
