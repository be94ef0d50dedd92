//! Running the firmware under QEMU (mps2-an386), UART0 captured to a file, with a timeout.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{RunOutput, firmware_dir};
use crate::run;

/// A whole run under QEMU takes seconds; past this it hangs.
pub(super) const QEMU_TIMEOUT: Duration = Duration::from_secs(300);

/// Installs `qemu-system-arm` with apt when it is missing and we are root.
pub(super) fn ensure_qemu() -> Result<(), String> {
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

/// QEMU's command line for the ELF: mps2-an386, UART0 to `uart_file`, semihosting on,
/// `-icount shift=0` (see `firmware/src/measure.rs`), no monitor, no stdin.
pub(super) fn qemu_command(elf: &Path, uart_file: &Path) -> Command {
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
pub(super) fn wait_with_timeout(
    child: &mut std::process::Child,
) -> Result<std::process::ExitStatus, String> {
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
