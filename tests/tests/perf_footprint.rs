//! The `embedded/` program sizes the dead-reckoning estimator for the device: its
//! zero-velocity detector window holds `ZUPT_WINDOW` samples instead of the default 256, which
//! is what brings the Cortex-M4F pipeline under 8 KiB of RAM (`bash bench/footprint.sh`).
//! This checks that the smaller window changes nothing at the project's default 225 Hz, even
//! with the sample clock at the datasheet's fastest (+3 %): the 0.2 s window is then 46.4
//! samples, and the estimate must be the default estimator's, sample by sample.
//!
//! `embedded/` is a workspace of its own, so its constant is read from its source here and
//! must equal [`WINDOW`].

use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
use host_sim::errors::{ClockError, SensorErrors};
use host_sim::quick::{SimSpec, simulate};
use host_sim::scenario::{self, Options};

/// The window `embedded/src/main.rs` uses (`ZUPT_WINDOW`).
const WINDOW: usize = 48;

fn embedded_window() -> usize {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../embedded/src/main.rs");
    let src = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let line = src
        .lines()
        .find_map(|l| l.trim().strip_prefix("pub const ZUPT_WINDOW: usize = "))
        .unwrap_or_else(|| panic!("{path}: no `pub const ZUPT_WINDOW: usize = N;`"));
    line.trim_end_matches(';')
        .parse()
        .unwrap_or_else(|e| panic!("{path}: ZUPT_WINDOW {line:?}: {e}"))
}

#[test]
fn the_embedded_window_is_the_one_checked_here() {
    assert_eq!(
        embedded_window(),
        WINDOW,
        "embedded/src/main.rs changed ZUPT_WINDOW: update WINDOW here and rerun this test"
    );
}

#[test]
fn the_embedded_window_gives_the_default_estimate_at_225_hz() {
    let settings = DeadReckoningSettings::default();
    for (name, seed) in [("there-and-back", 3), ("rounds", 4)] {
        let sc = scenario::build(name, &Options::default()).expect("built-in scenario");
        let mut errors = SensorErrors::datasheet();
        errors.clock = ClockError::Fixed(0.03);
        let out = simulate(&SimSpec {
            errors,
            ..SimSpec::new(sc, seed)
        });
        let mut default = DeadReckoning::new(settings);
        let mut small = DeadReckoning::<Ahrs, WINDOW>::with_window(
            settings,
            Ahrs::new(AhrsSettings::default()),
        );
        let mut still = 0;
        for s in &out.imu {
            let g = s.gyro_rad_s.map(|v| v as f32);
            let a = s.accel_mps2.map(|v| v as f32);
            let d = default.update(s.t_ns, g, a).expect("finite samples");
            let e = small.update(s.t_ns, g, a).expect("finite samples");
            assert_eq!(d.still, e.still, "{name}: t = {} ns", s.t_ns);
            for i in 0..3 {
                assert!(
                    (d.position_m[i] - e.position_m[i]).abs() < 1e-4,
                    "{name}: t = {} ns: {d:?} against {e:?}",
                    s.t_ns
                );
            }
            still += usize::from(e.still);
        }
        // The comparison means something only if the detector fired.
        assert!(still > out.imu.len() / 10, "{name}: {still} still samples");
        // 208 fewer window entries of 28 bytes.
        assert!(size_of_val(&small) + 5 * 1024 < size_of_val(&default));
    }
}
