//! The host end: handshake, setpoint streaming from any iterator with flow
//! control from the box's announced buffer slots, go-back-N retransmission,
//! heartbeats, and detection of a silent or faulted box.
//!
//! Every setpoint is checked against the limits before it is sent: the
//! sender never emits one outside the position range or too fast.
//!
//! The parts: this file holds the configuration, the state and the I/O;
//! `replies.rs` what the box says (handshake, status and acks, Naks and the
//! go-back-N rewind, timers); `stream.rs` what to send next (heartbeats,
//! retransmissions, the next setpoint from the source, each checked against
//! the limits).

use core::fmt;

use heapless::Deque;

use crate::frame::{Decoded, FrameDecoder, MAX_FRAME, encode};
use crate::limits::LimitsError;
use crate::msg::{
    DOF, FaultCode, Frame, Header, MicroRad, NakReason, SetpointMsg, StatusMsg, VERSION, WireLimits,
};
use crate::transport::Transport;

mod replies;
mod stream;

/// How long a loss keeps the sender repeating setpoints in spare line time, µs.
const LOSS_MEMORY_US: u64 = 1_000_000;
/// Setpoints resent from the gap on after a `Nak Gap`.
const REWIND_SPAN: usize = 4;

/// A setpoint to stream: joint positions reached `duration_us` after the previous one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSetpoint {
    /// Joint positions, rad.
    pub q: [f32; DOF],
    /// Time from the previous setpoint, µs (the first: from the box's current position).
    pub duration_us: u32,
}

/// How the sender behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SenderConfig {
    /// Position range `[lower, upper]` per joint the sender keeps to, rad.
    pub position_limits: [[f32; 2]; DOF],
    /// Speed limit per joint the sender keeps to, rad/s.
    pub velocity_limits: [f32; DOF],
    /// Control rate announced in `Hello`, Hz.
    pub rate_hz: u16,
    /// Heartbeat after this long without sending, µs.
    pub heartbeat_us: u32,
    /// Resend unacknowledged setpoints after this long without progress, µs.
    pub retransmit_us: u32,
    /// The box is lost after this long without a frame from it, µs.
    pub box_timeout_us: u32,
    /// `Hello` is repeated this often until answered, µs.
    pub hello_retry_us: u32,
    /// Give up connecting (state `LinkLost`) after this long without `HelloAck`, µs.
    pub connect_timeout_us: u32,
    /// After a loss, spare line time repeats each unacknowledged setpoint at
    /// most this often, µs (0: never; the box drops the extra copies as duplicates).
    pub repeat_us: u32,
    /// Deceleration of the stop the sender asks for when it aborts, rad/s².
    pub stop_decel: f32,
    /// Sequence number of `Hello`; the first setpoint is one more.
    pub base_seq: u16,
}

impl SenderConfig {
    /// Defaults for `rate_hz`: heartbeat 20 ms, retransmit 25 ms, box lost after 250 ms,
    /// hello every 5 ms for up to 10 s, repeats every 250 µs after a loss, 10 rad/s² stops, sequence from 0.
    pub fn new(
        position_limits: [[f32; 2]; DOF],
        velocity_limits: [f32; DOF],
        rate_hz: u16,
    ) -> Self {
        Self {
            position_limits,
            velocity_limits,
            rate_hz,
            heartbeat_us: 20_000,
            retransmit_us: 25_000,
            box_timeout_us: 250_000,
            hello_retry_us: 5_000,
            connect_timeout_us: 10_000_000,
            repeat_us: 250,
            stop_decel: 10.0,
            base_seq: 0,
        }
    }
}

/// A setpoint the sender refused to send (the stream is aborted with a stop).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SetpointError {
    /// Joint `joint` (0-based) of setpoint `index` (0-based in the stream) is NaN or infinite.
    NotFinite {
        /// 0-based index in the stream.
        index: u32,
        /// 0-based joint index.
        joint: usize,
    },
    /// Joint `joint` of setpoint `index` lies outside `[lower, upper]`, rad.
    OutOfRange {
        /// 0-based index in the stream.
        index: u32,
        /// 0-based joint index.
        joint: usize,
        /// The value, rad.
        value: f32,
        /// Lower limit, rad.
        lower: f32,
        /// Upper limit, rad.
        upper: f32,
    },
    /// Joint `joint` of setpoint `index` would move faster than `limit`, rad/s.
    TooFast {
        /// 0-based index in the stream.
        index: u32,
        /// 0-based joint index.
        joint: usize,
        /// Speed needed, rad/s.
        speed: f32,
        /// Speed limit, rad/s.
        limit: f32,
    },
}

impl fmt::Display for SetpointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SetpointError::NotFinite { index, joint } => {
                write!(
                    f,
                    "setpoint {index}: joint {} is not a finite number",
                    joint + 1
                )
            }
            SetpointError::OutOfRange {
                index,
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "setpoint {index}: joint {} at {value} rad is outside [{lower}, {upper}] rad",
                joint + 1
            ),
            SetpointError::TooFast {
                index,
                joint,
                speed,
                limit,
            } => write!(
                f,
                "setpoint {index}: joint {} would need {speed} rad/s, limit {limit} rad/s",
                joint + 1
            ),
        }
    }
}

