//! `reckon monitor` survives garbage, truncated frames, a wrong baud rate (it says so) and
//! its serial port going away and coming back (a pseudo-terminal behind a symlink that is
//! removed and made again, as /dev/ttyUSB0 is when an adapter is pulled and plugged).

use std::fs::File;
use std::io::{self, Write};
use std::os::fd::AsRawFd;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use reckon::commands::monitor::{Decoder, Sinks, decode_from, follow_serial};
use reckon::estimate::Estimate;
use reckon::io::{StopFlag, TimedRead};
use reckon::stream::Format;
use reckon::stream::binary::encode;

fn estimate(seq: u32) -> Estimate {
    Estimate {
        seq,
        t_ns: u64::from(seq) * 10_000_000,
        q_nb: [1.0, 0.0, 0.0, 0.0],
        ..Estimate::default()
    }
}

/// A new pseudo-terminal: the master to write to, and `link` pointing at its slave.
fn port_at(link: &Path) -> File {
    let pty = nix::pty::openpty(None, None).unwrap();
    let slave = std::fs::read_link(format!("/proc/self/fd/{}", pty.slave.as_raw_fd())).unwrap();
    let _ = std::fs::remove_file(link);
    std::os::unix::fs::symlink(slave, link).unwrap();
    // The slave fd is dropped here: the monitor opens its own.
    File::from(pty.master)
}

fn wait_for(got: &Mutex<Vec<u32>>, what: impl Fn(&[u32]) -> bool, mut write: impl FnMut()) {
    let start = Instant::now();
    while !what(&got.lock().unwrap()) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{:?}",
            got.lock().unwrap()
        );
        write();
        thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_port_going_away_and_coming_back_is_followed_through_garbage_and_truncation() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("ttyUSB0");
    let mut master = port_at(&link);
    let got = Arc::new(Mutex::new(Vec::new()));
    let stop = StopFlag::new();
    let monitor = {
        let (got, stop, link) = (Arc::clone(&got), stop.clone(), link.clone());
        thread::spawn(move || {
            let mut decoder = Decoder::new(Format::Binary).unwrap();
            let mut collect = |e: &Estimate| -> io::Result<()> {
                got.lock().unwrap().push(e.seq);
                Ok(())
            };
            let mut sinks = Sinks {
                on_estimate: Some(&mut collect),
                status: None,
            };
            follow_serial(
                link.to_str().unwrap(),
                115_200,
                &mut decoder,
                &mut sinks,
                &stop,
                Some(Duration::from_secs(30)),
            )
            .unwrap()
        })
    };
    // Session 1: frames until the monitor has them (it opens the port and sets it raw
    // first), then garbage and a frame cut short in the middle of good frames.
    let mut seq = 0;
    wait_for(
        &got,
        |g| !g.is_empty(),
        || {
            master.write_all(&encode(&estimate(seq))).unwrap();
            seq += 1;
        },
    );
    let first = *got.lock().unwrap().first().unwrap();
    let sent = seq;
    let mut burst = Vec::new();
    for s in 1000..1010 {
        burst.extend(encode(&estimate(s)));
    }
    burst.extend([0x13, 0x37, 0xFF, 0x00, 0x42, 0x99, 0x17]);
    burst.extend(&encode(&estimate(1010))[..40]);
    for s in 1011..1020 {
        burst.extend(encode(&estimate(s)));
    }
    master.write_all(&burst).unwrap();
    wait_for(&got, |g| g.contains(&1019), || {});
    // The adapter is pulled: the pty closes and the device node goes away.
    drop(master);
    std::fs::remove_file(&link).unwrap();
    thread::sleep(Duration::from_millis(500));
    // ...and plugged in again.
    let mut master = port_at(&link);
    let mut seq = 2000;
    wait_for(
        &got,
        |g| g.iter().filter(|&&s| s >= 2000).count() >= 10,
        || {
            master.write_all(&encode(&estimate(seq))).unwrap();
            seq += 1;
        },
    );
    stop.raise();
    let summary = monitor.join().unwrap();
    let got = got.lock().unwrap().clone();
    // Everything after the first frame seen in session 1, in order; the cut frame is the
    // only one missing.
    let session1: Vec<u32> = got.iter().copied().filter(|&s| s < 2000).collect();
    let want: Vec<u32> = (first..sent)
        .chain((1000..1020).filter(|&s| s != 1010))
        .collect();
    assert_eq!(session1, want);
    assert!(session1.windows(2).all(|w| w[0] < w[1]));
    let session2: Vec<u32> = got.iter().copied().filter(|&s| s >= 2000).collect();
    assert!(session2.windows(2).all(|w| w[0] < w[1]), "{session2:?}");
    assert_eq!(summary.reconnects, 1, "{summary}");
    assert!(summary.stats.errors() >= 1, "{summary}");
    assert!(summary.hint.is_none(), "{summary}");
    assert!(
        summary.to_string().contains("came back 1 times"),
        "{summary}"
    );
}

#[test]
fn a_port_that_is_not_there_at_the_start_is_an_error() {
    let mut decoder = Decoder::new(Format::Binary).unwrap();
    let e = follow_serial(
        "/nonexistent/ttyUSB9",
        115_200,
        &mut decoder,
        &mut Sinks::default(),
        &StopFlag::new(),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cannot open serial port /nonexistent/ttyUSB9"),
        "{e}"
    );
}

/// Bytes as a UART at the wrong baud rate delivers them: garbage from start to end.
struct Bytes(Vec<u8>, usize);

impl TimedRead for Bytes {
    fn read_timeout(&mut self, buf: &mut [u8]) -> io::Result<Option<usize>> {
        if self.1 >= self.0.len() {
            return Ok(None);
        }
        let n = buf.len().min(self.0.len() - self.1).min(64);
        buf[..n].copy_from_slice(&self.0[self.1..self.1 + n]);
        self.1 += n;
        Ok(Some(n))
    }
}

#[test]
fn a_wrong_baud_rate_gets_a_hint_and_the_right_one_does_not() {
    // What 115200-baud frames look like read at 9600: each byte a smear of a few bits.
    let frames: Vec<u8> = (0..40).flat_map(|s| encode(&estimate(s))).collect();
    let smeared: Vec<u8> = frames
        .chunks(12)
        .map(|c| c.iter().fold(0u8, |a, b| a.rotate_left(3) ^ b) | 0x80)
        .cycle()
        .take(4000)
        .collect();
    let mut decoder = Decoder::new(Format::Binary).unwrap();
    let s = decode_from(
        &mut Bytes(smeared, 0),
        &mut decoder,
        &mut Sinks::default(),
        &StopFlag::new(),
        None,
    )
    .unwrap();
    assert_eq!(s.stats.frames, 0);
    let hint = s.hint.expect("a hint");
    assert!(
        hint.contains("baud rate") && hint.contains("--baud"),
        "{hint}"
    );
    // The same stream at the right rate: frames, and no hint.
    let mut decoder = Decoder::new(Format::Binary).unwrap();
    let s = decode_from(
        &mut Bytes(frames, 0),
        &mut decoder,
        &mut Sinks::default(),
        &StopFlag::new(),
        None,
    )
    .unwrap();
    assert_eq!((s.stats.frames, s.hint), (40, None));
}
