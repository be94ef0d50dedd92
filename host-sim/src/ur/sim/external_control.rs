//! URCL's `external_control.urscript`, run natively with its protocol.
//!
//! - **Connections**, in the program's order, each tried 5 times 0.2 s
//!   apart: trajectory socket, script-command socket, reverse socket.
//! - **Reverse interface**: 8 big-endian `i32` a message, word 0 the read
//!   timeout for the next message in ms (0: wait for ever; the first read
//!   waits for ever), words 1–6 joint values × `MULT_jointstate`, word 7
//!   the control mode. No message within the timeout, or the socket
//!   closing, ends the program ("Socket timed out waiting for command on
//!   reverse_socket"); `STOPPED` ends it normally.
//!   - `SERVOJ`: a setpoint is taken unless it implies more than
//!     `JOINT_IGNORE_SPEED` from the last one and from the actual joints;
//!     a period without one extrapolates with the target speeds, as the
//!     program's servo thread does; tracking is [`super::servoj_alpha`]'s model.
//!   - `SPEEDJ`: joint speeds reached with the program's speedj
//!     acceleration (40 rad/s²).
//!   - `IDLE`: no motion (speed mode decelerates at `STOPJ_ACCELERATION`).
//!   - `FORWARD`: trajectory control (word 1: 1 receive *n* = word 2
//!     points, 2 stream start, 3 stream end with the total in word 2,
//!     −1 cancel).
//!   - Other modes (speedl, pose, freedrive, tool contact, torque) end
//!     the program: the sim does not model them.
//! - **Trajectory-point interface**: 21 `i32` a point (positions,
//!   velocities, accelerations × `MULT_jointstate`, time and blend ×
//!   `MULT_time`, point type). Joint-space points are executed: `movej`
//!   (type 0, a quintic time scaling over its time, or over the trapezoid
//!   time its speed and acceleration give; the blend is not modelled) and
//!   splines (type 51, cubic 1 / quintic 2, from the actual joints and the
//!   previous point's end velocity and acceleration). Other types fail the
//!   trajectory. The result goes back as one `i32`: 0 success, 1 canceled,
//!   2 failure.
//! - **Script-command interface**: 28 `i32` a command; payload, target
//!   payload, gravity, TCP offset, tool voltage and the RTDE force-torque
//!   input are applied; zeroing the sensor and friction settings are
//!   accepted with nothing to do; force mode and tool contact are not
//!   modelled (a text message says so; ending tool contact answers
//!   `1`, canceled, as the program does when no contact was detected).
//! - The robot's safety: a target beyond a joint position limit, or an
//!   executed speed beyond a joint's limit, is a protective stop.
//! - The speed slider scales time.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::thread;
use std::time::{Duration, Instant};
use urplan_core::kinematics::UR3;
use urplan_driver::msg::DOF;

use super::reverse::sleep_until;
use super::script::{ExternalControl, Program};
use super::{Control, ProgramEnd, ProgramReport, Shared, servoj_alpha};
use crate::ur::rtde_client::resolve;

/// Words of a reverse-interface message.
const REVERSE_WORDS: usize = 8;
/// Words of a trajectory point.
const POINT_WORDS: usize = 21;
/// Words of a script command.
const COMMAND_WORDS: usize = 28;

/// Control modes (word 7).
mod mode {
    pub const STOPPED: i32 = -2;
    pub const UNINITIALIZED: i32 = -1;
    pub const IDLE: i32 = 0;
    pub const SERVOJ: i32 = 1;
    pub const SPEEDJ: i32 = 2;
    pub const FORWARD: i32 = 3;
}

/// Trajectory results sent back on the trajectory socket.
const RESULT_SUCCESS: i32 = 0;
const RESULT_CANCELED: i32 = 1;
const RESULT_FAILURE: i32 = 2;

