//! The fake chip of the `embedded/` program, on the host: the driver must bring it up and
//! read it, or the Cortex-M4F program would just halt.

#[expect(
    dead_code,
    reason = "`FakeImu::moving` is the embedded program's; this test needs only `new`"
)]
#[path = "../../embedded/src/fake_imu.rs"]
mod fake_imu;

use embedded_hal_mock::eh1::delay::NoopDelay;
use imu_driver::{Address, Config, Icm20948, Sample};

#[test]
fn the_embedded_programs_fake_chip_is_brought_up_and_read() {
    let mut imu = Icm20948::new(fake_imu::FakeImu::new(), Address::Default);
    imu.init(&mut NoopDelay::new(), &Config::default()).unwrap();
    imu.enable_fifo().unwrap();

    let s = imu.read_sample().unwrap();
    assert!((s.accel_mps2[2] - 9.80665).abs() < 1e-4);
    let mag = s.mag.unwrap();
    assert_eq!(mag.raw, [200, -100, 400]);
    assert!((mag.field_ut[1] - 15.0).abs() < 1e-4);

    let mut buf = [0; 21 * 12];
    let mut out = [Sample::default(); 21];
    let read = imu.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!(read.packets, 4);
    let read = imu.read_fifo_samples(&mut buf, &mut out, None).unwrap();
    assert_eq!(read.first_index, 4);
    assert!(out[..4].iter().all(|s| s.accel_raw == [0, 0, 8192]));
}
