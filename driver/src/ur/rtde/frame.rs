//! The RTDE header, smoltcp-style: [`Frame`] is a view over the bytes of
//! one packet (`u16` size, header included ‖ `u8` type ‖ payload) with
//! checked accessors; [`field`] gives the byte ranges.
//!
//! *NOTE*: the view is called `Frame` because [`Packet`](super::Packet)
//! already names the decoded message (the `Repr` of smoltcp's layout),
//! which other crates use.

use super::{HEADER_LEN, RtdeError, kind};

/// Byte ranges of the RTDE header.
pub mod field {
    use core::ops::{Range, RangeFrom};

    /// Bytes 0–1: the packet's size, big-endian, header included.
    pub const SIZE: Range<usize> = 0..2;
    /// Byte 2: the packet type ([`super::kind`]).
    pub const KIND: usize = 2;
    /// Bytes 3..size: the payload.
    pub const PAYLOAD: RangeFrom<usize> = 3..;
}

/// The type bytes RTDE defines.
const KINDS: [u8; 8] = [
    kind::REQUEST_PROTOCOL_VERSION,
    kind::GET_URCONTROL_VERSION,
    kind::TEXT_MESSAGE,
    kind::DATA_PACKAGE,
    kind::SETUP_OUTPUTS,
    kind::SETUP_INPUTS,
    kind::START,
    kind::PAUSE,
];

/// A view of one RTDE packet in a buffer (which may be longer than the packet).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Frame<T> {
    /// A view without any check; accessors may panic on a short buffer.
    pub const fn new_unchecked(buffer: T) -> Self {
        Self { buffer }
    }

    /// A view after [`check_len`](Self::check_len).
    pub fn new_checked(buffer: T) -> Result<Self, RtdeError> {
        let f = Self::new_unchecked(buffer);
        f.check_len()?;
        Ok(f)
    }

    /// Checks that the header is here, that the size lies in
    /// covers the header, that the type is an RTDE type and that
    /// the buffer holds the whole packet. After it, no accessor panics.
    pub fn check_len(&self) -> Result<(), RtdeError> {
        let b = self.buffer.as_ref();
        if b.len() < HEADER_LEN {
            return Err(RtdeError::Truncated {
                need: HEADER_LEN,
                got: b.len(),
            });
        }
        let size = u16::from_be_bytes([b[0], b[1]]);
        if usize::from(size) < HEADER_LEN {
            return Err(RtdeError::Size { size });
        }
        if !KINDS.contains(&b[field::KIND]) {
            return Err(RtdeError::UnknownType {
                byte: b[field::KIND],
            });
        }
        if b.len() < usize::from(size) {
            return Err(RtdeError::Truncated {
                need: usize::from(size),
                got: b.len(),
            });
        }
        Ok(())
    }

    /// Bytes 0–1: the size of the whole packet.
    pub fn size(&self) -> u16 {
        let b = self.buffer.as_ref();
        u16::from_be_bytes([b[field::SIZE.start], b[field::SIZE.start + 1]])
    }

    /// Byte 2: the packet type.
    pub fn kind(&self) -> u8 {
        self.buffer.as_ref()[field::KIND]
    }

    /// The payload: bytes 3 up to the size.
    pub fn payload(&self) -> &[u8] {
        &self.buffer.as_ref()[field::PAYLOAD.start..usize::from(self.size())]
    }

    /// The whole packet: bytes 0 up to the size.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buffer.as_ref()[..usize::from(self.size())]
    }

    /// The buffer back.
    pub fn into_inner(self) -> T {
        self.buffer
    }
}

impl<T: AsRef<[u8]> + AsMut<[u8]>> Frame<T> {
    /// Writes bytes 0–1.
    pub fn set_size(&mut self, size: u16) {
        self.buffer.as_mut()[field::SIZE].copy_from_slice(&size.to_be_bytes());
    }

    /// Writes byte 2.
    pub fn set_kind(&mut self, kind: u8) {
        self.buffer.as_mut()[field::KIND] = kind;
    }

    /// The payload, writable: bytes 3 up to the size.
    pub fn payload_mut(&mut self) -> &mut [u8] {
        let end = usize::from(self.size());
        &mut self.buffer.as_mut()[field::PAYLOAD.start..end]
    }
}

/// The size of the packet whose first three bytes are `header`: bytes 0–1,
/// checked against [`HEADER_LEN`], and byte 2 an RTDE type.
pub fn packet_size(header: &[u8]) -> Result<usize, RtdeError> {
    let head = header.get(..HEADER_LEN).ok_or(RtdeError::Truncated {
        need: HEADER_LEN,
        got: header.len(),
    })?;
    let f = Frame::new_unchecked(head);
    let size = f.size();
    if usize::from(size) < HEADER_LEN {
        return Err(RtdeError::Size { size });
    }
    if !KINDS.contains(&f.kind()) {
        return Err(RtdeError::UnknownType { byte: f.kind() });
    }
    Ok(usize::from(size))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `S` start reply, accepted: size 4, type `S`, one payload byte.
    const START_REPLY: [u8; 4] = [0x00, 0x04, 0x53, 0x01];

    #[test]
    fn the_view_reads_the_fixture() {
        let f = Frame::new_checked(&START_REPLY[..]).unwrap();
        assert_eq!(f.size(), 4);
        assert_eq!(f.kind(), kind::START);
        assert_eq!(f.payload(), &[1]);
        // A longer buffer: the size says where the packet ends.
        let mut long = [0u8; 8];
        long[..4].copy_from_slice(&START_REPLY);
        let f = Frame::new_checked(&long[..]).unwrap();
        assert_eq!(f.as_bytes(), &START_REPLY);
    }

    #[test]
    fn the_view_writes_the_fixture() {
        let mut b = [0u8; 4];
        let mut f = Frame::new_unchecked(&mut b[..]);
        f.set_size(4);
        f.set_kind(kind::START);
        f.payload_mut()[0] = 1;
        assert_eq!(b, START_REPLY);
    }

    #[test]
    fn bad_headers_name_the_bytes() {
        assert_eq!(
            Frame::new_checked(&[0u8, 4][..]),
            Err(RtdeError::Truncated { need: 3, got: 2 })
        );
        assert_eq!(
            Frame::new_checked(&[0u8, 2, b'S'][..]),
            Err(RtdeError::Size { size: 2 })
        );
        assert_eq!(
            Frame::new_checked(&[0xffu8, 0xff, b'S'][..]),
            Err(RtdeError::Truncated {
                need: 65535,
                got: 3
            })
        );
        assert_eq!(
            Frame::new_checked(&[0u8, 3, b'x'][..]),
            Err(RtdeError::UnknownType { byte: b'x' })
        );
        assert_eq!(
            Frame::new_checked(&START_REPLY[..3]),
            Err(RtdeError::Truncated { need: 4, got: 3 })
        );
        assert_eq!(packet_size(&START_REPLY), Ok(4));
        assert_eq!(
            packet_size(&[0, 9]),
            Err(RtdeError::Truncated { need: 3, got: 2 })
        );
    }
}