fn mode_name(m: i32) -> &'static str {
    match m {
        4 => "SPEEDL",
        5 => "POSE",
        6 => "FREEDRIVE",
        7 => "TOOL_IN_CONTACT",
        8 => "TORQUE",
        _ => "unknown",
    }
}

/// A socket of big-endian `i32` records of `words` each, read without blocking.
struct Words {
    s: TcpStream,
    buf: Vec<u8>,
    words: usize,
    eof: bool,
}

impl Words {
    fn new(s: TcpStream, words: usize) -> Self {
        let _ = s.set_nodelay(true);
        let _ = s.set_nonblocking(true);
        Self {
            s,
            buf: Vec::new(),
            words,
            eof: false,
        }
    }

    /// Reads what has arrived.
    fn fill(&mut self) {
        let mut chunk = [0u8; 4096];
        loop {
            match self.s.read(&mut chunk) {
                Ok(0) => {
                    self.eof = true;
                    return;
                }
                Ok(n) => self.buf.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => return,
                Err(_) => {
                    self.eof = true;
                    return;
                }
            }
        }
    }

    /// The next whole record, if it has arrived.
    fn next(&mut self) -> Option<Vec<i32>> {
        let n = 4 * self.words;
        if self.buf.len() < n {
            return None;
        }
        let rec = self.buf[..n]
            .chunks_exact(4)
            .map(|c| i32::from_be_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        self.buf.drain(..n);
        Some(rec)
    }

    /// Sends one `i32`, as `socket_send_int` does.
    fn send_int(&mut self, v: i32) {
        let _ = self.s.set_nonblocking(false);
        let _ = self.s.write_all(&v.to_be_bytes());
        let _ = self.s.set_nonblocking(true);
    }
}

/// `connect_socket_with_retry`: 5 attempts, 0.2 s apart.
fn connect(host: &str, port: u16) -> Result<TcpStream, String> {
    let addr = resolve(host, port).map_err(|e| e.to_string())?;
    let mut last = String::new();
    for _ in 0..5 {
        match TcpStream::connect_timeout(&addr, Duration::from_millis(500)) {
            Ok(s) => return Ok(s),
            Err(e) => last = e.to_string(),
        }
        thread::sleep(Duration::from_millis(200));
    }
    Err(last)
}

/// One trajectory segment being executed.
#[derive(Clone, Debug)]
struct Segment {
    /// Position at time τ from the segment's start; velocity; acceleration.
    coeffs: [[f64; 6]; DOF],
    duration: f64,
    /// A movej's quintic scaling between two positions (else a polynomial in τ).
    movej: Option<([f64; DOF], [f64; DOF])>,
    last: bool,
}

impl Segment {
    fn eval(&self, tau: f64) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
        let tau = tau.clamp(0.0, self.duration);
        if let Some((a, b)) = self.movej {
            let u = if self.duration > 0.0 {
                tau / self.duration
            } else {
                1.0
            };
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / self.duration.max(1e-9);
            let dds =
                60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (self.duration * self.duration).max(1e-12);
            let q = core::array::from_fn(|j| a[j] + s * (b[j] - a[j]));
            let qd = core::array::from_fn(|j| ds * (b[j] - a[j]));
            let qdd = core::array::from_fn(|j| dds * (b[j] - a[j]));
            return (q, qd, qdd);
        }
        let mut q = [0.0; DOF];
        let mut qd = [0.0; DOF];
        let mut qdd = [0.0; DOF];
        for j in 0..DOF {
            let c = &self.coeffs[j];
            let mut p = 1.0;
            for (k, ck) in c.iter().enumerate() {
                q[j] += ck * p;
                if k + 1 < c.len() {
                    qd[j] += (k + 1) as f64 * c[k + 1] * p;
                }
                if k + 2 < c.len() {
                    qdd[j] += ((k + 1) * (k + 2)) as f64 * c[k + 2] * p;
                }
                p *= tau;
            }
        }
        (q, qd, qdd)
    }
}

