//! Flash, RAM and stack figures: read from the ELF, reported, and compared with
//! `firmware/expected/urplan-firmware.size` (growth fails; `--bless` records).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::root;

/// The board's memory map as `firmware/link/memory.x` states it.
pub(super) const FLASH: (u64, u64) = (0x0000_0000, 512 * 1024);

pub(super) const RAM: (u64, u64) = (0x2000_0000, 128 * 1024);

pub(super) const SIZE_FILE: &str = "firmware/expected/urplan-firmware.size";

/// Flash and RAM bytes of the ELF (see the module docs), and the bytes of its main sections.
pub(super) type Sizes = (BTreeMap<&'static str, u64>, BTreeMap<&'static str, u64>);

pub(super) fn sizes(elf: &Path) -> Result<Sizes, String> {
    use object::{Object, ObjectSection, SectionFlags};
    let data = std::fs::read(elf).map_err(|e| format!("read {}: {e}", elf.display()))?;
    let file = object::File::parse(&*data).map_err(|e| format!("parse {}: {e}", elf.display()))?;
    let in_region = |addr: u64, (base, len): (u64, u64)| addr >= base && addr < base + len;
    let (mut flash, mut ram) = (0u64, 0u64);
    let mut by_name: BTreeMap<&'static str, u64> = BTreeMap::new();
    for s in file.sections() {
        let SectionFlags::Elf { sh_flags, .. } = s.flags() else {
            continue;
        };
        if sh_flags.0 & object::elf::SHF_ALLOC.0 == 0 || s.size() == 0 {
            continue;
        }
        let name = s.name().unwrap_or("?");
        let has_bytes = s.file_range().is_some();
        if in_region(s.address(), FLASH) {
            flash += s.size();
        } else if in_region(s.address(), RAM) {
            ram += s.size();
            if has_bytes {
                flash += s.size(); // its initial image is copied from flash at reset
            }
        } else {
            return Err(format!(
                "section {name} at {:#x} lies outside flash and RAM",
                s.address()
            ));
        }
        for known in [
            ".vector_table",
            ".text",
            ".rodata",
            ".data",
            ".bss",
            ".uninit",
        ] {
            if name == known {
                *by_name.entry(known).or_default() += s.size();
            }
        }
    }
    let mut m = BTreeMap::new();
    m.insert("flash", flash);
    m.insert("ram", ram);
    Ok((m, by_name))
}

/// The ELF's symbols from core's float formatting (`core::num::flt2dec`,
/// `core::fmt::float`), demangled. The firmware prints floats as bits
/// (`firmware/src/describe.rs`); one `{:?}` or `{}` of a float, or a panic message
/// that formats one, links all of it (about 30 KiB of flash).
pub(super) fn float_formatting_symbols(elf: &Path) -> Result<Vec<String>, String> {
    use object::{Object, ObjectSymbol};
    let data = std::fs::read(elf).map_err(|e| format!("read {}: {e}", elf.display()))?;
    let file = object::File::parse(&*data).map_err(|e| format!("parse {}: {e}", elf.display()))?;
    let mut found: Vec<String> = file
        .symbols()
        .filter_map(|s| {
            s.name()
                .ok()
                .map(|n| format!("{:#}", rustc_demangle::demangle(n)))
        })
        .filter(|n| is_float_formatting(n))
        .collect();
    found.sort();
    found.dedup();
    Ok(found)
}

/// Whether a demangled symbol is part of core's float formatting.
fn is_float_formatting(name: &str) -> bool {
    name.starts_with("core::num::flt2dec::") || name.starts_with("core::fmt::float::")
}

