//! What the firmware measures about itself: instructions executed and stack depth.
//!
//! # Counting instructions
//! QEMU is started with `-icount shift=0`: every guest instruction advances QEMU's
//! virtual clock by exactly 2^0 = 1 ns, whatever the host does. SysTick runs from the
//! processor clock, which on QEMU's mps2 boards is 25 MHz of that virtual clock, so one
//! SysTick tick is 40 instructions. [`InsnCounter`] runs SysTick free (reload
//! 2^24 - 1), counts its wraps in the SysTick exception, and converts ticks to
//! instructions: a count is exact to one tick, i.e. to 40 instructions.
//! [`calibrate`] checks the conversion at boot on a loop of known length.
//! (QEMU does not implement the DWT cycle counter: `DWT.CYCCNT` reads 0.)
//!
//! On silicon the same SysTick counts cycles instead; the firmware's
//! "at 168 MHz" figure is instructions / 168 MHz, i.e. it assumes one cycle per
//! instruction (loads, taken branches and `vdiv`/`vsqrt` take more on a Cortex-M4F,
//! flash wait states more again).
//!
//! # Stack high-water mark
//! cortex-m-rt's `paint-stack` feature fills the RAM between `_stack_end` (end of
//! `.bss`) and `_stack_start` (end of RAM) with `0xCCCC_CCCC` at reset.
//! [`stack_high_water`] finds the lowest word that no longer holds the paint.

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::{SCB, SYST, syst::SystClkSource};
use cortex_m_rt::exception;

/// QEMU's mps2 system clock, Hz of virtual time.
const SYSCLK_HZ: u64 = 25_000_000;
/// Instructions per virtual nanosecond (`-icount shift=0`).
const NS_PER_INSN: u64 = 1;
/// Instructions per SysTick tick.
pub const INSNS_PER_TICK: u64 = 1_000_000_000 / SYSCLK_HZ / NS_PER_INSN;

const RELOAD: u32 = 0x00FF_FFFF;

static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// A free-running SysTick read as an instruction count (see the module docs).
pub struct InsnCounter {
    _syst: SYST,
}

impl InsnCounter {
    /// Starts SysTick from the processor clock, interrupting on every wrap.
    pub fn start(mut syst: SYST) -> Self {
        syst.disable_counter();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        // QEMU holds the cleared counter at 0 until its first reload; counting from
        // there would add a spurious wrap.
        while SYST::get_current() == 0 {}
        cortex_m::interrupt::free(|_| {
            WRAPS.store(0, Ordering::Relaxed);
            SCB::clear_pendst();
        });
        InsnCounter { _syst: syst }
    }

    /// Instructions since [`InsnCounter::start`], to within [`INSNS_PER_TICK`].
    pub fn now(&self) -> u64 {
        loop {
            let before = WRAPS.load(Ordering::Relaxed);
            let current = SYST::get_current();
            // A wrap that happened but whose exception has not run yet would be lost.
            let pending = SCB::is_pendst_pending();
            let after = WRAPS.load(Ordering::Relaxed);
            if before == after && !pending {
                let ticks =
                    u64::from(before) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - current);
                return ticks * INSNS_PER_TICK;
            }
        }
    }

    /// Instructions `f` takes, and its result.
    pub fn count<T>(&self, f: impl FnOnce() -> T) -> (u64, T) {
        let t0 = self.now();
        let r = f();
        (self.now() - t0, r)
    }
}

/// Counts a loop of `2 * n` instructions (`subs` + `bne`, `n` times) and returns the
/// measured count, so that the conversion in [`InsnCounter`] is checked, not assumed.
pub fn calibrate(counter: &InsnCounter, n: u32) -> u64 {
    counter
        .count(|| {
            // SAFETY: a register-only countdown loop; touches no memory.
            unsafe {
                core::arch::asm!(
                    "2:",
                    "subs {0}, {0}, #1",
                    "bne 2b",
                    inout(reg) n => _,
                    options(nomem, nostack),
                );
            }
        })
        .0
}

/// The stack: its size and the deepest extent used so far, bytes.
pub struct StackUse {
    /// Bytes between `_stack_end` and `_stack_start`.
    pub size: usize,
    /// Bytes from the top of the stack to the deepest word that lost its paint.
    pub high_water: usize,
}

/// Measures the stack against cortex-m-rt's paint (see the module docs).
pub fn stack_high_water() -> StackUse {
    unsafe extern "C" {
        static _stack_end: u32;
        static _stack_start: u32;
    }
    // Only the symbols' addresses are taken; the linker script defines both, 4-aligned,
    // with _stack_end <= _stack_start.
    let end = &raw const _stack_end as usize;
    let start = &raw const _stack_start as usize;
    // Interrupts are masked so that no exception frame is pushed while the paint is read.
    let lowest_used = cortex_m::interrupt::free(|_| {
        let mut p = end;
        while p < start {
            // SAFETY: [end, start) is RAM reserved for the stack, 4-aligned (asserted by
            // cortex-m-rt's linker script), and nothing else runs while it is read.
            let word = unsafe { core::ptr::read_volatile(p as *const u32) };
            if word != cortex_m_rt::STACK_PAINT_VALUE {
                break;
            }
            p += 4;
        }
        p
    });
    StackUse {
        size: start - end,
        high_water: start - lowest_used,
    }
}

/// Start of the plan's region in `cargo xtask firmware --profile` (which counts the
/// instructions executed in each function between a start marker and
/// [`urplan_profile_end`]). The markers' bodies are opaque and different (one, two,
/// three `nop`s), so that no call is optimised away and no two are merged into one symbol.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn urplan_profile_plan() {
    // SAFETY: a `nop`.
    unsafe { core::arch::asm!("nop", options(nomem, nostack, preserves_flags)) }
}

/// Start of the trajectory's region in `cargo xtask firmware --profile`.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn urplan_profile_trajectory() {
    // SAFETY: two `nop`s.
    unsafe { core::arch::asm!("nop", "nop", options(nomem, nostack, preserves_flags)) }
}

/// End of a region of `cargo xtask firmware --profile`.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn urplan_profile_end() {
    // SAFETY: three `nop`s.
    unsafe {
        core::arch::asm!(
            "nop",
            "nop",
            "nop",
            options(nomem, nostack, preserves_flags)
        )
    }
}
