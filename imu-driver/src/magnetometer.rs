//! The AK09916 behind the ICM-20948's auxiliary I2C master.
//!
//! Set-up goes through slave 4 (single-byte transfers, polled until `I2C_SLV4_DONE`, with a
//! bounded budget); readings come from slave 0, which copies the 9 bytes ST1..ST2 into
//! `EXT_SLV_SENS_DATA_00..08` at every sample, so [`read_sample`](crate::Icm20948::read_sample)
//! and the FIFO carry the latest field at no extra bus cost. Reading through ST2 also ends
//! each AK09916 read, as its continuous modes require.

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;

use crate::config::{Config, MagMode};
use crate::register_address::{BitFlags, MagBits, MagRegister, Register};
use crate::sample::MagSample;
use crate::types::ConfigError;
use crate::{Error, Icm20948};

/// Pause between two polls of `I2C_MST_STATUS`, µs.
pub const AUX_POLL_INTERVAL_US: u32 = 1000;
/// The AK09916 needs this long in power-down before another mode is set, µs
/// **[AK09916 datasheet, not in the ICM-20948's]**.
const MAG_POWER_DOWN_US: u32 = 100;

impl<I2C, E> Icm20948<I2C>
where
    I2C: I2c<Error = E>,
{
    /// Sets the magnetometer mode; [`MagMode::Off`] powers the AK09916 down and stops the
    /// slave-0 copy. Going from off to on probes the AK09916 as `init` does.
    ///
    /// # Errors
    /// [`Error::MagnetometerNotFound`] if the AK09916 does not acknowledge,
    /// [`Error::MagnetometerTimeout`] if the auxiliary master never finishes a transfer,
    /// [`Error::UnexpectedMagnetometerId`] if another device answers,
    /// [`Error::InvalidConfig`] if the FIFO carries magnetometer bytes and `mode` is off,
    /// [`Error::I2c`] on a bus error.
    pub fn set_magnetometer_mode<D: DelayNs>(
        &mut self,
        delay: &mut D,
        mode: MagMode,
    ) -> Result<(), Error<E>> {
        Config {
            magnetometer: mode,
            ..self.config
        }
        .validate()
        .map_err(Error::InvalidConfig)?;
        match (self.config.magnetometer.is_on(), mode.is_on()) {
            (false, false) => {}
            (false, true) => self.start_magnetometer(delay, mode)?,
            (true, _) => {
                self.mag_write(delay, MagRegister::CNTL2, MagMode::Off.cntl2())?;
                if mode.is_on() {
                    delay.delay_us(MAG_POWER_DOWN_US);
                    self.mag_write(delay, MagRegister::CNTL2, mode.cntl2())?;
                } else {
                    self.write_reg(Register::I2C_SLV0_CTRL, 0)?;
                    let user_ctrl = self.regs.user_ctrl & !BitFlags::I2C_MST_EN;
                    self.write_reg(Register::USER_CTRL, user_ctrl)?;
                    self.regs.user_ctrl = user_ctrl;
                }
            }
        }
        self.config.magnetometer = mode;
        Ok(())
    }

    /// Reads the magnetometer copy alone (`EXT_SLV_SENS_DATA_00..08`).
    ///
    /// # Errors
    /// [`Error::MagnetometerOverflow`] when ST2.HOFL says the reading is invalid,
    /// [`Error::InvalidConfig`] when the magnetometer is off, [`Error::I2c`] on a bus error.
    pub fn read_magnetometer(&mut self) -> Result<MagSample, Error<E>> {
        if !self.config.magnetometer.is_on() {
            return Err(Error::InvalidConfig(ConfigError::MagnetometerOff));
        }
        let mut b = [0; 9];
        self.read_regs(Register::EXT_SLV_SENS_DATA_00, &mut b)?;
        let mag = MagSample::from_bytes(&b);
        if mag.overflow {
            return Err(Error::MagnetometerOverflow);
        }
        Ok(mag)
    }

    /// Enables the auxiliary master, checks the AK09916's ids, sets `mode` and starts the
    /// slave-0 copy of ST1..ST2.
    pub(crate) fn start_magnetometer<D: DelayNs>(
        &mut self,
        delay: &mut D,
        mode: MagMode,
    ) -> Result<(), Error<E>> {
        let user_ctrl = self.regs.user_ctrl | BitFlags::I2C_MST_EN;
        self.write_reg(Register::USER_CTRL, user_ctrl)?;
        self.regs.user_ctrl = user_ctrl;
        self.write_reg(Register::I2C_MST_CTRL, BitFlags::I2C_MST_CLK_345_6_KHZ)?;

        let wia1 = self.mag_read(delay, MagRegister::WIA1)?;
        let wia2 = self.mag_read(delay, MagRegister::WIA2)?;
        if (wia1, wia2) != (MagBits::WIA1_VALUE, MagBits::WIA2_VALUE) {
            return Err(Error::UnexpectedMagnetometerId { wia1, wia2 });
        }
        // A previous program may have left it measuring: power down before a new mode.
        self.mag_write(delay, MagRegister::CNTL2, MagMode::Off.cntl2())?;
        delay.delay_us(MAG_POWER_DOWN_US);
        self.mag_write(delay, MagRegister::CNTL2, mode.cntl2())?;

        self.write_regs(
            Register::I2C_SLV0_ADDR,
            &[
                BitFlags::I2C_SLV_RNW | MagBits::ADDRESS,
                MagRegister::ST1,
                BitFlags::I2C_SLV_EN | MagBits::READ_LEN,
            ],
        )
    }

    /// Writes one AK09916 register through slave 4.
    fn mag_write<D: DelayNs>(&mut self, delay: &mut D, reg: u8, value: u8) -> Result<(), Error<E>> {
        // DO first: setting EN starts the transfer.
        self.write_reg(Register::I2C_SLV4_DO, value)?;
        self.write_regs(
            Register::I2C_SLV4_ADDR,
            &[MagBits::ADDRESS, reg, BitFlags::I2C_SLV_EN],
        )?;
        self.aux_wait(delay)
    }

    /// Reads one AK09916 register through slave 4.
    fn mag_read<D: DelayNs>(&mut self, delay: &mut D, reg: u8) -> Result<u8, Error<E>> {
        self.write_regs(
            Register::I2C_SLV4_ADDR,
            &[
                BitFlags::I2C_SLV_RNW | MagBits::ADDRESS,
                reg,
                BitFlags::I2C_SLV_EN,
            ],
        )?;
        self.aux_wait(delay)?;
        self.read_reg(Register::I2C_SLV4_DI)
    }

    /// How many polls [`aux_wait`](Self::aux_wait) makes: the auxiliary master runs one
    /// transfer per sample period, so wait three periods at the current rate plus 5 ms.
    pub(crate) fn aux_poll_budget(&self) -> u32 {
        let fchoice = self.regs.gyro_config_1 & 1;
        let period_us = if fchoice == 0 {
            112 // 9 kHz
        } else {
            (1_000_000 * (1 + u32::from(self.regs.gyro_divider))).div_ceil(1125)
        };
        (5_000 + 3 * period_us).div_ceil(AUX_POLL_INTERVAL_US)
    }

    /// Polls `I2C_MST_STATUS` until slave 4 is done, a bounded number of times.
    fn aux_wait<D: DelayNs>(&mut self, delay: &mut D) -> Result<(), Error<E>> {
        for _ in 0..self.aux_poll_budget() {
            let status = self.read_reg(Register::I2C_MST_STATUS)?;
            if status & BitFlags::I2C_SLV4_NACK != 0 {
                return Err(Error::MagnetometerNotFound);
            }
            if status & BitFlags::I2C_SLV4_DONE != 0 {
                return Ok(());
            }
            delay.delay_us(AUX_POLL_INTERVAL_US);
        }
        Err(Error::MagnetometerTimeout)
    }
}
