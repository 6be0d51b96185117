//! Construction, bank-tracked register access, bring-up, polled reads, ranges, time base
//! and interrupts.

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;

use crate::config::{AccelRange, Config, GyroRange, InterruptConfig};
use crate::register_address::{Bank, BitFlags, DEVICE_ID, REG_BANK_SEL, Register};
use crate::sample::{Decoder, FifoLayout, Sample};
use crate::{Address, Error, FifoState, Icm20948, Registers};

/// Wait after `DEVICE_RESET`, ms: the datasheet's maximum time until registers can be
/// written after power-up (11 ms typical, 100 ms max); it gives no separate figure for the
/// soft reset.
pub const RESET_DELAY_MS: u32 = 100;
/// Wait after waking the chip, ms: the gyroscope start-up time (35 ms typ), which also
/// covers the accelerometer (30 ms from cold start) and the PLL lock (4 ms).
pub const WAKE_DELAY_MS: u32 = 35;
/// Time-base correction: the output data rate changes by this fraction per LSB of
/// `TIMEBASE_CORRECTION_PLL` (0.079 %).
pub const TIMEBASE_FRACTION_PER_LSB: f32 = 0.00079;

impl<I2C> Icm20948<I2C> {
    /// Wraps the bus; does no I/O. Call [`init`](Self::init) before reading.
    ///
    /// The driver owns the bus handle: to share the bus with the HAT's other sensors, pass
    /// an `embedded-hal-bus` device (e.g. `RefCellDevice`, `MutexDevice`) or a `&mut` bus.
    pub fn new(i2c: I2C, address: Address) -> Self {
        Self {
            i2c,
            address: address.into(),
            bank: None,
            regs: Registers::RESET,
            config: Config::PROJECT_DEFAULT,
            timebase_correction: 0,
            fifo: FifoState::OFF,
            polled_reads: 0,
            max_burst_len: usize::MAX,
        }
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.i2c
    }

    /// The 7-bit address in use.
    pub fn address(&self) -> u8 {
        self.address
    }

    /// The configuration applied by the last successful [`init`](Self::init) (and the
    /// setters since).
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// `TIMEBASE_CORRECTION_PLL` as read during [`init`](Self::init): the part's signed
    /// PLL period error, 0.079 % per LSB (positive: the sample clock runs fast).
    pub fn timebase_correction(&self) -> i8 {
        self.timebase_correction
    }

    /// The configured sample rate, Hz, as the datasheet formula gives it (1125 Hz /
    /// (1 + divider)); the FIFO and data registers update at this rate.
    pub fn nominal_odr_hz(&self) -> f32 {
        self.config.gyro_odr_hz()
    }

    /// The sample rate corrected by `TIMEBASE_CORRECTION_PLL`, Hz: what the sensor's clock
    /// actually produces (±1 % per the datasheet, instead of ±9 % uncorrected).
    pub fn odr_hz(&self) -> f32 {
        self.nominal_odr_hz()
            * (1.0 + TIMEBASE_FRACTION_PER_LSB * f32::from(self.timebase_correction))
    }

    /// The corrected sample period, s: FIFO sample `i` was taken `i` periods after sample
    /// 0, the first one the chip took after [`enable_fifo`](Self::enable_fifo) returned
    /// (within one period of it; see [`Sample::index`]).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / f64::from(self.odr_hz())
    }

    /// A decoder for the FIFO packets of the applied configuration (accel + gyro only if
    /// the configuration uses no FIFO).
    pub fn fifo_decoder(&self) -> Decoder {
        Decoder::new(&self.config, self.config.fifo_layout().unwrap_or_default())
    }

    /// The largest single read the bus is asked for, bytes.
    pub fn max_burst_len(&self) -> usize {
        self.max_burst_len
    }

    /// Limits a single bus read to `len` bytes: FIFO reads are split into several bursts of
    /// whole packets. The default is no limit: the FIFO count is 13 bits, so a burst never
    /// exceeds 8191 bytes, within Linux `I2C_RDWR`'s 8192-byte message limit. Set 32 for
    /// an adapter that only does `SMBus` block reads.
    pub fn set_max_burst_len(&mut self, len: usize) {
        self.max_burst_len = len.max(1);
    }
}

