//! The ICM-20948 register file and what each access does.

use std::collections::VecDeque;

use super::ak09916::Ak09916;
use super::regs::{AK_ADDRESS, REG_BANK_SEL, b0, b1, b2, b3};
use crate::config::ChipConfig;
use crate::sensor::{SensorSim, Tick, to_count};

/// FIFO size, bytes (datasheet §1.2, §4.16).
pub const FIFO_SIZE: usize = 512;
/// Register access after a reset becomes available after this long, ns (datasheet: 11 ms
/// typical from power-up).
pub const RESET_STARTUP_NS: u64 = 11_000_000;
/// Gyro start-up from sleep, s (datasheet: 35 ms).
pub const GYRO_STARTUP_S: f64 = 0.035;
/// Accel start-up from sleep, s (datasheet: 20 ms).
pub const ACCEL_STARTUP_S: f64 = 0.020;

/// What a register access changed that the bus logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Note {
    BankSwitch { from: u8, to: u8 },
    Reset,
}

pub(crate) struct Icm {
    regs: [[u8; 128]; 4],
    bank: u8,
    pointer: u8,
    pub sensor: SensorSim,
    pub ak: Ak09916,
    fifo: VecDeque<u8>,
    count_latch: Option<u16>,
    last_fifo_byte: u8,
    /// Register access is refused (NACK) until this time, ns.
    pub unavailable_until_ns: u64,
    /// Sensor data registers are frozen until this time, s.
    pub stuck_until_s: f64,
    mst_cycles: u64,
    /// Chip tick index of the first sample after USER_CTRL.FIFO_EN was last set.
    pub fifo_first_tick: Option<u64>,
    fifo_armed: bool,
    /// Sample ticks with the FIFO enabled, and packets dropped by overflow.
    pub fifo_samples: u64,
    pub fifo_dropped: u64,
    pub notes: Vec<Note>,
}

fn reset_file(timebase: i8, trim: [i16; 3]) -> [[u8; 128]; 4] {
    let mut r = [[0u8; 128]; 4];
    r[0][usize::from(b0::WHO_AM_I)] = b0::DEVICE_ID;
    r[0][usize::from(b0::LP_CONFIG)] = 0x40;
    r[0][usize::from(b0::PWR_MGMT_1)] = 0x41;
    r[1][usize::from(b1::TIMEBASE_CORRECTION_PLL)] = timebase as u8;
    for (reg, t) in [b1::XA_OFFS_H, b1::YA_OFFS_H, b1::ZA_OFFS_H]
        .iter()
        .zip(trim)
    {
        let v = (t << 1) as u16;
        r[1][usize::from(*reg)] = (v >> 8) as u8;
        r[1][usize::from(*reg) + 1] = (v & 0xFE) as u8;
    }
    r[2][usize::from(b2::GYRO_CONFIG_1)] = 0x01;
    r[2][usize::from(b2::ACCEL_CONFIG)] = 0x01;
    r[2][usize::from(b2::MOD_CTRL_USR)] = 0x03;
    r
}

impl Icm {
    pub fn new(sensor: SensorSim) -> Self {
        let part = sensor.part();
        let regs = reset_file(part.timebase_correction, part.accel_offset_trim);
        let mut s = Self {
            regs,
            bank: 0,
            pointer: 0,
            sensor,
            ak: Ak09916::new(),
            fifo: VecDeque::with_capacity(FIFO_SIZE + 64),
            count_latch: None,
            last_fifo_byte: 0,
            unavailable_until_ns: 0,
            stuck_until_s: f64::NEG_INFINITY,
            mst_cycles: 0,
            fifo_first_tick: None,
            fifo_armed: false,
            fifo_samples: 0,
            fifo_dropped: 0,
            notes: Vec::new(),
        };
        s.sensor.stop();
        s.sensor.set_config(ChipConfig::reset());
        s
    }

    /// A register's value without side effects.
    pub fn peek(&self, bank: u8, reg: u8) -> u8 {
        self.regs[usize::from(bank & 3)][usize::from(reg & 0x7F)]
    }

    pub fn bank(&self) -> u8 {
        self.bank
    }

    pub fn fifo_len(&self) -> usize {
        self.fifo.len()
    }

    /// Every ICM-20948 register back to its reset value; unavailable for the start-up time.
    pub fn reset(&mut self, now_ns: u64) {
        let part = self.sensor.part();
        self.regs = reset_file(part.timebase_correction, part.accel_offset_trim);
        self.bank = 0;
        self.pointer = 0;
        self.fifo.clear();
        self.count_latch = None;
        self.sensor.stop();
        self.sensor.set_config(ChipConfig::reset());
        self.fifo_first_tick = None;
        self.fifo_armed = false;
        self.unavailable_until_ns = now_ns + RESET_STARTUP_NS;
        self.notes.push(Note::Reset);
    }

