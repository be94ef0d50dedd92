//! `cargo xtask firmware [--bless] [--profile]`: builds `firmware/` for the Cortex-M4F, runs it under
//! QEMU (mps2-an386) with UART0 captured to a file, prints what it printed, and checks
//! - its exit status (0 = planned and sent),
//! - determinism: its waypoints equal, bit for bit, those of `urplan plan --scene exp1
//!   --seed N --json` on the host,
//! - the link: the bytes from UART0 decode, with the driver's receiver, into exactly the
//!   setpoint stream the host computes for that path,
//! - its flash/RAM sizes and stack high-water mark against
//!   `firmware/expected/urplan-firmware.size` (growth fails; `--bless` records new figures).
//!
//! Sizes are read from the ELF's section headers: flash = every allocated section in the
//! flash region (vector table, `.text`, `.rodata`) plus the load image of `.data`;
//! RAM = every allocated section in the RAM region (`.data`, `.bss`, `.uninit`), without
//! the stack, which is measured separately (painted at reset, scanned at the end).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{EMBEDDED_TARGET, ensure_target, root, run};

/// The board's memory map as `firmware/link/memory.x` states it.
const FLASH: (u64, u64) = (0x0000_0000, 512 * 1024);
const RAM: (u64, u64) = (0x2000_0000, 128 * 1024);
/// A whole run under QEMU takes seconds; past this it hangs.
const QEMU_TIMEOUT: Duration = Duration::from_secs(300);
const SIZE_FILE: &str = "firmware/expected/urplan-firmware.size";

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
    let path =
        parse_path(plan_line(&out.stdout)?).map_err(|e| format!("the firmware's path: {e}"))?;
    let plan: serde_json::Value = serde_json::from_str(plan_line(&out.stdout)?)
        .map_err(|e| format!("the firmware's plan line: {e}"))?;
    let frames_sent = json_u64(&plan, "frames_sent")?;
    check_uart(&path, &out.uart, frames_sent)?;
    if want_profile {
        profile(&elf_path())?;
    }
    check_determinism(&out.stdout, &path)
}

/// Installs `qemu-system-arm` with apt when it is missing and we are root.
fn ensure_qemu() -> Result<(), String> {
    if Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
    {
        return Ok(());
    }
    let uid = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    if uid.ok().as_deref() != Some("0") {
        return Err(
            "qemu-system-arm is missing; install it with: sudo apt-get install -y qemu-system-arm"
                .into(),
        );
    }
    run(
        "apt-get update",
        Command::new("apt-get").args(["update", "-qq"]),
    )?;
    run(
        "install qemu-system-arm",
        Command::new("apt-get")
            .args(["install", "-y", "-qq", "qemu-system-arm"])
            .env("DEBIAN_FRONTEND", "noninteractive"),
    )
}

/// `cargo <subcommand>` in the firmware crate, with its own `.cargo/config.toml` and
/// target dir. Source paths are remapped (the repository to `/urplan`, Cargo's home to
/// `/cargo-home`) so that the panic locations in `.rodata`, and with them the sizes,
/// do not depend on where the repository was cloned.
fn firmware_cargo(subcommand: &str) -> Command {
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
    let mut flags = vec![format!("--remap-path-prefix={}=/urplan", root().display())];
    if let Some(home) = cargo_home {
        flags.push(format!(
            "--remap-path-prefix={}=/cargo-home",
            home.display()
        ));
    }
    let flags: Vec<String> = flags.iter().map(|f| format!("{f:?}")).collect();
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(firmware_dir())
        .args([subcommand, "--release", "--target-dir"])
        .arg(firmware_dir().join("target"))
        // Appended to the linker-script flags of firmware/.cargo/config.toml.
        .arg("--config")
        .arg(format!(
            "target.{EMBEDDED_TARGET}.rustflags=[{}]",
            flags.join(", ")
        ))
        // The host's flags would replace the firmware's linker-script flags.
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET")
        .env_remove("CARGO_TARGET_DIR");
    c
}

/// Builds the firmware and lints it (`clippy -D warnings`; the workspace's clippy run
/// does not reach it).
fn build() -> Result<(), String> {
    run("build the firmware", &mut firmware_cargo("build"))?;
    let mut lint = firmware_cargo("clippy");
    lint.args(["--", "-D", "warnings"]);
    run("clippy on the firmware", &mut lint)
}

