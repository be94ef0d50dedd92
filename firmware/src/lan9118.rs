//! The mps2-an386's Ethernet controller: an SMSC LAN9118 (the board's LAN9220
//! minus checksum offload) at `0x4020_0000`, interrupt 13, behind
//! `smoltcp::phy::Device`.
//!
//! Written from the SMSC LAN9118 datasheet's register map and checked against
//! the behaviour of QEMU's model (`hw/net/lan9118.c`):
//! - **Registers** are 32-bit, little-endian, at these offsets: the RX data
//!   FIFO port `0x00`, the TX data FIFO port `0x20`, the RX status FIFO port
//!   `0x40`, the TX status FIFO port `0x48`, then the system CSRs (`ID_REV`
//!   `0x50` … `E2P_DATA` `0xb4`). The MAC's own registers (`MAC_CR`, the
//!   address, `MII_ACC`/`MII_DATA` for the PHY) are reached indirectly
//!   through `MAC_CSR_CMD`/`MAC_CSR_DATA`.
//! - **Receive**: the MAC puts each frame's status word (length including the
//!   4-byte CRC in bits 29:16, error summary in bit 15) in the RX status FIFO
//!   and its bytes, little-endian, in ceil(length / 4) words of the RX data
//!   FIFO (`RX_CFG` = 0: no offset, no end padding). `RX_FIFO_INF` bits
//!   23:16 count the statuses waiting. The model drops a frame when its
//!   FIFOs are full (TCP retransmits).
//! - **Transmit**: TX command A (first and last segment, buffer size), TX
//!   command B (packet tag, packet length), then the bytes as little-endian
//!   words, into the TX data FIFO port. The model sends the frame as soon as
//!   its last word is written and puts a status word in the TX status FIFO,
//!   which is drained here (512 entries; when it is full the model stops
//!   reporting, not sending).
//! - **Interrupt**: `IRQ_CFG` = enabled, active-high push-pull; `INT_EN` =
//!   RX status FIFO level (`RSFL`, "more statuses than `FIFO_INT`'s level 0").
//!   `INT_STS` bits are sticky until written with 1: the firmware clears
//!   `RSFL` *before* draining the FIFO, so a frame arriving while it drains
//!   raises the interrupt again rather than being left unnoticed.
//!
//! What QEMU's model does not check and real silicon does: TX enable
//! (`TX_CFG.TX_ON`, `MAC_CR.TXEN`), the PHY link and auto-negotiation (the
//! model completes them at once), the MAC CSR and MII busy bits (never set),
//! and timing (`HW_CFG` soft reset, `PMT_CTRL.READY`). The driver does each
//! step the datasheet asks for anyway, with bounded waits, so that it is the
//! bring-up a LAN9118/LAN9220 board needs; that part is untested without one.

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

use smoltcp::phy::{self, Device, DeviceCapabilities, Medium};
use smoltcp::time::Instant;

/// The controller's base address on the mps2-an386.
pub const BASE: usize = 0x4020_0000;
/// Its interrupt line on the board's NVIC.
pub const IRQ: u16 = 13;

/// Bytes of the largest frame handled: 1514 of Ethernet II without CRC,
/// rounded up to whole words, plus the CRC word the RX FIFO delivers.
pub const FRAME_BYTES: usize = 1536;
/// The MTU smoltcp is told (the frame without its 14-byte header is 1500).
const MTU: usize = 1514;

// System control and status registers (datasheet table 5-1).
const RX_DATA_FIFO: usize = 0x00;
const TX_DATA_FIFO: usize = 0x20;
const RX_STATUS_FIFO: usize = 0x40;
const TX_STATUS_FIFO: usize = 0x48;
const ID_REV: usize = 0x50;
const IRQ_CFG: usize = 0x54;
const INT_STS: usize = 0x58;
const INT_EN: usize = 0x5c;
const BYTE_TEST: usize = 0x64;
const FIFO_INT: usize = 0x68;
const RX_CFG: usize = 0x6c;
const TX_CFG: usize = 0x70;
const HW_CFG: usize = 0x74;
const RX_FIFO_INF: usize = 0x7c;
const TX_FIFO_INF: usize = 0x80;
const PMT_CTRL: usize = 0x84;
const MAC_CSR_CMD: usize = 0xa4;
const MAC_CSR_DATA: usize = 0xa8;

// MAC CSRs, reached through MAC_CSR_CMD/DATA.
const MAC_CR: u32 = 1;
const MAC_ADDRH: u32 = 2;
const MAC_ADDRL: u32 = 3;
const MAC_MII_ACC: u32 = 6;
const MAC_MII_DATA: u32 = 7;

