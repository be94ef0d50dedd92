//! Test hooks of `urplan ur sim`, kept apart from the simulator itself:
//! injected faults (`--fault-close-reverse-after N`,
//! `--fault-protective-stop-after N`) and the wall-clock arrival times of the
//! reverse-interface messages (the period jitter the robot sees).
//!
//! Faults, counted in `SERVOJ` targets received by the running program:
//! - **close the reverse socket** after target `N`: the program ends at once
//!   (`Stopped("fault injection: ...")`) and its connection closes, as when
//!   the robot's program dies; target `N` is executed, nothing after it.
//! - **protective stop** after target `N`: RTDE reports `safety_mode` 3
//!   (PROTECTIVE_STOP) from then on and the arm halts where it is (target `N`'s
//!   period is the last one executed and logged); the program keeps its
//!   connection open and keeps reading, executing nothing, and counts every
//!   `SERVOJ` that still arrives ([`ProgramReport::targets_after_fault`]),
//!   until the PC sends `STOPPED`, closes, or falls silent for the read
//!   timeout; after `STOPPED` it counts whatever still arrives until the PC
//!   closes or 0.5 s pass ([`ProgramReport::messages_after_stop`], which
//!   must be 0); it ends as `ProtectiveStop("fault injection: ...")`.
//!
//! [`ProgramReport::targets_after_fault`]: super::ProgramReport::targets_after_fault
//! [`ProgramReport::messages_after_stop`]: super::ProgramReport::messages_after_stop

use std::io::{ErrorKind, Read};
use std::net::TcpStream;
use std::thread;
use std::time::{Duration, Instant};

use urplan_driver::ur::{ControlMode, ReverseMsg};

/// The faults a simulated robot injects (none by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults {
    /// Close the reverse socket after this many targets.
    pub close_reverse_after: Option<u64>,
    /// Go into a protective stop after this many targets.
    pub protective_stop_after: Option<u64>,
}

/// What the program does after a target, by [`Faults::after_target`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultAction {
    /// Nothing injected.
    None,
    /// End the program and close the reverse socket.
    CloseReverse,
    /// Protective stop: halt and only read from now on.
    ProtectiveStop,
}

impl Faults {
    /// The fault due after the program received its `targets`-th target.
    pub fn after_target(&self, targets: u64) -> FaultAction {
        if self.close_reverse_after == Some(targets) {
            FaultAction::CloseReverse
        } else if self.protective_stop_after == Some(targets) {
            FaultAction::ProtectiveStop
        } else {
            FaultAction::None
        }
    }
}

/// How a program in an injected protective stop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HaltEnd {
    /// The PC sent `STOPPED`.
    StoppedByPc,
    /// The PC closed the connection.
    Closed,
    /// Nothing arrived for the read timeout.
    Silent,
}

