//! The typed sensor configuration, its presets, and the rates and scale factors it implies.

use crate::types::ConfigError;

/// Standard gravity, m/s², used to turn g into m/s² (its own copy: the driver depends on
/// neither fusion-core nor host-sim).
pub const STANDARD_GRAVITY_MPS2: f32 = 9.80665;
/// The internal sample clock the dividers divide, Hz (DS-000189 Table 16 and 18).
pub const BASE_ODR_HZ: f32 = 1125.0;
/// Magnetometer sensitivity, µT per count (AK09916).
pub const MAG_UT_PER_LSB: f32 = 0.15;
/// Die temperature sensitivity, counts per °C (`T = raw / 333.87 + 21 °C`, DS-000189 §9).
pub const TEMP_LSB_PER_C: f32 = 333.87;
/// Die temperature at a raw reading of 0, °C.
pub const TEMP_OFFSET_C: f32 = 21.0;

/// Accelerometer full-scale range (`ACCEL_CONFIG.ACCEL_FS_SEL`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum AccelRange {
    /// ±2 g, 16384 LSB/g.
    G2,
    /// ±4 g, 8192 LSB/g.
    #[default]
    G4,
    /// ±8 g, 4096 LSB/g.
    G8,
    /// ±16 g, 2048 LSB/g.
    G16,
}

impl AccelRange {
    /// Every range, smallest first.
    pub const ALL: [Self; 4] = [Self::G2, Self::G4, Self::G8, Self::G16];

    pub(crate) const fn fs_sel(self) -> u8 {
        match self {
            Self::G2 => 0,
            Self::G4 => 1,
            Self::G8 => 2,
            Self::G16 => 3,
        }
    }

    /// Sensitivity, LSB per g (DS-000189 Table 2).
    #[must_use]
    pub const fn lsb_per_g(self) -> f32 {
        match self {
            Self::G2 => 16384.0,
            Self::G4 => 8192.0,
            Self::G8 => 4096.0,
            Self::G16 => 2048.0,
        }
    }

    /// Scale factor, m/s² per LSB.
    #[must_use]
    pub fn mps2_per_lsb(self) -> f32 {
        STANDARD_GRAVITY_MPS2 / self.lsb_per_g()
    }

    /// Full scale, g.
    #[must_use]
    pub const fn full_scale_g(self) -> f32 {
        match self {
            Self::G2 => 2.0,
            Self::G4 => 4.0,
            Self::G8 => 8.0,
            Self::G16 => 16.0,
        }
    }
}

/// Gyroscope full-scale range (`GYRO_CONFIG_1.GYRO_FS_SEL`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GyroRange {
    /// ±250 °/s, 131 LSB/(°/s).
    Dps250,
    /// ±500 °/s, 65.5 LSB/(°/s).
    #[default]
    Dps500,
    /// ±1000 °/s, 32.8 LSB/(°/s).
    Dps1000,
    /// ±2000 °/s, 16.4 LSB/(°/s).
    Dps2000,
}

impl GyroRange {
    /// Every range, smallest first.
    pub const ALL: [Self; 4] = [Self::Dps250, Self::Dps500, Self::Dps1000, Self::Dps2000];

    pub(crate) const fn fs_sel(self) -> u8 {
        match self {
            Self::Dps250 => 0,
            Self::Dps500 => 1,
            Self::Dps1000 => 2,
            Self::Dps2000 => 3,
        }
    }

    /// Sensitivity, LSB per °/s (DS-000189 Table 1).
    #[must_use]
    pub const fn lsb_per_dps(self) -> f32 {
        match self {
            Self::Dps250 => 131.0,
            Self::Dps500 => 65.5,
            Self::Dps1000 => 32.8,
            Self::Dps2000 => 16.4,
        }
    }

    /// Scale factor, rad/s per LSB.
    #[must_use]
    pub fn rad_s_per_lsb(self) -> f32 {
        (core::f32::consts::PI / 180.0) / self.lsb_per_dps()
    }

    /// Full scale, °/s.
    #[must_use]
    pub const fn full_scale_dps(self) -> f32 {
        match self {
            Self::Dps250 => 250.0,
            Self::Dps500 => 500.0,
            Self::Dps1000 => 1000.0,
            Self::Dps2000 => 2000.0,
        }
    }
}

