//! What the box says: the handshake (`HelloAck`), status reports and the
//! acks they carry, Naks (a gap rewinds the stream, go-back-N), faults, and
//! the timers that notice a silent box.

use super::{BoxInfo, Sender, SenderState};
use crate::msg::{BoxState, FaultCode, Frame, Msg, NakReason, StatusMsg, seq_diff};

impl<const W: usize> Sender<W> {
    pub(super) fn handle(&mut self, now: u64, f: &Frame) {
        let h = f.header;
        if h.epoch != self.epoch || f.msg.is_host_to_box() {
            self.counters.rx_stale += 1;
            return;
        }
        if let Some(last) = self.box_last_seq
            && seq_diff(h.seq, last) <= 0
        {
            self.counters.rx_stale += 1;
            return;
        }
        self.box_last_seq = Some(h.seq);
        self.last_box_rx_us = now;
        self.counters.rx_frames += 1;
        match f.msg {
            Msg::HelloAck {
                rate_hz,
                slots,
                watchdog_us,
                q,
            } if self.state == SenderState::Connecting => {
                self.info = Some(BoxInfo {
                    rate_hz,
                    slots,
                    watchdog_us,
                });
                self.check_q = q;
                self.status_free = slots;
                self.status_ack = h.ack;
                self.last_progress_us = now;
                self.state = SenderState::Streaming;
            }
            Msg::Status(st) => self.on_status(now, h.ack, st),
            Msg::Nak { seq, reason } => {
                self.counters.naks += 1;
                match reason {
                    NakReason::Gap | NakReason::BufferFull => self.rewind(seq, now),
                    NakReason::NoSession => {
                        if self.state != SenderState::Connecting {
                            self.state = SenderState::LinkLost;
                        }
                    }
                    NakReason::RateMismatch
                    | NakReason::LimitsExceedBox { .. }
                    | NakReason::BadStop => self.state = SenderState::Refused(reason),
                    NakReason::PositionLimit { joint } => {
                        self.state = SenderState::Faulted(FaultCode::PositionLimit { joint })
                    }
                    NakReason::VelocityLimit { joint } => {
                        self.state = SenderState::Faulted(FaultCode::VelocityLimit { joint })
                    }
                    NakReason::Stopped | NakReason::Faulted => {}
                }
            }
            Msg::Fault { code } if self.rearm_due.is_none() => {
                self.state = SenderState::Faulted(code)
            }
            _ => {}
        }
    }

    pub(super) fn on_status(&mut self, now: u64, ack: u16, st: StatusMsg) {
        self.status = Some(st);
        self.apply_ack(ack, now);
        self.status_free = st.free_slots;
        self.status_ack = ack;
        // The box reported without the oldest setpoint though it was sent long enough ago: lost.
        if let Some(&(seq, _, sent_us)) = self.window.front()
            && now.saturating_sub(sent_us) >= u64::from(self.cfg.retransmit_us)
        {
            self.rewind(seq, now);
        }
        if self.rearm_due.is_some() {
            if st.state == BoxState::Ready {
                self.rearm_due = None;
                self.reset_stream();
                self.check_q = st.q;
                self.state = SenderState::Streaming;
            }
            return;
        }
        match st.state {
            BoxState::Faulted => self.state = SenderState::Faulted(st.fault),
            BoxState::Stopping if st.fault != FaultCode::None => {
                self.state = SenderState::Faulted(st.fault)
            }
            BoxState::Stopping | BoxState::Stopped if self.stop_due.is_some() => {
                self.stop_due = None;
                if !matches!(self.state, SenderState::Aborted(_)) {
                    self.state = if st.state == BoxState::Stopped {
                        SenderState::Stopped
                    } else {
                        SenderState::Stopping
                    };
                }
            }
            BoxState::Stopped if self.state == SenderState::Stopping => {
                self.state = SenderState::Stopped
            }
            BoxState::Ready if self.state == SenderState::Streaming => {
                let finished = match self.final_seq {
                    Some(f) => st.last_executed == f,
                    None => !self.sent_any,
                };
                if finished && self.source_done && self.window.is_empty() {
                    self.state = SenderState::Done;
                }
            }
            _ => {}
        }
    }

    pub(super) fn apply_ack(&mut self, ack: u16, now: u64) {
        let mut popped = 0;
        while let Some(&(seq, _, _)) = self.window.front() {
            if seq_diff(ack, seq) < 0 {
                break;
            }
            self.window.pop_front();
            popped += 1;
        }
        if popped > 0 {
            self.last_progress_us = now;
            self.resend = self.resend.map(|i| i.saturating_sub(popped));
        }
    }

    pub(super) fn rewind(&mut self, expected: u16, now: u64) {
        if self.state != SenderState::Streaming {
            return;
        }
        if let Some((s, t)) = self.last_rewind
            && s == expected
            && now < t.saturating_add(u64::from(self.cfg.retransmit_us))
        {
            return;
        }
        self.apply_ack(expected.wrapping_sub(1), now);
        if self.window.is_empty() {
            return;
        }
        self.resend = Some(0);
        self.last_loss_us = Some(now);
        self.last_rewind = Some((expected, now));
        self.last_progress_us = now;
        self.counters.rewinds += 1;
    }

    pub(super) fn timers(&mut self, now: u64) {
        let silent = now.saturating_sub(self.last_box_rx_us) > u64::from(self.cfg.box_timeout_us);
        match self.state {
            SenderState::Connecting => {
                let waited = now.saturating_sub(self.connect_us.unwrap_or(now));
                if waited > u64::from(self.cfg.connect_timeout_us) {
                    self.state = SenderState::LinkLost;
                }
            }
            SenderState::LinkLost | SenderState::Refused(_) => {}
            _ => {
                if silent {
                    self.state = SenderState::LinkLost;
                    return;
                }
            }
        }
        if self.state == SenderState::Streaming
            && self.resend.is_none()
            && !self.window.is_empty()
            && now.saturating_sub(self.last_progress_us) >= 4 * u64::from(self.cfg.retransmit_us)
            && let Some(&(seq, _, _)) = self.window.front()
        {
            self.last_rewind = None;
            self.rewind(seq, now);
        }
    }
}