const BYTE_TEST_VALUE: u32 = 0x8765_4321;
const HW_CFG_SRST: u32 = 1 << 0;
const PMT_CTRL_READY: u32 = 1 << 0;
const MAC_CSR_BUSY: u32 = 1 << 31;
const MAC_CSR_READ: u32 = 1 << 30;
const MAC_CR_TXEN: u32 = 1 << 3;
const MAC_CR_RXEN: u32 = 1 << 2;
const MAC_CR_FDPX: u32 = 1 << 20;
const MII_BUSY: u32 = 1 << 0;
const MII_WRITE: u32 = 1 << 1;
/// The internal PHY's address on the MII.
const PHY_ADDR: u32 = 1;
const PHY_BMCR: u32 = 0;
const PHY_BMSR: u32 = 1;
const BMCR_ANENABLE: u32 = 1 << 12;
const BMCR_ANRESTART: u32 = 1 << 9;
const BMSR_LINK: u32 = 1 << 2;
const TX_CFG_TX_ON: u32 = 1 << 1;
const IRQ_CFG_EN: u32 = 1 << 8;
const IRQ_CFG_POL_HIGH: u32 = 1 << 4;
const IRQ_CFG_PUSH_PULL: u32 = 1 << 0;
/// RX status FIFO level interrupt.
pub const INT_RSFL: u32 = 1 << 3;
const TX_CMD_A_FIRST: u32 = 1 << 13;
const TX_CMD_A_LAST: u32 = 1 << 12;
const RX_STS_ERROR: u32 = 1 << 15;
/// Polls of a busy bit before giving up (each one a register read).
const SPIN: u32 = 100_000;

static TAKEN: AtomicBool = AtomicBool::new(false);

/// The controller could not be brought up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitError {
    /// `BYTE_TEST` did not read `0x87654321`: no controller, or the bus is
    /// byte-swapped; the value read.
    ByteTest(u32),
    /// `ID_REV`'s chip id (bits 31:16) is not a LAN9118/9218/9220-family one.
    ChipId(u32),
    /// A reset, a MAC CSR or MII access stayed busy: which.
    Timeout(&'static str),
    /// The PHY reported no link.
    NoLink,
}

impl core::fmt::Display for InitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            InitError::ByteTest(v) => write!(f, "LAN9118 BYTE_TEST read {v:#010x}, not 0x87654321"),
            InitError::ChipId(v) => write!(f, "LAN9118 ID_REV {v:#010x}: not a LAN911x/92xx"),
            InitError::Timeout(what) => write!(f, "LAN9118 {what} stayed busy"),
            InitError::NoLink => f.write_str("LAN9118: the PHY has no link"),
        }
    }
}

/// Counters of the driver's traffic.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters {
    /// Frames handed to smoltcp.
    pub rx_frames: u32,
    /// Frames dropped on receive (error status, or too long).
    pub rx_dropped: u32,
    /// Frames written to the TX FIFO.
    pub tx_frames: u32,
    /// TX statuses with the error bit.
    pub tx_errors: u32,
    /// Transmits refused because the TX FIFO had no room.
    pub tx_full: u32,
}

/// The register window. Every access is a 32-bit volatile one at an offset
/// listed above, within the controller's 256-byte window.
struct Regs;

impl Regs {
    fn read(&self, offset: usize) -> u32 {
        // SAFETY: BASE + offset is one of the LAN9118's 32-bit registers on
        // this board (mps2-an386 memory map); `Lan9118::take` makes this the
        // only handle that touches them.
        unsafe { read_volatile((BASE + offset) as *const u32) }
    }

    fn write(&self, offset: usize, value: u32) {
        // SAFETY: as in `read`.
        unsafe { write_volatile((BASE + offset) as *mut u32, value) }
    }

    fn wait_clear(&self, offset: usize, mask: u32, what: &'static str) -> Result<(), InitError> {
        for _ in 0..SPIN {
            if self.read(offset) & mask == 0 {
                return Ok(());
            }
        }
        Err(InitError::Timeout(what))
    }

    fn mac_read(&self, reg: u32) -> Result<u32, InitError> {
        self.write(MAC_CSR_CMD, MAC_CSR_BUSY | MAC_CSR_READ | reg);
        self.wait_clear(MAC_CSR_CMD, MAC_CSR_BUSY, "MAC CSR read")?;
        Ok(self.read(MAC_CSR_DATA))
    }

    fn mac_write(&self, reg: u32, value: u32) -> Result<(), InitError> {
        self.write(MAC_CSR_DATA, value);
        self.write(MAC_CSR_CMD, MAC_CSR_BUSY | reg);
        self.wait_clear(MAC_CSR_CMD, MAC_CSR_BUSY, "MAC CSR write")
    }

