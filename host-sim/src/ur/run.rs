//! `urplan ur run`: the whole job against a UR controller (or `ur sim`),
//! in the protocol's steps:
//!
//! 1. [`read_start`]: the robot's `actual_q` by RTDE is the start (the
//!    robot must be in NORMAL safety mode);
//! 2. [`plan_from`]: plan and time the motion from there, the shared
//!    pipeline ([`crate::pipeline::plan_and_time`]); a start in collision
//!    or outside the limits is refused;
//! 3. [`predict`]: servoj's tracking model predicts the executed motion,
//!    which the one certifier must accept before anything moves;
//! 4. [`send_program`] to the secondary port and [`accept`] its
//!    connection on the reverse port;
//! 5. [`stream`] with the `ServoStreamer` while watching every RTDE
//!    sample: a protective stop, a tracking error beyond
//!    [`tracking_bound`], or a lost connection ends the stream (with
//!    `STOPPED` when the robot still listens);
//! 6. the end: wait for the program's end, then check every sampled
//!    `actual_q` and every step between them ([`check_executed`]).

use core::fmt;
use std::collections::HashMap;
use std::io::{ErrorKind, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use serde::Serialize;
use urplan_core::kinematics::Joints;
use urplan_core::traj::Setpoint;
use urplan_driver::msg::{DOF, MicroRad, rad_to_urad};
use urplan_driver::ur::rtde::{self, RobotState};
use urplan_driver::ur::{
    Emit, REVERSE_MSG_LEN, ReverseMsg, ServoStreamer, StreamError, StreamerConfig, StreamerError,
};

use super::rtde_client::{RtdeClient, RtdeClientError, resolve, state_json};
use super::script::{self, ScriptError, ScriptParams};
use super::{to_joints, tracking_bound, wire_limits};
use crate::monitor::{Chords, check_executed};
use crate::pipeline::{MotionError, plan_and_time};
use crate::problem::{PlanError, PlanReport, Planners, Problem, StartError, display_opt};
use crate::trajectory::{Rate, Timed, TimedReport, TrajSettings};

/// Seconds the last target is held after the stream, before `IDLE`.
pub const HOLD_S: f64 = 0.5;
/// How close the arm must end to the goal, radians per joint.
pub const GOAL_TOLERANCE_RAD: f64 = 1e-3;
/// How long the robot's program has to connect back, seconds.
pub const CONNECT_S: u64 = 10;

/// The controller rate and servoj's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoSettings {
    /// The controller rate.
    pub rate: Rate,
    /// servoj lookahead_time, seconds, in [0.03, 0.2].
    pub lookahead: f64,
    /// servoj gain, in [100, 2000].
    pub gain: f64,
}

impl Default for ServoSettings {
    /// 125 Hz, lookahead 0.03 s, gain 2000.
    fn default() -> Self {
        Self {
            rate: Rate::Cb3,
            lookahead: 0.03,
            gain: 2000.0,
        }
    }
}

impl ServoSettings {
    /// The program's parameters for a PC at `host:port`, checked.
    pub fn script(&self, host: &str, port: u16) -> Result<ScriptParams, ScriptError> {
        let p = ScriptParams {
            host: host.into(),
            port,
            rate: self.rate.hz(),
            lookahead: self.lookahead,
            gain: self.gain,
        };
        p.validate()?;
        Ok(p)
    }

    /// Periods the last target is held ([`HOLD_S`]).
    pub fn hold_periods(&self) -> usize {
        (HOLD_S / f64::from(self.rate.period())).ceil() as usize
    }
}

/// How `ur run` reaches the robot and moves it.
#[derive(Clone, Debug, PartialEq)]
pub struct UrRunSettings {
    /// The robot's address.
    pub robot: String,
    /// The robot's RTDE port.
    pub rtde_port: u16,
    /// The robot's secondary-interface port.
    pub secondary_port: u16,
    /// The port the PC serves the reverse interface on (0: any free port).
    pub reverse_port: u16,
    /// The PC's address as the robot reaches it (default: this end of the RTDE connection).
    pub local_host: Option<IpAddr>,
    /// The robot's read timeout for each next message, ms, in [period, 200].
    pub timeout_ms: i32,
    /// The rate and servoj's parameters.
    pub servo: ServoSettings,
    /// Fraction of the joint speed limits, 0 < S ≤ 1.
    pub speed: f32,
    /// The planner's seed.
    pub seed: u64,
}

