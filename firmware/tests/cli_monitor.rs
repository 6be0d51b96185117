//! `reckon monitor --stdin` through the built binary: its exit status, messages and `--print`.

use std::io::Write;
use std::process::{Command, Output, Stdio};

use reckon::estimate::Estimate;
use reckon::stream::binary::encode;
use reckon::stream::text::write_jsonl;

fn monitor(args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_reckon"))
        .arg("monitor")
        .args(args)
        .env_remove("RECKON_CONFIG")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn estimate(seq: u32) -> Estimate {
    Estimate {
        seq,
        t_ns: u64::from(seq) * 10_000_000,
        q_nb: [1.0, 0.0, 0.0, 0.0],
        ..Estimate::default()
    }
}

/// Deterministic bytes that are no frames (a linear congruential generator).
fn garbage(n: usize) -> Vec<u8> {
    let mut x: u32 = 12_345;
    (0..n)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            (x >> 16) as u8
        })
        .collect()
}

#[test]
fn a_stream_without_a_single_valid_frame_is_an_error_and_some_bad_frames_are_not() {
    let o = monitor(&["--stdin"], &garbage(100_000));
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("reckon: error: stdin: not one valid frame in 100000 bytes"),
        "{e}"
    );
    // The summary is still printed.
    assert!(e.contains("reckon monitor (stdin): 0 frames"), "{e}");
    let o = monitor(&["--stdin"], b"");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("stdin: the stream ended without a single byte"),
        "{}",
        stderr(&o)
    );
    // Good frames with garbage among them: counted, and a success.
    let mut bytes: Vec<u8> = (0..20).flat_map(|s| encode(&estimate(s))).collect();
    bytes.extend(garbage(300));
    bytes.extend((20..40).flat_map(|s| encode(&estimate(s))));
    let o = monitor(&["--stdin", "--print", "csv"], &bytes);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 41);
    assert!(stderr(&o).contains("40 frames"), "{}", stderr(&o));
}

#[test]
fn print_takes_and_lists_only_the_line_formats() {
    let o = monitor(&["--stdin", "--print", "binary"], b"");
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("invalid value 'binary' for '--print <FORMAT>'")
            && e.contains("[possible values: text, csv, jsonl]"),
        "{e}"
    );
    let o = monitor(&["--help"], b"");
    let help = String::from_utf8_lossy(&o.stdout);
    let section = |from: &str, to: &str| {
        let s = &help[help.find(from).unwrap()..];
        s[..s.find(to).unwrap()].to_owned()
    };
    let print = section("--print <FORMAT>", "--duration");
    assert!(
        ["- text:", "- csv:", "- jsonl:"]
            .iter()
            .all(|v| print.contains(v))
            && !print.contains("binary"),
        "{print}"
    );
    // --format likewise lists what monitor decodes.
    let format = section("--format <FORMAT>", "--record");
    assert!(
        format.contains("- binary:") && format.contains("- jsonl:") && !format.contains("- csv"),
        "{format}"
    );
}

#[test]
fn jsonl_bad_lines_are_named_and_a_bom_loses_nothing() {
    let mut text = "\u{feff}".as_bytes().to_vec();
    for seq in 0..3 {
        write_jsonl(&mut text, &estimate(seq));
    }
    text.extend(b"not json\n".repeat(8));
    write_jsonl(&mut text, &estimate(3));
    let o = monitor(&["--stdin", "--format", "jsonl", "--print", "csv"], &text);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let rows = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        rows.lines().count(),
        5,
        "header and all 4 estimates: {rows}"
    );
    assert!(rows.lines().nth(1).unwrap().starts_with("0,"), "{rows}");
    assert!(
        e.contains("reckon monitor: line 4: column 2: not an estimate: expected ident"),
        "{e}"
    );
    assert!(e.contains("reckon monitor: line 8: "), "{e}");
    assert!(!e.contains("line 9: "), "only the first 5 are named: {e}");
    assert!(e.contains("further ones are only counted"), "{e}");
    assert!(e.contains("8 undecodable chunks"), "{e}");
}

/// `--serial` on a regular file or on a character device that is no terminal names it as
/// not a serial port (not the C library's "Not a typewriter") and says how to read a file.
#[test]
fn serial_on_a_file_says_it_is_not_a_serial_port() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("frames.bin");
    std::fs::write(&file, b"\x00\x01").unwrap();
    for port in [file.to_str().unwrap(), "/dev/null"] {
        let o = monitor(&["--serial", port], b"");
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(
            e.contains(&format!("--serial {port}: {port} is not a serial port"))
                && e.contains("reckon monitor --stdin <")
                && !e.contains("typewriter"),
            "{e}"
        );
    }
}
