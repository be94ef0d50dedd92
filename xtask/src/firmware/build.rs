//! Building the firmware: `cargo build` and `cargo clippy` in `firmware/`, with
//! its own configuration and a path remapping that keeps the sizes reproducible.

use std::path::PathBuf;
use std::process::Command;

use super::firmware_dir;
use crate::{EMBEDDED_TARGET, root, run};

/// `cargo <subcommand>` in the firmware crate, with its own `.cargo/config.toml` and
/// target dir. Source paths are remapped (the repository to `/urplan`, Cargo's home to
/// `/cargo-home`) so that the panic locations in `.rodata`, and with them the sizes,
/// do not depend on where the repository was cloned.
pub(super) fn firmware_cargo(subcommand: &str) -> Command {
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
pub(super) fn build() -> Result<(), String> {
    run("build the firmware", &mut firmware_cargo("build"))?;
    let mut lint = firmware_cargo("clippy");
    lint.args(["--", "-D", "warnings"]);
    run("clippy on the firmware", &mut lint)
}