/// In an injected protective stop: reads messages without executing any,
/// until `STOPPED`, a close, or `timeout` of silence; returns how it ended,
/// the `SERVOJ` targets that arrived meanwhile, and the messages that still
/// arrived after `STOPPED` (read until the PC closes, at most 0.5 s).
pub fn halted(s: &mut TcpStream, timeout: Duration) -> (HaltEnd, u64, u64) {
    let mut buf = [0u8; 32];
    let mut have = 0usize;
    let mut servoj = 0u64;
    let mut after_stop = 0u64;
    let mut stopped: Option<Instant> = None;
    let mut last = Instant::now();
    loop {
        let end = match stopped {
            Some(_) => HaltEnd::StoppedByPc,
            None => HaltEnd::Closed,
        };
        match s.read(&mut buf[have..]) {
            Ok(0) => return (end, servoj, after_stop),
            Ok(n) => {
                have += n;
                last = Instant::now();
                if have == 32 {
                    have = 0;
                    if stopped.is_some() {
                        after_stop += 1;
                        continue;
                    }
                    match ReverseMsg::decode(&buf).map(|m| m.mode) {
                        Ok(ControlMode::Stopped) => stopped = Some(Instant::now()),
                        Ok(ControlMode::Servoj) => servoj += 1,
                        _ => {}
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if stopped.is_some_and(|t| t.elapsed() > Duration::from_millis(500)) {
                    return (HaltEnd::StoppedByPc, servoj, after_stop);
                }
                if stopped.is_none() && last.elapsed() > timeout {
                    return (HaltEnd::Silent, servoj, after_stop);
                }
                thread::sleep(Duration::from_micros(200));
            }
            Err(_) => return (end, servoj, after_stop),
        }
    }
}

/// Wall-clock times at which the program took each `SERVOJ` message.
#[derive(Clone, Debug, Default)]
pub struct Arrivals {
    times: Vec<Instant>,
}

impl Arrivals {
    /// Records a message taken now.
    pub fn record(&mut self) {
        self.times.push(Instant::now());
    }

    /// The largest |Δt − period| between consecutive messages, seconds (0 with fewer than two).
    pub fn worst_period_error_s(&self, period_s: f64) -> f64 {
        self.times
            .windows(2)
            .map(|w| (w[1].duration_since(w[0]).as_secs_f64() - period_s).abs())
            .fold(0.0, f64::max)
    }

    /// Gaps between consecutive messages longer than 1.5 periods: periods the
    /// robot executed without a new target.
    pub fn late_gaps(&self, period_s: f64) -> usize {
        self.times
            .windows(2)
            .filter(|w| w[1].duration_since(w[0]).as_secs_f64() > 1.5 * period_s)
            .count()
    }
}

/// Prints one JSON line on stdout for an ended program (what `cargo xtask
/// firmware --ethernet` reads): how it ended, the targets and periods, the
/// targets after an injected protective stop, and the wall-clock period error.
pub fn print_program_end(r: &super::ProgramReport, rate: u32) {
    use super::ProgramEnd;
    use std::io::Write as _;
    let period = 1.0 / f64::from(rate);
    let (end, why) = match &r.end {
        ProgramEnd::Completed => ("completed", String::new()),
        ProgramEnd::Stopped(w) => ("stopped", w.clone()),
        ProgramEnd::ProtectiveStop(w) => ("protective_stop", w.clone()),
        ProgramEnd::Refused(w) => ("refused", w.clone()),
        ProgramEnd::ConnectFailed(w) => ("connect_failed", w.clone()),
    };
    println!(
        "{}",
        serde_json::json!({"program": {
            "end": end,
            "why": why,
            "targets": r.targets.len(),
            "periods": r.periods,
            "targets_after_fault": r.targets_after_fault,
            "messages_after_stop": r.messages_after_stop,
            "worst_period_error_s": r.arrivals.worst_period_error_s(period),
            "late_gaps": r.arrivals.late_gaps(period),
        }})
    );
    let _ = std::io::stdout().flush();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_fire_at_their_target_only() {
        let f = Faults {
            close_reverse_after: Some(3),
            protective_stop_after: Some(5),
        };
        assert_eq!(f.after_target(2), FaultAction::None);
        assert_eq!(f.after_target(3), FaultAction::CloseReverse);
        assert_eq!(f.after_target(5), FaultAction::ProtectiveStop);
        assert_eq!(Faults::default().after_target(1), FaultAction::None);
    }

    #[test]
    fn the_period_error_is_the_worst_gap_off_the_period() {
        let t0 = Instant::now();
        let a = Arrivals {
            times: [0u64, 8, 16, 27, 35]
                .iter()
                .map(|ms| t0 + Duration::from_millis(*ms))
                .collect(),
        };
        assert!((a.worst_period_error_s(0.008) - 0.003).abs() < 1e-9);
        assert_eq!(a.late_gaps(0.008), 0);
        assert_eq!(a.late_gaps(0.002), 4);
        assert_eq!(Arrivals::default().worst_period_error_s(0.008), 0.0);
    }
}
