//! The messages of the link, both directions, and the header every frame
//! carries. `driver/PROTOCOL.md` gives their bytes on the wire.

use serde::{Deserialize, Serialize};

/// The protocol version this crate speaks; the first payload byte of every frame.
pub const VERSION: u8 = 1;

/// Number of joints of a UR arm.
pub const DOF: usize = 6;

/// Joint positions on the wire, micro-radians (rad × 10⁶, rounded), joints 1..6.
pub type MicroRad = [i32; DOF];

/// The header of every frame.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Protocol version, [`VERSION`].
    pub version: u8,
    /// Session epoch, chosen anew by the host on every (re)connect; the box
    /// echoes the host's epoch in its replies.
    pub epoch: u16,
    /// Sequence number. Host: the setpoint's sequence number for `Setpoint`,
    /// the session's base for `Hello` (the first setpoint is base + 1), the
    /// last setpoint sequence sent for every other message. Box: one more
    /// for every frame sent. Wraps around at 65 535.
    pub seq: u16,
    /// The last sequence number received from the other side. Box: the last
    /// setpoint received in order. Host: the last box frame received.
    pub ack: u16,
}

/// Joint limits as announced in `Hello`, integer micro-units.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct WireLimits {
    /// Position range `[lower, upper]` per joint, µrad.
    pub position: [[i32; 2]; DOF],
    /// Speed limit per joint, µrad/s.
    pub velocity: [u32; DOF],
}

/// One joint setpoint on the wire.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetpointMsg {
    /// Target joint positions, µrad.
    pub q: MicroRad,
    /// Time from the previous setpoint to this one, µs (so speed = Δq / duration).
    pub duration_us: u32,
    /// The last setpoint of the motion: after it the box holds position and
    /// its setpoint watchdog is off.
    pub last: bool,
}

/// The control box's state, as reported in `Status`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxState {
    /// No session: waiting for `Hello`.
    Idle,
    /// Session open, at rest, ready for setpoints.
    Ready,
    /// Executing setpoints.
    Running,
    /// Setpoint buffer ran dry mid-motion: holding the last position.
    Holding,
    /// Decelerating to a controlled stop.
    Stopping,
    /// Stopped at the host's request; needs `Rearm` or a new session.
    Stopped,
    /// Stopped by a fault; needs `Rearm`.
    Faulted,
}

/// Why the box stopped on its own.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultCode {
    /// No fault.
    None,
    /// No setpoint within the watchdog timeout during a motion.
    Watchdog,
    /// A setpoint outside the position range of joint `joint` (0-based).
    PositionLimit {
        /// 0-based joint index.
        joint: u8,
    },
    /// A setpoint needing more than the speed limit of joint `joint` (0-based).
    VelocityLimit {
        /// 0-based joint index.
        joint: u8,
    },
}

/// Why the box refused a frame.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum NakReason {
    /// A setpoint arrived ahead of the expected one; `Nak.seq` is the expected sequence.
    Gap,
    /// The setpoint buffer was full (the host ignored flow control).
    BufferFull,
    /// No session with this epoch: send `Hello` first.
    NoSession,
    /// A setpoint after `Stop`: needs `Rearm` or a new session.
    Stopped,
    /// A setpoint while faulted: needs `Rearm`.
    Faulted,
    /// Setpoint outside joint `joint`'s position range (protective stop follows).
    PositionLimit {
        /// 0-based joint index.
        joint: u8,
    },
    /// Setpoint too fast for joint `joint` (protective stop follows).
    VelocityLimit {
        /// 0-based joint index.
        joint: u8,
    },
    /// `Hello` asked for a control rate the box does not run.
    RateMismatch,
    /// `Hello` announced limits wider than the box's for joint `joint`.
    LimitsExceedBox {
        /// 0-based joint index.
        joint: u8,
    },
    /// `Stop` with zero deceleration.
    BadStop,
}

/// The box's periodic report.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct StatusMsg {
    /// State.
    pub state: BoxState,
    /// Fault, [`FaultCode::None`] unless `state` is `Faulted` or stopping for a fault.
    pub fault: FaultCode,
    /// Free setpoint buffer slots.
    pub free_slots: u8,
    /// Sequence number of the last setpoint executed.
    pub last_executed: u16,
    /// Measured (here: executed) joint positions, µrad.
    pub q: MicroRad,
}

/// Every message, both directions.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Msg {
    /// Host → box: open a session with `header.epoch`.
    Hello {
        /// Control rate the host streams at, Hz (125 or 500).
        rate_hz: u16,
        /// Limits the host promises to respect (must lie within the box's).
        limits: WireLimits,
    },
    /// Host → box: one setpoint.
    Setpoint(SetpointMsg),
    /// Host → box: controlled stop, discarding buffered setpoints.
    Stop {
        /// Deceleration, µrad/s² (> 0).
        decel: u32,
    },
    /// Host → box: keep-alive when there is nothing else to send.
    Heartbeat,
    /// Host → box: clear a fault or a requested stop.
    Rearm,
    /// Box → host: reply to `Hello`.
    HelloAck {
        /// Control rate, Hz.
        rate_hz: u16,
        /// Setpoint buffer slots.
        slots: u8,
        /// Setpoint watchdog timeout, µs.
        watchdog_us: u32,
        /// Current joint positions, µrad (the first setpoint moves from here).
        q: MicroRad,
    },
    /// Box → host: state report.
    Status(StatusMsg),
    /// Box → host: a frame was refused.
    Nak {
        /// Sequence number concerned (for `Gap`: the one expected).
        seq: u16,
        /// Why.
        reason: NakReason,
    },
    /// Box → host: the box stopped on its own.
    Fault {
        /// Why.
        code: FaultCode,
    },
}

impl Msg {
    /// Whether the message goes host → box.
    pub fn is_host_to_box(&self) -> bool {
        matches!(
            self,
            Msg::Hello { .. } | Msg::Setpoint(_) | Msg::Stop { .. } | Msg::Heartbeat | Msg::Rearm
        )
    }
}

/// One frame: header and message.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Header.
    pub header: Header,
    /// Message.
    pub msg: Msg,
}

/// Signed distance from `from` to `to` in wrapping 16-bit sequence space
/// (RFC 1982): positive when `to` is ahead, in `-32768..=32767`.
pub fn seq_diff(to: u16, from: u16) -> i32 {
    i32::from(to.wrapping_sub(from) as i16)
}

/// Radians to µrad, rounded to nearest; `None` if not finite or out of `i32`.
pub fn rad_to_urad(x: f32) -> Option<i32> {
    if !x.is_finite() {
        return None;
    }
    let v = f64::from(x) * 1e6;
    let r = if v >= 0.0 { v + 0.5 } else { v - 0.5 };
    if r >= f64::from(i32::MAX) || r <= f64::from(i32::MIN) {
        return None;
    }
    Some(r as i32)
}

/// µrad to radians.
pub fn urad_to_rad(x: i32) -> f32 {
    (f64::from(x) * 1e-6) as f32
}
