//! The Ethernet application: the board drives a UR controller (or `urplan ur
//! sim`) over TCP with no PC in the loop.
//!
//! 1. Bring up the LAN9118 ([`crate::lan9118`]) and smoltcp (static socket
//!    buffers, no allocator): this board at `ip`/24 behind `gateway`.
//! 2. RTDE to the robot: protocol 2, the controller version, an output recipe
//!    of [`RTDE_FIELDS`] at the controller's rate, start; read `actual_q`.
//! 3. Plan from it with [`workload::plan`] (exp1 compiled in; the UART
//!    application's planning function) and time the path at the rate
//!    ([`workload::trajectory`]).
//! 4. Listen on the reverse port, then send urplan's URScript program
//!    (`urplan_driver::ur::script`, the text `urplan ur script` prints) to the
//!    secondary port, dialing `program_host:program_port` (what the robot
//!    must dial to reach the reverse port: behind QEMU's user network, the
//!    host side of the port forward).
//! 5. Accept the program's connection and stream with the driver's
//!    [`ServoStreamer`]: each message at its due time, `t₀ + k·T`, from the
//!    board's own timer ([`crate::alarm`]); a message that left late delays
//!    the rest by as much (`ServoStreamer::slip_to`: the robot takes one
//!    message a period, so a burst would only queue up there); the last
//!    target held for [`HOLD_S`], then `IDLE`.
//! 6. Stop safely: RTDE reporting a protective stop (or any safety mode but
//!    NORMAL), or a target the streamer refuses, or a message that would
//!    leave later than `overrun_us` after its due time (the board could not
//!    keep its period) ends the stream with `STOPPED`; the program closing
//!    its connection ends it with nothing more sent. Nothing is sent after a
//!    stop but that one `STOPPED`.
//!
//! Time is SysTick's count of the 25 MHz clock ([`InsnCounter`], as ns): in
//! QEMU without `-icount` that is the host's clock, the one the simulator
//! paces its control periods by (see `docs/firmware-ethernet.md`).

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use smoltcp::iface::{Config, Interface, SocketHandle, SocketSet, SocketStorage};
use smoltcp::socket::tcp::{self, State};
use smoltcp::time::Instant;
use smoltcp::wire::{EthernetAddress, HardwareAddress, IpAddress, IpCidr, Ipv4Address};
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::traj::{PERIOD_CB3, PERIOD_E_SERIES};
use urplan_driver::msg::{DOF, MicroRad, WireLimits, rad_to_urad};
use urplan_driver::ur::rtde::{
    self, Field, Origin, PROTOCOL_VERSION, Packet, Recipe, RobotState, RtdeError, RtdeFramer,
    names_csv,
};
use urplan_driver::ur::script::{self, ScriptError, ScriptLimits, ScriptParams};
use urplan_driver::ur::{
    ControlMode, Emit, ReverseMsg, ServoStreamer, StreamError, StreamerConfig, StreamerError,
};

use crate::alarm;
use crate::cmdline::EthConfig;
use crate::lan9118::{self, Lan9118};
use crate::measure::InsnCounter;
use crate::workload::{self, Failure, Report};

/// The RTDE outputs the board subscribes to, in this order.
pub const RTDE_FIELDS: [Field; 5] = [
    Field::Timestamp,
    Field::ActualQ,
    Field::RobotMode,
    Field::SafetyMode,
    Field::RuntimeState,
];
/// Seconds the last target is held before `IDLE` (`urplan ur run`'s `HOLD_S`).
pub const HOLD_S: f64 = 0.5;
/// servoj lookahead_time and gain of the program (`urplan ur run`'s defaults).
const LOOKAHEAD_S: f64 = 0.03;
const GAIN: f64 = 2000.0;

/// Bytes of each socket's buffers.
const RTDE_RX: usize = 2048;
const RTDE_TX: usize = 256;
const SECONDARY_RX: usize = 64;
const SECONDARY_TX: usize = 1024;
const REVERSE_RX: usize = 64;
const REVERSE_TX: usize = 512;
/// Bytes of the RTDE reassembly buffer: a state package of [`RTDE_FIELDS`] is
/// 4 + 8 + 48 + 3·4 = 72 bytes, the simulator's text messages at most about 460.
const RTDE_FRAME: usize = 1024;

