//! The JSON sidecar beside a trace: [`Sidecar`] and its [`GroundTruth`].

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};
use serde_json::{Map, Value};

use super::{TraceError, TraceErrorKind, read_text};

/// A sidecar value as the file states it: the typed value, or anything else (words such as
/// `"unknown (half a table length)"`, `null`), kept as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
enum Stated<T> {
    Value(T),
    Words(Value),
}

/// Deserializes a present field (even `null`) as `Some`, so that words round-trip.
fn stated<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Stated<T>>, D::Error> {
    Stated::deserialize(d).map(Some)
}

/// Splits a stated value into the typed field; words go to `extra` under `key`.
fn split<T>(stated: Option<Stated<T>>, key: &str, extra: &mut Map<String, Value>) -> Option<T> {
    match stated? {
        Stated::Value(v) => Some(v),
        Stated::Words(w) => {
            extra.insert(key.to_owned(), w);
            None
        }
    }
}

/// The inverse of [`split`]: a typed value wins over words kept in `extra`.
fn join<T>(value: Option<T>, key: &str, extra: &mut Map<String, Value>) -> Option<Stated<T>> {
    let words = extra.remove(key);
    value.map(Stated::Value).or(words.map(Stated::Words))
}

/// [`GroundTruth`] as the file has it.
#[derive(Serialize, Deserialize)]
struct RawGroundTruth {
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    path: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    distance_m: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    returns_to_start: Option<Stated<bool>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    distance_travelled_m: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    tilt_deg: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    confidence: Option<Stated<String>>,
    #[serde(flatten)]
    extra: Map<String, Value>,
}

/// What is known of where the board went during a trace.
///
/// Real recordings state their ground truth in words as often as in numbers. A typed field
/// stated in words or as another type (e.g. `"distance_m": "unknown (half a table
/// length)"`) reads as `None` and its value stays in `extra` under the field's own name, so
/// it is written back unchanged and a reader can tell "not stated" from "stated otherwise";
/// [`Sidecar::warnings`] names it unless it is `null` or words starting with `unknown`.
/// Everything else is kept in `extra` too.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawGroundTruth", into = "RawGroundTruth")]
pub struct GroundTruth {
    /// Path shape: `there_and_back`, `repeated_there_and_back`, `one_way`, `square`,
    /// `tilt`, `stationary`, ...
    pub path: Option<String>,
    /// The leg or side length, m.
    pub distance_m: Option<f64>,
    /// Whether the board ends where it started.
    pub returns_to_start: Option<bool>,
    /// Total path length, m.
    pub distance_travelled_m: Option<f64>,
    /// Final tilt, degrees, for tilt recordings.
    pub tilt_deg: Option<f64>,
    /// How sure the source is (`documented`, `file_name`, `simulated`, ...).
    pub confidence: Option<String>,
    /// Everything else the sidecar says about the truth, and typed fields stated otherwise.
    pub extra: Map<String, Value>,
}

impl From<RawGroundTruth> for GroundTruth {
    fn from(r: RawGroundTruth) -> Self {
        let mut extra = r.extra;
        Self {
            path: split(r.path, "path", &mut extra),
            distance_m: split(r.distance_m, "distance_m", &mut extra),
            returns_to_start: split(r.returns_to_start, "returns_to_start", &mut extra),
            distance_travelled_m: split(r.distance_travelled_m, "distance_travelled_m", &mut extra),
            tilt_deg: split(r.tilt_deg, "tilt_deg", &mut extra),
            confidence: split(r.confidence, "confidence", &mut extra),
            extra,
        }
    }
}

impl From<GroundTruth> for RawGroundTruth {
    fn from(g: GroundTruth) -> Self {
        let mut extra = g.extra;
        Self {
            path: join(g.path, "path", &mut extra),
            distance_m: join(g.distance_m, "distance_m", &mut extra),
            returns_to_start: join(g.returns_to_start, "returns_to_start", &mut extra),
            distance_travelled_m: join(g.distance_travelled_m, "distance_travelled_m", &mut extra),
            tilt_deg: join(g.tilt_deg, "tilt_deg", &mut extra),
            confidence: join(g.confidence, "confidence", &mut extra),
            extra,
        }
    }
}

/// [`Sidecar`] as the file has it.
#[derive(Serialize, Deserialize)]
struct RawSidecar {
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    name: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    scenario: Option<Stated<String>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    rate_hz: Option<Stated<f64>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    gravity_restored: Option<Stated<bool>>,
    #[serde(
        default,
        deserialize_with = "stated",
        skip_serializing_if = "Option::is_none"
    )]
    ground_truth: Option<Stated<GroundTruth>>,
    #[serde(flatten)]
    extra: Map<String, Value>,
}

