//! A tiny stand-in for the ICM-20948 on the bus, so the program exercises the real driver
//! without hardware: it answers `WHO_AM_I = 0xEA`, runs slave-4 transfers to an AK09916
//! (`WIA1 = 0x48`, `WIA2 = 0x09`), holds a board lying flat in its data registers, and
//! streams that sample through its FIFO ([`FakeImu::new`]), or a board that is pushed back
//! and forth along x with sensor noise ([`FakeImu::moving`]), so the estimators downstream
//! take both their still and their moving paths.

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, Operation};

const REG_BANK_SEL: u8 = 0x7F;
const I2C_MST_STATUS: u8 = 0x17; // bank 0
const USER_CTRL: u8 = 0x03; // bank 0
const FIFO_COUNTH: u8 = 0x70; // bank 0
const FIFO_R_W: u8 = 0x72; // bank 0
const I2C_SLV4_REG: u8 = 0x14; // bank 3
const I2C_SLV4_CTRL: u8 = 0x15; // bank 3
const I2C_SLV4_DI: u8 = 0x17; // bank 3

/// One FIFO packet: accel (0, 0, +1 g at ±4 g), gyro (0, 0, 0), big-endian.
const PACKET: [u8; 12] = [0, 0, 0, 0, 0x20, 0, 0, 0, 0, 0, 0, 0];
/// Packets "produced" between two FIFO reads.
const PACKETS_PER_READ: u16 = 4;
/// Samples per second of the default configuration (dividers 4: 1125 / 5 Hz).
const RATE_HZ: u32 = 225;

/// The fake chip: four banks of registers and a read pointer.
pub struct FakeImu {
    banks: [[u8; 128]; 4],
    bank: usize,
    pointer: u8,
    fifo_bytes_left: u16,
    fifo_phase: usize,
    /// The packet being read out of the FIFO.
    packet: [u8; 12],
    /// `Some(k)`: the FIFO streams the moving board, `k` = packets produced so far.
    moving: Option<u32>,
    /// Noise generator state (an LCG).
    noise: u32,
}

impl FakeImu {
    pub fn new() -> Self {
        let mut banks = [[0; 128]; 4];
        banks[0][0x00] = 0xEA; // WHO_AM_I
        // ACCEL_ZOUT = 8192 (1 g at ±4 g).
        banks[0][0x31] = 0x20;
        // EXT_SLV_SENS_DATA_00..08: ST1 = DRDY, HX = 200, HY = -100, HZ = 400 (0.15 µT/LSB).
        banks[0][0x3B..0x44].copy_from_slice(&[0x01, 200, 0, 0x9C, 0xFF, 0x90, 0x01, 0, 0]);
        Self {
            banks,
            bank: 0,
            pointer: 0,
            fifo_bytes_left: 0,
            fifo_phase: 0,
            packet: PACKET,
            moving: None,
            noise: 0x2545_f491,
        }
    }

    /// A board lying flat, pushed along x and back every 8 s: still 2 s, +0.5 m/s² for 1 s,
    /// −0.5 m/s² for 1 s (it stops 0.5 m further on), then the mirror image back. It turns
    /// about z (0.2 rad/s, then back) while it moves, the gyroscope has a 0.3 °/s offset, and
    /// both sensors get white noise about the ICM-20948's at 225 Hz (2 mg and 0.11 °/s RMS).
    pub fn moving() -> Self {
        Self {
            moving: Some(0),
            ..Self::new()
        }
    }

