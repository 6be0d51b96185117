//! Links imu-driver and fusion-core on a Cortex-M4F and runs them on a sample loop, so a
//! hidden `std` or `alloc` dependency fails the build and the footprint can be measured.
//!
//! The IMU is a small fake on the bus ([`fake_imu`]), so the driver's real code paths run:
//! bring-up, polled reads, FIFO capture and decoding, then tilt from fusion-core.

#![no_std]
#![no_main]

mod fake_imu;

use core::hint::black_box;

use cortex_m_rt::entry;
use embedded_hal::delay::DelayNs;
use fusion_core::tilt::roll_pitch_from_accel;
use imu_driver::{Address, Config, Icm20948, Sample};
use nalgebra::Vector3;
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

/// FIFO packets read per loop: half the FIFO, so a late loop still loses nothing.
const BATCH: usize = 21;

#[entry]
fn main() -> ! {
    let mut delay = SpinDelay;
    let mut imu = Icm20948::new(fake_imu::FakeImu::new(), Address::Default);
    if imu.init(&mut delay, &Config::default()).is_err() || imu.enable_fifo().is_err() {
        panic!("ICM-20948 bring-up failed");
    }
    let mut buf = [0_u8; BATCH * 12];
    let mut samples = [Sample::default(); BATCH];
    let period_s = imu.sample_period_s() as f32;
    let mut t_s = 0.0_f32;
    loop {
        if let Ok(s) = imu.read_sample() {
            let rp = roll_pitch_from_accel(&Vector3::from(s.accel_mps2));
            black_box((rp, s.mag.map(|m| m.field_ut)));
        }
        if let Ok(read) = imu.read_fifo_samples(&mut buf, &mut samples, None) {
            for s in &samples[..read.packets] {
                t_s = s.index as f32 * period_s;
                black_box(roll_pitch_from_accel(&Vector3::from(s.accel_mps2)));
            }
        }
        black_box(t_s);
        delay.delay_ms(20);
    }
}
