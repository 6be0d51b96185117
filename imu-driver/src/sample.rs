//! Samples, and decoding them from the bytes the chip returns (data registers or FIFO
//! packets) without allocating.

use crate::config::{Config, MAG_UT_PER_LSB, TEMP_LSB_PER_C, TEMP_OFFSET_C};
use crate::register_address::MagBits;

/// One accelerometer + gyroscope (+ temperature, + magnetometer) reading, in raw counts and
/// in SI units, in the body frame (the ICM-20948's accel/gyro axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sample {
    /// Sample number. From the FIFO: the sensor's own sample count since
    /// [`enable_fifo`](crate::Icm20948::enable_fifo) (or the last
    /// [`reset_fifo`](crate::Icm20948::reset_fifo) or range change), lost samples included,
    /// so sample `index` was taken `index` ×
    /// [`sample_period_s`](crate::Icm20948::sample_period_s) after sample 0, on the sensor's
    /// clock. Sample 0 is the first one the chip takes after that call returned, within
    /// one sample period of it. From
    /// [`read_sample`](crate::Icm20948::read_sample): how many polled reads came before
    /// (the sensor's clock is not involved).
    pub index: u64,
    /// Accelerometer, counts (two's complement).
    pub accel_raw: [i16; 3],
    /// Gyroscope, counts.
    pub gyro_raw: [i16; 3],
    /// Die temperature, counts; `None` when the FIFO packets carry no temperature.
    pub temp_raw: Option<i16>,
    /// Specific force, m/s² (at rest, flat: about +9.81 on z).
    pub accel_mps2: [f32; 3],
    /// Angular rate, rad/s.
    pub gyro_rad_s: [f32; 3],
    /// Die temperature, °C.
    pub temp_c: Option<f32>,
    /// Per axis: the accelerometer count is at full scale (−32768 or 32767), so the true
    /// value may be larger.
    pub accel_saturated: [bool; 3],
    /// Per axis: the gyroscope count is at full scale.
    pub gyro_saturated: [bool; 3],
    /// The magnetometer's latest reading, when it is read with the sample.
    pub mag: Option<MagSample>,
}

impl Sample {
    /// Whether any accelerometer or gyroscope axis is saturated.
    #[must_use]
    pub fn is_saturated(&self) -> bool {
        self.accel_saturated
            .iter()
            .chain(&self.gyro_saturated)
            .any(|&s| s)
    }
}

/// One AK09916 reading as the auxiliary master copied it (ST1, HX..HZ, ST2).
///
/// The AK09916's axes differ from the accel/gyro axes (DS-000189 §15): its X is the body
/// X, its Y and Z point the other way. [`raw`](Self::raw) is in the AK09916 frame,
/// [`field_ut`](Self::field_ut) in the body frame: `(mx, −my, −mz) · 0.15 µT`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MagSample {
    /// HX, HY, HZ in counts, AK09916 frame (little-endian on the wire).
    pub raw: [i16; 3],
    /// Magnetic flux density in the body frame, µT.
    pub field_ut: [f32; 3],
    /// ST1.DRDY: this is a new measurement (the previous copy was read before it).
    pub data_ready: bool,
    /// ST1.DOR: a measurement was skipped before this one.
    pub data_overrun: bool,
    /// ST2.HOFL: magnetic sensor overflow; the reading is invalid.
    pub overflow: bool,
}

impl MagSample {
    /// Decodes the 9 bytes ST1..ST2.
    #[must_use]
    pub fn from_bytes(b: &[u8; 9]) -> Self {
        let st1 = b[0];
        let raw = [
            i16::from_le_bytes([b[1], b[2]]),
            i16::from_le_bytes([b[3], b[4]]),
            i16::from_le_bytes([b[5], b[6]]),
        ];
        // Negate in f32: `-(-32768_i16)` does not fit an i16.
        let field_ut = [
            f32::from(raw[0]) * MAG_UT_PER_LSB,
            -f32::from(raw[1]) * MAG_UT_PER_LSB,
            -f32::from(raw[2]) * MAG_UT_PER_LSB,
        ];
        Self {
            raw,
            field_ut,
            data_ready: st1 & MagBits::DRDY != 0,
            data_overrun: st1 & MagBits::DOR != 0,
            overflow: b[8] & MagBits::HOFL != 0,
        }
    }
}

