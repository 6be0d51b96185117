//! The FIFO: capture every sample at the configured rate, read it in bursts of whole
//! packets, never hand out a misaligned one, and count what an overflow lost.
//!
//! The FIFO runs in snapshot mode (`FIFO_MODE = 1`): when it is full, new samples are
//! dropped rather than overwriting old ones. That keeps what is stored aligned on packet
//! boundaries from the last reset, so after an overflow the stored packets are still
//! delivered, the FIFO is reset (which restarts it on a packet boundary), and the samples
//! dropped in between are counted as lost.

use embedded_hal::i2c::{Error as _, ErrorKind, I2c, NoAcknowledgeSource};

use crate::register_address::{BitFlags, Register};
use crate::sample::Sample;
use crate::types::{ConfigError, SamplesLost};
use crate::{Error, FifoState, Icm20948};

/// FIFO size, bytes (DS-000189 §4.16; the datasheet adds that the size "will vary
/// depending on DMP feature-set", and this driver does not use the DMP). With the default
/// 12-byte packets it holds 42 samples: 187 ms at 225 Hz.
pub const FIFO_SIZE_BYTES: usize = 512;

/// The chip did not acknowledge its address: nothing was transferred.
pub(crate) fn address_nack<I: I2c>(e: &I::Error) -> bool {
    e.kind() == ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
}

/// What one [`read_fifo`](Icm20948::read_fifo) did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FifoRead {
    /// Whole packets now at the start of the caller's buffer.
    pub packets: usize,
    /// `packets` × packet length.
    pub bytes: usize,
    /// The sample index of the first packet; the others follow without gaps.
    pub first_index: u64,
    /// The FIFO had filled up: samples after these packets were lost and the FIFO was
    /// reset.
    pub overflow: bool,
    /// Samples lost, which the indices skip. After an overflow they were lost after these
    /// packets (the next read's first index is that much later); after a
    /// [resynchronisation](Self::resynchronised), which delivers no packets, before
    /// `first_index`. Without the time since the previous read this is a lower bound (the
    /// whole packets that did not fit the buffer, plus one, for an overflow; what was left
    /// pending, perhaps 0, for a resynchronisation); with it, the number the sensor
    /// produced in that time minus those delivered.
    pub lost_samples: u32,
    /// Whole packets left in the FIFO because the buffer was full (no overflow).
    pub pending_packets: usize,
    /// A previous read failed in the middle of its burst, so bytes may have left the FIFO
    /// unseen: the FIFO was reset before this read (a new packet boundary) and what it held
    /// is counted in `lost_samples` (estimated as for an overflow).
    pub resynchronised: bool,
}

impl FifoRead {
    /// An error if samples were lost (an overflow or a resynchronisation), for callers that
    /// treat that as one; the packets read are still in the buffer either way.
    ///
    /// ```
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// let read = imu_driver::FifoRead { packets: 42, overflow: true, lost_samples: 3, ..Default::default() };
    /// let err = read.check().unwrap_err();
    /// assert_eq!(err.to_string(), "the ICM-20948 FIFO overflowed: about 3 samples lost after the packets read");
    /// imu_driver::FifoRead::default().check()?; // nothing lost
    /// # Ok(())
    /// # }
    /// ```
    ///
    /// # Errors
    /// [`SamplesLost`] when `overflow` or `resynchronised` is set.
    pub fn check(&self) -> Result<(), SamplesLost> {
        if self.overflow || self.resynchronised {
            Err(SamplesLost {
                lost_samples: self.lost_samples,
                resynchronised: self.resynchronised,
            })
        } else {
            Ok(())
        }
    }
}