pub(super) fn report(
    figures: &BTreeMap<&'static str, u64>,
    measure: &serde_json::Value,
) -> Result<(), String> {
    let get = |k: &str| {
        measure
            .get(k)
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0)
    };
    let cal = measure
        .get("calibration")
        .ok_or("the measure line has no calibration")?;
    let (expected, counted) = (
        cal.get("expected")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0),
        cal.get("counted")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0),
    );
    // The count is exact to one SysTick tick, plus the few instructions around the loop.
    if expected == 0 || counted.abs_diff(expected) > 2 * get("insns_per_tick") {
        return Err(format!(
            "the instruction counter is off: a loop of {expected} instructions counted {counted}"
        ));
    }
    // The firmware's square root must be the host's, bit for bit (see urplan_core::math).
    if get("sqrt_checked") == 0 || get("sqrt_mismatches") != 0 {
        return Err(format!(
            "the firmware's math::sqrt differs from libm::sqrtf on {} of {} inputs",
            get("sqrt_mismatches"),
            get("sqrt_checked")
        ));
    }
    eprintln!(
        "xtask: firmware: math::sqrt equals libm::sqrtf bit for bit on {} inputs; ~{} instructions a call through a pointer (libm::sqrtf ~{})",
        get("sqrt_checked"),
        get("sqrt_insns"),
        get("libm_sqrtf_insns"),
    );
    let (flash, statics, stack) = (
        figures.get("flash").copied().unwrap_or(0),
        figures.get("ram").copied().unwrap_or(0),
        figures.get("stack_high_water").copied().unwrap_or(0),
    );
    // No MPU guard on the v7-M stack: a stack that used its last words probably overran
    // into .bss.
    if stack + 64 >= get("stack_bytes") {
        return Err(format!(
            "the firmware's stack reached {stack} of {} bytes: it probably overflowed into .bss",
            get("stack_bytes")
        ));
    }
    let plan = get("plan_insns");
    let evals = get("clearance_evals");
    // The collision model's forward kinematics calls `urplan_core::math::sincos` once
    // per joint.
    let trig = evals * get("core_sincos_per_eval_insns");
    eprintln!(
        "xtask: firmware: flash {:.1} KiB (goal <= 256), RAM {:.1} KiB statics + {:.1} KiB stack = {:.1} KiB (<= 128), \
         planner {} B",
        flash as f64 / 1024.0,
        statics as f64 / 1024.0,
        stack as f64 / 1024.0,
        (statics + stack) as f64 / 1024.0,
        get("planner_bytes"),
    );
    eprintln!(
        "xtask: firmware: exp1 plan {plan} instructions = {:.1} ms at 168 MHz, 1 instruction/cycle (goal < 100 ms); \
         {evals} clearance evaluations of ~{} instructions, ~{} of them in six math::sincos (~{:.0} % of the plan)",
        plan as f64 / 168_000.0,
        get("clearance_eval_insns"),
        get("core_sincos_per_eval_insns"),
        if plan > 0 {
            100.0 * trig as f64 / plan as f64
        } else {
            0.0
        },
    );
    Ok(())
}

pub(super) fn read_figures(path: &Path) -> Result<BTreeMap<String, u64>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("read {}: {e}", path.display()))?;
    let mut m = BTreeMap::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(k), Some(v), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(format!(
                "{}:{}: expected `name bytes`, got {line:?}",
                path.display(),
                n + 1
            ));
        };
        let v = v.parse().map_err(|e| {
            format!(
                "{}:{}: {v:?} is not a byte count: {e}",
                path.display(),
                n + 1
            )
        })?;
        m.insert(k.to_string(), v);
    }
    Ok(m)
}

pub(super) fn write_figures(
    path: &Path,
    figures: &BTreeMap<&'static str, u64>,
) -> Result<(), String> {
    let mut s = String::from(
        "# urplan-firmware: bytes of flash (code, constants, .data image), RAM (statics),\n\
         # and the stack's measured high-water mark.\n\
         # `cargo xtask firmware` fails when a figure grows past this; `cargo xtask firmware --bless`\n\
         # rewrites the file (commit it with the change that made it grow).\n",
    );
    for (k, v) in figures {
        let _ = writeln!(s, "{k} {v}");
    }
    std::fs::write(path, s).map_err(|e| format!("write {}: {e}", path.display()))
}

