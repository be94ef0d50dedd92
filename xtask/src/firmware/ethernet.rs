//! `cargo xtask firmware --ethernet [--rate 125|500] [--fault close-reverse|protective-stop|overrun]`:
//! the firmware's Ethernet application against `urplan ur sim` on this machine.
//!
//! - `urplan ur sim` (the release binary) listens on ephemeral ports of
//!   127.0.0.1 and logs every executed period (`--log`); with `--fault` it
//!   is given the fault-injection flag.
//! - QEMU runs the same ELF as `cargo xtask firmware` with `-nic
//!   user,model=lan9118` (slirp, no root): the guest is 10.0.2.15, the host's
//!   loopback is 10.0.2.2 to it, and the one port forward, for the reverse
//!   interface, binds 127.0.0.1 only (`hostfwd=tcp:127.0.0.1:P-10.0.2.15:50001`).
//!   The firmware is told (semihosting command line) the sim's ports and that
//!   its program must dial 127.0.0.1:P. No `-icount`: the board's clock is
//!   then the host's, the one the sim runs its periods by; the plan's
//!   instruction count comes from the `-icount shift=0` run of the same ELF
//!   (`cargo xtask firmware`), whose plan is the same computation (the
//!   start is checked to be exp1's, bit for bit).
//! - Checks of a completed run: the plan equals the host's bit for bit; the
//!   sim's log ends within 2e-3 rad of the goal; every executed period and
//!   every chord between them passes the host monitor
//!   (`urplan_host_sim::ur::check_executed`, the one certifier); every
//!   trajectory setpoint was sent and executed. Of a fault: the board reports
//!   the stop it made (`program_disconnected`, `protective_stop` with
//!   `STOPPED` sent, `period_overrun` with `STOPPED` sent), the sim received
//!   exactly what the board says it sent (nothing after the fault but that
//!   `STOPPED`, nothing after `STOPPED`), and the executed part is safe.
//! - Prints one JSON line: `path_bits`, `setpoints_sent`, `executed`,
//!   `final_q`, `goal_q`, `worst_period_error_s` (the sim's, wall clock) and
//!   more; the sim's log stays at `target/firmware-ethernet.csv`.

use std::io::{BufRead, BufReader, Read};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use super::checks::{check_determinism, parse_path_bits, plan_line};
use super::qemu::wait_with_timeout;
use crate::root;

/// The goal tolerance of the issue, rad per joint.
const GOAL_TOLERANCE_RAD: f64 = 2e-3;
/// Targets before the sim injects a fault.
const FAULT_AFTER: u64 = 60;
/// The board's tolerance for a late message in the runs that should complete,
/// µs: the program's read timeout (100 ms), beyond which the robot stops by
/// itself. A board keeps its period to µs; QEMU on a shared host is
/// descheduled for milliseconds (measured: tens of ms at load 9 on 2 cores).
const QEMU_OVERRUN_US: u32 = 100_000;

/// An injected fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The sim closes the reverse socket after [`FAULT_AFTER`] targets.
    CloseReverse,
    /// The sim makes a protective stop after [`FAULT_AFTER`] targets.
    ProtectiveStop,
    /// The board is told to stop when a message is more than 1 µs late:
    /// it cannot keep that period.
    Overrun,
}

impl Fault {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "close-reverse" => Ok(Fault::CloseReverse),
            "protective-stop" => Ok(Fault::ProtectiveStop),
            "overrun" => Ok(Fault::Overrun),
            _ => Err(format!(
                "--fault {s:?}: close-reverse, protective-stop or overrun"
            )),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Fault::CloseReverse => "close-reverse",
            Fault::ProtectiveStop => "protective-stop",
            Fault::Overrun => "overrun",
        }
    }
}

