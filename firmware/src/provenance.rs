//! Where a file came from: trace names, the never-overwrite rule, and the provenance fields
//! every sidecar written by reckon carries (software, host, time).

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::bail;
use serde_json::{Map, Value, json};

/// A file beside `trace` named after it: `NAME<suffix>` for `NAME.csv` (`_allan`,
/// `.magcal.json`); `trace<suffix>` for a path without a name.
#[must_use]
pub fn beside(trace: &Path, suffix: &str) -> PathBuf {
    let stem = trace
        .file_stem()
        .map_or_else(|| "trace".into(), |s| s.to_string_lossy().into_owned());
    trace.with_file_name(format!("{stem}{suffix}"))
}

/// The files of one trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TracePaths {
    /// `<name>.csv`.
    pub csv: PathBuf,
    /// `<name>.json`.
    pub sidecar: PathBuf,
    /// `<name>.truth.csv`.
    pub truth: PathBuf,
}

impl TracePaths {
    /// The files for `name`, with or without its `.csv` extension.
    #[must_use]
    pub fn new(name: &Path) -> Self {
        let csv = if name.extension().is_some_and(|e| e == "csv") {
            name.to_path_buf()
        } else {
            let mut s = name.as_os_str().to_owned();
            s.push(".csv");
            PathBuf::from(s)
        };
        Self {
            sidecar: host_sim::trace::sidecar_path(&csv),
            truth: host_sim::trace::truth_path(&csv),
            csv,
        }
    }

    /// The trace name: the CSV's file stem.
    #[must_use]
    pub fn name(&self) -> String {
        self.csv
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
    }

    /// Fails if any of the files exists, unless `force`, in which case they are removed.
    ///
    /// # Errors
    /// A file exists (and `force` is off) or cannot be removed.
    pub fn claim(&self, force: bool) -> anyhow::Result<()> {
        for p in [&self.csv, &self.sidecar, &self.truth] {
            if p.exists() {
                if !force {
                    bail!(
                        "{} exists; pick another name or pass --force to overwrite it",
                        p.display()
                    );
                }
                std::fs::remove_file(p)
                    .map_err(|e| anyhow::anyhow!("cannot remove {}: {e}", p.display()))?;
            }
        }
        Ok(())
    }
}

/// The machine's host name (`/proc/sys/kernel/hostname`, `$HOSTNAME`), or `"unknown"`.
#[must_use]
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".to_owned())
}

/// `t` as an RFC 3339 UTC timestamp with milliseconds, e.g. `2024-10-23T17:05:09.123Z`.
#[must_use]
pub fn rfc3339_utc(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs();
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, day) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        d.subsec_millis()
    )
}

/// Days since 1970-01-01 → (year, month, day) in the proleptic Gregorian calendar
/// (H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// The fields every sidecar reckon writes carries: `software`, `host`, and `created_at`.
#[must_use]
pub fn common_fields(command: &str) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert(
        "software".into(),
        json!({
            "name": "reckon",
            "version": env!("CARGO_PKG_VERSION"),
            "command": command,
        }),
    );
    m.insert("host".into(), Value::String(host_name()));
    m.insert(
        "created_at".into(),
        Value::String(rfc3339_utc(SystemTime::now())),
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn dates() {
        assert_eq!(rfc3339_utc(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        let t = UNIX_EPOCH + Duration::from_millis(1_729_703_109_123);
        assert_eq!(rfc3339_utc(t), "2024-10-23T17:05:09.123Z");
        let leap = UNIX_EPOCH + Duration::from_secs(951_782_400); // 2000-02-29
        assert_eq!(&rfc3339_utc(leap)[..10], "2000-02-29");
    }

    #[test]
    fn paths_and_claim() {
        let p = TracePaths::new(Path::new("d/walk"));
        assert_eq!(p.csv, Path::new("d/walk.csv"));
        assert_eq!(p.sidecar, Path::new("d/walk.json"));
        assert_eq!(p.truth, Path::new("d/walk.truth.csv"));
        assert_eq!(TracePaths::new(Path::new("d/walk.csv")), p);
        assert_eq!(p.name(), "walk");

        let dir = tempfile::tempdir().unwrap();
        let p = TracePaths::new(&dir.path().join("x"));
        p.claim(false).unwrap();
        std::fs::write(&p.sidecar, "{}").unwrap();
        let e = p.claim(false).unwrap_err().to_string();
        assert!(e.contains("x.json exists") && e.contains("--force"), "{e}");
        p.claim(true).unwrap();
        assert!(!p.sidecar.exists());
    }
}
