//! The error type and the device address.

use core::fmt;

/// Everything that can go wrong in this crate.
///
/// No variant is ever produced by a panic: whatever bytes the bus returns are decoded into
/// a sample or turned into one of these.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error<E> {
    /// The I2C bus failed (NACK, arbitration loss, ...): the bus implementation's error.
    I2c(E),
    /// `WHO_AM_I` was not `0xEA`, so the chip at this address is not an ICM-20948.
    UnexpectedDeviceId(u8),
    /// The AK09916 did not acknowledge its address on the auxiliary bus.
    MagnetometerNotFound,
    /// The auxiliary I2C master never reported a magnetometer transfer as done within the
    /// polling budget (a silent or stuck auxiliary bus).
    MagnetometerTimeout,
    /// A device answered at the AK09916's address with other ids than `WIA1 = 0x48`,
    /// `WIA2 = 0x09`.
    UnexpectedMagnetometerId {
        /// The company id read (AKM is `0x48`).
        wia1: u8,
        /// The device id read (the AK09916 is `0x09`).
        wia2: u8,
    },
    /// The magnetometer reported a magnetic sensor overflow (ST2.HOFL): that reading is
    /// invalid.
    MagnetometerOverflow,
    /// Nothing acknowledged the device address when [`init`](crate::Icm20948::init) first
    /// talked to the chip (`NoAcknowledge(Address)`): it is absent, unpowered, or at the
    /// other address (its AD0 pin picks `0x68` or `0x69`).
    NotFound {
        /// The 7-bit address tried.
        address: u8,
        /// The bus implementation's error.
        error: E,
    },
    /// The configuration or an argument cannot be applied.
    InvalidConfig(ConfigError),
}

impl<E> From<E> for Error<E> {
    fn from(error: E) -> Self {
        Error::I2c(error)
    }
}

impl<E: fmt::Debug> fmt::Display for Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::I2c(e) => write!(f, "I2C bus error talking to the ICM-20948: {e:?}"),
            Error::UnexpectedDeviceId(id) => write!(
                f,
                "WHO_AM_I (bank 0, register 0x00) read 0x{id:02X}, expected 0xEA: the chip at this \
                 address is not an ICM-20948 (a Sense HAT (C), for one, carries a different IMU)"
            ),
            Error::MagnetometerNotFound => f.write_str(
                "the AK09916 magnetometer did not acknowledge address 0x0C on the ICM-20948's auxiliary bus",
            ),
            Error::MagnetometerTimeout => f.write_str(
                "the ICM-20948's auxiliary I2C master did not finish a magnetometer transfer in time \
                 (I2C_MST_STATUS.I2C_SLV4_DONE never set)",
            ),
            Error::UnexpectedMagnetometerId { wia1, wia2 } => write!(
                f,
                "magnetometer ids WIA1 = 0x{wia1:02X}, WIA2 = 0x{wia2:02X}; expected 0x48, 0x09 (AK09916)"
            ),
            Error::MagnetometerOverflow => {
                f.write_str("magnetometer overflow (AK09916 ST2.HOFL): the reading is invalid")
            }
            Error::NotFound { address, error } => {
                write!(f, "nothing acknowledged I2C address 0x{address:02X} ({error:?}): ")?;
                match *address {
                    0x68 => f.write_str("if the ICM-20948's AD0 pin is high, it is at 0x69 (Address::Alternative)"),
                    0x69 => f.write_str("the ICM-20948 is at 0x68 (Address::Default) if its AD0 pin is low, as on the Sense HAT (B)"),
                    _ => f.write_str("the ICM-20948 answers at 0x68 (Address::Default) or 0x69 (Address::Alternative)"),
                }
            }
            Error::InvalidConfig(e) => write!(f, "invalid ICM-20948 configuration: {e}"),
        }
    }
}

impl<E: fmt::Debug> core::error::Error for Error<E> {}