/// What one run produced.
pub struct EthRun {
    /// The firmware's plan line.
    pub plan: String,
    /// The firmware's `ethernet` object.
    pub mcu: Value,
    /// The sim's `program` object.
    pub sim: Value,
    /// The sim's log rows: controller time, joints.
    pub log: Vec<(f64, [f64; 6])>,
    /// Wall seconds of the QEMU run.
    pub wall_s: f64,
}

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn urplan_bin() -> PathBuf {
    root().join("target").join("release").join("urplan")
}

/// Builds `urplan` (release) for the sim.
pub fn build_sim() -> Result<(), String> {
    crate::run(
        "build urplan (release) for ur sim",
        crate::cargo().args(["build", "--release", "-p", "urplan-host-sim"]),
    )
}

fn read_log(p: &Path) -> Result<Vec<(f64, [f64; 6])>, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("read {}: {e}", p.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some("t,q1,q2,q3,q4,q5,q6") {
        return Err(format!("{}: not the sim's log", p.display()));
    }
    lines
        .enumerate()
        .map(|(i, l)| {
            let v: Result<Vec<f64>, _> = l.split(',').map(str::parse).collect();
            match v {
                Ok(v) if v.len() == 7 => Ok((v[0], core::array::from_fn(|j| v[j + 1]))),
                _ => Err(format!("{} row {}: {l:?}", p.display(), i + 2)),
            }
        })
        .collect()
}

/// Runs the sim and the firmware once; the sim's log goes to `log`.
pub fn run_ethernet(
    elf: &Path,
    rate: u32,
    fault: Option<Fault>,
    log: &Path,
) -> Result<EthRun, String> {
    let _ = std::fs::remove_file(log);
    let mut sim = Command::new(urplan_bin());
    sim.args(["ur", "sim", "--rate", &rate.to_string()])
        .args(["--rtde-port", "0", "--secondary-port", "0"])
        .args(["--primary-port", "0", "--dashboard-port", "0", "--log"])
        .arg(log);
    match fault {
        Some(Fault::CloseReverse) => {
            sim.args(["--fault-close-reverse-after", &FAULT_AFTER.to_string()]);
        }
        Some(Fault::ProtectiveStop) => {
            sim.args(["--fault-protective-stop-after", &FAULT_AFTER.to_string()]);
        }
        _ => {}
    }
    sim.stdout(Stdio::piped()).stderr(Stdio::inherit());
    eprintln!("xtask: start the simulated robot: {sim:?}");
    let mut sim = Killed(
        sim.spawn()
            .map_err(|e| format!("cannot start {}: {e}", urplan_bin().display()))?,
    );
    let mut lines = BufReader::new(sim.0.stdout.take().expect("piped")).lines();
    let ports: Value = serde_json::from_str(
        &lines
            .next()
            .ok_or("ur sim printed nothing")?
            .map_err(|e| format!("ur sim: {e}"))?,
    )
    .map_err(|e| format!("ur sim's ports line: {e}"))?;
    let port = |k: &str| {
        ports
            .get(k)
            .and_then(Value::as_u64)
            .ok_or_else(|| format!("ur sim's ports line has no {k}"))
    };
    let (rtde, secondary) = (port("rtde_port")?, port("secondary_port")?);
    // The host side of the reverse interface's forward: a free port of 127.0.0.1.
    let forward = TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| format!("a free port on 127.0.0.1: {e}"))?
        .port();
    let mut args = vec![
        "arg=urplan-firmware".to_string(),
        "arg=ethernet".into(),
        format!("arg=rate={rate}"),
        format!("arg=rtde={rtde}"),
        format!("arg=secondary={secondary}"),
        "arg=program_host=127.0.0.1".into(),
        format!("arg=program_port={forward}"),
    ];
    args.push(match fault {
        Some(Fault::Overrun) => "arg=overrun_us=1".into(),
        _ => format!("arg=overrun_us={QEMU_OVERRUN_US}"),
    });
    let mut qemu = Command::new("qemu-system-arm");
    qemu.args([
        "-machine",
        "mps2-an386",
        "-nographic",
        "-monitor",
        "none",
        "-serial",
        "null",
        "-semihosting-config",
    ])
    .arg(format!("enable=on,target=native,{}", args.join(",")))
    .arg("-nic")
    .arg(format!(
        "user,model=lan9118,hostfwd=tcp:127.0.0.1:{forward}-10.0.2.15:{}",
        urplan_driver_reverse_port()
    ))
    .arg("-kernel")
    .arg(elf)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::inherit());
    eprintln!("xtask: run the firmware's Ethernet application under QEMU: {qemu:?}");
    let t0 = Instant::now();
    let mut child = qemu
        .spawn()
        .map_err(|e| format!("cannot start qemu-system-arm: {e}"))?;
    let mut stdout = child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).map(|_| s)
    });
    let status = wait_with_timeout(&mut child)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let out = reader
        .join()
        .expect("reader thread")
        .map_err(|e| format!("read qemu's output: {e}"))?;
    // The sim reports the program's end on a line of its own.
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            if l.starts_with("{\"program\"") {
                let _ = tx.send(l);
                return;
            }
        }
    });
    let sim_line = rx
        .recv_timeout(Duration::from_secs(5))
        .map_err(|_| format!("ur sim reported no program end (the firmware printed:\n{out})"))?;
    drop(sim);
    print!("{out}");
    let mcu = out
        .lines()
        .find_map(|l| {
            serde_json::from_str::<Value>(l)
                .ok()
                .and_then(|mut v| v.get_mut("ethernet").map(Value::take))
        })
        .ok_or("the firmware printed no {\"ethernet\":...} line")?;
    let sim: Value = serde_json::from_str::<Value>(&sim_line)
        .map_err(|e| format!("ur sim's program line: {e}"))?["program"]
        .take();
    let completed = fault.is_none();
    if completed != status.success() {
        return Err(format!(
            "the firmware exited with {status} (expected {})",
            if completed {
                "success"
            } else {
                "failure: a stop"
            }
        ));
    }
    Ok(EthRun {
        plan: plan_line(&out)?.to_string(),
        mcu,
        sim,
        log: read_log(log)?,
        wall_s,
    })
}