/// Accelerometer low-pass filter (`ACCEL_CONFIG.ACCEL_FCHOICE` and `ACCEL_DLPFCFG`),
/// named by its 3 dB bandwidth (DS-000189 Table 18).
///
/// `ACCEL_DLPFCFG` 0 and 1 are the same 246 Hz filter; [`Hz246`](Self::Hz246) uses 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum AccelDlpf {
    /// Filter bypassed (FCHOICE = 0): 1209 Hz bandwidth, fixed 4.5 kHz output rate, the
    /// divider is ignored.
    Bypass,
    /// DLPFCFG 1: 246.0 Hz.
    Hz246,
    /// DLPFCFG 2: 111.4 Hz.
    Hz111,
    /// DLPFCFG 3: 50.4 Hz (the project default).
    #[default]
    Hz50,
    /// DLPFCFG 4: 23.9 Hz.
    Hz24,
    /// DLPFCFG 5: 11.5 Hz.
    Hz11_5,
    /// DLPFCFG 6: 5.7 Hz.
    Hz5_7,
    /// DLPFCFG 7: 473 Hz.
    Hz473,
}

impl AccelDlpf {
    /// `(FCHOICE, DLPFCFG)`.
    pub(crate) const fn bits(self) -> (u8, u8) {
        match self {
            Self::Bypass => (0, 0),
            Self::Hz246 => (1, 1),
            Self::Hz111 => (1, 2),
            Self::Hz50 => (1, 3),
            Self::Hz24 => (1, 4),
            Self::Hz11_5 => (1, 5),
            Self::Hz5_7 => (1, 6),
            Self::Hz473 => (1, 7),
        }
    }

    /// 3 dB bandwidth, Hz.
    #[must_use]
    pub const fn bandwidth_hz(self) -> f32 {
        match self {
            Self::Bypass => 1209.0,
            Self::Hz246 => 246.0,
            Self::Hz111 => 111.4,
            Self::Hz50 => 50.4,
            Self::Hz24 => 23.9,
            Self::Hz11_5 => 11.5,
            Self::Hz5_7 => 5.7,
            Self::Hz473 => 473.0,
        }
    }

    /// Noise bandwidth, Hz (what white noise density is integrated over).
    #[must_use]
    pub const fn noise_bandwidth_hz(self) -> f32 {
        match self {
            Self::Bypass => 1248.0,
            Self::Hz246 => 265.0,
            Self::Hz111 => 136.0,
            Self::Hz50 => 68.8,
            Self::Hz24 => 34.4,
            Self::Hz11_5 => 17.0,
            Self::Hz5_7 => 8.3,
            Self::Hz473 => 499.0,
        }
    }
}

/// Gyroscope low-pass filter (`GYRO_CONFIG_1.GYRO_FCHOICE` and `GYRO_DLPFCFG`), named by
/// its 3 dB bandwidth (DS-000189 Table 16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GyroDlpf {
    /// Filter bypassed (FCHOICE = 0): 12106 Hz bandwidth, fixed 9 kHz output rate, the
    /// divider is ignored.
    Bypass,
    /// DLPFCFG 0: 196.6 Hz.
    Hz197,
    /// DLPFCFG 1: 151.8 Hz.
    Hz152,
    /// DLPFCFG 2: 119.5 Hz.
    Hz120,
    /// DLPFCFG 3: 51.2 Hz (the project default).
    #[default]
    Hz51,
    /// DLPFCFG 4: 23.9 Hz.
    Hz24,
    /// DLPFCFG 5: 11.6 Hz.
    Hz11_6,
    /// DLPFCFG 6: 5.7 Hz.
    Hz5_7,
    /// DLPFCFG 7: 361.4 Hz.
    Hz361,
}

impl GyroDlpf {
    /// `(FCHOICE, DLPFCFG)`.
    pub(crate) const fn bits(self) -> (u8, u8) {
        match self {
            Self::Bypass => (0, 0),
            Self::Hz197 => (1, 0),
            Self::Hz152 => (1, 1),
            Self::Hz120 => (1, 2),
            Self::Hz51 => (1, 3),
            Self::Hz24 => (1, 4),
            Self::Hz11_6 => (1, 5),
            Self::Hz5_7 => (1, 6),
            Self::Hz361 => (1, 7),
        }
    }

