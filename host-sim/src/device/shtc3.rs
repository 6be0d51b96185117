//! The Sense HAT (B)'s SHTC3 humidity and temperature sensor at 0x70 (Sensirion SHTC3
//! datasheet), noise-free: the temperature follows the die temperature profile, the
//! relative humidity is a constant 45 % (*assumed*).
//!
//! Modelled: 16-bit commands wake-up 0x3517, sleep 0xB098 (then only wake-up is obeyed),
//! soft reset 0x805D, read ID 0xEFC8 (0x0887), and the eight measurement commands (normal
//! or low power, temperature or humidity first, with or without clock stretching); results
//! with CRC-8 (polynomial 0x31, init 0xFF) after 12.1 ms (normal) or 0.8 ms (low power).
//! Reading before the result is ready NACKs the address without clock stretching; with
//! it the read waits (the clock advances to the result).

/// Relative humidity the model reports, %.
pub const HUMIDITY_PCT: f64 = 45.0;

/// CRC-8 of the SHTC3 (poly 0x31, init 0xFF).
#[must_use]
pub fn crc8(data: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for &b in data {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x31
            } else {
                crc << 1
            };
        }
    }
    crc
}

fn word(v: u16) -> [u8; 3] {
    let b = v.to_be_bytes();
    [b[0], b[1], crc8(&b)]
}

#[derive(Debug, Clone, Default)]
pub(crate) struct Shtc3 {
    asleep: bool,
    /// Bytes to read, and the time they are ready, s.
    out: Vec<u8>,
    ready_s: f64,
    stretch: bool,
    pos: usize,
    /// Pending measurement: (temperature first, ready time).
    pending: Option<bool>,
}

/// What a read must do first.
pub(crate) enum ReadGate {
    Ready,
    /// NACK the address.
    Nack,
    /// Clock stretching: wait until this time, s.
    WaitUntil(f64),
}

impl Shtc3 {
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the address is acknowledged for this write.
    pub fn command(&mut self, bytes: &[u8], now_s: f64) {
        let [hi, lo] = match bytes {
            [h, l, ..] => [*h, *l],
            _ => return,
        };
        let cmd = u16::from_be_bytes([hi, lo]);
        if self.asleep {
            if cmd == 0x3517 {
                self.asleep = false;
            }
            return;
        }
        // (temperature first, low power, clock stretching)
        let meas = match cmd {
            0x7866 => Some((true, false, false)),
            0x58E0 => Some((false, false, false)),
            0x7CA2 => Some((true, false, true)),
            0x5C24 => Some((false, false, true)),
            0x609C => Some((true, true, false)),
            0x401A => Some((false, true, false)),
            0x6458 => Some((true, true, true)),
            0x44DE => Some((false, true, true)),
            _ => None,
        };
        match (cmd, meas) {
            (_, Some((t_first, low_power, stretch))) => {
                self.out.clear();
                self.pos = 0;
                self.pending = Some(t_first);
                self.stretch = stretch;
                self.ready_s = now_s + if low_power { 0.0008 } else { 0.0121 };
            }
            (0xEFC8, None) => {
                self.out = word(0x0887).to_vec();
                self.pos = 0;
                self.pending = None;
                self.ready_s = now_s;
            }
            (0xB098, None) => self.asleep = true,
            (0x805D, None) => *self = Self::new(),
            _ => {}
        }
    }

    /// Whether a read may proceed now.
    pub fn gate(&self, now_s: f64) -> ReadGate {
        if self.asleep {
            return ReadGate::Nack;
        }
        if now_s >= self.ready_s {
            ReadGate::Ready
        } else if self.stretch {
            ReadGate::WaitUntil(self.ready_s)
        } else {
            ReadGate::Nack
        }
    }

    /// Reads result bytes (0xFF past the end); `temp_c` is the temperature at the time the
    /// measurement completed.
    pub fn read(&mut self, buf: &mut [u8], temp_c: f64) {
        if let Some(t_first) = self.pending.take() {
            let st = ((temp_c + 45.0) / 175.0 * 65536.0)
                .round()
                .clamp(0.0, 65535.0) as u16;
            let srh = (HUMIDITY_PCT / 100.0 * 65536.0).round().clamp(0.0, 65535.0) as u16;
            let (a, b) = if t_first { (st, srh) } else { (srh, st) };
            self.out = [word(a), word(b)].concat();
            self.pos = 0;
        }
        for byte in buf {
            *byte = self.out.get(self.pos).copied().unwrap_or(0xFF);
            self.pos += 1;
        }
    }

    /// When the pending measurement completes, s.
    pub fn ready_s(&self) -> f64 {
        self.ready_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_matches_the_datasheet_example() {
        // SHTC3 datasheet: CRC of 0xBEEF is 0x92.
        assert_eq!(crc8(&[0xBE, 0xEF]), 0x92);
    }
}
