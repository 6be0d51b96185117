//! The chip settings the simulated sensor follows (full scales, DLPF, dividers), with the
//! datasheet's scale factors, filter bandwidths and output-data-rate formula.
//!
//! The register model derives a [`ChipConfig`] from its registers; the quick path takes one
//! directly. [`ChipConfig::default`] is the project's default (shared contract 1).

use serde::Serialize;

/// Gyro sensitivity, LSB per °/s, by GYRO_FS_SEL (±250, ±500, ±1000, ±2000 °/s).
pub const GYRO_LSB_PER_DPS: [f64; 4] = [131.0, 65.5, 32.8, 16.4];
/// Accel sensitivity, LSB per g, by ACCEL_FS_SEL (±2, ±4, ±8, ±16 g).
pub const ACCEL_LSB_PER_G: [f64; 4] = [16384.0, 8192.0, 4096.0, 2048.0];
/// Gyro DLPF 3 dB bandwidth, Hz, by GYRO_DLPFCFG (datasheet Table 16).
pub const GYRO_DLPF_3DB_HZ: [f64; 8] = [196.6, 151.8, 119.5, 51.2, 23.9, 11.6, 5.7, 361.4];
/// Accel DLPF 3 dB bandwidth, Hz, by ACCEL_DLPFCFG (datasheet Table 18).
pub const ACCEL_DLPF_3DB_HZ: [f64; 8] = [246.0, 246.0, 111.4, 50.4, 23.9, 11.5, 5.7, 473.0];
/// Gyro DLPF noise bandwidth, Hz, by GYRO_DLPFCFG (datasheet Table 16).
pub const GYRO_DLPF_NBW_HZ: [f64; 8] = [229.8, 187.6, 154.3, 73.3, 35.9, 17.8, 8.9, 376.5];
/// Accel DLPF noise bandwidth, Hz, by ACCEL_DLPFCFG (datasheet Table 18).
pub const ACCEL_DLPF_NBW_HZ: [f64; 8] = [265.0, 265.0, 136.0, 68.8, 34.4, 17.0, 8.3, 499.0];
/// Temperature sensitivity, LSB/°C (datasheet §9).
pub const TEMP_LSB_PER_C: f64 = 333.87;
/// Temperature at TEMP_OUT = 0, °C (RoomTemp_Offset = 0 at 21 °C).
pub const TEMP_ZERO_C: f64 = 21.0;
/// AK09916 sensitivity, µT/LSB.
pub const MAG_UT_PER_LSB: f64 = 0.15;
/// AK09916 range, counts.
pub const MAG_MAX_COUNTS: i32 = 32752;
/// The internal sample rate with the DLPF on, Hz (the ODR formula's 1125 Hz).
pub const BASE_RATE_HZ: f64 = 1125.0;
/// Gyro ODR with the DLPF bypassed (FCHOICE = 0), Hz.
pub const GYRO_BYPASS_HZ: f64 = 9000.0;
/// Accel ODR with the DLPF bypassed, Hz.
pub const ACCEL_BYPASS_HZ: f64 = 4500.0;
/// TIMEBASE_CORRECTION_PLL weight: fraction of rate per LSB (0.079 %).
pub const TBC_PER_LSB: f64 = 0.00079;

/// Accel, gyro and temperature settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChipConfig {
    /// ACCEL_FS_SEL, 0..=3 (±2/4/8/16 g).
    pub accel_fs_sel: u8,
    /// GYRO_FS_SEL, 0..=3 (±250/500/1000/2000 °/s).
    pub gyro_fs_sel: u8,
    /// ACCEL_DLPFCFG 0..=7 with ACCEL_FCHOICE = 1, or `None` for the bypass (4.5 kHz).
    pub accel_dlpf: Option<u8>,
    /// GYRO_DLPFCFG 0..=7 with GYRO_FCHOICE = 1, or `None` for the bypass (9 kHz).
    pub gyro_dlpf: Option<u8>,
    /// ACCEL_SMPLRT_DIV, 0..=4095.
    pub accel_div: u16,
    /// GYRO_SMPLRT_DIV.
    pub gyro_div: u8,
    /// Gyro on (PWR_MGMT_2 DISABLE_GYRO = 000).
    pub gyro_on: bool,
    /// Accel on (PWR_MGMT_2 DISABLE_ACCEL = 000).
    pub accel_on: bool,
}

impl Default for ChipConfig {
    /// Shared contract 1: ±4 g, ±500 °/s, DLPFCFG 3 for both, dividers 4 (225 Hz).
    fn default() -> Self {
        Self {
            accel_fs_sel: 1,
            gyro_fs_sel: 1,
            accel_dlpf: Some(3),
            gyro_dlpf: Some(3),
            accel_div: 4,
            gyro_div: 4,
            gyro_on: true,
            accel_on: true,
        }
    }
}

impl ChipConfig {
    /// The lab's own settings (the vendor Python driver): ±2 g, ±1000 °/s, dividers 7,
    /// DLPFCFG 6 (140.6 Hz).
    #[must_use]
    pub fn lab() -> Self {
        Self {
            accel_fs_sel: 0,
            gyro_fs_sel: 2,
            accel_dlpf: Some(6),
            gyro_dlpf: Some(6),
            accel_div: 7,
            gyro_div: 7,
            ..Self::default()
        }
    }

