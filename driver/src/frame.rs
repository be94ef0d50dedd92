//! Frames on the wire: `COBS(postcard(frame) ‖ CRC-16/MCRF4XX) 0x00`.
//!
//! [`encode`] writes one frame; [`FrameDecoder`] reassembles frames from bytes
//! arriving in any chunking and checks, in this order: size, COBS, length,
//! CRC, version, postcard, trailing bytes.

use core::fmt;

use crate::msg::{Frame, VERSION};

/// The CRC: CRC-16/MCRF4XX (poly 0x1021 reflected, init 0xFFFF, no final XOR),
/// MAVLink 2's. Poly 0x1021 detects every error of ≤ 3 bits and every burst
/// of ≤ 16 bits in frames far longer than ours (Hamming distance 4 up to
/// 32 751 bits); the non-zero init makes leading zero bytes count.
pub const CRC: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_MCRF4XX);

/// Largest postcard payload plus CRC, bytes (the largest message, `Hello`
/// with every field at its widest varint, takes 106; see the tests).
pub const MAX_PAYLOAD: usize = 112;

/// Largest encoded frame: COBS adds one byte per 254 started, plus the 0x00 delimiter.
pub const MAX_FRAME: usize = MAX_PAYLOAD + MAX_PAYLOAD.div_ceil(254) + 1;

/// A frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The output buffer is shorter than the frame (needs at most [`MAX_FRAME`] bytes).
    BufferTooSmall,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("frame does not fit the output buffer")
    }
}

impl core::error::Error for EncodeError {}

/// Encodes `frame` into `out`; returns the number of bytes written, the
/// trailing 0x00 included.
pub fn encode(frame: &Frame, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut raw = [0u8; MAX_PAYLOAD];
    let n = postcard::to_slice(frame, &mut raw[..MAX_PAYLOAD - 2])
        .map_err(|_| EncodeError::BufferTooSmall)?
        .len();
    let crc = CRC.checksum(&raw[..n]);
    raw[n..n + 2].copy_from_slice(&crc.to_le_bytes());
    let m = cobs::try_encode(&raw[..n + 2], out).map_err(|_| EncodeError::BufferTooSmall)?;
    *out.get_mut(m).ok_or(EncodeError::BufferTooSmall)? = 0;
    Ok(m + 1)
}

/// Why a received frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// More than [`MAX_FRAME`] bytes before the 0x00 (the rest up to the next 0x00 is skipped).
    Oversize,
    /// Not valid COBS (a block length runs past the end of the frame).
    Cobs,
    /// Fewer than 3 decoded bytes: no room for version and CRC.
    TooShort {
        /// Decoded length, bytes.
        len: usize,
    },
    /// The CRC-16 over the payload does not match the last two bytes.
    Crc {
        /// CRC computed over the payload.
        computed: u16,
        /// CRC carried by the frame.
        received: u16,
    },
    /// The payload's first byte is not a version this crate speaks.
    Version(u8),
    /// The CRC is good but the payload is not a valid frame.
    Malformed,
    /// The CRC is good and a frame parses, but bytes are left over.
    TrailingBytes {
        /// Bytes left after the frame.
        extra: usize,
    },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DecodeError::Oversize => write!(f, "frame longer than {MAX_FRAME} bytes"),
            DecodeError::Cobs => f.write_str("invalid COBS encoding"),
            DecodeError::TooShort { len } => {
                write!(
                    f,
                    "decoded frame of {len} bytes is too short (needs version and CRC)"
                )
            }
            DecodeError::Crc { computed, received } => {
                write!(
                    f,
                    "CRC mismatch: computed {computed:#06x}, frame carries {received:#06x}"
                )
            }
            DecodeError::Version(v) => write!(f, "unknown protocol version {v} (speaks {VERSION})"),
            DecodeError::Malformed => f.write_str("CRC good but payload is not a valid frame"),
            DecodeError::TrailingBytes { extra } => {
                write!(f, "{extra} trailing byte(s) after the frame")
            }
        }
    }
}

impl core::error::Error for DecodeError {}

/// Decodes one frame from its COBS bytes (without the 0x00 delimiter),
/// decoding in place in `buf`.
pub fn decode_cobs(buf: &mut [u8]) -> Result<Frame, DecodeError> {
    if buf.len() > MAX_FRAME - 1 {
        return Err(DecodeError::Oversize);
    }
    let n = cobs::decode_in_place(buf).map_err(|_| DecodeError::Cobs)?;
    let raw = buf.get(..n).ok_or(DecodeError::Cobs)?;
    decode_payload(raw)
}

