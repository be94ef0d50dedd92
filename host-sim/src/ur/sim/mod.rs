//! `urplan ur sim`: a simulated UR controller over real TCP, for UR's own
//! client software as well as urplan's. Each file is one interface, in the
//! order a client meets them:
//!
//! - [`dashboard`] (29999): power, brakes, load/play/pause/stop, the mode
//!   queries, in UR's wording;
//! - [`primary`] (30001) and secondary (30002): the version message and the
//!   robot-state packages on connect, then URScript text in;
//! - [`script`]: what a text is (urplan's program, URCL's external control,
//!   a setup program), recognised by meaning;
//! - [`reverse`]: urplan's program run natively (the reverse interface, servoj);
//! - [`external_control`]: URCL's program run natively (reverse,
//!   trajectory-point and script-command interfaces);
//! - [`rtde`] (30004): the RTDE guide's whole output catalogue from
//!   [`robot`]'s state, input recipes with their effects, several clients;
//! - [`robot`]: the robot's state, its modes, I/O, and every output value.
//!
//! The tracking model of `servoj(q, t = T, lookahead_time = L, gain = G)` is
//! a first-order low-pass per joint, `x ← x + α·(q − x)` every period,
//! `α = 1 − exp(−s·T/τ)`, `τ = L·2000/G`, with `s` the speed slider (time
//! runs at `s`). At URCL's gain 2000 the lag is `L`, as UR says to expect.
//! It is a model, not UR's controller: no dynamics, stops halt in place.
//! `--log FILE`: one CSV row `t,q1..q6` per executed control period.
//! `driver/UR.md` §6 lists what is implemented, modelled and not.

use std::fs::File;
use std::io::{self, BufWriter, ErrorKind, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};
use urplan_driver::msg::DOF;
use urplan_driver::ur::rtde::{
    ROBOT_MODE_POWER_OFF, ROBOT_MODE_RUNNING, RUNTIME_PAUSED, RUNTIME_PLAYING, RUNTIME_STOPPED,
    SAFETY_MODE_NORMAL,
};

pub mod dashboard;
pub mod external_control;
pub mod faults;
pub mod primary;
pub mod reverse;
pub mod robot;
pub mod rtde;
pub mod script;

use faults::{Arrivals, Faults};
use robot::Robot;
use script::{Program, SetupCall};

/// Where a dashboard program's URScript comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramSource {
    /// The text of this file.
    File(PathBuf),
    /// UR's External Control URCap: `request_program\n` to URCL's script
    /// sender at this address, the reply is the program.
    ExternalControl(String),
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
    /// Primary port (0: ephemeral).
    pub primary_port: u16,
    /// Dashboard port (0: ephemeral).
    pub dashboard_port: u16,
    /// Joints at power-on, radians.
    pub start_q: [f64; DOF],
    /// Start powered off (POWER_OFF) rather than running.
    pub power_off: bool,
    /// Programs on the primary/secondary interfaces are accepted (remote control).
    pub remote_control: bool,
    /// Dashboard programs by file name (`"external_control.urp"`).
    pub programs: Vec<(String, ProgramSource)>,
    /// CSV log of executed periods.
    pub log: Option<PathBuf>,
    /// Injected faults (test hooks, [`faults`]).
    pub faults: Faults,
}

impl SimConfig {
    /// A running robot at `start_q` on 127.0.0.1 with ephemeral ports and no log.
    pub fn local(rate: u32, start_q: [f64; DOF]) -> Self {
        Self {
            rate,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            rtde_port: 0,
            secondary_port: 0,
            primary_port: 0,
            dashboard_port: 0,
            start_q,
            power_off: false,
            remote_control: true,
            programs: Vec::new(),
            log: None,
            faults: Faults::default(),
        }
    }

    /// The controller version this robot reports: (major, minor, bugfix, build).
    pub fn version(&self) -> [u32; 4] {
        // A CB3 runs Polyscope 3.x, an e-Series 5.x.
        if self.rate == 500 {
            [5, 11, 1, 108_318]
        } else {
            [3, 15, 7, 106_331]
        }
    }
}

/// How a program ended.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramEnd {
    /// It finished: `IDLE` for urplan's program, the last call of a setup program.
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
    /// What the program was (`None` when it was refused).
    pub program: Option<Program>,
    /// Every servoj target received, in order, µrad.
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