/// The trajectory interface's state.
struct Trajectory {
    /// Points still to read (`None`: streaming, unknown until STREAM_END).
    left: Option<i64>,
    /// Points consumed since the start.
    consumed: i64,
    segment: Option<Segment>,
    tau: f64,
    /// End state of the previous spline point (velocity, acceleration).
    spline_qd: [f64; DOF],
    spline_qdd: [f64; DOF],
    /// Since when a point has been awaited.
    waiting_since: Option<Instant>,
    moving: bool,
    first: bool,
}

/// What a period of trajectory execution gives.
enum TrajStep {
    /// Still running; the target position.
    Running([f64; DOF]),
    /// Finished with a result.
    Done(i32),
}

/// The state of the program's threads.
struct Machine<'a> {
    p: &'a ExternalControl,
    period: f64,
    control_mode: i32,
    read_timeout: f64,
    cmd_servo_q: [f64; DOF],
    cmd_servo_q_last: [f64; DOF],
    new_setpoint: bool,
    servo_started: bool,
    cmd_qd: [f64; DOF],
    v: [f64; DOF],
    x: [f64; DOF],
    target: [f64; DOF],
    ignoring: bool,
    traj: Option<Trajectory>,
    tool_contact: bool,
}

impl<'a> Machine<'a> {
    fn joints(&self, words: &[i32]) -> [f64; DOF] {
        core::array::from_fn(|j| f64::from(words[j]) / self.p.mult_jointstate)
    }

    fn within_ignore(&self, from: &[f64; DOF], to: &[f64; DOF], time: f64) -> bool {
        (0..DOF).all(|j| (to[j] - from[j]).abs() / time <= self.p.joint_ignore_speed)
    }
}

