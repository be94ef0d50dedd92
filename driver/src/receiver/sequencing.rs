//! Sequencing: the session (`Hello`, epochs) and the order of setpoints:
//! duplicates, gaps (kept aside in the reorder window and reported with a
//! Gap Nak), flow control and the limit check on entry to the buffer.

use super::reorder::Insert;
use super::{AfterStop, Receiver, Session};
use crate::limits::Violation;
use crate::msg::{
    BoxState, FaultCode, Frame, Header, Msg, NakReason, SetpointMsg, WireLimits, seq_diff,
};

impl<const N: usize> Receiver<N> {
    pub(super) fn handle(&mut self, now: u64, f: &Frame) {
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

    pub(super) fn hello(&mut self, now: u64, h: Header, rate_hz: u16, limits: &WireLimits) {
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
            self.reorder.clear();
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

    pub(super) fn hello_ack(&self) -> Msg {
        Msg::HelloAck {
            rate_hz: self.rate_hz,
            slots: self.slots,
            watchdog_us: self.watchdog_us,
            q: self.q,
        }
    }

    pub(super) fn gap_nak(&mut self, now: u64) {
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

    pub(super) fn setpoint(&mut self, now: u64, seq: u16, sp: &SetpointMsg) {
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
            match self.reorder.insert(d as usize - 1, *sp) {
                Insert::Stored => self.counters.gaps += 1,
                Insert::Duplicate => self.counters.duplicates += 1,
                // Not reached: the room check above keeps `d ≤ slots ≤ N`.
                Insert::OutOfWindow => {
                    self.counters.buffer_full += 1;
                    self.nak(seq, NakReason::BufferFull);
                    return;
                }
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
            let Some(next) = self.reorder.advance() else {
                return;
            };
            let seq = self.session.map_or(0, |s| s.ack).wrapping_add(1);
            if !self.accept_in_order(now, seq, &next) {
                return;
            }
        }
    }

    /// Takes the setpoint `ack + 1` into the buffer after the limit checks;
    /// `false` if it started a protective stop.
    pub(super) fn accept_in_order(&mut self, now: u64, seq: u16, sp: &SetpointMsg) -> bool {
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
}