/// Flash and RAM bytes of the ELF (see the module docs), and the bytes of its main sections.
type Sizes = (BTreeMap<&'static str, u64>, BTreeMap<&'static str, u64>);

fn sizes(elf: &Path) -> Result<Sizes, String> {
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

/// QEMU's command line for the ELF: mps2-an386, UART0 to `uart_file`, semihosting on,
/// `-icount shift=0` (see `firmware/src/measure.rs`), no monitor, no stdin.
fn qemu_command(elf: &Path, uart_file: &Path) -> Command {
    let mut cmd = Command::new("qemu-system-arm");
    cmd.args([
        "-machine",
        "mps2-an386",
        "-nographic",
        "-monitor",
        "none",
        "-serial",
    ])
    .arg(format!("file:{}", uart_file.display()))
    .args([
        "-semihosting-config",
        "enable=on,target=native",
        "-icount",
        "shift=0",
        "-kernel",
    ])
    .arg(elf)
    .stdin(Stdio::null());
    cmd
}

/// Waits for `child`, killing it after [`QEMU_TIMEOUT`].
fn wait_with_timeout(child: &mut std::process::Child) -> Result<std::process::ExitStatus, String> {
    let started = Instant::now();
    loop {
        if let Some(status) = child
            .try_wait()
            .map_err(|e| format!("wait for qemu: {e}"))?
        {
            return Ok(status);
        }
        if started.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "the firmware did not exit within {} s under QEMU",
                QEMU_TIMEOUT.as_secs()
            ));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Runs the ELF under QEMU; fails unless it exits with status 0.
pub fn run_qemu(elf: &Path) -> Result<RunOutput, String> {
    let uart_file = firmware_dir().join("target").join("uart0.bin");
    let _ = std::fs::remove_file(&uart_file);
    let mut cmd = qemu_command(elf, &uart_file);
    cmd.stdout(Stdio::piped()).stderr(Stdio::inherit());
    eprintln!("xtask: run the firmware under QEMU: {cmd:?}");
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start qemu-system-arm: {e}"))?;
    let mut stdout = child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).map(|_| s)
    });
    let status = wait_with_timeout(&mut child)?;
    let stdout = reader
        .join()
        .expect("reader thread")
        .map_err(|e| format!("read qemu's output: {e}"))?;
    if !status.success() {
        print!("{stdout}");
        return Err(format!("the firmware failed under QEMU ({status})"));
    }
    let uart =
        std::fs::read(&uart_file).map_err(|e| format!("read {}: {e}", uart_file.display()))?;
    Ok(RunOutput { stdout, uart })
}

