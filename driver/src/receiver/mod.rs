//! The control-box end: decodes frames from any chunking, keeps the
//! session, buffers setpoints in order, executes them at the control rate,
//! and enforces the watchdog and the joint limits.
//!
//! Time is passed in by the caller (µs, any origin, never decreasing).
//!
//! The parts: this file holds the configuration, the state and the I/O
//! (decoding, the output queue, status reports); `sequencing.rs` the
//! session and the order of setpoints (Hello, acks, gaps, limits on entry),
//! with the setpoints that arrive early kept in a [`ReorderWindow`]
//! (`reorder.rs`); `execution.rs` the control ticks, holds, stops and the
//! watchdog.

use core::fmt;

use heapless::Deque;

use crate::frame::{DecodeError, Decoded, FrameDecoder, MAX_FRAME, encode};
use crate::limits::LimitsError;
use crate::msg::{
    BoxState, DOF, FaultCode, Frame, Header, MicroRad, Msg, NakReason, SetpointMsg, StatusMsg,
    VERSION, WireLimits, rad_to_urad, urad_to_rad,
};
use crate::transport::Transport;

mod execution;
mod reorder;
mod sequencing;

use reorder::ReorderWindow;

/// How long a loss (a rejected frame or a gap) keeps the box reporting fast, µs.
const LOSS_MEMORY_US: u64 = 1_000_000;
/// Status period while reporting fast, µs.
const LOSSY_STATUS_US: u64 = 500;

/// How the box is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReceiverConfig {
    /// Position range `[lower, upper]` per joint, rad.
    pub position_limits: [[f32; 2]; DOF],
    /// Speed limit per joint, rad/s.
    pub velocity_limits: [f32; DOF],
    /// Control rate, Hz: 125 (CB3) or 500 (e-Series); any 1..=10 000 is accepted.
    pub rate_hz: u16,
    /// Setpoint buffer slots announced to the host, 1..=N of the receiver.
    pub slots: u8,
    /// Setpoint watchdog, µs: how long the box holds mid-motion (buffer run
    /// dry, no new setpoint) before it makes a controlled stop and faults.
    pub watchdog_us: u32,
    /// Time between two `Status` frames, µs.
    pub status_period_us: u32,
    /// Deceleration of the box's own stops (watchdog, protective), rad/s².
    pub stop_decel: f32,
    /// Joint positions at power-on, rad.
    pub initial_q: [f32; DOF],
}

impl ReceiverConfig {
    /// A UR-like box with the given limits at `rate_hz`: 32 slots, a 100 ms
    /// watchdog, a status every control period, 10 rad/s² stops, at zero.
    pub fn new(
        position_limits: [[f32; 2]; DOF],
        velocity_limits: [f32; DOF],
        rate_hz: u16,
    ) -> Self {
        let period = 1_000_000 / u32::from(rate_hz.max(1));
        Self {
            position_limits,
            velocity_limits,
            rate_hz,
            slots: 32,
            watchdog_us: 100_000,
            status_period_us: period,
            stop_decel: 10.0,
            initial_q: [0.0; DOF],
        }
    }
}

