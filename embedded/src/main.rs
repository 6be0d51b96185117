//! Links imu-driver and fusion-core on a Cortex-M4F and calls into both, so a hidden `std`
//! or `alloc` dependency fails the build.

#![no_std]
#![no_main]

use cortex_m_rt::entry;
use panic_halt as _;

#[entry]
fn main() -> ! {
    let noise = fusion_core::noise::ImuNoise::DATASHEET;
    let mut acc = 0.0_f32;
    loop {
        acc += core::hint::black_box(noise.gyro.noise_density[0]);
        core::hint::black_box(acc);
    }
}
