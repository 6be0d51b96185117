//! The bus budget in the README, checked against the transactions the driver issues.
//!
//! Bytes on the wire per transaction: one address byte per (repeated) start, plus the
//! register and data bytes. A `write_read` of `n` bytes from one register is `3 + n`.

mod common;
use common::*;

use std::cell::Cell;
use std::rc::Rc;

use embedded_hal::i2c::{ErrorType, I2c, Operation};
use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cTrans};
use imu_driver::{Address, Config, FifoContents, Icm20948, MagMode, Sample};

/// (transactions, bytes on the wire) so far.
type Counts = Rc<Cell<(usize, usize)>>;

/// Counts transactions and bytes on the wire of whatever bus it wraps.
struct Counting<B> {
    bus: B,
    counts: Counts,
}

impl<B> Counting<B> {
    fn add(&self, bytes: usize) {
        let (t, b) = self.counts.get();
        self.counts.set((t + 1, b + bytes));
    }
}

impl<B: I2c> ErrorType for Counting<B> {
    type Error = B::Error;
}

impl<B: I2c> I2c for Counting<B> {
    fn read(&mut self, address: u8, read: &mut [u8]) -> Result<(), Self::Error> {
        self.add(1 + read.len());
        self.bus.read(address, read)
    }
    fn write(&mut self, address: u8, write: &[u8]) -> Result<(), Self::Error> {
        self.add(1 + write.len());
        self.bus.write(address, write)
    }
    fn write_read(
        &mut self,
        address: u8,
        write: &[u8],
        read: &mut [u8],
    ) -> Result<(), Self::Error> {
        self.add(2 + write.len() + read.len());
        self.bus.write_read(address, write, read)
    }
    fn transaction(&mut self, address: u8, ops: &mut [Operation<'_>]) -> Result<(), Self::Error> {
        let bytes = ops
            .iter()
            .map(|op| {
                1 + match op {
                    Operation::Read(r) => r.len(),
                    Operation::Write(w) => w.len(),
                }
            })
            .sum();
        self.add(bytes);
        self.bus.transaction(address, ops)
    }
}

/// A device past `init` (the mock checks the bring-up), on a counting bus.
fn counted(config: &Config, init: &[I2cTrans]) -> (Icm20948<Counting<I2cMock>>, I2cMock, Counts) {
    let mock = I2cMock::new(init);
    let mut handle = mock.clone();
    let counts = Counts::default();
    let bus = Counting {
        bus: mock,
        counts: counts.clone(),
    };
    let mut dev = Icm20948::new(bus, Address::Default);
    dev.init(&mut NoopDelay::new(), config).unwrap();
    handle.update_expectations(&[]);
    (dev, handle, counts)
}

/// Transactions and bytes that `f` costs.
fn cost(counts: &Counts, f: impl FnOnce()) -> (usize, usize) {
    let (t0, b0) = counts.get();
    f();
    let (t1, b1) = counts.get();
    (t1 - t0, b1 - b0)
}

#[test]
fn a_polled_sample_is_one_transaction_of_17_or_26_bytes() {
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    let (mut dev, mut i2c, counts) = counted(&config, &init_without_mag(0));
    i2c.update_expectations(&[rd(B0::ACCEL_XOUT_H, &[0; 14])]);
    // 3 (address + W, register, address + R) + 14 (accel, gyro, temperature).
    assert_eq!(
        cost(&counts, || {
            dev.read_sample().unwrap();
        }),
        (1, 17)
    );
    dev.destroy().bus.done();

    let (mut dev, mut i2c, counts) = counted(&Config::default(), &default_init(0));
    i2c.update_expectations(&[rd(B0::ACCEL_XOUT_H, &[0; 23])]);
    // + 9 magnetometer bytes ST1..ST2 in the same burst.
    assert_eq!(
        cost(&counts, || {
            dev.read_sample().unwrap();
        }),
        (1, 26)
    );
    dev.destroy().bus.done();
}

#[test]
fn a_fifo_batch_of_n_packets_costs_8_plus_12n_bytes_in_two_transactions() {
    let (mut dev, mut i2c, counts) = counted(&Config::default(), &default_init(0));
    i2c.update_expectations(&[
        wr(B0::FIFO_EN_2, &[0x1E]),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]),
    ]);
    dev.enable_fifo().unwrap();
    let mut buf = [0; 512];
    let mut out = [Sample::default(); 42];
    for n in [1_usize, 2, 5, 21] {
        i2c.update_expectations(&[
            rd(B0::FIFO_COUNTH, &((12 * n) as u16).to_be_bytes()),
            rd(B0::FIFO_R_W, &vec![0; 12 * n]),
        ]);
        let c = cost(&counts, || {
            let read = dev.read_fifo_samples(&mut buf, &mut out, None).unwrap();
            assert_eq!(read.packets, n);
        });
        // Count: 3 + 2 bytes; data: 3 + 12 n bytes.
        assert_eq!(c, (2, 8 + 12 * n), "n = {n}");
        // Within 20 % of the physical minimum 12 + 3/n bytes per sample from n = 2 on.
        let per_sample = c.1 as f64 / n as f64;
        let minimum = 12.0 + 3.0 / n as f64;
        assert_eq!(per_sample / minimum <= 1.2, n >= 2, "n = {n}");
    }
    dev.destroy().bus.done();
}

#[test]
fn a_fifo_with_temperature_and_magnetometer_costs_8_plus_23n_bytes() {
    let config = Config {
        fifo: Some(FifoContents {
            temperature: true,
            magnetometer: true,
        }),
        ..Config::default()
    };
    let (mut dev, mut i2c, counts) = counted(&config, &default_init(0));
    i2c.update_expectations(&[
        wr(B0::FIFO_EN_1, &[0x01]),
        wr(B0::FIFO_EN_2, &[0x1F]),
        wr(B0::FIFO_RST, &[0x1F]),
        wr(B0::FIFO_RST, &[0x00]),
        rd(B0::INT_STATUS_2, &[0x00]),
        wr(B0::USER_CTRL, &[0x60]),
        rd(B0::FIFO_COUNTH, &[0, 230]),
        rd(B0::FIFO_R_W, &[0; 230]),
    ]);
    dev.enable_fifo().unwrap();
    let mut buf = [0; 512];
    let c = cost(&counts, || {
        dev.read_fifo(&mut buf, None).unwrap();
    });
    assert_eq!(c, (2, 8 + 23 * 10));
    dev.destroy().bus.done();
}