/// How long each step may take, µs.
const CONNECT_US: u64 = 5_000_000;
const ACCEPT_US: u64 = 10_000_000;
const PROGRAM_END_US: u64 = 3_000_000;
/// RTDE samples read after the program ended, for the final joints.
const FINAL_SAMPLES: u32 = 5;

/// Every socket's bytes, in `.bss`.
struct Buffers {
    rtde_rx: [u8; RTDE_RX],
    rtde_tx: [u8; RTDE_TX],
    secondary_rx: [u8; SECONDARY_RX],
    secondary_tx: [u8; SECONDARY_TX],
    reverse_rx: [u8; REVERSE_RX],
    reverse_tx: [u8; REVERSE_TX],
}

static mut BUFFERS: Buffers = Buffers {
    rtde_rx: [0; RTDE_RX],
    rtde_tx: [0; RTDE_TX],
    secondary_rx: [0; SECONDARY_RX],
    secondary_tx: [0; SECONDARY_TX],
    reverse_rx: [0; REVERSE_RX],
    reverse_tx: [0; REVERSE_TX],
};

// The rest is written at run time: their constant forms are not all-zero
// bytes and would sit in `.data`, costing their size in flash too.
static mut STORAGE: MaybeUninit<[SocketStorage<'static>; 3]> = MaybeUninit::uninit();
static mut NET: MaybeUninit<Option<Net>> = MaybeUninit::uninit();
static mut RTDE: MaybeUninit<RtdeClient> = MaybeUninit::uninit();

/// Bytes of the network state: the socket buffers, the stack's interface
/// and sockets, the driver's frame buffers and the RTDE client.
pub const NET_BYTES: usize = core::mem::size_of::<Buffers>()
    + core::mem::size_of::<[SocketStorage<'static>; 3]>()
    + core::mem::size_of::<Option<Net>>()
    + core::mem::size_of::<RtdeClient>();

/// What stopped the application before or instead of a stream.
#[derive(Debug)]
pub enum EthError {
    /// The Ethernet controller did not come up.
    Nic(lan9118::InitError),
    /// A step did not finish in time: which.
    Timeout(&'static str),
    /// A TCP connection closed or was refused: which.
    Closed(&'static str),
    /// RTDE: a bad packet, or a refused request.
    Rtde(RtdeError),
    /// RTDE: the robot refused protocol 2, or to start streaming.
    RtdeRefused(&'static str),
    /// The robot is not ready: its safety mode (1 is NORMAL).
    NotReady(i32),
    /// Planning or timing the path failed.
    Plan(Failure),
    /// The program could not be written.
    Script(ScriptError),
    /// The streamer refused its configuration.
    Streamer(StreamerError),
    /// The network state was taken already.
    Taken,
}

impl core::fmt::Display for EthError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EthError::Nic(e) => write!(f, "{e}"),
            EthError::Timeout(w) => write!(f, "timed out: {w}"),
            EthError::Closed(w) => write!(f, "connection closed: {w}"),
            // RtdeError's and StreamerError's Display hold integers only.
            EthError::Rtde(e) => write!(f, "RTDE: {e}"),
            EthError::RtdeRefused(w) => write!(f, "RTDE: the robot refused {w}"),
            EthError::NotReady(m) => write!(f, "the robot is not ready: safety_mode {m}"),
            EthError::Plan(e) => write!(f, "{e}"),
            EthError::Script(e) => write!(f, "URScript: {}", crate::describe::Script(*e)),
            EthError::Streamer(e) => write!(f, "streamer: {e}"),
            EthError::Taken => f.write_str("the network state was taken already"),
        }
    }
}

/// Why the stream ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamEnd {
    /// Every target and the hold were sent, then `IDLE`.
    Completed,
    /// RTDE reported this safety mode (3: protective stop): `STOPPED` sent.
    ProtectiveStop(i32),
    /// The robot's program closed its connection: nothing more sent.
    Disconnected,
    /// A message would have left this many µs after its due time: `STOPPED` sent.
    Overrun(u64),
    /// The streamer refused a target: `STOPPED` sent.
    Refused(StreamError),
    /// The reverse connection's send buffer is full (the robot stopped reading).
    BackedUp,
    /// RTDE failed or closed mid-stream: `STOPPED` sent.
    RtdeLost,
}

impl StreamEnd {
    /// A short name for the report.
    pub fn name(&self) -> &'static str {
        match self {
            StreamEnd::Completed => "completed",
            StreamEnd::ProtectiveStop(_) => "protective_stop",
            StreamEnd::Disconnected => "program_disconnected",
            StreamEnd::Overrun(_) => "period_overrun",
            StreamEnd::Refused(_) => "setpoint_refused",
            StreamEnd::BackedUp => "reverse_backed_up",
            StreamEnd::RtdeLost => "rtde_lost",
        }
    }
}

