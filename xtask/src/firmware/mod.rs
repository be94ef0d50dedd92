//! `cargo xtask firmware [--bless] [--profile]`: builds `firmware/` for the Cortex-M4F, runs it under
//! QEMU (mps2-an386) with UART0 captured to a file, prints what it printed, and checks
//! - its exit status (0 = planned and sent),
//! - determinism: its waypoints (printed as `f32` bit patterns) and its path length
//!   equal, bit for bit, those of `urplan plan --scene exp1 --seed N --json` on the host,
//! - the link: the bytes from UART0 decode, with the driver's receiver, into exactly the
//!   setpoint stream the host computes for that path,
//! - that it links none of core's float formatting (it prints floats as bits),
//! - its flash/RAM sizes and stack high-water mark against
//!   `firmware/expected/urplan-firmware.size` (growth fails; `--bless` records new figures).
//!
//! Sizes are read from the ELF's section headers: flash = every allocated section in the
//! flash region (vector table, `.text`, `.rodata`) plus the load image of `.data`;
//! RAM = every allocated section in the RAM region (`.data`, `.bss`, `.uninit`), without
//! the stack, which is measured separately (painted at reset, scanned at the end).
//!
//! The parts: `build.rs` (cargo in `firmware/`), `qemu.rs` (the run), `sizes.rs`
//! (the figures and their check), `profile.rs` (`--profile`), `checks.rs` (the
//! path and the UART stream against the host's).

use std::fmt::Write as _;
use std::path::PathBuf;

use super::{EMBEDDED_TARGET, ensure_target, root};

mod build;
mod checks;
mod profile;
mod qemu;
mod sizes;

use build::build;
use checks::{check_determinism, check_uart, json_u64, measure_line, parse_path_bits, plan_line};
use profile::profile;
use qemu::{ensure_qemu, run_qemu};
use sizes::{check_figures, float_formatting_symbols, report, sizes};

fn firmware_dir() -> PathBuf {
    root().join("firmware")
}

/// The ELF the issue names: `firmware/target/thumbv7em-none-eabihf/release/urplan-firmware`.
pub fn elf_path() -> PathBuf {
    firmware_dir()
        .join("target")
        .join(EMBEDDED_TARGET)
        .join("release")
        .join("urplan-firmware")
}

/// What the firmware run produced.
pub struct RunOutput {
    /// Semihosting stdout, one JSON object a line.
    pub stdout: String,
    /// Every byte QEMU captured from UART0.
    pub uart: Vec<u8>,
}

/// `cargo xtask firmware`.
pub fn firmware(args: &[String]) -> Result<(), String> {
    let (mut bless, mut want_profile) = (false, false);
    for a in args {
        match a.as_str() {
            "--bless" => bless = true,
            "--profile" => want_profile = true,
            other => {
                return Err(format!(
                    "firmware: unknown option {other:?} (usage: cargo xtask firmware [--bless] [--profile])"
                ));
            }
        }
    }
    ensure_target()?;
    ensure_qemu()?;
    build()?;
    let (mut figures, sections) = sizes(&elf_path())?;
    let floats = float_formatting_symbols(&elf_path())?;
    if !floats.is_empty() {
        return Err(format!(
            "the firmware links core's float formatting ({} symbols, e.g. {}): something formats \
             an f32/f64 ({{:?}}, {{}}, an error's Display, a panic message such as f64::clamp's); \
             print its bits instead (see firmware/src/describe.rs)",
            floats.len(),
            floats[0]
        ));
    }
    let out = run_qemu(&elf_path())?;
    print!("{}", out.stdout);
    let measure = measure_line(&out.stdout)?;
    let mut s = String::from("xtask: firmware sections (bytes):");
    for (k, v) in &sections {
        let _ = write!(s, " {k}={v}");
    }
    eprintln!("{s}");
    figures.insert(
        "stack_high_water",
        json_u64(&measure, "stack_high_water_bytes")?,
    );
    report(&figures, &measure)?;
    check_figures(&figures, bless)?;
    let path = parse_path_bits(plan_line(&out.stdout)?)
        .map_err(|e| format!("the firmware's path: {e}"))?;
    let length_bits = u32::try_from(json_u64(&measure, "path_length_bits")?)
        .map_err(|_| "the firmware's \"path_length_bits\" is not an f32 bit pattern")?;
    let plan: serde_json::Value = serde_json::from_str(plan_line(&out.stdout)?)
        .map_err(|e| format!("the firmware's plan line: {e}"))?;
    let frames_sent = json_u64(&plan, "frames_sent")?;
    check_uart(&path, &out.uart, frames_sent)?;
    if want_profile {
        profile(&elf_path())?;
    }
    check_determinism(&out.stdout, &path, f32::from_bits(length_bits))
}