    /// 3 dB bandwidth, Hz.
    #[must_use]
    pub const fn bandwidth_hz(self) -> f32 {
        match self {
            Self::Bypass => 12106.0,
            Self::Hz197 => 196.6,
            Self::Hz152 => 151.8,
            Self::Hz120 => 119.5,
            Self::Hz51 => 51.2,
            Self::Hz24 => 23.9,
            Self::Hz11_6 => 11.6,
            Self::Hz5_7 => 5.7,
            Self::Hz361 => 361.4,
        }
    }

    /// Noise bandwidth, Hz.
    #[must_use]
    pub const fn noise_bandwidth_hz(self) -> f32 {
        match self {
            Self::Bypass => 12316.0,
            Self::Hz197 => 229.8,
            Self::Hz152 => 187.6,
            Self::Hz120 => 154.3,
            Self::Hz51 => 73.3,
            Self::Hz24 => 35.9,
            Self::Hz11_6 => 17.8,
            Self::Hz5_7 => 8.9,
            Self::Hz361 => 376.5,
        }
    }
}

/// AK09916 operating mode (`CNTL2.MODE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MagMode {
    /// Magnetometer not used: the auxiliary I2C master stays off and the AK09916 is not
    /// probed.
    Off,
    /// Continuous mode 1, 10 Hz.
    Continuous10Hz,
    /// Continuous mode 2, 20 Hz.
    Continuous20Hz,
    /// Continuous mode 3, 50 Hz.
    Continuous50Hz,
    /// Continuous mode 4, 100 Hz (the project default).
    #[default]
    Continuous100Hz,
}

impl MagMode {
    /// The `CNTL2` code (0 = power-down).
    pub(crate) const fn cntl2(self) -> u8 {
        match self {
            Self::Off => 0x00,
            Self::Continuous10Hz => 0x02,
            Self::Continuous20Hz => 0x04,
            Self::Continuous50Hz => 0x06,
            Self::Continuous100Hz => 0x08,
        }
    }

    /// Output data rate, Hz (0 when off).
    #[must_use]
    pub const fn odr_hz(self) -> f32 {
        match self {
            Self::Off => 0.0,
            Self::Continuous10Hz => 10.0,
            Self::Continuous20Hz => 20.0,
            Self::Continuous50Hz => 50.0,
            Self::Continuous100Hz => 100.0,
        }
    }

    /// Whether the magnetometer is read at all.
    #[must_use]
    pub const fn is_on(self) -> bool {
        !matches!(self, Self::Off)
    }
}

/// What goes into the FIFO besides accelerometer and gyroscope (which always do).
///
/// Packets follow the project's layout assumption (the datasheet does not document it):
/// sensors in register-address order, accel X/Y/Z (6 bytes, big-endian), gyro X/Y/Z (6),
/// temperature (2) if enabled, then the magnetometer's 9 bytes ST1..ST2 (copied by SLV0)
/// if enabled. See [`FifoLayout`](crate::FifoLayout).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FifoContents {
    /// Die temperature (`TEMP_FIFO_EN`), +2 bytes per packet.
    pub temperature: bool,
    /// The magnetometer bytes (`SLV_0_FIFO_EN`), +9 bytes per packet.
    pub magnetometer: bool,
}

/// The INT1 pin and which events drive it (`INT_PIN_CFG`, `INT_ENABLE_1`, `INT_ENABLE_2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[expect(
    clippy::struct_excessive_bools,
    reason = "each flag is one bit of INT_PIN_CFG or INT_ENABLE_x"
)]
pub struct InterruptConfig {
    /// Active low (`INT1_ACTL`); default active high.
    pub active_low: bool,
    /// Open drain (`INT1_OPEN`); default push-pull.
    pub open_drain: bool,
    /// Held until the status is read (`INT1_LATCH_EN`); default a 50 µs pulse.
    pub latch: bool,
    /// Any register read clears the latched `INT_STATUS` (`INT_ANYRD_2CLEAR`).
    pub clear_on_any_read: bool,
    /// Raw data ready drives INT1 (`RAW_DATA_0_RDY_EN`).
    pub data_ready: bool,
    /// FIFO overflow drives INT1 (`FIFO_OVERFLOW_EN`).
    pub fifo_overflow: bool,
}

