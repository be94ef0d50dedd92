//! [`ServoStreamer`]: a joint setpoint stream (one target per robot
//! period, e.g. `core::traj::Trajectory::setpoints` mapped to `q`) turned
//! into reverse-interface messages, paced by the time the caller passes in.

use core::fmt;

use super::reverse::{ControlMode, REVERSE_MSG_LEN, ReverseError, ReverseMsg};
use crate::limits::Violation;
use crate::msg::{DOF, MicroRad, SetpointMsg, WireLimits};

/// Longest read timeout (URCL clamps streaming timeouts to 200 ms).
pub const MAX_TIMEOUT_MS: i32 = 200;

/// How a [`ServoStreamer`] streams.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamerConfig {
    /// The robot's control period, µs: 8 000 (CB3, 125 Hz) or 2 000 (e-Series, 500 Hz).
    pub period_us: u32,
    /// The read timeout sent in word 0, ms, within `[period, 200]`.
    pub timeout_ms: i32,
    /// Joint limits every target is checked against before it is sent.
    pub limits: WireLimits,
    /// Periods of `servoj` on the last target after the stream ends, so the
    /// arm settles on it before `IDLE` ends the program.
    pub hold_periods: u32,
    /// Where the robot is when streaming starts, µrad (the first target's speed check).
    pub start_q: MicroRad,
}

/// A [`StreamerConfig`] that cannot be used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StreamerError {
    /// `period_us` is neither 8 000 nor 2 000.
    Period {
        /// The value given, µs.
        period_us: u32,
    },
    /// `timeout_ms` is outside `[period, 200]` ms.
    Timeout {
        /// The value given, ms.
        timeout_ms: i32,
    },
}

impl fmt::Display for StreamerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StreamerError::Period { period_us } => write!(
                f,
                "period {period_us} us: must be 8000 (CB3, 125 Hz) or 2000 (e-Series, 500 Hz)"
            ),
            StreamerError::Timeout { timeout_ms } => write!(
                f,
                "timeout {timeout_ms} ms: must be within [one period, {MAX_TIMEOUT_MS} ms]"
            ),
        }
    }
}

impl core::error::Error for StreamerError {}

/// A target that must not be sent; the stream is over (send [`ServoStreamer::stop`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StreamError {
    /// Target `index` (0-based), joint `joint` (0-based) is not a finite µrad value.
    NotFinite {
        /// 0-based target index.
        index: u32,
        /// 0-based joint.
        joint: usize,
    },
    /// Target `index` breaks joint `joint`'s position range.
    Position {
        /// 0-based target index.
        index: u32,
        /// 0-based joint.
        joint: usize,
    },
    /// Target `index` asks joint `joint` to move faster than its speed limit.
    Velocity {
        /// 0-based target index.
        index: u32,
        /// 0-based joint.
        joint: usize,
    },
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StreamError::NotFinite { index, joint } => write!(
                f,
                "setpoint {index}: joint {} is not a finite angle within ±2147 rad",
                joint + 1
            ),
            StreamError::Position { index, joint } => write!(
                f,
                "setpoint {index}: joint {} is outside its position limits",
                joint + 1
            ),
            StreamError::Velocity { index, joint } => write!(
                f,
                "setpoint {index}: joint {} would move faster than its speed limit",
                joint + 1
            ),
        }
    }
}

impl core::error::Error for StreamError {}

/// What the caller does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Emit {
    /// Send these 32 bytes now.
    Send([u8; REVERSE_MSG_LEN]),
    /// Nothing is due before this time, µs.
    Wait {
        /// When to poll again, µs (same clock as `now_us`).
        until_us: u64,
    },
    /// Everything was sent: the last message was `IDLE` (or `STOPPED`).
    Done,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Streaming,
    Holding { left: u32 },
    Done,
}

/// Streams joint targets at the robot's period: message `k` is due at
/// `t₀ + k·period` (`t₀` = the first [`poll`](Self::poll)); every target is
/// checked against the joint limits (position, and speed from the previous
/// target over one period) before it leaves; after the last target it
/// repeats it for `hold_periods`, then sends `IDLE`. [`stop`](Self::stop)
/// gives the `STOPPED` message at any time. 168 bytes.
#[derive(Clone, Debug)]
pub struct ServoStreamer {
    cfg: StreamerConfig,
    phase: Phase,
    t0_us: Option<u64>,
    sent: u32,
    targets: u32,
    prev: MicroRad,
}

