//! The whole reckon pipeline on a Cortex-M4F: imu-driver's FIFO capture, the quaternion AHRS
//! (with magnetometer) and the 3-D default dead-reckoning estimator, sample by sample.
//!
//! It proves that imu-driver and fusion-core need neither `std` nor `alloc` (no allocator is
//! linked: a hidden `Vec` or `Box` fails the link), and it is what the footprint figures in
//! the README are measured on (`bash bench/footprint.sh`).
//!
//! The IMU is a small fake on the bus ([`fake_imu`]) moving like a board pushed back and forth,
//! so the driver's real code paths run (bring-up, FIFO count/read/decode, a polled read for
//! the magnetometer) and the estimators take their still and their moving branches.
//!
//! With `--features qemu` (run under `qemu-system-arm -M mps2-an386`) it paints the free
//! stack first, notes how deep the set-up went and paints again, runs [`QEMU_SECONDS`] of
//! samples without waiting, then prints through semihosting how deep the stack went (set-up
//! and loop) and what the estimator ended with, and exits.

#![no_std]
#![no_main]

mod fake_imu;
#[cfg(feature = "qemu")]
mod stack;

use core::hint::black_box;

use cortex_m_rt::entry;
use embedded_hal::delay::DelayNs;
use fusion_core::ahrs::{Ahrs, AhrsSettings};
use fusion_core::dead_reckoning::{DeadReckoning, DeadReckoningSettings};
use imu_driver::{Address, Config, Icm20948};
use nalgebra::Vector3;
#[cfg(not(feature = "qemu"))]
use panic_halt as _;

/// Busy-wait delay for a core clock of `CPU_HZ` (16 MHz: an STM32F4 on its internal
/// oscillator).
struct SpinDelay;

const CPU_HZ: u32 = 16_000_000;

impl DelayNs for SpinDelay {
    fn delay_ns(&mut self, ns: u32) {
        cortex_m::asm::delay(ns / 1000 * (CPU_HZ / 1_000_000) + 1);
    }
}

/// FIFO packets read per loop: half the FIFO, so a late loop still loses nothing. They are
/// decoded one at a time from the raw bytes (12 per packet) rather than into an array of
/// decoded samples (88 bytes each).
pub const BATCH: usize = 21;

/// Capacity of the zero-velocity detector's window, samples: its 0.2 s at the default 225 Hz
/// are 45 samples (46.4 with the sample clock 3 % fast, the datasheet's limit), so 48 lose
/// nothing (`tests/tests/perf_footprint.rs` checks the estimate is the default's). The
/// default, 256, is for rates up to 1.28 kHz and costs 10 KiB more RAM at opt-level "s"
/// (17.4 KiB in all, `bash bench/footprint.sh`).
pub const ZUPT_WINDOW: usize = 48;

/// The 3-D default dead-reckoning estimator, sized for this device.
pub type Estimator = DeadReckoning<Ahrs, ZUPT_WINDOW>;

/// Seconds of sensor time the QEMU run processes before it reports.
#[cfg(feature = "qemu")]
pub const QEMU_SECONDS: u32 = 40;

#[entry]
fn main() -> ! {
    #[cfg(feature = "qemu")]
    stack::paint();

    let mut delay = SpinDelay;
    let mut imu = Icm20948::new(fake_imu::FakeImu::moving(), Address::Default);
    if imu.init(&mut delay, &Config::default()).is_err() || imu.enable_fifo().is_err() {
        panic!("ICM-20948 bring-up failed");
    }
    let mut buf = [0_u8; BATCH * 12];
    let decoder = imu.fifo_decoder();
    let period_s = imu.sample_period_s();
    let period_ns = period_s * 1e9;
    let mut ahrs = Ahrs::new(AhrsSettings::default());
    // Built here rather than in a function of its own: at opt-level "s" the constructor's
    // temporaries (copies of the detector's window) then share main's frame with the
    // estimator instead of stacking a second frame on it (8.1 KiB peak against 8.6 KiB).
    let mut dr = Estimator::with_window(
        DeadReckoningSettings::default(),
        Ahrs::new(AhrsSettings::default()),
    );
    // How deep the set-up (bring-up and the estimators' constructors) went, before any sample.
    // Then paint again, so the final figure is the sample loop's (main's frame included).
    #[cfg(feature = "qemu")]
    let setup_stack_bytes = stack::high_water_bytes();
    #[cfg(feature = "qemu")]
    stack::paint();
    let mut mag_ut = None;
    let mut processed = 0_u32;
    let mut still = 0_u32;
    let mut max_x_m = 0.0_f32;

    loop {
        // The magnetometer's latest field, by one polled read per loop (as `reckon run`).
        if let Ok(s) = imu.read_sample() {
            mag_ut = s.mag.map(|m| Vector3::from(m.field_ut));
        }
        if let Ok(read) = imu.read_fifo(&mut buf, None) {
            for s in decoder.samples(&buf[..read.bytes], read.first_index) {
                let t_ns = (s.index as f64 * period_ns) as i64;
                let gyro = Vector3::from(s.gyro_rad_s);
                let accel = Vector3::from(s.accel_mps2);
                black_box(ahrs.update(gyro, accel, mag_ut, period_s as f32));
                if let Ok(e) = dr.update(t_ns, s.gyro_rad_s, s.accel_mps2) {
                    still += u32::from(e.still);
                    max_x_m = max_x_m.max(e.position_m[0]);
                    black_box(e);
                }
                processed += 1;
            }
        }
        black_box((ahrs.quaternion(), processed, still, max_x_m));

        #[cfg(feature = "qemu")]
        if processed >= QEMU_SECONDS * 225 {
            stack::report(&ahrs, &dr, setup_stack_bytes, processed, still, max_x_m);
        }
        #[cfg(not(feature = "qemu"))]
        delay.delay_ms(20);
    }
}
