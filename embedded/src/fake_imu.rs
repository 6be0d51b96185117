//! A tiny stand-in for the ICM-20948 on the bus, so the program exercises the real driver
//! without hardware: it answers `WHO_AM_I = 0xEA`, runs slave-4 transfers to an AK09916
//! (`WIA1 = 0x48`, `WIA2 = 0x09`), holds a board lying flat in its data registers, and
//! streams that sample through its FIFO.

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

/// The fake chip: four banks of registers and a read pointer.
pub struct FakeImu {
    banks: [[u8; 128]; 4],
    bank: usize,
    pointer: u8,
    fifo_bytes_left: u16,
    fifo_phase: usize,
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
        }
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
                    let v = PACKET[self.fifo_phase];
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