fn urplan_driver_reverse_port() -> u16 {
    urplan_driver::ur::REVERSE_PORT
}

fn u64_of(v: &Value, k: &str) -> Result<u64, String> {
    v.get(k)
        .and_then(Value::as_u64)
        .ok_or_else(|| format!("no integer {k:?} in {v}"))
}

fn str_of<'v>(v: &'v Value, k: &str) -> Result<&'v str, String> {
    v.get(k)
        .and_then(Value::as_str)
        .ok_or_else(|| format!("no string {k:?} in {v}"))
}

fn bits32(v: &Value, k: &str) -> Result<[f32; 6], String> {
    let a = v
        .get(k)
        .and_then(Value::as_array)
        .filter(|a| a.len() == 6)
        .ok_or_else(|| format!("no 6 bit patterns {k:?}"))?;
    let mut q = [0f32; 6];
    for (j, b) in a.iter().enumerate() {
        q[j] = f32::from_bits(
            b.as_u64()
                .and_then(|b| u32::try_from(b).ok())
                .ok_or_else(|| format!("{k}[{j}] is not an f32 bit pattern"))?,
        );
    }
    Ok(q)
}

fn bits64(v: &Value, k: &str) -> Result<[f64; 6], String> {
    let a = v
        .get(k)
        .and_then(Value::as_array)
        .filter(|a| a.len() == 6)
        .ok_or_else(|| format!("no 6 bit patterns {k:?}"))?;
    let mut q = [0f64; 6];
    for (j, b) in a.iter().enumerate() {
        q[j] = f64::from_bits(b.as_u64().ok_or_else(|| format!("{k}[{j}]"))?);
    }
    Ok(q)
}