    /// The `k`-th packet of the moving board, at ±4 g (8192 LSB/g) and ±500 °/s
    /// (65.5 LSB per °/s).
    fn next_moving_packet(&mut self, k: u32) -> [u8; 12] {
        // Within each 4 s half of the cycle: seconds 0-1 still, 2 accelerating, 3 braking.
        let phase = k % (8 * RATE_HZ);
        let sign = if phase < 4 * RATE_HZ { 1 } else { -1 };
        // 0.5 m/s² = 418 LSB, 0.2 rad/s = 751 LSB, 0.3 °/s = 20 LSB.
        let (ax, wz) = match (phase % (4 * RATE_HZ)) / RATE_HZ {
            2 => (418, 751),
            3 => (-418, -751),
            _ => (0, 0),
        };
        let accel = [sign * ax, 0, 8192];
        let gyro = [20, -20, sign * wz + 20];
        let mut packet = [0; 12];
        for (i, bytes) in packet.chunks_exact_mut(2).enumerate() {
            let counts = if i < 3 {
                accel[i] + self.noise_counts(28)
            } else {
                gyro[i - 3] + self.noise_counts(13)
            };
            bytes.copy_from_slice(&(counts as i16).to_be_bytes());
        }
        packet
    }

    /// Uniform noise in `-half..=half` counts (RMS `half / √3`).
    fn noise_counts(&mut self, half: i32) -> i32 {
        self.noise = self
            .noise
            .wrapping_mul(1_664_525)
            .wrapping_add(1_013_904_223);
        (self.noise >> 16) as i32 % (2 * half + 1) - half
    }

    fn write(&mut self, bytes: &[u8]) {
        let Some((&reg, data)) = bytes.split_first() else {
            return;
        };
        self.pointer = reg;
        for &v in data {
            let reg = self.pointer & 0x7F;
            if reg == REG_BANK_SEL {
                self.bank = usize::from(v >> 4) & 3;
            } else {
                self.banks[self.bank][usize::from(reg)] = v;
                if self.bank == 3 && reg == I2C_SLV4_CTRL && v & 0x80 != 0 {
                    self.slave4_transfer();
                }
            }
            self.pointer = self.pointer.wrapping_add(1);
        }
    }

    /// Slave 4 finishes at once: reads return the AK09916's ids, writes are accepted.
    fn slave4_transfer(&mut self) {
        self.banks[3][usize::from(I2C_SLV4_DI)] = match self.banks[3][usize::from(I2C_SLV4_REG)] {
            0x00 => 0x48,
            0x01 => 0x09,
            _ => 0,
        };
        self.banks[3][usize::from(I2C_SLV4_CTRL)] &= !0x80;
        self.banks[0][usize::from(I2C_MST_STATUS)] |= 0x40; // I2C_SLV4_DONE
    }

    fn read(&mut self, buf: &mut [u8]) {
        let fifo_on = self.banks[0][usize::from(USER_CTRL)] & 0x40 != 0;
        for b in buf {
            let reg = self.pointer;
            *b = match (self.bank, reg) {
                (0, FIFO_R_W) => {
                    self.fifo_bytes_left = self.fifo_bytes_left.saturating_sub(1);
                    if self.fifo_phase == 0
                        && let Some(k) = self.moving
                    {
                        self.packet = self.next_moving_packet(k);
                        self.moving = Some(k.wrapping_add(1));
                    }
                    let v = self.packet[self.fifo_phase];
                    self.fifo_phase = (self.fifo_phase + 1) % PACKET.len();
                    v
                }
                (0, FIFO_COUNTH) if fifo_on => {
                    self.fifo_bytes_left = PACKETS_PER_READ * 12;
                    (self.fifo_bytes_left >> 8) as u8
                }
                (0, 0x71) if fifo_on => self.fifo_bytes_left as u8,
                (0, I2C_MST_STATUS) => core::mem::take(&mut self.banks[0][usize::from(reg)]),
                (bank, reg) => self.banks[bank][usize::from(reg & 0x7F)],
            };
            if reg != FIFO_R_W {
                self.pointer = reg.wrapping_add(1);
            }
        }
    }
}

impl ErrorType for FakeImu {
    type Error = ErrorKind;
}

impl I2c for FakeImu {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), ErrorKind> {
        if address != 0x68 {
            return Err(ErrorKind::NoAcknowledge(
                embedded_hal::i2c::NoAcknowledgeSource::Address,
            ));
        }
        for op in operations {
            match op {
                Operation::Write(w) => self.write(w),
                Operation::Read(r) => self.read(r),
            }
        }
        Ok(())
    }
}