/// What the application did.
pub struct EthReport {
    /// Why it stopped before streaming, if it did.
    pub error: Option<EthError>,
    /// How the stream ended (when it started).
    pub end: Option<StreamEnd>,
    /// Whether `STOPPED` was sent.
    pub stopped_sent: bool,
    /// The robot's joints the plan started from (RTDE `actual_q`, as `f32`).
    pub start: Joints,
    /// The controller version RTDE gave.
    pub controller: [u32; 4],
    /// The trajectory's last setpoint (the goal), rad.
    pub goal: Joints,
    /// Setpoints in the trajectory.
    pub setpoints: u32,
    /// Targets of the trajectory sent (`servoj`, without the hold's repeats).
    pub targets_sent: u32,
    /// Messages sent: targets, holds, the final `IDLE` or `STOPPED`.
    pub messages_sent: u32,
    /// Largest |(t_k − t_{k−1}) − T| between consecutive messages, by this
    /// board's clock, ns.
    pub worst_period_error_ns: u64,
    /// Largest lateness of a message after its due time, ns.
    pub worst_lateness_ns: u64,
    /// Which message (0-based) was the latest.
    pub worst_lateness_index: u32,
    /// Messages that left more than half a period after their due time.
    pub late_messages: u32,
    /// ns of the clock spent in `workload::plan` (QEMU's wall time without icount).
    pub plan_ns: u64,
    /// ns spent timing the path.
    pub traj_ns: u64,
    /// RTDE data packages read, and the last one's joints (f64 bits).
    pub rtde_samples: u32,
    /// RTDE text messages read.
    pub rtde_texts: u32,
    /// The last RTDE state.
    pub last_state: RobotState,
    /// Whether the program's connection closed after the stream.
    pub program_ended: bool,
    /// The driver's counters.
    pub nic: lan9118::Counters,
}

/// The RTDE client: the reassembly buffer, the recipe, the latest state.
struct RtdeClient {
    framer: RtdeFramer<RTDE_FRAME>,
    recipe: Option<Recipe>,
    state: RobotState,
    samples: u32,
    texts: u32,
    reply: Option<Reply>,
}

/// A reply to a request, as the client keeps it.
#[derive(Clone, Copy)]
enum Reply {
    Version(bool),
    Controller([u32; 4]),
    Setup,
    Start(bool),
}

impl RtdeClient {
    const fn new() -> Self {
        Self {
            framer: RtdeFramer::new(),
            recipe: None,
            state: RobotState {
                timestamp: 0.0,
                actual_q: [0.0; DOF],
                actual_qd: [0.0; DOF],
                target_q: [0.0; DOF],
                target_qd: [0.0; DOF],
                actual_tcp_pose: [0.0; DOF],
                robot_mode: 0,
                safety_mode: 0,
                runtime_state: 0,
                speed_scaling: 0.0,
            },
            samples: 0,
            texts: 0,
            reply: None,
        }
    }

