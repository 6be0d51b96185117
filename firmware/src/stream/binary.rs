//! Binary estimate frames: fixed layout (postcard with fixed-width integers), CRC-32, COBS.
//!
//! One frame on the wire is
//!
//! ```text
//! 0x00 | COBS(payload[0..84] ++ crc32_le(payload[0..84])) | 0x00
//! ```
//!
//! 91 bytes in all. The payload is [`PAYLOAD_LEN`] = 84 bytes, every field little-endian:
//!
//! | offset | size | field | type |
//! |---:|---:|---|---|
//! | 0 | 1 | format version, [`VERSION`] = 1 | u8 |
//! | 1 | 1 | frame kind, [`KIND_ESTIMATE`] = 1 | u8 |
//! | 2 | 4 | sequence number | u32 |
//! | 6 | 8 | time since the first sample, ns | u64 |
//! | 14 | 16 | `q_nb` w, x, y, z | 4 × f32 |
//! | 30 | 12 | roll, pitch, yaw, degrees | 3 × f32 |
//! | 42 | 4 | tilt from level, degrees | f32 |
//! | 46 | 12 | position x, y, z, m (ENU) | 3 × f32 |
//! | 58 | 12 | velocity x, y, z, m/s (ENU) | 3 × f32 |
//! | 70 | 2 | flags ([`Flags`]) | u16 |
//! | 72 | 4 | samples processed | u32 |
//! | 76 | 4 | samples lost | u32 |
//! | 80 | 4 | samples duplicated | u32 |
//!
//! followed by the CRC-32/ISO-HDLC (the zlib/Ethernet CRC) of those 84 bytes, little-endian.
//! The leading `0x00` lets a reader resynchronise on the very next frame after garbage; an
//! empty frame (two zeros in a row) is not an error.
//!
//! ```
//! use reckon::estimate::Estimate;
//! use reckon::stream::binary::{FrameDecoder, WIRE_LEN, encode};
//!
//! let e = Estimate { seq: 7, t_ns: 1_000_000, q_nb: [1.0, 0.0, 0.0, 0.0], ..Default::default() };
//! let wire = encode(&e);
//! assert_eq!(wire.len(), WIRE_LEN);
//!
//! let mut decoder = FrameDecoder::new();
//! let mut out = Vec::new();
//! decoder.feed(b"line noise", &mut out); // garbage first: skipped
//! decoder.feed(&wire, &mut out);
//! assert_eq!(out, [e]);
//! assert_eq!(decoder.stats().bad_frames, 1);
//! ```

use postcard::accumulator::{CobsAccumulator, FeedResult};
use serde::{Deserialize, Serialize};

use crate::estimate::{Estimate, Flags};

/// Format version in byte 0 of every payload.
pub const VERSION: u8 = 1;
/// Frame kind in byte 1: a state estimate.
pub const KIND_ESTIMATE: u8 = 1;
/// Payload bytes before the CRC.
pub const PAYLOAD_LEN: usize = 84;
/// Payload plus CRC: the bytes that are COBS-encoded.
pub const FRAME_LEN: usize = PAYLOAD_LEN + 4;
/// Bytes of one frame on the wire: leading zero, COBS (one overhead byte for < 254 bytes),
/// trailing zero.
pub const WIRE_LEN: usize = 1 + FRAME_LEN + 1 + 1;

/// The CRC of every frame: CRC-32/ISO-HDLC (poly 0x04C11DB7 reflected, init and xorout
/// 0xFFFFFFFF), as zlib's `crc32`.
pub const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The payload, in wire order. postcard writes the fields in declaration order, arrays
/// without a length, floats as 4 little-endian bytes and (with `fixint::le`) integers at their
/// full width, so every frame has the same layout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Payload {
    version: u8,
    kind: u8,
    #[serde(with = "postcard::fixint::le")]
    seq: u32,
    #[serde(with = "postcard::fixint::le")]
    t_ns: u64,
    q_nb: [f32; 4],
    euler_deg: [f32; 3],
    tilt_deg: f32,
    position_m: [f32; 3],
    velocity_mps: [f32; 3],
    #[serde(with = "postcard::fixint::le")]
    flags: u16,
    #[serde(with = "postcard::fixint::le")]
    samples: u32,
    #[serde(with = "postcard::fixint::le")]
    lost: u32,
    #[serde(with = "postcard::fixint::le")]
    duplicated: u32,
}

