//! The control-box end: decodes frames from any chunking, keeps the
//! session, buffers setpoints in order, executes them at the control rate,
//! and enforces the watchdog and the joint limits.
//!
//! Time is passed in by the caller (µs, any origin, never decreasing).

use core::fmt;

use heapless::Deque;

use crate::frame::{DecodeError, Decoded, FrameDecoder, MAX_FRAME, encode};
use crate::limits::{LimitsError, Violation};
use crate::msg::{
    BoxState, DOF, FaultCode, Frame, Header, MicroRad, Msg, NakReason, SetpointMsg, StatusMsg,
    VERSION, WireLimits, rad_to_urad, seq_diff, urad_to_rad,
};
use crate::transport::Transport;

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
    /// Setpoints received ahead of order: slot i holds sequence `ack + 2 + i`.
    reorder: [Option<SetpointMsg>; N],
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
            reorder: [None; N],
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
            self.reorder = [None; N];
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

    fn handle(&mut self, now: u64, f: &Frame) {
        let h = f.header;
        if !f.msg.is_host_to_box() {
            self.counters.unexpected += 1;
            return;
        }
        if let Msg::Hello { rate_hz, limits } = f.msg {
            self.hello(now, h, rate_hz, &limits);
            return;
        }
        let Some(mut s) = self.session.filter(|s| s.epoch == h.epoch) else {
            self.counters.stale_epoch += 1;
            // Tell the host, at most once per status period.
            if self
                .no_session_nak_us
                .is_none_or(|t| now >= t.saturating_add(u64::from(self.status_period_us)))
            {
                self.no_session_nak_us = Some(now);
                self.queue(
                    h.epoch,
                    Msg::Nak {
                        seq: h.seq,
                        reason: NakReason::NoSession,
                    },
                );
            }
            return;
        };
        s.last_rx_us = now;
        s.host_heard_ack = true;
        self.session = Some(s);
        match f.msg {
            Msg::Setpoint(sp) => self.setpoint(now, h.seq, &sp),
            // A heartbeat carries the last sequence sent: a tail lost behind it shows here.
            Msg::Heartbeat if seq_diff(h.seq, s.ack) > 0 => self.gap_nak(now),
            Msg::Stop { decel } => {
                if decel == 0 {
                    self.nak(h.seq, NakReason::BadStop);
                } else if matches!(
                    self.state,
                    BoxState::Ready | BoxState::Running | BoxState::Holding
                ) {
                    self.begin_stop(f64::from(decel), AfterStop::Stopped);
                }
                self.status_due = true;
            }
            Msg::Rearm => self.rearm(),
            _ => {}
        }
    }

    fn hello(&mut self, now: u64, h: Header, rate_hz: u16, limits: &WireLimits) {
        let refuse = if rate_hz != self.rate_hz {
            Some(NakReason::RateMismatch)
        } else {
            limits
                .first_exceeding(&self.limits)
                .map(|j| NakReason::LimitsExceedBox { joint: j as u8 })
        };
        if let Some(reason) = refuse {
            self.counters.hello_refused += 1;
            self.queue(h.epoch, Msg::Nak { seq: h.seq, reason });
            return;
        }
        if self.session.is_some_and(|s| s.epoch == h.epoch) {
            // A repeated Hello (our HelloAck was lost): answer again, keep the session.
            self.counters.duplicates += 1;
        } else {
            self.session = Some(Session {
                epoch: h.epoch,
                ack: h.seq,
                last_rx_us: now,
                last_setpoint_us: now,
                gap_nak: None,
                final_seen: false,
                host_heard_ack: false,
            });
            self.last_executed = h.seq;
            // Sequence numbers start again: nothing kept aside belongs to the new session.
            self.reorder = [None; N];
            match self.state {
                BoxState::Running | BoxState::Holding => {
                    self.begin_stop(self.stop_decel, AfterStop::Ready)
                }
                BoxState::Stopping => {
                    if self.after_stop == AfterStop::Stopped {
                        self.after_stop = AfterStop::Ready;
                    }
                }
                BoxState::Idle | BoxState::Ready | BoxState::Stopped => {
                    self.state = BoxState::Ready;
                    self.buffer.clear();
                    self.chain_q = self.q;
                    self.reset_stream_clock();
                }
                BoxState::Faulted => {}
            }
        }
        let ack = self.hello_ack();
        self.queue(h.epoch, ack);
        self.status_due = true;
    }

    fn hello_ack(&self) -> Msg {
        Msg::HelloAck {
            rate_hz: self.rate_hz,
            slots: self.slots,
            watchdog_us: self.watchdog_us,
            q: self.q,
        }
    }

    fn gap_nak(&mut self, now: u64) {
        let Some(mut s) = self.session else { return };
        let expected = s.ack.wrapping_add(1);
        let due = match s.gap_nak {
            Some((e, t)) => {
                e != expected || now >= t.saturating_add(u64::from(self.status_period_us))
            }
            None => true,
        };
        if due {
            s.gap_nak = Some((expected, now));
            self.session = Some(s);
            self.nak(expected, NakReason::Gap);
        }
    }

    fn setpoint(&mut self, now: u64, seq: u16, sp: &SetpointMsg) {
        let Some(s) = self.session else { return };
        let d = seq_diff(seq, s.ack);
        if d <= 0 {
            self.counters.duplicates += 1;
            return;
        }
        match self.state {
            BoxState::Ready | BoxState::Running | BoxState::Holding => {}
            BoxState::Faulted => {
                self.counters.refused += 1;
                self.nak(seq, NakReason::Faulted);
                return;
            }
            _ => {
                self.counters.refused += 1;
                self.nak(seq, NakReason::Stopped);
                return;
            }
        }
        // Room for everything up to `seq`: the host's flow-control rule, seen from here.
        let room = usize::from(self.slots).saturating_sub(self.buffer.len());
        if d as usize > room {
            self.counters.buffer_full += 1;
            self.nak(seq, NakReason::BufferFull);
            return;
        }
        if d > 1 {
            // Ahead of the expected one: kept aside until the ones before it arrive.
            self.last_loss_us = Some(now);
            let slot = &mut self.reorder[d as usize - 2];
            if slot.is_some() {
                self.counters.duplicates += 1;
            } else {
                *slot = Some(*sp);
                self.counters.gaps += 1;
            }
            self.gap_nak(now);
            return;
        }
        if !self.accept_in_order(now, seq, sp) {
            return;
        }
        // Every step of `ack` shifts the setpoints kept aside by one slot;
        // those that now follow in order go in.
        loop {
            let next = self.reorder[0];
            self.reorder.rotate_left(1);
            self.reorder[N - 1] = None;
            let Some(next) = next else { return };
            let seq = self.session.map_or(0, |s| s.ack).wrapping_add(1);
            if !self.accept_in_order(now, seq, &next) {
                return;
            }
        }
    }

    /// Takes the setpoint `ack + 1` into the buffer after the limit checks;
    /// `false` if it started a protective stop.
    fn accept_in_order(&mut self, now: u64, seq: u16, sp: &SetpointMsg) -> bool {
        let Some(mut s) = self.session else {
            return false;
        };
        // Received in order: acknowledged whether it passes the limits or not.
        s.ack = seq;
        s.gap_nak = None;
        self.session = Some(s);
        if let Err(v) = self.limits.check(&self.chain_q, sp) {
            self.counters.limit_rejections += 1;
            let (reason, code) = match v {
                Violation::Position { joint } => (
                    NakReason::PositionLimit { joint: joint as u8 },
                    FaultCode::PositionLimit { joint: joint as u8 },
                ),
                Violation::Velocity { joint } => (
                    NakReason::VelocityLimit { joint: joint as u8 },
                    FaultCode::VelocityLimit { joint: joint as u8 },
                ),
            };
            self.nak(seq, reason);
            self.protective_stop(code);
            return false;
        }
        // The window check in `setpoint` leaves room: `seq − ack ≤ slots − buffered`
        // holds for every setpoint kept aside as the buffer and `ack` grow together.
        if self.buffer.push_back((seq, *sp)).is_err() {
            self.counters.buffer_full += 1;
            return false;
        }
        self.counters.accepted += 1;
        self.chain_q = sp.q;
        s.final_seen = sp.last;
        s.last_setpoint_us = now;
        self.session = Some(s);
        if self.state == BoxState::Ready {
            self.state = BoxState::Running;
            self.status_due = true;
        }
        true
    }

    fn protective_stop(&mut self, code: FaultCode) {
        self.fault = code;
        if let Some(s) = self.session {
            self.queue(s.epoch, Msg::Fault { code });
        }
        self.begin_stop(self.stop_decel, AfterStop::Faulted);
    }

    fn begin_stop(&mut self, decel_urad_s2: f64, after: AfterStop) {
        self.buffer.clear();
        self.reorder = [None; N];
        if let Some(mut s) = self.session {
            s.final_seen = false;
            self.session = Some(s);
        }
        self.stop_decel_now = decel_urad_s2;
        self.after_stop = after;
        self.qf = self.q.map(f64::from);
        self.state = BoxState::Stopping;
        self.status_due = true;
    }

    /// One control period at `now_us`: executes due setpoints, holds on
    /// underrun, runs the watchdog and stops.
    pub fn control_tick(&mut self, now_us: u64, on_exec: &mut impl FnMut(&Executed)) {
        match self.state {
            BoxState::Running | BoxState::Holding => self.run_tick(now_us, on_exec),
            BoxState::Stopping => self.stop_tick(),
            BoxState::Ready => {
                // Silence while at rest closes the session (nothing moves, no fault).
                if let Some(s) = self.session
                    && now_us.saturating_sub(s.last_rx_us) > 4 * u64::from(self.watchdog_us)
                {
                    self.session = None;
                    self.state = BoxState::Idle;
                }
            }
            BoxState::Idle | BoxState::Stopped | BoxState::Faulted => {}
        }
        if now_us >= self.next_status_us {
            self.status_due = true;
        }
    }

    fn run_tick(&mut self, now: u64, on_exec: &mut impl FnMut(&Executed)) {
        let Some(s) = self.session else {
            self.begin_stop(self.stop_decel, AfterStop::Ready);
            return;
        };
        // Watchdog: holding mid-motion (the buffer ran dry) with no new setpoint for the timeout.
        let since = s.last_setpoint_us.max(self.hold_since_us);
        if self.state == BoxState::Holding
            && self.buffer.is_empty()
            && !s.final_seen
            && now.saturating_sub(since) > u64::from(self.watchdog_us)
        {
            self.counters.watchdog_stops += 1;
            self.protective_stop(FaultCode::Watchdog);
            return;
        }
        self.stream_clock_us = self
            .stream_clock_us
            .saturating_add(u64::from(self.period_us));
        let mut moved = false;
        while let Some(&(seq, sp)) = self.buffer.front() {
            let due = self.last_due_us.saturating_add(u64::from(sp.duration_us));
            if due > self.stream_clock_us {
                break;
            }
            self.buffer.pop_front();
            self.last_due_us = due;
            let dt = f64::from(sp.duration_us.max(1)) * 1e-6;
            for j in 0..DOF {
                self.v[j] = (f64::from(sp.q[j]) - f64::from(self.q[j])) / dt;
            }
            self.q = sp.q;
            self.last_executed = seq;
            self.counters.executed += 1;
            moved = true;
            on_exec(&Executed {
                seq,
                setpoint: sp,
                at_us: now,
            });
            if sp.last {
                self.v = [0.0; DOF];
                self.state = BoxState::Ready;
                self.reset_stream_clock();
                if let Some(mut s) = self.session {
                    s.final_seen = false;
                    self.session = Some(s);
                }
                self.status_due = true;
                return;
            }
        }
        if self.buffer.is_empty() && self.stream_clock_us >= self.last_due_us {
            if self.state == BoxState::Running {
                self.status_due = true;
                self.hold_since_us = now;
            }
            self.state = BoxState::Holding;
            self.stream_clock_us = self.last_due_us;
            if !moved {
                self.counters.underruns += 1;
                self.v = [0.0; DOF];
            }
        } else {
            self.state = BoxState::Running;
        }
    }

    fn stop_tick(&mut self) {
        let dt = f64::from(self.period_us) * 1e-6;
        let dv = self.stop_decel_now * dt;
        let mut moving = false;
        for j in 0..DOF {
            let v0 = self.v[j];
            let speed = v0.abs();
            let v1 = if speed > dv {
                v0 - dv * v0.signum()
            } else {
                0.0
            };
            let mut x = self.qf[j] + 0.5 * (v0 + v1) * dt;
            let [lo, hi] = self.limits.position[j];
            let mut v1 = v1;
            if x < f64::from(lo) || x > f64::from(hi) {
                x = x.clamp(f64::from(lo), f64::from(hi));
                v1 = 0.0;
            }
            self.qf[j] = x;
            self.v[j] = v1;
            moving |= v1 != 0.0;
            let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
            self.q[j] = r as i32;
        }
        if !moving {
            self.chain_q = self.q;
            self.reset_stream_clock();
            self.state = match self.after_stop {
                AfterStop::Stopped => BoxState::Stopped,
                AfterStop::Ready => {
                    self.fault = FaultCode::None;
                    if self.session.is_some() {
                        BoxState::Ready
                    } else {
                        BoxState::Idle
                    }
                }
                AfterStop::Faulted => BoxState::Faulted,
            };
            self.status_due = true;
        }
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
