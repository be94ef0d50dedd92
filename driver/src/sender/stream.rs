//! What to send next: the handshake, retransmissions, heartbeats and the
//! next setpoint from the source, each checked against the limits before it
//! is sent.

use heapless::Deque;

use super::{JointSetpoint, LOSS_MEMORY_US, REWIND_SPAN, Sender, SenderState, SetpointError};
use crate::limits::Violation;
use crate::msg::{DOF, MicroRad, Msg, SetpointMsg, rad_to_urad, seq_diff};

impl<const W: usize> Sender<W> {
    #[allow(clippy::needless_range_loop)]
    pub(super) fn validate(
        &self,
        sp: &JointSetpoint,
        index: u32,
        prev: &MicroRad,
    ) -> Result<SetpointMsg, SetpointError> {
        let mut q = [0i32; DOF];
        for j in 0..DOF {
            let x = sp.q[j];
            if !x.is_finite() {
                return Err(SetpointError::NotFinite { index, joint: j });
            }
            let [lo, hi] = self.cfg.position_limits[j];
            let out = SetpointError::OutOfRange {
                index,
                joint: j,
                value: x,
                lower: lo,
                upper: hi,
            };
            q[j] = rad_to_urad(x).ok_or(out)?;
        }
        let msg = SetpointMsg {
            q,
            duration_us: sp.duration_us,
            last: false,
        };
        match self.limits.check(prev, &msg) {
            Ok(()) => Ok(msg),
            Err(Violation::Position { joint }) => {
                let [lo, hi] = self.cfg.position_limits[joint];
                Err(SetpointError::OutOfRange {
                    index,
                    joint,
                    value: sp.q[joint],
                    lower: lo,
                    upper: hi,
                })
            }
            Err(Violation::Velocity { joint }) => {
                let dq = (f64::from(q[joint]) - f64::from(prev[joint])).abs() * 1e-6;
                let speed = if sp.duration_us == 0 {
                    f64::INFINITY
                } else {
                    dq / (f64::from(sp.duration_us) * 1e-6)
                };
                Err(SetpointError::TooFast {
                    index,
                    joint,
                    speed: speed as f32,
                    limit: self.cfg.velocity_limits[joint],
                })
            }
        }
    }

    pub(super) fn abort(&mut self, e: SetpointError) {
        self.state = SenderState::Aborted(e);
        self.window.clear();
        self.resend = None;
        self.lookahead = None;
        self.stop_due = Some(0);
    }

    /// The next setpoint to send, validated, with `last` set when the source ends.
    pub(super) fn pull<I: Iterator<Item = JointSetpoint>>(
        &mut self,
        source: &mut I,
    ) -> Option<SetpointMsg> {
        if self.lookahead.is_none() && !self.source_done {
            match source.next() {
                Some(sp) => match self.validate(&sp, self.pulled, &self.check_q.clone()) {
                    Ok(m) => {
                        self.pulled += 1;
                        self.check_q = m.q;
                        self.lookahead = Some(m);
                    }
                    Err(e) => {
                        self.abort(e);
                        return None;
                    }
                },
                None => self.source_done = true,
            }
        }
        let mut cur = self.lookahead.take()?;
        match source.next() {
            Some(sp) => match self.validate(&sp, self.pulled, &cur.q) {
                Ok(m) => {
                    self.pulled += 1;
                    self.check_q = m.q;
                    self.lookahead = Some(m);
                }
                Err(e) => {
                    self.abort(e);
                    return None;
                }
            },
            None => {
                self.source_done = true;
                cur.last = true;
            }
        }
        Some(cur)
    }

