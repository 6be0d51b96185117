//! Bad input never panics, and the error says where: property tests over the trace reader
//! and its sidecar, the legacy converters and the binary frame decoder (the FIFO packet parser's are in
//! imu-driver/tests/no_panic.rs).

use std::io::Cursor;
use std::path::Path;

use host_sim::trace::{Columns, ImuSample, Sidecar, TraceReader, TraceWriter};
use proptest::prelude::*;
use reckon::estimate::{Estimate, Flags};
use reckon::legacy::{LegacyFormat, Options, convert};
use reckon::stream::binary::{FrameDecoder, encode};

const FORMATS: [LegacyFormat; 3] = [
    LegacyFormat::LegacyText,
    LegacyFormat::VendorDemo,
    LegacyFormat::RawCsv,
];

/// A canonical trace of `n` rows.
fn trace_text(n: usize, columns: Columns) -> String {
    let mut w = TraceWriter::new(Vec::new(), columns).unwrap();
    for i in 0..n {
        let mut s = ImuSample::new(
            i as i64 * 4_444_444,
            [0.01 * i as f64, -0.02, 0.03],
            [0.1, -0.2, 9.8],
        );
        if columns.mag {
            s.mag_ut = Some([20.0, 0.0, -40.0]);
        }
        if columns.temp {
            s.temp_c = Some(25.0);
        }
        w.write(&s).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// Text made of the pieces these formats are built from, in any order.
fn texty() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("time: ".to_owned()),
        Just("a: (".to_owned()),
        Just("g: (".to_owned()),
        Just("Accel: X = ".to_owned()),
        Just("Gyro: X = ".to_owned()),
        Just(" , Y = ".to_owned()),
        Just(", ".to_owned()),
        Just(")".to_owned()),
        Just("\n".to_owned()),
        Just(",t,ax,ay,az,gx,gy,gz\n".to_owned()),
        Just("#timestamp [ns],".to_owned()),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-1e309".to_owned()),
        Just("\u{feff}".to_owned()),
        (-1e6f64..1e6).prop_map(|v| format!("{v}")),
        any::<i64>().prop_map(|v| v.to_string()),
        "[ -~]{0,8}",
    ];
    proptest::collection::vec(piece, 0..60).prop_map(|v| v.concat())
}

fn line_count(text: &[u8]) -> u64 {
    text.split(|&b| b == b'\n').count() as u64
}

