//! `--profile`: instruction counts per function in the firmware's profiled regions.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Stdio;

use super::firmware_dir;
use super::qemu::{qemu_command, wait_with_timeout};

/// The profiled regions: the firmware calls the start marker, then `urplan_profile_end`.
pub(super) const PROFILE_REGIONS: [(&str, &str); 2] = [
    ("urplan_profile_plan", "plan (Planner::solve)"),
    ("urplan_profile_trajectory", "trajectory (Trajectory::new)"),
];

/// Where the instructions go: runs the ELF once more with QEMU executing one
/// instruction per translation block and logging each executed block (`-singlestep
/// -d exec,nochain`), so that every logged line is one executed instruction with the
/// symbol of the function it is in. Counts, per region of [`PROFILE_REGIONS`], the
/// instructions of each function between the region's start marker and
/// `urplan_profile_end`, and prints the busiest functions and the share of software
/// double-precision arithmetic (the M4F's FPU is single precision only).
pub(super) fn profile(elf: &Path) -> Result<(), String> {
    use std::io::BufRead;
    let uart_file = firmware_dir().join("target").join("uart0-profile.bin");
    let mut cmd = qemu_command(elf, &uart_file);
    cmd.args(["-singlestep", "-d", "exec,nochain"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    eprintln!("xtask: profile the firmware under QEMU: {cmd:?}");
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start qemu-system-arm: {e}"))?;
    let stderr = child.stderr.take().expect("piped");
    let counter = std::thread::spawn(move || {
        let mut counts: Vec<BTreeMap<String, u64>> = vec![BTreeMap::new(); PROFILE_REGIONS.len()];
        let mut inside: Option<usize> = None;
        for line in std::io::BufReader::new(stderr).lines() {
            let line = line?;
            let Some(rest) = line.strip_prefix("Trace ") else {
                // `nochain` and `-icount` report every block they split; anything else is QEMU's.
                if !line.starts_with("Stopped execution of TB chain")
                    && !line.starts_with("cpu_io_recompile")
                {
                    eprintln!("{line}");
                }
                continue;
            };
            let symbol = rest.rsplit_once("] ").map_or("?", |(_, s)| s);
            if symbol == "urplan_profile_end" {
                inside = None;
            } else if let Some(r) = PROFILE_REGIONS.iter().position(|(m, _)| *m == symbol) {
                inside = Some(r);
            } else if let Some(r) = inside {
                *counts[r].entry(symbol.to_string()).or_default() += 1;
            }
        }
        std::io::Result::Ok(counts)
    });
    let status = wait_with_timeout(&mut child)?;
    let counts = counter
        .join()
        .expect("counter thread")
        .map_err(|e| format!("read qemu's log: {e}"))?;
    if !status.success() {
        return Err(format!("the firmware failed under QEMU ({status})"));
    }
    for ((marker, name), counts) in PROFILE_REGIONS.iter().zip(counts) {
        print_profile(name, counts).map_err(|e| format!("{e} ({marker})"))?;
    }
    Ok(())
}

/// Prints one region's profile: total, software-f64 share, busiest functions.
pub(super) fn print_profile(name: &str, counts: BTreeMap<String, u64>) -> Result<(), String> {
    let total: u64 = counts.values().sum();
    if total == 0 {
        return Err(format!(
            "the profile saw no instruction in the {name} region"
        ));
    }
    let pct = |n: u64| 100.0 * n as f64 / total as f64;
    let mut by_count: Vec<(String, u64)> = counts
        .into_iter()
        .map(|(s, n)| (format!("{:#}", rustc_demangle::demangle(&s)), n))
        .collect();
    by_count.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let soft_f64: u64 = by_count
        .iter()
        .filter(|(s, _)| {
            s.starts_with("__aeabi_d")
                || s.starts_with("__aeabi_f2d")
                || s.contains("compiler_builtins::float")
        })
        .map(|(_, n)| n)
        .sum();
    println!("profile of the {name}: {total} instructions");
    println!(
        "  software f64 arithmetic (__aeabi_d*, compiler_builtins::float): {soft_f64} ({:.1} %)",
        pct(soft_f64)
    );
    println!("  busiest functions:");
    for (s, n) in by_count.iter().take(20) {
        println!("  {n:>12} {:>5.1} %  {s}", pct(*n));
    }
    Ok(())
}
