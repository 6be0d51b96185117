//! `reckon allan` on inputs that used to hang it or mislead: constant and overflowing
//! series, a byte order mark, empty files and unknown headers, taus the data cannot have,
//! timestamp gaps; and what it leaves in its output folder.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use reckon::allan::AllanJson;
use reckon_tests::reckon_allan;

const HEADER: &str = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

/// Uniform noise in [−0.5, 0.5) from an LCG.
fn noise(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    (*seed >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
}

/// A 100 Hz trace of `rows` rows without magnetometer, noisy on every axis unless
/// `zero_gyro`; row `i` is at `t(i)` ns.
fn trace(
    dir: &Path,
    name: &str,
    rows: usize,
    zero_gyro: bool,
    t: &dyn Fn(usize) -> i64,
) -> PathBuf {
    let mut seed = 3;
    let mut text = format!("{HEADER}\n");
    for i in 0..rows {
        let g = if zero_gyro { 0.0 } else { 0.01 };
        let v: Vec<f64> = (0..6)
            .map(|k| if k < 3 { g } else { 0.1 } * noise(&mut seed))
            .collect();
        writeln!(
            text,
            "{},{},{},{},{},{},{}",
            t(i),
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5] + 9.8
        )
        .unwrap();
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn even(i: usize) -> i64 {
    i as i64 * 10_000_000
}

fn values(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn noisy_values(n: usize) -> String {
    let mut seed = 5;
    (0..n)
        .map(|_| noise(&mut seed).to_string() + "\n")
        .collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn constant_axes_are_left_out_of_the_plots() {
    let dir = tempfile::tempdir().unwrap();
    // A one-column file of one repeated value: the table says so, there is no plot.
    let v = values(dir.path(), "const.txt", &"1.5\n".repeat(1000));
    let out = dir.path().join("v");
    let (stdout, stderr) =
        reckon_allan(&["allan", s(&v), "--rate", "100", "--out", s(&out)]).unwrap();
    assert!(stdout.contains("constant series"), "{stdout}");
    assert!(
        stderr.contains("not plotted (constant series): value"),
        "{stderr}"
    );
    assert!(out.join("allan.json").exists());
    assert!(!out.join("value.png").exists() && !out.join("value.svg").exists());

    // A trace with a gyro that reads exactly zero (`reckon sim --noise ideal`): no gyro
    // plot, the accelerometer plotted.
    let t = trace(dir.path(), "ideal.csv", 3000, true, &even);
    let out = dir.path().join("t");
    let (_, stderr) = reckon_allan(&["allan", s(&t), "--out", s(&out)]).unwrap();
    assert!(
        stderr.contains("not plotted (constant series): gyro_x, gyro_y, gyro_z"),
        "{stderr}"
    );
    assert!(!out.join("gyro.png").exists() && !out.join("gyro.svg").exists());
    let svg = std::fs::read_to_string(out.join("accel.svg")).unwrap();
    assert!(svg.contains("accel_z:"), "accel.svg has no legend");
}

#[test]
fn an_overflowing_value_is_an_error_naming_its_line_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = format!("# rates\n{}", noisy_values(500));
    text.push_str("1e308\n");
    text.push_str(&noisy_values(499));
    let v = values(dir.path(), "big.txt", &text);
    // A folder from an earlier run keeps its files untouched.
    let out = dir.path().join("o");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("allan.json"), "earlier\n").unwrap();
    for json in [false, true] {
        let mut args = vec!["allan", s(&v), "--rate", "100", "--out", s(&out)];
        if json {
            args.push("--json");
        }
        let e = reckon_allan(&args).unwrap_err();
        assert!(
            e.contains("big.txt:502: this row's value is too large"),
            "{e}"
        );
        assert!(e.contains("overflows"), "{e}");
    }
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["allan.json"]);
    assert_eq!(
        std::fs::read_to_string(out.join("allan.json")).unwrap(),
        "earlier\n"
    );
    // A new folder is not even created.
    let fresh = dir.path().join("fresh");
    reckon_allan(&["allan", s(&v), "--rate", "100", "--out", s(&fresh)]).unwrap_err();
    assert!(!fresh.exists());
}

#[test]
fn a_leading_byte_order_mark_is_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let plain = trace(dir.path(), "plain.csv", 600, false, &even);
    let bom = dir.path().join("bom.csv");
    let mut bytes = "\u{feff}".as_bytes().to_vec();
    bytes.extend(std::fs::read(&plain).unwrap());
    std::fs::write(&bom, bytes).unwrap();
    let o = dir.path().join("o");
    let run = |p: &Path, extra: &[&str]| {
        let mut args = vec!["allan", s(p), "--json", "--out", s(&o)];
        args.extend(extra);
        let (stdout, _) = reckon_allan(&args).unwrap();
        serde_json::from_str::<serde_json::Value>(&stdout).unwrap()
    };
    assert_eq!(run(&bom, &[]), run(&plain, &[]));

    let text = noisy_values(400);
    let plain = values(dir.path(), "plain.txt", &text);
    let bom = values(dir.path(), "bom.txt", &format!("\u{feff}{text}"));
    assert_eq!(run(&bom, &["--rate", "10"]), run(&plain, &["--rate", "10"]));
}

