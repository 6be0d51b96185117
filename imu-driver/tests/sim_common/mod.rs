//! Shared set-up for the behaviour tests against host-sim's register model (which has its
//! own register definitions, so the driver and the model check each other).
// `allow`, not `expect`: each test binary compiles this module and uses a different part of
// it, so whether `dead_code` fires depends on the binary (`sim_gravity` uses all of it).
#![allow(
    dead_code,
    reason = "each test binary uses only part of the shared helpers"
)]

use std::cell::RefCell;

use embedded_hal_bus::i2c::RefCellDevice;
use host_sim::clock::{SimClock, SimDelay};
use host_sim::device::SenseHat;
use host_sim::errors::{SensorErrors, TriadErrors};
use host_sim::scenario::{self, Options};
use imu_driver::{Address, Config, Icm20948};

pub const G: f64 = 9.80665;

/// A simulated HAT moving through scenario `name` for `seconds`.
pub fn hat(name: &str, errors: &SensorErrors, seconds: f64, seed: u64) -> SenseHat {
    let s = scenario::build(
        name,
        &Options {
            duration_s: Some(seconds),
            ..Options::default()
        },
    )
    .unwrap();
    SenseHat::new(s.trajectory, errors, seed)
}

/// Datasheet noise, no per-part errors (bias, scale, cross-axis), constant temperature.
pub fn noise_only() -> SensorErrors {
    SensorErrors {
        gyro: TriadErrors::GYRO_DATASHEET.noise_only(),
        accel: TriadErrors::ACCEL_DATASHEET.noise_only(),
        ..SensorErrors::datasheet().at_constant_temperature(25.0)
    }
}

/// The HAT behind a `RefCell`, so a test can look at the model between driver calls.
pub struct Rig {
    pub bus: RefCell<SenseHat>,
    pub clock: SimClock,
}

impl Rig {
    pub fn new(hat: SenseHat) -> Self {
        let clock = hat.clock().clone();
        Self {
            bus: RefCell::new(hat),
            clock,
        }
    }

    pub fn delay(&self) -> SimDelay {
        self.clock.delay()
    }

    /// A driver on the HAT, initialised with `config`.
    pub fn device(&self, config: &Config) -> Icm20948<RefCellDevice<'_, SenseHat>> {
        let mut dev = Icm20948::new(RefCellDevice::new(&self.bus), Address::Default);
        dev.init(&mut self.delay(), config).unwrap();
        dev
    }

    pub fn advance_ms(&self, ms: u64) {
        self.clock.advance_ns(ms * 1_000_000);
    }
}

pub fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}