    /// Reads what the socket has and handles every whole packet.
    fn pump(&mut self, socket: &mut tcp::Socket<'_>) -> Result<(), EthError> {
        if matches!(
            socket.state(),
            State::Listen | State::SynSent | State::SynReceived
        ) {
            return Ok(());
        }
        loop {
            let took = if socket.can_recv() {
                socket
                    .recv(|b| {
                        let n = self.framer.push(b);
                        (n, n)
                    })
                    .map_err(|_| EthError::Closed("RTDE"))?
            } else {
                0
            };
            while let Some(size) = self.framer.ready().map_err(EthError::Rtde)? {
                let packet = Packet::decode(&self.framer.packet()[..size], Origin::Robot)
                    .map_err(EthError::Rtde)?;
                match packet {
                    Packet::DataPackage { recipe, data } => {
                        if let Some(r) = &self.recipe {
                            self.state.update(r, recipe, data).map_err(EthError::Rtde)?;
                            self.samples += 1;
                        }
                    }
                    Packet::TextMessage { .. } => self.texts += 1,
                    Packet::ProtocolVersionReply { accepted } => {
                        self.reply = Some(Reply::Version(accepted))
                    }
                    Packet::ControllerVersion {
                        major,
                        minor,
                        bugfix,
                        build,
                    } => self.reply = Some(Reply::Controller([major, minor, bugfix, build])),
                    Packet::SetupOutputsReply { recipe, types } => {
                        self.recipe = Some(
                            Recipe::from_reply(recipe, types, &RTDE_FIELDS)
                                .map_err(EthError::Rtde)?,
                        );
                        self.reply = Some(Reply::Setup);
                    }
                    Packet::StartReply { accepted } => self.reply = Some(Reply::Start(accepted)),
                    _ => {}
                }
                self.framer.consume(size);
            }
            if took == 0 {
                break;
            }
        }
        if !socket.may_recv() {
            return Err(EthError::Closed("RTDE"));
        }
        Ok(())
    }
}

/// smoltcp, the driver, the sockets.
struct Net {
    iface: Interface,
    nic: Lan9118,
    sockets: SocketSet<'static>,
    rtde: SocketHandle,
    secondary: SocketHandle,
    reverse: SocketHandle,
}

/// Bytes a writer window takes from a text: skips the first `skip` bytes,
/// then copies into `buf` until it is full (then fails, to end the writing).
struct Window<'b> {
    skip: usize,
    buf: &'b mut [u8],
    n: usize,
}

impl core::fmt::Write for Window<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let mut b = s.as_bytes();
        let skip = self.skip.min(b.len());
        self.skip -= skip;
        b = &b[skip..];
        let room = self.buf.len() - self.n;
        let take = b.len().min(room);
        self.buf[self.n..self.n + take].copy_from_slice(&b[..take]);
        self.n += take;
        if take < b.len() {
            Err(core::fmt::Error)
        } else {
            Ok(())
        }
    }
}

/// A fixed buffer as a `core::fmt::Write` (the program host's text).
struct Text<const N: usize> {
    buf: [u8; N],
    n: usize,
}

impl<const N: usize> core::fmt::Write for Text<N> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.n + s.len();
        self.buf
            .get_mut(self.n..end)
            .ok_or(core::fmt::Error)?
            .copy_from_slice(s.as_bytes());
        self.n = end;
        Ok(())
    }
}

impl<const N: usize> Text<N> {
    fn as_str(&self) -> &str {
        core::str::from_utf8(&self.buf[..self.n]).unwrap_or("")
    }
}

/// The clock, µs (see the module docs).
fn now_us(counter: &InsnCounter) -> u64 {
    counter.now() / 1000
}

fn stamp(us: u64) -> Instant {
    Instant::from_micros(us as i64)
}

impl Net {
    fn poll(&mut self, counter: &InsnCounter) {
        self.nic.ack_rx_interrupt();
        self.iface
            .poll(stamp(now_us(counter)), &mut self.nic, &mut self.sockets);
        alarm::rearm_ethernet();
    }

    /// Sleeps until `until_us`, smoltcp's next timer, or traffic, whichever is first.
    fn sleep_until(&mut self, counter: &InsnCounter, until_us: u64) {
        let now = now_us(counter);
        let mut wake = until_us;
        if let Some(d) = self.iface.poll_delay(stamp(now), &self.sockets) {
            wake = wake.min(now + d.total_micros());
        }
        if wake <= now {
            return;
        }
        alarm::alarm_in_us(wake - now);
        alarm::wait();
    }

