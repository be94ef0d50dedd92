//! `vsqrt.f32`, the Arm VFP's single-precision square root, as a safe function.
//!
//! `urplan-core` forbids `unsafe` and `libm` 0.2.16 has no Arm path, so on a
//! Cortex-M4F every `libm::sqrtf` ran in software (about 15 % of an exp1
//! plan). `urplan_core::math::sqrt` calls [`sqrt`] instead on Arm hard-float
//! (`eabihf`) targets, the only place this crate is a dependency; the one
//! `asm!` lives here, outside core.
//!
//! `vsqrt.f32` is IEEE 754's squareRoot in the current rounding mode:
//! correctly rounded to nearest, ties to even, in the FPSCR's reset state,
//! which `cortex-m-rt` leaves alone (round to nearest, flush-to-zero and
//! default-NaN off, so subnormals are exact). That is the same function as
//! `libm::sqrtf` on the host (x86 `sqrtss`, also correctly rounded), so the
//! two agree bit for bit on every input except the payload of a NaN result,
//! which no caller in urplan looks at (a NaN clearance rejects either way).
//! The firmware checks the agreement at boot on a sweep of inputs.
#![no_std]
#![cfg(all(target_arch = "arm", target_abi = "eabihf"))]

/// The square root of `x`, correctly rounded (`vsqrt.f32`).
///
/// Rust's `asm!` cannot name an S register on this target (its register
/// classes for them require `vfp2`, which includes double precision, and
/// the M4F's FPU is single-precision only), so `x` and the result travel in
/// core registers and the instruction borrows `s0`, saved and restored
/// around it: five instructions plus two moves, against ~90 for `libm`'s
/// software root.
#[inline(always)]
pub fn sqrt(x: f32) -> f32 {
    let r: f32;
    // SAFETY: the block pushes `s0`, computes in it, copies the result out and
    // pops `s0` back, so no register the compiler uses changes besides the
    // declared output; it touches no memory but its own 4-byte stack slot, and
    // no APSR flag (`vsqrt` sets only FPSCR's sticky exception bits, which
    // nothing in urplan reads). Every eabihf target has a VFP with `vsqrt.f32`.
    unsafe {
        core::arch::asm!(
            "vpush {{s0}}",
            "vmov s0, {x}",
            "vsqrt.f32 s0, s0",
            "vmov {r}, s0",
            "vpop {{s0}}",
            x = in(reg) x,
            r = lateout(reg) r,
            options(pure, nomem, preserves_flags),
        );
    }
    r
}
