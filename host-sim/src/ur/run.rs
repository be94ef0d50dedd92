//! `urplan ur run`: the whole job against a UR controller (or `ur sim`).
//!
//! 1. read `actual_q` by RTDE as the start (refused when in collision or
//!    outside the limits); 2. plan and time the motion; 3. send urplan's
//!    program to the secondary port; 4. accept the program's connection on
//!    the reverse port and stream with the `ServoStreamer`; 5. watch every
//!    RTDE sample: a protective stop, a tracking error beyond
//!    [`tracking_bound`], or a lost connection ends the stream (with
//!    `STOPPED` when the robot still listens) and is reported; 6. check every
//!    sampled `actual_q` and every step between them with [`check_executed`],
//!    and report as `urplan run` does.

use clap::Args;
use serde_json::{Map, Value, json};
use std::collections::HashMap;
use std::io::{ErrorKind, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::plan::Status;
use urplan_core::traj::{Setpoint, Settings};
use urplan_driver::msg::{DOF, MicroRad, rad_to_urad};
use urplan_driver::ur::rtde::{self, RobotState};
use urplan_driver::ur::{Emit, REVERSE_MSG_LEN, ServoStreamer, StreamerConfig};

use super::rtde_client::{RtdeClient, resolve, state_json};
use super::script::{self, ScriptParams};
use super::{ServoArgs, check_executed, period_us, to_joints, tracking_bound, wire_limits};
use crate::output::{CliError, CliResult, err, num, nums, print_json, text_at};
use crate::plan_cmd::{Planners, Problem, ProblemArgs, SpaceArg, report_json};
use crate::traj_cmd::{self};

/// Seconds the last target is held after the stream, before `IDLE`.
pub const HOLD_S: f64 = 0.5;
/// How close the arm must end to the goal, radians per joint.
pub const GOAL_TOLERANCE_RAD: f64 = 1e-3;

/// Arguments of `urplan ur run`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct UrRunArgs {
    /// The robot's address.
    #[arg(long)]
    pub robot: String,
    /// The problem (the start is the robot's actual joints).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fraction of the joint speed limits to use, 0 < S ≤ 1.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f32,
    /// The controller rate and servoj's parameters.
    #[command(flatten)]
    pub servo: ServoArgs,
    /// Port the PC serves the reverse interface on (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::REVERSE_PORT)]
    pub reverse_port: u16,
    /// The robot's secondary-interface port.
    #[arg(long, default_value_t = urplan_driver::ur::SECONDARY_PORT)]
    pub secondary_port: u16,
    /// The robot's RTDE port.
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// The PC's address as the robot reaches it (default: this end of the RTDE connection).
    #[arg(long)]
    pub local_host: Option<IpAddr>,
    /// The robot's read timeout for each next message, ms, in [period, 200].
    #[arg(long, default_value_t = 100)]
    pub timeout_ms: i32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A planned, timed motion.
pub struct Planned {
    /// The problem (scene, start).
    pub problem: Problem,
    /// The shortcut path, radians.
    pub path: Vec<Joints>,
    /// One setpoint per period.
    pub setpoints: Vec<Setpoint>,
    /// The trajectory settings used.
    pub settings: Settings,
}

/// Plans from `start` (or the scene's start) and times the path at `rate`;
/// fills `out` with the `plan` and `trajectory` reports.
pub fn plan_motion(
    args: &ProblemArgs,
    seed: u64,
    speed: f32,
    rate: u32,
    start: Option<Joints>,
    out: &mut Map<String, Value>,
) -> Result<Planned, CliError> {
    if args.space != SpaceArg::Joint {
        return Err(err("--space must be joint (the robot moves its joints)"));
    }
    let mut problem = Problem::new(args)?;
    if let Some(q) = start {
        UR3.limits
            .check(&q)
            .map_err(|e| err(format!("the robot's start: {e}")))?;
        problem.loaded.start_q = q;
    }
    out.insert("scene".into(), json!(problem.loaded.name));
    out.insert("seed".into(), json!(seed));
    out.insert("start_q".into(), nums(&problem.loaded.start_q));
    let mut planners = Planners::new();
    let plan = problem.run(seed, &mut planners);
    out.insert("plan".into(), Value::Object(report_json(&plan)));
    if plan.outcome.status != Status::Solved {
        if let Some(why) = plan.start_error.clone() {
            return Err(err(format!(
                "refusing the start (the robot's actual joints): {why}"
            )));
        }
        let why = plan
            .goal_error
            .clone()
            .unwrap_or_else(|| plan.outcome.status.name().into());
        return Err(err(format!("planning failed: {why}")));
    }
    let path: Vec<Joints> = plan
        .path
        .iter()
        .map(|q| core::array::from_fn(|j| q[j]))
        .collect();
    let settings = traj_cmd::settings(&traj_cmd::TrajArgs {
        rate,
        speed,
        ..traj_cmd::TrajArgs::default()
    })?;
    let setpoints: Vec<Setpoint> = {
        let traj = traj_cmd::time_path(&path, &problem.loaded.scene, &settings).map_err(err)?;
        out.insert(
            "trajectory".into(),
            json!({
                "duration_s": num(traj.duration()),
                "setpoints": traj.setpoint_count(),
                "rate_hz": rate,
                "blend_tolerance_rad": num(settings.tolerance),
            }),
        );
        traj.setpoints().collect()
    };
    Ok(Planned {
        problem,
        path,
        setpoints,
        settings,
    })
}

/// The streamer for a motion at `rate` from `start`.
pub fn streamer(rate: u32, timeout_ms: i32, start: &Joints) -> Result<ServoStreamer, CliError> {
    let start_q: MicroRad = core::array::from_fn(|j| rad_to_urad(start[j]).unwrap_or(0));
    let t = f64::from(period_us(rate)) * 1e-6;
    ServoStreamer::new(StreamerConfig {
        period_us: period_us(rate),
        timeout_ms,
        limits: wire_limits()?,
        hold_periods: (HOLD_S / t).ceil() as u32,
        start_q,
    })
    .map_err(|e| err(format!("--timeout-ms: {e}")))
}

/// Every `SERVOJ` target the streamer sends for `setpoints`, µrad, in order
/// (without the hold repeats): what `ur export --mode servoj` writes.
pub fn streamed_targets(
    rate: u32,
    timeout_ms: i32,
    setpoints: &[Setpoint],
) -> Result<Vec<MicroRad>, CliError> {
    let start = setpoints.first().map_or([0.0; DOF], |s| s.q);
    let mut s = streamer(rate, timeout_ms, &start)?;
    let mut it = setpoints.iter().map(|p| p.q);
    let mut now = 0;
    let mut out = Vec::new();
    loop {
        match s.poll(now, &mut it).map_err(|e| err(e.to_string()))? {
            Emit::Send(b) => {
                if s.targets() as usize > out.len() {
                    let m = urplan_driver::ur::ReverseMsg::decode(&b)
                        .map_err(|e| err(e.to_string()))?;
                    out.push(m.q);
                }
            }
            Emit::Wait { until_us } => now = until_us,
            Emit::Done => return Ok(out),
        }
    }
}

/// Why the stream ended early.
#[derive(Debug, PartialEq)]
enum Abort {
    ProtectiveStop(Option<String>),
    Tracking(String),
    Disconnected,
    Rtde(String),
    Refused(String),
}

impl Abort {
    fn describe(&self) -> String {
        match self {
            Abort::ProtectiveStop(Some(m)) => format!("protective stop: {m}"),
            Abort::ProtectiveStop(None) => "protective stop (the robot gave no reason)".into(),
            Abort::Tracking(m) => format!("tracking error: {m}"),
            Abort::Disconnected => "the robot's program disconnected".into(),
            Abort::Rtde(m) => format!("RTDE: {m}"),
            Abort::Refused(m) => format!("setpoint refused before sending: {m}"),
        }
    }
}

type Sample = Result<(Instant, RobotState, Vec<String>), String>;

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

/// Runs `urplan ur run`: prints the report; fails unless the motion completed safely at the goal.
pub fn run(a: UrRunArgs) -> CliResult {
    let mut out = Map::new();
    let r = execute(&a, &mut out);
    if let Err(e) = &r
        && !out.contains_key("outcome")
    {
        out.insert("outcome".into(), json!(format!("failed: {e}")));
    }
    if a.json {
        print_json(&Value::Object(out));
    } else {
        emit_text(&out);
    }
    r
}

/// The whole job without printing; `out` is the report, filled as far as it got.
pub fn execute(a: &UrRunArgs, out: &mut Map<String, Value>) -> CliResult {
    let params = ScriptParams {
        host: String::new(),
        port: 0,
        rate: a.servo.rate,
        lookahead: a.servo.lookahead,
        gain: a.servo.gain,
    };
    if !(a.speed > 0.0 && a.speed <= 1.0) {
        return Err(err(format!("--speed {}: must be in (0, 1]", a.speed)));
    }
    ScriptParams {
        host: "localhost".into(),
        ..params.clone()
    }
    .validate()?;
    // 1. The start: the robot's actual joints.
    let addr = resolve(&a.robot, a.rtde_port).map_err(err)?;
    let mut client =
        RtdeClient::connect(addr, f64::from(a.servo.rate), Duration::from_secs(2)).map_err(err)?;
    let first = client.next_state().map_err(err)?;
    out.insert("robot".into(), json!(a.robot));
    out.insert("controller_version".into(), json!(client.controller));
    out.insert("rate_hz".into(), json!(a.servo.rate));
    if first.safety_mode != rtde::SAFETY_MODE_NORMAL {
        return Err(err(format!(
            "the robot is not ready: safety_mode {} (1 is NORMAL)",
            first.safety_mode
        )));
    }
    let start = to_joints(&first.actual_q);
    // 2. Plan and time.
    let planned = plan_motion(&a.problem, a.seed, a.speed, a.servo.rate, Some(start), out)?;
    let scene = planned.problem.loaded.scene.clone();
    let targets: Vec<Joints> = planned.setpoints.iter().map(|s| s.q).collect();
    let goal = *targets.last().unwrap_or(&start);
    let mut streamer = streamer(a.servo.rate, a.timeout_ms, &start)?;
    // servoj lags its target and so cuts the corners of the certified
    // trajectory. Before anything moves, the simulator's tracking model
    // (stated in driver/UR.md) predicts the executed motion, and the one
    // certifier must accept it too. A model, not a certificate of UR's
    // controller: the RTDE samples are checked again after the motion.
    let t = 1.0 / f64::from(a.servo.rate);
    let hold = (HOLD_S / t).ceil() as usize;
    let predicted: Vec<Joints> = super::sim::predict(
        first.actual_q,
        &targets,
        hold,
        super::sim::servoj_alpha(t, a.servo.lookahead, a.servo.gain),
    )
    .iter()
    .map(to_joints)
    .collect();
    let pred = check_executed(&scene, &predicted);
    out.insert(
        "predicted".into(),
        json!({
            "model": "first-order servoj tracking, tau = lookahead*2000/gain",
            "periods": pred.configurations,
            "min_clearance_m": num(pred.min_clearance),
            "unsafe_steps": pred.unsafe_steps,
        }),
    );
    if !pred.safe() {
        let at = pred.first_unsafe.unwrap_or(0);
        return Err(err(format!(
            "refusing to move: servoj's lag would cut a corner out of the certified clearance at period {at} \
             (min clearance {:.5} m with lookahead {} s, gain {}); plan with another seed, a lower --speed or a larger margin",
            pred.min_clearance, a.servo.lookahead, a.servo.gain
        )));
    }
    // 3. The program, connecting back to us.
    let local = match a.local_host {
        Some(ip) => ip,
        None => client.local_ip().map_err(err)?,
    };
    let listener = TcpListener::bind(SocketAddr::new(local, a.reverse_port))
        .map_err(|e| err(format!("reverse port {local}:{}: {e}", a.reverse_port)))?;
    let reverse_port = listener
        .local_addr()
        .map_err(|e| err(e.to_string()))?
        .port();
    let params = ScriptParams {
        host: local.to_string(),
        port: reverse_port,
        ..params
    };
    params.validate()?;
    let program = script::program(&params);
    let sec = resolve(&a.robot, a.secondary_port).map_err(err)?;
    let mut s = TcpStream::connect_timeout(&sec, Duration::from_secs(2))
        .map_err(|e| err(format!("secondary interface {sec}: {e}")))?;
    s.write_all(program.as_bytes())
        .and_then(|()| s.shutdown(std::net::Shutdown::Write))
        .map_err(|e| err(format!("sending the program to {sec}: {e}")))?;
    drop(s);

    // RTDE from here on in its own thread: the client must read every package.
    let package_len = client.package_len();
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
    let mut samples: Vec<(Instant, RobotState)> = Vec::new();
    let mut messages: Vec<String> = Vec::new();
    let mut rtde_error: Option<String> = None;
    let drain = |until: Instant,
                 samples: &mut Vec<(Instant, RobotState)>,
                 messages: &mut Vec<String>,
                 rtde_error: &mut Option<String>| {
        loop {
            let wait = until.saturating_duration_since(Instant::now());
            match rx.recv_timeout(wait) {
                Ok(Ok((t, st, m))) => {
                    samples.push((t, st));
                    messages.extend(m);
                }
                Ok(Err(e)) => {
                    *rtde_error = Some(e);
                    return;
                }
                Err(mpsc::RecvTimeoutError::Timeout) => return,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    if rtde_error.is_none() {
                        *rtde_error = Some("the RTDE reader stopped".into());
                    }
                    thread::sleep(wait);
                    return;
                }
            }
            if Instant::now() >= until {
                return;
            }
        }
    };

    // 4. Accept the robot's connection.
    listener
        .set_nonblocking(true)
        .map_err(|e| err(e.to_string()))?;
    let accept_by = Instant::now() + Duration::from_secs(10);
    let mut rev = loop {
        match listener.accept() {
            Ok((s, _)) => break s,
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if Instant::now() > accept_by {
                    let said = if messages.is_empty() {
                        String::new()
                    } else {
                        format!("; the robot said: {}", messages.join(" | "))
                    };
                    out.insert("robot_messages".into(), json!(messages));
                    return Err(err(format!(
                        "the robot's program did not connect to {local}:{reverse_port} within 10 s{said}"
                    )));
                }
                drain(
                    Instant::now() + Duration::from_millis(5),
                    &mut samples,
                    &mut messages,
                    &mut rtde_error,
                );
            }
            Err(e) => return Err(err(format!("reverse port: {e}"))),
        }
    };
    rev.set_nonblocking(false).map_err(|e| err(e.to_string()))?;
    let _ = rev.set_nodelay(true);
    let _ = rev.set_write_timeout(Some(Duration::from_secs(1)));
    samples.clear();

    // 5. Stream and watch.
    let bound = tracking_bound(a.servo.lookahead, a.servo.rate);
    let base = Instant::now();
    let mut sent: Vec<(Instant, [f64; DOF])> = Vec::new();
    let mut it = targets.iter().copied();
    let mut max_err = [0.0f64; DOF];
    let mut checked = 0usize;
    let mut abort: Option<Abort> = None;
    let wall0 = Instant::now();
    loop {
        let now_us = base.elapsed().as_micros() as u64;
        match streamer.poll(now_us, &mut it) {
            Ok(Emit::Send(b)) => {
                if rev.write_all(&b).is_err() {
                    abort = Some(Abort::Disconnected);
                    break;
                }
                let q = urplan_driver::ur::ReverseMsg::decode(&b)
                    .map(|m| m.joints())
                    .unwrap_or([0.0; DOF]);
                sent.push((Instant::now(), q));
            }
            Ok(Emit::Wait { until_us }) => {
                let until = base + Duration::from_micros(until_us);
                drain(until, &mut samples, &mut messages, &mut rtde_error);
                if let Some(e) = rtde_error.take() {
                    abort = Some(Abort::Rtde(e));
                    break;
                }
                for (t, st) in &samples[checked..] {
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
                        max_err[j] = max_err[j].max(e);
                        if e > bound[j] && abort.is_none() {
                            abort = Some(Abort::Tracking(format!(
                                "joint {} is {e:.4} rad from its setpoint, bound {:.4} rad",
                                j + 1,
                                bound[j]
                            )));
                        }
                    }
                    if abort.is_some() {
                        break;
                    }
                }
                checked = samples.len();
                if abort.is_none() && closed(&rev) {
                    abort = Some(Abort::Disconnected);
                }
                if abort.is_some() {
                    break;
                }
            }
            Ok(Emit::Done) => break,
            Err(e) => {
                abort = Some(Abort::Refused(e.to_string()));
                break;
            }
        }
    }
    let stream_wall_s = wall0.elapsed().as_secs_f64();
    if abort.is_some() && abort != Some(Abort::Disconnected) {
        let _ = rev.write_all(&streamer.stop());
    }
    // The program ends: the robot closes the connection.
    let wait_end = Instant::now() + Duration::from_secs(3);
    let mut program_ended = false;
    while Instant::now() < wait_end {
        drain(
            Instant::now() + Duration::from_millis(10),
            &mut samples,
            &mut messages,
            &mut rtde_error,
        );
        if closed(&rev) {
            program_ended = true;
            break;
        }
    }
    // A few more samples so the final state is after the program's end.
    drain(
        Instant::now() + Duration::from_millis(50),
        &mut samples,
        &mut messages,
        &mut rtde_error,
    );
    drop(rx);
    let _ = reader.join();
    // A protective stop also ends the program; the RTDE sample saying so may come after the close.
    if abort == Some(Abort::Disconnected)
        && samples
            .iter()
            .any(|(_, s)| s.safety_mode == rtde::SAFETY_MODE_PROTECTIVE_STOP)
    {
        abort = Some(Abort::ProtectiveStop(None));
    }
    if let Some(Abort::ProtectiveStop(why)) = &mut abort {
        *why = messages
            .iter()
            .rev()
            .find(|m| m.contains("stopped"))
            .cloned();
    }

    // 6. Monitor and report.
    let executed: Vec<Joints> = samples
        .iter()
        .map(|(_, s)| to_joints(&s.actual_q))
        .collect();
    let mon = check_executed(&scene, &executed);
    let final_state = samples.last().map(|(_, s)| *s);
    let final_q = final_state.map(|s| s.actual_q);
    let goal_error = final_q.map(|q| {
        (0..DOF)
            .map(|j| (q[j] - f64::from(goal[j])).abs())
            .fold(0.0, f64::max)
    });
    let latency = target_latency(&sent, &samples);
    let lag = fitted_lag(&sent, &samples);
    out.insert(
        "stream".into(),
        json!({
            "messages_sent": streamer.sent(),
            "targets_sent": streamer.targets(),
            "setpoints": targets.len(),
            "bytes_per_message": REVERSE_MSG_LEN,
            "timeout_ms": a.timeout_ms,
            "lookahead_s": a.servo.lookahead,
            "gain": a.servo.gain,
            "reverse": format!("{local}:{reverse_port}"),
            "wall_s": stream_wall_s,
            "program_ended": program_ended,
        }),
    );
    out.insert(
        "rtde".into(),
        json!({
            "samples": samples.len(),
            "bytes_per_package": package_len,
        }),
    );
    out.insert(
        "tracking".into(),
        json!({
            "bound_rad": bound,
            "max_error_rad": max_err,
            "setpoint_to_target_s": latency,
            "setpoint_to_execution_lag_s": lag,
        }),
    );
    out.insert(
        "monitor".into(),
        json!({
            "configurations": mon.configurations,
            "min_clearance_m": num(mon.min_clearance),
            "unsafe_steps": mon.unsafe_steps,
            "first_unsafe_sample": mon.first_unsafe,
            "largest_sample_gap_s": samples
                .windows(2)
                .map(|w| w[1].0.duration_since(w[0].0).as_secs_f64())
                .fold(0.0, f64::max),
            "final_q": final_q,
            "goal_error_rad": goal_error,
            "final_state": final_state.map(|s| state_json(&s)),
        }),
    );
    out.insert("robot_messages".into(), json!(messages));
    let reached = goal_error.is_some_and(|e| e <= GOAL_TOLERANCE_RAD);
    let outcome = match (&abort, mon.safe(), reached) {
        (_, false, _) => "UNSAFE: an executed step is not collision-free".to_string(),
        (Some(ab), true, _) => format!("stopped: {}", ab.describe()),
        (None, true, true) => {
            "completed: goal reached, every executed step collision-free".to_string()
        }
        (None, true, false) => format!(
            "stopped short: {} rad from the goal",
            goal_error.map_or("?".into(), |e| format!("{e:.5}"))
        ),
    };
    out.insert("outcome".into(), json!(outcome));
    if !mon.safe() {
        return Err(err(
            "ur run: the monitor saw an executed step that is not collision-free",
        ));
    }
    if let Some(ab) = abort {
        return Err(err(format!("ur run: {}", ab.describe())));
    }
    if !reached {
        return Err(err(format!("ur run: {outcome}")));
    }
    Ok(())
}