/// The JSON sidecar `<name>.json` beside a trace.
///
/// Only the fields the tools act on are typed; every other field (provenance, statistics,
/// notes) is kept in `extra` and written back unchanged. A typed field stated in words or as
/// another type (`"rate_hz": "fast"`, `"name": 5`) reads as `None`, keeps its value in
/// `extra`, and is named by [`warnings`](Self::warnings), as in [`GroundTruth`]: the file
/// still loads.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawSidecar", into = "RawSidecar")]
pub struct Sidecar {
    /// Trace name (the CSV's stem).
    pub name: Option<String>,
    /// Scenario, e.g. `there_and_back_1d` or the simulator's scenario name.
    pub scenario: Option<String>,
    /// Sample rate of the rows, Hz.
    pub rate_hz: Option<f64>,
    /// The course's recorder subtracted its start-up mean and nominal gravity was added back
    /// on z: the accelerometer bias and start-up tilt are gone from this trace.
    pub gravity_restored: Option<bool>,
    /// Where the board went.
    pub ground_truth: Option<GroundTruth>,
    /// Everything else, and typed fields stated otherwise.
    pub extra: Map<String, Value>,
}

impl From<RawSidecar> for Sidecar {
    fn from(r: RawSidecar) -> Self {
        let mut extra = r.extra;
        Self {
            name: split(r.name, "name", &mut extra),
            scenario: split(r.scenario, "scenario", &mut extra),
            rate_hz: split(r.rate_hz, "rate_hz", &mut extra),
            gravity_restored: split(r.gravity_restored, "gravity_restored", &mut extra),
            ground_truth: split(r.ground_truth, "ground_truth", &mut extra),
            extra,
        }
    }
}

impl From<Sidecar> for RawSidecar {
    fn from(s: Sidecar) -> Self {
        let mut extra = s.extra;
        Self {
            name: join(s.name, "name", &mut extra),
            scenario: join(s.scenario, "scenario", &mut extra),
            rate_hz: join(s.rate_hz, "rate_hz", &mut extra),
            gravity_restored: join(s.gravity_restored, "gravity_restored", &mut extra),
            ground_truth: join(s.ground_truth, "ground_truth", &mut extra),
            extra,
        }
    }
}

/// A warning for a typed field stated otherwise (`words`, kept in `extra`), unless that is
/// `null` or the `unknown ...` real sidecars use for a truth nobody recorded.
fn stated_otherwise(
    label: &str,
    expected: &str,
    typed: bool,
    words: Option<&Value>,
) -> Option<String> {
    let words = words.filter(|_| !typed)?;
    let unknown = words.is_null() || words.as_str().is_some_and(|w| w.starts_with("unknown"));
    (!unknown).then(|| format!("`{label}` is {words}, not {expected}; read as unknown"))
}

