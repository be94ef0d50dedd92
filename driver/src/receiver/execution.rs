//! Execution: one control tick at a time, the setpoints in the buffer are
//! executed when due; the box holds on underrun, stops on the watchdog, on a
//! fault or on request, decelerating at the configured rate.

use super::{AfterStop, Executed, Receiver};
use crate::msg::{BoxState, DOF, FaultCode, Msg};

impl<const N: usize> Receiver<N> {
    pub(super) fn protective_stop(&mut self, code: FaultCode) {
        self.fault = code;
        if let Some(s) = self.session {
            self.queue(s.epoch, Msg::Fault { code });
        }
        self.begin_stop(self.stop_decel, AfterStop::Faulted);
    }

    pub(super) fn begin_stop(&mut self, decel_urad_s2: f64, after: AfterStop) {
        self.buffer.clear();
        self.reorder.clear();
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

    pub(super) fn run_tick(&mut self, now: u64, on_exec: &mut impl FnMut(&Executed)) {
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

    pub(super) fn stop_tick(&mut self) {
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
                // Not `clamp`: its panic (lo > hi, never for validated limits) would
                // link core's float formatting into the firmware for the message.
                x = if x < f64::from(lo) {
                    f64::from(lo)
                } else {
                    f64::from(hi)
                };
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
}