/// Samples the FIFO lost, as an error: from [`FifoRead::check`](crate::FifoRead::check).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SamplesLost {
    /// How many (an estimate; see [`FifoRead::lost_samples`](crate::FifoRead::lost_samples)).
    pub lost_samples: u32,
    /// `false`: the FIFO overflowed, and the samples after the read's packets were lost;
    /// `true`: a read failed part-way, the FIFO was reset, and the samples before the
    /// read's `first_index` were lost.
    pub resynchronised: bool,
}

impl fmt::Display for SamplesLost {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.lost_samples;
        match (self.resynchronised, n) {
            (true, 0) => f.write_str(
                "a FIFO read failed part-way, so the ICM-20948 FIFO was reset: samples lost \
                 (how many is unknown without the time since the previous read)",
            ),
            (true, _) => write!(
                f,
                "a FIFO read failed part-way, so the ICM-20948 FIFO was reset: about {n} samples lost"
            ),
            (false, _) => write!(
                f,
                "the ICM-20948 FIFO overflowed: about {n} samples lost after the packets read"
            ),
        }
    }
}

impl core::error::Error for SamplesLost {}

/// Why a configuration (or an argument) was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ConfigError {
    /// `accel_divider` is a 12-bit field (0..=4095); the value given.
    AccelDividerOutOfRange(u16),
    /// Accel and gyro both go into the FIFO but at different output data rates, so the
    /// packets would not have a fixed layout. The two rates in Hz.
    FifoRatesDiffer {
        /// Accelerometer output data rate, Hz.
        accel_odr_hz: f32,
        /// Gyroscope output data rate, Hz.
        gyro_odr_hz: f32,
    },
    /// The FIFO is to carry magnetometer bytes, but the magnetometer is off.
    FifoMagnetometerWhileOff,
    /// A magnetometer reading was asked for, but the magnetometer is off.
    MagnetometerOff,
    /// A FIFO read was asked for, but the FIFO was not enabled with
    /// [`enable_fifo`](crate::Icm20948::enable_fifo).
    FifoDisabled,
    /// The caller's buffer cannot hold even one FIFO packet; the packet length in bytes.
    BufferTooSmall(usize),
    /// The maximum burst length cannot hold one FIFO packet; the packet length in bytes.
    BurstTooShort(usize),
    /// An offset does not fit its register (gyro: 16 bits; accel: 15 bits).
    OffsetOutOfRange,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::AccelDividerOutOfRange(d) => {
                write!(
                    f,
                    "accel_divider {d} does not fit ACCEL_SMPLRT_DIV (0..=4095)"
                )
            }
            ConfigError::FifoRatesDiffer {
                accel_odr_hz,
                gyro_odr_hz,
            } => write!(
                f,
                "accel ({accel_odr_hz} Hz) and gyro ({gyro_odr_hz} Hz) go into the FIFO at different rates"
            ),
            ConfigError::FifoMagnetometerWhileOff => {
                f.write_str("the FIFO is to carry magnetometer data but the magnetometer is off")
            }
            ConfigError::MagnetometerOff => f.write_str("the magnetometer is off"),
            ConfigError::FifoDisabled => f.write_str("the FIFO is not enabled"),
            ConfigError::BufferTooSmall(n) => {
                write!(f, "the buffer cannot hold one {n}-byte FIFO packet")
            }
            ConfigError::BurstTooShort(n) => {
                write!(
                    f,
                    "the maximum burst length cannot hold one {n}-byte FIFO packet"
                )
            }
            ConfigError::OffsetOutOfRange => f.write_str("offset does not fit its register"),
        }
    }
}

/// The ICM-20948's 7-bit I2C address, set by its AD0 pin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Address {
    /// `0x68` (AD0 low), as on the Sense HAT (B).
    #[default]
    Default,
    /// `0x69` (AD0 high).
    Alternative,
    /// Any other address, e.g. behind an address translator.
    Custom(u8),
}

impl From<Address> for u8 {
    fn from(address: Address) -> u8 {
        match address {
            Address::Default => 0x68,
            Address::Alternative => 0x69,
            Address::Custom(a) => a,
        }
    }
}
