//! The AK09916 magnetometer behind the ICM-20948's auxiliary I2C master.
//!
//! Registers WIA1/WIA2, ST1 (DRDY, DOR), HX..HZ (little-endian), TMPS, ST2 (HOFL), CNTL2
//! (power-down, single, continuous 1–4 at 10/20/50/100 Hz, self-test), CNTL3 (soft reset).
//! Auto-increment runs 0x00→0x03→0x10→…→0x18→0x00 and 0x30→0x32→0x30. Reading a data
//! register clears DRDY/DOR and protects the data until ST2 is read; a measurement that
//! completes meanwhile is skipped and sets DOR, as does one that overwrites unread data.
//! Single and self-test measurements take 8 ms (*assumed*); self-test reads the field as
//! usual (the self-test field is not modelled).

use super::regs::ak;
use crate::sensor::SensorSim;

/// Time of a single measurement, s (*assumed*).
const SINGLE_S: f64 = 0.008;

/// The AK09916 model.
#[derive(Debug, Clone)]
pub(crate) struct Ak09916 {
    mode: u8,
    st1: u8,
    data: [u8; 6],
    st2: u8,
    pointer: u8,
    protected: bool,
    /// Time of the next measurement to complete, s.
    next_s: Option<f64>,
    period_s: f64,
    /// Whether it answers on the auxiliary bus (a fault can make it disappear).
    pub present: bool,
    /// Measurements completed (for tests).
    pub measurements: u64,
}

impl Ak09916 {
    pub fn new() -> Self {
        Self {
            mode: 0,
            st1: 0,
            data: [0; 6],
            st2: 0,
            pointer: 0,
            protected: false,
            next_s: None,
            period_s: 0.0,
            present: true,
            measurements: 0,
        }
    }

    fn reset(&mut self) {
        let present = self.present;
        let measurements = self.measurements;
        *self = Self::new();
        self.present = present;
        self.measurements = measurements;
    }

    /// Completes every measurement due by `t_s`.
    pub fn catch_up(&mut self, t_s: f64, sensor: &mut SensorSim) {
        while let Some(next) = self.next_s {
            if next > t_s {
                break;
            }
            if self.protected {
                self.st1 |= ak::DOR;
            } else {
                if self.st1 & ak::DRDY != 0 {
                    self.st1 |= ak::DOR;
                }
                let (counts, hofl) = sensor.mag_measure(next);
                for (i, c) in counts.iter().enumerate() {
                    self.data[2 * i..2 * i + 2].copy_from_slice(&c.to_le_bytes());
                }
                self.st2 = if hofl { ak::HOFL } else { 0 };
                self.st1 |= ak::DRDY;
                self.measurements += 1;
            }
            if self.period_s > 0.0 {
                self.next_s = Some(next + self.period_s);
            } else {
                // Single or self-test: back to power-down.
                self.next_s = None;
                self.mode = 0;
            }
        }
    }

    fn next_address(reg: u8) -> u8 {
        match reg {
            0x03 => 0x10,
            0x18 => 0x00,
            0x32 => 0x30,
            r => r.wrapping_add(1),
        }
    }

    fn read_one(&mut self, reg: u8) -> u8 {
        match reg {
            ak::WIA1 => ak::WIA1_VALUE,
            ak::WIA2 => ak::WIA2_VALUE,
            ak::ST1 => self.st1,
            ak::HXL..=ak::HZH => {
                self.st1 &= !(ak::DRDY | ak::DOR);
                self.protected = true;
                self.data[usize::from(reg - ak::HXL)]
            }
            ak::ST2 => {
                self.st1 &= !(ak::DRDY | ak::DOR);
                self.protected = false;
                self.st2
            }
            ak::CNTL2 => self.mode,
            _ => 0,
        }
    }

    /// Reads `buf.len()` bytes from `reg` (or the current pointer when `reg` is `None`).
    pub fn read(&mut self, reg: Option<u8>, buf: &mut [u8]) {
        if let Some(r) = reg {
            self.pointer = r;
        }
        for b in buf {
            *b = self.read_one(self.pointer);
            self.pointer = Self::next_address(self.pointer);
        }
    }

    /// Writes `data` from `reg` on, at time `t_s`.
    pub fn write(&mut self, reg: u8, data: &[u8], t_s: f64) {
        self.pointer = reg;
        for &v in data {
            match self.pointer {
                ak::CNTL2 => self.set_mode(v & 0x1F, t_s),
                ak::CNTL3 if v & ak::SRST != 0 => self.reset(),
                _ => {}
            }
            self.pointer = Self::next_address(self.pointer);
        }
    }

    /// Sets the pointer without data (a register-address-only write).
    pub fn set_pointer(&mut self, reg: u8) {
        self.pointer = reg;
    }

    fn set_mode(&mut self, mode: u8, t_s: f64) {
        let rate = match mode {
            0x02 => Some(10.0),
            0x04 => Some(20.0),
            0x06 => Some(50.0),
            0x08 => Some(100.0),
            _ => None,
        };
        match (mode, rate) {
            (_, Some(hz)) => {
                self.mode = mode;
                self.period_s = 1.0 / hz;
                self.next_s = Some(t_s + self.period_s);
            }
            (0x01 | 0x10, None) => {
                self.mode = mode;
                self.period_s = 0.0;
                self.next_s = Some(t_s + SINGLE_S);
            }
            // Power-down; prohibited codes are taken as power-down too.
            _ => {
                self.mode = 0;
                self.period_s = 0.0;
                self.next_s = None;
            }
        }
    }
}