/// Why the stream ended early.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Abort {
    /// The robot went into a protective stop (with its message, if it gave one).
    ProtectiveStop(Option<String>),
    /// A joint strayed beyond the tracking bound.
    Tracking {
        /// 1-based joint.
        joint: usize,
        /// Its distance from the setpoint, radians.
        error: f64,
        /// The bound, radians.
        bound: f64,
    },
    /// The robot's program closed the connection.
    Disconnected,
    /// The RTDE connection failed.
    Rtde(RtdeClientError),
    /// The streamer refused a setpoint before sending it.
    Refused(StreamError),
}

impl fmt::Display for Abort {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Abort::ProtectiveStop(Some(m)) => write!(f, "protective stop: {m}"),
            Abort::ProtectiveStop(None) => {
                f.write_str("protective stop (the robot gave no reason)")
            }
            Abort::Tracking {
                joint,
                error,
                bound,
            } => write!(
                f,
                "tracking error: joint {joint} is {error:.4} rad from its setpoint, bound {bound:.4} rad"
            ),
            Abort::Disconnected => f.write_str("the robot's program disconnected"),
            Abort::Rtde(e) => write!(f, "{e}"),
            Abort::Refused(e) => write!(f, "setpoint refused before sending: {e}"),
        }
    }
}

/// Why `ur run` failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum UrError {
    /// The program's parameters.
    Script(ScriptError),
    /// The RTDE client's error (resolving, connecting, reading, the robot's refusals).
    Rtde(RtdeClientError),
    /// The robot is not in NORMAL safety mode.
    NotReady {
        /// Its safety mode.
        safety_mode: i32,
    },
    /// The robot's actual joints cannot be planned from.
    Start(StartError),
    /// Planning or timing gave no motion.
    Motion(MotionError),
    /// The UR3's limits do not fit the wire.
    Limits(urplan_driver::limits::LimitsError),
    /// The streamer refused its configuration (`--timeout-ms`).
    Streamer(StreamerError),
    /// servoj's predicted lag cuts a corner out of the certified clearance.
    Predicted {
        /// The first period whose step does not certify.
        period: usize,
        /// The predicted motion's smallest clearance, metres.
        min_clearance: f32,
        /// servoj's lookahead, seconds.
        lookahead: f64,
        /// servoj's gain.
        gain: f64,
    },
    /// The reverse port could not be served.
    Reverse {
        /// The address.
        addr: SocketAddr,
        /// Why.
        error: std::io::Error,
    },
    /// The program could not be sent to the secondary interface.
    Secondary {
        /// The address.
        addr: SocketAddr,
        /// Why.
        error: std::io::Error,
    },
    /// The robot's program did not connect back in time.
    NotConnected {
        /// Where it was to connect.
        addr: SocketAddr,
        /// What the robot said meanwhile.
        messages: Vec<String>,
    },
    /// An executed step is not collision-free.
    Unsafe,
    /// The stream ended early.
    Stopped(Abort),
    /// The arm did not end at the goal (its distance, radians, if sampled).
    StoppedShort(Option<f64>),
}

impl fmt::Display for UrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UrError::Script(e) => write!(f, "{e}"),
            UrError::Rtde(e) => write!(f, "{e}"),
            UrError::NotReady { safety_mode } => write!(
                f,
                "the robot is not ready: safety_mode {safety_mode} (1 is NORMAL)"
            ),
            UrError::Start(e) => {
                write!(f, "refusing the start (the robot's actual joints): {e}")
            }
            UrError::Motion(e) => write!(f, "{e}"),
            UrError::Limits(e) => write!(f, "UR3 limits: {e}"),
            UrError::Streamer(e) => write!(f, "--timeout-ms: {e}"),
            UrError::Predicted {
                period,
                min_clearance,
                lookahead,
                gain,
            } => write!(
                f,
                "refusing to move: servoj's lag would cut a corner out of the certified clearance at period {period} \
                 (min clearance {min_clearance:.5} m with lookahead {lookahead} s, gain {gain}); plan with another seed, a lower --speed or a larger margin"
            ),
            UrError::Reverse { addr, error } => write!(f, "reverse port {addr}: {error}"),
            UrError::Secondary { addr, error } => {
                write!(f, "sending the program to {addr}: {error}")
            }
            UrError::NotConnected { addr, messages } => {
                write!(
                    f,
                    "the robot's program did not connect to {addr} within {CONNECT_S} s"
                )?;
                if !messages.is_empty() {
                    write!(f, "; the robot said: {}", messages.join(" | "))?;
                }
                Ok(())
            }
            UrError::Unsafe => {
                f.write_str("ur run: the monitor saw an executed step that is not collision-free")
            }
            UrError::Stopped(a) => write!(f, "ur run: {a}"),
            UrError::StoppedShort(e) => write!(f, "ur run: {}", UrOutcome::StoppedShort(*e)),
        }
    }
}