impl core::error::Error for SetpointError {}

/// Where the sender is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SenderState {
    /// Sending `Hello`, waiting for `HelloAck`.
    Connecting,
    /// Session open: streaming, or waiting for setpoints to be executed.
    Streaming,
    /// Every setpoint of the stream was executed and the box is at rest.
    Done,
    /// A stop was asked for; the box is decelerating.
    Stopping,
    /// The box stopped at our request.
    Stopped,
    /// The box reported a fault.
    Faulted(FaultCode),
    /// The box refused the session.
    Refused(NakReason),
    /// A setpoint broke the limits: nothing more is sent but a stop.
    Aborted(SetpointError),
    /// No frame from the box within the timeout, or it forgot the session.
    LinkLost,
}

/// Counts of what the sender did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SenderCounters {
    /// Bytes written.
    pub bytes: u64,
    /// Frames written.
    pub frames: u64,
    /// Setpoints sent (first transmission).
    pub setpoints: u64,
    /// Bytes of those first transmissions, delimiters included.
    pub setpoint_bytes: u64,
    /// Setpoint frames sent again.
    pub retransmitted: u64,
    /// Go-back-N rewinds.
    pub rewinds: u64,
    /// Setpoint frames repeated in spare line time after a loss.
    pub repeated: u64,
    /// Heartbeats sent.
    pub heartbeats: u64,
    /// Hellos sent.
    pub hellos: u64,
    /// Box frames that decoded and belonged to the session.
    pub rx_frames: u64,
    /// Box frames rejected by the decoder.
    pub rx_rejected: u64,
    /// Box frames of another epoch, or older than one already seen.
    pub rx_stale: u64,
    /// Naks received.
    pub naks: u64,
}

/// Facts the box announced in `HelloAck`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoxInfo {
    /// Control rate, Hz.
    pub rate_hz: u16,
    /// Setpoint buffer slots.
    pub slots: u8,
    /// Setpoint watchdog, µs.
    pub watchdog_us: u32,
}

/// The host end of the link, keeping up to `W` unacknowledged setpoints for
/// retransmission: 48 bytes a window slot plus about 0.8 KiB (a decoder, a
/// transmit buffer of [`MAX_FRAME`] bytes and state): `Sender<32>` is
/// 2 400 bytes (checked by `tests/sizes.rs`).
pub struct Sender<const W: usize = 32> {
    cfg: SenderConfig,
    limits: WireLimits,
    epoch: u16,
    state: SenderState,
    decoder: FrameDecoder,
    info: Option<BoxInfo>,
    status: Option<StatusMsg>,
    box_last_seq: Option<u16>,
    last_box_rx_us: u64,
    connect_us: Option<u64>,
    next_hello_us: u64,
    status_free: u8,
    status_ack: u16,
    next_seq: u16,
    window: Deque<(u16, SetpointMsg, u64), W>,
    resend: Option<usize>,
    last_rewind: Option<(u16, u64)>,
    last_progress_us: u64,
    last_loss_us: Option<u64>,
    repeat_front: bool,
    repeat_cursor: usize,
    lookahead: Option<SetpointMsg>,
    source_done: bool,
    pulled: u32,
    check_q: MicroRad,
    final_seq: Option<u16>,
    sent_any: bool,
    stop_due: Option<u64>,
    stop_decel: u32,
    rearm_due: Option<u64>,
    last_tx_us: u64,
    tx: [u8; MAX_FRAME],
    tx_start: usize,
    tx_end: usize,
    counters: SenderCounters,
}

impl<const W: usize> Sender<W> {
    /// A sender about to open a session with `epoch`.
    pub fn new(cfg: &SenderConfig, epoch: u16) -> Result<Self, LimitsError> {
        let limits = WireLimits::from_si(&cfg.position_limits, &cfg.velocity_limits)?;
        let decel = (f64::from(cfg.stop_decel) * 1e6).clamp(1.0, f64::from(u32::MAX)) as u32;
        Ok(Self {
            cfg: *cfg,
            limits,
            epoch,
            state: SenderState::Connecting,
            decoder: FrameDecoder::new(),
            info: None,
            status: None,
            box_last_seq: None,
            last_box_rx_us: 0,
            connect_us: None,
            next_hello_us: 0,
            status_free: 0,
            status_ack: cfg.base_seq,
            next_seq: cfg.base_seq.wrapping_add(1),
            window: Deque::new(),
            resend: None,
            last_rewind: None,
            last_progress_us: 0,
            last_loss_us: None,
            repeat_front: false,
            repeat_cursor: 0,
            lookahead: None,
            source_done: false,
            pulled: 0,
            check_q: [0; DOF],
            final_seq: None,
            sent_any: false,
            stop_due: None,
            stop_decel: decel,
            rearm_due: None,
            last_tx_us: 0,
            tx: [0; MAX_FRAME],
            tx_start: 0,
            tx_end: 0,
            counters: SenderCounters::default(),
        })
    }