/// Payload and CRC, the unit that is COBS-encoded.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Frame {
    payload: Payload,
    #[serde(with = "postcard::fixint::le")]
    crc: u32,
}

impl Payload {
    fn from_estimate(e: &Estimate) -> Self {
        Self {
            version: VERSION,
            kind: KIND_ESTIMATE,
            seq: e.seq,
            t_ns: e.t_ns,
            q_nb: e.q_nb,
            euler_deg: [e.roll_deg, e.pitch_deg, e.yaw_deg],
            tilt_deg: e.tilt_deg,
            position_m: e.position_m,
            velocity_mps: e.velocity_mps,
            flags: e.flags.0,
            samples: e.samples,
            lost: e.lost,
            duplicated: e.duplicated,
        }
    }

    fn to_estimate(self) -> Estimate {
        Estimate {
            seq: self.seq,
            t_ns: self.t_ns,
            q_nb: self.q_nb,
            roll_deg: self.euler_deg[0],
            pitch_deg: self.euler_deg[1],
            yaw_deg: self.euler_deg[2],
            tilt_deg: self.tilt_deg,
            position_m: self.position_m,
            velocity_mps: self.velocity_mps,
            flags: Flags(self.flags),
            samples: self.samples,
            lost: self.lost,
            duplicated: self.duplicated,
        }
    }

    /// The payload bytes and their CRC.
    fn crc(&self) -> u32 {
        let mut bytes = [0u8; PAYLOAD_LEN];
        // Cannot fail: the layout is fixed and the buffer has exactly its size.
        let used = postcard::to_slice(self, &mut bytes).map_or(&[][..], |b| &*b);
        CRC.checksum(used)
    }
}

/// Encodes one estimate as a wire frame (always [`WIRE_LEN`] bytes: COBS adds exactly one
/// byte to a frame shorter than 254 bytes).
#[must_use]
pub fn encode(e: &Estimate) -> [u8; WIRE_LEN] {
    let mut out = [0u8; WIRE_LEN];
    let payload = Payload::from_estimate(e);
    let frame = Frame {
        crc: payload.crc(),
        payload,
    };
    // Cannot fail: a frame is 88 bytes, which COBS-encodes (with its terminating zero) to
    // 90, exactly the rest of `out`.
    let _ = postcard::to_slice_cobs(&frame, &mut out[1..]);
    out
}

/// What a [`FrameDecoder`] has seen so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DecoderStats {
    /// Frames decoded with a good CRC and a known version.
    pub frames: u64,
    /// Frames of the right shape whose CRC did not match (corrupted in transit).
    pub crc_errors: u64,
    /// Frames with a good CRC but a version or kind this decoder does not know.
    pub unsupported: u64,
    /// Chunks between delimiters that were not frames at all (garbage, truncated frames).
    pub bad_frames: u64,
    /// Runs of more bytes than any frame without a delimiter (garbage), discarded; one per
    /// run however long.
    pub overruns: u64,
    /// Missing sequence numbers between consecutive good frames.
    pub missing: u64,
    /// Places where the sequence jumped (one gap may miss many frames).
    pub gaps: u64,
    /// Sequence number of the newest good frame.
    pub last_seq: Option<u32>,
    /// Byte offset in the stream (from the first byte fed, 0-based) where the newest bad
    /// chunk, overrun or corrupted frame began.
    pub last_error_at_byte: Option<u64>,
    /// Version and kind of the newest unsupported frame: well-formed (good CRC), so the
    /// sender speaks another version of the format, not garbage at a wrong baud rate.
    pub unsupported_seen: Option<(u8, u8)>,
}

impl DecoderStats {
    /// Counts a good frame with sequence number `seq`, and any gap before it.
    pub fn record_frame(&mut self, seq: u32) {
        if let Some(last) = self.last_seq {
            let step = seq.wrapping_sub(last);
            if step != 1 {
                self.gaps += 1;
                // A step of 0 or a huge one is a restart of the sender, not missing frames.
                if step > 1 && step < u32::MAX / 2 {
                    self.missing += u64::from(step - 1);
                }
            }
        }
        self.last_seq = Some(seq);
        self.frames += 1;
    }

    /// Every kind of error together (not counting missing frames).
    #[must_use]
    pub fn errors(&self) -> u64 {
        self.crc_errors + self.unsupported + self.bad_frames + self.overruns
    }
}

