//! Scene files through the real `urplan` binary: endless and oversized
//! inputs are refused promptly with a one-line error.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `urplan ARGS`, killing it after `limit`; returns (exit success, stderr, elapsed).
fn urplan(args: &[&str], limit: Duration) -> (bool, String, Duration) {
    let t = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_urplan"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start urplan");
    loop {
        if let Some(status) = child.try_wait().expect("wait for urplan") {
            let out = child.wait_with_output().expect("urplan output");
            return (
                status.success(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
                t.elapsed(),
            );
        }
        if t.elapsed() > limit {
            child.kill().ok();
            child.wait().ok();
            panic!("urplan {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn dev_zero_is_refused_promptly() {
    let (ok, err, took) = urplan(
        &[
            "clearance",
            "--scene",
            "/dev/zero",
            "0",
            "-1.5",
            "0",
            "-1.5",
            "0",
            "0",
        ],
        Duration::from_secs(20),
    );
    assert!(!ok, "exit status 0 for /dev/zero");
    assert!(
        err.contains("/dev/zero: larger than 1024 KiB"),
        "stderr: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "stderr: {err}");
    println!("urplan clearance --scene /dev/zero: refused in {took:?}");
}

#[test]
fn oversized_file_is_refused() {
    let dir = std::env::temp_dir().join(format!("urplan-scene-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.json");
    // Valid JSON, just over the cap: whitespace before the object.
    let mut text = " ".repeat(urplan_scene::MAX_FILE_BYTES as usize);
    text.push_str("{}");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let (ok, err, _) = urplan(
        &[
            "clearance",
            "--scene",
            p,
            "0",
            "-1.5",
            "0",
            "-1.5",
            "0",
            "0",
        ],
        Duration::from_secs(20),
    );
    std::fs::remove_dir_all(&dir).ok();
    assert!(!ok && err.contains("larger than 1024 KiB"), "stderr: {err}");
}