    fn mii_wait(&self) -> Result<(), InitError> {
        for _ in 0..SPIN {
            if self.mac_read(MAC_MII_ACC)? & MII_BUSY == 0 {
                return Ok(());
            }
        }
        Err(InitError::Timeout("MII"))
    }

    fn phy_read(&self, reg: u32) -> Result<u32, InitError> {
        self.mii_wait()?;
        self.mac_write(MAC_MII_ACC, (PHY_ADDR << 11) | (reg << 6) | MII_BUSY)?;
        self.mii_wait()?;
        Ok(self.mac_read(MAC_MII_DATA)? & 0xffff)
    }

    fn phy_write(&self, reg: u32, value: u32) -> Result<(), InitError> {
        self.mii_wait()?;
        self.mac_write(MAC_MII_DATA, value & 0xffff)?;
        self.mac_write(
            MAC_MII_ACC,
            (PHY_ADDR << 11) | (reg << 6) | MII_WRITE | MII_BUSY,
        )?;
        self.mii_wait()
    }
}

/// The controller, owned: a receive and a transmit frame buffer and the counters.
pub struct Lan9118 {
    regs: Regs,
    mac: [u8; 6],
    rx: [u8; FRAME_BYTES],
    tx: [u8; FRAME_BYTES],
    tag: u16,
    counters: Counters,
}

impl Lan9118 {
    /// The only handle (`None` if it was taken already), not yet brought up.
    pub fn take() -> Option<Self> {
        if TAKEN.swap(true, Ordering::AcqRel) {
            return None;
        }
        Some(Lan9118 {
            regs: Regs,
            mac: [0; 6],
            rx: [0; FRAME_BYTES],
            tx: [0; FRAME_BYTES],
            tag: 0,
            counters: Counters::default(),
        })
    }

    /// Resets and configures the controller (see the module docs): soft
    /// reset, MAC address from the EEPROM load, PHY auto-negotiation and link,
    /// MAC receive and transmit on (full duplex, own address and broadcast),
    /// TX on, the RX status level interrupt active-high. Returns the MAC address.
    pub fn init(&mut self) -> Result<[u8; 6], InitError> {
        let r = &self.regs;
        let test = r.read(BYTE_TEST);
        if test != BYTE_TEST_VALUE {
            return Err(InitError::ByteTest(test));
        }
        let id = r.read(ID_REV);
        if !matches!(
            id >> 16,
            0x0115..=0x0118 | 0x115a..=0x118a | 0x9210..=0x9221
        ) {
            return Err(InitError::ChipId(id));
        }
        r.write(IRQ_CFG, 0);
        r.write(INT_EN, 0);
        r.write(HW_CFG, HW_CFG_SRST);
        r.wait_clear(HW_CFG, HW_CFG_SRST, "soft reset")?;
        for _ in 0..SPIN {
            if r.read(PMT_CTRL) & PMT_CTRL_READY != 0 {
                break;
            }
        }
        if r.read(PMT_CTRL) & PMT_CTRL_READY == 0 {
            return Err(InitError::Timeout("PMT_CTRL.READY"));
        }
        // The address the EEPROM loaded at reset (QEMU: the -nic's MAC).
        let lo = r.mac_read(MAC_ADDRL)?;
        let hi = r.mac_read(MAC_ADDRH)?;
        let mut mac = [
            lo as u8,
            (lo >> 8) as u8,
            (lo >> 16) as u8,
            (lo >> 24) as u8,
            hi as u8,
            (hi >> 8) as u8,
        ];
        if mac == [0; 6] || mac == [0xff; 6] || mac[0] & 1 == 1 {
            // No valid EEPROM: a locally administered unicast address.
            mac = [0x02, 0x00, 0x75, 0x72, 0x70, 0x6c];
            r.mac_write(
                MAC_ADDRL,
                u32::from_le_bytes([mac[0], mac[1], mac[2], mac[3]]),
            )?;
            r.mac_write(MAC_ADDRH, u32::from(mac[4]) | (u32::from(mac[5]) << 8))?;
        }
        self.mac = mac;
        r.phy_write(PHY_BMCR, BMCR_ANENABLE | BMCR_ANRESTART)?;
        let mut link = false;
        for _ in 0..SPIN / 100 {
            if r.phy_read(PHY_BMSR)? & BMSR_LINK != 0 {
                link = true;
                break;
            }
        }
        if !link {
            return Err(InitError::NoLink);
        }
        r.write(RX_CFG, 0);
        r.write(FIFO_INT, 0x4800_0000); // TX levels as at reset, RX status level 0
        r.write(TX_CFG, TX_CFG_TX_ON);
        r.mac_write(MAC_CR, MAC_CR_TXEN | MAC_CR_RXEN | MAC_CR_FDPX)?;
        r.write(INT_STS, u32::MAX);
        r.write(INT_EN, INT_RSFL);
        r.write(IRQ_CFG, IRQ_CFG_EN | IRQ_CFG_POL_HIGH | IRQ_CFG_PUSH_PULL);
        Ok(mac)
    }