    /// The chip's reset state: ±2 g, ±250 °/s, DLPF on with DLPFCFG 0, dividers 0.
    #[must_use]
    pub fn reset() -> Self {
        Self {
            accel_fs_sel: 0,
            gyro_fs_sel: 0,
            accel_dlpf: Some(0),
            gyro_dlpf: Some(0),
            accel_div: 0,
            gyro_div: 0,
            gyro_on: true,
            accel_on: true,
        }
    }

    /// Gyro LSB per rad/s.
    #[must_use]
    pub fn gyro_lsb_per_rad_s(&self) -> f64 {
        GYRO_LSB_PER_DPS[usize::from(self.gyro_fs_sel & 3)] * 180.0 / std::f64::consts::PI
    }

    /// Accel LSB per m/s².
    #[must_use]
    pub fn accel_lsb_per_mps2(&self) -> f64 {
        ACCEL_LSB_PER_G[usize::from(self.accel_fs_sel & 3)] / crate::trace::G_MPS2
    }

    /// Nominal gyro output data rate, Hz: 1125/(1 + div), or 9 kHz bypassed.
    #[must_use]
    pub fn gyro_odr_hz(&self) -> f64 {
        match self.gyro_dlpf {
            Some(_) => BASE_RATE_HZ / (1.0 + f64::from(self.gyro_div)),
            None => GYRO_BYPASS_HZ,
        }
    }

    /// Nominal accel output data rate, Hz: 1125/(1 + div), or 4.5 kHz bypassed.
    #[must_use]
    pub fn accel_odr_hz(&self) -> f64 {
        match self.accel_dlpf {
            Some(_) => BASE_RATE_HZ / (1.0 + f64::from(self.accel_div & 0x0FFF)),
            None => ACCEL_BYPASS_HZ,
        }
    }

    /// Nominal sample rate of the FIFO and the auxiliary I2C master, Hz: the gyro's when
    /// the gyro is on, else the accel's.
    #[must_use]
    pub fn sample_rate_hz(&self) -> f64 {
        if self.gyro_on {
            self.gyro_odr_hz()
        } else {
            self.accel_odr_hz()
        }
    }

    /// Gyro DLPF 3 dB bandwidth, Hz (`None` when bypassed).
    #[must_use]
    pub fn gyro_bandwidth_hz(&self) -> Option<f64> {
        self.gyro_dlpf.map(|c| GYRO_DLPF_3DB_HZ[usize::from(c & 7)])
    }

    /// Gyro DLPF (3 dB bandwidth, noise bandwidth), Hz, per the datasheet (`None` bypassed).
    #[must_use]
    pub fn gyro_filter_hz(&self) -> Option<(f64, f64)> {
        self.gyro_dlpf.map(|c| {
            let c = usize::from(c & 7);
            (GYRO_DLPF_3DB_HZ[c], GYRO_DLPF_NBW_HZ[c])
        })
    }

    /// Accel DLPF (3 dB bandwidth, noise bandwidth), Hz (`None` bypassed).
    #[must_use]
    pub fn accel_filter_hz(&self) -> Option<(f64, f64)> {
        self.accel_dlpf.map(|c| {
            let c = usize::from(c & 7);
            (ACCEL_DLPF_3DB_HZ[c], ACCEL_DLPF_NBW_HZ[c])
        })
    }

    /// Accel DLPF 3 dB bandwidth, Hz (`None` when bypassed).
    #[must_use]
    pub fn accel_bandwidth_hz(&self) -> Option<f64> {
        self.accel_dlpf
            .map(|c| ACCEL_DLPF_3DB_HZ[usize::from(c & 7)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odr_formula_and_scales_match_the_datasheet() {
        let c = ChipConfig::default();
        assert_eq!(c.gyro_odr_hz(), 225.0);
        assert_eq!(c.accel_odr_hz(), 225.0);
        let lab = ChipConfig::lab();
        assert!((lab.gyro_odr_hz() - 140.625).abs() < 1e-12);
        let byp = ChipConfig {
            gyro_dlpf: None,
            accel_dlpf: None,
            ..c
        };
        assert_eq!(byp.gyro_odr_hz(), 9000.0);
        assert_eq!(byp.accel_odr_hz(), 4500.0);
        let slow = ChipConfig {
            accel_div: 4095,
            gyro_div: 255,
            ..c
        };
        assert!((slow.accel_odr_hz() - 0.2746582).abs() < 1e-6);
        assert!((slow.gyro_odr_hz() - 4.39453125).abs() < 1e-12);
        // 500 °/s → 65.5 LSB/°/s; 4 g → 8192 LSB/g.
        assert!((c.gyro_lsb_per_rad_s() - 65.5 * 57.29577951308232).abs() < 1e-9);
        assert!((c.accel_lsb_per_mps2() * 9.80665 - 8192.0).abs() < 1e-9);
    }
}