impl ProgramReport {
    fn new(program: Option<Program>) -> Self {
        Self {
            end: ProgramEnd::Completed,
            program,
            targets: Vec::new(),
            periods: 0,
            silence_s: 0.0,
            max_model_error: 0.0,
            targets_after_fault: 0,
            messages_after_stop: 0,
            arrivals: Arrivals::default(),
        }
    }
}

/// What the sim's threads share.
pub struct Shared {
    cfg: SimConfig,
    robot: Mutex<Robot>,
    messages: Mutex<Vec<String>>,
    programs: Mutex<Vec<ProgramReport>>,
    log: Mutex<Option<BufWriter<File>>>,
    running: AtomicBool,
    kill: AtomicBool,
    shutdown: AtomicBool,
    connections: AtomicU64,
    /// RTDE input fields and the connection that writes each.
    inputs_in_use: Mutex<Vec<(rtde::InputKey, u64)>>,
}

/// Locks a mutex; a panicked thread leaves plain data behind, keep using it.
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Shared {
    /// Queues a text message for every RTDE and primary client.
    pub fn say(&self, m: String) {
        lock(&self.messages).push(m);
    }

    /// The robot, its pending mode changes applied.
    pub fn robot(&self) -> MutexGuard<'_, Robot> {
        let mut r = lock(&self.robot);
        r.poll();
        r
    }

    /// The configuration.
    pub fn cfg(&self) -> &SimConfig {
        &self.cfg
    }

    /// The sim is shutting down.
    pub fn shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::SeqCst)
    }

    /// A number for a new connection.
    pub fn connection_id(&self) -> u64 {
        self.connections.fetch_add(1, Ordering::SeqCst)
    }

    /// Logs one executed period.
    fn log_period(&self, t: f64, q: &[f64; DOF]) {
        if let Some(w) = lock(&self.log).as_mut() {
            let _ = write!(w, "{t:.6}");
            for v in q {
                let _ = write!(w, ",{v:.9}");
            }
            let _ = writeln!(w);
        }
    }

    /// What a running program should do this period.
    fn control(&self) -> Control {
        if self.kill.load(Ordering::SeqCst) || self.shutting_down() {
            return Control::Stop("the program was stopped on the robot");
        }
        let r = self.robot();
        if r.robot_mode != ROBOT_MODE_RUNNING {
            return Control::Stop("the robot is no longer running (powered off)");
        }
        if r.runtime_state == RUNTIME_PAUSED {
            Control::Pause
        } else {
            Control::Run
        }
    }
}

/// What a program's period loop does next.
enum Control {
    Run,
    Pause,
    Stop(&'static str),
}

/// A running simulated robot. Dropping it does not stop it; call [`shutdown`](Self::shutdown).
pub struct SimHandle {
    /// Where RTDE listens.
    pub rtde_addr: SocketAddr,
    /// Where the secondary interface listens.
    pub secondary_addr: SocketAddr,
    /// Where the primary interface listens.
    pub primary_addr: SocketAddr,
    /// Where the dashboard server listens.
    pub dashboard_addr: SocketAddr,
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
    /// its connections close.
    pub fn stop_program(&self) {
        self.shared.kill.store(true, Ordering::SeqCst);
    }

    /// The joints now, radians.
    pub fn q(&self) -> [f64; DOF] {
        lock(&self.shared.robot).q
    }

    /// A copy of the robot's state now.
    pub fn robot(&self) -> Robot {
        self.shared.robot().clone()
    }