/// Decodes a byte stream of wire frames, resynchronising after garbage.
pub struct FrameDecoder {
    acc: CobsAccumulator<256>,
    /// Bytes fed since the last delimiter (so a lone delimiter is not counted as bad).
    pending: usize,
    /// Inside a run of garbage already counted as an overrun.
    in_garbage: bool,
    /// Bytes fed before the current `feed` input.
    fed: u64,
    stats: DecoderStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// A decoder waiting for its first frame.
    #[must_use]
    pub fn new() -> Self {
        Self {
            acc: CobsAccumulator::new(),
            pending: 0,
            in_garbage: false,
            fed: 0,
            stats: DecoderStats::default(),
        }
    }

    /// Counters so far.
    #[must_use]
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Feeds received bytes; appends every good estimate to `out`, in order.
    pub fn feed(&mut self, mut input: &[u8], out: &mut Vec<Estimate>) {
        while !input.is_empty() {
            let before = input.len();
            // Where the chunk that ends in this step began.
            let chunk_start = self.fed.saturating_sub(self.pending as u64);
            input = match self.acc.feed::<Frame>(input) {
                FeedResult::Consumed => {
                    self.pending += before;
                    self.fed += before as u64;
                    return;
                }
                FeedResult::OverFull(rest) => {
                    if !self.in_garbage {
                        self.stats.overruns += 1;
                        self.stats.last_error_at_byte = Some(chunk_start);
                    }
                    self.in_garbage = true;
                    self.pending = 0;
                    rest
                }
                FeedResult::DeserError(rest) => {
                    let chunk = self.pending + (before - rest.len());
                    if chunk > 1 && !self.in_garbage {
                        self.stats.bad_frames += 1;
                        self.stats.last_error_at_byte = Some(chunk_start);
                    }
                    self.in_garbage = false;
                    self.pending = 0;
                    rest
                }
                FeedResult::Success { data, remaining } => {
                    self.in_garbage = false;
                    self.pending = 0;
                    self.accept(data, chunk_start, out);
                    remaining
                }
            };
            self.fed += (before - input.len()) as u64;
        }
    }

    /// The input ended: bytes since the last delimiter were a truncated frame.
    pub fn finish(&mut self) {
        if self.pending > 0 && !self.in_garbage {
            self.stats.bad_frames += 1;
            self.stats.last_error_at_byte = Some(self.fed.saturating_sub(self.pending as u64));
        }
        self.pending = 0;
        self.in_garbage = false;
        self.acc = CobsAccumulator::new();
    }