/// Median and largest time from sending a target to the first RTDE sample
/// whose `target_q` is that target (to the µrad), seconds; `None` when the
/// robot never reports our targets verbatim (a real robot's `target_q` is
/// its own interpolation).
fn target_latency(sent: &[(Instant, [f64; DOF])], samples: &[(Instant, RobotState)]) -> Value {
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
        return Value::Null;
    }
    lat.sort_by(f64::total_cmp);
    json!({"median": lat[lat.len() / 2], "max": lat[lat.len() - 1], "samples": lat.len()})
}

/// The delay `d` (0 to 300 ms, 1 ms steps) that best explains the sampled
/// `actual_q` as the target sent `d` earlier (least mean squared error over
/// the moving part): the latency from setpoint to execution, seconds.
fn fitted_lag(sent: &[(Instant, [f64; DOF])], samples: &[(Instant, RobotState)]) -> Value {
    let (Some(first), Some(last)) = (sent.first(), sent.last()) else {
        return Value::Null;
    };
    // No motion, no delay to find.
    let moved = (0..DOF).any(|j| sent.iter().any(|(_, q)| (q[j] - first.1[j]).abs() > 1e-3));
    if !moved {
        return Value::Null;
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
    best.map_or(
        Value::Null,
        |(m, d)| json!({"lag_s": f64::from(d) / 1000.0, "rms_error_rad": m.sqrt()}),
    )
}

fn emit_text(out: &Map<String, Value>) {
    let get = |path: &[&str]| text_at(out, path);
    println!(
        "urplan ur run: robot {}, controller {}, {} Hz, scene {}, seed {}",
        get(&["robot"]),
        get(&["controller_version"]),
        get(&["rate_hz"]),
        get(&["scene"]),
        get(&["seed"])
    );
    println!("start       {} rad (RTDE actual_q)", get(&["start_q"]));
    println!(
        "plan        {} in {} iterations; trajectory {} s, {} setpoints",
        get(&["plan", "status"]),
        get(&["plan", "iterations"]),
        get(&["trajectory", "duration_s"]),
        get(&["trajectory", "setpoints"])
    );
    if out.contains_key("stream") {
        println!(
            "stream      {} messages ({} targets) of {} bytes to {}, timeout {} ms, {} s",
            get(&["stream", "messages_sent"]),
            get(&["stream", "targets_sent"]),
            get(&["stream", "bytes_per_message"]),
            get(&["stream", "reverse"]),
            get(&["stream", "timeout_ms"]),
            get(&["stream", "wall_s"])
        );
        println!(
            "tracking    max error {} rad, bound {} rad, lag {}",
            get(&["tracking", "max_error_rad"]),
            get(&["tracking", "bound_rad"]),
            get(&["tracking", "setpoint_to_execution_lag_s"])
        );
        println!(
            "monitor     {} RTDE samples, min clearance {} m, {} unsafe steps, {} rad from the goal",
            get(&["monitor", "configurations"]),
            get(&["monitor", "min_clearance_m"]),
            get(&["monitor", "unsafe_steps"]),
            get(&["monitor", "goal_error_rad"])
        );
    }
    if let Some(Value::Array(m)) = out.get("robot_messages")
        && !m.is_empty()
    {
        println!("robot said  {}", get(&["robot_messages"]));
    }
    println!("outcome     {}", get(&["outcome"]));
}