impl std::error::Error for UrError {}

/// How a `ur run` that moved the robot ended.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum UrOutcome {
    /// At the goal, every sampled step collision-free.
    Completed,
    /// A sampled step is not collision-free.
    Unsafe,
    /// The stream ended early.
    Stopped(Abort),
    /// The arm ended this far from the goal, radians (if sampled at all).
    StoppedShort(Option<f64>),
}

impl fmt::Display for UrOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UrOutcome::Completed => {
                f.write_str("completed: goal reached, every executed step collision-free")
            }
            UrOutcome::Unsafe => f.write_str("UNSAFE: an executed step is not collision-free"),
            UrOutcome::Stopped(a) => write!(f, "stopped: {a}"),
            UrOutcome::StoppedShort(e) => write!(
                f,
                "stopped short: {} rad from the goal",
                e.map_or("?".into(), |e| format!("{e:.5}"))
            ),
        }
    }
}

/// The predicted motion (step 3).
#[derive(Clone, Debug, Serialize)]
pub struct Predicted {
    /// The model.
    pub model: &'static str,
    /// Periods predicted.
    pub periods: usize,
    /// Smallest clearance, metres.
    pub min_clearance_m: f32,
    /// Steps the certifier refuses.
    pub unsafe_steps: usize,
}

/// The stream (step 5).
#[derive(Clone, Debug, Serialize)]
pub struct StreamReport {
    /// Reverse-interface messages sent.
    pub messages_sent: u32,
    /// Of those, new targets.
    pub targets_sent: u32,
    /// Setpoints of the trajectory.
    pub setpoints: usize,
    /// Bytes a message.
    pub bytes_per_message: usize,
    /// The robot's read timeout, ms.
    pub timeout_ms: i32,
    /// servoj's lookahead, seconds.
    pub lookahead_s: f64,
    /// servoj's gain.
    pub gain: f64,
    /// The reverse interface's address.
    pub reverse: String,
    /// Wall-clock time of the stream, seconds.
    pub wall_s: f64,
    /// The robot closed the program's connection at the end.
    pub program_ended: bool,
}

/// RTDE during the stream.
#[derive(Clone, Debug, Serialize)]
pub struct RtdeReport {
    /// Samples received.
    pub samples: usize,
    /// Bytes a data package.
    pub bytes_per_package: usize,
}

/// Median and largest time from sending a target to the first sample reporting it.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Latency {
    /// Median, seconds.
    pub median: f64,
    /// Largest, seconds.
    pub max: f64,
    /// Targets seen.
    pub samples: usize,
}

/// The delay that best explains the samples as the targets sent earlier.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Lag {
    /// The delay, seconds.
    pub lag_s: f64,
    /// The RMS error at that delay, radians.
    pub rms_error_rad: f64,
}

/// How closely the arm tracked the setpoints.
#[derive(Clone, Debug, Serialize)]
pub struct TrackingReport {
    /// The bound per joint, radians ([`tracking_bound`]).
    pub bound_rad: [f64; DOF],
    /// The largest error per joint, radians.
    pub max_error_rad: [f64; DOF],
    /// Setpoint to the robot's `target_q` (when it reports our targets verbatim).
    pub setpoint_to_target_s: Option<Latency>,
    /// Setpoint to execution.
    pub setpoint_to_execution_lag_s: Option<Lag>,
}

/// The monitor of the sampled motion (step 6).
#[derive(Clone, Debug, Serialize)]
pub struct UrMonitorReport {
    /// Configurations checked.
    pub configurations: usize,
    /// Smallest clearance, metres.
    pub min_clearance_m: f32,
    /// Steps the certifier refuses.
    pub unsafe_steps: usize,
    /// Index of the first refused sample.
    pub first_unsafe_sample: Option<usize>,
    /// Largest gap between RTDE samples, seconds.
    pub largest_sample_gap_s: f64,
    /// The last sampled `actual_q`, radians.
    pub final_q: Option<[f64; DOF]>,
    /// Its largest joint distance from the goal, radians.
    pub goal_error_rad: Option<f64>,
    /// The last RTDE sample.
    pub final_state: Option<serde_json::Value>,
}