/// The layout of one FIFO packet (and of a polled burst): accel X/Y/Z (6 bytes,
/// big-endian), gyro X/Y/Z (6), then temperature (2) if present, then the magnetometer's
/// ST1..ST2 (9) if present.
///
/// This is the project's assumption (shared contract 2): the datasheet does not document
/// the packet order; sensors are taken to appear in register-address order, the order
/// their data registers have from `ACCEL_XOUT_H` (0x2D) to `EXT_SLV_SENS_DATA_00` (0x3B).
/// A polled read of those registers has the same layout with the temperature always
/// present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FifoLayout {
    /// Temperature bytes present.
    pub temperature: bool,
    /// Magnetometer bytes present.
    pub magnetometer: bool,
}

impl FifoLayout {
    /// Bytes per packet: 12, +2 with temperature, +9 with the magnetometer.
    #[must_use]
    pub const fn packet_len(self) -> usize {
        12 + if self.temperature { 2 } else { 0 } + if self.magnetometer { 9 } else { 0 }
    }
}

/// Turns packets into [`Sample`]s: the layout plus the scale factors of the configured full
/// scales. It is `Copy` and does no I/O, so decoding can happen away from the bus.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Decoder {
    layout: FifoLayout,
    accel_mps2_per_lsb: f32,
    gyro_rad_s_per_lsb: f32,
}

impl Decoder {
    /// A decoder for packets of `layout` under the full scales of `config`.
    #[must_use]
    pub fn new(config: &Config, layout: FifoLayout) -> Self {
        Self {
            layout,
            accel_mps2_per_lsb: config.accel_range.mps2_per_lsb(),
            gyro_rad_s_per_lsb: config.gyro_range.rad_s_per_lsb(),
        }
    }

    /// The packet layout decoded.
    #[must_use]
    pub const fn layout(&self) -> FifoLayout {
        self.layout
    }

    /// Decodes one packet; `None` when `bytes` is not exactly one packet long.
    #[must_use]
    pub fn decode(&self, bytes: &[u8], index: u64) -> Option<Sample> {
        if bytes.len() != self.layout.packet_len() {
            return None;
        }
        let word = |i: usize| i16::from_be_bytes([bytes[2 * i], bytes[2 * i + 1]]);
        let accel_raw = [word(0), word(1), word(2)];
        let gyro_raw = [word(3), word(4), word(5)];
        let mut rest = &bytes[12..];
        let temp_raw = if self.layout.temperature {
            let t = i16::from_be_bytes([rest[0], rest[1]]);
            rest = &rest[2..];
            Some(t)
        } else {
            None
        };
        let mag = if self.layout.magnetometer {
            rest.first_chunk::<9>().map(MagSample::from_bytes)
        } else {
            None
        };
        let saturated = |v: i16| v == i16::MIN || v == i16::MAX;
        Some(Sample {
            index,
            accel_raw,
            gyro_raw,
            temp_raw,
            accel_mps2: accel_raw.map(|v| f32::from(v) * self.accel_mps2_per_lsb),
            gyro_rad_s: gyro_raw.map(|v| f32::from(v) * self.gyro_rad_s_per_lsb),
            temp_c: temp_raw.map(|t| f32::from(t) / TEMP_LSB_PER_C + TEMP_OFFSET_C),
            accel_saturated: accel_raw.map(saturated),
            gyro_saturated: gyro_raw.map(saturated),
            mag,
        })
    }

    /// Decodes the whole packets of `bytes` into `out`, numbering them from `first_index`;
    /// returns how many were written (the smaller of the packets available and
    /// `out.len()`). A trailing partial packet is ignored.
    pub fn decode_into(&self, bytes: &[u8], first_index: u64, out: &mut [Sample]) -> usize {
        let mut n = 0;
        for (slot, sample) in out.iter_mut().zip(self.samples(bytes, first_index)) {
            *slot = sample;
            n += 1;
        }
        n
    }

    /// The whole packets of `bytes` as samples, numbered from `first_index`.
    pub fn samples<'a>(
        &'a self,
        bytes: &'a [u8],
        first_index: u64,
    ) -> impl Iterator<Item = Sample> + 'a {
        bytes
            .chunks_exact(self.layout.packet_len())
            .zip(0..)
            .filter_map(move |(packet, i)| self.decode(packet, first_index.saturating_add(i)))
    }
}
