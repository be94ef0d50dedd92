//! A small non-blocking byte transport, an in-memory duplex for tests, and a
//! pacer that limits a transport to a given baud rate of simulated time.

use core::cell::RefCell;

use heapless::Deque;

/// A byte link. Neither call may block for long: both report what they could do now.
pub trait Transport {
    /// The transport's error.
    type Error: core::fmt::Debug;
    /// Writes up to `buf.len()` bytes; returns how many were accepted (0 when full).
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error>;
    /// Reads the bytes available now into `buf`; returns how many (0 when none).
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;
    /// Tells time-aware wrappers (pacing, delays) the current time, µs.
    /// The sender and receiver call it at the start of every poll.
    fn advance(&mut self, now_us: u64) {
        let _ = now_us;
    }
}

impl<T: Transport + ?Sized> Transport for &mut T {
    type Error = T::Error;
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        (**self).write(buf)
    }
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        (**self).read(buf)
    }
    fn advance(&mut self, now_us: u64) {
        (**self).advance(now_us)
    }
}

/// An in-memory full-duplex link with `N` bytes of buffer each way
/// (2·N bytes plus two `RefCell` flags). Take its two ends with [`Duplex::ends`].
pub struct Duplex<const N: usize> {
    a_to_b: RefCell<Deque<u8, N>>,
    b_to_a: RefCell<Deque<u8, N>>,
}

impl<const N: usize> Default for Duplex<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Duplex<N> {
    /// An empty link.
    pub const fn new() -> Self {
        Self {
            a_to_b: RefCell::new(Deque::new()),
            b_to_a: RefCell::new(Deque::new()),
        }
    }

    /// The two ends: what `.0` writes `.1` reads, and the other way round.
    pub fn ends(&self) -> (DuplexEnd<'_, N>, DuplexEnd<'_, N>) {
        (
            DuplexEnd {
                tx: &self.a_to_b,
                rx: &self.b_to_a,
            },
            DuplexEnd {
                tx: &self.b_to_a,
                rx: &self.a_to_b,
            },
        )
    }
}

/// One end of a [`Duplex`].
pub struct DuplexEnd<'a, const N: usize> {
    tx: &'a RefCell<Deque<u8, N>>,
    rx: &'a RefCell<Deque<u8, N>>,
}

impl<const N: usize> Transport for DuplexEnd<'_, N> {
    type Error = core::convert::Infallible;
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        let mut q = self.tx.borrow_mut();
        let mut n = 0;
        for &b in buf {
            if q.push_back(b).is_err() {
                break;
            }
            n += 1;
        }
        Ok(n)
    }
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let mut q = self.rx.borrow_mut();
        let mut n = 0;
        for slot in buf.iter_mut() {
            match q.pop_front() {
                Some(b) => {
                    *slot = b;
                    n += 1;
                }
                None => break,
            }
        }
        Ok(n)
    }
}

// Credit for one byte: ten bit times, in µs × baud.
const BYTE_CREDIT: u64 = 10 * 1_000_000;

/// Limits writes to `baud / 10` bytes per second of the time given to
/// [`Transport::advance`] (8N1: ten bit times per byte), so a simulated run
/// sees the throughput of a real UART. `baud == 0` means unlimited.
pub struct Paced<T> {
    inner: T,
    baud: u32,
    /// Bit-times of credit accumulated, in units of 1/10⁶ bit (µs × baud).
    credit: u64,
    last_us: Option<u64>,
}

impl<T> Paced<T> {
    /// Wraps `inner` at `baud` bits per second (0: unlimited).
    pub fn new(inner: T, baud: u32) -> Self {
        Self {
            inner,
            baud,
            credit: 0,
            last_us: None,
        }
    }
    /// The wrapped transport.
    pub fn inner(&mut self) -> &mut T {
        &mut self.inner
    }
    /// Credit banked while idle, bytes (a USB-serial packet): larger than a
    /// simulation step's worth, so stepping does not cost throughput.
    pub const CAP_BYTES: u64 = 64;
}

impl<T: Transport> Transport for Paced<T> {
    type Error = T::Error;
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        if self.baud == 0 {
            return self.inner.write(buf);
        }
        let allowed = (self.credit / BYTE_CREDIT) as usize;
        let n = allowed.min(buf.len());
        if n == 0 {
            return Ok(0);
        }
        let w = self.inner.write(&buf[..n])?;
        self.credit -= w as u64 * BYTE_CREDIT;
        Ok(w)
    }
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        self.inner.read(buf)
    }
    fn advance(&mut self, now_us: u64) {
        let cap = Self::CAP_BYTES * BYTE_CREDIT;
        self.credit = match self.last_us {
            Some(last) => self
                .credit
                .saturating_add(
                    now_us
                        .saturating_sub(last)
                        .saturating_mul(u64::from(self.baud)),
                )
                .min(cap),
            None => cap,
        };
        self.last_us = Some(now_us);
        self.inner.advance(now_us);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplex_carries_bytes_both_ways_and_reports_full() {
        let d: Duplex<4> = Duplex::new();
        let (mut a, mut b) = d.ends();
        assert_eq!(a.write(&[1, 2, 3, 4, 5]).unwrap(), 4);
        let mut buf = [0u8; 8];
        assert_eq!(b.read(&mut buf).unwrap(), 4);
        assert_eq!(&buf[..4], &[1, 2, 3, 4]);
        assert_eq!(b.write(&[9]).unwrap(), 1);
        assert_eq!(a.read(&mut buf).unwrap(), 1);
        assert_eq!(buf[0], 9);
        assert_eq!(a.read(&mut buf).unwrap(), 0);
    }

    #[test]
    fn paced_lets_through_baud_over_ten_bytes_per_second() {
        let d: Duplex<4096> = Duplex::new();
        let (a, mut b) = d.ends();
        let mut p = Paced::new(a, 115_200);
        let data = [0x55u8; 64];
        let mut sent = 0usize;
        let mut t = 0u64;
        // One simulated second in 100 µs steps.
        while t <= 1_000_000 {
            p.advance(t);
            sent += p.write(&data).unwrap();
            let mut sink = [0u8; 64];
            while b.read(&mut sink).unwrap() > 0 {}
            t += 100;
        }
        // 11 520 bytes a second plus the 64 banked at the start.
        assert!(
            (11_520..=11_585).contains(&sent),
            "sent {sent} bytes in 1 s"
        );
    }
}