impl<I2C, E> Icm20948<I2C>
where
    I2C: I2c<Error = E>,
{
    /// Selects `bank` unless it is already selected: a sample read in bank 0 then costs one
    /// bus transaction, not three. A failed write leaves the bank unknown, so the next
    /// access selects it again.
    pub(crate) fn select_bank(&mut self, bank: Bank) -> Result<(), Error<E>> {
        if self.bank == Some(bank) {
            return Ok(());
        }
        self.bank = None;
        self.i2c
            .write(self.address, &[REG_BANK_SEL, bank.reg_bank_sel()])?;
        self.bank = Some(bank);
        Ok(())
    }

    pub(crate) fn read_reg(&mut self, reg: Register) -> Result<u8, Error<E>> {
        let mut b = [0];
        self.read_regs(reg, &mut b)?;
        Ok(b[0])
    }

    /// Burst read from `reg` (the address auto-increments, except on `FIFO_R_W`, which pops
    /// one FIFO byte per byte read).
    pub(crate) fn read_regs(&mut self, reg: Register, buf: &mut [u8]) -> Result<(), Error<E>> {
        self.select_bank(reg.bank)?;
        self.i2c.write_read(self.address, &[reg.address], buf)?;
        Ok(())
    }

    pub(crate) fn write_reg(&mut self, reg: Register, value: u8) -> Result<(), Error<E>> {
        self.write_regs(reg, &[value])
    }

    /// Burst write of up to 6 consecutive registers from `reg`.
    pub(crate) fn write_regs(&mut self, reg: Register, values: &[u8]) -> Result<(), Error<E>> {
        self.select_bank(reg.bank)?;
        let mut frame = [0; 7];
        let n = values.len().min(6);
        frame[0] = reg.address;
        frame[1..=n].copy_from_slice(&values[..n]);
        self.i2c.write(self.address, &frame[..=n])?;
        Ok(())
    }

    /// Brings the chip up and applies `config`.
    ///
    /// In order: check `WHO_AM_I` (before touching anything, so another chip at this
    /// address is left alone), soft reset (`PWR_MGMT_1.DEVICE_RESET`) and wait
    /// [`RESET_DELAY_MS`], wake with automatic clock selection and low-power mode off
    /// (`PWR_MGMT_1 = 0x01`; `LP_CONFIG = 0x00`: no duty cycling, the auxiliary master
    /// included) and wait [`WAKE_DELAY_MS`], set up the magnetometer (while the
    /// sample clock still runs at its reset rate of 1.125 kHz, so the auxiliary transfers
    /// finish quickly), write the rates, ranges and filters, read
    /// `TIMEBASE_CORRECTION_PLL`, configure INT1, select the FIFO's snapshot mode, and
    /// wait two sample periods, so the first read is at the new settings.
    /// `ODR_ALIGN_EN` and the INT1 registers are only written when `config` wants them away
    /// from their reset values. The FIFO itself starts with
    /// [`enable_fifo`](Self::enable_fifo). `init` ends in bank 0.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] before any I/O if `config` does not
    /// [`validate`](Config::validate); [`Error::NotFound`] if nothing acknowledges the
    /// address; [`Error::UnexpectedDeviceId`] if the chip is not an
    /// ICM-20948; the magnetometer errors of
    /// [`set_magnetometer_mode`](Self::set_magnetometer_mode); [`Error::I2c`] on a bus
    /// error.
    pub fn init<D: DelayNs>(&mut self, delay: &mut D, config: &Config) -> Result<(), Error<E>> {
        config.validate().map_err(Error::InvalidConfig)?;
        let id = self.read_reg(Register::WHO_AM_I).map_err(|e| match e {
            Error::I2c(error) if crate::fifo::address_nack::<I2C>(&error) => Error::NotFound {
                address: self.address,
                error,
            },
            e => e,
        })?;
        if id != DEVICE_ID {
            return Err(Error::UnexpectedDeviceId(id));
        }

        self.fifo = FifoState::OFF;
        if let Err(e) = self.write_reg(Register::PWR_MGMT_1, BitFlags::DEVICE_RESET) {
            self.bank = None;
            return Err(e);
        }
        // Every register, REG_BANK_SEL included, is back at its reset value.
        self.regs = Registers::RESET;
        self.bank = Some(Bank::B0);
        delay.delay_ms(RESET_DELAY_MS);
        self.write_reg(Register::PWR_MGMT_1, BitFlags::CLKSEL_AUTO)?;
        self.regs.pwr_mgmt_1 = BitFlags::CLKSEL_AUTO;
        // LP_CONFIG resets to 0x40: the auxiliary master duty-cycled. All continuous.
        self.write_reg(Register::LP_CONFIG, 0x00)?;
        self.regs.lp_config = 0x00;
        delay.delay_ms(WAKE_DELAY_MS);

        if config.magnetometer.is_on() {
            self.start_magnetometer(delay, config.magnetometer)?;
        }
        self.config.magnetometer = config.magnetometer;

        if config.odr_align {
            self.write_reg(Register::ODR_ALIGN_EN, BitFlags::ODR_ALIGN)?;
        }
        self.write_reg(Register::GYRO_SMPLRT_DIV, config.gyro_divider)?;
        self.regs.gyro_divider = config.gyro_divider;
        self.write_reg(Register::GYRO_CONFIG_1, config.gyro_config_1())?;
        self.regs.gyro_config_1 = config.gyro_config_1();
        let [div_hi, div_lo] = config.accel_divider.to_be_bytes();
        self.write_regs(Register::ACCEL_SMPLRT_DIV_1, &[div_hi, div_lo])?;
        self.write_reg(Register::ACCEL_CONFIG, config.accel_config())?;
        self.regs.accel_config = config.accel_config();

        self.timebase_correction = self.read_reg(Register::TIMEBASE_CORRECTION_PLL)? as i8;
        self.set_interrupt(&config.interrupt)?;
        if config.fifo.is_some() {
            self.write_reg(Register::FIFO_MODE, BitFlags::FIFO_MODE_SNAPSHOT)?;
        }

        self.config = *config;
        self.polled_reads = 0;
        self.wait_for_new_samples(delay);
        Ok(())
    }

    /// Waits two sample periods at the configured rate, so the data registers hold a
    /// sample taken with the new settings (they change from the next sample on; the one in
    /// the registers was taken before).
    fn wait_for_new_samples<D: DelayNs>(&self, delay: &mut D) {
        delay.delay_us(2 * self.sample_period_us());
    }

    /// The configured sample period, µs, rounded up.
    pub(crate) fn sample_period_us(&self) -> u32 {
        match self.config.gyro_dlpf {
            crate::GyroDlpf::Bypass => 112, // 9 kHz
            _ => (1_000_000 * (1 + u32::from(self.config.gyro_divider))).div_ceil(1125),
        }
    }

    /// After a full-scale change: wait for samples at the new scale and, if the FIFO runs,
    /// empty it of packets at the old one (a new capture starts: indices restart at 0).
    fn after_range_change<D: DelayNs>(&mut self, delay: &mut D) -> Result<(), Error<E>> {
        self.wait_for_new_samples(delay);
        if self.fifo.enabled {
            self.reset_fifo()?;
        }
        Ok(())
    }

    /// Reads one sample: accel, gyro and temperature, and the magnetometer's ST1..ST2 copy
    /// when it is on, in one burst from `ACCEL_XOUT_H` (14 or 23 bytes; one bus
    /// transaction when bank 0 is selected, as it is after `init`).
    ///
    /// This reads whatever the data registers hold; use [`data_ready`](Self::data_ready)
    /// or the INT1 pin to read each sample once, or the FIFO to read every sample.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn read_sample(&mut self) -> Result<Sample, Error<E>> {
        let layout = FifoLayout {
            temperature: true,
            magnetometer: self.config.magnetometer.is_on(),
        };
        let mut buf = [0; 23];
        let buf = &mut buf[..layout.packet_len()];
        self.read_regs(Register::ACCEL_XOUT_H, buf)?;
        let index = self.polled_reads;
        self.polled_reads = self.polled_reads.saturating_add(1);
        Ok(Decoder::new(&self.config, layout)
            .decode(buf, index)
            .unwrap_or_default())
    }

    /// Whether new sensor data has arrived since the last call (`INT_STATUS_1.RAW_DATA_0_RDY_INT`,
    /// cleared by this read).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn data_ready(&mut self) -> Result<bool, Error<E>> {
        Ok(self.read_reg(Register::INT_STATUS_1)? & BitFlags::RAW_DATA_0_RDY != 0)
    }

    /// Changes the accelerometer full scale (the filter is kept), then waits two sample
    /// periods so the next read is at the new scale. A running FIFO is emptied of packets
    /// at the old scale and starts a new capture (indices restart at 0).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error; the cached configuration is then unchanged.
    pub fn set_accel_range<D: DelayNs>(
        &mut self,
        delay: &mut D,
        range: AccelRange,
    ) -> Result<(), Error<E>> {
        let value = Config {
            accel_range: range,
            ..self.config
        }
        .accel_config();
        self.write_reg(Register::ACCEL_CONFIG, value)?;
        self.regs.accel_config = value;
        self.config.accel_range = range;
        self.after_range_change(delay)
    }

    /// Changes the gyroscope full scale (the filter is kept), with the same wait and FIFO
    /// restart as [`set_accel_range`](Self::set_accel_range).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error; the cached configuration is then unchanged.
    pub fn set_gyro_range<D: DelayNs>(
        &mut self,
        delay: &mut D,
        range: GyroRange,
    ) -> Result<(), Error<E>> {
        let value = Config {
            gyro_range: range,
            ..self.config
        }
        .gyro_config_1();
        self.write_reg(Register::GYRO_CONFIG_1, value)?;
        self.regs.gyro_config_1 = value;
        self.config.gyro_range = range;
        self.after_range_change(delay)
    }

    /// Configures INT1 (level, drive, latch) and its sources; writes only the registers
    /// that change.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error; what was written before it stays cached.
    pub fn set_interrupt(&mut self, int: &InterruptConfig) -> Result<(), Error<E>> {
        let pin = int.int_pin_cfg();
        if pin != self.regs.int_pin_cfg {
            self.write_reg(Register::INT_PIN_CFG, pin)?;
            self.regs.int_pin_cfg = pin;
        }
        let en1 = if int.data_ready {
            BitFlags::RAW_DATA_0_RDY
        } else {
            0
        };
        if en1 != self.regs.int_enable_1 {
            self.write_reg(Register::INT_ENABLE_1, en1)?;
            self.regs.int_enable_1 = en1;
        }
        let en2 = if int.fifo_overflow {
            BitFlags::FIFO_OVERFLOW
        } else {
            0
        };
        if en2 != self.regs.int_enable_2 {
            self.write_reg(Register::INT_ENABLE_2, en2)?;
            self.regs.int_enable_2 = en2;
        }
        self.config.interrupt = *int;
        Ok(())
    }
}
