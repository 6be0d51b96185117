//! The line-oriented formats: `text` (serial-plotter `label:value` pairs), `csv` and `jsonl`.

use std::fmt::Write as _;

use host_sim::trace::UTF8_BOM;
use serde::Serialize;

use crate::estimate::{Estimate, Flags};
use crate::stream::binary::DecoderStats;

/// Header line of the CSV format (and of the estimates CSV that `replay` and
/// `monitor --record` write).
pub const CSV_HEADER: &str = "seq,t_s,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg,tilt_deg,\
p_x_m,p_y_m,p_z_m,v_x_mps,v_y_mps,v_z_mps,stationary,flags,samples,lost,duplicated";

/// Appends `e` as one `text` line:
/// `roll_deg:1.20 pitch_deg:-0.30 yaw_deg:45.00 tilt_deg:1.24 x_m:0.012 ... stationary:1`.
///
/// The Arduino IDE's serial plotter and similar tools plot each label as a series.
pub fn write_text(out: &mut Vec<u8>, e: &Estimate) {
    let mut s = String::with_capacity(192);
    let [x, y, z] = e.position_m;
    let [vx, vy, vz] = e.velocity_mps;
    let _ = writeln!(
        s,
        "roll_deg:{:.2} pitch_deg:{:.2} yaw_deg:{:.2} tilt_deg:{:.2} \
         x_m:{x:.3} y_m:{y:.3} z_m:{z:.3} vx_mps:{vx:.3} vy_mps:{vy:.3} vz_mps:{vz:.3} \
         stationary:{}",
        e.roll_deg,
        e.pitch_deg,
        e.yaw_deg,
        e.tilt_deg,
        u8::from(e.stationary()),
    );
    out.extend_from_slice(s.as_bytes());
}

/// Appends `e` as one CSV row (columns of [`CSV_HEADER`]); floats in shortest round-trip
/// form, so a row reads back bit-exactly.
pub fn write_csv_row(out: &mut Vec<u8>, e: &Estimate) {
    let mut s = String::with_capacity(256);
    let _ = write!(s, "{},{}", e.seq, e.t_s());
    for v in e
        .q_nb
        .iter()
        .chain(&[e.roll_deg, e.pitch_deg, e.yaw_deg, e.tilt_deg])
        .chain(&e.position_m)
        .chain(&e.velocity_mps)
    {
        let _ = write!(s, ",{v}");
    }
    let _ = writeln!(
        s,
        ",{},{},{},{},{}",
        u8::from(e.stationary()),
        e.flags.0,
        e.samples,
        e.lost,
        e.duplicated
    );
    out.extend_from_slice(s.as_bytes());
}

/// The JSON object of one `jsonl` line: every [`Estimate`] field plus `t_s`, `stationary`
/// and the flag names.
#[derive(Serialize)]
struct JsonLine<'a> {
    t_s: f64,
    #[serde(flatten)]
    estimate: &'a Estimate,
    stationary: bool,
    flag_names: String,
}

/// Appends `e` as one JSON line.
pub fn write_jsonl(out: &mut Vec<u8>, e: &Estimate) {
    let line = JsonLine {
        t_s: e.t_s(),
        estimate: e,
        stationary: e.stationary(),
        flag_names: e.flags.names(),
    };
    // Serializing plain numbers and strings into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *out, &line);
    out.push(b'\n');
}

/// Parses one JSON line written by [`write_jsonl`] (what `monitor --format jsonl` reads).
///
/// # Errors
/// The line is not such an object.
pub fn parse_jsonl(line: &str) -> Result<Estimate, serde_json::Error> {
    serde_json::from_str(line)
}

/// Decodes a `jsonl` byte stream line by line; lines that are not estimates are counted as
/// bad frames and skipped, the first [`WARN_LINES`] of them with a warning naming the line.
/// A UTF-8 byte-order mark before the first line is skipped.
#[derive(Debug, Default)]
pub struct JsonlDecoder {
    line: Vec<u8>,
    stats: DecoderStats,
    /// Lines ended so far.
    lines: u64,
    /// Bad lines warned about so far.
    warned: u64,
    /// Warnings not yet taken.
    warnings: Vec<String>,
}

