//! The Sense HAT (B)'s LPS22HB barometer at 0x5C (ST DocID027083), noise-free: the pressure
//! follows the board's height through the standard atmosphere, the temperature the die's
//! temperature profile.
//!
//! Modelled: WHO_AM_I (0x0F) = 0xB1, CTRL_REG1 ODR (power-down/one-shot, 1/10/25/50/75 Hz),
//! CTRL_REG2 (ONE_SHOT, SWRESET, IF_ADD_INC, reset value 0x10), STATUS (P_DA, T_DA, P_OR,
//! T_OR), PRESS_OUT_XL/L/H (24-bit, 4096 LSB/hPa) and TEMP_OUT_L/H (100 LSB/°C); reading
//! PRESS_OUT_H / TEMP_OUT_H clears P_DA / T_DA. Not modelled: FIFO, interrupts, the
//! low-pass filter, reference pressure.

/// Sea-level pressure the model uses, hPa.
pub const SEA_LEVEL_HPA: f64 = 1013.25;

const WHO_AM_I: u8 = 0x0F;
const CTRL_REG1: u8 = 0x10;
const CTRL_REG2: u8 = 0x11;
const STATUS: u8 = 0x27;
const PRESS_OUT_XL: u8 = 0x28;
const PRESS_OUT_H: u8 = 0x2A;
const TEMP_OUT_L: u8 = 0x2B;
const TEMP_OUT_H: u8 = 0x2C;

/// Pressure of the standard atmosphere at height `h_m` above sea level, hPa.
#[must_use]
pub fn pressure_hpa(h_m: f64) -> f64 {
    SEA_LEVEL_HPA * (1.0 - 2.255_77e-5 * h_m).powf(5.255_88)
}

#[derive(Debug, Clone)]
pub(crate) struct Lps22hb {
    regs: [u8; 0x40],
    pointer: u8,
    /// Next conversion time, s (continuous mode).
    next_s: Option<f64>,
    one_shot_at: Option<f64>,
}

impl Lps22hb {
    pub fn new() -> Self {
        let mut regs = [0u8; 0x40];
        regs[usize::from(WHO_AM_I)] = 0xB1;
        regs[usize::from(CTRL_REG2)] = 0x10;
        Self {
            regs,
            pointer: 0,
            next_s: None,
            one_shot_at: None,
        }
    }

    fn period_s(&self) -> Option<f64> {
        match (self.regs[usize::from(CTRL_REG1)] >> 4) & 7 {
            1 => Some(1.0),
            2 => Some(0.1),
            3 => Some(0.04),
            4 => Some(0.02),
            5 => Some(1.0 / 75.0),
            _ => None,
        }
    }

    fn convert(&mut self, height_m: f64, temp_c: f64) {
        let s = &mut self.regs;
        let st = usize::from(STATUS);
        if s[st] & 0x01 != 0 {
            s[st] |= 0x10;
        }
        if s[st] & 0x02 != 0 {
            s[st] |= 0x20;
        }
        let p = (pressure_hpa(height_m) * 4096.0).round() as i32;
        let pb = p.to_le_bytes();
        s[usize::from(PRESS_OUT_XL)..=usize::from(PRESS_OUT_H)].copy_from_slice(&pb[..3]);
        let t = (temp_c * 100.0).round().clamp(-32768.0, 32767.0) as i16;
        s[usize::from(TEMP_OUT_L)..=usize::from(TEMP_OUT_H)].copy_from_slice(&t.to_le_bytes());
        s[st] |= 0x03;
    }

    /// Completes conversions due by `t_s`; `env(t)` gives (height m, temperature °C).
    pub fn catch_up(&mut self, t_s: f64, env: &dyn Fn(f64) -> (f64, f64)) {
        if let Some(at) = self.one_shot_at
            && at <= t_s
        {
            let (h, c) = env(at);
            self.convert(h, c);
            self.one_shot_at = None;
            self.regs[usize::from(CTRL_REG2)] &= !0x01;
        }
        while let (Some(next), Some(period)) = (self.next_s, self.period_s()) {
            if next > t_s {
                break;
            }
            let (h, c) = env(next);
            self.convert(h, c);
            self.next_s = Some(next + period);
        }
    }

    fn advance(&mut self) {
        if self.regs[usize::from(CTRL_REG2)] & 0x10 != 0 {
            self.pointer = (self.pointer + 1) & 0x3F;
        }
    }

    pub fn write_segment(&mut self, bytes: &[u8], now_s: f64) {
        let Some((&reg, data)) = bytes.split_first() else {
            return;
        };
        self.pointer = reg & 0x3F;
        for &v in data {
            match self.pointer {
                CTRL_REG1 => {
                    self.regs[usize::from(CTRL_REG1)] = v;
                    self.next_s = self.period_s().map(|p| now_s + p);
                }
                CTRL_REG2 => {
                    if v & 0x04 != 0 {
                        *self = Self::new();
                        return;
                    }
                    self.regs[usize::from(CTRL_REG2)] = v;
                    if v & 0x01 != 0 && self.period_s().is_none() {
                        // One conversion takes about 1/75 s.
                        self.one_shot_at = Some(now_s + 1.0 / 75.0);
                    }
                }
                WHO_AM_I | STATUS..=TEMP_OUT_H => {}
                r => self.regs[usize::from(r)] = v,
            }
            self.advance();
        }
    }

    pub fn read_segment(&mut self, buf: &mut [u8]) {
        for b in buf {
            let r = self.pointer;
            *b = self.regs[usize::from(r)];
            match r {
                PRESS_OUT_H => self.regs[usize::from(STATUS)] &= !0x11,
                TEMP_OUT_H => self.regs[usize::from(STATUS)] &= !0x22,
                _ => {}
            }
            self.advance();
        }
    }
}