#[test]
fn empty_files_and_unknown_headers_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("o");
    let empty = values(dir.path(), "empty.csv", "\n\n");
    let e = reckon_allan(&["allan", s(&empty), "--out", s(&o)]).unwrap_err();
    assert!(e.contains("empty.csv: the file is empty"), "{e}");
    assert!(e.contains("#timestamp [ns],w_RS_S_x [rad s^-1]"), "{e}");
    assert!(!e.contains("--rate"), "{e}");

    let names = values(
        dir.path(),
        "names.csv",
        "\nt,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n",
    );
    let e = reckon_allan(&["allan", s(&names), "--out", s(&o)]).unwrap_err();
    assert!(
        e.contains("names.csv:2: the header names unknown columns (t, gx, gy, gz, ax, ay, az)"),
        "{e}"
    );
    assert!(e.contains(HEADER), "{e}");

    let bare = values(dir.path(), "bare.csv", "0,0,0,0,0,0,9.8\n1,0,0,0,0,0,9.8\n");
    let e = reckon_allan(&["allan", s(&bare), "--rate", "100", "--out", s(&o)]).unwrap_err();
    assert!(e.contains("bare.csv:1: 7 fields but no header"), "{e}");
    assert!(!o.exists());
}

#[test]
fn taus_the_data_cannot_have_are_dropped_or_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let v = values(dir.path(), "v.txt", &noisy_values(1000));
    let o = dir.path().join("o");
    let e = reckon_allan(&[
        "allan",
        s(&v),
        "--rate",
        "100",
        "--taus",
        "1e9",
        "--out",
        s(&o),
    ])
    .unwrap_err();
    assert!(e.contains("--taus 1000000000: no τ fits v.txt"), "{e}");
    // OADEV of 1000 samples: m ≤ (1001 − 2)/2 = 499, 4.99 s at 100 Hz.
    assert!(e.contains("τ from 0.0100 s (one sample) to 4.99 s"), "{e}");
    assert!(!o.exists());

    let (stdout, stderr) = reckon_allan(&[
        "allan",
        s(&v),
        "--rate",
        "100",
        "--taus",
        "0.001,1,2,1e9",
        "--out",
        s(&o),
    ])
    .unwrap();
    assert!(
        stderr.contains("reckon allan: warning: --taus: 0.001 s, 1000000000 s dropped: these data allow τ from 0.0100 s (one sample) to 4.99 s"),
        "{stderr}"
    );
    // Not in the table, where `> table.txt` would hide it.
    assert!(!stdout.contains("warning"), "{stdout}");
    let json = AllanJson::read(&o.join("allan.json")).unwrap();
    assert_eq!(json.series[0].tau_s, [1.0, 2.0]);
}

#[test]
fn a_long_timestamp_gap_is_an_error_unless_the_rate_is_given() {
    let dir = tempfile::tempdir().unwrap();
    // 100 Hz with an hour missing before row 812 (line 815, after the header, a blank line
    // and rows 0-811), and ordinary jitter of ±30 % elsewhere.
    let t = |i: usize| {
        let jitter = if i % 2 == 1 { 3_000_000 } else { 0 };
        even(i) + jitter + if i >= 812 { 3_600_000_000_000 } else { 0 }
    };
    let p = trace(dir.path(), "gap.csv", 2000, false, &t);
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replacen('\n', "\n\n", 1);
    std::fs::write(&p, text).unwrap();
    let o = dir.path().join("o");
    let e = reckon_allan(&["allan", s(&p), "--out", s(&o)]).unwrap_err();
    assert!(
        e.contains("gap.csv:815: a gap of 3600 s before this row"),
        "{e}"
    );
    assert!(e.contains("--rate"), "{e}");
    assert!(!o.exists());
    // With the rate given the samples are taken as evenly spaced, with a warning.
    // The first gap is named by its line, and the warning is on stderr in both modes.
    let warning = "reckon allan: warning: 1 gaps longer than twice the usual sample interval \
                   (the first before ";
    for json in [false, true] {
        let mut args = vec!["allan", s(&p), "--rate", "100", "--out", s(&o)];
        if json {
            args.push("--json");
        }
        let (stdout, stderr) = reckon_allan(&args).unwrap();
        assert!(
            stderr.contains(&format!("{warning}{}:815)", p.display())),
            "{stderr}"
        );
        assert!(!stdout.contains("warning"), "{stdout}");
    }
    // Jitter alone passes.
    let jittery = trace(dir.path(), "jitter.csv", 2000, false, &|i| {
        even(i) + if i % 2 == 1 { 3_000_000 } else { 0 }
    });
    let (_, stderr) = reckon_allan(&["allan", s(&jittery), "--out", s(&o)]).unwrap();
    assert!(!stderr.contains("warning"), "{stderr}");
}