/// Decodes one frame from its decoded payload (postcard bytes ‖ CRC, little-endian).
pub fn decode_payload(raw: &[u8]) -> Result<Frame, DecodeError> {
    let n = raw.len();
    if n < 3 {
        return Err(DecodeError::TooShort { len: n });
    }
    let (body, tail) = raw.split_at(n - 2);
    let received = u16::from_le_bytes([tail[0], tail[1]]);
    let computed = CRC.checksum(body);
    if computed != received {
        return Err(DecodeError::Crc { computed, received });
    }
    if body[0] != VERSION {
        return Err(DecodeError::Version(body[0]));
    }
    match postcard::take_from_bytes::<Frame>(body) {
        Ok((frame, [])) => Ok(frame),
        Ok((_, rest)) => Err(DecodeError::TrailingBytes { extra: rest.len() }),
        Err(_) => Err(DecodeError::Malformed),
    }
}

/// What one byte fed to a [`FrameDecoder`] completed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decoded {
    /// Nothing yet.
    Pending,
    /// An empty frame (a 0x00 right after another, or at the start): ignored.
    Empty,
    /// A good frame.
    Frame(Frame),
    /// A rejected frame.
    Rejected(DecodeError),
}

/// Reassembles frames from a byte stream in any chunking.
///
/// Holds one frame's bytes: [`MAX_FRAME`] bytes of buffer plus two words.
/// After an oversize frame it skips to the next 0x00 and reports
/// [`DecodeError::Oversize`] once, there.
#[derive(Clone, Debug)]
pub struct FrameDecoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Feeds one byte.
    pub fn push(&mut self, byte: u8) -> Decoded {
        if byte != 0 {
            if self.overflow {
                return Decoded::Pending;
            }
            if self.len >= MAX_FRAME - 1 {
                self.overflow = true;
                self.len = 0;
                return Decoded::Pending;
            }
            self.buf[self.len] = byte;
            self.len += 1;
            return Decoded::Pending;
        }
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflow) {
            return Decoded::Rejected(DecodeError::Oversize);
        }
        if len == 0 {
            return Decoded::Empty;
        }
        match decode_cobs(&mut self.buf[..len]) {
            Ok(f) => Decoded::Frame(f),
            Err(e) => Decoded::Rejected(e),
        }
    }

    /// Bytes held for the frame in progress.
    pub fn pending_len(&self) -> usize {
        self.len
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::*;

    fn hdr() -> Header {
        Header {
            version: VERSION,
            epoch: 7,
            seq: 42,
            ack: 3,
        }
    }

    fn decode_all(bytes: &[u8]) -> ([Option<Decoded>; 8], usize) {
        let mut d = FrameDecoder::new();
        let mut out = [None; 8];
        let mut k = 0;
        for &b in bytes {
            let r = d.push(b);
            if r != Decoded::Pending && k < 8 {
                out[k] = Some(r);
                k += 1;
            }
        }
        (out, k)
    }

    #[test]
    fn encodes_and_decodes_a_setpoint() {
        let f = Frame {
            header: hdr(),
            msg: Msg::Setpoint(SetpointMsg {
                q: [1, -2, 3, 0, 6_283_185, -6_283_185],
                duration_us: 8000,
                last: false,
            }),
        };
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&f, &mut out).unwrap();
        assert_eq!(out[n - 1], 0);
        assert!(out[..n - 1].iter().all(|&b| b != 0));
        let (r, k) = decode_all(&out[..n]);
        assert_eq!(k, 1);
        assert_eq!(r[0], Some(Decoded::Frame(f)));
    }

    #[test]
    fn wrong_version_with_good_crc_is_rejected_as_version() {
        let mut raw = [0u8; 16];
        raw[0] = 2;
        raw[1] = 0;
        let crc = CRC.checksum(&raw[..2]);
        raw[2..4].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(decode_payload(&raw[..4]), Err(DecodeError::Version(2)));
    }

    #[test]
    fn crc_is_mcrf4xx_and_the_frame_buffer_is_114_bytes() {
        assert_eq!(CRC.checksum(b"123456789"), 0x6F91);
        assert_eq!(MAX_FRAME, 114);
    }

    #[test]
    fn too_short_is_rejected() {
        assert_eq!(
            decode_payload(&[1, 2]),
            Err(DecodeError::TooShort { len: 2 })
        );
    }
}