impl Sidecar {
    /// What a command should warn about: a typed field stated as something else than its
    /// type (words, a number for a name, ...) other than `null` or `unknown ...`, which the
    /// tools read as unknown. One line per field, naming it.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        let (number, yes_no, string) = ("a number", "true or false", "a string");
        let mut out: Vec<String> = [
            ("name", string, self.name.is_some()),
            ("scenario", string, self.scenario.is_some()),
            ("rate_hz", number, self.rate_hz.is_some()),
            ("gravity_restored", yes_no, self.gravity_restored.is_some()),
            ("ground_truth", "an object", self.ground_truth.is_some()),
        ]
        .into_iter()
        .filter_map(|(key, expected, typed)| {
            stated_otherwise(key, expected, typed, self.extra.get(key))
        })
        .collect();
        if let Some(g) = &self.ground_truth {
            out.extend(
                [
                    ("path", string, g.path.is_some()),
                    ("distance_m", number, g.distance_m.is_some()),
                    ("returns_to_start", yes_no, g.returns_to_start.is_some()),
                    (
                        "distance_travelled_m",
                        number,
                        g.distance_travelled_m.is_some(),
                    ),
                    ("tilt_deg", number, g.tilt_deg.is_some()),
                    ("confidence", string, g.confidence.is_some()),
                ]
                .into_iter()
                .filter_map(|(key, expected, typed)| {
                    let label = format!("ground_truth.{key}");
                    stated_otherwise(&label, expected, typed, g.extra.get(key))
                }),
            );
        }
        out
    }

    /// Reads a sidecar file.
    ///
    /// # Errors
    /// The file cannot be read or is not a JSON object of the right shape.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, TraceError> {
        let path = path.as_ref();
        let text =
            read_text(path).map_err(|e| TraceError::new(path, None, TraceErrorKind::Io(e)))?;
        serde_json::from_str(&text).map_err(|e| {
            let line = Some(e.line() as u64);
            TraceError::new(path, line, TraceErrorKind::Sidecar(e))
        })
    }

    /// Writes the sidecar atomically: to a temporary file beside it, then renamed into place,
    /// so a reader never sees half a sidecar.
    ///
    /// # Errors
    /// Writing or renaming fails.
    pub fn write_atomic(&self, path: impl AsRef<Path>) -> Result<(), TraceError> {
        let path = path.as_ref();
        let io_err = |e| TraceError::new(path, None, TraceErrorKind::Io(e));
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| TraceError::new(path, None, TraceErrorKind::Sidecar(e)))?;
        let mut f = File::create(&tmp).map_err(io_err)?;
        f.write_all(text.as_bytes()).map_err(io_err)?;
        f.write_all(b"\n").map_err(io_err)?;
        f.sync_all().map_err(io_err)?;
        std::fs::rename(&tmp, path).map_err(io_err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecar_keeps_unknown_fields_and_reads_words_as_none() {
        let json = r#"{"name":"x","rate_hz":99.3,"gravity_restored":true,
            "ground_truth":{"path":"there_and_back","distance_m":"unknown","returns_to_start":true,"source":"file name"},
            "team":"abc"}"#;
        let s: Sidecar = serde_json::from_str(json).unwrap();
        let gt = s.ground_truth.as_ref().unwrap();
        assert_eq!(gt.distance_m, None);
        assert_eq!(gt.returns_to_start, Some(true));
        assert_eq!(gt.extra["source"], "file name");
        assert_eq!(s.extra["team"], "abc");

        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        s.write_atomic(&p).unwrap();
        assert_eq!(Sidecar::read(&p).unwrap().extra["team"], "abc");
        assert!(!dir.path().join("x.json.tmp").exists());

        std::fs::write(&p, "{\n\"rate_hz\": 1,\n oops").unwrap();
        let e = Sidecar::read(&p).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
    }

    #[test]
    fn sidecar_words_round_trip_unchanged() {
        // A lab sidecar's shape: numbers and yes/no answers stated in words.
        let text = r#"{
  "name": "pstrutz__oct23_halftable_oneway_medium_staight",
  "rate_hz": 99.30486593842856,
  "gravity_restored": true,
  "ground_truth": {
    "path": "one_way",
    "distance_m": "unknown (half a table length; table size undocumented)",
    "returns_to_start": false,
    "distance_travelled_m": "unknown",
    "tilt_deg": null,
    "confidence": "file_name",
    "source": "file name 'halftable_oneway_medium_staight'"
  },
  "notes": [
    "data: after the move x keeps a +0.01 g offset"
  ],
  "scenario_source": "file name"
}
"#;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, text).unwrap();
        let s = Sidecar::read(&p).unwrap();
        let gt = s.ground_truth.as_ref().unwrap();
        assert_eq!(gt.distance_m, None);
        assert_eq!(
            gt.extra["distance_m"],
            "unknown (half a table length; table size undocumented)"
        );
        assert!(!gt.extra.contains_key("path"));
        assert_eq!(gt.returns_to_start, Some(false));
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());

        let back = dir.path().join("y.json");
        s.write_atomic(&back).unwrap();
        assert_eq!(std::fs::read_to_string(&back).unwrap(), text);

        // A typed value set later replaces the words instead of writing the key twice.
        let mut s = s;
        s.ground_truth.as_mut().unwrap().distance_m = Some(0.6);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["ground_truth"]["distance_m"], 0.6);
    }

    #[test]
    fn words_for_a_yes_no_field_are_kept_and_warned_about() {
        let json = r#"{"gravity_restored": "yes",
            "ground_truth": {"returns_to_start": "maybe", "distance_m": "unknown"}}"#;
        let s: Sidecar = serde_json::from_str(json).unwrap();
        assert_eq!(s.gravity_restored, None);
        assert_eq!(
            s.warnings(),
            [
                "`gravity_restored` is \"yes\", not true or false; read as unknown",
                "`ground_truth.returns_to_start` is \"maybe\", not true or false; read as unknown",
            ]
        );
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v, serde_json::from_str::<Value>(json).unwrap());
        let unknown: Sidecar = serde_json::from_str(r#"{"gravity_restored": "unknown"}"#).unwrap();
        assert!(unknown.warnings().is_empty());
    }

    /// Every typed field follows the same rule: a value of another type is kept verbatim and
    /// named in a warning, and the file still loads (a `"name": 5` was a hard error, a
    /// `"rate_hz": "fast"` went unreported).
    #[test]
    fn any_typed_field_of_another_type_is_kept_and_warned_about() {
        let json = r#"{"name": 5, "rate_hz": "fast", "scenario": null,
            "ground_truth": {"path": ["a"], "tilt_deg": "unknown", "confidence": 2}}"#;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, json).unwrap();
        let s = Sidecar::read(&p).unwrap();
        assert_eq!((s.name.as_deref(), s.rate_hz), (None, None));
        assert_eq!(s.extra["rate_hz"], "fast");
        assert_eq!(
            s.warnings(),
            [
                "`name` is 5, not a string; read as unknown",
                "`rate_hz` is \"fast\", not a number; read as unknown",
                "`ground_truth.path` is [\"a\"], not a string; read as unknown",
                "`ground_truth.confidence` is 2, not a string; read as unknown",
            ]
        );
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v, serde_json::from_str::<Value>(json).unwrap());

        let s: Sidecar = serde_json::from_str(r#"{"ground_truth": "not recorded"}"#).unwrap();
        assert_eq!(
            s.warnings(),
            ["`ground_truth` is \"not recorded\", not an object; read as unknown"]
        );
    }
}