impl InterruptConfig {
    pub(crate) const fn int_pin_cfg(self) -> u8 {
        use crate::register_address::BitFlags as B;
        let mut v = 0;
        if self.active_low {
            v |= B::INT1_ACTL;
        }
        if self.open_drain {
            v |= B::INT1_OPEN;
        }
        if self.latch {
            v |= B::INT1_LATCH_EN;
        }
        if self.clear_on_any_read {
            v |= B::INT_ANYRD_2CLEAR;
        }
        v
    }
}

/// Everything [`init`](crate::Icm20948::init) configures.
///
/// `Config::default()` is the project default ([`Config::PROJECT_DEFAULT`]); the lab's
/// vendor Python settings are [`Config::LAB_VENDOR`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Accelerometer full scale.
    pub accel_range: AccelRange,
    /// Accelerometer low-pass filter.
    pub accel_dlpf: AccelDlpf,
    /// `ACCEL_SMPLRT_DIV` (12 bits, 0..=4095): accel ODR = 1125 Hz / (1 + divider).
    pub accel_divider: u16,
    /// Gyroscope full scale.
    pub gyro_range: GyroRange,
    /// Gyroscope low-pass filter.
    pub gyro_dlpf: GyroDlpf,
    /// `GYRO_SMPLRT_DIV`: gyro ODR = 1125 Hz / (1 + divider).
    pub gyro_divider: u8,
    /// Align the accel, gyro and auxiliary-master output start times (`ODR_ALIGN_EN`).
    pub odr_align: bool,
    /// Magnetometer mode; when on, SLV0 copies ST1..ST2 into `EXT_SLV_SENS_DATA` every
    /// sample, so every read carries the latest field.
    pub magnetometer: MagMode,
    /// FIFO contents, or `None` to leave the FIFO unused.
    pub fifo: Option<FifoContents>,
    /// INT1 pin.
    pub interrupt: InterruptConfig,
}

impl Config {
    /// The project default (shared contract 1): ±4 g, ±500 °/s, both filters on with
    /// DLPFCFG 3 (≈ 50 Hz), dividers 4 (225 Hz), FIFO with accel + gyro (12-byte packets),
    /// magnetometer continuous at 100 Hz read through SLV0, INT1 unused.
    pub const PROJECT_DEFAULT: Self = Self {
        accel_range: AccelRange::G4,
        accel_dlpf: AccelDlpf::Hz50,
        accel_divider: 4,
        gyro_range: GyroRange::Dps500,
        gyro_dlpf: GyroDlpf::Hz51,
        gyro_divider: 4,
        odr_align: true,
        magnetometer: MagMode::Continuous100Hz,
        fifo: Some(FifoContents {
            temperature: false,
            magnetometer: false,
        }),
        interrupt: InterruptConfig {
            active_low: false,
            open_drain: false,
            latch: false,
            clear_on_any_read: false,
            data_ready: false,
            fifo_overflow: false,
        },
    };

    /// The lab's vendor Python driver settings (Waveshare): ±2 g, ±1000 °/s, dividers 7
    /// (140.6 Hz), DLPFCFG 6 (≈ 5.7 Hz) on both; the rest as [`PROJECT_DEFAULT`](Self::PROJECT_DEFAULT).
    pub const LAB_VENDOR: Self = Self {
        accel_range: AccelRange::G2,
        accel_dlpf: AccelDlpf::Hz5_7,
        accel_divider: 7,
        gyro_range: GyroRange::Dps1000,
        gyro_dlpf: GyroDlpf::Hz5_7,
        gyro_divider: 7,
        ..Self::PROJECT_DEFAULT
    };

    /// Accelerometer output data rate, Hz (nominal, before the time-base correction).
    #[must_use]
    pub fn accel_odr_hz(&self) -> f32 {
        match self.accel_dlpf {
            AccelDlpf::Bypass => 4500.0,
            _ => BASE_ODR_HZ / (1.0 + f32::from(self.accel_divider)),
        }
    }

