//! `urplan ur sim`: a simulated UR robot over real TCP.
//!
//! - **RTDE** (protocol 2) on its RTDE port: version, controller version,
//!   output setup for the fields `driver::ur::rtde::Field` knows (others
//!   are `NOT_FOUND`), start/pause, data packages at the asked frequency
//!   (at most the robot's rate), text messages for every program event.
//! - **Secondary interface**: takes a URScript program as text; only
//!   urplan's own program (`ur script`, any parameters, no edits) is run,
//!   anything else is refused with a text message.
//! - **The program**: connects to the PC's reverse port and, once every
//!   control period, takes at most one message and executes it as the
//!   script does: `STOPPED` stops, `IDLE` ends, `SERVOJ` is checked
//!   against the UR3's joint position and speed limits (a violation is a
//!   protective stop naming the joint) and tracked; no message for the
//!   timeout the previous one gave (2 s for the first) is a controlled stop.
//! - **Tracking model** of `servoj(q, t = T, lookahead_time = L, gain = G)`:
//!   a first-order low-pass per joint, `x ← x + α·(q − x)` every period,
//!   `α = 1 − exp(−T/τ)`, `τ = L·2000/G`. At URCL's gain 2000 the lag
//!   is `L`, as UR says to expect; a lower gain is proportionally softer.
//!   This is a model, not UR's controller. Stops halt the model in place
//!   (no deceleration ramp).
//! - `--log FILE`: one CSV row `t,q1..q6` (controller seconds, radians)
//!   per executed control period.
//! - Test hooks (`super::sim_faults`): `--fault-close-reverse-after N`,
//!   `--fault-protective-stop-after N`, and one JSON line on stdout per
//!   program end with the wall-clock period error of the messages it took.

use clap::Args;
use serde_json::json;
use std::fs::File;
use std::io::{self, BufWriter, ErrorKind, Read, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};
use urplan_core::kinematics::UR3;
use urplan_driver::msg::DOF;
use urplan_driver::ur::rtde::{
    self, Field, MAX_FIELDS, MAX_PACKET, Origin, Packet, Recipe, RobotState, RtdeFramer, types_csv,
};
use urplan_driver::ur::{ControlMode, ReverseMsg};

use super::parse_rate;
use super::rtde_client::resolve;
use super::script::{self, FIRST_TIMEOUT_S, SPEED_SLACK_RAD, ScriptParams};
use super::sim_faults::{self, Arrivals, FaultAction, Faults, HaltEnd};
use crate::kin_cmd::parse_joints;
use crate::output::{CliResult, err};

/// Arguments of `urplan ur sim`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SimArgs {
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125", value_parser = parse_rate)]
    pub rate: u32,
    /// RTDE port (0: any free port; the ports are printed on stdout).
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// Secondary-interface port (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::SECONDARY_PORT)]
    pub secondary_port: u16,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Joint positions at power-on, radians (default: exp1's start).
    #[arg(long, num_args = 6, value_name = "Q")]
    pub start_q: Option<Vec<f64>>,
    /// Write every executed control period as CSV `t,q1..q6`.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Test hook: close the reverse socket after N targets (ends the program).
    #[arg(long, value_name = "N")]
    pub fault_close_reverse_after: Option<u64>,
    /// Test hook: a protective stop after N targets (RTDE safety_mode 3, the arm halts).
    #[arg(long, value_name = "N")]
    pub fault_protective_stop_after: Option<u64>,
}

/// How a simulated robot is set up.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// Controller rate, Hz (125 or 500).
    pub rate: u32,
    /// Address to listen on.
    pub bind: IpAddr,
    /// RTDE port (0: ephemeral).
    pub rtde_port: u16,
    /// Secondary port (0: ephemeral).
    pub secondary_port: u16,
    /// Joints at power-on, radians.
    pub start_q: [f64; DOF],
    /// CSV log of executed periods.
    pub log: Option<PathBuf>,
    /// Injected faults (test hooks, `super::sim_faults`).
    pub faults: Faults,
}

impl SimConfig {
    /// A robot at `start_q` on 127.0.0.1 with ephemeral ports and no log.
    pub fn local(rate: u32, start_q: [f64; DOF]) -> Self {
        Self {
            rate,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            rtde_port: 0,
            secondary_port: 0,
            start_q,
            log: None,
            faults: Faults::default(),
        }
    }
}