    fn accept(&mut self, frame: Frame, start: u64, out: &mut Vec<Estimate>) {
        if frame.payload.crc() != frame.crc {
            self.stats.crc_errors += 1;
            self.stats.last_error_at_byte = Some(start);
            return;
        }
        if frame.payload.version != VERSION || frame.payload.kind != KIND_ESTIMATE {
            self.stats.unsupported += 1;
            self.stats.last_error_at_byte = Some(start);
            self.stats.unsupported_seen = Some((frame.payload.version, frame.payload.kind));
            return;
        }
        self.stats.record_frame(frame.payload.seq);
        out.push(frame.payload.to_estimate());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Estimate {
        Estimate {
            seq: 0x0102_0304,
            t_ns: 1_500_000_000,
            q_nb: [1.0, 0.0, -0.5, 0.25],
            roll_deg: 1.5,
            pitch_deg: -2.0,
            yaw_deg: 90.0,
            tilt_deg: 2.5,
            position_m: [0.125, -1.0, 0.0],
            velocity_mps: [0.5, 0.0, -0.0625],
            flags: Flags::STATIONARY | Flags::SIMULATED,
            samples: 225,
            lost: 3,
            duplicated: 1,
        }
    }

    /// The expected wire bytes, computed independently in Python from the README's table:
    /// `struct.pack('<BBIQ4f3ff3f3fHIII', ...)`, `zlib.crc32`, and a textbook COBS encoder.
    const GOLDEN: [u8; WIRE_LEN] = [
        0x00, 0x07, 0x01, 0x01, 0x04, 0x03, 0x02, 0x01, 0x04, 0x2f, 0x68, 0x59, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x03, 0x80, 0x3f, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x02, 0xbf, 0x01, 0x03,
        0x80, 0x3e, 0x01, 0x03, 0xc0, 0x3f, 0x01, 0x01, 0x02, 0xc0, 0x01, 0x03, 0xb4, 0x42, 0x01,
        0x03, 0x20, 0x40, 0x01, 0x01, 0x02, 0x3e, 0x01, 0x03, 0x80, 0xbf, 0x01, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x02, 0x3f, 0x01, 0x01, 0x01, 0x01, 0x01, 0x04, 0x80, 0xbd, 0x03, 0x02, 0xe1,
        0x01, 0x01, 0x02, 0x03, 0x01, 0x01, 0x02, 0x01, 0x01, 0x01, 0x05, 0xd2, 0xaf, 0xee, 0x48,
        0x00,
    ];

    #[test]
    fn golden_bytes() {
        let wire = encode(&sample());
        assert_eq!(wire, GOLDEN, "{wire:02x?}");
    }

    #[test]
    fn payload_layout_is_fixed() {
        let mut bytes = [0u8; 128];
        let p = Payload::from_estimate(&sample());
        let used = postcard::to_slice(&p, &mut bytes).unwrap();
        assert_eq!(used.len(), PAYLOAD_LEN);
        // Zero everywhere still takes the full width.
        let z = Payload::from_estimate(&Estimate::default());
        assert_eq!(
            postcard::to_slice(&z, &mut bytes).unwrap().len(),
            PAYLOAD_LEN
        );
        let max = Payload::from_estimate(&Estimate {
            seq: u32::MAX,
            t_ns: u64::MAX,
            flags: Flags(u16::MAX),
            samples: u32::MAX,
            lost: u32::MAX,
            duplicated: u32::MAX,
            ..Estimate::default()
        });
        assert_eq!(
            postcard::to_slice(&max, &mut bytes).unwrap().len(),
            PAYLOAD_LEN
        );
    }

    #[test]
    fn round_trip_every_split() {
        let e = sample();
        let wire = encode(&e);
        for split in 0..WIRE_LEN {
            let mut d = FrameDecoder::new();
            let mut out = Vec::new();
            d.feed(&wire[..split], &mut out);
            d.feed(&wire[split..], &mut out);
            assert_eq!(out, [e], "split at {split}");
            assert_eq!(d.stats().errors(), 0);
        }
    }

    #[test]
    fn counts_crc_errors_and_resyncs() {
        let mut d = FrameDecoder::new();
        let mut out = Vec::new();
        for seq in 0..6u32 {
            let e = Estimate { seq, ..sample() };
            let mut wire = encode(&e);
            match seq {
                // A flipped bit in a float: the frame still decodes, the CRC catches it.
                1 => wire[20] ^= 0x10,
                // Garbage with no zero byte between two frames.
                3 => d.feed(&[0x55; 40], &mut out),
                // More garbage than any frame.
                4 => d.feed(&[0xAA; 600], &mut out),
                _ => {}
            }
            d.feed(&wire, &mut out);
        }
        let seqs: Vec<u32> = out.iter().map(|e| e.seq).collect();
        assert_eq!(seqs, [0, 2, 3, 4, 5]);
        let s = d.stats();
        assert_eq!(s.crc_errors, 1);
        assert_eq!(s.bad_frames, 1);
        assert_eq!(s.overruns, 1);
        assert_eq!((s.gaps, s.missing), (1, 1));
    }

    #[test]
    fn rejects_unknown_versions() {
        let mut p = Payload::from_estimate(&sample());
        p.version = 2;
        let frame = Frame {
            crc: p.crc(),
            payload: p,
        };
        let mut wire = [0u8; 256];
        let n = postcard::to_slice_cobs(&frame, &mut wire).unwrap().len();
        let mut d = FrameDecoder::new();
        let mut out = Vec::new();
        for _ in 0..20 {
            d.feed(&wire[..n], &mut out);
        }
        assert!(out.is_empty());
        let s = d.stats();
        assert_eq!((s.unsupported, s.unsupported_seen), (20, Some((2, 1))));
        // Well-formed frames of another version: say so, not "the baud rate".
        let hint = crate::commands::monitor::wrong_rate_hint(20 * n as u64, &s).unwrap();
        assert!(
            hint.contains("frame version 2, this reckon reads version 1") && !hint.contains("baud"),
            "{hint}"
        );
    }
}