    /// Gyroscope output data rate, Hz (nominal). With the gyro on, this is also the rate at
    /// which the sample sequencer fills the data registers, the FIFO and the auxiliary
    /// master's reads.
    #[must_use]
    pub fn gyro_odr_hz(&self) -> f32 {
        match self.gyro_dlpf {
            GyroDlpf::Bypass => 9000.0,
            _ => BASE_ODR_HZ / (1.0 + f32::from(self.gyro_divider)),
        }
    }

    /// The FIFO packet layout this configuration produces, if the FIFO is used.
    #[must_use]
    pub fn fifo_layout(&self) -> Option<crate::FifoLayout> {
        self.fifo.map(|f| crate::FifoLayout {
            temperature: f.temperature,
            magnetometer: f.magnetometer,
        })
    }

    /// Checks that the configuration can be applied.
    ///
    /// # Errors
    /// The first problem found, as a [`ConfigError`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.accel_divider > 0x0FFF {
            return Err(ConfigError::AccelDividerOutOfRange(self.accel_divider));
        }
        if let Some(fifo) = self.fifo {
            let (accel_odr_hz, gyro_odr_hz) = (self.accel_odr_hz(), self.gyro_odr_hz());
            if accel_odr_hz != gyro_odr_hz {
                return Err(ConfigError::FifoRatesDiffer {
                    accel_odr_hz,
                    gyro_odr_hz,
                });
            }
            if fifo.magnetometer && !self.magnetometer.is_on() {
                return Err(ConfigError::FifoMagnetometerWhileOff);
            }
        }
        Ok(())
    }

    pub(crate) const fn gyro_config_1(&self) -> u8 {
        let (fchoice, dlpfcfg) = self.gyro_dlpf.bits();
        (dlpfcfg << 3) | (self.gyro_range.fs_sel() << 1) | fchoice
    }

    pub(crate) const fn accel_config(&self) -> u8 {
        let (fchoice, dlpfcfg) = self.accel_dlpf.bits();
        (dlpfcfg << 3) | (self.accel_range.fs_sel() << 1) | fchoice
    }
}

impl Default for Config {
    /// [`Config::PROJECT_DEFAULT`].
    fn default() -> Self {
        Self::PROJECT_DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_default_rates_and_registers() {
        let c = Config::default();
        assert_eq!(c.accel_odr_hz(), 225.0);
        assert_eq!(c.gyro_odr_hz(), 225.0);
        // DLPFCFG 3, FS_SEL 1, FCHOICE 1.
        assert_eq!(c.gyro_config_1(), 0b0001_1011);
        assert_eq!(c.accel_config(), 0b0001_1011);
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn lab_vendor_preset() {
        let c = Config::LAB_VENDOR;
        assert_eq!(c.gyro_odr_hz(), 140.625);
        // DLPFCFG 6, FS_SEL 2 (±1000 dps), FCHOICE 1.
        assert_eq!(c.gyro_config_1(), 0b0011_0101);
        // DLPFCFG 6, FS_SEL 0 (±2 g), FCHOICE 1.
        assert_eq!(c.accel_config(), 0b0011_0001);
    }

    #[test]
    fn invalid_configurations_are_named() {
        let mut c = Config {
            accel_divider: 4096,
            ..Config::default()
        };
        assert_eq!(c.validate(), Err(ConfigError::AccelDividerOutOfRange(4096)));
        c.accel_divider = 9;
        assert_eq!(
            c.validate(),
            Err(ConfigError::FifoRatesDiffer {
                accel_odr_hz: 112.5,
                gyro_odr_hz: 225.0
            })
        );
        c.fifo = None;
        assert_eq!(c.validate(), Ok(()));
        let c = Config {
            magnetometer: MagMode::Off,
            fifo: Some(FifoContents {
                temperature: false,
                magnetometer: true,
            }),
            ..Config::default()
        };
        assert_eq!(c.validate(), Err(ConfigError::FifoMagnetometerWhileOff));
    }

    #[test]
    fn scale_factors() {
        assert_eq!(AccelRange::G2.lsb_per_g(), 16384.0);
        assert!((AccelRange::G16.mps2_per_lsb() - 9.80665 / 2048.0).abs() < 1e-9);
        assert!((GyroRange::Dps2000.rad_s_per_lsb() - (1.0 / 16.4_f32).to_radians()).abs() < 1e-9);
    }
}
