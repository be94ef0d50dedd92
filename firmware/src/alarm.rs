//! Waking up on time or on traffic: the CMSDK APB timer 0 of the mps2-an386
//! (`0x4000_0000`, interrupt 8, counting the 25 MHz peripheral clock) as a
//! one-shot alarm, the Ethernet controller's interrupt 13, and [`wait`],
//! which sleeps (`wfi`) until either has fired.
//!
//! The Ethernet application's control period comes from this alarm: it is
//! set to the streamer's next due time, read on the SysTick clock
//! ([`crate::measure::InsnCounter`]), which counts the same 25 MHz clock.
//!
//! No device crate describes this board, so the interrupts arrive in
//! cortex-m-rt's `DefaultHandler` (every interrupt vector points to it), which
//! records which line fired and quiets it: the timer is acknowledged, the
//! Ethernet line (level-sensitive, held until the driver clears the
//! controller's status) is masked until [`rearm_ethernet`].

use core::ptr::write_volatile;
use core::sync::atomic::{AtomicBool, Ordering};

use cortex_m::peripheral::NVIC;
use cortex_m_rt::exception;

const TIMER0: usize = 0x4000_0000;
const CTRL: usize = 0x00;
const VALUE: usize = 0x04;
const RELOAD: usize = 0x08;
const INTCLEAR: usize = 0x0c;
const CTRL_ENABLE: u32 = 1 << 0;
const CTRL_IRQ: u32 = 1 << 3;
/// Timer ticks per µs (25 MHz).
const TICKS_PER_US: u64 = 25;

/// The interrupt lines used here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum Irq {
    /// CMSDK APB timer 0.
    Timer0 = 8,
    /// The LAN9118.
    Ethernet = crate::lan9118::IRQ,
}

// SAFETY: the numbers are the mps2-an386's interrupt lines (QEMU's model of
// the board), each below the 240 vectors cortex-m-rt provides.
unsafe impl cortex_m::interrupt::InterruptNumber for Irq {
    fn number(self) -> u16 {
        self as u16
    }
}

static TIMER_FIRED: AtomicBool = AtomicBool::new(false);
static ETHERNET_FIRED: AtomicBool = AtomicBool::new(false);

fn timer_write(offset: usize, value: u32) {
    // SAFETY: TIMER0 + offset is one of CMSDK APB timer 0's 32-bit registers
    // on this board; only this module (the alarm and its interrupt) touches it.
    unsafe { write_volatile((TIMER0 + offset) as *mut u32, value) }
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == Irq::Timer0 as i16 {
        timer_write(INTCLEAR, 1);
        timer_write(CTRL, 0);
        TIMER_FIRED.store(true, Ordering::Release);
    } else if irqn == Irq::Ethernet as i16 {
        NVIC::mask(Irq::Ethernet);
        ETHERNET_FIRED.store(true, Ordering::Release);
    } else if irqn >= 0 {
        // An interrupt nobody enabled: keep it from firing again.
        NVIC::mask(Other(irqn as u16));
    } else {
        // A fault that has no handler of its own.
        panic!("unexpected exception {irqn}");
    }
}

/// Another interrupt line, to mask.
#[derive(Clone, Copy)]
struct Other(u16);

// SAFETY: `irqn` came from the NVIC as an active interrupt, so it is a line.
unsafe impl cortex_m::interrupt::InterruptNumber for Other {
    fn number(self) -> u16 {
        self.0
    }
}

/// Enables both interrupt lines in the NVIC (the timer idle, the Ethernet
/// controller's interrupt as the driver configured it).
pub fn enable() {
    timer_write(CTRL, 0);
    timer_write(INTCLEAR, 1);
    // SAFETY: unmasking is what lets the handler above run; it shares only
    // atomics with the main program.
    unsafe {
        NVIC::unmask(Irq::Timer0);
        NVIC::unmask(Irq::Ethernet);
    }
}

/// Sets the alarm `us` µs from now (at least 1 µs, at most about 171 s).
pub fn alarm_in_us(us: u64) {
    let ticks = (us.clamp(1, u64::from(u32::MAX) / TICKS_PER_US) * TICKS_PER_US) as u32;
    timer_write(CTRL, 0);
    timer_write(INTCLEAR, 1);
    TIMER_FIRED.store(false, Ordering::Release);
    timer_write(RELOAD, ticks);
    timer_write(VALUE, ticks);
    timer_write(CTRL, CTRL_ENABLE | CTRL_IRQ);
}

/// Lets the Ethernet interrupt fire again (after the driver acknowledged it
/// and drained the receive FIFO).
pub fn rearm_ethernet() {
    // SAFETY: as in `enable`.
    unsafe { NVIC::unmask(Irq::Ethernet) }
}

/// Sleeps until the alarm or the Ethernet interrupt fires (returns at once if
/// one already has). Interrupts are masked while the flags are
/// checked, so one arriving in between still ends the `wfi`.
pub fn wait() {
    cortex_m::interrupt::free(|_| {
        if !TIMER_FIRED.load(Ordering::Acquire) && !ETHERNET_FIRED.load(Ordering::Acquire) {
            cortex_m::asm::wfi();
        }
    });
    // The handler ran when `free` unmasked interrupts; the caller polls everything.
    TIMER_FIRED.store(false, Ordering::Release);
    ETHERNET_FIRED.store(false, Ordering::Release);
}