    fn r(&self, bank: usize, reg: u8) -> u8 {
        self.regs[bank][usize::from(reg)]
    }

    #[expect(
        clippy::verbose_bit_mask,
        reason = "the datasheet's 3-bit DISABLE fields"
    )]
    fn derive_config(&self) -> ChipConfig {
        let g1 = self.r(2, b2::GYRO_CONFIG_1);
        let a1 = self.r(2, b2::ACCEL_CONFIG);
        let pm2 = self.r(0, b0::PWR_MGMT_2);
        ChipConfig {
            accel_fs_sel: (a1 >> 1) & 3,
            gyro_fs_sel: (g1 >> 1) & 3,
            accel_dlpf: (a1 & 1 == 1).then_some((a1 >> 3) & 7),
            gyro_dlpf: (g1 & 1 == 1).then_some((g1 >> 3) & 7),
            accel_div: (u16::from(self.r(2, b2::ACCEL_SMPLRT_DIV_1) & 0x0F) << 8)
                | u16::from(self.r(2, b2::ACCEL_SMPLRT_DIV_2)),
            gyro_div: self.r(2, b2::GYRO_SMPLRT_DIV),
            // Any non-zero DISABLE code turns the whole sensor off (the datasheet allows
            // only 000 and 111).
            gyro_on: pm2 & 0x07 == 0,
            accel_on: pm2 & 0x38 == 0,
        }
    }

    /// Applies power and configuration registers to the sensing element.
    fn update_power(&mut self, now_s: f64) {
        let cfg = self.derive_config();
        self.sensor.set_config(cfg);
        let pm1 = self.r(0, b0::PWR_MGMT_1);
        let awake = pm1 & b0::SLEEP == 0 && pm1 & 0x07 != 7;
        let run = awake && (cfg.gyro_on || cfg.accel_on);
        if run && !self.sensor.running() {
            let startup = if cfg.gyro_on {
                GYRO_STARTUP_S
            } else {
                ACCEL_STARTUP_S
            };
            self.sensor.start(now_s + startup);
        } else if !run && self.sensor.running() {
            self.sensor.stop();
        }
    }

    /// Lets the chip run up to `now_s`: every sample tick updates the data registers,
    /// runs the auxiliary master and fills the FIFO.
    pub fn catch_up(&mut self, now_s: f64) {
        while let Some((t, tick)) = self.sensor.next_tick(now_s) {
            self.on_tick(t, tick);
        }
        self.ak.catch_up(now_s, &mut self.sensor);
    }

    fn put_be(&mut self, reg: u8, values: [i16; 3]) {
        for (i, v) in values.iter().enumerate() {
            let at = usize::from(reg) + 2 * i;
            self.regs[0][at..at + 2].copy_from_slice(&v.to_be_bytes());
        }
    }

    fn on_tick(&mut self, t: f64, tick: Tick) {
        let stuck = t < self.stuck_until_s;
        let cfg = self.sensor.config();
        if tick.gyro && !stuck {
            // XG_OFFS_USR: added to the output, 1/32.768 °/s per LSB [MPU-9250 register map].
            let lsb_per_dps = crate::config::GYRO_LSB_PER_DPS[usize::from(cfg.gyro_fs_sel)];
            let mut c = self.sensor.gyro_counts_f();
            for (i, ci) in c.iter_mut().enumerate() {
                let at = usize::from(b2::XG_OFFS_USRH) + 2 * i;
                let offs = i16::from_be_bytes([self.regs[2][at], self.regs[2][at + 1]]);
                *ci += f64::from(offs) / 32.768 * lsb_per_dps;
            }
            self.put_be(b0::GYRO_XOUT_H, c.map(to_count));
        }
        if tick.accel && !stuck {
            // XA_OFFS: 15-bit, added to the output, 1/1024 g per LSB [MPU-9250 register
            // map]; the per-part trim the register resets to is already in the bias.
            let lsb_per_g = crate::config::ACCEL_LSB_PER_G[usize::from(cfg.accel_fs_sel)];
            let trim = self.sensor.part().accel_offset_trim;
            let mut c = self.sensor.accel_counts_f();
            for (i, (ci, reg)) in c
                .iter_mut()
                .zip([b1::XA_OFFS_H, b1::YA_OFFS_H, b1::ZA_OFFS_H])
                .enumerate()
            {
                let at = usize::from(reg);
                let offs = i16::from_be_bytes([self.regs[1][at], self.regs[1][at + 1]]) >> 1;
                *ci += f64::from(offs - trim[i]) / 1024.0 * lsb_per_g;
            }
            self.put_be(b0::ACCEL_XOUT_H, c.map(to_count));
        }
        if !tick.sample {
            return;
        }
        if !stuck && self.r(0, b0::PWR_MGMT_1) & b0::TEMP_DIS == 0 {
            let tc = self.sensor.temp_counts(t);
            self.regs[0][usize::from(b0::TEMP_OUT_H)..=usize::from(b0::TEMP_OUT_L)]
                .copy_from_slice(&tc.to_be_bytes());
        }
        self.regs[0][usize::from(b0::INT_STATUS_1)] |= 0x01;
        self.regs[0][usize::from(b0::DATA_RDY_STATUS)] |= 0x01;
        if cfg.gyro_on {
            self.regs[0][usize::from(b0::INT_STATUS)] |= b0::PLL_RDY_INT;
        }
        let user = self.r(0, b0::USER_CTRL);
        if user & b0::I2C_MST_EN != 0 {
            self.aux_master(t);
        }
        if user & b0::FIFO_EN != 0 {
            if self.fifo_armed {
                self.fifo_armed = false;
                self.fifo_first_tick = Some(tick.index);
            }
            self.fifo_push_packet();
        }
    }

    /// One cycle of the auxiliary I2C master: SLV0..SLV3 as configured, then a pending
    /// SLV4 single-byte transfer.
    fn aux_master(&mut self, t: f64) {
        self.ak.catch_up(t, &mut self.sensor);
        self.mst_cycles += 1;
        let delay_ctrl = self.r(3, b3::I2C_MST_DELAY_CTRL);
        let dly = u64::from(self.r(3, b3::I2C_SLV4_CTRL) & b3::SLV4_DLY);
        let mut offset = 0usize;
        for n in 0..4u8 {
            let base = b3::I2C_SLV0_ADDR + 4 * n;
            let addr = self.r(3, base);
            let reg = self.r(3, base + 1);
            let ctrl = self.r(3, base + 2);
            let dout = self.r(3, base + 3);
            if ctrl & b3::SLV_EN == 0 {
                continue;
            }
            let len = usize::from(ctrl & b3::SLV_LENG);
            let skip = delay_ctrl & (1 << n) != 0 && !self.mst_cycles.is_multiple_of(1 + dly);
            let here = (addr & 0x7F) == AK_ADDRESS && self.ak.present;
            if addr & b3::SLV_RNW != 0 {
                if !skip {
                    if here {
                        let mut buf = [0u8; 15];
                        let reg = (ctrl & b3::SLV_REG_DIS == 0).then_some(reg);
                        self.ak.read(reg, &mut buf[..len]);
                        let start = usize::from(b0::EXT_SLV_SENS_DATA_00) + offset;
                        let end = (start + len).min(usize::from(b0::EXT_SLV_SENS_DATA_23) + 1);
                        self.regs[0][start..end].copy_from_slice(&buf[..end - start]);
                    } else {
                        self.regs[0][usize::from(b0::I2C_MST_STATUS)] |= 1 << n;
                    }
                }
                offset += len;
            } else if !skip {
                if here {
                    self.ak.write(reg, &[dout], t);
                } else {
                    self.regs[0][usize::from(b0::I2C_MST_STATUS)] |= 1 << n;
                }
            }
        }
        let ctrl4 = self.r(3, b3::I2C_SLV4_CTRL);
        if ctrl4 & b3::SLV_EN != 0 {
            let addr = self.r(3, b3::I2C_SLV4_ADDR);
            let reg = self.r(3, b3::I2C_SLV4_REG);
            let here = (addr & 0x7F) == AK_ADDRESS && self.ak.present;
            let mut status = b0::I2C_SLV4_DONE;
            if !here {
                status |= 1 << 4;
            } else if addr & b3::SLV_RNW != 0 {
                let mut b = [0u8];
                let reg = (ctrl4 & b3::SLV_REG_DIS == 0).then_some(reg);
                self.ak.read(reg, &mut b);
                self.regs[3][usize::from(b3::I2C_SLV4_DI)] = b[0];
            } else {
                let dout = self.r(3, b3::I2C_SLV4_DO);
                self.ak.write(reg, &[dout], t);
            }
            self.regs[3][usize::from(b3::I2C_SLV4_CTRL)] &= !b3::SLV_EN;
            self.regs[0][usize::from(b0::I2C_MST_STATUS)] |= status;
            if ctrl4 & b3::SLV4_INT_EN != 0 {
                self.regs[0][usize::from(b0::INT_STATUS)] |= b0::I2C_MST_INT;
            }
        }
    }

    /// The FIFO packet per FIFO_EN_1/2 (shared contract 2): accel X/Y/Z, gyro X/Y/Z (each
    /// axis as enabled), temperature, then the enabled slaves' EXT_SLV_SENS_DATA bytes.
    fn fifo_push_packet(&mut self) {
        self.fifo_samples += 1;
        if self.r(0, b0::FIFO_RST) & 0x1F != 0 {
            return;
        }
        let en2 = self.r(0, b0::FIFO_EN_2);
        let en1 = self.r(0, b0::FIFO_EN_1);
        let mut p = [0u8; 6 + 6 + 2 + 24];
        let mut n = 0;
        let mut take = |regs: &[u8], p: &mut [u8; 38]| {
            p[n..n + regs.len()].copy_from_slice(regs);
            n += regs.len();
        };
        let b = &self.regs[0];
        if en2 & b0::ACCEL_FIFO_EN != 0 {
            take(&b[0x2D..0x33], &mut p);
        }
        for (bit, at) in [
            (b0::GYRO_X_FIFO_EN, 0x33),
            (b0::GYRO_Y_FIFO_EN, 0x35),
            (b0::GYRO_Z_FIFO_EN, 0x37),
        ] {
            if en2 & bit != 0 {
                take(&b[at..at + 2], &mut p);
            }
        }
        if en2 & b0::TEMP_FIFO_EN != 0 {
            take(&b[0x39..0x3B], &mut p);
        }
        let mut offset = 0usize;
        for s in 0..4u8 {
            let ctrl = self.regs[3][usize::from(b3::I2C_SLV0_ADDR + 4 * s + 2)];
            if ctrl & b3::SLV_EN == 0 {
                continue;
            }
            let len = usize::from(ctrl & b3::SLV_LENG);
            if en1 & (1 << s) != 0 {
                let start = usize::from(b0::EXT_SLV_SENS_DATA_00) + offset;
                let end = (start + len).min(usize::from(b0::EXT_SLV_SENS_DATA_23) + 1);
                take(&b[start..end], &mut p);
            }
            offset += len;
        }
        if n == 0 {
            return;
        }
        let snapshot = self.r(0, b0::FIFO_MODE) & 0x1F != 0;
        if snapshot {
            if self.fifo.len() + n > FIFO_SIZE {
                self.fifo_dropped += 1;
                self.regs[0][usize::from(b0::INT_STATUS_2)] |= 0x01;
                return;
            }
            self.fifo.extend(&p[..n]);
        } else {
            self.fifo.extend(&p[..n]);
            if self.fifo.len() > FIFO_SIZE {
                let excess = self.fifo.len() - FIFO_SIZE;
                self.fifo.drain(..excess);
                self.fifo_dropped += 1;
                self.regs[0][usize::from(b0::INT_STATUS_2)] |= 0x01;
            }
        }
    }

    fn clear_on_read(&mut self, reg: u8) -> u8 {
        let v = self.regs[0][usize::from(reg)];
        self.regs[0][usize::from(reg)] = 0;
        v
    }

    /// Reads one register at the pointer, with the chip's side effects.
    pub fn read_reg(&mut self, reg: u8) -> u8 {
        if reg == REG_BANK_SEL {
            return self.bank << 4;
        }
        if self.bank != 0 {
            return self.regs[usize::from(self.bank)][usize::from(reg)];
        }
        match reg {
            b0::INT_STATUS
            | b0::INT_STATUS_1
            | b0::INT_STATUS_2
            | b0::INT_STATUS_3
            | b0::DATA_RDY_STATUS
            | b0::I2C_MST_STATUS => self.clear_on_read(reg),
            b0::FIFO_COUNTH => {
                let n = self.fifo.len() as u16;
                self.count_latch = Some(n);
                ((n >> 8) & 0x1F) as u8
            }
            b0::FIFO_COUNTL => {
                let n = self.count_latch.take().unwrap_or(self.fifo.len() as u16);
                (n & 0xFF) as u8
            }
            b0::FIFO_R_W => {
                if let Some(b) = self.fifo.pop_front() {
                    self.last_fifo_byte = b;
                }
                self.last_fifo_byte
            }
            _ => self.regs[0][usize::from(reg)],
        }
    }

    fn lp_exempt(&self, reg: u8) -> bool {
        self.bank == 0
            && matches!(
                reg,
                b0::LP_CONFIG
                    | b0::PWR_MGMT_1
                    | b0::PWR_MGMT_2
                    | b0::INT_PIN_CFG
                    | b0::INT_ENABLE
                    | b0::FIFO_COUNTH
                    | b0::FIFO_COUNTL
                    | b0::FIFO_R_W
                    | b0::FIFO_CFG
            )
    }

    /// Writes one register, with the chip's side effects; writes the chip would ignore
    /// (read-only registers, most registers while LP_EN is set) are ignored.
    pub fn write_reg(&mut self, reg: u8, v: u8, now_ns: u64) {
        let now_s = now_ns as f64 * 1e-9;
        if reg == REG_BANK_SEL {
            let to = (v >> 4) & 3;
            self.notes.push(Note::BankSwitch {
                from: self.bank,
                to,
            });
            self.bank = to;
            return;
        }
        if self.r(0, b0::PWR_MGMT_1) & b0::LP_EN != 0 && !self.lp_exempt(reg) {
            return;
        }
        let bank = usize::from(self.bank);
        let at = usize::from(reg);
        match (self.bank, reg) {
            (0, b0::PWR_MGMT_1) => {
                if v & b0::DEVICE_RESET != 0 {
                    self.reset(now_ns);
                } else {
                    self.regs[0][at] = v;
                    self.update_power(now_s);
                }
            }
            (0, b0::PWR_MGMT_2) => {
                self.regs[0][at] = v;
                self.update_power(now_s);
            }
            (0, b0::USER_CTRL) => {
                let was = self.regs[0][at];
                if v & b0::FIFO_EN != 0 && was & b0::FIFO_EN == 0 {
                    self.fifo_armed = true;
                    self.fifo_samples = 0;
                    self.fifo_dropped = 0;
                }
                // The reset bits clear themselves.
                self.regs[0][at] = v & !(b0::DMP_RST | b0::SRAM_RST | b0::I2C_MST_RST);
            }
            (0, b0::FIFO_RST) => {
                self.regs[0][at] = v;
                if v & 0x1F != 0 {
                    self.fifo.clear();
                    self.count_latch = None;
                }
            }
            (0, b0::FIFO_R_W) => {
                if self.fifo.len() < FIFO_SIZE {
                    self.fifo.push_back(v);
                }
            }
            (
                0,
                b0::WHO_AM_I
                | b0::I2C_MST_STATUS
                | b0::INT_STATUS
                | b0::INT_STATUS_1
                | b0::INT_STATUS_2
                | b0::INT_STATUS_3
                | b0::DELAY_TIMEH
                | b0::DELAY_TIMEL
                | b0::ACCEL_XOUT_H..=b0::EXT_SLV_SENS_DATA_23
                | b0::FIFO_COUNTH
                | b0::FIFO_COUNTL
                | b0::DATA_RDY_STATUS,
            )
            | (1, b1::TIMEBASE_CORRECTION_PLL) => {}
            (2, _) => {
                self.regs[2][at] = v;
                self.update_power(now_s);
            }
            _ => self.regs[bank][at] = v,
        }
    }

    /// The register pointer after an access: auto-increment, except that FIFO_R_W bursts
    /// stay on FIFO_R_W.
    fn advance(&mut self) {
        if !(self.bank == 0 && self.pointer == b0::FIFO_R_W) {
            self.pointer = (self.pointer + 1) & 0x7F;
        }
    }

    /// A write segment: the first byte sets the pointer, the rest are written from it.
    pub fn write_segment(&mut self, bytes: &[u8], now_ns: u64) {
        let Some((&reg, data)) = bytes.split_first() else {
            return;
        };
        self.pointer = reg & 0x7F;
        for &v in data {
            self.write_reg(self.pointer, v, now_ns);
            self.advance();
        }
    }

    /// A read segment from the pointer.
    pub fn read_segment(&mut self, buf: &mut [u8]) {
        for b in buf {
            *b = self.read_reg(self.pointer);
            self.advance();
        }
    }

    /// Whether the host bus reaches the AK09916 directly (BYPASS_EN with the master off).
    pub fn bypass(&self) -> bool {
        self.r(0, b0::INT_PIN_CFG) & b0::BYPASS_EN != 0
            && self.r(0, b0::USER_CTRL) & b0::I2C_MST_EN == 0
    }
}
