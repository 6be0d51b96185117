//! Where streams go and come from: stdout/stdin, serial ports, files; and the stop flag that
//! Ctrl-C and SIGTERM raise.

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context;

/// Raised by SIGINT (Ctrl-C) or SIGTERM (systemd stop); loops check it and stop cleanly.
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// A flag nothing raises but [`StopFlag::raise`] (for tests and library use).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A flag raised by SIGINT and SIGTERM. A second Ctrl-C while stopping kills the
    /// process, as usual.
    ///
    /// # Errors
    /// The handlers cannot be installed.
    pub fn from_signals() -> anyhow::Result<Self> {
        let flag = Self::new();
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // The order matters: the conditional default only fires if the flag is already set.
            signal_hook::flag::register_conditional_default(sig, Arc::clone(&flag.0))
                .context("cannot install the signal handler")?;
            signal_hook::flag::register(sig, Arc::clone(&flag.0))
                .context("cannot install the signal handler")?;
        }
        Ok(flag)
    }

    /// Asks the loop to stop.
    pub fn raise(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once a stop was asked for.
    #[must_use]
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Opens where `reckon run` writes: `-` is stdout, a terminal or serial port is opened raw at
/// `baud`, anything else is a file, created new (an existing file is refused unless `force`).
///
/// # Errors
/// The port or file cannot be opened.
pub fn open_output(spec: &str, baud: u32, force: bool) -> anyhow::Result<Box<dyn Write + Send>> {
    if spec == "-" {
        return Ok(Box::new(io::stdout()));
    }
    let path = Path::new(spec);
    let is_char_device = std::fs::metadata(path).is_ok_and(|m| m.file_type().is_char_device());
    if is_char_device {
        match open_serial(spec, baud) {
            Ok(port) => return Ok(Box::new(port)),
            // Not a terminal (e.g. /dev/null): write to it as a file.
            Err(e) if is_not_a_tty(&e) => {
                let f = File::options()
                    .write(true)
                    .open(path)
                    .with_context(|| format!("cannot open {spec}"))?;
                return Ok(Box::new(f));
            }
            Err(e) => return Err(serial_error(spec, &e)),
        }
    }
    let mut options = File::options();
    options.write(true);
    if force {
        options.create(true).truncate(true);
    } else {
        options.create_new(true);
    }
    let f = options.open(path).with_context(|| {
        if path.exists() {
            format!("{spec} exists; pass --force to overwrite it")
        } else {
            format!("cannot create {spec}")
        }
    })?;
    Ok(Box::new(io::BufWriter::new(f)))
}

/// Opens a serial port raw (8N1, no flow control) at `baud`, reads timing out after 100 ms
/// so a reader can check its stop flag.
///
/// # Errors
/// The port cannot be opened or configured.
pub fn open_serial(
    path: &str,
    baud: u32,
) -> Result<Box<dyn serialport::SerialPort>, serialport::Error> {
    serialport::new(path, baud)
        .timeout(Duration::from_millis(100))
        .open()
}

/// ENOTTY: the file opened is not a terminal (glibc calls it "Inappropriate ioctl for
/// device", the `nix` crate under serialport "Not a typewriter").
pub(crate) fn is_not_a_tty(e: &serialport::Error) -> bool {
    let text = e.description.to_ascii_lowercase();
    matches!(
        e.kind,
        serialport::ErrorKind::Io(io::ErrorKind::Other) | serialport::ErrorKind::Unknown
    ) && (text.contains("inappropriate ioctl") || text.contains("not a typewriter"))
}

/// A serial-port error with the hint a Pi user needs.
#[must_use]
pub fn serial_error(path: &str, e: &serialport::Error) -> anyhow::Error {
    let hint = if matches!(e.kind, serialport::ErrorKind::NoDevice) {
        ""
    } else if e.description.contains("ermission") {
        " (add yourself to the `dialout` group: sudo usermod -aG dialout $USER, then log in again)"
    } else {
        ""
    };
    anyhow::anyhow!("cannot open serial port {path}: {}{hint}", e.description)
}

/// A byte source that can be polled with a timeout, so a reader stops promptly on Ctrl-C.
pub trait TimedRead {
    /// Reads what is available within about 100 ms: `Ok(0)` means nothing arrived yet,
    /// `Ok(None)` means end of input.
    ///
    /// # Errors
    /// Reading fails.
    fn read_timeout(&mut self, buf: &mut [u8]) -> io::Result<Option<usize>>;
}

impl TimedRead for Box<dyn serialport::SerialPort> {
    fn read_timeout(&mut self, buf: &mut [u8]) -> io::Result<Option<usize>> {
        match self.read(buf) {
            // A serial port has no end; zero bytes means nothing yet.
            Ok(n) => Ok(Some(n)),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(Some(0)),
            Err(e) => Err(e),
        }
    }
}

/// Any file descriptor (stdin, a pipe, a pseudo-terminal), polled with a 100 ms timeout.
pub struct PolledFd<F: Read + std::os::fd::AsFd>(pub F);

impl<F: Read + std::os::fd::AsFd> TimedRead for PolledFd<F> {
    fn read_timeout(&mut self, buf: &mut [u8]) -> io::Result<Option<usize>> {
        use nix::poll::{PollFd, PollFlags, PollTimeout, poll};
        let ready = {
            let mut fds = [PollFd::new(self.0.as_fd(), PollFlags::POLLIN)];
            match poll(&mut fds, PollTimeout::from(100u8)) {
                Ok(n) => n > 0,
                Err(nix::errno::Errno::EINTR) => false,
                Err(e) => return Err(e.into()),
            }
        };
        if !ready {
            return Ok(Some(0));
        }
        match self.0.read(buf) {
            Ok(0) => Ok(None),
            Ok(n) => Ok(Some(n)),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(Some(0)),
            // A pseudo-terminal whose other side closed reads EIO: that is the end.
            Err(e) if e.raw_os_error() == Some(nix::libc::EIO) => Ok(None),
            Err(e) => Err(e),
        }
    }
}