/// A [`ReceiverConfig`] that cannot be used.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The limits are not usable.
    Limits(LimitsError),
    /// `rate_hz` outside 1..=10 000.
    Rate(u16),
    /// `slots` is 0 or more than the receiver's capacity.
    Slots {
        /// Slots asked for.
        asked: u8,
        /// The receiver's capacity `N`.
        capacity: usize,
    },
    /// `initial_q` of joint `joint` (0-based) is not finite or outside its range.
    InitialQ {
        /// 0-based joint index.
        joint: usize,
    },
    /// `stop_decel` is not a finite positive number.
    StopDecel,
    /// `watchdog_us` or `status_period_us` is zero.
    Timing,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ConfigError::Limits(e) => write!(f, "limits: {e}"),
            ConfigError::Rate(r) => write!(f, "control rate {r} Hz outside 1..=10000"),
            ConfigError::Slots { asked, capacity } => {
                write!(f, "{asked} buffer slots asked, capacity is 1..={capacity}")
            }
            ConfigError::InitialQ { joint } => {
                write!(
                    f,
                    "initial position of joint {} is not finite or outside its range",
                    joint + 1
                )
            }
            ConfigError::StopDecel => f.write_str("stop deceleration must be finite and positive"),
            ConfigError::Timing => f.write_str("watchdog and status period must be > 0 µs"),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Counts of everything the receiver saw, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RxCounters {
    /// Bytes received.
    pub bytes: u64,
    /// Frames that decoded.
    pub frames: u64,
    /// Empty frames (repeated 0x00), ignored.
    pub empty: u64,
    /// Rejected: longer than the frame buffer.
    pub oversize: u64,
    /// Rejected: bad COBS.
    pub cobs: u64,
    /// Rejected: shorter than version + CRC.
    pub too_short: u64,
    /// Rejected: CRC mismatch.
    pub crc: u64,
    /// Rejected: unknown version.
    pub version: u64,
    /// Rejected: good CRC, unparsable payload.
    pub malformed: u64,
    /// Rejected: good CRC, bytes after the frame.
    pub trailing: u64,
    /// Dropped: epoch of no open session.
    pub stale_epoch: u64,
    /// Dropped: a box → host message received by the box.
    pub unexpected: u64,
    /// Dropped: setpoint already received (at or behind the last in order, or already kept aside), or a repeated `Hello`.
    pub duplicates: u64,
    /// Setpoints received ahead of the expected sequence (one before is missing): kept aside, not yet executable.
    pub gaps: u64,
    /// Setpoints accepted into the buffer.
    pub accepted: u64,
    /// Setpoints refused: beyond the free buffer slots.
    pub buffer_full: u64,
    /// Setpoints refused: stopped, stopping or faulted.
    pub refused: u64,
    /// Setpoints refused for a joint limit (each starts a protective stop).
    pub limit_rejections: u64,
    /// `Hello`s refused (rate or limits).
    pub hello_refused: u64,
    /// Setpoints executed.
    pub executed: u64,
    /// Control ticks mid-motion with nothing to execute (the box held position).
    pub underruns: u64,
    /// Watchdog stops.
    pub watchdog_stops: u64,
    /// Outgoing messages dropped because the output queue was full.
    pub out_dropped: u64,
}

impl RxCounters {
    /// Frames rejected for anything but the CRC, or dropped as stale or unexpected.
    pub fn rejected_other(&self) -> u64 {
        self.oversize
            + self.cobs
            + self.too_short
            + self.version
            + self.malformed
            + self.trailing
            + self.stale_epoch
            + self.unexpected
    }

    fn count(&mut self, e: DecodeError) {
        match e {
            DecodeError::Oversize => self.oversize += 1,
            DecodeError::Cobs => self.cobs += 1,
            DecodeError::TooShort { .. } => self.too_short += 1,
            DecodeError::Crc { .. } => self.crc += 1,
            DecodeError::Version(_) => self.version += 1,
            DecodeError::Malformed => self.malformed += 1,
            DecodeError::TrailingBytes { .. } => self.trailing += 1,
        }
    }
}

/// A setpoint the box executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Executed {
    /// Its sequence number.
    pub seq: u16,
    /// The setpoint, as received.
    pub setpoint: SetpointMsg,
    /// Time of the control tick that executed it, µs.
    pub at_us: u64,
}