/// Bad lines that get a warning each; later ones are only counted (a stream of garbage
/// must not flood the terminal).
pub const WARN_LINES: u64 = 5;

impl JsonlDecoder {
    /// A decoder at the start of a line.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Counters so far.
    #[must_use]
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Warnings since the last call: `line N: ...` for each of the first [`WARN_LINES`] bad
    /// lines.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    fn warn(&mut self, what: &str) {
        if self.warned < WARN_LINES {
            self.warnings.push(format!("line {}: {what}", self.lines));
        }
        self.warned += 1;
        if self.warned == WARN_LINES {
            self.warnings.push(format!(
                "{WARN_LINES} bad lines; further ones are only counted"
            ));
        }
    }

    /// The input ended: a partial last line is parsed if it is a whole object.
    pub fn finish(&mut self, out: &mut Vec<Estimate>) {
        if !self.line.is_empty() {
            self.feed(b"\n", out);
        }
    }

    /// Feeds received bytes; appends every estimate to `out`.
    pub fn feed(&mut self, input: &[u8], out: &mut Vec<Estimate>) {
        for &b in input {
            if b != b'\n' {
                if self.line.len() < MAX_LINE {
                    self.line.push(b);
                } else if self.line.len() == MAX_LINE {
                    self.stats.overruns += 1;
                    self.line.push(b);
                }
                continue;
            }
            self.lines += 1;
            let mut line = std::mem::take(&mut self.line);
            if self.lines == 1 && line.starts_with(UTF8_BOM.as_bytes()) {
                line.drain(..UTF8_BOM.len());
            }
            if line.len() > MAX_LINE {
                self.warn(&format!("longer than {MAX_LINE} bytes, skipped"));
            } else {
                let text = String::from_utf8_lossy(&line);
                let text = text.trim();
                if !text.is_empty() {
                    match parse_jsonl(text) {
                        Ok(e) => {
                            self.stats.record_frame(e.seq);
                            out.push(e);
                        }
                        Err(e) => {
                            self.stats.bad_frames += 1;
                            // serde_json's own position is always line 1 of this one line.
                            let why = e.to_string();
                            let why = why.rsplit_once(" at line ").map_or(&why[..], |(w, _)| w);
                            self.warn(&format!("column {}: not an estimate: {why}", e.column()));
                        }
                    }
                }
            }
            line.clear();
            self.line = line;
        }
    }
}

/// Longest `jsonl` line accepted, bytes.
const MAX_LINE: usize = 4096;

