//! `reckon convert` on small files in each of the course's formats, written here: the
//! canonical rows they give, the sidecar, and errors that name the file and line.

use host_sim::trace::{G_MPS2, Sidecar, Trace};
use reckon_tests::reckon;

fn convert(text: &str, file: &str, extra: &[&str]) -> anyhow::Result<Trace> {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join(file);
    std::fs::write(&input, text).unwrap();
    let out = dir.path().join("out");
    let mut args = vec!["convert", input.to_str().unwrap(), out.to_str().unwrap()];
    args.extend_from_slice(extra);
    reckon(&args)?;
    Ok(Trace::load(dir.path().join("out.csv")).unwrap())
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12)
}

#[test]
fn runtime_convert_legacy_text_with_restored_gravity() {
    // What the course's 100 Hz recorder printed (accel in g minus its start-up mean, gyro °/s).
    let text = "time: 0.00772\na: (-0.00105, -0.00056, 0.00018)\ng: (0.03052, 0.03052, 0.06104)\n\
                time: 0.01847\na: (-0.00123, -0.00044, -0.00024)\ng: (0.03052, 0.03052, 0.00000)\n\
                time: 0.02860\na: (0.5, 0.0, 0.0)\ng: (-90.0, 0.0, 180.0)\n";
    let t = convert(text, "halftable", &["--restore-gravity"]).unwrap();
    assert_eq!(t.samples.len(), 3);
    assert_eq!(
        t.samples.iter().map(|s| s.t_ns).collect::<Vec<_>>(),
        [0, 10_750_000, 20_880_000]
    );
    let g = G_MPS2;
    assert!(close(
        t.samples[0].accel_mps2,
        [-0.00105 * g, -0.00056 * g, 0.00018 * g + g]
    ));
    assert!(close(t.samples[2].accel_mps2, [0.5 * g, 0.0, g]));
    assert!(close(
        t.samples[2].gyro_rad_s,
        [-std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::PI]
    ));
    let side: &Sidecar = t.sidecar.as_ref().unwrap();
    assert_eq!(side.gravity_restored, Some(true));
    assert!(
        side.extra["gravity_restoration"]
            .as_str()
            .unwrap()
            .contains("9.80665")
    );
    assert_eq!(side.extra["source"]["format"], "legacy-text");
    assert_eq!(side.extra["timestamps"]["kind"], "recorded");
    assert_eq!(side.extra["timestamps"]["first_raw_value_s"], 0.00772);
}

#[test]
fn runtime_convert_vendor_demo_needs_a_rate() {
    let text = "\nAccel:  X = 0.050720 , Y = 0.036255 , Z = 1.010681\nGyro:     X = 0.793457 , Y = -0.335693 , Z = 0.305176\n\n\
                Accel:  X = 0.030273 , Y = 0.049316 , Z = 1.005798\nGyro:     X = -0.701904 , Y = 2.777100 , Z = 3.479004\n";
    let e = convert(text, "p2.txt", &[]).unwrap_err();
    assert!(
        format!("{e:#}").contains("no time column: give the sample rate with --rate"),
        "{e:#}"
    );
    let t = convert(text, "p2.txt", &["--rate", "10"]).unwrap();
    assert_eq!(t.samples.len(), 2);
    assert_eq!(t.samples[1].t_ns, 100_000_000);
    assert!(close(
        t.samples[0].accel_mps2,
        [0.050720 * G_MPS2, 0.036255 * G_MPS2, 1.010681 * G_MPS2]
    ));
    assert!(close(
        t.samples[1].gyro_rad_s,
        [
            -0.701904_f64.to_radians(),
            2.7771_f64.to_radians(),
            3.479004_f64.to_radians()
        ]
    ));
    let side = t.sidecar.unwrap();
    assert_eq!(side.rate_hz, Some(10.0));
    assert_eq!(side.gravity_restored, Some(false));
    assert_eq!(side.extra["timestamps"]["kind"], "synthesized");
}

#[test]
fn runtime_convert_raw_counts_at_full_scale() {
    let text = ",t,ax,ay,az,gx,gy,gz\n0,0.002380847930908203,1240,775,16562,5,-16,1\n1,0.0047607421875,-8192,0,16384,-328,0,32\n";
    let t = convert(text, "6foot2.csv", &[]).unwrap();
    assert_eq!(t.samples.len(), 2);
    assert_eq!(t.samples[1].t_ns, 2_379_894);
    // ±2 g: 16384 LSB/g; ±1000 °/s: 32.8 LSB/(°/s).
    assert!(close(t.samples[1].accel_mps2, [-0.5 * G_MPS2, 0.0, G_MPS2]));
    assert!(close(
        t.samples[1].gyro_rad_s,
        [-10.0_f64.to_radians(), 0.0, (32.0 / 32.8_f64).to_radians()]
    ));
    // Other full scales, and no time column.
    let text = "r,ax,ay,az,gx,gy,gz\n0,8192,0,0,0,0,131\n";
    let t = convert(
        text,
        "x.csv",
        &["--accel-fs", "4", "--gyro-fs", "250", "--rate", "100"],
    )
    .unwrap();
    assert!(close(t.samples[0].accel_mps2, [G_MPS2, 0.0, 0.0]));
    assert!(close(
        t.samples[0].gyro_rad_s,
        [0.0, 0.0, 1.0_f64.to_radians()]
    ));
    let e = convert(text, "x.csv", &["--gyro-fs", "300", "--rate", "1"]).unwrap_err();
    assert!(format!("{e:#}").contains("250, 500, 1000 or 2000"), "{e:#}");
}