    fn tcp(&mut self, h: SocketHandle) -> &mut tcp::Socket<'static> {
        self.sockets.get_mut::<tcp::Socket<'static>>(h)
    }

    /// Polls and sleeps until `done` says so, or fails with `what` at `deadline_us`.
    fn wait_for(
        &mut self,
        counter: &InsnCounter,
        rtde: &mut RtdeClient,
        deadline_us: u64,
        what: &'static str,
        mut done: impl FnMut(&mut Net, &mut RtdeClient) -> Result<bool, EthError>,
    ) -> Result<(), EthError> {
        loop {
            self.poll(counter);
            if self.tcp(self.rtde).is_active() {
                let h = self.rtde;
                rtde.pump(self.tcp(h))?;
            }
            if done(self, rtde)? {
                self.poll(counter);
                return Ok(());
            }
            if now_us(counter) >= deadline_us {
                return Err(EthError::Timeout(what));
            }
            self.sleep_until(counter, deadline_us);
        }
    }

    /// Sends one RTDE request and waits for its reply.
    fn rtde_request(
        &mut self,
        counter: &InsnCounter,
        rtde: &mut RtdeClient,
        p: &Packet<'_>,
        what: &'static str,
    ) -> Result<Reply, EthError> {
        let mut out = [0u8; 128];
        let n = p.encode(&mut out).map_err(EthError::Rtde)?;
        rtde.reply = None;
        let h = self.rtde;
        if self.tcp(h).send_slice(&out[..n]) != Ok(n) {
            return Err(EthError::Closed("RTDE"));
        }
        let deadline = now_us(counter) + CONNECT_US;
        self.wait_for(counter, rtde, deadline, what, |_, r| Ok(r.reply.is_some()))?;
        rtde.reply.ok_or(EthError::Timeout(what))
    }
}

/// Runs the Ethernet application (see the module docs). `plan` gets the
/// planner's report.
pub fn run(counter: &InsnCounter, cfg: &EthConfig<'_>, plan: &mut Report<'static>) -> EthReport {
    let mut r = EthReport {
        error: None,
        end: None,
        stopped_sent: false,
        start: [0.0; DOF],
        controller: [0; 4],
        goal: [0.0; DOF],
        setpoints: 0,
        targets_sent: 0,
        messages_sent: 0,
        worst_period_error_ns: 0,
        worst_lateness_ns: 0,
        worst_lateness_index: 0,
        late_messages: 0,
        plan_ns: 0,
        traj_ns: 0,
        rtde_samples: 0,
        rtde_texts: 0,
        last_state: RobotState::default(),
        program_ended: false,
        nic: lan9118::Counters::default(),
    };
    let Some((buffers, storage, slot, rtde)) = take_state() else {
        r.error = Some(EthError::Taken);
        return r;
    };
    match session(counter, cfg, plan, (buffers, storage), slot, rtde, &mut r) {
        Ok(()) => {}
        Err(e) => r.error = Some(e),
    }
    r.rtde_samples = rtde.samples;
    r.rtde_texts = rtde.texts;
    r.last_state = rtde.state;
    if let Some(net) = slot.as_ref() {
        r.nic = net.nic.counters();
    }
    r
}

/// The network statics, handed out once.
type Statics = (
    &'static mut Buffers,
    &'static mut [SocketStorage<'static>; 3],
    &'static mut Option<Net>,
    &'static mut RtdeClient,
);

fn take_state() -> Option<Statics> {
    static TAKEN: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(false);
    if TAKEN.swap(true, core::sync::atomic::Ordering::AcqRel) {
        return None;
    }
    let (b, st, n, c) = (
        &raw mut BUFFERS,
        &raw mut STORAGE,
        &raw mut NET,
        &raw mut RTDE,
    );
    // SAFETY: the flag lets this line run at most once, so these are the only
    // references to the four statics the program ever makes; the uninitialised
    // ones are written before they are handed out.
    unsafe {
        Some((
            &mut *b,
            (*st).write([SocketStorage::EMPTY; 3]),
            (*n).write(None),
            (*c).write(RtdeClient::new()),
        ))
    }
}