/// A moving, tilted estimate with every field non-trivial, for sizing lines.
#[must_use]
pub fn typical_estimate() -> Estimate {
    Estimate {
        seq: 123_456,
        t_ns: 1_234_567_890_123,
        q_nb: [0.981_234_5, -0.012_345_6, 0.123_456_7, -0.145_678_9],
        roll_deg: -1.234_567,
        pitch_deg: 14.123_456,
        yaw_deg: -167.123_45,
        tilt_deg: 14.234_567,
        position_m: [-1.234_567, 12.345_67, -0.012_345],
        velocity_mps: [-0.123_456, 1.234_567, -0.001_234],
        flags: Flags::SIMULATED | Flags::SAMPLES_LOST,
        samples: 277_777,
        lost: 12,
        duplicated: 3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_line() {
        let mut out = Vec::new();
        let e = Estimate {
            roll_deg: 1.2,
            pitch_deg: -0.304,
            yaw_deg: 45.0,
            tilt_deg: 1.237,
            position_m: [0.0125, 0.0, -2.0],
            velocity_mps: [0.1, 0.0, 0.0],
            flags: Flags::STATIONARY,
            ..Estimate::default()
        };
        write_text(&mut out, &e);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "roll_deg:1.20 pitch_deg:-0.30 yaw_deg:45.00 tilt_deg:1.24 x_m:0.013 y_m:0.000 \
             z_m:-2.000 vx_mps:0.100 vy_mps:0.000 vz_mps:0.000 stationary:1\n"
        );
    }

    #[test]
    fn csv_row_matches_header() {
        let mut out = Vec::new();
        let e = typical_estimate();
        write_csv_row(&mut out, &e);
        let row = String::from_utf8(out).unwrap();
        let fields: Vec<&str> = row.trim_end().split(',').collect();
        let names: Vec<&str> = CSV_HEADER.split(',').collect();
        assert_eq!(fields.len(), names.len());
        let get = |n: &str| fields[names.iter().position(|h| *h == n).unwrap()];
        assert_eq!(get("seq"), "123456");
        assert_eq!(get("t_s"), "1234.567890123");
        assert_eq!(get("q_x").parse::<f32>().unwrap(), e.q_nb[1]);
        assert_eq!(get("yaw_deg").parse::<f32>().unwrap(), e.yaw_deg);
        assert_eq!(get("p_y_m").parse::<f32>().unwrap(), e.position_m[1]);
        assert_eq!(get("v_z_mps").parse::<f32>().unwrap(), e.velocity_mps[2]);
        assert_eq!(get("stationary"), "0");
        assert_eq!(get("flags"), "6");
        assert_eq!(get("lost"), "12");
    }

    #[test]
    fn jsonl_round_trips() {
        let mut out = Vec::new();
        let e = typical_estimate();
        write_jsonl(&mut out, &e);
        let line = String::from_utf8(out).unwrap();
        assert!(line.ends_with('\n') && line.matches('\n').count() == 1);
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["stationary"], false);
        assert_eq!(v["flag_names"], "simulated|samples_lost");
        assert_eq!(v["seq"], 123_456);
        assert_eq!(parse_jsonl(&line).unwrap(), e);

        let mut d = JsonlDecoder::new();
        let mut got = Vec::new();
        let two = format!("{line}garbage\n{}", line.replace("123456", "123457"));
        d.feed(&two.as_bytes()[..10], &mut got);
        d.feed(&two.as_bytes()[10..], &mut got);
        assert_eq!(got.len(), 2);
        assert_eq!(got[1].seq, 123_457);
        assert_eq!(
            (d.stats().frames, d.stats().bad_frames, d.stats().gaps),
            (2, 1, 0)
        );
    }

    #[test]
    fn jsonl_bad_lines_are_warned_with_their_numbers_then_counted_and_a_bom_is_skipped() {
        let mut line = Vec::new();
        write_jsonl(&mut line, &typical_estimate());
        let line = String::from_utf8(line).unwrap();
        let bom = '\u{feff}';
        // A BOM, then line 2 good, then seven bad lines (3 to 9), a good one, and a too long one.
        let text = format!(
            "{bom}{line}{line}{}{line}{}\n",
            "{\"seq\": \"x\"}\n".repeat(7),
            "x".repeat(MAX_LINE + 1)
        );
        let mut d = JsonlDecoder::new();
        let mut got = Vec::new();
        d.feed(text.as_bytes(), &mut got);
        d.finish(&mut got);
        assert_eq!(got.len(), 3, "the first record is not lost to the BOM");
        let w = d.take_warnings();
        assert_eq!(w.len(), 6, "{w:?}");
        assert!(
            w[0] == "line 3: column 11: not an estimate: invalid type: string \"x\", expected u32",
            "{w:?}"
        );
        assert!(w[4].starts_with("line 7: "), "{w:?}");
        assert_eq!(w[5], "5 bad lines; further ones are only counted");
        assert!(d.take_warnings().is_empty());
        assert_eq!((d.stats().bad_frames, d.stats().overruns), (7, 1));
    }
}
