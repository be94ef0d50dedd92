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
//! `--ethernet [--rate 125|500] [--fault close-reverse|protective-stop|overrun]` runs
//! the same ELF's Ethernet application against `urplan ur sim` instead (`ethernet.rs`).
//!
//! The parts: `build.rs` (cargo in `firmware/`), `qemu.rs` (the run), `sizes.rs`
//! (the figures and their check), `profile.rs` (`--profile`), `checks.rs` (the
//! path and the UART stream against the host's), `ethernet.rs` (the Ethernet run).

use std::fmt::Write as _;
use std::path::PathBuf;

use super::{EMBEDDED_TARGET, ensure_target, root};

mod build;
mod checks;
mod ethernet;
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
    let (mut bless, mut want_profile, mut want_ethernet) = (false, false, false);
    let (mut rate, mut fault) = (125u32, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--bless" => bless = true,
            "--profile" => want_profile = true,
            "--ethernet" => want_ethernet = true,
            "--rate" => {
                rate = match it.next().map(String::as_str) {
                    Some("125") => 125,
                    Some("500") => 500,
                    other => return Err(format!("--rate {other:?}: 125 or 500")),
                }
            }
            "--fault" => {
                fault = Some(ethernet::Fault::parse(
                    it.next().map_or("", String::as_str),
                )?)
            }
            other => {
                return Err(format!(
                    "firmware: unknown option {other:?} (usage: cargo xtask firmware [--bless] [--profile] \
                     | cargo xtask firmware --ethernet [--rate 125|500] [--fault close-reverse|protective-stop|overrun])"
                ));
            }
        }
    }
    if want_ethernet {
        ensure_target()?;
        ensure_qemu()?;
        build()?;
        ethernet::build_sim()?;
        let log = crate::root().join("target").join("firmware-ethernet.csv");
        ethernet::ethernet_once(&elf_path(), rate, fault, &log)?;
        eprintln!("xtask: the sim's log is {}", log.display());
        return Ok(());
    } else if fault.is_some() {
        return Err("--fault needs --ethernet".into());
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

/// The Ethernet checks of `cargo xtask test`: the run completes at 125 and
/// 500 Hz, and each fault ends in the stop it must (the ELF is built already).
/// The 125 Hz run's sim log is left at `target/firmware-ethernet.csv`.
pub fn ethernet_suite() -> Result<(), String> {
    ethernet::build_sim()?;
    let dir = crate::root().join("target");
    let cases: [(u32, Option<ethernet::Fault>, &str); 5] = [
        (500, None, "firmware-ethernet-500.csv"),
        (
            500,
            Some(ethernet::Fault::CloseReverse),
            "firmware-ethernet-close-reverse.csv",
        ),
        (
            125,
            Some(ethernet::Fault::ProtectiveStop),
            "firmware-ethernet-protective-stop.csv",
        ),
        (
            125,
            Some(ethernet::Fault::Overrun),
            "firmware-ethernet-overrun.csv",
        ),
        (125, None, "firmware-ethernet.csv"),
    ];
    for (rate, fault, log) in cases {
        let s = ethernet::ethernet_once(&elf_path(), rate, fault, &dir.join(log))?;
        eprintln!(
            "xtask: Ethernet {rate} Hz{}: {} ({} of {} setpoints sent, {} targets executed); worst period error: sim {:.4} s, board {:.4} s",
            fault.map_or(String::new(), |f| format!(", fault {f:?}")),
            s["end"],
            s["setpoints_sent"],
            s["setpoints"],
            s["executed"],
            s["worst_period_error_s"].as_f64().unwrap_or(f64::NAN),
            s["mcu_worst_period_error_s"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
