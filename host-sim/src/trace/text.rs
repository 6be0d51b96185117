//! Text files without a byte order mark, and the file names beside a trace.

use std::io;
use std::path::{Path, PathBuf};

/// The UTF-8 byte order mark some (Windows) editors put at the start of a text file, which
/// no parser here expects.
pub const UTF8_BOM: &str = "\u{feff}";

/// Reads a text file (JSON, a segment file, a recorder's output) without a leading
/// [`UTF8_BOM`].
///
/// # Errors
/// The file cannot be read or is not UTF-8.
pub fn read_text(path: impl AsRef<Path>) -> io::Result<String> {
    let mut text = std::fs::read_to_string(path)?;
    if text.starts_with(UTF8_BOM) {
        text.drain(..UTF8_BOM.len());
    }
    Ok(text)
}

/// `bytes` without a leading UTF-8 byte order mark (see [`read_text`]).
#[must_use]
pub fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(UTF8_BOM.as_bytes()).unwrap_or(bytes)
}

/// The truth file that belongs to a trace: `a/b.csv` → `a/b.truth.csv`.
#[must_use]
pub fn truth_path(trace_csv: &Path) -> PathBuf {
    trace_csv.with_extension("truth.csv")
}

/// The sidecar that belongs to a trace: `a/b.csv` → `a/b.json`.
#[must_use]
pub fn sidecar_path(trace_csv: &Path) -> PathBuf {
    trace_csv.with_extension("json")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::Sidecar;

    #[test]
    fn a_byte_order_mark_is_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, "\u{feff}{\"rate_hz\": 100}").unwrap();
        assert_eq!(Sidecar::read(&p).unwrap().rate_hz, Some(100.0));
        assert_eq!(read_text(&p).unwrap(), "{\"rate_hz\": 100}");
    }
}
