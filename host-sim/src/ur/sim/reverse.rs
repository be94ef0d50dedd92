//! urplan's program, run natively: it connects to the PC's reverse port and,
//! once every control period, takes at most one 32-byte message and acts as
//! the program's text says: `STOPPED` stops, `IDLE` ends, `SERVOJ` is
//! checked against the joint position and speed limits the program carries
//! (a violation is a protective stop naming the joint) and tracked; no
//! message for the timeout the previous one gave (the program's first
//! timeout for the first) is a controlled stop, as is a closed connection.

use std::io::{ErrorKind, Read};
use std::net::TcpStream;
use std::thread;
use std::time::{Duration, Instant};
use urplan_driver::msg::DOF;
use urplan_driver::ur::{ControlMode, ReverseMsg};

use super::faults::{self, FaultAction, HaltEnd};
use super::script::{Program, UrplanProgram};
use super::{Control, ProgramEnd, ProgramReport, Shared, servoj_alpha};
use crate::ur::rtde_client::resolve;

/// Runs urplan's program `p` until it ends.
pub fn run(p: &UrplanProgram, shared: &Shared, program: Program) -> ProgramReport {
    let mut report = ProgramReport::new(Some(program));
    let conn = resolve(&p.host, p.port)
        .map_err(|e| e.to_string())
        .and_then(|a| {
            TcpStream::connect_timeout(&a, Duration::from_secs(2)).map_err(|e| e.to_string())
        });
    let mut s = match conn {
        Ok(s) => s,
        Err(e) => {
            report.end = ProgramEnd::ConnectFailed(format!(
                "cannot connect to the PC at {}:{}: {e}",
                p.host, p.port
            ));
            return report;
        }
    };
    let _ = s.set_nodelay(true);
    if let Err(e) = s.set_nonblocking(true) {
        report.end = ProgramEnd::ConnectFailed(format!("reverse socket: {e}"));
        return report;
    }
    let t = p.period;
    let (mut x, mut prev) = {
        let r = shared.robot();
        (r.q, r.q)
    };
    let mut target = x;
    let mut timeout = p.first_timeout;
    let mut last_msg = Instant::now();
    let mut buf = [0u8; 32];
    let mut have = 0usize;
    let mut eof = false;
    let tick0 = Instant::now();
    let start_s = shared.robot().now_s();
    let mut k: u64 = 0;
    let mut paused: u64 = 0;
    let end = loop {
        let deadline = tick0 + Duration::from_secs_f64(t * (k + paused + 1) as f64);
        let slider = match shared.control() {
            Control::Stop(why) => break ProgramEnd::Stopped(why.into()),
            Control::Pause => {
                // A paused program runs no statement: no read, no timeout.
                paused += 1;
                last_msg += Duration::from_secs_f64(t);
                sleep_until(deadline);
                continue;
            }
            Control::Run => shared.robot().slider,
        };
        let work = Instant::now();
        // Poll the non-blocking socket until a whole message or the end of
        // the period (read timeouts are rounded to the kernel tick).
        while have < 32 && !eof {
            match s.read(&mut buf[have..]) {
                Ok(0) => eof = true,
                Ok(n) => have += n,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        break;
                    }
                    thread::sleep(left.min(Duration::from_micros(100)));
                }
                Err(_) => eof = true,
            }
        }
        if have == 32 {
            have = 0;
            last_msg = Instant::now();
            let m = match ReverseMsg::decode(&buf) {
                Ok(m) => m,
                Err(e) => break ProgramEnd::Stopped(format!("bad message: {e}")),
            };
            match m.mode {
                ControlMode::Stopped => break ProgramEnd::Stopped("stopped by the PC".into()),
                ControlMode::Idle => break ProgramEnd::Completed,
                ControlMode::Servoj => {
                    timeout = f64::from(m.timeout_ms) / 1000.0;
                    let q: [f64; DOF] = m.q.map(|w| f64::from(w) / p.mult);
                    let mut bad = None;
                    for j in 0..DOF {
                        if q[j] < p.qmin[j] || q[j] > p.qmax[j] {
                            bad = Some(format!("joint {} beyond its position limit", j + 1));
                            break;
                        }
                        if (q[j] - prev[j]).abs() > p.vmax[j] * t + p.slack {
                            bad = Some(format!("joint {} beyond its speed limit", j + 1));
                            break;
                        }
                    }
                    if let Some(why) = bad {
                        shared.robot().protective_stop();
                        break ProgramEnd::ProtectiveStop(why);
                    }
                    report.targets.push(m.q);
                    report.arrivals.record();
                    target = q;
                    prev = q;
                }
                other => {
                    break ProgramEnd::Stopped(format!(
                        "unsupported control mode {}",
                        other.to_i32()
                    ));
                }
            }
        } else if eof || last_msg.elapsed().as_secs_f64() > timeout {
            report.silence_s = last_msg.elapsed().as_secs_f64();
            break ProgramEnd::Stopped("no setpoint within the read timeout".into());
        }
        // servoj in time scaled by the speed slider.
        let alpha = servoj_alpha(t * slider, p.lookahead, p.gain);
        for j in 0..DOF {
            x[j] += alpha * (target[j] - x[j]);
            report.max_model_error = report.max_model_error.max((target[j] - x[j]).abs());
        }
        k += 1;
        report.periods = k;
        {
            let mut r = shared.robot();
            r.step(x, target, t);
            r.execution_ms = work.elapsed().as_secs_f64() * 1000.0;
        }
        shared.log_period(start_s + t * (k + paused) as f64, &x);
        match shared.cfg.faults.after_target(report.targets.len() as u64) {
            FaultAction::None => {}
            FaultAction::CloseReverse => {
                break ProgramEnd::Stopped(format!(
                    "fault injection: closed the reverse socket after {} targets",
                    report.targets.len()
                ));
            }
            FaultAction::ProtectiveStop => {
                shared.robot().protective_stop();
                let (how, after, after_stop) =
                    faults::halted(&mut s, Duration::from_secs_f64(timeout));
                report.targets_after_fault = after;
                report.messages_after_stop = after_stop;
                break ProgramEnd::ProtectiveStop(format!(
                    "fault injection: protective stop after {} targets, then {}",
                    report.targets.len(),
                    match how {
                        HaltEnd::StoppedByPc => "stopped by the PC",
                        HaltEnd::Closed => "the PC closed the connection",
                        HaltEnd::Silent => "no message within the read timeout",
                    }
                ));
            }
        }
        sleep_until(deadline);
    };
    if report.silence_s == 0.0 {
        report.silence_s = last_msg.elapsed().as_secs_f64();
    }
    report.end = end;
    report
}

/// Sleeps until `deadline` (no-op if it has passed).
pub fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if now < deadline {
        thread::sleep(deadline - now);
    }
}
