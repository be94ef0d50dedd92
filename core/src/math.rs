//! `f32` elementary functions that are fast on a Cortex-M4F and the same
//! bit for bit on every target: [`sqrt`] and [`sincos`].
//!
//! # Square root
//!
//! Every square root in core goes through [`sqrt`]. On Arm hard-float
//! targets (the firmware's `thumbv7em-none-eabihf`) it is the VFP's
//! `vsqrt.f32`, one instruction, from the `urplan-vsqrt` crate (which holds
//! the one `asm!`, so that core stays free of `unsafe`); elsewhere it is
//! `libm::sqrtf` (`sqrtss` on x86-64). Both are IEEE 754's correctly rounded
//! square root, so they agree bit for bit on every input (NaN payloads
//! aside), and a plan on the host equals the firmware's. `libm::sqrtf` alone
//! runs in software on the M4F: about 15 % of an exp1 plan.
//!
//! Inverse kinematics keeps `libm::sqrtf` (the same bits): it is not hot (a
//! goal's IK is ~1 % of a plan), and with the root inlined LLVM unrolled
//! more of it, 3.7 KiB of flash for nothing measurable.
//!
//! # Sine and cosine
//!
//! `libm::sinf`/`cosf` evaluate their polynomials in `f64`, which a
//! Cortex-M4F does in software: measured under QEMU, the six `sincosf` of
//! one forward kinematics took about 64 % of a whole exp1 plan. [`sincos`]
//! uses single-precision arithmetic throughout (one FPU instruction each on
//! the M4F) and is the same bit for bit on every IEEE-754 target, since Rust
//! never fuses or reorders float operations.
//!
//! Method (Cephes `sinf`/`cosf`): reduce by the nearest multiple of π/2 with
//! π/2 split in three parts (exact products for |x| < 2¹⁵), then minimax
//! polynomials of degree 7 (sine) and 8 (cosine) on [−π/4, π/4]. Error: at
//! most 2·10⁻⁷ absolute for |x| ≤ 100 (tested against `f64`); NaN and
//! infinities give NaN.

/// The square root of `x`, correctly rounded (IEEE 754 squareRoot): the
/// same bits on the host and on the M4F, where it is one `vsqrt.f32`. See
/// the [module docs](self).
#[inline(always)]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        urplan_vsqrt::sqrt(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// π/2 in three parts (Cephes' π/4 split, doubled); the first two have so
/// few significant bits that `k · part` is exact for the |k| this sees.
const PIO2_1: f32 = 1.570_312_5; // 0x3fc9_0000, exactly
const PIO2_2: f32 = 4.837_513e-4; // 0x39fd_a000 = 4.837512969970703125e-4, exactly
const PIO2_3: f32 = 7.549_79e-8; // the rest, rounded

/// Sine and cosine of `x` (radians), in `f32`.
#[inline]
pub fn sincos(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    // Nearest integer by a saturating cast (one instruction, unlike a libm
    // call); exact for the |x| < 2²⁴ where the reduction is accurate anyway.
    let y = x * core::f32::consts::FRAC_2_PI;
    let q = (y + 0.5f32.copysign(y)) as i32;
    let k = q as f32;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    // Quadrant: q mod 4.
    match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_f64_over_the_joint_range_and_beyond() {
        let mut worst: f64 = 0.0;
        let n = 2_000_000;
        for i in 0..=n {
            let x = -100.0 + 200.0 * (i as f32 / n as f32);
            let (s, c) = sincos(x);
            let (s64, c64) = f64::from(x).sin_cos();
            worst = worst
                .max((f64::from(s) - s64).abs())
                .max((f64::from(c) - c64).abs());
        }
        assert!(worst < 2e-7, "worst error {worst}");
    }

    #[test]
    fn sqrt_is_correctly_rounded() {
        // The f64 root of an f32 rounded once to f32 is the correctly rounded
        // f32 root (f64 has more than 2·24 + 2 bits), so this is IEEE's answer.
        let mut x = f32::from_bits(1); // the smallest subnormal
        while x.is_finite() {
            for y in [x, x.next_up(), 1.5 * x, x * 1.7320508] {
                assert_eq!(
                    sqrt(y).to_bits(),
                    (f64::from(y).sqrt() as f32).to_bits(),
                    "{y:e}"
                );
            }
            x *= 2.0;
        }
        assert_eq!(sqrt(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(sqrt(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(sqrt(f32::INFINITY), f32::INFINITY);
        assert!(sqrt(-1.0).is_nan() && sqrt(f32::NAN).is_nan() && sqrt(f32::NEG_INFINITY).is_nan());
    }

    #[test]
    fn exact_points_and_non_finite_input() {
        assert_eq!(sincos(0.0), (0.0, 1.0));
        let (s, c) = sincos(core::f32::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-7 && c.abs() < 1e-7);
        assert!(sincos(f32::NAN).0.is_nan());
        assert!(sincos(f32::INFINITY).1.is_nan());
    }
}