/// How a program ended.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramEnd {
    /// `IDLE` received: the motion is complete.
    Completed,
    /// A controlled stop (`STOPPED`, a read timeout, a bad message, stopped on the robot).
    Stopped(String),
    /// A protective stop: a joint limit, named.
    ProtectiveStop(String),
    /// The program was not run: why.
    Refused(String),
    /// The program could not connect to the PC.
    ConnectFailed(String),
}

/// One program's run.
#[derive(Clone, Debug)]
pub struct ProgramReport {
    /// How it ended.
    pub end: ProgramEnd,
    /// Its parameters (when it was urplan's program).
    pub params: Option<ScriptParams>,
    /// Every `SERVOJ` target received, in order, µrad.
    pub targets: Vec<[i32; DOF]>,
    /// Control periods executed.
    pub periods: u64,
    /// From the last message received to the stop, seconds.
    pub silence_s: f64,
    /// Largest `|x − target|` of any joint over the executed periods, radians.
    pub max_model_error: f64,
    /// `SERVOJ` targets that arrived after an injected protective stop.
    pub targets_after_fault: u64,
    /// Messages that arrived after the PC's `STOPPED` in an injected protective stop.
    pub messages_after_stop: u64,
    /// When the program took each `SERVOJ` message (wall clock).
    pub arrivals: Arrivals,
}

#[derive(Clone, Copy, Debug)]
struct Robot {
    q: [f64; DOF],
    qd: [f64; DOF],
    target: [f64; DOF],
    safety_mode: i32,
    runtime_state: u32,
}

struct Shared {
    cfg: SimConfig,
    t0: Instant,
    robot: Mutex<Robot>,
    messages: Mutex<Vec<String>>,
    programs: Mutex<Vec<ProgramReport>>,
    log: Mutex<Option<BufWriter<File>>>,
    running: AtomicBool,
    kill: AtomicBool,
    shutdown: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panicked thread leaves plain data behind; keep using it.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Shared {
    fn say(&self, m: String) {
        lock(&self.messages).push(m);
    }
    fn now_s(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }
}

/// A running simulated robot. Dropping it does not stop it; call [`shutdown`](Self::shutdown).
pub struct SimHandle {
    /// Where RTDE listens.
    pub rtde_addr: SocketAddr,
    /// Where the secondary interface listens.
    pub secondary_addr: SocketAddr,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
}

impl SimHandle {
    /// The programs that have ended, in order.
    pub fn programs(&self) -> Vec<ProgramReport> {
        lock(&self.shared.programs).clone()
    }

    /// Waits until `n` programs have ended, at most `timeout`.
    pub fn wait_programs(&self, n: usize, timeout: Duration) -> Option<Vec<ProgramReport>> {
        let end = Instant::now() + timeout;
        loop {
            let p = self.programs();
            if p.len() >= n {
                return Some(p);
            }
            if Instant::now() > end {
                return None;
            }
            thread::sleep(Duration::from_millis(5));
        }
    }

    /// A program is running.
    pub fn running(&self) -> bool {
        self.shared.running.load(Ordering::SeqCst)
    }

    /// The operator stops the running program on the robot: it ends and
    /// its reverse connection closes.
    pub fn stop_program(&self) {
        self.shared.kill.store(true, Ordering::SeqCst);
    }

    /// The joints now, radians.
    pub fn q(&self) -> [f64; DOF] {
        lock(&self.shared.robot).q
    }