#[test]
fn files_of_an_earlier_run_that_this_run_does_not_write_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("o");
    std::fs::create_dir(&o).unwrap();
    for stale in ["mag.png", "mag.svg", "value.png", "imu.yaml"] {
        std::fs::write(o.join(stale), "earlier").unwrap();
    }
    std::fs::write(o.join("notes.txt"), "mine").unwrap();
    let v = values(dir.path(), "v.txt", &noisy_values(1000));
    reckon_allan(&["allan", s(&v), "--rate", "100", "--out", s(&o)]).unwrap();
    let mut left: Vec<String> = std::fs::read_dir(&o)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["allan.json", "notes.txt", "value.png", "value.svg"]);
    assert_ne!(std::fs::read(o.join("value.png")).unwrap(), b"earlier");
}

#[test]
fn breakpoint_taus_are_in_the_legend() {
    let dir = tempfile::tempdir().unwrap();
    let p = trace(dir.path(), "t.csv", 6000, false, &even);
    let o = dir.path().join("o");
    reckon_allan(&["allan", s(&p), "--out", s(&o)]).unwrap();
    let json = AllanJson::read(&o.join("allan.json")).unwrap();
    let svg = std::fs::read_to_string(o.join("accel.svg")).unwrap();
    let mut seen = 0;
    for axis in ["accel_x", "accel_y", "accel_z"] {
        let Some(b) = json.noise[axis].breakpoints_tau_s.as_ref() else {
            continue;
        };
        let text = format!("◆ {} s", reckon::allan::table::sig3(b.white_to_flat));
        let legend = svg
            .lines()
            .find(|l| l.contains(&format!("{axis}:")))
            .unwrap_or_else(|| panic!("no legend for {axis}"));
        assert!(legend.contains(&text), "{axis}: {legend}");
        seen += 1;
    }
    assert!(seen > 0, "no breakpoints to check");
}

/// The legend line of `axis` in `svg`.
fn legend<'a>(svg: &'a str, axis: &str) -> &'a str {
    svg.lines()
        .find(|l| l.contains(&format!("{axis}:")))
        .unwrap_or_else(|| panic!("no legend for {axis}"))
}

#[test]
fn every_value_in_the_legend_has_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    reckon_tests::reckon(&["sim", "stationary", "--duration", "60", "--out", s(d)]).unwrap();
    let o = d.join("o");
    reckon_allan(&["allan", s(&d.join("stationary.csv")), "--out", s(&o)]).unwrap();
    let json = AllanJson::read(&o.join("allan.json")).unwrap();
    let sig3 = reckon::allan::table::sig3;
    let svg = |name: &str| std::fs::read_to_string(o.join(name)).unwrap();
    // The magnetometer's axis is in nT (the JSON in µT): so are its legend's values.
    let mag = svg("mag.svg");
    for axis in ["mag_x", "mag_y", "mag_z"] {
        let e = &json.noise[axis];
        let line = legend(&mag, axis);
        for text in [
            format!("N {} nT/√Hz", sig3(e.white_noise * 1e3)),
            format!("B {} nT", sig3(e.bias_instability * 1e3)),
        ] {
            assert!(line.contains(&text), "{axis}: {text} in {line}");
        }
    }
    let gyro = svg("gyro.svg");
    let line = legend(&gyro, "gyro_x");
    assert!(line.contains(" °/√h") && line.contains(" °/h"), "{line}");
    let accel = svg("accel.svg");
    let line = legend(&accel, "accel_x");
    assert!(line.contains(" m/s/√h") && line.contains(" µg"), "{line}");

    let v = values(d, "v.txt", &noisy_values(1000));
    reckon_allan(&["allan", s(&v), "--rate", "100", "--out", s(&o)]).unwrap();
    let e = &AllanJson::read(&o.join("allan.json")).unwrap().noise["value"];
    let line = legend(&svg("value.svg"), "value").to_owned();
    for text in [
        format!("N {} value/√Hz", sig3(e.white_noise)),
        format!("B {} value ", sig3(e.bias_instability)),
    ] {
        assert!(line.contains(&text), "{text} in {line}");
    }
}