/// The report of `urplan ur run` (`--json` is this object), filled as far as the run got.
#[derive(Debug, Default, Serialize)]
pub struct UrRunReport {
    /// The robot's address.
    pub robot: String,
    /// The controller version (major, minor, bugfix, build).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_version: Option<[u32; 4]>,
    /// The controller rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<Rate>,
    /// The scene's name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// The planner's seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The start, the robot's actual joints, radians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_q: Option<Joints>,
    /// The plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanReport>,
    /// The timed motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TimedReport>,
    /// The predicted motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted: Option<Predicted>,
    /// The stream.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stream: Option<StreamReport>,
    /// RTDE during the stream.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtde: Option<RtdeReport>,
    /// Tracking.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackingReport>,
    /// The monitor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monitor: Option<UrMonitorReport>,
    /// What the robot said.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub robot_messages: Vec<String>,
    /// How a run that moved the robot ended.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "display_opt"
    )]
    pub outcome: Option<UrOutcome>,
}

/// Step 1: connects RTDE and reads the robot's state, which must be NORMAL.
pub fn read_start(
    s: &UrRunSettings,
    report: &mut UrRunReport,
) -> Result<(RtdeClient, RobotState), UrError> {
    let addr = resolve(&s.robot, s.rtde_port).map_err(UrError::Rtde)?;
    let rate = f64::from(s.servo.rate.hz());
    let mut client =
        RtdeClient::connect(addr, rate, Duration::from_secs(2)).map_err(UrError::Rtde)?;
    let first = client.next_state().map_err(UrError::Rtde)?;
    report.controller_version = Some(client.controller);
    report.rate_hz = Some(s.servo.rate);
    if first.safety_mode != rtde::SAFETY_MODE_NORMAL {
        return Err(UrError::NotReady {
            safety_mode: first.safety_mode,
        });
    }
    Ok((client, first))
}

/// Step 2: plans `problem` from `start` (the robot's actual joints) and
/// times it, the pipeline's [`plan_and_time`].
pub fn plan_from(
    problem: &Problem,
    start: Joints,
    s: &UrRunSettings,
    report: &mut UrRunReport,
) -> Result<Timed, UrError> {
    let mut problem = problem.clone();
    problem
        .loaded
        .scene
        .limits()
        .check(&start)
        .map_err(|e| UrError::Start(StartError::OutOfLimits(e)))?;
    problem.start = start;
    report.scene = Some(problem.loaded.name.clone());
    report.seed = Some(s.seed);
    report.start_q = Some(start);
    let traj = TrajSettings {
        rate: s.servo.rate,
        speed: s.speed,
        ..TrajSettings::default()
    };
    let (plan, timed) = plan_and_time(&problem, s.seed, &mut Planners::new(), &traj);
    report.plan = Some(plan);
    let timed = timed.map_err(|e| match e {
        MotionError::Plan(PlanError::Start(e)) => UrError::Start(e),
        e => UrError::Motion(e),
    })?;
    report.trajectory = Some(timed.report());
    Ok(timed)
}

/// Step 3: servoj lags its target and so cuts the corners of the
/// certified trajectory. The simulator's tracking model (stated in
/// driver/UR.md) predicts the executed motion from `start`, and the one
/// certifier must accept it too. A model, not a certificate of UR's
/// controller: the RTDE samples are checked again after the motion.
pub fn predict(
    problem: &Problem,
    start: [f64; DOF],
    targets: &[Joints],
    servo: &ServoSettings,
    report: &mut UrRunReport,
) -> Result<Chords, UrError> {
    let t = f64::from(servo.rate.period());
    let predicted: Vec<Joints> = super::sim::predict(
        start,
        targets,
        servo.hold_periods(),
        super::sim::servoj_alpha(t, servo.lookahead, servo.gain),
    )
    .iter()
    .map(to_joints)
    .collect();
    let pred = check_executed(&problem.loaded.scene, &predicted);
    report.predicted = Some(Predicted {
        model: "first-order servoj tracking, tau = lookahead*2000/gain",
        periods: pred.configurations,
        min_clearance_m: pred.min_clearance,
        unsafe_steps: pred.unsafe_steps,
    });
    if !pred.safe() {
        return Err(UrError::Predicted {
            period: pred.first_unsafe.unwrap_or(0),
            min_clearance: pred.min_clearance,
            lookahead: servo.lookahead,
            gain: servo.gain,
        });
    }
    Ok(pred)
}

