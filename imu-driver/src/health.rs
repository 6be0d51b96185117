//! Is the chip still running as configured? A brown-out or a glitch on the supply resets the
//! ICM-20948 to its power-on state (asleep, FIFO off), after which it answers every read
//! with zeros and an empty FIFO: without a check, a reader would wait for samples forever.

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;

use crate::register_address::{BitFlags, DEVICE_ID, Register};
use crate::{Error, Icm20948};

/// What [`Icm20948::health`] read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Health {
    /// `WHO_AM_I` (`0xEA` for an ICM-20948).
    pub who_am_i: u8,
    /// `PWR_MGMT_1`, `LP_CONFIG` and the FIFO and auxiliary-master enables of `USER_CTRL`
    /// read back as the driver last wrote them. False after a reset: `PWR_MGMT_1` is back at
    /// 0x41 (asleep) and `USER_CTRL` at 0.
    pub configured: bool,
    /// `I2C_MST_STATUS.I2C_SLV0_NACK`: a slave-0 copy of the magnetometer was not
    /// acknowledged since the previous check (or the previous magnetometer set-up), so the
    /// field in `EXT_SLV_SENS_DATA` is stale. Always false with the magnetometer off.
    pub mag_nack: bool,
}

impl Health {
    /// The chip is an ICM-20948 configured as the driver left it.
    #[must_use]
    pub fn is_ok(&self) -> bool {
        self.who_am_i == DEVICE_ID && self.configured
    }
}

impl<I2C, E> Icm20948<I2C>
where
    I2C: I2c<Error = E>,
{
    /// Reads back what shows whether the chip still runs as configured: `WHO_AM_I` through
    /// `PWR_MGMT_1` in one burst (bank 0, 7 bytes), and `I2C_MST_STATUS` when the
    /// magnetometer is on (which clears its NACK bits). Two transactions at most, no bank
    /// switch after [`init`](Self::init); cheap enough to call several times a second.
    ///
    /// After a failed check, [`init`](Self::init) and [`enable_fifo`](Self::enable_fifo)
    /// bring the chip back.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error (a chip in the middle of a reset does not acknowledge).
    pub fn health(&mut self) -> Result<Health, Error<E>> {
        // WHO_AM_I (0x00), two reserved, USER_CTRL (0x03), reserved, LP_CONFIG (0x05),
        // PWR_MGMT_1 (0x06).
        let mut b = [0; 7];
        self.read_regs(Register::WHO_AM_I, &mut b)?;
        let enables = BitFlags::FIFO_EN | BitFlags::I2C_MST_EN;
        let user_ctrl = b[usize::from(Register::USER_CTRL.address)];
        let lp_config = b[usize::from(Register::LP_CONFIG.address)];
        // DEVICE_RESET (bit 7) clears itself.
        let pwr_mgmt_1 = b[usize::from(Register::PWR_MGMT_1.address)] & !BitFlags::DEVICE_RESET;
        let configured = user_ctrl & enables == self.regs.user_ctrl & enables
            && lp_config == self.regs.lp_config
            && pwr_mgmt_1 == self.regs.pwr_mgmt_1;
        let mag_nack = self.config.magnetometer.is_on()
            && self.read_reg(Register::I2C_MST_STATUS)? & BitFlags::I2C_SLV0_NACK != 0;
        Ok(Health {
            who_am_i: b[0],
            configured,
            mag_nack,
        })
    }

    /// Sets the magnetometer up again as [`init`](Self::init) did (ids checked, mode set,
    /// slave-0 copy started), e.g. after [`Health::mag_nack`] showed it had stopped
    /// answering and it answers again: an AK09916 that lost power comes back powered down.
    /// Does nothing with the magnetometer off.
    ///
    /// # Errors
    /// As [`set_magnetometer_mode`](Self::set_magnetometer_mode) when it starts the
    /// magnetometer ([`Error::MagnetometerNotFound`] while it is still away).
    pub fn restart_magnetometer<D: DelayNs>(&mut self, delay: &mut D) -> Result<(), Error<E>> {
        let mode = self.config.magnetometer;
        if !mode.is_on() {
            return Ok(());
        }
        self.start_magnetometer(delay, mode)
    }
}