#[derive(Clone, Copy, Debug)]
struct Session {
    epoch: u16,
    /// Last setpoint sequence received in order.
    ack: u16,
    last_rx_us: u64,
    /// Time of the last setpoint accepted (or of the session's start): the watchdog's reference.
    last_setpoint_us: u64,
    /// Last Gap Nak sent: (expected seq, time).
    gap_nak: Option<(u16, u64)>,
    /// The setpoint marked `last` is in the buffer or executed.
    final_seen: bool,
    /// A frame other than `Hello` arrived in this session: the host has our `HelloAck`.
    host_heard_ack: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AfterStop {
    Stopped,
    Ready,
    Faulted,
}

/// The control-box end of the link, buffering up to `N` setpoints.
///
/// Memory: 68 bytes a slot (in-order buffer and reorder store) plus about 1.5 KiB (a [`FrameDecoder`],
/// a transmit buffer of [`MAX_FRAME`] bytes, an 8-message output queue and
/// state): `Receiver<32>` is 3 704 bytes (checked by `tests/sizes.rs`).
pub struct Receiver<const N: usize = 32> {
    limits: WireLimits,
    rate_hz: u16,
    period_us: u32,
    slots: u8,
    watchdog_us: u32,
    status_period_us: u32,
    stop_decel: f64,
    /// Deceleration of the stop in progress, µrad/s².
    stop_decel_now: f64,
    decoder: FrameDecoder,
    state: BoxState,
    fault: FaultCode,
    after_stop: AfterStop,
    session: Option<Session>,
    buffer: Deque<(u16, SetpointMsg), N>,
    /// Setpoints received ahead of order (`ack + 2` onwards).
    reorder: ReorderWindow<SetpointMsg, N>,
    /// Position the next accepted setpoint moves from, µrad.
    chain_q: MicroRad,
    /// Executed position, µrad.
    q: MicroRad,
    /// Position during a stop, µrad (fractional).
    qf: [f64; DOF],
    /// Velocity of the last executed segment, µrad/s.
    v: [f64; DOF],
    last_executed: u16,
    /// When the box last started holding mid-motion, µs.
    hold_since_us: u64,
    stream_clock_us: u64,
    last_due_us: u64,
    next_tick_us: Option<u64>,
    next_status_us: u64,
    last_status_us: u64,
    last_loss_us: Option<u64>,
    status_due: bool,
    box_seq: u16,
    out: Deque<(u16, Msg), 8>,
    tx: [u8; MAX_FRAME],
    tx_start: usize,
    tx_end: usize,
    no_session_nak_us: Option<u64>,
    counters: RxCounters,
}

impl<const N: usize> Receiver<N> {
    /// A box at rest in `Idle`, waiting for `Hello`.
    #[allow(clippy::needless_range_loop)]
    pub fn new(cfg: &ReceiverConfig) -> Result<Self, ConfigError> {
        let limits = WireLimits::from_si(&cfg.position_limits, &cfg.velocity_limits)
            .map_err(ConfigError::Limits)?;
        if cfg.rate_hz == 0 || cfg.rate_hz > 10_000 {
            return Err(ConfigError::Rate(cfg.rate_hz));
        }
        if cfg.slots == 0 || usize::from(cfg.slots) > N {
            return Err(ConfigError::Slots {
                asked: cfg.slots,
                capacity: N,
            });
        }
        if !(cfg.stop_decel.is_finite() && cfg.stop_decel > 0.0) {
            return Err(ConfigError::StopDecel);
        }
        if cfg.watchdog_us == 0 || cfg.status_period_us == 0 {
            return Err(ConfigError::Timing);
        }
        let mut q = [0i32; DOF];
        for j in 0..DOF {
            match rad_to_urad(cfg.initial_q[j]) {
                Some(x) if x >= limits.position[j][0] && x <= limits.position[j][1] => q[j] = x,
                _ => return Err(ConfigError::InitialQ { joint: j }),
            }
        }
        Ok(Self {
            limits,
            rate_hz: cfg.rate_hz,
            period_us: 1_000_000 / u32::from(cfg.rate_hz),
            slots: cfg.slots,
            watchdog_us: cfg.watchdog_us,
            status_period_us: cfg.status_period_us,
            stop_decel: f64::from(cfg.stop_decel) * 1e6,
            stop_decel_now: f64::from(cfg.stop_decel) * 1e6,
            decoder: FrameDecoder::new(),
            state: BoxState::Idle,
            fault: FaultCode::None,
            after_stop: AfterStop::Stopped,
            session: None,
            buffer: Deque::new(),
            reorder: ReorderWindow::new(),
            chain_q: q,
            q,
            qf: q.map(f64::from),
            v: [0.0; DOF],
            last_executed: 0,
            hold_since_us: 0,
            stream_clock_us: 0,
            last_due_us: 0,
            next_tick_us: None,
            next_status_us: 0,
            last_status_us: 0,
            last_loss_us: None,
            status_due: false,
            box_seq: 0,
            out: Deque::new(),
            tx: [0; MAX_FRAME],
            tx_start: 0,
            tx_end: 0,
            no_session_nak_us: None,
            counters: RxCounters::default(),
        })
    }

