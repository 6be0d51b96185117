//! The gyroscope and accelerometer offset registers: the chip adds them to its output, so a
//! measured bias can be removed at the source.
//!
//! The datasheet gives neither register's LSB weight. This driver uses the weights of the
//! MPU-9250 register map, whose offset registers the ICM-20948's mirror **[not in the
//! ICM-20948 datasheet]**: gyro 1/32.768 °/s per LSB (whatever the full scale), accel
//! 1/1024 g per LSB (the datasheet's "0.98 mg"). Check a written bias against a fresh
//! measurement before relying on it.

use embedded_hal::i2c::I2c;

use crate::config::STANDARD_GRAVITY_MPS2;
use crate::register_address::Register;
use crate::types::ConfigError;
use crate::{Error, Icm20948};

/// Gyro offset register weight, rad/s per LSB (1/32.768 °/s) **[not in the datasheet]**.
pub const GYRO_OFFSET_RAD_S_PER_LSB: f32 = (core::f32::consts::PI / 180.0) / 32.768;
/// Accel offset register weight, m/s² per LSB (1/1024 g) **[not in the datasheet]**.
pub const ACCEL_OFFSET_MPS2_PER_LSB: f32 = STANDARD_GRAVITY_MPS2 / 1024.0;
/// The accel offsets are 15-bit signed values.
const ACCEL_OFFSET_RANGE: core::ops::RangeInclusive<i32> = -16384..=16383;

const ACCEL_OFFSET_REGS: [Register; 3] = [
    Register::XA_OFFS_H,
    Register::YA_OFFS_H,
    Register::ZA_OFFS_H,
];

impl<I2C, E> Icm20948<I2C>
where
    I2C: I2c<Error = E>,
{
    /// Reads `XG/YG/ZG_OFFS_USRH/L` (bank 2), counts.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn gyro_offsets(&mut self) -> Result<[i16; 3], Error<E>> {
        let mut b = [0; 6];
        self.read_regs(Register::XG_OFFS_USRH, &mut b)?;
        Ok([0, 1, 2].map(|i| i16::from_be_bytes([b[2 * i], b[2 * i + 1]])))
    }

    /// Writes `XG/YG/ZG_OFFS_USRH/L` in one burst, counts.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn set_gyro_offsets(&mut self, offsets: [i16; 3]) -> Result<(), Error<E>> {
        let [x, y, z] = offsets.map(i16::to_be_bytes);
        self.write_regs(
            Register::XG_OFFS_USRH,
            &[x[0], x[1], y[0], y[1], z[0], z[1]],
        )
    }

    /// Reads `XA/YA/ZA_OFFS_H/L` (bank 1): 15-bit signed counts (the factory trim unless
    /// changed).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn accel_offsets(&mut self) -> Result<[i16; 3], Error<E>> {
        let mut out = [0; 3];
        for (o, reg) in out.iter_mut().zip(ACCEL_OFFSET_REGS) {
            *o = decode_accel_offset(self.read_pair(reg)?);
        }
        Ok(out)
    }

    /// Writes `XA/YA/ZA_OFFS_H/L`, 15-bit signed counts, keeping the reserved bit 0 of
    /// each low byte as it was read.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if a value is outside −16384..=16383 (before any write);
    /// [`Error::I2c`] on a bus error.
    pub fn set_accel_offsets(&mut self, offsets: [i16; 3]) -> Result<(), Error<E>> {
        if offsets
            .iter()
            .any(|&o| !ACCEL_OFFSET_RANGE.contains(&i32::from(o)))
        {
            return Err(Error::InvalidConfig(ConfigError::OffsetOutOfRange));
        }
        for (o, reg) in offsets.into_iter().zip(ACCEL_OFFSET_REGS) {
            let [_, old_lo] = self.read_pair(reg)?;
            let v = o as u16;
            let hi = (v >> 7) as u8;
            let lo = ((v as u8 & 0x7F) << 1) | (old_lo & 1);
            self.write_regs(reg, &[hi, lo])?;
        }
        Ok(())
    }

    /// Removes a measured gyro bias (rad/s, body frame) at the source: subtracts it from
    /// the current offsets and writes them. Returns the offsets written.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if the result does not fit 16 bits (nothing is written);
    /// [`Error::I2c`] on a bus error.
    pub fn cancel_gyro_bias(&mut self, bias_rad_s: [f32; 3]) -> Result<[i16; 3], Error<E>> {
        let current = self.gyro_offsets()?;
        let new = offsets_minus(
            current,
            bias_rad_s,
            GYRO_OFFSET_RAD_S_PER_LSB,
            -32768..=32767,
        )?;
        self.set_gyro_offsets(new)?;
        Ok(new)
    }

    /// Removes a measured accelerometer bias (m/s², body frame, gravity already taken out)
    /// at the source; returns the offsets written.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if the result does not fit 15 bits (nothing is written);
    /// [`Error::I2c`] on a bus error.
    pub fn cancel_accel_bias(&mut self, bias_mps2: [f32; 3]) -> Result<[i16; 3], Error<E>> {
        let current = self.accel_offsets()?;
        let new = offsets_minus(
            current,
            bias_mps2,
            ACCEL_OFFSET_MPS2_PER_LSB,
            ACCEL_OFFSET_RANGE,
        )?;
        self.set_accel_offsets(new)?;
        Ok(new)
    }

    fn read_pair(&mut self, reg: Register) -> Result<[u8; 2], Error<E>> {
        let mut b = [0; 2];
        self.read_regs(reg, &mut b)?;
        Ok(b)
    }
}

/// H holds bits 14:7, L bits 7:1 hold bits 6:0.
fn decode_accel_offset([hi, lo]: [u8; 2]) -> i16 {
    (i16::from(hi as i8) << 7) | i16::from(lo >> 1)
}

fn offsets_minus<E>(
    current: [i16; 3],
    bias: [f32; 3],
    per_lsb: f32,
    range: core::ops::RangeInclusive<i32>,
) -> Result<[i16; 3], Error<E>> {
    let mut out = [0; 3];
    for ((o, c), b) in out.iter_mut().zip(current).zip(bias) {
        let step = f64::from(b / per_lsb);
        if !step.is_finite() {
            return Err(Error::InvalidConfig(ConfigError::OffsetOutOfRange));
        }
        let v = i64::from(c) - crate::round_i64(step);
        if !range.contains(&i32::try_from(v).unwrap_or(i32::MIN)) {
            return Err(Error::InvalidConfig(ConfigError::OffsetOutOfRange));
        }
        *o = v as i16;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accel_offset_encoding_round_trips_at_the_ends() {
        for v in [-16384_i16, -1, 0, 1, 16383] {
            let u = v as u16;
            let hi = (u >> 7) as u8;
            let lo = (u as u8 & 0x7F) << 1;
            assert_eq!(decode_accel_offset([hi, lo]), v, "{v}");
            assert_eq!(
                decode_accel_offset([hi, lo | 1]),
                v,
                "reserved bit ignored, {v}"
            );
        }
    }
}
