//! Offset registers against host-sim: a measured bias written back cancels at the source.

mod sim_common;
use sim_common::*;

use host_sim::errors::SensorErrors;
use imu_driver::{Config, FIFO_SIZE_BYTES, Icm20948, Sample};

/// Mean accel (m/s²) and gyro (rad/s) over 2 s of FIFO samples.
fn means<I2C: embedded_hal::i2c::I2c>(rig: &Rig, dev: &mut Icm20948<I2C>) -> ([f32; 3], [f32; 3])
where
    I2C::Error: core::fmt::Debug,
{
    dev.reset_fifo().unwrap();
    let mut buf = [0; FIFO_SIZE_BYTES];
    let mut out = [Sample::default(); 42];
    let (mut a, mut w, mut n) = ([0.0_f64; 3], [0.0_f64; 3], 0);
    for _ in 0..20 {
        rig.advance_ms(100);
        let read = dev
            .read_fifo_samples(&mut buf, &mut out, Some(0.1))
            .unwrap();
        assert!(!read.overflow);
        for s in &out[..read.packets] {
            for i in 0..3 {
                a[i] += f64::from(s.accel_mps2[i]);
                w[i] += f64::from(s.gyro_rad_s[i]);
            }
            n += 1;
        }
    }
    (
        a.map(|v| (v / f64::from(n)) as f32),
        w.map(|v| (v / f64::from(n)) as f32),
    )
}

#[test]
fn sim_a_measured_gyro_and_accel_bias_written_back_cancels() {
    let rig = Rig::new(hat(
        "stationary",
        &SensorErrors::datasheet().at_constant_temperature(25.0),
        30.0,
        30,
    ));
    let mut dev = rig.device(&Config::default());
    dev.enable_fifo().unwrap();
    let (a, w) = means(&rig, &mut dev);
    assert!(
        w.iter().any(|wi| wi.to_degrees().abs() > 0.2),
        "a part with a turn-on bias: {w:?}"
    );

    let gyro = dev.cancel_gyro_bias(w).unwrap();
    assert_eq!(dev.gyro_offsets().unwrap(), gyro);
    let accel_bias = [a[0], a[1], a[2] - 9.80665];
    let accel = dev.cancel_accel_bias(accel_bias).unwrap();
    assert_eq!(dev.accel_offsets().unwrap(), accel);

    let (a, w) = means(&rig, &mut dev);
    for (i, wi) in w.iter().enumerate() {
        // Offset LSB 1/32.768 °/s: half of it, plus the noise of a 2 s mean.
        assert_close(
            f64::from(wi.to_degrees()),
            0.0,
            0.03,
            &format!("w[{i}] after"),
        );
    }
    for (i, (ai, want)) in a.iter().zip([0.0, 0.0, G]).enumerate() {
        // Offset LSB 1/1024 g ≈ 9.6 mm/s².
        assert_close(f64::from(*ai), want, 0.01, &format!("a[{i}] after"));
    }
}