/// The profiled regions: the firmware calls the start marker, then `urplan_profile_end`.
const PROFILE_REGIONS: [(&str, &str); 2] = [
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
fn profile(elf: &Path) -> Result<(), String> {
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
fn print_profile(name: &str, counts: BTreeMap<String, u64>) -> Result<(), String> {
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

fn measure_line(stdout: &str) -> Result<serde_json::Value, String> {
    for line in stdout.lines() {
        if let Ok(serde_json::Value::Object(mut o)) = serde_json::from_str(line)
            && let Some(m) = o.remove("measure")
        {
            return Ok(m);
        }
    }
    Err("the firmware printed no {\"measure\":...} line".into())
}

fn json_u64(v: &serde_json::Value, key: &str) -> Result<u64, String> {
    v.get(key)
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| format!("the firmware's output has no integer {key:?}"))
}

fn report(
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
         {evals} clearance evaluations of ~{} instructions, ~{} of them in six math::sincos (~{:.0} % of the plan; \
         libm::sincosf would take ~{})",
        plan as f64 / 168_000.0,
        get("clearance_eval_insns"),
        get("core_sincos_per_eval_insns"),
        if plan > 0 {
            100.0 * trig as f64 / plan as f64
        } else {
            0.0
        },
        get("sincosf_per_eval_insns"),
    );
    Ok(())
}

fn read_figures(path: &Path) -> Result<BTreeMap<String, u64>, String> {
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

fn write_figures(path: &Path, figures: &BTreeMap<&'static str, u64>) -> Result<(), String> {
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
const SIZE_SLACK: u64 = 64;

/// What grew past (or is missing from) `expected`, and what shrank.
fn compare_figures(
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

fn check_figures(figures: &BTreeMap<&'static str, u64>, bless: bool) -> Result<(), String> {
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

/// The `"path"` array of a JSON line, each number parsed from its own text as `f32`
/// (going through `f64` could round differently), so that equality is bit equality.
pub fn parse_path(line: &str) -> Result<Vec<[f32; 6]>, String> {
    let start = line.find("\"path\":").ok_or("no \"path\" field")? + "\"path\":".len();
    let rest = line[start..].trim_start();
    let rest = rest.strip_prefix('[').ok_or("\"path\" is not an array")?;
    let mut path = Vec::new();
    let mut s = rest.trim_start();
    loop {
        if s.starts_with(']') {
            return Ok(path);
        }
        s = s.strip_prefix(',').unwrap_or(s).trim_start();
        let inner = s
            .strip_prefix('[')
            .ok_or_else(|| format!("waypoint {} is not an array", path.len()))?;
        let close = inner
            .find(']')
            .ok_or_else(|| format!("waypoint {} is not closed", path.len()))?;
        let mut q = [0f32; 6];
        let mut n = 0;
        for (j, text) in inner[..close].split(',').enumerate() {
            let text = text.trim();
            let v = text
                .parse::<f32>()
                .map_err(|e| format!("waypoint {} joint {}: {text:?}: {e}", path.len(), j + 1))?;
            *q.get_mut(j)
                .ok_or_else(|| format!("waypoint {} has more than 6 joints", path.len()))? = v;
            n += 1;
        }
        if n != 6 {
            return Err(format!("waypoint {} has {n} joints, not 6", path.len()));
        }
        path.push(q);
        s = inner[close + 1..].trim_start();
    }
}

/// The plan line of the firmware's output: the line with a `"status"` field.
fn plan_line(stdout: &str) -> Result<&str, String> {
    stdout
        .lines()
        .find(|l| l.starts_with("{\"status\""))
        .ok_or_else(|| "the firmware printed no plan line ({\"status\":...})".into())
}

/// Checks that the host's `urplan plan --scene exp1 --algo connect --space joint --seed N
/// --json` (default planner settings, like the firmware's) gives, bit for bit, the
/// waypoints the firmware printed.
fn check_determinism(stdout: &str, fw: &[[f32; 6]]) -> Result<(), String> {
    let line = plan_line(stdout)?;
    let v: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("the firmware's plan line: {e}"))?;
    let seed = v
        .get("seed")
        .and_then(serde_json::Value::as_u64)
        .ok_or("the plan line has no seed")?;
    let mut c = super::cargo();
    c.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "urplan-host-sim",
        "--",
        "plan",
        "--scene",
        "exp1",
        "--algo",
        "connect",
        "--space",
        "joint",
        "--seed",
    ])
    .arg(seed.to_string())
    .arg("--json");
    eprintln!("xtask: plan exp1 on the host: {c:?}");
    let out = c
        .output()
        .map_err(|e| format!("cannot run urplan plan: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "urplan plan failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let host_text = String::from_utf8_lossy(&out.stdout);
    let host = parse_path(&host_text).map_err(|e| format!("urplan plan's path: {e}"))?;
    if host.len() != fw.len() {
        return Err(format!(
            "determinism: the host's path has {} waypoints, the firmware's {}",
            host.len(),
            fw.len()
        ));
    }
    for (i, (h, f)) in host.iter().zip(fw).enumerate() {
        for j in 0..6 {
            if h[j].to_bits() != f[j].to_bits() {
                return Err(format!(
                    "determinism: waypoint {i} joint {}: host {:?} ({:#010x}), firmware {:?} ({:#010x})",
                    j + 1,
                    h[j],
                    h[j].to_bits(),
                    f[j],
                    f[j].to_bits()
                ));
            }
        }
    }
    eprintln!(
        "xtask: determinism: the firmware's {} waypoints equal the host's bit for bit (seed {seed})",
        fw.len()
    );
    Ok(())
}

/// Checks that the bytes that came out of UART0 decode, with the driver's `Receiver`,
/// into exactly the setpoint stream the host computes from the same path: the host
/// parameterises `path` with the same settings, and a host-side box is fed the UART
/// bytes frame by frame, running control ticks while it has setpoints buffered.
fn check_uart(path: &[[f32; 6]], uart: &[u8], frames_sent: u64) -> Result<(), String> {
    use urplan_core::kinematics::UR3;
    use urplan_core::scenes::EXP1;
    use urplan_core::traj::{Settings, Trajectory};
    use urplan_driver::msg::rad_to_urad;
    use urplan_driver::{Receiver, ReceiverConfig};

    let scene =
        urplan_core::collision::Scene::<16>::from_spec(&EXP1).map_err(|e| format!("exp1: {e}"))?;
    let space = urplan_core::space::JointSpace::new(&scene);
    let traj = Trajectory::<256>::new(path, &UR3.limits, &Settings::default(), &space)
        .map_err(|e| format!("host trajectory: {e}"))?;
    let rate_hz = (1.0 / traj.period() + 0.5) as u16;
    let period_us = 1_000_000 / u32::from(rate_hz);
    let expected: Vec<([i32; 6], u32)> = traj
        .setpoints()
        .map(|p| {
            let q =
                p.q.map(|x| rad_to_urad(x).expect("a trajectory point is finite and in range"));
            (q, period_us)
        })
        .collect();

    let mut cfg = ReceiverConfig::new(UR3.limits.position, UR3.limits.velocity, rate_hz);
    cfg.initial_q = EXP1.start_q;
    let mut rx = Receiver::<32>::new(&cfg).map_err(|e| format!("host receiver: {e:?}"))?;
    let frames = uart.iter().filter(|&&b| b == 0).count() as u64;
    if frames != frames_sent || uart.last().is_some_and(|&b| b != 0) {
        return Err(format!(
            "UART: {} bytes hold {frames} complete frames, the sender reports {frames_sent} sent",
            uart.len()
        ));
    }
    let mut executed: Vec<([i32; 6], u32, bool)> = Vec::new();
    let mut now_us = 0u64;
    let mut sink = [0u8; 256];
    for frame in uart.split_inclusive(|&b| b == 0) {
        rx.receive(now_us, frame);
        while rx.free_slots() < cfg.slots {
            now_us += u64::from(period_us);
            rx.control_tick(now_us, &mut |e| {
                executed.push((e.setpoint.q, e.setpoint.duration_us, e.setpoint.last))
            });
            while rx.next_output(now_us, &mut sink).is_some() {}
        }
        while rx.next_output(now_us, &mut sink).is_some() {}
    }
    let c = rx.counters();
    if c.rejected_other() != 0 {
        return Err(format!("UART: the host's receiver rejected frames: {c:?}"));
    }
    if executed.len() != expected.len() {
        return Err(format!(
            "UART: {} setpoints decoded, the host computes {} (receiver counters {c:?})",
            executed.len(),
            expected.len()
        ));
    }
    for (k, ((q, d, last), (eq, ed))) in executed.iter().zip(&expected).enumerate() {
        if q != eq || d != ed {
            return Err(format!(
                "UART: setpoint {k}: decoded {q:?} µrad after {d} µs, the host computes {eq:?} after {ed} µs"
            ));
        }
        if *last != (k + 1 == expected.len()) {
            return Err(format!("UART: setpoint {k} has last = {last}"));
        }
    }
    eprintln!(
        "xtask: UART: {} bytes decode into the host's {} setpoints exactly ({} µs apart)",
        uart.len(),
        expected.len(),
        period_us
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_path_reads_each_number_as_f32_exactly() {
        // 0.1f32 printed by `{:?}` is "0.1"; a value whose f64 parse would round twice
        // must still come back as the same bits.
        let x = f32::from_bits(0x3f80_0001); // 1.0000001
        let line = format!(
            "{{\"status\":\"Solved\",\"path\":[[0.1,-2.5,{x:?},0.0,-0.0,1e-7],[1,2,3,4,5,6]],\"n\":1}}"
        );
        let p = parse_path(&line).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0][0].to_bits(), 0.1f32.to_bits());
        assert_eq!(p[0][2].to_bits(), x.to_bits());
        assert_eq!(p[0][4].to_bits(), (-0.0f32).to_bits());
        assert_eq!(p[1], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn parse_path_names_the_bad_waypoint() {
        let e = parse_path("{\"path\":[[1,2,3,4,5,6],[1,2,3]]}").unwrap_err();
        assert!(e.contains("waypoint 1 has 3 joints"), "{e}");
        let e = parse_path("{\"path\":[[1,2,3,4,5,x]]}").unwrap_err();
        assert!(e.contains("waypoint 0 joint 6"), "{e}");
        assert!(parse_path("{\"status\":1}").is_err());
        assert_eq!(parse_path("{\"path\":[]}").unwrap(), Vec::<[f32; 6]>::new());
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