    /// State.
    pub fn state(&self) -> SenderState {
        self.state
    }
    /// The session epoch.
    pub fn epoch(&self) -> u16 {
        self.epoch
    }
    /// Counters.
    pub fn counters(&self) -> &SenderCounters {
        &self.counters
    }
    /// What the box announced, once connected.
    pub fn box_info(&self) -> Option<BoxInfo> {
        self.info
    }
    /// The last `Status` from the box.
    pub fn last_status(&self) -> Option<StatusMsg> {
        self.status
    }
    /// The limits the sender keeps to, integer micro-units.
    pub fn limits(&self) -> &WireLimits {
        &self.limits
    }

    /// Starts a new session with the next epoch: the stream restarts (pass a new source).
    pub fn reconnect(&mut self) {
        let counters = self.counters;
        let next = self.epoch.wrapping_add(1);
        // Config and limits were valid for `self`, so this cannot fail.
        if let Ok(fresh) = Self::new(&self.cfg, next) {
            *self = fresh;
        }
        self.counters = counters;
    }

    /// Asks the box for a controlled stop at the configured deceleration.
    pub fn stop(&mut self) {
        self.stop_due = Some(0);
        if matches!(self.state, SenderState::Streaming | SenderState::Done) {
            self.state = SenderState::Stopping;
        }
        self.reset_stream();
    }

    /// Asks the box to clear a fault or a stop; once it reports `Ready`, the
    /// sender streams a new source from the box's position.
    pub fn rearm(&mut self) {
        self.rearm_due = Some(0);
    }

    /// After `Done`, accepts a new source from the next poll on.
    pub fn new_stream(&mut self) {
        if self.state == SenderState::Done {
            self.reset_stream();
            self.state = SenderState::Streaming;
        }
    }

    fn reset_stream(&mut self) {
        self.window.clear();
        self.resend = None;
        self.lookahead = None;
        self.source_done = false;
        self.pulled = 0;
        self.final_seq = None;
        self.sent_any = false;
        if let Some(s) = self.status {
            self.check_q = s.q;
        }
    }

    /// One round: reads the box's frames, runs the timers, sends what is due,
    /// pulling setpoints from `source` only as flow control allows.
    pub fn poll<T: Transport, I: Iterator<Item = JointSetpoint>>(
        &mut self,
        now_us: u64,
        t: &mut T,
        source: &mut I,
    ) -> Result<SenderState, T::Error> {
        t.advance(now_us);
        if self.connect_us.is_none() {
            self.connect_us = Some(now_us);
            self.last_box_rx_us = now_us;
            self.next_hello_us = now_us;
        }
        let mut buf = [0u8; 64];
        for _ in 0..64 {
            let n = t.read(&mut buf)?.min(buf.len());
            if n == 0 {
                break;
            }
            for &b in &buf[..n] {
                match self.decoder.push(b) {
                    Decoded::Frame(f) => self.handle(now_us, &f),
                    Decoded::Rejected(_) => {
                        self.counters.rx_rejected += 1;
                        self.last_loss_us = Some(now_us);
                    }
                    Decoded::Pending | Decoded::Empty => {}
                }
            }
        }
        self.timers(now_us);
        self.transmit(now_us, t, source)?;
        Ok(self.state)
    }

    fn transmit<T: Transport, I: Iterator<Item = JointSetpoint>>(
        &mut self,
        now: u64,
        t: &mut T,
        source: &mut I,
    ) -> Result<(), T::Error> {
        for _ in 0..16 {
            if self.tx_start == self.tx_end {
                let before = self.counters.setpoints;
                let Some((seq, msg)) = self.next_msg(now, source) else {
                    return Ok(());
                };
                let is_new_setpoint = self.counters.setpoints != before;
                let f = Frame {
                    header: Header {
                        version: VERSION,
                        epoch: self.epoch,
                        seq,
                        ack: self.box_last_seq.unwrap_or(0),
                    },
                    msg,
                };
                match encode(&f, &mut self.tx) {
                    Ok(n) => {
                        if is_new_setpoint {
                            self.counters.setpoint_bytes += n as u64;
                        }
                        self.tx_start = 0;
                        self.tx_end = n;
                        self.counters.frames += 1;
                        self.last_tx_us = now;
                    }
                    Err(_) => return Ok(()),
                }
            }
            let w = t.write(&self.tx[self.tx_start..self.tx_end])?;
            self.counters.bytes += w as u64;
            self.tx_start = (self.tx_start + w).min(self.tx_end);
            if self.tx_start < self.tx_end {
                return Ok(());
            }
        }
        Ok(())
    }
}