    /// The dashboard's `shutdown` (or [`shutdown`](Self::shutdown)) was given.
    pub fn shut_down(&self) -> bool {
        self.shared.shutting_down()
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

/// Starts a simulated robot: binds its four ports and serves them on threads.
pub fn start(cfg: SimConfig) -> io::Result<SimHandle> {
    if cfg.rate != 125 && cfg.rate != 500 {
        return Err(io::Error::new(
            ErrorKind::InvalidInput,
            format!("rate {} Hz: must be 125 or 500", cfg.rate),
        ));
    }
    let listen = |port: u16| -> io::Result<TcpListener> {
        let l = TcpListener::bind((cfg.bind, port))?;
        l.set_nonblocking(true)?;
        Ok(l)
    };
    let rtde_l = listen(cfg.rtde_port)?;
    let sec_l = listen(cfg.secondary_port)?;
    let pri_l = listen(cfg.primary_port)?;
    let dash_l = listen(cfg.dashboard_port)?;
    let log = match &cfg.log {
        Some(p) => {
            let mut w = BufWriter::new(File::create(p)?);
            writeln!(w, "t,q1,q2,q3,q4,q5,q6")?;
            Some(w)
        }
        None => None,
    };
    let mode = if cfg.power_off {
        ROBOT_MODE_POWER_OFF
    } else {
        ROBOT_MODE_RUNNING
    };
    let mut robot = Robot::new(cfg.rate, cfg.start_q, mode);
    robot.remote_control = cfg.remote_control;
    let shared = Arc::new(Shared {
        robot: Mutex::new(robot),
        cfg,
        messages: Mutex::new(Vec::new()),
        programs: Mutex::new(Vec::new()),
        log: Mutex::new(log),
        running: AtomicBool::new(false),
        kill: AtomicBool::new(false),
        shutdown: AtomicBool::new(false),
        connections: AtomicU64::new(1),
        inputs_in_use: Mutex::new(Vec::new()),
    });
    let rtde_addr = rtde_l.local_addr()?;
    let secondary_addr = sec_l.local_addr()?;
    let primary_addr = pri_l.local_addr()?;
    let dashboard_addr = dash_l.local_addr()?;
    let serve = |l: TcpListener, f: fn(TcpStream, Arc<Shared>)| {
        let sh = shared.clone();
        thread::spawn(move || accept_loop(l, sh, f))
    };
    let threads = vec![
        serve(rtde_l, rtde::serve),
        serve(sec_l, primary::serve_secondary),
        serve(pri_l, primary::serve_primary),
        serve(dash_l, dashboard::serve),
    ];
    Ok(SimHandle {
        rtde_addr,
        secondary_addr,
        primary_addr,
        dashboard_addr,
        shared,
        threads,
    })
}

fn accept_loop(l: TcpListener, shared: Arc<Shared>, serve: fn(TcpStream, Arc<Shared>)) {
    let mut workers = Vec::new();
    while !shared.shutting_down() {
        match l.accept() {
            Ok((s, _)) => {
                let _ = s.set_nonblocking(false);
                let sh = shared.clone();
                workers.push(thread::spawn(move || serve(s, sh)));
            }
            Err(_) => thread::sleep(Duration::from_millis(5)),
        }
        workers.retain(|w: &JoinHandle<()>| !w.is_finished());
    }
    for w in workers {
        let _ = w.join();
    }
}

/// Writes all of `b` to a non-blocking socket, waiting up to 1 s for room:
/// a client that does not read for a second is dropped, as the robot does.
pub fn write_all_nb(s: &mut TcpStream, mut b: &[u8]) -> bool {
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

/// Where a program text came from: programs from the interfaces need remote control.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// The primary or secondary interface.
    Interface,
    /// The dashboard's `play`.
    Dashboard,
}

/// Runs a URScript text the robot received, on its own thread: recognises
/// it, checks that the robot can run a program, runs it and reports.
pub fn launch(shared: &Arc<Shared>, text: String, origin: Origin) {
    let got = script::recognise(&text);
    for c in &got.commands {
        command(shared, *c);
    }
    let Some(program) = got.program else { return };
    let refuse = |why: String| refuse(shared, why);
    let program = match program {
        Ok(p) => p,
        Err(why) => return refuse(why),
    };
    {
        let r = shared.robot();
        if origin == Origin::Interface && !r.remote_control {
            return refuse(
                "the robot is in local control: enable remote control to run programs sent to it"
                    .into(),
            );
        }
        if r.safety_mode != SAFETY_MODE_NORMAL {
            return refuse("the robot is in a protective stop".into());
        }
        if r.robot_mode != ROBOT_MODE_RUNNING {
            return refuse(format!(
                "the robot is not running (robot mode {}): power it on and release the brakes",
                robot::robot_mode_name(r.robot_mode)
            ));
        }
    }
    if let Program::Urplan(p) = &program
        && p.rate() != Some(shared.cfg.rate)
    {
        return refuse(format!(
            "the program runs at {} Hz, this robot at {} Hz",
            p.rate().unwrap_or(0),
            shared.cfg.rate
        ));
    }
    if let Program::Setup(calls) = &program {
        let mut r = shared.robot();
        for c in calls {
            apply_setup(&mut r, c);
        }
        drop(r);
        lock(&shared.programs).push(ProgramReport::new(Some(program)));
        return;
    }
    if shared.running.swap(true, Ordering::SeqCst) {
        return refuse("a program is already running".into());
    }
    shared.kill.store(false, Ordering::SeqCst);
    shared.robot().runtime_state = RUNTIME_PLAYING;
    let sh = shared.clone();
    thread::spawn(move || {
        let report = match &program {
            Program::Urplan(p) => reverse::run(p, &sh, program.clone()),
            Program::ExternalControl(p) => external_control::run(p, &sh, program.clone()),
            Program::Setup(_) => ProgramReport::new(Some(program.clone())),
        };
        let said = match &report.end {
            ProgramEnd::Completed => format!("urplan sim: {} ended normally", program.describe()),
            ProgramEnd::Stopped(w)
            | ProgramEnd::ProtectiveStop(w)
            | ProgramEnd::ConnectFailed(w)
            | ProgramEnd::Refused(w) => format!("urplan sim: {} stopped: {w}", program.describe()),
        };
        let said = match (&program, &report.end) {
            // urplan's program's own text messages.
            (Program::Urplan(_), ProgramEnd::Completed) => "urplan: motion complete".to_string(),
            (
                Program::Urplan(_),
                ProgramEnd::Stopped(w)
                | ProgramEnd::ProtectiveStop(w)
                | ProgramEnd::ConnectFailed(w),
            ) => {
                format!("urplan: stopped: {w}")
            }
            _ => said,
        };
        sh.say(said);
        if let Some(w) = lock(&sh.log).as_mut() {
            let _ = w.flush();
        }
        {
            let mut r = sh.robot();
            r.settle();
            r.runtime_state = RUNTIME_STOPPED;
        }
        lock(&sh.programs).push(report);
        sh.running.store(false, Ordering::SeqCst);
    });
}

/// Stops the running program and waits (up to 2 s) until it has ended.
pub fn stop_running(shared: &Shared) {
    if shared.running.load(Ordering::SeqCst) {
        shared.kill.store(true, Ordering::SeqCst);
        let until = Instant::now() + Duration::from_secs(2);
        while shared.running.load(Ordering::SeqCst) && Instant::now() < until {
            thread::sleep(Duration::from_millis(2));
        }
    }
}

/// Applies one primary-interface command.
pub fn command(shared: &Shared, c: script::Command) {
    use script::Command::*;
    match c {
        PowerOn => shared.robot().power_on(),
        PowerOff => {
            stop_running(shared);
            shared.robot().power_off();
        }
        BrakeRelease => shared.robot().brake_release(),
        UnlockProtectiveStop => {
            if let Err(why) = shared.robot().unlock_protective_stop() {
                shared.say(format!("urplan sim: {why}"));
            }
        }
        StopProgram => stop_running(shared),
        PauseProgram => {
            let mut r = shared.robot();
            if r.runtime_state == RUNTIME_PLAYING {
                r.runtime_state = RUNTIME_PAUSED;
            }
        }
        ResumeProgram => {
            let mut r = shared.robot();
            if r.runtime_state == RUNTIME_PAUSED {
                r.runtime_state = RUNTIME_PLAYING;
            }
        }
    }
}

/// Refuses a program: a text message and a report saying why.
pub fn refuse(shared: &Shared, why: String) {
    shared.say(format!("urplan sim: refused the program: {why}"));
    let mut r = ProgramReport::new(None);
    r.end = ProgramEnd::Refused(why);
    lock(&shared.programs).push(r);
}

/// Applies one setup call to the robot.
pub fn apply_setup(r: &mut Robot, c: &SetupCall) {
    match *c {
        SetupCall::Payload { mass, cog } => {
            r.payload = mass;
            r.payload_cog = cog;
        }
        SetupCall::ToolVoltage(v) => r.tool_voltage = v.round() as i32,
        SetupCall::ZeroFtSensor => {}
        SetupCall::Tcp(p) => r.tcp_offset = p,
        SetupCall::Gravity(g) => r.gravity = g,
    }
}

/// The tracking model's gain per period: `α = 1 − exp(−T/τ)`, `τ = lookahead·2000/gain`.
pub fn servoj_alpha(period_s: f64, lookahead_s: f64, gain: f64) -> f64 {
    let tau = lookahead_s * 2000.0 / gain;
    1.0 - (-period_s / tau).exp()
}

/// The configurations the tracking model executes, one per period, from
/// `start` through `targets` (each held for one period) and `hold` more
/// periods on the last: what the simulator does with an undisturbed stream
/// at a full speed slider.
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