    /// Acknowledges the receive interrupt (before the RX FIFO is drained:
    /// see the module docs).
    pub fn ack_rx_interrupt(&mut self) {
        self.regs.write(INT_STS, INT_RSFL);
    }

    /// The traffic so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    fn drain_tx_status(&mut self) {
        let used = (self.regs.read(TX_FIFO_INF) >> 16) & 0xff;
        for _ in 0..used {
            if self.regs.read(TX_STATUS_FIFO) & (1 << 15) != 0 {
                self.counters.tx_errors += 1;
            }
        }
    }

    /// Reads the next received frame into `self.rx`; its length without the CRC.
    fn receive_frame(&mut self) -> Option<usize> {
        loop {
            let waiting = (self.regs.read(RX_FIFO_INF) >> 16) & 0xff;
            if waiting == 0 {
                return None;
            }
            let status = self.regs.read(RX_STATUS_FIFO);
            let len = ((status >> 16) & 0x3fff) as usize;
            let words = len.div_ceil(4);
            let good = status & RX_STS_ERROR == 0 && (18..=FRAME_BYTES).contains(&len);
            for i in 0..words {
                let w = self.regs.read(RX_DATA_FIFO).to_le_bytes();
                if good {
                    self.rx[4 * i..4 * i + 4].copy_from_slice(&w);
                }
            }
            if good {
                self.counters.rx_frames += 1;
                return Some(len - 4);
            }
            self.counters.rx_dropped += 1;
        }
    }

    /// Whether the TX FIFO has room for a frame of `len` bytes (and its two command words).
    fn tx_room(&self, len: usize) -> bool {
        let free = (self.regs.read(TX_FIFO_INF) & 0xffff) as usize;
        free >= len.next_multiple_of(4) + 8
    }
}

/// A received frame, borrowed from the driver's receive buffer.
pub struct RxToken<'a>(&'a [u8]);

impl phy::RxToken for RxToken<'_> {
    fn consume<R, F>(self, f: F) -> R
    where
        F: FnOnce(&[u8]) -> R,
    {
        f(self.0)
    }
}

/// Room for one frame to send: the driver's transmit buffer and its registers.
pub struct TxToken<'a> {
    regs: &'a Regs,
    buf: &'a mut [u8; FRAME_BYTES],
    tag: &'a mut u16,
    counters: &'a mut Counters,
}

impl phy::TxToken for TxToken<'_> {
    fn consume<R, F>(self, len: usize, f: F) -> R
    where
        F: FnOnce(&mut [u8]) -> R,
    {
        let len = len.min(MTU);
        let r = f(&mut self.buf[..len]);
        *self.tag = self.tag.wrapping_add(1);
        let n = len as u32;
        self.regs
            .write(TX_DATA_FIFO, TX_CMD_A_FIRST | TX_CMD_A_LAST | n);
        self.regs
            .write(TX_DATA_FIFO, (u32::from(*self.tag) << 16) | n);
        for chunk in self.buf[..len].chunks(4) {
            let mut w = [0u8; 4];
            w[..chunk.len()].copy_from_slice(chunk);
            self.regs.write(TX_DATA_FIFO, u32::from_le_bytes(w));
        }
        self.counters.tx_frames += 1;
        r
    }
}

impl Device for Lan9118 {
    type RxToken<'a>
        = RxToken<'a>
    where
        Self: 'a;
    type TxToken<'a>
        = TxToken<'a>
    where
        Self: 'a;

    fn receive(&mut self, _timestamp: Instant) -> Option<(RxToken<'_>, TxToken<'_>)> {
        self.drain_tx_status();
        let len = self.receive_frame()?;
        Some((
            RxToken(&self.rx[..len]),
            TxToken {
                regs: &self.regs,
                buf: &mut self.tx,
                tag: &mut self.tag,
                counters: &mut self.counters,
            },
        ))
    }

    fn transmit(&mut self, _timestamp: Instant) -> Option<TxToken<'_>> {
        self.drain_tx_status();
        if !self.tx_room(MTU) {
            self.counters.tx_full += 1;
            return None;
        }
        Some(TxToken {
            regs: &self.regs,
            buf: &mut self.tx,
            tag: &mut self.tag,
            counters: &mut self.counters,
        })
    }

    fn capabilities(&self) -> DeviceCapabilities {
        let mut caps = DeviceCapabilities::default();
        caps.medium = Medium::Ethernet;
        caps.max_transmission_unit = MTU;
        caps.max_burst_size = Some(1);
        caps
    }
}