impl<I2C, E> Icm20948<I2C>
where
    I2C: I2c<Error = E>,
{
    /// Starts the FIFO with the configured contents (accel + gyro, and the temperature
    /// and magnetometer bytes if [`Config::fifo`](crate::Config::fifo) asks for them):
    /// selects them in `FIFO_EN_1`/`FIFO_EN_2`, resets the FIFO, clears a stale overflow
    /// flag, then sets `USER_CTRL.FIFO_EN`. Sample indices restart at 0: sample 0 is the
    /// first the chip takes after this returns, within one sample period (on a host clock,
    /// take the time just after this call as sample 0's, to within one period).
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if the configuration has no FIFO; [`Error::I2c`] on a bus
    /// error.
    pub fn enable_fifo(&mut self) -> Result<(), Error<E>> {
        let Some(contents) = self.config.fifo else {
            return Err(Error::InvalidConfig(ConfigError::FifoDisabled));
        };
        let en1 = if contents.magnetometer {
            BitFlags::SLV_0_FIFO_EN
        } else {
            0
        };
        let en2 = BitFlags::ACCEL_FIFO_EN
            | BitFlags::GYRO_XYZ_FIFO_EN
            | if contents.temperature {
                BitFlags::TEMP_FIFO_EN
            } else {
                0
            };
        self.fifo.enabled = false;
        if en1 != self.regs.fifo_en_1 {
            self.write_reg(Register::FIFO_EN_1, en1)?;
            self.regs.fifo_en_1 = en1;
        }
        if en2 != self.regs.fifo_en_2 {
            self.write_reg(Register::FIFO_EN_2, en2)?;
            self.regs.fifo_en_2 = en2;
        }
        self.pulse_fifo_reset()?;
        self.read_reg(Register::INT_STATUS_2)?;
        let user_ctrl = self.regs.user_ctrl | BitFlags::FIFO_EN;
        self.write_reg(Register::USER_CTRL, user_ctrl)?;
        self.regs.user_ctrl = user_ctrl;
        self.fifo = FifoState {
            enabled: true,
            ..FifoState::OFF
        };
        Ok(())
    }

    /// Stops the FIFO (`USER_CTRL.FIFO_EN = 0`, nothing selected in `FIFO_EN_1/2`).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn disable_fifo(&mut self) -> Result<(), Error<E>> {
        self.fifo.enabled = false;
        let user_ctrl = self.regs.user_ctrl & !BitFlags::FIFO_EN;
        self.write_reg(Register::USER_CTRL, user_ctrl)?;
        self.regs.user_ctrl = user_ctrl;
        if self.regs.fifo_en_1 != 0 {
            self.write_reg(Register::FIFO_EN_1, 0)?;
            self.regs.fifo_en_1 = 0;
        }
        if self.regs.fifo_en_2 != 0 {
            self.write_reg(Register::FIFO_EN_2, 0)?;
            self.regs.fifo_en_2 = 0;
        }
        Ok(())
    }

    /// Empties the FIFO; a new capture starts and sample indices restart at 0.
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn reset_fifo(&mut self) -> Result<(), Error<E>> {
        self.pulse_fifo_reset()?;
        self.fifo.next_index = 0;
        self.fifo.pending_packets = 0;
        self.fifo.resync = false;
        self.fifo.unread_s = 0.0;
        Ok(())
    }

    /// Bytes in the FIFO (`FIFO_COUNTH/L`, read as one burst so the count is latched).
    ///
    /// # Errors
    /// [`Error::I2c`] on a bus error.
    pub fn fifo_count(&mut self) -> Result<u16, Error<E>> {
        let mut b = [0; 2];
        self.read_regs(Register::FIFO_COUNTH, &mut b)?;
        Ok(u16::from_be_bytes([b[0] & 0x1F, b[1]]))
    }

    /// Reads every whole packet in the FIFO that fits `buf` (bursts from `FIFO_R_W`, as few
    /// as [`max_burst_len`](Self::max_burst_len) allows: normally two transactions in all,
    /// the count and the data). Decode them with [`fifo_decoder`](Self::fifo_decoder), or
    /// use [`read_fifo_samples`](Self::read_fifo_samples).
    ///
    /// A partial packet is left in the FIFO for the next read, so packets are never
    /// misaligned. If the count leaves no room for another packet, `INT_STATUS_2` is read;
    /// on overflow the stored packets are delivered, the FIFO is reset, and the lost samples
    /// are counted: pass `since_last_read_s`, the time since the previous `read_fifo`, to
    /// have them estimated from the corrected output data rate (see
    /// [`FifoRead::lost_samples`]). With that time, a full FIFO that holds two or more
    /// samples fewer than the clock produced is also treated as an overflow, should the
    /// chip's flag not be set.
    ///
    /// Bus faults never misalign a packet either. A count larger than the FIFO, not a whole
    /// number of packets, or larger than the clock can have produced since the previous read
    /// (perhaps a corrupted transfer), is read again and the smaller of the two believed;
    /// with the time, no more packets are read than the clock can have produced (plus 1 and
    /// 6 % for the host's timing). If the data burst fails, some bytes may already have left the FIFO, so
    /// the next call resets the FIFO first and reports the samples it held as lost
    /// ([`FifoRead::resynchronised`]); a failure that the chip did not acknowledge at its
    /// address (`NoAcknowledge(Address)`: nothing was transferred) needs no reset. The time
    /// of failed calls counts towards the next estimate of lost samples.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if the FIFO is not enabled or `buf` cannot hold one packet;
    /// [`Error::I2c`] on a bus error.
    pub fn read_fifo(
        &mut self,
        buf: &mut [u8],
        since_last_read_s: Option<f32>,
    ) -> Result<FifoRead, Error<E>> {
        let layout = match self.config.fifo_layout() {
            Some(layout) if self.fifo.enabled => layout,
            _ => return Err(Error::InvalidConfig(ConfigError::FifoDisabled)),
        };
        let packet = layout.packet_len();
        if buf.len() < packet {
            return Err(Error::InvalidConfig(ConfigError::BufferTooSmall(packet)));
        }
        if self.max_burst_len < packet {
            return Err(Error::InvalidConfig(ConfigError::BurstTooShort(packet)));
        }

        let since_s = match since_last_read_s {
            Some(t) if t.is_finite() && t > 0.0 => Some(t + self.fifo.unread_s),
            _ => None,
        };
        let result = self.read_fifo_inner(buf, packet, since_s);
        match &result {
            Ok(_) => self.fifo.unread_s = 0.0,
            Err(_) => {
                if let Some(t) = since_last_read_s.filter(|t| t.is_finite() && *t > 0.0) {
                    self.fifo.unread_s += t;
                }
            }
        }
        result
    }

    fn read_fifo_inner(
        &mut self,
        buf: &mut [u8],
        packet: usize,
        since_s: Option<f32>,
    ) -> Result<FifoRead, Error<E>> {
        // Samples the sensor produced since the previous read, by its corrected clock.
        let produced =
            since_s.map(|t| crate::round_i64(f64::from(t) * f64::from(self.odr_hz())) as u64);
        if self.fifo.resync {
            return self.resynchronise(produced);
        }
        let mut count = usize::from(self.fifo_count()?);
        // At most the packets the clock can have produced, with a margin for the host's
        // timing: reading past the end of the FIFO returns garbage, reading less is always
        // safe (the rest waits for the next read).
        let expected = produced.map_or(usize::MAX, |p| {
            let p = p.saturating_add(self.fifo.pending_packets as u64);
            usize::try_from(p).unwrap_or(usize::MAX)
        });
        let most = expected.saturating_add(1 + expected / 16);
        // More than the FIFO holds or the clock produced, or not whole packets: perhaps a
        // corrupted transfer (one flipped bit changes the count by a power of two, never by
        // whole packets of 12 or 23 bytes). Read it again and believe the smaller (a count
        // too small only delays packets; a true count only grows between the two reads). If
        // that is still not whole packets, both reads may be corrupted: no more packets than
        // the clock produced, without the margin.
        let mut cap = most;
        if count > FIFO_SIZE_BYTES || count % packet != 0 || count / packet > most {
            count = count.min(usize::from(self.fifo_count()?));
            if count % packet != 0 {
                cap = expected;
            }
        }
        // Nothing beyond that is believed, not even a full FIFO (so a corrupted count cannot
        // pass for an overflow either).
        let count = count
            .min(FIFO_SIZE_BYTES)
            .min(cap.saturating_mul(packet).saturating_add(packet - 1));
        let whole = count / packet;
        let no_room = count + packet > FIFO_SIZE_BYTES;
        // Overflow: the chip says so, or (in case its flag is not to be trusted) a full FIFO
        // holds at least two samples fewer than the clock produced.
        let overflow = no_room
            && (self.read_reg(Register::INT_STATUS_2)? & BitFlags::FIFO_OVERFLOW != 0
                || produced.is_some_and(|p| {
                    p.saturating_add(self.fifo.pending_packets as u64) >= whole as u64 + 2
                }));
        let packets = whole.min(buf.len() / packet);
        let bytes = packets * packet;
        let chunk = self.max_burst_len / packet * packet;
        for part in buf[..bytes].chunks_mut(chunk) {
            if let Err(e) = self.read_regs(Register::FIFO_R_W, part) {
                // Unless the chip never acknowledged, bytes may have been popped unseen.
                let untouched = matches!(&e, Error::I2c(b) if address_nack::<I2C>(b));
                if !untouched {
                    self.fifo.resync = true;
                }
                return Err(e);
            }
        }

        let first_index = self.fifo.next_index;
        let mut read = FifoRead {
            packets,
            bytes,
            first_index,
            ..FifoRead::default()
        };
        if overflow {
            // Drop whatever is left (whole packets that did not fit, a partial one) so the
            // FIFO restarts on a packet boundary.
            self.pulse_fifo_reset()?;
            let lower = (whole - packets + 1) as u64;
            let estimate = produced.map_or(0, |p| {
                p.saturating_add(self.fifo.pending_packets as u64)
                    .saturating_sub(packets as u64)
            });
            let lost = lower.max(estimate);
            read.overflow = true;
            read.lost_samples = u32::try_from(lost).unwrap_or(u32::MAX);
            self.fifo.pending_packets = 0;
            self.fifo.next_index = first_index
                .saturating_add(packets as u64)
                .saturating_add(lost);
        } else {
            read.pending_packets = whole - packets;
            self.fifo.pending_packets = read.pending_packets;
            self.fifo.next_index = first_index.saturating_add(packets as u64);
        }
        Ok(read)
    }

    /// [`read_fifo`](Self::read_fifo), then decodes the packets into `out`; reads no more
    /// packets than `out` has slots. Returns what was read; `out[..read.packets]` holds the
    /// samples.
    ///
    /// # Errors
    /// As [`read_fifo`](Self::read_fifo).
    pub fn read_fifo_samples(
        &mut self,
        buf: &mut [u8],
        out: &mut [Sample],
        since_last_read_s: Option<f32>,
    ) -> Result<FifoRead, Error<E>> {
        let packet = self.fifo_decoder().layout().packet_len();
        let cap = buf.len().min(out.len().saturating_mul(packet));
        let read = self.read_fifo(&mut buf[..cap], since_last_read_s)?;
        self.fifo_decoder()
            .decode_into(&buf[..read.bytes], read.first_index, out);
        Ok(read)
    }

    /// After a failed burst: resets the FIFO, so the next packet starts on a boundary, and
    /// counts what it held (and what was left pending) as lost.
    fn resynchronise(&mut self, produced: Option<u64>) -> Result<FifoRead, Error<E>> {
        self.pulse_fifo_reset()?;
        self.fifo.resync = false;
        let lost = produced
            .unwrap_or(0)
            .saturating_add(self.fifo.pending_packets as u64);
        let first_index = self.fifo.next_index.saturating_add(lost);
        self.fifo.pending_packets = 0;
        self.fifo.next_index = first_index;
        Ok(FifoRead {
            first_index,
            lost_samples: u32::try_from(lost).unwrap_or(u32::MAX),
            resynchronised: true,
            ..FifoRead::default()
        })
    }

    /// `FIFO_RST`: assert, then release.
    fn pulse_fifo_reset(&mut self) -> Result<(), Error<E>> {
        self.write_reg(Register::FIFO_RST, BitFlags::FIFO_RESET_ALL)?;
        self.write_reg(Register::FIFO_RST, 0)
    }
}
