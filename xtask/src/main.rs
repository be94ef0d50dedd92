//! `cargo xtask test`: every check this project runs, in one command.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod firmware;
mod python;

const EMBEDDED_TARGET: &str = "thumbv7em-none-eabihf";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

fn run(what: &str, cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask: {what}: {cmd:?}");
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn ensure_target() -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup is needed to add {EMBEDDED_TARGET}: {e}"))?;
    if String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.trim() == EMBEDDED_TARGET)
    {
        return Ok(());
    }
    run(
        "install the embedded target",
        Command::new("rustup").args(["target", "add", EMBEDDED_TARGET]),
    )
}

/// Type-checks the fuzz targets (their own workspace in `fuzz/`, excluded
/// from the root one) on stable, so the harness cannot rot between fuzzing
/// campaigns. `--no-default-features` leaves out libFuzzer's C++ runtime,
/// which only `cargo fuzz` needs; nothing is linked or fuzzed here.
fn fuzz_harness() -> Result<(), String> {
    let fuzz = root().join("fuzz");
    run(
        "fuzz targets compile",
        cargo().args([
            "check",
            "--manifest-path",
            &fuzz.join("Cargo.toml").to_string_lossy(),
            "--bins",
            "--no-default-features",
            "--locked",
            "--target-dir",
            &root().join("target").join("fuzz-check").to_string_lossy(),
        ]),
    )?;
    run(
        "clippy on the fuzz targets",
        cargo().args([
            "clippy",
            "--manifest-path",
            &fuzz.join("Cargo.toml").to_string_lossy(),
            "--bins",
            "--no-default-features",
            "--locked",
            "--target-dir",
            &root().join("target").join("fuzz-check").to_string_lossy(),
            "--",
            "-D",
            "warnings",
        ]),
    )
}

fn test() -> Result<(), String> {
    run(
        "tests of every workspace crate",
        cargo().args(["test", "--workspace", "--all-targets"]),
    )?;
    run("doc tests", cargo().args(["test", "--workspace", "--doc"]))?;
    fuzz_harness()?;
    ensure_target()?;
    for krate in ["urplan-core", "urplan-driver"] {
        run(
            &format!("{krate} for {EMBEDDED_TARGET}, no std"),
            cargo().args([
                "build",
                "--release",
                "-p",
                krate,
                "--no-default-features",
                "--target",
                EMBEDDED_TARGET,
            ]),
        )?;
    }
    firmware::firmware(&[])?;
    firmware::ethernet_suite()?;
    python::python()?;
    run(
        "clippy",
        cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
    )?;
    run("rustfmt", cargo().args(["fmt", "--all", "--check"]))?;
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("firmware") => firmware::firmware(&args[1..]),
        Some("python") => python::python(),
        _ => Err(
            "usage: cargo xtask test | cargo xtask firmware [--bless] [--profile] | cargo xtask firmware --ethernet [--rate 125|500] [--fault close-reverse|protective-stop|overrun] | cargo xtask python"
                .into(),
        ),
    };
    match result {
        Ok(()) => {
            eprintln!("xtask: all checks passed");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