fn estimate(seq: u32) -> Estimate {
    Estimate {
        seq,
        t_ns: u64::from(seq) * 10_000_000,
        q_nb: [1.0, 0.0, 0.0, 0.0],
        position_m: [seq as f32 * 0.01, 0.0, 0.0],
        flags: Flags::STATIONARY,
        samples: seq * 2,
        ..Estimate::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any bytes: every row is a sample or an error naming the file and a line that exists.
    #[test]
    fn the_trace_reader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let lines = line_count(&bytes);
        match TraceReader::new(Cursor::new(bytes), "any.csv") {
            Err(e) => prop_assert!(e.to_string().starts_with("any.csv"), "{e}"),
            Ok(reader) => {
                for row in reader.take(1000) {
                    if let Err(e) = row {
                        prop_assert!(e.to_string().starts_with("any.csv"), "{e}");
                        if let Some(line) = e.line {
                            prop_assert!((2..=lines).contains(&line), "{e}");
                        }
                    }
                }
            }
        }
    }

    /// A good trace with one field spoiled: the error names exactly that line, and every
    /// other row still reads.
    #[test]
    fn a_spoiled_field_is_reported_at_its_line(
        rows in 2..40usize,
        mag in any::<bool>(),
        temp in any::<bool>(),
        row in 0..40usize,
        field in 0..11usize,
        junk in prop_oneof![Just("nan"), Just("x1"), Just(""), Just("1e999"), Just("--3")],
    ) {
        let columns = Columns { mag, temp };
        let text = trace_text(rows, columns);
        let row = row % rows;
        let field = field % columns.count();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let mut fields: Vec<&str> = lines[row + 1].split(',').collect();
        fields[field] = junk;
        lines[row + 1] = fields.join(",");
        let spoiled = lines.join("\n") + "\n";
        let reader = TraceReader::new(Cursor::new(spoiled), "spoiled.csv").unwrap();
        let results: Vec<_> = reader.collect();
        prop_assert_eq!(results.len(), rows);
        for (i, r) in results.iter().enumerate() {
            match r {
                Ok(_) => prop_assert!(i != row),
                Err(e) => {
                    prop_assert_eq!(i, row);
                    prop_assert_eq!(e.line, Some(row as u64 + 2));
                    let want = format!("spoiled.csv:{}: ", row + 2);
                    prop_assert!(e.to_string().starts_with(&want), "{}", e);
                }
            }
        }
    }

    /// The legacy converters on text made of their own tokens and on any bytes: samples or
    /// an error naming the file and (when it names one) a line of the input.
    #[test]
    fn the_legacy_converters_take_any_text(
        text in texty(),
        bytes in proptest::collection::vec(any::<u8>(), 0..200),
        rate in prop_oneof![Just(None), Just(Some(100.0)), Just(Some(f64::NAN)), Just(Some(-5.0))],
    ) {
        let opts = Options { rate_hz: rate, ..Options::default() };
        for input in [text.as_bytes(), &bytes[..]] {
            let lines = line_count(input);
            for format in FORMATS {
                match convert(Cursor::new(input), Path::new("old.txt"), format, &opts) {
                    Ok(c) => {
                        for s in &c.samples {
                            prop_assert!(
                                s.gyro_rad_s.iter().chain(&s.accel_mps2).all(|v| v.is_finite()),
                                "{:?}", s
                            );
                        }
                        prop_assert!(c.samples.windows(2).all(|w| w[1].t_ns >= w[0].t_ns));
                    }
                    Err(e) => {
                        prop_assert!(e.to_string().starts_with("old.txt"), "{}", e);
                        if let Some(line) = e.line {
                            prop_assert!((1..=lines as usize).contains(&line), "{}", e);
                        }
                    }
                }
            }
        }
    }

    /// A raw-count CSV with one value spoiled: the error names that line.
    #[test]
    fn a_spoiled_raw_csv_value_is_reported_at_its_line(
        rows in 1..30usize,
        row in 0..30usize,
        col in 1..8usize,
        junk in prop_oneof![Just("abc"), Just("nan"), Just(""), Just("1.5.2")],
    ) {
        let row = row % rows;
        let mut text = String::from(",t,ax,ay,az,gx,gy,gz\n");
        for i in 0..rows {
            let mut fields: Vec<String> = vec![
                i.to_string(),
                format!("{}", i as f64 * 0.01),
                "10".into(), "-20".into(), "16384".into(), "3".into(), "-4".into(), "5".into(),
            ];
            if i == row {
                fields[col] = junk.to_owned();
            }
            text.push_str(&fields.join(","));
            text.push('\n');
        }
        let e = convert(Cursor::new(text), Path::new("raw.csv"), LegacyFormat::RawCsv, &Options::default())
            .unwrap_err();
        prop_assert_eq!(e.line, Some(row + 2), "{}", e);
        prop_assert!(e.to_string().starts_with(&format!("raw.csv:{}: ", row + 2)), "{}", e);
    }

    /// Any bytes in any chunks: no panic, nothing decoded that was not sent (the CRC holds
    /// against random data), and an error's byte offset is inside what was fed.
    #[test]
    fn the_frame_decoder_takes_any_bytes(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        cuts in proptest::collection::vec(0..2000usize, 0..8),
    ) {
        let mut d = FrameDecoder::new();
        let mut out = Vec::new();
        let mut cuts = cuts;
        cuts.push(bytes.len());
        cuts.sort_unstable();
        let mut at = 0;
        for c in cuts {
            let c = c.min(bytes.len());
            d.feed(&bytes[at..c], &mut out);
            at = c;
        }
        d.finish();
        prop_assert!(out.is_empty(), "decoded {:?}", out);
        if let Some(at) = d.stats().last_error_at_byte {
            prop_assert!(at < bytes.len() as u64);
        }
    }

    /// Good frames among garbage and truncated frames: every frame after a delimiter that
    /// garbage did not swallow is decoded whole, in order; bad data is counted at its offset.
    #[test]
    fn frames_survive_garbage_and_truncation(
        garbage in proptest::collection::vec(any::<u8>(), 1..300),
        cut in 1..90usize,
        frames in 1..20u32,
    ) {
        let mut stream = Vec::new();
        // Garbage, then a frame cut short, then good frames (each opens with its own 0x00).
        stream.extend(&garbage);
        let bad_at = stream.len() as u64;
        stream.extend(&encode(&estimate(999))[..cut]);
        for seq in 0..frames {
            stream.extend(encode(&estimate(seq)));
        }
        let mut d = FrameDecoder::new();
        let mut out = Vec::new();
        for chunk in stream.chunks(7) {
            d.feed(chunk, &mut out);
        }
        d.finish();
        let seqs: Vec<u32> = out.iter().map(|e| e.seq).collect();
        // The truncated frame's opening delimiter (cut >= 1) ends the garbage; what is left of
        // it runs into the first good frame's opening delimiter, so every good frame decodes.
        prop_assert_eq!(&seqs, &(0..frames).collect::<Vec<_>>());
        for e in &out {
            prop_assert_eq!(*e, estimate(e.seq));
        }
        let s = d.stats();
        if cut > 1 {
            prop_assert!(s.errors() >= 1, "{:?}", s);
            let at = s.last_error_at_byte.unwrap();
            prop_assert!(at <= bad_at + 1, "{} > {}", at, bad_at);
        }
    }
}

/// A sidecar as `reckon record` writes it.
fn sidecar_text() -> String {
    let mut extra = serde_json::Map::new();
    extra.insert("status".into(), "recording".into());
    extra.insert("sample_count".into(), 1234.into());
    let s = Sidecar {
        name: Some("walk".into()),
        extra,
        ..Sidecar::default()
    };
    serde_json::to_string_pretty(&s).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// A sidecar cut anywhere (what a non-atomic write would leave) or made of any bytes is
    /// an error naming the file and a line in it, never a panic.
    #[test]
    fn the_sidecar_reader_takes_any_bytes_and_any_truncation(
        cut in 0..1000usize,
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("walk.json");
        let whole = sidecar_text();
        let cut = cut % whole.len();
        for (is_cut, text) in [(true, whole.as_bytes()[..cut].to_vec()), (false, bytes)] {
            std::fs::write(&path, &text).unwrap();
            let lines = line_count(&text);
            match Sidecar::read(&path) {
                Ok(_) => prop_assert!(!is_cut, "a sidecar cut at byte {} read as whole", cut),
                Err(e) => {
                    prop_assert!(e.to_string().starts_with(path.to_str().unwrap()), "{}", e);
                    if let Some(line) = e.line {
                        prop_assert!(line <= lines, "{}", e);
                    }
                }
            }
        }
        std::fs::write(&path, &whole).unwrap();
        let back = Sidecar::read(&path).unwrap();
        prop_assert_eq!(back.name.as_deref(), Some("walk"));
    }
}
