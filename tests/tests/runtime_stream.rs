//! Streaming end to end over a real pseudo-terminal pair: `run`'s stream writes binary
//! frames into the slave side (opened as a serial port, as `--out /dev/pts/N` does),
//! `monitor`'s decoder reads them from the master side, and every estimate arrives intact,
//! also after garbage injected between frames.

use std::fs::File;
use std::io::{self, Write};
use std::sync::{Arc, Mutex};
use std::thread;

use reckon::commands::monitor::{Decoder, Sinks, decode_from};
use reckon::commands::run::stream;
use reckon::estimate::Estimate;
use reckon::io::{PolledFd, StopFlag, open_output};
use reckon::pipeline::device::{DeviceArgs, Pace};
use reckon::stream::binary::FrameDecoder;
use reckon::stream::{EstimateWriter, Format};

/// Passes frames through; after every `every`-th estimate (one flush per estimate) it writes
/// a burst of garbage. Keeps a copy of the frames (not the garbage) it passed.
struct Injector {
    inner: Box<dyn Write + Send>,
    frames: Arc<Mutex<Vec<u8>>>,
    flushes: usize,
    every: usize,
    injected: Arc<Mutex<usize>>,
}

impl Write for Injector {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.frames.lock().unwrap().extend_from_slice(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.flushes += 1;
        if self.flushes.is_multiple_of(self.every) {
            // Line noise without a zero byte: one undecodable chunk, ended by the next frame's
            // leading delimiter. Every third burst is longer than any frame.
            let len = if self.flushes.is_multiple_of(3 * self.every) {
                700
            } else {
                37
            };
            let noise: Vec<u8> = (0..len)
                .map(|i| 1 + ((i * 73 + self.flushes) % 255) as u8)
                .collect();
            self.inner.write_all(&noise)?;
            *self.injected.lock().unwrap() += 1;
        }
        self.inner.flush()
    }
}

#[test]
fn run_to_monitor_over_a_pty_survives_garbage() {
    let pty = nix::pty::openpty(None, None).expect("openpty");
    let slave_path = nix::unistd::ttyname(&pty.slave).expect("ttyname");
    let master = File::from(pty.master);

    // The monitor side: decode until the writer closes the slave.
    let reader = thread::spawn(move || {
        let mut input = PolledFd(master);
        let mut decoder = Decoder::new(Format::Binary).unwrap();
        let mut got = Vec::new();
        let mut collect = |e: &Estimate| -> io::Result<()> {
            got.push(*e);
            Ok(())
        };
        let mut sinks = Sinks {
            on_estimate: Some(&mut collect),
            status: None,
        };
        let summary =
            decode_from(&mut input, &mut decoder, &mut sinks, &StopFlag::new(), None).unwrap();
        (got, summary)
    });

    // The run side: the simulator through the real driver, as fast as possible, into the
    // slave opened as a serial port.
    let frames = Arc::new(Mutex::new(Vec::new()));
    let injected = Arc::new(Mutex::new(0));
    let port =
        open_output(slave_path.to_str().unwrap(), 115_200, false).expect("open the pty slave");
    // Our copy of the slave fd must go too, or the master never sees the end.
    drop(pty.slave);
    let injector = Injector {
        inner: port,
        frames: Arc::clone(&frames),
        flushes: 0,
        every: 25,
        injected: Arc::clone(&injected),
    };
    let mut out = EstimateWriter::new(Box::new(injector) as Box<dyn Write + Send>, Format::Binary);
    let device = DeviceArgs {
        sim: Some("there-and-back".into()),
        pace: Pace::Fast,
        ..DeviceArgs::default()
    };
    let config = reckon::config::Config::default();
    let duration = Some(std::time::Duration::from_secs(6));
    let mut source = device.open(&config, false, duration).expect("simulator");
    let summary = stream(
        source.as_mut(),
        &mut out,
        100.0,
        None,
        None,
        fusion_core::noise::ImuNoise::DATASHEET,
        duration,
        &StopFlag::new(),
    )
    .unwrap();
    drop(out);

    let (got, monitor) = reader.join().unwrap();
    let mut sent = Vec::new();
    FrameDecoder::new().feed(&frames.lock().unwrap(), &mut sent);
    let injected = *injected.lock().unwrap();

    assert_eq!(summary.estimates, 600, "6 s at 100 Hz");
    assert_eq!(sent.len(), 600);
    assert!(injected >= 20, "{injected} garbage bursts");
    assert_eq!(got, sent, "every estimate arrives, bit for bit, in order");
    let s = monitor.stats;
    assert_eq!(s.frames, 600);
    assert_eq!((s.crc_errors, s.gaps, s.missing), (0, 0, 0));
    assert_eq!(s.bad_frames + s.overruns, injected as u64, "{s:?}");
    assert!(s.overruns > 0, "{s:?}");
    // The simulator's estimates are flagged as such, numbered from 0.
    assert!(
        got.iter()
            .all(|e| e.flags.contains(reckon::estimate::Flags::SIMULATED))
    );
    assert_eq!(got.last().unwrap().seq, 599);
}