    /// State.
    pub fn state(&self) -> BoxState {
        self.state
    }
    /// Fault code ([`FaultCode::None`] unless faulted or stopping for a fault).
    pub fn fault(&self) -> FaultCode {
        self.fault
    }
    /// Executed joint positions, µrad.
    pub fn q_urad(&self) -> MicroRad {
        self.q
    }
    /// Executed joint positions, rad.
    pub fn q(&self) -> [f32; DOF] {
        self.q.map(urad_to_rad)
    }
    /// Counters.
    pub fn counters(&self) -> &RxCounters {
        &self.counters
    }
    /// Epoch of the open session, if any.
    pub fn session_epoch(&self) -> Option<u16> {
        self.session.map(|s| s.epoch)
    }
    /// Sequence of the last setpoint executed.
    pub fn last_executed(&self) -> u16 {
        self.last_executed
    }
    /// Free buffer slots.
    pub fn free_slots(&self) -> u8 {
        self.slots.saturating_sub(self.buffer.len().min(255) as u8)
    }
    /// Control period, µs.
    pub fn period_us(&self) -> u32 {
        self.period_us
    }
    /// The box's limits, integer micro-units.
    pub fn limits(&self) -> &WireLimits {
        &self.limits
    }

    /// Operator re-arm (as on the teach pendant): clears a fault or a
    /// requested stop; the box is `Ready` (with a session) or `Idle`.
    pub fn rearm(&mut self) {
        if matches!(self.state, BoxState::Faulted | BoxState::Stopped) {
            self.fault = FaultCode::None;
            self.buffer.clear();
            self.reorder.clear();
            self.v = [0.0; DOF];
            self.chain_q = self.q;
            self.state = if self.session.is_some() {
                BoxState::Ready
            } else {
                BoxState::Idle
            };
            self.reset_stream_clock();
            self.status_due = true;
        }
    }

    /// One round: reads what `t` has, runs the control ticks due by `now_us`,
    /// sends what is due. `on_exec` sees every setpoint executed, in order.
    pub fn poll<T: Transport>(
        &mut self,
        now_us: u64,
        t: &mut T,
        mut on_exec: impl FnMut(&Executed),
    ) -> Result<(), T::Error> {
        t.advance(now_us);
        let mut buf = [0u8; 64];
        for _ in 0..64 {
            let n = t.read(&mut buf)?.min(buf.len());
            if n == 0 {
                break;
            }
            self.receive(now_us, &buf[..n]);
        }
        let next = *self.next_tick_us.get_or_insert(now_us);
        if now_us >= next {
            // Run every tick due; after a long pause (> 1000 periods) skip ahead instead.
            let behind = (now_us - next) / u64::from(self.period_us);
            let mut tick = if behind > 1000 { now_us } else { next };
            // At most 1001 ticks: `behind` was bounded above.
            for _ in 0..=1001 {
                if tick > now_us {
                    break;
                }
                self.control_tick(tick, &mut on_exec);
                tick = tick.saturating_add(u64::from(self.period_us));
                if tick == u64::MAX {
                    break;
                }
            }
            self.next_tick_us = Some(tick);
        }
        // After a loss, report more often (every LOSSY_STATUS_US, as the line allows):
        // the host's flow control and retransmissions run on these reports.
        if self
            .last_loss_us
            .is_some_and(|l| now_us < l.saturating_add(LOSS_MEMORY_US))
            && now_us >= self.last_status_us.saturating_add(LOSSY_STATUS_US)
        {
            self.status_due = true;
        }
        self.transmit(now_us, t)
    }