impl ServoStreamer {
    /// A streamer with `cfg`, checked.
    pub fn new(cfg: StreamerConfig) -> Result<Self, StreamerError> {
        if cfg.period_us != 8_000 && cfg.period_us != 2_000 {
            return Err(StreamerError::Period {
                period_us: cfg.period_us,
            });
        }
        let min_ms = (cfg.period_us / 1000) as i32;
        if cfg.timeout_ms < min_ms || cfg.timeout_ms > MAX_TIMEOUT_MS {
            return Err(StreamerError::Timeout {
                timeout_ms: cfg.timeout_ms,
            });
        }
        Ok(Self {
            cfg,
            phase: Phase::Streaming,
            t0_us: None,
            sent: 0,
            targets: 0,
            prev: cfg.start_q,
        })
    }

    /// Messages handed out so far (targets, holds, the final `IDLE`/`STOPPED`).
    pub fn sent(&self) -> u32 {
        self.sent
    }

    /// Targets from the stream sent so far.
    pub fn targets(&self) -> u32 {
        self.targets
    }

    /// The last target sent (or the start), µrad.
    pub fn last_q(&self) -> MicroRad {
        self.prev
    }

    /// When message number `k` is due, µs (`None` before the first poll).
    pub fn due_us(&self, k: u32) -> Option<u64> {
        self.t0_us
            .map(|t0| t0 + u64::from(k) * u64::from(self.cfg.period_us))
    }

    /// Delays the schedule after a late message: when the last message sent
    /// was due before `sent_at_us` (the time it actually left), every later
    /// message becomes due that much later too, so the next one follows it a
    /// whole period after, not in a burst that would queue up at the robot
    /// (its program takes one message per control period). No effect when it
    /// was on time, or before the first poll.
    pub fn slip_to(&mut self, sent_at_us: u64) {
        if let (Some(t0), Some(k)) = (self.t0_us, self.sent.checked_sub(1)) {
            let due = t0 + u64::from(k) * u64::from(self.cfg.period_us);
            if sent_at_us > due {
                self.t0_us = Some(t0 + (sent_at_us - due));
            }
        }
    }

    /// The next thing to do at `now_us`; takes the next target from `stream` when one is due.
    pub fn poll<I: Iterator<Item = [f32; DOF]>>(
        &mut self,
        now_us: u64,
        stream: &mut I,
    ) -> Result<Emit, StreamError> {
        if self.phase == Phase::Done {
            return Ok(Emit::Done);
        }
        let t0 = *self.t0_us.get_or_insert(now_us);
        let due = t0 + u64::from(self.sent) * u64::from(self.cfg.period_us);
        if now_us < due {
            return Ok(Emit::Wait { until_us: due });
        }
        let timeout = self.cfg.timeout_ms;
        let msg = match self.phase {
            Phase::Streaming => match stream.next() {
                Some(q) => {
                    let index = self.targets;
                    let m = ReverseMsg::servoj(&q, timeout).map_err(|e| match e {
                        ReverseError::Joint { joint } => StreamError::NotFinite { index, joint },
                        _ => StreamError::NotFinite { index, joint: 0 },
                    })?;
                    let sp = SetpointMsg {
                        q: m.q,
                        duration_us: self.cfg.period_us,
                        last: false,
                    };
                    self.cfg
                        .limits
                        .check(&self.prev, &sp)
                        .map_err(|v| match v {
                            Violation::Position { joint } => StreamError::Position { index, joint },
                            Violation::Velocity { joint } => StreamError::Velocity { index, joint },
                        })?;
                    self.prev = m.q;
                    self.targets += 1;
                    m
                }
                None => {
                    self.phase = Phase::Holding {
                        left: self.cfg.hold_periods,
                    };
                    return self.poll(now_us, stream);
                }
            },
            Phase::Holding { left: 0 } => {
                self.phase = Phase::Done;
                ReverseMsg::mode_only(ControlMode::Idle, self.prev, timeout)
            }
            Phase::Holding { left } => {
                self.phase = Phase::Holding { left: left - 1 };
                ReverseMsg::mode_only(ControlMode::Servoj, self.prev, timeout)
            }
            Phase::Done => return Ok(Emit::Done),
        };
        self.sent += 1;
        Ok(Emit::Send(msg.encode()))
    }

