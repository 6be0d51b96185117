//! Whatever a bus returns, the driver returns a value or an error: never a panic, never a
//! hang. Property test over random bus bytes and random bus errors.

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, Operation};
use embedded_hal_mock::eh1::delay::NoopDelay;
use imu_driver::{Address, Config, Decoder, FifoContents, FifoLayout, Icm20948, MagMode, Sample};
use proptest::prelude::*;

/// A bus that answers reads with the next bytes of `bytes` (cycled) and fails a transaction
/// whenever the next entry of `errors` is true.
struct Chaos {
    bytes: Vec<u8>,
    errors: Vec<bool>,
    at: usize,
    calls: usize,
}

impl ErrorType for Chaos {
    type Error = ErrorKind;
}

impl I2c for Chaos {
    fn transaction(&mut self, _address: u8, ops: &mut [Operation<'_>]) -> Result<(), ErrorKind> {
        self.calls += 1;
        assert!(self.calls < 100_000, "the driver keeps talking: a hang");
        if self.errors[self.calls % self.errors.len()] {
            return Err(ErrorKind::Other);
        }
        for op in ops {
            if let Operation::Read(r) = op {
                for b in r.iter_mut() {
                    *b = self.bytes[self.at % self.bytes.len()];
                    self.at += 1;
                }
            }
        }
        Ok(())
    }
}

fn exercise(bus: Chaos, config: &Config) {
    let mut delay = NoopDelay::new();
    let mut dev = Icm20948::new(bus, Address::Default);
    let _ = dev.init(&mut delay, config);
    let _ = dev.read_sample();
    let _ = dev.data_ready();
    let _ = dev.read_magnetometer();
    let _ = dev.enable_fifo();
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 42];
    for since in [None, Some(0.05), Some(1e9), Some(f32::NAN), Some(-1.0)] {
        let _ = dev.read_fifo_samples(&mut buf, &mut out, since);
    }
    let _ = dev.cancel_gyro_bias([1.0, -1.0, f32::INFINITY]);
    let _ = dev.cancel_accel_bias([0.5, 0.0, -0.5]);
    let _ = dev.set_magnetometer_mode(&mut delay, MagMode::Continuous10Hz);
    let _ = dev.set_magnetometer_mode(&mut delay, MagMode::Off);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn any_bus_bytes_and_errors_are_survived(
        bytes in proptest::collection::vec(any::<u8>(), 1..600),
        errors in proptest::collection::vec(proptest::bool::weighted(0.05), 1..50),
        with_mag_fifo in any::<bool>(),
    ) {
        let config = Config {
            fifo: Some(FifoContents { temperature: with_mag_fifo, magnetometer: with_mag_fifo }),
            ..Config::default()
        };
        exercise(Chaos { bytes, errors, at: 0, calls: 0 }, &config);
    }

    #[test]
    fn a_chip_that_says_it_is_an_icm20948_and_then_returns_noise_is_survived(
        noise in proptest::collection::vec(any::<u8>(), 1..600),
    ) {
        // 0xEA first so init gets past WHO_AM_I, then noise everywhere.
        let mut bytes = vec![0xEA];
        bytes.extend(noise);
        exercise(Chaos { bytes, errors: vec![false], at: 0, calls: 0 }, &Config::default());
    }

    #[test]
    fn any_bytes_decode_without_panicking(
        bytes in proptest::collection::vec(any::<u8>(), 0..200),
        temperature in any::<bool>(),
        magnetometer in any::<bool>(),
    ) {
        let decoder = Decoder::new(&Config::default(), FifoLayout { temperature, magnetometer });
        let mut out = [Sample::default(); 8];
        let n = decoder.decode_into(&bytes, u64::MAX - 3, &mut out);
        prop_assert!(n <= out.len());
        prop_assert_eq!(n, (bytes.len() / decoder.layout().packet_len()).min(out.len()));
        for s in &out[..n] {
            prop_assert!(s.accel_mps2.iter().chain(&s.gyro_rad_s).all(|v| v.is_finite()));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The FIFO packet parser on any bytes: whole packets only, one sample each, numbered
    /// in order, finite values; a trailing partial packet is left alone.
    #[test]
    fn the_fifo_packet_parser_takes_any_bytes(
        bytes in proptest::collection::vec(any::<u8>(), 0..600),
        temperature in any::<bool>(),
        magnetometer in any::<bool>(),
        first in any::<u64>(),
    ) {
        let layout = FifoLayout { temperature, magnetometer };
        let decoder = Decoder::new(&Config::default(), layout);
        let len = layout.packet_len();
        let mut out = [Sample::default(); 64];
        let n = decoder.decode_into(&bytes, first, &mut out);
        prop_assert_eq!(n, (bytes.len() / len).min(out.len()));
        for (k, s) in out[..n].iter().enumerate() {
            prop_assert_eq!(s.index, first.saturating_add(k as u64));
            prop_assert!(s.accel_mps2.iter().chain(&s.gyro_rad_s).all(|v| v.is_finite()));
            prop_assert_eq!(s.temp_raw.is_some(), temperature);
            prop_assert_eq!(s.mag.is_some(), magnetometer);
        }
        // One packet exactly, or nothing.
        prop_assert_eq!(decoder.decode(&bytes, 0).is_some(), bytes.len() == len);
    }
}