/// Step 4a: serves the reverse port on `local` and sends urplan's program,
/// which connects back to it, to the secondary interface.
pub fn send_program(
    s: &UrRunSettings,
    local: IpAddr,
) -> Result<(TcpListener, SocketAddr), UrError> {
    let want = SocketAddr::new(local, s.reverse_port);
    let listener =
        TcpListener::bind(want).map_err(|error| UrError::Reverse { addr: want, error })?;
    let reverse = listener
        .local_addr()
        .map_err(|error| UrError::Reverse { addr: want, error })?;
    let params = s
        .servo
        .script(&local.to_string(), reverse.port())
        .map_err(UrError::Script)?;
    let program = script::program(&params).map_err(UrError::Script)?;
    let sec = resolve(&s.robot, s.secondary_port).map_err(UrError::Rtde)?;
    let secondary = |error| UrError::Secondary { addr: sec, error };
    let mut c = TcpStream::connect_timeout(&sec, Duration::from_secs(2)).map_err(secondary)?;
    c.write_all(program.as_bytes())
        .and_then(|()| c.shutdown(std::net::Shutdown::Write))
        .map_err(secondary)?;
    Ok((listener, reverse))
}

/// One RTDE sample as the reader thread hands it over (the client's errors are text).
type Sample = Result<(Instant, RobotState, Vec<String>), RtdeClientError>;

/// The RTDE samples, read in a thread of their own (the client must read
/// every package), and what the robot said.
pub struct Watcher {
    rx: mpsc::Receiver<Sample>,
    reader: thread::JoinHandle<()>,
    /// Samples received, with their arrival times.
    pub samples: Vec<(Instant, RobotState)>,
    /// Text messages of the robot.
    pub messages: Vec<String>,
    /// The reader's error, when it stopped.
    pub error: Option<RtdeClientError>,
}

impl Watcher {
    /// Moves `client` into its reader thread.
    pub fn start(mut client: RtdeClient) -> Self {
        let (tx, rx) = mpsc::channel::<Sample>();
        let reader = thread::spawn(move || {
            loop {
                let r = client
                    .next_state()
                    .map(|st| (Instant::now(), st, client.messages.drain(..).collect()));
                let stop = r.is_err();
                if tx.send(r).is_err() || stop {
                    return;
                }
            }
        });
        Self {
            rx,
            reader,
            samples: Vec::new(),
            messages: Vec::new(),
            error: None,
        }
    }

    /// Takes every sample that arrives until `until`.
    pub fn drain(&mut self, until: Instant) {
        loop {
            let wait = until.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(wait) {
                Ok(Ok((t, st, m))) => {
                    self.samples.push((t, st));
                    self.messages.extend(m);
                }
                Ok(Err(e)) => {
                    self.error = Some(e);
                    return;
                }
                Err(mpsc::RecvTimeoutError::Timeout) => return,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    if self.error.is_none() {
                        self.error = Some(RtdeClientError::ReaderStopped);
                    }
                    thread::sleep(wait);
                    return;
                }
            }
            if Instant::now() >= until {
                return;
            }
        }
    }

    /// Stops watching: the reader ends with the connection.
    fn stop(self) -> (Vec<(Instant, RobotState)>, Vec<String>) {
        drop(self.rx);
        let _ = self.reader.join();
        (self.samples, self.messages)
    }
}

/// Step 4b: accepts the robot's program on the reverse port within
/// [`CONNECT_S`], watching RTDE meanwhile.
pub fn accept(
    listener: &TcpListener,
    reverse: SocketAddr,
    watch: &mut Watcher,
) -> Result<TcpStream, UrError> {
    let io = |error| UrError::Reverse {
        addr: reverse,
        error,
    };
    listener.set_nonblocking(true).map_err(io)?;
    let by = Instant::now() + Duration::from_secs(CONNECT_S);
    let rev = loop {
        match listener.accept() {
            Ok((s, _)) => break s,
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if Instant::now() > by {
                    return Err(UrError::NotConnected {
                        addr: reverse,
                        messages: watch.messages.clone(),
                    });
                }
                watch.drain(Instant::now() + Duration::from_millis(5));
            }
            Err(e) => return Err(io(e)),
        }
    };
    rev.set_nonblocking(false).map_err(io)?;
    let _ = rev.set_nodelay(true);
    let _ = rev.set_write_timeout(Some(Duration::from_secs(1)));
    watch.samples.clear();
    Ok(rev)
}

/// `true` when the robot closed the reverse connection.
fn closed(s: &TcpStream) -> bool {
    let mut b = [0u8; 1];
    if s.set_nonblocking(true).is_err() {
        return true;
    }
    let r = s.peek(&mut b);
    let _ = s.set_nonblocking(false);
    match r {
        Ok(0) => true,
        Ok(_) => false,
        Err(e) => e.kind() != ErrorKind::WouldBlock,
    }
}