    /// Stops every thread and waits for them.
    pub fn shutdown(self) {
        self.shared.shutdown.store(true, Ordering::SeqCst);
        self.shared.kill.store(true, Ordering::SeqCst);
        for t in self.threads {
            let _ = t.join();
        }
        if let Some(w) = lock(&self.shared.log).as_mut() {
            let _ = w.flush();
        }
    }
}

/// Starts a simulated robot: binds both ports and serves them on threads.
pub fn start(cfg: SimConfig) -> io::Result<SimHandle> {
    if cfg.rate != 125 && cfg.rate != 500 {
        return Err(io::Error::new(
            ErrorKind::InvalidInput,
            format!("rate {} Hz: must be 125 or 500", cfg.rate),
        ));
    }
    let rtde_l = TcpListener::bind((cfg.bind, cfg.rtde_port))?;
    let sec_l = TcpListener::bind((cfg.bind, cfg.secondary_port))?;
    rtde_l.set_nonblocking(true)?;
    sec_l.set_nonblocking(true)?;
    let log = match &cfg.log {
        Some(p) => {
            let mut w = BufWriter::new(File::create(p)?);
            writeln!(w, "t,q1,q2,q3,q4,q5,q6")?;
            Some(w)
        }
        None => None,
    };
    let shared = Arc::new(Shared {
        robot: Mutex::new(Robot {
            q: cfg.start_q,
            qd: [0.0; DOF],
            target: cfg.start_q,
            safety_mode: rtde::SAFETY_MODE_NORMAL,
            runtime_state: rtde::RUNTIME_STOPPED,
        }),
        cfg,
        t0: Instant::now(),
        messages: Mutex::new(Vec::new()),
        programs: Mutex::new(Vec::new()),
        log: Mutex::new(log),
        running: AtomicBool::new(false),
        kill: AtomicBool::new(false),
        shutdown: AtomicBool::new(false),
    });
    let rtde_addr = rtde_l.local_addr()?;
    let secondary_addr = sec_l.local_addr()?;
    let s1 = shared.clone();
    let s2 = shared.clone();
    let threads = vec![
        thread::spawn(move || accept_loop(rtde_l, s1, serve_rtde)),
        thread::spawn(move || accept_loop(sec_l, s2, serve_secondary)),
    ];
    Ok(SimHandle {
        rtde_addr,
        secondary_addr,
        shared,
        threads,
    })
}

fn accept_loop(l: TcpListener, shared: Arc<Shared>, serve: fn(TcpStream, Arc<Shared>)) {
    let mut workers = Vec::new();
    while !shared.shutdown.load(Ordering::SeqCst) {
        match l.accept() {
            Ok((s, _)) => {
                let _ = s.set_nonblocking(false);
                let sh = shared.clone();
                workers.push(thread::spawn(move || serve(s, sh)));
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => thread::sleep(Duration::from_millis(5)),
            Err(_) => thread::sleep(Duration::from_millis(5)),
        }
    }
    for w in workers {
        let _ = w.join();
    }
}

fn controller_version(rate: u32) -> Packet<'static> {
    // A CB3 runs Polyscope 3.x, an e-Series 5.x.
    let (major, minor) = if rate == 500 { (5, 11) } else { (3, 15) };
    Packet::ControllerVersion {
        major,
        minor,
        bugfix: 0,
        build: 0,
    }
}

fn serve_rtde(mut s: TcpStream, shared: Arc<Shared>) {
    let _ = s.set_nodelay(true);
    let _ = s.set_write_timeout(Some(Duration::from_secs(1)));
    let rate = shared.cfg.rate;
    let mut framer = Box::new(RtdeFramer::<MAX_PACKET>::new());
    let mut out = vec![0u8; MAX_PACKET];
    let mut recipe: Option<Recipe> = None;
    let mut streaming = false;
    let mut period = Duration::from_secs_f64(1.0 / f64::from(rate));
    let mut next = Instant::now();
    let mut said = lock(&shared.messages).len();
    let mut chunk = [0u8; 1024];
    // Non-blocking reads and a high-resolution sleep: a socket read timeout
    // (SO_RCVTIMEO) is rounded to the kernel's tick, too coarse for 2 ms.
    if s.set_nonblocking(true).is_err() {
        return;
    }
    while !shared.shutdown.load(Ordering::SeqCst) {
        let wait = if streaming {
            next.saturating_duration_since(Instant::now())
                .min(Duration::from_millis(1))
        } else {
            Duration::from_millis(1)
        };
        match s.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => {
                let mut rest = &chunk[..n];
                while !rest.is_empty() {
                    let took = framer.push(rest);
                    rest = &rest[took..];
                    loop {
                        let size = match framer.ready() {
                            Ok(Some(size)) => size,
                            Ok(None) => break,
                            Err(e) => {
                                send_text(&mut s, &format!("urplan sim: RTDE: {e}"));
                                return;
                            }
                        };
                        let reply = {
                            let p = match Packet::decode(&framer.packet()[..size], Origin::Client) {
                                Ok(p) => p,
                                Err(e) => {
                                    send_text(&mut s, &format!("urplan sim: RTDE: {e}"));
                                    return;
                                }
                            };
                            handle_rtde(
                                &p,
                                rate,
                                &mut recipe,
                                &mut streaming,
                                &mut period,
                                &mut out,
                            )
                        };
                        framer.consume(size);
                        match reply {
                            Some(n) if !write_all_nb(&mut s, &out[..n]) => return,
                            _ => {}
                        }
                        if streaming {
                            next = Instant::now();
                        }
                    }
                    if took == 0 {
                        break;
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => thread::sleep(wait),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => return,
        }
        let new: Vec<String> = lock(&shared.messages)[said..].to_vec();
        said += new.len();
        for m in new {
            send_text(&mut s, &m);
        }
        if let (true, Some(r)) = (streaming, &recipe)
            && Instant::now() >= next
        {
            let st = {
                let rb = lock(&shared.robot);
                RobotState {
                    timestamp: shared.now_s(),
                    actual_q: rb.q,
                    actual_qd: rb.qd,
                    target_q: rb.target,
                    robot_mode: rtde::ROBOT_MODE_RUNNING,
                    safety_mode: rb.safety_mode,
                    runtime_state: rb.runtime_state,
                    speed_scaling: 1.0,
                    ..RobotState::default()
                }
            };
            match st.encode(r, &mut out) {
                Ok(n) if write_all_nb(&mut s, &out[..n]) => {}
                _ => return,
            }
            next += period;
            if Instant::now() > next + Duration::from_secs(1) {
                next = Instant::now();
            }
        }
    }
}

/// The reply to one client packet, written into `out`; its size.
fn handle_rtde(
    p: &Packet<'_>,
    rate: u32,
    recipe: &mut Option<Recipe>,
    streaming: &mut bool,
    period: &mut Duration,
    out: &mut [u8],
) -> Option<usize> {
    let mut types = [0u8; 1024];
    let reply = match *p {
        Packet::RequestProtocolVersion { version } => Packet::ProtocolVersionReply {
            accepted: version == rtde::PROTOCOL_VERSION,
        },
        Packet::GetControllerVersion => controller_version(rate),
        Packet::SetupOutputs { frequency, names } => {
            let asked: Vec<Option<Field>> = names.split(',').map(Field::from_name).collect();
            let ok_freq = frequency >= 1.0 && frequency <= f64::from(rate);
            let t: Vec<_> = asked.iter().map(|f| f.map(Field::ty)).collect();
            let csv = types_csv(&t, &mut types).unwrap_or("");
            let all: Option<Vec<Field>> = asked.iter().copied().collect();
            let id = match all {
                Some(fs) if ok_freq && fs.len() <= MAX_FIELDS => {
                    *recipe = Some(Recipe {
                        id: 1,
                        fields: fs.into_iter().collect(),
                    });
                    *period = Duration::from_secs_f64(1.0 / frequency);
                    1
                }
                _ if ok_freq => 1,
                _ => 0,
            };
            let n = Packet::SetupOutputsReply {
                recipe: id,
                types: csv,
            }
            .encode(out)
            .ok();
            return n;
        }
        Packet::SetupInputs { names } => {
            let t: Vec<_> = names.split(',').map(|_| None).collect();
            let csv = types_csv(&t, &mut types).unwrap_or("");
            return Packet::SetupInputsReply {
                recipe: 0,
                types: csv,
            }
            .encode(out)
            .ok();
        }
        Packet::Start => {
            *streaming = recipe.is_some();
            Packet::StartReply {
                accepted: *streaming,
            }
        }
        Packet::Pause => {
            *streaming = false;
            Packet::PauseReply { accepted: true }
        }
        _ => return None,
    };
    reply.encode(out).ok()
}

/// Writes all of `b` to a non-blocking socket, waiting up to 1 s for room:
/// a client that does not read for a second is dropped, as the robot does.
fn write_all_nb(s: &mut TcpStream, mut b: &[u8]) -> bool {
    let give_up = Instant::now() + Duration::from_secs(1);
    while !b.is_empty() {
        match s.write(b) {
            Ok(0) => return false,
            Ok(n) => b = &b[n..],
            Err(e) if e.kind() == ErrorKind::WouldBlock && Instant::now() < give_up => {
                thread::sleep(Duration::from_micros(100));
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => return false,
        }
    }
    true
}

fn send_text(s: &mut TcpStream, m: &str) {
    let mut out = [0u8; 600];
    let msg: String = m.chars().take(200).collect();
    if let Ok(n) = (Packet::TextMessage {
        message: &msg,
        source: "urplan sim",
        level: 3,
    })
    .encode(&mut out)
    {
        let _ = write_all_nb(s, &out[..n]);
    }
}

fn serve_secondary(mut s: TcpStream, shared: Arc<Shared>) {
    let _ = s.set_read_timeout(Some(Duration::from_millis(300)));
    let mut text = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        match s.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => {
                text.extend_from_slice(&chunk[..n]);
                if text.len() > 1 << 20 {
                    break;
                }
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            // A sender that keeps the connection open: a pause ends the program text.
            Err(_) => break,
        }
    }
    let refuse = |why: String| {
        shared.say(format!("urplan sim: refused the program: {why}"));
        lock(&shared.programs).push(ProgramReport {
            end: ProgramEnd::Refused(why),
            params: None,
            targets: Vec::new(),
            periods: 0,
            silence_s: 0.0,
            max_model_error: 0.0,
            targets_after_fault: 0,
            messages_after_stop: 0,
            arrivals: Arrivals::default(),
        });
    };
    let text = match String::from_utf8(text) {
        Ok(t) => t,
        Err(e) => {
            return refuse(format!(
                "not UTF-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ));
        }
    };
    let params = match script::parse(&text) {
        Ok(p) => p,
        Err(why) => return refuse(why),
    };
    if params.rate != shared.cfg.rate {
        return refuse(format!(
            "the program runs at {} Hz, this robot at {} Hz",
            params.rate, shared.cfg.rate
        ));
    }
    if lock(&shared.robot).safety_mode != rtde::SAFETY_MODE_NORMAL {
        return refuse("the robot is in a protective stop".into());
    }
    if shared.running.swap(true, Ordering::SeqCst) {
        return refuse("a program is already running".into());
    }
    shared.kill.store(false, Ordering::SeqCst);
    let report = execute(&params, &shared);
    let said = match &report.end {
        ProgramEnd::Completed => "urplan: motion complete".to_string(),
        ProgramEnd::Stopped(w) | ProgramEnd::ProtectiveStop(w) | ProgramEnd::ConnectFailed(w) => {
            format!("urplan: stopped: {w}")
        }
        ProgramEnd::Refused(w) => format!("urplan sim: refused the program: {w}"),
    };
    shared.say(said);
    if let Some(w) = lock(&shared.log).as_mut() {
        let _ = w.flush();
    }
    lock(&shared.programs).push(report);
    shared.running.store(false, Ordering::SeqCst);
}

/// The tracking model's gain per period: `α = 1 − exp(−T/τ)`, `τ = lookahead·2000/gain`.
pub fn servoj_alpha(period_s: f64, lookahead_s: f64, gain: f64) -> f64 {
    let tau = lookahead_s * 2000.0 / gain;
    1.0 - (-period_s / tau).exp()
}

/// The configurations the tracking model executes, one per period, from
/// `start` through `targets` (each held for one period) and `hold` more
/// periods on the last: what the simulator does with an undisturbed stream.
pub fn predict(
    start: [f64; DOF],
    targets: &[[f32; DOF]],
    hold: usize,
    alpha: f64,
) -> Vec<[f64; DOF]> {
    let mut x = start;
    let last = targets.last().copied();
    targets
        .iter()
        .copied()
        .chain(last.into_iter().cycle().take(hold))
        .map(|q| {
            for j in 0..DOF {
                x[j] += alpha * (f64::from(q[j]) - x[j]);
            }
            x
        })
        .collect()
}

/// Runs urplan's program with `params` until it ends.
fn execute(params: &ScriptParams, shared: &Shared) -> ProgramReport {
    let mut report = ProgramReport {
        end: ProgramEnd::Completed,
        params: Some(params.clone()),
        targets: Vec::new(),
        periods: 0,
        silence_s: 0.0,
        max_model_error: 0.0,
        targets_after_fault: 0,
        messages_after_stop: 0,
        arrivals: Arrivals::default(),
    };
    let conn = resolve(&params.host, params.port).and_then(|a| {
        TcpStream::connect_timeout(&a, Duration::from_secs(2)).map_err(|e| e.to_string())
    });
    let mut s = match conn {
        Ok(s) => s,
        Err(e) => {
            report.end = ProgramEnd::ConnectFailed(format!(
                "cannot connect to the PC at {}:{}: {e}",
                params.host, params.port
            ));
            return report;
        }
    };
    let _ = s.set_nodelay(true);
    if let Err(e) = s.set_nonblocking(true) {
        report.end = ProgramEnd::ConnectFailed(format!("reverse socket: {e}"));
        return report;
    }
    lock(&shared.robot).runtime_state = rtde::RUNTIME_PLAYING;
    let t = params.period();
    let alpha = servoj_alpha(t, params.lookahead, params.gain);
    let lim = &UR3.limits;
    let (mut x, mut prev) = {
        let r = lock(&shared.robot);
        (r.q, r.q)
    };
    let mut target = x;
    let mut timeout = FIRST_TIMEOUT_S;
    let mut last_msg = Instant::now();
    let mut buf = [0u8; 32];
    let mut have = 0usize;
    let mut eof = false;
    let tick0 = Instant::now();
    let start_s = shared.now_s();
    let mut k: u64 = 0;
    let end = loop {
        let deadline = tick0 + Duration::from_secs_f64(t * (k + 1) as f64);
        if shared.kill.load(Ordering::SeqCst) {
            break ProgramEnd::Stopped("the program was stopped on the robot".into());
        }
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
                    let q = m.joints();
                    let mut bad = None;
                    for j in 0..DOF {
                        let [lo, hi] = lim.position[j].map(f64::from);
                        if q[j] < lo || q[j] > hi {
                            bad = Some(format!("joint {} beyond its position limit", j + 1));
                            break;
                        }
                        if (q[j] - prev[j]).abs() > f64::from(lim.velocity[j]) * t + SPEED_SLACK_RAD
                        {
                            bad = Some(format!("joint {} beyond its speed limit", j + 1));
                            break;
                        }
                    }
                    if let Some(why) = bad {
                        lock(&shared.robot).safety_mode = rtde::SAFETY_MODE_PROTECTIVE_STOP;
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
        let old = x;
        for j in 0..DOF {
            x[j] += alpha * (target[j] - x[j]);
            report.max_model_error = report.max_model_error.max((target[j] - x[j]).abs());
        }
        k += 1;
        report.periods = k;
        {
            let mut r = lock(&shared.robot);
            r.q = x;
            r.qd = core::array::from_fn(|j| (x[j] - old[j]) / t);
            r.target = target;
        }
        if let Some(w) = lock(&shared.log).as_mut() {
            let _ = write!(w, "{:.6}", start_s + t * k as f64);
            for v in &x {
                let _ = write!(w, ",{v:.9}");
            }
            let _ = writeln!(w);
        }
        match shared.cfg.faults.after_target(report.targets.len() as u64) {
            FaultAction::None => {}
            FaultAction::CloseReverse => {
                break ProgramEnd::Stopped(format!(
                    "fault injection: closed the reverse socket after {} targets",
                    report.targets.len()
                ));
            }
            FaultAction::ProtectiveStop => {
                lock(&shared.robot).safety_mode = rtde::SAFETY_MODE_PROTECTIVE_STOP;
                let (how, after, after_stop) =
                    sim_faults::halted(&mut s, Duration::from_secs_f64(timeout));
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
        let now = Instant::now();
        if now < deadline {
            thread::sleep(deadline - now);
        }
    };
    if report.silence_s == 0.0 {
        report.silence_s = last_msg.elapsed().as_secs_f64();
    }
    let mut r = lock(&shared.robot);
    r.qd = [0.0; DOF];
    r.runtime_state = rtde::RUNTIME_STOPPED;
    report.end = end;
    report
}

/// Runs `urplan ur sim` until it is killed.
pub fn sim(a: SimArgs) -> CliResult {
    let start_q = match &a.start_q {
        Some(v) => parse_joints("--start-q", v, false)?,
        None => urplan_core::scenes::EXP1.start_q,
    };
    UR3.limits
        .check(&start_q)
        .map_err(|e| err(format!("--start-q: {e}")))?;
    let cfg = SimConfig {
        rate: a.rate,
        bind: a.bind,
        rtde_port: a.rtde_port,
        secondary_port: a.secondary_port,
        start_q: start_q.map(f64::from),
        log: a.log.clone(),
        faults: Faults {
            close_reverse_after: a.fault_close_reverse_after,
            protective_stop_after: a.fault_protective_stop_after,
        },
    };
    let h = start(cfg).map_err(|e| err(format!("ur sim: {e}")))?;
    println!(
        "{}",
        json!({
            "rtde_port": h.rtde_addr.port(),
            "secondary_port": h.secondary_addr.port(),
            "rate_hz": a.rate,
        })
    );
    let _ = io::stdout().flush();
    let mut seen = 0;
    loop {
        thread::sleep(Duration::from_millis(20));
        let p = h.programs();
        for r in &p[seen..] {
            eprintln!(
                "ur sim: program ended: {:?} after {} periods ({} targets, largest tracking error {:.6} rad)",
                r.end,
                r.periods,
                r.targets.len(),
                r.max_model_error
            );
            sim_faults::print_program_end(r, a.rate);
        }
        seen = p.len();
    }
}
