//! The board's serial port: UART0 of the mps2-an386, an Arm CMSDK APB UART at
//! `0x4000_4000`. Transmit only, polled; QEMU connects it to a file, pty or socket
//! (`-serial`), so the baud rate does not matter there.

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

const BASE: usize = 0x4000_4000;
/// Data register: a write sends one byte.
const DATA: *mut u32 = BASE as *mut u32;
/// State register: bit 0 is set while the transmit buffer is full.
const STATE: *const u32 = (BASE + 0x04) as *const u32;
/// Control register: bit 0 enables the transmitter.
const CTRL: *mut u32 = (BASE + 0x08) as *mut u32;
/// Baud-rate divider: the CMSDK UART requires at least 16.
const BAUDDIV: *mut u32 = (BASE + 0x10) as *mut u32;

const STATE_TX_FULL: u32 = 1 << 0;
const CTRL_TX_ENABLE: u32 = 1 << 0;

static TAKEN: AtomicBool = AtomicBool::new(false);

/// Exclusive handle on UART0's transmitter.
pub struct Uart0 {
    bytes_written: usize,
}

impl Uart0 {
    /// Enables the transmitter and returns the only handle, or `None` if it was taken already.
    pub fn take() -> Option<Self> {
        if TAKEN.swap(true, Ordering::AcqRel) {
            return None;
        }
        // SAFETY: the addresses are UART0's registers on this board (mps2-an386 memory
        // map), valid for 32-bit volatile access; the `TAKEN` flag makes this handle the
        // only code that touches them.
        unsafe {
            write_volatile(BAUDDIV, 16);
            write_volatile(CTRL, CTRL_TX_ENABLE);
        }
        Some(Uart0 { bytes_written: 0 })
    }

    /// Sends one byte, waiting while the transmit buffer is full.
    pub fn write_byte(&mut self, byte: u8) {
        // SAFETY: as in `take`; this handle owns UART0.
        unsafe {
            while read_volatile(STATE) & STATE_TX_FULL != 0 {}
            write_volatile(DATA, u32::from(byte));
        }
        self.bytes_written += 1;
    }

    /// Sends every byte of `bytes`, in order.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_byte(b);
        }
    }

    /// How many bytes this handle has sent.
    pub fn bytes_written(&self) -> usize {
        self.bytes_written
    }
}
