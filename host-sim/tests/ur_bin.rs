//! The `urplan ur` commands as a user runs them: `ur sim` as a child
//! process on ephemeral ports of 127.0.0.1, `ur state` and `ur run` against it.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

struct Sim(Child);

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn urplan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_urplan"))
}

#[test]
fn ur_run_against_the_ur_sim_binary() {
    let log = std::env::temp_dir().join(format!("urplan-ur-bin-{}.csv", std::process::id()));
    let mut child = urplan()
        .args([
            "ur",
            "sim",
            "--rate",
            "500",
            "--rtde-port",
            "0",
            "--secondary-port",
            "0",
            "--primary-port",
            "0",
            "--dashboard-port",
            "0",
        ])
        .args([
            "--start-q",
            "0.61011434",
            "-0.14607279",
            "-1.2710149",
            "2.987884",
            "-1.5707964",
            "0",
        ])
        .arg("--log")
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("ur sim starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _sim = Sim(child);
    let ports: serde_json::Value = serde_json::from_str(&line).expect("the ports line");
    let rtde = ports["rtde_port"].as_u64().unwrap().to_string();
    let sec = ports["secondary_port"].as_u64().unwrap().to_string();

    let out = urplan()
        .args([
            "ur",
            "state",
            "--robot",
            "127.0.0.1",
            "--rtde-port",
            &rtde,
            "--rate",
            "500",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "timestamp",
        "actual_q",
        "actual_qd",
        "target_q",
        "robot_mode",
        "safety_mode",
        "runtime_state",
    ] {
        assert!(s.get(k).is_some(), "no {k} in {s}");
    }
    assert_eq!(s["safety_mode"], 1);

    let out = urplan()
        .args([
            "ur",
            "run",
            "--robot",
            "127.0.0.1",
            "--rtde-port",
            &rtde,
            "--secondary-port",
            &sec,
        ])
        .args([
            "--reverse-port",
            "0",
            "--rate",
            "500",
            "--scene",
            "exp1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        r["outcome"],
        "completed: goal reached, every executed step collision-free"
    );
    assert_eq!(r["stream"]["bytes_per_message"], 32);
    assert_eq!(r["rtde"]["bytes_per_package"], 168);
    let rows = std::fs::read_to_string(&log).unwrap().lines().count();
    assert!(rows > 100, "{rows} rows in the log");
    let _ = std::fs::remove_file(&log);

    // Bad input: one line naming the problem, nonzero exit.
    let out = urplan()
        .args(["ur", "script", "--lookahead", "0.5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        e.trim(),
        "urplan: lookahead 0.5 s: servoj takes [0.03, 0.2]"
    );
}