fn take_net<'n>(
    counter: &InsnCounter,
    cfg: &EthConfig<'_>,
    (b, storage): (
        &'static mut Buffers,
        &'static mut [SocketStorage<'static>; 3],
    ),
    slot: &'n mut Option<Net>,
) -> Result<&'n mut Net, EthError> {
    let mut nic = Lan9118::take().ok_or(EthError::Taken)?;
    let mac = nic.init().map_err(EthError::Nic)?;
    let mut config = Config::new(HardwareAddress::Ethernet(EthernetAddress(mac)));
    config.random_seed = counter.now() ^ 0x7572_706c_616e_0001;
    let mut iface = Interface::new(config, &mut nic, stamp(now_us(counter)));
    iface.update_ip_addrs(|a| {
        let _ = a.push(IpCidr::new(IpAddress::Ipv4(cfg.ip), 24));
    });
    let _ = iface.routes_mut().add_default_ipv4_route(cfg.gateway);
    let mut sockets = SocketSet::new(&mut storage[..]);
    let socket = |rx: &'static mut [u8], tx: &'static mut [u8]| {
        let mut s = tcp::Socket::new(tcp::SocketBuffer::new(rx), tcp::SocketBuffer::new(tx));
        s.set_nagle_enabled(false);
        s
    };
    let rtde = sockets.add(socket(&mut b.rtde_rx[..], &mut b.rtde_tx[..]));
    let secondary = sockets.add(socket(&mut b.secondary_rx[..], &mut b.secondary_tx[..]));
    let mut rev = socket(&mut b.reverse_rx[..], &mut b.reverse_tx[..]);
    rev.set_ack_delay(None);
    let reverse = sockets.add(rev);
    alarm::enable();
    Ok(slot.insert(Net {
        iface,
        nic,
        sockets,
        rtde,
        secondary,
        reverse,
    }))
}

fn connect(
    net: &mut Net,
    counter: &InsnCounter,
    rtde: &mut RtdeClient,
    h: SocketHandle,
    to: (Ipv4Address, u16),
    local_port: u16,
    what: &'static str,
) -> Result<(), EthError> {
    let cx = net.iface.context();
    net.sockets
        .get_mut::<tcp::Socket<'static>>(h)
        .connect(cx, (IpAddress::Ipv4(to.0), to.1), local_port)
        .map_err(|_| EthError::Closed(what))?;
    let deadline = now_us(counter) + CONNECT_US;
    net.wait_for(counter, rtde, deadline, what, |n, _| {
        let s = n.tcp(h);
        match s.state() {
            State::Established => Ok(true),
            State::Closed | State::TimeWait | State::CloseWait => Err(EthError::Closed(what)),
            _ => Ok(false),
        }
    })
}