    /// The `STOPPED` message (joints: the last target); the stream is over.
    pub fn stop(&mut self) -> [u8; REVERSE_MSG_LEN] {
        self.phase = Phase::Done;
        self.sent += 1;
        ReverseMsg::mode_only(ControlMode::Stopped, self.prev, self.cfg.timeout_ms).encode()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(period_us: u32) -> StreamerConfig {
        StreamerConfig {
            period_us,
            timeout_ms: 20,
            limits: WireLimits::from_si(&[[-6.0, 6.0]; DOF], &[3.0; DOF]).unwrap(),
            hold_periods: 2,
            start_q: [0; DOF],
        }
    }

    fn run(s: &mut ServoStreamer, targets: &[[f32; DOF]]) -> (u64, heapless::Vec<ReverseMsg, 32>) {
        let mut it = targets.iter().copied();
        let mut now = 1_000;
        let mut out = heapless::Vec::new();
        loop {
            match s.poll(now, &mut it).unwrap() {
                Emit::Send(b) => out.push(ReverseMsg::decode(&b).unwrap()).unwrap(),
                Emit::Wait { until_us } => now = until_us,
                Emit::Done => return (now, out),
            }
        }
    }

    #[test]
    fn streams_at_the_period_then_holds_then_idles() {
        let mut s = ServoStreamer::new(cfg(8_000)).unwrap();
        let t = [
            [0.01, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.02, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let (end, m) = run(&mut s, &t);
        assert_eq!(m.len(), 5);
        assert_eq!(m[0].q[0], 10_000);
        assert_eq!(m[1].q[0], 20_000);
        assert!(m[..4].iter().all(|x| x.mode == ControlMode::Servoj));
        assert_eq!((m[3].q, m[4].mode), (m[1].q, ControlMode::Idle));
        assert!(m.iter().all(|x| x.timeout_ms == 20));
        // The fifth message is due four periods after the first.
        assert_eq!(end, 1_000 + 4 * 8_000);
        assert_eq!(s.due_us(4), Some(1_000 + 32_000));
    }

    #[test]
    fn a_target_beyond_a_speed_limit_is_refused_naming_the_joint() {
        let mut s = ServoStreamer::new(cfg(2_000)).unwrap();
        // 3 rad/s over 2 ms is 6 000 µrad; 6 100 is too fast.
        let mut it = [[0.0, 0.0, 0.0, 0.0, 0.006_1, 0.0]].into_iter();
        assert_eq!(
            s.poll(0, &mut it),
            Err(StreamError::Velocity { index: 0, joint: 4 })
        );
        let stop = ReverseMsg::decode(&s.stop()).unwrap();
        assert_eq!(stop.mode, ControlMode::Stopped);
        assert_eq!(s.poll(10, &mut it), Ok(Emit::Done));
        let mut s = ServoStreamer::new(cfg(2_000)).unwrap();
        let mut it = [[0.0, 7.0, 0.0, 0.0, 0.0, 0.0]].into_iter();
        assert_eq!(
            s.poll(0, &mut it),
            Err(StreamError::Position { index: 0, joint: 1 })
        );
        let mut it = [[0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0]].into_iter();
        assert_eq!(
            s.poll(0, &mut it),
            Err(StreamError::NotFinite { index: 0, joint: 2 })
        );
    }

    #[test]
    fn a_late_message_delays_the_rest_instead_of_a_burst() {
        let mut s = ServoStreamer::new(cfg(8_000)).unwrap();
        let t = [[0.0; DOF]; 4];
        let mut it = t.iter().copied();
        assert!(matches!(s.poll(1_000, &mut it), Ok(Emit::Send(_))));
        s.slip_to(1_000); // on time: nothing moves
        assert_eq!(s.due_us(1), Some(9_000));
        // Message 1 leaves 5 ms late: message 2 is due a period after it.
        assert!(matches!(s.poll(14_000, &mut it), Ok(Emit::Send(_))));
        s.slip_to(14_000);
        assert_eq!(s.due_us(2), Some(22_000));
        assert_eq!(s.poll(15_000, &mut it), Ok(Emit::Wait { until_us: 22_000 }));
    }

    #[test]
    fn bad_configs_are_refused() {
        let mut c = cfg(4_000);
        assert_eq!(
            ServoStreamer::new(c).unwrap_err(),
            StreamerError::Period { period_us: 4_000 }
        );
        c.period_us = 8_000;
        c.timeout_ms = 7;
        assert!(ServoStreamer::new(c).is_err());
        c.timeout_ms = 201;
        assert!(ServoStreamer::new(c).is_err());
        c.timeout_ms = 8;
        assert!(ServoStreamer::new(c).is_ok());
    }

    #[test]
    fn the_documented_size_holds() {
        assert_eq!(core::mem::size_of::<ServoStreamer>(), 168);
    }
}