/// The host monitor over the sim's executed periods: (configurations,
/// min clearance, unsafe steps).
fn monitor(log: &[(f64, [f64; 6])]) -> Result<urplan_host_sim::monitor::Chords, String> {
    let scene = urplan_host_sim::scene_file::load("exp1").map_err(|e| e.to_string())?;
    let qs: Vec<[f32; 6]> = log.iter().map(|(_, q)| q.map(|x| x as f32)).collect();
    Ok(urplan_host_sim::monitor::check_executed(&scene.scene, &qs))
}

fn max_abs_diff(a: &[f64; 6], b: &[f32; 6]) -> f64 {
    (0..6)
        .map(|j| (a[j] - f64::from(b[j])).abs())
        .fold(0.0, f64::max)
}

/// Checks a run and returns its one-line JSON summary.
pub fn check(run: &EthRun, rate: u32, fault: Option<Fault>) -> Result<Value, String> {
    let m = &run.mcu;
    let s = &run.sim;
    let err = str_of(m, "error")?;
    if !err.is_empty() {
        return Err(format!("the firmware failed: {err}"));
    }
    let start = bits32(
        &serde_json::from_str(&run.plan).map_err(|e| e.to_string())?,
        "start_bits",
    )?;
    let exp1 = urplan_core::scenes::EXP1.start_q;
    if start.map(f32::to_bits) != exp1.map(f32::to_bits) {
        return Err(format!(
            "the board planned from {start:?}, not exp1's start {exp1:?} (the sim starts there)"
        ));
    }
    let path = parse_path_bits(&run.plan).map_err(|e| format!("the firmware's path: {e}"))?;
    let plan_v: Value = serde_json::from_str(&run.plan).map_err(|e| e.to_string())?;
    let length = u32::try_from(u64_of(&plan_v, "path_length_bits")?)
        .map_err(|_| "path_length_bits is not an f32 bit pattern")?;
    check_determinism(&run.plan, &path, f32::from_bits(length))?;
    let goal = bits32(m, "goal_bits")?;
    if path.last() != Some(&goal) {
        return Err("the goal is not the path's last waypoint".into());
    }
    let setpoints = u64_of(m, "setpoints")?;
    let sent = u64_of(m, "setpoints_sent")?;
    let messages = u64_of(m, "messages_sent")?;
    let executed = u64_of(s, "targets")?;
    let end = str_of(m, "end")?;
    let mon = monitor(&run.log)?;
    if !mon.safe() {
        return Err(format!(
            "the host monitor rejects the executed motion: {} unsafe steps, first at period {:?}, min clearance {} m",
            mon.unsafe_steps, mon.first_unsafe, mon.min_clearance
        ));
    }
    let last = run
        .log
        .last()
        .map(|r| r.1)
        .ok_or("the sim's log is empty")?;
    let final_q = bits64(m, "final_q_bits")?;
    let period = 1.0 / f64::from(rate);
    let hold = (0.5 / period).ceil() as u64;
    match fault {
        None => {
            if end != "completed" || !m["program_ended"].as_bool().unwrap_or(false) {
                return Err(format!("the stream did not complete: {end}"));
            }
            if str_of(s, "end")? != "completed" {
                return Err(format!("the sim's program ended {}", s["why"]));
            }
            if sent != setpoints || executed != setpoints + hold || messages != executed + 1 {
                return Err(format!(
                    "{setpoints} setpoints: the board sent {sent} ({messages} messages), the sim executed {executed} targets (with {hold} holds)"
                ));
            }
            for (what, q) in [
                ("the sim's last logged period", last),
                ("RTDE's final actual_q", final_q),
            ] {
                let e = max_abs_diff(&q, &goal);
                if e > GOAL_TOLERANCE_RAD {
                    return Err(format!(
                        "{what} is {e:.5} rad from the goal (tolerance {GOAL_TOLERANCE_RAD})"
                    ));
                }
            }
        }
        Some(f) => {
            let (want_end, stopped) = match f {
                Fault::CloseReverse => ("program_disconnected", false),
                Fault::ProtectiveStop => ("protective_stop", true),
                Fault::Overrun => ("period_overrun", true),
            };
            if end != want_end || m["stopped_sent"].as_bool() != Some(stopped) {
                return Err(format!(
                    "fault {}: the board ended {end:?} (STOPPED sent: {}), expected {want_end:?} ({stopped})",
                    f.name(),
                    m["stopped_sent"]
                ));
            }
            if sent >= setpoints {
                return Err(format!("fault {}: the whole stream was sent", f.name()));
            }
            // Everything the board sent reached the program, nothing more.
            let received = executed + u64_of(s, "targets_after_fault")? + u64::from(stopped);
            // A closed socket receives nothing: a message the board sent before
            // the close reached it can be lost in flight (at most one period's).
            let in_flight = u64::from(f == Fault::CloseReverse);
            if messages != sent + u64::from(stopped)
                || received > messages
                || messages > received + in_flight
            {
                return Err(format!(
                    "fault {}: the board sent {messages} messages ({sent} targets), the sim received {received}",
                    f.name()
                ));
            }
            if u64_of(s, "messages_after_stop")? != 0 {
                return Err("the sim received messages after STOPPED".into());
            }
            match f {
                Fault::CloseReverse | Fault::ProtectiveStop if executed != FAULT_AFTER => {
                    return Err(format!(
                        "fault {}: the sim executed {executed} targets, not {FAULT_AFTER}",
                        f.name()
                    ));
                }
                Fault::ProtectiveStop if u64_of(s, "targets_after_fault")? != 0 => {
                    eprintln!(
                        "xtask: note: {} targets reached the sim between its protective stop and the board's STOPPED",
                        s["targets_after_fault"]
                    );
                }
                _ => {}
            }
        }
    }
    let sim_err = s["worst_period_error_s"].as_f64().unwrap_or(f64::NAN);
    let mcu_err = u64_of(m, "worst_period_error_ns")? as f64 * 1e-9;
    Ok(json!({
        "rate_hz": rate,
        "fault": fault.map(Fault::name),
        "end": end,
        "path_bits": path.iter().map(|q| q.map(f32::to_bits)).collect::<Vec<_>>(),
        "setpoints": setpoints,
        "setpoints_sent": sent,
        "messages_sent": messages,
        "executed": executed,
        "final_q": final_q,
        "final_q_sim_log": last,
        "goal_q": goal.map(f64::from),
        "worst_period_error_s": sim_err,
        "mcu_worst_period_error_s": mcu_err,
        "mcu_worst_lateness_s": u64_of(m, "worst_lateness_ns")? as f64 * 1e-9,
        "mcu_late_messages": m["late_messages"],
        "sim_late_gaps": s["late_gaps"],
        "sim_periods": s["periods"],
        "monitor": {"configurations": mon.configurations, "min_clearance_m": mon.min_clearance, "unsafe_steps": mon.unsafe_steps},
        "plan_wall_s": u64_of(m, "plan_ns")? as f64 * 1e-9,
        "rtde_samples": m["rtde_samples"],
        "qemu_wall_s": run.wall_s,
        "stack_high_water_bytes": m["stack_high_water_bytes"],
        "net_bytes": m["net_bytes"],
    }))
}

/// `cargo xtask firmware --ethernet ...` once: run, check, print the JSON line.
pub fn ethernet_once(
    elf: &Path,
    rate: u32,
    fault: Option<Fault>,
    log: &Path,
) -> Result<Value, String> {
    let run = run_ethernet(elf, rate, fault, log)?;
    let mut summary = check(&run, rate, fault)?;
    // The sizes are the ELF's: the UART and the Ethernet application are one image.
    let (figures, _) = super::sizes::sizes(elf)?;
    summary["flash_bytes"] = json!(figures.get("flash"));
    summary["ram_static_bytes"] = json!(figures.get("ram"));
    println!("{summary}");
    Ok(summary)
}
