//! `cargo xtask python`: the Python bindings (`python/`, outside the cargo
//! workspace) built into a venv under `target/` and tested with pytest
//! against the `urplan` binary.

use std::path::Path;
use std::process::Command;

use crate::{cargo, root, run};

/// What pip installs beside the bindings: the build backend, numpy, pytest,
/// and OMPL's own Python bindings for `scripts/compare_ompl.py`.
const TOOLS: [&str; 4] = ["maturin>=1.7,<2", "numpy", "pytest", "ompl==2.0.1"];

/// Creates `target/pyvenv` if missing, installs the tools and `./python`
/// (a release build of the crate), builds the `urplan` binary and runs
/// `python/tests`. pytest's "no tests collected" (exit 5) is a failure.
pub fn python() -> Result<(), String> {
    let root = root();
    let venv = root.join("target").join("pyvenv");
    let bin = venv.join("bin");
    if !bin.join("python").exists() {
        run(
            "create the Python venv",
            Command::new("python3").arg("-m").arg("venv").arg(&venv),
        )
        .map_err(|e| {
            format!("{e}: `python3 -m venv` needs Debian's python3-venv (.ci/run installs it)")
        })?;
    }
    // The venv first on PATH: pip's build of ./python runs the venv's maturin.
    let path = match std::env::var_os("PATH") {
        Some(p) => {
            let mut dirs = vec![bin.clone()];
            dirs.extend(std::env::split_paths(&p));
            std::env::join_paths(dirs).map_err(|e| format!("PATH: {e}"))?
        }
        None => bin.clone().into_os_string(),
    };
    let venv_cmd = |program: &Path| {
        let mut c = Command::new(program);
        c.current_dir(&root)
            .env("PATH", &path)
            .env("VIRTUAL_ENV", &venv)
            .env("PIP_DISABLE_PIP_VERSION_CHECK", "1");
        c
    };
    let pip = bin.join("pip");
    run(
        "pip install the Python test tools",
        venv_cmd(&pip).args(["install", "-q"]).args(TOOLS),
    )?;
    // SDU's ur_rtde, a third-party UR client, for `ur sim`'s interop test. It
    // ships wheels for CPython 3.12 and older only: without one the test is
    // skipped (pytest says so), not failed.
    if let Err(e) = run(
        "pip install ur-rtde (a UR client for the simulated robot's interop test)",
        venv_cmd(&pip).args(["install", "-q", "--only-binary=:all:", "ur-rtde==1.6.5"]),
    ) {
        eprintln!("xtask: {e}; python/tests/test_ur_rtde_interop.py will be skipped");
    }
    run(
        "pip install ./python (release build of the bindings)",
        venv_cmd(&pip).args([
            "install",
            "-q",
            "--no-build-isolation",
            "--no-deps",
            "--force-reinstall",
            "./python",
        ]),
    )?;
    let manifest = root.join("python").join("Cargo.toml");
    run(
        "clippy of the bindings",
        cargo()
            .arg("clippy")
            .arg("--manifest-path")
            .arg(&manifest)
            .args(["--", "-D", "warnings"]),
    )?;
    run(
        "rustfmt of the bindings",
        cargo()
            .arg("fmt")
            .arg("--manifest-path")
            .arg(&manifest)
            .arg("--check"),
    )?;
    // Exactly the workspace tests' build (same features, same profile), so
    // inside `cargo xtask test` this is a no-op that just yields target/debug/urplan;
    // building the binary alone would unify features differently and relink.
    run(
        "the urplan binary for the Python tests",
        cargo().args(["test", "--workspace", "--all-targets", "--no-run"]),
    )?;
    let mut pytest = venv_cmd(&bin.join("python"));
    pytest
        .args(["-m", "pytest", "-p", "no:cacheprovider", "python/tests"])
        .env(
            "URPLAN_BIN",
            root.join("target").join("debug").join("urplan"),
        );
    eprintln!("xtask: pytest of the Python bindings: {pytest:?}");
    let status = pytest
        .status()
        .map_err(|e| format!("pytest: cannot start {pytest:?}: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(5) => Err("pytest collected no tests in python/tests (exit 5)".into()),
        _ => Err(format!("pytest of the Python bindings failed ({status})")),
    }
}