/// Runs URCL's program `p` until it ends.
pub fn run(p: &ExternalControl, shared: &Shared, program: Program) -> ProgramReport {
    let mut report = ProgramReport::new(Some(program));
    let connect_all = || -> Result<(TcpStream, TcpStream, TcpStream), String> {
        let t = connect(&p.host, p.trajectory_port).map_err(|e| {
            format!(
                "Trajectory socket ({}) connected: false ({e})",
                p.trajectory_port
            )
        })?;
        let c = connect(&p.host, p.script_command_port).map_err(|e| {
            format!(
                "Script command socket ({}) connected: false ({e})",
                p.script_command_port
            )
        })?;
        let r = connect(&p.host, p.reverse_port)
            .map_err(|e| format!("Reverse socket ({}) connected: false ({e})", p.reverse_port))?;
        Ok((t, c, r))
    };
    let (ts, cs, rs) = match connect_all() {
        Ok(s) => s,
        Err(e) => {
            report.end = ProgramEnd::ConnectFailed(format!(
                "{e}: check that the external control end at {} is running",
                p.host
            ));
            return report;
        }
    };
    if let Some(v) = p.tool_voltage {
        shared.robot().tool_voltage = v.round() as i32;
    }
    if p.tool_communication {
        shared.say(
            "urplan sim: tool communication is not simulated (set_tool_communication ignored)"
                .into(),
        );
    }
    let mut traj_sock = Words::new(ts, POINT_WORDS);
    let mut cmd_sock = Words::new(cs, COMMAND_WORDS);
    let mut rev = Words::new(rs, REVERSE_WORDS);
    shared.say("ExternalControl: External control active".into());
    let period = shared.robot().period;
    let x0 = shared.robot().q;
    let mut m = Machine {
        p,
        period,
        control_mode: mode::UNINITIALIZED,
        read_timeout: 0.0,
        cmd_servo_q: x0,
        cmd_servo_q_last: x0,
        new_setpoint: false,
        servo_started: false,
        cmd_qd: [0.0; DOF],
        v: [0.0; DOF],
        x: x0,
        target: x0,
        ignoring: false,
        traj: None,
        tool_contact: false,
    };
    let mut last_msg = Instant::now();
    let tick0 = Instant::now();
    let start_s = shared.robot().now_s();
    let (mut k, mut paused) = (0u64, 0u64);
    let lim = &UR3.limits;
    let end = 'run: loop {
        let deadline = tick0 + Duration::from_secs_f64(period * (k + paused + 1) as f64);
        let slider = match shared.control() {
            Control::Stop(why) => break ProgramEnd::Stopped(why.into()),
            Control::Pause => {
                paused += 1;
                last_msg += Duration::from_secs_f64(period);
                sleep_until(deadline);
                continue;
            }
            Control::Run => shared.robot().slider,
        };
        let work = Instant::now();
        // Script commands: one-shot, non-blocking.
        cmd_sock.fill();
        while let Some(c) = cmd_sock.next() {
            script_command(&c, &mut m, shared, &mut cmd_sock);
        }
        // Reverse interface: every message that has arrived, in order.
        rev.fill();
        let mut got = false;
        while let Some(w) = rev.next() {
            got = true;
            last_msg = Instant::now();
            m.read_timeout = f64::from(w[0]) / 1000.0;
            let new_mode = w[7];
            if new_mode != m.control_mode {
                if m.control_mode == mode::FORWARD
                    && let Some(t) = m.traj.take()
                    && t.left != Some(0)
                {
                    traj_sock.send_int(RESULT_CANCELED);
                }
                m.control_mode = new_mode;
                match new_mode {
                    mode::STOPPED => {
                        shared.say("ExternalControl: Stopping communication and control".into());
                        break 'run ProgramEnd::Stopped("stopped by the PC".into());
                    }
                    mode::SERVOJ => {
                        m.cmd_servo_q = m.x;
                        m.cmd_servo_q_last = m.x;
                        m.servo_started = false;
                    }
                    mode::SPEEDJ | mode::IDLE | mode::FORWARD => {}
                    other => {
                        break 'run ProgramEnd::Stopped(format!(
                            "control mode {other} ({}) is not simulated",
                            mode_name(other)
                        ));
                    }
                }
            }
            match m.control_mode {
                mode::SERVOJ => {
                    let q = m.joints(&w[1..7]);
                    let from = m.cmd_servo_q;
                    if m.within_ignore(&from, &q, period) || m.within_ignore(&m.x, &q, period) {
                        if m.ignoring {
                            shared.say("Received valid command. Resuming execution.".into());
                            m.ignoring = false;
                        }
                        m.cmd_servo_q_last = m.cmd_servo_q;
                        m.cmd_servo_q = q;
                        m.new_setpoint = true;
                        m.servo_started = true;
                        report.targets.push(core::array::from_fn(|j| w[1 + j]));
                    } else if !m.ignoring {
                        m.ignoring = true;
                        shared.say(format!(
                            "Velocity above {} rad/s required to reach the servoj target: ignoring commands until a valid command is received.",
                            p.joint_ignore_speed
                        ));
                    }
                }
                mode::SPEEDJ => m.cmd_qd = m.joints(&w[1..7]),
                mode::FORWARD => match w[1] {
                    1 | 2 => {
                        if let Some(t) = m.traj.take()
                            && t.left != Some(0)
                        {
                            traj_sock.send_int(RESULT_CANCELED);
                        }
                        let left = (w[1] == 1).then_some(i64::from(w[2]));
                        shared.say(format!(
                            "Executing trajectory. Number of points: {}",
                            left.map_or("streaming".into(), |n| n.to_string())
                        ));
                        m.traj = Some(Trajectory {
                            left,
                            consumed: 0,
                            segment: None,
                            tau: 0.0,
                            spline_qd: [0.0; DOF],
                            spline_qdd: [0.0; DOF],
                            waiting_since: None,
                            moving: false,
                            first: true,
                        });
                    }
                    3 => {
                        if let Some(t) = m.traj.as_mut()
                            && t.left.is_none()
                        {
                            t.left = Some(i64::from(w[2]) - t.consumed);
                        }
                    }
                    -1 => {
                        shared.say("cancel received".into());
                        if m.traj.take().is_some() {
                            traj_sock.send_int(RESULT_CANCELED);
                        }
                    }
                    _ => {}
                },
                _ => {}
            }
        }
        if !got
            && (rev.eof
                || (m.read_timeout > 0.0 && last_msg.elapsed().as_secs_f64() > m.read_timeout))
        {
            report.silence_s = last_msg.elapsed().as_secs_f64();
            shared.say(
                "Socket timed out waiting for command on reverse_socket. The script will exit now."
                    .into(),
            );
            break ProgramEnd::Stopped(
                "no command on the reverse socket within the read timeout".into(),
            );
        }
        // One control period of motion, in time scaled by the speed slider.
        let dt = period * slider;
        let old = m.x;
        match m.control_mode {
            mode::SERVOJ if m.servo_started => {
                if !m.new_setpoint {
                    // The servo thread extrapolates with the target speeds.
                    let last = m.cmd_servo_q_last;
                    m.cmd_servo_q_last = m.cmd_servo_q;
                    for (c, l) in m.cmd_servo_q.iter_mut().zip(last) {
                        *c += (*c - l) * slider;
                    }
                }
                m.new_setpoint = false;
                m.target = m.cmd_servo_q;
                let alpha = servoj_alpha(dt, p.lookahead, p.gain);
                for j in 0..DOF {
                    m.x[j] += alpha * (m.target[j] - m.x[j]);
                    report.max_model_error =
                        report.max_model_error.max((m.target[j] - m.x[j]).abs());
                }
            }
            mode::SPEEDJ => {
                for j in 0..DOF {
                    let dv = (m.cmd_qd[j] * slider - m.v[j]).clamp(
                        -p.speedj_acceleration * period,
                        p.speedj_acceleration * period,
                    );
                    m.v[j] += dv;
                    m.x[j] += m.v[j] * period;
                }
                m.target = m.x;
            }
            mode::FORWARD => {
                if let Some(mut t) = m.traj.take() {
                    match trajectory_step(&mut t, &mut m, &mut traj_sock, shared, dt) {
                        TrajStep::Running(q) => {
                            m.target = q;
                            m.x = q;
                            m.traj = Some(t);
                        }
                        TrajStep::Done(result) => {
                            traj_sock.send_int(result);
                            shared.say(format!(
                                "Trajectory finished with result {}",
                                ["SUCCESS", "CANCELED", "FAILURE"][result as usize]
                            ));
                        }
                    }
                }
            }
            _ => {
                // IDLE, or servoj before its first setpoint: stopj decelerates a moving arm.
                for j in 0..DOF {
                    let dv = (-m.v[j]).clamp(
                        -p.stopj_acceleration * period,
                        p.stopj_acceleration * period,
                    );
                    m.v[j] += dv;
                    m.x[j] += m.v[j] * period;
                }
                m.target = m.x;
            }
        }
        if m.control_mode != mode::SPEEDJ && m.control_mode != mode::IDLE {
            m.v = core::array::from_fn(|j| (m.x[j] - old[j]) / period);
        }
        for (j, &was) in old.iter().enumerate() {
            let [lo, hi] = lim.position[j].map(f64::from);
            if m.target[j] < lo || m.target[j] > hi {
                shared.robot().protective_stop();
                break 'run ProgramEnd::ProtectiveStop(format!(
                    "joint {} beyond its position limit",
                    j + 1
                ));
            }
            if ((m.x[j] - was) / period).abs() > f64::from(lim.velocity[j]) * (1.0 + 1e-9) + 1e-9 {
                shared.robot().protective_stop();
                break 'run ProgramEnd::ProtectiveStop(format!(
                    "joint {} beyond its speed limit",
                    j + 1
                ));
            }
        }
        k += 1;
        report.periods = k;
        {
            let mut r = shared.robot();
            r.step(m.x, m.target, period);
            r.execution_ms = work.elapsed().as_secs_f64() * 1000.0;
        }
        shared.log_period(start_s + period * (k + paused) as f64, &m.x);
        sleep_until(deadline);
    };
    if report.silence_s == 0.0 {
        report.silence_s = last_msg.elapsed().as_secs_f64();
    }
    report.end = end;
    report
}