fn session(
    counter: &InsnCounter,
    cfg: &EthConfig<'_>,
    plan: &mut Report<'static>,
    buffers: (
        &'static mut Buffers,
        &'static mut [SocketStorage<'static>; 3],
    ),
    slot: &mut Option<Net>,
    rtde: &mut RtdeClient,
    r: &mut EthReport,
) -> Result<(), EthError> {
    let net = take_net(counter, cfg, buffers, slot)?;
    let (rh, sec, h) = (net.rtde, net.secondary, net.reverse);

    // 2. RTDE.
    connect(
        net,
        counter,
        rtde,
        rh,
        (cfg.robot, cfg.rtde_port),
        49_152,
        "RTDE connect",
    )?;
    match net.rtde_request(
        counter,
        rtde,
        &Packet::RequestProtocolVersion {
            version: PROTOCOL_VERSION,
        },
        "RTDE protocol version",
    )? {
        Reply::Version(true) => {}
        _ => return Err(EthError::RtdeRefused("protocol version 2")),
    }
    if let Reply::Controller(v) = net.rtde_request(
        counter,
        rtde,
        &Packet::GetControllerVersion,
        "RTDE controller version",
    )? {
        r.controller = v;
    }
    let mut names = [0u8; 128];
    let names = names_csv(&RTDE_FIELDS, &mut names).map_err(EthError::Rtde)?;
    net.rtde_request(
        counter,
        rtde,
        &Packet::SetupOutputs {
            frequency: f64::from(cfg.rate),
            names,
        },
        "RTDE output setup",
    )?;
    match net.rtde_request(counter, rtde, &Packet::Start, "RTDE start")? {
        Reply::Start(true) => {}
        _ => return Err(EthError::RtdeRefused("to start streaming")),
    }
    let deadline = now_us(counter) + CONNECT_US;
    net.wait_for(counter, rtde, deadline, "the first RTDE sample", |_, c| {
        Ok(c.samples > 0)
    })?;
    if rtde.state.safety_mode != rtde::SAFETY_MODE_NORMAL {
        return Err(EthError::NotReady(rtde.state.safety_mode));
    }
    let start: Joints = rtde.state.actual_q.map(|x| x as f32);
    r.start = start;

    // 3. Plan and time.
    let t0 = counter.now();
    let planned = workload::plan(counter, &start, plan);
    r.plan_ns = counter.now() - t0;
    let (scene, path) = planned.map_err(EthError::Plan)?;
    let period = if cfg.rate == 500 {
        PERIOD_E_SERIES
    } else {
        PERIOD_CB3
    };
    let t0 = counter.now();
    let trajectory = workload::trajectory(counter, &scene, path, period, plan);
    r.traj_ns = counter.now() - t0;
    let trajectory = trajectory.map_err(EthError::Plan)?;
    r.setpoints = trajectory.setpoint_count() as u32;
    r.goal = path.last().copied().unwrap_or(start);
    // The RTDE samples that arrived while planning.
    net.poll(counter);
    rtde.pump(net.tcp(rh))?;

    // 4. Listen, then send the program.
    net.tcp(h)
        .listen(cfg.reverse_port)
        .map_err(|_| EthError::Closed("reverse listen"))?;
    let mut host = Text::<24> { buf: [0; 24], n: 0 };
    if cfg.program_host.is_empty() {
        let _ = write!(host, "{}", cfg.ip);
    } else {
        let _ = host.write_str(cfg.program_host);
    }
    let params = ScriptParams {
        host: host.as_str(),
        port: cfg.program_port,
        rate: cfg.rate,
        lookahead: LOOKAHEAD_S,
        gain: GAIN,
    };
    let limits = ScriptLimits {
        position: UR3.limits.position,
        velocity: UR3.limits.velocity,
    };
    let total = script::program_len(&params, &limits).map_err(EthError::Script)?;
    connect(
        net,
        counter,
        rtde,
        sec,
        (cfg.robot, cfg.secondary_port),
        49_153,
        "secondary connect",
    )?;
    let mut sent = 0usize;
    let deadline = now_us(counter) + CONNECT_US;
    net.wait_for(counter, rtde, deadline, "sending the program", |n, _| {
        let s = n.tcp(sec);
        while sent < total && s.can_send() {
            let took = s
                .send(|buf| {
                    let mut w = Window {
                        skip: sent,
                        buf,
                        n: 0,
                    };
                    let _ = script::write_program(&params, &limits, &mut w);
                    (w.n, w.n)
                })
                .map_err(|_| EthError::Closed("secondary"))?;
            if took == 0 {
                break;
            }
            sent += took;
        }
        Ok(sent == total && s.send_queue() == 0)
    })?;
    net.tcp(sec).close();

    // 5. Accept the program's connection.
    let deadline = now_us(counter) + ACCEPT_US;
    net.wait_for(
        counter,
        rtde,
        deadline,
        "the program's connection",
        |n, _| Ok(n.tcp(h).state() == State::Established),
    )?;

    // 6. Stream.
    let t = f64::from(cfg.period_us()) * 1e-6;
    let start_q: MicroRad = core::array::from_fn(|j| rad_to_urad(start[j]).unwrap_or(0));
    let limits = WireLimits::from_si(&UR3.limits.position, &UR3.limits.velocity)
        .map_err(|_| EthError::Streamer(StreamerError::Period { period_us: 0 }))?;
    let mut streamer = ServoStreamer::new(StreamerConfig {
        period_us: cfg.period_us(),
        timeout_ms: cfg.timeout_ms,
        limits,
        hold_periods: libm::ceil(HOLD_S / t) as u32,
        start_q,
    })
    .map_err(EthError::Streamer)?;
    let mut source = trajectory.setpoints().map(|p| p.q);
    let period_ns = u64::from(cfg.period_us()) * 1000;
    let mut last_send_ns: Option<u64> = None;
    let end = loop {
        net.poll(counter);
        if rtde.pump(net.tcp(rh)).is_err() {
            break StreamEnd::RtdeLost;
        }
        if rtde.state.safety_mode != rtde::SAFETY_MODE_NORMAL {
            break StreamEnd::ProtectiveStop(rtde.state.safety_mode);
        }
        if net.tcp(h).state() != State::Established {
            break StreamEnd::Disconnected;
        }
        let now = now_us(counter);
        let due = streamer.due_us(streamer.sent()).unwrap_or(now);
        if now > due + u64::from(cfg.overrun_us) {
            break StreamEnd::Overrun(now - due);
        }
        match streamer.poll(now, &mut source) {
            Ok(Emit::Send(b)) => {
                let s = net.tcp(h);
                if s.send_slice(&b) != Ok(b.len()) {
                    break StreamEnd::BackedUp;
                }
                net.poll(counter);
                let at = counter.now();
                // Late: the rest follows it a period apart (no burst the robot would queue).
                streamer.slip_to(at / 1000);
                // After IDLE the program ends and closes: that is no disconnect.
                if ReverseMsg::decode(&b).is_ok_and(|m| m.mode == ControlMode::Idle) {
                    break StreamEnd::Completed;
                }
                let late = (at / 1000).saturating_sub(due) * 1000;
                if late > r.worst_lateness_ns {
                    r.worst_lateness_ns = late;
                    r.worst_lateness_index = streamer.sent() - 1;
                }
                if late > period_ns / 2 {
                    r.late_messages += 1;
                }
                if let Some(prev) = last_send_ns {
                    r.worst_period_error_ns =
                        r.worst_period_error_ns.max((at - prev).abs_diff(period_ns));
                }
                last_send_ns = Some(at);
            }
            Ok(Emit::Wait { until_us }) => net.sleep_until(counter, until_us),
            Ok(Emit::Done) => break StreamEnd::Completed,
            Err(e) => break StreamEnd::Refused(e),
        }
    };
    r.end = Some(end);
    // Every stop but a lost connection ends with STOPPED, if the robot still listens.
    let mut stop_called = false;
    if !matches!(
        end,
        StreamEnd::Completed | StreamEnd::Disconnected | StreamEnd::BackedUp
    ) {
        let stop = streamer.stop();
        stop_called = true;
        let s = net.tcp(h);
        if s.state() == State::Established && s.send_slice(&stop) == Ok(stop.len()) {
            r.stopped_sent = true;
        }
        net.poll(counter);
    }
    r.targets_sent = streamer.targets();
    // `stop` counts STOPPED as sent even when the socket took none of it.
    r.messages_sent = streamer.sent() - u32::from(stop_called && !r.stopped_sent);

    // 7. The program ends: the robot closes the connection; then a few more samples.
    let deadline = now_us(counter) + PROGRAM_END_US;
    let ended = net.wait_for(counter, rtde, deadline, "the program's end", |n, _| {
        Ok(n.tcp(h).state() != State::Established)
    });
    r.program_ended = ended.is_ok();
    net.tcp(h).close();
    let seen = rtde.samples;
    let deadline = now_us(counter) + PROGRAM_END_US;
    let _ = net.wait_for(counter, rtde, deadline, "the final RTDE samples", |_, c| {
        Ok(c.samples >= seen + FINAL_SAMPLES)
    });
    net.tcp(rh).close();
    let deadline = now_us(counter) + 200_000;
    let _ = net.wait_for(counter, rtde, deadline, "closing", |n, _| {
        Ok(!n.tcp(rh).is_active() && !n.tcp(h).is_active())
    });
    Ok(())
}