/// What step 5 did.
pub struct Streamed {
    /// Every target sent, with its time, radians.
    pub sent: Vec<(Instant, [f64; DOF])>,
    /// The largest tracking error per joint, radians.
    pub max_error: [f64; DOF],
    /// Why it ended early, if it did.
    pub abort: Option<Abort>,
    /// Wall-clock time, seconds.
    pub wall_s: f64,
}

/// Step 5: streams `targets` from `start` over `rev`, checking every RTDE
/// sample against the last target sent (within `bound` per joint) and
/// for a protective stop; ends early on either, on an RTDE error or on a
/// lost connection.
pub fn stream(
    streamer: &mut ServoStreamer,
    rev: &mut TcpStream,
    targets: &[Joints],
    start: &Joints,
    bound: &[f64; DOF],
    watch: &mut Watcher,
) -> Streamed {
    let base = Instant::now();
    let mut sent: Vec<(Instant, [f64; DOF])> = Vec::new();
    let mut it = targets.iter().copied();
    let mut max_error = [0.0f64; DOF];
    let mut checked = 0usize;
    let mut abort: Option<Abort> = None;
    loop {
        let now_us = base.elapsed().as_micros() as u64;
        match streamer.poll(now_us, &mut it) {
            Ok(Emit::Send(b)) => {
                if rev.write_all(&b).is_err() {
                    abort = Some(Abort::Disconnected);
                    break;
                }
                let q = ReverseMsg::decode(&b)
                    .map(|m| m.joints())
                    .unwrap_or([0.0; DOF]);
                sent.push((Instant::now(), q));
            }
            Ok(Emit::Wait { until_us }) => {
                watch.drain(base + Duration::from_micros(until_us));
                if let Some(e) = watch.error.take() {
                    abort = Some(Abort::Rtde(e));
                    break;
                }
                for (t, st) in &watch.samples[checked..] {
                    if st.safety_mode != rtde::SAFETY_MODE_NORMAL {
                        abort = Some(Abort::ProtectiveStop(None));
                        break;
                    }
                    let k = sent.partition_point(|(ts, _)| ts <= t);
                    let reference = if k == 0 {
                        start.map(f64::from)
                    } else {
                        sent[k - 1].1
                    };
                    for j in 0..DOF {
                        let e = (st.actual_q[j] - reference[j]).abs();
                        max_error[j] = max_error[j].max(e);
                        if e > bound[j] && abort.is_none() {
                            abort = Some(Abort::Tracking {
                                joint: j + 1,
                                error: e,
                                bound: bound[j],
                            });
                        }
                    }
                    if abort.is_some() {
                        break;
                    }
                }
                checked = watch.samples.len();
                if abort.is_none() && closed(rev) {
                    abort = Some(Abort::Disconnected);
                }
                if abort.is_some() {
                    break;
                }
            }
            Ok(Emit::Done) => break,
            Err(e) => {
                abort = Some(Abort::Refused(e));
                break;
            }
        }
    }
    Streamed {
        sent,
        max_error,
        abort,
        wall_s: base.elapsed().as_secs_f64(),
    }
}

/// Step 6a: stops the program if the stream ended early, waits up to 3 s
/// for the robot to close the connection (the program's end), takes a few
/// more samples, and names a protective stop by the robot's message.
/// Returns whether the program ended, the samples and the messages.
fn finish(
    streamer: &mut ServoStreamer,
    rev: &mut TcpStream,
    abort: &mut Option<Abort>,
    mut watch: Watcher,
) -> (bool, Vec<(Instant, RobotState)>, Vec<String>) {
    if abort.is_some() && *abort != Some(Abort::Disconnected) {
        let _ = rev.write_all(&streamer.stop());
    }
    let wait_end = Instant::now() + Duration::from_secs(3);
    let mut program_ended = false;
    while Instant::now() < wait_end {
        watch.drain(Instant::now() + Duration::from_millis(10));
        if closed(rev) {
            program_ended = true;
            break;
        }
    }
    // A few more samples so the final state is after the program's end.
    watch.drain(Instant::now() + Duration::from_millis(50));
    let (samples, messages) = watch.stop();
    // A protective stop also ends the program; the sample saying so may come after the close.
    if *abort == Some(Abort::Disconnected)
        && samples
            .iter()
            .any(|(_, s)| s.safety_mode == rtde::SAFETY_MODE_PROTECTIVE_STOP)
    {
        *abort = Some(Abort::ProtectiveStop(None));
    }
    if let Some(Abort::ProtectiveStop(why)) = abort {
        *why = messages
            .iter()
            .rev()
            .find(|m| m.contains("stopped"))
            .cloned();
    }
    (program_ended, samples, messages)
}