#[test]
fn runtime_convert_malformed_inputs_name_file_and_line() {
    let cases = [
        (
            "a.txt",
            "time: 0\na: (0, 0, 1)\ng: (0, 0)\n",
            "a.txt:3: g: expected 3 values in parentheses, found 2",
        ),
        (
            "b.txt",
            "time: 0\na: (0, zero, 1)\ng: (0, 0, 0)\n",
            "b.txt:2: a: \"zero\" is not a number",
        ),
        (
            "c.txt",
            "time: 1\na: (0,0,1)\ng: (0,0,0)\ntime: 0.5\na: (0,0,1)\ng: (0,0,0)\n",
            "c.txt:4: time goes backwards",
        ),
        (
            "d.txt",
            "Accel: X = 0 , Y = 0 , Z = 1\nGyro: X = 0 , Y = 0\n",
            "d.txt:2: Gyro: expected `X = .. , Y = .. , Z = ..`",
        ),
        (
            "e.txt",
            "Accel: X = 0 , Y = 0 , Z = 1\nAccel: X = 0 , Y = 0 , Z = 1\n",
            "e.txt:2: a second accelerometer line after line 1",
        ),
        (
            "f.csv",
            ",t,ax,ay,az,gx,gy,gz\n0,0.1,1,2,3,4,5,6\n1,0.2,1,2,3,4,5\n",
            "f.csv:3: expected 8 columns, found 7",
        ),
        (
            "g.csv",
            ",t,ax,ay,az,gx,gy\n",
            "g.csv:1: header has no `gz` column",
        ),
        (
            "h.csv",
            ",t,ax,ay,az,gx,gy,gz\n0,0.1,1,2,x3,4,5,6\n",
            "h.csv:2: column `az`: \"x3\" is not a number",
        ),
    ];
    for (file, text, want) in cases {
        let e = convert(text, file, &["--rate", "10"]).unwrap_err();
        let msg = format!("{e:#}");
        // The message starts with the full path of the file, then the line.
        assert!(msg.contains(&format!("/{want}")), "{file}: {msg}");
    }
    let e = convert("hello world\n", "z.txt", &[]).unwrap_err();
    assert!(format!("{e:#}").contains("pass --from"), "{e:#}");
}

#[test]
fn runtime_convert_never_overwrites_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("6foot2.csv");
    let text = ",t,ax,ay,az,gx,gy,gz\n0,0.0,1,2,16384,4,5,6\n1,0.01,1,2,16384,4,5,6\n";
    std::fs::write(&input, text).unwrap();
    let out = dir.path().join("6foot2");
    for extra in [&[][..], &["--force"][..]] {
        let mut args = vec!["convert", input.to_str().unwrap(), out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let e = reckon(&args).unwrap_err();
        assert!(
            format!("{e:#}").contains("6foot2.csv is the input itself"),
            "{e:#}"
        );
        assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    }
    assert!(!dir.path().join("6foot2.json").exists());
}

#[test]
fn runtime_convert_reads_files_that_start_with_a_byte_order_mark() {
    let legacy =
        "\u{feff}time: 0\na: (0, 0, 1)\ng: (0, 0, 0)\ntime: 0.01\na: (0, 0, 1)\ng: (0, 0, 0)\n";
    assert_eq!(convert(legacy, "l.txt", &[]).unwrap().samples.len(), 2);
    let vendor = "\u{feff}Accel: X = 0 , Y = 0 , Z = 1\nGyro: X = 0 , Y = 0 , Z = 0\n";
    assert_eq!(
        convert(vendor, "v.txt", &["--rate", "10"])
            .unwrap()
            .samples
            .len(),
        1
    );
}

/// A recorder stopped mid-sample leaves a last block without its `g:` line: the complete
/// samples are kept, and the warning (also in the sidecar) says where the dropped block
/// starts and how many lines it had.
#[test]
fn runtime_convert_a_last_incomplete_block_is_dropped_with_a_warning() {
    use reckon::legacy::{AccelUnit, LegacyFormat, Options, convert};
    let two = "time: 0\na: (0, 0, 1)\ng: (0, 0, 0)\n\ntime: 0.01\na: (0, 0, 1)\ng: (0, 0, 0)\n";
    let opts = Options {
        rate_hz: None,
        accel_fs_g: 2,
        gyro_fs_dps: 1000,
        accel_unit: AccelUnit::G,
        restore_gravity: false,
    };
    let path = std::path::Path::new("walk.txt");
    for (tail, warning) in [
        (
            "time: 0.02\n",
            "line 9: the last sample is incomplete (no `a:` or `g:` line; the recording \
             stopped mid-sample): dropped its 1 line",
        ),
        (
            "time: 0.02\n\na: (0, 0, 1)\n",
            "line 9: the last sample is incomplete (`a:` but no `g:` line; the recording \
             stopped mid-sample): dropped its 2 lines",
        ),
    ] {
        let text = format!("{two}\n{tail}");
        let c = convert(text.as_bytes(), path, LegacyFormat::LegacyText, &opts).unwrap();
        assert_eq!(c.samples.len(), 2, "{tail:?}");
        assert_eq!(c.warnings, [warning], "{tail:?}");
    }
    let c = convert(two.as_bytes(), path, LegacyFormat::LegacyText, &opts).unwrap();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    // Through the command, the warning is kept in the sidecar.
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("walk.txt");
    std::fs::write(&input, format!("{two}time: 0.02\n")).unwrap();
    let out = dir.path().join("walk");
    reckon(&["convert", input.to_str().unwrap(), out.to_str().unwrap()]).unwrap();
    let sidecar = std::fs::read_to_string(dir.path().join("walk.json")).unwrap();
    assert!(
        sidecar.contains("line 8: the last sample is incomplete"),
        "{sidecar}"
    );
}