    /// Feeds received bytes (any chunking); frames are handled as they complete.
    pub fn receive(&mut self, now_us: u64, bytes: &[u8]) {
        self.counters.bytes += bytes.len() as u64;
        for &b in bytes {
            match self.decoder.push(b) {
                Decoded::Pending => {}
                Decoded::Empty => self.counters.empty += 1,
                Decoded::Rejected(e) => {
                    self.counters.count(e);
                    self.last_loss_us = Some(now_us);
                }
                Decoded::Frame(f) => {
                    self.counters.frames += 1;
                    self.handle(now_us, &f);
                }
            }
        }
    }

    fn queue(&mut self, epoch: u16, msg: Msg) {
        if self.out.push_back((epoch, msg)).is_err() {
            self.counters.out_dropped += 1;
        }
    }

    fn nak(&mut self, seq: u16, reason: NakReason) {
        if let Some(s) = self.session {
            self.queue(s.epoch, Msg::Nak { seq, reason });
        }
    }

    fn reset_stream_clock(&mut self) {
        self.stream_clock_us = 0;
        self.last_due_us = 0;
    }

    fn status_msg(&self) -> StatusMsg {
        StatusMsg {
            state: self.state,
            fault: self.fault,
            free_slots: self.free_slots(),
            last_executed: self.last_executed,
            q: self.q,
        }
    }

    /// Encodes the next frame due into `out` (at least [`MAX_FRAME`] bytes);
    /// returns its length, or `None` when nothing is due.
    pub fn next_output(&mut self, now_us: u64, out: &mut [u8]) -> Option<usize> {
        let (epoch, msg) = if let Some(m) = self.out.pop_front() {
            m
        } else if self.status_due && self.session.is_some() {
            self.status_due = false;
            self.last_status_us = now_us;
            self.next_status_us = now_us.saturating_add(u64::from(self.status_period_us));
            let s = self.session?;
            // Until the host shows it has our HelloAck, the periodic report repeats it.
            let msg = if s.host_heard_ack {
                Msg::Status(self.status_msg())
            } else {
                self.hello_ack()
            };
            (s.epoch, msg)
        } else {
            return None;
        };
        self.box_seq = self.box_seq.wrapping_add(1);
        let ack = self.session.map_or(0, |s| s.ack);
        let f = Frame {
            header: Header {
                version: VERSION,
                epoch,
                seq: self.box_seq,
                ack,
            },
            msg,
        };
        encode(&f, out).ok()
    }

    fn transmit<T: Transport>(&mut self, now: u64, t: &mut T) -> Result<(), T::Error> {
        for _ in 0..16 {
            if self.tx_start == self.tx_end {
                let mut buf = [0u8; MAX_FRAME];
                match self.next_output(now, &mut buf) {
                    Some(n) => {
                        self.tx = buf;
                        self.tx_start = 0;
                        self.tx_end = n;
                    }
                    None => return Ok(()),
                }
            }
            let w = t.write(&self.tx[self.tx_start..self.tx_end])?;
            self.tx_start = (self.tx_start + w).min(self.tx_end);
            if self.tx_start < self.tx_end {
                return Ok(());
            }
        }
        Ok(())
    }
}