/// The streamer for a motion at `rate` from `start`.
pub fn streamer(rate: Rate, timeout_ms: i32, start: &Joints) -> Result<ServoStreamer, UrError> {
    let start_q: MicroRad = core::array::from_fn(|j| rad_to_urad(start[j]).unwrap_or(0));
    let t = f64::from(rate.period());
    ServoStreamer::new(StreamerConfig {
        period_us: rate.period_us(),
        timeout_ms,
        limits: wire_limits().map_err(UrError::Limits)?,
        hold_periods: (HOLD_S / t).ceil() as u32,
        start_q,
    })
    .map_err(UrError::Streamer)
}

/// Every `SERVOJ` target the streamer sends for `setpoints`, µrad, in order
/// (without the hold repeats): what `ur export --mode servoj` writes.
pub fn streamed_targets(
    rate: Rate,
    timeout_ms: i32,
    setpoints: &[Setpoint],
) -> Result<Vec<MicroRad>, UrError> {
    let start = setpoints.first().map_or([0.0; DOF], |s| s.q);
    let mut s = streamer(rate, timeout_ms, &start)?;
    let mut it = setpoints.iter().map(|p| p.q);
    let mut now = 0;
    let mut out = Vec::new();
    loop {
        match s
            .poll(now, &mut it)
            .map_err(|e| UrError::Stopped(Abort::Refused(e)))?
        {
            Emit::Send(b) => {
                if s.targets() as usize > out.len() {
                    // The streamer's own bytes always decode.
                    if let Ok(m) = ReverseMsg::decode(&b) {
                        out.push(m.q);
                    }
                }
            }
            Emit::Wait { until_us } => now = until_us,
            Emit::Done => return Ok(out),
        }
    }
}

/// The whole job: steps 1–6 against the robot `s.robot`, planning
/// `problem` from the robot's actual joints. `report` holds what was done,
/// as far as it got; `Ok` only when the arm ended at the goal with every
/// sampled step collision-free.
pub fn run(problem: &Problem, s: &UrRunSettings, report: &mut UrRunReport) -> Result<(), UrError> {
    s.servo.script("localhost", 0).map_err(UrError::Script)?;
    report.robot = s.robot.clone();
    // 1. The start: the robot's actual joints.
    let (client, first) = read_start(s, report)?;
    let start = to_joints(&first.actual_q);
    // 2. Plan and time.
    let timed = plan_from(problem, start, s, report)?;
    let targets = timed.positions();
    let goal = *targets.last().unwrap_or(&start);
    let mut streamer = streamer(s.servo.rate, s.timeout_ms, &start)?;
    // 3. The predicted motion.
    predict(problem, first.actual_q, &targets, &s.servo, report)?;
    // 4. The program, connecting back to us.
    let local = match s.local_host {
        Some(ip) => ip,
        None => client.local_ip().map_err(UrError::Rtde)?,
    };
    let package_len = client.package_len();
    let (listener, reverse) = send_program(s, local)?;
    let mut watch = Watcher::start(client);
    let accepted = accept(&listener, reverse, &mut watch);
    report.robot_messages.clone_from(&watch.messages);
    let mut rev = accepted?;
    // 5. Stream and watch.
    let bound = tracking_bound(s.servo.lookahead, s.servo.rate.hz());
    let mut streamed = stream(
        &mut streamer,
        &mut rev,
        &targets,
        &start,
        &bound,
        &mut watch,
    );
    // 6. The program's end, the monitor, the report.
    let (program_ended, samples, messages) =
        finish(&mut streamer, &mut rev, &mut streamed.abort, watch);
    let executed: Vec<Joints> = samples
        .iter()
        .map(|(_, s)| to_joints(&s.actual_q))
        .collect();
    let mon = check_executed(&problem.loaded.scene, &executed);
    let final_state = samples.last().map(|(_, s)| *s);
    let final_q = final_state.map(|s| s.actual_q);
    let goal_error = final_q.map(|q| {
        (0..DOF)
            .map(|j| (q[j] - f64::from(goal[j])).abs())
            .fold(0.0, f64::max)
    });
    report.stream = Some(StreamReport {
        messages_sent: streamer.sent(),
        targets_sent: streamer.targets(),
        setpoints: targets.len(),
        bytes_per_message: REVERSE_MSG_LEN,
        timeout_ms: s.timeout_ms,
        lookahead_s: s.servo.lookahead,
        gain: s.servo.gain,
        reverse: reverse.to_string(),
        wall_s: streamed.wall_s,
        program_ended,
    });
    report.rtde = Some(RtdeReport {
        samples: samples.len(),
        bytes_per_package: package_len,
    });
    report.tracking = Some(TrackingReport {
        bound_rad: bound,
        max_error_rad: streamed.max_error,
        setpoint_to_target_s: target_latency(&streamed.sent, &samples),
        setpoint_to_execution_lag_s: fitted_lag(&streamed.sent, &samples),
    });
    report.monitor = Some(UrMonitorReport {
        configurations: mon.configurations,
        min_clearance_m: mon.min_clearance,
        unsafe_steps: mon.unsafe_steps,
        first_unsafe_sample: mon.first_unsafe,
        largest_sample_gap_s: samples
            .windows(2)
            .map(|w| w[1].0.duration_since(w[0].0).as_secs_f64())
            .fold(0.0, f64::max),
        final_q,
        goal_error_rad: goal_error,
        final_state: final_state.map(|s| state_json(&s)),
    });
    report.robot_messages = messages;
    let reached = goal_error.is_some_and(|e| e <= GOAL_TOLERANCE_RAD);
    let outcome = match (&streamed.abort, mon.safe(), reached) {
        (_, false, _) => UrOutcome::Unsafe,
        (Some(ab), true, _) => UrOutcome::Stopped(ab.clone()),
        (None, true, true) => UrOutcome::Completed,
        (None, true, false) => UrOutcome::StoppedShort(goal_error),
    };
    report.outcome = Some(outcome.clone());
    match outcome {
        UrOutcome::Completed => Ok(()),
        UrOutcome::Unsafe => Err(UrError::Unsafe),
        UrOutcome::Stopped(a) => Err(UrError::Stopped(a)),
        UrOutcome::StoppedShort(e) => Err(UrError::StoppedShort(e)),
    }
}