/// One period of the trajectory thread.
fn trajectory_step(
    t: &mut Trajectory,
    m: &mut Machine<'_>,
    sock: &mut Words,
    shared: &Shared,
    dt: f64,
) -> TrajStep {
    t.tau += dt;
    loop {
        if let Some(seg) = &t.segment {
            if t.tau < seg.duration {
                return TrajStep::Running(seg.eval(t.tau).0);
            }
            let (q, qd, qdd) = seg.eval(seg.duration);
            t.tau -= seg.duration;
            let last = seg.last;
            m.x = q;
            t.spline_qd = qd;
            t.spline_qdd = qdd;
            t.segment = None;
            if last || t.left == Some(0) {
                return TrajStep::Done(RESULT_SUCCESS);
            }
        }
        if t.left == Some(0) {
            return TrajStep::Done(RESULT_SUCCESS);
        }
        sock.fill();
        let Some(w) = sock.next() else {
            let since = *t.waiting_since.get_or_insert_with(Instant::now);
            let timeout = if t.moving {
                m.period.max(0.002) * 2.0
            } else {
                0.5
            };
            if sock.eof || since.elapsed().as_secs_f64() > timeout {
                shared.say("Receiving trajectory point failed!".into());
                return TrajStep::Done(RESULT_FAILURE);
            }
            t.tau = 0.0;
            return TrajStep::Running(m.x);
        };
        t.waiting_since = None;
        t.consumed += 1;
        if let Some(n) = t.left.as_mut() {
            *n -= 1;
        }
        let is_last = t.left == Some(0);
        let first = std::mem::replace(&mut t.first, false);
        let j = |i: usize| f64::from(w[i]) / m.p.mult_jointstate;
        let q: [f64; DOF] = core::array::from_fn(j);
        let time = f64::from(w[18]) / m.p.mult_time;
        let start = m.x;
        match w[20] {
            0 => {
                // movej: over its time, or the trapezoid time of its speed and acceleration.
                let (v, a) = (j(12), j(13));
                let duration = if time > 0.0 {
                    time
                } else if v > 0.0 && a > 0.0 {
                    (0..DOF)
                        .map(|i| {
                            let d = (q[i] - start[i]).abs();
                            if d >= v * v / a {
                                d / v + v / a
                            } else {
                                2.0 * (d / a).sqrt()
                            }
                        })
                        .fold(0.0, f64::max)
                } else {
                    shared.say(
                        "urplan sim: a movej point with neither time nor speed and acceleration"
                            .into(),
                    );
                    return TrajStep::Done(RESULT_FAILURE);
                };
                t.spline_qd = [0.0; DOF];
                t.spline_qdd = [0.0; DOF];
                t.moving = false;
                t.segment = Some(Segment {
                    coeffs: [[0.0; 6]; DOF],
                    duration,
                    movej: Some((start, q)),
                    last: is_last,
                });
            }
            51 => {
                let qd1: [f64; DOF] = core::array::from_fn(|i| j(6 + i));
                let qdd1: [f64; DOF] = core::array::from_fn(|i| j(12 + i));
                if time <= 0.0 {
                    let near = (0..DOF)
                        .map(|i| (q[i] - start[i]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                        < 0.01;
                    if first && time == 0.0 && near {
                        shared.say("Ignoring first point with time 0".into());
                        continue;
                    }
                    shared.say("Spline time shouldn't be zero as it would require infinite velocity to reach the target. Canceling motion.".into());
                    return TrajStep::Done(RESULT_CANCELED);
                }
                if !m.within_ignore(&start, &q, time) {
                    return TrajStep::Done(RESULT_CANCELED);
                }
                let (qd0, qdd0) = (t.spline_qd, t.spline_qdd);
                let coeffs = match w[19] {
                    1 => core::array::from_fn(|i| {
                        let (q0, q1, v0, v1) = (start[i], q[i], qd0[i], qd1[i]);
                        let c2 =
                            (-3.0 * q0 + 3.0 * q1 - 2.0 * v0 * time - v1 * time) / time.powi(2);
                        let c3 = (2.0 * q0 - 2.0 * q1 + v0 * time + v1 * time) / time.powi(3);
                        [q0, v0, c2, c3, 0.0, 0.0]
                    }),
                    2 => core::array::from_fn(|i| {
                        let (q0, q1, v0, v1, a0, a1) =
                            (start[i], q[i], qd0[i], qd1[i], qdd0[i], qdd1[i]);
                        let t2 = time * time;
                        let c3 = (-20.0 * q0 + 20.0 * q1 - 3.0 * a0 * t2 + a1 * t2
                            - 12.0 * v0 * time
                            - 8.0 * v1 * time)
                            / (2.0 * time.powi(3));
                        let c4 = (30.0 * q0 - 30.0 * q1 + 3.0 * a0 * t2 - 2.0 * a1 * t2
                            + 16.0 * v0 * time
                            + 14.0 * v1 * time)
                            / (2.0 * time.powi(4));
                        let c5 = (-12.0 * q0 + 12.0 * q1 - a0 * t2 + a1 * t2
                            - 6.0 * v0 * time
                            - 6.0 * v1 * time)
                            / (2.0 * time.powi(5));
                        [q0, v0, 0.5 * a0, c3, c4, c5]
                    }),
                    other => {
                        shared.say(format!("Unknown spline type given: {other}"));
                        return TrajStep::Done(RESULT_FAILURE);
                    }
                };
                t.moving = !is_last;
                t.segment = Some(Segment {
                    coeffs,
                    duration: time,
                    movej: None,
                    last: is_last,
                });
            }
            other => {
                shared.say(format!(
                    "urplan sim: trajectory point type {other} is not simulated: the sim runs joint-space points (movej 0, spline 51)"
                ));
                return TrajStep::Done(RESULT_FAILURE);
            }
        }
    }
}

/// One script command (28 words; word 0 the command).
fn script_command(c: &[i32], m: &mut Machine<'_>, shared: &Shared, sock: &mut Words) {
    let f = |i: usize| f64::from(c[i]) / m.p.mult_jointstate;
    let v3 = |i: usize| [f(i), f(i + 1), f(i + 2)];
    let v6 = |i: usize| core::array::from_fn(|k| f(i + k));
    match c[0] {
        0 | 7 | 11 => {} // zero_ftsensor, friction compensation, friction scales: nothing to model
        1 => {
            let mut r = shared.robot();
            r.payload = f(1);
            r.payload_cog = v3(2);
        }
        2 => shared.robot().tool_voltage = f(1).round() as i32,
        3 => shared.say(
            "urplan sim: force mode is not simulated; the arm stays in position control".into(),
        ),
        4 => {}
        5 => {
            m.tool_contact = true;
            shared.say(
                "urplan sim: tool contact is not simulated: no contact will be detected".into(),
            );
        }
        6 => {
            if m.tool_contact {
                // No contact was detected: the program answers "canceled".
                sock.send_int(1);
            }
            m.tool_contact = false;
        }
        8 => shared.robot().ft_from_rtde = c[1] != 0,
        9 => shared.robot().gravity = v3(1),
        10 => shared.robot().tcp_offset = v6(1),
        12 => {
            let mut r = shared.robot();
            r.payload = f(1);
            r.payload_cog = v3(2);
            r.payload_inertia = v6(5);
        }
        other => shared.say(format!("urplan sim: script command {other} is not known")),
    }
}