/// Bytes a figure may exceed its record by before it counts as growth. The
/// firmware's symbol hashes include the checkout's path (Cargo's metadata of
/// a path package), which moves code layout by a few bytes between clones
/// (measured: 8 bytes of `.text` between two checkout depths); real growth
/// is larger than this.
pub(super) const SIZE_SLACK: u64 = 64;

/// What grew past (or is missing from) `expected`, and what shrank.
pub(super) fn compare_figures(
    expected: &BTreeMap<String, u64>,
    figures: &BTreeMap<&'static str, u64>,
) -> (Vec<String>, Vec<String>) {
    let (mut grew, mut shrank) = (Vec::new(), Vec::new());
    for (k, &now) in figures {
        match expected.get(*k) {
            Some(&was) if now > was + SIZE_SLACK => {
                grew.push(format!("{k} grew from {was} to {now} bytes"))
            }
            Some(&was) if now > was => {}
            Some(&was) if now < was => shrank.push(format!("{k} shrank from {was} to {now} bytes")),
            Some(_) => {}
            None => grew.push(format!("{k} ({now} bytes) is not recorded")),
        }
    }
    (grew, shrank)
}

pub(super) fn check_figures(
    figures: &BTreeMap<&'static str, u64>,
    bless: bool,
) -> Result<(), String> {
    let path = root().join(SIZE_FILE);
    if bless {
        write_figures(&path, figures)?;
        eprintln!("xtask: recorded the firmware's figures in {SIZE_FILE}");
        return Ok(());
    }
    let expected = read_figures(&path)
        .map_err(|e| format!("{e} (record the figures with `cargo xtask firmware --bless`)"))?;
    let (grew, shrank) = compare_figures(&expected, figures);
    for s in shrank {
        eprintln!("xtask: {s} (`cargo xtask firmware --bless` records it)");
    }
    if grew.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "firmware sizes: {}; if that is intended, run `cargo xtask firmware --bless` and commit {SIZE_FILE}",
            grew.join(", ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_formatting_is_recognised_by_its_paths() {
        assert!(is_float_formatting(
            "core::num::flt2dec::strategy::grisu::format_shortest_opt"
        ));
        assert!(is_float_formatting(
            "core::fmt::float::float_to_decimal_common_shortest::<f32>"
        ));
        assert!(!is_float_formatting("<core::fmt::Formatter>::pad_integral"));
        assert!(!is_float_formatting(
            "compiler_builtins::float::add::__adddf3"
        ));
    }

    #[test]
    fn growth_fails_and_shrinking_is_reported() {
        let expected: BTreeMap<String, u64> = [("flash".to_string(), 100), ("ram".to_string(), 50)]
            .into_iter()
            .collect();
        let mut now = BTreeMap::new();
        now.insert("flash", 100u64);
        now.insert("ram", 49u64);
        let (grew, shrank) = compare_figures(&expected, &now);
        assert!(grew.is_empty());
        assert_eq!(shrank, ["ram shrank from 50 to 49 bytes"]);
        now.insert("flash", 100 + SIZE_SLACK);
        let (grew, _) = compare_figures(&expected, &now);
        assert!(grew.is_empty(), "within the slack: {grew:?}");
        now.insert("flash", 101 + SIZE_SLACK);
        now.insert("stack_high_water", 7);
        let (grew, _) = compare_figures(&expected, &now);
        assert_eq!(
            grew,
            [
                &format!("flash grew from 100 to {} bytes", 101 + SIZE_SLACK)[..],
                "stack_high_water (7 bytes) is not recorded"
            ]
        );
    }

    #[test]
    fn figures_round_trip_and_bad_lines_are_named() {
        let dir = std::env::temp_dir().join(format!("urplan-xtask-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("x.size");
        let mut f = BTreeMap::new();
        f.insert("flash", 100u64);
        f.insert("ram", 50u64);
        write_figures(&file, &f).unwrap();
        let back = read_figures(&file).unwrap();
        assert_eq!(back.get("flash"), Some(&100));
        assert_eq!(back.get("ram"), Some(&50));
        std::fs::write(&file, "flash 12 34\n").unwrap();
        assert!(read_figures(&file).unwrap_err().contains(":1:"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