    pub(super) fn next_msg<I: Iterator<Item = JointSetpoint>>(
        &mut self,
        now: u64,
        source: &mut I,
    ) -> Option<(u16, Msg)> {
        let last_sent = self.next_seq.wrapping_sub(1);
        if self.state == SenderState::Connecting {
            if now >= self.next_hello_us {
                self.next_hello_us = now.saturating_add(u64::from(self.cfg.hello_retry_us));
                self.counters.hellos += 1;
                let msg = Msg::Hello {
                    rate_hz: self.cfg.rate_hz,
                    limits: self.limits,
                };
                return Some((self.cfg.base_seq, msg));
            }
            return None;
        }
        if matches!(self.state, SenderState::LinkLost | SenderState::Refused(_)) {
            return None;
        }
        if let Some(t) = self.stop_due
            && now >= t
        {
            self.stop_due = Some(now.saturating_add(u64::from(self.cfg.retransmit_us)));
            return Some((
                last_sent,
                Msg::Stop {
                    decel: self.stop_decel,
                },
            ));
        }
        if let Some(t) = self.rearm_due
            && now >= t
        {
            self.rearm_due = Some(now.saturating_add(u64::from(self.cfg.retransmit_us)));
            return Some((last_sent, Msg::Rearm));
        }
        if self.state == SenderState::Streaming && self.rearm_due.is_none() {
            if let Some(i) = self.resend {
                if let Some((seq, sp, sent_us)) = self.window.get_mut(i) {
                    *sent_us = now;
                    let (seq, sp) = (*seq, *sp);
                    // The box keeps setpoints received ahead of order, so a rewind
                    // resends a few from the gap on; repeats cover the rest.
                    self.resend = if i + 1 < self.window.len().min(REWIND_SPAN) {
                        Some(i + 1)
                    } else {
                        None
                    };
                    self.counters.retransmitted += 1;
                    return Some((seq, Msg::Setpoint(sp)));
                }
                self.resend = None;
            }
            let in_flight = seq_diff(last_sent, self.status_ack).max(0);
            if in_flight < i32::from(self.status_free)
                && self.window.len() < W
                && let Some(sp) = self.pull(source)
            {
                let seq = self.next_seq;
                self.next_seq = seq.wrapping_add(1);
                if self.window.is_empty() {
                    self.last_progress_us = now;
                }
                // Room was checked above.
                let _ = self.window.push_back((seq, sp, now));
                if sp.last {
                    self.final_seq = Some(seq);
                }
                self.sent_any = true;
                self.counters.setpoints += 1;
                return Some((seq, Msg::Setpoint(sp)));
            }
            // Spare line time after a recent loss: repeat unacknowledged setpoints,
            // every other repeat the oldest (the box executes nothing past it), the
            // others round-robin, each at most every `repeat_us`.
            let lossy = self
                .last_loss_us
                .is_some_and(|t| now < t.saturating_add(LOSS_MEMORY_US));
            if lossy && self.cfg.repeat_us > 0 && !self.window.is_empty() {
                let gap = u64::from(self.cfg.repeat_us);
                let len = self.window.len();
                self.repeat_front = !self.repeat_front;
                let eligible = |w: &Deque<(u16, SetpointMsg, u64), W>, i: usize| {
                    w.get(i)
                        .is_some_and(|&(_, _, sent)| now >= sent.saturating_add(gap))
                };
                let pick = if self.repeat_front && eligible(&self.window, 0) {
                    Some(0)
                } else {
                    (0..len)
                        .map(|k| (self.repeat_cursor + k) % len)
                        .find(|&i| eligible(&self.window, i))
                };
                if let Some(i) = pick
                    && let Some((seq, sp, sent_us)) = self.window.get_mut(i)
                {
                    *sent_us = now;
                    if i != 0 || !self.repeat_front {
                        self.repeat_cursor = i + 1;
                    }
                    self.counters.repeated += 1;
                    return Some((*seq, Msg::Setpoint(*sp)));
                }
            }
        }
        if now.saturating_sub(self.last_tx_us) >= u64::from(self.cfg.heartbeat_us) {
            self.counters.heartbeats += 1;
            return Some((last_sent, Msg::Heartbeat));
        }
        None
    }
}
