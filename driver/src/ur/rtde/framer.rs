//! [`RtdeFramer`]: whole packets out of a TCP byte stream, in a fixed buffer.

use super::{HEADER_LEN, RtdeError, packet_size};

/// Reassembles packets from a TCP byte stream in a fixed buffer of `N` bytes.
///
/// [`push`](Self::push) bytes in; while [`ready`](Self::ready) returns a
/// size, [`packet`](Self::packet) is one whole packet and
/// [`consume`](Self::consume) drops it. A bad size or type byte is an error
/// and clears the buffer: RTDE has no resynchronisation, so the caller
/// should close the connection.
#[derive(Clone, Debug)]
pub struct RtdeFramer<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> Default for RtdeFramer<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> RtdeFramer<N> {
    const FITS: () = assert!(N >= HEADER_LEN, "RtdeFramer needs at least 3 bytes");

    /// An empty framer.
    pub const fn new() -> Self {
        let () = Self::FITS;
        Self {
            buf: [0; N],
            len: 0,
        }
    }

    /// Copies as many of `bytes` as fit; returns how many.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        let n = bytes.len().min(N - self.len);
        self.buf[self.len..self.len + n].copy_from_slice(&bytes[..n]);
        self.len += n;
        n
    }

    /// The size of the whole packet at the front, once all of it is here.
    pub fn ready(&mut self) -> Result<Option<usize>, RtdeError> {
        if self.len < HEADER_LEN {
            return Ok(None);
        }
        match packet_size(&self.buf[..self.len]) {
            Ok(size) if size > N => {
                self.len = 0;
                Err(RtdeError::BufferTooSmall { need: size })
            }
            Ok(size) => Ok((self.len >= size).then_some(size)),
            Err(e) => {
                self.len = 0;
                Err(e)
            }
        }
    }

    /// The bytes at the front (one whole packet after [`ready`](Self::ready) gave its size).
    pub fn packet(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// Drops the first `size` bytes.
    pub fn consume(&mut self, size: usize) {
        let size = size.min(self.len);
        self.buf.copy_within(size..self.len, 0);
        self.len -= size;
    }
}