/// Median and largest time from sending a target to the first RTDE sample
/// whose `target_q` is that target (to the µrad); `None` when the robot
/// never reports our targets verbatim (a real robot's `target_q` is its
/// own interpolation).
fn target_latency(
    sent: &[(Instant, [f64; DOF])],
    samples: &[(Instant, RobotState)],
) -> Option<Latency> {
    let key = |q: &[f64; DOF]| q.map(|x| (x * 1e6).round() as i64);
    let mut first: HashMap<[i64; DOF], Instant> = HashMap::new();
    for (t, q) in sent {
        first.entry(key(q)).or_insert(*t);
    }
    let mut seen = std::collections::HashSet::new();
    let mut lat = Vec::new();
    for (t, s) in samples {
        let k = key(&s.target_q);
        if let Some(t0) = first.get(&k)
            && seen.insert(k)
            && t >= t0
        {
            lat.push(t.duration_since(*t0).as_secs_f64());
        }
    }
    if lat.len() < 10 {
        return None;
    }
    lat.sort_by(f64::total_cmp);
    Some(Latency {
        median: lat[lat.len() / 2],
        max: lat[lat.len() - 1],
        samples: lat.len(),
    })
}

/// The delay `d` (0 to 300 ms, 1 ms steps) that best explains the sampled
/// `actual_q` as the target sent `d` earlier (least mean squared error over
/// the moving part): the latency from setpoint to execution.
fn fitted_lag(sent: &[(Instant, [f64; DOF])], samples: &[(Instant, RobotState)]) -> Option<Lag> {
    let (first, last) = (sent.first()?, sent.last()?);
    // No motion, no delay to find.
    let moved = (0..DOF).any(|j| sent.iter().any(|(_, q)| (q[j] - first.1[j]).abs() > 1e-3));
    if !moved {
        return None;
    }
    let mut best: Option<(f64, u32)> = None;
    for d_ms in 0..=300u32 {
        let d = Duration::from_millis(u64::from(d_ms));
        let mut sum = 0.0;
        let mut n = 0usize;
        for (t, s) in samples {
            let Some(tr) = t.checked_sub(d) else { continue };
            if tr < first.0 || tr > last.0 {
                continue;
            }
            let k = sent.partition_point(|(ts, _)| *ts <= tr);
            let q = sent[k.saturating_sub(1)].1;
            sum += (0..DOF)
                .map(|j| (s.actual_q[j] - q[j]).powi(2))
                .sum::<f64>();
            n += 1;
        }
        if n > 20 {
            let m = sum / n as f64;
            if best.is_none_or(|(b, _)| m < b) {
                best = Some((m, d_ms));
            }
        }
    }
    best.map(|(m, d)| Lag {
        lag_s: f64::from(d) / 1000.0,
        rms_error_rad: m.sqrt(),
    })
}
